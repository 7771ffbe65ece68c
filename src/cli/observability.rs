//! `taraz observability`: observability of the static (V = 0) error model for a chosen
//! set of measurements.
//!
//! The model is the 15-state error model of eq. 16 (`[δr, δV, ε, b_a, b_g]`) or the
//! 6-state model of eq. 25 (`[δV, ε]`), built by `taraz_sins::error_model` at the
//! scenario's position and attitude with the body at rest. States are rescaled so that
//! every coordinate is comparable: position errors in metres (east = (N+h)cos L δl,
//! north = (M+h) δL, height), velocity in m/s, attitude in rad, accelerometer biases as
//! b_a/g (the tilt they mimic, rad) and gyro biases as b_g/Ω_ie (in Earth rates).
//!
//! The analysis itself (Krylov rank, unobservable directions in echelon form, degree of
//! observability) is `taraz_filter::observability`; the scaling and the state names are
//! `taraz_sins::observability`. This module parses the options, builds `F` and `H`, and
//! formats the result.

use std::path::PathBuf;

use clap::{Args, ValueEnum};
use nalgebra::{DMatrix, DVector, Vector3};
use serde_json::json;
use taraz_earth::{Earth, Geodetic};
use taraz_filter::{describe, observability, Observability};
use taraz_sins::error_model::{f15, f6};
use taraz_sins::observability::{state_scale15, NAMES15, NAMES6};
use taraz_sins::{stationary_sensor_outputs, Attitude};

use super::cli_error::CliError;
use super::outputs::{check_distinct, Outputs};
use super::simulate::ScenarioFile;

/// Which error model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum StatesArg {
    /// 15 states of eq. 16: position, velocity, attitude, accelerometer and gyro biases.
    #[value(name = "15")]
    S15,
    /// 6 states of eq. 25: velocity and attitude.
    #[value(name = "6")]
    S6,
}

/// Options of `taraz observability`.
#[derive(Debug, Clone, Args)]
pub struct ObservabilityArgs {
    /// Scenario file (TOML, as for `simulate`) for the position and attitude; default: the
    /// paper's (34.35° N, 58.68° E, 1000 m; roll 1°, pitch −2°, yaw 30°).
    #[arg(long, value_name = "FILE.toml")]
    pub scenario: Option<PathBuf>,
    /// Measured quantities, comma separated: velocity, attitude, position.
    #[arg(long, value_name = "LIST", default_value = "velocity")]
    pub observe: String,
    /// Error model: 15 (eq. 16) or 6 (eq. 25).
    #[arg(long, value_enum, default_value_t = StatesArg::S15)]
    pub states: StatesArg,
    /// Write the results as JSON to FILE (`-` for stdout, replacing the text report).
    #[arg(long, value_name = "FILE|-")]
    pub json: Option<String>,
}

/// Result of the analysis: the library's [`Observability`] with the state names.
#[derive(Debug, Clone, PartialEq)]
pub struct Analysis {
    /// State names (scaled coordinates).
    pub names: Vec<String>,
    /// Rank, unobservable directions (unit vectors in scaled coordinates), singular
    /// values and degree of observability.
    pub obs: Observability,
}

/// Runs the analysis: the static (V = 0) error model in SI units, the selected
/// measurement rows, and [`taraz_filter::observability()`] in the scaled coordinates of
/// [`state_scale15`] (the 6-state model is unscaled).
pub fn analyse(
    earth: &Earth,
    pos: &Geodetic,
    att: &Attitude,
    states: StatesArg,
    observe: &[&str],
) -> Result<Analysis, CliError> {
    let c = att.c_b_n();
    let (f_b, _) = stationary_sensor_outputs(earth, pos, att);
    let v0 = Vector3::zeros();
    let (f, scale, names): (DMatrix<f64>, Option<DVector<f64>>, &[&str]) = match states {
        StatesArg::S15 => {
            let f = f15(earth, pos, &v0, &c, &f_b);
            let f = DMatrix::from_fn(15, 15, |i, j| f[(i, j)]);
            (f, Some(state_scale15(earth, pos)), &NAMES15)
        }
        StatesArg::S6 => {
            let f = f6(earth, pos, &v0, &c, &f_b);
            (DMatrix::from_fn(6, 6, |i, j| f[(i, j)]), None, &NAMES6)
        }
    };
    let n = f.ncols();
    let mut rows: Vec<usize> = Vec::new();
    for o in observe {
        let offset = match (*o, states) {
            ("position", StatesArg::S15) => 0,
            ("velocity", StatesArg::S15) => 3,
            ("attitude", StatesArg::S15) => 6,
            ("velocity", StatesArg::S6) => 0,
            ("attitude", StatesArg::S6) => 3,
            ("position", StatesArg::S6) => {
                return Err(CliError::usage(
                    "--observe position needs --states 15 (the 6-state model has no position)",
                ))
            }
            (other, _) => {
                return Err(CliError::usage(format!(
                "--observe: '{other}' is not a measurement; expected velocity, attitude, position"
            )))
            }
        };
        for k in 0..3 {
            if !rows.contains(&(offset + k)) {
                rows.push(offset + k);
            }
        }
    }
    let mut h = DMatrix::zeros(rows.len(), n);
    for (r, &c) in rows.iter().enumerate() {
        h[(r, c)] = 1.0;
    }
    let obs = observability(&f, &h, scale.as_ref())
        .map_err(|e| CliError::internal(format!("observability analysis: {e}")))?;
    Ok(Analysis {
        names: names.iter().map(|s| s.to_string()).collect(),
        obs,
    })
}

/// Runs `taraz observability`.
pub fn run(args: &ObservabilityArgs) -> Result<(), CliError> {
    let observe: Vec<&str> = args
        .observe
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .collect();
    if observe.is_empty() {
        return Err(CliError::usage(
            "--observe needs at least one of velocity, attitude, position",
        ));
    }
    if let (Some(sc), Some(j)) = (&args.scenario, &args.json) {
        check_distinct(
            &[("--scenario", sc.as_path())],
            &[("--json", std::path::Path::new(j))],
        )?;
    }
    let (pos, att, source) = match &args.scenario {
        Some(p) => {
            let s = ScenarioFile::load(p)?;
            if !(s.position.lat_deg.is_finite() && s.position.lat_deg.abs() < 90.0) {
                return Err(CliError::usage(format!(
                    "{}: position.lat_deg must be in (-90, 90)",
                    p.display()
                )));
            }
            (s.position(), s.attitude(), p.display().to_string())
        }
        None => (
            Geodetic::from_degrees(34.35, 58.68, 1000.0),
            Attitude::from_euler(1f64.to_radians(), (-2f64).to_radians(), 30f64.to_radians()),
            "the paper's scenario".to_string(),
        ),
    };
    let earth = Earth::default();
    let a = analyse(&earth, &pos, &att, args.states, &observe)?;
    let n = a.names.len();
    let dirs: Vec<String> = a
        .obs
        .unobservable
        .iter()
        .map(|v| describe(v, &a.names))
        .collect();
    let (lat, lon, h) = pos.to_degrees();
    let e = att.euler();
    let value = json!({
        "scenario": source,
        "lat_deg": lat, "lon_deg": lon, "height_m": h,
        "attitude_deg": { "roll": e.roll.to_degrees(), "pitch": e.pitch.to_degrees(), "heading": e.yaw.to_degrees() },
        "states": a.names,
        "observe": observe,
        "rank": a.obs.rank,
        "dimension": n,
        "unobservable_directions": dirs,
        "unobservable_vectors": a.obs.unobservable.iter().map(|v| v.iter().copied().collect::<Vec<_>>()).collect::<Vec<_>>(),
        "singular_values": a.obs.singular_values,
        "degree_of_observability": a.names.iter().zip(&a.obs.degree)
            .map(|(k, d)| (k.clone(), json!(d))).collect::<serde_json::Map<_, _>>(),
    });
    if let Some(t) = &args.json {
        let mut out = Outputs::new();
        out.stage_json(std::path::Path::new(t), &value)?;
        out.commit()?;
    }
    if args.json.as_deref() != Some("-") {
        println!(
            "taraz observability: {n}-state static model at {lat:.4}° N, {lon:.4}° E, {h:.0} m; roll {:.2}°, pitch {:.2}°, yaw {:.2}° ({source})",
            e.roll.to_degrees(),
            e.pitch.to_degrees(),
            e.yaw.to_degrees()
        );
        println!("  measured: {}", observe.join(", "));
        println!(
            "  rank of the observability matrix: {} of {n} ({} unobservable direction{})",
            a.obs.rank,
            n - a.obs.rank,
            if n - a.obs.rank == 1 { "" } else { "s" }
        );
        for d in &dirs {
            println!("    unobservable: {d}");
        }
        println!("  degree of observability per state (1 = best, 0 = unobservable):");
        for (k, d) in a.names.iter().zip(&a.obs.degree) {
            println!("    {k:<8} {d:.3e}");
        }
        println!(
            "  states: δp_E = (N+h)cos L·δl, δp_N = (M+h)·δL (m); ε in rad; b_a/g is the tilt (rad) an accelerometer bias mimics; b_g/Ω is a gyro bias in Earth rates (Ω = 7.292115e-5 rad/s)"
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn analysis_of_the_paper_scenario() {
        let pos = Geodetic::from_degrees(34.35, 58.68, 1000.0);
        let att = Attitude::from_euler(1f64.to_radians(), (-2f64).to_radians(), 30f64.to_radians());
        let a = analyse(&Earth::default(), &pos, &att, StatesArg::S15, &["velocity"]).unwrap();
        assert_eq!(a.obs.rank, 9);
        assert_eq!(describe(&a.obs.unobservable[0], &a.names), "δp_E");
        assert!(analyse(&Earth::default(), &pos, &att, StatesArg::S6, &["position"]).is_err());
    }
}
