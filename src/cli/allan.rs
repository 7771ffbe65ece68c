//! `taraz allan LOG`: overlapping Allan deviation per axis with the fitted noise terms
//! (white noise N from the −1/2 slope, bias instability B from the flat floor, random walk
//! K from the +1/2 slope, quantisation Q from the −1 slope, fitted jointly with N), the
//! per-τ confidence δ = 1/√(2(n/m − 1)), optional log-log plot, JSON and the kalibr-style
//! noise YAML (continuous-time densities, SI).

use std::path::PathBuf;

use clap::Args;
use serde_json::{json, Value};
use taraz_imu::allan::{allan_log, AllanCurve, AllanOptions, NoiseFit};
use taraz_imu::spec::units::{DEG, DEG_PER_H, MICRO_G};

use super::cli_error::{require_extension, CliError};
use super::common::{count_in, limits, parse_window};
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
    #[arg(long, default_value_t = 10,
          value_parser = count_in(limits::POINTS_PER_DECADE.0, limits::POINTS_PER_DECADE.1))]
    pub points_per_decade: usize,
    /// Log-log plot of the deviations with the fitted slopes (PNG or SVG by extension).
    #[arg(long, value_name = "FILE")]
    pub plot: Option<PathBuf>,
    /// Write curves and fitted terms as JSON to FILE (`-` for stdout, replacing the table).
    #[arg(long, value_name = "FILE|-")]
    pub json: Option<String>,
    /// Use the samples with START <= t <= END (s, the log's time stamps).
    #[arg(long, value_name = "START:END")]
    pub window: Option<String>,
    /// Write the noise parameters as the IMU YAML that VIO/calibration tools read (kalibr
    /// imu.yaml keys; continuous-time densities in SI, largest axis; see docs/cli.md).
    #[arg(long, value_name = "FILE")]
    pub yaml: Option<PathBuf>,
}

/// The samples of `log` with `a <= t <= b`; a usage error naming the log's span when fewer
/// than 5 remain (the Allan deviation's minimum).
fn window_log(log: &taraz_imu::ImuLog, text: &str) -> Result<taraz_imu::ImuLog, CliError> {
    let (a, b) = parse_window(text)?;
    let first = log.samples.partition_point(|s| s.t < a);
    let end = log.samples.partition_point(|s| s.t <= b).max(first);
    if end - first < 5 {
        let (t0, t1) = (
            log.samples.first().map_or(0.0, |s| s.t),
            log.samples.last().map_or(0.0, |s| s.t),
        );
        return Err(CliError::usage(format!(
            "--window {text} holds {} samples (the Allan deviation needs 5); the log spans {t0} .. {t1} s",
            end - first
        )));
    }
    Ok(taraz_imu::ImuLog {
        samples: log.samples[first..end].to_vec(),
        dt: log.dt,
        meta: log.meta.clone(),
    })
}

/// One sensor's continuous-time noise for the YAML: density N (unit/√s = unit·s⁻¹/√Hz)
/// and random walk K (unit·s⁻¹/√s = unit·s⁻²/√Hz), the largest axis each, with how each
/// was obtained.
#[derive(Debug, Clone, Copy, PartialEq)]
struct YamlNoise {
    density: f64,
    density_from_fit: bool,
    random_walk: f64,
    random_walk_from_fit: bool,
}

/// The largest axis of a sensor: N from the fit (else the sample σ·√dt, an upper bound
/// that includes every other noise), K from the +1/2 fit (else the bound
/// [`NoiseFit::random_walk_bound`]).
fn yaml_noise(curves: &[AllanCurve], fits: &[NoiseFit], x: &[Vec<f64>], dt: f64) -> YamlNoise {
    let mut out = YamlNoise {
        density: 0.0,
        density_from_fit: true,
        random_walk: 0.0,
        random_walk_from_fit: true,
    };
    for ((c, f), xs) in curves.iter().zip(fits).zip(x) {
        let n = f.white.unwrap_or_else(|| {
            out.density_from_fit = false;
            let m = xs.iter().sum::<f64>() / xs.len().max(1) as f64;
            let v = xs.iter().map(|v| (v - m) * (v - m)).sum::<f64>()
                / (xs.len() as f64 - 1.0).max(1.0);
            (v * dt).sqrt()
        });
        let k = f.random_walk.unwrap_or_else(|| {
            out.random_walk_from_fit = false;
            NoiseFit::random_walk_bound(c).unwrap_or(0.0)
        });
        out.density = out.density.max(n);
        out.random_walk = out.random_walk.max(k);
    }
    out
}

/// kalibr-style imu.yaml text (keys as kalibr reads them; continuous-time values, SI).
fn kalibr_yaml(gyro: &YamlNoise, accel: &YamlNoise, rate_hz: f64, source: &str) -> String {
    let how = |fit: bool, what: &str| {
        if fit {
            String::new()
        } else {
            format!("  # upper bound: {what}")
        }
    };
    format!(
        "# IMU noise from `taraz allan` on {source}: continuous-time densities, largest axis.\n\
         # Discrete per-sample σ = density·√update_rate (white), random_walk/√update_rate (bias step).\n\
         accelerometer_noise_density: {:.6e}  # m/s^2/sqrt(Hz){}\n\
         accelerometer_random_walk: {:.6e}  # m/s^3/sqrt(Hz){}\n\
         gyroscope_noise_density: {:.6e}  # rad/s/sqrt(Hz){}\n\
         gyroscope_random_walk: {:.6e}  # rad/s^2/sqrt(Hz){}\n\
         rostopic: /imu0  # set to your topic\n\
         update_rate: {:.6}  # Hz\n",
        accel.density,
        how(accel.density_from_fit, "no -1/2 slope, sample sigma*sqrt(dt)"),
        accel.random_walk,
        how(accel.random_walk_from_fit, "no +1/2 slope in the log"),
        gyro.density,
        how(gyro.density_from_fit, "no -1/2 slope, sample sigma*sqrt(dt)"),
        gyro.random_walk,
        how(gyro.random_walk_from_fit, "no +1/2 slope in the log"),
        rate_hz
    )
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
    /// Q: arcsec (gyro) or m/s (accel).
    quantization: Option<f64>,
    /// Relative 1σ of N.
    white_ci: Option<f64>,
}

/// Converts a fit in SI to datasheet units. `rate` is the SI→display factor of the rate
/// unit (°/h or µg), `white` the SI→display factor of the white density.
fn convert(fit: &NoiseFit, rate: f64, white: f64, quant: f64) -> Fitted {
    Fitted {
        quantization: fit.quantization.map(|q| q * quant),
        white_ci: fit.white_ci_fraction,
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
        "quantization": f.quantization,
        "white_ci_fraction": f.white_ci,
        "adev_ci_fraction": c.ci_fraction().iter().map(|d| if d.is_finite() { json!(d) } else { Value::Null }).collect::<Vec<_>>(),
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
    let mut outputs = LogArgs::outputs(args.json.as_deref(), args.plot.as_deref());
    if let Some(y) = &args.yaml {
        outputs.push(("--yaml", y.as_path()));
    }
    check_distinct(&args.input.inputs(), &outputs)?;
    let log = args.input.load()?;
    let log = match &args.window {
        Some(w) => window_log(&log, w)?,
        None => log,
    };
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
    let g_quant = 1.0 / taraz_imu::units::ARCSEC;
    let gconv: Vec<Fitted> = gfit
        .iter()
        .map(|f| convert(f, g_rate, g_white, g_quant))
        .collect();
    let aconv: Vec<Fitted> = afit
        .iter()
        .map(|f| convert(f, a_rate, a_white, 1.0))
        .collect();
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
            "gyro_quantization": "arcsec", "accel_quantization": "m/s",
            "white_ci_fraction": "relative 1-sigma of white", "adev_ci_fraction": "relative 1-sigma of adev, 1/sqrt(2(n/m-1))",
        },
        "window_s": log.samples.first().zip(log.samples.last()).map(|(a, b)| [a.t, b.t]),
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
    if let Some(y) = &args.yaml {
        let gx: Vec<Vec<f64>> = (0..3).map(|k| log.gyro_axis(k)).collect();
        let ax: Vec<Vec<f64>> = (0..3).map(|k| log.accel_axis(k)).collect();
        let text = kalibr_yaml(
            &yaml_noise(&curves.gyro, &gfit, &gx, log.dt),
            &yaml_noise(&curves.accel, &afit, &ax, log.dt),
            1.0 / log.dt,
            &source,
        );
        out.stage_text(y, &text)?;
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
        let ci = |f: &Fitted| {
            f.white_ci
                .map_or_else(|| "".to_string(), |d| format!("±{:.0}%", 100.0 * d))
        };
        println!("  gyro   N (ARW, °/√h)        B (°/h) at τ (s)        K (°/h/√h)    Q (″)");
        for k in 0..3 {
            let f = &gconv[k];
            println!(
                "    {}    {:>12} {:>5}   {:>10} at {:>8}   {:>12} {:>8}",
                axes[k],
                opt(f.white, 4),
                ci(f),
                opt(f.bias_instability.map(|b| b.0), 3),
                opt(f.bias_instability.map(|b| b.1), 1),
                opt(f.random_walk, 3),
                opt(f.quantization, 3)
            );
        }
        println!("  accel  N (VRW, m/s/√h)      B (µg) at τ (s)         K (µg/√h)     Q (m/s)");
        for k in 0..3 {
            let f = &aconv[k];
            println!(
                "    {}    {:>12} {:>5}   {:>10} at {:>8}   {:>12} {:>8}",
                axes[k],
                opt(f.white, 4),
                ci(f),
                opt(f.bias_instability.map(|b| b.0), 2),
                opt(f.bias_instability.map(|b| b.1), 1),
                opt(f.random_walk, 2),
                f.quantization
                    .map_or_else(|| "—".to_string(), |q| format!("{q:.2e}"))
            );
        }
        println!("  (N ± its 1σ: the mean δ = 1/√(2(n/m − 1)) of the τ it rests on; Q from a −1 slope at short τ, fitted with N)");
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
        let f = convert(&fit, 1.0 / DEG_PER_H, 60.0 / DEG, 1.0);
        assert!((f.white.unwrap() - 1.0).abs() < 1e-12);
        assert!((f.bias_instability.unwrap().0 - 1.0).abs() < 1e-12);
        assert!((f.random_walk.unwrap() - 1.0).abs() < 1e-12);
    }

    /// The YAML carries kalibr's keys with the continuous-time SI values (a white density
    /// N in rad/√s *is* rad/s/√Hz; no factor of √rate), the largest axis, and marks a
    /// value that is a bound rather than a fit.
    #[test]
    fn kalibr_yaml_keys_units_and_bounds() {
        let g = YamlNoise {
            density: 1.5e-4,
            density_from_fit: true,
            random_walk: 2.0e-6,
            random_walk_from_fit: false,
        };
        let a = YamlNoise {
            density: 2.0e-3,
            density_from_fit: true,
            random_walk: 3.0e-5,
            random_walk_from_fit: true,
        };
        let y = kalibr_yaml(&g, &a, 200.0, "x.csv");
        let val = |key: &str| -> f64 {
            let line = y
                .lines()
                .find(|l| l.starts_with(&format!("{key}:")))
                .unwrap();
            line.split(':')
                .nth(1)
                .unwrap()
                .split('#')
                .next()
                .unwrap()
                .trim()
                .parse()
                .unwrap()
        };
        assert_eq!(val("gyroscope_noise_density"), 1.5e-4);
        assert_eq!(val("gyroscope_random_walk"), 2.0e-6);
        assert_eq!(val("accelerometer_noise_density"), 2.0e-3);
        assert_eq!(val("accelerometer_random_walk"), 3.0e-5);
        assert_eq!(val("update_rate"), 200.0);
        let grw = y
            .lines()
            .find(|l| l.starts_with("gyroscope_random_walk"))
            .unwrap();
        assert!(grw.contains("upper bound"), "{grw}");
        let arw = y
            .lines()
            .find(|l| l.starts_with("accelerometer_random_walk"))
            .unwrap();
        assert!(!arw.contains("upper bound"), "{arw}");
    }

    /// Largest axis; a missing white fit falls back to σ·√dt (flagged).
    #[test]
    fn yaml_noise_takes_the_largest_axis() {
        let c = AllanCurve {
            tau: vec![1.0, 100.0],
            adev: vec![1.0, 0.2],
            m: vec![1, 100],
            n: 1000,
        };
        let fit = |w: Option<f64>| NoiseFit {
            white: w,
            bias_instability: None,
            random_walk: None,
            quantization: None,
            white_ci_fraction: None,
        };
        let x = vec![vec![1.0, -1.0, 1.0, -1.0]; 3];
        let y = yaml_noise(
            &[c.clone(), c.clone(), c.clone()],
            &[fit(Some(0.1)), fit(Some(0.3)), fit(Some(0.2))],
            &x,
            0.01,
        );
        assert_eq!(y.density, 0.3);
        assert!(y.density_from_fit && !y.random_walk_from_fit);
        // K bound: σ(τ_max)·√(3/τ_max) = 0.2·√0.03
        assert!((y.random_walk - 0.2 * 0.03f64.sqrt()).abs() < 1e-15);
        let y = yaml_noise(
            &[c.clone(), c.clone(), c],
            &[fit(None), fit(Some(0.01)), fit(Some(0.01))],
            &x,
            0.01,
        );
        // sample σ of ±1 (n − 1 = 3): √(4/3); × √dt
        assert!(!y.density_from_fit);
        assert!((y.density - (4.0f64 / 3.0 * 0.01).sqrt()).abs() < 1e-12);
    }
}
