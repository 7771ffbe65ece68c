//! Simulated alignment scenarios and their Monte-Carlo statistics: the paper's scenario
//! (simulated by `taraz_imu::sim`) and the statistics of the reproduction.
//!
//! The paper gives no site, attitude, rate, duration or noise; the project fixes them
//! (docs/paper-reproduction.md): latitude 34.35° N, longitude 58.68° E, height 1000 m,
//! roll 1°, pitch −2°, yaw 30°, 100 Hz, 600 s, true biases b_a = [250, −200, −250] µg and
//! b_g = [2, 1.5, 2.5] °/h (the printed third gyro value 2 contradicts the paper's
//! tables), white noise of the chosen grade (default tactical: ARW 0.05 °/√h, VRW
//! 0.05 m/s/√h). Biases are constant and the noise white, as the paper's method assumes
//! (the grade presets' bias instability is not simulated).

#![warn(missing_docs)]

use nalgebra::{Matrix3, Vector3};
use taraz_earth::{Earth, Geodetic};
use taraz_imu::sim::{reference_attitude, Scenario as ImuScenario, SimIter};
use taraz_imu::units::{ARCSEC, DEG, DEG_PER_H, MICRO_G as UG};
use taraz_imu::{Grade, ImuErrorSpec};
use taraz_sins::error_model::ImuNoise;
use taraz_sins::Attitude;

use taraz_align::{AlignConfig, AlignError, AlignResult, Mode, Priors};

/// Published values of the paper's Table 2 (traditional) and Table 3 (proposed):
/// (gyro °/h, accelerometer µg), body x, y, z.
pub const PAPER_TABLE2: ([f64; 3], [f64; 3]) =
    ([1.9439, 1.5188, 2.5972], [506.7384, -220.5678, -247.6113]);
/// See [`PAPER_TABLE2`].
pub const PAPER_TABLE3: ([f64; 3], [f64; 3]) = ([2.0003, 1.4999, 2.4994], [257.0, -228.0, -242.0]);

/// Mode of a scenario run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ScenarioMode {
    /// Reference attitude = truth rotated by a random constant ν ~ N(0, σ²) per axis
    /// (drawn per run) plus a fixed `offset` (rad, NED) the filter is not told about.
    KnownAttitude {
        /// Stated 1σ accuracy of the reference, rad.
        sigma: f64,
        /// Extra, unmodelled reference error, rad (NED).
        offset: Vector3<f64>,
    },
    /// Position and zero velocity only.
    UnknownAttitude,
}

/// A static-alignment scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    /// Site.
    pub position: Geodetic,
    /// True Euler angles [roll, pitch, yaw], rad.
    pub euler: Vector3<f64>,
    /// Sample rate, Hz.
    pub rate_hz: f64,
    /// Duration, s.
    pub duration: f64,
    /// True accelerometer bias, body, m/s².
    pub accel_bias: Vector3<f64>,
    /// True gyro bias, body, rad/s.
    pub gyro_bias: Vector3<f64>,
    /// IMU white noise (isotropic).
    pub noise: ImuNoise,
    /// Grade name (for output).
    pub grade: String,
    /// Mode.
    pub mode: ScenarioMode,
    /// Filter priors.
    pub priors: Priors,
    /// Earth model.
    pub earth: Earth,
}

/// Parse a grade name (`navigation`, `tactical`, `industrial-mems`, `consumer-mems`).
pub fn grade_from_name(name: &str) -> Option<Grade> {
    Grade::ALL.into_iter().find(|g| g.name() == name)
}

/// White-noise densities of a grade preset (no bias random walk: the paper's constant
/// biases).
pub fn grade_noise(grade: Grade) -> Result<ImuNoise, AlignError> {
    let s = grade.spec();
    white_noise(s.gyro.white, s.accel.white)
}

/// Isotropic white noise: ARW (rad/√s) and VRW (m/s/√s), no bias random walk.
pub fn white_noise(arw: f64, vrw: f64) -> Result<ImuNoise, AlignError> {
    ImuNoise::isotropic(vrw, arw, 0.0, 0.0).map_err(|e| AlignError::Config(e.to_string()))
}

impl Scenario {
    /// The paper's scenario, tactical white noise, known attitude to 0.01″, 600 s.
    pub fn paper() -> Self {
        let tactical = Grade::Tactical.spec();
        Self {
            position: Geodetic::from_degrees(34.35, 58.68, 1000.0),
            euler: Vector3::new(1.0 * DEG, -2.0 * DEG, 30.0 * DEG),
            rate_hz: 100.0,
            duration: 600.0,
            accel_bias: Vector3::new(250.0, -200.0, -250.0) * UG,
            gyro_bias: Vector3::new(2.0, 1.5, 2.5) * DEG_PER_H,
            noise: ImuNoise::isotropic(tactical.accel.white, tactical.gyro.white, 0.0, 0.0)
                .unwrap_or_else(|_| unreachable!("the tactical preset's densities are valid")),
            grade: Grade::Tactical.name().to_string(),
            mode: ScenarioMode::KnownAttitude {
                sigma: 0.01 * ARCSEC,
                offset: Vector3::zeros(),
            },
            priors: Priors::default(),
            earth: Earth::default(),
        }
    }

    /// Same scenario with another grade's white noise.
    pub fn with_grade(mut self, grade: Grade) -> Result<Self, AlignError> {
        self.noise = grade_noise(grade)?;
        self.grade = grade.name().to_string();
        Ok(self)
    }

    /// True attitude.
    pub fn truth(&self) -> Attitude {
        Attitude::from_euler(self.euler[0], self.euler[1], self.euler[2])
    }

    /// True C_b^n.
    pub fn truth_c_b_n(&self) -> Matrix3<f64> {
        self.truth().c_b_n()
    }

    /// Number of samples: `duration · rate + 1` (both ends included, so the span is
    /// exactly `duration`).
    pub fn samples(&self) -> usize {
        (self.duration * self.rate_hz).round() as usize + 1
    }

    /// White-noise bounds on the bias std after T: (VRW/√T m/s², ARW/√T rad/s), largest
    /// axis.
    pub fn bounds(&self) -> (f64, f64) {
        (
            self.noise.accel_vrw().max() / self.duration.sqrt(),
            self.noise.gyro_arw().max() / self.duration.sqrt(),
        )
    }

    /// Reference attitude of run `seed` (known mode) with its stated σ: the truth rotated
    /// by a random constant ν ~ N(0, σ²) per axis plus the fixed `offset`
    /// (`taraz_imu::sim::reference_attitude`).
    pub fn reference(&self, seed: u64) -> Option<(Attitude, f64)> {
        match self.mode {
            ScenarioMode::KnownAttitude { sigma, offset } => Some((
                reference_attitude(&self.truth(), sigma, &offset, seed),
                sigma,
            )),
            ScenarioMode::UnknownAttitude => None,
        }
    }

    /// Aligner configuration of run `seed`.
    pub fn config(&self, seed: u64) -> AlignConfig {
        let mode = match self.reference(seed) {
            Some((reference, sigma)) => Mode::KnownAttitude {
                reference: reference.c_b_n(),
                sigma,
            },
            None => Mode::UnknownAttitude,
        };
        let mut cfg = AlignConfig::new(self.position, mode, self.noise);
        cfg.earth = self.earth;
        cfg.priors = self.priors;
        cfg
    }

    /// The IMU scenario of run `seed` for `taraz_imu`'s simulator: at rest, constant
    /// biases, white noise of [`Self::noise`].
    pub fn imu_scenario(&self, seed: u64) -> ImuScenario {
        let spec = ImuErrorSpec::white_noise(
            self.noise.gyro_arw().max() / taraz_imu::units::DEG_PER_SQRT_H,
            self.noise.accel_vrw().max() / taraz_imu::units::MPS_PER_SQRT_H,
        )
        .with_accel_bias(self.accel_bias)
        .with_gyro_bias(self.gyro_bias);
        let mut s = ImuScenario::new(
            self.position,
            self.truth(),
            self.samples() as f64 / self.rate_hz,
            self.rate_hz,
            spec,
            seed,
        );
        s.earth = self.earth;
        s
    }

    /// The simulated IMU stream of run `seed` (constant memory).
    pub fn stream(&self, seed: u64) -> Result<SimIter, AlignError> {
        self.imu_scenario(seed)
            .iter()
            .map_err(|e| AlignError::Config(format!("scenario: {e}")))
    }

    /// One run of both aligners.
    pub fn run(&self, seed: u64) -> Result<RunOutcome, AlignError> {
        self.run_with(seed, &self.config(seed))
    }

    /// One run of both aligners with a given configuration.
    pub fn run_with(&self, seed: u64, cfg: &AlignConfig) -> Result<RunOutcome, AlignError> {
        let (traditional, proposed) = taraz_align::align_both(self.stream(seed)?, cfg)?;
        let truth = self.truth();
        Ok(RunOutcome {
            traditional: MethodOutcome::new(traditional, &truth, &self.accel_bias, &self.gyro_bias),
            proposed: MethodOutcome::new(proposed, &truth, &self.accel_bias, &self.gyro_bias),
        })
    }
}

/// One aligner's result with its errors against the truth.
#[derive(Debug, Clone, PartialEq)]
pub struct MethodOutcome {
    /// The aligner's result.
    pub result: AlignResult,
    /// Euler errors [roll, pitch, yaw] (estimate − truth), rad.
    pub euler_error: Vector3<f64>,
    /// NEES of the observable bias components and its dimension.
    pub nees: Option<(f64, usize)>,
    /// NEES of the attitude error (components with σ < 90°) and its dimension.
    pub attitude_nees: Option<(f64, usize)>,
}

impl MethodOutcome {
    fn new(result: AlignResult, truth: &Attitude, ba: &Vector3<f64>, bg: &Vector3<f64>) -> Self {
        let euler_error = result.attitude.euler_error_against(truth);
        let nees = result.bias_nees(ba, bg);
        let attitude_nees = result.attitude.nees(truth, std::f64::consts::FRAC_PI_2);
        Self {
            result,
            euler_error,
            nees,
            attitude_nees,
        }
    }
}

/// Both aligners' outcomes of one run.
#[derive(Debug, Clone, PartialEq)]
pub struct RunOutcome {
    /// Traditional 15-state EKF.
    pub traditional: MethodOutcome,
    /// Proposed method.
    pub proposed: MethodOutcome,
}

/// Mean and std (N−1) per component.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stat3 {
    /// Mean.
    pub mean: Vector3<f64>,
    /// Sample standard deviation.
    pub std: Vector3<f64>,
}

fn stat3(v: &[Vector3<f64>]) -> Stat3 {
    let n = v.len().max(1) as f64;
    let mean = v.iter().fold(Vector3::zeros(), |a, b| a + b) / n;
    let var = v.iter().fold(Vector3::zeros(), |a, b| {
        a + (b - mean).component_mul(&(b - mean))
    }) / (n - 1.0).max(1.0);
    Stat3 {
        mean,
        std: var.map(f64::sqrt),
    }
}

/// Monte-Carlo statistics of one method (SI units).
#[derive(Debug, Clone, PartialEq)]
pub struct MethodStats {
    /// Accelerometer-bias estimates, m/s².
    pub accel_bias: Stat3,
    /// Gyro-bias estimates, rad/s.
    pub gyro_bias: Stat3,
    /// Mean of the reported 1σ, [b_a (m/s²); b_g (rad/s)].
    pub mean_sigma: [f64; 6],
    /// Euler errors [roll, pitch, yaw], rad.
    pub euler_error: Stat3,
    /// Mean NEES over runs (observable components).
    pub nees_mean: f64,
    /// Mean NEES dimension.
    pub nees_dim: f64,
    /// 95 % band of the mean NEES for this number of runs.
    pub nees_band: (f64, f64),
    /// Fraction of runs flagging each bias component unobservable.
    pub unobservable_fraction: [f64; 6],
}

/// Statistics over runs for one method.
pub fn method_stats(outcomes: &[&MethodOutcome]) -> MethodStats {
    let ba: Vec<_> = outcomes.iter().map(|o| o.result.accel_bias).collect();
    let bg: Vec<_> = outcomes.iter().map(|o| o.result.gyro_bias).collect();
    let ee: Vec<_> = outcomes.iter().map(|o| o.euler_error).collect();
    let n = outcomes.len().max(1) as f64;
    let mut mean_sigma = [0.0; 6];
    let mut unobs = [0.0; 6];
    for o in outcomes {
        let s = o.result.bias_sigma();
        for i in 0..6 {
            mean_sigma[i] += s[i] / n;
            if !o.result.observability[i].observable {
                unobs[i] += 1.0 / n;
            }
        }
    }
    let nees: Vec<(f64, usize)> = outcomes.iter().filter_map(|o| o.nees).collect();
    let runs = nees.len();
    let (nees_mean, nees_dim, nees_band) = if runs == 0 {
        (f64::NAN, 0.0, (f64::NAN, f64::NAN))
    } else {
        let m = nees.iter().map(|x| x.0).sum::<f64>() / runs as f64;
        let dof: usize = nees.iter().map(|x| x.1).sum();
        let lo = taraz_filter::chi2_quantile(0.025, dof as f64).unwrap_or(f64::NAN) / runs as f64;
        let hi = taraz_filter::chi2_quantile(0.975, dof as f64).unwrap_or(f64::NAN) / runs as f64;
        (m, dof as f64 / runs as f64, (lo, hi))
    };
    MethodStats {
        accel_bias: stat3(&ba),
        gyro_bias: stat3(&bg),
        mean_sigma,
        euler_error: stat3(&ee),
        nees_mean,
        nees_dim,
        nees_band,
        unobservable_fraction: unobs,
    }
}
