//! Model traits (model first, then its Jacobian) and the linear special cases.
//!
//! Dimensions are const generics: `N` state, `M` measurement, `W` process-noise input,
//! `U` control input (`U = 0` for none; `SVector<f64, 0>` is then passed as `u`).

use nalgebra::{SMatrix, SVector};

use crate::discretize::{discretize, DiscreteModel, Discretization};
use crate::error::Result;
use crate::gaussian::symmetrize;

/// Nonlinear mean propagation `x_{k+1} = f(x_k, u_k, dt)`.
pub trait ProcessModel<const N: usize, const U: usize = 0> {
    /// Propagates the state mean `x` over `dt` seconds with control `u`.
    fn propagate(&self, x: &SVector<f64, N>, u: &SVector<f64, U>, dt: f64) -> SVector<f64, N>;
}

/// Linearisation of a process model about a state, either in continuous time
/// (`δẋ = F δx + G w`, white `w` with spectral density `Q`) or directly discrete.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Linearization<const N: usize, const W: usize> {
    /// Continuous-time Jacobian `F` (N×N, 1/s), noise input `G` (N×W) and spectral
    /// density `Q` (W×W, noise units² · s); discretised by [`ProcessJacobian::discretization`].
    Continuous {
        /// `F = ∂ẋ/∂x`.
        f: SMatrix<f64, N, N>,
        /// Noise input matrix `G`.
        g: SMatrix<f64, N, W>,
        /// Spectral density `Q` of `w`.
        q: SMatrix<f64, W, W>,
    },
    /// Discrete transition `Φ = ∂x_{k+1}/∂x_k` and noise covariance `Q_d` for the step.
    Discrete(DiscreteModel<N>),
}

/// Jacobian and process noise of a [`ProcessModel`]; `W` is the noise-input dimension
/// of the continuous form (for a discrete linearisation any `W`, e.g. `N`, will do).
pub trait ProcessJacobian<const N: usize, const W: usize, const U: usize = 0>:
    ProcessModel<N, U>
{
    /// Linearisation about `x` (usually the prior mean) for a step of `dt` seconds.
    fn linearize(&self, x: &SVector<f64, N>, u: &SVector<f64, U>, dt: f64) -> Linearization<N, W>;

    /// Discretisation used for [`Linearization::Continuous`] (default Van Loan).
    fn discretization(&self) -> Discretization {
        Discretization::VanLoan
    }

    /// `(Φ, Q_d)` for the step: the discrete linearisation, or the continuous one
    /// discretised with [`Self::discretization`].
    fn discrete(
        &self,
        x: &SVector<f64, N>,
        u: &SVector<f64, U>,
        dt: f64,
    ) -> Result<DiscreteModel<N>> {
        match self.linearize(x, u, dt) {
            Linearization::Continuous { f, g, q } => {
                discretize(&f, &g, &q, dt, self.discretization())
            }
            Linearization::Discrete(d) => Ok(d),
        }
    }

    /// Mean propagation given the step's `(Φ, Q_d)`, so that a prediction discretises
    /// once. Default: [`ProcessModel::propagate`] (nonlinear models ignore `step`);
    /// linear and error-state models override it with `Φ x` (plus their control term).
    fn propagate_with(
        &self,
        x: &SVector<f64, N>,
        u: &SVector<f64, U>,
        dt: f64,
        step: &DiscreteModel<N>,
    ) -> SVector<f64, N> {
        let _ = step;
        self.propagate(x, u, dt)
    }

    /// Covariance propagation hook `P⁻ = Φ P Φᵀ + Q_d` (symmetrised). Default: dense
    /// products; a model with structure in `Φ` (e.g. zero blocks) overrides it with a
    /// kernel that skips them. The result must equal the dense one up to rounding.
    fn propagate_covariance(
        &self,
        p: &SMatrix<f64, N, N>,
        step: &DiscreteModel<N>,
    ) -> SMatrix<f64, N, N> {
        dense_covariance(p, step)
    }
}

/// Dense `Φ P Φᵀ + Q_d` (symmetrised): the default covariance hook.
pub fn dense_covariance<const N: usize>(
    p: &SMatrix<f64, N, N>,
    step: &DiscreteModel<N>,
) -> SMatrix<f64, N, N> {
    symmetrize(&(crate::update::phi_p_phi_t(&step.phi, p) + step.qd))
}

/// Measurement prediction `ẑ = h(x)`, noise `R` and residual `z ⊖ ẑ`.
pub trait MeasurementModel<const N: usize, const M: usize> {
    /// Predicted measurement for state `x` (measurement units).
    fn predict(&self, x: &SVector<f64, N>) -> SVector<f64, M>;
    /// Measurement noise covariance `R` (measurement units²), possibly state dependent.
    fn noise(&self, x: &SVector<f64, N>) -> SMatrix<f64, M, M>;
    /// Residual `z ⊖ ẑ`; override for angles (wrap to (−π, π]) or other manifolds.
    fn residual(&self, z: &SVector<f64, M>, z_pred: &SVector<f64, M>) -> SVector<f64, M> {
        z - z_pred
    }
}

/// Jacobian `H = ∂h/∂x` of a [`MeasurementModel`].
pub trait MeasurementJacobian<const N: usize, const M: usize>: MeasurementModel<N, M> {
    /// `H` (M×N) evaluated at `x`.
    fn jacobian(&self, x: &SVector<f64, N>) -> SMatrix<f64, M, N>;
}

/// Linear discrete process `x_{k+1} = Φ x_k + B u_k + w_k`, `Cov(w) = Q_d`, for a fixed
/// step (the `dt` passed to the trait methods is ignored).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinearDiscrete<const N: usize, const U: usize = 0> {
    /// Transition matrix `Φ`.
    pub phi: SMatrix<f64, N, N>,
    /// Discrete process noise covariance `Q_d`.
    pub qd: SMatrix<f64, N, N>,
    /// Control input matrix `B` (N×U).
    pub b: SMatrix<f64, N, U>,
}

impl<const N: usize> LinearDiscrete<N, 0> {
    /// Model without control input.
    pub fn new(phi: SMatrix<f64, N, N>, qd: SMatrix<f64, N, N>) -> Self {
        Self {
            phi,
            qd,
            b: SMatrix::zeros(),
        }
    }
}

impl<const N: usize, const U: usize> LinearDiscrete<N, U> {
    /// Model with control input matrix `B`.
    pub fn with_control(
        phi: SMatrix<f64, N, N>,
        qd: SMatrix<f64, N, N>,
        b: SMatrix<f64, N, U>,
    ) -> Self {
        Self { phi, qd, b }
    }

    /// Builds the model from a continuous one `(F, G, Q)` discretised over `dt`, with a
    /// given (already discrete) control matrix `B`.
    pub fn from_continuous<const W: usize>(
        f: &SMatrix<f64, N, N>,
        g: &SMatrix<f64, N, W>,
        q: &SMatrix<f64, W, W>,
        dt: f64,
        method: Discretization,
        b: SMatrix<f64, N, U>,
    ) -> Result<Self> {
        let d = discretize(f, g, q, dt, method)?;
        Ok(Self {
            phi: d.phi,
            qd: d.qd,
            b,
        })
    }
}

impl<const N: usize, const U: usize> ProcessModel<N, U> for LinearDiscrete<N, U> {
    fn propagate(&self, x: &SVector<f64, N>, u: &SVector<f64, U>, _dt: f64) -> SVector<f64, N> {
        self.phi * x + self.b * u
    }
}

impl<const N: usize, const U: usize> ProcessJacobian<N, N, U> for LinearDiscrete<N, U> {
    fn linearize(
        &self,
        _x: &SVector<f64, N>,
        _u: &SVector<f64, U>,
        _dt: f64,
    ) -> Linearization<N, N> {
        Linearization::Discrete(DiscreteModel {
            phi: self.phi,
            qd: self.qd,
        })
    }
    fn propagate_with(
        &self,
        x: &SVector<f64, N>,
        u: &SVector<f64, U>,
        _dt: f64,
        step: &DiscreteModel<N>,
    ) -> SVector<f64, N> {
        step.phi * x + self.b * u
    }
}

/// Linear time-invariant continuous process `ẋ = F x + G w` (no control), discretised
/// for whatever `dt` the filter asks for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinearContinuous<const N: usize, const W: usize> {
    /// System matrix `F` (1/s).
    pub f: SMatrix<f64, N, N>,
    /// Noise input matrix `G`.
    pub g: SMatrix<f64, N, W>,
    /// Spectral density `Q` of `w`.
    pub q: SMatrix<f64, W, W>,
    /// Discretisation method (default Van Loan).
    pub method: Discretization,
}

impl<const N: usize, const W: usize> ProcessModel<N> for LinearContinuous<N, W> {
    /// `Φ(dt) x`; NaN if the discretisation fails (non-finite model), which the filter
    /// then reports as an error.
    fn propagate(&self, x: &SVector<f64, N>, _u: &SVector<f64, 0>, dt: f64) -> SVector<f64, N> {
        match discretize(&self.f, &self.g, &self.q, dt, self.method) {
            Ok(d) => d.phi * x,
            Err(_) => SVector::repeat(f64::NAN),
        }
    }
}

impl<const N: usize, const W: usize> ProcessJacobian<N, W> for LinearContinuous<N, W> {
    fn linearize(
        &self,
        _x: &SVector<f64, N>,
        _u: &SVector<f64, 0>,
        _dt: f64,
    ) -> Linearization<N, W> {
        Linearization::Continuous {
            f: self.f,
            g: self.g,
            q: self.q,
        }
    }
    fn discretization(&self) -> Discretization {
        self.method
    }
    fn propagate_with(
        &self,
        x: &SVector<f64, N>,
        _u: &SVector<f64, 0>,
        _dt: f64,
        step: &DiscreteModel<N>,
    ) -> SVector<f64, N> {
        step.phi * x
    }
}

/// Linear measurement `z = H x + v`, `Cov(v) = R`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinearMeasurement<const N: usize, const M: usize> {
    /// Measurement matrix `H` (M×N).
    pub h: SMatrix<f64, M, N>,
    /// Measurement noise covariance `R` (M×M).
    pub r: SMatrix<f64, M, M>,
}

impl<const N: usize, const M: usize> MeasurementModel<N, M> for LinearMeasurement<N, M> {
    fn predict(&self, x: &SVector<f64, N>) -> SVector<f64, M> {
        self.h * x
    }
    fn noise(&self, _x: &SVector<f64, N>) -> SMatrix<f64, M, M> {
        self.r
    }
}

impl<const N: usize, const M: usize> MeasurementJacobian<N, M> for LinearMeasurement<N, M> {
    fn jacobian(&self, _x: &SVector<f64, N>) -> SMatrix<f64, M, N> {
        self.h
    }
}
