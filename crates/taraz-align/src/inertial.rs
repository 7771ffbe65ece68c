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
        })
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
        let n = self.epochs.len();
        let t_end = self.epochs[n - 1].0;
        let a = DMatrix::from_fn(n, FIT_DEGREE, |k, j| {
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
        let s = analytic_attitude_sigma(&self.cfg, self.checker.duration());
        analytic_result(Method::InertialCoarse, &self.cfg, c, &s, &self.checker)
    }
}
