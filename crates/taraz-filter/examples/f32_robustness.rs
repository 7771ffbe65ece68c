//! The f32 robustness run of `tests/f32_robustness.rs` over 10⁶ steps (docs/filter.md):
//! square-root and UD forms in `f32` against the `f64` Joseph filter.
//!
//! Run: `cargo run --release -p taraz-filter --example f32_robustness [steps]`.

use nalgebra::{SMatrix, SVector};
use taraz_filter::{
    predict_discrete, update_with_innovation, Gaussian, Result, SqrtGaussian, UdGaussian,
    UpdateOptions,
};

const N: usize = 18;
const M: usize = 9;

fn main() -> Result<()> {
    let steps: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(1_000_000);
    let mut phi = SMatrix::<f64, N, N>::identity();
    let mut sqrt_q = SMatrix::<f64, N, N>::zeros();
    let mut h = SMatrix::<f64, M, N>::zeros();
    let mut r = SMatrix::<f64, M, M>::zeros();
    for i in 0..M {
        phi[(2 * i, 2 * i + 1)] = 1.0;
        phi[(2 * i + 1, 2 * ((i + 1) % M))] = 1e-3;
        sqrt_q[(2 * i + 1, 2 * i + 1)] = 10f64.powf(-(i as f64) / 2.0);
        h[(i, 2 * i)] = 1.0;
        r[(i, i)] = 10f64.powf(-6.0 * ((i * 4) % M) as f64 / (M - 1) as f64);
    }
    let qd = sqrt_q * sqrt_q.transpose();
    let p0 = SMatrix::<f64, N, N>::identity() * 1e4;
    let f = |m: &SMatrix<f64, N, N>| m.map(|v| v as f32);
    let (phi32, lq32, h32, r32) = (
        f(&phi),
        f(&sqrt_q),
        h.map(|v| v as f32),
        r.map(|v| v as f32),
    );
    let (uq32, dq32) = (SMatrix::<f32, N, N>::identity(), f(&qd).diagonal());
    let opts = UpdateOptions::default();
    let mut reference = Gaussian::new(SVector::zeros(), p0)?;
    let mut sq = SqrtGaussian::<N, f32>::new(SVector::zeros(), f(&p0))?;
    let mut ud = UdGaussian::<N, f32>::new(SVector::zeros(), f(&p0))?;
    let (mut worst_sigma, mut min_pivot) = (0.0f64, f64::INFINITY);
    for k in 0..steps {
        let z64 = SVector::<f64, M>::from_fn(|i, _| {
            let v = ((k * 7919 + i * 104_729) % 10_007) as f64 / 10_007.0;
            (k as f64 * 0.01).sin() * 10.0 + (2.0 * v - 1.0) * r[(i, i)].sqrt()
        });
        let z = z64.map(|v| v as f32);
        reference = predict_discrete(&reference, &phi, &qd, None)?;
        let nu = z64 - h * reference.mean;
        reference = update_with_innovation(&reference, &nu, &h, &r, &opts)?.state;
        sq = sq.predict_factored(&phi32, &lq32, None)?;
        sq = sq.update(&(z - h32 * sq.mean), &h32, &r32, None)?.0;
        ud = ud.predict_factored(&phi32, &uq32, &dq32, None)?;
        ud = ud.update(&(z - h32 * ud.mean), &h32, &r32, None)?.0;
        let pivot = (0..N)
            .map(|i| f64::from(sq.sqrt[(i, i)]))
            .chain(ud.d.iter().map(|d| f64::from(*d).sqrt()))
            .fold(f64::INFINITY, f64::min);
        min_pivot = min_pivot.min(pivot);
        if k >= 200 && k % 997 == 0 {
            let sd_ref = reference.cov.diagonal().map(f64::sqrt);
            for p in [sq.cov(), ud.cov()] {
                for i in 0..N {
                    let sd = f64::from(p[(i, i)]).sqrt();
                    worst_sigma = worst_sigma.max((sd / sd_ref[i] - 1.0).abs());
                }
            }
        }
    }
    println!(
        "{steps} steps: f32 square-root/UD vs f64 Joseph max |σ/σ_ref − 1| = {worst_sigma:.2e}; \
         smallest diag(S) / √d = {min_pivot:.3e} (> 0: positive definite throughout)"
    );
    Ok(())
}
