//! Instruction-count probe for the per-sample cost of the aligners (the callgrind companion
//! of `benches/align.rs`, same input: the paper scenario's 600-s, 100-Hz log in memory,
//! known attitude, the aligner alone).
//!
//! ```text
//! cargo build --release --example align_cost
//! valgrind --tool=callgrind --collect-atstart=no --toggle-collect='*run_aligner*' \
//!     target/release/examples/align_cost inertial
//! ```
//! (the method name as `taraz align --method` takes it). Instruction counts are the same
//! for the same binary and input, unlike wall-clock time on a shared machine.
use taraz_align::{AlignResult, Method};
use taraz_imu::ImuSample;
use taraz_scenario::Scenario;

#[inline(never)]
fn run_aligner(
    m: Method,
    cfg: &taraz_align::AlignConfig,
    c0: &nalgebra::Matrix3<f64>,
    log: &[ImuSample],
) -> AlignResult {
    let mut a = m.build(cfg, c0).expect("aligner");
    for r in log {
        a.push(r).expect("sample");
    }
    a.finish().expect("result")
}

fn main() {
    let name = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "traditional".into());
    let Some(m) = Method::from_name(&name) else {
        eprintln!("unknown method {name}");
        std::process::exit(2);
    };
    let s = Scenario::paper();
    let cfg = s.config(1);
    let c0 = s.reference(1).map_or_else(|| s.truth(), |r| r.0).c_b_n();
    let log: Vec<ImuSample> = s.stream(1).expect("paper scenario").collect();
    let r = std::hint::black_box(run_aligner(m, &cfg, &c0, &log));
    println!(
        "{}: {} samples, heading {:.4}°",
        m.name(),
        log.len(),
        r.attitude.euler()[2].to_degrees()
    );
}
