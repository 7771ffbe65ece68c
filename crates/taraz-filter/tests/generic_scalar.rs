//! The scalar-generic path in `f32`: discretisation (Van Loan, series), `Gaussian` and
//! the RTS smoother over a forward pass of the (generic) UD filter, against the same
//! computation in `f64` (Joseph KF forward pass).

use nalgebra::{Matrix2, Matrix2x4, Matrix4, SMatrix, Vector2, Vector4};
use taraz_filter::{
    predict_discrete, rts_smooth, series, series_taylor, update_linear, van_loan, Gaussian,
    RtsSmoother, RtsStep, UdGaussian, UpdateOptions,
};

/// Two decoupled constant-velocity axes (position, velocity), random-walk velocities.
fn model() -> (Matrix4<f64>, Matrix4<f64>, Matrix4<f64>) {
    let mut f = Matrix4::zeros();
    f[(0, 1)] = 1.0;
    f[(2, 3)] = 1.0;
    f[(1, 3)] = 0.05; // weak coupling, so Φ is not block diagonal
    let g = Matrix4::identity();
    let q = Matrix4::from_diagonal(&Vector4::new(0.0, 0.04, 0.0, 0.01));
    (f, g, q)
}

fn to32<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> SMatrix<f32, R, C> {
    m.map(|v| v as f32)
}

fn max_rel<const R: usize, const C: usize>(a: &SMatrix<f32, R, C>, b: &SMatrix<f64, R, C>) -> f64 {
    let scale = b.amax().max(f64::MIN_POSITIVE);
    a.iter()
        .zip(b.iter())
        .map(|(x, y)| (*x as f64 - y).abs() / scale)
        .fold(0.0, f64::max)
}

/// Van Loan and the series in `f32` equal the `f64` results to a few f32 ulps of the
/// largest entry (ε₃₂ = 1.2e-7; the 8×8 exponential takes ~10 products, bound 1e-5).
#[test]
fn discretisation_in_f32_matches_f64() {
    let (f, g, q) = model();
    let dt = 0.5;
    let a = van_loan(&f, &g, &q, dt).unwrap();
    let b = van_loan(&to32(&f), &to32(&g), &to32(&q), dt as f32).unwrap();
    assert!(
        max_rel(&b.phi, &a.phi) < 1e-5,
        "Φ {}",
        max_rel(&b.phi, &a.phi)
    );
    assert!(
        max_rel(&b.qd, &a.qd) < 1e-5,
        "Q_d {}",
        max_rel(&b.qd, &a.qd)
    );
    // series of order 2 and Taylor of order 6 against Van Loan, each in its own scalar
    let s = series(&to32(&f), &to32(&g), &to32(&q), dt as f32, 2).unwrap();
    let s64 = series(&f, &g, &q, dt, 2).unwrap();
    assert!(max_rel(&s.qd, &s64.qd) < 1e-6);
    let t = series_taylor(&to32(&f), &to32(&(g * q * g.transpose())), dt as f32, 6).unwrap();
    assert!(max_rel(&t.phi, &a.phi) < 1e-5 && max_rel(&t.qd, &a.qd) < 1e-5);
    // invalid input is an error in f32 too
    assert!(van_loan(&to32(&f), &to32(&g), &to32(&q), f32::NAN).is_err());
    assert!(Gaussian::<4, f32>::new(Vector4::zeros(), -Matrix4::identity()).is_err());
}

/// RTS in f32 over a forward pass of the UD filter in f32 equals RTS in f64 over the
/// Joseph KF: smoothed means (relative to σ) and σ to 10 ε₃₂ κ, κ the largest condition
/// number of the prior covariances the smoother inverts (8e2 here: tol 1e-3; measured
/// 9e-5).
#[test]
fn rts_smoother_in_f32_matches_f64() {
    let (f, g, q) = model();
    let dt = 0.5;
    let step = van_loan(&f, &g, &q, dt).unwrap();
    let step32 = van_loan(&to32(&f), &to32(&g), &to32(&q), dt as f32).unwrap();
    let h = Matrix2x4::new(1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0);
    let r = Matrix2::new(0.09, 0.0, 0.0, 0.04);
    let p0 = Matrix4::identity() * 25.0;
    let mut x64 = Gaussian::new(Vector4::zeros(), p0).unwrap();
    let mut x32 = UdGaussian::<4, f32>::new(Vector4::zeros(), to32(&p0)).unwrap();
    let mut steps64: Vec<RtsStep<4>> = Vec::new();
    let mut rts32 = RtsSmoother::<4, f32>::new();
    for k in 0..60 {
        let t = k as f64;
        let z = Vector2::new((0.3 * t).sin() * 4.0 + 0.1 * t, (0.2 * t).cos() * 2.0);
        let prior = predict_discrete(&x64, &step.phi, &step.qd, None).unwrap();
        x64 = update_linear(
            &prior,
            &z,
            &(h * prior.mean),
            &h,
            &r,
            &UpdateOptions::default(),
        )
        .unwrap()
        .state;
        steps64.push(RtsStep {
            prior,
            posterior: x64,
            phi: step.phi,
        });
        let p32 = x32.predict(&step32.phi, &step32.qd, None).unwrap();
        let nu = to32(&z) - to32(&h) * p32.mean;
        x32 = p32.update(&nu, &to32(&h), &to32(&r), None).unwrap().0;
        let g32 = |u: &UdGaussian<4, f32>| Gaussian::new(u.mean, u.cov()).unwrap();
        rts32.push(g32(&p32), g32(&x32), step32.phi);
    }
    let kappa = steps64
        .iter()
        .map(|s| {
            let ev = s.prior.cov.symmetric_eigenvalues();
            ev.max() / ev.min()
        })
        .fold(0.0, f64::max);
    let s64 = rts_smooth(&steps64).unwrap();
    let s32 = rts32.smooth().unwrap();
    let mut worst: f64 = 0.0;
    for (a, b) in s32.iter().zip(&s64) {
        let sd = b.std();
        for i in 0..4 {
            worst = worst.max((a.mean[i] as f64 - b.mean[i]).abs() / sd[i]);
            worst = worst.max((a.std()[i] as f64 / sd[i] - 1.0).abs());
        }
    }
    let tol = 10.0 * f32::EPSILON as f64 * kappa;
    println!("κ {kappa:.1e}, worst {worst:.1e}, tol {tol:.1e}");
    assert!(worst < tol, "smoothed f32 vs f64: {worst:e} (κ {kappa:e})");
    // the smoother did something: the first velocity's σ shrinks by more than 2×
    assert!(s64[0].std()[1] < 0.5 * steps64[0].posterior.std()[1]);
}
