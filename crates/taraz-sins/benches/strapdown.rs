//! Per-sample cost of the mechanisation: `Strapdown::step_increments` on every sample vs
//! `SummedStrapdown` with `every = 10` (one step per 10 samples), on a 100-sample chunk of
//! ideal stationary increments at 100 Hz; and the fixed-site step (`FixedSite`, the
//! proposed aligner's at-rest path) on the same blocks.
//!
//! ```text
//! cargo bench -p taraz-sins --bench strapdown -- --warm-up-time 1 --measurement-time 3
//! ```

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use taraz_earth::{Earth, Geodetic};
use taraz_sins::{
    stationary_sensor_outputs, Attitude, FixedSite, IncrementBlocks, Increments, NavState,
    Strapdown, SummedStrapdown,
};

const CHUNK: usize = 100;

fn bench(c: &mut Criterion) {
    let earth = Earth::default();
    let pos = Geodetic::from_degrees(34.35, 58.68, 1000.0);
    let att = Attitude::from_euler_degrees(1.0, -2.0, 30.0);
    let (f, w) = stationary_sensor_outputs(&earth, &pos, &att);
    let inc = Increments::from_rates(&f, &w, 0.01);
    let s0 = NavState::at_rest(pos, att);
    let sd = Strapdown::new(earth);

    let mut g = c.benchmark_group("strapdown_per_sample");
    g.throughput(Throughput::Elements(CHUNK as u64));
    g.bench_function("strapdown_every_sample", |b| {
        b.iter(|| {
            let mut s = s0;
            let mut prev: Option<Increments> = None;
            for _ in 0..CHUNK {
                let i = black_box(inc);
                s = sd.step_increments(&s, &i, prev.as_ref()).expect("valid");
                prev = Some(i);
            }
            s
        })
    });
    g.bench_function("summed_every_10", |b| {
        b.iter(|| {
            let mut summed = SummedStrapdown::new(sd, 10);
            let mut s = s0;
            for _ in 0..CHUNK {
                if let Some(next) = summed.push(&s, &black_box(inc)).expect("valid") {
                    s = next;
                }
            }
            s
        })
    });
    // the proposed aligner's path: summed blocks of 10 through the fixed-site step
    let site = FixedSite::new(&earth, &pos);
    g.bench_function("fixed_site_every_10", |b| {
        b.iter(|| {
            let mut blocks = IncrementBlocks::new(10);
            let (mut v, mut a) = (s0.v_n, s0.attitude);
            for _ in 0..CHUNK {
                if let Some(sum) = blocks.add(&black_box(inc)) {
                    site.step(&mut v, &mut a, &sum);
                }
            }
            (v, a)
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
