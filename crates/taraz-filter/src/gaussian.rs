//! Gaussian state: mean and covariance of an `N`-dimensional random vector.

use nalgebra::{Cholesky, RealField, SMatrix, SVector};

use crate::error::{FilterError, Result};
use crate::linalg::{check_finite_t, from_f64, sqrt_t};

/// An `N`-dimensional Gaussian belief `𝒩(mean, cov)`.
///
/// Fields are public for convenience; [`Gaussian::new`] validates them. The units are
/// those of the user's state vector; `cov` is in the square of those units. Generic over
/// the real scalar `T` (`f64` default).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gaussian<const N: usize, T: RealField + Copy = f64> {
    /// Mean (state estimate) `x̂`.
    pub mean: SVector<T, N>,
    /// Covariance `P = E[(x − x̂)(x − x̂)ᵀ]`, symmetric positive (semi-)definite.
    pub cov: SMatrix<T, N, N>,
}

/// Relative asymmetry tolerated by [`Gaussian::new`] in `f64`: a few thousand ulps of the
/// largest element, enough for covariances produced by floating-point products (in
/// general `max(1e-12, 4096 ε)`: 4.9e-4 in `f32`).
const SYMMETRY_TOL: f64 = 1e-12;

impl<const N: usize, T: RealField + Copy> Gaussian<N, T> {
    /// Builds a Gaussian after checking that mean and covariance are finite, the
    /// covariance is symmetric (to a relative `max(1e-12, 4096 ε)` of its largest
    /// element) and its diagonal is non-negative. The covariance is stored symmetrised.
    pub fn new(mean: SVector<T, N>, cov: SMatrix<T, N, N>) -> Result<Self> {
        check_finite_t(mean.as_slice(), "mean")?;
        check_finite_t(cov.as_slice(), "covariance")?;
        let scale = cov.amax();
        let tol = from_f64::<T>(SYMMETRY_TOL).max(from_f64::<T>(4096.0) * T::default_epsilon());
        if (cov - cov.transpose()).amax() > tol * scale
            || cov.diagonal().iter().any(|d| *d < T::zero())
        {
            return Err(FilterError::InvalidCovariance);
        }
        Ok(Self {
            mean,
            cov: symmetrize(&cov),
        })
    }

    /// Builds a Gaussian with diagonal covariance `diag(std²)` (std in state units).
    pub fn from_std(mean: SVector<T, N>, std: SVector<T, N>) -> Result<Self> {
        Self::new(mean, SMatrix::from_diagonal(&std.component_mul(&std)))
    }

    /// Standard deviations `sqrt(diag P)` (state units).
    pub fn std(&self) -> SVector<T, N> {
        self.cov.diagonal().map(|v| sqrt_t(v.max(T::zero())))
    }

    /// `true` when the covariance admits a Cholesky factorisation (strictly positive
    /// definite up to rounding) and is exactly symmetric.
    pub fn is_positive_definite(&self) -> bool {
        self.cov == self.cov.transpose() && Cholesky::new(self.cov).is_some()
    }
}

/// `(A + Aᵀ)/2`, the symmetric part of a square matrix.
pub fn symmetrize<T: RealField + Copy, const N: usize>(a: &SMatrix<T, N, N>) -> SMatrix<T, N, N> {
    (a + a.transpose()) * from_f64::<T>(0.5)
}
