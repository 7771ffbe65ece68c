//! taraz-imu: IMU samples, error models, simulation, file I/O, validation, static
//! detection and Allan deviation.
//!
//! Conventions (project-wide): SI units inside (rad, m, s); body frame FRD, navigation
//! frame NED; sensor model measured = true + bias + noise (f̃ = f + b_a + n_a,
//! ω̃ = ω + b_g + n_g). Samples are in rate form ([`ImuSample`]: ω_ib^b in rad/s, f^b in
//! m/s²) with a lossless increment form ([`ImuIncrement`]).
//!
//! - [`spec`]: error specification ([`ImuErrorSpec`]) and grade presets ([`Grade`]);
//! - [`sim`]: seeded, portable static / quasi-static simulator (batch and streaming);
//! - [`io`]: CSV and KF-GINS text readers (streaming) and writers, units, axis maps;
//! - [`validate`]: timing and at-rest plausibility checks;
//! - [`detect`]: static (quiet-interval) detector;
//! - [`allan`]: overlapping Allan deviation and noise-parameter extraction;
//! - [`streaming`]: one-pass block statistics of a sample stream (bounded memory).

pub mod allan;
pub mod axes;
pub mod detect;
pub mod error;
pub mod io;
pub mod sample;
#[cfg(feature = "sim")]
pub mod sim;
pub mod spec;
pub mod streaming;
pub mod validate;

pub use axes::AxisMap;
pub use error::{ImuError, Loc};
pub use sample::{DataForm, ImuIncrement, ImuLog, ImuMeta, ImuSample};
pub use spec::{units, GaussMarkov, Grade, ImuErrorSpec, SensorErrors};
pub use validate::{StaticChecks, TimingRules};
