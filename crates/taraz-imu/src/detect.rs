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
//!
//! With thresholds from the data a fifth test looks for vibration, which a log shaking
//! the same way throughout hides from the variance test (its median window *is* the
//! vibration): the gyro's lag-1 autocorrelation in the window, pooled over the axes,
//! ρ = 1 − Σ|Δω|²/(2 Σ|ω − ω̄|²) (von Neumann's successive-difference ratio; white noise
//! ≈ 0 ± 1/√(3n)), above [`VIBRATION_CORRELATION`]. The derivation of the limit is in
//! docs/real-logs.md ("Vibration").

use nalgebra::Vector3;

use crate::error::{ImuError, Loc};
use crate::sample::ImuLog;
use crate::spec::{ImuErrorSpec, SensorErrors};
use crate::streaming::{BlockStats, StreamSummary};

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
    /// Lag-1 autocorrelation of the gyro pooled over the axes,
    /// 1 − Σ|Δω|²/(2 Σ|ω − ω̄|²) (0 for a constant window).
    pub gyro_corr: f64,
    /// Whether [`Self::gyro_corr`] exceeded the vibration limit (data thresholds only)
    /// with the window-mean offset [`Self::gyro_mean`] below half the window's spread
    /// √[`Self::gyro_var`]: a vibration, not smooth motion (a turn or slow sway
    /// correlates too, but as a trend on an offset mean). Either way the window is
    /// disturbed.
    pub vibrating: bool,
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
    /// Limit on [`WindowStat::gyro_corr`] (the vibration test), `None` when not tested
    /// (spec or given thresholds).
    pub vibration_limit: Option<f64>,
    /// Per-window statistics.
    pub windows: Vec<WindowStat>,
}

impl StaticReport {
    /// True when no window was disturbed.
    pub fn is_static(&self) -> bool {
        self.disturbed.is_empty()
    }

    /// Fraction of the windows the vibration test flagged (0 for no windows).
    pub fn vibrating_fraction(&self) -> f64 {
        if self.windows.is_empty() {
            return 0.0;
        }
        self.windows.iter().filter(|w| w.vibrating).count() as f64 / self.windows.len() as f64
    }

    /// Median [`WindowStat::gyro_corr`] over the windows (0 for no windows).
    pub fn median_gyro_corr(&self) -> f64 {
        median(self.windows.iter().map(|w| w.gyro_corr).collect())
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
    let dt = log.dt;
    let n = log.len();
    let (n_w, hop) = window_samples(opts, dt, n)?;
    let mut starts: Vec<usize> = (0..=(n - n_w)).step_by(hop).collect();
    if starts.last().is_some_and(|&s| s + n_w < n) {
        starts.push(n - n_w);
    }
    // Per-window means and variances (two-pass, numerically safe).
    let mut raw: Vec<RawWindow> = Vec::with_capacity(starts.len());
    for &s in &starts {
        let (mg, ma, vg, va, dg, da) = window_moments(&log.samples[s..s + n_w]);
        raw.push((s, mg, ma, vg, va, dg, da));
    }
    let res = (resolution(log, true), resolution(log, false));
    let t_at = |i: usize| log.samples[i].t;
    classify(&raw, n_w, n, dt, log.duration(), res, &t_at, opts)
}

/// Window and hop lengths in samples (validated options, a log of at least one window).
fn window_samples(opts: &DetectorOptions, dt: f64, n: usize) -> Result<(usize, usize), ImuError> {
    if !(opts.window.is_finite() && opts.window > 0.0) {
        return Err(ImuError::param("window", opts.window, "a window > 0 s"));
    }
    if !(opts.hop.is_finite() && opts.hop > 0.0) {
        return Err(ImuError::param("hop", opts.hop, "a hop > 0 s"));
    }
    if !(dt.is_finite() && dt > 0.0) {
        return Err(ImuError::param("dt", dt, "a finite interval > 0 s"));
    }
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
    Ok((n_w, hop))
}

/// The static detector on a one-pass [`StreamSummary`] of the log (interval `dt`, s):
/// the same report as [`detect_static`] on the samples (windows merged from the blocks
/// exactly, statistics equal to rounding), in memory bounded by the block count.
///
/// The summary's blocks must be the detector's hop, `round(hop / dt)` samples, and the
/// window exactly two hops (the default 1 s / 0.5 s at an even rate in Hz); otherwise
/// `InvalidParameter`. A summary shorter than one window gives `TooLittleData`.
pub fn detect_static_summary(
    summary: &StreamSummary,
    dt: f64,
    opts: &DetectorOptions,
) -> Result<StaticReport, ImuError> {
    let n = summary.len();
    let (n_w, hop) = window_samples(opts, dt, n)?;
    if summary.block_len() != hop || n_w != 2 * hop {
        return Err(ImuError::param(
            "block_len",
            summary.block_len() as f64,
            "blocks of the detector's hop with a window of exactly two hops",
        ));
    }
    let raw_of = |w: &BlockStats| -> RawWindow {
        (
            w.first,
            w.mean_gyro,
            w.mean_accel,
            w.gyro_var(),
            w.accel_var(),
            w.gyro_diff_var(),
            w.accel_diff_var(),
        )
    };
    let mut raw: Vec<RawWindow> = Vec::with_capacity(summary.blocks().len());
    let mut b = 0;
    while b * hop + n_w <= n {
        let w = summary
            .window(b, 2)
            .ok_or_else(|| ImuError::param("block", b as f64, "a block of the summary"))?;
        raw.push(raw_of(&w));
        b += 1;
    }
    let tail = summary.tail_window();
    if raw.last().is_some_and(|r| r.0 + n_w < n) {
        let w = tail.ok_or_else(|| {
            ImuError::param("tail", n as f64, "a summary holding its last window")
        })?;
        raw.push(raw_of(&w));
    }
    let total = summary
        .total()
        .copied()
        .ok_or_else(|| ImuError::param("samples", 0.0, "a non-empty summary"))?;
    // the interval bounds are window starts, window ends and the sample before a window:
    // block bounds or the summary's last samples
    let t_at = |i: usize| summary.time_of(i).unwrap_or(f64::NAN);
    let res = (summary.resolution(true), summary.resolution(false));
    let duration = total.t[1] - total.t[0] + dt;
    classify(&raw, n_w, n, dt, duration, res, &t_at, opts)
}

/// Thresholds, disturbed windows and quiet intervals from the per-window statistics
/// (shared by [`detect_static`] and [`detect_static_summary`]); `t_at(i)` is the time of
/// sample `i` (asked only at window bounds), `res` the gyro and accelerometer resolution.
#[allow(clippy::too_many_arguments)]
fn classify(
    raw: &[RawWindow],
    n_w: usize,
    n: usize,
    dt: f64,
    duration: f64,
    res: (Vector3<f64>, Vector3<f64>),
    t_at: &dyn Fn(usize) -> f64,
    opts: &DetectorOptions,
) -> Result<StaticReport, ImuError> {
    let ref_of = |sel: &dyn Fn(&RawWindow) -> Vector3<f64>| {
        Vector3::from_fn(|i, _| median(raw.iter().map(|r| sel(r)[i]).collect()))
    };
    let ref_g = ref_of(&|r| r.1);
    let ref_a = ref_of(&|r| r.2);
    let mut stats: Vec<WindowStat> = raw
        .iter()
        .map(|&(s, mg, ma, vg, va, dg, _)| WindowStat {
            first: s,
            end: s + n_w,
            gyro_var: vg,
            accel_var: va,
            gyro_mean: (mg - ref_g).norm(),
            accel_mean: (ma - ref_a).norm(),
            gyro_corr: lag1_correlation(vg, dg),
            vibrating: false,
            disturbed: false,
        })
        .collect();
    let vibration_limit = match opts.thresholds {
        ThresholdSource::Data { .. } => Some(VIBRATION_CORRELATION),
        _ => None,
    };
    let thresholds = match &opts.thresholds {
        ThresholdSource::Fixed(t) => *t,
        ThresholdSource::Spec { spec, false_alarm } => {
            spec.validate()?;
            check_p(*false_alarm)?;
            spec_thresholds(spec, dt, n_w, duration, *false_alarm)?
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
            // Quantised output (pulse counts, e.g. a ring-laser gyro): window statistics
            // take discrete values and the median of a quiet log can be exactly 0. A
            // window's count differs from another's by a few quanta: its variance by
            // ≈ k·q²/n (k = 3 quanta), its mean by ≤ 2q/n (carry at both ends).
            let (qg, qa) = res;
            let nw = n_w as f64;
            let var_floor = |q: &Vector3<f64>| 3.0 * q.norm_squared() / nw;
            let mean_floor = |q: &Vector3<f64>| 2.0 * q.norm() / nw;
            Thresholds {
                gyro_var: (gyro_noise * var_ratio + var_floor(&qg)) * margin,
                accel_var: (accel_noise * var_ratio + var_floor(&qa)) * margin,
                gyro_mean: (med(&|w| w.gyro_mean) * mean_ratio + mean_floor(&qg)) * margin,
                accel_mean: (med(&|w| w.accel_mean) * mean_ratio + mean_floor(&qa)) * margin,
            }
        }
    };
    for w in &mut stats {
        let correlated = vibration_limit.is_some_and(|l| w.gyro_corr > l);
        // smooth motion (a turn, slow sway) correlates too, but within a window it is a
        // trend on a mean far from the reference; a vibration of several cycles per
        // window oscillates about it: its mean offset is small against its spread
        w.vibrating = correlated && w.gyro_mean <= 0.5 * w.gyro_var.sqrt();
        w.disturbed = w.gyro_var > thresholds.gyro_var
            || w.accel_var > thresholds.accel_var
            || w.gyro_mean > thresholds.gyro_mean
            || w.accel_mean > thresholds.accel_mean
            || correlated;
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
        start: t_at(first),
        stop: t_at(end - 1) + dt,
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
        vibration_limit,
        windows: stats,
    })
}

/// What the gyros did over a log, for messages about motion (SI).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotionSummary {
    /// Peak rate of the motion on the strongest body axis, rad/s: √2 × the RMS of the
    /// gyro minus its mean, after 0.1-s block averaging (the peak of an equivalent sine).
    pub rate_amplitude: f64,
    /// Body axis (0..3) of [`Self::rate_amplitude`].
    pub axis: usize,
    /// Dominant period on that axis, s: twice the mean time between alternate crossings
    /// of ±RMS/2 (hysteresis against noise); `None` with fewer than two crossings.
    pub dominant_period: Option<f64>,
    /// |mean ω| over the log, rad/s (a steady turn shows here, not in the amplitude).
    pub mean_rate: f64,
}

/// Summarises the gyro motion of a log (see [`MotionSummary`]); `None` for fewer than
/// two samples or a bad interval.
pub fn motion_summary(log: &ImuLog) -> Option<MotionSummary> {
    let dt = log.dt;
    if log.len() < 2 || !(dt.is_finite() && dt > 0.0) {
        return None;
    }
    let mean = log.mean_gyro()?;
    let m = ((0.1 / dt).round() as usize).clamp(1, log.len());
    let blocks: Vec<Vector3<f64>> = log
        .samples
        .chunks_exact(m)
        .map(|c| c.iter().map(|s| s.gyro - mean).sum::<Vector3<f64>>() / m as f64)
        .collect();
    let n = blocks.len().max(1) as f64;
    let rms = Vector3::from_fn(|i, _| (blocks.iter().map(|b| b[i] * b[i]).sum::<f64>() / n).sqrt());
    let axis = rms.imax();
    let h = 0.5 * rms[axis];
    let mut state = 0i8;
    let mut crossings: Vec<f64> = Vec::new();
    for (j, b) in blocks.iter().enumerate() {
        let s = if b[axis] > h {
            1
        } else if b[axis] < -h {
            -1
        } else {
            0
        };
        if s != 0 && s != state {
            if state != 0 {
                crossings.push(j as f64 * m as f64 * dt);
            }
            state = s;
        }
    }
    let dominant_period = (crossings.len() >= 2).then(|| {
        2.0 * (crossings[crossings.len() - 1] - crossings[0]) / (crossings.len() - 1) as f64
    });
    Some(MotionSummary {
        rate_amplitude: std::f64::consts::SQRT_2 * rms[axis],
        axis,
        dominant_period,
        mean_rate: mean.norm(),
    })
}

/// One tone of a vibration (SI): a peak of the gyro's averaged spectrum.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tone {
    /// Frequency, Hz (power-weighted centre of the peak's main lobe).
    pub frequency: f64,
    /// Rate amplitude, rad/s (from the lobe's power, so between-bin tones are not
    /// under-read).
    pub rate_amplitude: f64,
    /// Angle amplitude, rad: rate amplitude / (2π f) (ω = θ̇ for small angles).
    pub angle_amplitude: f64,
}

/// What a vibration looks like on the gyros (see [`vibration_summary`]).
#[derive(Debug, Clone, PartialEq)]
pub struct VibrationSummary {
    /// Body axis (0..3) with the largest gyro variance, where the spectrum is taken.
    pub axis: usize,
    /// The strongest tones (by power, at most three), strongest first.
    pub tones: Vec<Tone>,
}

/// The gyro spectrum's strongest tones on the axis of largest variance: Welch average of
/// Hann-windowed DFTs over at most 16 segments of 2^k ≥ 2 s (≤ 4096) samples spread over
/// the log; a tone is a local maximum of the averaged power above bin 2 whose main lobe
/// (±2 bins) holds at least 10 % of the strongest lobe's power. Amplitude from the
/// lobe's power by Parseval (A² = 4 Σ_lobe |X_k|² / (L Σ w_j²)), so it does not depend on
/// where the tone falls between bins. `None` for fewer than 64 samples or a bad interval.
pub fn vibration_summary(log: &ImuLog) -> Option<VibrationSummary> {
    let dt = log.dt;
    let n = log.len();
    if n < 64 || !(dt.is_finite() && dt > 0.0) {
        return None;
    }
    let mean = log.mean_gyro()?;
    let var = log
        .samples
        .iter()
        .fold(Vector3::zeros(), |a, s| a + (s.gyro - mean).map(|x| x * x));
    let axis = var.imax();
    let mut len = 64usize;
    while (len as f64) * dt < 2.0 && len < 4096 && len * 2 <= n {
        len *= 2;
    }
    let segments = (n / len).clamp(1, 16);
    let step = if segments > 1 {
        (n - len) / (segments - 1)
    } else {
        0
    };
    let w: Vec<f64> = (0..len)
        .map(|j| 0.5 - 0.5 * (2.0 * std::f64::consts::PI * j as f64 / len as f64).cos())
        .collect();
    let w2: f64 = w.iter().map(|v| v * v).sum();
    let half = len / 2;
    let mut power = vec![0.0f64; half + 1];
    let (cos, sin): (Vec<f64>, Vec<f64>) = (0..len)
        .map(|j| {
            let a = 2.0 * std::f64::consts::PI * j as f64 / len as f64;
            (a.cos(), a.sin())
        })
        .unzip();
    for seg in 0..segments {
        let x: Vec<f64> = log.samples[seg * step..seg * step + len]
            .iter()
            .zip(&w)
            .map(|(s, wj)| (s.gyro[axis] - mean[axis]) * wj)
            .collect();
        for (k, p) in power.iter_mut().enumerate() {
            let (mut re, mut im) = (0.0, 0.0);
            for (j, v) in x.iter().enumerate() {
                let i = (j * k) % len;
                re += v * cos[i];
                im -= v * sin[i];
            }
            *p += (re * re + im * im) / segments as f64;
        }
    }
    let lobe = |k: usize| -> (f64, f64) {
        let (a, b) = (k.saturating_sub(2), (k + 2).min(half));
        let pw: f64 = power[a..=b].iter().sum();
        let centre: f64 =
            (a..=b).map(|i| i as f64 * power[i]).sum::<f64>() / pw.max(f64::MIN_POSITIVE);
        (pw, centre)
    };
    let mut peaks: Vec<(f64, f64, usize)> = (3..half)
        .filter(|&k| power[k] > power[k - 1] && power[k] >= power[k + 1])
        .map(|k| {
            let (pw, c) = lobe(k);
            (pw, c, k)
        })
        .collect();
    peaks.sort_by(|a, b| b.0.total_cmp(&a.0));
    let strongest = peaks.first()?.0;
    let mut tones: Vec<(f64, f64, usize)> = Vec::new();
    for p in peaks {
        if p.0 < 0.1 * strongest || tones.len() == 3 {
            break;
        }
        if tones.iter().all(|t| t.2.abs_diff(p.2) > 4) {
            tones.push(p);
        }
    }
    let df = 1.0 / (len as f64 * dt);
    Some(VibrationSummary {
        axis,
        tones: tones
            .into_iter()
            .map(|(pw, c, _)| {
                let f = c * df;
                let a = 2.0 * (pw / (len as f64 * w2)).sqrt();
                Tone {
                    frequency: f,
                    rate_amplitude: a,
                    angle_amplitude: a / (2.0 * std::f64::consts::PI * f),
                }
            })
            .collect(),
    })
}

/// Options of [`merge_quiet`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MergeOptions {
    /// Longest disturbed gap (s) two quiet spans may be joined across; default 10 s.
    pub max_gap: f64,
    /// Shortest quiet span (s) kept; shorter ones are dropped. Default 10 s.
    pub min_quiet: f64,
    /// False-alarm probability of the attitude-change tests; default 1e-6.
    pub false_alarm: f64,
    /// Extra factor (≥ 1) on the noise thresholds for non-white noise; default 2.
    pub margin: f64,
}

impl Default for MergeOptions {
    fn default() -> Self {
        MergeOptions {
            max_gap: 10.0,
            min_quiet: 10.0,
            false_alarm: 1e-6,
            margin: 2.0,
        }
    }
}

/// How two quiet spans compare across the disturbed gap between them (rad).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AttitudeChange {
    /// Angle between the two spans' mean specific-force directions (tilt change).
    pub tilt: f64,
    /// Its threshold from the accelerometer noise of the two means.
    pub tilt_threshold: f64,
    /// Angle of the rotation integrated over the gap from the gyros, the spans' mean rate
    /// (bias and Earth rate) removed.
    pub rotation: f64,
    /// Its threshold from the gyro noise over the gap and of the removed mean.
    pub rotation_threshold: f64,
}

impl AttitudeChange {
    /// True when neither change exceeds its threshold.
    pub fn unchanged(&self) -> bool {
        self.tilt <= self.tilt_threshold && self.rotation <= self.rotation_threshold
    }
}

/// Quiet spans used together: the spans and how each joins the previous one.
#[derive(Debug, Clone, PartialEq)]
pub struct QuietGroup {
    /// The spans, in time order.
    pub spans: Vec<Interval>,
    /// Attitude change from span `k` to span `k + 1` (one fewer than the spans).
    pub joins: Vec<AttitudeChange>,
}

impl QuietGroup {
    /// Total quiet time (s).
    pub fn duration(&self) -> f64 {
        self.spans.iter().map(Interval::duration).sum()
    }

    /// Total quiet samples.
    pub fn samples(&self) -> usize {
        self.spans.iter().map(|s| s.end - s.first).sum()
    }

    /// The spans' samples joined into one log, re-stamped at the nominal interval from the
    /// first span's start (valid at rest when the attitude did not change: the bursts are
    /// cut out and the time they took is dropped).
    pub fn joined_log(&self, log: &ImuLog) -> ImuLog {
        let t0 = self.spans.first().map_or(0.0, |s| s.start);
        let samples = self
            .spans
            .iter()
            .flat_map(|s| log.samples[s.first..s.end].iter())
            .enumerate()
            .map(|(k, s)| crate::sample::ImuSample {
                t: t0 + k as f64 * log.dt,
                ..*s
            })
            .collect();
        ImuLog {
            samples,
            dt: log.dt,
            meta: log.meta.clone(),
        }
    }
}

/// Per-axis white-noise variances (gyro, accelerometer) of a sample range from first
/// differences, Var(x_{k+1} − x_k) = 2σ² (mean over the axes).
fn diff_noise(log: &ImuLog, first: usize, end: usize) -> (f64, f64) {
    let w = &log.samples[first..end];
    let k = (w.len().max(2) - 1) as f64;
    let g = w
        .windows(2)
        .map(|p| (p[1].gyro - p[0].gyro).norm_squared())
        .sum::<f64>();
    let a = w
        .windows(2)
        .map(|p| (p[1].accel - p[0].accel).norm_squared())
        .sum::<f64>();
    (g / (6.0 * k), a / (6.0 * k))
}

fn mean_range(log: &ImuLog, first: usize, end: usize, gyro: bool) -> Vector3<f64> {
    let w = &log.samples[first..end];
    w.iter()
        .map(|s| if gyro { s.gyro } else { s.accel })
        .sum::<Vector3<f64>>()
        / w.len().max(1) as f64
}

/// The attitude change between quiet spans `a` and `b` (a before b) of `log`: the tilt
/// change of the mean specific force, and the rotation integrated over the samples
/// between them (exact per-sample rotations of ω − ω̄, ω̄ the samples-weighted mean rate
/// of the two spans). Thresholds: `k·margin·σ` with `k² = χ²` quantile at `false_alarm`
/// (2 dof for the tilt, 3 for the rotation) and σ from the spans' first-difference noise:
/// tilt σ = σ_f·√(1/n_a + 1/n_b)/|f̄|, rotation σ per axis = σ_ω·dt·√m ⊕ σ_ω·√(1/(n_a+n_b))·m·dt
/// over the m gap samples.
pub fn attitude_change(
    log: &ImuLog,
    a: &Interval,
    b: &Interval,
    false_alarm: f64,
    margin: f64,
) -> Result<AttitudeChange, ImuError> {
    check_p(false_alarm)?;
    if !(margin.is_finite() && margin >= 1.0) {
        return Err(ImuError::param("margin", margin, "a factor >= 1"));
    }
    let (na, nb) = ((a.end - a.first) as f64, (b.end - b.first) as f64);
    let w_ref = (mean_range(log, a.first, a.end, true) * na
        + mean_range(log, b.first, b.end, true) * nb)
        / (na + nb);
    let dt = log.dt;
    let mut q = nalgebra::UnitQuaternion::identity();
    for s in &log.samples[a.end..b.first] {
        q *= nalgebra::UnitQuaternion::from_scaled_axis((s.gyro - w_ref) * dt);
    }
    let side = |i: &Interval| ChangeSide {
        n: (i.end - i.first) as f64,
        diff_var: diff_noise(log, i.first, i.end),
        mean_accel: mean_range(log, i.first, i.end, false),
    };
    attitude_change_of(
        &side(a),
        &side(b),
        q.angle(),
        (b.first - a.end) as f64,
        dt,
        false_alarm,
        margin,
    )
}

/// One quiet span's part in [`attitude_change_of`].
#[derive(Debug, Clone, Copy)]
pub struct ChangeSide {
    /// Samples.
    pub n: f64,
    /// Per-axis first-difference white-noise variances (gyro (rad/s)², accelerometer
    /// (m/s²)²), Σ|Δx|²/(6(n − 1)).
    pub diff_var: (f64, f64),
    /// Mean specific force, body axes, m/s².
    pub mean_accel: Vector3<f64>,
}

/// The formulas of [`attitude_change`] from the two spans' statistics, the rotation
/// angle over the gap (rad), the gap's sample count `m` and the interval `dt` (s): for a
/// caller that holds statistics instead of samples (the streamed span choice).
pub fn attitude_change_of(
    a: &ChangeSide,
    b: &ChangeSide,
    rotation: f64,
    m: f64,
    dt: f64,
    false_alarm: f64,
    margin: f64,
) -> Result<AttitudeChange, ImuError> {
    let (na, nb) = (a.n, b.n);
    let ((ga, aa), (gb, ab)) = (a.diff_var, b.diff_var);
    let (var_g, var_a) = (
        (ga * na + gb * nb) / (na + nb),
        (aa * na + ab * nb) / (na + nb),
    );
    let (fa, fb) = (a.mean_accel, b.mean_accel);
    let tilt = fa.angle(&fb);
    let g = 0.5 * (fa.norm() + fb.norm());
    let tilt_sigma = (var_a * (1.0 / na + 1.0 / nb)).sqrt() / g.max(f64::MIN_POSITIVE);
    let k2 = chi2_upper(2.0, false_alarm)?.sqrt();
    let k3 = chi2_upper(3.0, false_alarm)?.sqrt();
    let rot_sigma = (var_g * dt * dt * m + var_g / (na + nb) * (m * dt).powi(2)).sqrt();
    Ok(AttitudeChange {
        tilt,
        tilt_threshold: k2 * margin * tilt_sigma,
        rotation,
        rotation_threshold: k3 * margin * rot_sigma,
    })
}

/// The rotation (rotation vector, body axes of span `a`, rad) the gyros integrate over
/// the samples between quiet spans `a` and `b` (a before b), the spans' samples-weighted
/// mean rate (bias and Earth rate) removed, as in [`attitude_change`]; and the unit
/// vertical (up) of span `a`, its mean specific-force direction. The component of the
/// rotation along the vertical is the turn about it (`rotation.dot(&up)`).
pub fn gap_rotation(log: &ImuLog, a: &Interval, b: &Interval) -> (Vector3<f64>, Vector3<f64>) {
    let (na, nb) = ((a.end - a.first) as f64, (b.end - b.first) as f64);
    let w_ref = (mean_range(log, a.first, a.end, true) * na
        + mean_range(log, b.first, b.end, true) * nb)
        / (na + nb).max(1.0);
    let mut q = nalgebra::UnitQuaternion::identity();
    for s in &log.samples[a.end.min(b.first)..b.first] {
        q *= nalgebra::UnitQuaternion::from_scaled_axis((s.gyro - w_ref) * log.dt);
    }
    let up = mean_range(log, a.first, a.end, false);
    let up = up / up.norm().max(f64::MIN_POSITIVE);
    (q.scaled_axis(), up)
}

/// Groups the quiet spans of `report` (from `log`): spans shorter than `min_quiet` are
/// dropped; neighbours separated by a disturbed gap of at most `max_gap` seconds whose
/// [`attitude_change`] is below its thresholds are joined. Groups are returned longest
/// (total quiet time) first.
pub fn merge_quiet(
    log: &ImuLog,
    report: &StaticReport,
    opts: &MergeOptions,
) -> Result<Vec<QuietGroup>, ImuError> {
    for (name, v) in [("max_gap", opts.max_gap), ("min_quiet", opts.min_quiet)] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(ImuError::param(name, v, "a duration >= 0 s"));
        }
    }
    let mut groups: Vec<QuietGroup> = Vec::new();
    for q in report
        .quiet
        .iter()
        .filter(|q| q.duration() >= opts.min_quiet && q.end - q.first >= 2)
    {
        if let Some(g) = groups.last_mut() {
            let last = g.spans[g.spans.len() - 1];
            if q.start - last.stop <= opts.max_gap {
                let c = attitude_change(log, &last, q, opts.false_alarm, opts.margin)?;
                if c.unchanged() {
                    g.spans.push(*q);
                    g.joins.push(c);
                    continue;
                }
            }
        }
        groups.push(QuietGroup {
            spans: vec![*q],
            joins: Vec::new(),
        });
    }
    groups.sort_by(|x, y| y.duration().total_cmp(&x.duration()));
    Ok(groups)
}

/// Output resolution per axis (gyro or accelerometer): the smallest nonzero step between
/// consecutive samples when every step is a whole multiple of it (relative 1e-6) and at
/// least one step in 20 is zero (a quantised output repeats values); else 0 (continuous).
pub fn resolution(log: &ImuLog, gyro: bool) -> Vector3<f64> {
    let col = |s: &crate::sample::ImuSample| if gyro { s.gyro } else { s.accel };
    // one pass over the samples for the three axes: zero steps and smallest nonzero step
    let (mut zeros, mut q) = ([0usize; 3], [f64::INFINITY; 3]);
    for p in log.samples.windows(2) {
        let (a, b) = (col(&p[0]), col(&p[1]));
        for i in 0..3 {
            let d = (b[i] - a[i]).abs();
            zeros[i] += usize::from(d == 0.0);
            if d > 0.0 {
                q[i] = q[i].min(d);
            }
        }
    }
    let len = log.samples.len().saturating_sub(1);
    Vector3::from_fn(|i, _| {
        let steps = log
            .samples
            .windows(2)
            .map(|p| (col(&p[1])[i] - col(&p[0])[i]).abs());
        whole_steps(steps, len, zeros[i], q[i])
    })
}

/// [`resolution`] of one column of samples.
pub fn column_resolution(x: &[f64]) -> f64 {
    step_resolution(x.windows(2).map(|p| (p[1] - p[0]).abs()))
}

/// One pass for the count, the zero steps and the smallest nonzero step (no buffer),
/// then [`whole_steps`].
fn step_resolution(steps: impl Iterator<Item = f64> + Clone) -> f64 {
    let (mut len, mut zeros, mut q) = (0usize, 0usize, f64::INFINITY);
    for d in steps.clone() {
        len += 1;
        zeros += usize::from(d == 0.0);
        if d > 0.0 {
            q = q.min(d);
        }
    }
    whole_steps(steps, len, zeros, q)
}

/// The resolution rule on `len` steps with `zeros` zero steps and smallest nonzero step
/// `q`: `q` when at least one step in 20 is zero and every step is a whole multiple of
/// `q` (relative 1e-6; the second pass over `steps`, a quantised column only), else 0.
fn whole_steps(steps: impl Iterator<Item = f64>, len: usize, zeros: usize, q: f64) -> f64 {
    if !q.is_finite() || zeros * 20 < len {
        return 0.0;
    }
    let whole = steps.into_iter().all(|d| {
        let k = d / q;
        (k - k.round()).abs() <= 1e-6 * k.max(1.0)
    });
    if whole {
        q
    } else {
        0.0
    }
}

/// Lag-1 autocorrelation pooled over the axes from a window's sample variance `var`
/// (Σ|ω − ω̄|²/(n − 1)) and first-difference variance `diff` (Σ|Δω|²/(2(n − 1))):
/// 1 − diff/var, i.e. (Σ y_k·y_{k−1} + (y_0² + y_{n−1}²)/2)/Σ y_k² with y = ω − ω̄ —
/// the lag-1 sum up to an end term of order 1/n. Block-additive: both sums merge
/// exactly ([`BlockStats::merge`]). 0 when the window is constant.
pub fn lag1_correlation(var: f64, diff: f64) -> f64 {
    if var > 0.0 && var.is_finite() && diff.is_finite() {
        1.0 - diff / var
    } else {
        0.0
    }
}

/// Lag-1 gyro autocorrelation above which a window is taken to vibrate (data thresholds).
///
/// A vibration of frequency f (sample interval dt) has ρ = cos(2π f dt); white noise
/// ρ ≈ 0 with σ ≈ 1/√(3n) over n samples on three axes (0.04 for 1 s at 200 Hz); an
/// anti-alias filter correlates sensor noise but little: first order at a quarter of the
/// sample rate e^(−π/2) = 0.21, the ADIS16405 fixture 0.14–0.22, a two-tap average 0.5.
/// Above 1/2 at least half of the gyro power is correlated from sample to sample, more
/// than any of these filters make; see docs/real-logs.md ("Vibration").
pub const VIBRATION_CORRELATION: f64 = 0.5;

/// (first index, mean ω, mean f, Σ var ω, Σ var f, Σ first-difference var ω, the same
/// for f) of one window.
type RawWindow = (usize, Vector3<f64>, Vector3<f64>, f64, f64, f64, f64);

/// Two-pass moments of a window (at least 2 samples): mean gyro (rad/s) and specific
/// force (m/s²), their variances (sum over the axes), and the white-noise variances from
/// first differences, Var(x_{k+1} − x_k) = 2σ² — blind to smooth motion (sway, turns),
/// which inflates the window variance instead.
pub(crate) fn window_moments(
    w: &[crate::ImuSample],
) -> (Vector3<f64>, Vector3<f64>, f64, f64, f64, f64) {
    let k = w.len() as f64;
    let mg: Vector3<f64> = w.iter().map(|x| x.gyro).sum::<Vector3<f64>>() / k;
    let ma: Vector3<f64> = w.iter().map(|x| x.accel).sum::<Vector3<f64>>() / k;
    let vg = w.iter().map(|x| (x.gyro - mg).norm_squared()).sum::<f64>() / (k - 1.0);
    let va = w.iter().map(|x| (x.accel - ma).norm_squared()).sum::<f64>() / (k - 1.0);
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
    (mg, ma, vg, va, dg, da)
}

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
