//! RTS smoother vs batch least squares, error-state filter vs direct filter, numeric
//! Jacobian vs analytic derivatives.

use approx::assert_relative_eq;
use nalgebra::{
    Matrix1, Matrix1x2, Matrix2, Matrix2x3, Matrix3, SMatrix, SVector, Vector1, Vector2, Vector3,
};
use taraz_filter::*;

/// With Q = 0 every smoothed state uses all data: xˢ_k = Φᵏ x̂₀ and Pˢ_k = Φᵏ P₀ Φᵏᵀ with
/// (x̂₀, P₀) the batch weighted-least-squares solution over all measurements (prior
/// included). Tolerance 1e-9 relative: normal equations and the smoother's inverse of
/// P⁻ each square a condition number ~1e3.
#[test]
fn rts_with_zero_q_equals_batch_over_all_data() {
    let dt = 0.2;
    let phi = Matrix2::new(1.0, dt, 0.0, 1.0);
    let process = LinearDiscrete::new(phi, Matrix2::zeros());
    let sensor = LinearMeasurement {
        h: Matrix1x2::new(1.0, 0.0),
        r: Matrix1::new(0.25),
    };
    let (m0, p0) = (Vector2::new(0.0, 0.0), Matrix2::new(10.0, 0.0, 0.0, 10.0));
    let kf = Kf::default();
    let none = SVector::<f64, 0>::zeros();
    let mut s = Gaussian::new(m0, p0).unwrap();
    let mut rts = RtsSmoother::new();
    let mut info = p0.try_inverse().unwrap();
    let mut rhs = info * m0;
    let mut powers = vec![];
    let mut phi_k = Matrix2::identity();
    for k in 1..=40 {
        let z = Vector1::new(1.0 + 0.7 * k as f64 * dt + 0.3 * (k as f64).sin());
        let prior = kf.predict(&s, &process, &none).unwrap();
        s = kf.update(&prior, &sensor, &z).unwrap().state;
        rts.push(prior, s, phi);
        phi_k = phi * phi_k;
        powers.push(phi_k);
        let a = sensor.h * phi_k;
        info += a.transpose() * a / 0.25;
        rhs += a.transpose() * z / 0.25;
    }
    let p_ls = info.try_inverse().unwrap();
    let x_ls = p_ls * rhs;
    let smoothed = rts.smooth().unwrap();
    for (sm, pk) in smoothed.iter().zip(&powers) {
        assert_relative_eq!(sm.mean, pk * x_ls, max_relative = 1e-9);
        assert_relative_eq!(sm.cov, pk * p_ls * pk.transpose(), max_relative = 1e-9);
    }
    assert!(rts_smooth::<f64, 2>(&[]).unwrap().is_empty());
}

#[derive(Clone, Debug, PartialEq)]
struct Nominal(Vector3<f64>);
/// δx = nominal − true → corrected nominal = nominal − δx̂.
impl Inject<3> for Nominal {
    fn inject(&mut self, delta: &Vector3<f64>) {
        self.0 -= delta;
    }
}

/// For a linear system the error-state filter with injection after every update is the
/// same estimator as the direct Kalman filter: nominal = direct mean, same covariance
/// (rounding differs by reassociation only: 1e-12 relative).
#[test]
fn error_state_equals_direct_filter_on_linear_system() {
    let dt = 0.1;
    let phi = Matrix3::new(1.0, dt, 0.5 * dt * dt, 0.0, 1.0, dt, 0.0, 0.0, 0.98);
    let qd = Matrix3::from_diagonal(&Vector3::new(1e-6, 1e-5, 1e-4));
    let h = Matrix2x3::new(1.0, 0.0, 0.0, 0.0, 0.0, 1.0);
    let r = Matrix2::from_diagonal(&Vector2::new(0.01, 0.04));
    let x0 = Vector3::new(0.5, -0.2, 0.1);
    let p0 = Matrix3::identity();
    let opts = UpdateOptions::default();
    let mut direct = Gaussian::new(x0, p0).unwrap();
    let mut es = ErrorState::new(Nominal(x0), p0).unwrap();
    let step = DiscreteModel { phi, qd };
    for k in 0..200 {
        let t = k as f64 * dt;
        let z = Vector2::new(t.sin(), 0.3 * t.cos());
        direct = predict_discrete(&direct, &phi, &qd, None).unwrap();
        direct = update_linear(&direct, &z, &(h * direct.mean), &h, &r, &opts)
            .unwrap()
            .state;
        let nominal = Nominal(phi * es.nominal.0);
        es = es.predict(nominal, &step).unwrap();
        // residual in the error convention: ẑ(nominal) − z ≈ H δx.
        let residual = h * es.nominal.0 - z;
        let (next, report) = es.update_and_inject(&residual, &h, &r, &opts).unwrap();
        assert!(report.is_applied());
        es = next;
        assert_eq!(es.error.mean, Vector3::zeros());
    }
    assert_relative_eq!(es.nominal.0, direct.mean, max_relative = 1e-12);
    assert_relative_eq!(es.error.cov, direct.cov, max_relative = 1e-12);

    // update without injection keeps the nominal and carries the error mean;
    // inject_with_reset applies the reset Jacobian.
    let (upd, _) = es.update(&Vector2::new(0.1, 0.0), &h, &r, &opts).unwrap();
    assert_eq!(upd.nominal, es.nominal);
    assert!(upd.error.mean.norm() > 0.0);
    let reset = Matrix3::identity() * 2.0;
    let inj = upd.inject_with_reset(&reset).unwrap();
    assert_relative_eq!(
        inj.nominal.0,
        upd.nominal.0 - upd.error.mean,
        max_relative = 1e-15
    );
    assert_relative_eq!(inj.error.cov, upd.error.cov * 4.0, max_relative = 1e-15);
}

/// A gated error-state update leaves nominal and error untouched.
#[test]
fn error_state_gate_rejection_keeps_state() {
    let es = ErrorState::new(Nominal(Vector3::zeros()), Matrix3::identity()).unwrap();
    let h = SMatrix::<f64, 1, 3>::new(1.0, 0.0, 0.0);
    let opts = UpdateOptions::default().with_gate(Gate::Probability(0.999));
    let (out, report) = es
        .update_and_inject(&Vector1::new(100.0), &h, &Matrix1::new(1.0), &opts)
        .unwrap();
    assert!(!report.is_applied());
    assert_eq!(out, es);
}

/// Central differences against analytic Jacobians of smooth nonlinear maps. Expected
/// error with h = ∛ε·scale: O(h²) truncation + O(ε/h) rounding ≈ 1e-10 relative; 1e-8
/// leaves margin for the larger third derivatives here.
#[test]
fn numeric_jacobian_matches_analytic() {
    let f = |x: &Vector3<f64>| Vector2::new(x[0].sin() * x[1], (x[2] * x[0]).exp() + x[1] * x[1]);
    let jac = |x: &Vector3<f64>| {
        SMatrix::<f64, 2, 3>::new(
            x[0].cos() * x[1],
            x[0].sin(),
            0.0,
            x[2] * (x[2] * x[0]).exp(),
            2.0 * x[1],
            x[0] * (x[2] * x[0]).exp(),
        )
    };
    for x in [
        Vector3::new(0.3, -1.2, 0.7),
        Vector3::new(0.0, 0.0, 0.0),
        Vector3::new(2.0, 50.0, -0.1),
    ] {
        let num = numeric_jacobian(f, &x, &Vector3::repeat(1.0));
        let ana = jac(&x);
        assert_relative_eq!(num, ana, epsilon = 1e-8, max_relative = 1e-8);
    }
    // Large-magnitude state (e.g. 6.4e6 m): the step scales with |x|.
    let g = |x: &Vector1<f64>| Vector1::new(x[0] * x[0] / 1e6);
    let x = Vector1::new(6.4e6);
    let num = numeric_jacobian(g, &x, &Vector1::new(1.0));
    assert_relative_eq!(num[0], 2.0 * 6.4e6 / 1e6, max_relative = 1e-9);
}
