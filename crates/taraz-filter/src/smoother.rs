//! Fixed-interval Rauch–Tung–Striebel smoother over a stored forward pass.

use nalgebra::{RealField, SMatrix};

use crate::error::{FilterError, Result};
use crate::gaussian::{symmetrize, Gaussian};

/// One forward-pass step `k`: the prior (predicted) and posterior (updated) state at
/// `t_k`, and the transition `Φ` that mapped the posterior at `t_{k−1}` to this prior
/// (ignored for the first step). Generic over the real scalar `T` (`f64` default).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RtsStep<const N: usize, T: RealField + Copy = f64> {
    /// Predicted state `𝒩(x⁻_k, P⁻_k)`.
    pub prior: Gaussian<N, T>,
    /// Filtered state `𝒩(x⁺_k, P⁺_k)` (equal to the prior when there was no update).
    pub posterior: Gaussian<N, T>,
    /// `Φ_{k−1→k}`.
    pub phi: SMatrix<T, N, N>,
}

/// Recorder of a forward pass and the RTS backward pass.
#[derive(Debug, Clone, PartialEq)]
pub struct RtsSmoother<const N: usize, T: RealField + Copy = f64> {
    /// Stored steps in time order.
    pub steps: Vec<RtsStep<N, T>>,
}

impl<const N: usize, T: RealField + Copy> Default for RtsSmoother<N, T> {
    fn default() -> Self {
        Self { steps: Vec::new() }
    }
}

impl<const N: usize, T: RealField + Copy> RtsSmoother<N, T> {
    /// Empty recorder.
    pub fn new() -> Self {
        Self { steps: Vec::new() }
    }

    /// Appends step `k`.
    pub fn push(
        &mut self,
        prior: Gaussian<N, T>,
        posterior: Gaussian<N, T>,
        phi: SMatrix<T, N, N>,
    ) {
        self.steps.push(RtsStep {
            prior,
            posterior,
            phi,
        });
    }

    /// Smoothed states, one per stored step:
    /// `C_k = P⁺_k Φ_{k+1}ᵀ (P⁻_{k+1})⁻¹`, `xˢ_k = x⁺_k + C_k (xˢ_{k+1} − x⁻_{k+1})`,
    /// `Pˢ_k = P⁺_k + C_k (Pˢ_{k+1} − P⁻_{k+1}) C_kᵀ`, starting from `xˢ_N = x⁺_N`.
    pub fn smooth(&self) -> Result<Vec<Gaussian<N, T>>> {
        rts_smooth(&self.steps)
    }
}

/// RTS backward pass over `steps` (see [`RtsSmoother::smooth`]); errors if a prior
/// covariance is not positive definite.
pub fn rts_smooth<T: RealField + Copy, const N: usize>(
    steps: &[RtsStep<N, T>],
) -> Result<Vec<Gaussian<N, T>>> {
    let Some(last) = steps.last() else {
        return Ok(Vec::new());
    };
    let mut out = vec![last.posterior; steps.len()];
    for k in (0..steps.len() - 1).rev() {
        let next = &steps[k + 1];
        let post = &steps[k].posterior;
        let chol = nalgebra::Cholesky::new(next.prior.cov).ok_or(FilterError::Singular(
            "RTS: prior covariance not positive definite",
        ))?;
        // C = P⁺ Φᵀ (P⁻)⁻¹ = ((P⁻)⁻¹ Φ P⁺)ᵀ.
        let c = chol.solve(&(next.phi * post.cov)).transpose();
        let smoothed_next = out[k + 1];
        let mean = post.mean + c * (smoothed_next.mean - next.prior.mean);
        let cov =
            symmetrize(&(post.cov + c * (smoothed_next.cov - next.prior.cov) * c.transpose()));
        out[k] = Gaussian { mean, cov };
    }
    Ok(out)
}
