//! The aligners' answers against the truth on short simulated runs: what each piece of the
//! composition must get right (bias means and compensation, mechanisation, measurements,
//! injection). Each check is a χ² statement with its quantile, so a sign flip anywhere in
//! the chain (bias compensation, C_n^b g^n of eq. 23, an injection sign) fails it by
//! orders of magnitude while an honest run fails it with probability ≈ 1e-4 per check.

use taraz_align::{align_both, AlignResult};
use taraz_filter::chi2_quantile;
use taraz_scenario::{Scenario, ScenarioMode};

fn short(duration: f64, mode: ScenarioMode) -> Scenario {
    let mut s = Scenario::paper();
    s.duration = duration;
    s.mode = mode;
    s
}

/// Upper bound of the mean NIS over `updates` updates of `dof` components: the 1 − 1e-4
/// quantile of χ²(dof·updates)/updates. Only the upper side is a test: the position fix
/// and the reference attitude are exact in the simulation (their stated noise, 0.1 m and
/// 0.01″, is not realised), so their NIS share sits below χ² by construction.
fn nis_upper(dof: usize, updates: usize) -> f64 {
    let k = (dof * updates) as f64;
    chi2_quantile(1.0 - 1e-4, k).unwrap() / updates as f64
}

fn check(name: &str, r: &AlignResult, s: &Scenario) {
    let d = &r.diagnostics;
    let hi = nis_upper(d.nis_dof, d.updates);
    assert!(
        d.nis_mean < hi,
        "{name}: mean NIS {} above {hi} ({} dof)",
        d.nis_mean,
        d.nis_dof
    );
    let (nees, dim) = r
        .bias_nees(&s.accel_bias, &s.gyro_bias)
        .expect("observable biases");
    let q = chi2_quantile(1.0 - 1e-4, dim as f64).unwrap();
    assert!(nees < q, "{name}: bias NEES {nees} ≥ {q} ({dim} dof)");
    let (nees, dim) = r
        .attitude
        .nees(&s.truth(), std::f64::consts::FRAC_PI_2)
        .expect("attitude NEES");
    let q = chi2_quantile(1.0 - 1e-4, dim as f64).unwrap();
    assert!(nees < q, "{name}: attitude NEES {nees} ≥ {q} ({dim} dof)");
}

/// Known attitude (the paper's calibration set-up), tactical grade, 60 s, three seeds.
#[test]
fn known_attitude_runs_are_consistent() {
    let s = short(
        60.0,
        ScenarioMode::KnownAttitude {
            sigma: 1e-5,
            offset: nalgebra::Vector3::zeros(),
        },
    );
    for seed in [1, 2, 3] {
        let (t, p) = align_both(s.stream(seed).unwrap(), &s.config(seed)).unwrap();
        check("traditional", &t, &s);
        check("proposed", &p, &s);
    }
}

/// Unknown attitude, tactical grade: the observable bias components and the attitude
/// (heading included: its σ carries the east gyro bias prior) cover the truth.
#[test]
fn unknown_attitude_runs_are_consistent() {
    let s = short(120.0, ScenarioMode::UnknownAttitude);
    for seed in [4, 5] {
        let (t, p) = align_both(s.stream(seed).unwrap(), &s.config(seed)).unwrap();
        for (name, r) in [("traditional", &t), ("proposed", &p)] {
            let (nees, dim) = r
                .bias_nees(&s.accel_bias, &s.gyro_bias)
                .expect("observable");
            let q = chi2_quantile(1.0 - 1e-4, dim as f64).unwrap();
            assert!(nees < q, "{name}: bias NEES {nees} ≥ {q} ({dim} dof)");
            let (nees, dim) = r.attitude.nees(&s.truth(), 1.0).expect("attitude");
            let q = chi2_quantile(1.0 - 1e-4, dim as f64).unwrap();
            assert!(nees < q, "{name}: attitude NEES {nees} ≥ {q} ({dim} dof)");
        }
    }
}
