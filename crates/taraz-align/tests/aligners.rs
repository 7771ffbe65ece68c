//! Aligner behaviour on short simulated runs (numerics, input checks).

use nalgebra::Vector3;
use taraz_align::scenario::{Scenario, ScenarioMode};
use taraz_align::{align, align_log, AlignError, BiasCovModel, Method, MotionPolicy};
use taraz_imu::{ImuLog, ImuSample};

fn short(duration: f64) -> Scenario {
    let mut s = Scenario::paper();
    s.duration = duration;
    s
}

/// Propagating P over summed 100-sample (1 s) intervals instead of at every sample does not
/// cost accuracy: same data, estimates within 1 % of σ, σ within 0.1 %. (At rest F is
/// constant, so the only difference is how Q_d is summed: the exact series over 1 s against
/// 100 steps of 0.01 s, equal to O(Δ⁴) terms.)
#[test]
fn summed_interval_costs_no_accuracy() {
    let s = short(120.0);
    let mut fine = s.config(5);
    fine.cov_interval = 1;
    fine.nominal_interval = 1;
    let coarse = s.config(5);
    let a = align(s.stream(5).unwrap(), &fine, Method::Traditional).unwrap();
    let b = align(s.stream(5).unwrap(), &coarse, Method::Traditional).unwrap();
    let sa = a.bias_sigma();
    let sb = b.bias_sigma();
    for i in 0..3 {
        assert!((a.accel_bias[i] - b.accel_bias[i]).abs() < 0.01 * sa[i]);
        assert!((a.gyro_bias[i] - b.gyro_bias[i]).abs() < 0.01 * sa[3 + i]);
    }
    for i in 0..6 {
        assert!(
            (sa[i] / sb[i] - 1.0).abs() < 1e-3,
            "σ[{i}] {} vs {}",
            sa[i],
            sb[i]
        );
    }
    let p1 = align(s.stream(5).unwrap(), &fine, Method::Proposed).unwrap();
    let p2 = align(s.stream(5).unwrap(), &coarse, Method::Proposed).unwrap();
    let e1 = p1.attitude.error_against(&p2.attitude.attitude);
    assert!(
        e1.norm() < 0.05 * p2.attitude.cov.trace().sqrt(),
        "{:e}",
        e1.norm()
    );
}

/// Step 1's two covariance models agree: with n = 12 001 white samples the sample variance
/// has relative std √(2/n) ≈ 1.3 %, so 5 % is > 3σ.
#[test]
fn bias_covariance_models_agree() {
    let s = short(120.0);
    let mut cfg = s.config(2);
    let a = align(s.stream(2).unwrap(), &cfg, Method::Proposed).unwrap();
    cfg.bias_cov_model = BiasCovModel::WhiteNoise;
    let b = align(s.stream(2).unwrap(), &cfg, Method::Proposed).unwrap();
    let (sa, sb) = (a.bias_sigma(), b.bias_sigma());
    for i in 0..6 {
        assert!(
            (sa[i] / sb[i] - 1.0).abs() < 0.05,
            "σ[{i}]: sample {} white {}",
            sa[i],
            sb[i]
        );
    }
    assert_eq!(a.accel_bias, b.accel_bias);
}

/// The time history has one row per update and its σ shrinks like 1/√t (white noise,
/// known attitude): σ(T)/σ(T/4) ≈ 1/2.
#[test]
fn history_sigma_shrinks_like_inverse_sqrt_t() {
    let s = short(120.0);
    let mut cfg = s.config(3);
    cfg.record_history = true;
    for m in [Method::Traditional, Method::Proposed] {
        let r = align(s.stream(3).unwrap(), &cfg, m).unwrap();
        let h = r.history.as_ref().unwrap();
        assert_eq!(h.len(), r.diagnostics.updates);
        assert_eq!(h.len(), 120);
        let q = h[29].bias_sigma[2] / h[119].bias_sigma[2];
        assert!((q - 2.0).abs() < 0.1, "{m:?}: σ(30 s)/σ(120 s) = {q}");
    }
}

fn log(s: &Scenario) -> Vec<ImuSample> {
    s.stream(9).unwrap().collect()
}

fn imu_log(samples: Vec<ImuSample>) -> ImuLog {
    ImuLog::new(samples, 0.01).unwrap()
}

#[test]
fn non_finite_and_time_errors_are_typed() {
    let s = short(20.0);
    let cfg = s.config(9);
    let mut l = log(&s);
    l[500].accel[1] = f64::NAN;
    assert_eq!(
        align(l.iter(), &cfg, Method::Traditional).unwrap_err(),
        AlignError::NonFinite { index: Some(500) }
    );
    let mut l = log(&s);
    l[700].t = l[699].t;
    assert_eq!(
        align(l.iter(), &cfg, Method::Proposed).unwrap_err(),
        AlignError::NonMonotonicTime { index: 700 }
    );
    let l = log(&short(5.0));
    assert!(matches!(
        align(l.iter(), &cfg, Method::Proposed),
        Err(AlignError::TooShort { .. })
    ));
    let mut bad = cfg.clone();
    bad.update_interval = 150;
    assert!(matches!(
        align(log(&s).iter(), &bad, Method::Traditional),
        Err(AlignError::Config(_))
    ));
}

/// A 3-second yaw rotation in the middle of a log is refused, naming the interval; with
/// `TrimToQuiet` the longest quiet span is used.
#[test]
fn moving_input_is_refused_or_trimmed() {
    let mut s = short(60.0);
    s.mode = ScenarioMode::UnknownAttitude;
    let mut cfg = s.config(9);
    let mut l = log(&s);
    for r in l.iter_mut() {
        if r.t >= 40.0 && r.t < 43.0 {
            r.gyro += Vector3::new(0.0, 0.0, 0.05); // 3 °/s
        }
    }
    let l = imu_log(l);
    match align_log(&l, &cfg, Method::Proposed) {
        Err(AlignError::Moving { start, end }) => {
            assert!(
                (start - 40.0).abs() <= 1.0 && (end - 43.0).abs() <= 1.0,
                "{start}..{end}"
            );
        }
        other => panic!("expected Moving, got {other:?}"),
    }
    cfg.motion = MotionPolicy::TrimToQuiet;
    let r = align_log(&l, &cfg, Method::Proposed).unwrap();
    assert_eq!(r.diagnostics.input_static, Some(false));
    assert!(r.diagnostics.span_start < 1e-9, "quiet span starts at 0");
    assert!(
        (r.diagnostics.duration - 40.0).abs() <= 1.0,
        "used {} s",
        r.diagnostics.duration
    );
    // static input passes, flagged static
    let r = align_log(&imu_log(log(&s)), &cfg, Method::Traditional).unwrap();
    assert_eq!(r.diagnostics.input_static, Some(true));
}

/// Defect fix 1 (unknown attitude, proposed): the coarse heading absorbs the east gyro bias
/// (ε_D = b_gE/(Ω cos L)), which no static data can separate, so the reported heading σ must
/// be at least σ_bg,prior/(Ω cos L) (step 1 carries no information on b_gE, the posterior of
/// that nav component equals the isotropic prior; 1 % slack for rounding), and the actual
/// heading error (≈ 10° here: b_gE ≈ 2.3 °/h against Ω cos L ≈ 12.4 °/h) must lie within 3σ.
#[test]
fn unknown_heading_sigma_includes_east_gyro_bias() {
    let mut s = short(120.0);
    s.mode = ScenarioMode::UnknownAttitude;
    let cfg = s.config(4);
    let r = align(s.stream(4).unwrap(), &cfg, Method::Proposed).unwrap();
    let omega = cfg.earth.omega_ie * cfg.position.lat.cos();
    let floor = cfg.priors.gyro_bias / omega;
    let sigma_d = r.attitude.cov[(2, 2)].sqrt();
    assert!(sigma_d >= 0.99 * floor, "σ_D {sigma_d} < {floor}");
    let e = r.attitude.error_against(&s.truth());
    assert!(e[2].abs() > 0.05, "heading error {} should be large", e[2]);
    assert!(
        e[2].abs() < 3.0 * sigma_d,
        "{} vs 3σ {}",
        e[2],
        3.0 * sigma_d
    );
}

/// Defect fix 2 (unknown attitude, proposed): the reported bias covariance is a posterior,
/// never above the prior. Consumer-MEMS noise on a 60 s log gives step-1 noise-only σ of
/// ARW/√T ≈ 3 °/h on the observable gyro components, above the tight 1 °/h prior set here
/// (and VRW/√T above the 100 µg accel prior); the old combination reported those as is
/// (body σ > prior). Information-form fusion guarantees σ ≤ prior (1e-9 relative slack
/// for rounding).
#[test]
fn unknown_bias_sigma_never_exceeds_prior() {
    use taraz_imu::units::{DEG_PER_H, MICRO_G as UG};
    let mut s = short(60.0)
        .with_grade(taraz_imu::Grade::ConsumerMems)
        .unwrap();
    s.mode = ScenarioMode::UnknownAttitude;
    s.priors.gyro_bias = 1.0 * DEG_PER_H;
    s.priors.accel_bias = 100.0 * UG;
    let cfg = s.config(6);
    assert_eq!(cfg.priors.gyro_bias, 1.0 * DEG_PER_H);
    let r = align(s.stream(6).unwrap(), &cfg, Method::Proposed).unwrap();
    let sig = r.bias_sigma();
    let prior = [
        cfg.priors.accel_bias,
        cfg.priors.accel_bias,
        cfg.priors.accel_bias,
        cfg.priors.gyro_bias,
        cfg.priors.gyro_bias,
        cfg.priors.gyro_bias,
    ];
    for i in 0..6 {
        assert!(
            sig[i] <= prior[i] * (1.0 + 1e-9),
            "σ[{i}] {} > prior {}",
            sig[i],
            prior[i]
        );
    }
}

/// Defect fix 3 (known attitude, proposed): step 1 uses the reference, so the levelling
/// follows the reference and the final tilt error is the reference's constant error ν;
/// roll/pitch σ must therefore be ≈ σ_ref (0.01°) as for the traditional aligner, not the
/// levelling noise. Bounds 0.8..1.2 σ_ref: levelling cannot beat the reference it follows,
/// and it adds only noise-level σ (≪ σ_ref on tactical data).
#[test]
fn known_attitude_sigma_includes_reference_error() {
    use taraz_imu::units::DEG;
    let mut s = short(120.0);
    let sigma_ref = 0.01 * DEG;
    s.mode = ScenarioMode::KnownAttitude {
        sigma: sigma_ref,
        offset: Vector3::zeros(),
    };
    let cfg = s.config(8);
    let p = align(s.stream(8).unwrap(), &cfg, Method::Proposed).unwrap();
    let t = align(s.stream(8).unwrap(), &cfg, Method::Traditional).unwrap();
    for i in 0..2 {
        let sp = p.attitude.cov[(i, i)].sqrt();
        let st = t.attitude.cov[(i, i)].sqrt();
        eprintln!("axis {i}: proposed {sp:e} traditional {st:e} ref {sigma_ref:e}");
        assert!(
            sp > 0.8 * sigma_ref && sp < 1.2 * sigma_ref,
            "axis {i}: σ {sp:e}"
        );
    }
}
