//! Coarse (analytic) alignment, paper eq. 17-22.
//!
//! At rest the accelerometers measure the specific force f^b = −C_n^b g^n (plus bias and
//! noise), so the "g^b" of eq. 17 is **−f̃** (mean accelerometer output with its sign
//! flipped); the gyros measure ω_ie^b = C_n^b ω_ie^n.
//!
//! Three solutions are provided:
//! * [`printed_matrix`] — eq. 21 as printed, `C_b^n = [g^n, ω^n, g^n×ω^n]^(−T) [g^b, ω^b,
//!   g^b×ω^b]^T`, with the inverse of eq. 22 (which is correct:
//!   `[[tanL/g, 1/(Ω cosL), 0], [0, 0, 1/(g Ω cosL)], [1/g, 0, 0]]`). With noisy or biased
//!   means this matrix is **not orthogonal**.
//! * [`CoarseMethod::Triad`] (default) — gravity-first TRIAD: the down axis is −f̃/|f̃|, east
//!   is down × ω̃, north completes the triad. Orthonormal by construction; the level
//!   attitude uses only the (precise) accelerometers.
//! * [`CoarseMethod::Svd`] — the rotation nearest (Frobenius) to the printed matrix.
//!
//! Why TRIAD is the default: the gyro mean is ~10⁵ times less precise *relative to its
//! magnitude* than the accelerometer mean (Earth rate 7·10⁻⁵ rad/s against a bias/noise of
//! 10⁻⁶ rad/s, while 10 m/s² is known to 10⁻⁴ m/s²). Eq. 21 and its SVD projection mix
//! the gyro errors into every row, including the level rows; TRIAD keeps them in the
//! heading only. The Monte-Carlo test `triad_beats_svd_on_level` measures it.

use nalgebra::{Matrix3, Matrix6, Vector3};
use taraz_imu::ImuSample;

use crate::aligner::{Aligner, Method, Start};
use crate::check::Checker;
use crate::config::{AlignConfig, Mode};
use crate::error::AlignError;
use crate::result::{observability_flags, AlignResult, AttitudeEstimate, Diagnostics};
use crate::rot::{nearest_rotation, skew};

/// Which orthonormal coarse solution to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum CoarseMethod {
    /// Gravity-first TRIAD (default; level from accelerometers only).
    #[default]
    Triad,
    /// SVD-nearest rotation to the printed eq. 21 matrix.
    Svd,
}

/// Result of the coarse alignment.
#[derive(Debug, Clone, PartialEq)]
pub struct CoarseSolution {
    /// Orthonormal C_b^n of the chosen method.
    pub c_b_n: Matrix3<f64>,
    /// The eq. 21 matrix as printed (not orthogonal in general).
    pub printed: Matrix3<f64>,
    /// Orthogonality defect ‖MᵀM − I‖_F of the printed matrix.
    pub printed_defect: f64,
    /// Method used for `c_b_n`.
    pub method: CoarseMethod,
}

fn check(mean_f_b: &Vector3<f64>, mean_w_b: &Vector3<f64>, lat: f64) -> Result<(), AlignError> {
    if !(mean_f_b.iter().all(|x| x.is_finite())
        && mean_w_b.iter().all(|x| x.is_finite())
        && lat.is_finite())
    {
        return Err(AlignError::NonFinite { index: None });
    }
    if mean_f_b.norm() < 1.0 {
        return Err(AlignError::Degenerate(
            "mean specific force below 1 m/s²: not a static gravity measurement".into(),
        ));
    }
    let d = -mean_f_b / mean_f_b.norm();
    let w_h = mean_w_b - d * d.dot(mean_w_b);
    if w_h.norm() < 1e-7 || lat.cos() < 1e-3 {
        return Err(AlignError::Degenerate(
            "horizontal Earth rate too small for gyrocompassing (polar latitude or bad gyro)"
                .into(),
        ));
    }
    Ok(())
}

/// Eq. 21 with the (correct) inverse of eq. 22: the possibly non-orthogonal C_b^n.
///
/// `mean_f_b`: mean accelerometer output (m/s², body); `mean_w_b`: mean gyro output
/// (rad/s, body); `lat` (rad); `g` gravity magnitude (m/s²); `omega_ie` (rad/s).
pub fn printed_matrix(
    mean_f_b: &Vector3<f64>,
    mean_w_b: &Vector3<f64>,
    lat: f64,
    g: f64,
    omega_ie: f64,
) -> Result<Matrix3<f64>, AlignError> {
    check(mean_f_b, mean_w_b, lat)?;
    let g_b = -mean_f_b;
    let w_b = *mean_w_b;
    let vb = Matrix3::from_columns(&[g_b, w_b, g_b.cross(&w_b)]);
    let (s, c) = lat.sin_cos();
    // eq. 22: [g^n, ω^n, g^n×ω^n]^(−T)
    let inv_t = Matrix3::new(
        s / c / g,
        1.0 / (omega_ie * c),
        0.0,
        0.0,
        0.0,
        1.0 / (g * omega_ie * c),
        1.0 / g,
        0.0,
        0.0,
    );
    Ok(inv_t * vb.transpose())
}

/// Coarse alignment: orthonormal C_b^n from mean specific force and angular rate.
///
/// Units as in [`printed_matrix`]. Errors: non-finite input, |f̃| < 1 m/s², or horizontal
/// Earth rate too small (|L| near 90°).
pub fn coarse_align(
    mean_f_b: &Vector3<f64>,
    mean_w_b: &Vector3<f64>,
    lat: f64,
    g: f64,
    omega_ie: f64,
    method: CoarseMethod,
) -> Result<CoarseSolution, AlignError> {
    let printed = printed_matrix(mean_f_b, mean_w_b, lat, g, omega_ie)?;
    let printed_defect = (printed.transpose() * printed - Matrix3::identity()).norm();
    let c_b_n = match method {
        CoarseMethod::Svd => nearest_rotation(&printed)
            .ok_or_else(|| AlignError::Degenerate("coarse DCM has no nearest rotation".into()))?,
        CoarseMethod::Triad => {
            let d = -mean_f_b / mean_f_b.norm(); // nav down axis in body
            let e = skew(&d) * mean_w_b; // down × ω  → east
            let e = e / e.norm();
            let n = e.cross(&d); // east × down → north
                                 // rows of C_b^n are the nav axes expressed in body coordinates
            Matrix3::from_rows(&[n.transpose(), e.transpose(), d.transpose()])
        }
    };
    Ok(CoarseSolution {
        c_b_n,
        printed,
        printed_defect,
        method,
    })
}

/// The coarse alignment as a streaming [`Aligner`]: means of the specific force and the
/// rate over the samples pushed, then [`coarse_align`].
///
/// Covariance of the analytic solution (it has none of its own): level from the mean's
/// white noise and the unknown horizontal accelerometer bias, heading from the gyro-bias
/// uncertainty against the horizontal Earth rate,
///
/// ```text
/// σ_level   = atan(√(VRW²/T + σ_ba²) / g)
/// σ_heading = √(σ_bg² + ARW²/T + (4 VRW/(g T^1.5))²) / (Ω cos L)      (≤ π)
/// ```
///
/// with σ_ba, σ_bg the bias priors. The biases are not estimated (all flagged
/// unobservable, covariance = prior).
#[derive(Debug, Clone)]
pub struct CoarseAligner {
    cfg: AlignConfig,
    checker: Checker,
    f_sum: Vector3<f64>,
    w_sum: Vector3<f64>,
}

impl CoarseAligner {
    /// Aligner for `cfg` (its mode is ignored: the coarse solution never uses a reference).
    pub fn new(cfg: &AlignConfig) -> Result<Self, AlignError> {
        cfg.validate()?;
        Ok(Self {
            cfg: cfg.clone(),
            checker: Checker::default(),
            f_sum: Vector3::zeros(),
            w_sum: Vector3::zeros(),
        })
    }

    /// Coarse solution from the means so far.
    pub fn solution(&self) -> Result<CoarseSolution, AlignError> {
        self.checker.require(self.cfg.min_duration)?;
        let n = self.checker.index as f64;
        let cfg = &self.cfg;
        let g = cfg.earth.gravity(cfg.position.lat, cfg.position.height);
        coarse_align(
            &(self.f_sum / n),
            &(self.w_sum / n),
            cfg.position.lat,
            g,
            cfg.earth.omega_ie,
            cfg.coarse_method,
        )
    }

    /// 1σ of `[ε_N, ε_E, ε_D]` of the analytic solution: [`analytic_attitude_sigma`].
    pub fn attitude_sigma(&self) -> Vector3<f64> {
        analytic_attitude_sigma(&self.cfg, self.checker.duration())
    }
}

/// Covariance (rad², NED) of the white-noise part of an analytic start attitude from
/// `duration` s at rest: level VRW/(√T g), heading ARW/√T/(Ω cos L), plus for the
/// inertial-frame solution (`inertial`) the levelled-gravity term 4 VRW/(g T^1.5)/(Ω cos L)
/// in the heading. The bias-driven part is [`bias_attitude_jacobian`]'s.
pub fn start_noise_cov(cfg: &AlignConfig, duration: f64, inertial: bool) -> Matrix3<f64> {
    let t = duration.max(1e-9);
    let g = cfg.earth.gravity(cfg.position.lat, cfg.position.height);
    let vrw = cfg.noise.accel_vrw().max();
    let arw = cfg.noise.gyro_arw().max();
    let wh = cfg.earth.omega_ie * cfg.position.lat.cos();
    let level = vrw / t.sqrt() / g;
    let extra = if inertial {
        4.0 * vrw / (g * t.powf(1.5))
    } else {
        0.0
    };
    let heading = ((arw * arw / t + extra * extra).sqrt() / wh).min(std::f64::consts::PI);
    Matrix3::from_diagonal(&Vector3::new(
        level * level,
        level * level,
        heading * heading,
    ))
}

/// How the sensor biases enter an analytic (coarse) attitude at rest, `ε = J [b_a; b_g]`
/// (body biases, project conventions Ĉ = exp(−[ε×]) C): with the nav-frame components
/// a^n = C b_a, g^n = C b_g, the level absorbs the horizontal accelerometer bias and the
/// heading the east gyro bias,
/// `ε_N = a_E/g, ε_E = −a_N/g, ε_D = g_E/(Ω cos L) − tan L · a_E/g`.
pub fn bias_attitude_jacobian(
    cfg: &AlignConfig,
    c_b_n: &Matrix3<f64>,
) -> nalgebra::SMatrix<f64, 3, 6> {
    let g = cfg.earth.gravity(cfg.position.lat, cfg.position.height);
    let l = cfg.position.lat;
    let wh = cfg.earth.omega_ie * l.cos();
    // rows ε_N, ε_E, ε_D over [a^n; g^n]
    let mut jn = nalgebra::SMatrix::<f64, 3, 6>::zeros();
    jn[(0, 1)] = 1.0 / g;
    jn[(1, 0)] = -1.0 / g;
    jn[(2, 1)] = -l.tan() / g;
    jn[(2, 4)] = 1.0 / wh;
    let mut rot = Matrix6::zeros();
    rot.fixed_view_mut::<3, 3>(0, 0).copy_from(c_b_n);
    rot.fixed_view_mut::<3, 3>(3, 3).copy_from(c_b_n);
    jn * rot
}

/// Variance (m²/s⁴) of the second-order error of a vertical accelerometer bias read at
/// rest against an analytic level: a tilt error δθ (per axis σ_ba/g, the horizontal
/// accelerometer bias absorbed) leaves g(1 − cos δθ) ≈ g|δθ|²/2 along the vertical, with
/// second moment 2 g² (σ_ba/g)⁴ = 2 σ_ba⁴/g². The linear covariance carries it only
/// through the estimated tilt, which can be zero (field grid, industrial MEMS at 16 mg:
/// run NEES up to 10³).
pub(crate) fn vertical_accel_second_order_var(cfg: &AlignConfig) -> f64 {
    let g = cfg.earth.gravity(cfg.position.lat, cfg.position.height);
    2.0 * cfg.priors.accel_bias.powi(4) / (g * g)
}

/// 1σ of `[ε_N, ε_E, ε_D]` (rad) of an analytic (coarse) attitude from `duration` seconds
/// at rest: the level cannot be told from a horizontal accelerometer bias, nor the heading
/// from the east gyro bias, and both carry the white-noise floor:
///
/// ```text
/// σ_level   = atan(√(VRW²/T + σ_ba²) / g)
/// σ_heading = √(σ_bg² + ARW²/T + (4 VRW/(g T^1.5))²) / (Ω cos L)      (≤ π)
/// ```
///
/// σ_ba, σ_bg are the bias priors; the VRW term is the heading information a levelled
/// gravity history carries (the inertial-frame methods use it), negligible for the static
/// solution. Shared by [`CoarseAligner`] and [`crate::inertial::InertialAligner`].
pub fn analytic_attitude_sigma(cfg: &AlignConfig, duration: f64) -> Vector3<f64> {
    let t = duration.max(1e-9);
    let g = cfg.earth.gravity(cfg.position.lat, cfg.position.height);
    let vrw = cfg.noise.accel_vrw().max();
    let arw = cfg.noise.gyro_arw().max();
    // level error (a_E + n_E)/g: the bias prior and the mean's noise add in variance
    let level = ((vrw * vrw / t + cfg.priors.accel_bias.powi(2)).sqrt() / g).atan();
    let vrw_heading = 4.0 * vrw / (g * t.powf(1.5));
    let gyro = (cfg.priors.gyro_bias.powi(2) + arw * arw / t + vrw_heading * vrw_heading).sqrt();
    // no atan: it bounds σ below 90° even when the gyro bias swamps the Earth rate (the
    // heading is then uniform, error RMS ≈ π/√3); σ ≥ 90° reads as "heading unknown"
    let heading = (gyro / (cfg.earth.omega_ie * cfg.position.lat.cos())).min(std::f64::consts::PI);
    Vector3::new(level, level, heading)
}

impl Aligner for CoarseAligner {
    fn method(&self) -> Method {
        Method::Coarse
    }

    fn push(&mut self, sample: &ImuSample) -> Result<(), AlignError> {
        let (_, w, f) = self.checker.check(sample)?;
        self.f_sum += f;
        self.w_sum += w;
        Ok(())
    }

    fn start_attitude(&self) -> Result<Start, AlignError> {
        Ok(Start {
            c_b_n: self.solution()?.c_b_n,
            noise_cov: start_noise_cov(&self.cfg, self.checker.duration(), false),
        })
    }

    fn finish(&mut self) -> Result<AlignResult, AlignError> {
        let sol = self.solution()?;
        analytic_result(
            Method::Coarse,
            &self.cfg,
            sol.c_b_n,
            &self.attitude_sigma(),
            &self.checker,
        )
    }
}

/// The result of an analytic (attitude-only) aligner: C_b^n with the diagonal covariance
/// `sigma²`, biases not estimated (zero, covariance = prior, all flagged unobservable).
pub(crate) fn analytic_result(
    method: Method,
    cfg: &AlignConfig,
    c_b_n: Matrix3<f64>,
    sigma: &Vector3<f64>,
    checker: &Checker,
) -> Result<AlignResult, AlignError> {
    let prior = cfg.bias_prior_sigma();
    let bias_cov = Matrix6::from_diagonal(&prior.map(|v| v * v));
    Ok(AlignResult {
        method,
        mode: Mode::UnknownAttitude.name(),
        attitude: AttitudeEstimate::new(
            c_b_n,
            Matrix3::from_diagonal(&sigma.component_mul(sigma)),
        )?,
        accel_bias: Vector3::zeros(),
        gyro_bias: Vector3::zeros(),
        bias_cov,
        // posterior = prior: every component flagged unobservable
        observability: observability_flags(&bias_cov, &prior, 0.0),
        history: None,
        positions: Vec::new(),
        diagnostics: Diagnostics {
            updates: 0,
            nis_mean: 0.0,
            nis_dof: 0,
            samples: checker.index,
            duration: checker.duration(),
            input_static: None,
            span_start: 0.0,
            consistency: Default::default(),
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use taraz_imu::units::{DEG, DEG_PER_H, MICRO_G as UG};
    use taraz_sins::Attitude;

    fn dcm_from_euler(r: f64, p: f64, y: f64) -> Matrix3<f64> {
        Attitude::from_euler(r, p, y).c_b_n()
    }

    fn attitude_error(est: &Matrix3<f64>, truth: &Matrix3<f64>) -> Vector3<f64> {
        let a = Attitude::from_c_b_n_nearest(est).unwrap();
        taraz_sins::attitude_error(&a, &Attitude::from_c_b_n(truth).unwrap())
    }
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;
    use rand_distr::{Distribution, Normal};

    const LAT: f64 = 34.35 * DEG;
    const G: f64 = 9.79;
    const W: f64 = 7.292115e-5;

    fn ideal(c_b_n: &Matrix3<f64>) -> (Vector3<f64>, Vector3<f64>) {
        let g_n = Vector3::new(0.0, 0.0, G);
        let w_n = Vector3::new(W * LAT.cos(), 0.0, -W * LAT.sin());
        (-(c_b_n.transpose() * g_n), c_b_n.transpose() * w_n)
    }

    #[test]
    fn exact_means_give_exact_attitude_for_all_methods() {
        let c = dcm_from_euler(1.0 * DEG, -2.0 * DEG, 30.0 * DEG);
        let (f, w) = ideal(&c);
        let p = printed_matrix(&f, &w, LAT, G, W).unwrap();
        // eq. 21 is exact (and orthogonal) for noise-free means: checks eq. 22's inverse.
        assert!((p - c).norm() < 1e-12);
        for m in [CoarseMethod::Triad, CoarseMethod::Svd] {
            let s = coarse_align(&f, &w, LAT, G, W, m).unwrap();
            let e = attitude_error(&s.c_b_n, &c).norm();
            assert!(e < 1e-12, "{m:?}: {e:e}");
        }
    }

    #[test]
    fn printed_matrix_is_not_orthogonal_with_bias() {
        let c = dcm_from_euler(1.0 * DEG, -2.0 * DEG, 30.0 * DEG);
        let (f, w) = ideal(&c);
        let f = f + Vector3::new(250.0, -200.0, -250.0) * UG;
        let w = w + Vector3::new(2.0, 1.5, 2.5) * DEG_PER_H;
        let s = coarse_align(&f, &w, LAT, G, W, CoarseMethod::Triad).unwrap();
        // A gyro bias of 2 °/h is 15 % of Ω cos L: the printed matrix is far from orthogonal.
        assert!(s.printed_defect > 1e-2, "defect {}", s.printed_defect);
        assert!((s.c_b_n.transpose() * s.c_b_n - Matrix3::identity()).norm() < 1e-12);
    }

    /// Monte-Carlo over noisy means (tactical grade, 60 s): TRIAD's level error is set by
    /// the accelerometers alone; eq. 21 + SVD spreads the gyro error into the level axes.
    #[test]
    fn triad_beats_svd_on_level() {
        let c = dcm_from_euler(1.0 * DEG, -2.0 * DEG, 30.0 * DEG);
        let (f0, w0) = ideal(&c);
        let t: f64 = 60.0;
        // white-noise std of 60 s means: VRW/√T, ARW/√T (tactical 0.05 m/s/√h, 0.05 °/√h)
        let na = Normal::new(0.0, 0.05 / 60.0 / t.sqrt()).unwrap();
        let ng = Normal::new(0.0, 0.05 * DEG / 60.0 / t.sqrt()).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let (mut lvl_t, mut lvl_s, mut hd_t, mut hd_s) = (0.0, 0.0, 0.0, 0.0);
        let n = 400;
        for _ in 0..n {
            let f = f0 + Vector3::from_fn(|_, _| na.sample(&mut rng));
            let w = w0 + Vector3::from_fn(|_, _| ng.sample(&mut rng));
            let et = attitude_error(
                &coarse_align(&f, &w, LAT, G, W, CoarseMethod::Triad)
                    .unwrap()
                    .c_b_n,
                &c,
            );
            let es = attitude_error(
                &coarse_align(&f, &w, LAT, G, W, CoarseMethod::Svd)
                    .unwrap()
                    .c_b_n,
                &c,
            );
            lvl_t += et[0].powi(2) + et[1].powi(2);
            lvl_s += es[0].powi(2) + es[1].powi(2);
            hd_t += et[2].powi(2);
            hd_s += es[2].powi(2);
        }
        let (lvl_t, lvl_s) = ((lvl_t / n as f64).sqrt(), (lvl_s / n as f64).sqrt());
        let (hd_t, hd_s) = ((hd_t / n as f64).sqrt(), (hd_s / n as f64).sqrt());
        // TRIAD level RMS ≈ σ_f/g ≈ 1e-5 rad; SVD's is at least several times larger.
        assert!(
            lvl_t * 3.0 < lvl_s,
            "level rms triad {lvl_t:e} svd {lvl_s:e}"
        );
        // heading: both are set by the gyro noise; same order of magnitude.
        assert!(
            hd_t < 2.0 * hd_s && hd_s < 2.0 * hd_t,
            "heading {hd_t:e} {hd_s:e}"
        );
    }

    #[test]
    fn degenerate_inputs_are_errors() {
        let z = Vector3::zeros();
        let f = Vector3::new(0.0, 0.0, -9.8);
        assert!(coarse_align(&z, &z, LAT, G, W, CoarseMethod::Triad).is_err());
        assert!(coarse_align(&f, &z, LAT, G, W, CoarseMethod::Triad).is_err());
        let nan = Vector3::new(f64::NAN, 0.0, 0.0);
        assert!(matches!(
            coarse_align(&nan, &z, LAT, G, W, CoarseMethod::Triad),
            Err(AlignError::NonFinite { .. })
        ));
    }
}
