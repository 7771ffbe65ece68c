//! Options shared by the scenario subcommands.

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
    #[arg(long, default_value_t = 600.0)]
    pub duration: f64,
    /// Seed (first run's seed for the Monte-Carlo).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// known-attitude or unknown-attitude.
    #[arg(long, value_enum, default_value_t = ModeArg::KnownAttitude)]
    pub mode: ModeArg,
    /// Stated 1σ accuracy of the reference attitude, arcsec (known-attitude mode).
    #[arg(long, default_value_t = 0.01)]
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
