//! `taraz simulate --scenario FILE.toml -o LOG.csv`: a seeded static-IMU log from a TOML
//! scenario (position, attitude, duration, rate, sensor errors or grade, disturbances,
//! seed), written atomically so that no partial file is left on error.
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
use nalgebra::Vector3;
use serde::Deserialize;
use serde_json::json;
use taraz_earth::Geodetic;
use taraz_imu::io::write_f64;
use taraz_imu::sim::{Scenario, Sway, Vibration, Window};
use taraz_imu::spec::units::{DEG, DEG_PER_H, MICRO_G};
use taraz_imu::spec::GaussMarkov;
use taraz_imu::{DataForm, Grade, ImuErrorSpec};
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

/// `[errors]` table: an optional preset, then overrides (datasheet units).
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
    /// Accelerometer VRW, m/s/√h.
    pub vrw_m_s_sqrt_h: Option<f64>,
    /// Fixed accelerometer bias, µg (body).
    pub accel_bias_ug: Option<[f64; 3]>,
    /// Fixed gyro bias, °/h (body).
    pub gyro_bias_deg_h: Option<[f64; 3]>,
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
}

/// `[[sway]]` entry.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SwayToml {
    /// Amplitude per body axis, degrees.
    pub amplitude_deg: [f64; 3],
    /// Period per body axis, s.
    pub period_s: [f64; 3],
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

/// A scenario file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioFile {
    /// Short name.
    pub name: Option<String>,
    /// Free text.
    pub description: Option<String>,
    /// Duration, s.
    pub duration_s: f64,
    /// Sample rate, Hz.
    pub rate_hz: f64,
    /// RNG seed (default 1).
    #[serde(default = "default_seed")]
    pub seed: u64,
    /// Time of the first sample, s (default 0).
    #[serde(default)]
    pub t0_s: f64,
    /// Site.
    pub position: PositionToml,
    /// Base attitude.
    pub attitude: AttitudeToml,
    /// Sensor errors (default: ideal).
    #[serde(default)]
    pub errors: ErrorsToml,
    /// Sway disturbances.
    #[serde(default)]
    pub sway: Vec<SwayToml>,
    /// Vibration disturbances.
    #[serde(default)]
    pub vibration: Vec<VibrationToml>,
}

fn default_seed() -> u64 {
    1
}

fn window(start: Option<f64>, end: Option<f64>, what: &str) -> Result<Option<Window>, CliError> {
    match (start, end) {
        (None, None) => Ok(None),
        (Some(start), Some(end)) => Ok(Some(Window { start, end })),
        _ => Err(CliError::usage(format!(
            "{what}: give both start_s and end_s, or neither"
        ))),
    }
}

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

    /// The base attitude.
    pub fn attitude(&self) -> Attitude {
        Attitude::from_euler(
            self.attitude.roll_deg * DEG,
            self.attitude.pitch_deg * DEG,
            self.attitude.yaw_deg * DEG,
        )
    }

    /// The error specification.
    pub fn errors(&self) -> Result<ImuErrorSpec, CliError> {
        let e = &self.errors;
        let mut spec = match &e.grade {
            Some(g) => ImuErrorSpec::preset(g.parse::<Grade>()?),
            None => ImuErrorSpec::ideal(),
        };
        if e.white_only {
            spec = spec.white_only();
        }
        if let Some(x) = e.arw_deg_sqrt_h {
            spec = spec.with_arw_deg_sqrt_h(x);
        }
        if let Some(x) = e.vrw_m_s_sqrt_h {
            spec = spec.with_vrw_m_s_sqrt_h(x);
        }
        if let Some(b) = e.accel_bias_ug {
            spec = spec.with_accel_bias(Vector3::from(b) * MICRO_G);
        }
        if let Some(b) = e.gyro_bias_deg_h {
            spec = spec.with_gyro_bias(Vector3::from(b) * DEG_PER_H);
        }
        if let Some(s) = e.accel_bias_sigma_ug {
            spec.accel.bias_sigma = s * MICRO_G;
        }
        if let Some(s) = e.gyro_bias_sigma_deg_h {
            spec.gyro.bias_sigma = s * DEG_PER_H;
        }
        let tau = e.bias_tau_s.unwrap_or(300.0);
        if let Some(b) = e.accel_bias_instability_ug {
            spec.accel.bias_instability =
                Some(GaussMarkov::from_bias_instability(b * MICRO_G, tau));
        }
        if let Some(b) = e.gyro_bias_instability_deg_h {
            spec.gyro.bias_instability =
                Some(GaussMarkov::from_bias_instability(b * DEG_PER_H, tau));
        }
        spec.validate()?;
        Ok(spec)
    }

    /// The simulator scenario (validated).
    pub fn scenario(&self) -> Result<Scenario, CliError> {
        let p = &self.position;
        if !(p.lat_deg.is_finite() && p.lat_deg.abs() <= 90.0) {
            return Err(CliError::usage(format!(
                "position.lat_deg = {} is not a latitude in -90..90",
                p.lat_deg
            )));
        }
        let mut s = Scenario::new(
            self.position(),
            self.attitude(),
            self.duration_s,
            self.rate_hz,
            self.errors()?,
            self.seed,
        );
        s.t0 = self.t0_s;
        for (i, w) in self.sway.iter().enumerate() {
            s.sway.push(Sway {
                amplitude: Vector3::from(w.amplitude_deg) * DEG,
                period: Vector3::from(w.period_s),
                phase: Vector3::from(w.phase_deg.unwrap_or([0.0; 3])) * DEG,
                window: window(w.start_s, w.end_s, &format!("sway[{i}]"))?,
            });
        }
        for (i, v) in self.vibration.iter().enumerate() {
            let mut vib = Vibration::new(
                v.accel_rms_m_s2,
                v.gyro_rms_deg_s * DEG,
                v.f_low_hz,
                v.f_high_hz,
            );
            if let Some(c) = v.components {
                vib.components = c;
            }
            vib.window = window(v.start_s, v.end_s, &format!("vibration[{i}]"))?;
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
    let file = ScenarioFile::load(&args.scenario)?;
    let mut scenario = file
        .scenario()
        .map_err(|e| e.context(&args.scenario.display().to_string()))?;
    if let Some(seed) = args.seed {
        scenario.seed = seed;
    }
    let n = scenario.n_samples();
    if n < 2 {
        return Err(CliError::usage(format!(
            "{}: duration_s × rate_hz gives {n} samples, expected at least 2",
            args.scenario.display()
        )));
    }
    let iter = scenario.iter()?;
    let turn_on = iter.turn_on();
    let dt = scenario.dt();
    // Effective constant bias seen at rest: b + s ⊙ (true output) (scale-factor error).
    let (_, f_true, w_true) = scenario.truth(scenario.t0);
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
        for (k, s) in iter.enumerate() {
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
    let e = file.attitude().euler();
    let att = [e.roll / DEG, e.pitch / DEG, e.yaw / DEG];
    let ug = |v: &Vector3<f64>| [v[0] / MICRO_G, v[1] / MICRO_G, v[2] / MICRO_G];
    let dh = |v: &Vector3<f64>| [v[0] / DEG_PER_H, v[1] / DEG_PER_H, v[2] / DEG_PER_H];
    if let Some(tp) = &args.truth {
        let v = json!({
            "scenario": args.scenario.display().to_string(),
            "name": file.name,
            "description": file.description,
            "seed": scenario.seed,
            "position": {
                "lat_deg": file.position.lat_deg, "lon_deg": file.position.lon_deg,
                "height_m": file.position.height_m,
            },
            "attitude_deg": { "roll": att[0], "pitch": att[1], "heading": att[2] },
            "accel_bias_ug": ug(&accel_eff),
            "gyro_bias_deg_h": dh(&gyro_eff),
            "accel_bias_fixed_ug": ug(&scenario.errors.accel.bias),
            "gyro_bias_fixed_deg_h": dh(&scenario.errors.gyro.bias),
            "arw_deg_sqrt_h": scenario.errors.arw_deg_sqrt_h(),
            "vrw_m_s_sqrt_h": scenario.errors.vrw_m_s_sqrt_h(),
            "rate_hz": scenario.rate_hz,
            "duration_s": scenario.duration,
            "samples": n,
        });
        staged.stage_json(tp, &v)?;
    }
    staged.commit()?;
    let a = ug(&accel_eff);
    let g = dh(&gyro_eff);
    println!(
        "wrote {n} samples ({} s at {} Hz, seed {}) to {}",
        scenario.duration,
        scenario.rate_hz,
        scenario.seed,
        out.display()
    );
    println!(
        "truth: roll {:.4}°, pitch {:.4}°, yaw {:.4}°; accel bias [{:.2}, {:.2}, {:.2}] µg; gyro bias [{:.4}, {:.4}, {:.4}] °/h; ARW {:.4} °/√h, VRW {:.4} m/s/√h",
        att[0], att[1], att[2], a[0], a[1], a[2], g[0], g[1], g[2],
        scenario.errors.arw_deg_sqrt_h(),
        scenario.errors.vrw_m_s_sqrt_h()
    );
    if let Some(tp) = &args.truth {
        println!("truth written to {}", tp.display());
    }
    Ok(())
}
