//! Numerical robustness in single precision: an ill-conditioned 18-state problem run for
//! many steps in `f32`. The conventional covariance filter (short-form update, no
//! symmetrisation) loses symmetry and positive definiteness; the square-root and UD
//! forms keep `P` positive definite by construction and agree with the `f64`
//! Joseph-form filter to `f32` rounding.

use nalgebra::{Cholesky, SMatrix, SVector};
use taraz_filter::{
    predict_discrete, update_with_innovation, Gaussian, SqrtGaussian, UdGaussian, UpdateOptions,
};

const N: usize = 18;
const M: usize = 9;

/// Nine position/velocity pairs (dt = 1 s) with weak cross-coupling; velocity random
/// walks from 1 down to 1e-8 (m/s)²/step, positions measured with σ from 1 m down to
/// 1e-3 m; prior σ = 100 m, 100 m/s. The spread of scales makes `P` ill-conditioned
/// (κ ≈ 1e10) and the near-perfect measurements make `(I − KH)` nearly singular.
struct Problem {
    phi: SMatrix<f64, N, N>,
    sqrt_q: SMatrix<f64, N, N>,
    h: SMatrix<f64, M, N>,
    r: SMatrix<f64, M, M>,
}

fn problem() -> Problem {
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
    Problem { phi, sqrt_q, h, r }
}

fn f32m<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> SMatrix<f32, R, C> {
    m.map(|v| v as f32)
}

/// The conventional filter in f32: `P⁻ = Φ P Φᵀ + Q`, `K = P Hᵀ S⁻¹`, `P⁺ = (I − K H) P`.
/// Returns `None` once `S` cannot be factorised.
fn conventional_step(
    x: &SVector<f32, N>,
    p: &SMatrix<f32, N, N>,
    pr: &Problem,
    z: &SVector<f32, M>,
) -> Option<(SVector<f32, N>, SMatrix<f32, N, N>)> {
    let phi = f32m(&pr.phi);
    let q = f32m(&(pr.sqrt_q * pr.sqrt_q.transpose()));
    let h = f32m(&pr.h);
    let x = phi * x;
    let p = phi * p * phi.transpose() + q;
    let s = h * p * h.transpose() + f32m(&pr.r);
    let k = p * h.transpose() * s.try_inverse()?;
    let x = x + k * (z - h * x);
    let p = (SMatrix::<f32, N, N>::identity() - k * h) * p;
    Some((x, p))
}

fn deterministic_noise(k: usize, i: usize) -> f64 {
    // A fixed pseudo-random sequence in [-1, 1] (no RNG needed for this check).
    let v = ((k * 7919 + i * 104729) % 10007) as f64 / 10007.0;
    2.0 * v - 1.0
}

#[test]
fn factored_forms_survive_f32_where_conventional_fails() {
    // 10⁵ steps take ~10 s in the test profile; `cargo run --release --example
    // f32_robustness` runs 10⁶ (docs/filter.md).
    const STEPS: usize = 30_000;
    // The first updates from the σ = 100 prior with σ_v = 1e-3 cancel (σ⁻/σ⁺ = 1e5)
    // and are f32-limited in any form; agreement is checked after the transient.
    const BURN_IN: usize = 200;
    let pr = problem();
    let p0 = SMatrix::<f64, N, N>::identity() * 1e4;
    let x0 = SVector::<f64, N>::zeros();
    let qd = pr.sqrt_q * pr.sqrt_q.transpose();
    let (uq, dq) = (SMatrix::<f32, N, N>::identity(), f32m(&qd).diagonal());
    let opts = UpdateOptions::default();

    let mut reference = Gaussian::new(x0, p0).expect("prior");
    let mut sq = SqrtGaussian::<N, f32>::new(x0.map(|v| v as f32), f32m(&p0)).expect("sr");
    let mut ud = UdGaussian::<N, f32>::new(x0.map(|v| v as f32), f32m(&p0)).expect("ud");
    let mut conv = Some((x0.map(|v| v as f32), f32m(&p0)));
    let mut conv_lost_at = None;
    let (phi32, sqrt_q32, h32, r32) = (f32m(&pr.phi), f32m(&pr.sqrt_q), f32m(&pr.h), f32m(&pr.r));
    let mut worst_sigma: f64 = 0.0;
    let mut worst_corr: f64 = 0.0;
    for k in 0..STEPS {
        let z64 = SVector::<f64, M>::from_fn(|i, _| {
            (k as f64 * 0.01).sin() * 10.0 + deterministic_noise(k, i) * pr.r[(i, i)].sqrt()
        });
        let z = z64.map(|v| v as f32);
        reference = predict_discrete(&reference, &pr.phi, &qd, None).expect("ref predict");
        let nu = z64 - pr.h * reference.mean;
        reference = update_with_innovation(&reference, &nu, &pr.h, &pr.r, &opts)
            .expect("ref update")
            .state;

        sq = sq
            .predict_factored(&phi32, &sqrt_q32, None)
            .expect("sr predict");
        sq = sq
            .update(&(z - h32 * sq.mean), &h32, &r32, None)
            .expect("sr update")
            .0;
        ud = ud
            .predict_factored(&phi32, &uq, &dq, None)
            .expect("ud predict");
        ud = ud
            .update(&(z - h32 * ud.mean), &h32, &r32, None)
            .expect("ud update")
            .0;

        // Positive definite by construction, checked every step.
        assert!(
            (0..N).all(|i| sq.sqrt[(i, i)] > 0.0),
            "S lost rank at step {k}"
        );
        assert!(
            ud.d.iter().all(|d| *d > 0.0),
            "D lost positivity at step {k}"
        );

        if conv_lost_at.is_none() {
            conv = conv.and_then(|(x, p)| conventional_step(&x, &p, &pr, &z));
            conv_lost_at = match conv.as_ref() {
                None => Some((k, "S singular")),
                Some((_, p)) if Cholesky::new((p + p.transpose()) * 0.5).is_none() => {
                    Some((k, "symmetric part not positive definite"))
                }
                Some((_, p)) if (p - p.transpose()).amax() > 1e-3 * p.amax() => {
                    Some((k, "asymmetry above 1e-3"))
                }
                Some(_) => None,
            };
        }

        if k >= BURN_IN && (k % 97 == 0 || k + 1 == STEPS) {
            let pref = reference.cov;
            let sd_ref = pref.diagonal().map(f64::sqrt);
            for p in [sq.cov(), ud.cov()] {
                let p = p.map(|v| v as f64);
                let sd = p.diagonal().map(f64::sqrt);
                for i in 0..N {
                    worst_sigma = worst_sigma.max((sd[i] / sd_ref[i] - 1.0).abs());
                    for j in 0..N {
                        let c = p[(i, j)] / (sd[i] * sd[j]);
                        let cr = pref[(i, j)] / (sd_ref[i] * sd_ref[j]);
                        worst_corr = worst_corr.max((c - cr).abs());
                    }
                }
            }
        }
    }
    println!(
        "conventional f32 lost symmetry/PD at step {conv_lost_at:?}; factored forms vs f64: \
         max |σ/σ_ref − 1| = {worst_sigma:.2e}, max |Δcorr| = {worst_corr:.2e}"
    );
    assert!(
        conv_lost_at.is_some(),
        "the conventional f32 filter should break"
    );
    // f32 rounding: ε₃₂ = 6e-8. An update that shrinks σ by the factor σ⁻/σ⁺ loses
    // that factor in relative accuracy of σ⁺ (the cancellation the factored forms avoid
    // in sign but not in magnitude); the steady-state worst is σ⁻/σ⁺ = 100 (state 4,
    // σ_v = 1e-3), times O(N) = 10 operations: 10 · 100 · ε₃₂ = 6e-5 < 1e-4. Errors are
    // forgotten at the filter's contraction rate, not accumulated (observed ≤ 7e-6).
    assert!(worst_sigma < 1e-4, "σ disagreement {worst_sigma}");
    assert!(worst_corr < 1e-4, "correlation disagreement {worst_corr}");
}
