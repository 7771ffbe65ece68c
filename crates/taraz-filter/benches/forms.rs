//! One 15-state predict + update step (3 measurements) in every covariance form, beside
//! the Joseph-form EKF and adskalman 0.18. Ratios: docs/filter.md, "Filter forms".
//!
//! Run: `cargo bench -p taraz-filter --bench forms -- --warm-up-time 1 --measurement-time 3`.
#![allow(non_snake_case)] // adskalman's trait methods are named F, Q, H, R.

use std::hint::black_box;

use adskalman::{
    CovarianceUpdateMethod, KalmanFilterNoControl, ObservationModel, StateAndCovariance,
    TransitionModelLinearNoControl,
};
use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::{Cholesky, SMatrix, SVector, U15, U3};
use taraz_filter::{
    predict_discrete, update_with_innovation, CovarianceForm, DiscreteModel, ErrorStateWith,
    FormState, Gaussian, Information, Inject, LinearDiscrete, LinearMeasurement, SigmaPoints,
    SqrtGaussian, SqrtUkf, UdGaussian, Ukf, UpdateOptions,
};

const N: usize = 15;
const M: usize = 3;

fn det_matrix<const R: usize, const C: usize>(seed: u64) -> SMatrix<f64, R, C> {
    let mut s = seed;
    SMatrix::from_fn(|_, _| {
        s = s
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    })
}

fn spd<const K: usize>(seed: u64) -> SMatrix<f64, K, K> {
    let a = det_matrix::<K, K>(seed);
    a * a.transpose() + SMatrix::identity()
}

struct Motion {
    f: SMatrix<f64, N, N>,
    ft: SMatrix<f64, N, N>,
    q: SMatrix<f64, N, N>,
}
impl TransitionModelLinearNoControl<f64, U15> for Motion {
    fn F(&self) -> &SMatrix<f64, N, N> {
        &self.f
    }
    fn FT(&self) -> &SMatrix<f64, N, N> {
        &self.ft
    }
    fn Q(&self) -> &SMatrix<f64, N, N> {
        &self.q
    }
}
struct Obs {
    h: SMatrix<f64, M, N>,
    ht: SMatrix<f64, N, M>,
    r: SMatrix<f64, M, M>,
}
impl ObservationModel<f64, U15, U3> for Obs {
    fn H(&self) -> &SMatrix<f64, M, N> {
        &self.h
    }
    fn HT(&self) -> &SMatrix<f64, N, M> {
        &self.ht
    }
    fn R(&self) -> &SMatrix<f64, M, M> {
        &self.r
    }
}

#[derive(Clone)]
struct Zero;
impl Inject<N> for Zero {
    fn inject(&mut self, _d: &SVector<f64, N>) {}
}

fn forms(c: &mut Criterion) {
    let x0 = det_matrix::<N, 1>(1);
    let p0 = spd::<N>(2);
    let phi = SMatrix::<f64, N, N>::identity() + det_matrix::<N, N>(3) * 0.01;
    let qd = spd::<N>(4) * 1e-4;
    let h = det_matrix::<M, N>(5);
    let r = spd::<M>(6) * 0.1;
    let z = det_matrix::<M, 1>(7);
    let opts = UpdateOptions::default();
    let g = Gaussian::new(x0, p0).expect("state");
    let lq = Cholesky::new(qd).expect("Q_d PD").l();
    let lr = Cholesky::new(r).expect("R PD").l();

    let mut grp = c.benchmark_group("forms 15-state predict+update");
    grp.bench_function("Joseph EKF", |b| {
        b.iter(|| {
            let p = predict_discrete(black_box(&g), &phi, &qd, None).expect("p");
            update_with_innovation(&p, &(z - h * p.mean), &h, &r, &opts).expect("u")
        })
    });
    let motion = Motion {
        f: phi,
        ft: phi.transpose(),
        q: qd,
    };
    let obs = Obs {
        h,
        ht: h.transpose(),
        r,
    };
    let ads = KalmanFilterNoControl::new(&motion, &obs);
    let ads_state = StateAndCovariance::new(x0, p0);
    grp.bench_function("adskalman 0.18 (Joseph)", |b| {
        b.iter(|| {
            ads.step_with_options(
                black_box(&ads_state),
                &z,
                CovarianceUpdateMethod::JosephForm,
            )
            .expect("step")
        })
    });
    let sq = SqrtGaussian::new(x0, p0).expect("sq");
    grp.bench_function("square root (cached L_Q, L_R)", |b| {
        b.iter(|| {
            let p = black_box(&sq).predict_factored(&phi, &lq, None).expect("p");
            p.update_factored(&(z - h * p.mean), &h, &lr, None)
                .expect("u")
        })
    });
    let ud = UdGaussian::new(x0, p0).expect("ud");
    let (uq, dq) = taraz_filter::ud_factor(&qd).expect("Q_d factor");
    grp.bench_function("UD (cached U_q D_q)", |b| {
        b.iter(|| {
            let p = black_box(&ud)
                .predict_factored(&phi, &uq, &dq, None)
                .expect("p");
            p.update(&(z - h * p.mean), &h, &r, None).expect("u")
        })
    });
    let info = Information::from_gaussian(&g).expect("info");
    grp.bench_function("information", |b| {
        b.iter(|| {
            let p = black_box(&info).predict(&phi, &qd, None).expect("p");
            p.update(&z, &h, &r, None).expect("u")
        })
    });
    let process = LinearDiscrete::new(phi, qd);
    let sensor = LinearMeasurement { h, r };
    let u0 = SVector::<f64, 0>::zeros();
    for (name, rule) in [
        ("UKF", SigmaPoints::default()),
        ("CKF", SigmaPoints::Cubature),
    ] {
        let f = Ukf::new(rule);
        grp.bench_function(name, |b| {
            b.iter(|| {
                let p = f
                    .predict(black_box(&g), &process, &u0, 1.0, &qd)
                    .expect("p");
                f.update(&p, &sensor, &z).expect("u")
            })
        });
    }
    let f = SqrtUkf::new(SigmaPoints::default());
    grp.bench_function("SR-UKF", |b| {
        b.iter(|| {
            let p = f
                .predict(black_box(&sq), &process, &u0, 1.0, &qd)
                .expect("p");
            f.update(&p, &sensor, &z).expect("u")
        })
    });
    let step = DiscreteModel { phi, qd };
    for form in [
        CovarianceForm::Joseph,
        CovarianceForm::SquareRoot,
        CovarianceForm::Ud,
    ] {
        let es = ErrorStateWith::<Zero, N, FormState<N>> {
            nominal: Zero,
            error: FormState::with_form(form, x0, p0).expect("form"),
        };
        grp.bench_function(format!("ErrorStateWith<FormState> {form:?}"), |b| {
            b.iter(|| {
                let p = black_box(&es).predict(Zero, &step).expect("p");
                p.update(&z, &h, &r, &opts).expect("u")
            })
        });
    }
    let sq32 =
        SqrtGaussian::<N, f32>::new(x0.map(|v| v as f32), p0.map(|v| v as f32)).expect("sq32");
    let (phi32, lq32, lr32, h32, z32) = (
        phi.map(|v| v as f32),
        lq.map(|v| v as f32),
        lr.map(|v| v as f32),
        h.map(|v| v as f32),
        z.map(|v| v as f32),
    );
    grp.bench_function("square root f32", |b| {
        b.iter(|| {
            let p = black_box(&sq32)
                .predict_factored(&phi32, &lq32, None)
                .expect("p");
            p.update_factored(&(z32 - h32 * p.mean), &h32, &lr32, None)
                .expect("u")
        })
    });
    let ud32 = UdGaussian::<N, f32>::new(x0.map(|v| v as f32), p0.map(|v| v as f32)).expect("ud32");
    let (uq32, dq32, r32) = (
        uq.map(|v| v as f32),
        dq.map(|v| v as f32),
        r.map(|v| v as f32),
    );
    grp.bench_function("UD f32", |b| {
        b.iter(|| {
            let p = black_box(&ud32)
                .predict_factored(&phi32, &uq32, &dq32, None)
                .expect("p");
            p.update(&(z32 - h32 * p.mean), &h32, &r32, None)
                .expect("u")
        })
    });
    grp.finish();
}

criterion_group!(benches, forms);
criterion_main!(benches);
