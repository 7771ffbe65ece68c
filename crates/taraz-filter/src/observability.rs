//! Observability of a linear time-invariant system `ẋ = F x`, `z = H x` (or its
//! discrete analogue: the analysis only uses the Krylov sequence `H, HF, HF², …`).
//!
//! * **Rank**: the observable subspace is the smallest `F`-invariant subspace containing
//!   the rows of `H`, built by a Krylov iteration (rows `H, HF, HF², …`, each new row
//!   orthogonalised twice against the basis so far and kept when its remainder exceeds
//!   [`RANK_TOL`] of its own norm). This avoids the huge spread of the plain stacked
//!   matrix `[H; HF; …; HFⁿ⁻¹]`, whose blocks grow like `‖F‖ᵏ`.
//! * **Unobservable directions**: an orthonormal basis of the complement of that subspace
//!   (eigenvectors of the projector `I − BᵀB` with eigenvalue ≈ 1), put in reduced
//!   row-echelon form so that each direction has one pivot state and reads as a named
//!   combination ([`describe`]), then normalised to unit length.
//! * **Degree of observability** per state: from the singular values `σᵢ` and right
//!   singular vectors of the stacked matrix `O` whose blocks `HFᵏ` (k = 0 … n−1) are
//!   each scaled to unit Frobenius norm,
//!   `d_j = 1 / (σ_max √((OᵀO)⁺_jj))` ∈ (0, 1], the pseudo-inverse keeping
//!   `σᵢ > RANK_TOL σ_max`. A state along a singular direction σ has `d ≈ σ/σ_max`
//!   (the ratio of the posterior σ it would get from unit-information stacked
//!   measurements to the best state's); a state with a component above 1e-6 in an
//!   unobservable direction gets 0.
//!
//! Units matter for the degree (not for the rank): pass `scale` so that the analysis runs
//! in comparable coordinates `x = D x_s` (`D = diag(scale)`), i.e. on `F_s = D⁻¹ F D`,
//! `H_s = H D`. The measurement rows are normalised to unit length in any case (the
//! result does not depend on the measurement units).

use nalgebra::{DMatrix, DVector, SymmetricEigen};

use crate::error::{check_finite, FilterError, Result};

/// Relative tolerance of the Krylov rank test and of the pseudo-inverse in the degree of
/// observability: a new Krylov row counts when its part orthogonal to the basis exceeds
/// `RANK_TOL` of its norm (well above the ~1e-15 left by two Gram–Schmidt passes, well
/// below the smallest genuine coupling of the INS models, ~1e-7 after scaling).
pub const RANK_TOL: f64 = 1e-10;

/// Pivot threshold of the echelon form of the unobservable basis (entries of unit
/// vectors below it count as zero).
const PIVOT_TOL: f64 = 1e-9;

/// A state takes part in an unobservable direction when its component exceeds this.
const NULL_COMPONENT_TOL: f64 = 1e-6;

/// Result of [`observability`], in the (scaled) analysis coordinates.
#[derive(Debug, Clone, PartialEq)]
pub struct Observability {
    /// Dimension of the observable subspace (rank of the observability matrix).
    pub rank: usize,
    /// Orthonormal basis (rows) of the observable subspace.
    pub observable: Vec<DVector<f64>>,
    /// Unobservable directions: unit vectors spanning the complement of the observable
    /// subspace, in reduced row-echelon form (one pivot state each, so not mutually
    /// orthogonal in general).
    pub unobservable: Vec<DVector<f64>>,
    /// Singular values of the block-normalised stacked matrix, descending.
    pub singular_values: Vec<f64>,
    /// Degree of observability per state, 0 (unobservable) … 1 (best observed).
    pub degree: Vec<f64>,
}

/// Observability analysis of `(F, H)` (`F` n×n, `H` m×n), optionally in scaled
/// coordinates `x = diag(scale) x_s` (see the module docs).
///
/// Errors: non-square `F`, `H` with a different number of columns, `scale` of the wrong
/// length or with a zero/non-finite entry, non-finite `F` or `H`.
pub fn observability(
    f: &DMatrix<f64>,
    h: &DMatrix<f64>,
    scale: Option<&DVector<f64>>,
) -> Result<Observability> {
    let n = f.ncols();
    if f.nrows() != n || h.ncols() != n {
        return Err(FilterError::InvalidArgument(
            "observability: F must be n×n and H m×n",
        ));
    }
    check_finite(f.as_slice(), "F")?;
    check_finite(h.as_slice(), "H")?;
    let (f_s, mut h_s) = match scale {
        Some(d) => {
            if d.len() != n || d.iter().any(|s| !s.is_finite() || *s == 0.0) {
                return Err(FilterError::InvalidArgument(
                    "observability: scale needs n finite non-zero entries",
                ));
            }
            let dm = DMatrix::from_diagonal(d);
            let d_inv = DMatrix::from_diagonal(&d.map(|s| 1.0 / s));
            (&d_inv * f * &dm, h * &dm)
        }
        None => (f.clone(), h.clone()),
    };
    for mut row in h_s.row_iter_mut() {
        let nrm = row.norm();
        if nrm > 0.0 {
            row /= nrm;
        }
    }
    let observable = observable_basis(&f_s, &h_s);
    let rank = observable.len();
    let unobservable = unobservable_directions(&observable, n);
    let (singular_values, degree) = degree_of_observability(&f_s, &h_s, &unobservable);
    Ok(Observability {
        rank,
        observable,
        unobservable,
        singular_values,
        degree,
    })
}

/// Orthonormal basis (as vectors) of the observable subspace (Krylov iteration).
fn observable_basis(f: &DMatrix<f64>, h: &DMatrix<f64>) -> Vec<DVector<f64>> {
    let n = f.ncols();
    let mut basis: Vec<DVector<f64>> = Vec::new();
    let mut frontier: Vec<DVector<f64>> = h.row_iter().map(|r| r.transpose()).collect();
    let ft = f.transpose();
    for _ in 0..=n {
        let mut next = Vec::new();
        for r in frontier {
            let r0 = r.norm();
            if r0 == 0.0 {
                continue;
            }
            let mut v = r.clone();
            for _ in 0..2 {
                for b in &basis {
                    let p = b.dot(&v);
                    v -= b * p;
                }
            }
            let nv = v.norm();
            if nv > RANK_TOL * r0 && basis.len() < n {
                let u = v / nv;
                next.push(&ft * &u);
                basis.push(u);
            }
        }
        if next.is_empty() {
            break;
        }
        frontier = next;
    }
    basis
}

/// Unit-length echelon basis of the orthogonal complement of `basis` in ℝⁿ.
fn unobservable_directions(basis: &[DVector<f64>], n: usize) -> Vec<DVector<f64>> {
    // Complement: eigenvectors of I − BᵀB with eigenvalue ≈ 1 (the others are ≈ 0).
    let mut proj = DMatrix::<f64>::identity(n, n);
    for b in basis {
        proj -= b * b.transpose();
    }
    let eig = SymmetricEigen::new(proj);
    let null_rows: Vec<DVector<f64>> = (0..n)
        .filter(|&i| eig.eigenvalues[i] > 0.5)
        .map(|i| eig.eigenvectors.column(i).into_owned())
        .collect();
    if null_rows.is_empty() {
        return null_rows;
    }
    let m = DMatrix::from_fn(null_rows.len(), n, |i, j| null_rows[i][j]);
    rref(m)
        .row_iter()
        .map(|row| {
            let v: DVector<f64> = row.transpose();
            let nv = v.norm();
            if nv > 0.0 {
                v / nv
            } else {
                v
            }
        })
        .filter(|v| v.norm() > 0.5)
        .collect()
}

/// Singular values (descending) of the block-normalised stacked matrix and the degree
/// of observability per state (module docs).
fn degree_of_observability(
    f: &DMatrix<f64>,
    h: &DMatrix<f64>,
    unobservable: &[DVector<f64>],
) -> (Vec<f64>, Vec<f64>) {
    let n = f.ncols();
    let m = h.nrows();
    let mut o = DMatrix::zeros(m * n, n);
    let mut blk = h.clone();
    for k in 0..n {
        let nb = blk.norm();
        let scaled = if nb > 0.0 { &blk / nb } else { blk.clone() };
        o.view_mut((k * m, 0), (m, n)).copy_from(&scaled);
        blk = &blk * f;
    }
    let svd = o.svd(false, true);
    let mut sv: Vec<f64> = svd.singular_values.iter().copied().collect();
    let v_t = svd.v_t.unwrap_or_else(|| DMatrix::identity(n, n));
    let smax = sv.iter().copied().fold(0.0, f64::max);
    let mut degree = vec![0.0; n];
    for (j, d) in degree.iter_mut().enumerate() {
        let in_null = unobservable.iter().any(|v| v[j].abs() > NULL_COMPONENT_TOL);
        if in_null || smax == 0.0 {
            continue;
        }
        let mut acc = 0.0;
        for (i, &s) in sv.iter().enumerate() {
            if s > RANK_TOL * smax {
                acc += v_t[(i, j)] * v_t[(i, j)] / (s * s);
            }
        }
        *d = if acc > 0.0 {
            1.0 / (smax * acc.sqrt())
        } else {
            0.0
        };
    }
    sv.sort_by(|a, b| b.total_cmp(a));
    (sv, degree)
}

/// Reduced row-echelon form of the rows of `m` (pivot: the largest entry of the column
/// among the remaining rows; entries below 1e-9 are not pivots).
fn rref(mut m: DMatrix<f64>) -> DMatrix<f64> {
    let (rows, cols) = m.shape();
    let mut r = 0;
    for c in 0..cols {
        if r == rows {
            break;
        }
        let (p, val) = (r..rows)
            .map(|i| (i, m[(i, c)].abs()))
            .fold((r, 0.0), |acc, x| if x.1 > acc.1 { x } else { acc });
        if val < PIVOT_TOL {
            continue;
        }
        m.swap_rows(r, p);
        let piv = m[(r, c)];
        for j in 0..cols {
            m[(r, j)] /= piv;
        }
        for i in 0..rows {
            if i != r {
                let k = m[(i, c)];
                if k != 0.0 {
                    for j in 0..cols {
                        m[(i, j)] -= k * m[(r, j)];
                    }
                }
            }
        }
        r += 1;
    }
    m
}

/// Writes a direction as a named combination, largest component first and made positive:
/// e.g. `0.657·a + 0.568·b − 0.021·c`. Components below 1e-9 of the largest are left out;
/// a unit coefficient (±5e-4) is written as the bare name, coefficients below 1e-3 in
/// scientific notation. `names` must have one entry per component (missing names are
/// written as `x[i]`).
pub fn describe<S: AsRef<str>>(v: &DVector<f64>, names: &[S]) -> String {
    let vmax = v.iter().fold(0.0f64, |a, x| a.max(x.abs()));
    let imax = (0..v.len())
        .max_by(|&a, &b| v[a].abs().total_cmp(&v[b].abs()))
        .unwrap_or(0);
    let sgn = if !v.is_empty() && v[imax] < 0.0 {
        -1.0
    } else {
        1.0
    };
    let mut terms: Vec<(usize, f64)> = (0..v.len())
        .map(|i| (i, sgn * v[i]))
        .filter(|(_, c)| c.abs() >= 1e-9 * vmax)
        .collect();
    terms.sort_by(|a, b| b.1.abs().total_cmp(&a.1.abs()));
    let name = |i: usize| -> String {
        names
            .get(i)
            .map(|s| s.as_ref().to_string())
            .unwrap_or_else(|| format!("x[{i}]"))
    };
    let mut out = String::new();
    for (k, (i, c)) in terms.iter().enumerate() {
        let mag = c.abs();
        let sign = if *c < 0.0 { "−" } else { "+" };
        if k == 0 {
            if *c < 0.0 {
                out.push('−');
            }
        } else {
            out.push_str(&format!(" {sign} "));
        }
        if (mag - 1.0).abs() < 5e-4 {
            out.push_str(&name(*i));
        } else if mag >= 1e-3 {
            out.push_str(&format!("{mag:.3}·{}", name(*i)));
        } else {
            out.push_str(&format!("{mag:.2e}·{}", name(*i)));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rref_gives_unit_pivots() {
        let m = DMatrix::from_row_slice(2, 3, &[2.0, 4.0, 0.0, 1.0, 0.0, 1.0]);
        let r = rref(m);
        assert!((r[(0, 0)] - 1.0).abs() < 1e-12);
        assert!(r[(1, 0)].abs() < 1e-12);
        // Second pivot in column 1 (row 2 − row 1/2 = [0, −2, 1] → [0, 1, −0.5]).
        assert!((r[(1, 1)] - 1.0).abs() < 1e-12);
        assert!((r[(1, 2)] + 0.5).abs() < 1e-12);
        assert!((r[(0, 2)] - 1.0).abs() < 1e-12);
    }
}
