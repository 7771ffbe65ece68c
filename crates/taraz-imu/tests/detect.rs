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
