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
    let (ta, tg) = support::truth();
    let (mut na, mut ng) = (Vec::new(), Vec::new());
    let mut nk: Vec<f64> = Vec::new();
    let mut worst_a = [0.0f64; 9];
    let mut worst_g = [0.0f64; 9];
    let mut z2a = [0.0f64; 9];
    let mut z2g = [0.0f64; 9];
    let mut z1a = [0.0f64; 9];
    let mut z1g = [0.0f64; 9];
    for run in 0..runs {
        let seed = 1000 + run as u64;
        let sim = support::simulate(support::schedule(poses, stat, seed), seed);
        let rep = match calibrate(&sim.log, &support::options()) {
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
        {
            // Residuals at the true parameters, standardised by the white-noise σ of each
            // interval mean (expect mean 0, RMS 1).
            let spec = support::spec();
            let truth = taraz_calib::TriadCalibration::from_errors(&spec.accel).unwrap();
            let sig = spec.accel.white_sigma(sim.log.dt);
            let z: Vec<f64> = rep
                .intervals
                .iter()
                .map(|iv| {
                    let s = &sim.log.samples[iv.first..iv.end];
                    let m =
                        s.iter().map(|x| x.accel).sum::<nalgebra::Vector3<f64>>() / s.len() as f64;
                    (truth.apply(&m).norm() - rep.calibration.gravity)
                        / (sig / (s.len() as f64).sqrt())
                })
                .collect();
            let mz = z.iter().sum::<f64>() / z.len() as f64;
            let rz = (z.iter().map(|v| v * v).sum::<f64>() / z.len() as f64).sqrt();
            let nbar = rep
                .intervals
                .iter()
                .map(|i| (i.end - i.first) as f64)
                .sum::<f64>()
                / rep.intervals.len() as f64;
            let known = sig * sig / nbar;
            let a = support::accel_vector(&rep.calibration.accel);
            let nees_known =
                support::nees(&a, &ta, &rep.accel_covariance) * rep.accel_residual_variance / known;
            nk.push(nees_known);
            if std::env::var("DIAG").is_ok() {
                println!(
                    "run {run}: NEES with the known σ {nees_known:.1}, σ̂/σ {:.2}",
                    (rep.accel_residual_variance / known).sqrt()
                );
                println!(
                    "run {run}: residual at truth: mean z {mz:+.2}, RMS z {rz:.2}; first z {:.2}",
                    z[0]
                );
            }
        }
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
    // Average NEES of n runs of a 9-dof χ²: mean 9, σ = √(2·9/n); 95 % band ≈ ±1.96σ.
    let half = 1.96 * (18.0 / n).sqrt();
    // With σ̂² estimated from m − 9 = 27 residual dof the NEES is 9·F(9, 27): mean 9·27/25.
    println!("(with σ̂ from 27 residual dof the expected mean is 9·27/25 = 9.72)");
    println!(
        "{} runs: mean NEES accel {:.2}, gyro {:.2}; 95% band for 9 dof [{:.2}, {:.2}]",
        na.len(),
        mean(&na),
        mean(&ng),
        9.0 - half,
        9.0 + half
    );
    let mut sorted = na.clone();
    sorted.sort_by(f64::total_cmp);
    println!(
        "accel NEES sorted: {:?}",
        sorted.iter().map(|v| format!("{v:.1}")).collect::<Vec<_>>()
    );
    if !nk.is_empty() {
        println!(
            "mean NEES accel with the known σ: {:.2}",
            nk.iter().sum::<f64>() / nk.len() as f64
        );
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
