//! Shared scenario of the calibration tests and the Monte-Carlo example: a consumer-grade
//! IMU (ICM-42688-P-class white noise: accelerometer 70 µg/√Hz, gyro 0.0028 °/s/√Hz, data
//! sheet DS-000347) with 1000 ppm scale errors, 1 mrad misalignments, 10 mg accelerometer
//! and 0.5 °/s gyro biases, at 100 Hz.
#![allow(dead_code)]

use nalgebra::{Matrix3, Vector3};
use taraz_calib::{CalibOptions, TriadCalibration};
use taraz_earth::Geodetic;
use taraz_imu::sim::{PoseRun, PoseScenario, PoseSchedule};
use taraz_imu::units::{accel_density_ug_sqrt_hz, gyro_density_deg_s_sqrt_hz, DEG, MILLI_G};
use taraz_imu::{ImuErrorSpec, SensorErrors};

pub const RATE_HZ: f64 = 100.0;

pub fn spec() -> ImuErrorSpec {
    let mut accel = SensorErrors::white_only(accel_density_ug_sqrt_hz(70.0));
    accel.scale_factor = Vector3::new(1000e-6, -1000e-6, 1000e-6);
    // Upper triangular: the accelerometer frame is the body frame (see TriadCalibration).
    accel.misalignment = Matrix3::new(0.0, 1e-3, -1e-3, 0.0, 0.0, 1e-3, 0.0, 0.0, 0.0);
    accel.bias = Vector3::new(10.0, -10.0, 10.0) * MILLI_G;
    let mut gyro = SensorErrors::white_only(gyro_density_deg_s_sqrt_hz(0.0028));
    gyro.scale_factor = Vector3::new(-1000e-6, 1000e-6, 1000e-6);
    gyro.misalignment = Matrix3::new(0.0, 1e-3, -1e-3, -1e-3, 0.0, 1e-3, 1e-3, -1e-3, 0.0);
    gyro.bias = Vector3::new(0.5, -0.5, 0.5) * DEG;
    ImuErrorSpec {
        name: "consumer (test)".to_string(),
        gyro,
        accel,
    }
}

/// A tactical-grade IMU for the Earth-rate test: gyro ARW 0.03 °/√h (1.8 °/h/√Hz), bias
/// 1 °/h, 100 ppm scales, 0.1 mrad misalignments; accelerometer 25 µg/√Hz, 1 mg bias.
pub fn spec_tactical() -> ImuErrorSpec {
    let mut s = spec();
    s.name = "tactical (test)".to_string();
    s.accel.white = accel_density_ug_sqrt_hz(25.0);
    s.accel.bias = Vector3::new(1.0, -1.0, 1.0) * MILLI_G;
    s.gyro.white = taraz_imu::units::arw_deg_sqrt_h(0.03);
    s.gyro.bias = Vector3::new(1.0, -1.0, 0.5) * taraz_imu::units::DEG_PER_H;
    s.gyro.scale_factor = Vector3::new(-100e-6, 100e-6, 100e-6);
    s.gyro.misalignment *= 0.1;
    s
}

pub fn simulate_spec(schedule: PoseSchedule, seed: u64, spec: ImuErrorSpec) -> PoseRun {
    PoseScenario::new(position(), schedule, RATE_HZ, spec, seed)
        .run()
        .expect("valid scenario")
}

/// True gyro parameters of `spec` in GYRO_PARAMS order.
pub fn gyro_truth(spec: &ImuErrorSpec) -> [f64; 9] {
    gyro_vector(&TriadCalibration::from_errors(&spec.gyro).expect("invertible"))
}

pub fn position() -> Geodetic {
    Geodetic::from_degrees(45.0, 10.0, 100.0)
}

/// `n` random poses of `static_s` seconds, 1.5 s turns, 10 s initial static.
pub fn schedule(n: usize, static_s: f64, seed: u64) -> PoseSchedule {
    PoseSchedule::random(n, static_s, 1.5, seed).with_initial_static(10.0)
}

pub fn simulate(schedule: PoseSchedule, seed: u64) -> PoseRun {
    PoseScenario::new(position(), schedule, RATE_HZ, spec(), seed)
        .run()
        .expect("valid scenario")
}

pub fn options() -> CalibOptions {
    let p = position();
    CalibOptions::at_site(p.lat, p.height)
}

/// True parameters in fit order (ACCEL_PARAMS, GYRO_PARAMS).
pub fn truth() -> ([f64; 9], [f64; 9]) {
    let s = spec();
    let a = TriadCalibration::from_errors(&s.accel).expect("invertible");
    let g = TriadCalibration::from_errors(&s.gyro).expect("invertible");
    (accel_vector(&a), gyro_vector(&g))
}

pub fn accel_vector(c: &TriadCalibration) -> [f64; 9] {
    let t = &c.misalignment;
    [
        t[(0, 1)],
        t[(0, 2)],
        t[(1, 2)],
        c.scale[0],
        c.scale[1],
        c.scale[2],
        c.bias[0],
        c.bias[1],
        c.bias[2],
    ]
}

pub fn gyro_vector(c: &TriadCalibration) -> [f64; 9] {
    let t = &c.misalignment;
    [
        t[(0, 1)],
        t[(0, 2)],
        t[(1, 0)],
        t[(1, 2)],
        t[(2, 0)],
        t[(2, 1)],
        c.scale[0],
        c.scale[1],
        c.scale[2],
    ]
}

/// NEES (x̂ − x)ᵀ P⁻¹ (x̂ − x).
pub fn nees(est: &[f64; 9], truth: &[f64; 9], cov: &nalgebra::DMatrix<f64>) -> f64 {
    let e = nalgebra::DVector::from_fn(9, |i, _| est[i] - truth[i]);
    let inv = cov.clone().try_inverse().expect("covariance invertible");
    (e.transpose() * inv * &e)[(0, 0)]
}
