//! Inertial-frame (optimisation-based) coarse alignment for a swaying or vibrating base.
//!
//! Frames: `b0` — the body frame at the first sample, frozen in inertial space; `n0` — the
//! navigation (NED) frame at the first sample, frozen in inertial space. Then
//!
//! ```text
//! C_b^n(t) = C_n0^n(t) · C_b0^n0 · C_b^b0(t)
//! ```
//!
//! * `C_b^b0(t)` is integrated from the gyros (quaternion; each sample is the mean rate
//!   over its interval, the `ImuSample` convention, plus the two-sample coning term): it
//!   carries the sway and the Earth rotation;
//! * `C_n^n0(t) = exp([ω_ie^n ×] t)` is the Earth rotation of the nav frame (at rest);
//! * `C_b0^n0` is constant and unknown: it is the attitude at t0.
//!
//! The specific force in `b0` integrates to `V_b0(t) = ∫ C_b^b0 f^b dt` (rotation
//! compensation ½ Δθ × Δv per interval); in `n0` the
//! apparent gravity integrates (closed form) to
//! `V_n0(t) = −∫₀ᵗ exp([ω×]τ) dτ g^n = −(t I + (1 − cos Ωt)/Ω² [ω×] + (Ωt − sin Ωt)/Ω³ [ω×]²) g^n`.
//! For a body that only rotates (sway about the sensor), `V_n0 = C_b0^n0 V_b0` exactly;
//! linear vibration and lever arms add a bounded periodic velocity. `C_b0^n0` is found from
//! the vector pairs (`V_b0(t_k)`, `V_n0(t_k)`) — the gravity direction turns with the Earth,
//! which gives the heading:
//!
//! * [`InertialSolver::TwoVector`] — TRIAD on the pairs at T/2 and T (PSINS `aligni0`);
//! * [`InertialSolver::Wahba`] — the optimal rotation over every epoch (1 s apart), the
//!   SVD solution of Wahba's problem (equivalent to Davenport's q-method), each pair
//!   weighted by 1/|V|²-normalised unit vectors;
//! * [`InertialSolver::CurveFit`] (default) — each component of `V_b0(t)` is least-squares
//!   fitted with a polynomial `Σ_{j=1..4} a_j t^j` (`V_b0(0) = 0`), which rejects periodic
//!   disturbances (sway with a lever arm, vibration), then TRIAD on the fitted vectors at
//!   T/2 and T (PSINS `aligni0fitp`). The polynomial represents `V_n0(t)` to
//!   (ΩT)⁵/120 ≈ 10⁻⁹ relative over 600 s.
//!
//! The attitude now is `C_b^n(T) = C_n0^n(T) C_b0^n0 C_b^b0(T)`. Its covariance is the
//! analytic coarse model ([`crate::coarse::CoarseAligner`]): level from the accelerometer
//! noise and bias prior, heading from the gyro-bias prior and the white-noise floor
//! `√(ARW²/T + (4 VRW/(g T^1.5))²)/(Ω cos L)`.

use nalgebra::{DMatrix, DVector, Matrix3, UnitQuaternion, Vector3};
use taraz_imu::ImuSample;
use taraz_sins::skew;

use crate::aligner::{Aligner, Method, Start};
use crate::check::Checker;
use crate::coarse::{analytic_attitude_sigma, analytic_result, start_noise_cov};
use crate::config::AlignConfig;
use crate::error::AlignError;
use crate::result::AlignResult;
use crate::rot::nearest_rotation;

/// How `C_b0^n0` is solved from the vector pairs (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum InertialSolver {
    /// TRIAD on the pairs at T/2 and T.
    TwoVector,
    /// Optimal rotation over all epochs (Wahba / Davenport).
    Wahba,
    /// Polynomial fit of `V_b0(t)`, then TRIAD at T/2 and T (default).
    #[default]
    CurveFit,
}

/// Polynomial degree of the curve fit.
const FIT_DEGREE: usize = 4;
/// Polynomial degree of the latitude fit: three terms carry g, ω × g and ω × (ω × g); the
/// t⁴ term left out is Ω²|ω × g| T⁴/24, 4·10⁻⁵ of the t² term at 300 s (δL ≈ 0.004° at
/// 34°), while a fourth basis function would multiply the noise of a₂ several times.
const LAT_FIT_DEGREE: usize = 3;
/// Epoch spacing of the stored vector pairs, s.
const EPOCH_S: f64 = 1.0;

/// Streaming inertial-frame coarse aligner (an [`Aligner`]).
#[derive(Debug, Clone)]
pub struct InertialAligner {
    cfg: AlignConfig,
    solver: InertialSolver,
    checker: Checker,
    q_b_b0: UnitQuaternion<f64>,
    v_b0: Vector3<f64>,
    prev: Option<(Vector3<f64>, Vector3<f64>, Vector3<f64>)>,
    epochs: Vec<(f64, Vector3<f64>)>,
    next_epoch: f64,
    w_ie_n: Vector3<f64>,
    g_n: Vector3<f64>,
    latitude_free: bool,
}

/// The latitude estimated from the data ([`InertialAligner::latitude`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LatitudeEstimate {
    /// Geodetic latitude (rad, north positive).
    pub lat: f64,
    /// Its 1σ (rad): white noise propagated through the curve fit, the gyro-bias prior
    /// (σ_bg/(Ω sin L)) and the accelerometer-bias prior (σ_ba/g).
    pub sigma: f64,
}

impl InertialAligner {
    /// Aligner for `cfg` with `solver`.
    pub fn new(cfg: &AlignConfig, solver: InertialSolver) -> Result<Self, AlignError> {
        cfg.validate()?;
        Ok(Self {
            cfg: cfg.clone(),
            solver,
            checker: Checker::default(),
            q_b_b0: UnitQuaternion::identity(),
            v_b0: Vector3::zeros(),
            prev: None,
            epochs: Vec::new(),
            next_epoch: EPOCH_S,
            w_ie_n: cfg.earth.omega_ie_n(cfg.position.lat),
            g_n: cfg.earth.gravity_n(&cfg.position),
            latitude_free: false,
        })
    }

    /// The latitude-free variant: [`Self::solution`] and [`Aligner::finish`] use the
    /// latitude estimated from the data ([`Self::latitude`]) instead of
    /// `cfg.position.lat` (the height still sets |g|, which the attitude does not use).
    pub fn latitude_free(mut self) -> Self {
        self.latitude_free = true;
        self
    }

    /// The latitude from the data alone. In the frozen body frame b0 the apparent gravity
    /// turns about the Earth axis ω (in b0) at the Earth rate, on a cone of half-angle
    /// 90° − L (from the Earth axis to −g); the integrated specific force is
    /// `V_b0(t) = −(t I + t²/2 [ω×] + t³/6 [ω×]² + O(t⁴)) g_b0`, so the curve fit's
    /// coefficients a₁ = −g, a₂ = −ω × g / 2, a₃ = −ω × (ω × g) / 6 give
    /// Ω cos L = |ω × g| / |g| = 2|a₂|/|a₁| (|L| by acos, Ω the Earth rate) and the
    /// hemisphere from the sign of Ω sin L = 6 ê·a₃ / (Ω cos L |g|) (ê the unit vector of
    /// g × (ω × g), the horizontal part of ω). The σ: the white noise of the epochs (VRW
    /// random walk, and the ARW random walk of the gyro frame turning gravity) propagated
    /// through the fit, plus the biases: a gyro bias adds to Ω cos L (σ_bg/(Ω sin L)), an
    /// accelerometer bias tilts gravity (σ_ba/g). Weak near the equator (sin L → 0) and
    /// the poles (no horizontal Earth rate: the hemisphere and the heading are lost).
    pub fn latitude(&self) -> Result<LatitudeEstimate, AlignError> {
        self.checker.require(self.cfg.min_duration)?;
        if self.epochs.len() < 4 {
            return Err(AlignError::TooShort {
                samples: self.checker.index,
                duration: self.checker.duration(),
                min_duration: 4.0 * EPOCH_S,
            });
        }
        let (coef, t_end) = self.fit_degree(LAT_FIT_DEGREE)?;
        let omega = self.cfg.earth.omega_ie;
        let lat_of = |c: &DMatrix<f64>| -> Option<f64> {
            let a =
                |j: usize| Vector3::new(c[(j, 0)], c[(j, 1)], c[(j, 2)]) / t_end.powi(j as i32 + 1);
            let g = -a(0);
            let wxg = -a(1) * 2.0;
            let cos_l = (wxg.norm() / g.norm() / omega).min(1.0);
            let e = g.cross(&wxg).try_normalize(1e-300)?;
            // sign of Ω sin L = 6 ê·a₃ / (Ω cos L |g|): the hemisphere
            Some(cos_l.acos().copysign(e.dot(&a(2))))
        };
        let degenerate = || {
            AlignError::Degenerate(
                "latitude: the apparent gravity did not turn (polar site or log too short)".into(),
            )
        };
        let lat = lat_of(&coef).ok_or_else(degenerate)?;
        // white noise: Cov(V_i, V_j) = VRW² min(t_i, t_j) I + ARW² k₂(t_i, t_j) (g² I − g gᵀ),
        // k₂(s, t) = s² t/2 − s³/6 (s ≤ t), through coef = A⁺ Y
        let n = self.epochs.len();
        let a = DMatrix::from_fn(n, LAT_FIT_DEGREE, |k, j| {
            (self.epochs[k].0 / t_end).powi(j as i32 + 1)
        });
        let ata = (a.transpose() * &a).try_inverse().ok_or_else(degenerate)?;
        let pinv = ata * a.transpose();
        let k1 = DMatrix::from_fn(n, n, |i, j| self.epochs[i].0.min(self.epochs[j].0));
        let k2 = DMatrix::from_fn(n, n, |i, j| {
            let (x, y) = (self.epochs[i].0, self.epochs[j].0);
            let (lo, hi) = (x.min(y), x.max(y));
            lo * lo * hi / 2.0 - lo * lo * lo / 6.0
        });
        let s1 = &pinv * k1 * pinv.transpose();
        let s2 = &pinv * k2 * pinv.transpose();
        let vrw2 = self.cfg.noise.accel_vrw().max().powi(2);
        let arw2 = self.cfg.noise.gyro_arw().max().powi(2);
        let g_b = -Vector3::new(coef[(0, 0)], coef[(0, 1)], coef[(0, 2)]) / t_end;
        let perp = Matrix3::identity() * g_b.norm_squared() - g_b * g_b.transpose();
        // numerical gradient of L over the 4×3 coefficients (central differences)
        let h = 1e-7 * g_b.norm() * t_end;
        let mut grad = DMatrix::<f64>::zeros(LAT_FIT_DEGREE, 3);
        for j in 0..LAT_FIT_DEGREE {
            for c in 0..3 {
                let (mut up, mut dn) = (coef.clone(), coef.clone());
                up[(j, c)] += h;
                dn[(j, c)] -= h;
                let (lu, ld) = (
                    lat_of(&up).ok_or_else(degenerate)?,
                    lat_of(&dn).ok_or_else(degenerate)?,
                );
                grad[(j, c)] = (lu - ld) / (2.0 * h);
            }
        }
        let mut var = 0.0;
        for j in 0..LAT_FIT_DEGREE {
            for k in 0..LAT_FIT_DEGREE {
                for c in 0..3 {
                    for d in 0..3 {
                        let axis = if c == d { vrw2 * s1[(j, k)] } else { 0.0 };
                        let cov = axis + arw2 * s2[(j, k)] * perp[(c, d)];
                        var += grad[(j, c)] * cov * grad[(k, d)];
                    }
                }
            }
        }
        // a gyro bias adds to Ω cos L along the horizontal Earth rate (δL = −b_N/(Ω sin L));
        // an accelerometer bias tilts gravity in the meridian (δL = b_N/g)
        let sin_l = lat.sin().abs().max(1e-6);
        var += (self.cfg.priors.gyro_bias / (omega * sin_l)).powi(2)
            + (self.cfg.priors.accel_bias / g_b.norm()).powi(2);
        Ok(LatitudeEstimate {
            lat,
            sigma: var.sqrt(),
        })
    }

    /// This aligner with the Earth-rate and gravity vectors of latitude `lat`.
    fn at_latitude(&self, lat: f64) -> Self {
        let mut me = self.clone();
        let mut p = self.cfg.position;
        p.lat = lat;
        me.w_ie_n = self.cfg.earth.omega_ie_n(lat);
        me.g_n = self.cfg.earth.gravity_n(&p);
        me.latitude_free = false;
        me
    }

    /// `V_n0(t)`: the integrated apparent gravity in the frozen nav frame (closed form).
    pub fn gravity_velocity_n0(&self, t: f64) -> Vector3<f64> {
        let w = self.w_ie_n;
        let om = w.norm();
        let k = skew(&w);
        let x = om * t;
        // (1 − cos x)/Ω² and (x − sin x)/Ω³ by their series for small x (no cancellation)
        let (a, b) = if x.abs() < 1e-3 {
            (
                t * t * (0.5 - x * x / 24.0),
                t * t * t * (1.0 / 6.0 - x * x / 120.0),
            )
        } else {
            ((1.0 - x.cos()) / (om * om), (x - x.sin()) / (om * om * om))
        };
        -((Matrix3::identity() * t + k * a + k * k * b) * self.g_n)
    }

    /// `C_n^n0(t) = exp([ω_ie^n×] t)`.
    fn c_n_n0(&self, t: f64) -> Matrix3<f64> {
        taraz_sins::so3_exp(&(self.w_ie_n * t))
    }

    /// `C_b0^n0` from the stored epochs with the configured solver.
    pub fn initial_attitude(&self) -> Result<Matrix3<f64>, AlignError> {
        let n = self.epochs.len();
        if n < 4 {
            return Err(AlignError::TooShort {
                samples: self.checker.index,
                duration: self.checker.duration(),
                min_duration: 4.0 * EPOCH_S,
            });
        }
        let t_end = self.epochs[n - 1].0;
        let pair_at = |k: usize| (self.epochs[k].1, self.gravity_velocity_n0(self.epochs[k].0));
        match self.solver {
            InertialSolver::TwoVector => {
                let (b1, r1) = pair_at(n / 2 - 1);
                let (b2, r2) = pair_at(n - 1);
                triad(&b2, &b1, &r2, &r1)
            }
            InertialSolver::CurveFit => {
                let fit = self.fit()?;
                let t1 = self.epochs[n / 2 - 1].0;
                let b1 = eval_poly(&fit, t1);
                let b2 = eval_poly(&fit, t_end);
                triad(
                    &b2,
                    &b1,
                    &self.gravity_velocity_n0(t_end),
                    &self.gravity_velocity_n0(t1),
                )
            }
            InertialSolver::Wahba => {
                let mut b = Matrix3::zeros();
                for k in 0..n {
                    let (vb, vn) = pair_at(k);
                    let (nb, nn) = (vb.norm(), vn.norm());
                    if nb > 0.0 && nn > 0.0 {
                        b += (vn / nn) * (vb / nb).transpose();
                    }
                }
                nearest_rotation(&b).ok_or_else(|| {
                    AlignError::Degenerate("Wahba: the vector pairs do not span a rotation".into())
                })
            }
        }
    }

    /// Least-squares polynomial `V_b0(t) ≈ Σ_{j=1..4} a_j t^j`, per component (columns of
    /// the returned 4×3 coefficient matrix), time scaled by T for conditioning.
    fn fit(&self) -> Result<(DMatrix<f64>, f64), AlignError> {
        self.fit_degree(FIT_DEGREE)
    }

    /// [`Self::fit`] with polynomial degree `degree`.
    fn fit_degree(&self, degree: usize) -> Result<(DMatrix<f64>, f64), AlignError> {
        let n = self.epochs.len();
        let t_end = self.epochs[n - 1].0;
        let a = DMatrix::from_fn(n, degree, |k, j| {
            (self.epochs[k].0 / t_end).powi(j as i32 + 1)
        });
        let y = DMatrix::from_fn(n, 3, |k, c| self.epochs[k].1[c]);
        let svd = a.svd(true, true);
        let coef = svd
            .solve(&y, 1e-12)
            .map_err(|e| AlignError::Degenerate(format!("curve fit: {e}")))?;
        Ok((coef, t_end))
    }

    /// The alignment at the last sample: `C_b^n(T)`.
    pub fn solution(&self) -> Result<Matrix3<f64>, AlignError> {
        self.checker.require(self.cfg.min_duration)?;
        if self.latitude_free {
            return self.at_latitude(self.latitude()?.lat).solution();
        }
        let c_b0_n0 = self.initial_attitude()?;
        let t = self.checker.duration();
        let c = self.c_n_n0(t).transpose() * c_b0_n0 * self.q_b_b0.to_rotation_matrix().matrix();
        nearest_rotation(&c)
            .ok_or_else(|| AlignError::Degenerate("inertial alignment: no rotation".into()))
    }
}

fn eval_poly(fit: &(DMatrix<f64>, f64), t: f64) -> Vector3<f64> {
    let (coef, t_end) = fit;
    let x = t / t_end;
    let basis = DVector::from_fn(FIT_DEGREE, |j, _| x.powi(j as i32 + 1));
    Vector3::from_fn(|c, _| coef.column(c).dot(&basis))
}

/// TRIAD: the rotation `C` with `C b1 ∥ r1` exactly and `C b2` in the plane of `r1, r2`
/// (primary pair first).
fn triad(
    b1: &Vector3<f64>,
    b2: &Vector3<f64>,
    r1: &Vector3<f64>,
    r2: &Vector3<f64>,
) -> Result<Matrix3<f64>, AlignError> {
    let frame = |a: &Vector3<f64>, b: &Vector3<f64>| -> Option<Matrix3<f64>> {
        let x = a.try_normalize(1e-300)?;
        let y = a.cross(b).try_normalize(1e-300)?;
        let z = x.cross(&y);
        Some(Matrix3::from_columns(&[x, y, z]))
    };
    match (frame(b1, b2), frame(r1, r2)) {
        (Some(fb), Some(fr)) => Ok(fr * fb.transpose()),
        _ => Err(AlignError::Degenerate(
            "inertial alignment: the integrated specific force did not turn (log too short?)"
                .into(),
        )),
    }
}

impl Aligner for InertialAligner {
    fn method(&self) -> Method {
        Method::InertialCoarse
    }

    fn start_attitude(&self) -> Result<Start, AlignError> {
        self.checker.require(self.cfg.min_duration)?;
        Ok(Start {
            c_b_n: self.initial_attitude()?,
            noise_cov: start_noise_cov(&self.cfg, self.checker.duration(), true),
        })
    }

    fn push(&mut self, sample: &ImuSample) -> Result<(), AlignError> {
        let (dt, w, f) = self.checker.check(sample)?;
        if dt > 0.0 {
            // sample k is the mean rate over (t_{k−1}, t_k]: increments Δθ = ω dt,
            // Δv = f dt; two-sample coning, rotation compensation ½ Δθ × Δv
            let (dth, dv) = (w * dt, f * dt);
            let dth0 = self.prev.map_or(Vector3::zeros(), |p| p.2);
            let c_prev = self.q_b_b0;
            self.v_b0 += c_prev * (dv + dth.cross(&dv) * 0.5);
            self.q_b_b0 = c_prev * UnitQuaternion::from_scaled_axis(dth + dth0.cross(&dth) / 12.0);
            self.q_b_b0.renormalize();
            self.prev = Some((w, f, dth));
        }
        let t = self.checker.duration();
        if t >= self.next_epoch - 1e-9 {
            self.epochs.push((t, self.v_b0));
            self.next_epoch += EPOCH_S;
        }
        Ok(())
    }

    fn finish(&mut self) -> Result<AlignResult, AlignError> {
        let c = self.solution()?;
        let t = self.checker.duration();
        let mut s = analytic_attitude_sigma(&self.cfg, t);
        if self.latitude_free {
            // the analytic σ at the estimated latitude, plus: the nav frame's Earth
            // rotation over T, exp(ω_ie^n T), is off by Ω T (−sin L, 0, −cos L) δL, a north
            // (level) and a down (heading) error
            let l = self.latitude()?;
            let mut cfg = self.cfg.clone();
            cfg.position.lat = l.lat;
            s = analytic_attitude_sigma(&cfg, t);
            let wt = self.cfg.earth.omega_ie * t * l.sigma;
            s[0] = s[0].hypot(wt * l.lat.sin());
            s[2] = s[2].hypot(wt * l.lat.cos());
        }
        analytic_result(Method::InertialCoarse, &self.cfg, c, &s, &self.checker)
    }
}

/// The first-estimate linearisation point of the moving-base EKF
/// ([`crate::TraditionalAligner::moving_base`]): the start attitude carried along by the
/// *measured* gyro increments and the nav frame's Earth rotation,
/// `C_lin ← exp(−[ω_ie^n Δt ×]) C_lin exp([(α + β) ×])` once per covariance step (`α` the
/// summed increments of the step, `β` their recursive coning, as
/// `taraz_sins::ConingSculling`), independent of every filter estimate.
///
/// Linearising at the corrected nominal `Ĉ` instead makes the body-frame bias mapping
/// `C_b^n` in `F` turn with the filter's corrections — heading corrections, and the
/// nominal's drift at the error of the gyro-bias estimate — the fake rotation the static
/// aligner avoids with a constant `F` (docs/aligners.md). With the heading known to ±1 rad
/// (consumer-grade priors on the idling log) it took the level σ below the
/// accelerometer-bias floor and the level error to 4.7σ; carrying the point by the
/// *compensated* increments still let it turn at the bias-estimate error (up to the 10 °/h
/// prior). The measured increments carry the true motion plus the true bias, `b t` (a
/// navigation-grade 0.01 °/h: 3e-5° over 300 s). The coning sum of a 1-s step under the
/// moored ship's sway drops `O(|α|³) ≈ 5e-5` rad — immaterial for a linearisation point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct MotionLinearization {
    q_lin: UnitQuaternion<f64>,
    alpha: Vector3<f64>,
    beta: Vector3<f64>,
    last: Vector3<f64>,
    elapsed: f64,
    w_ie_n: Vector3<f64>,
}

impl MotionLinearization {
    /// Starts at `c_b_n` (the nominal's start attitude), Earth rate `w_ie_n` (rad/s, NED).
    pub(crate) fn new(c_b_n: &Matrix3<f64>, w_ie_n: Vector3<f64>) -> Self {
        let r = nalgebra::Rotation3::from_matrix(c_b_n);
        Self {
            q_lin: UnitQuaternion::from_rotation_matrix(&r),
            alpha: Vector3::zeros(),
            beta: Vector3::zeros(),
            last: Vector3::zeros(),
            elapsed: 0.0,
            w_ie_n,
        }
    }

    /// One measured gyro increment `dtheta` (rad) over `dt` (s).
    #[inline]
    pub(crate) fn add(&mut self, dtheta: &Vector3<f64>, dt: f64) {
        self.beta += 0.5 * (self.alpha + self.last / 6.0).cross(dtheta);
        self.alpha += dtheta;
        self.last = *dtheta;
        self.elapsed += dt;
    }

    /// At a covariance step: the linearisation point C_b^n now.
    pub(crate) fn point(&mut self) -> Matrix3<f64> {
        let nav = UnitQuaternion::from_scaled_axis(-self.w_ie_n * self.elapsed);
        let body = UnitQuaternion::from_scaled_axis(self.alpha + self.beta);
        self.q_lin = nav * self.q_lin * body;
        self.q_lin.renormalize();
        self.alpha = Vector3::zeros();
        self.beta = Vector3::zeros();
        self.elapsed = 0.0;
        self.q_lin.to_rotation_matrix().into_inner()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// At rest the measured increments are `Cᵀ ω_ie^n dt` and the point stays put (an hour
    /// at 100 Hz, steps of 1 s: rounding only); a constant body rate about one axis is
    /// followed: `exp(−ζ) C₀ exp(ω T)`.
    #[test]
    fn follows_the_measured_motion() {
        let w = Vector3::new(5e-5, 0.0, -5e-5);
        let c0 = taraz_sins::so3_exp(&Vector3::new(0.01, -0.02, 1.0));
        let mut m = MotionLinearization::new(&c0, w);
        let inc = c0.transpose() * w * 0.01;
        for _ in 0..3600 {
            for _ in 0..100 {
                m.add(&inc, 0.01);
            }
            m.point();
        }
        assert!((m.point() - c0).amax() < 1e-12);
        let mut m = MotionLinearization::new(&c0, w);
        let rate = Vector3::new(0.02, -0.01, 0.03);
        for _ in 0..100 {
            m.add(&(rate * 0.01), 0.01);
        }
        let expect = taraz_sins::so3_exp(&(-w)) * c0 * taraz_sins::so3_exp(&rate);
        assert!((m.point() - expect).amax() < 1e-15);
    }
}
