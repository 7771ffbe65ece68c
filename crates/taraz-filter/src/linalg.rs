//! Scalar-generic linear-algebra kernels shared by the square-root, UD, sigma-point and
//! information forms (our own implementations of textbook algorithms, see each function).

use nalgebra::{Cholesky, ComplexField, DMatrix, RealField, SMatrix, SVector, SymmetricEigen};

use crate::error::{FilterError, Result};
use crate::update::{Gate, UpdateOutcome, UpdateReport};

/// `Ok(())` when every element is finite (any real scalar), else `NonFinite(what)`.
pub(crate) fn check_finite_t<T: RealField + Copy>(values: &[T], what: &'static str) -> Result<()> {
    if values.iter().all(|v| ComplexField::is_finite(v)) {
        Ok(())
    } else {
        Err(FilterError::NonFinite(what))
    }
}

/// `x > 0` (false for NaN): the form of the checks that must reject NaN.
pub(crate) fn positive<T: RealField + Copy>(x: T) -> bool {
    x > T::zero()
}

/// `|x|` without the `Signed`/`ComplexField` method ambiguity.
pub(crate) fn abs_t<T: RealField + Copy>(x: T) -> T {
    if x < T::zero() {
        -x
    } else {
        x
    }
}

/// `√x` for a real scalar.
pub(crate) fn sqrt_t<T: RealField + Copy>(x: T) -> T {
    ComplexField::sqrt(x)
}

/// `f64 → T` (exact for f64, rounded for f32).
pub(crate) fn from_f64<T: RealField + Copy>(x: f64) -> T {
    nalgebra::convert::<f64, T>(x)
}

/// `T → f64` for diagnostics (exact for f32 and f64; NaN if not representable).
pub(crate) fn to_f64<T: RealField + Copy>(x: T) -> f64 {
    nalgebra::try_convert::<T, f64>(x).unwrap_or(f64::NAN)
}

/// Lower-triangular `L` (`r×r`, non-negative diagonal) with `L Lᵀ = A Aᵀ` for an `r×c`
/// matrix `A`: Householder reflections applied from the right zero each row beyond the
/// diagonal (an LQ factorisation `A = [L 0] Q`; the "tria" operation of square-root
/// filtering). Columns are padded with zeros when `c < r`.
pub(crate) fn tria<T: RealField + Copy>(a: &DMatrix<T>) -> DMatrix<T> {
    let (r, c0) = a.shape();
    let c = c0.max(r);
    let mut w = DMatrix::<T>::zeros(r, c);
    w.view_mut((0, 0), (r, c0)).copy_from(a);
    let two = T::one() + T::one();
    for i in 0..r {
        let mut sq = T::zero();
        for k in i..c {
            sq += w[(i, k)] * w[(i, k)];
        }
        let norm = sqrt_t(sq);
        if norm == T::zero() {
            continue;
        }
        // Reflector v = x − α e₁ with α = −sign(x₁)‖x‖ (no cancellation in v₁).
        let alpha = if w[(i, i)] > T::zero() { -norm } else { norm };
        let mut v: Vec<T> = (i..c).map(|k| w[(i, k)]).collect();
        v[0] -= alpha;
        let vtv: T = v.iter().fold(T::zero(), |s, x| s + *x * *x);
        if vtv == T::zero() {
            continue;
        }
        w[(i, i)] = alpha;
        for k in i + 1..c {
            w[(i, k)] = T::zero();
        }
        for row in i + 1..r {
            let mut dot = T::zero();
            for (idx, k) in (i..c).enumerate() {
                dot += w[(row, k)] * v[idx];
            }
            let f = two * dot / vtv;
            for (idx, k) in (i..c).enumerate() {
                w[(row, k)] -= f * v[idx];
            }
        }
    }
    let mut l = w.columns(0, r).into_owned();
    for j in 0..r {
        for i in 0..j {
            l[(i, j)] = T::zero();
        }
        if l[(j, j)] < T::zero() {
            for i in j..r {
                l[(i, j)] = -l[(i, j)];
            }
        }
    }
    l
}

/// A fixed-size matrix as a dynamic one.
pub(crate) fn dynamic<T: RealField + Copy, const R: usize, const C: usize>(
    m: &SMatrix<T, R, C>,
) -> DMatrix<T> {
    DMatrix::from_column_slice(R, C, m.as_slice())
}

/// Copies the top-left `R×C` block of a dynamic matrix into a fixed-size one.
pub(crate) fn fixed<T: RealField + Copy, const R: usize, const C: usize>(
    m: &DMatrix<T>,
    row: usize,
    col: usize,
) -> SMatrix<T, R, C> {
    SMatrix::<T, R, C>::from_fn(|i, j| m[(row + i, col + j)])
}

/// Rank-one modification of a lower Cholesky factor in place: `S Sᵀ ← S Sᵀ + σ v vᵀ`
/// with `σ = ±1` (Givens-style column sweep, Golub & Van Loan §6.5.4). A downdate that
/// would make the matrix indefinite is an error; `s` is then unspecified, so callers
/// work on a copy.
pub(crate) fn chol_rank1<T: RealField + Copy, const N: usize>(
    s: &mut SMatrix<T, N, N>,
    v: &SVector<T, N>,
    downdate: bool,
) -> Result<()> {
    let mut v = *v;
    let sign = if downdate { -T::one() } else { T::one() };
    for k in 0..N {
        let skk = s[(k, k)];
        let r2 = skk * skk + sign * v[k] * v[k];
        if !positive(r2) || !positive(skk) {
            if v[k] == T::zero() && skk >= T::zero() && !downdate {
                continue;
            }
            return Err(FilterError::Singular("Cholesky rank-one downdate"));
        }
        let r = sqrt_t(r2);
        let c = r / skk;
        let sn = v[k] / skk;
        s[(k, k)] = r;
        for i in k + 1..N {
            s[(i, k)] = (s[(i, k)] + sign * sn * v[i]) / c;
            v[i] = c * v[i] - sn * s[(i, k)];
        }
    }
    Ok(())
}

/// Symmetric equilibration of a positive semi-definite `A`: `σ_j = √a_jj` and the
/// correlation matrix `C = Σ⁻¹ A Σ⁻¹` (unit diagonal). States with `σ_j ≤ 64 ε σ_max`
/// are taken as exactly known (`σ_j = 0`, zero row and column in `C`): their variance is
/// below what the rounding of the largest entries can resolve (e.g. the `Q_d` rows of
/// noise-free constant states, zero but for the discretisation's rounding). A diagonal
/// below `−64 ε max a_jj` is an error. Factorising `C` instead of `A` makes the
/// factorisations' tolerances independent of the states' units (docs/filter.md).
pub(crate) fn equilibrate<T: RealField + Copy, const N: usize>(
    a: &SMatrix<T, N, N>,
) -> Result<(SVector<T, N>, SMatrix<T, N, N>)> {
    check_finite_t(a.as_slice(), "covariance")?;
    let tol = from_f64::<T>(64.0) * T::default_epsilon();
    let max_var = a.diagonal().amax();
    let mut sigma = SVector::<T, N>::zeros();
    for j in 0..N {
        let v = a[(j, j)];
        if v < -tol * max_var {
            return Err(FilterError::InvalidCovariance);
        }
        let sd = sqrt_t(if v > T::zero() { v } else { T::zero() });
        if sd > tol * sqrt_t(max_var) {
            sigma[j] = sd;
        }
    }
    let c = SMatrix::<T, N, N>::from_fn(|i, j| {
        if sigma[i] > T::zero() && sigma[j] > T::zero() {
            if i == j {
                T::one()
            } else {
                a[(i, j)] / sigma[i] / sigma[j]
            }
        } else {
            T::zero()
        }
    });
    Ok((sigma, c))
}

/// A factor `L` with `L Lᵀ = A` of a symmetric positive semi-definite matrix, computed
/// on the equilibrated `C` ([`equilibrate`]; `L = Σ L_C`): the Cholesky factor when it
/// exists, otherwise `V √max(Λ, 0)` from the symmetric eigendecomposition of `C`
/// (singular process noise, constant states). Eigenvalues of `C` below `−64 ε` are an
/// error.
pub(crate) fn psd_sqrt<T: RealField + Copy, const N: usize>(
    a: &SMatrix<T, N, N>,
) -> Result<SMatrix<T, N, N>> {
    let (sigma, c) = equilibrate(a)?;
    let scale = |l: SMatrix<T, N, N>| SMatrix::<T, N, N>::from_fn(|i, j| sigma[i] * l[(i, j)]);
    if let Some(ch) = Cholesky::new(c) {
        return Ok(scale(ch.l()));
    }
    let eig = SymmetricEigen::new(dynamic(&c));
    let tol = from_f64::<T>(64.0) * T::default_epsilon();
    let mut l: SMatrix<T, N, N> = fixed(&eig.eigenvectors, 0, 0);
    for j in 0..N {
        let lam = eig.eigenvalues[j];
        if lam < -tol {
            return Err(FilterError::InvalidCovariance);
        }
        let sq = sqrt_t(if lam > T::zero() { lam } else { T::zero() });
        for i in 0..N {
            l[(i, j)] *= sq;
        }
    }
    Ok(scale(l))
}

/// The shared [`UpdateReport`] (in `f64`) from a form's innovation, its covariance and
/// NIS, with the gate applied: `Ok((report, applied))`.
pub(crate) fn report<T: RealField + Copy, const M: usize>(
    innovation: &SVector<T, M>,
    s: &SMatrix<T, M, M>,
    nis: T,
    gate: Option<Gate>,
) -> Result<(UpdateReport<M>, bool)> {
    let nis = to_f64(nis);
    if !nis.is_finite() {
        return Err(FilterError::NonFinite("NIS"));
    }
    let mut rep = UpdateReport {
        innovation: innovation.map(to_f64),
        s: s.map(to_f64),
        nis,
        outcome: UpdateOutcome::Applied,
    };
    if let Some(gate) = gate {
        let threshold = gate.threshold(M)?;
        if nis > threshold {
            rep.outcome = UpdateOutcome::Rejected { nis, threshold };
            return Ok((rep, false));
        }
    }
    Ok((rep, true))
}

/// `(A + Aᵀ)/2` for any real scalar.
pub(crate) fn sym_t<T: RealField + Copy, const N: usize>(a: &SMatrix<T, N, N>) -> SMatrix<T, N, N> {
    (a + a.transpose()) * from_f64::<T>(0.5)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tria_reproduces_gram_matrix() {
        let a = DMatrix::<f64>::from_fn(4, 7, |i, j| ((i * 5 + j * 3) % 7) as f64 - 3.0);
        let l = tria(&a);
        assert!(
            (&l * l.transpose() - &a * a.transpose()).amax() < 1e-12 * (&a * a.transpose()).amax()
        );
        for i in 0..4 {
            assert!(l[(i, i)] >= 0.0);
            for j in i + 1..4 {
                assert_eq!(l[(i, j)], 0.0);
            }
        }
    }

    #[test]
    fn rank_one_update_and_downdate() {
        let a = SMatrix::<f64, 3, 3>::new(4.0, 1.0, 0.5, 1.0, 3.0, 0.2, 0.5, 0.2, 2.0);
        let v = SVector::<f64, 3>::new(0.3, -0.7, 1.1);
        let mut s = Cholesky::new(a).map(|c| c.l()).unwrap_or_default();
        chol_rank1(&mut s, &v, false).expect("update");
        assert!((s * s.transpose() - (a + v * v.transpose())).amax() < 1e-13);
        chol_rank1(&mut s, &v, true).expect("downdate");
        assert!((s * s.transpose() - a).amax() < 1e-13);
        // Downdating by more than the matrix holds fails.
        assert!(chol_rank1(&mut s, &(v * 10.0), true).is_err());
    }
}
