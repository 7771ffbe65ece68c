//! Closed-form predict/update cases, covariance forms, sequential updates, gating, errors.

use approx::assert_relative_eq;
use nalgebra::{
    Cholesky, Matrix1, Matrix1x2, Matrix2, Matrix2x3, Matrix3, SMatrix, SVector, Vector1, Vector2,
    Vector3,
};
use taraz_filter::*;

fn opts() -> UpdateOptions {
    UpdateOptions::default()
}

/// Scalar: x = 1, P = 4; Φ = 2, Q_d = 1, B·u = 0.5 → x⁻ = 2.5, P⁻ = 17.
/// z = 3.5, H = 1, R = 1 → S = 18, K = 17/18, x⁺ = 2.5 + 17/18, P⁺ = 17/18, NIS = 1/18.
#[test]
fn scalar_closed_form() {
    let s = Gaussian::new(Vector1::new(1.0), Matrix1::new(4.0)).unwrap();
    let p = predict_discrete(
        &s,
        &Matrix1::new(2.0),
        &Matrix1::new(1.0),
        Some(&Vector1::new(0.5)),
    )
    .unwrap();
    assert_eq!(p.mean[0], 2.5);
    assert_eq!(p.cov[0], 17.0);
    for o in [opts(), opts().short_form(), opts().sequential()] {
        let u = update_linear(
            &p,
            &Vector1::new(3.5),
            &p.mean,
            &Matrix1::new(1.0),
            &Matrix1::new(1.0),
            &o,
        )
        .unwrap();
        // A handful of roundings on O(1) numbers; the covariance forms compute 1 − K =
        // 1/18, a cancellation that amplifies rounding by 18 (→ ~20 ulp).
        assert_relative_eq!(u.state.mean[0], 2.5 + 17.0 / 18.0, max_relative = 1e-15);
        assert_relative_eq!(u.state.cov[0], 17.0 / 18.0, max_relative = 1e-14);
        assert_relative_eq!(u.report.nis, 1.0 / 18.0, max_relative = 1e-15);
        assert_eq!(u.report.s[0], 18.0);
        assert_eq!(u.report.innovation[0], 1.0);
        assert!(u.report.is_applied());
    }
    // The prior is untouched (pure functions).
    assert_eq!(p.cov[0], 17.0);
}

/// 2-D: P = diag(4, 9), H = [1, 1], R = 1 → S = 14, K = [4, 9]/14, ν = 2:
/// x⁺ = [8, 18]/14, P⁺ = P − K S Kᵀ = [[4 − 16/14, −36/14], [−36/14, 9 − 81/14]].
/// Predict with Φ = [[1, 1], [0, 1]]: P⁻ = Φ P Φᵀ = [[13, 9], [9, 9]].
#[test]
fn two_d_closed_form() {
    let s = Gaussian::new(
        Vector2::zeros(),
        Matrix2::from_diagonal(&Vector2::new(4.0, 9.0)),
    )
    .unwrap();
    let h = Matrix1x2::new(1.0, 1.0);
    let expected_p = Matrix2::new(
        4.0 - 16.0 / 14.0,
        -36.0 / 14.0,
        -36.0 / 14.0,
        9.0 - 81.0 / 14.0,
    );
    for o in [
        opts(),
        opts().short_form(),
        opts().sequential(),
        opts().sequential().short_form(),
    ] {
        let u = update_linear(
            &s,
            &Vector1::new(2.0),
            &Vector1::new(0.0),
            &h,
            &Matrix1::new(1.0),
            &o,
        )
        .unwrap();
        assert_relative_eq!(
            u.state.mean,
            Vector2::new(8.0, 18.0) / 14.0,
            max_relative = 1e-15
        );
        assert_relative_eq!(u.state.cov, expected_p, max_relative = 1e-14);
        assert_relative_eq!(u.report.nis, 4.0 / 14.0, max_relative = 1e-15);
    }
    let phi = Matrix2::new(1.0, 1.0, 0.0, 1.0);
    let p = predict_discrete(&s, &phi, &Matrix2::zeros(), None).unwrap();
    assert_eq!(p.cov, Matrix2::new(13.0, 9.0, 9.0, 9.0));
}

/// Deterministic pseudo-random numbers for the tests (SplitMix64), in [-1, 1).
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }
    fn mat<const R: usize, const C: usize>(&mut self) -> SMatrix<f64, R, C> {
        SMatrix::from_fn(|_, _| self.next())
    }
    fn spd<const N: usize>(&mut self) -> SMatrix<f64, N, N> {
        let a = self.mat::<N, N>();
        a * a.transpose() + SMatrix::identity()
    }
}

/// On well-conditioned problems (cond(P), cond(S) ≲ 10) all forms agree to ~1e-13
/// relative (a few dozen roundings), and sequential equals batch for diagonal R.
#[test]
fn forms_agree_when_well_conditioned() {
    let mut rng = Rng(7);
    for _ in 0..50 {
        let s = Gaussian::new(rng.mat::<5, 1>(), rng.spd::<5>()).unwrap();
        let h = rng.mat::<3, 5>();
        let r = SMatrix::<f64, 3, 3>::from_diagonal(&rng.mat::<3, 1>().map(|v| 1.0 + v.abs()));
        let z = rng.mat::<3, 1>();
        let zp = h * s.mean;
        let j = update_linear(&s, &z, &zp, &h, &r, &opts()).unwrap();
        for o in [
            opts().short_form(),
            opts().sequential(),
            opts().sequential().short_form(),
        ] {
            let k = update_linear(&s, &z, &zp, &h, &r, &o).unwrap();
            assert_relative_eq!(
                k.state.mean,
                j.state.mean,
                epsilon = 1e-13,
                max_relative = 1e-12
            );
            assert_relative_eq!(
                k.state.cov,
                j.state.cov,
                epsilon = 1e-13,
                max_relative = 1e-12
            );
            // same innovation and S; the sequential NIS is the sum of the scalar NIS,
            // equal to νᵀ S⁻¹ ν up to rounding
            assert_eq!(k.report.innovation, j.report.innovation);
            assert_eq!(k.report.s, j.report.s);
            assert_eq!(k.report.outcome, j.report.outcome);
            assert_relative_eq!(k.report.nis, j.report.nis, max_relative = 1e-12);
        }
        // Information-form identity: (P⁺)⁻¹ = P⁻¹ + Hᵀ R⁻¹ H.
        let info = s.cov.try_inverse().unwrap() + h.transpose() * r.try_inverse().unwrap() * h;
        assert_relative_eq!(
            j.state.cov * info,
            SMatrix::<f64, 5, 5>::identity(),
            epsilon = 1e-12
        );
    }
}

fn min_eig_sym(p: &Matrix3<f64>) -> f64 {
    let e = nalgebra::linalg::SymmetricEigen::new(taraz_filter::symmetrize(p)).eigenvalues;
    e.iter().cloned().fold(f64::INFINITY, f64::min)
}

/// Joseph stays positive definite where the short form loses it.
///
/// (a) A deliberately suboptimal gain K = [1.9, 0.5]ᵀ for H = [1, 0], P = I,
/// R = 1e-4: the short form (I − KH)P = [[−0.9, 0], [−0.5, 1]] is asymmetric and has a
/// negative diagonal (it is only valid for the optimal gain); Joseph gives the true
/// covariance of x + K(z − Hx), a sum of PSD terms.
///
/// (b) Optimal gain, near-perfect nearly collinear measurements (after Grewal & Andrews,
/// *Kalman Filtering*, "ill-conditioned" example): P = I₃, H = [[1,1,1],[1,1,1+δ]],
/// R = δ² I, δ = 1e-6. The true posterior is PD (smallest eigenvalue ~1e-13). The short
/// form cancels catastrophically: asymmetry ~1e-11 and a negative eigenvalue ~−3e-11,
/// Cholesky fails; the (batch) Joseph form stays symmetric and Cholesky succeeds.
#[test]
fn joseph_stays_psd_where_short_form_fails() {
    // (a)
    let s = Gaussian::new(Vector2::zeros(), Matrix2::identity()).unwrap();
    let h = Matrix1x2::new(1.0, 0.0);
    let r = Matrix1::new(1e-4);
    let k = SMatrix::<f64, 2, 1>::new(1.9, 0.5);
    let nu = Vector1::new(0.1);
    let short = update_with_gain(&s, &nu, &h, &r, &k, CovarianceUpdate::Short).unwrap();
    let joseph = update_with_gain(&s, &nu, &h, &r, &k, CovarianceUpdate::Joseph).unwrap();
    assert!(short.cov[(0, 0)] < 0.0);
    assert!((short.cov - short.cov.transpose()).amax() > 0.1);
    assert!(Cholesky::new(short.cov).is_none());
    assert!(joseph.is_positive_definite());
    // Joseph = exact covariance of (I − KH)x + K v: [[0.81 + 3.61e-4, 0.45 + 9.5e-5], [.., 1.25 + 2.5e-5]].
    assert_relative_eq!(
        joseph.cov,
        Matrix2::new(0.81 + 3.61e-4, 0.45 + 9.5e-5, 0.45 + 9.5e-5, 1.25 + 2.5e-5),
        max_relative = 1e-14
    );

    // (b)
    let d = 1e-6;
    let s = Gaussian::new(Vector3::zeros(), Matrix3::identity()).unwrap();
    let h = Matrix2x3::new(1.0, 1.0, 1.0, 1.0, 1.0, 1.0 + d);
    let r = Matrix2::identity() * d * d;
    let z = Vector2::zeros();
    let short = update_linear(&s, &z, &z, &h, &r, &opts().short_form())
        .unwrap()
        .state;
    let joseph = update_linear(&s, &z, &z, &h, &r, &opts()).unwrap().state;
    assert!((short.cov - short.cov.transpose()).amax() > 1e-13);
    assert!(min_eig_sym(&short.cov) < 0.0);
    assert!(Cholesky::new(short.cov).is_none());
    assert_eq!(joseph.cov, joseph.cov.transpose());
    assert!(joseph.is_positive_definite());
    assert!(min_eig_sym(&joseph.cov) > 0.0);
}

/// χ² gate: an outlier is reported as rejected with its NIS and threshold, and the
/// returned state equals the prior; an inlier passes.
#[test]
fn gating_rejects_outlier_and_keeps_state() {
    let s = Gaussian::new(Vector2::new(1.0, 2.0), Matrix2::identity()).unwrap();
    let h = Matrix1x2::new(1.0, 0.0);
    let r = Matrix1::new(1.0);
    let o = opts().with_gate(Gate::Probability(0.99));
    // S = 2; ν = 10 → NIS = 50 > χ²_{0.99}(1) = 6.635.
    let u = update_linear(&s, &Vector1::new(11.0), &Vector1::new(1.0), &h, &r, &o).unwrap();
    match u.report.outcome {
        UpdateOutcome::Rejected { nis, threshold } => {
            assert_relative_eq!(nis, 50.0, max_relative = 1e-15);
            assert!((threshold - 6.635).abs() < 5e-4); // NIST table value
        }
        UpdateOutcome::Applied => panic!("outlier accepted"),
    }
    assert_eq!(u.state, s);
    // ν = 1 → NIS = 0.5 passes.
    let u = update_linear(&s, &Vector1::new(2.0), &Vector1::new(1.0), &h, &r, &o).unwrap();
    assert!(u.report.is_applied());
    assert!(u.state.cov[(0, 0)] < 1.0);
    // Fixed threshold gate.
    let o = opts().with_gate(Gate::Threshold(0.4));
    let u = update_linear(&s, &Vector1::new(2.0), &Vector1::new(1.0), &h, &r, &o).unwrap();
    match u.report.outcome {
        UpdateOutcome::Rejected { nis, threshold } => {
            assert_relative_eq!(nis, 0.5, max_relative = 1e-15);
            assert_eq!(threshold, 0.4);
        }
        UpdateOutcome::Applied => panic!("NIS 0.5 above threshold 0.4 accepted"),
    }
    assert_eq!(u.state, s);
}

/// Errors are values and leave the input untouched.
#[test]
fn errors_are_reported() {
    let s = Gaussian::new(Vector2::zeros(), Matrix2::zeros()).unwrap();
    let h = Matrix1x2::new(1.0, 0.0);
    // S = 0 + 0 → not PD.
    assert_eq!(
        update_linear(
            &s,
            &Vector1::new(1.0),
            &Vector1::new(0.0),
            &h,
            &Matrix1::new(0.0),
            &opts()
        ),
        Err(FilterError::InnovationNotPositiveDefinite)
    );
    assert_eq!(
        update_linear(
            &s,
            &Vector1::new(1.0),
            &Vector1::new(0.0),
            &h,
            &Matrix1::new(-1.0),
            &opts().sequential()
        ),
        Err(FilterError::InnovationNotPositiveDefinite)
    );
    assert!(matches!(
        update_linear(
            &s,
            &Vector1::new(f64::NAN),
            &Vector1::new(0.0),
            &h,
            &Matrix1::new(1.0),
            &opts()
        ),
        Err(FilterError::NonFinite(_))
    ));
    let mut phi = Matrix2::identity();
    phi[(1, 0)] = f64::INFINITY;
    assert!(matches!(
        predict_discrete(&s, &phi, &Matrix2::zeros(), None),
        Err(FilterError::NonFinite(_))
    ));
    // Sequential with a correlated R.
    let s2 = Gaussian::new(Vector2::zeros(), Matrix2::identity()).unwrap();
    let r = Matrix2::new(1.0, 0.5, 0.5, 1.0);
    assert_eq!(
        update_linear(
            &s2,
            &Vector2::zeros(),
            &Vector2::zeros(),
            &Matrix2::identity(),
            &r,
            &opts().sequential()
        ),
        Err(FilterError::NonDiagonalNoise)
    );
    // Invalid covariances in the constructor.
    assert_eq!(
        Gaussian::new(Vector2::zeros(), Matrix2::new(1.0, 0.5, 0.0, 1.0)),
        Err(FilterError::InvalidCovariance)
    );
    assert_eq!(
        Gaussian::new(Vector2::zeros(), Matrix2::new(-1.0, 0.0, 0.0, 1.0)),
        Err(FilterError::InvalidCovariance)
    );
    assert!(Gaussian::new(Vector2::new(f64::NAN, 0.0), Matrix2::identity()).is_err());
}

/// With Q = 0 the Kalman filter is recursive weighted least squares: after k steps its
/// estimate equals the batch solution of
/// min (x₀ − m₀)ᵀ P₀⁻¹ (x₀ − m₀) + Σ (z_j − H Φʲ x₀)ᵀ R⁻¹ (z_j − H Φʲ x₀),
/// propagated to step k (x_k = Φᵏ x₀, P_k = Φᵏ P₀ₗₛ Φᵏᵀ). Tolerance 1e-10 relative:
/// normal equations square the condition number (~1e3 here).
#[test]
fn kf_with_zero_q_equals_batch_least_squares() {
    let dt = 0.5;
    let phi = Matrix3::new(1.0, dt, 0.5 * dt * dt, 0.0, 1.0, dt, 0.0, 0.0, 1.0);
    let process = LinearDiscrete::new(phi, Matrix3::zeros());
    let sensor = LinearMeasurement {
        h: Matrix2x3::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.0),
        r: Matrix2::new(0.04, 0.01, 0.01, 0.09),
    };
    let m0 = Vector3::new(0.0, 1.0, 0.0);
    let p0 = Matrix3::from_diagonal(&Vector3::new(100.0, 10.0, 1.0));
    let mut rng = Rng(42);
    let zs: Vec<Vector2<f64>> = (1..=30)
        .map(|k| {
            let t = k as f64 * dt;
            Vector2::new(3.0 + 2.0 * t + 0.1 * t * t, 2.0 + 0.2 * t) + rng.mat::<2, 1>() * 0.2
        })
        .collect();
    let kf = Kf::default();
    let none = SVector::<f64, 0>::zeros();
    let mut s = Gaussian::new(m0, p0).unwrap();
    let mut info = p0.try_inverse().unwrap();
    let r_inv = sensor.r.try_inverse().unwrap();
    let mut rhs = info * m0;
    let mut phi_k = Matrix3::identity();
    for z in &zs {
        s = kf.predict(&s, &process, &none).unwrap();
        s = kf.update(&s, &sensor, z).unwrap().state;
        phi_k = phi * phi_k;
        let a = sensor.h * phi_k;
        info += a.transpose() * r_inv * a;
        rhs += a.transpose() * r_inv * z;
    }
    let p_ls = info.try_inverse().unwrap();
    let x0_ls = p_ls * rhs;
    assert_relative_eq!(s.mean, phi_k * x0_ls, max_relative = 1e-10);
    assert_relative_eq!(
        s.cov,
        phi_k * p_ls * phi_k.transpose(),
        max_relative = 1e-10
    );
}

/// Linear models through the EKF give exactly the KF result (same arithmetic), and a
/// LinearContinuous model through the EKF matches the pre-discretised LinearDiscrete.
#[test]
fn ekf_on_linear_models_equals_kf() {
    let f = Matrix2::new(0.0, 1.0, -1.0, -0.2);
    let g = Matrix2::identity();
    let q = Matrix2::new(0.01, 0.0, 0.0, 0.04);
    let dt = 0.1;
    let disc = LinearDiscrete::from_continuous(
        &f,
        &g,
        &q,
        dt,
        Discretization::VanLoan,
        SMatrix::<f64, 2, 0>::zeros(),
    )
    .unwrap();
    let cont = LinearContinuous {
        f,
        g,
        q,
        method: Discretization::VanLoan,
    };
    let sensor = LinearMeasurement {
        h: Matrix1x2::new(1.0, 0.0),
        r: Matrix1::new(0.01),
    };
    let kf = Kf::default();
    let ekf = Ekf::default();
    let none = SVector::<f64, 0>::zeros();
    let mut a = Gaussian::new(Vector2::new(1.0, 0.0), Matrix2::identity()).unwrap();
    let mut b = a;
    let mut c = a;
    for k in 0..100 {
        let z = Vector1::new((k as f64 * dt).cos());
        a = kf
            .update(&kf.predict(&a, &disc, &none).unwrap(), &sensor, &z)
            .unwrap()
            .state;
        b = ekf
            .update(&ekf.predict(&b, &disc, &none, dt).unwrap(), &sensor, &z)
            .unwrap()
            .state;
        c = ekf
            .update(&ekf.predict(&c, &cont, &none, dt).unwrap(), &sensor, &z)
            .unwrap()
            .state;
    }
    assert_eq!(a, b);
    assert_relative_eq!(a.mean, c.mean, max_relative = 1e-13);
    assert_relative_eq!(a.cov, c.cov, max_relative = 1e-13);
}

/// Control input: x⁻ = Φx + Bu through Kf and Ekf.
#[test]
fn control_input_is_applied() {
    let b = SMatrix::<f64, 2, 1>::new(0.5, 1.0);
    let model = LinearDiscrete::with_control(Matrix2::new(1.0, 1.0, 0.0, 1.0), Matrix2::zeros(), b);
    let s = Gaussian::new(Vector2::new(0.0, 1.0), Matrix2::identity()).unwrap();
    let u = Vector1::new(2.0);
    let p = Kf::default().predict(&s, &model, &u).unwrap();
    assert_eq!(p.mean, Vector2::new(2.0, 3.0));
    let q = Ekf::default().predict(&s, &model, &u, 1.0).unwrap();
    assert_eq!(p, q);
}

/// `update_scalar_sparse` equals the textbook scalar update (x⁺ = x + Kν, P⁺ = (I − KH)P,
/// which equals Joseph for the optimal gain) and the dense batch update; tolerance is f64
/// rounding on O(1) numbers.
#[test]
fn update_scalar_sparse_matches_batch() {
    let mut x = Vector3::new(1.0, -1.0, 0.5);
    let mut p = Matrix3::new(4.0, 1.0, 0.2, 1.0, 2.0, -0.3, 0.2, -0.3, 1.5);
    let prior = Gaussian { mean: x, cov: p };
    let h = Matrix1x2::new(1.0, -1.0);
    let h3 = SMatrix::<f64, 1, 3>::new(h[0], h[1], 0.0);
    let z = Vector1::new(0.5);
    let r = Matrix1::new(0.3);
    let batch = update_linear(&prior, &z, &(h3 * prior.mean), &h3, &r, &opts()).unwrap();
    let nis = update_scalar_sparse(&mut x, &mut p, &[(0, 1.0), (1, -1.0)], 0.5, 0.3).unwrap();
    assert_relative_eq!(x, batch.state.mean, epsilon = 1e-14);
    assert_relative_eq!(p, batch.state.cov, epsilon = 1e-14);
    let s = (h3 * prior.cov * h3.transpose())[0] + 0.3;
    let nu = 0.5 - (h3 * prior.mean)[0];
    assert_relative_eq!(nis, nu * nu / s, epsilon = 1e-14);
    // errors leave the state untouched
    let (x0, p0) = (x, p);
    assert!(update_scalar_sparse(&mut x, &mut p, &[(3, 1.0)], 0.0, 1.0).is_err());
    assert!(update_scalar_sparse(&mut x, &mut p, &[(0, 1.0)], f64::NAN, 1.0).is_err());
    assert_eq!((x, p), (x0, p0));
}
