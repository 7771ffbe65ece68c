//! Accuracy of the paper reproduction (the full-size figures are in
//! docs/paper-reproduction.md; these tests use fewer runs and χ²-derived tolerances).

use nalgebra::Vector3;
use rayon::prelude::*;
use taraz_filter::chi2_quantile;
use taraz_imu::units::{ARCSEC, DEG, MICRO_G as UG};
use taraz_imu::Grade;
use taraz_scenario::{method_stats, MethodStats, RunOutcome, Scenario, ScenarioMode};

fn runs(s: &Scenario, seeds: std::ops::Range<u64>) -> Vec<RunOutcome> {
    seeds.into_par_iter().map(|k| s.run(k).unwrap()).collect()
}

fn stats(outs: &[RunOutcome]) -> (MethodStats, MethodStats) {
    (
        method_stats(&outs.iter().map(|o| &o.traditional).collect::<Vec<_>>()),
        method_stats(&outs.iter().map(|o| &o.proposed).collect::<Vec<_>>()),
    )
}

/// Known attitude (the paper's set-up), tactical, 600 s, 40 runs.
///
/// * std: with N runs the sample variance of a Gaussian estimate follows
///   σ² χ²(N−1)/(N−1). The claim "std ≤ 1.15 × white-noise bound" is checked at N = 40
///   as std ≤ 1.15 × bound × √(χ²₀.₉₉₉(N−1)/(N−1)) (99.9 % per component), and the std
///   must not be below bound × √(χ²₀.₀₀₁(N−1)/(N−1)) (the bound is a lower limit).
/// * mean within 3 std/√N of the truth.
/// * mean NEES of the 6 biases inside the 95 % χ²(6N)/N band: the reported σ is honest.
#[test]
fn known_attitude_tactical_reaches_white_noise_bound() {
    let s = Scenario::paper();
    let n = 40;
    let outs = runs(&s, 1..n + 1);
    let (ba, bg) = s.bounds();
    let k = (n - 1) as f64;
    let hi = (chi2_quantile(0.999, k).unwrap() / k).sqrt();
    let lo = (chi2_quantile(0.001, k).unwrap() / k).sqrt();
    let (t, p) = stats(&outs);
    for (name, m) in [("traditional", &t), ("proposed", &p)] {
        for i in 0..3 {
            let sa = m.accel_bias.std[i];
            let sg = m.gyro_bias.std[i];
            assert!(
                sa <= 1.15 * ba * hi && sa >= ba * lo,
                "{name} accel {i}: std {} µg, bound {} µg",
                sa / UG,
                ba / UG
            );
            assert!(
                sg <= 1.15 * bg * hi && sg >= bg * lo,
                "{name} gyro {i}: std {sg:e}, bound {bg:e}"
            );
            let ea = (m.accel_bias.mean[i] - s.accel_bias[i]).abs();
            let eg = (m.gyro_bias.mean[i] - s.gyro_bias[i]).abs();
            assert!(
                ea < 3.0 * sa / (n as f64).sqrt(),
                "{name} accel {i} mean off by {} µg",
                ea / UG
            );
            assert!(
                eg < 3.0 * sg / (n as f64).sqrt(),
                "{name} gyro {i} mean off by {eg:e}"
            );
            // the reported σ agrees with the bound (white noise, T = 600 s) within 5 %
            assert!((m.mean_sigma[i] / ba - 1.0).abs() < 0.05, "{name} σ_a {i}");
            assert!(
                (m.mean_sigma[3 + i] / bg - 1.0).abs() < 0.05,
                "{name} σ_g {i}"
            );
        }
        assert!(
            (m.nees_dim - 6.0).abs() < 1e-12,
            "{name}: all six biases observable"
        );
        let (l, h) = m.nees_band;
        assert!(
            m.nees_mean > l && m.nees_mean < h,
            "{name} NEES {} outside [{l}, {h}]",
            m.nees_mean
        );
    }
}

/// Unknown attitude, navigation-grade noise: the attitude sits at the physical limits
/// ε_N = b_aE/g, ε_E = −b_aN/g (level) and ε_D = b_gE/(Ω cos L), i.e. yaw error
/// −b_gE/(Ω cos L); the unobservable components are flagged.
///
/// The biases are the paper's scaled by ¼: the limit formulas are first order, and with
/// the full 2.3 °/h east bias the heading error is ~10°, where the small-angle formula
/// itself is ~9 % off. With ¼ the formula error is < 1 % and the 10 % tolerance tests
/// the aligners, not the formula.
#[test]
fn unknown_attitude_sits_at_physical_limits() {
    let mut s = Scenario::paper().with_grade(Grade::Navigation).unwrap();
    s.mode = ScenarioMode::UnknownAttitude;
    s.accel_bias *= 0.25;
    s.gyro_bias *= 0.25;
    let c = s.truth_c_b_n();
    let truth = s.truth();
    let ba_n = c * s.accel_bias;
    let bg_n = c * s.gyro_bias;
    let lat = s.position.lat;
    let g = s.earth.gravity(lat, s.position.height);
    let om = s.earth.omega_ie;
    let pred = Vector3::new(ba_n[1] / g, -ba_n[0] / g, bg_n[1] / (om * lat.cos()));
    let out = s.run(3).unwrap();
    for (name, o) in [
        ("traditional", &out.traditional),
        ("proposed", &out.proposed),
    ] {
        let eps = o.result.attitude.error_against(&truth);
        // level: the tilt vector [ε_N, ε_E] against b_a,h/g (10 % of its magnitude; one
        // component alone can be small — here b_aE ≈ −12 µg — while second-order and
        // gyro-coupling terms of ~0.5″ remain)
        let lvl = Vector3::new(eps[0] - pred[0], eps[1] - pred[1], 0.0).norm();
        let lvl_pred = (pred[0].powi(2) + pred[1].powi(2)).sqrt();
        assert!(
            lvl < 0.1 * lvl_pred,
            "{name} level {:?}, predicted {:?}",
            eps.as_slice(),
            pred.as_slice()
        );
        // heading
        assert!(
            (eps[2] - pred[2]).abs() < 0.1 * pred[2].abs(),
            "{name} ε_D = {:e}, predicted {:e}",
            eps[2],
            pred[2]
        );
        // yaw error is −ε_D (ZYX, Ĉ = exp(−[ε×]) C)
        let yaw = o.euler_error[2];
        assert!(
            (yaw + pred[2]).abs() < 0.1 * pred[2].abs(),
            "{name} yaw error {yaw:e}"
        );
        let obs = &o.result.observability;
        // horizontal accel biases hide in the tilt (body x, y ≈ horizontal at 1°/−2°)
        assert!(
            !obs[0].observable && !obs[1].observable,
            "{name}: accel x/y must be flagged"
        );
        assert!(
            obs[2].observable,
            "{name}: accel z (vertical) is observable"
        );
        // yaw 30°: east has components 0.5 and 0.87 on body x and y
        assert!(
            !obs[3].observable && !obs[4].observable,
            "{name}: gyro x/y contain the east bias"
        );
        // flagged components keep most of their prior variance
        for i in [0usize, 1, 4] {
            assert!(
                obs[i].ratio > 0.4,
                "{name}: component {i} ratio {}",
                obs[i].ratio
            );
        }
        assert!(o.result.observable_bias()[0].is_none());
    }
}

/// A reference attitude wrong by 0.01° (about north) shifts the accelerometer biases of
/// both aligners by C_n^b (ν × g^n), |Δb| = g·0.01° ≈ 174 µg, when the filter is told the
/// reference is good to 0.01″.
#[test]
fn wrong_reference_shifts_accel_bias_by_g_dtheta() {
    let base = Scenario::paper();
    let nu = Vector3::new(0.01 * DEG, 0.0, 0.0);
    let mut off = base.clone();
    off.mode = ScenarioMode::KnownAttitude {
        sigma: 0.01 * ARCSEC,
        offset: nu,
    };
    let seed = 11;
    let a = base.run(seed).unwrap();
    let b = off.run(seed).unwrap();
    let c_n_b = base.truth_c_b_n().transpose();
    let g_n = base.earth.gravity_n(&base.position);
    let want = c_n_b * nu.cross(&g_n);
    let g = g_n[2];
    assert!((want.norm() - g * 0.01 * DEG).abs() < 1e-9);
    for (name, x, y) in [
        ("traditional", &a.traditional, &b.traditional),
        ("proposed", &a.proposed, &b.proposed),
    ] {
        let shift = y.result.accel_bias - x.result.accel_bias;
        // same noise in both runs: the shift is deterministic; 1 % covers the second-order
        // terms (ν² ≈ 3·10⁻⁸) and the gyro coupling through the filter.
        assert!(
            (shift - want).norm() < 0.01 * want.norm(),
            "{name}: shift {:?} µg, want {:?} µg",
            (shift / UG).as_slice(),
            (want / UG).as_slice()
        );
    }
}
