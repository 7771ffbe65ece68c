//! Per-sample cost of the aligners (criterion; throughput in IMU samples).
//!
//! `cargo bench --bench align` — the input is a pre-generated 600 s, 100 Hz tactical log
//! (`Vec<ImuSample>` from `Scenario::stream`) held in memory, so only the aligner is
//! timed; `sim_stream` times the simulator alone. Instruction counts of the same loop:
//! `examples/align_cost.rs` (callgrind; repeatable where wall clock is not).
use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use taraz_align::Method;
use taraz_imu::ImuSample;
use taraz_scenario::Scenario;

fn aligners(c: &mut Criterion) {
    let s = Scenario::paper();
    let cfg = s.config(1);
    let c0 = s.reference(1).map_or_else(|| s.truth(), |r| r.0).c_b_n();
    let log: Vec<ImuSample> = s.stream(1).expect("paper scenario").collect();
    let mut g = c.benchmark_group("align_600s_100Hz");
    g.throughput(Throughput::Elements(log.len() as u64));
    g.sample_size(20);
    for m in [
        Method::Traditional,
        Method::Proposed,
        Method::InertialCoarse,
        Method::Inertial,
    ] {
        g.bench_function(m.name(), |b| {
            b.iter(|| {
                let mut a = m.build(&cfg, &c0).expect("aligner");
                for r in &log {
                    a.push(r).expect("sample");
                }
                std::hint::black_box(a.finish().expect("result"))
            })
        });
    }
    g.bench_function("sim_stream", |b| {
        b.iter(|| {
            let it = s.stream(1).expect("paper scenario");
            std::hint::black_box(it.fold(0.0, |acc, r| acc + r.accel[2]))
        })
    });
    g.finish();
}

criterion_group!(benches, aligners);
criterion_main!(benches);
