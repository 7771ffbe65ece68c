//! `taraz align LOG`: static alignment and bias calibration of a recorded IMU log.
//!
//! Parses the options, reads the log ([`LogArgs`]), picks the span (whole log checked
//! static, `--window`, or the static detector's longest quiet span), builds the
//! configuration with `taraz_align::policy::config_for_log` (noise from a grade, given
//! densities or the data's Allan deviation; priors; timing), runs the methods with
//! `taraz_align::align_methods`, judges each with `taraz_align::report::MethodReport` and
//! prints / writes JSON / plots through [`super::align_output`].

use std::path::{Path, PathBuf};

use clap::Args;
use taraz_align::config::{Mode, MotionPolicy};
use taraz_align::policy::{config_for_log, methods_for, static_span, LogOptions, NoiseSource};
use taraz_align::report::MethodReport;
use taraz_align::{align_methods, AlignError, Method};
use taraz_earth::Geodetic;
use taraz_imu::units::{DEG, DEG_PER_H, DEG_PER_SQRT_H, MICRO_G, MPS_PER_SQRT_H};
use taraz_imu::{Grade, ImuLog, StaticChecks};
use taraz_sins::Attitude;

use super::align_output::{plot_data, print_report, to_json, Context, Outcome, Truth};
use super::cli_error::{require_extension, CliError};
pub use super::log_args::LogArgs;
use super::outputs::{check_distinct, Outputs};
use super::plot;

/// Options of `taraz align`.
#[derive(Debug, Clone, Args)]
pub struct AlignArgs {
    /// How to read the log.
    #[command(flatten)]
    pub input: LogArgs,
    /// Latitude of the IMU, degrees (north positive).
    #[arg(long, allow_hyphen_values = true)]
    pub lat: f64,
    /// Longitude, degrees (east positive).
    #[arg(long, allow_hyphen_values = true)]
    pub lon: f64,
    /// Ellipsoidal height, m.
    #[arg(long, allow_hyphen_values = true)]
    pub height: f64,
    /// Aligner: coarse (analytic, eq. 17-22), traditional (15-state EKF, eq. 16),
    /// proposed (bias means + 6-state EKF, eq. 23-25) or all.
    #[arg(long, default_value = "proposed", value_parser = ["coarse", "traditional", "proposed", "inertial-coarse", "inertial", "two-position", "multi-position", "all", "auto"])]
    pub method: String,
    /// Known attitude ROLL,PITCH,YAW in degrees (calibration mode: every bias observable).
    #[arg(long, value_name = "ROLL,PITCH,YAW", allow_hyphen_values = true)]
    pub attitude: Option<String>,
    /// 1σ accuracy of --attitude, degrees.
    #[arg(
        long,
        value_name = "DEG",
        default_value_t = 0.01,
        requires = "attitude"
    )]
    pub attitude_sigma: f64,
    /// Filter noise from a grade preset: navigation, tactical, industrial-mems, consumer-mems.
    #[arg(long, value_name = "G", conflicts_with_all = ["arw", "vrw", "noise_from_data"])]
    pub grade: Option<String>,
    /// Gyro angle random walk, °/√h (with --vrw).
    #[arg(
        long,
        value_name = "DEG_SQRT_H",
        requires = "vrw",
        conflicts_with = "noise_from_data"
    )]
    pub arw: Option<f64>,
    /// Accelerometer velocity random walk, m/s/√h (with --arw).
    #[arg(
        long,
        value_name = "M_S_SQRT_H",
        requires = "arw",
        conflicts_with = "noise_from_data"
    )]
    pub vrw: Option<f64>,
    /// Filter noise from the log itself (Allan deviation); the default when no noise is given.
    #[arg(long)]
    pub noise_from_data: bool,
    /// Prior 1σ of the accelerometer biases, µg (default: from --grade, else 2000).
    #[arg(long, value_name = "UG")]
    pub prior_accel_bias: Option<f64>,
    /// Prior 1σ of the gyro biases, °/h (default: from --grade, else 10).
    #[arg(long, value_name = "DEG_H")]
    pub prior_gyro_bias: Option<f64>,
    /// Use the samples with START <= t <= END (s, the log's time stamps).
    #[arg(long, value_name = "START:END", conflicts_with = "auto_window")]
    pub window: Option<String>,
    /// Use the static detector's longest quiet span.
    #[arg(long)]
    pub auto_window: bool,
    /// Write the results as JSON to FILE (`-` for stdout, replacing the text report).
    #[arg(long, value_name = "FILE|-")]
    pub json: Option<String>,
    /// Plot estimates with ±3σ against time (PNG or SVG by extension).
    #[arg(long, value_name = "FILE")]
    pub plot: Option<PathBuf>,
    /// Truth file (JSON from `taraz simulate --truth`): plot errors against it and report them.
    #[arg(long, value_name = "FILE")]
    pub truth: Option<PathBuf>,
}

fn parse_triple(text: &str, what: &str) -> Result<[f64; 3], CliError> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    if parts.len() != 3 {
        return Err(CliError::usage(format!(
            "{what} '{text}' has {} values, expected 3 comma-separated numbers",
            parts.len()
        )));
    }
    let mut out = [0.0; 3];
    for (o, p) in out.iter_mut().zip(&parts) {
        *o = p
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| CliError::usage(format!("{what}: '{p}' is not a finite number")))?;
    }
    Ok(out)
}

fn parse_window(text: &str) -> Result<(f64, f64), CliError> {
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

/// The span of the log to align and how it was chosen.
fn select_span(log: &ImuLog, args: &AlignArgs) -> Result<(ImuLog, &'static str), CliError> {
    let sub = |first: usize, end: usize| ImuLog {
        samples: log.samples[first..end].to_vec(),
        dt: log.dt,
        meta: log.meta.clone(),
    };
    if let Some(w) = &args.window {
        let (a, b) = parse_window(w)?;
        let (t0, t1) = (log.samples[0].t, log.samples[log.len() - 1].t);
        let first = log.samples.partition_point(|s| s.t < a);
        let end = log.samples.partition_point(|s| s.t <= b).max(first);
        if end - first < 2 {
            return Err(CliError::usage(format!(
                "--window {w} holds {} samples; the log spans {t0} .. {t1} s",
                end - first
            )));
        }
        return Ok((sub(first, end), "--window"));
    }
    if args.auto_window {
        let s = static_span(log, MotionPolicy::TrimToQuiet).map_err(|e| match e {
            AlignError::Degenerate(_) => {
                CliError::usage("--auto-window: the static detector found no quiet span in the log")
            }
            e => e.into(),
        })?;
        if s.end - s.first < 2 {
            return Err(CliError::usage(
                "--auto-window: the quiet span is too short",
            ));
        }
        let how = if s.whole {
            "auto-window (whole log is quiet)"
        } else {
            "auto-window (longest quiet span)"
        };
        return Ok((sub(s.first, s.end), how));
    }
    static_span(log, MotionPolicy::Refuse).map_err(|e| match e {
        AlignError::Moving { .. } => {
            CliError::usage(format!("{e}; use --auto-window or --window START:END"))
        }
        e => e.into(),
    })?;
    Ok((log.clone(), "whole log"))
}

/// The filter-noise source of the flags (checked before the log is read).
fn noise_source(args: &AlignArgs) -> Result<NoiseSource, CliError> {
    if let Some(g) = &args.grade {
        return Ok(NoiseSource::Grade(g.parse::<Grade>()?));
    }
    if let (Some(arw), Some(vrw)) = (args.arw, args.vrw) {
        if !(arw.is_finite() && arw > 0.0 && vrw.is_finite() && vrw > 0.0) {
            return Err(CliError::usage("--arw and --vrw must be finite and > 0"));
        }
        return Ok(NoiseSource::Given {
            arw: arw * DEG_PER_SQRT_H,
            vrw: vrw * MPS_PER_SQRT_H,
        });
    }
    Ok(NoiseSource::FromData)
}

/// Bad input (exit 2) when every method failed, naming each failure; `Ok` when at least
/// one succeeded (the failures are then reported beside the results).
fn all_failed(outcomes: &[Outcome]) -> Result<(), CliError> {
    if outcomes.iter().any(|(_, r)| r.is_ok()) {
        return Ok(());
    }
    let why: Vec<String> = outcomes
        .iter()
        .filter_map(|(m, r)| r.as_ref().err().map(|e| (m, e)))
        .map(|(m, e)| match outcomes.len() {
            1 => e.to_string(),
            _ => format!("{}: {e}", m.name()),
        })
        .collect();
    Err(CliError::usage(why.join("; ")))
}

/// Refuses outputs that are the same file as an input or as each other.
fn check_outputs(args: &AlignArgs) -> Result<(), CliError> {
    let mut inputs = args.input.inputs();
    if let Some(t) = &args.truth {
        inputs.push(("--truth", t));
    }
    let outputs = LogArgs::outputs(args.json.as_deref(), args.plot.as_deref());
    check_distinct(&inputs, &outputs)
}

/// Runs `taraz align`.
pub fn run(args: &AlignArgs) -> Result<(), CliError> {
    // Validate cheap options before reading the file.
    if let Some(p) = &args.plot {
        require_extension(p, &["png", "svg"])?;
    }
    if !(args.lat.is_finite() && args.lat.abs() <= 90.0) {
        return Err(CliError::usage(format!(
            "--lat {} is not a latitude in -90..90 degrees",
            args.lat
        )));
    }
    if !(args.lon.is_finite() && args.height.is_finite()) {
        return Err(CliError::usage("--lon and --height must be finite"));
    }
    if !(args.attitude_sigma.is_finite() && args.attitude_sigma > 0.0) {
        return Err(CliError::usage("--attitude-sigma must be > 0 degrees"));
    }
    for (flag, v) in [
        ("--prior-accel-bias", args.prior_accel_bias),
        ("--prior-gyro-bias", args.prior_gyro_bias),
    ] {
        if v.is_some_and(|v| !(v.is_finite() && v > 0.0)) {
            return Err(CliError::usage(format!("{flag} must be finite and > 0")));
        }
    }
    let noise = noise_source(args)?;
    check_outputs(args)?;
    let known = match &args.attitude {
        Some(a) => Some(parse_triple(a, "--attitude")?),
        None => None,
    };
    let truth = match &args.truth {
        Some(p) => Some(Truth::load(p)?),
        None => None,
    };

    let full = args.input.load()?;
    let position = Geodetic::from_degrees(args.lat, args.lon, args.height);
    let checks = StaticChecks {
        gravity: taraz_earth::normal_gravity(position.lat, position.height),
        ..StaticChecks::default()
    };
    if !Method::from_name(&args.method).is_some_and(|m| m.moving_base()) && args.method != "auto" {
        full.check_static(&checks)
            .map_err(|e| CliError::from(e).context(&args.input.log.display().to_string()))?;
    }
    let full_span = (
        full.samples[0].t,
        full.samples[full.len() - 1].t,
        full.len(),
    );
    let (methods, why) = methods_for(&args.method, &full)?;
    let moving = methods.iter().all(Method::moving_base);
    let (log, how) = if moving {
        (full.clone(), "whole log (moving-base method)")
    } else {
        select_span(&full, args)?
    };

    let mode = match known {
        Some([r, p, y]) => Mode::KnownAttitude {
            reference: Attitude::from_euler(r * DEG, p * DEG, y * DEG).c_b_n(),
            sigma: args.attitude_sigma * DEG,
        },
        None => Mode::UnknownAttitude,
    };
    let opts = LogOptions {
        noise,
        prior_accel_bias: args.prior_accel_bias.map(|v| v * MICRO_G),
        prior_gyro_bias: args.prior_gyro_bias.map(|v| v * DEG_PER_H),
        record_history: args.plot.is_some(),
    };
    let setup = config_for_log(&log, position, mode, &opts)?;
    let cfg = &setup.config;
    let results = align_methods(log.samples.iter(), cfg, &methods)?;
    let outcomes: Vec<Outcome> = methods
        .iter()
        .zip(results)
        .map(|(m, r)| (*m, r.map(|r| MethodReport::new(&r, cfg))))
        .collect();
    all_failed(&outcomes)?;

    let ctx = Context {
        args,
        source: args.input.log.display().to_string(),
        full_span,
        rate: 1.0 / full.dt,
        window: (log.samples[0].t, log.samples[log.len() - 1].t),
        samples: log.len(),
        how,
        why,
        seen: setup.seen,
        noise: (cfg.noise.gyro_arw().max(), cfg.noise.accel_vrw().max()),
        origin: setup.origin,
        known,
        truth,
        priors: (cfg.priors.accel_bias, cfg.priors.gyro_bias),
    };
    // Compute every output first, then write them all (or none), then the report.
    let json_to_stdout = args.json.as_deref() == Some("-");
    let mut out = Outputs::new();
    if let Some(target) = &args.json {
        out.stage_json(Path::new(target), &to_json(&ctx, &outcomes))?;
    }
    if let Some(p) = &args.plot {
        let rep = outcomes
            .iter()
            .rev()
            .filter_map(|(_, r)| r.as_ref().ok())
            .find(|r| r.history.is_some())
            .ok_or_else(|| {
                CliError::usage("--plot needs a filter method (traditional, proposed or all)")
            })?;
        plot::stage_alignment(&mut out, p, &plot_data(&ctx, rep)?)?;
    }
    out.commit()?;
    if !json_to_stdout {
        print_report(&ctx, &outcomes);
        if let Some(p) = &args.plot {
            println!("plot written to {}", p.display());
        }
    }
    // exit 3 when a method ran but its filter does not fit the data
    let misfit: Vec<&str> = outcomes
        .iter()
        .filter_map(|(m, r)| r.as_ref().ok().map(|r| (m, r)))
        .filter(|(_, r)| r.warnings.iter().any(|w| w.code == "nis-high"))
        .map(|(m, _)| m.name())
        .collect();
    if !misfit.is_empty() {
        return Err(CliError::Misfit(format!(
            "the model does not fit the data ({}): see the warnings",
            misfit.join(", ")
        )));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn window_parsing_rejects_reversed_spans() {
        assert_eq!(parse_window("1:2.5").unwrap(), (1.0, 2.5));
        assert!(parse_window("3:2").is_err());
        assert!(parse_window("3").is_err());
        assert!(parse_window("a:2").is_err());
    }

    #[test]
    fn exit_2_only_when_every_method_failed() {
        let e = || Err(AlignError::Config("x".into()));
        let both: Vec<Outcome> = vec![(Method::Coarse, e()), (Method::Proposed, e())];
        match all_failed(&both) {
            Err(CliError::Usage(m)) => assert!(m.contains("coarse: ") && m.contains("proposed: ")),
            other => panic!("{other:?}"),
        }
        assert!(
            all_failed(&both[..0]).is_err(),
            "no method at all is a failure too"
        );
        let cfg = taraz_scenario::Scenario::paper().config(1);
        let log: Vec<_> = taraz_scenario::Scenario::paper()
            .stream(1)
            .unwrap()
            .take(1101)
            .collect();
        let ok = taraz_align::align(log.iter(), &cfg, Method::Coarse).unwrap();
        let mixed: Vec<Outcome> = vec![
            (Method::Coarse, Ok(MethodReport::new(&ok, &cfg))),
            (Method::Proposed, e()),
        ];
        assert!(all_failed(&mixed).is_ok());
    }
}
