//! `taraz allan LOG`: overlapping Allan deviation per axis with the fitted noise terms
//! (white noise N from the −1/2 slope, bias instability B from the flat floor, random walk
//! K from the +1/2 slope), optional log-log plot and JSON.

use std::path::PathBuf;

use clap::Args;
use serde_json::{json, Value};
use taraz_imu::allan::{allan_log, AllanCurve, AllanOptions, NoiseFit};
use taraz_imu::spec::units::{DEG, DEG_PER_H, MICRO_G};

use super::cli_error::{require_extension, CliError};
use super::log_args::LogArgs;
use super::outputs::{check_distinct, Outputs};
use super::plot::{self, AllanPlot, AllanSeries};

/// Options of `taraz allan`.
#[derive(Debug, Clone, Args)]
pub struct AllanArgs {
    /// How to read the log.
    #[command(flatten)]
    pub input: LogArgs,
    /// τ points per decade.
    #[arg(long, default_value_t = 10)]
    pub points_per_decade: usize,
    /// Log-log plot of the deviations with the fitted slopes (PNG or SVG by extension).
    #[arg(long, value_name = "FILE")]
    pub plot: Option<PathBuf>,
    /// Write curves and fitted terms as JSON to FILE (`-` for stdout, replacing the table).
    #[arg(long, value_name = "FILE|-")]
    pub json: Option<String>,
}

/// Fitted terms in datasheet units.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Fitted {
    /// N: °/√h (gyro) or m/s/√h (accel).
    white: Option<f64>,
    /// B: °/h or µg, with its τ (s).
    bias_instability: Option<(f64, f64)>,
    /// K: °/h/√h (gyro) or µg/√h (accel).
    random_walk: Option<f64>,
}

/// Converts a fit in SI to datasheet units. `rate` is the SI→display factor of the rate
/// unit (°/h or µg), `white` the SI→display factor of the white density.
fn convert(fit: &NoiseFit, rate: f64, white: f64) -> Fitted {
    Fitted {
        white: fit.white.map(|w| w * white),
        bias_instability: fit.bias_instability.map(|b| (b.value * rate, b.tau)),
        // K in unit/√s → unit/√h: × 60.
        random_walk: fit.random_walk.map(|k| k * rate * 60.0),
    }
}

fn opt(v: Option<f64>, prec: usize) -> String {
    v.map_or_else(|| "—".to_string(), |x| format!("{x:.prec$}"))
}

fn curve_json(c: &AllanCurve, rate: f64, f: &Fitted) -> Value {
    json!({
        "tau_s": c.tau,
        "adev": c.adev.iter().map(|v| v * rate).collect::<Vec<_>>(),
        "white": f.white,
        "bias_instability": f.bias_instability.map(|b| b.0),
        "bias_instability_tau_s": f.bias_instability.map(|b| b.1),
        "random_walk": f.random_walk,
    })
}

fn series(
    name: &str,
    c: &AllanCurve,
    fit: &NoiseFit,
    rate: f64,
    conv: &Fitted,
    units: (&str, &str),
) -> AllanSeries {
    AllanSeries {
        white_label: conv
            .white
            .map(|w| format!("N = {} {}", plot::sig3(w), units.0)),
        random_walk_label: conv
            .random_walk
            .map(|k| format!("K = {} {}", plot::sig3(k), units.1)),
        name: name.into(),
        tau: c.tau.clone(),
        adev: c.adev.iter().map(|v| v * rate).collect(),
        white: fit.white.map(|w| w * rate),
        random_walk: fit.random_walk.map(|k| k * rate),
        floor: fit
            .bias_instability
            .map(|b| (b.value * rate * taraz_imu::spec::FLICKER_FLOOR, b.tau)),
    }
}

/// Runs `taraz allan`.
pub fn run(args: &AllanArgs) -> Result<(), CliError> {
    if let Some(p) = &args.plot {
        require_extension(p, &["png", "svg"])?;
    }
    if args.points_per_decade == 0 || args.points_per_decade > 100 {
        return Err(CliError::usage("--points-per-decade must be in 1..=100"));
    }
    check_distinct(
        &args.input.inputs(),
        &LogArgs::outputs(args.json.as_deref(), args.plot.as_deref()),
    )?;
    let log = args.input.load()?;
    let opts = AllanOptions {
        points_per_decade: args.points_per_decade,
        ..AllanOptions::default()
    };
    let curves = allan_log(&log, &opts)?;
    let tol = opts.slope_tolerance;
    let gfit: Vec<NoiseFit> = curves.gyro.iter().map(|c| c.noise_fit(tol)).collect();
    let afit: Vec<NoiseFit> = curves.accel.iter().map(|c| c.noise_fit(tol)).collect();
    // Display units: gyro °/h (rate), °/√h (white); accel µg (rate), m/s/√h (white).
    let g_rate = 1.0 / DEG_PER_H;
    let g_white = 60.0 / DEG;
    let a_rate = 1.0 / MICRO_G;
    let a_white = 60.0;
    let gconv: Vec<Fitted> = gfit.iter().map(|f| convert(f, g_rate, g_white)).collect();
    let aconv: Vec<Fitted> = afit.iter().map(|f| convert(f, a_rate, a_white)).collect();
    let axes = ["x", "y", "z"];
    let source = args.input.log.display().to_string();

    let value = json!({
        "log": source,
        "samples": log.len(),
        "rate_hz": 1.0 / log.dt,
        "duration_s": log.duration(),
        "units": {
            "gyro_adev": "deg/h", "gyro_white": "deg/sqrt(h)", "gyro_bias_instability": "deg/h",
            "gyro_random_walk": "deg/h/sqrt(h)",
            "accel_adev": "ug", "accel_white": "m/s/sqrt(h)", "accel_bias_instability": "ug",
            "accel_random_walk": "ug/sqrt(h)",
        },
        "gyro": (0..3).map(|k| (axes[k].to_string(), curve_json(&curves.gyro[k], g_rate, &gconv[k])))
            .collect::<serde_json::Map<_, _>>(),
        "accel": (0..3).map(|k| (axes[k].to_string(), curve_json(&curves.accel[k], a_rate, &aconv[k])))
            .collect::<serde_json::Map<_, _>>(),
    });
    // Compute every output first, then write them all (or none), then the table.
    let mut out = Outputs::new();
    if let Some(t) = &args.json {
        out.stage_json(std::path::Path::new(t), &value)?;
    }
    if let Some(p) = &args.plot {
        let name = args
            .input
            .log
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| source.clone());
        let data = AllanPlot {
            title: format!("Allan deviation — {name}"),
            gyro_unit: "°/h".into(),
            accel_unit: "µg".into(),
            gyro: (0..3)
                .map(|k| {
                    series(
                        axes[k],
                        &curves.gyro[k],
                        &gfit[k],
                        g_rate,
                        &gconv[k],
                        ("°/√h", "°/h/√h"),
                    )
                })
                .collect(),
            accel: (0..3)
                .map(|k| {
                    series(
                        axes[k],
                        &curves.accel[k],
                        &afit[k],
                        a_rate,
                        &aconv[k],
                        ("m/s/√h", "µg/√h"),
                    )
                })
                .collect(),
        };
        plot::stage_allan(&mut out, p, &data)?;
    }
    out.commit()?;
    let to_stdout = args.json.as_deref() == Some("-");
    if !to_stdout {
        println!(
            "taraz allan: {source} — {} samples at {:.2} Hz ({:.1} s), τ = {:.3} .. {:.1} s",
            log.len(),
            1.0 / log.dt,
            log.duration(),
            curves.gyro[0].tau.first().copied().unwrap_or(0.0),
            curves.gyro[0].tau.last().copied().unwrap_or(0.0)
        );
        println!("  gyro   N (ARW, °/√h)   B (°/h) at τ (s)        K (°/h/√h)");
        for k in 0..3 {
            let f = &gconv[k];
            println!(
                "    {}    {:>12}   {:>10} at {:>8}   {:>12}",
                axes[k],
                opt(f.white, 4),
                opt(f.bias_instability.map(|b| b.0), 3),
                opt(f.bias_instability.map(|b| b.1), 1),
                opt(f.random_walk, 3)
            );
        }
        println!("  accel  N (VRW, m/s/√h) B (µg) at τ (s)         K (µg/√h)");
        for k in 0..3 {
            let f = &aconv[k];
            println!(
                "    {}    {:>12}   {:>10} at {:>8}   {:>12}",
                axes[k],
                opt(f.white, 4),
                opt(f.bias_instability.map(|b| b.0), 2),
                opt(f.bias_instability.map(|b| b.1), 1),
                opt(f.random_walk, 2)
            );
        }
        println!("  (— : the curve has no such region in this log; B needs a flat floor inside the reliable τ range)");
    }
    if let (Some(p), false) = (&args.plot, to_stdout) {
        println!("plot written to {}", p.display());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use taraz_imu::allan::BiasInstability;

    #[test]
    fn conversion_to_datasheet_units() {
        // 1 °/√h = (π/180)/60 rad/√s; 1 °/h = π/180/3600 rad/s.
        let fit = NoiseFit {
            white: Some(DEG / 60.0),
            bias_instability: Some(BiasInstability {
                value: DEG_PER_H,
                tau: 10.0,
            }),
            random_walk: Some(DEG_PER_H / 60.0),
            quantization: None,
            white_ci_fraction: None,
        };
        let f = convert(&fit, 1.0 / DEG_PER_H, 60.0 / DEG);
        assert!((f.white.unwrap() - 1.0).abs() < 1e-12);
        assert!((f.bias_instability.unwrap().0 - 1.0).abs() < 1e-12);
        assert!((f.random_walk.unwrap() - 1.0).abs() < 1e-12);
    }
}
