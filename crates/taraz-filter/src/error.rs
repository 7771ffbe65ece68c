//! Error type of the crate.

/// Everything that can go wrong in a filter step. Errors are values: a failed step
/// never modifies the input state (all steps are pure functions).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FilterError {
    /// The innovation covariance `S = H P Hᵀ + R` is not symmetric positive definite
    /// (Cholesky factorisation failed, or a scalar `s ≤ 0` in a sequential update).
    #[error("innovation covariance is not positive definite")]
    InnovationNotPositiveDefinite,
    /// An input (named) or a computed result contains NaN or ±∞.
    #[error("non-finite value in {0}")]
    NonFinite(&'static str),
    /// A covariance matrix handed to a constructor is not symmetric or has a negative
    /// diagonal element.
    #[error("covariance is not a valid (symmetric, non-negative diagonal) matrix")]
    InvalidCovariance,
    /// Sequential scalar updates need a diagonal measurement noise `R`.
    #[error("sequential update requires a diagonal measurement noise matrix R")]
    NonDiagonalNoise,
    /// A probability outside the open interval (0, 1).
    #[error("probability {0} is outside (0, 1)")]
    InvalidProbability(f64),
    /// Any other argument outside its domain (named).
    #[error("invalid argument: {0}")]
    InvalidArgument(&'static str),
    /// A matrix that must be inverted is singular (named).
    #[error("singular matrix: {0}")]
    Singular(&'static str),
    /// An iterative numerical routine did not converge (named).
    #[error("no convergence in {0}")]
    NoConvergence(&'static str),
}

/// Shorthand result type of the crate.
pub type Result<T> = core::result::Result<T, FilterError>;

/// `Ok(())` when every element of `values` is finite, else `NonFinite(what)`.
pub(crate) fn check_finite(values: &[f64], what: &'static str) -> Result<()> {
    // Σ v·0 is exactly 0 when every v is finite and NaN otherwise (∞·0 = NaN), without
    // overflow and without a branch per value (vectorises).
    let probe = values.iter().fold(0.0, |acc, v| acc + v * 0.0);
    if probe == 0.0 {
        Ok(())
    } else {
        Err(FilterError::NonFinite(what))
    }
}
