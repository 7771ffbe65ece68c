//! IMU error specification (SI inside) and grade presets.
//!
//! Sensor model (project convention): measured = (I + diag s)(I + Γ) true + b + n, with Γ
//! the (small-angle, zero-diagonal) misalignment matrix (zero unless set), the bias
//! b = b₀ + b_GM(t) + b_RW(t) (constant, first-order Gauss–Markov, random walk) and white
//! noise n, then quantised.
//!
//! SI storage:
//! - white noise as a density: gyro rad/s/√Hz (= rad/√s), accel m/s²/√Hz (= m/s/√s);
//!   per-sample σ = density/√dt;
//! - bias, bias instability σ: rad/s, m/s²; correlation time: s;
//! - random walk K: rad/s/√s, m/s²/√s (σ of the bias grows as K√t);
//! - scale factor: dimensionless (1 ppm = 1e-6);
//! - quantisation: output step in rate units (rad/s, m/s²), 0 = none.

use std::fmt;
use std::str::FromStr;

use nalgebra::{Matrix3, Vector3};

use crate::error::ImuError;

/// Unit conversions between datasheet units and SI: the workspace's one units module
/// (re-exported as `taraz_imu::units`).
pub mod units {
    use std::f64::consts::PI;

    /// Standard gravity g₀ (m/s²), used to convert g, mg and µg.
    pub const G0: f64 = 9.80665;
    /// One degree in radians.
    pub const DEG: f64 = PI / 180.0;
    /// Degrees per hour in rad/s.
    pub const DEG_PER_H: f64 = DEG / 3600.0;
    /// One micro-g in m/s².
    pub const MICRO_G: f64 = 1e-6 * G0;
    /// One milli-g in m/s².
    pub const MILLI_G: f64 = 1e-3 * G0;
    /// One foot in metres.
    pub const FOOT: f64 = 0.3048;
    /// One arc-second in radians.
    pub const ARCSEC: f64 = DEG / 3600.0;
    /// One °/√h (angle random walk) in rad/√s.
    pub const DEG_PER_SQRT_H: f64 = DEG / 60.0;
    /// One m/s/√h (velocity random walk) in m/s/√s.
    pub const MPS_PER_SQRT_H: f64 = 1.0 / 60.0;

    /// ARW in °/√h to a gyro white-noise density in rad/√s (= rad/s/√Hz): x·(π/180)/60.
    pub fn arw_deg_sqrt_h(x: f64) -> f64 {
        x * DEG / 60.0
    }
    /// Gyro density in °/h/√Hz to rad/s/√Hz (1 °/√h = 60 °/h/√Hz).
    pub fn gyro_density_deg_h_sqrt_hz(x: f64) -> f64 {
        x * DEG_PER_H
    }
    /// Gyro density in °/s/√Hz to rad/s/√Hz.
    pub fn gyro_density_deg_s_sqrt_hz(x: f64) -> f64 {
        x * DEG
    }
    /// VRW in m/s/√h to an accelerometer white-noise density in m/s/√s (= m/s²/√Hz).
    pub fn vrw_m_s_sqrt_h(x: f64) -> f64 {
        x / 60.0
    }
    /// Accelerometer density in µg/√Hz to m/s²/√Hz.
    pub fn accel_density_ug_sqrt_hz(x: f64) -> f64 {
        x * MICRO_G
    }
    /// Rate random walk in °/h/√h to rad/s/√s.
    pub fn rrw_deg_h_sqrt_h(x: f64) -> f64 {
        x * DEG_PER_H / 60.0
    }
    /// Acceleration random walk in m/s²/√h to m/s²/√s.
    pub fn arw_accel_m_s2_sqrt_h(x: f64) -> f64 {
        x / 60.0
    }
    /// Inverse of [`arw_deg_sqrt_h`]: rad/√s to °/√h.
    pub fn to_arw_deg_sqrt_h(x: f64) -> f64 {
        x * 60.0 / DEG
    }
    /// Inverse of [`vrw_m_s_sqrt_h`]: m/s/√s to m/s/√h.
    pub fn to_vrw_m_s_sqrt_h(x: f64) -> f64 {
        x * 60.0
    }
}

/// Peak of the Allan deviation of a first-order Gauss–Markov process, as a fraction of its
/// σ: max_τ σ_A(τ)/σ = 0.61736 at τ = 1.893 T (from the closed-form Allan variance of the
/// process, maximised numerically).
pub const GM_ADEV_PEAK: f64 = 0.617_364;

/// Flicker-floor factor: the Allan deviation of bias-instability (flicker) noise is flat at
/// √(2 ln 2 / π) · B = 0.664 B (IEEE Std 952).
pub const FLICKER_FLOOR: f64 = 0.664_282;

/// A first-order Gauss–Markov process: ẋ = −x/T + w, stationary standard deviation σ.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GaussMarkov {
    /// Stationary standard deviation σ (rad/s or m/s²).
    pub sigma: f64,
    /// Correlation time T (s).
    pub tau: f64,
}

impl GaussMarkov {
    /// A process whose Allan-deviation peak equals the flicker floor 0.664·B of a datasheet
    /// bias instability `b` (rad/s or m/s²): σ = 0.664 B / 0.6174, with correlation time
    /// `tau` (s). The Allan peak then sits at τ ≈ 1.89 T.
    pub fn from_bias_instability(b: f64, tau: f64) -> Self {
        GaussMarkov {
            sigma: FLICKER_FLOOR * b / GM_ADEV_PEAK,
            tau,
        }
    }

    /// Closed-form Allan variance of the process at averaging time `t` (s):
    /// σ_A² = 2σ²(T/t)[1 − (T/2t)(3 − 4e^(−t/T) + e^(−2t/T))].
    pub fn allan_variance(&self, t: f64) -> f64 {
        let x = t / self.tau;
        let s2 = self.sigma * self.sigma;
        if x < 1e-4 {
            // Series for small x avoids cancellation: σ_A² ≈ 2σ² x / 3.
            return 2.0 * s2 * x / 3.0;
        }
        let bracket = 1.0 - (3.0 - 4.0 * (-x).exp() + (-2.0 * x).exp()) / (2.0 * x);
        2.0 * s2 / x * bracket
    }
}

/// Error parameters of one sensor triad (three gyros or three accelerometers), SI units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorErrors {
    /// Fixed (known) constant bias per axis (rad/s or m/s²).
    pub bias: Vector3<f64>,
    /// σ of a random turn-on bias drawn once per run per axis (rad/s or m/s²), added to
    /// `bias`.
    pub bias_sigma: f64,
    /// White-noise density (rad/s/√Hz or m/s²/√Hz).
    pub white: f64,
    /// Bias instability as a first-order Gauss–Markov process (`None` = off).
    pub bias_instability: Option<GaussMarkov>,
    /// Random walk of the bias K (rad/s/√s or m/s²/√s); 0 = off.
    pub random_walk: f64,
    /// Fixed scale-factor error per axis (dimensionless).
    pub scale_factor: Vector3<f64>,
    /// σ of a random scale-factor error drawn once per run per axis (dimensionless).
    pub scale_factor_sigma: f64,
    /// Fixed misalignment Γ (dimensionless small angles, rad; zero diagonal): the sensed
    /// value before scale and bias is (I + Γ)·true, so row i of I + Γ is the sensitive axis
    /// of sensor i in body axes (Γ_ij ≈ the tilt of axis i towards body axis j). Zero = the
    /// axes are the body axes (then the simulator's output is bit-for-bit what it was before
    /// this field existed).
    pub misalignment: Matrix3<f64>,
    /// Quantisation step of the output (rad/s or m/s²); 0 = none.
    pub quantisation: f64,
}

impl SensorErrors {
    /// No errors at all.
    pub const IDEAL: SensorErrors = SensorErrors {
        bias: Vector3::new(0.0, 0.0, 0.0),
        bias_sigma: 0.0,
        white: 0.0,
        bias_instability: None,
        random_walk: 0.0,
        scale_factor: Vector3::new(0.0, 0.0, 0.0),
        scale_factor_sigma: 0.0,
        misalignment: Matrix3::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
        quantisation: 0.0,
    };

    /// White noise only, of the given density (SI).
    pub fn white_only(density: f64) -> Self {
        SensorErrors {
            white: density,
            ..Self::IDEAL
        }
    }

    /// White-noise σ of one sample at interval `dt` (s): density/√dt.
    pub fn white_sigma(&self, dt: f64) -> f64 {
        self.white / dt.sqrt()
    }

    /// Closed-form Allan variance of this sensor's stochastic errors (white, Gauss–Markov,
    /// random walk; not quantisation) at averaging time `t` (s): N²/t + GM(t) + K²t/3.
    pub fn allan_variance(&self, t: f64) -> f64 {
        let gm = self.bias_instability.map_or(0.0, |g| g.allan_variance(t));
        self.white * self.white / t + gm + self.random_walk * self.random_walk * t / 3.0
    }

    fn check(&self, which: &str) -> Result<(), ImuError> {
        let nonneg = |name: &str, v: f64| -> Result<(), ImuError> {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err(ImuError::param(
                    &format!("{which}.{name}"),
                    v,
                    "a finite value >= 0",
                ))
            }
        };
        for v in self.bias.iter().chain(self.scale_factor.iter()) {
            if !v.is_finite() {
                return Err(ImuError::param(
                    &format!("{which}.bias/scale_factor"),
                    *v,
                    "finite values",
                ));
            }
        }
        if self.misalignment.iter().any(|v| !v.is_finite())
            || (0..3).any(|i| self.misalignment[(i, i)] != 0.0)
        {
            let bad = (0..3)
                .map(|i| self.misalignment[(i, i)])
                .find(|v| *v != 0.0)
                .unwrap_or(f64::NAN);
            return Err(ImuError::param(
                &format!("{which}.misalignment"),
                bad,
                "finite off-diagonal small angles with a zero diagonal (put scale errors in scale_factor)",
            ));
        }
        nonneg("bias_sigma", self.bias_sigma)?;
        nonneg("white", self.white)?;
        nonneg("random_walk", self.random_walk)?;
        nonneg("scale_factor_sigma", self.scale_factor_sigma)?;
        nonneg("quantisation", self.quantisation)?;
        if let Some(gm) = self.bias_instability {
            nonneg("bias_instability.sigma", gm.sigma)?;
            if !(gm.tau.is_finite() && gm.tau > 0.0) {
                return Err(ImuError::param(
                    &format!("{which}.bias_instability.tau"),
                    gm.tau,
                    "a finite correlation time > 0 s",
                ));
            }
        }
        Ok(())
    }
}

/// Error specification of a whole IMU: gyro and accelerometer triads.
#[derive(Debug, Clone, PartialEq)]
pub struct ImuErrorSpec {
    /// Short name (preset name or "custom").
    pub name: String,
    /// Gyro errors (rad/s based units).
    pub gyro: SensorErrors,
    /// Accelerometer errors (m/s² based units).
    pub accel: SensorErrors,
}

impl Default for ImuErrorSpec {
    fn default() -> Self {
        Self::ideal()
    }
}

impl ImuErrorSpec {
    /// A perfect IMU (all errors zero).
    pub fn ideal() -> Self {
        ImuErrorSpec {
            name: "ideal".to_string(),
            gyro: SensorErrors::IDEAL,
            accel: SensorErrors::IDEAL,
        }
    }

    /// White noise only, from ARW (°/√h) and VRW (m/s/√h).
    pub fn white_noise(arw_deg_sqrt_h: f64, vrw_m_s_sqrt_h: f64) -> Self {
        ImuErrorSpec {
            name: "white".to_string(),
            gyro: SensorErrors::white_only(units::arw_deg_sqrt_h(arw_deg_sqrt_h)),
            accel: SensorErrors::white_only(units::vrw_m_s_sqrt_h(vrw_m_s_sqrt_h)),
        }
    }

    /// White noise only, from densities in °/h/√Hz (gyro) and µg/√Hz (accel).
    pub fn white_noise_density(gyro_deg_h_sqrt_hz: f64, accel_ug_sqrt_hz: f64) -> Self {
        ImuErrorSpec {
            name: "white".to_string(),
            gyro: SensorErrors::white_only(units::gyro_density_deg_h_sqrt_hz(gyro_deg_h_sqrt_hz)),
            accel: SensorErrors::white_only(units::accel_density_ug_sqrt_hz(accel_ug_sqrt_hz)),
        }
    }

    /// The same spec with only its white noise kept (biases, drifts, scale factor,
    /// quantisation off).
    pub fn white_only(&self) -> Self {
        ImuErrorSpec {
            name: format!("{} (white only)", self.name),
            gyro: SensorErrors::white_only(self.gyro.white),
            accel: SensorErrors::white_only(self.accel.white),
        }
    }

    /// Sets the gyro ARW (°/√h).
    pub fn with_arw_deg_sqrt_h(mut self, arw: f64) -> Self {
        self.gyro.white = units::arw_deg_sqrt_h(arw);
        self
    }

    /// Sets the accelerometer VRW (m/s/√h).
    pub fn with_vrw_m_s_sqrt_h(mut self, vrw: f64) -> Self {
        self.accel.white = units::vrw_m_s_sqrt_h(vrw);
        self
    }

    /// Sets the gyro white-noise density (°/h/√Hz).
    pub fn with_gyro_density_deg_h_sqrt_hz(mut self, d: f64) -> Self {
        self.gyro.white = units::gyro_density_deg_h_sqrt_hz(d);
        self
    }

    /// Sets the accelerometer white-noise density (µg/√Hz).
    pub fn with_accel_density_ug_sqrt_hz(mut self, d: f64) -> Self {
        self.accel.white = units::accel_density_ug_sqrt_hz(d);
        self
    }

    /// Sets the fixed gyro bias (rad/s).
    pub fn with_gyro_bias(mut self, b: Vector3<f64>) -> Self {
        self.gyro.bias = b;
        self
    }

    /// Sets the fixed accelerometer bias (m/s²).
    pub fn with_accel_bias(mut self, b: Vector3<f64>) -> Self {
        self.accel.bias = b;
        self
    }

    /// Gyro ARW in °/√h (from the stored density).
    pub fn arw_deg_sqrt_h(&self) -> f64 {
        units::to_arw_deg_sqrt_h(self.gyro.white)
    }

    /// Accelerometer VRW in m/s/√h (from the stored density).
    pub fn vrw_m_s_sqrt_h(&self) -> f64 {
        units::to_vrw_m_s_sqrt_h(self.accel.white)
    }

    /// Checks every parameter is finite and in range.
    pub fn validate(&self) -> Result<(), ImuError> {
        self.gyro.check("gyro")?;
        self.accel.check("accel")
    }

    /// Preset for a grade (see [`Grade`]).
    pub fn preset(grade: Grade) -> Self {
        match grade {
            Grade::Navigation => Self::navigation(),
            Grade::Tactical => Self::tactical(),
            Grade::IndustrialMems => Self::industrial_mems(),
            Grade::ConsumerMems => Self::consumer_mems(),
        }
    }

    /// Navigation grade, after the Honeywell HG9900 IMU brochure (N61-1638-000-000):
    /// values the brochure lists are marked "HG9900"; others are assumed and marked so.
    pub fn navigation() -> Self {
        ImuErrorSpec {
            name: "navigation".to_string(),
            gyro: SensorErrors {
                bias: Vector3::zeros(),
                bias_sigma: 0.003 * units::DEG_PER_H, // HG9900: gyro bias 0.003 °/h (1σ)
                white: units::arw_deg_sqrt_h(0.002),  // HG9900: ARW 0.002 °/√h
                // Assumed: in-run floor equal to the listed bias figure, T = 3600 s.
                bias_instability: Some(GaussMarkov::from_bias_instability(
                    0.003 * units::DEG_PER_H,
                    3600.0,
                )),
                random_walk: 0.0,
                scale_factor: Vector3::zeros(),
                scale_factor_sigma: 5e-6, // HG9900: gyro scale factor 5 ppm
                misalignment: Matrix3::zeros(),
                quantisation: 0.0, // not modelled (increment output, fine quanta)
            },
            accel: SensorErrors {
                bias: Vector3::zeros(),
                bias_sigma: 25.0 * units::MICRO_G, // HG9900: accel bias 25 µg
                // Assumed: VRW is not on the HG9900 brochure; 0.0025 m/s/√h (≈ 4.2 µg/√Hz)
                // is a navigation-grade level used as the project default.
                white: units::vrw_m_s_sqrt_h(0.0025),
                // Assumed: in-run floor 10 µg, T = 3600 s (not on the brochure).
                bias_instability: Some(GaussMarkov::from_bias_instability(
                    10.0 * units::MICRO_G,
                    3600.0,
                )),
                random_walk: 0.0,
                scale_factor: Vector3::zeros(),
                scale_factor_sigma: 100e-6, // HG9900: accel scale factor 100 ppm
                misalignment: Matrix3::zeros(),
                quantisation: 0.0,
            },
        }
    }

    /// Tactical grade. White noise is the project's paper-reproduction default (the paper
    /// gives no noise levels): ARW 0.05 °/√h, VRW 0.05 m/s/√h. Biases after the Honeywell
    /// HG1700 brochure (N61-1619-000-001: gyro bias 1 °/h, accel bias 1 mg; for comparison
    /// its ARW is 0.125 °/√h and VRW 0.065 ft/s/√h ≈ 0.020 m/s/√h).
    pub fn tactical() -> Self {
        ImuErrorSpec {
            name: "tactical".to_string(),
            gyro: SensorErrors {
                bias: Vector3::zeros(),
                bias_sigma: 1.0 * units::DEG_PER_H, // HG1700: gyro bias 1 °/h
                white: units::arw_deg_sqrt_h(0.05), // project default ARW 0.05 °/√h
                // Assumed: in-run floor 0.1 °/h (a tenth of the bias figure), T = 600 s.
                bias_instability: Some(GaussMarkov::from_bias_instability(
                    0.1 * units::DEG_PER_H,
                    600.0,
                )),
                random_walk: 0.0,
                scale_factor: Vector3::zeros(),
                scale_factor_sigma: 150e-6, // assumed: HG1700-class scale factor 150 ppm
                misalignment: Matrix3::zeros(),
                quantisation: 0.0,
            },
            accel: SensorErrors {
                bias: Vector3::zeros(),
                bias_sigma: 1.0 * units::MILLI_G, // HG1700: accel bias 1 mg
                white: units::vrw_m_s_sqrt_h(0.05), // project default VRW 0.05 m/s/√h
                // Assumed: in-run floor 0.1 mg, T = 600 s.
                bias_instability: Some(GaussMarkov::from_bias_instability(
                    0.1 * units::MILLI_G,
                    600.0,
                )),
                random_walk: 0.0,
                scale_factor: Vector3::zeros(),
                scale_factor_sigma: 300e-6, // assumed: HG1700-class scale factor 300 ppm
                misalignment: Matrix3::zeros(),
                quantisation: 0.0,
            },
        }
    }

    /// Industrial MEMS, after the Analog Devices ADIS16488A data sheet (typical values):
    /// gyro ARW 0.26 °/√h, in-run bias stability 5.1 °/h; accelerometer VRW 0.029 m/s/√h,
    /// in-run bias stability 0.1 mg. Correlation times are assumed.
    pub fn industrial_mems() -> Self {
        ImuErrorSpec {
            name: "industrial-mems".to_string(),
            gyro: SensorErrors {
                bias: Vector3::zeros(),
                bias_sigma: 0.2 * units::DEG, // ADIS16488A: gyro bias repeatability 0.2 °/s
                white: units::arw_deg_sqrt_h(0.26), // ADIS16488A: ARW 0.26 °/√h
                // ADIS16488A: in-run bias stability 5.1 °/h; T = 300 s assumed.
                bias_instability: Some(GaussMarkov::from_bias_instability(
                    5.1 * units::DEG_PER_H,
                    300.0,
                )),
                random_walk: 0.0,
                scale_factor: Vector3::zeros(),
                scale_factor_sigma: 0.0, // factory calibrated; residual not modelled
                misalignment: Matrix3::zeros(),
                quantisation: 0.0, // 32-bit output: quantisation negligible
            },
            accel: SensorErrors {
                bias: Vector3::zeros(),
                bias_sigma: 16.0 * units::MILLI_G, // ADIS16488A: accel bias repeatability 16 mg
                white: units::vrw_m_s_sqrt_h(0.029), // ADIS16488A: VRW 0.029 m/s/√h
                // ADIS16488A: in-run bias stability 0.1 mg; T = 300 s assumed.
                bias_instability: Some(GaussMarkov::from_bias_instability(
                    0.1 * units::MILLI_G,
                    300.0,
                )),
                random_walk: 0.0,
                scale_factor: Vector3::zeros(),
                scale_factor_sigma: 0.0,
                misalignment: Matrix3::zeros(),
                quantisation: 0.0,
            },
        }
    }

    /// Consumer MEMS, after the Bosch BMI160 data sheet (BST-BMI160-DS000): gyro output
    /// noise 0.007 °/s/√Hz, zero-rate offset ±3 °/s; accelerometer noise 180 µg/√Hz, zero-g
    /// offset ±40 mg. In-run stability and correlation times are not on the data sheet and
    /// are assumed.
    pub fn consumer_mems() -> Self {
        ImuErrorSpec {
            name: "consumer-mems".to_string(),
            gyro: SensorErrors {
                bias: Vector3::zeros(),
                bias_sigma: 3.0 * units::DEG, // BMI160: zero-rate offset ±3 °/s (as 1σ)
                white: units::gyro_density_deg_s_sqrt_hz(0.007), // BMI160: 0.007 °/s/√Hz
                // Assumed: in-run floor 20 °/h, T = 100 s.
                bias_instability: Some(GaussMarkov::from_bias_instability(
                    20.0 * units::DEG_PER_H,
                    100.0,
                )),
                random_walk: 0.0,
                scale_factor: Vector3::zeros(),
                scale_factor_sigma: 0.01, // BMI160: sensitivity tolerance ±1 %
                misalignment: Matrix3::zeros(),
                // BMI160 at ±2000 °/s: 16.4 LSB/(°/s) → step 1/16.4 °/s.
                quantisation: units::DEG / 16.4,
            },
            accel: SensorErrors {
                bias: Vector3::zeros(),
                bias_sigma: 40.0 * units::MILLI_G, // BMI160: zero-g offset ±40 mg (as 1σ)
                white: units::accel_density_ug_sqrt_hz(180.0), // BMI160: 180 µg/√Hz
                // Assumed: in-run floor 0.2 mg, T = 100 s.
                bias_instability: Some(GaussMarkov::from_bias_instability(
                    0.2 * units::MILLI_G,
                    100.0,
                )),
                random_walk: 0.0,
                scale_factor: Vector3::zeros(),
                scale_factor_sigma: 0.01, // assumed ±1 % sensitivity tolerance
                misalignment: Matrix3::zeros(),
                // BMI160 at ±2 g: 16384 LSB/g → step 1/16384 g.
                quantisation: units::G0 / 16384.0,
            },
        }
    }

    /// The Analog Devices ADIS16405 (the sensor of the project's real static log), after its
    /// data sheet: gyro ARW 2.0 °/√h, in-run bias stability 0.007 °/s, sensitivity
    /// 0.05 °/s/LSB; accelerometer VRW 0.2 m/s/√h, in-run bias stability 0.2 mg,
    /// sensitivity 3.33 mg/LSB. Correlation times are assumed (100 s).
    pub fn adis16405() -> Self {
        ImuErrorSpec {
            name: "adis16405".to_string(),
            gyro: SensorErrors {
                bias: Vector3::zeros(),
                bias_sigma: 0.0,
                white: units::arw_deg_sqrt_h(2.0), // ADIS16405: ARW 2.0 °/√h
                // ADIS16405: in-run bias stability 0.007 °/s; T = 100 s assumed.
                bias_instability: Some(GaussMarkov::from_bias_instability(
                    0.007 * units::DEG,
                    100.0,
                )),
                random_walk: 0.0,
                scale_factor: Vector3::zeros(),
                scale_factor_sigma: 0.0,
                misalignment: Matrix3::zeros(),
                quantisation: 0.05 * units::DEG, // ADIS16405: 0.05 °/s per LSB
            },
            accel: SensorErrors {
                bias: Vector3::zeros(),
                bias_sigma: 0.0,
                white: units::vrw_m_s_sqrt_h(0.2), // ADIS16405: VRW 0.2 m/s/√h
                // ADIS16405: in-run bias stability 0.2 mg; T = 100 s assumed.
                bias_instability: Some(GaussMarkov::from_bias_instability(
                    0.2 * units::MILLI_G,
                    100.0,
                )),
                random_walk: 0.0,
                scale_factor: Vector3::zeros(),
                scale_factor_sigma: 0.0,
                misalignment: Matrix3::zeros(),
                quantisation: 3.33 * units::MILLI_G, // ADIS16405: 3.33 mg per LSB
            },
        }
    }
}

/// IMU performance grades with a preset each ([`ImuErrorSpec::preset`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Grade {
    /// Navigation grade (HG9900-class).
    Navigation,
    /// Tactical grade (HG1700-class biases, project-default white noise).
    Tactical,
    /// Industrial MEMS (ADIS16488A-class).
    IndustrialMems,
    /// Consumer MEMS (BMI160-class).
    ConsumerMems,
}

impl Grade {
    /// All grades, best first.
    pub const ALL: [Grade; 4] = [
        Grade::Navigation,
        Grade::Tactical,
        Grade::IndustrialMems,
        Grade::ConsumerMems,
    ];

    /// The preset of this grade.
    pub fn spec(self) -> ImuErrorSpec {
        ImuErrorSpec::preset(self)
    }

    /// Canonical name (`navigation`, `tactical`, `industrial-mems`, `consumer-mems`).
    pub fn name(self) -> &'static str {
        match self {
            Grade::Navigation => "navigation",
            Grade::Tactical => "tactical",
            Grade::IndustrialMems => "industrial-mems",
            Grade::ConsumerMems => "consumer-mems",
        }
    }
}

impl fmt::Display for Grade {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Grade {
    type Err = ImuError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim().to_ascii_lowercase().replace('_', "-").as_str() {
            "navigation" | "nav" => Ok(Grade::Navigation),
            "tactical" | "tac" => Ok(Grade::Tactical),
            "industrial-mems" | "industrial" => Ok(Grade::IndustrialMems),
            "consumer-mems" | "consumer" => Ok(Grade::ConsumerMems),
            _ => Err(ImuError::Unit {
                text: crate::error::excerpt(s),
                quantity: "IMU grade".to_string(),
                expected: "navigation, tactical, industrial-mems, consumer-mems".to_string(),
            }),
        }
    }
}
