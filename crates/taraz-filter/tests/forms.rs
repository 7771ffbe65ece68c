//! The alternative filter forms against the Joseph-form KF, the UKF on linear and
//! nonlinear models, and the f32 robustness of the factored forms.
//!
//! Tolerances: a backward-stable update/propagation has a relative forward error in `P`
//! of order `N ε κ` (κ the condition number of the problem; `κ(P)·κ(Φ)` here, the
//! factor of `κ(Φ)` for `Φ`; for the information form `κ(Φ)² κ(I + M Q_d) κ(P)`, as
//! it applies `Φ⁻¹` on both sides, solves with `I + M Q_d` and goes through `P ↔ P⁻¹`,
//! which squares the effect of κ(P)), with `N` floored at 8 because a
//! step performs a fixed number of products, factorisations and solves whatever `N`.
//! Both the form under test and the Joseph reference carry such an error, over four
//! steps; the bound is `C_TOL · max(N, 8) ε κ` with `C_TOL = 100` (the largest ratio
//! seen over the cases is printed with `--nocapture`, see docs/filter.md).

use nalgebra::{DMatrix, SMatrix, SVector};
use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use taraz_filter::{
    nees_band, predict_discrete, update_with_innovation, CovarianceForm, Ekf, ErrorMeasurement,
    ErrorState, ErrorStateWith, FilterError, FormState, Gate, Gaussian, Information, Inject,
    LinearDiscrete, LinearMeasurement, MeasurementJacobian, MeasurementModel,
    SigmaErrorMeasurement, SigmaPoints, SqrtGaussian, SqrtUkf, UdGaussian, Ukf, UpdateOptions,
};

const C_TOL: f64 = 100.0;

fn gauss_mat<const R: usize, const C: usize>(rng: &mut ChaCha8Rng) -> SMatrix<f64, R, C> {
    SMatrix::from_fn(|_, _| rng.sample(StandardNormal))
}

/// Random SPD matrix `V diag(λ) Vᵀ` with `λ` log-spaced over `[scale/κ, scale]`.
fn spd<const N: usize>(rng: &mut ChaCha8Rng, kappa: f64, scale: f64) -> SMatrix<f64, N, N> {
    let a: SMatrix<f64, N, N> = gauss_mat(rng);
    let q = DMatrix::from_column_slice(N, N, a.as_slice()).qr().q();
    let v = SMatrix::<f64, N, N>::from_fn(|i, j| q[(i, j)]);
    let lam = SVector::<f64, N>::from_fn(|i, _| {
        let t = if N > 1 {
            i as f64 / (N - 1) as f64
        } else {
            0.0
        };
        scale * kappa.powf(-t)
    });
    let p = v * SMatrix::from_diagonal(&lam) * v.transpose();
    (p + p.transpose()) * 0.5
}

fn cond<const N: usize>(p: &SMatrix<f64, N, N>) -> f64 {
    let sv = DMatrix::from_column_slice(N, N, p.as_slice()).singular_values();
    sv.max() / sv.min()
}

fn rel<const N: usize>(a: &SMatrix<f64, N, N>, b: &SMatrix<f64, N, N>) -> f64 {
    (a - b).norm() / b.norm()
}

/// Runs `steps` predict+update cycles of every form on one random linear-Gaussian
/// problem and returns the largest error ratio `err / (N ε κ)` seen.
fn run_agreement<const N: usize, const M: usize>(seed: u64, log_kappa: f64) -> f64 {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let kappa = 10f64.powf(log_kappa);
    let p0 = spd::<N>(&mut rng, kappa, 1.0);
    let qd = spd::<N>(&mut rng, kappa, 1e-2);
    let r = spd::<M>(&mut rng, kappa, 0.1);
    let g: SMatrix<f64, N, N> = gauss_mat(&mut rng);
    let phi = SMatrix::<f64, N, N>::identity() + g * (0.2 / (N as f64).sqrt());
    let h: SMatrix<f64, M, N> = gauss_mat(&mut rng);
    let x0: SVector<f64, N> = gauss_mat(&mut rng);
    let process = LinearDiscrete::new(phi, qd);
    let sensor = LinearMeasurement { h, r };
    let opts = UpdateOptions::default();

    let mut joseph = Gaussian::new(x0, p0).expect("valid prior");
    let mut sq = SqrtGaussian::new(x0, p0).expect("sqrt prior");
    let mut ud = UdGaussian::new(x0, p0).expect("ud prior");
    let mut info = Information::from_moments(&x0, &p0).expect("info prior");
    let rules = [
        SigmaPoints::default(),
        SigmaPoints::Cubature,
        SigmaPoints::Unscented {
            alpha: 0.5,
            beta: 2.0,
            kappa: 0.0,
        },
    ];
    let mut ukf = [joseph; 3];
    let mut srukf = [sq; 3];
    let mut es: Vec<ErrorStateWith<Zero, N, FormState<N>>> = [
        CovarianceForm::Joseph,
        CovarianceForm::SquareRoot,
        CovarianceForm::Ud,
    ]
    .iter()
    .map(|f| ErrorStateWith {
        nominal: Zero,
        error: FormState::with_form(*f, x0, p0).expect("form"),
    })
    .collect();
    let u0 = SVector::<f64, 0>::zeros();
    let kappa_phi = cond(&phi);
    let eps = f64::EPSILON * N.max(8) as f64 * kappa_phi;
    let mut worst: f64 = 0.0;
    for _ in 0..4 {
        let z: SVector<f64, M> = h * x0 + gauss_mat::<M, 1>(&mut rng);
        // Reference: Joseph-form KF.
        joseph = predict_discrete(&joseph, &phi, &qd, None).expect("predict");
        let ref_prior = joseph;
        let upd =
            update_with_innovation(&joseph, &(z - h * joseph.mean), &h, &r, &opts).expect("update");
        joseph = upd.state;
        let k = cond(&ref_prior.cov)
            .max(cond(&joseph.cov))
            .max(cond(&upd.report.s));
        let tol = eps * k;
        let scale_x = joseph.mean.norm() + joseph.cov.norm().sqrt();
        // The information form's time update applies Φ⁻¹ on both sides (M = Φ⁻ᵀ Y Φ⁻¹,
        // a second factor κ(Φ)) and solves with A = I + M Q_d (a factor κ(A)).
        let phi_inv = phi.try_inverse().expect("Φ = I + small is invertible");
        let m = phi_inv.transpose() * info.matrix * phi_inv;
        let kappa_a = cond(&(SMatrix::<f64, N, N>::identity() + m * qd));
        // ... and it goes through P ↔ P⁻¹ (a relative error ε κ(P) in Y becomes
        // ε κ(P)² in P): one more factor κ(P).
        let kappa_p = cond(&joseph.cov);
        let mut check = |name: &str, mean: SVector<f64, N>, cov: SMatrix<f64, N, N>| {
            let tol = if name == "information" {
                tol * kappa_a * kappa_phi * kappa_p
            } else {
                tol
            };
            let ep = rel(&cov, &joseph.cov) / tol;
            let em = (mean - joseph.mean).norm() / scale_x / tol;
            assert!(
                ep <= C_TOL && em <= C_TOL,
                "{name} N={N}: P ratio {ep:.3e}, mean ratio {em:.3e} (tol {tol:.2e})"
            );
            worst = worst.max(ep).max(em);
        };

        sq = sq.predict(&phi, &qd, None).expect("sr predict");
        sq = sq
            .update(&(z - h * sq.mean), &h, &r, None)
            .expect("sr update")
            .0;
        check("square root", sq.mean, sq.cov());

        ud = ud.predict(&phi, &qd, None).expect("ud predict");
        ud = ud
            .update(&(z - h * ud.mean), &h, &r, None)
            .expect("ud update")
            .0;
        check("UD", ud.mean, ud.cov());

        info = info.predict(&phi, &qd, None).expect("info predict");
        info = info.update(&z, &h, &r, None).expect("info update").0;
        let (xi, pi) = info.to_moments().expect("observed");
        check("information", xi, pi);

        for (i, rule) in rules.iter().enumerate() {
            let f = Ukf::new(*rule);
            let p = f
                .predict(&ukf[i], &process, &u0, 1.0, &qd)
                .expect("ukf predict");
            ukf[i] = f.update(&p, &sensor, &z).expect("ukf update").state;
            check("UKF", ukf[i].mean, ukf[i].cov);

            let f = SqrtUkf::new(*rule);
            let p = f
                .predict(&srukf[i], &process, &u0, 1.0, &qd)
                .expect("srukf predict");
            srukf[i] = f.update(&p, &sensor, &z).expect("srukf update").0;
            check("SR-UKF", srukf[i].mean, srukf[i].cov());
        }

        for e in es.iter_mut() {
            // Error-state use without injection: residual = z (nominal contributes 0).
            let step = taraz_filter::DiscreteModel { phi, qd };
            let p = e.predict(Zero, &step).expect("es predict");
            *e = p.update(&z, &h, &r, &opts).expect("es update").0;
            let g = e.gaussian();
            check("ErrorStateWith", g.mean, g.cov);
        }
    }
    worst
}

/// A nominal that absorbs nothing (the error state is then a plain linear filter).
#[derive(Clone, Debug, PartialEq)]
struct Zero;
impl<const N: usize> Inject<N> for Zero {
    fn inject(&mut self, _d: &SVector<f64, N>) {}
    fn retained(&self, d: &SVector<f64, N>) -> SVector<f64, N> {
        *d
    }
}

macro_rules! agreement {
    ($name:ident, $n:literal, $m:literal) => {
        proptest! {
            #![proptest_config(ProptestConfig {
                cases: 6,
                rng_seed: proptest::test_runner::RngSeed::Fixed(0x7a7a_2026),
                ..ProptestConfig::default()
            })]
            #[test]
            fn $name(seed in any::<u64>(), log_kappa in 0.0f64..6.0) {
                let w = run_agreement::<$n, $m>(seed, log_kappa);
                println!("{} worst ratio {w:.3e}", stringify!($name));
            }
        }
    };
}

agreement!(forms_agree_n1, 1, 1);
agreement!(forms_agree_n2, 2, 1);
agreement!(forms_agree_n4, 4, 2);
agreement!(forms_agree_n7, 7, 3);
agreement!(forms_agree_n12, 12, 3);
agreement!(forms_agree_n15, 15, 3);
agreement!(forms_agree_n18, 18, 4);

// ---------------------------------------------------------------------------------
// Nonlinear: heading from a unit-vector sensor (the gyrocompass geometry, INS-free).

const SIGMA_PSI: f64 = 30.0 * std::f64::consts::PI / 180.0;
const SIGMA_V: f64 = 0.2;

fn wrap(a: f64) -> f64 {
    let t = std::f64::consts::TAU;
    a - t * ((a + std::f64::consts::PI) / t).floor()
}

/// `z = [cos ψ, −sin ψ] + v`: the horizontal reference vector (e.g. Earth rate)
/// resolved in a frame rotated by the heading ψ, normalised.
struct UnitVector;
impl MeasurementModel<1, 2> for UnitVector {
    fn predict(&self, x: &SVector<f64, 1>) -> SVector<f64, 2> {
        SVector::<f64, 2>::new(x[0].cos(), -x[0].sin())
    }
    fn noise(&self, _x: &SVector<f64, 1>) -> SMatrix<f64, 2, 2> {
        SMatrix::<f64, 2, 2>::identity() * (SIGMA_V * SIGMA_V)
    }
}
impl MeasurementJacobian<1, 2> for UnitVector {
    fn jacobian(&self, x: &SVector<f64, 1>) -> SMatrix<f64, 2, 1> {
        SMatrix::<f64, 2, 1>::new(-x[0].sin(), -x[0].cos())
    }
}

/// Nominal heading for the error-state variant; error `δψ = ψ̂ − ψ`.
#[derive(Clone, Debug)]
struct Heading(f64);
impl Inject<1> for Heading {
    fn inject(&mut self, d: &SVector<f64, 1>) {
        self.0 = wrap(self.0 - d[0]);
    }
}
/// The sensor on the nominal: residual `ẑ(ψ̂) − z ≈ H δψ`.
struct UnitVectorError(SVector<f64, 2>);
impl ErrorMeasurement<Heading, 1, 2> for UnitVectorError {
    fn residual(&self, n: &Heading) -> SVector<f64, 2> {
        UnitVector.predict(&SVector::<f64, 1>::new(n.0)) - self.0
    }
    fn jacobian(&self, n: &Heading) -> SMatrix<f64, 2, 1> {
        UnitVector.jacobian(&SVector::<f64, 1>::new(n.0))
    }
    fn noise(&self, _n: &Heading) -> SMatrix<f64, 2, 2> {
        UnitVector.noise(&SVector::zeros())
    }
}
impl SigmaErrorMeasurement<Heading, 1, 2> for UnitVectorError {
    fn predicted_residual(&self, n: &Heading, d: &SVector<f64, 1>) -> SVector<f64, 2> {
        let h = |p: f64| UnitVector.predict(&SVector::<f64, 1>::new(p));
        h(n.0) - h(n.0 - d[0])
    }
}

/// Monte Carlo: truth drawn from the 30° prior, `updates` measurements (σ_v = 0.2 per
/// component); average final NEES of EKF, UKF (α = 1, β = 2, κ = `kap`; κ = 2 makes
/// n + κ = 3, matching the Gaussian's fourth moment) and the error-state UKF.
fn heading_nees(runs: usize, seed: u64, updates: usize, kap: f64) -> (f64, f64, f64) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let ekf = Ekf::default();
    let ukf = Ukf::new(SigmaPoints::Unscented {
        alpha: 1.0,
        beta: 2.0,
        kappa: kap,
    });
    let (mut ne, mut nu, mut nes) = (0.0, 0.0, 0.0);
    for _ in 0..runs {
        let truth: f64 = rng.random::<f64>() * std::f64::consts::TAU - std::f64::consts::PI;
        let e0: f64 = rng.sample::<f64, _>(StandardNormal) * SIGMA_PSI;
        let prior = Gaussian::from_std(
            SVector::<f64, 1>::new(wrap(truth + e0)),
            SVector::<f64, 1>::new(SIGMA_PSI),
        )
        .expect("prior");
        let (mut xe, mut xu) = (prior, prior);
        let mut es = ErrorState::new(Heading(prior.mean[0]), prior.cov).expect("es");
        for _ in 0..updates {
            let v = SVector::<f64, 2>::new(
                rng.sample::<f64, _>(StandardNormal),
                rng.sample::<f64, _>(StandardNormal),
            ) * SIGMA_V;
            let z = UnitVector.predict(&SVector::<f64, 1>::new(truth)) + v;
            xe = ekf.update(&xe, &UnitVector, &z).expect("ekf").state;
            xu = ukf.update(&xu, &UnitVector, &z).expect("ukf").state;
            es = es
                .update_unscented(&ukf, &UnitVectorError(z))
                .expect("es ukf")
                .0
                .inject();
        }
        ne += wrap(xe.mean[0] - truth).powi(2) / xe.cov[(0, 0)];
        nu += wrap(xu.mean[0] - truth).powi(2) / xu.cov[(0, 0)];
        nes += wrap(es.nominal.0 - truth).powi(2) / es.error.cov[(0, 0)];
    }
    let r = runs as f64;
    (ne / r, nu / r, nes / r)
}

#[test]
fn ukf_nees_consistent_where_ekf_is_not() {
    // 1000 runs, 3 updates: band [0.889, 1.119]. Seeds 7, 8, 9 give EKF 1.26 / 1.17 /
    // 1.26 and UKF 1.05 / 1.01 / 1.09 (docs/filter.md); the test uses seed 7.
    let runs = 1000;
    let (lo, hi) = nees_band(1, runs, 0.99).expect("band");
    let (ekf, ukf, es) = heading_nees(runs, 7, 3, 2.0);
    println!("NEES band [{lo:.3}, {hi:.3}]: EKF {ekf:.3}, UKF {ukf:.3}, error-state UKF {es:.3}");
    assert!(ekf > hi, "EKF NEES {ekf} should exceed {hi}");
    assert!(
        (lo..=hi).contains(&ukf),
        "UKF NEES {ukf} outside [{lo}, {hi}]"
    );
    assert!(
        (lo..=hi).contains(&es),
        "error-state UKF NEES {es} outside [{lo}, {hi}]"
    );
}

// ---------------------------------------------------------------------------------
// Errors are values; gates reject without changing the state.

#[test]
fn failures_and_gates_leave_state_untouched() {
    let p = SMatrix::<f64, 2, 2>::new(2.0, 0.3, 0.3, 1.0);
    let x = SVector::<f64, 2>::new(1.0, -1.0);
    let h = SMatrix::<f64, 1, 2>::new(1.0, 0.0);
    let r = SMatrix::<f64, 1, 1>::new(0.01);
    let far = SVector::<f64, 1>::new(100.0);
    let gate = Some(Gate::Probability(0.99));
    let sq = SqrtGaussian::new(x, p).expect("sq");
    let ud = UdGaussian::new(x, p).expect("ud");
    let info = Information::from_moments(&x, &p).expect("info");
    let (s2, rep) = sq.update(&far, &h, &r, gate).expect("sq gate");
    assert!(!rep.is_applied());
    assert_eq!(s2, sq);
    let (u2, rep) = ud.update(&far, &h, &r, gate).expect("ud gate");
    assert!(!rep.is_applied());
    assert_eq!(u2, ud);
    let z = h * x + far;
    let (i2, rep) = info.update(&z, &h, &r, gate).expect("info gate");
    assert!(!rep.expect("report").is_applied());
    assert_eq!(i2, info);
    let g = Gaussian::new(x, p).expect("g");
    let ukf = Ukf {
        points: SigmaPoints::default(),
        gate,
    };
    let sensor = LinearMeasurement { h, r };
    let upd = ukf.update(&g, &sensor, &z).expect("ukf gate");
    assert!(!upd.report.is_applied());
    assert_eq!(upd.state, g);

    // Invalid inputs are errors.
    let nan = SVector::<f64, 1>::new(f64::NAN);
    assert!(matches!(
        sq.update(&nan, &h, &r, None),
        Err(FilterError::NonFinite(_))
    ));
    assert!(ud.update(&nan, &h, &r, None).is_err());
    let bad_r = SMatrix::<f64, 1, 1>::new(-1.0);
    assert!(sq.update(&far, &h, &bad_r, None).is_err());
    assert!(ud.update(&far, &h, &bad_r, None).is_err());
    assert!(UdGaussian::new(x, -p).is_err());
    assert!(SqrtGaussian::new(x, -p).is_err());
    assert!(SigmaPoints::Unscented {
        alpha: 0.1,
        beta: 2.0,
        kappa: -5.0
    }
    .weights::<f64>(2)
    .is_err());
    // Diffuse information: no moments, no report, but the update is applied.
    let d = Information::<2>::diffuse();
    assert!(d.to_moments().is_err());
    let (d1, rep) = d
        .update(&SVector::<f64, 1>::new(3.0), &h, &r, gate)
        .expect("diffuse");
    assert!(rep.is_none());
    assert!(d1.to_moments().is_err()); // second state still unobserved
    let h2 = SMatrix::<f64, 1, 2>::new(0.0, 1.0);
    let (d2, rep) = d1
        .update(&SVector::<f64, 1>::new(-2.0), &h2, &r, gate)
        .expect("2nd");
    assert!(rep.is_none());
    let (m, _) = d2.to_moments().expect("observed now");
    assert!((m - SVector::<f64, 2>::new(3.0, -2.0)).amax() < 1e-12);
}

/// Conversions between the forms reproduce the covariance (to the rounding of a
/// factorisation, `N ε κ`).
#[test]
fn conversions_round_trip() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let p = spd::<6>(&mut rng, 1e4, 1.0);
    let x: SVector<f64, 6> = gauss_mat(&mut rng);
    let g = Gaussian::new(x, p).expect("g");
    let tol = 100.0 * 6.0 * f64::EPSILON * 1e4;
    assert!(
        rel(
            &SqrtGaussian::from_gaussian(&g)
                .expect("sq")
                .to_gaussian()
                .cov,
            &p
        ) < tol
    );
    assert!(
        rel(
            &UdGaussian::from_gaussian(&g).expect("ud").to_gaussian().cov,
            &p
        ) < tol
    );
    let back = Information::from_gaussian(&g)
        .expect("i")
        .to_gaussian()
        .expect("m");
    assert!(rel(&back.cov, &p) < tol);
    assert!((back.mean - x).norm() < tol * x.norm());
    let es = ErrorState::new(Zero, p).expect("es");
    // ErrorState is the Gaussian case of ErrorStateWith (the same type)
    let w: ErrorStateWith<Zero, 6, Gaussian<6>> = es.clone();
    assert_eq!(w, es);
}

/// `x ↦ x²` (scalar), for the unscented transform's exactness on a quadratic.
struct Square;
impl taraz_filter::ProcessModel<1> for Square {
    fn propagate(&self, x: &SVector<f64, 1>, _u: &SVector<f64, 0>, _dt: f64) -> SVector<f64, 1> {
        SVector::<f64, 1>::new(x[0] * x[0])
    }
}

/// `y = x²`, `x ~ 𝒩(μ, σ²)`: `E y = μ² + σ²`, `Var y = 4μ²σ² + 2σ⁴`. The scaled UT with
/// `α = 1, β = 2, κ = 0` (centre covariance weight `1 − α² + β = 2`) and with
/// `α = 1, β = 0, κ = 2` (`n + κ = 3`) reproduces both exactly; the cubature rule has no
/// centre point and misses the `2σ⁴` term. Guards the weights, `β` included. Tolerance:
/// a few ulps of the O(10) results.
#[test]
fn unscented_transform_exact_on_quadratic() {
    let (mu, sigma) = (1.5, 0.7);
    let prior = Gaussian::from_std(SVector::<f64, 1>::new(mu), SVector::<f64, 1>::new(sigma))
        .expect("prior");
    let (s2, u0) = (sigma * sigma, SVector::<f64, 0>::zeros());
    let mean = mu * mu + s2;
    let var = 4.0 * mu * mu * s2 + 2.0 * s2 * s2;
    let q0 = SMatrix::<f64, 1, 1>::zeros();
    for (rule, expect_var) in [
        (SigmaPoints::default(), var),
        (
            SigmaPoints::Unscented {
                alpha: 1.0,
                beta: 0.0,
                kappa: 2.0,
            },
            var,
        ),
        (SigmaPoints::Cubature, 4.0 * mu * mu * s2),
    ] {
        let p = Ukf::new(rule)
            .predict(&prior, &Square, &u0, 1.0, &q0)
            .expect("ut");
        assert!(
            (p.mean[0] - mean).abs() < 1e-14 * mean,
            "{rule:?}: mean {}",
            p.mean[0]
        );
        assert!(
            (p.cov[(0, 0)] - expect_var).abs() < 1e-14 * var,
            "{rule:?}: var {}",
            p.cov[(0, 0)]
        );
        let sq = SqrtGaussian::new(prior.mean, prior.cov).expect("sq");
        let ps = SqrtUkf::new(rule)
            .predict(&sq, &Square, &u0, 1.0, &q0)
            .expect("sr ut");
        assert!((ps.mean[0] - mean).abs() < 1e-14 * mean);
        assert!((ps.cov()[(0, 0)] - expect_var).abs() < 1e-14 * var);
    }
}
