//! How an alignment of a recorded log is set up from the data and a few options: the
//! filter's white noise (grade preset, given densities, or the log's own Allan deviation),
//! the bias priors (given, else the grade's bias σ, else [`Priors::default`]), the filter
//! timing (from the sample rate) and the span to use (static detector).
//!
//! Every rule is a small function with its own test in `tests/policy.rs`;
//! [`config_for_log`] composes them. SI units throughout.

use nalgebra::Vector3;
use taraz_earth::Geodetic;
use taraz_imu::allan::{allan_deviation_white, AllanOptions};
use taraz_imu::detect::{
    attitude_change_of, detect_static, detect_static_summary, merge_quiet, motion_summary,
    vibration_summary, AttitudeChange, ChangeSide, DetectorOptions, MergeOptions, QuietGroup,
    StaticReport,
};
use taraz_imu::streaming::{BlockStats, StreamSummary};
use taraz_imu::{Grade, ImuErrorSpec, ImuLog, SensorErrors};
use taraz_sins::error_model::ImuNoise;

use crate::aligner::Method;
use crate::config::white_noise;
use crate::config::{AlignConfig, Mode, MotionPolicy, Priors};
use crate::error::AlignError;

fn imu_err(e: taraz_imu::ImuError) -> AlignError {
    AlignError::Imu(e.to_string())
}

/// White-noise densities seen in a log, per body axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DataNoise {
    /// Gyro white-noise density per axis, rad/√s (ARW).
    pub arw: [f64; 3],
    /// Accelerometer white-noise density per axis, m/s/√s (VRW).
    pub vrw: [f64; 3],
    /// True when every axis came from the Allan −1/2 slope (else some from σ·√dt).
    pub from_allan: bool,
    /// Set when a periodic component (a vibration) hides the white noise of some axis;
    /// the σ·√dt fallback of those axes is the vibration, not white noise.
    pub unresolved: Option<Unresolved>,
}

/// Axes whose white noise a periodic component hides (see [`DataNoise::unresolved`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Unresolved {
    /// Gyro axes x, y, z.
    pub gyro: [bool; 3],
    /// Accelerometer axes x, y, z.
    pub accel: [bool; 3],
    /// Largest τ (s) up to which the component shapes an Allan curve
    /// (`taraz_imu::allan::AllanCurve::oscillation_cutoff`).
    pub tau: f64,
}

impl std::fmt::Display for Unresolved {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let axes = |what: &str, v: &[bool; 3]| -> Option<String> {
            let a: String = (0..3)
                .filter(|&k| v[k])
                .map(|k| ["x", "y", "z"][k])
                .collect();
            (!a.is_empty()).then(|| format!("{what} {a}"))
        };
        let which: Vec<String> = [axes("gyro", &self.gyro), axes("accelerometer", &self.accel)]
            .into_iter()
            .flatten()
            .collect();
        write!(
            f,
            "a periodic component (vibration) dominates the Allan curve of {} (a tone's \
             nulls up to τ = {:.2} s, its 1/τ tail above a third of σ at every longer reliable \
             τ): the data cannot resolve the white noise",
            which.join(", "),
            self.tau
        )
    }
}

impl DataNoise {
    /// Largest axis of each sensor, as isotropic filter noise (conservative): (ARW, VRW).
    pub fn max(&self) -> (f64, f64) {
        let m = |v: &[f64; 3]| v.iter().copied().fold(0.0, f64::max);
        (m(&self.arw), m(&self.vrw))
    }
}

/// White-noise density of one axis of rate samples `x` at interval `dt`: the Allan
/// deviation's −1/2-slope fit (`true`), else — when the curve has no white region, e.g. a
/// short log — the sample σ·√dt (`false`, an upper bound: it includes every other noise).
pub fn white_density(x: &[f64], dt: f64) -> Result<(f64, bool), AlignError> {
    white_reading(x, dt).map(|(w, a, _)| (w, a))
}

/// [`white_density`] and, when the white noise is not resolved because a periodic
/// component shapes the Allan curve (`taraz_imu::allan::AllanCurve::oscillation_cutoff`),
/// the τ (s) it does so up to — not for a quantised output
/// ([`taraz_imu::detect::column_resolution`] > 0), whose pulse pattern is periodic at a
/// steady rate (the σ·√dt fallback then bounds quantisation and white noise together).
fn white_reading(x: &[f64], dt: f64) -> Result<(f64, bool, Option<f64>), AlignError> {
    let opts = AllanOptions::default();
    // only the points the white reading uses (bit-identical to the full curve's reading)
    let curve = allan_deviation_white(x, dt, &opts).map_err(imu_err)?;
    if let Some(w) = curve.noise_fit(opts.slope_tolerance).white {
        return Ok((w, true, None));
    }
    let n = x.len() as f64;
    let mean = x.iter().sum::<f64>() / n;
    let var = x.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / (n - 1.0).max(1.0);
    let cutoff = curve
        .oscillation_cutoff(opts.slope_tolerance)
        .filter(|_| taraz_imu::detect::column_resolution(x) == 0.0);
    Ok((var.sqrt() * dt.sqrt(), false, cutoff))
}

/// The densities of six columns (gyro x, y, z, accelerometer x, y, z) at interval `dt`.
fn data_noise(cols: [&[f64]; 6], dt: f64) -> Result<DataNoise, AlignError> {
    let mut out = DataNoise {
        arw: [0.0; 3],
        vrw: [0.0; 3],
        from_allan: true,
        unresolved: None,
    };
    let mut hidden = Unresolved {
        gyro: [false; 3],
        accel: [false; 3],
        tau: 0.0,
    };
    for k in 0..3 {
        let (g, ga, gc) = white_reading(cols[k], dt)?;
        let (a, aa, ac) = white_reading(cols[k + 3], dt)?;
        out.arw[k] = g;
        out.vrw[k] = a;
        out.from_allan &= ga && aa;
        hidden.gyro[k] = gc.is_some();
        hidden.accel[k] = ac.is_some();
        hidden.tau = [gc, ac].into_iter().flatten().fold(hidden.tau, f64::max);
    }
    if hidden.gyro.iter().chain(&hidden.accel).any(|h| *h) {
        out.unresolved = Some(hidden);
    }
    Ok(out)
}

/// White-noise densities of every axis of a log (see [`white_density`]); axes whose
/// white noise a vibration hides are named in [`DataNoise::unresolved`].
pub fn noise_from_data(log: &ImuLog) -> Result<DataNoise, AlignError> {
    let cols: Vec<Vec<f64>> = (0..6)
        .map(|k| {
            if k < 3 {
                log.gyro_axis(k)
            } else {
                log.accel_axis(k - 3)
            }
        })
        .collect();
    data_noise(
        [&cols[0], &cols[1], &cols[2], &cols[3], &cols[4], &cols[5]],
        log.dt,
    )
}

/// Samples of a span that [`noise_from_prefix`] reads by default: 2^18 (21.8 min at
/// 200 Hz, 12.6 MB of axis columns). White noise dominates the Allan deviation at short
/// τ; its −1/2-slope fit from N samples has a relative error ≈ 1/√N at τ = dt (0.2 %
/// here), so a longer span adds memory, not accuracy, to the white-noise density. (The fit
/// over several τ scatters more: on a 12 h log the prefix's per-axis density was within
/// 2.1 % of the whole log's, both within 1.2 % of the truth; docs/performance.md.)
pub const NOISE_PREFIX_SAMPLES: usize = 1 << 18;

/// [`noise_from_data`] on the first `cap` samples of a span (interval `dt`, s), in memory
/// bounded by `cap`: identical to `noise_from_data` when the span has at most `cap`
/// samples. Errors as [`white_density`].
pub fn noise_from_prefix<'a, I>(samples: I, dt: f64, cap: usize) -> Result<DataNoise, AlignError>
where
    I: IntoIterator<Item = &'a taraz_imu::ImuSample>,
{
    let mut p = NoisePrefix::new(cap);
    for s in samples.into_iter().take(cap) {
        p.push(s);
    }
    p.noise(dt)
}

/// The axis columns of the first `cap` samples of a stream, fed one sample at a time:
/// [`noise_from_prefix`] for a caller that reads the span from a file.
#[derive(Debug, Clone, Default)]
pub struct NoisePrefix {
    cols: [Vec<f64>; 6],
    cap: usize,
}

impl NoisePrefix {
    /// Keeps at most `cap` samples (e.g. [`NOISE_PREFIX_SAMPLES`]).
    pub fn new(cap: usize) -> Self {
        NoisePrefix {
            cols: Default::default(),
            cap,
        }
    }

    /// Adds the next sample (ignored once `cap` are held).
    pub fn push(&mut self, s: &taraz_imu::ImuSample) {
        if self.cols[0].len() >= self.cap {
            return;
        }
        for k in 0..3 {
            self.cols[k].push(s.gyro[k]);
            self.cols[k + 3].push(s.accel[k]);
        }
    }

    /// White-noise densities of the samples held (interval `dt`, s), as
    /// [`noise_from_data`]. Errors as [`white_density`].
    pub fn noise(&self, dt: f64) -> Result<DataNoise, AlignError> {
        let c = &self.cols;
        data_noise([&c[0], &c[1], &c[2], &c[3], &c[4], &c[5]], dt)
    }
}

/// 1σ of a preset's bias: the fixed part as its RMS over the axes, the turn-on σ and the
/// bias instability, root-sum-squared.
pub fn grade_bias_sigma(e: &SensorErrors) -> f64 {
    let fixed = e.bias.norm() / 3f64.sqrt();
    let gm = e.bias_instability.map_or(0.0, |g| g.sigma);
    (fixed * fixed + e.bias_sigma * e.bias_sigma + gm * gm).sqrt()
}

/// Bias priors: an explicit value (m/s², rad/s) wins, else the grade's bias σ
/// ([`grade_bias_sigma`], when > 0), else [`Priors::default`] (2000 µg, 10 °/h). The
/// velocity prior is the default's. Errors name the field when a value is not > 0.
pub fn priors_for(
    grade: Option<Grade>,
    accel_bias: Option<f64>,
    gyro_bias: Option<f64>,
) -> Result<Priors, AlignError> {
    let d = Priors::default();
    let spec = grade.map(ImuErrorSpec::preset);
    let from_grade = |f: fn(&ImuErrorSpec) -> f64| spec.as_ref().map(f).filter(|v| *v > 0.0);
    let a = accel_bias
        .or_else(|| from_grade(|s| grade_bias_sigma(&s.accel)))
        .unwrap_or(d.accel_bias);
    let g = gyro_bias
        .or_else(|| from_grade(|s| grade_bias_sigma(&s.gyro)))
        .unwrap_or(d.gyro_bias);
    for (name, v) in [("priors.accel_bias", a), ("priors.gyro_bias", g)] {
        if !(v.is_finite() && v > 0.0) {
            return Err(AlignError::Config(format!(
                "{name} must be finite and > 0 (got {v})"
            )));
        }
    }
    Ok(Priors {
        accel_bias: a,
        gyro_bias: g,
        velocity: d.velocity,
    })
}

/// Filter timing in samples (see [`timing_for`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Timing {
    /// Samples per covariance propagation.
    pub cov_interval: usize,
    /// Samples per measurement update.
    pub update_interval: usize,
    /// Samples per nominal step of the proposed method.
    pub nominal_interval: usize,
}

impl Timing {
    /// Sets the three intervals of `cfg`.
    pub fn apply(&self, cfg: &mut AlignConfig) {
        cfg.cov_interval = self.cov_interval;
        cfg.update_interval = self.update_interval;
        cfg.nominal_interval = self.nominal_interval;
    }
}

/// Filter timing from the sample rate: covariance propagation and updates once per
/// second of data (`round(rate)` samples, at least 1), nominal steps ten per covariance
/// step when the per-second count is a multiple of 10, else every sample (AlignConfig
/// requires the multiples).
pub fn timing_for(rate_hz: f64) -> Result<Timing, AlignError> {
    if !(rate_hz.is_finite() && rate_hz > 0.0) {
        return Err(AlignError::Config(format!(
            "sample rate must be finite and > 0 Hz (got {rate_hz})"
        )));
    }
    let per_s = (rate_hz.round() as usize).max(1);
    let nominal = if per_s % 10 == 0 { per_s / 10 } else { 1 };
    Ok(Timing {
        cov_interval: per_s,
        update_interval: per_s,
        nominal_interval: nominal,
    })
}

/// Where the filter's white noise comes from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum NoiseSource {
    /// A grade preset's white noise (its bias σ also sets the priors).
    Grade(Grade),
    /// Given densities: ARW (rad/√s), VRW (m/s/√s).
    Given {
        /// Gyro ARW, rad/√s.
        arw: f64,
        /// Accelerometer VRW, m/s/√s.
        vrw: f64,
    },
    /// The log's own Allan deviation ([`noise_from_data`]), largest axis.
    FromData,
}

/// Which rule set the noise (for the report).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum NoiseOrigin {
    /// A grade preset.
    Grade(Grade),
    /// Given densities.
    Given,
    /// The data's Allan −1/2 slope (every axis).
    Allan,
    /// The data's sample σ·√dt (some axis had no white region).
    SampleSigma,
}

/// Options of [`config_for_log`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LogOptions {
    /// Filter noise.
    pub noise: NoiseSource,
    /// Explicit accelerometer-bias prior 1σ, m/s².
    pub prior_accel_bias: Option<f64>,
    /// Explicit gyro-bias prior 1σ, rad/s.
    pub prior_gyro_bias: Option<f64>,
    /// Record the time history.
    pub record_history: bool,
    /// Grade whose bias σ sets the priors not given explicitly (whatever the noise
    /// source; a [`NoiseSource::Grade`] also sets them when this is `None`).
    pub prior_grade: Option<Grade>,
}

/// A configuration for a log and what went into it.
#[derive(Debug, Clone, PartialEq)]
pub struct LogSetup {
    /// The aligner configuration.
    pub config: AlignConfig,
    /// The white noise seen in the log (always computed, for the report).
    pub seen: DataNoise,
    /// Which rule set the filter noise.
    pub origin: NoiseOrigin,
}

/// The aligner configuration for `log` at `position` in `mode`: noise from
/// `opts.noise` (a grade's white noise, the given densities, or the data's largest
/// axis), priors from [`priors_for`] (the grade is the noise source's), timing from
/// [`timing_for`] at the log's rate `1/dt`. The result is validated.
pub fn config_for_log(
    log: &ImuLog,
    position: Geodetic,
    mode: Mode,
    opts: &LogOptions,
) -> Result<LogSetup, AlignError> {
    config_for_log_detected(log, None, position, mode, opts)
}

/// [`config_for_log`] reusing `report`, the static detector's report on this same `log`
/// with [`DetectorOptions::default`] (e.g. from [`require_static`]), instead of running
/// the detector again; `None` runs it. A report that does not fit `log`
/// ([`report_fits`]) is not used.
pub fn config_for_log_detected(
    log: &ImuLog,
    report: Option<&StaticReport>,
    position: Geodetic,
    mode: Mode,
    opts: &LogOptions,
) -> Result<LogSetup, AlignError> {
    let seen = noise_from_data(log)?;
    setup_from(seen, log.dt, position, mode, opts, |cfg| {
        raise_priors_with_report(cfg, log, report)
    })
}

/// True when `report` can be the static detector's report on `log`: its windows start at
/// sample 0 and end at the last sample, and its interval bounds are the log's time
/// stamps. A cheap guard against a report of another span (it does not re-check the
/// statistics).
pub fn report_fits(report: &StaticReport, log: &ImuLog) -> bool {
    let n = log.len();
    let bounds = |q: &taraz_imu::detect::Interval| {
        q.first < q.end
            && q.end <= n
            && log.samples[q.first].t == q.start
            && log.samples[q.end - 1].t + log.dt == q.stop
    };
    report.windows.first().is_some_and(|w| w.first == 0)
        && report.windows.last().is_some_and(|w| w.end == n)
        && report.quiet.iter().chain(&report.disturbed).all(bounds)
}

/// [`config_for_log`] for a span known through its one-pass [`StreamSummary`]
/// (interval `dt`, s) and the white noise `seen` in it ([`NoisePrefix::noise`]): priors
/// raised by [`raise_priors_to_summary`], everything else the same rules.
pub fn config_for_summary(
    summary: &StreamSummary,
    dt: f64,
    seen: DataNoise,
    position: Geodetic,
    mode: Mode,
    opts: &LogOptions,
) -> Result<LogSetup, AlignError> {
    setup_from(seen, dt, position, mode, opts, |cfg| {
        raise_priors_to_summary(cfg, summary, dt)
    })
}

/// The rules of [`config_for_log`] given the noise seen, the interval `dt` (s) and how
/// the priors are raised to the data.
fn setup_from(
    seen: DataNoise,
    dt: f64,
    position: Geodetic,
    mode: Mode,
    opts: &LogOptions,
    raise_priors: impl FnOnce(&mut AlignConfig),
) -> Result<LogSetup, AlignError> {
    let (noise, origin, grade): (ImuNoise, NoiseOrigin, Option<Grade>) = match opts.noise {
        NoiseSource::Grade(g) => {
            let s = ImuErrorSpec::preset(g);
            (
                white_noise(s.gyro.white, s.accel.white)?,
                NoiseOrigin::Grade(g),
                Some(g),
            )
        }
        NoiseSource::Given { arw, vrw } => {
            for (name, v) in [("noise.arw", arw), ("noise.vrw", vrw)] {
                if !(v.is_finite() && v > 0.0) {
                    return Err(AlignError::Config(format!(
                        "{name} must be finite and > 0 (got {v})"
                    )));
                }
            }
            (white_noise(arw, vrw)?, NoiseOrigin::Given, None)
        }
        NoiseSource::FromData => {
            if let Some(why) = &seen.unresolved {
                return Err(AlignError::Config(format!(
                    "noise from the data: {why}; give the white noise with --arw and --vrw \
                     (datasheet densities, °/√h and m/s/√h)"
                )));
            }
            let (arw, vrw) = seen.max();
            // Noise at rounding level (a constant log: 1e-6 °/√h, 1e-6 m/s/√h are 1000×
            // below navigation grade) is no noise: 0, refused below.
            let none_below = |v: f64, floor: f64| if v > floor { v } else { 0.0 };
            let arw = none_below(arw, 1e-6 * taraz_imu::units::DEG_PER_SQRT_H);
            let vrw = none_below(vrw, 1e-6 * taraz_imu::units::MPS_PER_SQRT_H);
            for (what, v, flags) in [("gyro", arw, "--arw"), ("accelerometer", vrw, "--vrw")] {
                if !(v.is_finite() && v > 0.0) {
                    return Err(AlignError::Config(format!(
                        "the {what} output of the log is constant (no white noise to take the \
                         filter noise from: an output quantised coarser than its signal?); give \
                         the noise with --arw and --vrw ({flags} from the datasheet)"
                    )));
                }
            }
            let origin = if seen.from_allan {
                NoiseOrigin::Allan
            } else {
                NoiseOrigin::SampleSigma
            };
            (white_noise(arw, vrw)?, origin, None)
        }
    };
    let mut config = AlignConfig::new(position, mode, noise);
    let grade = opts.prior_grade.or(grade);
    config.priors = priors_for(grade, opts.prior_accel_bias, opts.prior_gyro_bias)?;
    raise_priors(&mut config);
    config.record_history = opts.record_history;
    timing_for(1.0 / dt)?.apply(&mut config);
    config.validate()?;
    Ok(LogSetup {
        config,
        seen,
        origin,
    })
}

/// Bias priors never below what the data shows. At rest a gyro axis reads its bias plus
/// a projection of the Earth rate (|·| ≤ Ω), so `|b_g,i| ≥ |ω̄_i| − Ω`; the accelerometers
/// read gravity, so the bias norm is at least `| |f̄| − g |`. A prior σ below these lower
/// bounds claims a sensor better than the log proves (on the ADIS16405 fixture the default
/// 10 °/h against a ≈ 1470 °/h bias made the traditional aligner's NIS 166 on 6 dof).
///
/// The bounds hold at rest only: on a log with motion (turns between positions) they are
/// taken over each quiet span of the static detector (the largest), the whole log when it
/// has none (sway: the oscillation averages out).
pub fn raise_priors_to_data(cfg: &mut AlignConfig, log: &ImuLog) {
    raise_priors_with_report(cfg, log, None)
}

/// [`raise_priors_to_data`] with the detector's report on `log` when the caller has it
/// (used only when it [`report_fits`] the log; else the detector runs).
fn raise_priors_with_report(cfg: &mut AlignConfig, log: &ImuLog, report: Option<&StaticReport>) {
    let omega = cfg.earth.omega_ie;
    let g = cfg.earth.gravity(cfg.position.lat, cfg.position.height);
    let floors = |s: &[taraz_imu::ImuSample]| {
        let k = s.len().max(1) as f64;
        let w = s.iter().fold(nalgebra::Vector3::zeros(), |a, x| a + x.gyro) / k;
        let f = s
            .iter()
            .fold(nalgebra::Vector3::zeros(), |a, x| a + x.accel)
            / k;
        bias_floors(&w, &f, omega, g)
    };
    let fresh;
    let report = match report.filter(|r| report_fits(r, log)) {
        Some(r) => Ok(r),
        None => {
            fresh = detect_static(log, &DetectorOptions::default());
            fresh.as_ref()
        }
    };
    let spans: Vec<(f64, f64)> = match report {
        Ok(r) if !r.disturbed.is_empty() && !r.quiet.is_empty() => r
            .quiet
            .iter()
            .map(|q| floors(&log.samples[q.first..q.end]))
            .collect(),
        _ if log.samples.is_empty() => return,
        _ => vec![floors(&log.samples)],
    };
    raise_to_floors(cfg, &spans);
}

/// Lower bounds (gyro, accelerometer) on the bias size from the means of an at-rest span.
fn bias_floors(w: &Vector3<f64>, f: &Vector3<f64>, omega: f64, g: f64) -> (f64, f64) {
    let gyro = w
        .iter()
        .map(|x| (x.abs() - omega).max(0.0))
        .fold(0.0, f64::max);
    (gyro, (f.norm() - g).abs())
}

/// [`raise_priors_to_data`] from a one-pass [`StreamSummary`] of the log (interval `dt`,
/// s): the quiet spans of [`detect_static_summary`] and their merged means, so the
/// priors equal the in-memory ones to the rounding of the running means. Falls back to
/// the whole-stream means when the detector cannot run on these blocks.
pub fn raise_priors_to_summary(cfg: &mut AlignConfig, summary: &StreamSummary, dt: f64) {
    let omega = cfg.earth.omega_ie;
    let g = cfg.earth.gravity(cfg.position.lat, cfg.position.height);
    let Some(total) = summary.total() else {
        return;
    };
    let floors = |b: &BlockStats| bias_floors(&b.mean_gyro, &b.mean_accel, omega, g);
    let spans: Vec<(f64, f64)> =
        match detect_static_summary(summary, dt, &DetectorOptions::default()) {
            Ok(r) if !r.disturbed.is_empty() && !r.quiet.is_empty() => r
                .quiet
                .iter()
                .filter_map(|q| summary.span_stats(q.first, q.end))
                .map(|b| floors(&b))
                .collect(),
            _ => vec![floors(total)],
        };
    raise_to_floors(cfg, &spans);
}

fn raise_to_floors(cfg: &mut AlignConfig, spans: &[(f64, f64)]) {
    let gyro_floor = spans.iter().map(|s| s.0).fold(0.0, f64::max);
    let accel_floor = spans.iter().map(|s| s.1).fold(0.0, f64::max);
    if gyro_floor.is_finite() && gyro_floor > cfg.priors.gyro_bias {
        cfg.priors.gyro_bias = gyro_floor;
    }
    if accel_floor.is_finite() && accel_floor > cfg.priors.accel_bias {
        cfg.priors.accel_bias = accel_floor;
    }
}

/// The span of a log the static detector accepts (sample indices `first..end`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StaticSpan {
    /// First sample.
    pub first: usize,
    /// One past the last sample.
    pub end: usize,
    /// True when the whole log is quiet.
    pub whole: bool,
}

/// Runs `taraz_imu`'s static detector (thresholds from the data) on `log`: a quiet log is
/// used whole; a disturbed one is refused with [`AlignError::Moving`] (the first disturbed
/// interval) under [`MotionPolicy::Refuse`], or cut to the longest quiet span under
/// [`MotionPolicy::TrimToQuiet`] ([`AlignError::Degenerate`] when there is none) — the
/// rule of [`crate::align_log`], for callers that run several methods over the span.
pub fn static_span(log: &ImuLog, motion: MotionPolicy) -> Result<StaticSpan, AlignError> {
    let report = detect_static(log, &DetectorOptions::default()).map_err(imu_err)?;
    match (report.disturbed.first(), motion) {
        (None, _) => Ok(StaticSpan {
            first: 0,
            end: log.len(),
            whole: true,
        }),
        (Some(m), MotionPolicy::Refuse) => Err(AlignError::Moving {
            start: m.start,
            end: m.stop,
        }),
        (Some(_), MotionPolicy::TrimToQuiet) => match report.longest_quiet {
            Some(q) => Ok(StaticSpan {
                first: q.first,
                end: q.end,
                whole: false,
            }),
            None => Err(AlignError::Degenerate(
                "the static detector found no quiet span".into(),
            )),
        },
    }
}

/// Smallest turn about the vertical (rad) between two static positions for `auto` to
/// pick a position method: 45°. Two positions of T seconds each Δψ apart give heading
/// information 2T·sin²(Δψ/2)·(Ω cos L/ARW)² with the horizontal gyro bias separated
/// (docs/aligners.md, multi-position): the heading σ is 1/sin(Δψ/2) × the half turn's,
/// 2.6× at 45°.
pub const MIN_POSITION_TURN: f64 = 45.0 * taraz_imu::units::DEG;

/// Largest departure of a turn from 180° (rad) for `auto` to call two positions a
/// two-position log (20°: heading σ within 1/sin(80°) = 1.015× the half turn's); other
/// turns, or more positions, make it multi-position.
pub const HALF_TURN_TOLERANCE: f64 = 20.0 * taraz_imu::units::DEG;

/// Smallest fraction of a turn's rotation that must be about the vertical (cos 30°):
/// a turn with more tilt is not a position change about the vertical.
const VERTICAL_FRACTION: f64 = 0.866_025_403_784_438_6;

/// Static positions of a log joined by turns about the vertical (see [`static_positions`]).
#[derive(Debug, Clone, PartialEq)]
pub struct PositionPlan {
    /// Each position's quiet time span (first start, last stop), s, in time order.
    pub spans: Vec<(f64, f64)>,
    /// Turn about the vertical from each position to the next, rad: the heading change
    /// (positive clockwise seen from above, about down).
    pub turns: Vec<f64>,
}

impl PositionPlan {
    /// The position method for the plan: two-position for two positions joined by a turn
    /// within [`HALF_TURN_TOLERANCE`] of 180°, else multi-position.
    pub fn method(&self) -> Method {
        let half = |t: &f64| (t.abs() - std::f64::consts::PI).abs() <= HALF_TURN_TOLERANCE;
        if self.spans.len() == 2 && self.turns.iter().all(half) {
            Method::TwoPosition
        } else {
            Method::MultiPosition
        }
    }
}

/// The static positions `auto` sees: the quiet groups of [`merge_quiet`] (default
/// options: spans ≥ 10 s, joined across bursts ≤ 10 s without an attitude change) in time
/// order, when there are at least two and every pair of neighbours is joined by a turn
/// of at least [`MIN_POSITION_TURN`] about the vertical, at least cos 30° of the whole
/// rotation ([`taraz_imu::detect::gap_rotation`]); else `None`.
pub fn static_positions(
    log: &ImuLog,
    report: &StaticReport,
) -> Result<Option<PositionPlan>, AlignError> {
    let mut groups = merge_quiet(log, report, &MergeOptions::default()).map_err(imu_err)?;
    if groups.len() < 2 {
        return Ok(None);
    }
    groups.sort_by(|a, b| a.spans[0].start.total_cmp(&b.spans[0].start));
    let mut turns = Vec::new();
    for p in groups.windows(2) {
        let (a, b) = (&p[0].spans[p[0].spans.len() - 1], &p[1].spans[0]);
        let (rot, up) = taraz_imu::detect::gap_rotation(log, a, b);
        let about_down = -rot.dot(&up);
        if about_down.abs() < MIN_POSITION_TURN || about_down.abs() < VERTICAL_FRACTION * rot.norm()
        {
            return Ok(None);
        }
        turns.push(about_down);
    }
    Ok(Some(PositionPlan {
        spans: groups
            .iter()
            .map(|g| (g.spans[0].start, g.spans[g.spans.len() - 1].stop))
            .collect(),
        turns,
    }))
}

/// The methods a `--method` name stands for, and why: a method name is that method;
/// `all` is the static methods ([`Method::STATIC`]); `auto` runs the static detector and
/// picks the proposed method for a static log; two- or multi-position
/// ([`PositionPlan::method`]) when it sees static positions joined by turns about the
/// vertical ([`static_positions`]); else the moving-base [`Method::Inertial`] (sway,
/// vibration, motion throughout). The reason names what the detector saw. Unknown names
/// are a configuration error listing the accepted ones.
pub fn methods_for(name: &str, log: &ImuLog) -> Result<(Vec<Method>, String), AlignError> {
    if let Some(m) = Method::from_name(name) {
        return Ok((vec![m], format!("--method {name}")));
    }
    match name {
        "all" => Ok((Method::STATIC.to_vec(), "all static methods".into())),
        "auto" => {
            let report = detect_static(log, &DetectorOptions::default()).map_err(imu_err)?;
            if report.is_static() {
                return Ok((
                    vec![Method::Proposed],
                    "auto: the static detector finds the whole log quiet".into(),
                ));
            }
            if let Some(plan) = static_positions(log, &report)? {
                let m = plan.method();
                let spans: Vec<String> = plan
                    .spans
                    .iter()
                    .map(|(a, b)| format!("{a:.1}–{b:.1} s"))
                    .collect();
                let turns: Vec<String> = plan
                    .turns
                    .iter()
                    .map(|t| format!("{:.1}°", t / taraz_imu::units::DEG))
                    .collect();
                return Ok((
                    vec![m],
                    format!(
                        "auto: the static detector finds {} static positions ({}) joined by \
                         turns of {} about the vertical (≥ {:.0}°): {} method",
                        plan.spans.len(),
                        spans.join(", "),
                        turns.join(", "),
                        MIN_POSITION_TURN / taraz_imu::units::DEG,
                        m.name()
                    ),
                ));
            }
            let moving: f64 = report.disturbed.iter().map(|d| d.stop - d.start).sum();
            Ok((
                vec![Method::Inertial],
                format!(
                    "auto: the static detector finds motion in {moving:.1} s of {:.1} s ({}): \
                     moving-base method",
                    log.duration(),
                    describe_motion(log, &report)
                ),
            ))
        }
        _ => Err(AlignError::Config(format!(
            "unknown method `{name}`: use one of {}, all, auto",
            Method::ALL.map(|m| m.name()).join(", ")
        ))),
    }
}

/// The grade the data look like (see [`estimate_grade`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GradeEstimate {
    /// The worse of [`Self::by_noise`] and [`Self::by_bias`].
    pub grade: Grade,
    /// The preset whose gyro white noise is nearest (log scale) to the data's.
    pub by_noise: Grade,
    /// The best preset whose gyro bias (5σ) covers the data's lower bound on the bias.
    pub by_bias: Grade,
    /// Gyro white-noise density seen (first differences, largest axis), rad/√s.
    pub arw: f64,
    /// Accelerometer white-noise density seen (the same), m/s/√s.
    pub vrw: f64,
    /// Lower bound on the gyro bias, max over the axes of |ω̄_i| − Ω, rad/s (≥ 0).
    pub gyro_bias_floor: f64,
    /// Lower bound on the accelerometer bias, | |f̄| − g |, m/s² (g of the site).
    pub accel_bias_floor: f64,
}

/// White-noise densities (gyro, accelerometer; largest axis) from first differences,
/// Var(x_{k+1} − x_k) = 2σ², density σ·√dt: blind to smooth motion and to the biases.
pub fn diff_density(log: &ImuLog) -> (f64, f64) {
    let n = log.len().max(2) as f64 - 1.0;
    let mut g = Vector3::zeros();
    let mut a = Vector3::zeros();
    for p in log.samples.windows(2) {
        g += (p[1].gyro - p[0].gyro).map(|x| x * x);
        a += (p[1].accel - p[0].accel).map(|x| x * x);
    }
    let d = |v: Vector3<f64>| (v.max() / (2.0 * n)).sqrt() * log.dt.sqrt();
    (d(g), d(a))
}

/// The grade of the sensor from the data alone: its gyro white noise (nearest preset on a
/// log scale: boundaries at the geometric means of neighbouring presets' ARW) and its
/// bias size (the best preset whose 5σ gyro bias covers the lower bound |ω̄_i| − Ω less 3σ
/// of the mean's white noise); the reported grade is the worse of the two. At rest only;
/// `omega_ie` the Earth rate (rad/s), `gravity` the site's normal gravity (m/s²).
pub fn estimate_grade(log: &ImuLog, omega_ie: f64, gravity: f64) -> GradeEstimate {
    let (arw, vrw) = diff_density(log);
    let (w, f) = (
        log.mean_gyro().unwrap_or_default(),
        log.mean_accel().unwrap_or_default(),
    );
    grade_from(arw, vrw, &w, &f, log.duration(), omega_ie, gravity)
}

/// [`diff_density`] from a one-pass [`StreamSummary`] (interval `dt`, s): bit-identical
/// (the same sums in the same order).
pub fn diff_density_summary(summary: &StreamSummary, dt: f64) -> (f64, f64) {
    let n = summary.len().max(2) as f64 - 1.0;
    let (g, a) = summary.diff2_axes();
    let d = |v: Vector3<f64>| (v.max() / (2.0 * n)).sqrt() * dt.sqrt();
    (d(g), d(a))
}

/// [`estimate_grade`] from a one-pass [`StreamSummary`] (interval `dt`, s):
/// bit-identical to the in-memory estimate.
pub fn estimate_grade_summary(
    summary: &StreamSummary,
    dt: f64,
    omega_ie: f64,
    gravity: f64,
) -> GradeEstimate {
    let (arw, vrw) = diff_density_summary(summary, dt);
    let (w, f) = summary.means().unwrap_or_default();
    let duration = summary.total().map_or(0.0, |t| t.t[1] - t.t[0] + dt);
    grade_from(arw, vrw, &w, &f, duration, omega_ie, gravity)
}

fn grade_from(
    arw: f64,
    vrw: f64,
    w: &Vector3<f64>,
    f: &Vector3<f64>,
    duration: f64,
    omega_ie: f64,
    gravity: f64,
) -> GradeEstimate {
    let presets: Vec<(Grade, f64, f64)> = Grade::ALL
        .iter()
        .map(|&g| {
            let s = g.spec();
            (g, s.gyro.white, grade_bias_sigma(&s.gyro))
        })
        .collect();
    let mut by_noise = presets[presets.len() - 1].0;
    for w in presets.windows(2) {
        if arw <= (w[0].1 * w[1].1).sqrt() {
            by_noise = w[0].0;
            break;
        }
    }
    let omega = omega_ie;
    let gyro_bias_floor = w
        .iter()
        .map(|x| (x.abs() - omega).max(0.0))
        .fold(0.0, f64::max);
    let noise = arw / duration.max(1e-9).sqrt();
    let by_bias = presets
        .iter()
        .find(|p| 5.0 * p.2 >= gyro_bias_floor - 3.0 * noise)
        .map_or(presets[presets.len() - 1].0, |p| p.0);
    let rank = |g: Grade| Grade::ALL.iter().position(|x| *x == g).unwrap_or(0);
    let grade = if rank(by_bias) > rank(by_noise) {
        by_bias
    } else {
        by_noise
    };
    GradeEstimate {
        grade,
        by_noise,
        by_bias,
        arw,
        vrw,
        gyro_bias_floor,
        accel_bias_floor: (f.norm() - gravity).abs(),
    }
}

/// How the quiet span(s) of a log are chosen (see [`choose_span`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpanOptions {
    /// Shortest quiet span kept, s (`--min-quiet`).
    pub min_quiet: f64,
    /// Longest disturbed gap two spans are joined across, s.
    pub max_gap: f64,
}

impl Default for SpanOptions {
    fn default() -> Self {
        let m = MergeOptions::default();
        SpanOptions {
            min_quiet: m.min_quiet,
            max_gap: m.max_gap,
        }
    }
}

/// What the static detector found and which quiet span(s) to use.
#[derive(Debug, Clone, PartialEq)]
pub struct SpanChoice {
    /// The detector's report (every quiet and disturbed interval, the thresholds).
    pub report: StaticReport,
    /// Quiet groups (spans joined across short bursts without an attitude change),
    /// longest first; the first is the one to use.
    pub groups: Vec<QuietGroup>,
    /// True when the whole log is quiet.
    pub whole: bool,
}

/// A sentence of what the gyros did and how much of the log was quiet: for a log the
/// vibration test flagged (at least half of the disturbed windows), the tones of
/// [`vibration_summary`] (frequency, angle amplitude, rate amplitude) and the lag-1
/// autocorrelation against its limit; else the rate amplitude, dominant period and steady
/// rate of [`motion_summary`].
pub fn describe_motion(log: &ImuLog, report: &StaticReport) -> String {
    let quiet = report.quiet_fraction(log.len()) * log.duration();
    let disturbed = report.windows.iter().filter(|w| w.disturbed).count();
    let vibrating = report.windows.iter().filter(|w| w.vibrating).count();
    let deg = taraz_imu::units::DEG;
    let vibration = (disturbed > 0 && 2 * vibrating >= disturbed)
        .then(|| vibration_summary(log))
        .flatten()
        .filter(|v| !v.tones.is_empty());
    let mut s = match (vibration, motion_summary(log)) {
        (Some(v), _) => {
            let tones: Vec<String> = v
                .tones
                .iter()
                .map(|t| {
                    format!(
                        "{:.1} Hz ±{:.4}° (±{:.3} °/s)",
                        t.frequency,
                        t.angle_amplitude / deg,
                        t.rate_amplitude / deg
                    )
                })
                .collect();
            format!(
                "the gyros vibrate at {} on body {} (lag-1 autocorrelation {:.2} > {:.2} in \
                 {vibrating} of {} windows)",
                tones.join(", "),
                ["x", "y", "z"][v.axis],
                report.median_gyro_corr(),
                report.vibration_limit.unwrap_or(f64::NAN),
                report.windows.len()
            )
        }
        (None, Some(m)) => {
            let period = m
                .dominant_period
                .map_or("no dominant period".to_string(), |p| {
                    format!("dominant period {p:.1} s")
                });
            format!(
                "the gyros swing by ±{:.3} °/s on body {} ({period}; mean rate {:.3} °/s)",
                m.rate_amplitude / deg,
                ["x", "y", "z"][m.axis],
                m.mean_rate / deg
            )
        }
        (None, None) => "too few samples to describe".to_string(),
    };
    s.push_str(&format!(
        ", {} disturbed interval(s), {quiet:.1} s of {:.1} s quiet",
        report.disturbed.len(),
        log.duration()
    ));
    s
}

/// Runs the static detector (thresholds from the data) and groups its quiet spans
/// ([`merge_quiet`]: spans shorter than `min_quiet` dropped, neighbours joined across
/// bursts of at most `max_gap` when the attitude did not change). A log with no quiet
/// span of `min_quiet` seconds is refused with [`AlignError::MovingThroughout`], saying
/// what the gyros showed.
pub fn choose_span(log: &ImuLog, opts: &SpanOptions) -> Result<SpanChoice, AlignError> {
    let report = detect_static(log, &DetectorOptions::default()).map_err(imu_err)?;
    let merge = span_merge_options(&report, opts);
    let groups = merge_quiet(log, &report, &merge).map_err(imu_err)?;
    span_choice(report, groups).map_err(|report| AlignError::MovingThroughout {
        what: no_quiet_span(opts, &describe_motion(log, &report)),
    })
}

/// The merge options of [`choose_span`]: `opts`, with every quiet span kept when the
/// whole log is quiet.
fn span_merge_options(report: &StaticReport, opts: &SpanOptions) -> MergeOptions {
    MergeOptions {
        min_quiet: if report.is_static() {
            0.0
        } else {
            opts.min_quiet
        },
        max_gap: opts.max_gap,
        ..MergeOptions::default()
    }
}

/// The [`SpanChoice`] of the groups, or the report back when there is none.
fn span_choice(
    report: StaticReport,
    groups: Vec<QuietGroup>,
) -> Result<SpanChoice, Box<StaticReport>> {
    if groups.is_empty() {
        return Err(Box::new(report));
    }
    let whole = report.is_static();
    Ok(SpanChoice {
        report,
        groups,
        whole,
    })
}

fn no_quiet_span(opts: &SpanOptions, motion: &str) -> String {
    format!("no quiet span of {} s or more: {motion}", opts.min_quiet)
}

/// A refusal whose message describes the motion ([`describe_motion`]), which needs the
/// samples: a caller holding only a [`StreamSummary`] reads the log to phrase it.
#[derive(Debug, Clone, PartialEq)]
pub struct NeedsSamples(pub Box<StaticReport>);

/// The refusal of a disturbed log under [`MotionPolicy::Refuse`]: when less than half of
/// it is quiet, [`AlignError::MovingThroughout`] describing the motion, else
/// [`AlignError::Moving`] naming the first disturbed interval.
pub fn refusal(log: &ImuLog, report: &StaticReport) -> Option<AlignError> {
    refusal_of(report, log.len()).map(|r| {
        r.unwrap_or_else(|_| AlignError::MovingThroughout {
            what: describe_motion(log, report),
        })
    })
}

/// [`refusal`] from the report of `n` samples alone: `Err(())` when the message must
/// describe the motion.
fn refusal_of(report: &StaticReport, n: usize) -> Option<Result<AlignError, ()>> {
    let first = report.disturbed.first()?;
    if report.quiet_fraction(n) < 0.5 {
        Some(Err(()))
    } else {
        Some(Ok(AlignError::Moving {
            start: first.start,
            end: first.stop,
        }))
    }
}

/// Runs the static detector on a log to be used whole: `Err` with [`refusal`] when any
/// window is disturbed, else the report.
pub fn require_static(log: &ImuLog) -> Result<StaticReport, AlignError> {
    let report = detect_static(log, &DetectorOptions::default()).map_err(imu_err)?;
    match refusal(log, &report) {
        Some(e) => Err(e),
        None => Ok(report),
    }
}

/// [`require_static`] on a one-pass [`StreamSummary`] (interval `dt`, s): the outer
/// error is the detector's or [`refusal`]'s; `Ok(Err(NeedsSamples))` when the refusal
/// describes the motion (the caller reads the samples for [`refusal`]).
pub fn require_static_summary(
    summary: &StreamSummary,
    dt: f64,
) -> Result<Result<StaticReport, NeedsSamples>, AlignError> {
    let report =
        detect_static_summary(summary, dt, &DetectorOptions::default()).map_err(imu_err)?;
    match refusal_of(&report, summary.len()) {
        Some(Ok(e)) => Err(e),
        Some(Err(())) => Ok(Err(NeedsSamples(Box::new(report)))),
        None => Ok(Ok(report)),
    }
}

/// Several given windows (sample ranges `first..end` of `log`, in time order) as one
/// group: refused with [`AlignError::Config`] when two consecutive windows differ in
/// attitude ([`taraz_imu::detect::attitude_change`] above its noise thresholds) or
/// overlap.
pub fn windows_group(log: &ImuLog, windows: &[(usize, usize)]) -> Result<QuietGroup, AlignError> {
    let spans: Vec<taraz_imu::detect::Interval> = windows
        .iter()
        .map(|&(first, end)| taraz_imu::detect::Interval {
            first,
            end,
            start: log.samples[first].t,
            stop: log.samples[end - 1].t + log.dt,
        })
        .collect();
    let m = MergeOptions::default();
    group_windows(spans, |_, a, b| {
        taraz_imu::detect::attitude_change(log, a, b, m.false_alarm, m.margin).map_err(imu_err)
    })
}

/// The checks of [`windows_group`] on `spans`, `change(k, a, b)` the attitude change
/// from window `k` (`a`) to window `k + 1` (`b`), asked only when they do not overlap.
fn group_windows(
    spans: Vec<taraz_imu::detect::Interval>,
    mut change: impl FnMut(
        usize,
        &taraz_imu::detect::Interval,
        &taraz_imu::detect::Interval,
    ) -> Result<AttitudeChange, AlignError>,
) -> Result<QuietGroup, AlignError> {
    let mut joins = Vec::new();
    for (k, p) in spans.windows(2).enumerate() {
        if p[1].first < p[0].end {
            return Err(AlignError::Config(format!(
                "windows {} and {} overlap; give them in time order without overlap",
                k + 1,
                k + 2
            )));
        }
        let c = change(k, &p[0], &p[1])?;
        if !c.unchanged() {
            return Err(AlignError::Config(format!(
                "windows {} and {} differ in attitude (tilt {:.4}°, threshold {:.4}°; rotation between them {:.4}°, threshold {:.4}°): they cannot be used together — align each on its own",
                k + 1,
                k + 2,
                c.tilt / taraz_imu::units::DEG,
                c.tilt_threshold / taraz_imu::units::DEG,
                c.rotation / taraz_imu::units::DEG,
                c.rotation_threshold / taraz_imu::units::DEG
            )));
        }
        joins.push(c);
    }
    Ok(QuietGroup { spans, joins })
}

// ---------------------------------------------------------------------------------------
// Span choice from a one-pass summary (a file read twice; see docs/performance.md,
// "Memory"). The attitude change across a gap needs the rotation integrated over the
// gap's samples with the two spans' mean rate removed: the spans' statistics come from
// the summary, the rotation from a pass over the gap ([`GapRotation`]).

/// A quiet span (or a given window) with its statistics.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpanStats {
    /// Where the span lies.
    pub span: taraz_imu::detect::Interval,
    /// Its statistics (means, first-difference sums).
    pub stats: BlockStats,
}

/// The rotation integrated over the samples of a gap (`first..end`, indices of the log)
/// between two spans, ω̄ of the spans removed, one sample at a time:
/// `q ← q · exp((ω_k − ω̄) dt)` as in [`taraz_imu::detect::attitude_change`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GapRotation {
    /// First sample of the gap.
    pub first: usize,
    /// One past its last sample.
    pub end: usize,
    w_ref: Vector3<f64>,
    dt: f64,
    q: nalgebra::UnitQuaternion<f64>,
}

impl GapRotation {
    /// The gap between spans `a` and `b` (a before b) of a log with interval `dt` (s).
    pub fn between(a: &SpanStats, b: &SpanStats, dt: f64) -> Self {
        let (na, nb) = (a.stats.n as f64, b.stats.n as f64);
        GapRotation {
            first: a.span.end,
            end: b.span.first,
            w_ref: (a.stats.mean_gyro * na + b.stats.mean_gyro * nb) / (na + nb),
            dt,
            q: nalgebra::UnitQuaternion::identity(),
        }
    }

    /// Adds sample `index` of the log (ignored outside the gap; call in sample order).
    pub fn push(&mut self, index: usize, s: &taraz_imu::ImuSample) {
        if (self.first..self.end).contains(&index) {
            self.q *= nalgebra::UnitQuaternion::from_scaled_axis((s.gyro - self.w_ref) * self.dt);
        }
    }

    /// Rotation angle so far, rad.
    pub fn angle(&self) -> f64 {
        self.q.angle()
    }
}

/// [`taraz_imu::detect::attitude_change`] from the two spans' statistics and the gap's
/// rotation (same formulas: tilt of the mean specific force, rotation over the gap, χ²
/// thresholds from the first-difference noise; equal to rounding).
pub fn attitude_change_summary(
    a: &SpanStats,
    b: &SpanStats,
    gap: &GapRotation,
    false_alarm: f64,
    margin: f64,
) -> Result<AttitudeChange, AlignError> {
    if !(false_alarm.is_finite() && false_alarm > 0.0 && false_alarm < 0.5) {
        return Err(AlignError::Config(format!(
            "false_alarm must be in (0, 0.5) (got {false_alarm})"
        )));
    }
    if !(margin.is_finite() && margin >= 1.0) {
        return Err(AlignError::Config(format!(
            "margin must be a factor >= 1 (got {margin})"
        )));
    }
    // per-axis first-difference variance, Σ|Δx|² / (6 (n − 1))
    let side = |s: &BlockStats| {
        let k = (s.n.max(2) - 1) as f64;
        ChangeSide {
            n: s.n as f64,
            diff_var: (s.diff2_gyro / (6.0 * k), s.diff2_accel / (6.0 * k)),
            mean_accel: s.mean_accel,
        }
    };
    attitude_change_of(
        &side(&a.stats),
        &side(&b.stats),
        gap.angle(),
        (gap.end - gap.first) as f64,
        gap.dt,
        false_alarm,
        margin,
    )
    .map_err(|e| AlignError::Config(format!("false_alarm {false_alarm}: {e}")))
}

/// The first stage of [`choose_span`] on a one-pass [`StreamSummary`] (interval `dt`,
/// s): the detector's report, the quiet spans [`merge_quiet`] would consider with their
/// statistics, and the gaps between neighbours short enough to be joined, whose
/// rotations the caller integrates in a pass over the log ([`GapRotation::push`]) before
/// [`choose_span_summary`].
#[derive(Debug, Clone, PartialEq)]
pub struct SpanPlan {
    /// The detector's report.
    pub report: StaticReport,
    /// The quiet spans kept (long enough), in time order.
    pub spans: Vec<SpanStats>,
    /// `gaps[k]`: the gap from span `k` to span `k + 1`, `None` when longer than
    /// `max_gap` (never joined).
    pub gaps: Vec<Option<GapRotation>>,
    merge: MergeOptions,
}

/// Plans [`choose_span`] on a summary (see [`SpanPlan`]).
pub fn plan_span_summary(
    summary: &StreamSummary,
    dt: f64,
    opts: &SpanOptions,
) -> Result<SpanPlan, AlignError> {
    let report =
        detect_static_summary(summary, dt, &DetectorOptions::default()).map_err(imu_err)?;
    let merge = span_merge_options(&report, opts);
    for (name, v) in [("max_gap", merge.max_gap), ("min_quiet", merge.min_quiet)] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(imu_err(taraz_imu::ImuError::param(
                name,
                v,
                "a duration >= 0 s",
            )));
        }
    }
    let mut spans = Vec::new();
    for q in report
        .quiet
        .iter()
        .filter(|q| q.duration() >= merge.min_quiet && q.end - q.first >= 2)
    {
        let stats = summary.span_stats(q.first, q.end).ok_or_else(|| {
            AlignError::Imu(format!(
                "quiet span {}..{} is not held by the summary",
                q.first, q.end
            ))
        })?;
        spans.push(SpanStats { span: *q, stats });
    }
    let gaps = spans
        .windows(2)
        .map(|p| {
            (p[1].span.start - p[0].span.stop <= merge.max_gap)
                .then(|| GapRotation::between(&p[0], &p[1], dt))
        })
        .collect();
    Ok(SpanPlan {
        report,
        spans,
        gaps,
        merge,
    })
}

/// [`choose_span`] from a plan whose gap rotations have been integrated: the same groups
/// (joined when [`attitude_change_summary`] is below its thresholds), longest first.
/// `Ok(Err(NeedsSamples))` when no span is long enough: the refusal describes the motion
/// (read the log and call [`choose_span`] for the message).
pub fn choose_span_summary(plan: SpanPlan) -> Result<Result<SpanChoice, NeedsSamples>, AlignError> {
    let mut groups: Vec<QuietGroup> = Vec::new();
    for (k, s) in plan.spans.iter().enumerate() {
        if let (Some(g), Some(Some(gap))) =
            (groups.last_mut(), k.checked_sub(1).map(|j| plan.gaps[j]))
        {
            let c = attitude_change_summary(
                &plan.spans[k - 1],
                s,
                &gap,
                plan.merge.false_alarm,
                plan.merge.margin,
            )?;
            if c.unchanged() {
                g.spans.push(s.span);
                g.joins.push(c);
                continue;
            }
        }
        groups.push(QuietGroup {
            spans: vec![s.span],
            joins: Vec::new(),
        });
    }
    groups.sort_by(|x, y| y.duration().total_cmp(&x.duration()));
    Ok(span_choice(plan.report, groups).map_err(NeedsSamples))
}

/// [`windows_group`] from the windows' statistics (in time order) and the rotations over
/// the gaps between them (`gaps[k]` from window `k` to `k + 1`, see
/// [`GapRotation::between`]): the same checks and messages.
pub fn windows_group_summary(
    windows: &[SpanStats],
    gaps: &[GapRotation],
) -> Result<QuietGroup, AlignError> {
    let m = MergeOptions::default();
    let spans = windows.iter().map(|w| w.span).collect();
    group_windows(spans, |k, _, _| {
        let gap = gaps.get(k).ok_or_else(|| {
            AlignError::Config(format!(
                "no gap rotation between windows {} and {}",
                k + 1,
                k + 2
            ))
        })?;
        attitude_change_summary(&windows[k], &windows[k + 1], gap, m.false_alarm, m.margin)
    })
}
