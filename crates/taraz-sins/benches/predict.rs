//! One 15-state prediction through the framework — `Ekf::predict_step` with `Sins15`'s
//! block-kernel covariance hook and a cached step — beside `adskalman` 0.18's dense
//! `TransitionModelLinearNoControl::predict` on the same `(Φ, Q_d)`, prior and mean.
//! Also the 6-state hook (`propagate_covariance_6`) against the default dense hook, the
//! measurement behind keeping `Sins6`'s override.
//!
//! ```text
//! cargo bench -p taraz-sins --bench predict -- --warm-up-time 1 --measurement-time 3
//! ```
//!
//! Fixture: the paper's site and attitude at rest, tactical white noise, 1 s step (the
//! aligners' covariance step), a fully populated SPD prior.

use std::hint::black_box;

use adskalman::{StateAndCovariance, TransitionModelLinearNoControl};
use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::{Const, SMatrix, SVector, Vector3};
use taraz_earth::{Earth, Geodetic};
use taraz_filter::{dense_covariance, DiscreteModel, Ekf, Gaussian, ProcessJacobian};
use taraz_sins::error_model::sparse::Transition15;
use taraz_sins::error_model::{ImuNoise, OperatingPoint, Sins15, Sins6};
use taraz_sins::{stationary_sensor_outputs, Attitude};

type M15 = SMatrix<f64, 15, 15>;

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

fn spd<const N: usize>(scale: &SVector<f64, N>) -> SMatrix<f64, N, N> {
    let l = SMatrix::<f64, N, N>::from_fn(|i, j| {
        if j <= i {
            ((i * 7 + j * 3) as f64).sin() + if i == j { 2.0 } else { 0.0 }
        } else {
            0.0
        }
    });
    let d = SMatrix::<f64, N, N>::from_diagonal(scale);
    d * l * l.transpose() * d
}

fn point() -> (Earth, OperatingPoint, ImuNoise) {
    let earth = Earth::default();
    let pos = Geodetic::from_degrees(34.35, 58.68, 1000.0);
    let att = Attitude::from_euler_degrees(1.0, -2.0, 30.0);
    let (f_b, _) = stationary_sensor_outputs(&earth, &pos, &att);
    let arw = 0.05_f64.to_radians() / 60.0;
    let vrw = 0.05 / 60.0;
    let noise = ImuNoise::isotropic(vrw, arw, 1e-6, 1e-8).expect("valid noise");
    let op = OperatingPoint {
        pos,
        v_n: Vector3::zeros(),
        c_b_n: att.c_b_n(),
        f_b,
    };
    (earth, op, noise)
}

fn bench(c: &mut Criterion) {
    let (earth, op, noise) = point();
    let m15 = Sins15::new(earth, noise, op);
    let u0 = SVector::<f64, 0>::zeros();
    let scale = SVector::<f64, 15>::from_column_slice(&[
        1.9e-8, 1.6e-8, 0.1, 0.01, 0.01, 0.01, 1e-3, 1e-3, 1e-3, 0.0196, 0.0196, 0.0196, 4.8e-5,
        4.8e-5, 4.8e-5,
    ]);
    let mean = SVector::<f64, 15>::from_fn(|i, _| scale[i] * 1e-2 * (i as f64 - 7.0));
    let prior = Gaussian::new(mean, spd(&scale)).expect("prior");
    let step: DiscreteModel<15> = m15.discrete(&mean, &u0, 1.0).expect("step");
    if let Err(e) = Transition15::from_dense(&step.phi) {
        panic!("Sins15::discrete must give exact [0 I] bias rows (block kernel path): {e}");
    }
    let ads = AdsTransition {
        f: step.phi,
        ft: step.phi.transpose(),
        q: step.qd,
    };
    let ads_prior = StateAndCovariance::new(mean, prior.cov);
    let ekf = Ekf::default();
    // same numbers (to rounding) before timing
    let ours = ekf
        .predict_step(&prior, &m15, &u0, 1.0, &step)
        .expect("predict");
    let theirs = ads.predict(&ads_prior);
    let dp = (theirs.covariance() - ours.cov).abs().max() / ours.cov.abs().max();
    let dx = (theirs.state() - ours.mean).abs().max() / ours.mean.abs().max();
    eprintln!("predict15 check: max rel diff P {dp:.1e}, x {dx:.1e}");
    assert!(dp < 1e-12 && dx < 1e-12, "peers disagree: {dp:e} {dx:e}");

    let mut g = c.benchmark_group("predict15");
    g.bench_function("taraz_predict_step_block_hook", |b| {
        b.iter(|| {
            ekf.predict_step(black_box(&prior), &m15, &u0, 1.0, black_box(&step))
                .expect("predict")
        })
    });
    g.bench_function("sins15_hook_covariance_only", |b| {
        b.iter(|| m15.propagate_covariance(black_box(&prior.cov), black_box(&step)))
    });
    let t15 = Transition15::from_dense(&step.phi).expect("structured");
    g.bench_function("kernel_only", |b| {
        b.iter(|| {
            taraz_sins::error_model::sparse::propagate_covariance_15(
                black_box(&prior.cov),
                black_box(&t15),
                black_box(&step.qd),
            )
        })
    });
    g.bench_function("adskalman_predict_dense", |b| {
        b.iter(|| ads.predict(black_box(&ads_prior)))
    });
    g.finish();

    let m6 = Sins6::new(earth, noise, op);
    let u6 = SVector::<f64, 6>::zeros();
    let s6 = SVector::<f64, 6>::from_column_slice(&[0.01, 0.01, 0.01, 1e-3, 1e-3, 1e-3]);
    let p6 = spd(&s6);
    let step6 = m6.discrete(&SVector::zeros(), &u6, 1.0).expect("step6");
    let mut g = c.benchmark_group("cov6");
    g.bench_function("sins6_hook_propagate_covariance_6", |b| {
        b.iter(|| m6.propagate_covariance(black_box(&p6), black_box(&step6)))
    });
    g.bench_function("default_dense_covariance", |b| {
        b.iter(|| dense_covariance(black_box(&p6), black_box(&step6)))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
