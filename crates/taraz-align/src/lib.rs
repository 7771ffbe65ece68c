//! Static alignment and sensor-bias calibration of a strapdown INS, composed from the
//! workspace parts:
//!
//! ```text
//!  taraz-filter   traits ProcessJacobian (+ mean/covariance hooks), ErrorMeasurement,
//!                 Inject; ErrorState; Augmented (+ constant reference-error states)
//!  taraz-sins     Sins15 (eq. 16), Sins6 (eq. 25) implement ProcessJacobian;
//!                 SinsNominal / AttitudeNominal implement Inject; ZeroVelocity,
//!                 PositionFix, ReferenceAttitude implement ErrorMeasurement;
//!                 Strapdown / SummedStrapdown / FixedSite advance the nominal state
//!  taraz-imu      ImuSample, the static detector, units, the simulator
//!  taraz-align    FineModel: which model, nominal and measurements; FineAligner: the one
//!                 driver (schedule, Φ/Q_d cache, history, diagnostics); Aligner trait
//! ```
//!
//! * [`coarse`] — analytic coarse alignment (eq. 17-22) and [`CoarseAligner`].
//! * [`TraditionalAligner`] — 15-state error-state EKF (+3 reference-error states).
//! * [`ProposedAligner`] — the paper's method: analytic bias means + 6-state EKF.
//! * [`Aligner`] — the one interface; [`Method::build`] the one place that builds by
//!   method; [`align`], [`align_methods`], [`align_both`] run any of them over a stream,
//!   [`align_log`] also runs `taraz_imu`'s static detector and refuses (or trims) motion.
//!
//! The paper's scenario and the Monte-Carlo statistics of the reproduction live in the
//! `taraz-scenario` crate (it needs the simulator; this crate does not).
//!
//! Conventions: NED / FRD, C_b^n body→nav, measured = true + bias + noise, SI units
//! inside (µg, °/h, arcsec only in `taraz_imu::units` and at the edges), attitude error
//! Ĉ = exp(−[ε×]) C. Two modes ([`Mode`]): known attitude (calibration; every bias
//! observable) and unknown attitude (field alignment; horizontal accelerometer biases and
//! the east gyro bias are not observable and are flagged, never reported as estimated).

#![warn(missing_docs)]

pub mod aligner;
mod check;
pub mod coarse;
pub mod config;
pub mod driver;
pub mod error;
pub mod inertial;
pub mod multi_position;
pub mod policy;
pub mod proposed;
pub mod report;
pub mod result;
mod rot;
pub mod sanity;
pub mod traditional;
pub mod two_position;

pub use aligner::{Aligner, Method, Start};
pub use coarse::{coarse_align, printed_matrix, CoarseAligner, CoarseMethod, CoarseSolution};
pub use config::{AlignConfig, BiasCovModel, Mode, MotionPolicy, Priors};
pub use driver::{FineAligner, FineModel, FineState};
pub use error::AlignError;
pub use inertial::{InertialAligner, InertialSolver, LatitudeEstimate};
pub use multi_position::{MultiPositionAligner, PositionAttitude, PositionSolution};
pub use proposed::ProposedAligner;
pub use result::{
    AlignResult, AlignWarning, AttitudeEstimate, Consistency, Diagnostics, HistoryRow,
    Observability,
};
pub use taraz_filter::CovarianceForm;
pub use traditional::TraditionalAligner;
pub use two_position::{TwoPositionAligner, TwoPositionSolution};

use std::borrow::Borrow;

use nalgebra::Matrix3;
use taraz_imu::detect::{detect_static, DetectorOptions};
use taraz_imu::{ImuLog, ImuSample};

/// Coarse alignment of a whole stream with the configured method.
pub fn coarse_from_stream<I>(samples: I, cfg: &AlignConfig) -> Result<CoarseSolution, AlignError>
where
    I: IntoIterator,
    I::Item: Borrow<ImuSample>,
{
    let mut a = CoarseAligner::new(cfg)?;
    for s in samples {
        a.push(s.borrow())?;
    }
    a.solution()
}

/// Start attitude of a fine method: the reference (known mode) or, in the unknown mode,
/// the [`Aligner::start_attitude`] of its [`Method::start_method`] from a first pass over
/// the data.
pub fn start_attitude<I>(samples: I, cfg: &AlignConfig, method: Method) -> Result<Start, AlignError>
where
    I: IntoIterator,
    I::Item: Borrow<ImuSample>,
{
    match (&cfg.mode, method.start_method()) {
        (Mode::KnownAttitude { reference, .. }, _) => Ok(Start::given(*reference)),
        (Mode::UnknownAttitude, None) => Ok(Start::given(Matrix3::identity())),
        (Mode::UnknownAttitude, Some(start)) => {
            let mut a = start.build(cfg, &Matrix3::identity())?;
            for s in samples {
                a.push(s.borrow())?;
            }
            a.start_attitude()
        }
    }
}

/// Start attitude of the static fine aligners (the coarse solution in the unknown mode).
pub fn initial_attitude<I>(samples: I, cfg: &AlignConfig) -> Result<Matrix3<f64>, AlignError>
where
    I: IntoIterator,
    I::Item: Borrow<ImuSample>,
{
    Ok(start_attitude(samples, cfg, Method::Traditional)?.c_b_n)
}

/// Run several aligners in one pass over a re-iterable stream (plus the coarse pass in
/// the unknown mode when a fine method is asked for). One result per method, in order: an
/// aligner that fails does not stop the others. The outer error is for what fails them
/// all (configuration, the coarse pass).
pub fn align_methods<I>(
    samples: I,
    cfg: &AlignConfig,
    methods: &[Method],
) -> Result<Vec<Result<AlignResult, AlignError>>, AlignError>
where
    I: IntoIterator + Clone,
    I::Item: Borrow<ImuSample>,
{
    cfg.validate()?;
    // one first pass per distinct start method
    let mut starts: Vec<(Option<Method>, Start)> = Vec::new();
    for m in methods {
        let key = m.start_method();
        if !starts.iter().any(|(k, _)| *k == key) {
            starts.push((key, start_attitude(samples.clone(), cfg, *m)?));
        }
    }
    let c0_of = |m: &Method| {
        starts
            .iter()
            .find(|(k, _)| *k == m.start_method())
            .map_or(Start::given(Matrix3::identity()), |(_, c)| *c)
    };
    let mut aligners: Vec<Result<Box<dyn Aligner>, AlignError>> = methods
        .iter()
        .map(|m| m.build_from(cfg, &c0_of(m)))
        .collect();
    for s in samples {
        for slot in aligners.iter_mut() {
            if let Ok(a) = slot {
                if let Err(e) = a.push(s.borrow()) {
                    *slot = Err(e);
                }
            }
        }
    }
    Ok(aligners
        .into_iter()
        .map(|slot| slot.and_then(|mut a| a.finish()))
        .collect())
}

/// Run one aligner over a re-iterable stream (iterated twice in the unknown mode).
pub fn align<I>(samples: I, cfg: &AlignConfig, method: Method) -> Result<AlignResult, AlignError>
where
    I: IntoIterator + Clone,
    I::Item: Borrow<ImuSample>,
{
    align_methods(samples, cfg, &[method])?
        .pop()
        .unwrap_or(Err(AlignError::Config("no method".into())))
}

/// Run the traditional and the proposed aligner in one pass: (traditional, proposed).
pub fn align_both<I>(
    samples: I,
    cfg: &AlignConfig,
) -> Result<(AlignResult, AlignResult), AlignError>
where
    I: IntoIterator + Clone,
    I::Item: Borrow<ImuSample>,
{
    let mut r = align_methods(samples, cfg, &[Method::Traditional, Method::Proposed])?.into_iter();
    match (r.next(), r.next()) {
        (Some(t), Some(p)) => Ok((t?, p?)),
        _ => Err(AlignError::Config("aligner results missing".into())),
    }
}

/// Align a recorded log: run `taraz_imu`'s static detector first (thresholds from the
/// data); moving input is refused with [`AlignError::Moving`] (naming the first disturbed
/// interval) or, with [`MotionPolicy::TrimToQuiet`], trimmed to the longest quiet span.
/// The moving-base methods ([`Method::moving_base`]) take the whole log whatever the
/// detector sees (`input_static` records its verdict).
pub fn align_log(
    log: &ImuLog,
    cfg: &AlignConfig,
    method: Method,
) -> Result<AlignResult, AlignError> {
    cfg.validate()?;
    let report = detect_static(log, &DetectorOptions::default())
        .map_err(|e| AlignError::Imu(e.to_string()))?;
    let (slice, is_static) = match (report.disturbed.first(), cfg.motion) {
        (None, _) => (&log.samples[..], true),
        (Some(_), _) if method.moving_base() => (&log.samples[..], false),
        (Some(m), MotionPolicy::Refuse) => {
            return Err(AlignError::Moving {
                start: m.start,
                end: m.stop,
            })
        }
        (Some(_), MotionPolicy::TrimToQuiet) => match report.longest_quiet {
            Some(q) => (&log.samples[q.first..q.end], false),
            None => {
                return Err(AlignError::Degenerate(
                    "the static detector found no quiet span".into(),
                ))
            }
        },
    };
    let mut res = align(slice.iter(), cfg, method)?;
    res.diagnostics.input_static = Some(is_static);
    res.diagnostics.span_start = match (slice.first(), log.samples.first()) {
        (Some(a), Some(b)) => a.t - b.t,
        _ => 0.0,
    };
    Ok(res)
}
