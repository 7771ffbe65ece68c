//! `config_for_log_detected`: the static detector's report handed in by the caller (so the
//! detector runs once per span) gives exactly the configuration `config_for_log` computes
//! by itself, and a report of another span is not used.

use nalgebra::Vector3;
use taraz_align::config::Mode;
use taraz_align::policy::{
    config_for_log, config_for_log_detected, report_fits, LogOptions, NoiseSource,
};
use taraz_earth::Geodetic;
use taraz_imu::detect::{detect_static, DetectorOptions};
use taraz_imu::sim::{Scenario, Sway};
use taraz_imu::units::{DEG, DEG_PER_SQRT_H, MPS_PER_SQRT_H};
use taraz_imu::{ImuErrorSpec, ImuLog};
use taraz_sins::Attitude;

fn site() -> Geodetic {
    Geodetic::from_degrees(34.35, 58.68, 1000.0)
}

/// 300 s at 100 Hz, a 0.4 °/s gyro bias and a 1.5 % accelerometer scale error on z (both
/// far above the default priors, so the priors are raised to the data's floors), and a
/// 5° sway burst from 120 s to 180 s (a disturbed interval between two quiet spans).
fn burst_log() -> ImuLog {
    let mut spec = ImuErrorSpec::white_noise(0.05, 0.05);
    spec.gyro.bias = Vector3::new(0.4 * DEG, 0.0, 0.0);
    spec.accel.scale_factor = Vector3::new(0.0, 0.0, 0.015);
    Scenario::new(site(), Attitude::identity(), 300.0, 100.0, spec, 7)
        .with_sway(Sway::burst(
            Vector3::repeat(5.0 * DEG),
            Vector3::repeat(4.0),
            120.0,
            180.0,
        ))
        .run()
        .unwrap()
}

/// Given noise (the sway burst's Allan curve is not what this test is about).
fn options() -> LogOptions {
    LogOptions {
        noise: NoiseSource::Given {
            arw: 0.05 * DEG_PER_SQRT_H,
            vrw: 0.05 * MPS_PER_SQRT_H,
        },
        prior_accel_bias: None,
        prior_gyro_bias: None,
        record_history: false,
        prior_grade: None,
    }
}

#[test]
fn own_report_gives_the_same_config_and_a_stale_one_is_not_used() {
    let log = burst_log();
    let opts = options();
    let own = detect_static(&log, &DetectorOptions::default()).unwrap();
    assert!(!own.disturbed.is_empty() && own.quiet.len() >= 2, "{own:?}");
    let fresh = config_for_log(&log, site(), Mode::UnknownAttitude, &opts).unwrap();
    let reused =
        config_for_log_detected(&log, Some(&own), site(), Mode::UnknownAttitude, &opts).unwrap();
    assert_eq!(reused, fresh);
    assert!(report_fits(&own, &log));

    // a report of the first quiet 100 s (no disturbed interval): taken at face value it
    // would set the priors from the whole log's means, which the burst's tilt moves
    let head = ImuLog {
        samples: log.samples[..10_000].to_vec(),
        dt: log.dt,
        meta: log.meta.clone(),
    };
    let stale = detect_static(&head, &DetectorOptions::default()).unwrap();
    assert!(stale.disturbed.is_empty());
    assert!(!report_fits(&stale, &log));
    let with_stale =
        config_for_log_detected(&log, Some(&stale), site(), Mode::UnknownAttitude, &opts).unwrap();
    assert_eq!(with_stale, fresh);

    // the stale report would matter: the whole-log accelerometer floor | |f̄| − g |
    // differs from the quiet spans' one the priors hold by more than rounding
    let cfg = &fresh.config;
    let g = cfg.earth.gravity(site().lat, site().height);
    let k = log.len() as f64;
    let f = log
        .samples
        .iter()
        .fold(Vector3::zeros(), |a: Vector3<f64>, s| a + s.accel)
        / k;
    let whole_floor = (f.norm() - g).abs();
    assert!(
        (cfg.priors.accel_bias - whole_floor).abs() > 1e-4 * g,
        "prior {} vs whole-log floor {whole_floor}",
        cfg.priors.accel_bias
    );
}

/// A report of the same length but shifted in time (another log's stamps) does not fit.
#[test]
fn report_with_other_time_stamps_does_not_fit() {
    let log = burst_log();
    let own = detect_static(&log, &DetectorOptions::default()).unwrap();
    let mut shifted = log.clone();
    for s in &mut shifted.samples {
        s.t += 1.0;
    }
    assert!(report_fits(&own, &log));
    assert!(!report_fits(&own, &shifted));
}
