//! The calibration models, applying them, and the calibration file.

use std::path::Path;

use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};
use taraz_imu::{ImuLog, ImuSample};

use crate::CalibError;

/// Calibration of one triad: calibrated = T K (raw − b).
///
/// - `misalignment` T: unit diagonal. Accelerometer: upper triangular (3 angles, the body
///   frame is tied to the accelerometer axes: z along the accelerometer z axis, y in the
///   plane of the accelerometer y and z axes). Gyro: full (6 angles, gyro axes relative to
///   that body frame).
/// - `scale` K (diagonal): calibrated units per raw unit, ≈ 1 for SI input, the fitted
///   SI-per-count sensitivity for raw counts.
/// - `bias` b: in raw units (m/s² or rad/s for SI input, counts for counts).
///
/// Relation to taraz's sensor model measured = (I + diag s)(I + Γ) true + b_spec + n
/// ([`taraz_imu::SensorErrors`]): T K = ((I + diag s)(I + Γ))⁻¹ and b = b_spec, so to first
/// order K_i = 1/(1 + s_i) ≈ 1 − s_i and T ≈ I − Γ. (Tedaldi et al. write a = T K (s + b):
/// their b is −b here.)
#[derive(Debug, Clone, PartialEq)]
pub struct TriadCalibration {
    /// T (unit diagonal).
    pub misalignment: Matrix3<f64>,
    /// Diagonal of K.
    pub scale: Vector3<f64>,
    /// b (raw units).
    pub bias: Vector3<f64>,
    /// 1σ of every entry of T (0 where the entry is fixed).
    pub misalignment_sigma: Matrix3<f64>,
    /// 1σ of K.
    pub scale_sigma: Vector3<f64>,
    /// 1σ of b.
    pub bias_sigma: Vector3<f64>,
    /// Names of the fitted parameters, in the order of `correlation`.
    pub parameters: Vec<String>,
    /// Correlation matrix of the fitted parameters (row-major, `parameters.len()`²).
    pub correlation: Vec<Vec<f64>>,
    /// RMS fit residual after calibration (accelerometer: ‖a‖ − g in m/s²; gyro: angle
    /// between the predicted and the measured gravity direction in rad).
    pub residual_rms: f64,
    /// The same residual with the nominal model (T = I, K = nominal, b = 0).
    pub residual_rms_before: f64,
}

impl TriadCalibration {
    /// The nominal model: T = I, K = `scale`·(1,1,1), b = 0, no uncertainty information.
    pub fn nominal(scale: f64) -> Self {
        TriadCalibration {
            misalignment: Matrix3::identity(),
            scale: Vector3::repeat(scale),
            bias: Vector3::zeros(),
            misalignment_sigma: Matrix3::zeros(),
            scale_sigma: Vector3::zeros(),
            bias_sigma: Vector3::zeros(),
            parameters: Vec::new(),
            correlation: Vec::new(),
            residual_rms: f64::NAN,
            residual_rms_before: f64::NAN,
        }
    }

    /// The calibration that exactly inverts a taraz sensor-error model (SI input):
    /// T K = ((I + diag s)(I + Γ))⁻¹ split as K_j = C_jj, T = C K⁻¹ (unit diagonal), b = the
    /// fixed bias. For an accelerometer T is upper triangular only when Γ is. `None` when
    /// (I + diag s)(I + Γ) is singular. Turn-on draws (σ's) are not included.
    pub fn from_errors(e: &taraz_imu::SensorErrors) -> Option<Self> {
        let m = Matrix3::from_diagonal(&(Vector3::repeat(1.0) + e.scale_factor))
            * (Matrix3::identity() + e.misalignment);
        let c = m.try_inverse()?;
        let k = c.diagonal();
        if k.iter().any(|v| *v == 0.0) {
            return None;
        }
        let mut out = Self::nominal(1.0);
        out.misalignment = c * Matrix3::from_diagonal(&k.map(|v| 1.0 / v));
        out.scale = k;
        out.bias = e.bias;
        Some(out)
    }

    /// T K (raw − b).
    pub fn apply(&self, raw: &Vector3<f64>) -> Vector3<f64> {
        self.misalignment * (raw - self.bias).component_mul(&self.scale)
    }
}

/// Units of the raw input.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum InputUnits {
    /// SI: m/s² and rad/s (nominal scale 1).
    Si,
    /// Unit-free counts with nominal sensitivities (SI per count) used as the starting
    /// point of the fit.
    Counts {
        /// Nominal accelerometer sensitivity (m/s² per count).
        accel_per_count: f64,
        /// Nominal gyro sensitivity (rad/s per count).
        gyro_per_count: f64,
    },
}

impl InputUnits {
    /// Nominal (accelerometer, gyro) sensitivities.
    pub fn nominal(&self) -> (f64, f64) {
        match *self {
            InputUnits::Si => (1.0, 1.0),
            InputUnits::Counts {
                accel_per_count,
                gyro_per_count,
            } => (accel_per_count, gyro_per_count),
        }
    }
}

/// A full IMU calibration: what [`apply`] uses and what the calibration file holds.
#[derive(Debug, Clone, PartialEq)]
pub struct Calibration {
    /// Accelerometer triad (3 misalignments, 3 scales, 3 biases).
    pub accel: TriadCalibration,
    /// Gyro triad (6 misalignments, 3 scales; bias from the initial static interval).
    pub gyro: TriadCalibration,
    /// Units of the raw input the calibration applies to.
    pub units: InputUnits,
    /// Local gravity the accelerometer was fitted to (m/s²).
    pub gravity: f64,
    /// Static intervals used, `[start, end)` in s.
    pub static_intervals: Vec<[f64; 2]>,
}

/// Calibrates one sample: accel = T K (f̃ − b), gyro = T_g K_g (ω̃ − b_g); time unchanged.
pub fn apply(cal: &Calibration, s: &ImuSample) -> ImuSample {
    ImuSample {
        t: s.t,
        gyro: cal.gyro.apply(&s.gyro),
        accel: cal.accel.apply(&s.accel),
    }
}

/// Calibrates every sample of a log (same interval; a note records it).
pub fn apply_log(cal: &Calibration, log: &ImuLog) -> ImuLog {
    let mut out = ImuLog {
        samples: log.samples.iter().map(|s| apply(cal, s)).collect(),
        dt: log.dt,
        meta: log.meta.clone(),
    };
    out.meta
        .notes
        .push("multi-position calibration applied (taraz-calib)".to_string());
    out
}

// ---- file format -------------------------------------------------------------------

/// Current calibration-file format version.
pub const FILE_VERSION: u32 = 1;

#[derive(Debug, Clone, Serialize, Deserialize)]
struct TriadFile {
    misalignment: [[f64; 3]; 3],
    misalignment_sigma: [[f64; 3]; 3],
    scale: [f64; 3],
    scale_sigma: [f64; 3],
    bias: [f64; 3],
    bias_sigma: [f64; 3],
    #[serde(default)]
    parameters: Vec<String>,
    #[serde(default)]
    correlation: Vec<Vec<f64>>,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
struct AccelFile {
    #[serde(flatten)]
    triad: TriadFile,
    #[serde(default)]
    residual_rms_m_s2: Option<f64>,
    #[serde(default)]
    residual_rms_m_s2_before: Option<f64>,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
struct GyroFile {
    #[serde(flatten)]
    triad: TriadFile,
    #[serde(default)]
    residual_rms_deg: Option<f64>,
    #[serde(default)]
    residual_rms_deg_before: Option<f64>,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
struct CalibrationFile {
    format: String,
    version: u32,
    /// "si" or "counts".
    units: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    accel_per_count: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    gyro_per_count: Option<f64>,
    gravity_m_s2: f64,
    accel: AccelFile,
    gyro: GyroFile,
    #[serde(default)]
    static_intervals: Vec<[f64; 2]>,
}

const FORMAT: &str = "taraz-calibration";

fn rows(m: &Matrix3<f64>) -> [[f64; 3]; 3] {
    [0, 1, 2].map(|i| [m[(i, 0)], m[(i, 1)], m[(i, 2)]])
}

fn from_rows(r: &[[f64; 3]; 3]) -> Matrix3<f64> {
    Matrix3::from_fn(|i, j| r[i][j])
}

fn nan_to_none(v: f64) -> Option<f64> {
    v.is_finite().then_some(v)
}

impl TriadFile {
    fn from(t: &TriadCalibration) -> Self {
        TriadFile {
            misalignment: rows(&t.misalignment),
            misalignment_sigma: rows(&t.misalignment_sigma),
            scale: t.scale.into(),
            scale_sigma: t.scale_sigma.into(),
            bias: t.bias.into(),
            bias_sigma: t.bias_sigma.into(),
            parameters: t.parameters.clone(),
            correlation: t.correlation.clone(),
        }
    }

    fn to(&self, rms: Option<f64>, before: Option<f64>) -> TriadCalibration {
        TriadCalibration {
            misalignment: from_rows(&self.misalignment),
            scale: self.scale.into(),
            bias: self.bias.into(),
            misalignment_sigma: from_rows(&self.misalignment_sigma),
            scale_sigma: self.scale_sigma.into(),
            bias_sigma: self.bias_sigma.into(),
            parameters: self.parameters.clone(),
            correlation: self.correlation.clone(),
            residual_rms: rms.unwrap_or(f64::NAN),
            residual_rms_before: before.unwrap_or(f64::NAN),
        }
    }
}

impl Calibration {
    /// The calibration as a JSON value (the calibration file and `taraz calibrate --json`):
    /// `accel.{misalignment, scale, bias}` and `gyro.{...}` with `_sigma` twins (T as
    /// rows), `accel.residual_rms_m_s2`, `gyro.residual_rms_deg` and their `_before` twins,
    /// `static_intervals` as `[[start_s, end_s], …]`.
    pub fn to_json(&self) -> serde_json::Value {
        let (accel_per_count, gyro_per_count, units) = match self.units {
            InputUnits::Si => (None, None, "si"),
            InputUnits::Counts {
                accel_per_count,
                gyro_per_count,
            } => (Some(accel_per_count), Some(gyro_per_count), "counts"),
        };
        let file = CalibrationFile {
            format: FORMAT.to_string(),
            version: FILE_VERSION,
            units: units.to_string(),
            accel_per_count,
            gyro_per_count,
            gravity_m_s2: self.gravity,
            accel: AccelFile {
                triad: TriadFile::from(&self.accel),
                residual_rms_m_s2: nan_to_none(self.accel.residual_rms),
                residual_rms_m_s2_before: nan_to_none(self.accel.residual_rms_before),
            },
            gyro: GyroFile {
                triad: TriadFile::from(&self.gyro),
                residual_rms_deg: nan_to_none(self.gyro.residual_rms.to_degrees()),
                residual_rms_deg_before: nan_to_none(self.gyro.residual_rms_before.to_degrees()),
            },
            static_intervals: self.static_intervals.clone(),
        };
        // Plain structs of numbers and strings always serialise.
        serde_json::to_value(file).unwrap_or(serde_json::Value::Null)
    }

    /// Reads a calibration from its JSON text. Errors name the field that is missing or
    /// wrong, or a non-finite / zero parameter.
    pub fn from_json_str(text: &str) -> Result<Self, CalibError> {
        let f: CalibrationFile = serde_json::from_str(text).map_err(|e| CalibError::File {
            what: "calibration JSON".to_string(),
            reason: e.to_string(),
        })?;
        if f.format != FORMAT || f.version != FILE_VERSION {
            return Err(CalibError::File {
                what: "calibration JSON".to_string(),
                reason: format!(
                    "format {:?} version {} is not {FORMAT:?} version {FILE_VERSION}",
                    f.format, f.version
                ),
            });
        }
        let units = match (f.units.as_str(), f.accel_per_count, f.gyro_per_count) {
            ("si", _, _) => InputUnits::Si,
            ("counts", Some(a), Some(g)) => InputUnits::Counts {
                accel_per_count: a,
                gyro_per_count: g,
            },
            (u, _, _) => {
                return Err(CalibError::File {
                    what: "calibration JSON field `units`".to_string(),
                    reason: format!(
                    "{u:?}: expected \"si\", or \"counts\" with accel_per_count and gyro_per_count"
                ),
                })
            }
        };
        let cal = Calibration {
            accel: f
                .accel
                .triad
                .to(f.accel.residual_rms_m_s2, f.accel.residual_rms_m_s2_before),
            gyro: f.gyro.triad.to(
                f.gyro.residual_rms_deg.map(f64::to_radians),
                f.gyro.residual_rms_deg_before.map(f64::to_radians),
            ),
            units,
            gravity: f.gravity_m_s2,
            static_intervals: f.static_intervals,
        };
        for (name, t) in [("accel", &cal.accel), ("gyro", &cal.gyro)] {
            let finite = t
                .misalignment
                .iter()
                .chain(t.scale.iter())
                .chain(t.bias.iter());
            if finite.clone().any(|v| !v.is_finite()) || t.scale.iter().any(|v| *v == 0.0) {
                return Err(CalibError::File {
                    what: format!("calibration JSON field `{name}`"),
                    reason: "misalignment, scale and bias must be finite and scale non-zero"
                        .to_string(),
                });
            }
        }
        Ok(cal)
    }

    /// Writes the calibration file (pretty JSON).
    pub fn write(&self, path: &Path) -> Result<(), CalibError> {
        let text = serde_json::to_string_pretty(&self.to_json()).map_err(|e| CalibError::File {
            what: path.display().to_string(),
            reason: e.to_string(),
        })?;
        std::fs::write(path, text + "\n").map_err(|e| CalibError::File {
            what: path.display().to_string(),
            reason: e.to_string(),
        })
    }

    /// Reads a calibration file written by [`Calibration::write`].
    pub fn read(path: &Path) -> Result<Self, CalibError> {
        let text = std::fs::read_to_string(path).map_err(|e| CalibError::File {
            what: path.display().to_string(),
            reason: e.to_string(),
        })?;
        Self::from_json_str(&text).map_err(|e| match e {
            CalibError::File { reason, .. } => CalibError::File {
                what: path.display().to_string(),
                reason,
            },
            other => other,
        })
    }
}
