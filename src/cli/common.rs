//! Options shared by the scenario subcommands.

use super::cli_error::CliError;
use clap::{Args, ValueEnum};
use nalgebra::Vector3;
use taraz_imu::units::{ARCSEC, DEG_PER_H, MICRO_G as UG};
use taraz_scenario::{grade_from_name, Scenario, ScenarioMode};

/// Attitude knowledge during the alignment.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Default)]
pub enum ModeArg {
    /// Reference attitude known (the paper's set-up): a calibration.
    #[default]
    KnownAttitude,
    /// Only position and zero velocity known (field alignment).
    UnknownAttitude,
}

/// Scenario options.
#[derive(Debug, Clone, Args)]
pub struct ScenarioArgs {
    /// IMU grade (white noise of the preset): navigation, tactical, industrial-mems,
    /// consumer-mems.
    #[arg(long, default_value = "tactical")]
    pub grade: String,
    /// Duration, s.
    #[arg(long, default_value_t = 600.0,
          value_parser = finite_in(limits::DURATION_S.0, limits::DURATION_S.1, "s"))]
    pub duration: f64,
    /// Seed (first run's seed for the Monte-Carlo).
    #[arg(long, default_value_t = 1, value_parser = seed())]
    pub seed: u64,
    /// known-attitude or unknown-attitude.
    #[arg(long, value_enum, default_value_t = ModeArg::KnownAttitude)]
    pub mode: ModeArg,
    /// Stated 1σ accuracy of the reference attitude, arcsec (known-attitude mode).
    #[arg(long, default_value_t = 0.01,
          value_parser = positive_up_to(limits::REF_SIGMA_ARCSEC, "arcsec"))]
    pub ref_sigma_arcsec: f64,
}

impl Default for ScenarioArgs {
    fn default() -> Self {
        Self {
            grade: "tactical".into(),
            duration: 600.0,
            seed: 1,
            mode: ModeArg::KnownAttitude,
            ref_sigma_arcsec: 0.01,
        }
    }
}

impl ScenarioArgs {
    /// Build the scenario.
    pub fn scenario(&self) -> Result<Scenario, String> {
        let grade = grade_from_name(&self.grade).ok_or_else(|| {
            format!(
                "unknown grade '{}' (navigation, tactical, industrial-mems, consumer-mems)",
                self.grade
            )
        })?;
        if !(self.duration.is_finite() && self.duration >= 10.0) {
            return Err("--duration must be ≥ 10 s".into());
        }
        if !(self.ref_sigma_arcsec.is_finite() && self.ref_sigma_arcsec > 0.0) {
            return Err("--ref-sigma-arcsec must be > 0".into());
        }
        let mut s = Scenario::paper()
            .with_grade(grade)
            .map_err(|e| e.to_string())?;
        s.duration = self.duration;
        s.mode = match self.mode {
            ModeArg::KnownAttitude => ScenarioMode::KnownAttitude {
                sigma: self.ref_sigma_arcsec * ARCSEC,
                offset: Vector3::zeros(),
            },
            ModeArg::UnknownAttitude => ScenarioMode::UnknownAttitude,
        };
        Ok(s)
    }
}

/// m/s² → µg.
pub fn ug(v: &Vector3<f64>) -> [f64; 3] {
    [v[0] / UG, v[1] / UG, v[2] / UG]
}

/// rad/s → °/h.
pub fn deg_h(v: &Vector3<f64>) -> [f64; 3] {
    [v[0] / DEG_PER_H, v[1] / DEG_PER_H, v[2] / DEG_PER_H]
}

/// rad → arcsec.
pub fn arcsec(v: &Vector3<f64>) -> [f64; 3] {
    [v[0] / ARCSEC, v[1] / ARCSEC, v[2] / ARCSEC]
}

/// Mode name for output.
pub fn mode_name(m: ModeArg) -> &'static str {
    match m {
        ModeArg::KnownAttitude => "known-attitude",
        ModeArg::UnknownAttitude => "unknown-attitude",
    }
}

/// Accepted ranges of the numeric options, checked by clap value parsers (exit 2 with the
/// option, the value and the range). Each limit and its reason is in docs/cli.md
/// ("Accepted ranges").
pub mod limits {
    /// Geodetic latitude, degrees.
    pub const LAT_DEG: (f64, f64) = (-90.0, 90.0);
    /// Longitude, degrees: both the ±180 and the 0–360 conventions.
    pub const LON_DEG: (f64, f64) = (-180.0, 360.0);
    /// Ellipsoidal height, m: where the WGS-84 normal-gravity height series is stated
    /// valid (taraz-earth, `normal_gravity`).
    pub const HEIGHT_M: (f64, f64) = (-10_000.0, 20_000.0);
    /// Roll, degrees.
    pub const ROLL_DEG: (f64, f64) = (-180.0, 180.0);
    /// Pitch, degrees.
    pub const PITCH_DEG: (f64, f64) = (-90.0, 90.0);
    /// Yaw (heading), degrees.
    pub const YAW_DEG: (f64, f64) = (-180.0, 360.0);
    /// 1σ of a known attitude, degrees (upper limit: the small-angle error model).
    pub const ATTITUDE_SIGMA_DEG: f64 = 10.0;
    /// Same in arcsec (`--ref-sigma-arcsec`).
    pub const REF_SIGMA_ARCSEC: f64 = 36_000.0;
    /// Gyro angle random walk, °/√h (consumer MEMS ≈ 0.3–3).
    pub const ARW_DEG_SQRT_H: f64 = 100.0;
    /// Accelerometer velocity random walk, m/s/√h (consumer MEMS ≈ 0.05–1).
    pub const VRW_M_S_SQRT_H: f64 = 100.0;
    /// Prior 1σ of the accelerometer biases, µg (1 g).
    pub const ACCEL_BIAS_UG: f64 = 1.0e6;
    /// Prior 1σ of the gyro biases, °/h (≈ 28 °/s).
    pub const GYRO_BIAS_DEG_H: f64 = 1.0e5;
    /// Simulated duration of `reproduce` / `monte-carlo`, s (10 s … one day).
    pub const DURATION_S: (f64, f64) = (10.0, 86_400.0);
    /// Local gravity, m/s² (Earth: 9.76–9.84 at the surface).
    pub const GRAVITY_M_S2: (f64, f64) = (9.0, 10.5);
    /// Initial static interval of `calibrate`, s (one day).
    pub const INIT_STATIC_S: f64 = 86_400.0;
    /// Nominal sensitivity with `--counts` (SI per count).
    pub const PER_COUNT: f64 = 1.0e3;
    /// Seeds: integers a JSON reader holds exactly (2^53).
    pub const SEED_MAX: u64 = 1 << 53;
    /// Monte-Carlo runs.
    pub const RUNS: (u64, u64) = (2, 100_000);
    /// Allan τ points per decade.
    pub const POINTS_PER_DECADE: (u64, u64) = (1, 100);
}

/// The parsed number, or a message with the expected range (clap names the value).
fn number(s: &str, range: &str) -> Result<f64, String> {
    s.trim()
        .parse::<f64>()
        .map_err(|_| format!("not a number; expected a finite value in {range}"))
}

/// Clap value parser: a finite number in the closed range `[lo, hi]` (`unit` names the
/// unit in the message).
pub fn finite_in(
    lo: f64,
    hi: f64,
    unit: &'static str,
) -> impl Fn(&str) -> Result<f64, String> + Clone + Send + Sync + 'static {
    move |s: &str| {
        let range = format!("[{lo}, {hi}] {unit}");
        let v = number(s, &range)?;
        if v.is_finite() && (lo..=hi).contains(&v) {
            Ok(v)
        } else {
            Err(format!("not in the accepted range {range}"))
        }
    }
}

/// Clap value parser: a finite number in `(0, hi]`.
pub fn positive_up_to(
    hi: f64,
    unit: &'static str,
) -> impl Fn(&str) -> Result<f64, String> + Clone + Send + Sync + 'static {
    move |s: &str| {
        let range = format!("(0, {hi}] {unit}");
        let v = number(s, &range)?;
        if v.is_finite() && v > 0.0 && v <= hi {
            Ok(v)
        } else {
            Err(format!("not in the accepted range {range}"))
        }
    }
}

/// Clap value parser: an integer in `[lo, hi]` (for counts such as `--runs`).
pub fn count_in(lo: u64, hi: u64) -> clap::builder::RangedU64ValueParser<usize> {
    clap::builder::RangedU64ValueParser::<usize>::new().range(lo..=hi)
}

/// Clap value parser of a seed: an integer in `[0, 2^53]`.
pub fn seed() -> clap::builder::RangedU64ValueParser<u64> {
    clap::builder::RangedU64ValueParser::<u64>::new().range(0..=limits::SEED_MAX)
}

/// Clap value parser of `ROLL,PITCH,YAW` in degrees: three finite numbers, roll and yaw
/// in their ranges, pitch in [−90, 90]. Returns the text unchanged (the command parses it).
pub fn attitude_deg(s: &str) -> Result<String, String> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    if parts.len() != 3 {
        return Err(format!(
            "{} values, expected ROLL,PITCH,YAW in degrees",
            parts.len()
        ));
    }
    for ((name, (lo, hi)), p) in [
        ("roll", limits::ROLL_DEG),
        ("pitch", limits::PITCH_DEG),
        ("yaw", limits::YAW_DEG),
    ]
    .into_iter()
    .zip(&parts)
    {
        finite_in(lo, hi, "degrees")(p).map_err(|e| format!("{name} '{p}': {e}"))?;
    }
    Ok(s.to_string())
}

/// A `--window START:END` in seconds (finite, END > START).
pub fn parse_window(text: &str) -> Result<(f64, f64), CliError> {
    let (a, b) = text.split_once(':').ok_or_else(|| {
        CliError::usage(format!("--window '{text}' must be START:END in seconds"))
    })?;
    let parse = |s: &str| {
        s.trim()
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| CliError::usage(format!("--window: '{s}' is not a number of seconds")))
    };
    let (a, b) = (parse(a)?, parse(b)?);
    if b <= a {
        return Err(CliError::usage(format!(
            "--window {text}: END must be after START"
        )));
    }
    Ok((a, b))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finite_in_accepts_the_closed_range_and_refuses_the_rest() {
        let lat = finite_in(-90.0, 90.0, "degrees");
        assert_eq!(lat("-90"), Ok(-90.0));
        assert_eq!(lat(" 90 "), Ok(90.0));
        for bad in ["90.000001", "-1e308", "NaN", "inf", "-inf"] {
            let e = lat(bad).unwrap_err();
            assert!(e.contains("[-90, 90] degrees"), "{bad}: {e}");
        }
        assert!(lat("north").unwrap_err().contains("not a number"));
    }

    #[test]
    fn positive_up_to_refuses_zero_and_above_the_limit() {
        let arw = positive_up_to(100.0, "°/√h");
        assert_eq!(arw("100"), Ok(100.0));
        assert!(arw("1e-300").is_ok());
        for bad in ["0", "-0", "-1", "100.5", "nan"] {
            assert!(arw(bad).unwrap_err().contains("(0, 100] °/√h"), "{bad}");
        }
    }

    #[test]
    fn attitude_names_the_angle_out_of_range() {
        assert!(attitude_deg("-180,90,359.5").is_ok());
        assert!(attitude_deg("1,95,0")
            .unwrap_err()
            .starts_with("pitch '95'"));
        assert!(attitude_deg("181,0,0")
            .unwrap_err()
            .starts_with("roll '181'"));
        assert!(attitude_deg("0,0,-181")
            .unwrap_err()
            .starts_with("yaw '-181'"));
        assert!(attitude_deg("1,2").unwrap_err().contains("2 values"));
    }
}
