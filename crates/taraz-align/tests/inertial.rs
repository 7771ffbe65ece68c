//! Inertial-frame coarse alignment on a swaying base (simulated with taraz-imu's exact
//! sway truth): a moored ship, navigation grade.

use nalgebra::Vector3;
use taraz_align::Aligner;
use taraz_align::{
    align, align_log, AlignConfig, AlignError, InertialAligner, InertialSolver, Method, Mode,
    Priors,
};
use taraz_earth::Geodetic;
use taraz_imu::sim::{Scenario, Sway};
use taraz_imu::units::{DEG, DEG_PER_H, MICRO_G};
use taraz_imu::ImuErrorSpec;
use taraz_scenario::white_noise;
use taraz_sins::{attitude_error, Attitude};

const ARW_DEG_SQRT_H: f64 = 0.001;
const VRW_M_S_SQRT_H: f64 = 0.0025;

/// Roll 3° (12 s), pitch 5° (15 s), yaw 2° (30 s) about a mean attitude; gyro bias
/// 0.01 °/h, accelerometer bias 25 µg on every axis; lat 34°; `duration` s at 100 Hz.
fn moored_ship(duration: f64, seed: u64) -> (Scenario, AlignConfig) {
    let site = Geodetic::from_degrees(34.0, 120.0, 10.0);
    let mean = Attitude::from_euler_degrees(0.5, -1.0, 75.0);
    let spec = ImuErrorSpec::white_noise(ARW_DEG_SQRT_H, VRW_M_S_SQRT_H)
        .with_gyro_bias(Vector3::repeat(0.01 * DEG_PER_H))
        .with_accel_bias(Vector3::repeat(25.0 * MICRO_G));
    let sway = Sway::new(
        Vector3::new(3.0, 5.0, 2.0) * DEG,
        Vector3::new(12.0, 15.0, 30.0),
    );
    let s = Scenario::new(site, mean, duration, 100.0, spec, seed).with_sway(sway);
    let noise = white_noise(
        ARW_DEG_SQRT_H * taraz_imu::units::DEG_PER_SQRT_H,
        VRW_M_S_SQRT_H * taraz_imu::units::MPS_PER_SQRT_H,
    )
    .unwrap();
    let mut cfg = AlignConfig::new(site, Mode::UnknownAttitude, noise);
    cfg.priors = Priors {
        accel_bias: 25.0 * MICRO_G,
        gyro_bias: 0.01 * DEG_PER_H,
        velocity: 0.01,
    };
    (s, cfg)
}

/// Heading within 1.5× the bias floor b_gE/(Ω cos L) plus 3σ of the white-noise floor,
/// level within the accelerometer-bias floor b_a/g (+ 3σ noise), for every solver; the
/// reported σ covers the error (NEES of the three angles below the χ²(3) 0.9999 quantile).
#[test]
fn moored_ship_is_aligned_by_every_solver() {
    let (s, cfg) = moored_ship(600.0, 11);
    let log = s.run().unwrap();
    let (att_end, _, _) = s.truth(log.samples.last().unwrap().t);
    let g = cfg.earth.gravity(cfg.position.lat, cfg.position.height);
    let wh = cfg.earth.omega_ie * cfg.position.lat.cos();
    let t = 600.0;
    let arw = ARW_DEG_SQRT_H * taraz_imu::units::DEG_PER_SQRT_H;
    let vrw = VRW_M_S_SQRT_H * taraz_imu::units::MPS_PER_SQRT_H;
    let noise_heading = (arw * arw / t + (4.0 * vrw / (g * t.powf(1.5))).powi(2)).sqrt() / wh;
    // |b_gE| ≤ |b_g| = √3 · 0.01 °/h and |b_a,horizontal| ≤ |b_a| = √3 · 25 µg at any
    // attitude (a bias of that size on each body axis)
    let heading_floor = 0.01 * DEG_PER_H * 3f64.sqrt() / wh;
    let level_floor = 25.0 * MICRO_G * 3f64.sqrt() / g + 3.0 * vrw / t.sqrt() / g;
    for solver in [
        InertialSolver::TwoVector,
        InertialSolver::Wahba,
        InertialSolver::CurveFit,
    ] {
        let mut a = InertialAligner::new(&cfg, solver).unwrap();
        for smp in &log.samples {
            a.push(smp).unwrap();
        }
        let r = a.finish().unwrap();
        let e = attitude_error(&r.attitude.attitude, &att_end);
        assert!(
            e[2].abs() < 1.5 * heading_floor + 3.0 * noise_heading,
            "{solver:?}: heading error {:.4}° vs floor {:.4}°",
            e[2] / DEG,
            heading_floor / DEG
        );
        for i in 0..2 {
            assert!(
                e[i].abs() < level_floor,
                "{solver:?}: level error {:.2e} rad vs {:.2e}",
                e[i],
                level_floor
            );
        }
        let (nees, dim) = r.attitude.nees(&att_end, 1.0).unwrap();
        assert_eq!(dim, 3);
        assert!(nees < 21.1, "{solver:?}: attitude NEES {nees}");
    }
}

/// The static aligners refuse the swaying log; the same log through `align` with the
/// inertial method aligns.
#[test]
fn static_methods_refuse_the_swaying_log() {
    let (s, cfg) = moored_ship(120.0, 12);
    let log = s.run().unwrap();
    match align_log(&log, &cfg, Method::Traditional) {
        Err(AlignError::Moving { .. }) => {}
        other => panic!("expected Moving, got {other:?}"),
    }
    let r = align(log.samples.iter(), &cfg, Method::Inertial).unwrap();
    let (att_end, _, _) = s.truth(log.samples.last().unwrap().t);
    let e = attitude_error(&r.attitude.attitude, &att_end);
    assert!(e.fixed_rows::<2>(0).norm() < 1e-3, "level {e:?}");
}

/// Moving-base fine alignment (inertial-frame start + 15-state EKF along the sway): the
/// same criteria as the coarse solution, and its attitude NEES below the χ²(3) 0.9999
/// quantile.
#[test]
fn moored_ship_fine_alignment() {
    let (s, cfg) = moored_ship(300.0, 13);
    let log = s.run().unwrap();
    let (att_end, _, _) = s.truth(log.samples.last().unwrap().t);
    let r = align(log.samples.iter(), &cfg, Method::Inertial).unwrap();
    let e = attitude_error(&r.attitude.attitude, &att_end);
    let g = cfg.earth.gravity(cfg.position.lat, cfg.position.height);
    let wh = cfg.earth.omega_ie * cfg.position.lat.cos();
    let vrw = VRW_M_S_SQRT_H * taraz_imu::units::MPS_PER_SQRT_H;
    let arw = ARW_DEG_SQRT_H * taraz_imu::units::DEG_PER_SQRT_H;
    let heading = 1.5 * 0.01 * DEG_PER_H * 3f64.sqrt() / wh + 3.0 * arw / 300f64.sqrt() / wh;
    let level = 25.0 * MICRO_G * 3f64.sqrt() / g + 3.0 * vrw / 300f64.sqrt() / g;
    eprintln!("fine: error {e:?} rad, σ {:?}", r.attitude.sigma());
    assert!(e[2].abs() < heading, "heading error {:.4}°", e[2] / DEG);
    assert!(e[0].abs() < level && e[1].abs() < level, "level {e:?}");
    let (nees, _) = r.attitude.nees(&att_end, 1.0).unwrap();
    assert!(nees < 21.1, "attitude NEES {nees}");
    assert!(
        r.diagnostics.nis_mean < 2.0 * r.diagnostics.nis_dof as f64,
        "NIS {}",
        r.diagnostics.nis_mean
    );
}

/// The moving-base EKF integrates in blocks of `MOVING_BASE_SUBSAMPLES` (4) samples: a log
/// with an odd number of increments ends inside a block, and the attitude reported is
/// still the one at the last sample (the open block flushed at read-out). Dropping the
/// flush leaves it one to three samples (10-30 ms) behind: ≈ 2.1 °/s × 0.01 s ≈ 3.7e-4 rad
/// of pitch or more on this sway, ≥ 8× the level floor below.
#[test]
fn moored_ship_fine_alignment_odd_sample_count() {
    let (s, cfg) = moored_ship(120.0, 14);
    let log = s.run().unwrap();
    // samples[0] has no interval: k samples give k − 1 increments; take an odd number
    let n = if log.samples.len() % 2 == 0 {
        log.samples.len()
    } else {
        log.samples.len() - 1
    };
    assert_eq!((n - 1) % 2, 1);
    let samples = &log.samples[..n];
    let (att_end, _, _) = s.truth(samples[n - 1].t);
    let r = align(samples.iter(), &cfg, Method::Inertial).unwrap();
    let e = attitude_error(&r.attitude.attitude, &att_end);
    let g = cfg.earth.gravity(cfg.position.lat, cfg.position.height);
    let vrw = VRW_M_S_SQRT_H * taraz_imu::units::MPS_PER_SQRT_H;
    let level = 25.0 * MICRO_G * 3f64.sqrt() / g + 3.0 * vrw / 120f64.sqrt() / g;
    eprintln!("odd count: error {e:?} rad, level bound {level:.2e}");
    assert!(e[0].abs() < level && e[1].abs() < level, "level {e:?}");
    let (nees, _) = r.attitude.nees(&att_end, 1.0).unwrap();
    assert!(nees < 21.1, "attitude NEES {nees}");
}

/// Latitude-free option: the latitude from the data (the cone the apparent gravity traces
/// about the Earth axis) on a static and on the swaying log, with biases drawn from the
/// priors each run (so the printed σ is a claim): every error within 4σ, and the mean of
/// (error/σ)² over 30 seeds (per log type) inside the 99.9 % band of a mean of 30 χ²(1).
/// The latitude-free attitude's NEES (seed 0) is below the χ²(3) 0.9999 quantile; a
/// southern site gets the hemisphere right (the sign from the t³ term).
#[test]
fn latitude_from_the_data() {
    let runs = 30;
    let band = taraz_filter::nees_band(1, runs, 0.999).unwrap();
    for swaying in [false, true] {
        let mut nees = 0.0;
        for seed in 0..runs as u64 {
            let (mut s, mut cfg) = moored_ship(300.0, 500 + seed);
            if !swaying {
                s.sway.clear();
            }
            s.errors.gyro.bias = Vector3::zeros();
            s.errors.accel.bias = Vector3::zeros();
            s.errors.gyro.bias_sigma = cfg.priors.gyro_bias;
            s.errors.accel.bias_sigma = cfg.priors.accel_bias;
            let truth_lat = cfg.position.lat;
            // the aligner is told a wrong latitude: the latitude-free path must not use it
            cfg.position.lat = 10.0 * DEG;
            let log = s.run().unwrap();
            let mut a = InertialAligner::new(&cfg, InertialSolver::CurveFit)
                .unwrap()
                .latitude_free();
            for smp in &log.samples {
                a.push(smp).unwrap();
            }
            let l = a.latitude().unwrap();
            let e = l.lat - truth_lat;
            if seed == 0 {
                eprintln!(
                    "swaying {swaying}: lat {:.5}° σ {:.5}° error {:.5}°",
                    l.lat / DEG,
                    l.sigma / DEG,
                    e / DEG
                );
                let r = a.finish().unwrap();
                let (att_end, _, _) = s.truth(log.samples.last().unwrap().t);
                let (n, _) = r.attitude.nees(&att_end, 1.0).unwrap();
                assert!(n < 21.1, "latitude-free attitude NEES {n}");
            }
            assert!(e.abs() < 4.0 * l.sigma, "seed {seed}: {e} vs σ {}", l.sigma);
            nees += (e / l.sigma).powi(2);
        }
        let m = nees / runs as f64;
        eprintln!("swaying {swaying}: mean (e/σ)² {m:.2}, band {band:?}");
        assert!(band.0 < m && m < band.1, "swaying {swaying}: {m}");
    }
    let (mut s, mut cfg) = moored_ship(300.0, 77);
    s.position.lat = -34.0 * DEG;
    cfg.position.lat = 0.0;
    let log = s.run().unwrap();
    let mut a = InertialAligner::new(&cfg, InertialSolver::CurveFit).unwrap();
    for smp in &log.samples {
        a.push(smp).unwrap();
    }
    let l = a.latitude().unwrap();
    assert!(
        (l.lat + 34.0 * DEG).abs() < 4.0 * l.sigma,
        "south: {:.4}° σ {:.4}°",
        l.lat / DEG,
        l.sigma / DEG
    );
}
