//! Block-structured covariance propagation `P⁺ = Φ P Φᵀ + Q_d` for the error models.
//!
//! # Structure used (eq. 15-16)
//!
//! The biases of the 15-state model are constant (eq. 15: their rows of `F` are zero), so
//! for any step length the transition matrix `Φ = exp(F Δ)` — and every truncated series
//! of it — has the block form
//!
//! ```text
//!        nav (9)   bias (6)
//! Φ = [[ M (9×9),  N (9×6) ],     nav  = [δr, δV, ε]
//!      [ 0,        I       ]]     bias = [b_a, b_g]
//! ```
//!
//! Only the nine navigation rows `Φ_n = [M N]` (9×15) carry information. With
//! `P = [[A, B], [Bᵀ, C]]`:
//!
//! ```text
//! X  = Φ_n P              (9×15: [M A + N Bᵀ, M B + N C])
//! P⁺ = [[X Φ_nᵀ, X_b], [X_bᵀ, C]] + Q_d,     X_b = X[:, 9..15] = M B + N C
//! ```
//!
//! which is 9·15·15 + 9·9·15 = 3240 multiply-adds instead of the dense 2·15³ = 6750
//! (factor 2.08): the bias-bias block is copied, the bias rows of `Φ P` are copied, and
//! the nav-bias block is a by-product of `X`. The result is symmetrised (the nav-nav block
//! averaged with its transpose, the cross blocks mirrored), so it is exactly symmetric
//! when `Q_d` is. The products run as contiguous axpys over `P`'s columns padded to 16
//! (1.8× faster than the dense nalgebra product in `benches/kernels.rs`; equal to it to
//! rounding, `tests/sparse_kernel.rs`).
//!
//! The 6-state model of eq. 25 (`[δV, ε]`) has no structural zero block at rest (every
//! 3×3 block of `F` is nonzero, so `Φ` is dense); [`propagate_covariance_6`] is the dense
//! product evaluated in the same `X = P Φᵀ`, `Φ X` order with an exactly symmetric result.
//!
//! Both functions assume `P` and `Q_d` symmetric (as covariances are). They are pure,
//! allocation-free and never fail; [`Transition15::from_dense`] checks the structure.

use nalgebra::SMatrix;

use super::models::{Matrix15, Matrix6, IDX_BA};

/// Number of navigation states `[δr, δV, ε]` in the 15-state model.
pub const NAV: usize = 9;
/// Number of bias states `[b_a, b_g]` in the 15-state model.
pub const BIAS: usize = 6;

/// Multiply-adds of the dense `Φ P Φᵀ` for `n` states: `2 n³` (the `+ Q_d` adds `n²`).
pub const fn dense_multiply_adds(n: usize) -> usize {
    2 * n * n * n
}

/// Multiply-adds of [`propagate_covariance_15`]: `9·15·15 + 9·9·15 = 3240`.
pub const BLOCK_MULTIPLY_ADDS_15: usize = NAV * 15 * 15 + NAV * NAV * 15;

/// The navigation rows `Φ_n = [M N]` (9×15) of a 15-state transition matrix whose bias
/// rows are `[0 I]` (eq. 15-16: constant biases). Units are those of `Φ` (mixed, per
/// state: rad, m, m/s, rad, m/s², rad/s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Transition15 {
    /// Rows 0..9 of `Φ`: `[M (9×9) | N (9×6)]`.
    pub nav_rows: SMatrix<f64, NAV, 15>,
}

/// [`Transition15::from_dense`] was given a matrix whose bias rows are not `[0 I]`.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error(
    "transition matrix entry ({row}, {col}) = {value:e} breaks the constant-bias structure [0 I]"
)]
pub struct NotBlockTriangular {
    /// Row of the first offending entry (9..15).
    pub row: usize,
    /// Its column.
    pub col: usize,
    /// Its value (should be 0, or 1 on the diagonal).
    pub value: f64,
}

impl Transition15 {
    /// Take the navigation rows of a dense 15×15 `Φ`, checking that rows 9..15 are exactly
    /// `[0 I]` (they are for any `Φ` computed from a constant-bias `F` by Van Loan or a
    /// truncated series, since the bias rows of every power of `F` are zero).
    pub fn from_dense(phi: &Matrix15) -> Result<Self, NotBlockTriangular> {
        for row in IDX_BA..15 {
            for col in 0..15 {
                let want = if row == col { 1.0 } else { 0.0 };
                let value = phi[(row, col)];
                if value != want {
                    return Err(NotBlockTriangular { row, col, value });
                }
            }
        }
        Ok(Self {
            nav_rows: phi.fixed_rows::<NAV>(0).into_owned(),
        })
    }

    /// As [`Self::from_dense`], but also accepts bias rows that deviate from `[0 I]` by
    /// rounding artefacts too small to matter for the covariance `p` the kernel is about to
    /// propagate (e.g. ~1e-21 entries that Van Loan's Padé solve leaves in the exactly-zero
    /// blocks): row `r` is accepted when `Σ_c |Φ_rc − δ_rc| √P_cc ≤ ε √P_rr` (ε =
    /// `f64::EPSILON`). By Cauchy–Schwarz the terms the kernel then drops from `(Φ P)_rj` are
    /// at most `ε √(P_rr P_jj)`, the rounding scale of the kept `P_rj`, so the result still
    /// equals the dense product to rounding. The returned navigation rows are `Φ`'s.
    pub fn from_dense_for(phi: &Matrix15, p: &Matrix15) -> Result<Self, NotBlockTriangular> {
        if let Ok(t) = Self::from_dense(phi) {
            return Ok(t);
        }
        for row in IDX_BA..15 {
            let mut dropped = 0.0;
            let mut worst = (0, 0.0);
            for col in 0..15 {
                let want = if row == col { 1.0 } else { 0.0 };
                let d = (phi[(row, col)] - want).abs();
                if !d.is_finite() {
                    return Err(NotBlockTriangular {
                        row,
                        col,
                        value: phi[(row, col)],
                    });
                }
                dropped += d * p[(col, col)].max(0.0).sqrt();
                if d > worst.1 {
                    worst = (col, d);
                }
            }
            let allowed = f64::EPSILON * p[(row, row)].max(0.0).sqrt();
            if dropped.is_nan() || dropped > allowed {
                let col = worst.0;
                return Err(NotBlockTriangular {
                    row,
                    col,
                    value: phi[(row, col)],
                });
            }
        }
        Ok(Self {
            nav_rows: phi.fixed_rows::<NAV>(0).into_owned(),
        })
    }

    /// The dense 15×15 `Φ` (bias rows `[0 I]`).
    pub fn to_dense(&self) -> Matrix15 {
        let mut phi = Matrix15::identity();
        phi.fixed_rows_mut::<NAV>(0).copy_from(&self.nav_rows);
        phi
    }
}

/// `P⁺ = Φ P Φᵀ + Q_d` for the 15-state model of eq. 16 with constant biases, skipping
/// the known `[0 I]` bias rows of `Φ` (see the [module docs](self)). `p`, `qd`: symmetric
/// 15×15 covariances in the state order `[δr, δV, ε, b_a, b_g]`; the result is exactly
/// symmetric and equals the dense product to rounding (tests/sparse_kernel.rs).
pub fn propagate_covariance_15(p: &Matrix15, phi: &Transition15, qd: &Matrix15) -> Matrix15 {
    nav_rows_kernel(p, &phi.nav_rows.fixed_view::<NAV, 15>(0, 0), qd)
}

/// [`propagate_covariance_15`] reading the navigation rows straight from a dense `Φ`
/// whose bias rows are exactly `[0 I]` (no copy); `None` when they are not.
pub fn propagate_covariance_15_dense_phi(
    p: &Matrix15,
    phi: &Matrix15,
    qd: &Matrix15,
) -> Option<Matrix15> {
    for col in 0..15 {
        for row in IDX_BA..15 {
            if phi[(row, col)] != if row == col { 1.0 } else { 0.0 } {
                return None;
            }
        }
    }
    Some(nav_rows_kernel(p, &phi.fixed_view::<NAV, 15>(0, 0), qd))
}

/// The kernel on the navigation rows `Φ_n` (9×15): `X = Φ_n P` (9·15·15 multiply-adds),
/// nav-nav block `X Φ_nᵀ` (9·9·15), nav-bias block `X[:, 9..]`, bias-bias block `P + Q_d`;
/// fixed-size nalgebra products (measured faster than a hand-unrolled loop, see
/// docs/performance.md). The nav-nav block is symmetrised, so the result is exactly
/// symmetric.
fn nav_rows_kernel<S>(
    p: &Matrix15,
    phi_n: &nalgebra::Matrix<f64, nalgebra::Const<NAV>, nalgebra::Const<15>, S>,
    qd: &Matrix15,
) -> Matrix15
where
    S: nalgebra::storage::Storage<f64, nalgebra::Const<NAV>, nalgebra::Const<15>>,
{
    let x = phi_n * p;
    let nn = x * phi_n.transpose();
    let mut out = p + qd;
    for j in 0..NAV {
        for i in 0..NAV {
            out[(i, j)] = 0.5 * (nn[(i, j)] + nn[(j, i)]) + qd[(i, j)];
        }
        for b in 0..BIAS {
            let v = x[(j, NAV + b)] + qd[(j, NAV + b)];
            out[(j, NAV + b)] = v;
            out[(NAV + b, j)] = v;
        }
    }
    // bias-bias block: P + Q_d, symmetrised like the rest
    for j in NAV..15 {
        for i in NAV..j {
            let v = 0.5 * (out[(i, j)] + out[(j, i)]);
            out[(i, j)] = v;
            out[(j, i)] = v;
        }
    }
    out
}

/// `P⁺ = Φ P Φᵀ + Q_d` for the 6-state model of eq. 25 (`[δV, ε]`, m/s and rad). Dense
/// (eq. 25 has no zero block at rest), evaluated as `Φ (P Φᵀ)` and symmetrised, so the
/// result is exactly symmetric. `p`, `qd` symmetric.
pub fn propagate_covariance_6(p: &Matrix6, phi: &Matrix6, qd: &Matrix6) -> Matrix6 {
    let phi_t = phi.transpose();
    let x = p * phi_t;
    let y = phi_t.tr_mul(&x);
    let mut out = Matrix6::zeros();
    for j in 0..6 {
        for i in 0..6 {
            out[(i, j)] = 0.5 * (y[(i, j)] + y[(j, i)]) + qd[(i, j)];
        }
    }
    out
}
