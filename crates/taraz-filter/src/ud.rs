//! UD form: `P = U D Uᵀ` with `U` unit upper triangular and `D` diagonal non-negative.
//! Measurement update by Bierman's scalar algorithm and time update by Thornton's
//! modified weighted Gram–Schmidt (Bierman 1977, "Factorization Methods for Discrete
//! Sequential Estimation", ch. V and VI; Thornton & Bierman 1980). No square roots;
//! generic over the real scalar `T` (`f64` default).

use nalgebra::{Cholesky, DMatrix, RealField, SMatrix, SVector};

use crate::error::{FilterError, Result};
use crate::gaussian::Gaussian;
use crate::linalg::{abs_t, check_finite_t, equilibrate, from_f64, positive, report, to_f64};
use crate::update::{Gate, UpdateReport};

/// A Gaussian `𝒩(mean, U D Uᵀ)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UdGaussian<const N: usize, T: RealField + Copy = f64> {
    /// Mean `x̂` (state units).
    pub mean: SVector<T, N>,
    /// Unit upper-triangular factor `U`.
    pub u: SMatrix<T, N, N>,
    /// Diagonal `D` (state units², ≥ 0).
    pub d: SVector<T, N>,
}

/// `U D Uᵀ` factorisation of a symmetric positive semi-definite matrix (backward
/// column sweep, Bierman 1977 §III.2) on the equilibrated correlation matrix `C`
/// (`linalg::equilibrate`: states with `σ_j ≤ 64 ε σ_max` are exactly known), so the
/// tolerances do not depend on the states' units: a pivot of `C` below `−64 ε` is an
/// error; a pivot in `[−64 ε, 64 ε]` (state determined by the later ones up to rounding)
/// is zero with its column. Then `U = Σ U_C Σ⁻¹`, `D = Σ² D_C`.
pub fn ud_factor<T: RealField + Copy, const N: usize>(
    p: &SMatrix<T, N, N>,
) -> Result<(SMatrix<T, N, N>, SVector<T, N>)> {
    let (sigma, c) = equilibrate(p)?;
    let tol = from_f64::<T>(64.0) * T::default_epsilon();
    let mut u = SMatrix::<T, N, N>::identity();
    let mut d = SVector::<T, N>::zeros();
    for j in (0..N).rev() {
        let mut dj = c[(j, j)];
        for k in j + 1..N {
            dj -= d[k] * u[(j, k)] * u[(j, k)];
        }
        if dj < -tol {
            return Err(FilterError::InvalidCovariance);
        }
        if dj <= tol {
            continue;
        }
        d[j] = dj;
        for i in 0..j {
            let mut a = c[(i, j)];
            for k in j + 1..N {
                a -= d[k] * u[(i, k)] * u[(j, k)];
            }
            u[(i, j)] = a / d[j];
        }
    }
    for j in 0..N {
        d[j] *= sigma[j] * sigma[j];
        if sigma[j] > T::zero() {
            for i in 0..j {
                u[(i, j)] = u[(i, j)] * sigma[i] / sigma[j];
            }
        }
    }
    Ok((u, d))
}

impl<const N: usize, T: RealField + Copy> UdGaussian<N, T> {
    /// From mean and covariance (see [`ud_factor`]).
    pub fn new(mean: SVector<T, N>, cov: SMatrix<T, N, N>) -> Result<Self> {
        check_finite_t(mean.as_slice(), "mean")?;
        let (u, d) = ud_factor(&cov)?;
        Ok(Self { mean, u, d })
    }

    /// `P = U D Uᵀ`.
    pub fn cov(&self) -> SMatrix<T, N, N> {
        let ud = SMatrix::<T, N, N>::from_fn(|i, j| self.u[(i, j)] * self.d[j]);
        ud * self.u.transpose()
    }

    /// Thornton's time update `P⁻ = Φ U D Uᵀ Φᵀ + Q_d` with `Q_d = U_q D_q U_qᵀ`
    /// factorised here (see [`Self::predict_factored`] to cache it).
    pub fn predict(
        &self,
        phi: &SMatrix<T, N, N>,
        qd: &SMatrix<T, N, N>,
        bu: Option<&SVector<T, N>>,
    ) -> Result<Self> {
        let (uq, dq) = ud_factor(qd)?;
        self.predict_factored(phi, &uq, &dq, bu)
    }

    /// Thornton's modified weighted Gram–Schmidt: the rows of `W = [Φ U, U_q]` (N×2N)
    /// are made orthogonal in the `D̃ = diag(D, D_q)` inner product from the last to the
    /// first; `d⁻_j = ‖w_j‖²_D̃`, `U⁻_ij = ⟨w_i, w_j⟩_D̃ / d⁻_j`. Only `D̃`-weighted sums
    /// of squares enter `d⁻`, so it stays non-negative in any precision.
    pub fn predict_factored(
        &self,
        phi: &SMatrix<T, N, N>,
        uq: &SMatrix<T, N, N>,
        dq: &SVector<T, N>,
        bu: Option<&SVector<T, N>>,
    ) -> Result<Self> {
        check_finite_t(phi.as_slice(), "Φ")?;
        check_finite_t(uq.as_slice(), "U_q")?;
        check_finite_t(dq.as_slice(), "D_q")?;
        if dq.iter().any(|v| *v < T::zero()) {
            return Err(FilterError::InvalidCovariance);
        }
        let mut mean = phi * self.mean;
        if let Some(bu) = bu {
            check_finite_t(bu.as_slice(), "B·u")?;
            mean += bu;
        }
        let mut w = DMatrix::<T>::zeros(N, 2 * N);
        w.view_mut((0, 0), (N, N)).copy_from(&(phi * self.u));
        w.view_mut((0, N), (N, N)).copy_from(uq);
        let dt: Vec<T> = self.d.iter().chain(dq.iter()).copied().collect();
        let mut u = SMatrix::<T, N, N>::identity();
        let mut d = SVector::<T, N>::zeros();
        for j in (0..N).rev() {
            let mut dj = T::zero();
            for (k, &wk) in dt.iter().enumerate() {
                dj += wk * w[(j, k)] * w[(j, k)];
            }
            d[j] = dj;
            if !positive(dj) {
                continue;
            }
            for i in 0..j {
                let mut a = T::zero();
                for (k, &wk) in dt.iter().enumerate() {
                    a += w[(i, k)] * wk * w[(j, k)];
                }
                let uij = a / dj;
                u[(i, j)] = uij;
                for k in 0..2 * N {
                    let wjk = w[(j, k)];
                    w[(i, k)] -= uij * wjk;
                }
            }
        }
        check_finite_t(mean.as_slice(), "predicted mean")?;
        check_finite_t(d.as_slice(), "predicted D")?;
        check_finite_t(u.as_slice(), "predicted U")?;
        Ok(Self { mean, u, d })
    }

    /// Bierman's scalar update for `z = hᵀ x + v`, `Var(v) = r > 0`, innovation `ν`.
    /// Returns the new state and the innovation variance `s = hᵀ P h + r`.
    ///
    /// With `f = Uᵀ h`, `g = D f`, `α₀ = r`, for `j = 1..N`: `α_j = α_{j−1} + f_j g_j`,
    /// `d⁺_j = d_j α_{j−1}/α_j`, `U⁺_ij = U_ij − (f_j/α_{j−1}) b_i`, `b_i += U_ij g_j`
    /// (`i < j`, `b_j = g_j`); gain `k = b / α_N`.
    pub fn update_scalar(&self, innovation: T, h: &SVector<T, N>, r: T) -> Result<(Self, T)> {
        if !positive(r) {
            return Err(FilterError::InnovationNotPositiveDefinite);
        }
        let f = self.u.transpose() * h;
        let g = self.d.component_mul(&f);
        let mut u = self.u;
        let mut d = self.d;
        let mut b = SVector::<T, N>::zeros();
        let mut alpha = r;
        for j in 0..N {
            let alpha_prev = alpha;
            alpha = alpha_prev + f[j] * g[j];
            let lambda = -f[j] / alpha_prev;
            d[j] = d[j] * alpha_prev / alpha;
            b[j] = g[j];
            for i in 0..j {
                let uij = u[(i, j)];
                u[(i, j)] = uij + b[i] * lambda;
                b[i] += uij * g[j];
            }
        }
        if !positive(alpha) {
            return Err(FilterError::InnovationNotPositiveDefinite);
        }
        let mean = self.mean + b * (innovation / alpha);
        Ok((Self { mean, u, d }, alpha))
    }

    /// Vector update with innovation `ν`, `H`, `R` (positive definite). A non-diagonal
    /// `R = L Lᵀ` is decorrelated first (`L⁻¹ν`, `L⁻¹H`, unit noise); then one Bierman
    /// scalar update per component, each innovation re-linearised on the running mean
    /// so the result equals the batch update. The report (batch `S = H P Hᵀ + R`, NIS)
    /// and the gate use the prior.
    pub fn update<const M: usize>(
        &self,
        innovation: &SVector<T, M>,
        h: &SMatrix<T, M, N>,
        r: &SMatrix<T, M, M>,
        gate: Option<Gate>,
    ) -> Result<(Self, UpdateReport<M>)> {
        check_finite_t(innovation.as_slice(), "innovation")?;
        check_finite_t(h.as_slice(), "H")?;
        check_finite_t(r.as_slice(), "R")?;
        // S = (H U) D (H U)ᵀ + R in O(N² M), without forming P.
        let hu = h * self.u;
        let hud = SMatrix::<T, M, N>::from_fn(|i, j| hu[(i, j)] * self.d[j]);
        let s = hud * hu.transpose() + r;
        let s = (s + s.transpose()) * from_f64::<T>(0.5);
        let chol = Cholesky::new(s).ok_or(FilterError::InnovationNotPositiveDefinite)?;
        let nis = innovation.dot(&chol.solve(innovation));
        let (rep, applied) = report(innovation, &s, nis, gate)?;
        if !applied {
            return Ok((*self, rep));
        }
        let diagonal = (0..M).all(|i| (0..M).all(|j| i == j || r[(i, j)] == T::zero()));
        let (nu, hh, rr) = if diagonal {
            (*innovation, *h, r.diagonal())
        } else {
            let l = Cholesky::new(*r)
                .ok_or(FilterError::InnovationNotPositiveDefinite)?
                .l();
            let nu = l
                .solve_lower_triangular(innovation)
                .ok_or(FilterError::Singular("R"))?;
            let hh = l
                .solve_lower_triangular(h)
                .ok_or(FilterError::Singular("R"))?;
            (nu, hh, SVector::<T, M>::repeat(T::one()))
        };
        let mut out = *self;
        for i in 0..M {
            let hi = hh.row(i).transpose();
            let nui = nu[i] - hi.dot(&(out.mean - self.mean));
            out = out.update_scalar(nui, &hi, rr[i])?.0;
        }
        check_finite_t(out.mean.as_slice(), "posterior mean")?;
        check_finite_t(out.d.as_slice(), "posterior D")?;
        check_finite_t(out.u.as_slice(), "posterior U")?;
        Ok((out, rep))
    }

    /// Reset `P ← G P Gᵀ`: refactorised from the transformed covariance.
    pub fn transform(&self, g: &SMatrix<T, N, N>) -> Result<Self> {
        check_finite_t(g.as_slice(), "reset Jacobian")?;
        let p = g * self.cov() * g.transpose();
        Self::new(self.mean, (p + p.transpose()) * from_f64::<T>(0.5))
    }

    /// Smallest `d_j / max d` (0 for a singular `P`): a cheap conditioning indicator.
    pub fn min_relative_pivot(&self) -> T {
        let mx = self.d.amax();
        if mx == T::zero() {
            return T::zero();
        }
        let mn = self.d.iter().fold(mx, |a, b| if *b < a { *b } else { a });
        abs_t(mn) / mx
    }

    /// The same state in `f64`.
    pub fn to_f64(&self) -> UdGaussian<N, f64> {
        UdGaussian {
            mean: self.mean.map(to_f64),
            u: self.u.map(to_f64),
            d: self.d.map(to_f64),
        }
    }
}

impl<const N: usize> UdGaussian<N, f64> {
    /// From a covariance-form [`Gaussian`].
    pub fn from_gaussian(g: &Gaussian<N>) -> Result<Self> {
        Self::new(g.mean, g.cov)
    }

    /// Back to the covariance form (exactly symmetric).
    pub fn to_gaussian(&self) -> Gaussian<N> {
        Gaussian {
            mean: self.mean,
            cov: crate::gaussian::symmetrize(&self.cov()),
        }
    }
}
