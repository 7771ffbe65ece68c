//! The static detector and the at-rest checks on a one-pass `StreamSummary` give the
//! in-memory results (the bounded-memory path of `align` on files, issue 12).

use nalgebra::Vector3;
use taraz_imu::detect::{detect_static, detect_static_summary, DetectorOptions, StaticReport};
use taraz_imu::streaming::StreamSummary;
use taraz_imu::validate::{check_static, check_static_summary};
use taraz_imu::{DataForm, ImuLog, ImuSample, StaticChecks};

/// A 200 Hz log: quiet, a 4-s sway, quiet, a 2-s knock, quiet; `n` not a whole number of
/// hops so that the detector's last window is the unaligned tail. Noise is a
/// deterministic pseudo-random sequence; `quantum > 0` rounds every channel to it.
fn log(n: usize, quantum: f64) -> ImuLog {
    let dt = 0.005;
    let mut state = 0x2545_f491_4f6c_dd1d_u64;
    let mut noise = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    let q = |x: f64| {
        if quantum > 0.0 {
            (x / quantum).round() * quantum
        } else {
            x
        }
    };
    let samples = (0..n)
        .map(|k| {
            let t = k as f64 * dt;
            let sway = if (20.0..24.0).contains(&t) {
                0.05 * (t * 6.0).sin()
            } else {
                0.0
            };
            let knock = if (40.0..42.0).contains(&t) { 0.5 } else { 0.0 };
            let g = Vector3::new(
                q(7e-5 + sway + 2e-4 * noise()),
                q(-3e-5 + 2e-4 * noise()),
                q(5e-5 + 2e-4 * noise()),
            );
            let a = Vector3::new(
                q(0.02 + knock + 3e-3 * noise()),
                q(-0.01 + sway + 3e-3 * noise()),
                q(-9.80 + 3e-3 * noise()),
            );
            ImuSample::new(t, g, a)
        })
        .collect();
    ImuLog::new(samples, dt).unwrap()
}

fn summary(log: &ImuLog, block: usize) -> StreamSummary {
    let mut s = StreamSummary::new(block).unwrap();
    for x in &log.samples {
        s.push(x);
    }
    s
}

/// Welford/pairwise merging against the detector's two-pass sums: both backward stable,
/// so relative differences are a few ulps × the window length (200) — 1e-9 is ample.
fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * a.abs().max(b.abs()) + 1e-300
}

fn assert_same(mem: &StaticReport, st: &StaticReport) {
    // intervals: exact (indices and the sample times at their bounds)
    assert_eq!(mem.disturbed, st.disturbed);
    assert_eq!(mem.quiet, st.quiet);
    assert_eq!(mem.longest_quiet, st.longest_quiet);
    let (a, b) = (&mem.thresholds, &st.thresholds);
    for (x, y) in [
        (a.gyro_var, b.gyro_var),
        (a.accel_var, b.accel_var),
        (a.gyro_mean, b.gyro_mean),
        (a.accel_mean, b.accel_mean),
    ] {
        assert!(close(x, y), "threshold {x} vs {y}");
    }
    assert_eq!(mem.windows.len(), st.windows.len());
    for (w, v) in mem.windows.iter().zip(&st.windows) {
        assert_eq!((w.first, w.end, w.disturbed), (v.first, v.end, v.disturbed));
        assert!(close(w.gyro_var, v.gyro_var) && close(w.accel_var, v.accel_var));
        assert!(close(w.gyro_mean, v.gyro_mean) && close(w.accel_mean, v.accel_mean));
    }
}

#[test]
fn summary_detector_equals_the_in_memory_detector() {
    let opts = DetectorOptions::default();
    // 60.37 s: 12,074 samples, not a multiple of the 100-sample hop
    let l = log(12_074, 0.0);
    let mem = detect_static(&l, &opts).unwrap();
    assert!(
        mem.disturbed.len() >= 2,
        "the sway and the knock: {:?}",
        mem.disturbed
    );
    let st = detect_static_summary(&summary(&l, 100), l.dt, &opts).unwrap();
    assert_same(&mem, &st);
    assert_eq!(
        st.windows.last().map(|w| w.end),
        Some(l.len()),
        "the unaligned last window"
    );
    // every quiet and disturbed interval's statistics from the summary (block bounds,
    // the unaligned tail): the means of the samples to rounding
    let s = summary(&l, 100);
    for q in st.quiet.iter().chain(&st.disturbed) {
        let b = s
            .span_stats(q.first, q.end)
            .expect("interval bounds are held");
        let k = (q.end - q.first) as f64;
        let want = l.samples[q.first..q.end]
            .iter()
            .map(|x| x.gyro)
            .sum::<Vector3<f64>>()
            / k;
        assert_eq!((b.first, b.n), (q.first, q.end - q.first));
        assert!((b.mean_gyro - want).norm() <= 1e-12 * want.norm(), "{q:?}");
    }
    assert!(s.span_stats(5, 300).is_none(), "a start off the block grid");
    assert!(s.span_stats(300, 300).is_none());
    // a whole number of hops: no tail window
    let l = log(12_000, 0.0);
    let mem = detect_static(&l, &opts).unwrap();
    assert_same(
        &mem,
        &detect_static_summary(&summary(&l, 100), l.dt, &opts).unwrap(),
    );
}

#[test]
fn summary_detector_sees_the_output_resolution() {
    // quantised output: the thresholds carry the resolution floor
    let l = log(8_051, 1e-4);
    let s = summary(&l, 100);
    assert_eq!(s.resolution(true), taraz_imu::detect::resolution(&l, true));
    assert_eq!(
        s.resolution(false),
        taraz_imu::detect::resolution(&l, false)
    );
    assert!(s.resolution(true).x > 0.0, "{}", s.resolution(true));
    let opts = DetectorOptions::default();
    assert_same(
        &detect_static(&l, &opts).unwrap(),
        &detect_static_summary(&s, l.dt, &opts).unwrap(),
    );
    // a ramp of whole steps that never repeats a value is not quantised output (fewer
    // than one step in 20 is zero)
    let ramp: Vec<ImuSample> = (0..500)
        .map(|k| {
            let v = Vector3::repeat(k as f64 * 1e-3);
            ImuSample::new(k as f64 * 0.005, v, v)
        })
        .collect();
    let ramp = ImuLog::new(ramp, 0.005).unwrap();
    assert_eq!(taraz_imu::detect::resolution(&ramp, true), Vector3::zeros());
    assert_eq!(summary(&ramp, 100).resolution(true), Vector3::zeros());
    // continuous output: no resolution
    assert_eq!(
        summary(&log(2_000, 0.0), 100).resolution(false),
        Vector3::zeros()
    );
}

#[test]
fn summary_detector_refuses_blocks_that_are_not_the_hop() {
    let l = log(2_000, 0.0);
    let opts = DetectorOptions::default();
    let e = detect_static_summary(&summary(&l, 50), l.dt, &opts).unwrap_err();
    assert!(e.to_string().contains("block_len"), "{e}");
    // 125 Hz: window 125 samples, hop 63: not two hops
    let e = detect_static_summary(&summary(&l, 63), 0.008, &opts).unwrap_err();
    assert!(e.to_string().contains("block_len"), "{e}");
    let short = log(150, 0.0);
    assert!(detect_static_summary(&summary(&short, 100), 0.005, &opts).is_err());
}

#[test]
fn summary_at_rest_checks_equal_the_in_memory_ones() {
    let checks = StaticChecks::default();
    let l = log(4_000, 0.0);
    let s = summary(&l, 100);
    assert!(check_static(&l, &checks).is_ok());
    assert!(check_static_summary(&s, l.dt, DataForm::Rate, &checks).is_ok());
    // accelerometer in g read as m/s²: both refuse, with the same hint
    let mut g = l.clone();
    for x in &mut g.samples {
        x.accel /= 9.80665;
    }
    let mem = check_static(&g, &checks).unwrap_err().to_string();
    let st = check_static_summary(&summary(&g, 100), g.dt, DataForm::Rate, &checks)
        .unwrap_err()
        .to_string();
    assert!(mem.contains("in g"), "{mem}");
    assert_eq!(mem, st);
    assert!(check_static_summary(
        &StreamSummary::new(10).unwrap(),
        0.005,
        DataForm::Rate,
        &checks
    )
    .is_err());
}
