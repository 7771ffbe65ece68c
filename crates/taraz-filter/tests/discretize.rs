//! Van Loan discretisation against exact cases and the truncated series.

use approx::assert_relative_eq;
use nalgebra::{Matrix1, Matrix2, Matrix3, Vector2};
use taraz_filter::{discretize, series, van_loan, Discretization, FilterError};

/// Double integrator with white acceleration: F = [[0,1],[0,0]], G = I, Q = diag(1, 3),
/// dt = 10 s. Exact: Φ = [[1,10],[0,1]],
/// Q_d = ∫₀¹⁰ [[1 + 3s², 3s],[3s, 3]] ds = [[1010, 150],[150, 30]].
/// Tolerance: f64 rounding of the Padé/scaling-squaring exponential on numbers ~1e3
/// (a few hundred ulps relative).
#[test]
fn van_loan_double_integrator_exact() {
    let f = Matrix2::new(0.0, 1.0, 0.0, 0.0);
    let g = Matrix2::identity();
    let q = Matrix2::from_diagonal(&Vector2::new(1.0, 3.0));
    let d = van_loan(&f, &g, &q, 10.0).unwrap();
    assert_relative_eq!(
        d.phi,
        Matrix2::new(1.0, 10.0, 0.0, 1.0),
        epsilon = 1e-12,
        max_relative = 1e-13
    );
    assert_relative_eq!(
        d.qd,
        Matrix2::new(1010.0, 150.0, 150.0, 30.0),
        max_relative = 1e-12
    );
    assert_eq!(d.qd, d.qd.transpose());
}

/// Scalar Ornstein–Uhlenbeck ẋ = −a x + w: Φ = e^{−a dt}, Q_d = q (1 − e^{−2 a dt}) / (2a).
#[test]
fn van_loan_scalar_ou_exact() {
    let (a, q, dt) = (0.3_f64, 2.0, 1.7);
    let d = van_loan(&Matrix1::new(-a), &Matrix1::new(1.0), &Matrix1::new(q), dt).unwrap();
    assert_relative_eq!(d.phi[0], (-a * dt).exp(), max_relative = 1e-14);
    assert_relative_eq!(
        d.qd[0],
        q * (1.0 - (-2.0 * a * dt).exp()) / (2.0 * a),
        max_relative = 1e-13
    );
}

/// Non-square noise input G (3×1) against the known closed form of the triple integrator
/// (jerk noise): Q_d = q [[dt⁵/20, dt⁴/8, dt³/6],[dt⁴/8, dt³/3, dt²/2],[dt³/6, dt²/2, dt]].
#[test]
fn van_loan_triple_integrator_nonsquare_g() {
    let f = Matrix3::new(0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0);
    let g = nalgebra::Vector3::new(0.0, 0.0, 1.0);
    let (q, t) = (0.5_f64, 2.0_f64);
    let d = van_loan(&f, &g, &Matrix1::new(q), t).unwrap();
    let expected = Matrix3::new(
        t.powi(5) / 20.0,
        t.powi(4) / 8.0,
        t.powi(3) / 6.0,
        t.powi(4) / 8.0,
        t.powi(3) / 3.0,
        t * t / 2.0,
        t.powi(3) / 6.0,
        t * t / 2.0,
        t,
    ) * q;
    assert_relative_eq!(d.qd, expected, max_relative = 1e-12);
    assert_relative_eq!(
        d.phi,
        Matrix3::new(1.0, t, t * t / 2.0, 0.0, 1.0, t, 0.0, 0.0, 1.0),
        max_relative = 1e-13
    );
}

/// Series error orders: for a generic F (non-nilpotent) the error of the order-k series
/// against Van Loan is C·dt^{k+1} + O(dt^{k+2}), so halving dt divides it by ≈ 2^{k+1}:
/// 4 for first order, 8 for second order. The ratio is checked within ±15 % (the next
/// term contributes a relative O(‖F‖ dt) ≈ 1 %, plus rounding in the smallest error).
#[test]
fn series_converges_with_stated_order() {
    let f = Matrix2::new(-0.4, 1.0, -0.8, -0.1);
    let g = Matrix2::new(1.0, 0.0, 0.3, 1.0);
    let q = Matrix2::new(2.0, 0.5, 0.5, 1.0);
    for (order, expected_ratio) in [(1u8, 4.0), (2u8, 8.0)] {
        let err = |dt: f64| {
            let exact = van_loan(&f, &g, &q, dt).unwrap();
            let approx = series(&f, &g, &q, dt, order).unwrap();
            (
                (exact.phi - approx.phi).norm(),
                (exact.qd - approx.qd).norm(),
            )
        };
        let (e_phi1, e_q1) = err(0.02);
        let (e_phi2, e_q2) = err(0.01);
        for ratio in [e_phi1 / e_phi2, e_q1 / e_q2] {
            assert!(
                (ratio / expected_ratio - 1.0).abs() < 0.15,
                "order {order}: ratio {ratio}"
            );
        }
        // Rigorous remainder bound of the exponential series (Frobenius norm is
        // submultiplicative): ‖Φ − Σ_{j≤k}‖ ≤ (‖F‖dt)^{k+1}/(k+1)! · e^{‖F‖dt}.
        let x = f.norm() * 0.01;
        let fact = if order == 1 { 2.0 } else { 6.0 };
        assert!(e_phi2 <= x.powi(order as i32 + 1) / fact * x.exp());
    }
    // dispatch
    let d = discretize(&f, &g, &q, 0.01, Discretization::SecondOrder).unwrap();
    assert_eq!(d, series(&f, &g, &q, 0.01, 2).unwrap());
}

/// Zero step: Φ = I, Q_d = 0; bad inputs are errors, not panics.
#[test]
fn edge_cases() {
    let f = Matrix2::new(0.0, 1.0, -2.0, -0.5);
    let d = van_loan(&f, &Matrix2::identity(), &Matrix2::identity(), 0.0).unwrap();
    assert_eq!(d.phi, Matrix2::identity());
    assert_eq!(d.qd, Matrix2::zeros());
    assert!(matches!(
        van_loan(&f, &Matrix2::identity(), &Matrix2::identity(), -1.0),
        Err(FilterError::InvalidArgument(_))
    ));
    let mut bad = f;
    bad[(0, 0)] = f64::NAN;
    assert!(matches!(
        van_loan(&bad, &Matrix2::identity(), &Matrix2::identity(), 1.0),
        Err(FilterError::NonFinite(_))
    ));
    assert!(series(&f, &Matrix2::identity(), &Matrix2::identity(), 1.0, 3).is_err());
}

/// `series_taylor` against Van Loan on a coupled 3-state model with ‖F‖·dt ≈ 0.15: the
/// first neglected terms of order k are (F dt)^{k+1}/(k+1)! in Φ (≈ 3e-10 for k = 6, bound
/// 2e-9) and dt^{k+1}/(k+1)! L^k(Q) in Q_d with ‖L‖ ≤ 2‖F‖∞ = 0.3, ‖Q‖∞ = 2.3
/// (≤ 0.3⁶·2.3/7! ≈ 3.3e-7, bound 4e-7); both are below f64 rounding for k = 12 (bound 1e-13: a few ulps of Van Loan's
/// Padé exponential on O(1) entries); order 1 must be off by the O(dt²) term (> 1e-4).
#[test]
fn series_taylor_matches_van_loan() {
    let f = Matrix3::new(-0.1, 0.05, 0.0, 0.02, -0.03, 0.08, 0.0, -0.04, -0.06);
    let g = Matrix3::identity();
    let q = Matrix3::new(2.0, 0.3, 0.0, 0.3, 1.0, 0.1, 0.0, 0.1, 0.5);
    let dt = 1.0;
    let exact = van_loan(&f, &g, &q, dt).unwrap();
    let s6 = taraz_filter::series_taylor(&f, &q, dt, 6).unwrap();
    assert!((s6.phi - exact.phi).abs().max() < 2e-9);
    assert!((s6.qd - exact.qd).abs().max() < 4e-7);
    let s12 = taraz_filter::series_taylor(&f, &q, dt, 12).unwrap();
    assert!((s12.phi - exact.phi).abs().max() < 1e-13);
    assert!((s12.qd - exact.qd).abs().max() < 1e-13);
    let s1 = taraz_filter::series_taylor(&f, &q, dt, 1).unwrap();
    assert!((s1.qd - exact.qd).abs().max() > 1e-4);
    // Double integrator: nilpotent F, so order 2 is exact (Φ and Q_d polynomial in dt).
    let f2 = Matrix2::new(0.0, 1.0, 0.0, 0.0);
    let q2 = Matrix2::new(0.0, 0.0, 0.0, 2.0);
    let d = 0.5_f64;
    let s = taraz_filter::series_taylor(&f2, &q2, d, 4).unwrap();
    assert_relative_eq!(s.phi, Matrix2::new(1.0, d, 0.0, 1.0), epsilon = 1e-15);
    let want = Matrix2::new(d.powi(3) / 3.0, d * d / 2.0, d * d / 2.0, d) * 2.0;
    assert_relative_eq!(s.qd, want, epsilon = 1e-15);
    assert!(taraz_filter::series_taylor(&f2, &q2, d, 0).is_err());
    assert!(taraz_filter::series_taylor(&f2, &q2, -1.0, 2).is_err());
}

/// `SecondOrderPsd` (`series_psd`): on the double integrator (F² = 0) `∫(I + Fs) Q (I + Fs)ᵀ`
/// is the exact `Q_d` ([[1010, 150], [150, 30]] at dt = 10 s, see above), where the
/// second-order series is indefinite (determinant q₁q₂dt² − q₂²dt⁴/4 = 300 − 22 500 < 0);
/// on a generic F its error against Van Loan is third order like `SecondOrder`'s (halving
/// dt: ÷ 8 ± 15 %).
#[test]
fn second_order_psd_is_psd_and_second_order() {
    let f = Matrix2::new(0.0, 1.0, 0.0, 0.0);
    let g = Matrix2::identity();
    let q = Matrix2::from_diagonal(&Vector2::new(1.0, 3.0));
    let d = taraz_filter::series_psd(&f, &g, &q, 10.0).unwrap();
    assert_relative_eq!(
        d.qd,
        Matrix2::new(1010.0, 150.0, 150.0, 30.0),
        max_relative = 1e-14
    );
    assert_relative_eq!(d.phi, Matrix2::new(1.0, 10.0, 0.0, 1.0));
    let s2 = series(&f, &g, &q, 10.0, 2).unwrap();
    assert!(s2.qd.determinant() < 0.0, "{}", s2.qd);
    assert_eq!(
        discretize(&f, &g, &q, 10.0, Discretization::SecondOrderPsd).unwrap(),
        d
    );
    let f = Matrix2::new(-0.4, 1.0, -0.8, -0.1);
    let g = Matrix2::new(1.0, 0.0, 0.3, 1.0);
    let q = Matrix2::new(2.0, 0.5, 0.5, 1.0);
    let err = |dt: f64| {
        let exact = van_loan(&f, &g, &q, dt).unwrap();
        let approx = taraz_filter::series_psd(&f, &g, &q, dt).unwrap();
        (exact.qd - approx.qd).norm()
    };
    let ratio = err(0.02) / err(0.01);
    assert!((ratio / 8.0 - 1.0).abs() < 0.15, "ratio {ratio}");
}
