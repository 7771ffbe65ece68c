//! The one driver of the fine aligners: schedule, Φ/Q_d cache, history, diagnostics.
//!
//! A fine aligner is a [`FineModel`]: a process model on `taraz_filter`'s traits (the SINS
//! error model of `taraz_sins`, augmented with the reference-error states), a nominal
//! state with its injection, the measurements, and how to read biases and attitude from
//! the filter. [`FineAligner`] drives any of them through `taraz_filter::ErrorStateWith`
//! over [`FormState`], the covariance representation chosen by [`AlignConfig::form`]
//! (Joseph-form covariance by default; square-root or UD factors):
//!
//! * every sample: validate, [`FineModel::sample`] (nominal mechanisation, any statistics);
//! * every `cov_interval` samples: `ErrorStateWith::predict_model` with the step
//!   `(Φ, Q_d)` of the summed interval, discretised once per interval length and cached
//!   (at rest `F` is evaluated at the first attitude estimate, so it is constant — see
//!   `traditional.rs` for why);
//! * every `update_interval` samples: [`FineModel::update`] (its measurements through
//!   `ErrorStateWith::update_with`), then `ErrorStateWith::inject` (the nominal's `Inject`), a
//!   history row when asked for, NIS bookkeeping;
//! * [`Aligner::finish`]: the result with biases, covariances, observability flags and
//!   diagnostics.

use nalgebra::{Matrix3, Matrix6, SVector, Vector3, Vector6};
use taraz_filter::{
    CovarianceStore, DiscreteModel, ErrorStateWith, FormState, Inject, ProcessJacobian,
    UpdateOptions,
};
use taraz_imu::ImuSample;

use crate::aligner::{Aligner, Method};
use crate::check::Checker;
use crate::config::AlignConfig;
use crate::error::AlignError;
use crate::result::{observability_flags, AlignResult, AttitudeEstimate, Diagnostics, HistoryRow};
use crate::rot::euler_from_dcm;

/// Innovation bookkeeping of one run: the NIS sum and the lag-1 products of the
/// normalised innovations `ν_i/√S_ii`, component by component across updates.
#[derive(Debug, Clone, Default)]
pub struct Monitor {
    /// NIS of the current update (sum over its measurements).
    pub nis: f64,
    current: Vec<f64>,
    previous: Vec<f64>,
    lag1: f64,
    power: f64,
    pairs: usize,
}

impl Monitor {
    /// Records one measurement's report.
    pub fn record<const M: usize>(&mut self, report: &taraz_filter::UpdateReport<M>) {
        self.nis += report.nis;
        for i in 0..M {
            let s = report.s[(i, i)];
            self.current.push(if s > 0.0 {
                report.innovation[i] / s.sqrt()
            } else {
                0.0
            });
        }
    }

    /// Closes an update: pairs its normalised innovations with the previous update's.
    fn end_update(&mut self) -> f64 {
        if self.previous.len() == self.current.len() {
            for (a, b) in self.current.iter().zip(&self.previous) {
                self.lag1 += a * b;
                self.power += a * a;
                self.pairs += 1;
            }
        }
        std::mem::swap(&mut self.previous, &mut self.current);
        self.current.clear();
        std::mem::take(&mut self.nis)
    }
}

/// The fine aligners' filter state: nominal plus the error belief in the configured
/// covariance representation ([`AlignConfig::form`]).
pub type FineState<T, const N: usize> = ErrorStateWith<T, N, FormState<N>>;

/// Error of a `taraz_filter` step, as an alignment error.
pub(crate) fn filter_err(e: taraz_filter::FilterError) -> AlignError {
    AlignError::Degenerate(format!("Kalman step: {e}"))
}

/// What a fine aligner adds to the framework (see the module docs). `N` error states,
/// `U` control inputs of the process model.
pub trait FineModel<const N: usize, const U: usize> {
    /// Nominal state corrected by the filter.
    type Nominal: Inject<N> + Clone;
    /// Linearised error dynamics (constant at rest).
    type Process: ProcessJacobian<N, N, U>;

    /// Which method this is.
    fn method(&self) -> Method;
    /// The process model the covariance is propagated with.
    fn process(&self) -> &Self::Process;
    /// Called before each covariance propagation: update the linearisation point from
    /// the nominal state; `true` if the process model changed (the cached step is then
    /// recomputed). Default: constant model (static alignment).
    fn relinearize(&mut self, nominal: &Self::Nominal) -> bool {
        let _ = nominal;
        false
    }
    /// One validated sample (`dt` = 0 for the first): advance the nominal state.
    fn sample(
        &mut self,
        nominal: &mut Self::Nominal,
        dt: f64,
        gyro: &Vector3<f64>,
        accel: &Vector3<f64>,
    ) -> Result<(), AlignError>;
    /// Apply the measurements (each recorded in `monitor`, e.g. through [`measure`]);
    /// returns the posterior.
    fn update(
        &self,
        state: FineState<Self::Nominal, N>,
        options: &UpdateOptions,
        monitor: &mut Monitor,
    ) -> Result<FineState<Self::Nominal, N>, AlignError>;
    /// Degrees of freedom of one update's NIS (measurement components).
    fn nis_dof(&self) -> usize;
    /// Bias estimate `[b_a; b_g]` (body, SI) and its covariance.
    fn bias(&self, state: &FineState<Self::Nominal, N>) -> (Vector6<f64>, Matrix6<f64>);
    /// Attitude estimate C_b^n with the covariance of ε (NED, rad²).
    fn attitude(
        &self,
        state: &FineState<Self::Nominal, N>,
        bias_cov: &Matrix6<f64>,
    ) -> (Matrix3<f64>, Matrix3<f64>);
}

/// Drives a [`FineModel`] through `taraz_filter::ErrorStateWith` (see the module docs).
#[derive(Debug, Clone)]
pub struct FineAligner<M: FineModel<N, U>, const N: usize, const U: usize> {
    model: M,
    state: FineState<M::Nominal, N>,
    options: UpdateOptions,
    mode_name: &'static str,
    prior_sigma: Vector6<f64>,
    ratio: f64,
    cov_interval: usize,
    update_interval: usize,
    min_duration: f64,
    cache: Option<(f64, DiscreteModel<N>)>,
    n_cov: usize,
    dt_cov: f64,
    n_upd: usize,
    checker: Checker,
    nis_sum: f64,
    updates: usize,
    monitor: Monitor,
    history: Option<Vec<HistoryRow>>,
}

impl<M: FineModel<N, U>, const N: usize, const U: usize> FineAligner<M, N, U>
where
    M::Nominal: std::fmt::Debug,
{
    /// Driver for `model`, starting from `nominal` with error covariance `p0`.
    pub fn with_model(
        cfg: &AlignConfig,
        model: M,
        nominal: M::Nominal,
        p0: nalgebra::SMatrix<f64, N, N>,
    ) -> Result<Self, AlignError> {
        cfg.validate()?;
        let state = ErrorStateWith {
            nominal,
            error: FormState::with_form(cfg.form, SVector::zeros(), p0).map_err(filter_err)?,
        };
        Ok(Self {
            model,
            state,
            // scalar updates: diagonal R, no M×M inverse; Joseph form (the default; the
            // factored forms have their own covariance update and use only the gate).
            options: UpdateOptions::default().sequential(),
            mode_name: cfg.mode.name(),
            prior_sigma: cfg.bias_prior_sigma(),
            ratio: cfg.unobservable_ratio,
            cov_interval: cfg.cov_interval,
            update_interval: cfg.update_interval,
            min_duration: cfg.min_duration,
            cache: None,
            n_cov: 0,
            dt_cov: 0.0,
            n_upd: 0,
            checker: Checker::default(),
            nis_sum: 0.0,
            updates: 0,
            monitor: Monitor::default(),
            history: cfg.record_history.then(Vec::new),
        })
    }

    /// The model (for its method-specific read-outs).
    pub fn model(&self) -> &M {
        &self.model
    }

    /// The model, mutably (constructors of variants).
    pub(crate) fn model_mut(&mut self) -> &mut M {
        &mut self.model
    }

    /// The current error state (nominal + error Gaussian).
    pub fn state(&self) -> &FineState<M::Nominal, N> {
        &self.state
    }

    fn propagate(&mut self) -> Result<(), AlignError> {
        let dt = self.dt_cov;
        let u = SVector::<f64, U>::zeros();
        let changed = self.model.relinearize(&self.state.nominal);
        let stale = changed
            || match &self.cache {
                Some((d, _)) => (d - dt).abs() > 1e-9 * dt.max(1e-9),
                None => true,
            };
        if stale {
            let step = self
                .model
                .process()
                .discrete(&SVector::zeros(), &u, dt)
                .map_err(filter_err)?;
            self.cache = Some((dt, step));
        }
        if let Some((_, step)) = &self.cache {
            self.state = self
                .state
                .predict_model(
                    self.state.nominal.clone(),
                    self.model.process(),
                    &u,
                    dt,
                    step,
                )
                .map_err(filter_err)?;
        }
        self.n_cov = 0;
        self.dt_cov = 0.0;
        Ok(())
    }

    fn update(&mut self) -> Result<(), AlignError> {
        let posterior = self
            .model
            .update(self.state.clone(), &self.options, &mut self.monitor)?;
        self.state = posterior.inject();
        self.nis_sum += self.monitor.end_update();
        self.updates += 1;
        if self.history.is_some() {
            let (bias, bias_cov) = self.model.bias(&self.state);
            let (c_b_n, att_cov) = self.model.attitude(&self.state, &bias_cov);
            let row = HistoryRow {
                t: self.checker.duration(),
                euler: euler_from_dcm(&c_b_n)?,
                attitude_sigma: att_cov.diagonal().map(|v| v.max(0.0).sqrt()),
                bias,
                bias_sigma: bias_cov.diagonal().map(|v| v.max(0.0).sqrt()),
            };
            if let Some(h) = self.history.as_mut() {
                h.push(row);
            }
        }
        Ok(())
    }
}

impl<M: FineModel<N, U>, const N: usize, const U: usize> FineAligner<M, N, U> {
    fn consistency(&self) -> crate::result::Consistency {
        let k = self.updates.max(1) as f64;
        let dof = (self.model.nis_dof() as f64 * k).max(1.0);
        let q = |p: f64| taraz_filter::chi2_quantile(p, dof).map_or(f64::NAN, |x| x / k);
        let m = &self.monitor;
        crate::result::Consistency {
            nis_band: (q(0.0005), q(0.9995)),
            whiteness_lag1: if m.power > 0.0 { m.lag1 / m.power } else { 0.0 },
            innovation_pairs: m.pairs,
        }
    }
}

impl<M: FineModel<N, U>, const N: usize, const U: usize> Aligner for FineAligner<M, N, U>
where
    M::Nominal: std::fmt::Debug,
{
    fn method(&self) -> Method {
        self.model.method()
    }

    fn push(&mut self, sample: &ImuSample) -> Result<(), AlignError> {
        let (dt, w, f) = self.checker.check(sample)?;
        self.model.sample(&mut self.state.nominal, dt, &w, &f)?;
        if dt == 0.0 {
            return Ok(());
        }
        self.dt_cov += dt;
        self.n_cov += 1;
        if self.n_cov == self.cov_interval {
            self.propagate()?;
        }
        self.n_upd += 1;
        if self.n_upd == self.update_interval {
            self.n_upd = 0;
            self.update()?;
        }
        Ok(())
    }

    fn finish(&mut self) -> Result<AlignResult, AlignError> {
        self.checker.require(self.min_duration)?;
        if self.updates == 0 {
            return Err(AlignError::TooShort {
                samples: self.checker.index,
                duration: self.checker.duration(),
                min_duration: self.min_duration,
            });
        }
        let (b, bias_cov) = self.model.bias(&self.state);
        let (c_b_n, cov) = self.model.attitude(&self.state, &bias_cov);
        Ok(AlignResult {
            method: self.model.method(),
            mode: self.mode_name,
            attitude: AttitudeEstimate::new(c_b_n, cov)?,
            accel_bias: b.fixed_rows::<3>(0).into_owned(),
            gyro_bias: b.fixed_rows::<3>(3).into_owned(),
            bias_cov,
            observability: observability_flags(&bias_cov, &self.prior_sigma, self.ratio),
            history: self.history.clone(),
            positions: Vec::new(),
            diagnostics: Diagnostics {
                updates: self.updates,
                nis_mean: self.nis_sum / self.updates as f64,
                nis_dof: self.model.nis_dof(),
                samples: self.checker.index,
                duration: self.checker.duration(),
                input_static: None,
                span_start: 0.0,
                consistency: self.consistency(),
            },
        })
    }
}

/// One measurement update through `ErrorStateWith::update_with`, recorded in `monitor`.
pub fn measure<T, S, Z, const N: usize, const M: usize>(
    state: ErrorStateWith<T, N, S>,
    model: &Z,
    options: &UpdateOptions,
    monitor: &mut Monitor,
) -> Result<ErrorStateWith<T, N, S>, AlignError>
where
    T: Inject<N> + Clone,
    S: CovarianceStore<N>,
    Z: taraz_filter::ErrorMeasurement<T, N, M>,
{
    let (state, report) = state.update_with(model, options).map_err(filter_err)?;
    monitor.record(&report);
    Ok(state)
}

/// Caps the σ of state `i` at π (a heading σ beyond π means "unknown") by scaling its row
/// and column, so the matrix stays a covariance (PSD, correlations kept).
pub(crate) fn cap_at_pi<const N: usize>(p: &mut nalgebra::SMatrix<f64, N, N>, i: usize) {
    cap_sigma(p, i, std::f64::consts::PI);
}

/// Caps the σ of state `i` at `limit` by scaling its row and column (PSD kept).
pub(crate) fn cap_sigma<const N: usize>(
    p: &mut nalgebra::SMatrix<f64, N, N>,
    i: usize,
    limit: f64,
) {
    let sd = p[(i, i)].max(0.0).sqrt();
    if sd > limit {
        let k = limit / sd;
        for j in 0..N {
            p[(i, j)] *= k;
            p[(j, i)] *= k;
        }
    }
}

/// Covariance block `[i.., i..]` of size 3 as a `Matrix3`.
pub(crate) fn block3<const N: usize>(p: &nalgebra::SMatrix<f64, N, N>, i: usize) -> Matrix3<f64> {
    p.fixed_view::<3, 3>(i, i).into_owned()
}
