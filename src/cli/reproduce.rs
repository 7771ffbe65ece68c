//! `taraz reproduce`: one seeded run of both aligners beside the paper's Tables 2 and 3.

use clap::Args;
use serde_json::{json, Value};
use taraz_imu::units::{ARCSEC, DEG_PER_H, DEG_PER_SQRT_H, MICRO_G as UG, MPS_PER_SQRT_H};
use taraz_scenario::{MethodOutcome, Scenario, PAPER_TABLE2, PAPER_TABLE3};

use super::common::{arcsec, deg_h, mode_name, ug, ScenarioArgs};

/// Options of `taraz reproduce`.
#[derive(Debug, Clone, Args, Default)]
pub struct ReproduceArgs {
    /// Scenario options.
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Print one JSON object instead of tables.
    #[arg(long)]
    pub json: bool,
}

fn method_json(o: &MethodOutcome) -> Value {
    let r = &o.result;
    let s = r.bias_sigma();
    let sa = nalgebra::Vector3::new(s[0], s[1], s[2]);
    let sg = nalgebra::Vector3::new(s[3], s[4], s[5]);
    let obs: Vec<bool> = r.observability.iter().map(|x| x.observable).collect();
    json!({
        "accel_bias_ug": ug(&r.accel_bias),
        "gyro_bias_deg_h": deg_h(&r.gyro_bias),
        "accel_bias_sigma_ug": ug(&sa),
        "gyro_bias_sigma_deg_h": deg_h(&sg),
        "attitude_error_arcsec": arcsec(&o.euler_error),
        "attitude_sigma_arcsec": arcsec(&r.attitude.sigma()),
        "observable": { "accel": &obs[0..3], "gyro": &obs[3..6] },
        "nees": o.nees.map(|x| x.0),
        "nees_dim": o.nees.map(|x| x.1),
        "nis_mean": r.diagnostics.nis_mean,
        "nis_dof": r.diagnostics.nis_dof,
        "updates": r.diagnostics.updates,
    })
}

/// Scenario description as JSON.
pub fn scenario_json(s: &Scenario, args: &ScenarioArgs) -> Value {
    let (lat, lon, h) = s.position.to_degrees();
    json!({
        "latitude_deg": lat, "longitude_deg": lon, "height_m": h,
        "euler_deg": [s.euler[0].to_degrees(), s.euler[1].to_degrees(), s.euler[2].to_degrees()],
        "rate_hz": s.rate_hz, "duration_s": s.duration, "grade": s.grade,
        "arw_deg_sqrt_h": s.noise.gyro_arw().max() / DEG_PER_SQRT_H,
        "vrw_m_s_sqrt_h": s.noise.accel_vrw().max() / MPS_PER_SQRT_H,
        "mode": mode_name(args.mode),
        "reference_sigma_arcsec": match args.mode {
            super::common::ModeArg::KnownAttitude => Some(args.ref_sigma_arcsec),
            super::common::ModeArg::UnknownAttitude => None,
        },
    })
}

fn fmt_val(v: f64, sigma: f64, observable: bool, decimals: usize) -> String {
    if observable {
        format!("{v:>9.*} ± {sigma:<7.*}", decimals, decimals)
    } else {
        format!("{:>9} (σ {sigma:.*})", "unobs.", decimals)
    }
}

fn print_table(title: &str, paper: ([f64; 3], [f64; 3]), o: &MethodOutcome) {
    let r = &o.result;
    let s = r.bias_sigma();
    println!("{title}");
    println!("  {:<24}{:>20}{:>20}{:>20}", "", "x", "y", "z");
    println!(
        "  {:<24}{:>20.4}{:>20.4}{:>20.4}",
        "gyro bias (°/h)  paper", paper.0[0], paper.0[1], paper.0[2]
    );
    let g: Vec<String> = (0..3)
        .map(|i| {
            fmt_val(
                r.gyro_bias[i] / DEG_PER_H,
                s[3 + i] / DEG_PER_H,
                r.observability[3 + i].observable,
                4,
            )
        })
        .collect();
    println!(
        "  {:<24}{:>20}{:>20}{:>20}",
        "                 taraz", g[0], g[1], g[2]
    );
    println!(
        "  {:<24}{:>20.1}{:>20.1}{:>20.1}",
        "accel bias (µg)  paper", paper.1[0], paper.1[1], paper.1[2]
    );
    let a: Vec<String> = (0..3)
        .map(|i| {
            fmt_val(
                r.accel_bias[i] / UG,
                s[i] / UG,
                r.observability[i].observable,
                1,
            )
        })
        .collect();
    println!(
        "  {:<24}{:>20}{:>20}{:>20}",
        "                 taraz", a[0], a[1], a[2]
    );
    let e = o.euler_error / ARCSEC;
    println!(
        "  {:<24}{:>20.2}{:>20.2}{:>20.2}   (roll, pitch, yaw; paper: not given)",
        "attitude error (″) taraz", e[0], e[1], e[2]
    );
    if let Some((nees, k)) = o.nees {
        println!(
            "  bias NEES {nees:.2} over {k} observable components; mean NIS {:.2} (dof {})",
            r.diagnostics.nis_mean, r.diagnostics.nis_dof
        );
    }
    println!();
}

/// z-scores of the estimate against the truth, over observable components.
fn max_z(o: &MethodOutcome, s: &Scenario) -> f64 {
    let r = &o.result;
    let sig = r.bias_sigma();
    let mut m: f64 = 0.0;
    for i in 0..3 {
        if r.observability[i].observable {
            m = m.max(((r.accel_bias[i] - s.accel_bias[i]) / sig[i]).abs());
        }
        if r.observability[3 + i].observable {
            m = m.max(((r.gyro_bias[i] - s.gyro_bias[i]) / sig[3 + i]).abs());
        }
    }
    m
}

/// Run `taraz reproduce`.
pub fn run(args: &ReproduceArgs) -> Result<(), String> {
    let s = args.scenario.scenario()?;
    let out = s.run(args.scenario.seed).map_err(|e| e.to_string())?;
    let (ba, bg) = s.bounds();
    if args.json {
        let v = json!({
            "scenario": scenario_json(&s, &args.scenario),
            "seed": args.scenario.seed,
            "truth": { "accel_bias_ug": ug(&s.accel_bias), "gyro_bias_deg_h": deg_h(&s.gyro_bias) },
            "bound": { "accel_bias_ug": ba / UG, "gyro_bias_deg_h": bg / DEG_PER_H },
            "paper": {
                "traditional": { "gyro_bias_deg_h": PAPER_TABLE2.0, "accel_bias_ug": PAPER_TABLE2.1 },
                "proposed": { "gyro_bias_deg_h": PAPER_TABLE3.0, "accel_bias_ug": PAPER_TABLE3.1 },
            },
            "results": { "traditional": method_json(&out.traditional), "proposed": method_json(&out.proposed) },
        });
        println!(
            "{}",
            serde_json::to_string_pretty(&v).map_err(|e| e.to_string())?
        );
        return Ok(());
    }
    let (lat, lon, h) = s.position.to_degrees();
    println!(
        "taraz reproduce — the paper's Tables 2 and 3, one seeded run (seed {})",
        args.scenario.seed
    );
    println!(
        "scenario: L = {lat:.2}° N, l = {lon:.2}° E, h = {h:.0} m; roll/pitch/yaw = {:.0}°/{:.0}°/{:.0}°; {:.0} Hz, {:.0} s",
        s.euler[0].to_degrees(),
        s.euler[1].to_degrees(),
        s.euler[2].to_degrees(),
        s.rate_hz,
        s.duration
    );
    println!(
        "IMU: {} white noise, ARW {:.4} °/√h, VRW {:.4} m/s/√h; mode {}{}",
        s.grade,
        s.noise.gyro_arw().max() / DEG_PER_SQRT_H,
        s.noise.accel_vrw().max() / MPS_PER_SQRT_H,
        mode_name(args.scenario.mode),
        match args.scenario.mode {
            super::common::ModeArg::KnownAttitude => format!(
                " (reference attitude to {}″, 1σ)",
                args.scenario.ref_sigma_arcsec
            ),
            super::common::ModeArg::UnknownAttitude => String::new(),
        }
    );
    let t_a = ug(&s.accel_bias);
    let t_g = deg_h(&s.gyro_bias);
    println!(
        "truth: b_a = [{:.0}, {:.0}, {:.0}] µg, b_g = [{}, {}, {}] °/h",
        t_a[0], t_a[1], t_a[2], t_g[0], t_g[1], t_g[2]
    );
    println!(
        "white-noise bound after T (1σ): VRW/√T = {:.2} µg, ARW/√T = {:.4} °/h\n",
        ba / UG,
        bg / DEG_PER_H
    );
    print_table(
        "Table 2 — traditional method (15-state EKF)",
        PAPER_TABLE2,
        &out.traditional,
    );
    print_table(
        "Table 3 — proposed method (bias means + 6-state EKF)",
        PAPER_TABLE3,
        &out.proposed,
    );
    let zt = max_z(&out.traditional, &s);
    let zp = max_z(&out.proposed, &s);
    let verdict = match args.scenario.mode {
        super::common::ModeArg::KnownAttitude => format!(
            "Verdict: with the attitude known (the paper's set-up) both aligners estimate all six \
             biases to within {zt:.1}σ (traditional) and {zp:.1}σ (proposed) of the truth, with \
             σ at the white-noise bound ({:.2} µg, {:.4} °/h). The paper's Table 2 accelerometer-x \
             value (506.7 µg for a true 250 µg) is not reproduced: a 15-state EKF that measures \
             the attitude observes the accelerometer biases as well as the gyro biases. Table 3's \
             gyro values lie within 0.0006 °/h of the truth, i.e. {:.3}σ of this IMU's bound \
             ({:.4} °/h after {:.0} s){}",
            ba / UG,
            bg / DEG_PER_H,
            0.0006 / (bg / DEG_PER_H),
            bg / DEG_PER_H,
            s.duration,
            if 0.0006 / (bg / DEG_PER_H) < 0.5 {
                ": no single run can be expected to come that close on all three axes."
            } else {
                "."
            }
        ),
        super::common::ModeArg::UnknownAttitude => format!(
            "Verdict: without a reference attitude the horizontal accelerometer biases and the \
             east gyro bias are not observable at rest; both aligners flag the affected body \
             components (unobs.) and their level/heading errors sit at the physical limits \
             b_a,h/g and −b_gE/(Ω cos L). The observable components agree with the truth within \
             {zt:.1}σ (traditional) and {zp:.1}σ (proposed). The paper's accelerometer-bias \
             tables require a known attitude."
        ),
    };
    println!("{verdict}");
    Ok(())
}
