//! The data-driven prior floors from a one-pass `StreamSummary` equal the in-memory ones
//! (the bounded-memory path of `align` on files, issue 12).

use nalgebra::Vector3;
use taraz_align::config::{white_noise, Mode};
use taraz_align::policy::{raise_priors_to_data, raise_priors_to_summary};
use taraz_align::AlignConfig;
use taraz_earth::Geodetic;
use taraz_imu::detect::{detect_static, DetectorOptions};
use taraz_imu::streaming::StreamSummary;
use taraz_imu::{ImuLog, ImuSample};

/// 200 Hz, 12,074 samples: gyro-x bias 0.01 rad/s, a knock at samples 6000..6400 after
/// which the bias reads 0.012 rad/s, and a knock in the last 64 samples that only the
/// detector's unaligned last window sees (so a quiet span ends off the block grid).
fn log() -> ImuLog {
    let dt = 0.005;
    let mut state = 0x9e37_79b9_7f4a_7c15_u64;
    let mut noise = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    let samples = (0..12_074)
        .map(|k| {
            let knock = if (6000..6400).contains(&k) || k >= 12_010 {
                0.5
            } else {
                0.0
            };
            let bias = if k < 6000 { 0.01 } else { 0.012 };
            let g = Vector3::new(bias + 2e-4 * noise(), 2e-4 * noise(), 2e-4 * noise());
            let a = Vector3::new(
                0.02 + knock + 3e-3 * noise(),
                -0.01 + 3e-3 * noise(),
                -9.9 + 3e-3 * noise(),
            );
            ImuSample::new(k as f64 * dt, g, a)
        })
        .collect();
    ImuLog::new(samples, dt).unwrap()
}

#[test]
fn prior_floors_from_the_summary_equal_the_in_memory_ones() {
    let l = log();
    let report = detect_static(&l, &DetectorOptions::default()).unwrap();
    assert!(
        report.quiet.iter().any(|q| q.end == l.len() - 200),
        "a quiet span must end at the unaligned last window: {:?}",
        report.quiet
    );
    let mut s = StreamSummary::new(100).unwrap();
    for x in &l.samples {
        s.push(x);
    }
    let site = Geodetic::from_degrees(45.0, 10.0, 100.0);
    let noise = white_noise(1e-3, 1e-3).unwrap();
    let mut mem = AlignConfig::new(site, Mode::UnknownAttitude, noise);
    let mut st = mem.clone();
    let before = mem.priors;
    raise_priors_to_data(&mut mem, &l);
    raise_priors_to_summary(&mut st, &s, l.dt);
    // the floors were raised (a 0.012 rad/s gyro bias, |f| ≈ 9.9 m/s² at g ≈ 9.806)
    assert!(mem.priors.gyro_bias > 100.0 * before.gyro_bias.max(1e-9));
    assert!(mem.priors.gyro_bias > 0.0119 && mem.priors.gyro_bias < 0.0121);
    // Welford running means against sum / k: agree to a few ulps × log10(n) — the floors
    // are differences |mean| − Ω, |f̄| − g, so 1e-11 relative covers the cancellation.
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-11 * a.abs();
    assert!(
        close(mem.priors.gyro_bias, st.priors.gyro_bias),
        "{} vs {}",
        mem.priors.gyro_bias,
        st.priors.gyro_bias
    );
    assert!(
        close(mem.priors.accel_bias, st.priors.accel_bias),
        "{} vs {}",
        mem.priors.accel_bias,
        st.priors.accel_bias
    );
}

fn summary_of(l: &ImuLog) -> StreamSummary {
    let mut s = StreamSummary::new(100).unwrap();
    for x in &l.samples {
        s.push(x);
    }
    s
}

/// Grade estimate and sanity findings from the summary: bit-identical to the in-memory
/// ones (plain sums in sample order), on a good log, on one with a MEMS-size gyro bias
/// (another bias class) and on an accelerometer in g (an error).
#[test]
fn grade_and_sanity_from_the_summary_are_bit_identical() {
    use taraz_align::policy::{estimate_grade, estimate_grade_summary};
    use taraz_align::sanity::{check_log, check_summary, SanityContext};
    let site = Geodetic::from_degrees(45.0, 10.0, 100.0);
    let earth = taraz_earth::Earth::default();
    let g = earth.gravity(site.lat, site.height);
    let ctx = SanityContext {
        position: site,
        earth,
        mode: Mode::UnknownAttitude,
        prior_accel_bias: 0.02,
    };
    let biased = log();
    let mut good = biased.clone();
    for x in &mut good.samples {
        x.gyro = Vector3::new(7e-5, -2e-5, 5e-5) + (x.gyro - Vector3::new(0.01, 0.0, 0.0)) * 1e-2;
    }
    let mut in_g = good.clone();
    for x in &mut in_g.samples {
        x.accel /= 9.80665;
    }
    for l in [&good, &biased, &in_g] {
        let s = summary_of(l);
        let a = estimate_grade(l, earth.omega_ie, g);
        let b = estimate_grade_summary(&s, l.dt, earth.omega_ie, g);
        assert_eq!(format!("{a:?}"), format!("{b:?}"));
        let a = check_log(l, &ctx);
        let b = check_summary(&s, l.dt, &ctx);
        assert_eq!(format!("{a:?}"), format!("{b:?}"));
    }
    assert!(
        check_log(&in_g, &ctx).is_err(),
        "an accelerometer in g is refused"
    );
    // the cases differ where the summary path could go wrong: the bias class
    assert_ne!(
        estimate_grade(&biased, earth.omega_ie, g).by_bias,
        estimate_grade(&good, earth.omega_ie, g).by_bias
    );
}

/// Noise from a bounded prefix: identical to `noise_from_data` on a span within the cap,
/// and equal to it on the prefix when the span is longer.
#[test]
fn noise_from_a_prefix_equals_noise_from_data_below_the_cap() {
    use taraz_align::policy::{noise_from_data, noise_from_prefix, NOISE_PREFIX_SAMPLES};
    let l = log();
    assert!(l.len() < NOISE_PREFIX_SAMPLES);
    let a = noise_from_data(&l).unwrap();
    let b = noise_from_prefix(&l.samples, l.dt, NOISE_PREFIX_SAMPLES).unwrap();
    assert_eq!(format!("{a:?}"), format!("{b:?}"));
    let cap = 5000;
    let head = ImuLog::new(l.samples[..cap].to_vec(), l.dt).unwrap();
    let c = noise_from_prefix(&l.samples, l.dt, cap).unwrap();
    assert_eq!(
        format!("{:?}", noise_from_data(&head).unwrap()),
        format!("{c:?}")
    );
    assert_ne!(format!("{a:?}"), format!("{c:?}"), "the cap applies");
}
