//! Two-position (multi-position) alignment: static positions joined by turns (PSINS
//! `alignsbtp`), solved analytically from the positions' means.
//!
//! At one position the east gyro bias is indistinguishable from a heading error (yaw
//! error −b_gE/(Ω cos L), ≈ 7° for 1.4 °/h east at 45°) and the horizontal accelerometer
//! biases from tilt. Turning the unit about the vertical between two static periods keeps
//! the body-frame biases but flips their nav-frame projection, so the two positions'
//! means separate them: for a 180° turn the half-sum of the (transported) gyro means is
//! the Earth rate (heading) and the half-difference the horizontal bias.
//!
//! **Model.** `taraz_imu::detect::detect_static` finds the quiet spans; spans of at least
//! `min_duration` (trimmed by [`EDGE_TRIM_S`] on the sides that do not touch the ends of
//! the log) are positions, and the first and the last of them are used (one span: the
//! static solution). Position k has means ω̄_k, f̄_k over T_k seconds; with C_k = C_b^n,
//!
//! ```text
//! ω̄_k = C_kᵀ ω_ie^n + b_g + w_k,   f̄_k = −C_kᵀ g^n + b_a + v_k,
//! cov w_k = ARW²/T_k,  cov v_k = VRW²/T_k   (per axis)
//! C_2 = exp([n×]) Eᵀ C_1 Q(b_g),   E = exp([ω_ie^n×] Δt)   (nav frame turning with the Earth)
//! ```
//!
//! where Q = C_{b_2}^{b_1} is the gyros' integral (bias-compensated, two-sample coning)
//! from the end of position 1 to the start of position 2, Δt that interval, and n the
//! rotation error the gyro white noise leaves in Q, a nuisance parameter with prior
//! covariance ∫ C_b^n diag(ARW²) C_n^b dt (ARW² Δt I: 0.03 °/√h over 23 s is 4·10⁻⁵ rad,
//! eight times the level σ one position's accelerometer means give, so it, not the
//! accelerometer noise, sets the horizontal accelerometer-bias σ: ≈ 20 µg here). The
//! parameters are p = (ε_1, δb_a, δb_g, n) about the current estimate (C_1 = exp([ε_1×])
//! Ĉ_1, b = b̂ + δb). The attitude error of position 2 is ε_2 = Eᵀ ε_1 − Ĉ_2 M δb_g + n
//! with M = ∫ C_{b(t)}^{b_2} dt over the transport (the gyro bias during the turn rotates
//! position 2; Q is re-integrated with b̂_g at every iteration). Linearised,
//!
//! ```text
//! ∂ω̄_k/∂p = Ĉ_kᵀ [ω_ie^n×] S_k + [0 0 I 0],   ∂f̄_k/∂p = −Ĉ_kᵀ [g^n×] S_k + [0 I 0 0],
//! S_1 = [I 0 0 0],   S_2 = ∂ε_2/∂p = [Eᵀ, 0, −Ĉ_2 M, I]
//! ```
//!
//! The maximum a-posteriori solution with the priors (biases zero-mean with σ from
//! [`crate::Priors`], n as above; in the known-attitude mode also the reference as a prior
//! on C_1) is found by Gauss–Newton from the coarse (TRIAD) solution of position 1; its
//! covariance is the inverse information `Λ⁻¹`, `Λ = Σ H_kᵀ W_k H_k + P₀⁻¹`. With one
//! position the model is the static one: the heading σ is the floor σ_bg/(Ω cos L) of the
//! prior and the horizontal biases come out flagged unobservable.
//!
//! **Result.** The attitude at the *last* sample (position 2 transported to the end by
//! the gyros; ε_end = E_endᵀ ε_2 − Ĉ_end M_end δb_g + n_end), the biases with their
//! covariance and the posterior/prior observability flags. The diagnostics count the
//! positions as updates; `nis_mean` is the measurement χ² at the solution per position
//! (dof 6; its expectation is below 6 because the parameters were fitted to the data).
//!
//! Not modelled: scale-factor and misalignment errors (a turn multiplies them by the
//! turn rate: 100 ppm of scale on a 180° turn is 3·10⁻⁴ rad of heading), positions beyond
//! the first and the last (their transports would share samples with the means).

use nalgebra::{Matrix3, SMatrix, SVector, UnitQuaternion, Vector3};
use taraz_imu::detect::{detect_static, DetectorOptions};
use taraz_imu::{ImuLog, ImuMeta, ImuSample};
use taraz_sins::{so3_exp, so3_log};

use crate::aligner::{Aligner, Method};
use crate::check::Checker;
use crate::coarse::coarse_align;
use crate::config::{AlignConfig, Mode};
use crate::error::AlignError;
use crate::result::{observability_flags, AlignResult, AttitudeEstimate, Diagnostics};
use crate::rot::skew;

/// Seconds dropped at the inner ends of every quiet span: a safeguard in case the
/// detector's 1-s windows reach into the smooth start of a turn (angle ∝ t³). In the
/// tests the detector alone already stops short of the turns (a zero trim passes too).
pub const EDGE_TRIM_S: f64 = 1.0;
/// Gauss–Newton iterations at most.
const MAX_ITERATIONS: usize = 30;
/// Convergence: attitude step below this (rad).
const STEP_TOL: f64 = 1e-11;

type Mat9 = SMatrix<f64, 9, 9>;
type Mat12 = SMatrix<f64, 12, 12>;
type Vec12 = SVector<f64, 12>;
type Mat3x12 = SMatrix<f64, 3, 12>;

/// One static position: sample range and means.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Position {
    /// First sample index.
    pub first: usize,
    /// One past the last sample index.
    pub end: usize,
    /// Duration (s) the means cover.
    pub duration: f64,
    /// Mean gyro output (rad/s, body).
    pub mean_gyro: Vector3<f64>,
    /// Mean accelerometer output (m/s², body).
    pub mean_accel: Vector3<f64>,
}

/// The gyros' integral over samples `from..to`: Q = C_{b(end)}^{b(start)},
/// M = ∫ C_{b(t)}^{b(end)} dt, the covariance of the rotation error the gyro white noise
/// leaves (body at the end, rad²: ∫ C_{b(t)}^{b(end)} diag(ARW²) C_{b(t)}^{b(end)}ᵀ dt)
/// and the elapsed time.
struct Transport {
    q: Matrix3<f64>,
    m: Matrix3<f64>,
    noise: Matrix3<f64>,
    dt: f64,
}

fn transport(
    samples: &[ImuSample],
    from: usize,
    to: usize,
    b_g: &Vector3<f64>,
    arw2: &Matrix3<f64>,
) -> Transport {
    let mut q = UnitQuaternion::identity();
    let mut sum = Matrix3::zeros();
    let mut noise = Matrix3::zeros();
    let mut total = 0.0;
    let mut prev = Vector3::zeros();
    for j in from.max(1)..to {
        let dt = samples[j].t - samples[j - 1].t;
        let dth = (samples[j].gyro - b_g) * dt;
        q *= UnitQuaternion::from_scaled_axis(dth + prev.cross(&dth) / 12.0);
        q.renormalize();
        prev = dth;
        // ∫ C_{b(t)}^{b1} dt, midpoint of each sample
        let half = q * UnitQuaternion::from_scaled_axis(-dth * 0.5);
        let r = *half.to_rotation_matrix().matrix();
        sum += r * dt;
        noise += r * arw2 * r.transpose() * dt;
        total += dt;
    }
    let qm = *q.to_rotation_matrix().matrix();
    Transport {
        q: qm,
        m: qm.transpose() * sum,
        noise: qm.transpose() * noise * qm,
        dt: total,
    }
}

/// The two-position aligner: buffers the samples, then (in [`Aligner::finish`]) detects
/// the static positions and solves the model of the module docs.
#[derive(Debug, Clone)]
pub struct TwoPositionAligner {
    cfg: AlignConfig,
    checker: Checker,
    samples: Vec<ImuSample>,
}

/// The solution before it becomes an [`AlignResult`].
#[derive(Debug, Clone, PartialEq)]
pub struct TwoPositionSolution {
    /// The positions used.
    pub positions: Vec<Position>,
    /// C_b^n of position 1.
    pub c_first: Matrix3<f64>,
    /// C_b^n at the last sample.
    pub c_end: Matrix3<f64>,
    /// Covariance (NED, rad²) of the attitude error at the last sample.
    pub cov_end: Matrix3<f64>,
    /// [b_a; b_g] (body, SI).
    pub bias: SVector<f64, 6>,
    /// Posterior covariance of (ε_1, b_a, b_g) (the transport noise n marginalised).
    pub cov: Mat9,
    /// Measurement χ² at the solution (6 per position).
    pub chi2: f64,
    /// Gauss–Newton iterations used.
    pub iterations: usize,
}

impl TwoPositionAligner {
    /// Aligner for `cfg`. Known-attitude mode: the reference is taken as the attitude of
    /// the first position (the log must start at rest) and enters as a prior of σ `sigma`.
    pub fn new(cfg: &AlignConfig) -> Result<Self, AlignError> {
        cfg.validate()?;
        Ok(Self {
            cfg: cfg.clone(),
            checker: Checker::default(),
            samples: Vec::new(),
        })
    }

    /// The static positions of the samples pushed so far: quiet spans of the static
    /// detector at least `min_duration` long after trimming [`EDGE_TRIM_S`] at the ends
    /// that do not touch the ends of the log.
    pub fn positions(&self) -> Result<Vec<Position>, AlignError> {
        self.checker.require(self.cfg.min_duration)?;
        let s = &self.samples;
        let n = s.len();
        let dt = (s[n - 1].t - s[0].t) / (n - 1) as f64;
        let log = ImuLog {
            samples: s.clone(),
            dt,
            meta: ImuMeta::default(),
        };
        let report = detect_static(&log, &DetectorOptions::default())
            .map_err(|e| AlignError::Imu(e.to_string()))?;
        let trim = (EDGE_TRIM_S / dt).round() as usize;
        let mut out = Vec::new();
        for q in &report.quiet {
            // a span that touches the ends of the log needs no trim there
            let first = if q.first == 0 { 0 } else { q.first + trim };
            let end = if q.end >= n {
                n
            } else {
                q.end.saturating_sub(trim)
            };
            if end <= first + 1 {
                continue;
            }
            // the first sample of the log has no interval of its own: its rate covers the
            // time before the log; fine for a mean.
            let duration = s[end - 1].t - s[first].t + dt;
            if duration < self.cfg.min_duration {
                continue;
            }
            let k = (end - first) as f64;
            let (mut w, mut f) = (Vector3::zeros(), Vector3::zeros());
            for x in &s[first..end] {
                w += x.gyro;
                f += x.accel;
            }
            out.push(Position {
                first,
                end,
                duration,
                mean_gyro: w / k,
                mean_accel: f / k,
            });
        }
        if out.is_empty() {
            return Err(AlignError::Degenerate(format!(
                "the static detector found no quiet span of at least {} s",
                self.cfg.min_duration
            )));
        }
        Ok(out)
    }

    /// Solves the model of the module docs over the samples pushed so far, with the first
    /// and the last of [`Self::positions`] (one position: the static solution).
    pub fn solve(&self) -> Result<TwoPositionSolution, AlignError> {
        let mut positions = self.positions()?;
        if positions.len() > 2 {
            let last = positions[positions.len() - 1];
            positions.truncate(1);
            positions.push(last);
        }
        let cfg = &self.cfg;
        let s = &self.samples;
        let g_n = cfg.earth.gravity_n(&cfg.position);
        let w_n = cfg.earth.omega_ie_n(cfg.position.lat);
        let (arw, vrw) = (cfg.noise.gyro_arw(), cfg.noise.accel_vrw());
        let arw2 = Matrix3::from_diagonal(&arw.component_mul(&arw));
        let p1 = positions[0];
        let second = positions.get(1).copied();
        let mut c1 = match &cfg.mode {
            Mode::KnownAttitude { reference, .. } => *reference,
            Mode::UnknownAttitude => {
                coarse_align(
                    &p1.mean_accel,
                    &p1.mean_gyro,
                    cfg.position.lat,
                    g_n[2],
                    cfg.earth.omega_ie,
                    cfg.coarse_method,
                )?
                .c_b_n
            }
        };
        let mut x = Vec12::zeros(); // [·, b_a, b_g, n]: the ε slot stays zero (in c1)
        let mut prior_info = Mat12::zeros();
        for i in 0..3 {
            prior_info[(3 + i, 3 + i)] = cfg.priors.accel_bias.powi(-2);
            prior_info[(6 + i, 6 + i)] = cfg.priors.gyro_bias.powi(-2);
        }
        let reference = match &cfg.mode {
            Mode::KnownAttitude { reference, sigma } => {
                for i in 0..3 {
                    prior_info[(i, i)] = sigma.powi(-2);
                }
                Some(*reference)
            }
            Mode::UnknownAttitude => None,
        };
        let e_of = |dt: f64| so3_exp(&(w_n * dt));

        // position k: C_k and S_k = ∂ε_k/∂p at the current estimate, and the covariance
        // of the transport noise n (nav, rad²)
        let at = |c1: &Matrix3<f64>, x: &Vec12, p: &Position| {
            let mut sk = Mat3x12::zeros();
            sk.fixed_view_mut::<3, 3>(0, 0)
                .copy_from(&Matrix3::identity());
            if p.first == p1.first {
                return (*c1, sk, Matrix3::identity());
            }
            let b_g = x.fixed_rows::<3>(6).into_owned();
            let n = x.fixed_rows::<3>(9).into_owned();
            let tr = transport(s, p1.end, p.first, &b_g, &arw2);
            let ek = e_of(tr.dt);
            let ck = so3_exp(&n) * ek.transpose() * c1 * tr.q;
            sk.fixed_view_mut::<3, 3>(0, 0).copy_from(&ek.transpose());
            sk.fixed_view_mut::<3, 3>(0, 6).copy_from(&(-(ck * tr.m)));
            sk.fixed_view_mut::<3, 3>(0, 9)
                .copy_from(&Matrix3::identity());
            (ck, sk, ck * tr.noise * ck.transpose())
        };

        // normal equations at the current estimate: (Λ, rhs, χ² of the measurements)
        let normal = |c1: &Matrix3<f64>, x: &Vec12| -> Result<(Mat12, Vec12, f64), AlignError> {
            let mut lam = prior_info;
            if let Some(p2) = &second {
                let (_, _, nk) = at(c1, x, p2);
                let ni = nk.try_inverse().ok_or_else(|| {
                    AlignError::Degenerate("two-position: zero transport noise".into())
                })?;
                lam.fixed_view_mut::<3, 3>(9, 9).copy_from(&ni);
            } else {
                // no transport: n is decoupled, any prior
                lam.fixed_view_mut::<3, 3>(9, 9)
                    .copy_from(&Matrix3::identity());
            }
            let mut rhs = -(lam * x);
            if let Some(r) = &reference {
                let e_ref = so3_log(&(r * c1.transpose()))?;
                for i in 0..3 {
                    rhs[i] += prior_info[(i, i)] * e_ref[i];
                }
            }
            let b_a = x.fixed_rows::<3>(3).into_owned();
            let b_g = x.fixed_rows::<3>(6).into_owned();
            let mut chi2 = 0.0;
            for p in &positions {
                let (ck, sk, _) = at(c1, x, p);
                let ct = ck.transpose();
                let mut hw = ct * skew(&w_n) * sk;
                let mut hf = -(ct * skew(&g_n)) * sk;
                for i in 0..3 {
                    hw[(i, 6 + i)] += 1.0;
                    hf[(i, 3 + i)] += 1.0;
                }
                let rw = p.mean_gyro - (ct * w_n + b_g);
                let rf = p.mean_accel - (-(ct * g_n) + b_a);
                let ww = arw.map(|a| p.duration / (a * a));
                let wf = vrw.map(|v| p.duration / (v * v));
                let (dw, df) = (Matrix3::from_diagonal(&ww), Matrix3::from_diagonal(&wf));
                lam += hw.transpose() * dw * hw + hf.transpose() * df * hf;
                rhs += hw.transpose() * dw * rw + hf.transpose() * df * rf;
                chi2 += rw.component_mul(&rw).dot(&ww) + rf.component_mul(&rf).dot(&wf);
            }
            Ok((lam, rhs, chi2))
        };
        let singular = || AlignError::Degenerate("two-position: singular information".into());

        let mut iterations = 0;
        loop {
            let (lam, rhs, _) = normal(&c1, &x)?;
            let dx = lam.cholesky().ok_or_else(singular)?.solve(&rhs);
            if !dx.iter().all(|v| v.is_finite()) {
                return Err(AlignError::NonFinite { index: None });
            }
            let de = dx.fixed_rows::<3>(0).into_owned();
            c1 = so3_exp(&de) * c1;
            for i in 3..12 {
                x[i] += dx[i];
            }
            iterations += 1;
            if de.norm() < STEP_TOL || iterations >= MAX_ITERATIONS {
                break;
            }
        }
        let (lam, _, chi2) = normal(&c1, &x)?;
        let cov = lam.cholesky().ok_or_else(singular)?.inverse();

        // the last position, then the gyros to the last sample
        let last = positions[positions.len() - 1];
        let (c_k, s_k, _) = at(&c1, &x, &last);
        let b_g = x.fixed_rows::<3>(6).into_owned();
        let tr = transport(s, last.end, s.len(), &b_g, &arw2);
        let e_end = e_of(tr.dt);
        let c_end = e_end.transpose() * c_k * tr.q;
        let mut s_end = e_end.transpose() * s_k;
        let bias_term = -(c_end * tr.m);
        for r in 0..3 {
            for c in 0..3 {
                s_end[(r, 6 + c)] += bias_term[(r, c)];
            }
        }
        let cov_end = s_end * cov * s_end.transpose() + c_end * tr.noise * c_end.transpose();
        Ok(TwoPositionSolution {
            positions,
            c_first: c1,
            c_end,
            cov_end,
            bias: x.fixed_rows::<6>(3).into_owned(),
            cov: cov.fixed_view::<9, 9>(0, 0).into_owned(),
            chi2,
            iterations,
        })
    }
}

impl Aligner for TwoPositionAligner {
    fn method(&self) -> Method {
        Method::TwoPosition
    }

    fn push(&mut self, sample: &ImuSample) -> Result<(), AlignError> {
        self.checker.check(sample)?;
        self.samples.push(*sample);
        Ok(())
    }

    fn finish(&mut self) -> Result<AlignResult, AlignError> {
        let sol = self.solve()?;
        let bias_cov = sol.cov.fixed_view::<6, 6>(3, 3).into_owned();
        let k = sol.positions.len();
        Ok(AlignResult {
            method: Method::TwoPosition,
            mode: self.cfg.mode.name(),
            attitude: AttitudeEstimate::new(sol.c_end, sol.cov_end)?,
            accel_bias: sol.bias.fixed_rows::<3>(0).into_owned(),
            gyro_bias: sol.bias.fixed_rows::<3>(3).into_owned(),
            bias_cov,
            observability: observability_flags(
                &bias_cov,
                &self.cfg.bias_prior_sigma(),
                self.cfg.unobservable_ratio,
            ),
            history: None,
            diagnostics: Diagnostics {
                updates: k,
                nis_mean: sol.chi2 / k as f64,
                nis_dof: 6,
                samples: self.checker.index,
                duration: self.checker.duration(),
                input_static: None,
                span_start: 0.0,
                consistency: crate::result::Consistency {
                    nis_band: {
                        let dof = (6 * k.max(1)) as f64;
                        let q = |p: f64| {
                            taraz_filter::chi2_quantile(p, dof)
                                .map_or(f64::NAN, |x| x / k.max(1) as f64)
                        };
                        (q(0.0005), q(0.9995))
                    },
                    whiteness_lag1: 0.0,
                    innovation_pairs: 0,
                },
            },
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// M = ∫ C_{b(t)}^{b(end)} dt is the transport's sensitivity to the gyro bias:
    /// Q(b + δ) = Q(b) exp(−[M δ×]) to first order. Checked by finite differences on a
    /// 20-s turn of 180° about a tilted axis plus a constant rate (δ = 1 °/h: the
    /// second-order remainder is ~|M δ|² ≈ 1e-8 rad against |M δ| ≈ 1e-4 rad).
    #[test]
    fn bias_sensitivity_of_the_transport() {
        let dt = 0.01;
        let axis = Vector3::new(0.1, -0.05, 1.0).normalize();
        let samples: Vec<ImuSample> = (0..2001)
            .map(|k| {
                let u = k as f64 / 2000.0;
                let rate =
                    std::f64::consts::PI / 20.0 * (1.0 - (2.0 * std::f64::consts::PI * u).cos());
                ImuSample {
                    t: k as f64 * dt,
                    gyro: axis * rate + Vector3::new(3e-5, -2e-5, 4e-5),
                    accel: Vector3::new(0.0, 0.0, -9.8),
                }
            })
            .collect();
        let b = Vector3::new(1e-6, -2e-6, 5e-7);
        let a2 = Matrix3::identity() * 1e-12;
        let base = transport(&samples, 1, samples.len(), &b, &a2);
        assert!((base.dt - 20.0).abs() < 1e-9);
        for i in 0..3 {
            let mut d = Vector3::zeros();
            d[i] = 4.85e-6; // 1 °/h
            let moved = transport(&samples, 1, samples.len(), &(b + d), &a2);
            let got = so3_log(&(base.q.transpose() * moved.q)).unwrap();
            let want = -(base.m * d);
            assert!(
                (got - want).norm() < 1e-3 * want.norm(),
                "axis {i}: {got:?} vs {want:?}"
            );
        }
        // the ARW covariance of a rotation-invariant (isotropic) density is ARW² Δt I
        assert!((base.noise - Matrix3::identity() * 20e-12).norm() < 1e-20);
    }
}
