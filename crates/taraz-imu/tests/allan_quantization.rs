//! Allan fit on quantised, RLG-like data: white angle noise N plus angle quantisation
//! (pulse counts of step S, Q = S/√12, slope −1 at short τ). The joint Q + N fit must
//! recover N within its confidence interval where a white-only reading of the −1/2 slope
//! is inflated by the quantisation tail.

use nalgebra::Vector3;
use taraz_imu::allan::{allan_deviation, AllanOptions, NoiseFit};
use taraz_imu::sim::SensorNoise;
use taraz_imu::units::{ARCSEC, DEG};
use taraz_imu::SensorErrors;

/// White rate noise of density `white` (x-axis of the simulator's white generator).
fn white_rates(n: usize, dt: f64, white: f64, seed: u64) -> Vec<f64> {
    let mut g = SensorNoise::new(&SensorErrors::white_only(white), dt, seed, 0).unwrap();
    (0..n).map(|_| g.apply(&Vector3::zeros())[0]).collect()
}

/// Rate samples of a dithered pulse-counting gyro: θ(t) = ω₀ t + N·W(t), counts
/// ⌊θ/S + u⌋ with u uniform on [0, 1) per sample (the dither makes the quantisation
/// error independent from sample to sample, the −1 slope's model), rate = Δcounts·S/dt.
/// u is the fractional part of 1000·z for a standard normal z (uniform to ~1e-3).
fn rlg(n: usize, dt: f64, w0: f64, white: f64, step: f64, seed: u64) -> Vec<f64> {
    let mut theta = 0.0f64;
    let mut prev = 0.0f64;
    let unit = white_rates(n, 1.0, 1.0, seed + 1000);
    white_rates(n, dt, white, seed)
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

/// The white-only reading (geometric mean of σ√τ over the −1/2 ± tol reliable points):
/// what the fit did before it knew quantisation.
fn white_only(c: &taraz_imu::allan::AllanCurve, tol: f64) -> f64 {
    let s = c.slopes();
    let v: Vec<f64> = (0..c.tau.len())
        .filter(|&i| c.m[i] * 20 <= c.n && (s[i] + 0.5).abs() <= tol)
        .map(|i| (c.adev[i] * c.tau[i].sqrt()).ln())
        .collect();
    (v.iter().sum::<f64>() / v.len() as f64).exp()
}

#[test]
fn quantised_rlg_white_noise_recovered_within_ci() {
    let dt = 0.01;
    let n = 200_000; // 2000 s at 100 Hz: reliable τ (≥ 20 clusters) up to 100 s
    let white = 0.005 * DEG / 60.0; // 0.005 °/√h
                                    // pulse weight 2″; with the random offset u the angle error S(⌊x + u⌋ − x) has
                                    // variance S²·f(1 − f), f = frac(x), i.e. S²/6 on average: Q = S/√6 (S/√12 is the
                                    // undithered, uniform-error figure); crossover 3Q²/N² ≈ 22 s
    let step = 2.0 * ARCSEC;
    let q = step / 6f64.sqrt();
    let w0 = 10.0 * DEG / 3600.0; // a constant 10 °/h input (Earth rate-like)
    let opts = AllanOptions::default();
    for seed in [1u64, 2, 3] {
        let x = rlg(n, dt, w0, white, step, seed);
        let c = allan_deviation(&x, dt, &opts).unwrap();
        let fit: NoiseFit = c.noise_fit(opts.slope_tolerance);
        let n_hat = fit.white.expect("white region");
        let d = fit.white_ci_fraction.expect("white CI");
        // the CI is meaningful (a few % to 20 %) and the truth inside ±2δ (≈ 95 %)
        assert!(d > 0.0 && d < 0.2, "seed {seed}: δ {d}");
        assert!(
            (n_hat / white - 1.0).abs() <= 2.0 * d,
            "seed {seed}: N {n_hat:.4e} vs {white:.4e} (±2δ = {:.3})",
            2.0 * d
        );
        // Q within 10 %: the −1 region spans three decades of τ with thousands of clusters
        // per point (δ < 2 %); 10 % leaves room for the white term's share near 10 s
        let q_hat = fit.quantization.expect("quantisation region");
        assert!(
            (q_hat / q - 1.0).abs() < 0.10,
            "seed {seed}: Q {q_hat:.3e} vs {q:.3e}"
        );
        // the white-only reading is inflated beyond the 1σ CI, and the joint fit's error is
        // less than half of its (what the −1 region does to a white-only fit)
        let old = white_only(&c, opts.slope_tolerance);
        eprintln!(
            "seed {seed}: N/N₀ {:.3} (δ {d:.3}), white-only {:.3}",
            n_hat / white,
            old / white
        );
        assert!(
            old / white - 1.0 > d,
            "seed {seed}: white-only {:.3}",
            old / white
        );
        assert!(
            (n_hat / white - 1.0).abs() < 0.5 * (old / white - 1.0),
            "seed {seed}"
        );
    }
}

/// On pure white noise the joint fit reports no quantisation worth the name and the CI
/// holds N; the per-τ CI δ = 1/√(2(n/m − 1)) covers the true σ(τ) at ±2δ on ≥ 90 % of the
/// reliable points (conservative for the overlapping estimator, so ≥ 95 % expected).
#[test]
fn white_noise_ci_per_tau_covers_the_truth() {
    let dt = 0.01;
    let n = 100_000;
    let white = 0.05 * DEG / 60.0;
    let x = white_rates(n, dt, white, 9);
    let c = allan_deviation(&x, dt, &AllanOptions::default()).unwrap();
    let fit = c.noise_fit(0.12);
    let d = fit.white_ci_fraction.unwrap();
    assert!((fit.white.unwrap() / white - 1.0).abs() <= 2.0 * d);
    // a fitted Q, if any, contributes < 10 % of σ² at the shortest τ
    if let Some(q) = fit.quantization {
        let t = c.tau[0];
        assert!(3.0 * q * q / (t * t) < 0.1 * white * white / t, "Q {q}");
    }
    let ci = c.ci_fraction();
    let rel: Vec<usize> = (0..c.tau.len()).filter(|&i| c.m[i] * 20 <= c.n).collect();
    let inside = rel
        .iter()
        .filter(|&&i| (c.adev[i] / (white / c.tau[i].sqrt()) - 1.0).abs() <= 2.0 * ci[i])
        .count();
    assert!(inside * 10 >= rel.len() * 9, "{inside}/{}", rel.len());
    // δ itself: 1/√(2(n/m − 1)) at m = 1
    assert!((ci[0] - 1.0 / (2.0 * (n as f64 - 1.0)).sqrt()).abs() < 1e-15);
}
