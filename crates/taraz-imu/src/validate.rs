//! Validation rules: timing, finiteness, rate consistency and at-rest plausibility.

use crate::error::{ImuError, Loc};
use crate::sample::{DataForm, ImuLog, ImuSample};
use crate::spec::units::G0;

/// Timing rules applied while reading and by [`validate_log`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimingRules {
    /// Largest allowed interval as a multiple of the nominal one (default 1.5).
    pub max_gap_factor: f64,
    /// Smallest allowed interval as a multiple of the nominal one (default 0.5); shorter
    /// intervals mean the sample rate is inconsistent with the nominal rate.
    pub min_interval_factor: f64,
    /// Accept gaps longer than `max_gap_factor` × nominal (default false).
    pub allow_gaps: bool,
    /// Largest relative difference between the mean interval and the nominal interval
    /// accepted by [`validate_log`] (default 0.01 = 1 %); ignored when gaps are allowed.
    pub rate_tolerance: f64,
}

impl Default for TimingRules {
    fn default() -> Self {
        TimingRules {
            max_gap_factor: 1.5,
            min_interval_factor: 0.5,
            allow_gaps: false,
            rate_tolerance: 0.01,
        }
    }
}

impl TimingRules {
    /// Checks one interval from `t_prev` to `t` against the nominal interval `nominal` (s).
    pub fn check_interval(
        &self,
        loc: Loc,
        t_prev: f64,
        t: f64,
        nominal: f64,
    ) -> Result<(), ImuError> {
        if t < t_prev {
            return Err(ImuError::OutOfOrder { loc, t_prev, t });
        }
        // Equal, or NaN.
        if t.partial_cmp(&t_prev) != Some(std::cmp::Ordering::Greater) {
            return Err(ImuError::TimeNotIncreasing { loc, t_prev, t });
        }
        let dt = t - t_prev;
        let max = self.max_gap_factor * nominal;
        if dt > max && !self.allow_gaps {
            return Err(ImuError::Gap {
                loc,
                t_prev,
                dt,
                max,
                nominal,
            });
        }
        if dt < self.min_interval_factor * nominal {
            return Err(ImuError::RateInconsistent {
                loc,
                dt,
                nominal,
                expected: format!(
                    "an interval of at least {} s ({} x nominal)",
                    self.min_interval_factor * nominal,
                    self.min_interval_factor
                ),
            });
        }
        Ok(())
    }
}

/// A gap followed by a step back in time is two rows swapped, not a gap: turns `e` (from
/// the interval ending at time `t`) into [`ImuError::OutOfOrder`] at the next row when its
/// time `next` is earlier than `t`.
pub(crate) fn swapped_after_gap(e: ImuError, t: f64, next: Option<(Loc, f64)>) -> ImuError {
    match (&e, next) {
        (ImuError::Gap { .. }, Some((loc, t_next))) if t_next < t => ImuError::OutOfOrder {
            loc,
            t_prev: t,
            t: t_next,
        },
        _ => e,
    }
}

/// Checks that every field of a sample is finite.
pub fn check_finite(loc: Loc, s: &ImuSample) -> Result<(), ImuError> {
    let names = ["t", "gx", "gy", "gz", "ax", "ay", "az"];
    let vals = [
        s.t, s.gyro[0], s.gyro[1], s.gyro[2], s.accel[0], s.accel[1], s.accel[2],
    ];
    for (n, v) in names.iter().zip(vals) {
        if !v.is_finite() {
            return Err(ImuError::NonFinite {
                loc,
                column: n.to_string(),
                value: v,
            });
        }
    }
    Ok(())
}

/// Validates an in-memory log: not empty, all values finite, time strictly increasing,
/// intervals within the rules, and mean interval within `rate_tolerance` of `log.dt`.
/// Errors name the 0-based sample index.
pub fn validate_log(log: &ImuLog, rules: &TimingRules) -> Result<(), ImuError> {
    if log.samples.is_empty() {
        return Err(ImuError::Empty {
            loc: Loc::Sample(0),
            expected: "at least one sample".to_string(),
        });
    }
    if !(log.dt.is_finite() && log.dt > 0.0) {
        return Err(ImuError::param("dt", log.dt, "a finite interval > 0 s"));
    }
    let mut prev: Option<f64> = None;
    for (i, s) in log.samples.iter().enumerate() {
        check_finite(Loc::Sample(i), s)?;
        if let Some(tp) = prev {
            rules
                .check_interval(Loc::Sample(i), tp, s.t, log.dt)
                .map_err(|e| {
                    swapped_after_gap(
                        e,
                        s.t,
                        log.samples.get(i + 1).map(|n| (Loc::Sample(i + 1), n.t)),
                    )
                })?;
        }
        prev = Some(s.t);
    }
    let n = log.samples.len();
    if n >= 3 && !rules.allow_gaps {
        let mean_dt = (log.samples[n - 1].t - log.samples[0].t) / (n - 1) as f64;
        if ((mean_dt - log.dt) / log.dt).abs() > rules.rate_tolerance {
            return Err(ImuError::RateInconsistent {
                loc: Loc::Sample(n - 1),
                dt: mean_dt,
                nominal: log.dt,
                expected: format!(
                    "a mean interval within {} % of nominal",
                    100.0 * rules.rate_tolerance
                ),
            });
        }
    }
    Ok(())
}

/// Plausibility checks for a log that is supposed to be recorded at rest.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StaticChecks {
    /// Expected gravity magnitude (m/s²); default 9.80665.
    pub gravity: f64,
    /// Allowed relative difference of |mean f| from `gravity` (default 0.05 = 5 %: covers
    /// latitude and height, 9.78..9.83, and MEMS scale-factor errors of a few per cent).
    pub gravity_tolerance: f64,
    /// Largest plausible |mean ω| at rest (rad/s); default 0.5 rad/s ≈ 29 °/s, beyond any
    /// MEMS zero-rate offset in the presets (BMI160 ±3 °/s, MPU-6050 ±20 °/s), while
    /// deg/h or a 30 °/s bias read as rad/s exceeds it.
    pub max_gyro: f64,
}

impl Default for StaticChecks {
    fn default() -> Self {
        StaticChecks {
            gravity: G0,
            gravity_tolerance: 0.05,
            max_gyro: 0.5,
        }
    }
}

fn gravity_hint(mean_f: f64, g: f64, dt: f64, form: DataForm) -> String {
    let near = |x: f64, target: f64, rel: f64| (x - target).abs() <= rel * target;
    let rate_hz = crate::error::Sig(1.0 / dt);
    // Increment columns read as rates give |f| = g / dt; rate columns read as increments
    // give g dt. Checked first when the form read makes them possible, because at 100 Hz
    // g / dt = 981 is also near 1000 (mg).
    let rates_in_increment_columns = format!(
        "the increment columns hold rates (|mean f| is g / dt at {rate_hz} Hz): name them as rate columns (gx,gy,gz,ax,ay,az) in the header or with --columns"
    );
    let increments_in_rate_columns = format!(
        "the rate columns hold increments (|mean f| is g dt at {rate_hz} Hz): read them as increments (--increments, ReadOptions::form)"
    );
    if form == DataForm::Increment && near(mean_f, g / dt, 0.1) {
        rates_in_increment_columns
    } else if form == DataForm::Rate && near(mean_f, g * dt, 0.1) {
        increments_in_rate_columns
    } else if near(mean_f, 1.0, 0.1) {
        "the accelerometer is probably in g: read it with accel unit 'g' (--accel-units g)"
            .to_string()
    } else if near(mean_f, 1000.0, 0.1) {
        "the accelerometer is probably in mg: convert it to m/s^2 (multiply by 0.00980665) or g (divide by 1000)".to_string()
    } else if near(mean_f, g * G0, 0.1) {
        "the accelerometer is probably in m/s^2 but was read as g: read it with accel unit 'm/s2' (--accel-units m/s2)".to_string()
    } else if near(mean_f, g * dt, 0.3) {
        increments_in_rate_columns
    } else if near(mean_f, g / dt, 0.3) {
        rates_in_increment_columns
    } else if mean_f < 0.1 * g {
        "the accelerometer output is near zero: wrong columns, or increments at a high rate read as rates".to_string()
    } else {
        "the IMU is not at rest, the columns are wrong, or the scale factor is badly off"
            .to_string()
    }
}

/// Checks that a log is plausible for a sensor at rest: |mean f| near gravity and
/// |mean ω| below `max_gyro`. The error message suggests the likely cause (g vs m/s²,
/// increments read as rates, deg/s read as rad/s, ...).
pub fn check_static(log: &ImuLog, checks: &StaticChecks) -> Result<(), ImuError> {
    let n = log.samples.len();
    let (Some(f), Some(w)) = (log.mean_accel(), log.mean_gyro()) else {
        return Err(ImuError::Empty {
            loc: Loc::Sample(0),
            expected: "at least one sample".to_string(),
        });
    };
    let t_span = [log.samples[0].t, log.samples[n - 1].t];
    check_means(f, w, n, t_span, log.dt, log.meta.form, checks)
}

/// [`check_static`] from a one-pass [`crate::streaming::StreamSummary`] of the log
/// (interval `dt` s, data form `form`): the whole-stream means decide, so the result is
/// the in-memory one (to the rounding of the running mean).
pub fn check_static_summary(
    summary: &crate::streaming::StreamSummary,
    dt: f64,
    form: crate::sample::DataForm,
    checks: &StaticChecks,
) -> Result<(), ImuError> {
    let Some(total) = summary.total() else {
        return Err(ImuError::Empty {
            loc: Loc::Sample(0),
            expected: "at least one sample".to_string(),
        });
    };
    check_means(
        total.mean_accel,
        total.mean_gyro,
        total.n,
        total.t,
        dt,
        form,
        checks,
    )
}

fn check_means(
    f: nalgebra::Vector3<f64>,
    w: nalgebra::Vector3<f64>,
    n: usize,
    t_span: [f64; 2],
    dt: f64,
    form: crate::sample::DataForm,
    checks: &StaticChecks,
) -> Result<(), ImuError> {
    let mean_f = f.norm();
    let loc = Loc::Span {
        first: 0,
        last: n - 1,
    };
    let rel = ((mean_f - checks.gravity) / checks.gravity).abs();
    if rel.is_nan() || rel > checks.gravity_tolerance {
        return Err(ImuError::GravityMismatch {
            loc,
            t_span,
            mean_f,
            expected: checks.gravity,
            hint: gravity_hint(mean_f, checks.gravity, dt, form),
        });
    }
    let mean_w = w.norm();
    if mean_w.is_nan() || mean_w > checks.max_gyro {
        let hint = if mean_w > 5.0 {
            "the gyro is probably in deg/h or deg/s but was read as rad/s: set the gyro unit (--gyro-units deg/s or deg/h)"
        } else {
            "the gyro is probably in deg/s but was read as rad/s (--gyro-units deg/s), or the IMU is rotating"
        };
        return Err(ImuError::GyroTooLarge {
            loc,
            t_span,
            magnitude: mean_w,
            limit: checks.max_gyro,
            hint: hint.to_string(),
        });
    }
    Ok(())
}

impl ImuLog {
    /// Validates the log with [`validate_log`].
    pub fn validate(&self, rules: &TimingRules) -> Result<(), ImuError> {
        validate_log(self, rules)
    }

    /// At-rest plausibility with [`check_static`].
    pub fn check_static(&self, checks: &StaticChecks) -> Result<(), ImuError> {
        check_static(self, checks)
    }
}
