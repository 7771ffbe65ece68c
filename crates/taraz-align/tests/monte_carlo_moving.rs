//! Monte Carlo of the moving-base methods for docs/aligners.md (`#[ignore]`d; re-run with
//! `cargo test --release -p taraz-align --test monte_carlo_moving -- --ignored --nocapture`).
//!
//! Every run draws its sensor biases from the filter's priors (turn-on bias σ = prior
//! σ, zero mean), so the attitude NEES is χ²(3) if the printed σ is honest; the check is
//! the mean NEES over the runs against the two-sided band of a mean of N χ²(3)
//! (`taraz_filter::nees_band`; the 95 % band printed, the test fails outside the 99.9 %
//! band). Heading errors are ε_D (rad → °) of the attitude at the last sample.

use nalgebra::Vector3;
use taraz_align::{align, AlignConfig, AlignResult, Method, Mode, Priors};
use taraz_earth::Geodetic;
use taraz_imu::sim::{PoseScenario, PoseSchedule, Scenario, Sway, TurnOn};
use taraz_imu::units::{DEG, DEG_PER_H, DEG_PER_SQRT_H, MICRO_G, MPS_PER_SQRT_H};
use taraz_imu::{ImuErrorSpec, ImuSample};
use taraz_scenario::white_noise;
use taraz_sins::Attitude;

/// Runs per method.
const RUNS: u64 = 50;

/// A spec with white noise and turn-on biases of σ `(accel, gyro)` (SI), zero mean.
fn spec(arw: f64, vrw: f64, accel_sigma: f64, gyro_sigma: f64) -> ImuErrorSpec {
    let mut s = ImuErrorSpec::white_noise(arw, vrw);
    s.accel.bias_sigma = accel_sigma;
    s.gyro.bias_sigma = gyro_sigma;
    s
}

fn config(site: Geodetic, arw: f64, vrw: f64, accel: f64, gyro: f64) -> AlignConfig {
    let noise = white_noise(arw * DEG_PER_SQRT_H, vrw * MPS_PER_SQRT_H).unwrap();
    let mut cfg = AlignConfig::new(site, Mode::UnknownAttitude, noise);
    cfg.priors = Priors {
        accel_bias: accel,
        gyro_bias: gyro,
        velocity: 0.01,
    };
    cfg
}

/// The moored ship: roll 3° (12 s), pitch 5° (15 s), yaw 2° (30 s), navigation
/// grade (ARW 0.001 °/√h, bias σ 0.01 °/h, 25 µg), lat 34°, `duration` s at 100 Hz.
fn moored_ship(seed: u64, duration: f64) -> (Vec<ImuSample>, Attitude, TurnOn, AlignConfig) {
    let site = Geodetic::from_degrees(34.0, 120.0, 10.0);
    let (ag, gg) = (25.0 * MICRO_G, 0.01 * DEG_PER_H);
    let s = Scenario::new(
        site,
        Attitude::from_euler_degrees(0.5, -1.0, 75.0),
        duration,
        100.0,
        spec(0.001, 0.0025, ag, gg),
        seed,
    )
    .with_sway(Sway::new(
        Vector3::new(3.0, 5.0, 2.0) * DEG,
        Vector3::new(12.0, 15.0, 30.0),
    ));
    let it = s.iter().unwrap();
    let turn_on = it.turn_on();
    let samples: Vec<ImuSample> = it.collect();
    let truth = s.truth(samples.last().unwrap().t).0;
    (samples, truth, turn_on, config(site, 0.001, 0.0025, ag, gg))
}

/// Static positions at `headings` (roll 0.5°, pitch −0.3°), `static_s` each, 20-s turns;
/// tactical grade (ARW 0.03 °/√h, bias σ 1 °/h, 100 µg), lat 45°, 100 Hz.
fn positions(
    seed: u64,
    headings: &[f64],
    static_s: f64,
) -> (Vec<ImuSample>, Attitude, TurnOn, AlignConfig) {
    let site = Geodetic::from_degrees(45.0, 10.0, 100.0);
    let (ag, gg) = (100.0 * MICRO_G, DEG_PER_H);
    let poses = headings
        .iter()
        .map(|h| Attitude::from_euler_degrees(0.5, -0.3, *h))
        .collect();
    let s = PoseScenario::new(
        site,
        PoseSchedule::new(poses, static_s, 20.0),
        100.0,
        spec(0.03, 0.05, ag, gg),
        seed,
    );
    let run = s.run().unwrap();
    let truth = s.attitude_at(run.log.samples.last().unwrap().t);
    (
        run.log.samples,
        truth,
        run.turn_on,
        config(site, 0.03, 0.05, ag, gg),
    )
}

/// Runs `method` on `RUNS` logs of `make`; prints one markdown row; fails if the mean
/// attitude NEES leaves the 99.9 % band.
fn monte_carlo(
    label: &str,
    method: Method,
    make: impl Fn(u64) -> (Vec<ImuSample>, Attitude, TurnOn, AlignConfig),
) {
    let mut errs = Vec::new();
    let (mut sig, mut nees, mut bias_nees, mut bias_dim) = (0.0, 0.0, 0.0, 0);
    for seed in 0..RUNS {
        let (samples, truth, turn_on, cfg) = make(1000 + seed);
        let r: AlignResult = align(samples.iter(), &cfg, method).unwrap();
        errs.push(r.attitude.error_against(&truth)[2] / DEG);
        sig += r.attitude.sigma()[2] / DEG;
        nees += r.attitude.nees(&truth, 1.0).unwrap().0;
        if method != Method::InertialCoarse {
            if let Some((b, d)) = r.bias_nees(&turn_on.accel_bias, &turn_on.gyro_bias) {
                bias_nees += b;
                bias_dim = d;
            }
        }
    }
    let n = RUNS as f64;
    let mean = errs.iter().sum::<f64>() / n;
    let sd = (errs.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    let rms = (errs.iter().map(|e| e * e).sum::<f64>() / n).sqrt();
    let max = errs.iter().fold(0.0f64, |a, e| a.max(e.abs()));
    let nees = nees / n;
    let b95 = taraz_filter::nees_band(3, RUNS as usize, 0.95).unwrap();
    let b999 = taraz_filter::nees_band(3, RUNS as usize, 0.999).unwrap();
    let bias = if bias_dim > 0 {
        let b = taraz_filter::nees_band(bias_dim, RUNS as usize, 0.95).unwrap();
        format!(
            "{:.2} ({bias_dim} dof, [{:.2}, {:.2}])",
            bias_nees / n,
            b.0,
            b.1
        )
    } else {
        "—".into()
    };
    println!(
        "| {label} | {RUNS} | {mean:+.4} | {sd:.4} | {rms:.4} | {max:.4} | {:.4} | {nees:.2} | [{:.2}, {:.2}] | {bias} |",
        sig / n,
        b95.0,
        b95.1
    );
    assert!(
        b999.0 < nees && nees < b999.1,
        "{label}: mean attitude NEES {nees} outside {b999:?}"
    );
}

#[test]
#[ignore]
fn moving_base_monte_carlo() {
    println!(
        "| method, scenario | runs | heading error mean (°) | sd (°) | RMS (°) | max abs (°) | \
         mean heading σ (°) | mean attitude NEES (3 dof) | 95 % band | mean bias NEES (95 % band) |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|");
    monte_carlo(
        "inertial-coarse, moored ship 600 s",
        Method::InertialCoarse,
        |s| moored_ship(s, 600.0),
    );
    monte_carlo("inertial, moored ship 600 s", Method::Inertial, |s| {
        moored_ship(s, 600.0)
    });
    monte_carlo(
        "two-position, 300 s + 20 s turn 180° + 300 s",
        Method::TwoPosition,
        |s| positions(s, &[30.0, 210.0], 300.0),
    );
    monte_carlo(
        "two-position, 4 × 120 s (0/90/180/270°, uses 0° and 270°)",
        Method::TwoPosition,
        |s| positions(s, &[0.0, 90.0, 180.0, 270.0], 120.0),
    );
    monte_carlo(
        "multi-position, 4 × 120 s (0/90/180/270°)",
        Method::MultiPosition,
        |s| positions(s, &[0.0, 90.0, 180.0, 270.0], 120.0),
    );
}
