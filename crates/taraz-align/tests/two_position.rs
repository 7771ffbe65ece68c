//! Two-position alignment (static, 180° turn about the vertical, static) on taraz-imu's
//! exact pose-schedule truth: tactical grade, lat 45°.
//!
//! The run is 300 s + 20 s + 300 s. The positions here are 240 s each: the
//! white-noise heading floor of the two positions together is
//! ARW/√(T₁+T₂)/(Ω cos L) = 0.44° for 2 × 240 s (0.63° for 2 × 120 s, which could not meet
//! the σ < 0.5° acceptance whatever the method), and the run stays fast.

use nalgebra::Vector3;
use taraz_align::coarse::bias_attitude_jacobian;
use taraz_align::{align, AlignConfig, AlignResult, Method, Mode, Priors};
use taraz_earth::Geodetic;
use taraz_imu::sim::{PoseRun, PoseScenario, PoseSchedule};
use taraz_imu::units::{DEG, DEG_PER_H, DEG_PER_SQRT_H, MICRO_G, MPS_PER_SQRT_H};
use taraz_imu::ImuErrorSpec;
use taraz_scenario::white_noise;
use taraz_sins::Attitude;

const ARW_DEG_SQRT_H: f64 = 0.03;
const VRW_M_S_SQRT_H: f64 = 0.05;
const STATIC_S: f64 = 240.0;
const TURN_S: f64 = 20.0;

/// Heading 30°, a 20-s turn of 180° about the vertical, heading 210° (roll 0.5°, pitch
/// −0.3° in both); gyro bias 1 °/h and accelerometer bias 100 µg on every axis; the gyro
/// prior 3 °/h, so the bias is a genuine unknown.
fn two_positions(seed: u64) -> (PoseScenario, PoseRun, AlignConfig) {
    let site = Geodetic::from_degrees(45.0, 10.0, 100.0);
    let poses = vec![
        Attitude::from_euler_degrees(0.5, -0.3, 30.0),
        Attitude::from_euler_degrees(0.5, -0.3, 210.0),
    ];
    let schedule = PoseSchedule::new(poses, STATIC_S, TURN_S);
    let spec = ImuErrorSpec::white_noise(ARW_DEG_SQRT_H, VRW_M_S_SQRT_H)
        .with_gyro_bias(Vector3::repeat(DEG_PER_H))
        .with_accel_bias(Vector3::repeat(100.0 * MICRO_G));
    let s = PoseScenario::new(site, schedule, 100.0, spec, seed);
    let run = s.run().unwrap();
    let noise = white_noise(
        ARW_DEG_SQRT_H * DEG_PER_SQRT_H,
        VRW_M_S_SQRT_H * MPS_PER_SQRT_H,
    )
    .unwrap();
    let mut cfg = AlignConfig::new(site, Mode::UnknownAttitude, noise);
    cfg.priors = Priors {
        accel_bias: 1000.0 * MICRO_G,
        gyro_bias: 3.0 * DEG_PER_H,
        velocity: 0.01,
    };
    (s, run, cfg)
}

fn horizontal_earth_rate(cfg: &AlignConfig) -> f64 {
    cfg.earth.omega_ie * cfg.position.lat.cos()
}

fn end_truth(s: &PoseScenario, run: &PoseRun, r: &AlignResult) -> Attitude {
    let t = run.log.samples.last().unwrap().t;
    assert!((r.diagnostics.duration - (t - run.log.samples[0].t)).abs() < 1e-9);
    s.attitude_at(t)
}

/// Two positions: heading σ < 0.5° and within 10 % of the white-noise floor
/// ARW/√(T₁+T₂)/(Ω cos L) (the turn decouples heading from the east gyro bias, so nothing
/// but the noise is left), heading error within 3σ, attitude NEES below the χ²(3) 0.999
/// quantile; the horizontal gyro and accelerometer biases observable and within 3σ.
#[test]
fn two_positions_observe_heading_and_horizontal_biases() {
    let (s, run, cfg) = two_positions(21);
    let r = align(run.log.samples.iter(), &cfg, Method::TwoPosition).unwrap();
    assert_eq!(r.method, Method::TwoPosition);
    assert_eq!(r.diagnostics.updates, 2, "positions found");
    let truth = end_truth(&s, &run, &r);
    let e = r.attitude.error_against(&truth);
    let sig = r.attitude.sigma();
    let arw = ARW_DEG_SQRT_H * DEG_PER_SQRT_H;
    // each position loses 2 × 1 s of trim at the turn side only (the log's ends are kept)
    let floor = arw / (2.0 * STATIC_S - 2.0).sqrt() / horizontal_earth_rate(&cfg);
    eprintln!(
        "two-position: ε {:?}°, σ {:?}°, floor {:.3}°, gyro bias {:?} °/h σ {:?}",
        e / DEG,
        sig / DEG,
        floor / DEG,
        r.gyro_bias / DEG_PER_H,
        r.bias_sigma().fixed_rows::<3>(3) / DEG_PER_H
    );
    assert!(sig[2] < 0.5 * DEG, "heading σ {:.3}°", sig[2] / DEG);
    assert!(
        (sig[2] / floor - 1.0).abs() < 0.1,
        "heading σ {:.3}° vs floor {:.3}°",
        sig[2] / DEG,
        floor / DEG
    );
    assert!(
        e[2].abs() < 3.0 * sig[2],
        "heading error {:.3}°",
        e[2] / DEG
    );
    let (nees, dim) = r.attitude.nees(&truth, 1.0).unwrap();
    assert_eq!(dim, 3);
    assert!(nees < 16.27, "attitude NEES {nees}");
    let bs = r.bias_sigma();
    let (ta, tg) = (run.turn_on.accel_bias, run.turn_on.gyro_bias);
    for i in 0..2 {
        for (k, est, t) in [(i, r.accel_bias[i], ta[i]), (3 + i, r.gyro_bias[i], tg[i])] {
            assert!(
                r.observability[k].observable,
                "bias {k} flagged unobservable (ratio {:.3})",
                r.observability[k].ratio
            );
            assert!(
                (est - t).abs() < 3.0 * bs[k],
                "bias {k}: error {:e} vs σ {:e}",
                est - t,
                bs[k]
            );
        }
    }
    let (bn, bdim) = r.bias_nees(&ta, &tg).unwrap();
    assert_eq!(bdim, 6, "every bias observable with two positions");
    assert!(bn < 22.46, "bias NEES {bn} (χ²(6) 0.999 quantile 22.46)");
}

/// The same log cut to the first position: the heading floor −b_gE/(Ω cos L) of one
/// position is back (7.4° here: b_gE = 1.37 °/h at heading 30°). The error is the
/// predicted bias-driven one within 3σ of the white noise (ARW/√T/(Ω cos L) = 0.88°), the
/// heading σ is the prior floor σ_bg/(Ω cos L) (16°), and the horizontal gyro biases are
/// flagged unobservable.
#[test]
fn one_position_shows_the_east_gyro_floor() {
    let (s, run, cfg) = two_positions(21);
    let first: Vec<_> = run
        .log
        .samples
        .iter()
        .filter(|x| x.t <= STATIC_S + 1e-9)
        .copied()
        .collect();
    let r = align(first.iter(), &cfg, Method::TwoPosition).unwrap();
    assert_eq!(r.diagnostics.updates, 1);
    let t = first.last().unwrap().t;
    let truth = s.attitude_at(t);
    let e = r.attitude.error_against(&truth);
    let sig = r.attitude.sigma();
    let wh = horizontal_earth_rate(&cfg);
    let mut b = nalgebra::SVector::<f64, 6>::zeros();
    b.fixed_rows_mut::<3>(0).copy_from(&run.turn_on.accel_bias);
    b.fixed_rows_mut::<3>(3).copy_from(&run.turn_on.gyro_bias);
    let predicted = (bias_attitude_jacobian(&cfg, &truth.c_b_n()) * b)[2];
    let noise = ARW_DEG_SQRT_H * DEG_PER_SQRT_H / STATIC_S.sqrt() / wh;
    eprintln!(
        "one position: ε {:?}°, σ {:?}°, predicted heading error {:.2}°",
        e / DEG,
        sig / DEG,
        predicted / DEG
    );
    assert!(e[2].abs() > 3.0 * DEG, "heading error {:.2}°", e[2] / DEG);
    assert!(
        (e[2] - predicted).abs() < 3.0 * noise,
        "heading error {:.2}° vs bias floor {:.2}°",
        e[2] / DEG,
        predicted / DEG
    );
    let prior_floor = cfg.priors.gyro_bias / wh;
    assert!(
        (sig[2] / prior_floor - 1.0).abs() < 0.05,
        "heading σ {:.2}° vs prior floor {:.2}°",
        sig[2] / DEG,
        prior_floor / DEG
    );
    assert!(e[2].abs() < 3.0 * sig[2]);
    for k in [3, 4] {
        assert!(
            !r.observability[k].observable,
            "gyro bias {k} flagged observable with one position"
        );
    }
}

/// Names and the method table.
#[test]
fn method_is_listed() {
    assert_eq!(Method::from_name("two-position"), Some(Method::TwoPosition));
    assert!(Method::ALL.contains(&Method::TwoPosition));
    assert!(!Method::STATIC.contains(&Method::TwoPosition));
    assert_eq!(Method::TwoPosition.start_method(), None);
}

/// The covariance is a claim: over 30 seeds the mean attitude NEES (3 dof) and bias NEES
/// (6 dof) lie inside the two-sided 0.999 interval of a mean of 30 χ² variables
/// (normal approximation ν ± 3.29 √(2ν) of the summed χ²(30 ν): [1.53, 4.47] and
/// [3.92, 8.08]). Measured: 2.7 and 6.1 over 120 seeds.
#[test]
fn nees_over_seeds() {
    let n = 30;
    let (mut att, mut bias) = (0.0, 0.0);
    for seed in 0..n {
        let (s, run, cfg) = two_positions(100 + seed);
        let r = align(run.log.samples.iter(), &cfg, Method::TwoPosition).unwrap();
        let truth = end_truth(&s, &run, &r);
        att += r.attitude.nees(&truth, 1.0).unwrap().0;
        bias += r
            .bias_nees(&run.turn_on.accel_bias, &run.turn_on.gyro_bias)
            .unwrap()
            .0;
    }
    let (att, bias) = (att / n as f64, bias / n as f64);
    eprintln!("mean NEES: attitude {att:.2} (3), bias {bias:.2} (6)");
    assert!((1.53..4.47).contains(&att), "attitude NEES {att}");
    assert!((3.92..8.08).contains(&bias), "bias NEES {bias}");
}

/// Known-attitude mode: the reference (the true attitude of position 1, stated σ 0.01°)
/// is a prior on C_1. With one position it carries the heading: σ below the reference σ
/// (the heading is now fixed, so the east gyro bias becomes observable through it), error
/// within 3σ.
#[test]
fn known_attitude_reference_fixes_one_position() {
    let (s, run, mut cfg) = two_positions(22);
    let sigma = 0.01 * DEG;
    cfg.mode = Mode::KnownAttitude {
        reference: s.attitude_at(1.0).c_b_n(),
        sigma,
    };
    let first: Vec<_> = run
        .log
        .samples
        .iter()
        .filter(|x| x.t <= STATIC_S + 1e-9)
        .copied()
        .collect();
    let r = align(first.iter(), &cfg, Method::TwoPosition).unwrap();
    let truth = s.attitude_at(first.last().unwrap().t);
    let e = r.attitude.error_against(&truth);
    let sig = r.attitude.sigma();
    assert!(sig[2] <= sigma * 1.0001, "heading σ {:.4}°", sig[2] / DEG);
    assert!(
        e[2].abs() < 3.0 * sig[2],
        "heading error {:.4}°",
        e[2] / DEG
    );
    let bs = r.bias_sigma();
    let tg = run.turn_on.gyro_bias;
    for i in 0..3 {
        assert!(r.observability[3 + i].observable, "gyro {i}");
        assert!((r.gyro_bias[i] - tg[i]).abs() < 3.0 * bs[3 + i], "gyro {i}");
    }
}
