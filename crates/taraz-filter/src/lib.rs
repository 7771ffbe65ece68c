//! Generic Kalman filtering on fixed-size (const generic) nalgebra matrices, `f64` (the
//! forms, [`Gaussian`], the discretisation and the smoother generic over the scalar).
//!
//! The crate knows nothing about navigation. Layers, bottom-up:
//!
//! * [`Gaussian`] — mean and covariance of an `N`-state.
//! * Low-level steps on explicit matrices: [`predict_discrete`] (`Φ, Q_d, B·u`) and
//!   [`update_linear`] / [`update_with_innovation`] (`z, ẑ, H, R`), Joseph or short
//!   covariance form ([`CovarianceUpdate`]), batch or sequential scalar processing, χ²
//!   gating ([`Gate`]); every update returns an [`UpdateReport`] (innovation, `S`, NIS,
//!   [`UpdateOutcome`]).
//! * Model traits: [`ProcessModel`] → [`ProcessJacobian`] (continuous `F, G, Q` or
//!   discrete `Φ, Q_d`), [`MeasurementModel`] (with overridable residual) →
//!   [`MeasurementJacobian`]; linear special cases [`LinearDiscrete`],
//!   [`LinearContinuous`], [`LinearMeasurement`].
//! * Filters: [`Kf`], [`Ekf`], and the error-state filter [`ErrorState`] with the
//!   user-implemented [`Inject`] (nominal correction) and [`ErrorMeasurement`] (residual,
//!   `H`, `R` from the nominal state) traits.
//! * Hooks on [`ProcessJacobian`]: `propagate_with` (mean from the step's `Φ`, so a
//!   prediction discretises once) and `propagate_covariance` (dense [`dense_covariance`]
//!   by default; structured models override it with their block kernels).
//! * Augmentation: [`Augmented`] appends constant or random-walk states to any model,
//!   [`AugmentedNominal`] keeps their estimates in the filter.
//! * Discretisation: [`van_loan`] (exact) and [`series`] (first/second order).
//! * Consistency: [`nees`], [`nis`], [`nees_band`], [`chi2_quantile`], [`chi2_cdf`].
//! * Observability of an LTI pair `(F, H)`: [`observability()`] (Krylov rank, unobservable
//!   directions, degree of observability), [`describe`] (a direction as named states).
//! * Smoothing: [`RtsSmoother`]. Testing aid: [`numeric_jacobian`].
//! * Other forms (generic over the scalar `T: RealField`, `f64` default): square root
//!   [`SqrtGaussian`], UD [`UdGaussian`] (Bierman update, Thornton time update),
//!   information [`Information`] (diffuse priors); sigma-point filters [`Ukf`]
//!   (unscented or cubature, [`SigmaPoints`]) and [`SqrtUkf`]; the error-state filter
//!   over a chosen covariance representation [`ErrorStateWith`] / [`CovarianceStore`] /
//!   [`CovarianceForm`]. All report through the shared [`UpdateReport`] and [`Gate`].
//!
//! All steps are pure functions: they borrow the state and return a new one, so an
//! error ([`FilterError`]) leaves the caller's state untouched. Dimension mismatches are
//! compile errors.
#![warn(missing_docs)]

mod augment;
mod chi2;
mod consistency;
mod discretize;
mod error;
mod filters;
mod gaussian;
mod information;
mod jacobian;
mod linalg;
mod model;
mod observability;
mod sigma;
mod smoother;
mod sqrt;
mod store;
mod ud;
mod update;

pub use augment::{Augmented, AugmentedNominal};
pub use chi2::{chi2_cdf, chi2_quantile, ln_gamma, regularized_gamma};
pub use consistency::{nees, nees_band, nis};
pub use discretize::{
    discretize, series, series_psd, series_taylor, van_loan, DiscreteModel, Discretization,
};
pub use error::{FilterError, Result};
pub use filters::{Ekf, ErrorMeasurement, ErrorState, Inject, Kf};
pub use gaussian::{symmetrize, Gaussian};
pub use information::Information;
pub use jacobian::numeric_jacobian;
pub use model::{
    dense_covariance, LinearContinuous, LinearDiscrete, LinearMeasurement, Linearization,
    MeasurementJacobian, MeasurementModel, ProcessJacobian, ProcessModel,
};
pub use observability::{describe, observability, Observability, RANK_TOL};
pub use sigma::{sigma_points, SigmaErrorMeasurement, SigmaPoints, SigmaWeights, SqrtUkf, Ukf};
pub use smoother::{rts_smooth, RtsSmoother, RtsStep};
pub use sqrt::SqrtGaussian;
pub use store::{CovarianceForm, CovarianceStore, ErrorStateWith, FormState};
pub use ud::{ud_factor, UdGaussian};
pub use update::{
    predict_discrete, update_linear, update_scalar_sparse, update_with_gain,
    update_with_innovation, CovarianceUpdate, Gate, UpdateOptions, UpdateOutcome, UpdateReport,
    Updated,
};
