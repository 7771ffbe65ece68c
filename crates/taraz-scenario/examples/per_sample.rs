//! Quick per-sample timing (the criterion bench in benches/align.rs is the record).
use taraz_align::{Aligner, ProposedAligner, TraditionalAligner};
use taraz_imu::ImuSample;
use taraz_scenario::Scenario;
fn main() {
    let s = Scenario::paper();
    let cfg = s.config(1);
    let c0 = s.reference(1).map(|r| r.0.c_b_n()).unwrap();
    let log: Vec<ImuSample> = s.stream(1).unwrap().collect();
    let only = std::env::args().nth(1);
    let reps: usize = std::env::args()
        .nth(2)
        .map_or(30, |r| r.parse().unwrap_or(30));
    for name in ["traditional", "proposed"] {
        if only.as_deref().is_some_and(|o| o != name) {
            continue;
        }
        let mut best = f64::MAX;
        for _ in 0..reps {
            let t = std::time::Instant::now();
            let mut a: Box<dyn Aligner> = if name == "traditional" {
                Box::new(TraditionalAligner::new(&cfg, &c0).unwrap())
            } else {
                Box::new(ProposedAligner::new(&cfg, &c0).unwrap())
            };
            for r in &log {
                a.push(r).unwrap();
            }
            std::hint::black_box(a.finish().unwrap());
            best = best.min(t.elapsed().as_secs_f64());
        }
        println!(
            "{name}: best {:.3} ms, {:.1} ns/sample",
            best * 1e3,
            best * 1e9 / log.len() as f64
        );
    }
}
