//! Validating pass-through of the input stream: finite values, strictly increasing time.

use nalgebra::Vector3;
use taraz_imu::ImuSample;

use crate::error::AlignError;

/// Counts and validates samples; every aligner reads through one.
#[derive(Debug, Clone, Default)]
pub(crate) struct Checker {
    /// Samples accepted so far.
    pub index: usize,
    t0: f64,
    last_t: f64,
}

impl Checker {
    /// Validate one sample; returns (dt since the previous sample (0 for the first), ω, f).
    #[inline]
    pub fn check(
        &mut self,
        s: &ImuSample,
    ) -> Result<(f64, Vector3<f64>, Vector3<f64>), AlignError> {
        let i = self.index;
        if !s.is_finite() {
            return Err(AlignError::NonFinite { index: Some(i) });
        }
        let dt = if i == 0 {
            self.t0 = s.t;
            0.0
        } else {
            let dt = s.t - self.last_t;
            if dt <= 0.0 {
                return Err(AlignError::NonMonotonicTime { index: i });
            }
            dt
        };
        self.last_t = s.t;
        self.index += 1;
        Ok((dt, s.gyro, s.accel))
    }

    /// Duration covered so far, s.
    pub fn duration(&self) -> f64 {
        if self.index == 0 {
            0.0
        } else {
            self.last_t - self.t0
        }
    }

    /// At least two samples over `min_duration` seconds.
    pub fn require(&self, min_duration: f64) -> Result<(), AlignError> {
        if self.index < 2 || self.duration() < min_duration {
            return Err(AlignError::TooShort {
                samples: self.index,
                duration: self.duration(),
                min_duration,
            });
        }
        Ok(())
    }
}
