//! `taraz calibrate LOG`: multi-position accelerometer and gyro calibration without a
//! turntable (Tedaldi, Pretto, Menegatti, ICRA 2014; crate taraz-calib): misalignment,
//! scale and bias of both triads with 1σ, residuals before and after, static intervals.
//! The JSON (`--json FILE|-`) is also the calibration file `taraz_calib::Calibration::read`
//! reads back.

use std::path::{Path, PathBuf};

use clap::Args;
use taraz_calib::{calibrate, CalibOptions, CalibrationReport, InputUnits};
use taraz_imu::spec::units::{DEG, MILLI_G};

use super::cli_error::{require_extension, CliError};
use super::common::{finite_in, limits, positive_up_to};
use super::log_args::LogArgs as Log;
use super::log_args::LogArgs;
use super::outputs::{check_distinct, Outputs};
use super::plot::{self, AlignPlot, Series};

/// Options of `taraz calibrate`.
#[derive(Debug, Clone, Args)]
pub struct CalibrateArgs {
    /// How to read the log.
    #[command(flatten)]
    pub input: LogArgs,
    /// Local gravity (m/s²); default: WGS-84 normal gravity at --lat/--height.
    #[arg(long, value_name = "G", conflicts_with_all = ["lat", "height"],
          value_parser = finite_in(limits::GRAVITY_M_S2.0, limits::GRAVITY_M_S2.1, "m/s²"))]
    pub gravity: Option<f64>,
    /// Latitude (degrees) for normal gravity.
    #[arg(long, value_name = "DEG", allow_hyphen_values = true,
          value_parser = finite_in(limits::LAT_DEG.0, limits::LAT_DEG.1, "degrees"))]
    pub lat: Option<f64>,
    /// Height above the ellipsoid (m) for normal gravity.
    #[arg(
        long,
        value_name = "M",
        default_value_t = 0.0,
        allow_hyphen_values = true,
        value_parser = finite_in(limits::HEIGHT_M.0, limits::HEIGHT_M.1, "m")
    )]
    pub height: f64,
    /// Length of the initial static interval at the start of the log (s).
    #[arg(long, value_name = "S", default_value_t = 10.0,
          value_parser = positive_up_to(limits::INIT_STATIC_S, "s"))]
    pub init_static: f64,
    /// The log holds raw counts: give the nominal sensitivities with --accel-per-count and
    /// --gyro-per-count; scales are then fitted in SI per count, biases in counts.
    #[arg(long)]
    pub counts: bool,
    /// Nominal accelerometer sensitivity with --counts (m/s² per count).
    #[arg(long, value_name = "X", requires = "counts",
          value_parser = positive_up_to(limits::PER_COUNT, "m/s² per count"))]
    pub accel_per_count: Option<f64>,
    /// Nominal gyro sensitivity with --counts (rad/s per count).
    #[arg(long, value_name = "X", requires = "counts",
          value_parser = positive_up_to(limits::PER_COUNT, "rad/s per count"))]
    pub gyro_per_count: Option<f64>,
    /// Write the calibration as JSON to FILE (`-` for stdout, replacing the table).
    #[arg(long, value_name = "FILE|-")]
    pub json: Option<String>,
    /// Plot |f| − g per static interval, before and after (PNG or SVG by extension).
    #[arg(long, value_name = "FILE")]
    pub plot: Option<PathBuf>,
}

fn options(args: &CalibrateArgs) -> Result<CalibOptions, CliError> {
    let mut o = match (args.gravity, args.lat) {
        (Some(g), _) => CalibOptions::new(g),
        (None, Some(lat)) => {
            if !(lat.is_finite() && lat.abs() <= 90.0) {
                return Err(CliError::usage(format!(
                    "--lat {lat}: expected a latitude in -90..=90 degrees"
                )));
            }
            CalibOptions::at_site(lat * DEG, args.height)
        }
        (None, None) => {
            return Err(CliError::usage(
                "give local gravity: --gravity G (m/s²) or --lat L [--height H]; a wrong g is \
                 a scale error of the same size",
            ))
        }
    };
    o.init_static = args.init_static;
    if args.counts {
        match (args.accel_per_count, args.gyro_per_count) {
            (Some(a), Some(g)) => {
                o.units = InputUnits::Counts {
                    accel_per_count: a,
                    gyro_per_count: g,
                }
            }
            _ => {
                return Err(CliError::usage(
                    "--counts needs --accel-per-count X (m/s² per count) and --gyro-per-count \
                     X (rad/s per count), the nominal sensitivities the fit starts from",
                ))
            }
        }
    }
    Ok(o)
}

/// Runs `taraz calibrate`.
pub fn run(args: &CalibrateArgs) -> Result<(), CliError> {
    if let Some(p) = &args.plot {
        require_extension(p, &["png", "svg"])?;
    }
    let opts = options(args)?;
    check_distinct(
        &args.input.inputs(),
        &Log::outputs(args.json.as_deref(), args.plot.as_deref()),
    )?;
    let log = args.input.load()?;
    let rep = calibrate(&log, &opts).map_err(|e| CliError::usage(e.to_string()))?;
    // Compute every output first, then write them all (or none), then the table.
    let mut out = Outputs::new();
    if let Some(p) = &args.plot {
        stage_residuals(&mut out, p, &args.input.log, &rep)?;
    }
    if let Some(target) = &args.json {
        out.stage_json(Path::new(target), &rep.calibration.to_json())?;
    }
    out.commit()?;
    if args.json.as_deref() != Some("-") {
        print_table(&rep, args.counts);
    }
    Ok(())
}

fn print_table(rep: &CalibrationReport, counts: bool) {
    let c = &rep.calibration;
    let (bu, bscale, gbu, gbscale) = if counts {
        ("counts", 1.0, "counts", 1.0)
    } else {
        ("mg", 1.0 / MILLI_G, "°/s", 1.0 / DEG)
    };
    println!(
        "{} static intervals (threshold × {}), {} short quiet intervals dropped, {} motions",
        rep.intervals.len(),
        rep.multiplier,
        rep.rejected.len(),
        rep.disturbed.len()
    );
    println!("accelerometer  a = T K (f̃ − b)");
    for i in 0..3 {
        println!(
            "  T[{i}] = [{:+.6} {:+.6} {:+.6}]   K[{i}] = {:.7} ± {:.1e}   b[{i}] = {:+.4} ± {:.4} {bu}",
            c.accel.misalignment[(i, 0)],
            c.accel.misalignment[(i, 1)],
            c.accel.misalignment[(i, 2)],
            c.accel.scale[i],
            c.accel.scale_sigma[i],
            c.accel.bias[i] * bscale,
            c.accel.bias_sigma[i] * bscale,
        );
    }
    println!(
        "  residual RMS |a| − g: {:.3e} m/s² (before {:.3e})",
        c.accel.residual_rms, c.accel.residual_rms_before
    );
    println!("gyro  ω = T_g K_g (ω̃ − b_g)");
    for i in 0..3 {
        println!(
            "  T[{i}] = [{:+.6} {:+.6} {:+.6}]   K[{i}] = {:.7} ± {:.1e}   b[{i}] = {:+.5} ± {:.5} {gbu}",
            c.gyro.misalignment[(i, 0)],
            c.gyro.misalignment[(i, 1)],
            c.gyro.misalignment[(i, 2)],
            c.gyro.scale[i],
            c.gyro.scale_sigma[i],
            c.gyro.bias[i] * gbscale,
            c.gyro.bias_sigma[i] * gbscale,
        );
    }
    println!(
        "  residual RMS gravity direction: {:.4}° (before {:.4}°)",
        c.gyro.residual_rms.to_degrees(),
        c.gyro.residual_rms_before.to_degrees()
    );
}

fn stage_residuals(
    out: &mut Outputs,
    path: &Path,
    log: &Path,
    rep: &CalibrationReport,
) -> Result<(), CliError> {
    // One point per static interval at its mid-time; the "before" residual is the raw
    // |f̃| − g of the same interval.
    let t: Vec<f64> = rep
        .intervals
        .iter()
        .map(|iv| 0.5 * (iv.start + iv.stop))
        .collect();
    let after: Vec<f64> = rep.accel_residuals.iter().map(|r| r / MILLI_G).collect();
    let before: Vec<f64> = rep
        .accel_residuals_before
        .iter()
        .map(|r| r / MILLI_G)
        .collect();
    let n = t.len();
    let data = AlignPlot {
        title: format!("taraz calibrate {}", log.display()),
        t,
        panels: vec![
            Series {
                title: "|f| − g before".to_string(),
                unit: "mg".to_string(),
                center: before,
                sigma: vec![0.0; n],
                truth: None,
                center_is_error: false,
                not_claimed: None,
            },
            Series {
                title: "|a| − g after".to_string(),
                unit: "mg".to_string(),
                center: after,
                sigma: vec![0.0; n],
                truth: None,
                center_is_error: false,
                not_claimed: None,
            },
        ],
    };
    plot::stage_alignment(out, path, &data)
}
