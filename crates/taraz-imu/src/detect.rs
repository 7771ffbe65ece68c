//! Static (quiet-interval) detector over sliding windows.
//!
//! Each window of `window` seconds (hop `hop`) gets four statistics: the gyro and the
//! accelerometer sample variance summed over the three axes, and the distance of the
//! window-mean gyro and accelerometer vectors from the reference (component-wise median
//! of all window means). A window is *disturbed* when any statistic exceeds its
//! threshold; overlapping disturbed windows merge into intervals. Variance catches
//! vibration and fast sway; the mean test catches slow tilting or rotation.
//!
//! Thresholds come from an error spec (χ² bounds at a false-alarm probability per window)
//! or from the data (the median window statistic, assumed quiet, times the same χ² ratio
//! and a margin), or are given.

use nalgebra::Vector3;

use crate::error::{ImuError, Loc};
use crate::sample::ImuLog;
use crate::spec::{ImuErrorSpec, SensorErrors};

/// Thresholds of the four window statistics.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Thresholds {
    /// Σ_axes variance of ω in a window ((rad/s)²).
    pub gyro_var: f64,
    /// Σ_axes variance of f in a window ((m/s²)²).
    pub accel_var: f64,
    /// |window-mean ω − reference| (rad/s).
    pub gyro_mean: f64,
    /// |window-mean f − reference| (m/s²).
    pub accel_mean: f64,
}

/// Where the thresholds come from.
#[derive(Debug, Clone, PartialEq)]
pub enum ThresholdSource {
    /// From an error spec: white noise (+ quantisation) for the variances; white noise,
    /// Gauss–Markov and random walk for the means. `false_alarm` is the probability that a
    /// quiet window is flagged (per statistic), e.g. 1e-6.
    Spec {
        /// The error specification of the sensor.
        spec: Box<ImuErrorSpec>,
        /// False-alarm probability per window and statistic.
        false_alarm: f64,
    },
    /// From the data: median window statistic × the χ² ratio at `false_alarm` × `margin`
    /// (assumes most windows are quiet).
    Data {
        /// False-alarm probability per window and statistic.
        false_alarm: f64,
        /// Extra factor (≥ 1) for non-white noise, e.g. 2.
        margin: f64,
    },
    /// Given thresholds.
    Fixed(Thresholds),
}

/// Detector options.
#[derive(Debug, Clone, PartialEq)]
pub struct DetectorOptions {
    /// Window length (s); default 1 s.
    pub window: f64,
    /// Hop between window starts (s); default 0.5 s.
    pub hop: f64,
    /// Threshold source; default from the data (false alarm 1e-6, margin 2).
    pub thresholds: ThresholdSource,
}

impl Default for DetectorOptions {
    fn default() -> Self {
        DetectorOptions {
            window: 1.0,
            hop: 0.5,
            thresholds: ThresholdSource::Data {
                false_alarm: 1e-6,
                margin: 2.0,
            },
        }
    }
}

impl DetectorOptions {
    /// Thresholds from an error spec with false-alarm probability `false_alarm` per window.
    pub fn from_spec(spec: &ImuErrorSpec, false_alarm: f64) -> Self {
        DetectorOptions {
            thresholds: ThresholdSource::Spec {
                spec: Box::new(spec.clone()),
                false_alarm,
            },
            ..Default::default()
        }
    }
}

/// A time interval of samples: indices `first..end` (end exclusive), times
/// `[start, stop)` (s) with `stop` = time of the last sample + dt.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Interval {
    /// First sample index.
    pub first: usize,
    /// One past the last sample index.
    pub end: usize,
    /// Start time (s).
    pub start: f64,
    /// Stop time (s).
    pub stop: f64,
}

impl Interval {
    /// Length (s).
    pub fn duration(&self) -> f64 {
        self.stop - self.start
    }

    /// True when the two intervals overlap in time.
    pub fn overlaps(&self, t0: f64, t1: f64) -> bool {
        self.start < t1 && t0 < self.stop
    }
}

/// Statistics of one window.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WindowStat {
    /// First sample index.
    pub first: usize,
    /// One past the last sample index.
    pub end: usize,
    /// Σ_axes gyro variance.
    pub gyro_var: f64,
    /// Σ_axes accelerometer variance.
    pub accel_var: f64,
    /// Window-mean gyro distance from the reference.
    pub gyro_mean: f64,
    /// Window-mean accelerometer distance from the reference.
    pub accel_mean: f64,
    /// Whether any statistic exceeded its threshold.
    pub disturbed: bool,
}

/// Result of the detector.
#[derive(Debug, Clone, PartialEq)]
pub struct StaticReport {
    /// Disturbed intervals, in time order.
    pub disturbed: Vec<Interval>,
    /// Quiet intervals (the complement), in time order.
    pub quiet: Vec<Interval>,
    /// The longest quiet interval, if any.
    pub longest_quiet: Option<Interval>,
    /// Thresholds used.
    pub thresholds: Thresholds,
    /// Per-window statistics.
    pub windows: Vec<WindowStat>,
}

impl StaticReport {
    /// True when no window was disturbed.
    pub fn is_static(&self) -> bool {
        self.disturbed.is_empty()
    }

    /// Fraction of samples in quiet intervals.
    pub fn quiet_fraction(&self, n: usize) -> f64 {
        if n == 0 {
            return 0.0;
        }
        self.quiet.iter().map(|q| q.end - q.first).sum::<usize>() as f64 / n as f64
    }

    /// The samples of the longest quiet interval as a log (`None` if there is none).
    pub fn longest_quiet_log(&self, log: &ImuLog) -> Option<ImuLog> {
        let q = self.longest_quiet?;
        Some(ImuLog {
            samples: log.samples.get(q.first..q.end)?.to_vec(),
            dt: log.dt,
            meta: log.meta.clone(),
        })
    }
}

/// Upper χ² quantile: the `x` with `Pr[X > x] = p` for `X ~ χ²(ν)`, from
/// [`taraz_filter::chi2_quantile`] (Newton-refined, relative 1e-14). `p` is a validated
/// false-alarm probability in (0, 0.5) and `ν ≥ 3` (windows have at least 2 samples);
/// an error here is reported against `false_alarm`.
fn chi2_upper(nu: f64, p: f64) -> Result<f64, ImuError> {
    taraz_filter::chi2_quantile(1.0 - p, nu)
        .map_err(|_| ImuError::param("false_alarm", p, "a probability in (0, 0.5)"))
}

/// Median of `χ²(ν)` (the quantile at 1/2).
fn chi2_median(nu: f64) -> Result<f64, ImuError> {
    chi2_upper(nu, 0.5)
}

fn sensor_var(e: &SensorErrors, dt: f64) -> f64 {
    let w = e.white_sigma(dt);
    w * w + e.quantisation * e.quantisation / 12.0
}

fn spec_thresholds(
    spec: &ImuErrorSpec,
    dt: f64,
    n_w: usize,
    duration: f64,
    p: f64,
) -> Result<Thresholds, ImuError> {
    let nu = 3.0 * (n_w as f64 - 1.0);
    let var_ratio = chi2_upper(nu, p)? / (n_w as f64 - 1.0);
    let mean_k = chi2_upper(3.0, p)?.sqrt();
    let mean_sd = |e: &SensorErrors| {
        let gm = e.bias_instability.map_or(0.0, |g| g.sigma);
        (sensor_var(e, dt) / n_w as f64
            + 2.0 * gm * gm
            + 2.0 * e.random_walk * e.random_walk * duration / 3.0)
            .sqrt()
    };
    Ok(Thresholds {
        gyro_var: sensor_var(&spec.gyro, dt) * var_ratio,
        accel_var: sensor_var(&spec.accel, dt) * var_ratio,
        gyro_mean: mean_k * mean_sd(&spec.gyro),
        accel_mean: mean_k * mean_sd(&spec.accel),
    })
}

fn median(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// Runs the static detector on a log.
///
/// Errors: bad options (`InvalidParameter`), or a log shorter than one window
/// (`TooLittleData`).
pub fn detect_static(log: &ImuLog, opts: &DetectorOptions) -> Result<StaticReport, ImuError> {
    if !(opts.window.is_finite() && opts.window > 0.0) {
        return Err(ImuError::param("window", opts.window, "a window > 0 s"));
    }
    if !(opts.hop.is_finite() && opts.hop > 0.0) {
        return Err(ImuError::param("hop", opts.hop, "a hop > 0 s"));
    }
    let dt = log.dt;
    if !(dt.is_finite() && dt > 0.0) {
        return Err(ImuError::param("dt", dt, "a finite interval > 0 s"));
    }
    let n = log.len();
    let n_w = ((opts.window / dt).round() as usize).max(2);
    let hop = ((opts.hop / dt).round() as usize).max(1);
    if n < n_w {
        return Err(ImuError::TooLittleData {
            loc: Loc::Sample(n),
            what: "the static detector".to_string(),
            need: format!("{n_w} samples (one {} s window)", opts.window),
            have: format!("{n} samples"),
        });
    }
    let mut starts: Vec<usize> = (0..=(n - n_w)).step_by(hop).collect();
    if starts.last().is_some_and(|&s| s + n_w < n) {
        starts.push(n - n_w);
    }
    // Per-window means and variances (two-pass, numerically safe).
    let mut raw: Vec<RawWindow> = Vec::with_capacity(starts.len());
    for &s in &starts {
        let w = &log.samples[s..s + n_w];
        let k = n_w as f64;
        let mg: Vector3<f64> = w.iter().map(|x| x.gyro).sum::<Vector3<f64>>() / k;
        let ma: Vector3<f64> = w.iter().map(|x| x.accel).sum::<Vector3<f64>>() / k;
        let vg = w.iter().map(|x| (x.gyro - mg).norm_squared()).sum::<f64>() / (k - 1.0);
        let va = w.iter().map(|x| (x.accel - ma).norm_squared()).sum::<f64>() / (k - 1.0);
        // white-noise variance from first differences, Var(x_{k+1} − x_k) = 2σ²: blind to
        // smooth motion (sway, turns), which inflates the window variance instead
        let dg = w
            .windows(2)
            .map(|p| (p[1].gyro - p[0].gyro).norm_squared())
            .sum::<f64>()
            / (2.0 * (k - 1.0));
        let da = w
            .windows(2)
            .map(|p| (p[1].accel - p[0].accel).norm_squared())
            .sum::<f64>()
            / (2.0 * (k - 1.0));
        raw.push((s, mg, ma, vg, va, dg, da));
    }
    let ref_of = |sel: &dyn Fn(&RawWindow) -> Vector3<f64>| {
        Vector3::from_fn(|i, _| median(raw.iter().map(|r| sel(r)[i]).collect()))
    };
    let ref_g = ref_of(&|r| r.1);
    let ref_a = ref_of(&|r| r.2);
    let mut stats: Vec<WindowStat> = raw
        .iter()
        .map(|&(s, mg, ma, vg, va, _, _)| WindowStat {
            first: s,
            end: s + n_w,
            gyro_var: vg,
            accel_var: va,
            gyro_mean: (mg - ref_g).norm(),
            accel_mean: (ma - ref_a).norm(),
            disturbed: false,
        })
        .collect();
    let thresholds = match &opts.thresholds {
        ThresholdSource::Fixed(t) => *t,
        ThresholdSource::Spec { spec, false_alarm } => {
            spec.validate()?;
            check_p(*false_alarm)?;
            spec_thresholds(spec, dt, n_w, log.duration(), *false_alarm)?
        }
        ThresholdSource::Data {
            false_alarm,
            margin,
        } => {
            check_p(*false_alarm)?;
            if !(margin.is_finite() && *margin >= 1.0) {
                return Err(ImuError::param("margin", *margin, "a factor >= 1"));
            }
            let nu = 3.0 * (n_w as f64 - 1.0);
            // Scale the median window variance (∝ χ²_ν) to the χ²_ν quantile.
            let var_ratio = chi2_upper(nu, *false_alarm)? / chi2_median(nu)?;
            // |mean − ref| of a quiet window: χ with 3 dof (median √2.366).
            let mean_ratio = (chi2_upper(3.0, *false_alarm)? / chi2_median(3.0)?).sqrt();
            let med = |f: &dyn Fn(&WindowStat) -> f64| median(stats.iter().map(f).collect());
            // The median window variance is the noise level only if most windows are
            // quiet. A log that moves throughout (sway, a turntable) has a median window
            // variance far above its first-difference noise; then the noise level is the
            // first-difference one. The factor MOVING_THROUGHOUT (10) leaves room for the
            // sample-to-sample correlation of filtered sensor noise, which lowers the
            // first-difference estimate (by ≤ 2-3× for common anti-alias filters).
            let noise_var = |var: f64, diff: f64| {
                if var > MOVING_THROUGHOUT * diff {
                    diff
                } else {
                    var
                }
            };
            let med_raw = |f: &dyn Fn(&RawWindow) -> f64| median(raw.iter().map(f).collect());
            let gyro_noise = noise_var(med(&|w| w.gyro_var), med_raw(&|r| r.5));
            let accel_noise = noise_var(med(&|w| w.accel_var), med_raw(&|r| r.6));
            Thresholds {
                gyro_var: gyro_noise * var_ratio * margin,
                accel_var: accel_noise * var_ratio * margin,
                gyro_mean: med(&|w| w.gyro_mean) * mean_ratio * margin,
                accel_mean: med(&|w| w.accel_mean) * mean_ratio * margin,
            }
        }
    };
    for w in &mut stats {
        w.disturbed = w.gyro_var > thresholds.gyro_var
            || w.accel_var > thresholds.accel_var
            || w.gyro_mean > thresholds.gyro_mean
            || w.accel_mean > thresholds.accel_mean;
    }
    // Merge disturbed windows (sample ranges) into intervals.
    let mut ranges: Vec<(usize, usize)> = Vec::new();
    for w in stats.iter().filter(|w| w.disturbed) {
        match ranges.last_mut() {
            Some(last) if w.first <= last.1 => last.1 = last.1.max(w.end),
            _ => ranges.push((w.first, w.end)),
        }
    }
    let interval = |first: usize, end: usize| Interval {
        first,
        end,
        start: log.samples[first].t,
        stop: log.samples[end - 1].t + dt,
    };
    let disturbed: Vec<Interval> = ranges.iter().map(|&(a, b)| interval(a, b)).collect();
    let mut quiet = Vec::new();
    let mut cursor = 0usize;
    for &(a, b) in &ranges {
        if a > cursor {
            quiet.push(interval(cursor, a));
        }
        cursor = cursor.max(b);
    }
    if cursor < n {
        quiet.push(interval(cursor, n));
    }
    let longest_quiet = quiet
        .iter()
        .copied()
        .max_by(|a, b| (a.end - a.first).cmp(&(b.end - b.first)));
    Ok(StaticReport {
        disturbed,
        quiet,
        longest_quiet,
        thresholds,
        windows: stats,
    })
}

/// (first index, mean ω, mean f, Σ var ω, Σ var f, Σ first-difference var ω, the same
/// for f) of one window.
type RawWindow = (usize, Vector3<f64>, Vector3<f64>, f64, f64, f64, f64);

/// Ratio of the median window variance to the median first-difference noise variance
/// above which a log is taken to move throughout (see `detect_static`).
const MOVING_THROUGHOUT: f64 = 10.0;

fn check_p(p: f64) -> Result<(), ImuError> {
    if p.is_finite() && p > 0.0 && p < 0.5 {
        Ok(())
    } else {
        Err(ImuError::param(
            "false_alarm",
            p,
            "a probability in (0, 0.5)",
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The thresholds use the exact χ² quantiles (tables: χ²_{0.95}(100) = 124.342,
    /// median of χ²(3) = 2.365974; printed digits).
    #[test]
    fn chi2_quantiles_match_tables() {
        assert!((chi2_upper(100.0, 0.05).unwrap() - 124.342).abs() < 5e-4);
        assert!((chi2_median(3.0).unwrap() - 2.365_974).abs() < 5e-7);
        assert!(chi2_upper(100.0, 0.0).is_err());
    }
}
