//! A stationary but vibrating log (issues 11 and 13): the detector's vibration test, the
//! static methods' refusal, `auto`'s choice, and the Allan white-noise reading on a
//! vibration. Logs from `taraz_imu::sim`; counter-cases: white noise, the ADIS16405
//! fixture (real MEMS, internally filtered), a pulse-quantised RLG-like log.

use std::path::Path;

use nalgebra::Vector3;
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};
use taraz_align::policy::{
    config_for_log, methods_for, noise_from_data, require_static, static_positions, LogOptions,
    NoiseSource,
};
use taraz_align::{align_log, AlignConfig, AlignError, Method, Mode};
use taraz_earth::Geodetic;
use taraz_imu::allan::{allan_deviation, AllanOptions};
use taraz_imu::detect::{
    detect_static, vibration_summary, DetectorOptions, StaticReport, VIBRATION_CORRELATION,
};
use taraz_imu::io::{read_csv_path, ReadOptions};
use taraz_imu::sim::{PoseScenario, PoseSchedule, Scenario, Sway, Vibration};
use taraz_imu::units::{DEG, DEG_PER_H, DEG_PER_SQRT_H, MICRO_G, MPS_PER_SQRT_H};
use taraz_imu::{Grade, ImuErrorSpec, ImuLog};
use taraz_sins::Attitude;

/// examples/scenarios/idling-vehicle.toml: navigation grade, 0.02° at 13 Hz and 0.01° at
/// 27 Hz about every axis (phases 0/120/240° and 30/150/270°), 0.02 m/s² RMS linear
/// vibration in 10–40 Hz, lat 48.1°, `seconds` at 200 Hz.
fn idling(seconds: f64, seed: u64) -> ImuLog {
    let mut spec = ImuErrorSpec::white_noise(0.001, 0.0025);
    spec.gyro.bias = Vector3::new(0.01, -0.01, 0.01) * taraz_imu::units::DEG_PER_H;
    spec.accel.bias = Vector3::new(25.0, -25.0, 25.0) * taraz_imu::units::MICRO_G;
    let phase = |a: [f64; 3]| Vector3::from(a) * DEG;
    let mut s13 = Sway::new(Vector3::repeat(0.02 * DEG), Vector3::repeat(1.0 / 13.0));
    s13.phase = phase([0.0, 120.0, 240.0]);
    let mut s27 = Sway::new(Vector3::repeat(0.01 * DEG), Vector3::repeat(1.0 / 27.0));
    s27.phase = phase([30.0, 150.0, 270.0]);
    Scenario::new(
        Geodetic::from_degrees(48.1, 11.6, 520.0),
        Attitude::from_euler_degrees(1.2, -0.8, 200.0),
        seconds,
        200.0,
        spec,
        seed,
    )
    .with_sway(s13)
    .with_sway(s27)
    .with_vibration(Vibration::new(0.02, 0.0, 10.0, 40.0))
    .run()
    .unwrap()
}

fn at_rest(grade: Grade, seconds: f64, rate: f64, seed: u64) -> ImuLog {
    Scenario::new(
        Geodetic::from_degrees(34.246, 58.0, 380.0),
        Attitude::from_euler_degrees(0.36, 0.92, 90.66),
        seconds,
        rate,
        ImuErrorSpec::preset(grade),
        seed,
    )
    .run()
    .unwrap()
}

/// The RLG-like log of crates/taraz-imu/tests/detect.rs: whole 2″ pulses per sample.
fn rlg_like() -> ImuLog {
    let mut log = at_rest(Grade::Navigation, 449.0, 100.0, 13);
    let quantum = 2.0 / 3600.0 * DEG;
    let mut acc = Vector3::zeros();
    for s in &mut log.samples {
        acc += s.gyro * log.dt;
        let pulses = acc.map(|a: f64| (a / quantum).floor());
        acc -= pulses * quantum;
        s.gyro = pulses * quantum / log.dt;
    }
    log
}

fn adis() -> ImuLog {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../taraz-imu/tests/data/adis16405-static-30s.csv");
    read_csv_path(&p, &ReadOptions::default()).unwrap()
}

fn report(log: &ImuLog) -> StaticReport {
    detect_static(log, &DetectorOptions::default()).unwrap()
}

fn max_corr(r: &StaticReport) -> f64 {
    r.windows
        .iter()
        .map(|w| w.gyro_corr)
        .fold(f64::NEG_INFINITY, f64::max)
}

/// Every window of the idling log vibrates; the pooled lag-1 autocorrelation is the
/// tones' power-weighted cos(2π f dt): rate amplitudes 2π f α equal on the three axes, so
/// ρ = Σ (2π f_i α_i)² cos(2π f_i dt) / Σ (2π f_i α_i)² = 0.785, plus the end term of
/// the successive-difference form, (y_0² + y_{n−1}²)/(2 Σ y²) ≈ 1/n = 0.005 on average
/// (white noise is 1000× below the tones' rate).
#[test]
fn idling_log_vibrates_in_every_window() {
    let log = idling(60.0, 22);
    let r = report(&log);
    let tones = [(13.0, 0.02), (27.0, 0.01)];
    let (num, den) = tones.iter().fold((0.0, 0.0), |(n, d), &(f, a)| {
        let p = (2.0 * std::f64::consts::PI * f * a).powi(2);
        (
            n + p * (2.0 * std::f64::consts::PI * f * log.dt).cos(),
            d + p,
        )
    });
    let expected = num / den + 1.0 / 200.0;
    assert!((expected - 0.790).abs() < 0.001, "{expected}");
    assert_eq!(r.vibration_limit, Some(VIBRATION_CORRELATION));
    for w in &r.windows {
        // the end term varies with the phase at the window's ends: ±1/n
        assert!((w.gyro_corr - expected).abs() < 0.005, "{w:?}");
        assert!(w.vibrating && w.disturbed, "{w:?}");
    }
    assert!(r.quiet.is_empty(), "{:?}", r.quiet);
    // the variance test alone calls it quiet (the median window is the vibration): the
    // vibration test is what refuses it
    assert!(r
        .windows
        .iter()
        .all(|w| w.gyro_var <= r.thresholds.gyro_var && w.accel_var <= r.thresholds.accel_var));
}

/// The tones on the gyros: 13 and 27 Hz, 0.02° and 0.01°. Frequency from the lobe's
/// power-weighted centre (bins of 200/512 Hz; the two tones 35 bins apart, so no
/// leakage): within 0.05 Hz. Amplitude from the lobe's power (±2 bins of a Hann window
/// hold > 99.9 % of a tone's power): within 3 %.
#[test]
fn vibration_summary_names_the_tones() {
    let v = vibration_summary(&idling(60.0, 22)).unwrap();
    assert_eq!(v.tones.len(), 2, "{v:?}");
    for (f, a) in [(13.0, 0.02), (27.0, 0.01)] {
        let t = v
            .tones
            .iter()
            .find(|t| (t.frequency - f).abs() < 0.05)
            .unwrap_or_else(|| panic!("no tone at {f} Hz: {v:?}"));
        assert!((t.angle_amplitude / DEG / a - 1.0).abs() < 0.03, "{t:?}");
        let rate = 2.0 * std::f64::consts::PI * f * a * DEG;
        assert!((t.rate_amplitude / rate - 1.0).abs() < 0.03, "{t:?}");
    }
}

/// Counter-cases that must stay quiet to the vibration test: white noise (ρ ≈ 0, σ ≈
/// 1/√(3n) = 0.058 per 1-s window at 100 Hz: the limit 0.5 is 8.7σ away), the ADIS16405
/// fixture (real MEMS through its internal filter: 0.14–0.30 per window), the
/// pulse-quantised RLG-like log (ρ < 0: quantisation error is differenced, blue), the
/// paper's scenario.
#[test]
fn counter_cases_do_not_vibrate() {
    let paper = taraz_scenario::Scenario::paper()
        .imu_scenario(3)
        .run()
        .unwrap();
    for (name, log, lo, hi) in [
        (
            "white, industrial MEMS",
            at_rest(Grade::IndustrialMems, 120.0, 100.0, 1),
            -0.1,
            0.1,
        ),
        (
            "white, navigation",
            at_rest(Grade::Navigation, 120.0, 100.0, 2),
            -0.1,
            0.1,
        ),
        ("ADIS16405 fixture", adis(), 0.1, 0.3),
        ("RLG-like", rlg_like(), -0.2, 0.05),
        ("paper scenario", paper, -0.1, 0.1),
    ] {
        let r = report(&log);
        let med = r.median_gyro_corr();
        eprintln!("{name}: median ρ {med:.3}, max {:.3}", max_corr(&r));
        assert!((lo..hi).contains(&med), "{name}: median ρ {med}");
        assert!(max_corr(&r) < 0.4, "{name}: max ρ {}", max_corr(&r));
        assert_eq!(r.vibrating_fraction(), 0.0, "{name}");
    }
    // the ADIS fixture keeps its two settling transients and nothing else
    let r = report(&adis());
    assert!(
        r.disturbed.iter().all(|d| d.stop <= 8.0 + 1e-9),
        "{:?}",
        r.disturbed
    );
}

/// Noise from the data stays available where no vibration hides it: the counter-cases
/// give no `unresolved` — the RLG-like log included, whose pulse pattern at a steady rate
/// is periodic and shapes its Allan curve like a tone (a quantised output keeps the
/// σ·√dt fallback instead).
#[test]
fn noise_from_data_is_resolved_without_vibration() {
    let site = Geodetic::from_degrees(34.246, 58.0, 380.0);
    let opts = LogOptions {
        noise: NoiseSource::FromData,
        prior_accel_bias: None,
        prior_gyro_bias: None,
        record_history: false,
        prior_grade: None,
    };
    for (name, log) in [
        ("RLG-like", rlg_like()),
        ("ADIS16405 fixture", adis()),
        ("white, tactical", at_rest(Grade::Tactical, 120.0, 100.0, 3)),
    ] {
        let n = noise_from_data(&log).unwrap();
        assert_eq!(n.unresolved, None, "{name}");
        config_for_log(&log, site, Mode::UnknownAttitude, &opts).unwrap();
    }
}

/// A vibration during part of the log (engine started at 100 s, stopped at 200 s) is a
/// disturbed interval of the one detector; the quiet spans around it remain.
#[test]
fn a_vibration_burst_is_a_disturbed_interval() {
    let mut spec = ImuErrorSpec::preset(Grade::Navigation);
    spec.gyro.bias = Vector3::zeros();
    let burst = Sway::burst(
        Vector3::repeat(0.02 * DEG),
        Vector3::repeat(1.0 / 13.0),
        100.0,
        200.0,
    );
    let log = Scenario::new(
        Geodetic::from_degrees(48.1, 11.6, 520.0),
        Attitude::from_euler_degrees(1.2, -0.8, 200.0),
        300.0,
        200.0,
        spec,
        5,
    )
    .with_sway(burst)
    .run()
    .unwrap();
    let r = report(&log);
    assert!(!r.disturbed.is_empty());
    for d in &r.disturbed {
        assert!(d.start >= 99.0 && d.stop <= 201.0, "{d:?}");
    }
    let quiet: f64 = r.quiet.iter().map(|q| q.duration()).sum();
    assert!(quiet > 190.0, "{quiet}");
    // the burst's windows are labelled vibration (a small mean offset against their
    // spread), so the description names the tone
    let d = taraz_align::policy::describe_motion(&log, &r);
    assert!(d.contains("vibrate at 13.0 Hz"), "{d}");
}

/// The static methods refuse the idling log naming what was seen (the tones as angles)
/// and `--method inertial`; `auto` picks the inertial method and says why.
#[test]
fn static_methods_refuse_and_auto_picks_inertial() {
    let log = idling(60.0, 22);
    let e = require_static(&log).unwrap_err();
    let msg = e.to_string();
    assert!(matches!(e, AlignError::MovingThroughout { .. }), "{msg}");
    for part in [
        "13.0 Hz ±0.0",
        "27.0 Hz ±0.0",
        "vibrate",
        "--method inertial",
    ] {
        assert!(msg.contains(part), "`{part}` missing: {msg}");
    }
    assert!(!msg.contains('\n'), "one line: {msg}");
    let cfg = AlignConfig::new(
        Geodetic::from_degrees(48.1, 11.6, 520.0),
        Mode::UnknownAttitude,
        taraz_scenario::white_noise(0.001 * DEG_PER_SQRT_H, 0.0025 * MPS_PER_SQRT_H).unwrap(),
    );
    for m in Method::STATIC {
        let r = align_log(&log, &cfg, m);
        assert!(
            matches!(r, Err(AlignError::Moving { .. })),
            "{}: {r:?}",
            m.name()
        );
    }
    let (methods, why) = methods_for("auto", &log).unwrap();
    assert_eq!(methods, vec![Method::Inertial], "{why}");
    assert!(why.contains("vibrate") && why.contains("13.0 Hz"), "{why}");
}

/// Allan on the idling log: the tones shape every gyro curve past its reliable range
/// (τ ≤ 15 s for 300 s), so no white noise is read (the old reading took 3.96 °/√h off
/// the tones' tail for a true 0.001); noise from the data says so and names the flags to
/// give, given noise still works.
#[test]
fn allan_does_not_read_a_vibration_as_white_noise() {
    let log = idling(300.0, 22);
    let o = AllanOptions::default();
    for k in 0..3 {
        let c = allan_deviation(&log.gyro_axis(k), log.dt, &o).unwrap();
        assert!(
            c.oscillation_cutoff(o.slope_tolerance).is_some(),
            "gyro {k}"
        );
        assert_eq!(c.noise_fit(o.slope_tolerance).white, None, "gyro {k}");
    }
    let n = noise_from_data(&log).unwrap();
    let u = n.unresolved.expect("unresolved");
    assert_eq!(u.gyro, [true; 3]);
    let site = Geodetic::from_degrees(48.1, 11.6, 520.0);
    let opts = |noise| LogOptions {
        noise,
        prior_accel_bias: None,
        prior_gyro_bias: None,
        record_history: false,
        prior_grade: None,
    };
    let e = config_for_log(
        &log,
        site,
        Mode::UnknownAttitude,
        &opts(NoiseSource::FromData),
    )
    .unwrap_err()
    .to_string();
    for part in [
        "cannot resolve the white noise",
        "gyro xyz",
        "--arw",
        "--vrw",
    ] {
        assert!(e.contains(part), "`{part}` missing: {e}");
    }
    let given = NoiseSource::Given {
        arw: 0.001 * DEG_PER_SQRT_H,
        vrw: 0.0025 * MPS_PER_SQRT_H,
    };
    config_for_log(&log, site, Mode::UnknownAttitude, &opts(given)).unwrap();
}

/// White noise under a strong tone: N = 0.15 °/√h, a 7.3 Hz tone of 0.1 °/s (its Allan
/// envelope A/(πf τ) crosses the white N/√τ at τ ≈ 3 s), 3000 s at 100 Hz. Read past the
/// tone's reach (σ·τ ≥ 3× the largest σ·τ before the last steep point, τ ≳ 27 s), N
/// comes out within 3× its stated relative σ; the tone's region (τ < 27 s) is not used.
#[test]
fn allan_reads_white_noise_past_a_tone() {
    let (dt, n): (f64, usize) = (0.01, 300_000);
    let big_n = 0.15 * DEG_PER_SQRT_H;
    let (f, a) = (7.3, 0.1 * DEG);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let white = Normal::new(0.0, big_n / dt.sqrt()).unwrap();
    let x: Vec<f64> = (0..n)
        .map(|k| {
            white.sample(&mut rng)
                + a * (2.0 * std::f64::consts::PI * f * k as f64 * dt + 0.3).cos()
        })
        .collect();
    let o = AllanOptions::default();
    let c = allan_deviation(&x, dt, &o).unwrap();
    assert!(c.oscillation_cutoff(o.slope_tolerance).is_some());
    let fit = c.noise_fit(o.slope_tolerance);
    let w = fit.white.expect("white noise past the tone");
    let d = fit.white_ci_fraction.unwrap();
    eprintln!("N {:.4} °/√h (true 0.15), δ {d:.3}", w / DEG_PER_SQRT_H);
    assert!(
        (w / big_n - 1.0).abs() < 3.0 * d,
        "N {} °/√h",
        w / DEG_PER_SQRT_H
    );
}

fn poses_log(headings_rolls: &[(f64, f64)], static_s: f64) -> ImuLog {
    let site = Geodetic::from_degrees(45.0, 7.0, 250.0);
    let poses = headings_rolls
        .iter()
        .map(|&(h, r)| Attitude::from_euler_degrees(0.8 + r, -0.5, h))
        .collect();
    let spec = ImuErrorSpec::white_noise(0.03, 0.03)
        .with_gyro_bias(Vector3::new(1.0, -1.0, 0.5) * DEG_PER_H)
        .with_accel_bias(Vector3::new(200.0, -150.0, 250.0) * MICRO_G);
    PoseScenario::new(
        site,
        PoseSchedule::new(poses, static_s, 20.0),
        100.0,
        spec,
        23,
    )
    .run()
    .unwrap()
    .log
}

/// A named pose list (heading, extra roll; degrees) and the method `auto` must pick.
type Case = (&'static str, Vec<(f64, f64)>, Method);

/// `auto` on position logs (examples/scenarios/two-position-turn.toml-like: tactical,
/// 45° N, a 20-s turn between statics): a half turn is two-position; quarter turns, or a
/// 90° turn between two positions, multi-position; a turn below 45° or about a horizontal
/// axis is no position change about the vertical (inertial); a log at rest, proposed.
/// The 30° turn lies below `MIN_POSITION_TURN` (45°); the 170° one within
/// `HALF_TURN_TOLERANCE` (20°) of a half turn, the 90° one outside it.
#[test]
fn auto_picks_position_methods_from_the_turns() {
    let cases: [Case; 6] = [
        (
            "half turn",
            vec![(30.0, 0.0), (210.0, 0.0)],
            Method::TwoPosition,
        ),
        (
            "170° turn",
            vec![(30.0, 0.0), (200.0, 0.0)],
            Method::TwoPosition,
        ),
        (
            "quarter turns",
            vec![(0.0, 0.0), (90.0, 0.0), (180.0, 0.0), (270.0, 0.0)],
            Method::MultiPosition,
        ),
        (
            "90° turn",
            vec![(30.0, 0.0), (120.0, 0.0)],
            Method::MultiPosition,
        ),
        ("30° turn", vec![(30.0, 0.0), (60.0, 0.0)], Method::Inertial),
        (
            "roll 90°",
            vec![(30.0, 0.0), (30.0, 90.0)],
            Method::Inertial,
        ),
    ];
    for (name, poses, want) in cases {
        let log = poses_log(&poses, 60.0);
        let (m, why) = methods_for("auto", &log).unwrap();
        eprintln!("{name}: {why}");
        assert_eq!(m, vec![want], "{name}: {why}");
        if want != Method::Inertial {
            let plan = static_positions(&log, &report(&log)).unwrap().unwrap();
            assert_eq!(plan.spans.len(), poses.len(), "{name}");
            for (t, p) in plan.turns.iter().zip(poses.windows(2)) {
                // the turn about the vertical: the heading change mod 360 (±1°: the
                // tilt of 0.8° makes body-up and the vertical differ slightly)
                let dh = (p[1].0 - p[0].0 + 180.0).rem_euclid(360.0) - 180.0;
                let off = (t / DEG - dh + 180.0).rem_euclid(360.0) - 180.0;
                assert!(off.abs() < 1.0, "{name}: {} vs {dh}", t / DEG);
            }
            assert!(why.contains(want.name()), "{why}");
        } else {
            // a turn is smooth motion: it moves the window means, it is no vibration
            assert!(why.contains("swing") && !why.contains("vibrate"), "{why}");
        }
    }
    let rest = at_rest(Grade::Tactical, 120.0, 100.0, 4);
    assert_eq!(
        methods_for("auto", &rest).unwrap().0,
        vec![Method::Proposed]
    );
}

/// White noise shows no tone: over 40 seeds (60,000 samples each) no reliable Allan point
/// is significantly steeper than −1 and N is read on every one (the false alarm that
/// would leave a white log without a white reading).
#[test]
fn white_noise_shows_no_tone() {
    let o = AllanOptions::default();
    let white = Normal::new(0.0, 1.0).unwrap();
    for seed in 0..40 {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let x: Vec<f64> = (0..60_000).map(|_| white.sample(&mut rng)).collect();
        let c = allan_deviation(&x, 0.01, &o).unwrap();
        assert_eq!(c.oscillation_cutoff(o.slope_tolerance), None, "seed {seed}");
        let w = c.noise_fit(o.slope_tolerance).white.unwrap();
        // N = σ·√dt = 0.1; the −1/2 points' mean δ is a few %
        assert!((w / 0.1 - 1.0).abs() < 0.1, "seed {seed}: {w}");
    }
}
