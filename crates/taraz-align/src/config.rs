//! Aligner configuration: site, mode, sensor noise, priors and filter timing.

use nalgebra::{Matrix3, Vector3, Vector6};
use taraz_earth::{Earth, Geodetic};
use taraz_filter::CovarianceForm;
use taraz_imu::units::{ARCSEC, DEG_PER_H, MICRO_G};
use taraz_sins::error_model::ImuNoise;

use crate::coarse::CoarseMethod;
use crate::error::AlignError;

/// What is known about the attitude during the alignment.
#[derive(Debug, Clone, PartialEq)]
pub enum Mode {
    /// The paper's set-up: a reference attitude is given (e.g. from a test table) and
    /// measured by the filter. This makes the run a **calibration**: every bias component
    /// is observable.
    ///
    /// The reference error ν (C_ref = exp(−[ν×]) C_true) is modelled as a *constant* per
    /// run with prior σ `sigma` per axis (rad), carried as three extra filter states; the
    /// attitude measurement is z = ε − ν + w with a small white w
    /// ([`AlignConfig::attitude_white_sigma`]).
    KnownAttitude {
        /// Reference C_b^n (body FRD → NED).
        reference: Matrix3<f64>,
        /// Stated accuracy of the reference, 1σ per axis, rad.
        sigma: f64,
    },
    /// Field case: only the position and zero velocity are known. The horizontal
    /// accelerometer biases and the east gyro bias are not observable; the result flags
    /// the affected body components.
    UnknownAttitude,
}

impl Mode {
    /// Short name used in outputs: `known-attitude` or `unknown-attitude`.
    pub fn name(&self) -> &'static str {
        match self {
            Mode::KnownAttitude { .. } => "known-attitude",
            Mode::UnknownAttitude => "unknown-attitude",
        }
    }
}

/// Prior 1σ of the estimated quantities (filters' initial covariance).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Priors {
    /// Accelerometer bias, m/s² (per axis).
    pub accel_bias: f64,
    /// Gyro bias, rad/s (per axis).
    pub gyro_bias: f64,
    /// Initial velocity error, m/s.
    pub velocity: f64,
}

impl Default for Priors {
    /// 2 mg, 10 °/h, 1 cm/s.
    fn default() -> Self {
        Self {
            accel_bias: 2000.0 * MICRO_G,
            gyro_bias: 10.0 * DEG_PER_H,
            velocity: 0.01,
        }
    }
}

/// How the proposed method's step 1 reports the covariance of the bias means.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum BiasCovModel {
    /// Sample covariance of the bias samples divided by n (data-driven; default).
    #[default]
    SampleCovariance,
    /// White-noise model VRW²/T, ARW²/T from the configured [`ImuNoise`].
    WhiteNoise,
}

/// What to do when the static detector finds motion in a log.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum MotionPolicy {
    /// Refuse with [`AlignError::Moving`] (default).
    #[default]
    Refuse,
    /// Use the longest quiet span only.
    TrimToQuiet,
}

/// Full configuration of an alignment run.
#[derive(Debug, Clone, PartialEq)]
pub struct AlignConfig {
    /// Earth model (gravity, radii, Earth rate).
    pub earth: Earth,
    /// Known position of the IMU.
    pub position: Geodetic,
    /// Known or unknown attitude.
    pub mode: Mode,
    /// IMU noise densities (white noise; bias random walks zero for the paper's constant
    /// biases).
    pub noise: ImuNoise,
    /// Prior uncertainties.
    pub priors: Priors,
    /// Samples per covariance propagation (P is propagated over summed intervals).
    pub cov_interval: usize,
    /// Samples per measurement update (a multiple of `cov_interval`).
    pub update_interval: usize,
    /// Samples per nominal-state step of the proposed method's step 2 (summed increments).
    pub nominal_interval: usize,
    /// 1σ of the zero-velocity measurement, m/s.
    pub velocity_sigma: f64,
    /// 1σ of the known position, m.
    pub position_sigma: f64,
    /// 1σ of the white part of the reference-attitude measurement, rad.
    pub attitude_white_sigma: f64,
    /// Minimum input duration, s.
    pub min_duration: f64,
    /// Orthonormal coarse solution used to start the unknown-attitude mode.
    pub coarse_method: CoarseMethod,
    /// Covariance model of the proposed method's step 1.
    pub bias_cov_model: BiasCovModel,
    /// A bias component is flagged unobservable when posterior σ > ratio × prior σ.
    pub unobservable_ratio: f64,
    /// Keep time histories (one row per measurement update).
    pub record_history: bool,
    /// Motion handling for logs (see [`crate::align_log`]): the detector is
    /// `taraz_imu::detect`.
    pub motion: MotionPolicy,
    /// Covariance representation of the fine aligners' filter (Joseph-form `P` by
    /// default; square-root or UD factors give the same estimates, docs/filter.md).
    pub form: CovarianceForm,
}

impl AlignConfig {
    /// Configuration with defaults: P propagated every 100 samples, updates every 100
    /// samples (1 Hz at 100 Hz), nominal step of the proposed method every 10 samples,
    /// σ_v = 0.1 mm/s, σ_pos = 0.1 m, white attitude noise 1e-4″, minimum 10 s, TRIAD.
    pub fn new(position: Geodetic, mode: Mode, noise: ImuNoise) -> Self {
        Self {
            earth: Earth::default(),
            position,
            mode,
            noise,
            priors: Priors::default(),
            cov_interval: 100,
            update_interval: 100,
            nominal_interval: 10,
            velocity_sigma: 1e-4,
            position_sigma: 0.1,
            attitude_white_sigma: 1e-4 * ARCSEC,
            min_duration: 10.0,
            coarse_method: CoarseMethod::Triad,
            bias_cov_model: BiasCovModel::SampleCovariance,
            unobservable_ratio: 0.2,
            record_history: false,
            motion: MotionPolicy::Refuse,
            form: CovarianceForm::Joseph,
        }
    }

    /// Check every field; returns the first problem found.
    pub fn validate(&self) -> Result<(), AlignError> {
        let pos = &self.position;
        let fin = [
            pos.lat,
            pos.lon,
            pos.height,
            self.priors.accel_bias,
            self.priors.gyro_bias,
            self.priors.velocity,
            self.velocity_sigma,
            self.position_sigma,
            self.attitude_white_sigma,
            self.min_duration,
            self.unobservable_ratio,
        ];
        if fin.iter().any(|x| !x.is_finite()) {
            return Err(AlignError::NonFinite { index: None });
        }
        if pos.lat.abs() > 89.0_f64.to_radians() {
            return Err(AlignError::Config(
                "latitude beyond ±89°: gyrocompassing is undefined".into(),
            ));
        }
        let positive = [
            ("noise.arw", self.noise.gyro_arw().min()),
            ("noise.vrw", self.noise.accel_vrw().min()),
            ("priors.accel_bias", self.priors.accel_bias),
            ("priors.gyro_bias", self.priors.gyro_bias),
            ("priors.velocity", self.priors.velocity),
            ("velocity_sigma", self.velocity_sigma),
            ("position_sigma", self.position_sigma),
            ("attitude_white_sigma", self.attitude_white_sigma),
        ];
        for (name, v) in positive {
            if v <= 0.0 {
                return Err(AlignError::Config(format!("{name} must be > 0")));
            }
        }
        if self.cov_interval == 0 || self.nominal_interval == 0 {
            return Err(AlignError::Config("intervals must be ≥ 1 sample".into()));
        }
        if self.update_interval == 0 || self.update_interval % self.cov_interval != 0 {
            return Err(AlignError::Config(
                "update_interval must be a positive multiple of cov_interval".into(),
            ));
        }
        if self.cov_interval % self.nominal_interval != 0 {
            return Err(AlignError::Config(
                "cov_interval must be a multiple of nominal_interval".into(),
            ));
        }
        if let Mode::KnownAttitude { reference, sigma } = &self.mode {
            if !reference.iter().all(|x| x.is_finite()) || !sigma.is_finite() {
                return Err(AlignError::NonFinite { index: None });
            }
            if *sigma <= 0.0 {
                return Err(AlignError::Config("reference sigma must be > 0".into()));
            }
            let defect = (reference.transpose() * reference - Matrix3::identity()).norm();
            if defect > 1e-6 || reference.determinant() < 0.0 {
                return Err(AlignError::Config(
                    "reference attitude is not a rotation matrix".into(),
                ));
            }
        }
        if !(0.0..1.0).contains(&self.unobservable_ratio) {
            return Err(AlignError::Config(
                "unobservable_ratio must be in [0, 1)".into(),
            ));
        }
        Ok(())
    }

    /// Prior 1σ of `[b_a; b_g]` (body, SI), from [`Priors`].
    pub fn bias_prior_sigma(&self) -> Vector6<f64> {
        let (a, g) = (self.priors.accel_bias, self.priors.gyro_bias);
        Vector6::new(a, a, a, g, g, g)
    }

    /// Unknown-attitude mode: 1σ of the attitude error `[ε_N, ε_E, ε_D]` left by an
    /// analytic (coarse) start, from the bias priors: level σ_a/g, heading
    /// σ_g/(Ω cos L) (capped at π).
    pub fn attitude_prior_sigma(&self) -> Vector3<f64> {
        let g = self.earth.gravity(self.position.lat, self.position.height);
        let level = self.priors.accel_bias / g;
        let heading = (self.priors.gyro_bias / (self.earth.omega_ie * self.position.lat.cos()))
            .min(std::f64::consts::PI);
        Vector3::new(level, level, heading)
    }
}

/// Isotropic white noise: ARW (rad/√s) and VRW (m/s/√s), no bias random walk.
pub fn white_noise(arw: f64, vrw: f64) -> Result<ImuNoise, AlignError> {
    ImuNoise::isotropic(vrw, arw, 0.0, 0.0).map_err(|e| AlignError::Config(e.to_string()))
}
