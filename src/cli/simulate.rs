//! `taraz simulate --scenario FILE.toml -o LOG.csv`: a seeded IMU log from a TOML scenario
//! (position, attitude, duration, rate, sensor errors or grade, sway/vibration, seed; or a
//! `[schedule]` of static poses joined by smooth turns), written atomically so that no
//! partial file is left on error. Every field is range-checked; an error names the field,
//! the value and the accepted range (docs/calibration.md lists them, docs/cli.md the
//! fields).
//!
//! Scenario file (all angles in degrees; see `examples/scenarios/*.toml`):
//!
//! ```toml
//! name = "paper"
//! duration_s = 600.0
//! rate_hz = 100.0
//! seed = 1
//! [position]
//! lat_deg = 34.35
//! lon_deg = 58.68
//! height_m = 1000.0
//! [attitude]
//! roll_deg = 1.0
//! pitch_deg = -2.0
//! yaw_deg = 30.0
//! [errors]
//! grade = "tactical"      # optional preset: navigation, tactical, industrial-mems, consumer-mems
//! white_only = true       # keep only the preset's white noise
//! arw_deg_sqrt_h = 0.05   # overrides
//! vrw_m_s_sqrt_h = 0.05
//! accel_bias_ug = [250.0, -200.0, -250.0]
//! gyro_bias_deg_h = [2.0, 1.5, 2.5]
//! [[sway]]                # optional, any number
//! amplitude_deg = [0.1, 0.1, 0.0]
//! period_s = [5.0, 7.0, 1.0]
//! start_s = 100.0         # optional burst window
//! end_s = 110.0
//! [[vibration]]           # optional, any number
//! accel_rms_m_s2 = 0.05
//! gyro_rms_deg_s = 0.01
//! f_low_hz = 5.0
//! f_high_hz = 20.0
//! ```

use std::io::Write;
use std::path::{Path, PathBuf};

use clap::{Args, ValueEnum};
use nalgebra::{Matrix3, Vector3};
use serde::Deserialize;
use serde_json::json;
use taraz_earth::Geodetic;
use taraz_imu::io::write_f64;
use taraz_imu::sim::{PoseScenario, PoseSchedule, Scenario, Sway, Vibration, Window, Wobble};
use taraz_imu::spec::units::{self, DEG, DEG_PER_H, MICRO_G, MILLI_G};
use taraz_imu::spec::GaussMarkov;
use taraz_imu::{DataForm, Grade, ImuErrorSpec, ImuSample};
use taraz_sins::Attitude;

use super::cli_error::CliError;
use super::outputs::{check_distinct, Outputs};

/// Output format of `simulate`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Default)]
pub enum OutFormat {
    /// CSV with header `t,gx,gy,gz,ax,ay,az` (rad/s, m/s²) or increments with --increments.
    #[default]
    Csv,
    /// KF-GINS text `t dθx dθy dθz dvx dvy dvz` (s, rad, m/s).
    Kfgins,
}

/// Options of `taraz simulate`.
#[derive(Debug, Clone, Args)]
pub struct SimulateArgs {
    /// Scenario file (TOML).
    #[arg(long, value_name = "FILE.toml")]
    pub scenario: PathBuf,
    /// Output log.
    #[arg(short, long, value_name = "LOG")]
    pub output: PathBuf,
    /// Output format.
    #[arg(long, value_enum, default_value_t = OutFormat::Csv)]
    pub format: OutFormat,
    /// Write increments (Δθ rad, Δv m/s) instead of rates (CSV only).
    #[arg(long)]
    pub increments: bool,
    /// Override the scenario's seed.
    #[arg(long, value_parser = super::common::seed())]
    pub seed: Option<u64>,
    /// Also write the truth (attitude, effective constant biases) as JSON.
    #[arg(long, value_name = "FILE.json")]
    pub truth: Option<PathBuf>,
}

/// `[position]` table.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PositionToml {
    /// Latitude, degrees.
    pub lat_deg: f64,
    /// Longitude, degrees.
    pub lon_deg: f64,
    /// Ellipsoidal height, m.
    pub height_m: f64,
}

/// `[attitude]` table (Euler ZYX, degrees).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AttitudeToml {
    /// Roll, degrees.
    pub roll_deg: f64,
    /// Pitch, degrees.
    pub pitch_deg: f64,
    /// Yaw (heading), degrees.
    pub yaw_deg: f64,
}

/// `[errors]` table: an optional preset, then overrides (datasheet units). Where two
/// units are offered for one quantity (µg or mg, °/h or °/s, random walk or density)
/// at most one may be given.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ErrorsToml {
    /// Grade preset name.
    pub grade: Option<String>,
    /// Keep only the preset's white noise.
    #[serde(default)]
    pub white_only: bool,
    /// Gyro ARW, °/√h.
    pub arw_deg_sqrt_h: Option<f64>,
    /// Gyro white-noise density, °/s/√Hz (alternative to `arw_deg_sqrt_h`).
    pub gyro_density_deg_s_sqrt_hz: Option<f64>,
    /// Accelerometer VRW, m/s/√h.
    pub vrw_m_s_sqrt_h: Option<f64>,
    /// Accelerometer white-noise density, µg/√Hz (alternative to `vrw_m_s_sqrt_h`).
    pub accel_density_ug_sqrt_hz: Option<f64>,
    /// Fixed accelerometer bias, µg (body).
    pub accel_bias_ug: Option<[f64; 3]>,
    /// Fixed accelerometer bias, mg (alternative to `accel_bias_ug`).
    pub accel_bias_mg: Option<[f64; 3]>,
    /// Fixed gyro bias, °/h (body).
    pub gyro_bias_deg_h: Option<[f64; 3]>,
    /// Fixed gyro bias, °/s (alternative to `gyro_bias_deg_h`).
    pub gyro_bias_deg_s: Option<[f64; 3]>,
    /// Random turn-on accelerometer bias σ, µg.
    pub accel_bias_sigma_ug: Option<f64>,
    /// Random turn-on gyro bias σ, °/h.
    pub gyro_bias_sigma_deg_h: Option<f64>,
    /// Accelerometer bias instability B, µg (Gauss–Markov, `bias_tau_s`).
    pub accel_bias_instability_ug: Option<f64>,
    /// Gyro bias instability B, °/h.
    pub gyro_bias_instability_deg_h: Option<f64>,
    /// Correlation time of the bias instability, s (default 300).
    pub bias_tau_s: Option<f64>,
    /// Fixed accelerometer scale-factor error per axis, ppm.
    pub accel_scale_factor_ppm: Option<[f64; 3]>,
    /// Fixed gyro scale-factor error per axis, ppm.
    pub gyro_scale_factor_ppm: Option<[f64; 3]>,
    /// Accelerometer misalignment Γ (rows, mrad, zero diagonal): row i of I + Γ is the
    /// sensitive axis of accelerometer i in body axes.
    pub accel_misalignment_mrad: Option<[[f64; 3]; 3]>,
    /// Gyro misalignment Γ (rows, mrad, zero diagonal).
    pub gyro_misalignment_mrad: Option<[[f64; 3]; 3]>,
}

/// `[[sway]]` entry: θ_i = A_i sin(2π t/P_i + φ_i) about body axis i.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SwayToml {
    /// Amplitude per body axis, degrees.
    pub amplitude_deg: [f64; 3],
    /// Period per body axis, s (or give `frequency_hz`).
    pub period_s: Option<[f64; 3]>,
    /// Frequency per body axis, Hz (alternative to `period_s`).
    pub frequency_hz: Option<[f64; 3]>,
    /// Phase per axis, degrees.
    pub phase_deg: Option<[f64; 3]>,
    /// Burst start, s.
    pub start_s: Option<f64>,
    /// Burst end, s.
    pub end_s: Option<f64>,
}

/// `[[vibration]]` entry.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VibrationToml {
    /// RMS linear vibration per axis, m/s².
    #[serde(default)]
    pub accel_rms_m_s2: f64,
    /// RMS angular vibration per axis, °/s.
    #[serde(default)]
    pub gyro_rms_deg_s: f64,
    /// Lowest frequency, Hz.
    pub f_low_hz: f64,
    /// Highest frequency, Hz.
    pub f_high_hz: f64,
    /// Sinusoids per axis (default 16).
    pub components: Option<usize>,
    /// Window start, s.
    pub start_s: Option<f64>,
    /// Window end, s.
    pub end_s: Option<f64>,
}

/// `[schedule]` table: static poses joined by smooth rotations
/// (`taraz_imu::sim::PoseSchedule`). Give the poses (`pose`, roll/pitch/yaw in degrees,
/// C_b^n of each pose) or a number of uniformly random ones (`random_poses`, drawn from
/// the scenario's seed).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScheduleToml {
    /// Number of random poses.
    pub random_poses: Option<usize>,
    /// The poses, `[roll_deg, pitch_deg, yaw_deg]` each.
    pub pose: Option<Vec<[f64; 3]>>,
    /// Duration of every pose after the first, s.
    pub static_s: f64,
    /// Duration of each turn between poses, s.
    pub transition_s: f64,
    /// Duration of the first pose, s (default `static_s`).
    pub initial_static_s: Option<f64>,
    /// Motion inside poses.
    #[serde(default)]
    pub wobble: Vec<WobbleToml>,
}

/// `[[schedule.wobble]]` entry (`taraz_imu::sim::Wobble`).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WobbleToml {
    /// Pose index (0 = the first pose).
    pub pose: usize,
    /// Rotation axis, body axes (normalised).
    pub axis: [f64; 3],
    /// Peak angle, degrees.
    pub amplitude_deg: f64,
    /// Oscillation period, s.
    pub period_s: f64,
    /// Start, s after the pose becomes static.
    pub start_s: f64,
    /// Duration, s.
    pub duration_s: f64,
}

/// A scenario file: either a static or swaying base (`[attitude]`, `duration_s`,
/// `[[sway]]`, `[[vibration]]`) or a pose schedule (`[schedule]`, whose length sets the
/// duration).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioFile {
    /// Short name.
    pub name: Option<String>,
    /// Free text.
    pub description: Option<String>,
    /// Duration, s (not with `[schedule]`).
    pub duration_s: Option<f64>,
    /// Sample rate, Hz.
    pub rate_hz: f64,
    /// RNG seed (default 1).
    #[serde(default = "default_seed")]
    pub seed: u64,
    /// Time of the first sample, s (default 0; not with `[schedule]`).
    #[serde(default)]
    pub t0_s: f64,
    /// Site.
    pub position: PositionToml,
    /// Base attitude (not with `[schedule]`).
    pub attitude: Option<AttitudeToml>,
    /// Sensor errors (default: ideal).
    #[serde(default)]
    pub errors: ErrorsToml,
    /// Sway disturbances.
    #[serde(default)]
    pub sway: Vec<SwayToml>,
    /// Vibration disturbances.
    #[serde(default)]
    pub vibration: Vec<VibrationToml>,
    /// Pose schedule.
    pub schedule: Option<ScheduleToml>,
}

fn default_seed() -> u64 {
    1
}

/// What a scenario file simulates.
#[derive(Debug, Clone)]
pub enum Simulation {
    /// A static or swaying/vibrating base.
    Base(Scenario),
    /// Static poses joined by smooth rotations.
    Poses(PoseScenario),
}

/// A number for a message: plain, or with an exponent when very large or small.
fn num(v: f64) -> String {
    if v != 0.0 && v.is_finite() && (v.abs() >= 1e6 || v.abs() < 1e-4) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// `{field} = {value}` must lie in `lo..=hi` (finite); the error names field, value,
/// range and unit.
fn check(field: &str, v: f64, lo: f64, hi: f64, unit: &str) -> Result<f64, CliError> {
    if v.is_finite() && v >= lo && v <= hi {
        Ok(v)
    } else {
        Err(CliError::usage(format!(
            "{field} = {} is out of range: expected {}..={}{unit}",
            num(v),
            num(lo),
            num(hi)
        )))
    }
}

/// Like [`check`] with an open lower end: `lo < v <= hi`.
fn check_pos(field: &str, v: f64, lo: f64, hi: f64, unit: &str) -> Result<f64, CliError> {
    if v.is_finite() && v > lo && v <= hi {
        Ok(v)
    } else {
        Err(CliError::usage(format!(
            "{field} = {} is out of range: expected a value > {} and <= {}{unit}",
            num(v),
            num(lo),
            num(hi)
        )))
    }
}

fn check3(field: &str, v: &[f64; 3], lo: f64, hi: f64, unit: &str) -> Result<(), CliError> {
    for (i, x) in v.iter().enumerate() {
        check(&format!("{field}[{i}]"), *x, lo, hi, unit)?;
    }
    Ok(())
}

fn check_pos3(field: &str, v: &[f64; 3], lo: f64, hi: f64, unit: &str) -> Result<(), CliError> {
    for (i, x) in v.iter().enumerate() {
        check_pos(&format!("{field}[{i}]"), *x, lo, hi, unit)?;
    }
    Ok(())
}

/// At most one of two alternative fields.
fn one_of<T: Copy>(a: (&str, Option<T>), b: (&str, Option<T>)) -> Result<(), CliError> {
    if a.1.is_some() && b.1.is_some() {
        return Err(CliError::usage(format!(
            "give {} or {}, not both (they set the same quantity)",
            a.0, b.0
        )));
    }
    Ok(())
}

fn misalignment(field: &str, m: &[[f64; 3]; 3]) -> Result<Matrix3<f64>, CliError> {
    for (i, row) in m.iter().enumerate() {
        for (j, v) in row.iter().enumerate() {
            let f = format!("{field}[{i}][{j}]");
            if i == j {
                if *v != 0.0 {
                    return Err(CliError::usage(format!(
                        "{f} = {v} is out of range: the diagonal of a misalignment is 0 \
                         (put scale errors in *_scale_factor_ppm)"
                    )));
                }
            } else {
                check(&f, *v, -100.0, 100.0, " mrad")?;
            }
        }
    }
    Ok(Matrix3::from_fn(|i, j| m[i][j] * 1e-3))
}

fn window(
    start: Option<f64>,
    end: Option<f64>,
    what: &str,
    duration: f64,
) -> Result<Option<Window>, CliError> {
    match (start, end) {
        (None, None) => Ok(None),
        (Some(start), Some(end)) => {
            check(
                &format!("{what}.start_s"),
                start,
                0.0,
                duration,
                " s (within duration_s)",
            )?;
            check_pos(
                &format!("{what}.end_s"),
                end,
                start,
                1e9,
                " s (after start_s)",
            )?;
            Ok(Some(Window { start, end }))
        }
        _ => Err(CliError::usage(format!(
            "{what}: give both start_s and end_s, or neither"
        ))),
    }
}

/// Largest accepted duration of a scenario (s): 30 days.
const MAX_DURATION_S: f64 = 30.0 * 86400.0;
/// Largest accepted sample rate (Hz).
const MAX_RATE_HZ: f64 = 100_000.0;

impl ScenarioFile {
    /// Reads and parses a scenario file.
    pub fn load(path: &Path) -> Result<ScenarioFile, CliError> {
        let name = path.display().to_string();
        let text = std::fs::read_to_string(path)
            .map_err(|e| CliError::usage(format!("cannot read {name}: {e}")))?;
        toml::from_str(&text).map_err(|e| {
            let msg = e.to_string();
            let first = msg.lines().next().unwrap_or("invalid TOML").to_string();
            let detail = msg
                .lines()
                .rev()
                .find(|l| !l.trim().is_empty() && !l.trim_start().starts_with('|'))
                .unwrap_or("")
                .trim()
                .to_string();
            let detail = if detail == first {
                String::new()
            } else {
                format!(" {detail}")
            };
            CliError::usage(format!("{name}: {first}{detail}"))
        })
    }

    /// The site.
    pub fn position(&self) -> Geodetic {
        Geodetic::from_degrees(
            self.position.lat_deg,
            self.position.lon_deg,
            self.position.height_m,
        )
    }

    /// The base attitude; with a `[schedule]` of given poses the first pose, with random
    /// poses (or none given) level and north.
    pub fn attitude(&self) -> Attitude {
        let deg = |a: &[f64; 3]| Attitude::from_euler(a[0] * DEG, a[1] * DEG, a[2] * DEG);
        match (&self.attitude, &self.schedule) {
            (Some(a), _) => deg(&[a.roll_deg, a.pitch_deg, a.yaw_deg]),
            (None, Some(ScheduleToml { pose: Some(p), .. })) if !p.is_empty() => deg(&p[0]),
            _ => Attitude::identity(),
        }
    }

    /// Range checks of the fields every scenario has (position, rate, seed-independent).
    fn check_common(&self) -> Result<(), CliError> {
        let p = &self.position;
        check("position.lat_deg", p.lat_deg, -90.0, 90.0, "°")?;
        check("position.lon_deg", p.lon_deg, -360.0, 360.0, "°")?;
        // The gravity model's range (taraz-earth: −10 km ..= 20 km).
        check("position.height_m", p.height_m, -10_000.0, 20_000.0, " m")?;
        check_pos("rate_hz", self.rate_hz, 0.0, MAX_RATE_HZ, " Hz")?;
        check("t0_s", self.t0_s, -1e9, 1e9, " s")?;
        if let Some(a) = &self.attitude {
            check("attitude.roll_deg", a.roll_deg, -180.0, 180.0, "°")?;
            check("attitude.pitch_deg", a.pitch_deg, -90.0, 90.0, "°")?;
            check("attitude.yaw_deg", a.yaw_deg, -360.0, 360.0, "°")?;
        }
        Ok(())
    }

    /// The error specification (every field range-checked).
    pub fn errors(&self) -> Result<ImuErrorSpec, CliError> {
        let e = &self.errors;
        let mut spec = match &e.grade {
            Some(g) => ImuErrorSpec::preset(g.parse::<Grade>()?),
            None => ImuErrorSpec::ideal(),
        };
        if e.white_only {
            spec = spec.white_only();
        }
        one_of(
            ("errors.arw_deg_sqrt_h", e.arw_deg_sqrt_h),
            (
                "errors.gyro_density_deg_s_sqrt_hz",
                e.gyro_density_deg_s_sqrt_hz,
            ),
        )?;
        one_of(
            ("errors.vrw_m_s_sqrt_h", e.vrw_m_s_sqrt_h),
            (
                "errors.accel_density_ug_sqrt_hz",
                e.accel_density_ug_sqrt_hz,
            ),
        )?;
        one_of(
            ("errors.accel_bias_ug", e.accel_bias_ug),
            ("errors.accel_bias_mg", e.accel_bias_mg),
        )?;
        one_of(
            ("errors.gyro_bias_deg_h", e.gyro_bias_deg_h),
            ("errors.gyro_bias_deg_s", e.gyro_bias_deg_s),
        )?;
        if let Some(x) = e.arw_deg_sqrt_h {
            spec =
                spec.with_arw_deg_sqrt_h(check("errors.arw_deg_sqrt_h", x, 0.0, 100.0, " °/√h")?);
        }
        if let Some(x) = e.gyro_density_deg_s_sqrt_hz {
            let x = check("errors.gyro_density_deg_s_sqrt_hz", x, 0.0, 1.0, " °/s/√Hz")?;
            spec.gyro.white = units::gyro_density_deg_s_sqrt_hz(x);
        }
        if let Some(x) = e.vrw_m_s_sqrt_h {
            spec =
                spec.with_vrw_m_s_sqrt_h(check("errors.vrw_m_s_sqrt_h", x, 0.0, 100.0, " m/s/√h")?);
        }
        if let Some(x) = e.accel_density_ug_sqrt_hz {
            let x = check("errors.accel_density_ug_sqrt_hz", x, 0.0, 1e5, " µg/√Hz")?;
            spec.accel.white = units::accel_density_ug_sqrt_hz(x);
        }
        // Biases up to 1 g and 100 °/s (beyond any IMU's specification).
        if let Some(b) = e.accel_bias_ug {
            check3("errors.accel_bias_ug", &b, -1e6, 1e6, " µg")?;
            spec = spec.with_accel_bias(Vector3::from(b) * MICRO_G);
        }
        if let Some(b) = e.accel_bias_mg {
            check3("errors.accel_bias_mg", &b, -1e3, 1e3, " mg")?;
            spec = spec.with_accel_bias(Vector3::from(b) * MILLI_G);
        }
        if let Some(b) = e.gyro_bias_deg_h {
            check3("errors.gyro_bias_deg_h", &b, -360_000.0, 360_000.0, " °/h")?;
            spec = spec.with_gyro_bias(Vector3::from(b) * DEG_PER_H);
        }
        if let Some(b) = e.gyro_bias_deg_s {
            check3("errors.gyro_bias_deg_s", &b, -100.0, 100.0, " °/s")?;
            spec = spec.with_gyro_bias(Vector3::from(b) * DEG);
        }
        if let Some(s) = e.accel_bias_sigma_ug {
            spec.accel.bias_sigma =
                check("errors.accel_bias_sigma_ug", s, 0.0, 1e6, " µg")? * MICRO_G;
        }
        if let Some(s) = e.gyro_bias_sigma_deg_h {
            spec.gyro.bias_sigma =
                check("errors.gyro_bias_sigma_deg_h", s, 0.0, 360_000.0, " °/h")? * DEG_PER_H;
        }
        let tau = match e.bias_tau_s {
            Some(t) => check_pos("errors.bias_tau_s", t, 0.0, 1e7, " s")?,
            None => 300.0,
        };
        if let Some(b) = e.accel_bias_instability_ug {
            let b = check("errors.accel_bias_instability_ug", b, 0.0, 1e6, " µg")?;
            spec.accel.bias_instability =
                Some(GaussMarkov::from_bias_instability(b * MICRO_G, tau));
        }
        if let Some(b) = e.gyro_bias_instability_deg_h {
            let b = check(
                "errors.gyro_bias_instability_deg_h",
                b,
                0.0,
                360_000.0,
                " °/h",
            )?;
            spec.gyro.bias_instability =
                Some(GaussMarkov::from_bias_instability(b * DEG_PER_H, tau));
        }
        // Scale errors up to 10 % and misalignments up to 100 mrad (first-order models).
        if let Some(s) = e.accel_scale_factor_ppm {
            check3("errors.accel_scale_factor_ppm", &s, -1e5, 1e5, " ppm")?;
            spec.accel.scale_factor = Vector3::from(s) * 1e-6;
        }
        if let Some(s) = e.gyro_scale_factor_ppm {
            check3("errors.gyro_scale_factor_ppm", &s, -1e5, 1e5, " ppm")?;
            spec.gyro.scale_factor = Vector3::from(s) * 1e-6;
        }
        if let Some(m) = &e.accel_misalignment_mrad {
            spec.accel.misalignment = misalignment("errors.accel_misalignment_mrad", m)?;
        }
        if let Some(m) = &e.gyro_misalignment_mrad {
            spec.gyro.misalignment = misalignment("errors.gyro_misalignment_mrad", m)?;
        }
        spec.validate()?;
        Ok(spec)
    }

    /// The simulation this file describes (every field range-checked, then validated by
    /// the simulator).
    pub fn simulation(&self) -> Result<Simulation, CliError> {
        self.check_common()?;
        match &self.schedule {
            Some(s) => self.poses(s).map(Simulation::Poses),
            None => self.scenario().map(Simulation::Base),
        }
    }

    fn poses(&self, s: &ScheduleToml) -> Result<PoseScenario, CliError> {
        for (what, given) in [
            ("duration_s", self.duration_s.is_some()),
            ("[attitude]", self.attitude.is_some()),
            ("[[sway]]", !self.sway.is_empty()),
            ("[[vibration]]", !self.vibration.is_empty()),
            ("t0_s", self.t0_s != 0.0),
        ] {
            if given {
                return Err(CliError::usage(format!(
                    "{what} does not apply to a [schedule] scenario (the schedule sets the \
                     duration and the attitudes; the poses start at t = 0)"
                )));
            }
        }
        check_pos("schedule.static_s", s.static_s, 0.0, 1e6, " s")?;
        check_pos("schedule.transition_s", s.transition_s, 0.0, 1e4, " s")?;
        let initial = match s.initial_static_s {
            Some(v) => check_pos("schedule.initial_static_s", v, 0.0, 1e6, " s")?,
            None => s.static_s,
        };
        let dt = 1.0 / self.rate_hz;
        // A turn must span a few samples to be smooth at this rate.
        check(
            "schedule.transition_s",
            s.transition_s,
            4.0 * dt,
            1e4,
            " s (at least 4 sample intervals)",
        )?;
        let mut schedule = match (&s.pose, s.random_poses) {
            (Some(_), Some(_)) => {
                return Err(CliError::usage(
                    "give schedule.pose or schedule.random_poses, not both",
                ))
            }
            (None, None) => {
                return Err(CliError::usage(
                    "[schedule] needs pose = [[roll_deg, pitch_deg, yaw_deg], …] or \
                     random_poses = N",
                ))
            }
            (None, Some(n)) => {
                check("schedule.random_poses", n as f64, 1.0, 1000.0, " poses")?;
                PoseSchedule::random(n, s.static_s, s.transition_s, self.seed)
            }
            (Some(p), None) => {
                check(
                    "schedule.pose (count)",
                    p.len() as f64,
                    1.0,
                    1000.0,
                    " poses",
                )?;
                let mut poses = Vec::with_capacity(p.len());
                for (i, a) in p.iter().enumerate() {
                    check(
                        &format!("schedule.pose[{i}][0] (roll)"),
                        a[0],
                        -180.0,
                        180.0,
                        "°",
                    )?;
                    check(
                        &format!("schedule.pose[{i}][1] (pitch)"),
                        a[1],
                        -90.0,
                        90.0,
                        "°",
                    )?;
                    check(
                        &format!("schedule.pose[{i}][2] (yaw)"),
                        a[2],
                        -360.0,
                        360.0,
                        "°",
                    )?;
                    poses.push(Attitude::from_euler(a[0] * DEG, a[1] * DEG, a[2] * DEG));
                }
                PoseSchedule::new(poses, s.static_s, s.transition_s)
            }
        }
        .with_initial_static(initial);
        for (i, w) in s.wobble.iter().enumerate() {
            let f = |n: &str| format!("schedule.wobble[{i}].{n}");
            let n = schedule.poses.len();
            check(
                &f("pose"),
                w.pose as f64,
                0.0,
                (n - 1) as f64,
                " (a pose index)",
            )?;
            check3(&f("axis"), &w.axis, -1e3, 1e3, "")?;
            if Vector3::from(w.axis).norm() == 0.0 {
                return Err(CliError::usage(format!(
                    "{} = [0, 0, 0] is out of range: expected a non-zero axis",
                    f("axis")
                )));
            }
            check(&f("amplitude_deg"), w.amplitude_deg, 0.0, 90.0, "°")?;
            check(
                &f("period_s"),
                w.period_s,
                2.0 * dt,
                1e4,
                " s (at least 2 sample intervals)",
            )?;
            let len = if w.pose == 0 { initial } else { s.static_s };
            check(&f("start_s"), w.start_s, 0.0, len, " s (within the pose)")?;
            check_pos(
                &f("duration_s"),
                w.duration_s,
                0.0,
                len - w.start_s,
                " s (start_s + duration_s within the pose)",
            )?;
            schedule = schedule.with_wobble(Wobble {
                pose: w.pose,
                axis: Vector3::from(w.axis),
                amplitude: w.amplitude_deg * DEG,
                period: w.period_s,
                start: w.start_s,
                duration: w.duration_s,
            });
        }
        check_pos(
            "schedule (duration)",
            schedule.duration(),
            0.0,
            MAX_DURATION_S,
            " s (initial_static_s + (poses − 1)(static_s + transition_s))",
        )?;
        let p = PoseScenario::new(
            self.position(),
            schedule,
            self.rate_hz,
            self.errors()?,
            self.seed,
        );
        p.validate()?;
        Ok(p)
    }

    /// The static/swaying simulator scenario (validated; not for `[schedule]` files).
    pub fn scenario(&self) -> Result<Scenario, CliError> {
        self.check_common()?;
        let Some(duration) = self.duration_s else {
            return Err(CliError::usage(
                "duration_s is missing (needed unless the file has a [schedule])",
            ));
        };
        let duration = check_pos("duration_s", duration, 0.0, MAX_DURATION_S, " s")?;
        if self.attitude.is_none() {
            return Err(CliError::usage(
                "[attitude] is missing (roll_deg, pitch_deg, yaw_deg; needed unless the file \
                 has a [schedule])",
            ));
        }
        let dt = 1.0 / self.rate_hz;
        let mut s = Scenario::new(
            self.position(),
            self.attitude(),
            duration,
            self.rate_hz,
            self.errors()?,
            self.seed,
        );
        s.t0 = self.t0_s;
        for (i, w) in self.sway.iter().enumerate() {
            let f = |n: &str| format!("sway[{i}].{n}");
            check3(&f("amplitude_deg"), &w.amplitude_deg, 0.0, 45.0, "°")?;
            let period = match (w.period_s, w.frequency_hz) {
                (Some(_), Some(_)) => {
                    return Err(CliError::usage(format!(
                        "{}: give period_s or frequency_hz, not both",
                        f("")
                    )))
                }
                (None, None) => {
                    return Err(CliError::usage(format!(
                        "sway[{i}]: give period_s = [Px, Py, Pz] or frequency_hz = [fx, fy, fz]"
                    )))
                }
                (Some(p), None) => {
                    check_pos3(&f("period_s"), &p, 0.0, 1e6, " s")?;
                    check3(
                        &f("period_s"),
                        &p,
                        2.0 * dt,
                        1e6,
                        " s (at least 2 sample intervals)",
                    )?;
                    p
                }
                (None, Some(fr)) => {
                    check_pos3(
                        &f("frequency_hz"),
                        &fr,
                        0.0,
                        0.5 * self.rate_hz,
                        " Hz (up to the Nyquist rate)",
                    )?;
                    fr.map(|x| 1.0 / x)
                }
            };
            let phase = w.phase_deg.unwrap_or([0.0; 3]);
            check3(&f("phase_deg"), &phase, -360.0, 360.0, "°")?;
            s.sway.push(Sway {
                amplitude: Vector3::from(w.amplitude_deg) * DEG,
                period: Vector3::from(period),
                phase: Vector3::from(phase) * DEG,
                window: window(w.start_s, w.end_s, &format!("sway[{i}]"), duration)?,
            });
        }
        for (i, v) in self.vibration.iter().enumerate() {
            let f = |n: &str| format!("vibration[{i}].{n}");
            check(&f("accel_rms_m_s2"), v.accel_rms_m_s2, 0.0, 100.0, " m/s²")?;
            check(&f("gyro_rms_deg_s"), v.gyro_rms_deg_s, 0.0, 100.0, " °/s")?;
            check_pos(
                &f("f_low_hz"),
                v.f_low_hz,
                0.0,
                0.5 * self.rate_hz,
                " Hz (up to the Nyquist rate)",
            )?;
            check(
                &f("f_high_hz"),
                v.f_high_hz,
                v.f_low_hz,
                0.5 * self.rate_hz,
                " Hz (from f_low_hz to the Nyquist rate)",
            )?;
            let mut vib = Vibration::new(
                v.accel_rms_m_s2,
                v.gyro_rms_deg_s * DEG,
                v.f_low_hz,
                v.f_high_hz,
            );
            if let Some(c) = v.components {
                vib.components = check(&f("components"), c as f64, 1.0, 1000.0, "")? as usize;
            }
            vib.window = window(v.start_s, v.end_s, &format!("vibration[{i}]"), duration)?;
            s.vibration.push(vib);
        }
        s.validate()?;
        Ok(s)
    }
}

/// Runs `taraz simulate`.
pub fn run(args: &SimulateArgs) -> Result<(), CliError> {
    if args.increments && args.format == OutFormat::Kfgins {
        return Err(CliError::usage(
            "--increments applies to CSV output; KF-GINS output is always increments",
        ));
    }
    let mut outputs = vec![("-o", args.output.as_path())];
    if let Some(t) = &args.truth {
        outputs.push(("--truth", t.as_path()));
    }
    check_distinct(&[("--scenario", args.scenario.as_path())], &outputs)?;
    let mut file = ScenarioFile::load(&args.scenario)?;
    if let Some(seed) = args.seed {
        file.seed = seed;
    }
    let ctx = |e: CliError| e.context(&args.scenario.display().to_string());
    let sim = file.simulation().map_err(ctx)?;
    // The samples, the errors drawn for this run, and the true outputs at the start (for
    // the effective constant bias b + s ⊙ true output that a static aligner sees).
    let (samples, turn_on, dt, duration, t_start, rate_hz, seed, errors, schedule_json): (
        Box<dyn Iterator<Item = ImuSample>>,
        _,
        _,
        _,
        _,
        _,
        _,
        _,
        _,
    ) = match &sim {
        Simulation::Base(scenario) => {
            let n = scenario.n_samples();
            if n < 2 {
                return Err(ctx(CliError::usage(format!(
                    "duration_s × rate_hz gives {n} samples, expected at least 2"
                ))));
            }
            let iter = scenario.iter()?;
            let turn_on = iter.turn_on();
            (
                Box::new(iter),
                turn_on,
                scenario.dt(),
                scenario.duration,
                scenario.t0,
                scenario.rate_hz,
                scenario.seed,
                scenario.errors.clone(),
                serde_json::Value::Null,
            )
        }
        Simulation::Poses(p) => {
            let run = p.run()?;
            let poses: Vec<serde_json::Value> = p
                .schedule
                .poses
                .iter()
                .enumerate()
                .map(|(i, a)| {
                    let e = a.euler();
                    let (t0, t1) = p.schedule.pose_window(i).unwrap_or((0.0, 0.0));
                    json!({
                        "start_s": t0, "end_s": t1,
                        "roll_deg": e.roll / DEG, "pitch_deg": e.pitch / DEG,
                        "heading_deg": e.yaw / DEG,
                    })
                })
                .collect();
            let dt = run.log.dt;
            (
                Box::new(run.log.samples.into_iter()),
                run.turn_on,
                dt,
                p.schedule.duration(),
                0.0,
                p.rate_hz,
                p.seed,
                p.errors.clone(),
                serde_json::Value::Array(poses),
            )
        }
    };
    let n = (duration * rate_hz).round() as usize;
    let (f_true, w_true) = match &sim {
        Simulation::Base(scenario) => {
            let (_, f, w) = scenario.truth(scenario.t0);
            (f, w)
        }
        Simulation::Poses(p) => {
            let c_n_b = p.attitude_at(0.0).c_b_n().transpose();
            (
                -(c_n_b * p.earth.gravity_n(&p.position)),
                c_n_b * p.earth.omega_ie_n(p.position.lat),
            )
        }
    };
    let accel_eff = turn_on.accel_bias + turn_on.accel_scale.component_mul(&f_true);
    let gyro_eff = turn_on.gyro_bias + turn_on.gyro_scale.component_mul(&w_true);

    let form = if args.increments {
        DataForm::Increment
    } else {
        DataForm::Rate
    };
    let out = &args.output;
    let io = |line: usize| {
        move |e: std::io::Error| {
            CliError::usage(format!("cannot write {}: line {line}: {e}", out.display()))
        }
    };
    // Stage every output first, then write them all (or none).
    let mut staged = Outputs::new();
    staged.stage(out, "", |tmp| {
        let mut w = std::io::BufWriter::new(tmp);
        let w = &mut w;
        let mut line = String::with_capacity(160);
        if args.format == OutFormat::Csv {
            let header = match form {
                DataForm::Rate => "t,gx,gy,gz,ax,ay,az",
                DataForm::Increment => "t,theta_x,theta_y,theta_z,dv_x,dv_y,dv_z",
            };
            writeln!(w, "{header}").map_err(io(1))?;
        }
        let sep = if args.format == OutFormat::Csv {
            ','
        } else {
            ' '
        };
        let scale = if args.format == OutFormat::Kfgins || form == DataForm::Increment {
            dt
        } else {
            1.0
        };
        for (k, s) in samples.enumerate() {
            line.clear();
            let vals = [
                s.t,
                s.gyro[0] * scale,
                s.gyro[1] * scale,
                s.gyro[2] * scale,
                s.accel[0] * scale,
                s.accel[1] * scale,
                s.accel[2] * scale,
            ];
            for (j, v) in vals.iter().enumerate() {
                if j > 0 {
                    line.push(sep);
                }
                // Writing into a String cannot fail.
                let _ = write_f64(&mut line, *v);
            }
            line.push('\n');
            w.write_all(line.as_bytes()).map_err(io(k + 2))?;
        }
        w.flush().map_err(io(n + 1))
    })?;
    let e = match &sim {
        Simulation::Base(scenario) => scenario.attitude.euler(),
        Simulation::Poses(p) => p.attitude_at(0.0).euler(),
    };
    let att = [e.roll / DEG, e.pitch / DEG, e.yaw / DEG];
    let ug = |v: &Vector3<f64>| [v[0] / MICRO_G, v[1] / MICRO_G, v[2] / MICRO_G];
    let dh = |v: &Vector3<f64>| [v[0] / DEG_PER_H, v[1] / DEG_PER_H, v[2] / DEG_PER_H];
    if let Some(tp) = &args.truth {
        let v = json!({
            "scenario": args.scenario.display().to_string(),
            "name": file.name,
            "description": file.description,
            "seed": seed,
            "position": {
                "lat_deg": file.position.lat_deg, "lon_deg": file.position.lon_deg,
                "height_m": file.position.height_m,
            },
            "attitude_deg": { "roll": att[0], "pitch": att[1], "heading": att[2] },
            "accel_bias_ug": ug(&accel_eff),
            "gyro_bias_deg_h": dh(&gyro_eff),
            "accel_bias_fixed_ug": ug(&errors.accel.bias),
            "gyro_bias_fixed_deg_h": dh(&errors.gyro.bias),
            "arw_deg_sqrt_h": errors.arw_deg_sqrt_h(),
            "vrw_m_s_sqrt_h": errors.vrw_m_s_sqrt_h(),
            "rate_hz": rate_hz,
            "duration_s": duration,
            "t0_s": t_start,
            "samples": n,
            "accel_scale_factor_ppm": (turn_on.accel_scale * 1e6).as_slice(),
            "gyro_scale_factor_ppm": (turn_on.gyro_scale * 1e6).as_slice(),
            "poses": schedule_json,
        });
        staged.stage_json(tp, &v)?;
    }
    staged.commit()?;
    let a = ug(&accel_eff);
    let g = dh(&gyro_eff);
    println!(
        "wrote {n} samples ({} s at {} Hz, seed {}) to {}",
        duration,
        rate_hz,
        seed,
        out.display()
    );
    println!(
        "truth: roll {:.4}°, pitch {:.4}°, yaw {:.4}°; accel bias [{:.2}, {:.2}, {:.2}] µg; gyro bias [{:.4}, {:.4}, {:.4}] °/h; ARW {:.4} °/√h, VRW {:.4} m/s/√h",
        att[0], att[1], att[2], a[0], a[1], a[2], g[0], g[1], g[2],
        errors.arw_deg_sqrt_h(),
        errors.vrw_m_s_sqrt_h()
    );
    if let Some(tp) = &args.truth {
        println!("truth written to {}", tp.display());
    }
    Ok(())
}
