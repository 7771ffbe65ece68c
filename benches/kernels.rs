//! Kernel benchmarks of the performance issue (docs/performance.md has the numbers).
//!
//! Run (short, as the doc's table was produced):
//!
//! ```text
//! CARGO_TARGET_DIR=... cargo bench --features faer --bench kernels -- --warm-up-time 1 --measurement-time 3
//! ```
//!
//! Groups (compare within one group, one run — the machine is shared):
//! * `cov15` — `Φ P Φᵀ + Q_d` for the 15-state model of eq. 16: dense nalgebra, the
//!   filter crate's `predict_discrete`, faer in-place matmul, the block kernel of
//!   `taraz_sins::error_model::sparse`.
//! * `cov6` — the same for the 6-state model of eq. 25.
//! * `blocks` — mechanisation step, `f15` assembly, Van Loan vs series discretisation,
//!   `update_linear` with 9 measurements on 15 states and 6 on 6.
//! * `peer_adskalman` — the identical 15-state linear predict + 9-measurement Joseph
//!   update in `adskalman` and in `taraz_filter`.
//! * `aligner_per_sample` — the aligners' public streaming API on a 100-sample chunk.
//! * `end_to_end` — the paper scenario (600 s at 100 Hz) through each aligner.

use std::hint::black_box;

use adskalman::{
    CovarianceUpdateMethod, ObservationModel, StateAndCovariance, TransitionModelLinearNoControl,
};
use criterion::{criterion_group, criterion_main, BatchSize, Criterion, Throughput};
use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, Par};
use nalgebra::{Const, Matrix3, SMatrix, SVector, Vector3};
use taraz_align::Method;
use taraz_align::{AlignConfig, Aligner, ProposedAligner, TraditionalAligner};
use taraz_earth::{Earth, Geodetic};
use taraz_filter::{
    predict_discrete, series, update_linear, van_loan, DiscreteModel, Gaussian, UpdateOptions,
};
use taraz_imu::ImuSample;
use taraz_scenario::Scenario;
use taraz_sins::error_model::sparse::{
    propagate_covariance_15, propagate_covariance_6, Transition15,
};
use taraz_sins::error_model::{f15, f6, g15, g6, ErrorBlocks, ImuNoise};
use taraz_sins::{stationary_sensor_outputs, Attitude, Increments, NavState, Strapdown};

type M15 = SMatrix<f64, 15, 15>;
type M6 = SMatrix<f64, 6, 6>;

/// The paper's site and attitude (lat 34.35°, lon 58.68°, h 1000 m; roll 1°, pitch −2°,
/// yaw 30°), tactical white noise (ARW 0.05 °/√h, VRW 0.05 m/s/√h), covariance step 1 s
/// (the aligners' default: 100 samples at 100 Hz).
struct Fixture {
    earth: Earth,
    pos: Geodetic,
    att: Attitude,
    c: Matrix3<f64>,
    f_b: Vector3<f64>,
    w_b: Vector3<f64>,
    noise: ImuNoise,
    d15: DiscreteModel<15>,
    d6: DiscreteModel<6>,
    p15: M15,
    p6: M6,
}

const DT_COV: f64 = 1.0;

fn fixture() -> Fixture {
    let earth = Earth::default();
    let pos = Geodetic::from_degrees(34.35, 58.68, 1000.0);
    let att = Attitude::from_euler(1f64.to_radians(), -2f64.to_radians(), 30f64.to_radians());
    let (f_b, w_b) = stationary_sensor_outputs(&earth, &pos, &att);
    let c = att.c_b_n();
    let arw = 0.05_f64.to_radians() / 60.0;
    let vrw = 0.05 / 60.0;
    let noise = ImuNoise::isotropic(vrw, arw, 0.0, 0.0).expect("valid noise");
    let v0 = Vector3::zeros();
    let d15 = van_loan(
        &f15(&earth, &pos, &v0, &c, &f_b),
        &g15(&c),
        &noise.q15(),
        DT_COV,
    )
    .expect("van loan 15");
    let d6 = van_loan(
        &f6(&earth, &pos, &v0, &c, &f_b),
        &g6(&c),
        &noise.q6(),
        DT_COV,
    )
    .expect("van loan 6");
    // A realistic, fully populated P: the prior after 20 predict/update cycles
    // (position, velocity, attitude measured), so every correlation is nonzero.
    let s0 = SVector::<f64, 15>::from_column_slice(&[
        1.9e-8, 1.6e-8, 0.1, 0.01, 0.01, 0.01, 1e-3, 1e-3, 1e-3, 0.0196, 0.0196, 0.0196, 4.8e-5,
        4.8e-5, 4.8e-5,
    ]);
    let mut g = Gaussian::from_std(SVector::zeros(), s0).expect("prior");
    let (h, r) = meas9();
    for _ in 0..20 {
        g = predict_discrete(&g, &d15.phi, &d15.qd, None).expect("predict");
        let z = SVector::<f64, 9>::zeros();
        g = update_linear(&g, &z, &(h * g.mean), &h, &r, &UpdateOptions::default())
            .expect("update")
            .state;
    }
    let p6 = g.cov.fixed_view::<6, 6>(3, 3).into_owned();
    Fixture {
        earth,
        pos,
        att,
        c,
        f_b,
        w_b,
        noise,
        d15,
        d6,
        p15: g.cov,
        p6,
    }
}

/// The traditional aligner's 9 measurements: position (rad, rad, m), zero velocity,
/// reference attitude. H = [I₉ 0], R diagonal.
fn meas9() -> (SMatrix<f64, 9, 15>, SMatrix<f64, 9, 9>) {
    let mut h = SMatrix::<f64, 9, 15>::zeros();
    for i in 0..9 {
        h[(i, i)] = 1.0;
    }
    let r = SMatrix::<f64, 9, 9>::from_diagonal(&SVector::<f64, 9>::from_column_slice(&[
        2.4e-16, 2.5e-16, 1e-2, 1e-8, 1e-8, 1e-8, 2.4e-15, 2.4e-15, 2.4e-15,
    ]));
    (h, r)
}

/// The 6-state measurements: zero velocity and the attitude, H = I₆.
fn meas6() -> (M6, M6) {
    let r = M6::from_diagonal(&SVector::<f64, 6>::from_column_slice(&[
        1e-8, 1e-8, 1e-8, 2.4e-15, 2.4e-15, 2.4e-15,
    ]));
    (M6::identity(), r)
}

fn dense<const N: usize>(
    p: &SMatrix<f64, N, N>,
    phi: &SMatrix<f64, N, N>,
    qd: &SMatrix<f64, N, N>,
) -> SMatrix<f64, N, N> {
    phi * p * phi.transpose() + qd
}

fn to_faer<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> Mat<f64> {
    Mat::from_fn(R, C, |i, j| m[(i, j)])
}

/// max |a − b| / max |b|.
fn max_rel_diff_faer(a: &Mat<f64>, b: &M15) -> f64 {
    let mut d: f64 = 0.0;
    for j in 0..15 {
        for i in 0..15 {
            d = d.max((a[(i, j)] - b[(i, j)]).abs());
        }
    }
    d / b.abs().max()
}

fn cov15(c: &mut Criterion) {
    let fx = fixture();
    let (p, phi, qd) = (fx.p15, fx.d15.phi, fx.d15.qd);
    // The bias rows of the Van Loan Φ are [0 I] to rounding only (Padé + squaring);
    // the kernel takes the navigation rows, which is what an aligner would store.
    let mut phi_exact = phi;
    for r in 9..15 {
        for col in 0..15 {
            phi_exact[(r, col)] = if r == col { 1.0 } else { 0.0 };
        }
    }
    let t15 = Transition15::from_dense(&phi_exact).expect("structured Φ");
    let prior = Gaussian::new(SVector::zeros(), p).expect("prior");

    // faer operands and workspace, allocated once.
    let (fp, fphi, fqd) = (to_faer(&p), to_faer(&phi_exact), to_faer(&qd));
    let mut ftmp = Mat::<f64>::zeros(15, 15);
    let mut fout = Mat::<f64>::zeros(15, 15);
    let faer_step = |tmp: &mut Mat<f64>, out: &mut Mat<f64>| {
        matmul(
            tmp.as_mut(),
            Accum::Replace,
            fphi.as_ref(),
            fp.as_ref(),
            1.0,
            Par::Seq,
        );
        out.copy_from(&fqd);
        matmul(
            out.as_mut(),
            Accum::Add,
            tmp.as_ref(),
            fphi.transpose(),
            1.0,
            Par::Seq,
        );
    };
    faer_step(&mut ftmp, &mut fout);
    let want = dense(&p, &phi_exact, &qd);
    let block = propagate_covariance_15(&p, &t15, &qd);
    eprintln!(
        "cov15 check: faer vs nalgebra max rel diff {:.1e}, block vs nalgebra {:.1e}, \
         van Loan bias-row defect {:.1e}",
        max_rel_diff_faer(&fout, &want),
        ((block - want).abs().max()) / want.abs().max(),
        (phi - phi_exact).abs().max()
    );

    let mut g = c.benchmark_group("cov15");
    g.bench_function("nalgebra_dense", |b| {
        b.iter(|| dense(black_box(&p), black_box(&phi_exact), black_box(&qd)))
    });
    g.bench_function("taraz_filter_predict_discrete", |b| {
        b.iter(|| {
            predict_discrete(
                black_box(&prior),
                black_box(&phi_exact),
                black_box(&qd),
                None,
            )
        })
    });
    g.bench_function("faer_matmul_in_place", |b| {
        b.iter(|| {
            faer_step(&mut ftmp, &mut fout);
            black_box(&fout);
        })
    });
    g.bench_function("block_kernel", |b| {
        b.iter(|| propagate_covariance_15(black_box(&p), black_box(&t15), black_box(&qd)))
    });
    g.finish();
}

fn cov6(c: &mut Criterion) {
    let fx = fixture();
    let (p, phi, qd) = (fx.p6, fx.d6.phi, fx.d6.qd);
    let (fp, fphi, fqd) = (to_faer(&p), to_faer(&phi), to_faer(&qd));
    let mut ftmp = Mat::<f64>::zeros(6, 6);
    let mut fout = Mat::<f64>::zeros(6, 6);
    let mut g = c.benchmark_group("cov6");
    g.bench_function("nalgebra_dense", |b| {
        b.iter(|| dense(black_box(&p), black_box(&phi), black_box(&qd)))
    });
    g.bench_function("faer_matmul_in_place", |b| {
        b.iter(|| {
            matmul(
                ftmp.as_mut(),
                Accum::Replace,
                fphi.as_ref(),
                fp.as_ref(),
                1.0,
                Par::Seq,
            );
            fout.copy_from(&fqd);
            matmul(
                fout.as_mut(),
                Accum::Add,
                ftmp.as_ref(),
                fphi.transpose(),
                1.0,
                Par::Seq,
            );
            black_box(&fout);
        })
    });
    g.bench_function("kernel_6", |b| {
        b.iter(|| propagate_covariance_6(black_box(&p), black_box(&phi), black_box(&qd)))
    });
    g.finish();
}

fn blocks(c: &mut Criterion) {
    let fx = fixture();
    let sd = Strapdown::new(fx.earth);
    let nav = NavState::at_rest(fx.pos, fx.att);
    let dt = 0.01;
    let inc = Increments::from_rates(&fx.f_b, &fx.w_b, dt);
    let v0 = Vector3::zeros();
    let f = f15(&fx.earth, &fx.pos, &v0, &fx.c, &fx.f_b);
    let gm = g15(&fx.c);
    let q = fx.noise.q15();
    let f6m = f6(&fx.earth, &fx.pos, &v0, &fx.c, &fx.f_b);
    let (g6m, q6) = (g6(&fx.c), fx.noise.q6());
    let opts = UpdateOptions::default();

    let mut g = c.benchmark_group("blocks");
    g.bench_function("strapdown_step_rates", |b| {
        b.iter(|| sd.step_rates(black_box(&nav), black_box(&fx.f_b), black_box(&fx.w_b), dt))
    });
    g.bench_function("strapdown_step_increments_coning", |b| {
        b.iter(|| sd.step_increments(black_box(&nav), black_box(&inc), Some(black_box(&inc))))
    });
    g.bench_function("error_blocks_new", |b| {
        b.iter(|| {
            ErrorBlocks::new(
                &fx.earth,
                black_box(&fx.pos),
                &v0,
                black_box(&fx.c),
                &fx.f_b,
            )
        })
    });
    g.bench_function("f15_assembled", |b| {
        b.iter(|| {
            f15(
                &fx.earth,
                black_box(&fx.pos),
                &v0,
                black_box(&fx.c),
                &fx.f_b,
            )
        })
    });
    g.bench_function("van_loan_15", |b| {
        b.iter(|| van_loan(black_box(&f), black_box(&gm), black_box(&q), DT_COV))
    });
    g.bench_function("series1_15", |b| {
        b.iter(|| series(black_box(&f), black_box(&gm), black_box(&q), DT_COV, 1))
    });
    g.bench_function("series2_15", |b| {
        b.iter(|| series(black_box(&f), black_box(&gm), black_box(&q), DT_COV, 2))
    });
    g.bench_function("van_loan_6", |b| {
        b.iter(|| van_loan(black_box(&f6m), black_box(&g6m), black_box(&q6), DT_COV))
    });
    g.bench_function("series2_6", |b| {
        b.iter(|| series(black_box(&f6m), black_box(&g6m), black_box(&q6), DT_COV, 2))
    });

    let prior15 = Gaussian::new(SVector::zeros(), fx.p15).expect("prior");
    let (h9, r9) = meas9();
    let z9 = SVector::<f64, 9>::from_fn(|i, _| 1e-9 * (i as f64 + 1.0));
    g.bench_function("update_linear_9_on_15", |b| {
        b.iter(|| {
            update_linear(
                black_box(&prior15),
                black_box(&z9),
                &(h9 * prior15.mean),
                &h9,
                &r9,
                &opts,
            )
        })
    });
    let prior6 = Gaussian::new(SVector::zeros(), fx.p6).expect("prior");
    let (h6, r6) = meas6();
    let z6 = SVector::<f64, 6>::from_fn(|i, _| 1e-9 * (i as f64 + 1.0));
    g.bench_function("update_linear_6_on_6", |b| {
        b.iter(|| {
            update_linear(
                black_box(&prior6),
                black_box(&z6),
                &(h6 * prior6.mean),
                &h6,
                &r6,
                &opts,
            )
        })
    });
    g.finish();
}

// ---------------------------------------------------------------- adskalman peer

struct AdsTransition {
    f: M15,
    ft: M15,
    q: M15,
}

impl TransitionModelLinearNoControl<f64, Const<15>> for AdsTransition {
    fn F(&self) -> &M15 {
        &self.f
    }
    fn FT(&self) -> &M15 {
        &self.ft
    }
    fn Q(&self) -> &M15 {
        &self.q
    }
}

struct AdsObservation {
    h: SMatrix<f64, 9, 15>,
    ht: SMatrix<f64, 15, 9>,
    r: SMatrix<f64, 9, 9>,
}

impl ObservationModel<f64, Const<15>, Const<9>> for AdsObservation {
    fn H(&self) -> &SMatrix<f64, 9, 15> {
        &self.h
    }
    fn HT(&self) -> &SMatrix<f64, 15, 9> {
        &self.ht
    }
    fn R(&self) -> &SMatrix<f64, 9, 9> {
        &self.r
    }
}

fn peer_adskalman(c: &mut Criterion) {
    let fx = fixture();
    let (phi, qd) = (fx.d15.phi, fx.d15.qd);
    let (h, r) = meas9();
    let mean = SVector::<f64, 15>::from_fn(|i, _| 1e-6 * (i as f64 - 7.0));
    let z = SVector::<f64, 9>::from_fn(|i, _| 1e-7 * (i as f64 + 1.0));
    let ads_t = AdsTransition {
        f: phi,
        ft: phi.transpose(),
        q: qd,
    };
    let ads_o = AdsObservation {
        h,
        ht: h.transpose(),
        r,
    };
    let ads_prior = StateAndCovariance::new(mean, fx.p15);
    let taraz_prior = Gaussian::new(mean, fx.p15).expect("prior");
    let opts = UpdateOptions::default(); // Joseph form, batch, no gate
    let ads_step = |s: &StateAndCovariance<f64, Const<15>>| {
        let pred = ads_t.predict(s);
        ads_o
            .update(&pred, &z, CovarianceUpdateMethod::JosephForm)
            .expect("adskalman update")
    };
    let taraz_step = |s: &Gaussian<15>| {
        let pred = predict_discrete(s, &phi, &qd, None).expect("predict");
        update_linear(&pred, &z, &(h * pred.mean), &h, &r, &opts)
            .expect("update")
            .state
    };
    // identical results (to rounding) — the comparison is of the same arithmetic
    let a = ads_step(&ads_prior);
    let t = taraz_step(&taraz_prior);
    let dp = (a.covariance() - t.cov).abs().max() / t.cov.abs().max();
    let dx = (a.state() - t.mean).abs().max() / t.mean.abs().max();
    eprintln!("peer_adskalman check: max rel diff P {dp:.1e}, x {dx:.1e}");
    assert!(dp < 1e-9 && dx < 1e-9, "peers disagree: {dp:e} {dx:e}");

    let mut g = c.benchmark_group("peer_adskalman");
    g.bench_function("adskalman_predict_update", |b| {
        b.iter(|| ads_step(black_box(&ads_prior)))
    });
    g.bench_function("taraz_filter_predict_update", |b| {
        b.iter(|| taraz_step(black_box(&taraz_prior)))
    });
    g.bench_function("taraz_block_predict_update", |b| {
        let mut phi_exact = phi;
        for rr in 9..15 {
            for cc in 0..15 {
                phi_exact[(rr, cc)] = if rr == cc { 1.0 } else { 0.0 };
            }
        }
        let t15 = Transition15::from_dense(&phi_exact).expect("structured Φ");
        b.iter(|| {
            let s = black_box(&taraz_prior);
            let pred = Gaussian {
                mean: phi_exact * s.mean,
                cov: propagate_covariance_15(&s.cov, &t15, &qd),
            };
            update_linear(&pred, &z, &(h * pred.mean), &h, &r, &opts)
                .expect("update")
                .state
        })
    });
    g.finish();
}

// ---------------------------------------------------------------- aligners

const CHUNK: usize = 100;

/// 100 noisy readings of the paper scenario (seed 1); timestamps are re-stamped in the
/// loop so that the streaming aligners accept them for ever.
fn chunk(s: &Scenario) -> Vec<(Vector3<f64>, Vector3<f64>)> {
    s.stream(1)
        .expect("paper scenario")
        .take(CHUNK)
        .map(|r| (r.gyro, r.accel))
        .collect()
}

fn with_intervals(mut cfg: AlignConfig, nominal: usize, cov: usize, upd: usize) -> AlignConfig {
    cfg.nominal_interval = nominal;
    cfg.cov_interval = cov;
    cfg.update_interval = upd;
    cfg
}

fn aligner_per_sample(c: &mut Criterion) {
    let s = Scenario::paper();
    let base = s.config(1);
    let c0 = s.reference(1).expect("known-attitude scenario").0.c_b_n();
    let data = chunk(&s);
    let dt = 1.0 / s.rate_hz;
    const NEVER: usize = 1 << 40;
    // (name, nominal, cov, update) intervals in samples
    let variants: [(&str, usize, usize, usize); 4] = [
        (
            "default_cov100_upd100",
            base.nominal_interval,
            base.cov_interval,
            base.update_interval,
        ),
        ("mechanisation_only", 1, NEVER, NEVER),
        ("mech_and_propagation_every_sample", 1, 1, NEVER),
        ("mech_propagation_update_every_sample", 1, 1, 1),
    ];
    let mut g = c.benchmark_group("aligner_per_sample");
    g.throughput(Throughput::Elements(CHUNK as u64));
    for (name, nom, cov, upd) in variants {
        let cfg = with_intervals(base.clone(), nom, cov, upd);
        let mut a = TraditionalAligner::new(&cfg, &c0).expect("traditional");
        let mut t = 0.0;
        g.bench_function(format!("traditional/{name}"), |b| {
            b.iter(|| {
                for (w, f) in &data {
                    t += dt;
                    a.push(&ImuSample {
                        t,
                        gyro: *w,
                        accel: *f,
                    })
                    .expect("push");
                }
            })
        });
        let mut a = ProposedAligner::new(&cfg, &c0).expect("proposed");
        let mut t = 0.0;
        g.bench_function(format!("proposed/{name}"), |b| {
            b.iter(|| {
                for (w, f) in &data {
                    t += dt;
                    a.push(&ImuSample {
                        t,
                        gyro: *w,
                        accel: *f,
                    })
                    .expect("push");
                }
            })
        });
    }
    g.finish();
}

fn end_to_end(c: &mut Criterion) {
    let s = Scenario::paper();
    let cfg = s.config(1);
    let n = s.samples() as u64;
    let mut g = c.benchmark_group("end_to_end_paper_600s_100Hz");
    g.sample_size(10);
    g.throughput(Throughput::Elements(n));
    g.bench_function("simulator_only", |b| {
        b.iter(|| {
            let it = s.stream(black_box(1)).expect("paper scenario");
            it.fold(0.0, |acc, r| acc + r.accel[2])
        })
    });
    g.bench_function("traditional", |b| {
        b.iter(|| {
            taraz_align::align(
                s.stream(black_box(1)).expect("sim"),
                &cfg,
                Method::Traditional,
            )
            .expect("align")
        })
    });
    g.bench_function("proposed", |b| {
        b.iter(|| {
            taraz_align::align(s.stream(black_box(1)).expect("sim"), &cfg, Method::Proposed)
                .expect("align")
        })
    });
    g.bench_function("scenario_run_both", |b| {
        b.iter_batched(
            || (),
            |_| s.run(black_box(1)).expect("run"),
            BatchSize::SmallInput,
        )
    });
    g.finish();
}

criterion_group!(
    benches,
    cov15,
    cov6,
    blocks,
    peer_adskalman,
    aligner_per_sample,
    end_to_end
);
criterion_main!(benches);
