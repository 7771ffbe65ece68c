//! `allan_deviation_white` (the curve the align path reads its white noise from) against
//! the full `allan_deviation`: every reading it promises is bit-identical — white,
//! quantisation, its confidence and the tone cutoff — on white, quantised (pulse-count)
//! and vibrating (a tone on white noise) logs, and it computes fewer points.

use nalgebra::Vector3;
use taraz_imu::allan::{allan_deviation, allan_deviation_white, AllanCurve, AllanOptions};
use taraz_imu::sim::SensorNoise;
use taraz_imu::units::{ARCSEC, DEG};
use taraz_imu::SensorErrors;

fn white_rates(n: usize, dt: f64, white: f64, seed: u64) -> Vec<f64> {
    let mut g = SensorNoise::new(&SensorErrors::white_only(white), dt, seed, 0).unwrap();
    (0..n).map(|_| g.apply(&Vector3::zeros())[0]).collect()
}

/// Pulse counts of step `step` (rad) of a gyro reading `w0` plus white noise, dithered
/// by a pseudo-uniform offset per sample (the −1 slope's model, as in
/// `allan_quantization.rs`): the rate takes a few discrete values.
fn quantised(n: usize, dt: f64, w0: f64, white: f64, step: f64) -> Vec<f64> {
    let (mut theta, mut prev) = (0.0f64, 0.0f64);
    let unit = white_rates(n, 1.0, 1.0, 1005);
    white_rates(n, dt, white, 5)
        .into_iter()
        .zip(unit)
        .map(|(z, u)| {
            theta += (w0 + z) * dt;
            let c = (theta / step + (1000.0 * u).rem_euclid(1.0)).floor();
            let r = (c - prev) * step / dt;
            prev = c;
            r
        })
        .collect()
}

/// The readings the restricted curve promises, compared bit for bit (`==` on f64 and
/// `Option<f64>`: the same points summed the same way give the same bits).
fn same_white_reading(x: &[f64], dt: f64) -> (AllanCurve, AllanCurve) {
    let opts = AllanOptions::default();
    let tol = opts.slope_tolerance;
    let full = allan_deviation(x, dt, &opts).unwrap();
    let part = allan_deviation_white(x, dt, &opts).unwrap();
    let (f, p) = (full.noise_fit(tol), part.noise_fit(tol));
    assert_eq!(f.white, p.white, "white");
    assert_eq!(f.quantization, p.quantization, "quantisation");
    assert_eq!(f.white_ci_fraction, p.white_ci_fraction, "white δ");
    assert_eq!(
        full.oscillation_cutoff(tol),
        part.oscillation_cutoff(tol),
        "tone cutoff"
    );
    // a prefix of the full curve, every reliable point (m ≤ n/20) and one more
    let k = part.tau.len();
    assert_eq!(part.m[..], full.m[..k]);
    assert_eq!(part.adev[..], full.adev[..k]);
    let reliable = full.m.iter().filter(|&&m| m * 20 <= full.n).count();
    assert_eq!(k, (reliable + 1).min(full.m.len()));
    assert!(
        k < full.m.len(),
        "{k} of {} points: nothing saved",
        full.m.len()
    );
    (full, part)
}

#[test]
fn white_noise_reads_the_same() {
    let dt = 0.005;
    let x = white_rates(120_000, dt, 0.1 * DEG / 60.0, 1);
    let (full, _) = same_white_reading(&x, dt);
    let fit = full.noise_fit(AllanOptions::default().slope_tolerance);
    assert!(fit.white.is_some() && fit.quantization.is_none());
}

#[test]
fn quantised_output_reads_the_same() {
    let dt = 0.01;
    // 2″ pulses, 0.005 °/√h white: quantisation dominates τ below ≈ 22 s
    let x = quantised(
        200_000,
        dt,
        10.0 * DEG / 3600.0,
        0.005 * DEG / 60.0,
        2.0 * ARCSEC,
    );
    let (full, _) = same_white_reading(&x, dt);
    let fit = full.noise_fit(AllanOptions::default().slope_tolerance);
    assert!(
        fit.quantization.is_some(),
        "the quantised case is exercised"
    );
}

#[test]
fn vibrating_log_reads_the_same() {
    let dt = 0.005;
    let n = 120_000;
    // a 0.37 Hz tone of 0.05 °/s on 0.05 °/√h white noise: the tone's nulls shape the
    // curve at short τ (the cutoff case) — and a 7.3 Hz one of 0.2 °/s
    for (f_hz, a) in [(0.37, 0.05 * DEG), (7.3, 0.2 * DEG)] {
        let x: Vec<f64> = white_rates(n, dt, 0.05 * DEG / 60.0, 3)
            .into_iter()
            .enumerate()
            .map(|(k, w)| w + a * (std::f64::consts::TAU * f_hz * k as f64 * dt).sin())
            .collect();
        let (full, _) = same_white_reading(&x, dt);
        let tol = AllanOptions::default().slope_tolerance;
        assert!(
            full.oscillation_cutoff(tol).is_some(),
            "{f_hz} Hz: the tone case is exercised"
        );
    }
}

/// Short logs: the restricted curve may be the whole curve; it never has more points.
#[test]
fn short_logs_keep_every_point_they_need() {
    let opts = AllanOptions::default();
    for n in [5, 20, 21, 40, 41, 100, 1000] {
        let x = white_rates(n, 0.01, 1e-4, n as u64);
        let full = allan_deviation(&x, 0.01, &opts).unwrap();
        let part = allan_deviation_white(&x, 0.01, &opts).unwrap();
        assert!(part.m.len() <= full.m.len());
        assert_eq!(part.adev[..], full.adev[..part.m.len()], "n = {n}");
        let tol = opts.slope_tolerance;
        assert_eq!(
            full.noise_fit(tol).white,
            part.noise_fit(tol).white,
            "n = {n}"
        );
    }
}
