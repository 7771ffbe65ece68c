//! Trait-based filters: linear [`Kf`], extended [`Ekf`] and the error-state helper
//! [`ErrorState`]. All steps are pure functions built on [`crate::update`].

use nalgebra::{SMatrix, SVector};

use crate::discretize::DiscreteModel;
use crate::error::{check_finite, Result};
use crate::gaussian::Gaussian;
use crate::model::{LinearDiscrete, LinearMeasurement, MeasurementJacobian, ProcessJacobian};
use crate::update::{predict_discrete, update_with_innovation, UpdateOptions, Updated};

/// Linear Kalman filter over [`LinearDiscrete`] / [`LinearMeasurement`] models.
///
/// It is the [`Ekf`] restricted to linear models (both give identical results on them).
///
/// ```
/// use nalgebra::{Matrix1, Matrix1x2, Matrix2, Vector1, Vector2};
/// use taraz_filter::{Gaussian, Kf, LinearDiscrete, LinearMeasurement, UpdateOptions};
///
/// // Constant velocity, 1 s step, position measured with σ = 1 m.
/// let process = LinearDiscrete::new(Matrix2::new(1.0, 1.0, 0.0, 1.0), Matrix2::identity() * 1e-4);
/// let sensor = LinearMeasurement { h: Matrix1x2::new(1.0, 0.0), r: Matrix1::new(1.0) };
/// let kf = Kf::new(UpdateOptions::default());
/// let mut x = Gaussian::from_std(Vector2::zeros(), Vector2::new(10.0, 10.0)).unwrap();
/// for k in 1..=20 {
///     x = kf.predict(&x, &process, &nalgebra::SVector::<f64, 0>::zeros()).unwrap();
///     let z = Vector1::new(2.0 * k as f64); // target moving at 2 m/s
///     let upd = kf.update(&x, &sensor, &z).unwrap();
///     assert!(upd.report.is_applied());
///     x = upd.state;
/// }
/// assert!((x.mean[1] - 2.0).abs() < 1e-2);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Kf {
    /// Update options (covariance form, sequential processing, gate).
    pub options: UpdateOptions,
}

impl Kf {
    /// Filter with the given update options.
    pub fn new(options: UpdateOptions) -> Self {
        Self { options }
    }

    /// Prediction `x⁻ = Φ x + B u`, `P⁻ = Φ P Φᵀ + Q_d`.
    pub fn predict<const N: usize, const U: usize>(
        &self,
        state: &Gaussian<N>,
        model: &LinearDiscrete<N, U>,
        u: &SVector<f64, U>,
    ) -> Result<Gaussian<N>> {
        let bu = model.b * u;
        predict_discrete(state, &model.phi, &model.qd, Some(&bu))
    }

    /// Update with measurement `z` (see [`crate::update_linear`]).
    pub fn update<const N: usize, const M: usize>(
        &self,
        state: &Gaussian<N>,
        model: &LinearMeasurement<N, M>,
        z: &SVector<f64, M>,
    ) -> Result<Updated<N, M>> {
        update_with_innovation(
            state,
            &(z - model.h * state.mean),
            &model.h,
            &model.r,
            &self.options,
        )
    }
}

/// Extended Kalman filter over any [`ProcessJacobian`] / [`MeasurementJacobian`] model.
///
/// Prediction: `x⁻ = f(x̂, u, dt)`, `P⁻ = Φ P Φᵀ + Q_d` with `(Φ, Q_d)` from the model
/// linearised at `x̂`. Update: `ν = residual(z, h(x̂⁻))`, `H`, `R` at `x̂⁻`.
///
/// ```
/// use nalgebra::{Matrix1, Matrix1x2, Matrix2, SVector, Vector1, Vector2};
/// use taraz_filter::{
///     Ekf, Gaussian, Linearization, MeasurementJacobian, MeasurementModel, ProcessJacobian,
///     ProcessModel, DiscreteModel,
/// };
///
/// /// Pendulum: x = [angle, rate], ẍ = −(g/l) sin(angle).
/// struct Pendulum;
/// impl ProcessModel<2> for Pendulum {
///     fn propagate(&self, x: &Vector2<f64>, _u: &SVector<f64, 0>, dt: f64) -> Vector2<f64> {
///         Vector2::new(x[0] + x[1] * dt, x[1] - 9.81 * x[0].sin() * dt)
///     }
/// }
/// impl ProcessJacobian<2, 2> for Pendulum {
///     fn linearize(&self, x: &Vector2<f64>, _u: &SVector<f64, 0>, dt: f64) -> Linearization<2, 2> {
///         let phi = Matrix2::new(1.0, dt, -9.81 * x[0].cos() * dt, 1.0);
///         Linearization::Discrete(DiscreteModel { phi, qd: Matrix2::identity() * 1e-6 })
///     }
/// }
/// /// Measures the horizontal bob position sin(angle) (l = 1 m), σ = 0.01 m.
/// struct Horizontal;
/// impl MeasurementModel<2, 1> for Horizontal {
///     fn predict(&self, x: &Vector2<f64>) -> Vector1<f64> { Vector1::new(x[0].sin()) }
///     fn noise(&self, _x: &Vector2<f64>) -> Matrix1<f64> { Matrix1::new(1e-4) }
/// }
/// impl MeasurementJacobian<2, 1> for Horizontal {
///     fn jacobian(&self, x: &Vector2<f64>) -> Matrix1x2<f64> { Matrix1x2::new(x[0].cos(), 0.0) }
/// }
///
/// let ekf = Ekf::default();
/// let prior = Gaussian::from_std(Vector2::new(0.1, 0.0), Vector2::new(0.2, 0.2)).unwrap();
/// let predicted = ekf.predict(&prior, &Pendulum, &SVector::zeros(), 0.01).unwrap();
/// let upd = ekf.update(&predicted, &Horizontal, &Vector1::new(0.3_f64.sin())).unwrap();
/// assert!((upd.state.mean[0] - 0.3).abs() < 0.01);
/// assert!(upd.state.std()[0] < 0.011);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Ekf {
    /// Update options (covariance form, sequential processing, gate).
    pub options: UpdateOptions,
}

impl Ekf {
    /// Filter with the given update options.
    pub fn new(options: UpdateOptions) -> Self {
        Self { options }
    }

    /// Prediction over `dt` seconds with control `u`.
    pub fn predict<P, const N: usize, const W: usize, const U: usize>(
        &self,
        state: &Gaussian<N>,
        model: &P,
        u: &SVector<f64, U>,
        dt: f64,
    ) -> Result<Gaussian<N>>
    where
        P: ProcessJacobian<N, W, U>,
    {
        Ok(self.predict_with_transition(state, model, u, dt)?.0)
    }

    /// As [`Self::predict`], also returning the `(Φ, Q_d)` used (store `Φ` for the
    /// [`crate::RtsSmoother`]).
    pub fn predict_with_transition<P, const N: usize, const W: usize, const U: usize>(
        &self,
        state: &Gaussian<N>,
        model: &P,
        u: &SVector<f64, U>,
        dt: f64,
    ) -> Result<(Gaussian<N>, DiscreteModel<N>)>
    where
        P: ProcessJacobian<N, W, U>,
    {
        let d = model.discrete(&state.mean, u, dt)?;
        Ok((self.predict_step(state, model, u, dt, &d)?, d))
    }

    /// Prediction with an already discretised step `(Φ, Q_d)` (e.g. cached while `F` is
    /// constant): mean by [`ProcessJacobian::propagate_with`], covariance by the model's
    /// [`ProcessJacobian::propagate_covariance`] hook. The model is not discretised again.
    pub fn predict_step<P, const N: usize, const W: usize, const U: usize>(
        &self,
        state: &Gaussian<N>,
        model: &P,
        u: &SVector<f64, U>,
        dt: f64,
        step: &DiscreteModel<N>,
    ) -> Result<Gaussian<N>>
    where
        P: ProcessJacobian<N, W, U>,
    {
        check_finite(state.mean.as_slice(), "prior mean")?;
        check_finite(u.as_slice(), "control")?;
        check_finite(step.phi.as_slice(), "Φ")?;
        check_finite(step.qd.as_slice(), "Q_d")?;
        let mean = model.propagate_with(&state.mean, u, dt, step);
        check_finite(mean.as_slice(), "propagated mean")?;
        let cov = model.propagate_covariance(&state.cov, step);
        check_finite(cov.as_slice(), "predicted covariance")?;
        Ok(Gaussian { mean, cov })
    }

    /// Update with measurement `z`.
    pub fn update<H, const N: usize, const M: usize>(
        &self,
        state: &Gaussian<N>,
        model: &H,
        z: &SVector<f64, M>,
    ) -> Result<Updated<N, M>>
    where
        H: MeasurementJacobian<N, M>,
    {
        check_finite(z.as_slice(), "measurement")?;
        let z_pred = model.predict(&state.mean);
        let nu = model.residual(z, &z_pred);
        let h = model.jacobian(&state.mean);
        let r = model.noise(&state.mean);
        update_with_innovation(state, &nu, &h, &r, &self.options)
    }
}

/// A nominal (full) state that can absorb an estimated error `δx`.
///
/// The sign convention is the implementer's; with `δx = x̂ − x` (estimated minus true)
/// the correction is `x̂ ← x̂ ⊖ δx` (e.g. subtraction, or an exponential map for
/// attitudes).
pub trait Inject<const N: usize> {
    /// Corrects `self` with the estimated error `delta`.
    fn inject(&mut self, delta: &SVector<f64, N>);

    /// Error mean left in the filter after [`Self::inject`]: zero for every state the
    /// nominal absorbed (the default, all of them); states the nominal does not carry
    /// (e.g. augmented constants such as a reference-attitude error) keep their estimate.
    fn retained(&self, delta: &SVector<f64, N>) -> SVector<f64, N> {
        let _ = delta;
        SVector::zeros()
    }
}

/// A measurement of an error-state filter, evaluated on the nominal state `T`: the
/// residual `z ⊖ ẑ(nominal)` written in the error's sign convention (`residual ≈ H δx + v`),
/// `H` (M×N) and `R` (M×M). Zero velocity, position fixes or a reference attitude are
/// such models; [`ErrorState::update_with`] applies one.
pub trait ErrorMeasurement<T, const N: usize, const M: usize> {
    /// Residual at the nominal state (measurement units).
    fn residual(&self, nominal: &T) -> SVector<f64, M>;
    /// `H = ∂residual/∂δx` at the nominal state.
    fn jacobian(&self, nominal: &T) -> SMatrix<f64, M, N>;
    /// Measurement noise `R` (measurement units²).
    fn noise(&self, nominal: &T) -> SMatrix<f64, M, M>;
}

/// Error-state ("feedback", indirect) filter: a nominal state `T` plus a Gaussian error
/// `δx ~ 𝒩(δx̂, P)` (public field `error`); estimate the error, `inject` it into the
/// nominal state and reset its mean to zero. It is the Joseph-form case of
/// [`ErrorStateWith`](crate::ErrorStateWith) (one implementation of the steps for every
/// covariance form).
///
/// ```
/// use nalgebra::{Matrix1, Matrix1x2, Matrix2, SVector, Vector1, Vector2};
/// use taraz_filter::{DiscreteModel, ErrorState, Inject, UpdateOptions};
///
/// /// Nominal position/velocity; error convention δx = nominal − true.
/// #[derive(Clone, Debug)]
/// struct Nominal { p: f64, v: f64 }
/// impl Inject<2> for Nominal {
///     fn inject(&mut self, d: &Vector2<f64>) { self.p -= d[0]; self.v -= d[1]; }
/// }
///
/// let es = ErrorState::new(Nominal { p: 0.0, v: 1.0 }, Matrix2::from_diagonal(&Vector2::new(4.0, 1.0))).unwrap();
/// let step = DiscreteModel { phi: Matrix2::new(1.0, 1.0, 0.0, 1.0), qd: Matrix2::zeros() };
/// // Caller propagates the nominal state (here a trivial dead reckoning over 1 s).
/// let nominal = Nominal { p: es.nominal.p + es.nominal.v, v: es.nominal.v };
/// let es = es.predict(nominal, &step).unwrap();
/// // Position fix says the truth is at 0.5 m: residual = ẑ(nominal) − z, H = [1, 0].
/// let residual = Vector1::new(es.nominal.p - 0.5);
/// let (es, report) = es
///     .update_and_inject(&residual, &Matrix1x2::new(1.0, 0.0), &Matrix1::new(1e-6), &UpdateOptions::default())
///     .unwrap();
/// assert!(report.is_applied());
/// assert!((es.nominal.p - 0.5).abs() < 1e-5);
/// assert_eq!(es.error.mean, Vector2::zeros());
/// ```
pub type ErrorState<T, const N: usize> = crate::store::ErrorStateWith<T, N, Gaussian<N>>;
