//! `Sins15` / `Sins6` on the filter's hooks: `Ekf::predict_step` with the models'
//! `propagate_with` (Φ δx from the given step) and `propagate_covariance` (block kernel)
//! equals the dense prediction.
//!
//! # Tolerance
//!
//! As in `tests/sparse_kernel.rs`: each of the dense and the hooked `Φ P Φᵀ + Q_d` is within
//! `(n + 1) u S_ij` of the exact value, `S = |Φ||P||Φ|ᵀ + |Q_d|` (Higham §3.5, two products of
//! length n, an addition, the symmetrising average); their difference is bounded by
//! `(2n + 2) ε S_ij` with `ε = 2u`. The means are the same product `Φ x` (bit-identical).

use nalgebra::{SMatrix, SVector, Vector3};
use taraz_earth::{Earth, Geodetic};
use taraz_filter::{dense_covariance, DiscreteModel, Ekf, Gaussian, ProcessJacobian};
use taraz_sins::error_model::{ImuNoise, OperatingPoint, Sins15, Sins6};
use taraz_sins::{stationary_sensor_outputs, Attitude};

fn within_rounding<const N: usize>(
    a: &SMatrix<f64, N, N>,
    b: &SMatrix<f64, N, N>,
    p: &SMatrix<f64, N, N>,
    step: &DiscreteModel<N>,
) -> Result<(), String> {
    let ap = step.phi.abs();
    let s = ap * p.abs() * ap.transpose() + step.qd.abs();
    let k = (2 * N + 2) as f64 * f64::EPSILON;
    for i in 0..N {
        for j in 0..N {
            let d = (a[(i, j)] - b[(i, j)]).abs();
            if d > k * s[(i, j)] {
                return Err(format!("({i},{j}): |Δ| = {d:e} > {:e}", k * s[(i, j)]));
            }
        }
    }
    Ok(())
}

/// Fully populated SPD covariance with per-state scales spanning the mixed units.
fn spd<const N: usize>(scale: &SVector<f64, N>) -> SMatrix<f64, N, N> {
    let l = SMatrix::<f64, N, N>::from_fn(|i, j| {
        if j <= i {
            ((i * 7 + j * 3) as f64).sin() + if i == j { 2.0 } else { 0.0 }
        } else {
            0.0
        }
    });
    let d = SMatrix::<f64, N, N>::from_diagonal(scale);
    d * l * l.transpose() * d
}

fn point() -> (Earth, OperatingPoint) {
    let earth = Earth::default();
    let pos = Geodetic::from_degrees(34.35, 58.68, 1000.0);
    let att = Attitude::from_euler(0.3, -0.2, 2.0);
    let (f_b, _) = stationary_sensor_outputs(&earth, &pos, &att);
    (
        earth,
        OperatingPoint {
            pos,
            v_n: Vector3::new(12.0, -5.0, 0.3), // moving: every F block nonzero
            c_b_n: att.c_b_n(),
            f_b: f_b + Vector3::new(0.5, -0.3, 0.2),
        },
    )
}

#[test]
fn sins15_predict_step_equals_dense() {
    let (earth, op) = point();
    let noise = ImuNoise::isotropic(1e-3, 1e-5, 1e-5, 1e-7).unwrap();
    let m = Sins15::new(earth, noise, op);
    let scale = SVector::<f64, 15>::from_column_slice(&[
        1e-6, 1e-6, 3.0, 0.1, 0.1, 0.1, 1e-3, 1e-3, 1e-2, 1e-3, 1e-3, 1e-3, 1e-6, 1e-6, 1e-6,
    ]);
    let x = SVector::<f64, 15>::from_fn(|i, _| scale[i] * (i as f64 - 7.0) / 7.0);
    let prior = Gaussian::new(x, spd(&scale)).unwrap();
    let u = SVector::<f64, 0>::zeros();
    for dt in [0.01, 1.0, 10.0] {
        let step = m.discrete(&x, &u, dt).unwrap();
        let hooked = Ekf::default()
            .predict_step(&prior, &m, &u, dt, &step)
            .unwrap();
        assert_eq!(hooked.mean, step.phi * x, "dt {dt}");
        let dense = dense_covariance(&prior.cov, &step);
        within_rounding(&hooked.cov, &dense, &prior.cov, &step).unwrap();
        assert_eq!(hooked.cov, hooked.cov.transpose());
        // Ekf::predict goes through the same hooks with the model's own step.
        let via_predict = Ekf::default().predict(&prior, &m, &u, dt).unwrap();
        assert_eq!(via_predict, hooked);
    }
}

/// The step passed in is used as is (discretise once): a different Φ changes the mean, and
/// a Φ without the `[0 I]` bias rows falls back to the dense product (bit-identical).
#[test]
fn sins15_uses_the_given_step_and_falls_back_to_dense() {
    let (earth, op) = point();
    let noise = ImuNoise::isotropic(1e-3, 1e-5, 1e-5, 1e-7).unwrap();
    let m = Sins15::new(earth, noise, op);
    let u = SVector::<f64, 0>::zeros();
    let x = SVector::<f64, 15>::repeat(1e-3);
    let prior = Gaussian::new(x, spd(&SVector::repeat(1e-2))).unwrap();
    let mut step = m.discrete(&x, &u, 1.0).unwrap();
    step.phi[(0, 3)] += 1.0;
    let out = Ekf::default()
        .predict_step(&prior, &m, &u, 1.0, &step)
        .unwrap();
    assert_eq!(out.mean, step.phi * x);
    step.phi[(12, 3)] = 1e-3; // bias dynamics: not block triangular
    let out = Ekf::default()
        .predict_step(&prior, &m, &u, 1.0, &step)
        .unwrap();
    assert_eq!(out.cov, dense_covariance(&prior.cov, &step));
}

#[test]
fn sins6_predict_step_equals_dense_and_drops_the_control() {
    let (earth, op) = point();
    let noise = ImuNoise::isotropic(1e-3, 1e-5, 0.0, 0.0).unwrap();
    let m = Sins6::new(earth, noise, op);
    let scale = SVector::<f64, 6>::from_column_slice(&[0.1, 0.1, 0.1, 1e-3, 1e-3, 1e-2]);
    let x = SVector::<f64, 6>::from_fn(|i, _| scale[i] * (i as f64 - 2.5));
    let prior = Gaussian::new(x, spd(&scale)).unwrap();
    let u = SVector::<f64, 6>::from_fn(|i, _| 1e-3 * (i as f64 + 1.0));
    for dt in [0.01, 1.0, 10.0] {
        let step = m.discrete(&x, &u, dt).unwrap();
        let hooked = Ekf::default()
            .predict_step(&prior, &m, &u, dt, &step)
            .unwrap();
        // the control enters the nominal in the aligners, not the error mean
        assert_eq!(hooked.mean, step.phi * x);
        let dense = dense_covariance(&prior.cov, &step);
        within_rounding(&hooked.cov, &dense, &prior.cov, &step).unwrap();
        assert_eq!(hooked.cov, hooked.cov.transpose());
    }
    // `propagate` keeps the exact Φ δx + Γ U form.
    let (phi, gamma) = m.control_discrete(1.0).unwrap();
    use taraz_filter::ProcessModel;
    assert_eq!(m.propagate(&x, &u, 1.0), phi * x + gamma * u);
}

/// Van Loan straight from the filter crate leaves rounding artefacts (1e-21 … 4e-16) in the
/// exactly-zero bias rows at the paper's rest point (with bias random walks);
/// `Sins15::discrete` returns the exact `[0 I]` so that the hook takes the block kernel.
#[test]
fn sins15_discrete_has_exact_bias_rows_for_the_kernel() {
    use taraz_filter::van_loan;
    use taraz_sins::error_model::sparse::{propagate_covariance_15, Transition15};
    let earth = Earth::default();
    let pos = Geodetic::from_degrees(34.35, 58.68, 1000.0);
    let att = Attitude::from_euler_degrees(1.0, -2.0, 30.0);
    let (f_b, _) = stationary_sensor_outputs(&earth, &pos, &att);
    let op = OperatingPoint {
        pos,
        v_n: Vector3::zeros(),
        c_b_n: att.c_b_n(),
        f_b,
    };
    let noise = ImuNoise::isotropic(0.05 / 60.0, 0.05_f64.to_radians() / 60.0, 1e-6, 1e-8).unwrap();
    let m = Sins15::new(earth, noise, op);
    let (f, g, q) = m.continuous();
    let raw = van_loan(&f, &g, &q, 1.0).unwrap();
    assert!(
        Transition15::from_dense(&raw.phi).is_err(),
        "fixture should show the artefacts"
    );
    let u = SVector::<f64, 0>::zeros();
    let own = m.discrete(&SVector::zeros(), &u, 1.0).unwrap();
    let t = Transition15::from_dense(&own.phi).unwrap();
    assert_eq!(t.nav_rows, raw.phi.fixed_rows::<9>(0).into_owned());
    assert_eq!(own.qd, raw.qd);
    let scale = SVector::<f64, 15>::from_column_slice(&[
        1.9e-8, 1.6e-8, 0.1, 0.01, 0.01, 0.01, 1e-3, 1e-3, 1e-3, 0.0196, 0.0196, 0.0196, 4.8e-5,
        4.8e-5, 4.8e-5,
    ]);
    let p = spd(&scale);
    // The raw step's artefacts (up to ~4e-16 in the gyro-bias row) are at the level of Van
    // Loan's own rounding, not below it, so the hook takes the dense path there — still
    // equal to dense; Sins15's own (projected) step takes the kernel.
    within_rounding(
        &m.propagate_covariance(&p, &raw),
        &dense_covariance(&p, &raw),
        &p,
        &raw,
    )
    .unwrap();
    let hooked = m.propagate_covariance(&p, &own);
    assert_eq!(hooked, propagate_covariance_15(&p, &t, &own.qd));
    within_rounding(&hooked, &dense_covariance(&p, &own), &p, &own).unwrap();
    // artefacts far below rounding are accepted by the kernel
    let mut tiny = own;
    tiny.phi[(12, 1)] = 1e-30;
    assert!(Transition15::from_dense(&tiny.phi).is_err());
    assert_eq!(Transition15::from_dense_for(&tiny.phi, &p), Ok(t));
    // a real bias dynamics entry is not accepted
    let mut bad = raw;
    bad.phi[(12, 1)] = 1e-3;
    assert!(Transition15::from_dense_for(&bad.phi, &p).is_err());
    assert_eq!(m.propagate_covariance(&p, &bad), dense_covariance(&p, &bad));
}
