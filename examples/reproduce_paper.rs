//! The library calls behind `taraz reproduce`: simulate the paper's static scenario and
//! run both aligners in the known-attitude mode (the paper's set-up), then once more in
//! the unknown-attitude (field) mode.
//!
//! `cargo run --release --example reproduce_paper`
use taraz_align::{align_both, AlignResult};
use taraz_imu::units::{ARCSEC, DEG_PER_H, MICRO_G as UG};
use taraz_scenario::{Scenario, ScenarioMode};

fn show(name: &str, r: &AlignResult, truth: &taraz_sins::Attitude) {
    let s = r.bias_sigma();
    let e = r.attitude.euler_error_against(truth) / ARCSEC;
    print!("{name:<12}");
    for i in 0..3 {
        match r.observable_bias()[i] {
            Some(b) => print!(" a{i} {:8.1}±{:4.1} µg", b / UG, s[i] / UG),
            None => print!(" a{i}   unobservable   "),
        }
    }
    for i in 0..3 {
        match r.observable_bias()[3 + i] {
            Some(b) => print!(
                " g{i} {:6.3}±{:5.3} °/h",
                b / DEG_PER_H,
                s[3 + i] / DEG_PER_H
            ),
            None => print!(" g{i}  unobservable  "),
        }
    }
    println!("  att.err [{:.1}, {:.1}, {:.1}]″", e[0], e[1], e[2]);
}

fn main() -> Result<(), taraz_align::AlignError> {
    let mut scenario = Scenario::paper(); // 34.35° N, 1°/−2°/30°, 100 Hz, 600 s, tactical
    let truth = scenario.truth();
    for mode in [scenario.mode, ScenarioMode::UnknownAttitude] {
        scenario.mode = mode;
        let cfg = scenario.config(7); // reference attitude (if any) drawn for seed 7
        let imu = scenario.stream(7)?; // seeded, streaming: no Vec of samples
        let (trad, prop) = align_both(imu, &cfg)?;
        println!("mode {}", cfg.mode.name());
        show("traditional", &trad, &truth);
        show("proposed", &prop, &truth);
    }
    Ok(())
}
