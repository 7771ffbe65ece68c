//! Static detector on simulated sway / vibration bursts at known times.

use nalgebra::Vector3;
use taraz_earth::Geodetic;
use taraz_imu::detect::{detect_static, DetectorOptions, ThresholdSource};
use taraz_imu::sim::{Scenario, Sway, Vibration, Window};
use taraz_imu::spec::units::DEG;
use taraz_imu::ImuErrorSpec;
use taraz_sins::Attitude;

fn bursts() -> Vec<(f64, f64)> {
    vec![(50.0, 60.0), (120.0, 124.0), (200.0, 215.0), (250.0, 256.0)]
}

fn scenario(spec: ImuErrorSpec) -> Scenario {
    let b = bursts();
    let amp = Vector3::new(0.2, 0.15, 0.1) * DEG;
    let per = Vector3::new(2.0, 3.0, 2.5);
    let mut vib = Vibration::new(0.02, 0.002, 8.0, 30.0);
    vib.window = Some(Window {
        start: b[3].0,
        end: b[3].1,
    });
    Scenario::new(
        Geodetic::from_degrees(35.7, 51.4, 1200.0),
        Attitude::from_euler(0.01, -0.02, 1.0),
        300.0,
        100.0,
        spec,
        77,
    )
    .with_sway(Sway::burst(amp, per, b[0].0, b[0].1))
    .with_sway(Sway::burst(amp * 0.5, per, b[1].0, b[1].1))
    // A slow, small tilt: 0.05° over a 15 s burst (period 20 s) — the mean test's job.
    .with_sway(Sway::burst(
        Vector3::new(0.05, 0.05, 0.0) * DEG,
        Vector3::new(20.0, 20.0, 20.0),
        b[2].0,
        b[2].1,
    ))
    .with_vibration(vib)
}

fn check(report: &taraz_imu::detect::StaticReport, window: f64, ramp: f64) {
    for &(a, b) in &bursts() {
        assert!(
            report.disturbed.iter().any(|d| d.overlaps(a, b)),
            "burst [{a}, {b}) missed: {:?}",
            report.disturbed
        );
    }
    // No false alarm: every disturbed interval lies within a burst widened by one window
    // (a window is flagged if it merely touches the burst).
    for d in &report.disturbed {
        assert!(
            bursts()
                .iter()
                .any(|&(a, b)| d.start >= a - window - 1e-9 && d.stop <= b + window + 1e-9),
            "false alarm {d:?}"
        );
    }
    let q = report.longest_quiet.unwrap();
    // Quiet spans: [0,50), [60,120), [124,200), [215,250), [256,300): the longest is the
    // 76 s one, less up to a window at each end. It may run into the sin² ramp of the next
    // or previous burst only during a sin² ramp (`ramp` seconds: where the slow tilt is still below
    // the threshold, which depends on the noise level).
    assert!(
        q.start >= 124.0 - ramp && q.stop <= 200.0 + ramp && q.duration() > 76.0 - 2.0 * window,
        "{q:?}"
    );
}

#[test]
fn bursts_found_no_false_alarm_with_spec_thresholds() {
    // Tactical preset (white + Gauss–Markov + turn-on bias); thresholds from the spec at a
    // false-alarm probability of 1e-6 per window and statistic (≈ 600 windows × 4 → a
    // family-wise chance of ~0.24 % for this seed-fixed run).
    let spec = ImuErrorSpec::tactical();
    let log = scenario(spec.clone()).run().unwrap();
    let opts = DetectorOptions::from_spec(&spec, 1e-6);
    let report = detect_static(&log, &opts).unwrap();
    // Envelope < 10 % for the first 1.5 s of the 15 s burst.
    check(&report, opts.window, 1.6);
    assert!(!report.is_static());
}

#[test]
fn bursts_found_with_data_thresholds_on_mems() {
    let spec = ImuErrorSpec::industrial_mems();
    let log = scenario(spec).run().unwrap();
    let opts = DetectorOptions::default();
    assert!(matches!(opts.thresholds, ThresholdSource::Data { .. }));
    let report = detect_static(&log, &opts).unwrap();
    // MEMS: the data threshold on the window-mean accelerometer (~7e-3 m/s², set by the
    // Gauss–Markov bias drift of 0.1 mg and the margin) is reached by the 0.05° tilt
    // (8.6e-3 m/s² at full envelope) only where sin² > ~0.6: 4.3 s into the burst.
    check(&report, opts.window, 4.5);
    // Without the bursts the same detector calls the log static.
    let mut quiet = scenario(ImuErrorSpec::industrial_mems());
    quiet.sway.clear();
    quiet.vibration.clear();
    let report = detect_static(&quiet.run().unwrap(), &opts).unwrap();
    assert!(report.is_static(), "{:?}", report.disturbed);
    assert_eq!(report.longest_quiet.unwrap().end, 30_000);
}

#[test]
fn detector_rejects_bad_input() {
    let log = Scenario::new(
        Geodetic::from_degrees(0.0, 0.0, 0.0),
        Attitude::identity(),
        0.5,
        100.0,
        ImuErrorSpec::ideal(),
        0,
    )
    .run()
    .unwrap();
    assert!(detect_static(&log, &DetectorOptions::default()).is_err());
    let bad = DetectorOptions {
        window: -1.0,
        ..Default::default()
    };
    assert!(detect_static(&log, &bad).is_err());
}

/// A ring-laser-gyro-like log at rest: navigation white noise, output in whole 2-arcsec
/// pulses per sample with the remainder carried (the window means then step by one
/// quantum per window, far above the white noise). The thresholds come from the data,
/// its resolution included: the whole log is quiet.
#[test]
fn pulse_quantised_rlg_at_rest_is_quiet() {
    let spec = ImuErrorSpec::preset(taraz_imu::Grade::Navigation);
    let mut log = Scenario::new(
        Geodetic::from_degrees(34.246, 58.0, 380.0),
        Attitude::from_euler(0.0063, 0.016, 1.58),
        449.0,
        100.0,
        spec,
        13,
    )
    .run()
    .unwrap();
    let quantum = 2.0 / 3600.0 * DEG;
    let mut acc = Vector3::zeros();
    for s in &mut log.samples {
        acc += s.gyro * log.dt;
        let pulses = acc.map(|a: f64| (a / quantum).floor());
        acc -= pulses * quantum;
        s.gyro = pulses * quantum / log.dt;
    }
    let report = detect_static(&log, &DetectorOptions::default()).unwrap();
    let t = report.thresholds;
    let worst = |f: &dyn Fn(&taraz_imu::detect::WindowStat) -> f64| {
        report.windows.iter().map(f).fold(0.0, f64::max)
    };
    assert!(
        report.is_static(),
        "{} disturbed; thresholds {t:?}; worst gyro var {} mean {} accel var {} mean {}",
        report.disturbed.len(),
        worst(&|w| w.gyro_var),
        worst(&|w| w.gyro_mean),
        worst(&|w| w.accel_var),
        worst(&|w| w.accel_mean)
    );
}

fn tactical_site_log(yaw_deg: f64, duration: f64, seed: u64) -> Scenario {
    Scenario::new(
        Geodetic::from_degrees(34.246, 58.0, 380.0),
        Attitude::from_euler(0.0, 0.0, yaw_deg * DEG),
        duration,
        100.0,
        ImuErrorSpec::white_noise(0.05, 0.05),
        seed,
    )
}

/// Quiet spans split by sway bursts that return to the base attitude are joined (tilt and
/// gyro-integrated rotation across each gap within their noise thresholds); a 30° turn
/// about the vertical between two spans is not (only the rotation test sees it).
#[test]
fn quiet_spans_join_across_bursts_but_not_across_a_turn() {
    use taraz_imu::detect::{merge_quiet, MergeOptions};
    let amp = Vector3::new(1.0, 0.5, 0.8) * DEG;
    let per = Vector3::new(1.0, 1.3, 0.9);
    let log = tactical_site_log(30.0, 200.0, 21)
        .with_sway(Sway::burst(amp, per, 60.0, 64.0))
        .with_sway(Sway::burst(amp, per, 130.0, 133.0))
        .run()
        .unwrap();
    let report = detect_static(&log, &DetectorOptions::default()).unwrap();
    assert_eq!(report.quiet.len(), 3, "{:?}", report.disturbed);
    let groups = merge_quiet(&log, &report, &MergeOptions::default()).unwrap();
    assert_eq!(groups.len(), 1);
    assert_eq!(groups[0].spans.len(), 3);
    for j in &groups[0].joins {
        assert!(j.unchanged(), "{j:?}");
    }
    let joined = groups[0].joined_log(&log);
    assert_eq!(joined.len(), groups[0].samples());
    // re-stamped at the nominal interval
    let last = joined.samples[joined.len() - 1].t - joined.samples[0].t;
    assert!((last - (joined.len() - 1) as f64 * log.dt).abs() < 1e-9);

    // two spans, 5 s turning at 6 °/s about body z (down for a level body) between them
    let a = tactical_site_log(30.0, 100.0, 22).run().unwrap();
    let gap = tactical_site_log(30.0, 5.0, 23).run().unwrap();
    let b = tactical_site_log(60.0, 100.0, 24).run().unwrap();
    let mut samples = a.samples.clone();
    samples.extend(gap.samples.iter().map(|s| {
        let mut s = *s;
        s.gyro[2] += 6.0 * DEG;
        s
    }));
    samples.extend(b.samples.iter().copied());
    for (k, s) in samples.iter_mut().enumerate() {
        s.t = k as f64 * a.dt;
    }
    let moved = taraz_imu::ImuLog::new(samples, a.dt).unwrap();
    let report = detect_static(&moved, &DetectorOptions::default()).unwrap();
    let groups = merge_quiet(&moved, &report, &MergeOptions::default()).unwrap();
    assert_eq!(groups.len(), 2, "{groups:?}");
    let (x, y) = (groups[0].spans[0], groups[1].spans[0]);
    let (first, second) = if x.start < y.start { (x, y) } else { (y, x) };
    let c = taraz_imu::detect::attitude_change(&moved, &first, &second, 1e-6, 2.0).unwrap();
    // the turn is seen by the gyros, not by the tilt; the removed mean rate mixes the
    // Earth rate at both headings, ≤ Ω·5 s ≈ 0.021° over the gap, plus white noise
    assert!((c.rotation / DEG - 30.0).abs() < 0.03, "{c:?}");
    assert!(c.tilt <= c.tilt_threshold, "{c:?}");
}

/// The motion summary of a continuous sway: peak rate 2π·A/P on the swaying axis and the
/// period P (block averaging over 0.1 s and the noise change them by < 3 %).
#[test]
fn motion_summary_gives_the_sway_rate_and_period() {
    let log = tactical_site_log(0.0, 60.0, 25)
        .with_sway(Sway::new(
            Vector3::new(0.0, 3.0 * DEG, 0.0),
            Vector3::new(5.0, 5.0, 5.0),
        ))
        .run()
        .unwrap();
    let m = taraz_imu::detect::motion_summary(&log).unwrap();
    assert_eq!(m.axis, 1);
    let peak = 2.0 * std::f64::consts::PI * 3.0 * DEG / 5.0;
    assert!((m.rate_amplitude / peak - 1.0).abs() < 0.03, "{m:?}");
    assert!(
        (m.dominant_period.unwrap() / 5.0 - 1.0).abs() < 0.03,
        "{m:?}"
    );
}

/// The vibration test is block-additive: the summary detector (blocks of one hop, the
/// lag-1 statistic from each window's merged Σ|ω − ω̄|² and Σ|Δω|²) flags the same
/// windows with the same lag-1 autocorrelation (to rounding) on a log whose engine runs
/// from 20 to 40 s (0.02° at 13 Hz), and the burst is the one disturbed interval.
#[test]
fn vibration_test_is_the_same_on_the_stream_summary() {
    use taraz_imu::detect::{detect_static_summary, VIBRATION_CORRELATION};
    use taraz_imu::sim::Sway;
    let log = Scenario::new(
        Geodetic::from_degrees(48.1, 11.6, 520.0),
        Attitude::from_euler(0.02, -0.01, 3.5),
        60.0,
        200.0,
        ImuErrorSpec::preset(taraz_imu::Grade::Navigation),
        9,
    )
    .with_sway(Sway::burst(
        Vector3::repeat(0.02 * DEG),
        Vector3::repeat(1.0 / 13.0),
        20.0,
        40.0,
    ))
    .run()
    .unwrap();
    let opts = DetectorOptions::default();
    let mem = detect_static(&log, &opts).unwrap();
    let mut s = taraz_imu::streaming::StreamSummary::new(100).unwrap();
    for x in &log.samples {
        s.push(x);
    }
    let st = detect_static_summary(&s, log.dt, &opts).unwrap();
    assert_eq!(mem.vibration_limit, Some(VIBRATION_CORRELATION));
    assert_eq!(mem.windows.len(), st.windows.len());
    for (a, b) in mem.windows.iter().zip(&st.windows) {
        assert!((a.gyro_corr - b.gyro_corr).abs() < 1e-9, "{a:?} {b:?}");
        assert_eq!((a.vibrating, a.disturbed), (b.vibrating, b.disturbed));
    }
    assert!(mem.windows.iter().filter(|w| w.vibrating).count() > 20);
    assert_eq!(mem.disturbed.len(), 1, "{:?}", mem.disturbed);
    let d = mem.disturbed[0];
    assert!(d.start >= 19.0 && d.stop <= 41.0, "{d:?}");
    assert_eq!(mem.disturbed, st.disturbed);
}
