//! The one aligner interface and the one place that builds aligners by method.

use nalgebra::Matrix3;
use taraz_imu::ImuSample;

use crate::coarse::CoarseAligner;
use crate::config::AlignConfig;
use crate::error::AlignError;
use crate::inertial::{InertialAligner, InertialSolver};
use crate::multi_position::MultiPositionAligner;
use crate::proposed::ProposedAligner;
use crate::result::AlignResult;
use crate::traditional::TraditionalAligner;
use crate::two_position::TwoPositionAligner;

/// Where a fine aligner starts: C_b^n at the first sample and the covariance of the
/// start's *white-noise* error (ε, NED, rad²) — the part not explained by the sensor
/// biases (which the fine aligners model through their bias priors). Zero for
/// [`Start::given`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Start {
    /// C_b^n at the first sample.
    pub c_b_n: Matrix3<f64>,
    /// Covariance of the start's noise-driven attitude error, rad² (NED).
    pub noise_cov: Matrix3<f64>,
}

impl Start {
    /// A start attitude given from outside (a reference, or a coarse solution whose noise
    /// the caller neglects).
    pub fn given(c_b_n: Matrix3<f64>) -> Self {
        Self {
            c_b_n,
            noise_cov: Matrix3::zeros(),
        }
    }
}

/// A streaming aligner: feed samples, then ask for the result. Implemented by the coarse,
/// traditional and proposed aligners (and every later one).
pub trait Aligner {
    /// Which method this is.
    fn method(&self) -> Method;
    /// Process one sample (rates, body FRD, measured = true + bias + noise).
    fn push(&mut self, sample: &ImuSample) -> Result<(), AlignError>;
    /// The result over the samples pushed so far.
    fn finish(&mut self) -> Result<AlignResult, AlignError>;
    /// For coarse (start) aligners: the attitude C_b^n at the *first* sample, which a fine
    /// aligner starts from. Default: not a start aligner.
    fn start_attitude(&self) -> Result<Start, AlignError> {
        Err(AlignError::Config(format!(
            "{} does not provide a start attitude",
            self.method().name()
        )))
    }
}

/// Alignment methods.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Method {
    /// Analytic coarse alignment (eq. 17-22): attitude only.
    Coarse,
    /// Coarse alignment followed by the 15-state error-state EKF of eq. 16.
    Traditional,
    /// The paper's method: analytic bias means (eq. 23-24) + 6-state EKF (eq. 25).
    Proposed,
    /// Inertial-frame coarse alignment for a swaying or vibrating base (curve fit).
    InertialCoarse,
    /// Moving-base fine alignment: the inertial-frame coarse start, then the 15-state
    /// error-state EKF of eq. 16 linearised along the swaying attitude.
    Inertial,
    /// Two- (multi-) position alignment: static positions joined by turns about the
    /// vertical, solved from the positions' means (the east gyro and horizontal
    /// accelerometer biases become observable). Takes the whole log, turns included.
    TwoPosition,
    /// Multi-position alignment: every static position of the log chained through the
    /// turns by the gyros (the two-position method uses only the first and the last).
    MultiPosition,
}

impl Method {
    /// Every method, in output order.
    pub const ALL: [Method; 7] = [
        Method::Coarse,
        Method::Traditional,
        Method::Proposed,
        Method::InertialCoarse,
        Method::Inertial,
        Method::TwoPosition,
        Method::MultiPosition,
    ];

    /// The static methods (the paper's set-up: the body at rest).
    pub const STATIC: [Method; 3] = [Method::Coarse, Method::Traditional, Method::Proposed];

    /// Short name used in outputs: `coarse`, `traditional`, `proposed`, `inertial-coarse`,
    /// `inertial`, `two-position` or `multi-position`.
    pub fn name(&self) -> &'static str {
        match self {
            Method::Coarse => "coarse",
            Method::Traditional => "traditional",
            Method::Proposed => "proposed",
            Method::InertialCoarse => "inertial-coarse",
            Method::Inertial => "inertial",
            Method::TwoPosition => "two-position",
            Method::MultiPosition => "multi-position",
        }
    }

    /// The method of a name (see [`Self::name`]).
    pub fn from_name(name: &str) -> Option<Method> {
        Self::ALL.into_iter().find(|m| m.name() == name)
    }

    /// Whether the method is built for a moving (swaying, vibrating) base or, like the
    /// two-position method, takes a log with motion in it; the static refusal of moving
    /// logs does not apply to it.
    pub fn moving_base(&self) -> bool {
        matches!(
            self,
            Method::InertialCoarse | Method::Inertial | Method::TwoPosition | Method::MultiPosition
        )
    }

    /// The coarse method whose [`Aligner::start_attitude`] a fine method starts from in
    /// the unknown-attitude mode (`None` for the coarse methods themselves).
    pub fn start_method(&self) -> Option<Method> {
        match self {
            // the two-position method finds its positions and its start itself
            Method::Coarse
            | Method::InertialCoarse
            | Method::TwoPosition
            | Method::MultiPosition => None,
            Method::Traditional | Method::Proposed => Some(Method::Coarse),
            Method::Inertial => Some(Method::InertialCoarse),
        }
    }

    /// Builds the aligner: the one place that matches on the method. `c_b_n` is the
    /// start attitude (the reference in the known mode, the coarse solution otherwise;
    /// ignored by the coarse aligner).
    pub fn build(
        &self,
        cfg: &AlignConfig,
        c_b_n: &Matrix3<f64>,
    ) -> Result<Box<dyn Aligner>, AlignError> {
        self.build_from(cfg, &Start::given(*c_b_n))
    }

    /// [`Self::build`] from a [`Start`] (attitude and its noise covariance).
    pub fn build_from(
        &self,
        cfg: &AlignConfig,
        start: &Start,
    ) -> Result<Box<dyn Aligner>, AlignError> {
        Ok(match self {
            Method::Coarse => Box::new(CoarseAligner::new(cfg)?),
            Method::Traditional => Box::new(TraditionalAligner::from_start(cfg, start)?),
            Method::Proposed => Box::new(ProposedAligner::from_start(cfg, start)?),
            Method::InertialCoarse => {
                Box::new(InertialAligner::new(cfg, InertialSolver::default())?)
            }
            Method::Inertial => Box::new(TraditionalAligner::moving_base(cfg, start)?),
            Method::TwoPosition => Box::new(TwoPositionAligner::new(cfg)?),
            Method::MultiPosition => Box::new(MultiPositionAligner::new(cfg)?),
        })
    }
}
