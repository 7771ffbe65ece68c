//! The Joseph form of the scalar update paths (`update_scalar_sparse` and the sequential
//! option, which the aligners use) is what keeps an ill-conditioned covariance positive
//! definite; these tests fail if either path silently uses the short form `P − k p_hᵀ`.
//!
//! Construction: prior standard deviations spanning 1e2 .. 1e-8 (variances 1e4 .. 1e-16)
//! with strong but well-conditioned correlations, and near-perfect scalar measurements,
//! `r = 1e-18 · hᵀPh`, cycled over single states (interleaved with sparse combinations of
//! moderate precision that re-mix the correlations), with a small
//! process-noise step between cycles so the problem stays stationary.
//!
//! Why the short form fails: for `h = e_j`, `s = P_jj + r` rounds to `P_jj` (r is below
//! half an ulp of `P_jj`), so `k_j = 1` exactly and `P⁺_jj = P_jj − k_j P_jj = 0` exactly
//! (symmetrised or not): the covariance is singular, its measured variance lost (true
//! value ≈ r). Joseph computes `A = P − k p_hᵀ` (same rounding) and then
//! `A − (A h) kᵀ + r k kᵀ`, whose `(j, j)` entry is `A_jj (1 − k_j) + r k_j² ≈ r`: the
//! rounding error of `A` is multiplied by `1 − k_j ≈ r/s`, i.e. removed to first order.
//!
//! Checks after every update (Joseph):
//! * exact symmetry (the Joseph paths symmetrise; an unsymmetrised short form is not);
//! * the measured variance of a single-state measurement equals `r s_p/(s_p + r)`
//!   (`s_p = P_jj` prior) to 1e-6 relative — rounding is ε·P_jj·r/s ≪ r, the bound is
//!   loose on purpose (the neglected terms are `r k_j²` vs `r`, i.e. 1e-18);
//! * positive definiteness of the Jacobi-scaled covariance `D^{-1/2} P D^{-1/2}` by
//!   Cholesky (scaling-invariant test; the raw matrix has condition ~1e20 > 1/ε, where
//!   an unscaled Cholesky says nothing).

use nalgebra::{Cholesky, SMatrix, SVector};
use taraz_filter::*;

const N: usize = 5;

/// Prior: correlation matrix C (eigenvalues ≥ 0.05/(max diag)) scaled by σ_i = 10^{2−2.5 i}.
fn prior() -> SMatrix<f64, N, N> {
    let a = SMatrix::<f64, N, N>::from_fn(|i, j| (((i * 7 + j * 13) % 11) as f64) / 11.0 - 0.45);
    let c = a * a.transpose() + SMatrix::identity() * 0.05;
    let sig =
        SVector::<f64, N>::from_fn(|i, _| 10f64.powf(2.0 - 2.5 * i as f64) / c[(i, i)].sqrt());
    SMatrix::<f64, N, N>::from_fn(|i, j| c[(i, j)] * sig[i] * sig[j])
}

/// Measurement rows (sparse) and `r / hᵀPh`: near-perfect single-state measurements
/// (1e-18) and combinations across the scale range at a moderate 1e-3 (a near-perfect
/// combination would make the true posterior itself singular to working precision:
/// correlation 1 − O(1e-18)).
fn rows() -> Vec<(Vec<(usize, f64)>, f64)> {
    vec![
        (vec![(0, 1.0)], 1e-18),
        (vec![(1, 1.0)], 1e-18),
        (vec![(0, 1.0), (2, 1e5)], 1e-3),
        (vec![(2, 1.0)], 1e-18),
        (vec![(3, 1.0), (4, 1e2)], 1e-3),
        (vec![(4, 1.0)], 1e-18),
        (vec![(1, 1.0), (3, -1e5)], 1e-3),
        (vec![(3, 1.0)], 1e-18),
    ]
}

fn dense(h: &[(usize, f64)]) -> SVector<f64, N> {
    let mut d = SVector::zeros();
    for &(i, c) in h {
        d[i] += c;
    }
    d
}

/// `true` when `D^{-1/2} P D^{-1/2}` (D = diag P) is Cholesky-factorable; false for a
/// non-positive diagonal.
fn scaled_pd(p: &SMatrix<f64, N, N>) -> bool {
    let d = p.diagonal();
    if d.iter().any(|&v| v.is_nan() || v <= 0.0) {
        return false;
    }
    let s = d.map(|v| 1.0 / v.sqrt());
    Cholesky::new(SMatrix::<f64, N, N>::from_fn(|i, j| {
        p[(i, j)] * s[i] * s[j]
    }))
    .is_some()
}

/// Process noise between cycles: 1e-6 of the prior variances (keeps P from collapsing).
fn process(p: &SMatrix<f64, N, N>) -> SMatrix<f64, N, N> {
    p + SMatrix::from_diagonal(&(prior().diagonal() * 1e-6))
}

/// One scalar update by `update_scalar_sparse` (Joseph inside).
fn sparse_step(p: &mut SMatrix<f64, N, N>, h: &[(usize, f64)], r: f64) {
    let mut x = SVector::<f64, N>::zeros();
    update_scalar_sparse(&mut x, p, h, 0.0, r).expect("s > 0");
}

/// One scalar update through `update_with_innovation` with the sequential option.
fn sequential_step(
    p: &mut SMatrix<f64, N, N>,
    h: &[(usize, f64)],
    r: f64,
    form: CovarianceUpdate,
) -> bool {
    let g = Gaussian {
        mean: SVector::zeros(),
        cov: *p,
    };
    let hd = dense(h).transpose();
    let mut o = UpdateOptions::default().sequential();
    o.form = form;
    match update_with_innovation(
        &g,
        &SVector::<f64, 1>::zeros(),
        &hd,
        &SMatrix::<f64, 1, 1>::new(r),
        &o,
    ) {
        Ok(u) => {
            *p = u.state.cov;
            true
        }
        Err(_) => false,
    }
}

/// Runs the cycles with `step`, asserting the Joseph properties after every update.
fn run_joseph(mut step: impl FnMut(&mut SMatrix<f64, N, N>, &[(usize, f64)], f64), label: &str) {
    let mut p = prior();
    assert!(scaled_pd(&p));
    for cycle in 0..30 {
        for (h, ratio) in rows() {
            let hd = dense(&h);
            let sp = hd.dot(&(p * hd));
            let r = ratio * sp;
            step(&mut p, &h, r);
            assert_eq!(
                p,
                p.transpose(),
                "{label}: cycle {cycle}, h {h:?}: not exactly symmetric"
            );
            if h.len() == 1 {
                let j = h[0].0;
                let want = r * sp / (sp + r);
                let rel = (p[(j, j)] - want).abs() / want;
                assert!(
                    rel < 1e-6,
                    "{label}: cycle {cycle}, state {j}: measured variance {:e}, want {want:e}",
                    p[(j, j)]
                );
            }
            assert!(
                scaled_pd(&p),
                "{label}: cycle {cycle}, h {h:?}: lost positive definiteness"
            );
        }
        p = process(&p);
    }
}

#[test]
fn sparse_scalar_update_keeps_ill_conditioned_covariance_pd() {
    run_joseph(sparse_step, "update_scalar_sparse");
}

#[test]
fn sequential_update_keeps_ill_conditioned_covariance_pd() {
    run_joseph(
        |p, h, r| assert!(sequential_step(p, h, r, CovarianceUpdate::Joseph)),
        "sequential",
    );
}

/// Sequential processing of a 2-component measurement (the aligners' case: several
/// scalar components per epoch, diagonal R) — the second component sees the first's
/// posterior.
#[test]
fn sequential_two_components_keep_pd() {
    let mut p = prior();
    for _ in 0..30 {
        for (a, b) in [(0, 1), (2, 3), (1, 4)] {
            let mut h = SMatrix::<f64, 2, N>::zeros();
            h[(0, a)] = 1.0;
            h[(1, b)] = 1.0;
            let r = SMatrix::<f64, 2, 2>::from_diagonal(&nalgebra::Vector2::new(
                1e-18 * p[(a, a)],
                1e-18 * p[(b, b)],
            ));
            let g = Gaussian {
                mean: SVector::zeros(),
                cov: p,
            };
            p = update_with_innovation(
                &g,
                &nalgebra::Vector2::zeros(),
                &h,
                &r,
                &UpdateOptions::default().sequential(),
            )
            .expect("update")
            .state
            .cov;
            assert_eq!(p, p.transpose());
            assert!(p[(a, a)] > 0.0 && p[(b, b)] > 0.0);
            assert!(scaled_pd(&p));
        }
        p = process(&p);
    }
}

/// The construction discriminates: the short form (sequential option with
/// `CovarianceUpdate::Short`, and the same formula symmetrised) loses the measured
/// variance and positive definiteness on the very first near-perfect measurement.
#[test]
fn short_form_fails_on_the_same_case() {
    let h = [(0usize, 1.0)];
    let p0 = prior();
    let r = 1e-18 * p0[(0, 0)];
    let mut p = p0;
    assert!(sequential_step(&mut p, &h, r, CovarianceUpdate::Short));
    assert!(p[(0, 0)] <= 0.0 || !scaled_pd(&symmetrize(&p)));
    // Short form written out, symmetrised.
    let hd = dense(&h);
    let ph = p0 * hd;
    let k = ph / (hd.dot(&ph) + r);
    let short = symmetrize(&(p0 - k * ph.transpose()));
    assert_eq!(short[(0, 0)], 0.0);
    assert!(!scaled_pd(&short));
}
