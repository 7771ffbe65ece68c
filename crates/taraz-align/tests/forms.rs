//! The fine aligners run with any covariance representation (`AlignConfig::form`): the
//! square-root and UD forms give the Joseph EKF's estimates and σ on the paper's scenario.

use nalgebra::{DMatrix, SMatrix, Vector3};
use taraz_align::{
    start_attitude, AlignConfig, AlignResult, Aligner, CovarianceForm, Method, ProposedAligner,
    TraditionalAligner,
};
use taraz_filter::CovarianceStore;
use taraz_scenario::{Scenario, ScenarioMode};

/// Condition number of the correlation matrix of `p` over the states with non-zero
/// variance (the equilibrated problem the factored forms work on).
fn correlation_condition<const N: usize>(p: &SMatrix<f64, N, N>) -> f64 {
    let keep: Vec<usize> = (0..N).filter(|&i| p[(i, i)] > 0.0).collect();
    let c = DMatrix::from_fn(keep.len(), keep.len(), |i, j| {
        let (a, b) = (keep[i], keep[j]);
        p[(a, b)] / (p[(a, a)] * p[(b, b)]).sqrt()
    });
    let ev = c.symmetric_eigenvalues();
    ev.max() / ev.min()
}

/// One run: the result and the largest condition number of the (equilibrated) error
/// covariance over the run, sampled once per update interval.
fn run(s: &Scenario, cfg: &AlignConfig, method: Method) -> (AlignResult, f64) {
    let start = start_attitude(s.stream(7).unwrap(), cfg, method).unwrap();
    match method {
        Method::Traditional => {
            let mut a = TraditionalAligner::from_start(cfg, &start).unwrap();
            let mut k: f64 = 0.0;
            for (i, x) in s.stream(7).unwrap().enumerate() {
                a.push(&x).unwrap();
                if i % 100 == 0 {
                    k = k.max(correlation_condition(&a.state().error.cov()));
                }
            }
            (a.finish().unwrap(), k)
        }
        _ => {
            let mut a = ProposedAligner::from_start(cfg, &start).unwrap();
            let mut k: f64 = 0.0;
            for (i, x) in s.stream(7).unwrap().enumerate() {
                a.push(&x).unwrap();
                if i % 100 == 0 {
                    k = k.max(correlation_condition(&a.state().error.cov()));
                }
            }
            (a.finish().unwrap(), k)
        }
    }
}

fn scenario(known: bool) -> Scenario {
    let mut s = Scenario::paper();
    s.duration = 120.0;
    if !known {
        s.mode = ScenarioMode::UnknownAttitude;
    }
    s
}

/// The traditional (18-state) and proposed (9-state) aligners on the paper's scenario
/// (120 s, both modes) with the square-root and UD forms reproduce the Joseph run.
///
/// Tolerance from the conditioning: each update perturbs the result by the rounding of
/// its N-term inner products, γ_N = N u (u = ε/2), relative in the equilibrated problem
/// the factored forms solve, amplified by its condition number κ (the largest over the
/// run of the error covariance's correlation matrix) and accumulated over the K updates:
/// tol = K N u κ, capped at the target 1e-9 (κ ≈ 4e4 with the attitude known,
/// 2e4 for the traditional aligner without, 1.5 for the proposed one without:
/// tol = 1e-9, 1e-9, 1.8e-13). Estimates are compared relative to the larger of their
/// magnitude and σ (an unobservable bias sits near zero with a large σ), the attitude as
/// the angle between the two C_b^n relative to its smallest σ plus the rounding of a
/// rotation matrix (128 u rad); σ and the mean NIS relative to themselves.
#[test]
fn square_root_and_ud_forms_give_the_joseph_estimates() {
    let u = f64::EPSILON / 2.0; // unit roundoff
    for known in [true, false] {
        let s = scenario(known);
        let joseph_cfg = s.config(7);
        for method in [Method::Traditional, Method::Proposed] {
            let (a, kappa) = run(&s, &joseph_cfg, method);
            let n = if method == Method::Traditional {
                18.0
            } else {
                9.0
            };
            let tol = (a.diagnostics.updates as f64 * n * u * kappa).min(1e-9);
            for form in [CovarianceForm::SquareRoot, CovarianceForm::Ud] {
                let mut cfg = joseph_cfg.clone();
                cfg.form = form;
                let (b, _) = run(&s, &cfg, method);
                let what = format!("known {known}, {method:?}, {form:?} (tol {tol:.1e})");
                let (sa, sb) = (a.bias_sigma(), b.bias_sigma());
                let (xa, xb) = (
                    [a.accel_bias.as_slice(), a.gyro_bias.as_slice()].concat(),
                    [b.accel_bias.as_slice(), b.gyro_bias.as_slice()].concat(),
                );
                let mut worst = (0.0f64, 0.0f64);
                for i in 0..6 {
                    let e = (xa[i] - xb[i]).abs() / xa[i].abs().max(sa[i]);
                    let d = (sa[i] - sb[i]).abs() / sa[i];
                    worst = (worst.0.max(e), worst.1.max(d));
                    assert!(
                        e <= tol,
                        "{what}: bias {i} {} vs {} (σ {})",
                        xa[i],
                        xb[i],
                        sa[i]
                    );
                    assert!(d <= tol, "{what}: σ of bias {i} {} vs {}", sa[i], sb[i]);
                }
                let dc = a.attitude.c_b_n().transpose() * b.attitude.c_b_n();
                let angle = Vector3::new(dc[(2, 1)], dc[(0, 2)], dc[(1, 0)]).norm();
                let (ta, tb) = (a.attitude.sigma(), b.attitude.sigma());
                assert!(
                    angle <= tol * ta.min() + 128.0 * u,
                    "{what}: attitudes differ by {angle:e} rad (σ {ta:?})"
                );
                for i in 0..3 {
                    let d = (ta[i] - tb[i]).abs() / ta[i];
                    worst.1 = worst.1.max(d);
                    assert!(d <= tol, "{what}: attitude σ {i} {} vs {}", ta[i], tb[i]);
                }
                let (na, nb) = (a.diagnostics.nis_mean, b.diagnostics.nis_mean);
                assert!((na - nb).abs() <= tol * na, "{what}: NIS {na} vs {nb}");
                println!(
                    "{what}: κ {kappa:.1e}, estimates {:.1e}, σ {:.1e}, attitude {angle:.1e} rad",
                    worst.0, worst.1
                );
            }
        }
    }
}

/// The default form is the Joseph form (the default path's output is unchanged).
#[test]
fn default_form_is_joseph() {
    assert_eq!(scenario(true).config(1).form, CovarianceForm::Joseph);
}
