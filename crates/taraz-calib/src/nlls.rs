//! Nonlinear least squares through the `levenberg-marquardt` crate (MINPACK's LMDER in
//! Rust), plus the covariance of the solution and the rank-revealing check.
//!
//! `levenberg-marquardt` 0.15 is built on nalgebra 0.34 while the workspace uses 0.35;
//! the two are different types, so [`Adapter`] copies vectors and matrices across (a few
//! hundred numbers per iteration, negligible next to evaluating the residuals).

use levenberg_marquardt::{LeastSquaresProblem, LevenbergMarquardt};
use nalgebra::{DMatrix, DVector, SymmetricEigen};
use nalgebra_lm as na34;

/// A least-squares problem in the workspace's nalgebra: residuals r(x) and ∂r/∂x.
pub(crate) trait Residuals {
    /// r(x).
    fn residuals(&self, x: &DVector<f64>) -> DVector<f64>;
    /// ∂r/∂x (rows: residuals, columns: parameters).
    fn jacobian(&self, x: &DVector<f64>) -> DMatrix<f64>;
}

struct Adapter<'a, R> {
    problem: &'a R,
    x: DVector<f64>,
}

fn to34(v: &DVector<f64>) -> na34::DVector<f64> {
    na34::DVector::from_column_slice(v.as_slice())
}

impl<R: Residuals> LeastSquaresProblem<f64, na34::Dyn, na34::Dyn> for Adapter<'_, R> {
    type ResidualStorage = na34::VecStorage<f64, na34::Dyn, na34::U1>;
    type JacobianStorage = na34::VecStorage<f64, na34::Dyn, na34::Dyn>;
    type ParameterStorage = na34::VecStorage<f64, na34::Dyn, na34::U1>;

    fn set_params(&mut self, x: &na34::DVector<f64>) {
        self.x = DVector::from_column_slice(x.as_slice());
    }

    fn params(&self) -> na34::DVector<f64> {
        to34(&self.x)
    }

    fn residuals(&self) -> Option<na34::DVector<f64>> {
        let r = self.problem.residuals(&self.x);
        r.iter().all(|v| v.is_finite()).then(|| to34(&r))
    }

    fn jacobian(&self) -> Option<na34::DMatrix<f64>> {
        let j = self.problem.jacobian(&self.x);
        j.iter()
            .all(|v| v.is_finite())
            .then(|| na34::DMatrix::from_column_slice(j.nrows(), j.ncols(), j.as_slice()))
    }
}

/// A converged fit: the solution and (JᵀJ)⁻¹ at it.
#[derive(Debug, Clone)]
pub(crate) struct Solution {
    pub x: DVector<f64>,
    /// (JᵀJ)⁻¹ at the solution: the covariance when the residuals have unit variance.
    pub jtj_inv: DMatrix<f64>,
    /// ‖r‖² at the solution.
    pub rss: f64,
    /// Residual degrees of freedom given to [`solve`].
    pub dof: usize,
}

impl Solution {
    /// σ̂² = ‖r‖²/dof.
    pub fn s2(&self) -> f64 {
        self.rss / self.dof.max(1) as f64
    }
}

/// Correlation matrix of a covariance (1 on the diagonal, 0 where a σ is 0).
pub(crate) fn correlation(covariance: &DMatrix<f64>) -> DMatrix<f64> {
    let sigma = covariance.diagonal().map(|v| v.max(0.0).sqrt());
    let n = sigma.len();
    DMatrix::from_fn(n, n, |i, k| {
        let d = sigma[i] * sigma[k];
        if d > 0.0 {
            covariance[(i, k)] / d
        } else if i == k {
            1.0
        } else {
            0.0
        }
    })
}

/// Minimises ‖r(x)‖² from `x0`; `dof` is the number of independent residual components
/// minus the number of parameters (the σ̂² divisor). Errors carry the crate's reason.
pub(crate) fn solve<R: Residuals>(
    problem: &R,
    x0: DVector<f64>,
    dof: usize,
) -> Result<Solution, String> {
    let (done, report) = LevenbergMarquardt::new()
        .with_patience(200)
        .minimize(Adapter { problem, x: x0 });
    if !report.termination.was_successful() {
        return Err(format!("{:?}", report.termination));
    }
    let x = done.x;
    let residuals = problem.residuals(&x);
    let j = problem.jacobian(&x);
    let jtj = j.transpose() * &j;
    let jtj_inv = jtj
        .try_inverse()
        .ok_or_else(|| "JᵀJ is singular at the solution".to_string())?;
    Ok(Solution {
        x,
        jtj_inv,
        rss: residuals.norm_squared(),
        dof,
    })
}

/// Rank-revealing check of GᵀG for a dimensionless design matrix G (its columns are
/// ∂r/∂x scaled to O(1) for a well-placed set of poses): eigen-directions with
/// λ < τ² λ_max are undetermined, and a parameter whose squared weight in those directions
/// exceeds 1/4 is listed. Returns (rank, indices of undetermined parameters).
pub(crate) fn undetermined(g: &DMatrix<f64>, tau: f64) -> (usize, Vec<usize>) {
    let n = g.ncols();
    let gtg = g.transpose() * g;
    let eig = SymmetricEigen::new(gtg);
    let lmax = eig.eigenvalues.iter().cloned().fold(0.0, f64::max);
    let null: Vec<usize> = (0..n)
        .filter(|&i| {
            lmax == 0.0 || eig.eigenvalues[i].is_nan() || eig.eigenvalues[i] < tau * tau * lmax
        })
        .collect();
    let params = (0..n)
        .filter(|&p| {
            null.iter()
                .map(|&c| eig.eigenvectors[(p, c)].powi(2))
                .sum::<f64>()
                > 0.25
        })
        .collect();
    (n - null.len(), params)
}
