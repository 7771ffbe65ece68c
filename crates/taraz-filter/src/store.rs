//! Choosing the covariance representation of an error-state filter: the trait
//! [`CovarianceStore`] (implemented by [`Gaussian`] = Joseph form, [`SqrtGaussian`],
//! [`UdGaussian`] and the run-time selectable [`FormState`]) and the error-state filter
//! [`ErrorStateWith`] generic over it. [`ErrorState`](crate::ErrorState) is
//! `ErrorStateWith<T, N, Gaussian<N>>`.

use nalgebra::{SMatrix, SVector};

use crate::discretize::DiscreteModel;
use crate::error::{check_finite, Result};
use crate::filters::{ErrorMeasurement, Inject};
use crate::gaussian::{symmetrize, Gaussian};
use crate::model::ProcessJacobian;
use crate::sqrt::SqrtGaussian;
use crate::ud::UdGaussian;
use crate::update::{update_with_innovation, UpdateOptions, UpdateReport};

/// Which covariance representation a filter carries (for configuration files).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum CovarianceForm {
    /// `P` itself, Joseph-form update ([`Gaussian`]; the form of [`Ekf`](crate::Ekf) and [`ErrorState`](crate::ErrorState)).
    #[default]
    Joseph,
    /// Lower-triangular factor `S`, `P = S Sᵀ` ([`SqrtGaussian`]).
    SquareRoot,
    /// `P = U D Uᵀ` ([`UdGaussian`]).
    Ud,
}

/// A Gaussian belief in some covariance representation, with the linear(ised) steps an
/// error-state filter needs (`f64`). All steps are pure.
pub trait CovarianceStore<const N: usize>: Clone + Sized {
    /// From mean and covariance.
    fn from_moments(mean: SVector<f64, N>, cov: SMatrix<f64, N, N>) -> Result<Self>;
    /// The mean.
    fn mean(&self) -> SVector<f64, N>;
    /// Replaces the mean (covariance unchanged).
    fn with_mean(&self, mean: SVector<f64, N>) -> Self;
    /// The covariance `P` (formed from the factors where there are any).
    fn cov(&self) -> SMatrix<f64, N, N>;
    /// The representation.
    fn form(&self) -> CovarianceForm;
    /// Covariance time update `P ← Φ P Φᵀ + Q_d`, mean given (already propagated).
    /// `model_cov` is the model's [`ProcessJacobian::propagate_covariance`] hook, used
    /// by the Joseph form; the factored forms use `step` directly.
    fn predict_cov(
        &self,
        mean: SVector<f64, N>,
        step: &DiscreteModel<N>,
        model_cov: &dyn Fn(&SMatrix<f64, N, N>) -> SMatrix<f64, N, N>,
    ) -> Result<Self>;
    /// Measurement update with innovation `ν`, `H`, `R`; returns the shared report.
    /// Only the gate of `options` applies to the factored forms (they have their own
    /// covariance update; `sequential` is how the UD form always works).
    fn update<const M: usize>(
        &self,
        innovation: &SVector<f64, M>,
        h: &SMatrix<f64, M, N>,
        r: &SMatrix<f64, M, M>,
        options: &UpdateOptions,
    ) -> Result<(Self, UpdateReport<M>)>;
    /// `P ← G P Gᵀ`.
    fn transform(&self, g: &SMatrix<f64, N, N>) -> Result<Self>;
}

impl<const N: usize> CovarianceStore<N> for Gaussian<N> {
    fn from_moments(mean: SVector<f64, N>, cov: SMatrix<f64, N, N>) -> Result<Self> {
        Gaussian::new(mean, cov)
    }
    fn mean(&self) -> SVector<f64, N> {
        self.mean
    }
    fn with_mean(&self, mean: SVector<f64, N>) -> Self {
        Gaussian {
            mean,
            cov: self.cov,
        }
    }
    fn cov(&self) -> SMatrix<f64, N, N> {
        self.cov
    }
    fn form(&self) -> CovarianceForm {
        CovarianceForm::Joseph
    }
    fn predict_cov(
        &self,
        mean: SVector<f64, N>,
        step: &DiscreteModel<N>,
        model_cov: &dyn Fn(&SMatrix<f64, N, N>) -> SMatrix<f64, N, N>,
    ) -> Result<Self> {
        check_finite(step.phi.as_slice(), "Φ")?;
        check_finite(step.qd.as_slice(), "Q_d")?;
        let cov = model_cov(&self.cov);
        check_finite(cov.as_slice(), "predicted covariance")?;
        Ok(Gaussian { mean, cov })
    }
    fn update<const M: usize>(
        &self,
        innovation: &SVector<f64, M>,
        h: &SMatrix<f64, M, N>,
        r: &SMatrix<f64, M, M>,
        options: &UpdateOptions,
    ) -> Result<(Self, UpdateReport<M>)> {
        let u = update_with_innovation(self, innovation, h, r, options)?;
        Ok((u.state, u.report))
    }
    fn transform(&self, g: &SMatrix<f64, N, N>) -> Result<Self> {
        check_finite(g.as_slice(), "reset Jacobian")?;
        Ok(Gaussian {
            mean: self.mean,
            cov: symmetrize(&(g * self.cov * g.transpose())),
        })
    }
}

impl<const N: usize> CovarianceStore<N> for SqrtGaussian<N> {
    fn from_moments(mean: SVector<f64, N>, cov: SMatrix<f64, N, N>) -> Result<Self> {
        Gaussian::new(mean, cov)?;
        SqrtGaussian::new(mean, cov)
    }
    fn mean(&self) -> SVector<f64, N> {
        self.mean
    }
    fn with_mean(&self, mean: SVector<f64, N>) -> Self {
        SqrtGaussian {
            mean,
            sqrt: self.sqrt,
        }
    }
    fn cov(&self) -> SMatrix<f64, N, N> {
        SqrtGaussian::cov(self)
    }
    fn form(&self) -> CovarianceForm {
        CovarianceForm::SquareRoot
    }
    fn predict_cov(
        &self,
        mean: SVector<f64, N>,
        step: &DiscreteModel<N>,
        _model_cov: &dyn Fn(&SMatrix<f64, N, N>) -> SMatrix<f64, N, N>,
    ) -> Result<Self> {
        let p = self.predict(&step.phi, &step.qd, None)?;
        Ok(p.with_mean(mean))
    }
    fn update<const M: usize>(
        &self,
        innovation: &SVector<f64, M>,
        h: &SMatrix<f64, M, N>,
        r: &SMatrix<f64, M, M>,
        options: &UpdateOptions,
    ) -> Result<(Self, UpdateReport<M>)> {
        SqrtGaussian::update(self, innovation, h, r, options.gate)
    }
    fn transform(&self, g: &SMatrix<f64, N, N>) -> Result<Self> {
        SqrtGaussian::transform(self, g)
    }
}

impl<const N: usize> CovarianceStore<N> for UdGaussian<N> {
    fn from_moments(mean: SVector<f64, N>, cov: SMatrix<f64, N, N>) -> Result<Self> {
        Gaussian::new(mean, cov)?;
        UdGaussian::new(mean, cov)
    }
    fn mean(&self) -> SVector<f64, N> {
        self.mean
    }
    fn with_mean(&self, mean: SVector<f64, N>) -> Self {
        UdGaussian {
            mean,
            u: self.u,
            d: self.d,
        }
    }
    fn cov(&self) -> SMatrix<f64, N, N> {
        UdGaussian::cov(self)
    }
    fn form(&self) -> CovarianceForm {
        CovarianceForm::Ud
    }
    fn predict_cov(
        &self,
        mean: SVector<f64, N>,
        step: &DiscreteModel<N>,
        _model_cov: &dyn Fn(&SMatrix<f64, N, N>) -> SMatrix<f64, N, N>,
    ) -> Result<Self> {
        let p = self.predict(&step.phi, &step.qd, None)?;
        Ok(p.with_mean(mean))
    }
    fn update<const M: usize>(
        &self,
        innovation: &SVector<f64, M>,
        h: &SMatrix<f64, M, N>,
        r: &SMatrix<f64, M, M>,
        options: &UpdateOptions,
    ) -> Result<(Self, UpdateReport<M>)> {
        UdGaussian::update(self, innovation, h, r, options.gate)
    }
    fn transform(&self, g: &SMatrix<f64, N, N>) -> Result<Self> {
        UdGaussian::transform(self, g)
    }
}

/// A belief whose representation is chosen at run time by a [`CovarianceForm`] (e.g.
/// from an aligner's configuration).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FormState<const N: usize> {
    /// Covariance, Joseph update.
    Joseph(Gaussian<N>),
    /// Square-root factor.
    SquareRoot(SqrtGaussian<N>),
    /// UD factors.
    Ud(UdGaussian<N>),
}

impl<const N: usize> FormState<N> {
    /// From moments in the given representation.
    pub fn with_form(
        form: CovarianceForm,
        mean: SVector<f64, N>,
        cov: SMatrix<f64, N, N>,
    ) -> Result<Self> {
        Ok(match form {
            CovarianceForm::Joseph => FormState::Joseph(Gaussian::new(mean, cov)?),
            CovarianceForm::SquareRoot => {
                FormState::SquareRoot(CovarianceStore::from_moments(mean, cov)?)
            }
            CovarianceForm::Ud => FormState::Ud(CovarianceStore::from_moments(mean, cov)?),
        })
    }

    /// Covariance-form view (`P` formed from the factors).
    pub fn to_gaussian(&self) -> Gaussian<N> {
        Gaussian {
            mean: self.mean(),
            cov: symmetrize(&self.cov()),
        }
    }
}

macro_rules! dispatch {
    ($s:expr, $g:ident => $e:expr) => {
        match $s {
            FormState::Joseph($g) => $e,
            FormState::SquareRoot($g) => $e,
            FormState::Ud($g) => $e,
        }
    };
    (wrap $s:expr, $g:ident => $e:expr) => {
        match $s {
            FormState::Joseph($g) => FormState::Joseph($e),
            FormState::SquareRoot($g) => FormState::SquareRoot($e),
            FormState::Ud($g) => FormState::Ud($e),
        }
    };
}

impl<const N: usize> CovarianceStore<N> for FormState<N> {
    /// Joseph form (use [`FormState::with_form`] to choose).
    fn from_moments(mean: SVector<f64, N>, cov: SMatrix<f64, N, N>) -> Result<Self> {
        Self::with_form(CovarianceForm::Joseph, mean, cov)
    }
    fn mean(&self) -> SVector<f64, N> {
        dispatch!(self, g => g.mean)
    }
    fn with_mean(&self, mean: SVector<f64, N>) -> Self {
        dispatch!(wrap self, g => g.with_mean(mean))
    }
    fn cov(&self) -> SMatrix<f64, N, N> {
        dispatch!(self, g => CovarianceStore::cov(g))
    }
    fn form(&self) -> CovarianceForm {
        dispatch!(self, g => g.form())
    }
    fn predict_cov(
        &self,
        mean: SVector<f64, N>,
        step: &DiscreteModel<N>,
        model_cov: &dyn Fn(&SMatrix<f64, N, N>) -> SMatrix<f64, N, N>,
    ) -> Result<Self> {
        Ok(dispatch!(wrap self, g => g.predict_cov(mean, step, model_cov)?))
    }
    fn update<const M: usize>(
        &self,
        innovation: &SVector<f64, M>,
        h: &SMatrix<f64, M, N>,
        r: &SMatrix<f64, M, M>,
        options: &UpdateOptions,
    ) -> Result<(Self, UpdateReport<M>)> {
        Ok(match self {
            FormState::Joseph(g) => {
                let (s, r) = CovarianceStore::update(g, innovation, h, r, options)?;
                (FormState::Joseph(s), r)
            }
            FormState::SquareRoot(g) => {
                let (s, r) = CovarianceStore::update(g, innovation, h, r, options)?;
                (FormState::SquareRoot(s), r)
            }
            FormState::Ud(g) => {
                let (s, r) = CovarianceStore::update(g, innovation, h, r, options)?;
                (FormState::Ud(s), r)
            }
        })
    }
    fn transform(&self, g: &SMatrix<f64, N, N>) -> Result<Self> {
        Ok(dispatch!(wrap self, x => CovarianceStore::transform(x, g)?))
    }
}

/// Error-state filter over any [`CovarianceStore`] `S`: predict (mean `Φ δx̂`, covariance
/// by the store — for [`Gaussian`] through the model's `propagate_covariance` hook),
/// update with `ν = residual − H δx̂`, inject through the nominal's [`Inject`] and reset
/// to [`Inject::retained`]. [`ErrorState`](crate::ErrorState) is the [`Gaussian`] (Joseph-form) case;
/// `ErrorStateWith<T, N, FormState<N>>` selects the form at run time. Every step is pure:
/// an error leaves `self` untouched.
#[derive(Debug, Clone, PartialEq)]
pub struct ErrorStateWith<T, const N: usize, S> {
    /// Nominal (full) state.
    pub nominal: T,
    /// Error-state belief.
    pub error: S,
}

impl<T: Inject<N> + Clone, const N: usize, S: CovarianceStore<N>> ErrorStateWith<T, N, S> {
    /// Zero error mean, covariance `cov`.
    pub fn new(nominal: T, cov: SMatrix<f64, N, N>) -> Result<Self> {
        Ok(Self {
            nominal,
            error: S::from_moments(SVector::zeros(), cov)?,
        })
    }

    /// Error mean and covariance as a [`Gaussian`].
    pub fn gaussian(&self) -> Gaussian<N> {
        Gaussian {
            mean: self.error.mean(),
            cov: symmetrize(&self.error.cov()),
        }
    }

    /// Replaces the nominal state by `nominal` (propagated by the caller over the step)
    /// and propagates the error with `(Φ, Q_d)`: mean `Φ δx̂`, covariance `Φ P Φᵀ + Q_d`.
    pub fn predict(&self, nominal: T, step: &DiscreteModel<N>) -> Result<Self> {
        check_finite(step.phi.as_slice(), "Φ")?;
        let mean = step.phi * self.error.mean();
        check_finite(mean.as_slice(), "predicted mean")?;
        let error = self
            .error
            .predict_cov(mean, step, &|p| crate::model::dense_covariance(p, step))?;
        Ok(Self { nominal, error })
    }

    /// Propagates the error with the model's hooks over an already discretised `step`:
    /// mean by `propagate_with`, the Joseph form's covariance by `propagate_covariance`
    /// (the square-root and UD forms use `Φ`, `Q_d` themselves); the nominal becomes
    /// `nominal`.
    pub fn predict_model<P, const W: usize, const U: usize>(
        &self,
        nominal: T,
        model: &P,
        u: &SVector<f64, U>,
        dt: f64,
        step: &DiscreteModel<N>,
    ) -> Result<Self>
    where
        P: ProcessJacobian<N, W, U>,
    {
        check_finite(u.as_slice(), "control")?;
        let mean = model.propagate_with(&self.error.mean(), u, dt, step);
        check_finite(mean.as_slice(), "propagated mean")?;
        let error = self
            .error
            .predict_cov(mean, step, &|p| model.propagate_covariance(p, step))?;
        Ok(Self { nominal, error })
    }

    /// Error-state update with `residual = z ⊖ ẑ(nominal)` in the error's sign convention
    /// (`residual ≈ H δx + v`): innovation `residual − H δx̂`. The nominal is not modified
    /// (see [`Self::inject`]).
    pub fn update<const M: usize>(
        &self,
        residual: &SVector<f64, M>,
        h: &SMatrix<f64, M, N>,
        r: &SMatrix<f64, M, M>,
        options: &UpdateOptions,
    ) -> Result<(Self, UpdateReport<M>)> {
        check_finite(residual.as_slice(), "residual")?;
        let nu = residual - h * self.error.mean();
        let (error, rep) = self.error.update(&nu, h, r, options)?;
        Ok((
            Self {
                nominal: self.nominal.clone(),
                error,
            },
            rep,
        ))
    }

    /// Update with an [`ErrorMeasurement`] evaluated at the nominal state.
    pub fn update_with<Z, const M: usize>(
        &self,
        model: &Z,
        options: &UpdateOptions,
    ) -> Result<(Self, UpdateReport<M>)>
    where
        Z: ErrorMeasurement<T, N, M>,
    {
        let residual = model.residual(&self.nominal);
        let h = model.jacobian(&self.nominal);
        let r = model.noise(&self.nominal);
        self.update(&residual, &h, &r, options)
    }

    /// Injects the error mean into the nominal state and resets it to [`Inject::retained`]
    /// (zero unless the nominal keeps some states in the filter); covariance unchanged.
    pub fn inject(&self) -> Self {
        let mut nominal = self.nominal.clone();
        let delta = self.error.mean();
        nominal.inject(&delta);
        let mean = nominal.retained(&delta);
        Self {
            nominal,
            error: self.error.with_mean(mean),
        }
    }

    /// As [`Self::inject`], with a reset Jacobian `Gᵣ`: `P ← Gᵣ P Gᵣᵀ`.
    pub fn inject_with_reset(&self, reset: &SMatrix<f64, N, N>) -> Result<Self> {
        let out = self.inject();
        Ok(Self {
            error: out.error.transform(reset)?,
            nominal: out.nominal,
        })
    }

    /// [`Self::update`] followed by [`Self::inject`] when the update was applied.
    pub fn update_and_inject<const M: usize>(
        &self,
        residual: &SVector<f64, M>,
        h: &SMatrix<f64, M, N>,
        r: &SMatrix<f64, M, M>,
        options: &UpdateOptions,
    ) -> Result<(Self, UpdateReport<M>)> {
        let (s, report) = self.update(residual, h, r, options)?;
        Ok((if report.is_applied() { s.inject() } else { s }, report))
    }
}
