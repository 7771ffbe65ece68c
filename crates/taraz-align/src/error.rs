//! Typed errors of the aligners.

use thiserror::Error;

/// Everything that can go wrong when aligning.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum AlignError {
    /// The input is shorter than the configured minimum.
    #[error(
        "input too short: {samples} samples over {duration:.3} s (need at least {min_duration} s)"
    )]
    TooShort {
        /// Number of samples received.
        samples: usize,
        /// Time span covered, s.
        duration: f64,
        /// Configured minimum, s.
        min_duration: f64,
    },
    /// A NaN or infinite value (in a sample, at `index`, or in the configuration).
    #[error("non-finite value{}", match .index { Some(i) => format!(" in sample {i}"), None => String::new() })]
    NonFinite {
        /// Sample index, if the value is in the input.
        index: Option<usize>,
    },
    /// Timestamps not strictly increasing.
    #[error("timestamps not strictly increasing at sample {index}")]
    NonMonotonicTime {
        /// Sample index.
        index: usize,
    },
    /// The static detector found motion in the input.
    #[error(
        "input is not static: motion detected between t = {start:.3} s and t = {end:.3} s \
         (a swaying or vibrating base needs the inertial method: --method inertial)"
    )]
    Moving {
        /// Start of the first moving interval, s.
        start: f64,
        /// End of the first moving interval, s.
        end: f64,
    },
    /// Invalid configuration (message says which field).
    #[error("invalid configuration: {0}")]
    Config(String),
    /// A matrix or quaternion that should be a rotation is not one.
    #[error("not a rotation: {0}")]
    Attitude(#[from] taraz_sins::AttitudeError),
    /// The input log could not be checked (static detector, validation).
    #[error("{0}")]
    Imu(String),
    /// The data cannot be aligned (e.g. no gravity, polar latitude).
    #[error("degenerate input: {0}")]
    Degenerate(String),
    /// The log moves throughout: no quiet span to align on (what the gyros showed).
    #[error("the log moves throughout: {what}; a static alignment needs a quiet span — a swaying or turning base needs the inertial method: --method inertial")]
    MovingThroughout {
        /// What was seen (rate amplitude, dominant period, quiet time).
        what: String,
    },
    /// A sanity check found the data meaningless as given (units, axes, latitude,
    /// attitude): a stable code and a sentence naming the fix.
    #[error("{message} [{code}]")]
    Implausible {
        /// Stable identifier, e.g. `time-units`.
        code: &'static str,
        /// What was seen and what to do.
        message: String,
    },
}
