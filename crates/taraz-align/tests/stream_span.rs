//! The span choice and the configuration from a one-pass `StreamSummary` (plus a pass
//! over the gaps) equal the in-memory `choose_span` / `windows_group` / `require_static`
//! / `config_for_log` (the streamed `taraz align FILE`, issue 12).

use nalgebra::Vector3;
use taraz_align::config::Mode;
use taraz_align::policy::{
    choose_span, choose_span_summary, config_for_log, config_for_summary, plan_span_summary,
    require_static, require_static_summary, windows_group, windows_group_summary, GapRotation,
    LogOptions, NoisePrefix, NoiseSource, SpanOptions, SpanStats, NOISE_PREFIX_SAMPLES,
};
use taraz_align::AlignError;
use taraz_earth::Geodetic;
use taraz_imu::detect::{AttitudeChange, Interval};
use taraz_imu::streaming::{BlockStats, StreamSummary};
use taraz_imu::{ImuLog, ImuSample};

const DT: f64 = 0.005;

/// 200 Hz, 77 s: quiet 0..15 s; an accelerometer knock 15..17 s (attitude unchanged:
/// joined); quiet 17..32 s; a 0.05 rad/s yaw turn 32..34 s (0.1 rad: not joined); quiet
/// 34..49 s; 13 s of knocks 49..62 s (a gap longer than 10 s: never joined); quiet
/// 62..77 s.
fn log() -> ImuLog {
    let mut state = 0x2545_f491_4f6c_dd1d_u64;
    let mut noise = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    let samples = (0..15_400)
        .map(|k| {
            let knock = if (3000..3400).contains(&k) || (9800..12_400).contains(&k) {
                0.5 * ((k as f64) * 0.3).sin()
            } else {
                0.0
            };
            let turn = if (6400..6800).contains(&k) { 0.05 } else { 0.0 };
            let g = Vector3::new(
                3e-5 + 2e-4 * noise(),
                -2e-5 + 2e-4 * noise(),
                4e-5 + turn + 2e-4 * noise(),
            );
            let a = Vector3::new(
                0.17 + knock + 3e-3 * noise(),
                -0.34 + 3e-3 * noise(),
                -9.79 + 3e-3 * noise(),
            );
            ImuSample::new(k as f64 * DT, g, a)
        })
        .collect();
    ImuLog::new(samples, DT).unwrap()
}

fn summary(samples: &[ImuSample]) -> StreamSummary {
    let mut s = StreamSummary::new(100).unwrap();
    for x in samples {
        s.push(x);
    }
    s
}

/// Thresholds and statistics from Welford/Chan-merged sums against two-pass sums over
/// ≤ 15,400 samples: a few ulps × log2(n) relative, 1e-9 leaves a wide margin; the
/// rotation is the same product of the same per-sample rotations about a reference rate
/// equal to rounding, so the same bound. The tilt is `acos` of the means' cosine, which
/// is ill-conditioned at small angles: a cosine 1 − θ²/2 known to a few ulps δ gives θ to
/// δ/θ, so the tilt's bound is 4e-15/θ absolute (18 ulps of the cosine).
fn close_change(a: &AttitudeChange, b: &AttitudeChange) {
    let c = |x: f64, y: f64| (x - y).abs() <= 1e-9 * x.abs().max(1e-12);
    let tilt_ok = (a.tilt - b.tilt).abs() <= 4e-15 / a.tilt.max(1e-12) + 1e-9 * a.tilt;
    assert!(
        tilt_ok
            && c(a.tilt_threshold, b.tilt_threshold)
            && c(a.rotation, b.rotation)
            && c(a.rotation_threshold, b.rotation_threshold),
        "{a:?} vs {b:?}"
    );
}

#[test]
fn span_choice_from_the_summary_equals_choose_span() {
    let l = log();
    let s = summary(&l.samples);
    for opts in [
        SpanOptions::default(),
        SpanOptions {
            min_quiet: 14.0,
            ..SpanOptions::default()
        },
        SpanOptions {
            max_gap: 1.0,
            ..SpanOptions::default()
        },
    ] {
        let want = choose_span(&l, &opts).unwrap();
        let mut plan = plan_span_summary(&s, DT, &opts).unwrap();
        // the gaps needing a rotation: only those of at most max_gap
        assert_eq!(plan.gaps.len(), plan.spans.len() - 1);
        for (i, x) in l.samples.iter().enumerate() {
            for g in plan.gaps.iter_mut().flatten() {
                g.push(i, x);
            }
        }
        let got = choose_span_summary(plan).unwrap().unwrap();
        assert_eq!(got.whole, want.whole);
        assert_eq!(got.report.quiet, want.report.quiet);
        assert_eq!(got.report.disturbed, want.report.disturbed);
        assert_eq!(got.groups.len(), want.groups.len(), "{opts:?}");
        for (g, w) in got.groups.iter().zip(&want.groups) {
            assert_eq!(g.spans, w.spans, "{opts:?}");
            assert_eq!(g.joins.len(), w.joins.len());
            for (a, b) in g.joins.iter().zip(&w.joins) {
                close_change(a, b);
            }
        }
        if opts == SpanOptions::default() {
            // the knock joins, the turn and the long gap do not
            assert_eq!(want.groups.len(), 3, "{:?}", want.groups);
            assert_eq!(want.groups[0].spans.len(), 2);
        }
    }
    // no span long enough: the summary path asks for the samples to describe the motion
    let opts = SpanOptions {
        min_quiet: 100.0,
        ..SpanOptions::default()
    };
    assert!(matches!(
        choose_span(&l, &opts),
        Err(AlignError::MovingThroughout { .. })
    ));
    let plan = plan_span_summary(&s, DT, &opts).unwrap();
    assert!(plan.spans.is_empty());
    assert!(choose_span_summary(plan).unwrap().is_err());
}

#[test]
fn windows_group_from_their_statistics_equals_windows_group() {
    let l = log();
    let stats = |first: usize, end: usize| {
        let mut b = BlockStats::start(first, &l.samples[first]);
        for x in &l.samples[first + 1..end] {
            b.push(x);
        }
        SpanStats {
            span: Interval {
                first,
                end,
                start: l.samples[first].t,
                stop: l.samples[end - 1].t + DT,
            },
            stats: b,
        }
    };
    let run = |ranges: &[(usize, usize)]| {
        let w: Vec<SpanStats> = ranges.iter().map(|&(a, b)| stats(a, b)).collect();
        let mut gaps: Vec<GapRotation> = w
            .windows(2)
            .map(|p| GapRotation::between(&p[0], &p[1], DT))
            .collect();
        for (i, x) in l.samples.iter().enumerate() {
            for g in &mut gaps {
                g.push(i, x);
            }
        }
        (windows_group(&l, ranges), windows_group_summary(&w, &gaps))
    };
    // across the knock: accepted, the same group
    let (want, got) = run(&[(101, 2900), (3500, 6333)]);
    let (want, got) = (want.unwrap(), got.unwrap());
    assert_eq!(want.spans, got.spans);
    close_change(&want.joins[0], &got.joins[0]);
    // across the turn, and overlapping: refused with the same message
    for ranges in [
        &[(3500, 6300), (6900, 9700)][..],
        &[(0, 3000), (2000, 5000)][..],
    ] {
        let (want, got) = run(ranges);
        assert_eq!(
            want.unwrap_err().to_string(),
            got.unwrap_err().to_string(),
            "{ranges:?}"
        );
    }
}

#[test]
fn require_static_from_the_summary_refuses_the_same_way() {
    let l = log();
    let s = summary(&l.samples);
    // mostly quiet: the first disturbed interval, the same error
    let want = require_static(&l).unwrap_err();
    assert!(matches!(want, AlignError::Moving { .. }));
    assert_eq!(require_static_summary(&s, DT).unwrap_err(), want);
    // quiet throughout: accepted
    let quiet = ImuLog::new(l.samples[..2900].to_vec(), DT).unwrap();
    let qs = summary(&quiet.samples);
    assert!(require_static(&quiet).is_ok());
    assert!(require_static_summary(&qs, DT).unwrap().is_ok());
    // mostly moving: the message describes the motion, which needs the samples
    let moving = ImuLog::new(l.samples[2900..3500].to_vec(), DT).unwrap();
    assert!(matches!(
        require_static(&moving),
        Err(AlignError::MovingThroughout { .. })
    ));
    let ms = summary(&moving.samples);
    assert!(require_static_summary(&ms, DT).unwrap().is_err());
}

#[test]
fn config_from_the_summary_equals_config_for_log() {
    let l = log();
    let site = Geodetic::from_degrees(34.0, 58.0, 1000.0);
    let opts = LogOptions {
        noise: NoiseSource::FromData,
        prior_accel_bias: None,
        prior_gyro_bias: None,
        record_history: false,
        prior_grade: None,
    };
    // the whole log (disturbed: priors from its quiet spans) and one quiet span, with a
    // 5 µg accelerometer prior that the data's |f̄| − g floor raises
    for (samples, accel) in [(&l.samples[..], None), (&l.samples[..2900], Some(5e-5))] {
        let part = ImuLog::new(samples.to_vec(), DT).unwrap();
        let o = LogOptions {
            prior_accel_bias: accel,
            ..opts
        };
        let mut p = NoisePrefix::new(NOISE_PREFIX_SAMPLES);
        for x in samples {
            p.push(x);
        }
        let s = summary(samples);
        // The whole log's knocks are a tone (0.5 m/s² at 9.5 Hz): noise from the data
        // refuses it, both ways with the same message; the priors are then compared
        // with given noise.
        let o = if accel.is_none() {
            let want = config_for_log(&part, site, Mode::UnknownAttitude, &o).unwrap_err();
            let seen = p.noise(DT).unwrap();
            assert!(seen.unresolved.is_some(), "{seen:?}");
            let got = config_for_summary(&s, DT, seen, site, Mode::UnknownAttitude, &o);
            assert_eq!(got.unwrap_err(), want, "the same refusal");
            LogOptions {
                noise: NoiseSource::Given {
                    arw: 1e-5,
                    vrw: 1e-4,
                },
                ..o
            }
        } else {
            o
        };
        let want = config_for_log(&part, site, Mode::UnknownAttitude, &o).unwrap();
        let got = config_for_summary(
            &s,
            DT,
            p.noise(DT).unwrap(),
            site,
            Mode::UnknownAttitude,
            &o,
        )
        .unwrap();
        assert_eq!(got.seen, want.seen, "white noise from the same samples");
        assert_eq!(got.origin, want.origin);
        // the prior floors: Welford means against sum / k (see stream_policy.rs): 1e-11
        let (a, b) = (got.config.priors, want.config.priors);
        let c = |x: f64, y: f64| (x - y).abs() <= 1e-11 * y.abs();
        assert!(c(a.accel_bias, b.accel_bias) && c(a.gyro_bias, b.gyro_bias));
        if accel.is_some() {
            assert!(b.accel_bias > 1e-4, "the floor binds: {b:?}");
        }
        let mut g = got.config.clone();
        g.priors = want.config.priors;
        assert_eq!(g, want.config, "everything else identical");
    }
}
