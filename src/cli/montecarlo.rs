//! `taraz monte-carlo`: N seeded runs of both aligners in parallel (rayon).

use clap::Args;
use nalgebra::Vector6;
use rayon::prelude::*;
use serde_json::{json, Value};
use taraz_imu::units::{DEG, DEG_PER_H, MICRO_G as UG};
use taraz_scenario::{history_trace, method_stats, MethodStats, RunOutcome};

use super::common::{arcsec, deg_h, ug, ScenarioArgs};

/// Options of `taraz monte-carlo`.
#[derive(Debug, Clone, Args)]
pub struct MonteCarloArgs {
    /// Number of runs (seeds seed, seed+1, …).
    #[arg(long, default_value_t = 100,
          value_parser = super::common::count_in(super::common::limits::RUNS.0, super::common::limits::RUNS.1))]
    pub runs: usize,
    /// Scenario options.
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
    /// No progress bar on stderr (it is hidden anyway when stderr is not a terminal).
    #[arg(long)]
    pub quiet: bool,
    /// Plot the bias-error spread against time beside the white-noise bound, and the
    /// NEES trace with its χ² band (PNG or SVG by extension).
    #[arg(long, value_name = "FILE")]
    pub plot: Option<std::path::PathBuf>,
    /// Which aligner the plot shows.
    #[arg(long, value_name = "METHOD", default_value = "traditional",
          value_parser = ["traditional", "proposed"])]
    pub plot_method: String,
}

/// The Monte-Carlo plot data of one method: per update time, the across-run std of each
/// bias error, the mean reported σ, the white-noise bound (VRW/√t, ARW/√t) and the mean
/// NEES with its χ²(6) band — computed by `taraz_scenario::history_trace`.
fn mc_plot(
    s: &taraz_scenario::Scenario,
    outs: &[RunOutcome],
    method: &str,
) -> Result<super::plot::McPlot, String> {
    let hists: Vec<&[taraz_align::HistoryRow]> = outs
        .iter()
        .map(|o| {
            let m = if method == "proposed" {
                &o.proposed
            } else {
                &o.traditional
            };
            m.result
                .history
                .as_deref()
                .ok_or_else(|| "no history recorded".to_string())
        })
        .collect::<Result<_, _>>()?;
    let truth = Vector6::new(
        s.accel_bias[0],
        s.accel_bias[1],
        s.accel_bias[2],
        s.gyro_bias[0],
        s.gyro_bias[1],
        s.gyro_bias[2],
    );
    let tr = history_trace(&hists, &truth).map_err(|e| e.to_string())?;
    let mut components = Vec::new();
    for c in 0..6 {
        let (scale, unit, density) = if c < 3 {
            (UG, "µg", s.noise.accel_vrw()[c])
        } else {
            (DEG_PER_H, "°/h", s.noise.gyro_arw()[c - 3])
        };
        let bound =
            tr.t.iter()
                .map(|t| density / t.max(f64::MIN_POSITIVE).sqrt() / scale)
                .collect();
        components.push(super::plot::McComponent {
            name: format!(
                "{} bias {}",
                if c < 3 { "accel" } else { "gyro" },
                ["x", "y", "z"][c % 3]
            ),
            unit: unit.to_string(),
            spread: tr.spread[c].iter().map(|v| v / scale).collect(),
            mean_sigma: tr.mean_sigma[c].iter().map(|v| v / scale).collect(),
            bound,
        });
    }
    let nees_band = taraz_filter::nees_band(6, tr.runs, 0.95).map_err(|e| e.to_string())?;
    Ok(super::plot::McPlot {
        title: format!(
            "Monte Carlo, {} runs — {method} aligner, {} grade, {:.0} s",
            tr.runs, s.grade, s.duration
        ),
        t: tr.t,
        components,
        nees: tr.nees,
        nees_band,
        nees_dof: 6.0,
    })
}

fn stats_json(m: &MethodStats) -> Value {
    let s = &m.mean_sigma;
    json!({
        "accel_bias_ug": { "mean": ug(&m.accel_bias.mean), "std": ug(&m.accel_bias.std) },
        "gyro_bias_deg_h": { "mean": deg_h(&m.gyro_bias.mean), "std": deg_h(&m.gyro_bias.std) },
        "attitude_error_arcsec": { "mean": arcsec(&m.euler_error.mean), "std": arcsec(&m.euler_error.std) },
        "mean_reported_sigma": {
            "accel_bias_ug": [s[0] / UG, s[1] / UG, s[2] / UG],
            "gyro_bias_deg_h": [s[3] / DEG_PER_H, s[4] / DEG_PER_H, s[5] / DEG_PER_H],
        },
        "nees_mean": m.nees_mean,
        "nees_dim": m.nees_dim,
        "nees_band": [m.nees_band.0, m.nees_band.1],
        "unobservable_fraction": m.unobservable_fraction,
        "attitude_nees_mean": m.attitude_nees_mean,
        "attitude_nees_dim": m.attitude_nees_dim,
        "attitude_nees_band": [m.attitude_nees_band.0, m.attitude_nees_band.1],
        "attitude_sigma_deg": m.attitude_sigma.map(|x| x.map(|v| v / DEG)),
        "heading_claimed_runs": m.heading_claimed,
    })
}

fn print_stats(name: &str, m: &MethodStats, truth_a: &[f64; 3], truth_g: &[f64; 3]) {
    println!("{name}");
    let (am, asd) = (ug(&m.accel_bias.mean), ug(&m.accel_bias.std));
    let (gm, gsd) = (deg_h(&m.gyro_bias.mean), deg_h(&m.gyro_bias.std));
    let (em, esd) = (arcsec(&m.euler_error.mean), arcsec(&m.euler_error.std));
    let s = &m.mean_sigma;
    for i in 0..3 {
        let ax = ["x", "y", "z"][i];
        let ua = if m.unobservable_fraction[i] > 0.5 {
            "  (unobservable)"
        } else {
            ""
        };
        println!(
            "  accel {ax}: mean {:>9.2} µg (truth {:>6.0}), std {:>8.3} µg, mean σ {:>8.3}{ua}",
            am[i],
            truth_a[i],
            asd[i],
            s[i] / UG
        );
    }
    for i in 0..3 {
        let ax = ["x", "y", "z"][i];
        let ug_ = if m.unobservable_fraction[3 + i] > 0.5 {
            "  (unobservable)"
        } else {
            ""
        };
        println!(
            "  gyro  {ax}: mean {:>9.4} °/h (truth {:>4}), std {:>8.4} °/h, mean σ {:>8.4}{ug_}",
            gm[i],
            truth_g[i],
            gsd[i],
            s[3 + i] / DEG_PER_H
        );
    }
    for i in 0..3 {
        let ax = ["roll", "pitch", "yaw"][i];
        println!(
            "  {ax:>5} error: mean {:>9.3}″, std {:>8.3}″",
            em[i], esd[i]
        );
    }
    println!(
        "  mean NEES {:.3} (dim {:.1}), 95 % band [{:.3}, {:.3}]",
        m.nees_mean, m.nees_dim, m.nees_band.0, m.nees_band.1
    );
    // σ over the runs claiming the component; "—" when none does (heading not claimed)
    let a = m
        .attitude_sigma
        .map(|x| x.map_or("—".to_string(), |v| format!("{:.3e}", v / DEG)));
    println!(
        "  attitude: mean σ (N, E, D) [{}, {}, {}]°, mean NEES {:.3} (dim {:.1}), 95 % band [{:.3}, {:.3}]",
        a[0],
        a[1],
        a[2],
        m.attitude_nees_mean,
        m.attitude_nees_dim,
        m.attitude_nees_band.0,
        m.attitude_nees_band.1
    );
    println!(
        "  heading claimed in {}/{} runs (σ ≤ {:.0}° and gyro-bias limit below the Earth rate, or attitude given)\n",
        m.heading_claimed,
        m.runs,
        taraz_align::report::HEADING_SIGMA_LIMIT / DEG
    );
}

/// Usage checks made before any run starts (exit code 2 on failure): the number of runs
/// and the plot file's extension.
pub fn check_args(args: &MonteCarloArgs) -> Result<(), super::cli_error::CliError> {
    if args.runs < 2 {
        return Err(super::cli_error::CliError::usage("--runs must be ≥ 2"));
    }
    if let Some(path) = &args.plot {
        super::cli_error::require_extension(path, &["png", "svg"])?;
    }
    Ok(())
}

/// Run `taraz monte-carlo`.
pub fn run(args: &MonteCarloArgs) -> Result<(), String> {
    if args.runs < 2 {
        return Err("--runs must be ≥ 2".into());
    }
    let s = args.scenario.scenario()?;
    let seed0 = args.scenario.seed;
    let bar = super::cli_error::progress_bar(args.runs as u64, args.quiet);
    let outs: Result<Vec<RunOutcome>, _> = (0..args.runs as u64)
        .into_par_iter()
        .map(|k| {
            let seed = seed0.wrapping_add(k);
            let mut cfg = s.config(seed);
            cfg.record_history = args.plot.is_some();
            let out = s.run_with(seed, &cfg);
            bar.inc(1);
            out
        })
        .collect();
    bar.finish_and_clear();
    let outs = outs.map_err(|e| e.to_string())?;
    let trad = method_stats(&outs.iter().map(|o| &o.traditional).collect::<Vec<_>>());
    let prop = method_stats(&outs.iter().map(|o| &o.proposed).collect::<Vec<_>>());
    let (ba, bg) = s.bounds();
    if let Some(path) = &args.plot {
        let data = mc_plot(&s, &outs, &args.plot_method)?;
        super::plot::plot_monte_carlo(path, &data).map_err(|e| e.to_string())?;
    }
    if args.json {
        let v = json!({
            "scenario": super::reproduce::scenario_json(&s, &args.scenario),
            "runs": args.runs,
            "seed": seed0,
            "truth": { "accel_bias_ug": ug(&s.accel_bias), "gyro_bias_deg_h": deg_h(&s.gyro_bias) },
            "bound": { "accel_bias_ug": ba / UG, "gyro_bias_deg_h": bg / DEG_PER_H },
            "methods": { "traditional": stats_json(&trad), "proposed": stats_json(&prop) },
        });
        println!(
            "{}",
            serde_json::to_string_pretty(&v).map_err(|e| e.to_string())?
        );
        return Ok(());
    }
    println!(
        "taraz monte-carlo — {} runs (seeds {}..{}), {} white noise, {:.0} s, {}",
        args.runs,
        seed0,
        seed0 + args.runs as u64 - 1,
        s.grade,
        s.duration,
        super::common::mode_name(args.scenario.mode)
    );
    println!(
        "white-noise bound (1σ): VRW/√T = {:.3} µg, ARW/√T = {:.4} °/h; attitude errors in arcsec\n",
        ba / UG,
        bg / DEG_PER_H
    );
    let ta = ug(&s.accel_bias);
    let tg = deg_h(&s.gyro_bias);
    print_stats("traditional (15-state EKF)", &trad, &ta, &tg);
    print_stats("proposed (bias means + 6-state EKF)", &prop, &ta, &tg);
    Ok(())
}
