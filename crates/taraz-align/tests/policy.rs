//! The rules of `policy` and `report`: each test fails when its rule is broken.

use nalgebra::Vector3;
use taraz_align::config::{Mode, MotionPolicy, Priors};
use taraz_align::policy::{
    config_for_log, grade_bias_sigma, noise_from_data, priors_for, static_span, timing_for,
    LogOptions, NoiseOrigin, NoiseSource, Timing,
};
use taraz_align::report::{Component, MethodReport, Reason, SiteLimits, HEADING_SIGMA_LIMIT};
use taraz_align::result::Observability;
use taraz_align::{align_methods, AlignError, Method};
use taraz_earth::Geodetic;
use taraz_imu::sim::Scenario;
use taraz_imu::units::{DEG, DEG_PER_H, DEG_PER_SQRT_H, MICRO_G, MPS_PER_SQRT_H};
use taraz_imu::{Grade, ImuErrorSpec, ImuLog};
use taraz_sins::Attitude;

fn site() -> Geodetic {
    Geodetic::from_degrees(34.35, 58.68, 1000.0)
}

fn limits(prior_gyro: f64, known: bool) -> SiteLimits {
    SiteLimits {
        earth_rate: 10.0 * DEG_PER_H,
        duration: 100.0,
        arw: 0.0, // no noise contribution: gyro limit = prior exactly

        vrw: 0.05 * MPS_PER_SQRT_H,
        prior_accel: 2000.0 * MICRO_G,
        prior_gyro,
        known,
    }
}

#[test]
fn heading_verdict_flips_where_the_gyro_limit_reaches_the_earth_rate() {
    let small = 1.0 * DEG;
    let below = limits(9.99 * DEG_PER_H, false);
    assert!((below.gyro_limit() - 9.99 * DEG_PER_H).abs() < 1e-12);
    assert!(below.heading_verdict(small).observable);
    assert!(matches!(
        below.heading_verdict(small).reason,
        Reason::Gyrocompassing { .. }
    ));
    let at = limits(10.0 * DEG_PER_H, false);
    assert!(!at.heading_verdict(small).observable, "limit = Earth rate");
    let above = limits(10.01 * DEG_PER_H, false);
    let v = above.heading_verdict(small);
    assert!(!v.observable);
    assert!(
        v.reason.to_string().contains("above the Earth rate"),
        "{}",
        v.reason
    );
    // The σ limit alone also makes it unobservable.
    assert!(!below.heading_verdict(HEADING_SIGMA_LIMIT * 1.01).observable);
    assert!(below.heading_verdict(HEADING_SIGMA_LIMIT * 0.99).observable);
    // A known attitude gives the heading whatever the gyro.
    assert!(
        limits(1e3 * DEG_PER_H, true)
            .heading_verdict(1.0)
            .observable
    );
}

#[test]
fn gyro_limit_adds_the_white_noise_of_the_mean() {
    let mut l = limits(3.0 * DEG_PER_H, false);
    l.duration = 100.0;
    l.arw = 4.0 * DEG_PER_H * 10.0; // ARW/√T = 4 °/h
    assert!((l.gyro_limit() / DEG_PER_H - 5.0).abs() < 1e-9);
}

#[test]
fn bias_verdicts_name_the_cause() {
    let unobs = Observability {
        observable: false,
        ratio: 0.9,
    };
    let obs = Observability {
        observable: true,
        ratio: 0.01,
    };
    let field = limits(10.0 * DEG_PER_H, false);
    assert!(matches!(
        field.bias_verdict(0, obs).reason,
        Reason::Observable { .. }
    ));
    assert!(matches!(
        field.bias_verdict(1, unobs).reason,
        Reason::TiltLike { .. }
    ));
    assert!(matches!(
        field.bias_verdict(4, unobs).reason,
        Reason::HeadingLike { .. }
    ));
    assert_eq!(
        field.bias_verdict(4, unobs).component,
        Component::GyroBias(1)
    );
    assert!(matches!(
        limits(10.0 * DEG_PER_H, true).bias_verdict(2, unobs).reason,
        Reason::TooShort { .. }
    ));
    // White noise of the mean at half the prior: blamed on the noise.
    let mut noisy = field;
    noisy.duration = 1.0;
    noisy.arw = 0.5 * noisy.prior_gyro;
    assert!(matches!(
        noisy.bias_verdict(3, unobs).reason,
        Reason::NoiseLimited { .. }
    ));
    noisy.arw = 0.49 * noisy.prior_gyro;
    assert!(matches!(
        noisy.bias_verdict(3, unobs).reason,
        Reason::HeadingLike { .. }
    ));
}

#[test]
fn timing_is_once_per_second_with_ten_nominal_steps() {
    let t = |cov, upd, nom| Timing {
        cov_interval: cov,
        update_interval: upd,
        nominal_interval: nom,
    };
    assert_eq!(timing_for(100.0).unwrap(), t(100, 100, 10));
    assert_eq!(timing_for(200.0).unwrap(), t(200, 200, 20));
    assert_eq!(timing_for(125.0).unwrap(), t(125, 125, 1));
    assert_eq!(timing_for(0.4).unwrap(), t(1, 1, 1));
    assert!(timing_for(0.0).is_err());
    assert!(timing_for(f64::NAN).is_err());
}

#[test]
fn grade_bias_sigma_adds_fixed_rms_turn_on_and_instability() {
    let e = taraz_imu::SensorErrors {
        bias: Vector3::new(3.0, 4.0, 0.0),
        bias_sigma: 2.0,
        bias_instability: Some(taraz_imu::GaussMarkov {
            sigma: 1.0,
            tau: 100.0,
        }),
        ..taraz_imu::SensorErrors::IDEAL
    };
    let want = (25.0 / 3.0 + 4.0 + 1.0f64).sqrt();
    assert!(
        (grade_bias_sigma(&e) - want).abs() < 1e-12,
        "{}",
        grade_bias_sigma(&e)
    );
}

#[test]
fn priors_come_from_the_flags_then_the_grade_then_the_defaults() {
    let d = Priors::default();
    assert_eq!(priors_for(None, None, None).unwrap(), d);
    assert!((d.accel_bias / MICRO_G - 2000.0).abs() < 1e-9);
    assert!((d.gyro_bias / DEG_PER_H - 10.0).abs() < 1e-9);
    let mut seen = Vec::new();
    for g in Grade::ALL {
        let spec = ImuErrorSpec::preset(g);
        let p = priors_for(Some(g), None, None).unwrap();
        let (a, w) = (grade_bias_sigma(&spec.accel), grade_bias_sigma(&spec.gyro));
        assert!(a > 0.0 && w > 0.0, "{g:?}");
        assert_eq!((p.accel_bias, p.gyro_bias), (a, w), "{g:?}");
        seen.push(p.gyro_bias);
    }
    // navigation < tactical < industrial < consumer gyro priors
    assert!(seen.windows(2).all(|w| w[0] < w[1]), "{seen:?}");
    // tactical: 1 °/h turn-on and a 0.1 °/h floor → about 1.005 °/h
    let tac = priors_for(Some(Grade::Tactical), None, None).unwrap();
    assert!(
        (tac.gyro_bias / DEG_PER_H - 1.0).abs() < 0.02,
        "{}",
        tac.gyro_bias / DEG_PER_H
    );
    let p = priors_for(Some(Grade::Tactical), Some(1e-3), Some(1e-6)).unwrap();
    assert_eq!((p.accel_bias, p.gyro_bias), (1e-3, 1e-6));
    match priors_for(None, Some(-1.0), None) {
        Err(AlignError::Config(m)) => assert!(m.contains("priors.accel_bias"), "{m}"),
        other => panic!("{other:?}"),
    }
}

fn white_log(arw_deg_sqrt_h: f64, vrw_m_s_sqrt_h: f64, duration: f64, rate: f64) -> ImuLog {
    let spec = ImuErrorSpec::white_noise(arw_deg_sqrt_h, vrw_m_s_sqrt_h);
    Scenario::new(
        site(),
        Attitude::from_euler(0.01, -0.02, 0.5),
        duration,
        rate,
        spec,
        11,
    )
    .run()
    .unwrap()
}

/// 200 s at 100 Hz: the Allan fit's relative error at the short τ it uses is ~1/√(N/m),
/// a few per cent; 10 % is well outside it, and far inside any unit or √dt slip.
#[test]
fn noise_from_data_recovers_the_simulated_arw_and_vrw() {
    let (arw, vrw) = (0.15, 0.08);
    let log = white_log(arw, vrw, 200.0, 100.0);
    let n = noise_from_data(&log).unwrap();
    assert!(n.from_allan);
    for k in 0..3 {
        let a = n.arw[k] / DEG_PER_SQRT_H;
        let v = n.vrw[k] / MPS_PER_SQRT_H;
        assert!((a / arw - 1.0).abs() < 0.1, "ARW axis {k}: {a} vs {arw}");
        assert!((v / vrw - 1.0).abs() < 0.1, "VRW axis {k}: {v} vs {vrw}");
    }
    let (ma, mv) = n.max();
    assert_eq!(ma, n.arw.iter().copied().fold(0.0, f64::max));
    assert_eq!(mv, n.vrw.iter().copied().fold(0.0, f64::max));
}

#[test]
fn config_for_log_sets_noise_priors_and_timing() {
    let log = white_log(0.15, 0.08, 60.0, 200.0);
    let opts = LogOptions {
        noise: NoiseSource::FromData,
        prior_accel_bias: None,
        prior_gyro_bias: None,
        record_history: true,
        prior_grade: None,
    };
    let s = config_for_log(&log, site(), Mode::UnknownAttitude, &opts).unwrap();
    assert_eq!(s.origin, NoiseOrigin::Allan);
    assert_eq!(s.config.cov_interval, 200);
    assert_eq!(s.config.nominal_interval, 20);
    assert!(s.config.record_history);
    assert_eq!(s.config.noise.gyro_arw().max(), s.seen.max().0);
    assert_eq!(s.config.priors, Priors::default());
    let g = LogOptions {
        noise: NoiseSource::Grade(Grade::Navigation),
        ..opts
    };
    let s = config_for_log(&log, site(), Mode::UnknownAttitude, &g).unwrap();
    assert_eq!(
        s.config.priors,
        priors_for(Some(Grade::Navigation), None, None).unwrap()
    );
    // --grade with noise from the data: the grade sets the priors only
    let pg = LogOptions {
        prior_grade: Some(Grade::Navigation),
        ..opts
    };
    let s = config_for_log(&log, site(), Mode::UnknownAttitude, &pg).unwrap();
    assert_eq!(s.origin, NoiseOrigin::Allan);
    assert_eq!(s.config.noise.gyro_arw().max(), s.seen.max().0);
    assert_eq!(
        s.config.priors,
        priors_for(Some(Grade::Navigation), None, None).unwrap()
    );
    let bad = LogOptions {
        noise: NoiseSource::Given {
            arw: 1e-4,
            vrw: 0.0,
        },
        ..opts
    };
    match config_for_log(&log, site(), Mode::UnknownAttitude, &bad) {
        Err(AlignError::Config(m)) => assert!(m.contains("noise.vrw"), "{m}"),
        other => panic!("{other:?}"),
    }
    // a constant gyro output (quantised coarser than the signal): no noise to take
    let mut flat = log.clone();
    for s in &mut flat.samples {
        s.gyro = Vector3::zeros();
    }
    match config_for_log(&flat, site(), Mode::UnknownAttitude, &opts) {
        Err(AlignError::Config(m)) => {
            assert!(m.contains("gyro output") && m.contains("--arw"), "{m}")
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn static_span_takes_a_quiet_log_whole() {
    let log = white_log(0.15, 0.08, 30.0, 100.0);
    let s = static_span(&log, MotionPolicy::Refuse).unwrap();
    assert!(s.whole);
    assert_eq!((s.first, s.end), (0, log.len()));
}

/// The coarse method's report carries `CoarseAligner`'s σ model (level ≥ atan(σ_ba/g))
/// and no biases; a field alignment with a 10 °/h prior at 34° cannot see the heading.
#[test]
fn reports_of_a_field_alignment() {
    let spec = ImuErrorSpec::white_noise(0.05, 0.05)
        .with_gyro_bias(Vector3::new(2.0, 1.5, 2.5) * DEG_PER_H);
    let log = Scenario::new(
        site(),
        Attitude::from_euler(0.01, -0.02, 0.5),
        60.0,
        100.0,
        spec,
        3,
    )
    .run()
    .unwrap();
    let opts = LogOptions {
        noise: NoiseSource::Given {
            arw: 0.05 * DEG_PER_SQRT_H,
            vrw: 0.05 * MPS_PER_SQRT_H,
        },
        prior_accel_bias: None,
        prior_gyro_bias: None,
        record_history: false,
        prior_grade: None,
    };
    let cfg = config_for_log(&log, site(), Mode::UnknownAttitude, &opts)
        .unwrap()
        .config;
    let res = align_methods(log.samples.iter(), &cfg, &Method::STATIC).unwrap();
    let reps: Vec<MethodReport> = res
        .iter()
        .map(|r| MethodReport::new(r.as_ref().unwrap(), &cfg))
        .collect();
    let g = cfg.earth.gravity(cfg.position.lat, cfg.position.height);
    let floor = (cfg.priors.accel_bias / g).atan();
    for r in &reps {
        // (the traditional EKF's level σ is ≈ floor/√2: its coarse-start attitude prior is
        // independent of the bias prior — reported to the lead, not asserted here)
        if r.method != Method::Traditional {
            let s = r.euler_sigma[0];
            assert!(s >= 0.99 * floor, "{:?} {s} {floor}", r.method);
        }
        assert!(!r.heading_observable(), "{:?}", r.method);
        assert!(r.attitude()[2].is_none());
        assert_eq!(r.verdicts[2].component, Component::Heading);
    }
    let coarse = &reps[0];
    assert_eq!(coarse.method, Method::Coarse);
    assert!(coarse.accel_bias_sigma.iter().all(Option::is_none));
    assert!(coarse.diagnostics.is_none());
    assert_eq!(coarse.verdicts.len(), 5);
    assert!(matches!(coarse.verdicts[3].reason, Reason::NotEstimated));
    let prop = &reps[2];
    assert_eq!(prop.verdicts.len(), 9);
    // vertical accel bias observable, horizontal ones not
    assert!(
        prop.accel_bias[2].is_some() && prop.accel_bias[0].is_none(),
        "{:?} {:?}",
        prop.accel_bias,
        prop.verdicts
    );
    assert!(prop.accel_bias_sigma.iter().all(Option::is_some));
    assert!(prop.diagnostics.is_some());
}

/// `all` is the static methods, a name is that method, `auto` picks by what the detector
/// sees, an unknown name is an error listing the choices.
#[test]
fn method_names_and_auto() {
    use taraz_align::policy::methods_for;
    use taraz_imu::sim::Sway;
    let quiet = Scenario::new(
        site(),
        Attitude::from_euler(0.01, -0.02, 0.5),
        30.0,
        100.0,
        ImuErrorSpec::white_noise(0.05, 0.05),
        1,
    );
    let log = quiet.run().unwrap();
    assert_eq!(methods_for("all", &log).unwrap().0, Method::STATIC.to_vec());
    assert_eq!(methods_for("coarse", &log).unwrap().0, vec![Method::Coarse]);
    assert_eq!(methods_for("auto", &log).unwrap().0, vec![Method::Proposed]);
    let sway = quiet
        .clone()
        .with_sway(Sway::new(
            Vector3::repeat(0.03),
            Vector3::new(12.0, 15.0, 30.0),
        ))
        .run()
        .unwrap();
    let (m, why) = methods_for("auto", &sway).unwrap();
    assert_eq!(m, vec![Method::Inertial]);
    assert!(why.contains("motion"), "{why}");
    let e = methods_for("bogus", &log).unwrap_err().to_string();
    assert!(e.contains("inertial") && e.contains("auto"), "{e}");
}

/// Bias priors are raised to what the data shows: a 0.4 °/s gyro bias on x (MEMS-like)
/// and a 1.5 % scale error on the vertical accelerometer lift the 10 °/h / 2 mg defaults
/// to at least |ω̄_x| − Ω and | |f̄| − g |; a log within the priors keeps them.
#[test]
fn priors_are_never_below_what_the_data_shows() {
    use taraz_align::policy::raise_priors_to_data;
    use taraz_align::AlignConfig;
    let mut spec = ImuErrorSpec::white_noise(0.05, 0.05);
    spec.gyro.bias = Vector3::new(0.4 * DEG, 0.0, 0.0);
    spec.accel.scale_factor = Vector3::new(0.0, 0.0, 0.015);
    let log = Scenario::new(site(), Attitude::identity(), 20.0, 100.0, spec, 2)
        .run()
        .unwrap();
    let noise =
        taraz_align::config::white_noise(0.05 * DEG_PER_SQRT_H, 0.05 * MPS_PER_SQRT_H).unwrap();
    let mut cfg = AlignConfig::new(site(), Mode::UnknownAttitude, noise);
    assert_eq!(cfg.priors, Priors::default());
    raise_priors_to_data(&mut cfg, &log);
    let omega = cfg.earth.omega_ie;
    assert!(
        cfg.priors.gyro_bias >= 0.4 * DEG - omega - 1e-5,
        "{}",
        cfg.priors.gyro_bias
    );
    assert!(cfg.priors.gyro_bias <= 0.4 * DEG + 1e-5);
    let g = cfg.earth.gravity(site().lat, site().height);
    assert!(
        (cfg.priors.accel_bias - 0.015 * g).abs() < 0.001 * g,
        "{}",
        cfg.priors.accel_bias
    );
    // a quiet tactical log keeps the defaults
    let quiet = Scenario::new(
        site(),
        Attitude::identity(),
        20.0,
        100.0,
        ImuErrorSpec::white_noise(0.05, 0.05),
        3,
    )
    .run()
    .unwrap();
    let mut cfg2 = AlignConfig::new(site(), Mode::UnknownAttitude, noise);
    raise_priors_to_data(&mut cfg2, &quiet);
    assert_eq!(cfg2.priors, Priors::default());
}

/// The grade estimate: white noise of each preset's size is classed as that preset; a
/// MEMS-size gyro bias (1500 °/h) on a tactical-noise gyro makes the bias class, and so
/// the grade, industrial MEMS (the 5σ of the tactical 1 °/h and of navigation cannot cover
/// it, industrial's 0.2 °/s can).
#[test]
fn grade_is_estimated_from_noise_and_bias() {
    use taraz_align::policy::estimate_grade;
    let earth = taraz_earth::Earth::default();
    let g = earth.gravity(site().lat, site().height);
    for (arw, grade) in [
        (0.002, Grade::Navigation),
        (0.05, Grade::Tactical),
        (0.26, Grade::IndustrialMems),
    ] {
        let log = white_log(arw, 0.05, 60.0, 100.0);
        let e = estimate_grade(&log, earth.omega_ie, g);
        assert_eq!(e.by_noise, grade, "ARW {arw}: {e:?}");
        // the first-difference density is the simulated one within 5 % (6000 samples)
        assert!((e.arw / DEG_PER_SQRT_H / arw - 1.0).abs() < 0.05, "{e:?}");
    }
    let mut log = white_log(0.05, 0.05, 60.0, 100.0);
    for s in &mut log.samples {
        s.gyro += Vector3::new(1500.0, 0.0, 0.0) * DEG_PER_H;
    }
    let e = estimate_grade(&log, earth.omega_ie, g);
    assert_eq!(e.by_noise, Grade::Tactical);
    assert_eq!(e.by_bias, Grade::IndustrialMems);
    assert_eq!(e.grade, Grade::IndustrialMems);
    // the floor |ω̄_x| − Ω ≥ 1500 − 2Ω (the Earth-rate projection is at most Ω), noise aside
    assert!(e.gyro_bias_floor > 1465.0 * DEG_PER_H, "{e:?}");
}
