//! The reuse proof: a filter the aligners do not have — the 15-state model of eq. 16
//! augmented with three accelerometer scale-factor states — built from the public traits
//! alone (`taraz_filter::{Augmented, AugmentedNominal, ErrorState}` plus taraz-sins'
//! `Sins15`, `SinsNominal`, `ZeroVelocity`, `PositionFix`, `Strapdown`).
//!
//! Scenario: a six-position static calibration. The IMU sits at a surveyed point for
//! 60 s in each of six attitudes (each body axis up, then down), indexed by an ideal
//! turntable: between positions truth and nominal are rotated by the same body rotation
//! (as a perfect gyro integration of an instantaneous turn would do), so the attitude error
//! ε carries over unchanged. Sensors: `f̃ = (I + diag(s)) f + b_a + n_a`, `ω̃ = ω + b_g + n_g`,
//! 100 Hz, seeded white noise.
//!
//! Model: with bias-compensated but scale-uncompensated data the specific-force error is
//! `δf = diag(s) f^b + (b_a − b̂_a) + n_a`, so `δV̇` gains `C_b^n diag(f^b) s`: the coupling
//! column block of `Augmented` (rows δV), recomputed at each position; `s` is constant
//! (no random walk) and kept in the filter (`AugmentedNominal` retains it). One position
//! alone cannot separate `s` from `b_a` (both constant in body axes); the ±g pairs do.
//! Zero-velocity and position updates once per second, closed-loop feedback.

use nalgebra::{Matrix3, SMatrix, SVector, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use taraz_earth::{Earth, Geodetic};
use taraz_filter::{Augmented, AugmentedNominal, ErrorState, ProcessJacobian, UpdateOptions};
use taraz_sins::error_model::{ImuNoise, OperatingPoint, Sins15};
use taraz_sins::{
    apply_attitude_error, attitude_error, stationary_sensor_outputs, Attitude, Increments,
    NavState, PositionFix, SinsNominal, Strapdown, ZeroVelocity,
};

type Nominal18 = AugmentedNominal<SinsNominal, 15, 3, 18>;
type Model18 = Augmented<Sins15, 15, 12, 3, 18>;

const RATE_HZ: usize = 100;
const DWELL_S: usize = 60;

#[test]
fn accelerometer_scale_factors_are_estimated_by_an_augmented_sins15() {
    let earth = Earth::default();
    let pos = Geodetic::from_degrees(34.35, 58.68, 1000.0);
    let dt = 1.0 / RATE_HZ as f64;

    // Truth: scale factors (ppm), accelerometer and gyro biases.
    let scale = Vector3::new(400e-6, -600e-6, 900e-6);
    let b_a = Vector3::new(2e-3, -1e-3, 1.5e-3);
    let deg_h = std::f64::consts::PI / 180.0 / 3600.0;
    let b_g = Vector3::new(0.02, -0.03, 0.01) * deg_h;
    // White noise: VRW 0.02 m/s/√h, ARW 0.01 °/√h (per-sample σ = density/√dt).
    let vrw = 0.02 / 60.0;
    let arw = 0.01_f64.to_radians() / 60.0;
    let noise = ImuNoise::isotropic(vrw, arw, 0.0, 0.0).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let na = Normal::new(0.0, vrw / dt.sqrt()).unwrap();
    let ng = Normal::new(0.0, arw / dt.sqrt()).unwrap();

    // Six positions: z down/up, x up/down, y up/down (yaw 30° throughout).
    let yaw = 30f64.to_radians();
    let half = std::f64::consts::FRAC_PI_2;
    let positions = [
        Attitude::from_euler(0.0, 0.0, yaw),
        Attitude::from_euler(std::f64::consts::PI, 0.0, yaw),
        Attitude::from_euler(0.0, half, yaw),
        Attitude::from_euler(0.0, -half, yaw),
        Attitude::from_euler(half, 0.0, yaw),
        Attitude::from_euler(-half, 0.0, yaw),
    ];

    // Initial nominal: attitude off by ε₀, biases unknown (0), scale unknown (0).
    let eps0 = Vector3::new(3e-4, -2e-4, 2e-3);
    let mut truth_att = positions[0];
    let nominal = SinsNominal::new(NavState::at_rest(
        pos,
        apply_attitude_error(&truth_att, &eps0),
    ));
    let sigma0 = SVector::<f64, 18>::from_column_slice(&[
        1e-7,
        1e-7,
        1.0, // δr: rad, rad, m
        0.01,
        0.01,
        0.01, // δV, m/s
        1e-3,
        1e-3,
        5e-3, // ε, rad
        5e-3,
        5e-3,
        5e-3, // b_a, m/s²
        0.1 * deg_h,
        0.1 * deg_h,
        0.1 * deg_h, // b_g, rad/s
        2e-3,
        2e-3,
        2e-3, // s
    ]);
    let p0 = SMatrix::<f64, 18, 18>::from_diagonal(&sigma0.component_mul(&sigma0));
    let mut es = ErrorState::new(Nominal18::new(nominal), p0).unwrap();

    let sd = Strapdown::new(earth);
    let zupt = ZeroVelocity { sigma_m_s: 1e-3 };
    let fix = PositionFix::from_metres(pos, Vector3::new(0.1, 0.1, 0.1), &earth);
    let opts = UpdateOptions::default();
    let u = SVector::<f64, 0>::zeros();

    for (k, next) in positions.iter().enumerate() {
        if k > 0 {
            // Turntable: the same body rotation R for truth and nominal (ε unchanged).
            let r = truth_att.inverse().compose(next);
            truth_att = *next;
            let n = &mut es.nominal.inner.nav;
            n.attitude = n.attitude.compose(&r);
        }
        let (f_true, w_true) = stationary_sensor_outputs(&earth, &pos, &truth_att);
        // Model at this position, cached for the dwell (F is constant at rest).
        let nav = es.nominal.inner.nav;
        let c = nav.attitude.c_b_n();
        let f_hat = f_true; // ≈ the compensated specific force (errors are 2nd order in F)
        let op = OperatingPoint {
            pos: nav.pos,
            v_n: Vector3::zeros(),
            c_b_n: c,
            f_b: f_hat,
        };
        let mut coupling = SMatrix::<f64, 15, 3>::zeros();
        coupling
            .fixed_view_mut::<3, 3>(3, 0)
            .copy_from(&(c * Matrix3::from_diagonal(&f_hat)));
        let model = Model18::new(Sins15::new(earth, noise, op), coupling, SVector::zeros());
        let step = model.discrete(&es.error.mean, &u, 1.0).unwrap();

        let mut prev: Option<Increments> = None;
        for _second in 0..DWELL_S {
            let mut nav = es.nominal.inner.nav;
            for _ in 0..RATE_HZ {
                let n_a = Vector3::from_fn(|_, _| na.sample(&mut rng));
                let n_g = Vector3::from_fn(|_, _| ng.sample(&mut rng));
                let f_meas = f_true + scale.component_mul(&f_true) + b_a + n_a;
                let w_meas = w_true + b_g + n_g;
                let raw = Increments::from_rates(&f_meas, &w_meas, dt);
                let inc = es.nominal.inner.compensate(&raw);
                nav = sd.step_increments(&nav, &inc, prev.as_ref()).unwrap();
                prev = Some(inc);
            }
            let mut next_nominal = es.nominal;
            next_nominal.inner.nav = nav;
            es = es
                .predict_model(next_nominal, &model, &u, 1.0, &step)
                .unwrap();
            let (upd, report) = es.update_with(&zupt, &opts).unwrap();
            assert!(report.is_applied());
            let (upd, report) = upd.update_with(&fix, &opts).unwrap();
            assert!(report.is_applied());
            es = upd.inject();
        }
    }

    let std = es.error.std();
    let est_scale: Vector3<f64> = es.error.mean.fixed_rows::<3>(15).into_owned();
    let n = es.nominal.inner;
    let att_err = attitude_error(&n.nav.attitude, &truth_att);
    println!(
        "scale est {:?} truth {:?} σ {:?}",
        est_scale.transpose(),
        scale.transpose(),
        std.fixed_rows::<3>(15).transpose()
    );
    println!(
        "b_a est {:?} truth {b_a:?} σ {:?}",
        n.accel_bias,
        std.fixed_rows::<3>(9).transpose()
    );
    println!(
        "b_g est {:?} truth {b_g:?} σ {:?}",
        n.gyro_bias,
        std.fixed_rows::<3>(12).transpose()
    );
    println!(
        "ε {att_err:?} σ {:?}; v {:?}",
        std.fixed_rows::<3>(6).transpose(),
        n.nav.v_n.transpose()
    );
    for i in 0..3 {
        // the scale factors are estimated: within 3σ, and σ far below the prior 2000 ppm
        assert!(
            (est_scale[i] - scale[i]).abs() < 3.0 * std[15 + i],
            "scale {i}"
        );
        assert!(
            std[15 + i] < 0.05 * scale[i].abs(),
            "scale {i} σ {}",
            std[15 + i]
        );
        // the 15-state part: bias and attitude errors consistent with their σ
        assert!(
            (n.accel_bias[i] - b_a[i]).abs() < 3.0 * std[9 + i],
            "b_a {i}"
        );
        assert!(
            (n.gyro_bias[i] - b_g[i]).abs() < 3.0 * std[12 + i],
            "b_g {i}"
        );
        assert!(att_err[i].abs() < 3.0 * std[6 + i], "ε {i}");
        assert!(n.nav.v_n[i].abs() < 3.0 * std[3 + i].max(1e-3), "v {i}");
    }
    // and the accelerometer biases are resolved well below their prior (5e-3 m/s²)
    assert!(std.fixed_rows::<3>(9).max() < 1e-4);
}
