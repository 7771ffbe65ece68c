//! taraz-calib: multi-position IMU calibration without a turntable, after Tedaldi, Pretto,
//! Menegatti, "A robust and easy to implement method for IMU calibration without external
//! equipments", ICRA 2014.
//!
//! The IMU is put down by hand in N orientations (static poses) and turned between them.
//! A static detector ([`taraz_imu::detect::detect_static`]) finds the static intervals;
//! the accelerometer is fitted so that the calibrated specific force has the magnitude of
//! local gravity in every interval, then the gyro so that integrating its calibrated rates
//! between two consecutive intervals turns the gravity direction of the first into that of
//! the second.
//!
//! Models (SI inside; raw counts are accepted with a nominal sensitivity, see
//! [`InputUnits`]):
//! - accelerometer a = T K (f̃ − b): T upper unit-triangular (3 misalignments), K diagonal
//!   (3 scales), b (3 biases);
//! - gyro ω = T_g K_g (ω̃ − b_g): T_g unit-diagonal (6 misalignments), K_g diagonal
//!   (3 scales), b_g the mean of the initial static interval (less the Earth rate when the
//!   latitude is known: [`CalibOptions::latitude`]).
//!
//! The sign of b follows taraz's sensor model measured = true + bias + noise (Tedaldi et
//! al. write a = T K (s + b), i.e. their b is −b). See [`TriadCalibration`] for the relation
//! to [`taraz_imu::SensorErrors`] and `docs/calibration.md` for the derivation and a worked
//! example.
//!
//! - [`calibrate`]: detection, threshold scan, both fits, uncertainties;
//! - [`apply`] / [`apply_log`]: use a [`Calibration`] on samples;
//! - [`Calibration::write`] / [`Calibration::read`]: the JSON calibration file.

#![warn(missing_docs)]

mod fit;
mod model;
mod nlls;

pub use fit::{calibrate, CalibOptions, CalibrationReport, ScanEntry, ACCEL_PARAMS, GYRO_PARAMS};
pub use model::{apply, apply_log, Calibration, InputUnits, TriadCalibration, FILE_VERSION};

use std::fmt;

use taraz_imu::ImuError;

/// Which triad an error is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Sensor {
    /// The accelerometer triad.
    Accelerometer,
    /// The gyro triad.
    Gyro,
}

impl fmt::Display for Sensor {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Sensor::Accelerometer => "accelerometer",
            Sensor::Gyro => "gyro",
        })
    }
}

/// Errors of the calibration.
#[derive(Debug, thiserror::Error)]
pub enum CalibError {
    /// From reading or detecting on the log.
    #[error(transparent)]
    Imu(#[from] ImuError),
    /// An option is out of range.
    #[error("option {name} = {value} is invalid: expected {expected}")]
    InvalidOption {
        /// Option name.
        name: String,
        /// Value given.
        value: f64,
        /// What is expected (and how to fix it).
        expected: String,
    },
    /// The initial static interval is not static (or the log does not start with it).
    #[error(
        "the initial static interval [{start} s, {end} s) (init_static = {init_static} s) is \
         not quiet: the first static interval found is {found}; start the log with the IMU at \
         rest for init_static seconds, or lower init_static"
    )]
    InitialNotStatic {
        /// Start of the requested interval (s).
        start: f64,
        /// End of the requested interval (s).
        end: f64,
        /// The option.
        init_static: f64,
        /// What the detector found instead.
        found: String,
    },
    /// The poses do not determine every parameter.
    #[error(
        "{sensor} calibration is degenerate: {n_intervals} static intervals determine rank \
         {rank} of {needed} parameters; undetermined: {}; {hint}",
        undetermined.join(", ")
    )]
    Degenerate {
        /// Which triad.
        sensor: Sensor,
        /// Names of the undetermined parameters.
        undetermined: Vec<String>,
        /// Numerical rank of the design (see the crate docs for the tolerance).
        rank: usize,
        /// Number of parameters.
        needed: usize,
        /// Static intervals found.
        n_intervals: usize,
        /// How to fix it.
        hint: String,
    },
    /// The nonlinear least squares did not converge.
    #[error("{sensor} fit did not converge ({reason}); check the static intervals and the nominal scale")]
    NoConvergence {
        /// Which triad.
        sensor: Sensor,
        /// The solver's reason.
        reason: String,
    },
    /// Reading or writing a calibration file.
    #[error("{what}: {reason}")]
    File {
        /// File or field.
        what: String,
        /// What went wrong.
        reason: String,
    },
}
