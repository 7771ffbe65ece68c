//! Acceptance: a vehicle at rest with its engine idling. Angular vibration 0.02° at 13 Hz
//! and 0.01° at 27 Hz on every axis (two [`Sway`]s: the simulator's exact rotation
//! truth), linear vibration 0.05 m/s² RMS per axis in 10–40 Hz ([`Vibration`], added to
//! f^b), navigation-grade sensors (ARW 0.001 °/√h, VRW 0.0025 m/s/√h, turn-on biases
//! drawn from the priors 0.01 °/h and 25 µg), lat 45°, 300 s at 200 Hz.

use nalgebra::Vector3;
use taraz_align::{align, align_log, AlignConfig, AlignError, Method, Mode, Priors};
use taraz_earth::Geodetic;
use taraz_imu::sim::{Scenario, Sway, Vibration};
use taraz_imu::units::{DEG, DEG_PER_H, DEG_PER_SQRT_H, MICRO_G, MPS_PER_SQRT_H};
use taraz_imu::ImuErrorSpec;
use taraz_scenario::white_noise;
use taraz_sins::Attitude;

const ARW: f64 = 0.001;
const VRW: f64 = 0.0025;
const DURATION_S: f64 = 300.0;

fn idling(seed: u64) -> (Scenario, AlignConfig) {
    let site = Geodetic::from_degrees(45.0, 10.0, 100.0);
    let (ag, gg) = (25.0 * MICRO_G, 0.01 * DEG_PER_H);
    let mut spec = ImuErrorSpec::white_noise(ARW, VRW);
    spec.gyro.bias_sigma = gg;
    spec.accel.bias_sigma = ag;
    let s = Scenario::new(
        site,
        Attitude::from_euler_degrees(1.0, -2.0, 140.0),
        DURATION_S,
        200.0,
        spec,
        seed,
    )
    .with_sway(Sway::new(
        Vector3::repeat(0.02 * DEG),
        Vector3::repeat(1.0 / 13.0),
    ))
    .with_sway(Sway::new(
        Vector3::repeat(0.01 * DEG),
        Vector3::repeat(1.0 / 27.0),
    ))
    .with_vibration(Vibration::new(0.05, 0.0, 10.0, 40.0));
    let noise = white_noise(ARW * DEG_PER_SQRT_H, VRW * MPS_PER_SQRT_H).unwrap();
    let mut cfg = AlignConfig::new(site, Mode::UnknownAttitude, noise);
    cfg.priors = Priors {
        accel_bias: ag,
        gyro_bias: gg,
        velocity: 0.01,
    };
    (s, cfg)
}

/// The inertial methods: heading within 1.5× the bias floor |b_gE|/(Ω cos L) of this
/// run's drawn gyro bias plus 3σ of the white-noise floor ARW/√T/(Ω cos L), and within
/// 3.5σ of the printed σ (below 0.3°); attitude NEES below the χ²(3) 0.9999 quantile
/// (21.1). The static methods refuse the log as vibrating, naming `--method inertial`.
#[test]
fn idling_vehicle() {
    let (s, cfg) = idling(41);
    let it = s.iter().unwrap();
    let turn_on = it.turn_on();
    let log = s.run().unwrap();
    let (truth, _, _) = s.truth(log.samples.last().unwrap().t);
    let wh = cfg.earth.omega_ie * cfg.position.lat.cos();
    let noise = ARW * DEG_PER_SQRT_H / DURATION_S.sqrt() / wh;
    let b_e = (truth.c_b_n() * turn_on.gyro_bias)[1];
    let floor = b_e.abs() / wh;
    eprintln!(
        "bias floor {:.4}°, noise floor {:.4}°",
        floor / DEG,
        noise / DEG
    );
    for m in [Method::InertialCoarse, Method::Inertial] {
        let r = align(log.samples.iter(), &cfg, m).unwrap();
        check(m.name(), &r, &truth, floor, noise);
    }
    // The static methods refuse the log: the detector's lag-1 gyro autocorrelation test
    // (taraz-imu detect.rs, limit 0.5; this log ≈ 0.79) sees the vibration.
    for m in [Method::Coarse, Method::Traditional, Method::Proposed] {
        match align_log(&log, &cfg, m) {
            Err(e @ (AlignError::Moving { .. } | AlignError::MovingThroughout { .. })) => {
                let msg = e.to_string();
                assert!(msg.contains("--method inertial"), "{}: {msg}", m.name())
            }
            other => panic!("{}: expected a refusal, got {other:?}", m.name()),
        }
    }
}

fn check(name: &str, r: &taraz_align::AlignResult, truth: &Attitude, floor: f64, noise: f64) {
    let e = r.attitude.error_against(truth);
    let sig = r.attitude.sigma();
    eprintln!(
        "{name}: heading error {:.4}° σ {:.4}°, level {:.2e} {:.2e} rad σ {:.2e}",
        e[2] / DEG,
        sig[2] / DEG,
        e[0],
        e[1],
        sig[0]
    );
    assert!(
        e[2].abs() < 1.5 * floor + 3.0 * noise,
        "{name}: heading {:.4}°",
        e[2] / DEG
    );
    assert!(e[2].abs() < 3.5 * sig[2], "{name}: heading vs σ");
    assert!(sig[2] < 0.3 * DEG, "{name}: heading σ {:.3}°", sig[2] / DEG);
    let (nees, _) = r.attitude.nees(truth, 1.0).unwrap();
    assert!(nees < 21.1, "{name}: attitude NEES {nees}");
}

/// The idling log with the noise the data show (`taraz align` without `--arw/--vrw`: the
/// Allan reading takes the vibration for white noise, ARW 3.96 °/√h, VRW 0.0358 m/s/√h,
/// and the grade estimate gives consumer-MEMS priors 2000 µg, 10 °/h). The moving-base EKF
/// propagates its covariance once per update (100 samples, 0.5 s here); with the
/// second-order series `Q_d = Q dt + (F Q + Q Fᵀ) dt²/2` the tilt–velocity block
/// `[[N² dt, g N² dt²/2], [g N² dt²/2, V² dt]]` is indefinite once V < g N dt / 2
/// (0.0358 m/s/√h = 6.0e-4 m/s/√s against 2.8e-3 here): the covariance lost positive
/// definiteness and the update stopped with "innovation covariance is not positive
/// definite" (now `Discretization::SecondOrderPsd`). Past that, `F` linearised at the
/// corrected nominal turned with the heading corrections (heading σ capped at 1 rad) and
/// took the level σ to 0.077° — below the accelerometer-bias floor 2000 µg/g = 0.115° —
/// with the roll 0.36° (4.7σ) off (now the first-estimate point along the motion). It
/// must align, the level σ not below the floor and every σ covering its error.
#[test]
fn idling_vehicle_with_the_noise_the_data_show() {
    let (s, mut cfg) = idling(41);
    let log = s.run().unwrap();
    let (truth, _, _) = s.truth(log.samples.last().unwrap().t);
    cfg.noise = white_noise(3.96 * DEG_PER_SQRT_H, 0.0358 * MPS_PER_SQRT_H).unwrap();
    cfg.priors = Priors {
        accel_bias: 2000.0 * MICRO_G,
        gyro_bias: 10.0 * DEG_PER_H,
        velocity: 0.01,
    };
    let r = align(log.samples.iter(), &cfg, Method::Inertial).unwrap();
    level_at_floor_and_covering("data noise", &r, &cfg, &truth);
    let (nees, _) = r.attitude.nees(&truth, std::f64::consts::PI).unwrap();
    assert!(nees < 21.1, "attitude NEES {nees}");
}

/// The idling log with the datasheet noise (`--arw 0.001 --vrw 0.0025`) and the priors the
/// grade estimate gives on this log (consumer MEMS: 2000 µg, 10 °/h; the heading then is
/// unobservable, its σ capped at 1 rad in the filter). With `F` linearised at the
/// corrected nominal the level σ collapsed to 1e-6 rad (the CLI printed roll 1.2302° ±
/// 0.0003° on examples/scenarios/idling-vehicle.toml, whose true roll at the last sample is
/// 1.1891°); the level σ must stay at the accelerometer-bias floor and cover the error.
#[test]
fn idling_vehicle_with_grade_priors() {
    let (s, mut cfg) = idling(41);
    let log = s.run().unwrap();
    let (truth, _, _) = s.truth(log.samples.last().unwrap().t);
    cfg.priors = Priors {
        accel_bias: 2000.0 * MICRO_G,
        gyro_bias: 10.0 * DEG_PER_H,
        velocity: 0.01,
    };
    let r = align(log.samples.iter(), &cfg, Method::Inertial).unwrap();
    level_at_floor_and_covering("grade priors", &r, &cfg, &truth);
}

/// One position: a horizontal accelerometer bias is a tilt, so the level σ cannot fall
/// below b_a/g (0.5 % for the rounding of the prior's mapping); every attitude error
/// within 3.5 of its σ.
fn level_at_floor_and_covering(
    what: &str,
    r: &taraz_align::AlignResult,
    cfg: &AlignConfig,
    truth: &Attitude,
) {
    let e = r.attitude.error_against(truth);
    let sig = r.attitude.sigma();
    eprintln!(
        "{what}: error {:.4}° {:.4}° {:.4}°, σ {:.4}° {:.4}° {:.4}°, NIS {:.2}",
        e[0] / DEG,
        e[1] / DEG,
        e[2] / DEG,
        sig[0] / DEG,
        sig[1] / DEG,
        sig[2] / DEG,
        r.diagnostics.nis_mean
    );
    let g = cfg.earth.gravity(cfg.position.lat, cfg.position.height);
    let floor = cfg.priors.accel_bias / g;
    assert!(
        sig[0] > 0.995 * floor && sig[1] > 0.995 * floor,
        "{what}: level σ {sig:?} below {floor:e}"
    );
    for i in 0..3 {
        assert!(
            e[i].abs() < 3.5 * sig[i],
            "{what}: axis {i}: {} vs σ {}",
            e[i],
            sig[i]
        );
    }
}
