//! Multi-position alignment: four static positions at headings 0/90/180/270° joined by
//! 20-s turns about the vertical (taraz-imu's exact pose-schedule truth), tactical grade,
//! lat 45°; compared with the two-position method (first and last position only) on the
//! same log.

use nalgebra::Vector3;
use taraz_align::multi_position::{find_positions, solve_positions};
use taraz_align::{align, AlignConfig, AlignResult, Method, Mode, Priors};
use taraz_earth::Geodetic;
use taraz_imu::sim::{PoseRun, PoseScenario, PoseSchedule};
use taraz_imu::units::{DEG, DEG_PER_H, DEG_PER_SQRT_H, MICRO_G, MPS_PER_SQRT_H};
use taraz_imu::ImuErrorSpec;
use taraz_scenario::white_noise;
use taraz_sins::Attitude;

const ARW_DEG_SQRT_H: f64 = 0.03;
const VRW_M_S_SQRT_H: f64 = 0.05;
const STATIC_S: f64 = 120.0;
const TURN_S: f64 = 20.0;
const HEADINGS_DEG: [f64; 4] = [0.0, 90.0, 180.0, 270.0];

/// Headings 0/90/180/270° (roll 0.5°, pitch −0.3°), 120 s each; gyro bias 1 °/h and
/// accelerometer bias 100 µg on every axis, priors 3 °/h and 1000 µg.
fn four_positions(seed: u64) -> (PoseScenario, PoseRun, AlignConfig) {
    let site = Geodetic::from_degrees(45.0, 10.0, 100.0);
    let poses = HEADINGS_DEG
        .iter()
        .map(|h| Attitude::from_euler_degrees(0.5, -0.3, *h))
        .collect();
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

fn end_truth(s: &PoseScenario, run: &PoseRun) -> Attitude {
    s.attitude_at(run.log.samples.last().unwrap().t)
}

/// Heading σ the white noise allows when the positions separate heading from the
/// horizontal gyro bias: the Schur complement of the bias in the information of the
/// horizontal gyro means, ω̄_k = R(ψ_k)ᵀ (Ω cos L, 0) + b_h, whose heading derivative is
/// Ω cos L · u_k (u_k a unit vector turning with ψ_k):
/// I_ψ = (Ω cos L / ARW)² (Σ T_k − |Σ T_k u_k|² / Σ T_k).
fn heading_floor(cfg: &AlignConfig, durations_headings: &[(f64, f64)]) -> f64 {
    let wh = cfg.earth.omega_ie * cfg.position.lat.cos();
    let arw = ARW_DEG_SQRT_H * DEG_PER_SQRT_H;
    let total: f64 = durations_headings.iter().map(|(t, _)| t).sum();
    let sum_u = durations_headings
        .iter()
        .fold(nalgebra::Vector2::zeros(), |a, (t, psi)| {
            a + nalgebra::Vector2::new(-psi.sin(), -psi.cos()) * *t
        });
    let info = (wh / arw).powi(2) * (total - sum_u.norm_squared() / total);
    info.powf(-0.5)
}

/// All four positions found and used; heading σ at the white-noise floor of all four
/// (Σ T u = 0: ARW/√ΣT/(Ω cos L)) and twice below the two-position σ of the same log
/// (positions 0° and 270°: I_ψ ∝ T₁ + T₄ − (T₁² + T₄²)/(T₁ + T₄), a quarter of the
/// four-position value), both within 10 % of their floors. (Measured a few % *below*:
/// across each gap the accelerometers see gravity turn with the Earth by Ω Δt in the
/// gyros' frame, the inertial-frame alignment's principle, a little heading information
/// the gyro floor leaves out: ≈ 1.2° from the three 22-s gaps here, which with 0.45°
/// gives 0.42°.) Heading and horizontal gyro biases within 3σ; the
/// horizontal gyro biases observable; the structural analysis: rank 9 (every parameter).
#[test]
fn four_positions_beat_two() {
    let (s, run, cfg) = four_positions(31);
    let multi = align(run.log.samples.iter(), &cfg, Method::MultiPosition).unwrap();
    let two = align(run.log.samples.iter(), &cfg, Method::TwoPosition).unwrap();
    assert_eq!(multi.method, Method::MultiPosition);
    assert_eq!(multi.diagnostics.updates, 4, "positions used");
    assert_eq!(two.diagnostics.updates, 2);
    assert_eq!(multi.positions.len(), 4);
    assert_eq!(two.positions.len(), 2);
    let truth = end_truth(&s, &run);
    let positions = find_positions(&cfg, &run.log.samples).unwrap();
    assert_eq!(positions.len(), 4);
    let dh: Vec<(f64, f64)> = positions
        .iter()
        .zip(HEADINGS_DEG)
        .map(|(p, h)| (p.duration, h * DEG))
        .collect();
    let floor4 = heading_floor(&cfg, &dh);
    let floor2 = heading_floor(&cfg, &[dh[0], dh[3]]);
    let (s4, s2) = (multi.attitude.sigma()[2], two.attitude.sigma()[2]);
    let e4 = multi.attitude.error_against(&truth);
    eprintln!(
        "heading σ: four {:.3}° (floor {:.3}°), two {:.3}° (floor {:.3}°); error four {:.3}°",
        s4 / DEG,
        floor4 / DEG,
        s2 / DEG,
        floor2 / DEG,
        e4[2] / DEG
    );
    assert!((s4 / floor4 - 1.0).abs() < 0.1, "four: {s4} vs {floor4}");
    assert!((s2 / floor2 - 1.0).abs() < 0.1, "two: {s2} vs {floor2}");
    assert!(s2 / s4 > 1.8, "two/four σ ratio {:.2} (theory 2)", s2 / s4);
    assert!(e4[2].abs() < 3.0 * s4, "heading error {:.3}°", e4[2] / DEG);
    let bs = multi.bias_sigma();
    let bs2 = two.bias_sigma();
    let tg = run.turn_on.gyro_bias;
    for i in 0..2 {
        assert!(multi.observability[3 + i].observable, "gyro {i}");
        assert!(
            (multi.gyro_bias[i] - tg[i]).abs() < 3.0 * bs[3 + i],
            "gyro {i}"
        );
        assert!(
            bs[3 + i] < bs2[3 + i],
            "gyro {i} σ {} not below two-position {}",
            bs[3 + i],
            bs2[3 + i]
        );
    }
    let sol = solve_positions(&cfg, &run.log.samples, &positions).unwrap();
    assert_eq!(sol.structure.rank, 9, "{:?}", sol.structure.unobservable);
    assert!(sol.structure.observable.iter().all(|o| *o));
    // each position's attitude against the truth in the middle of its span
    for (k, p) in multi.positions.iter().enumerate() {
        let t = run.log.samples[0].t + 0.5 * (p.span.0 + p.span.1);
        let e = p.attitude.error_against(&s.attitude_at(t));
        let truth_heading = s.attitude_at(t).euler().to_vector()[2];
        let want = HEADINGS_DEG[k] * DEG;
        let d = (truth_heading - want + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
            - std::f64::consts::PI;
        assert!(d.abs() < 1e-6, "position {k} span is not the pose");
        assert!(
            e[2].abs() < 4.0 * p.attitude.sigma()[2],
            "position {k}: {e:?}"
        );
    }
}

/// One position (the log cut to the first pose, heading 0°: body x north, y east): the
/// structural analysis finds three unobservable directions (rank 6 of 9) — tilt with the
/// horizontal accelerometer biases, heading with the *east* gyro bias b_gy — while the
/// north gyro b_gx (it sees Ω cos L) and the vertical biases stay observable. Turning to
/// 90° and on makes all nine observable (see `four_positions_beat_two`).
#[test]
fn one_position_leaves_heading_unobservable() {
    let (_, run, cfg) = four_positions(32);
    let first: Vec<_> = run
        .log
        .samples
        .iter()
        .filter(|x| x.t <= STATIC_S + 1e-9)
        .copied()
        .collect();
    let positions = find_positions(&cfg, &first).unwrap();
    assert_eq!(positions.len(), 1);
    let sol = solve_positions(&cfg, &first, &positions).unwrap();
    eprintln!("one position: {:?}", sol.structure);
    assert_eq!(sol.structure.rank, 6);
    assert_eq!(sol.structure.unobservable.len(), 3);
    let ob = sol.structure.observable;
    let names = taraz_align::multi_position::PARAMETER_NAMES;
    let hidden = ["eps_n", "eps_e", "eps_d", "b_ax", "b_ay", "b_gy"];
    for (k, name) in names.iter().enumerate() {
        assert_eq!(
            ob[k],
            !hidden.contains(name),
            "{name}: hidden part {:.3}",
            sol.structure.hidden[k]
        );
    }
}

/// The covariance is a claim: over 30 seeds the mean NEES of the end attitude (3 dof),
/// of the biases (6 dof, all observable) and of every position's attitude lies in the
/// two-sided 99.9 % band of a mean of 30 χ² values (`taraz_filter::nees_band`).
#[test]
fn nees_over_seeds() {
    let n = 30;
    let (mut att, mut bias) = (0.0, 0.0);
    let mut per_position = [0.0; 4];
    for seed in 0..n {
        let (s, run, cfg) = four_positions(300 + seed);
        let r: AlignResult = align(run.log.samples.iter(), &cfg, Method::MultiPosition).unwrap();
        att += r.attitude.nees(&end_truth(&s, &run), 1.0).unwrap().0;
        let (bn, dim) = r
            .bias_nees(&run.turn_on.accel_bias, &run.turn_on.gyro_bias)
            .unwrap();
        assert_eq!(dim, 6);
        bias += bn;
        for (k, p) in r.positions.iter().enumerate() {
            let t = run.log.samples[0].t + 0.5 * (p.span.0 + p.span.1);
            per_position[k] += p.attitude.nees(&s.attitude_at(t), 1.0).unwrap().0;
        }
    }
    let nf = n as f64;
    let band3 = taraz_filter::nees_band(3, n as usize, 0.999).unwrap();
    let band6 = taraz_filter::nees_band(6, n as usize, 0.999).unwrap();
    let (att, bias) = (att / nf, bias / nf);
    eprintln!(
        "mean NEES: end attitude {att:.2} {band3:?}, bias {bias:.2} {band6:?}, positions {:?}",
        per_position.map(|v| v / nf)
    );
    assert!(band3.0 < att && att < band3.1, "attitude NEES {att}");
    assert!(band6.0 < bias && bias < band6.1, "bias NEES {bias}");
    for (k, v) in per_position.iter().enumerate() {
        let v = v / nf;
        assert!(band3.0 < v && v < band3.1, "position {k} NEES {v}");
    }
}

/// `align_log` on the turning log: the static methods refuse it (`Moving`, naming the
/// inertial method), the position and inertial methods take the whole log and record the
/// detector's verdict (not static).
#[test]
fn align_log_takes_the_whole_log_for_moving_methods() {
    use taraz_align::{align_log, AlignError};
    let (_, run, cfg) = four_positions(33);
    match align_log(&run.log, &cfg, Method::Traditional) {
        Err(e @ AlignError::Moving { .. }) => {
            assert!(e.to_string().contains("--method inertial"), "{e}")
        }
        other => panic!("expected Moving, got {other:?}"),
    }
    for m in [Method::TwoPosition, Method::MultiPosition] {
        let r = align_log(&run.log, &cfg, m).unwrap();
        assert_eq!(r.diagnostics.input_static, Some(false), "{m:?}");
        assert_eq!(r.diagnostics.samples, run.log.samples.len(), "{m:?}");
        assert_eq!(r.diagnostics.span_start, 0.0);
    }
    assert_eq!(
        align_log(&run.log, &cfg, Method::MultiPosition)
            .unwrap()
            .positions
            .len(),
        4
    );
}
