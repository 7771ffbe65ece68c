//! Square-root covariance form: `P = S Sᵀ` with `S` lower triangular, propagated by
//! orthogonal transformations only (Kaminski, Bryson & Schmidt 1971; the array forms of
//! Kailath, Sayed & Hassibi 2000, ch. 12). Generic over the real scalar `T` (`f64`
//! default); `f32` keeps `P` positive semi-definite by construction.

use nalgebra::{Cholesky, DMatrix, RealField, SMatrix, SVector};

use crate::error::{FilterError, Result};
use crate::gaussian::Gaussian;
use crate::linalg::{check_finite_t, fixed, positive, psd_sqrt, report, to_f64, tria};
use crate::update::{Gate, UpdateReport};

/// A Gaussian `𝒩(mean, S Sᵀ)` carried by its lower-triangular factor `S` (non-negative
/// diagonal).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SqrtGaussian<const N: usize, T: RealField + Copy = f64> {
    /// Mean `x̂` (state units).
    pub mean: SVector<T, N>,
    /// Lower-triangular factor `S`, `P = S Sᵀ` (state units).
    pub sqrt: SMatrix<T, N, N>,
}

impl<const N: usize, T: RealField + Copy> SqrtGaussian<N, T> {
    /// From mean and covariance (Cholesky; a singular positive semi-definite `P` is
    /// factorised through its eigendecomposition and re-triangularised).
    pub fn new(mean: SVector<T, N>, cov: SMatrix<T, N, N>) -> Result<Self> {
        check_finite_t(mean.as_slice(), "mean")?;
        let s = psd_sqrt(&cov)?;
        Self::from_factor(mean, &s)
    }

    /// From mean and any square factor `A` with `P = A Aᵀ` (re-triangularised).
    pub fn from_factor(mean: SVector<T, N>, a: &SMatrix<T, N, N>) -> Result<Self> {
        check_finite_t(mean.as_slice(), "mean")?;
        check_finite_t(a.as_slice(), "covariance factor")?;
        let l = tria(&DMatrix::from_column_slice(N, N, a.as_slice()));
        Ok(Self {
            mean,
            sqrt: fixed(&l, 0, 0),
        })
    }

    /// `P = S Sᵀ`.
    pub fn cov(&self) -> SMatrix<T, N, N> {
        self.sqrt * self.sqrt.transpose()
    }

    /// Time update `x⁻ = Φ x (+ B u)`, `S⁻ = tria([Φ S, L_Q])` with `L_Q L_Qᵀ = Q_d`
    /// (Cholesky, or eigen-factor for singular `Q_d`).
    pub fn predict(
        &self,
        phi: &SMatrix<T, N, N>,
        qd: &SMatrix<T, N, N>,
        bu: Option<&SVector<T, N>>,
    ) -> Result<Self> {
        let lq = psd_sqrt(qd)?;
        self.predict_factored(phi, &lq, bu)
    }

    /// As [`Self::predict`] with a precomputed factor `L_Q` of `Q_d` (any square `L_Q`
    /// with `L_Q L_Qᵀ = Q_d`; cache it while `Q_d` is constant).
    pub fn predict_factored(
        &self,
        phi: &SMatrix<T, N, N>,
        sqrt_qd: &SMatrix<T, N, N>,
        bu: Option<&SVector<T, N>>,
    ) -> Result<Self> {
        check_finite_t(phi.as_slice(), "Φ")?;
        check_finite_t(sqrt_qd.as_slice(), "Q_d factor")?;
        let mut mean = phi * self.mean;
        if let Some(bu) = bu {
            check_finite_t(bu.as_slice(), "B·u")?;
            mean += bu;
        }
        let ps = phi * self.sqrt;
        let mut pre = DMatrix::<T>::zeros(N, 2 * N);
        pre.view_mut((0, 0), (N, N)).copy_from(&ps);
        pre.view_mut((0, N), (N, N)).copy_from(sqrt_qd);
        let s: SMatrix<T, N, N> = fixed(&tria(&pre), 0, 0);
        check_finite_t(mean.as_slice(), "predicted mean")?;
        check_finite_t(s.as_slice(), "predicted covariance factor")?;
        Ok(Self { mean, sqrt: s })
    }

    /// Measurement update with innovation `ν = z ⊖ ẑ`, `H`, `R` (positive definite), by
    /// one triangularisation of the array
    /// `[[L_R, H S], [0, S]] → [[S_e, 0], [K̄, S⁺]]`:
    /// `S_e S_eᵀ = H P Hᵀ + R`, `K = K̄ S_e⁻¹`, `x⁺ = x + K̄ (S_e⁻¹ ν)`.
    /// Returns the shared [`UpdateReport`]; a gated-out measurement returns the prior.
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
        let lr = Cholesky::new(*r)
            .ok_or(FilterError::InnovationNotPositiveDefinite)?
            .l();
        self.update_factored(innovation, h, &lr, gate)
    }

    /// As [`Self::update`] with a precomputed factor `L_R` of `R` (`L_R L_Rᵀ = R`).
    pub fn update_factored<const M: usize>(
        &self,
        innovation: &SVector<T, M>,
        h: &SMatrix<T, M, N>,
        sqrt_r: &SMatrix<T, M, M>,
        gate: Option<Gate>,
    ) -> Result<(Self, UpdateReport<M>)> {
        check_finite_t(innovation.as_slice(), "innovation")?;
        check_finite_t(h.as_slice(), "H")?;
        check_finite_t(sqrt_r.as_slice(), "R factor")?;
        let hs = h * self.sqrt;
        let mut pre = DMatrix::<T>::zeros(M + N, M + N);
        pre.view_mut((0, 0), (M, M)).copy_from(sqrt_r);
        pre.view_mut((0, M), (M, N)).copy_from(&hs);
        pre.view_mut((M, M), (N, N)).copy_from(&self.sqrt);
        let post = tria(&pre);
        let se: SMatrix<T, M, M> = fixed(&post, 0, 0);
        let kbar: SMatrix<T, N, M> = fixed(&post, M, 0);
        let s_post: SMatrix<T, N, N> = fixed(&post, M, M);
        let w = se
            .solve_lower_triangular(innovation)
            .ok_or(FilterError::InnovationNotPositiveDefinite)?;
        if (0..M).any(|i| !positive(se[(i, i)])) {
            return Err(FilterError::InnovationNotPositiveDefinite);
        }
        let nis = w.dot(&w);
        let (rep, applied) = report(innovation, &(se * se.transpose()), nis, gate)?;
        if !applied {
            return Ok((*self, rep));
        }
        let mean = self.mean + kbar * w;
        check_finite_t(mean.as_slice(), "posterior mean")?;
        check_finite_t(s_post.as_slice(), "posterior covariance factor")?;
        Ok((Self { mean, sqrt: s_post }, rep))
    }

    /// Reset `P ← G P Gᵀ` (e.g. an error-state reset Jacobian): `S ← tria(G S)`.
    pub fn transform(&self, g: &SMatrix<T, N, N>) -> Result<Self> {
        check_finite_t(g.as_slice(), "reset Jacobian")?;
        Self::from_factor(self.mean, &(g * self.sqrt))
    }

    /// The same state in `f64` (for comparison with the `f64` filters).
    pub fn to_f64(&self) -> SqrtGaussian<N, f64> {
        SqrtGaussian {
            mean: self.mean.map(to_f64),
            sqrt: self.sqrt.map(to_f64),
        }
    }
}

impl<const N: usize> SqrtGaussian<N, f64> {
    /// From a covariance-form [`Gaussian`].
    pub fn from_gaussian(g: &Gaussian<N>) -> Result<Self> {
        Self::new(g.mean, g.cov)
    }

    /// Back to the covariance form (`P = S Sᵀ`, exactly symmetric).
    pub fn to_gaussian(&self) -> Gaussian<N> {
        let cov = self.cov();
        Gaussian {
            mean: self.mean,
            cov: crate::gaussian::symmetrize(&cov),
        }
    }
}
