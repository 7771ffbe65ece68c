//! A stationary but vibrating log (issues 11 and 13): the detector's vibration test, the
//! static methods' refusal, `auto`'s choice, and the Allan white-noise reading on a
//! vibration. Logs from `taraz_imu::sim`; counter-cases: white noise, the ADIS16405
//! fixture (real MEMS, internally filtered), a pulse-quantised RLG-like log.

use std::path::Path;

use nalgebra::Vector3;
use taraz_earth::Geodetic;
use taraz_imu::detect::{detect_static, vibration_summary, DetectorOptions};
use taraz_imu::io::{read_csv_path, ReadOptions};
use taraz_imu::sim::{Scenario, Sway, Vibration};
use taraz_imu::units::DEG;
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

fn corr_range(log: &ImuLog) -> (f64, f64, f64, usize) {
    let r = detect_static(log, &DetectorOptions::default()).unwrap();
    let c: Vec<f64> = r.windows.iter().map(|w| w.gyro_corr).collect();
    let lo = c.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = c.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    (lo, r.median_gyro_corr(), hi, r.windows.iter().filter(|w| w.vibrating).count())
}

#[test]
fn scratch_measure() {
    for (name, log) in [
        ("idling", idling(60.0, 22)),
        ("adis", adis()),
        ("rlg", rlg_like()),
        ("nav", at_rest(Grade::Navigation, 100.0, 100.0, 1)),
        ("tactical", at_rest(Grade::Tactical, 100.0, 100.0, 1)),
        ("mems", at_rest(Grade::IndustrialMems, 100.0, 100.0, 1)),
    ] {
        eprintln!("{name}: {:?}", corr_range(&log));
        eprintln!("  {:?}", vibration_summary(&log));
    }
}

#[test]
fn scratch_allan() {
    use taraz_align::policy::{methods_for, noise_from_data, require_static};
    use taraz_imu::allan::{allan_deviation, AllanOptions};
    for (name, log) in [
        ("idling", idling(300.0, 22)),
        ("adis", adis()),
        ("rlg", rlg_like()),
        ("nav", at_rest(Grade::Navigation, 300.0, 100.0, 1)),
        ("mems", at_rest(Grade::IndustrialMems, 300.0, 100.0, 1)),
    ] {
        let o = AllanOptions::default();
        for k in 0..3 {
            let c = allan_deviation(&log.gyro_axis(k), log.dt, &o).unwrap();
            let f = c.noise_fit(o.slope_tolerance);
            eprintln!("{name} g{k}: cutoff {:?} white {:?} q {:?}", c.oscillation_cutoff(o.slope_tolerance), f.white.map(|w| w / taraz_imu::units::DEG_PER_SQRT_H), f.quantization);
            let c = allan_deviation(&log.accel_axis(k), log.dt, &o).unwrap();
            let f = c.noise_fit(o.slope_tolerance);
            eprintln!("{name} a{k}: cutoff {:?} white {:?} q {:?}", c.oscillation_cutoff(o.slope_tolerance), f.white.map(|w| w / taraz_imu::units::MPS_PER_SQRT_H), f.quantization);
        }
        let n = noise_from_data(&log).unwrap();
        eprintln!("{name}: {:?} {}", n, n.unresolved.map(|u| u.to_string()).unwrap_or_default());
        eprintln!("{name}: {:?}", methods_for("auto", &log).map(|x| x.1));
        eprintln!("{name}: {:?}", require_static(&log).err().map(|e| e.to_string()));
    }
}
