//! `taraz align LOG`: static alignment and bias calibration of a recorded IMU log.
//!
//! Parses the options, reads the log ([`LogArgs`]), picks the span (whole log checked
//! static, `--window`, or the static detector's longest quiet span), builds the
//! configuration with `taraz_align::policy::config_for_log` (noise from a grade, given
//! densities or the data's Allan deviation; priors; timing), runs the methods with
//! `taraz_align::align_methods`, judges each with `taraz_align::report::MethodReport` and
//! prints / writes JSON / plots through [`super::align_output`].

use std::borrow::Cow;
use std::path::{Path, PathBuf};

use clap::Args;
use taraz_align::config::Mode;
use taraz_align::policy::{
    choose_span, config_for_log_detected, estimate_grade, methods_for, priors_for, require_static,
    windows_group, LogOptions, NoiseSource, SpanOptions,
};
use taraz_align::report::MethodReport;
use taraz_align::sanity::{check_log, SanityContext};
use taraz_align::{align_methods, AlignError, Method};
use taraz_earth::Geodetic;
use taraz_imu::detect::StaticReport;
use taraz_imu::units::{DEG, DEG_PER_H, DEG_PER_SQRT_H, MICRO_G, MPS_PER_SQRT_H};
use taraz_imu::{Grade, ImuLog, StaticChecks};
use taraz_sins::Attitude;

use super::align_output::{plot_data, print_report, to_json, Context, Outcome, Truth};
use super::cli_error::{require_extension, CliError};
use super::common::{attitude_deg, finite_in, limits, parse_window, positive_up_to};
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
    #[arg(long, allow_hyphen_values = true, value_parser = finite_in(limits::LAT_DEG.0, limits::LAT_DEG.1, "degrees"))]
    pub lat: f64,
    /// Longitude, degrees (east positive).
    #[arg(long, allow_hyphen_values = true, value_parser = finite_in(limits::LON_DEG.0, limits::LON_DEG.1, "degrees"))]
    pub lon: f64,
    /// Ellipsoidal height, m.
    #[arg(long, allow_hyphen_values = true, value_parser = finite_in(limits::HEIGHT_M.0, limits::HEIGHT_M.1, "m"))]
    pub height: f64,
    /// Aligner: coarse (analytic, eq. 17-22), traditional (15-state EKF, eq. 16),
    /// proposed (bias means + 6-state EKF, eq. 23-25) or all.
    #[arg(long, default_value = "proposed", value_parser = ["coarse", "traditional", "proposed", "inertial-coarse", "inertial", "two-position", "multi-position", "all", "auto"])]
    pub method: String,
    /// Known attitude ROLL,PITCH,YAW in degrees (calibration mode: every bias observable).
    #[arg(long, value_name = "ROLL,PITCH,YAW", allow_hyphen_values = true, value_parser = attitude_deg)]
    pub attitude: Option<String>,
    /// 1σ accuracy of --attitude, degrees.
    #[arg(
        long,
        value_name = "DEG",
        default_value_t = 0.01,
        requires = "attitude",
        value_parser = positive_up_to(limits::ATTITUDE_SIGMA_DEG, "degrees")
    )]
    pub attitude_sigma: f64,
    /// Bias priors from a grade preset: navigation, tactical, industrial-mems, consumer-mems
    /// (the filter noise still comes from the data, or from --arw/--vrw).
    #[arg(long, value_name = "G")]
    pub grade: Option<String>,
    /// Gyro angle random walk, °/√h (with --vrw).
    #[arg(
        long,
        value_name = "DEG_SQRT_H",
        requires = "vrw",
        value_parser = positive_up_to(limits::ARW_DEG_SQRT_H, "°/√h"),
        conflicts_with = "noise_from_data"
    )]
    pub arw: Option<f64>,
    /// Accelerometer velocity random walk, m/s/√h (with --arw).
    #[arg(
        long,
        value_name = "M_S_SQRT_H",
        requires = "arw",
        value_parser = positive_up_to(limits::VRW_M_S_SQRT_H, "m/s/√h"),
        conflicts_with = "noise_from_data"
    )]
    pub vrw: Option<f64>,
    /// Filter noise from the log itself (Allan deviation); the default when no noise is given.
    #[arg(long)]
    pub noise_from_data: bool,
    /// Prior 1σ of the accelerometer biases, µg (default: from --grade, else 2000).
    #[arg(long, value_name = "UG", value_parser = positive_up_to(limits::ACCEL_BIAS_UG, "µg"))]
    pub prior_accel_bias: Option<f64>,
    /// Prior 1σ of the gyro biases, °/h (default: from --grade, else 10).
    #[arg(long, value_name = "DEG_H", value_parser = positive_up_to(limits::GYRO_BIAS_DEG_H, "°/h"))]
    pub prior_gyro_bias: Option<f64>,
    /// Use the samples with START <= t <= END (s, the log's time stamps); more than once to
    /// use several windows of the same attitude together (static methods only).
    #[arg(long, value_name = "START:END", conflicts_with = "auto_window")]
    pub window: Vec<String>,
    /// Use the static detector's quiet spans: the longest group of spans joined across
    /// short bursts that left the attitude unchanged (every span is listed).
    #[arg(long)]
    pub auto_window: bool,
    /// Shortest quiet span --auto-window keeps, s.
    #[arg(long, value_name = "SECONDS", default_value_t = 10.0)]
    pub min_quiet: f64,
    /// Write the results as JSON to FILE (`-` for stdout, replacing the text report).
    #[arg(long, value_name = "FILE|-")]
    pub json: Option<String>,
    /// Plot estimates with ±3σ against time (PNG or SVG by extension).
    #[arg(long, value_name = "FILE")]
    pub plot: Option<PathBuf>,
    /// Truth file (JSON from `taraz simulate --truth`): plot errors against it and report them.
    #[arg(long, value_name = "FILE")]
    pub truth: Option<PathBuf>,
    /// Read the whole log into memory instead of two passes over the file (the reference
    /// path the streamed one is tested against).
    #[arg(long, hide = true)]
    pub in_memory: bool,
    /// Stream a file larger than BYTES (default [`STREAM_ABOVE_BYTES`]); smaller files
    /// are read once into memory. Hidden: the tests set 0 to stream every file.
    #[arg(long, hide = true, value_name = "BYTES", default_value_t = STREAM_ABOVE_BYTES)]
    pub stream_above: u64,
}

/// Files up to this size (16 MiB, ≈ 15 min at 200 Hz) are read once into memory (one
/// parse: ≈ 110 B per sample plus the span copy, ≲ 50 MB); larger ones are streamed in
/// passes (memory bounded by the span, ≈ 49 MB for 12 h at 200 Hz; docs/performance.md).
/// So the peak memory is bounded independently of the log's length either way.
pub const STREAM_ABOVE_BYTES: u64 = 16 << 20;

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

/// The span(s) of the log chosen for the static methods.
pub struct Selection<'a> {
    /// The samples to align (several spans joined, re-stamped at the nominal interval);
    /// the whole log borrowed, not copied, when it is used whole.
    pub log: Cow<'a, ImuLog>,
    /// The static detector's report on [`Self::log`] (default options) when the
    /// selection ran it on exactly these samples, for the priors (not run twice).
    pub report: Option<StaticReport>,
    /// How the span was chosen.
    pub how: &'static str,
    /// The spans used, (start, stop) s in the log's time.
    pub used: Vec<(f64, f64)>,
    /// Every quiet span the detector found, (start, stop) s (empty when not run).
    pub quiet: Vec<(f64, f64)>,
}

/// The span of the log to align and how it was chosen.
fn select_span<'a>(log: &'a ImuLog, args: &AlignArgs) -> Result<Selection<'a>, CliError> {
    let sub = |first: usize, end: usize| {
        Cow::Owned(ImuLog {
            samples: log.samples[first..end].to_vec(),
            dt: log.dt,
            meta: log.meta.clone(),
        })
    };
    let span = |first: usize, end: usize| (log.samples[first].t, log.samples[end - 1].t + log.dt);
    if !args.window.is_empty() {
        let mut ranges = Vec::new();
        for w in &args.window {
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
            ranges.push((first, end));
        }
        ranges.sort_unstable();
        if ranges.len() == 1 {
            let (first, end) = ranges[0];
            return Ok(Selection {
                log: sub(first, end),
                report: None,
                how: "--window",
                used: vec![span(first, end)],
                quiet: Vec::new(),
            });
        }
        let group =
            windows_group(log, &ranges).map_err(|e| CliError::usage(format!("--window: {e}")))?;
        return Ok(Selection {
            log: Cow::Owned(group.joined_log(log)),
            report: None,
            how: "several --window (joined)",
            used: group.spans.iter().map(|s| (s.start, s.stop)).collect(),
            quiet: Vec::new(),
        });
    }
    if args.auto_window {
        let opts = SpanOptions {
            min_quiet: args.min_quiet,
            ..SpanOptions::default()
        };
        let choice =
            choose_span(log, &opts).map_err(|e| CliError::usage(format!("--auto-window: {e}")))?;
        let quiet = choice
            .report
            .quiet
            .iter()
            .map(|q| (q.start, q.stop))
            .collect();
        let best = &choice.groups[0];
        let how = auto_how(&choice);
        return Ok(Selection {
            log: Cow::Owned(best.joined_log(log)),
            report: None,
            how,
            used: best.spans.iter().map(|s| (s.start, s.stop)).collect(),
            quiet,
        });
    }
    let report = require_static(log).map_err(|e| match e {
        AlignError::Moving { .. } => {
            CliError::usage(format!("{e}; use --auto-window or --window START:END"))
        }
        e => e.into(),
    })?;
    Ok(Selection {
        log: Cow::Borrowed(log),
        report: Some(report),
        how: "whole log",
        used: vec![span(0, log.len())],
        quiet: Vec::new(),
    })
}

/// How `--auto-window` chose its span (the text of the report).
pub(super) fn auto_how(choice: &taraz_align::policy::SpanChoice) -> &'static str {
    if choice.whole {
        "auto-window (whole log is quiet)"
    } else if choice.groups[0].spans.len() > 1 {
        "auto-window (quiet spans joined across short bursts)"
    } else {
        "auto-window (longest quiet span)"
    }
}

/// The reader's at-rest checks at the site (its normal gravity).
pub(super) fn static_checks(position: Geodetic) -> StaticChecks {
    StaticChecks {
        gravity: taraz_earth::normal_gravity(position.lat, position.height),
        ..StaticChecks::default()
    }
}

/// The sanity checks' context: the site, the mode and the accelerometer-bias prior.
pub(super) fn sanity_context(
    position: Geodetic,
    mode: &Mode,
    opts: &LogOptions,
) -> Result<SanityContext, CliError> {
    let priors = priors_for(
        opts.prior_grade,
        opts.prior_accel_bias,
        opts.prior_gyro_bias,
    )?;
    Ok(SanityContext {
        position,
        earth: taraz_earth::Earth::default(),
        mode: mode.clone(),
        prior_accel_bias: priors.accel_bias,
    })
}

/// The filter-noise source of the flags (checked before the log is read).
fn noise_source(args: &AlignArgs) -> Result<NoiseSource, CliError> {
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

/// What `taraz align` computed, before the outputs are written (either path).
pub struct Prepared {
    /// First and last time stamp and sample count of the whole log.
    pub full_span: (f64, f64, usize),
    /// Nominal sample interval, s.
    pub dt: f64,
    /// The spans used, (start, stop) s.
    pub used: Vec<(f64, f64)>,
    /// Every quiet span the detector found (`--auto-window`).
    pub quiet: Vec<(f64, f64)>,
    /// Sanity warnings on the whole log.
    pub sanity: Vec<taraz_align::AlignWarning>,
    /// Grade estimate of the span.
    pub grade: taraz_align::policy::GradeEstimate,
    /// Samples used.
    pub samples: usize,
    /// How the span was chosen.
    pub how: &'static str,
    /// Why these methods.
    pub why: String,
    /// Configuration and the noise seen.
    pub setup: taraz_align::policy::LogSetup,
    /// One outcome per method.
    pub outcomes: Vec<Outcome>,
}

/// True when `taraz align` reads the log in passes ([`super::align_stream`]): a static
/// method named (`coarse`, `traditional`, `proposed`, `all`) and a file larger than
/// `--stream-above` (or stdin with one `--window`).
fn streamable(args: &AlignArgs) -> bool {
    let static_method = match Method::from_name(&args.method) {
        Some(m) => !m.moving_base(),
        None => args.method == "all",
    };
    let large = || std::fs::metadata(&args.input.log).map_or(true, |m| m.len() > args.stream_above);
    !args.in_memory
        && static_method
        && if args.input.rereadable() {
            large()
        } else {
            args.window.len() == 1
        }
}

/// The whole log read into memory: every method, stdin, and the refusals whose message
/// describes the motion.
fn prepare_in_memory(
    args: &AlignArgs,
    position: Geodetic,
    mode: &Mode,
    opts: &LogOptions,
) -> Result<Prepared, CliError> {
    let full = args.input.load()?;
    let full_span = (
        full.samples[0].t,
        full.samples[full.len() - 1].t,
        full.len(),
    );
    let (methods, why) = methods_for(&args.method, &full)?;
    let moving = methods.iter().all(Method::moving_base);
    // the reader's validation first: it knows the data form (rates vs increments, units)
    // and names the span; the sanity checks then judge what passed
    let checks = static_checks(position);
    if !Method::from_name(&args.method).is_some_and(|m| m.moving_base()) && args.method != "auto" {
        full.check_static(&checks)
            .map_err(|e| CliError::from(e).context(&args.input.log.display().to_string()))?;
    }
    // sanity checks of the data against the site and options (static methods: a moving
    // base legitimately turns)
    let sanity = if moving {
        Vec::new()
    } else {
        let sc = sanity_context(position, mode, opts)?;
        check_log(&full, &sc)
            .map_err(|e| CliError::from(e).context(&args.input.log.display().to_string()))?
    };
    if moving && args.window.len() > 1 {
        return Err(CliError::usage(
            "several --window are accepted by the static methods only (coarse, traditional, proposed, all); a moving-base method uses one continuous log",
        ));
    }
    let sel = if moving {
        let n = full.len();
        Selection {
            log: Cow::Borrowed(&full),
            report: None,
            how: "whole log (moving-base method)",
            used: vec![(full.samples[0].t, full.samples[n - 1].t + full.dt)],
            quiet: Vec::new(),
        }
    } else {
        select_span(&full, args)?
    };
    let (log, how): (&ImuLog, _) = (&sel.log, sel.how);
    let earth = taraz_earth::Earth::default();
    let grade = estimate_grade(
        log,
        earth.omega_ie,
        earth.gravity(position.lat, position.height),
    );
    let setup = config_for_log_detected(log, sel.report.as_ref(), position, mode.clone(), opts)?;
    let cfg = &setup.config;
    let results = align_methods(log.samples.iter(), cfg, &methods)?;
    let outcomes: Vec<Outcome> = methods
        .iter()
        .zip(results)
        .map(|(m, r)| (*m, r.map(|r| MethodReport::new(&r, cfg))))
        .collect();
    Ok(Prepared {
        full_span,
        dt: full.dt,
        used: sel.used,
        quiet: sel.quiet,
        sanity,
        grade,
        samples: log.len(),
        how,
        why,
        setup,
        outcomes,
    })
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

    let position = Geodetic::from_degrees(args.lat, args.lon, args.height);
    let mode = match known {
        Some([r, p, y]) => Mode::KnownAttitude {
            reference: Attitude::from_euler(r * DEG, p * DEG, y * DEG).c_b_n(),
            sigma: args.attitude_sigma * DEG,
        },
        None => Mode::UnknownAttitude,
    };
    let prior_grade = match &args.grade {
        Some(g) => Some(g.parse::<Grade>()?),
        None => None,
    };
    let opts = LogOptions {
        noise,
        prior_accel_bias: args.prior_accel_bias.map(|v| v * MICRO_G),
        prior_gyro_bias: args.prior_gyro_bias.map(|v| v * DEG_PER_H),
        record_history: args.plot.is_some(),
        prior_grade,
    };
    let streamed = if streamable(args) {
        super::align_stream::prepare(args, position, &mode, &opts)?
    } else {
        None
    };
    let run = match streamed {
        Some(r) => r,
        None => prepare_in_memory(args, position, &mode, &opts)?,
    };
    let outcomes = run.outcomes;
    let cfg = &run.setup.config;
    let ctx = Context {
        args,
        source: args.input.log.display().to_string(),
        full_span: run.full_span,
        rate: 1.0 / run.dt,
        window: (run.used[0].0, run.used[run.used.len() - 1].1 - run.dt),
        used: run.used.clone(),
        quiet: run.quiet.clone(),
        sanity: run.sanity,
        grade: run.grade,
        samples: run.samples,
        how: run.how,
        why: run.why,
        seen: run.setup.seen,
        noise: (cfg.noise.gyro_arw().max(), cfg.noise.accel_vrw().max()),
        origin: run.setup.origin,
        known,
        truth,
        priors: (cfg.priors.accel_bias, cfg.priors.gyro_bias),
    };
    all_failed(&outcomes)?;
    // Compute every output first, then write them all (or none), then the report.
    let json_to_stdout = args.json.as_deref() == Some("-");
    let mut out = Outputs::new();
    if let Some(target) = &args.json {
        out.stage_json(Path::new(target), &to_json(&ctx, &outcomes))?;
    }
    if let Some(p) = &args.plot {
        // every method that recorded a history (all of them on --method all), overlaid
        let reps: Vec<_> = outcomes
            .iter()
            .filter_map(|(_, r)| r.as_ref().ok())
            .filter(|r| r.history.is_some())
            .collect();
        match reps.as_slice() {
            [] => {
                return Err(CliError::usage(
                    "--plot needs a filter method (traditional, proposed or all)",
                ))
            }
            [rep] => plot::stage_alignment(&mut out, p, &plot_data(&ctx, rep)?)?,
            _ => {
                let data: Vec<_> = reps
                    .iter()
                    .map(|r| plot_data(&ctx, r).map(|d| (r.method.name(), d)))
                    .collect::<Result<_, _>>()?;
                let pairs: Vec<(&str, &plot::AlignPlot)> =
                    data.iter().map(|(n, d)| (*n, d)).collect();
                let title = data[0].1.title.replace(
                    &format!("{} method", data[0].0),
                    &format!(
                        "{} methods",
                        data.iter().map(|(n, _)| *n).collect::<Vec<_>>().join(", ")
                    ),
                );
                plot::stage_alignment_methods(&mut out, p, &title, &pairs)?;
            }
        }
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
