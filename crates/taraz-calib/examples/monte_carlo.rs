//! Monte-Carlo NEES of the multi-position calibration (docs/calibration.md).
//!
//! `cargo run --release -p taraz-calib --example monte_carlo -- [RUNS] [POSES] [STATIC_S]`
//! (default 50 runs, 36 poses of 3 s): per run a new random pose set and new noise; prints
//! one worked run and the parameter NEES against its χ² band.

#[path = "../tests/support/mod.rs"]
mod support;

use taraz_calib::{calibrate, ACCEL_PARAMS, GYRO_PARAMS};
use taraz_imu::units::{DEG, MILLI_G};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let runs: usize = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(50);
    let poses: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(36);
    let stat: f64 = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(3.0);
    let seed0: u64 = std::env::var("SEED0")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1000);
    let mut opts = support::options();
    if let Ok(m) = std::env::var("MULT") {
        opts.multipliers = m.split(',').filter_map(|v| v.parse().ok()).collect();
    }
    let (ta, tg) = support::truth();
    let (mut na, mut ng) = (Vec::new(), Vec::new());
    let mut ns: Vec<f64> = Vec::new();
    let mut ratio: Vec<f64> = Vec::new();
    let mut scaled = 0usize;
    let mut worst_a = [0.0f64; 9];
    let mut worst_g = [0.0f64; 9];
    let mut z2a = [0.0f64; 9];
    let mut z2g = [0.0f64; 9];
    let mut z1a = [0.0f64; 9];
    let mut z1g = [0.0f64; 9];
    for run in 0..runs {
        let seed = seed0 + run as u64;
        let sim = support::simulate(support::schedule(poses, stat, seed), seed);
        let rep = match calibrate(&sim.log, &opts) {
            Ok(r) => r,
            Err(e) => {
                println!("run {run}: {e}");
                continue;
            }
        };
        let a = support::accel_vector(&rep.calibration.accel);
        let g = support::gyro_vector(&rep.calibration.gyro);
        na.push(support::nees(&a, &ta, &rep.accel_covariance));
        ng.push(support::nees(&g, &tg, &rep.gyro_covariance));
        for i in 0..9 {
            worst_a[i] = worst_a[i].max((a[i] - ta[i]).abs());
            worst_g[i] = worst_g[i].max((g[i] - tg[i]).abs());
            z1a[i] += (a[i] - ta[i]) / rep.accel_covariance[(i, i)].sqrt();
            z1g[i] += (g[i] - tg[i]) / rep.gyro_covariance[(i, i)].sqrt();
            z2a[i] += (a[i] - ta[i]).powi(2) / rep.accel_covariance[(i, i)];
            z2g[i] += (g[i] - tg[i]).powi(2) / rep.gyro_covariance[(i, i)];
        }
        // The same NEES with the residual-scaled σ̂² of Tedaldi et al. (the covariance
        // before this crate used the measured noise), for comparison.
        let reduced = rep.accel_chi2 / rep.accel_dof as f64;
        ns.push(na[na.len() - 1] * rep.accel_covariance_scale / reduced);
        // Measured per-sample noise against the simulated white noise.
        let sig = support::spec().accel.white_sigma(sim.log.dt);
        ratio.push(rep.accel_noise_sd.mean() / sig);
        scaled += usize::from(rep.accel_covariance_scale > 1.0);
        if run == 0 {
            let c = &rep.calibration;
            println!(
                "run 0: {} static intervals, multiplier {}, rejected {}, disturbed {}",
                rep.intervals.len(),
                rep.multiplier,
                rep.rejected.len(),
                rep.disturbed.len()
            );
            println!("scan: {:?}", rep.scan);
            println!(
                "accel residual RMS {:.3e} m/s² (before {:.3e}); gyro residual RMS {:.4}° (before {:.4}°)",
                c.accel.residual_rms,
                c.accel.residual_rms_before,
                c.gyro.residual_rms.to_degrees(),
                c.gyro.residual_rms_before.to_degrees()
            );
            for i in 0..9 {
                let unit = if i >= 6 { MILLI_G } else { 1.0 };
                let s = rep.accel_covariance[(i, i)].sqrt();
                println!(
                    "  {:<26} est {:>+12.6e} true {:>+12.6e} err {:>+9.2e} σ {:.2e}{}",
                    ACCEL_PARAMS[i],
                    a[i] / unit,
                    ta[i] / unit,
                    (a[i] - ta[i]) / unit,
                    s / unit,
                    if i >= 6 { " (mg)" } else { "" }
                );
            }
            for i in 0..9 {
                let s = rep.gyro_covariance[(i, i)].sqrt();
                println!(
                    "  {:<26} est {:>+12.6e} true {:>+12.6e} err {:>+9.2e} σ {:.2e}",
                    GYRO_PARAMS[i],
                    g[i],
                    tg[i],
                    g[i] - tg[i],
                    s
                );
            }
            println!(
                "  gyro bias (°/s) {:?} σ {:?}",
                (c.gyro.bias / DEG).as_slice(),
                (c.gyro.bias_sigma / DEG).as_slice()
            );
        }
    }
    let n = na.len() as f64;
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let (lo, hi) = taraz_filter::nees_band(9, na.len(), 0.95).expect("valid band");
    // Gyro: σ̂² from 2(m − 1) − 10 residual dof (9 parameters and the north angle of the
    // Earth rate), so 9·F(9, ν) (mean 9ν/(ν − 2)); band of the mean of n runs by the normal
    // approximation (variance of F below).
    let nu = (2 * (poses - 1) - 10) as f64;
    let f_var =
        |d1: f64, d2: f64| 2.0 * d2 * d2 * (d1 + d2 - 2.0) / (d1 * (d2 - 2.0).powi(2) * (d2 - 4.0));
    let g_mean = 9.0 * nu / (nu - 2.0);
    let g_half = 1.96 * 9.0 * (f_var(9.0, nu) / n).sqrt();
    println!(
        "{} runs: mean NEES accel {:.2} (χ²(9) band of the mean [{lo:.2}, {hi:.2}]); \
         covariance scaled by the χ² test in {scaled} runs",
        na.len(),
        mean(&na)
    );
    println!(
        "  gyro {:.2} (9·F(9, {nu}) mean {g_mean:.2}, band [{:.2}, {:.2}])",
        mean(&ng),
        g_mean - g_half,
        g_mean + g_half
    );
    let dof_a = (poses - 9) as f64;
    println!(
        "  accel with the residual-scaled σ̂ instead: {:.2} (9·F(9, {dof_a}) mean {:.2})",
        mean(&ns),
        9.0 * dof_a / (dof_a - 2.0)
    );
    println!(
        "  measured / simulated white noise: mean {:.4}",
        mean(&ratio)
    );
    if std::env::var("DIAG").is_ok() {
        println!("per-run accel NEES: {:?}", na);
        println!("per-run gyro NEES: {:?}", ng);
    }
    println!("mean z² per parameter (1 = consistent):");
    println!("  accel {:?}", z2a.map(|v| format!("{:.2}", v / n)));
    println!("  gyro  {:?}", z2g.map(|v| format!("{:.2}", v / n)));
    println!("mean z per parameter (0 = unbiased, σ of the mean 1/√runs):");
    println!("  accel {:?}", z1a.map(|v| format!("{:+.2}", v / n)));
    println!("  gyro  {:?}", z1g.map(|v| format!("{:+.2}", v / n)));
    println!(
        "max |error| accel {:?}",
        worst_a.map(|v| format!("{v:.2e}"))
    );
    println!(
        "max |error| gyro  {:?}",
        worst_g.map(|v| format!("{v:.2e}"))
    );
}
