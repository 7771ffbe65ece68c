//! Observability analysis on textbook systems and its tolerance logic.

use nalgebra::{DMatrix, DVector};
use taraz_filter::{describe, observability, FilterError, RANK_TOL};

fn m(r: usize, c: usize, v: &[f64]) -> DMatrix<f64> {
    DMatrix::from_row_slice(r, c, v)
}

/// Double integrator ṗ = v, v̇ = 0.
fn double_integrator() -> DMatrix<f64> {
    m(2, 2, &[0.0, 1.0, 0.0, 0.0])
}

/// Position measured: [H; HF] = I, fully observable, both states equally well (the two
/// unit blocks give singular values 1, 1, so d = 1 for both, exactly up to rounding).
#[test]
fn double_integrator_position_measured_is_observable() {
    let o = observability(&double_integrator(), &m(1, 2, &[1.0, 0.0]), None).unwrap();
    assert_eq!(o.rank, 2);
    assert!(o.unobservable.is_empty());
    assert_eq!(o.observable.len(), 2);
    for d in &o.degree {
        assert!((d - 1.0).abs() < 1e-14, "{d}");
    }
    assert_eq!(o.singular_values.len(), 2);
}

/// Velocity measured: rank 1, the unobservable direction is the position (a constant
/// offset never shows in v), its degree 0; velocity has degree 1.
#[test]
fn double_integrator_velocity_only() {
    let o = observability(&double_integrator(), &m(1, 2, &[0.0, 1.0]), None).unwrap();
    assert_eq!(o.rank, 1);
    assert_eq!(o.unobservable.len(), 1);
    let v = &o.unobservable[0];
    assert!(
        (v[0].abs() - 1.0).abs() < 1e-15 && v[1].abs() < 1e-15,
        "{v}"
    );
    assert_eq!(o.degree[0], 0.0);
    assert!((o.degree[1] - 1.0).abs() < 1e-14);
    assert_eq!(describe(v, &["p", "v"]), "p");
}

/// Position, velocity and a constant bias b with z = p + b: p and b cannot be told
/// apart, the unobservable direction is (p − b)/√2; rank 2 of 3.
#[test]
fn known_unobservable_combination() {
    let f = m(3, 3, &[0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
    let h = m(1, 3, &[1.0, 0.0, 1.0]);
    let o = observability(&f, &h, None).unwrap();
    assert_eq!(o.rank, 2);
    assert_eq!(o.unobservable.len(), 1);
    let v = &o.unobservable[0];
    let s = std::f64::consts::FRAC_1_SQRT_2;
    assert!((v[0].abs() - s).abs() < 1e-14 && v[1].abs() < 1e-14);
    assert!((v[0] + v[2]).abs() < 1e-14, "p and b opposite: {v}");
    // p and b have equal magnitude: either leads (made positive), the other is negative.
    let text = describe(v, &["p", "v", "b"]);
    assert!(
        text == "0.707·p − 0.707·b" || text == "0.707·b − 0.707·p",
        "{text}"
    );
    assert_eq!(o.degree[0], 0.0);
    assert_eq!(o.degree[2], 0.0);
    assert!(o.degree[1] > 0.1);
    // Every unobservable direction is orthogonal to the observable basis.
    for b in &o.observable {
        assert!(b.dot(v).abs() < 1e-14);
    }
}

/// Scaled coordinates x = D x_s: ȧ = b + c, b and c constant, z = a. Only b + c is seen,
/// the unobservable direction is (0, 1, −1); in scaled coordinates with D = diag(1, 1, 10)
/// it must read D v_s ∝ (0, 1, −1), i.e. v_s ∝ (0, 1, −0.1) (an analysis that scaled H
/// but not F would report v_s ∝ (0, 1, −1)). Rank and degree-0 states do not change.
#[test]
fn scaled_coordinates() {
    let f = m(3, 3, &[0.0, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
    let h = m(1, 3, &[1.0, 0.0, 0.0]);
    let o = observability(&f, &h, None).unwrap();
    assert_eq!(o.rank, 2);
    let v = &o.unobservable[0];
    assert!(v[0].abs() < 1e-15 && (v[1] + v[2]).abs() < 1e-15, "{v}");
    let d = DVector::from_vec(vec![1.0, 1.0, 10.0]);
    let o = observability(&f, &h, Some(&d)).unwrap();
    assert_eq!(o.rank, 2);
    let u = d.component_mul(&o.unobservable[0]);
    assert!(
        u[0].abs() < 1e-14 && (u[1] + u[2]).abs() < 1e-14 * u.amax(),
        "{u}"
    );
    assert_eq!(
        (o.degree[0] > 0.0, o.degree[1], o.degree[2]),
        (true, 0.0, 0.0)
    );
}

/// Measurement rows are normalised: the units of a measurement (here the second
/// component in mm instead of m) do not change the degree of observability; both
/// directly measured states of a static system have degree 1 (to rounding).
#[test]
fn measurement_units_do_not_matter() {
    let f = DMatrix::zeros(2, 2);
    let o = observability(&f, &m(2, 2, &[1.0, 0.0, 0.0, 1000.0]), None).unwrap();
    assert_eq!(o.rank, 2);
    for d in &o.degree {
        assert!((d - 1.0).abs() < 1e-14, "{d}");
    }
}

/// The rank test is relative to each Krylov row's own norm: two measurements of a
/// static 2-state system, [1, 0] and [1, δ], are independent for δ = 1e-6 (remainder
/// 1e-6 ≫ RANK_TOL) and dependent for δ = 1e-12 (remainder 1e-12 < RANK_TOL = 1e-10).
/// The degree of the weakly separated state is ~δ (its singular value over σ_max).
#[test]
fn rank_tolerance_is_relative() {
    assert_eq!(RANK_TOL, 1e-10);
    let f = DMatrix::zeros(2, 2);
    let o = observability(&f, &m(2, 2, &[1.0, 0.0, 1.0, 1e-6]), None).unwrap();
    assert_eq!(o.rank, 2);
    assert!(o.unobservable.is_empty());
    assert!(
        o.degree[1] > 0.3e-6 && o.degree[1] < 3e-6,
        "{}",
        o.degree[1]
    );
    let o = observability(&f, &m(2, 2, &[1.0, 0.0, 1.0, 1e-12]), None).unwrap();
    assert_eq!(o.rank, 1);
    // The second state is the unobservable direction (degree 0); the first is observed
    // alone by the single kept singular value (d = 1 up to rounding, the 1e-12 cross
    // term enters squared).
    assert!(o.unobservable[0][1].abs() > 1.0 - 1e-12);
    assert_eq!(o.degree[1], 0.0);
    assert!((o.degree[0] - 1.0).abs() < 1e-12);
    // The test is relative to the Krylov row, not absolute: a coupling of 1e-12 (far
    // below RANK_TOL in absolute terms) still makes the velocity observable.
    let o = observability(
        &m(2, 2, &[0.0, 1e-12, 0.0, 0.0]),
        &m(1, 2, &[1.0, 0.0]),
        None,
    )
    .unwrap();
    assert_eq!(o.rank, 2);
}

#[test]
fn bad_input_is_an_error() {
    let f = DMatrix::zeros(2, 2);
    assert!(matches!(
        observability(&f, &DMatrix::zeros(1, 3), None),
        Err(FilterError::InvalidArgument(_))
    ));
    assert!(observability(&DMatrix::zeros(2, 3), &DMatrix::zeros(1, 3), None).is_err());
    let h = m(1, 2, &[1.0, 0.0]);
    assert!(observability(&f, &h, Some(&DVector::from_vec(vec![1.0, 0.0]))).is_err());
    assert!(observability(&f, &h, Some(&DVector::from_vec(vec![1.0]))).is_err());
    let mut bad = f.clone();
    bad[(0, 1)] = f64::NAN;
    assert!(matches!(
        observability(&bad, &h, None),
        Err(FilterError::NonFinite(_))
    ));
}

#[test]
fn describe_formats_terms() {
    let names = ["a", "b", "c"];
    assert_eq!(
        describe(&DVector::from_vec(vec![0.0, -1.0, 0.0]), &names),
        "b"
    );
    assert_eq!(
        describe(&DVector::from_vec(vec![-0.8, 0.6, 1e-4]), &names),
        "0.800·a − 0.600·b − 1.00e-4·c"
    );
    assert_eq!(
        describe(&DVector::from_vec(vec![1.0, 0.0, 0.0, 0.5]), &names),
        "a + 0.500·x[3]"
    );
}
