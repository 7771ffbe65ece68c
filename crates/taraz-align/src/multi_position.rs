//! Multi-position alignment: every static position of the log, chained through the turns
//! by the gyros, solved together from the positions' means (the N-position form of
//! [`crate::two_position`]; equations in docs/aligners.md).
//!
//! Parameters p = (ε_1, δb_a, δb_g, n_2 … n_N) about the current estimate: ε_1 the
//! attitude error of position 1 (C_1 = exp([ε_1×]) Ĉ_1), the bias corrections, and n_k the
//! rotation error the gyro white noise leaves in the transport from position k−1 to k
//! (prior covariance ∫ C_b^n diag(ARW²) C_n^b dt over that gap). Position k follows from
//! position k−1 by
//!
//! ```text
//! C_k = exp([n_k×]) E_kᵀ C_{k−1} Q_k(b_g),   E_k = exp([ω_ie^n×] Δt_k)
//! ε_k = E_kᵀ ε_{k−1} − Ĉ_k M_k δb_g + n_k      (S_k = ∂ε_k/∂p, S_1 = [I 0 …])
//! ```
//!
//! with Q_k, M_k the gyros' integral over the gap and its bias sensitivity (see
//! [`crate::two_position`]). The gaps and the positions share no samples, so the position
//! means (white noise ARW²/T_k, VRW²/T_k per axis) and the n_k are independent. The
//! maximum a-posteriori solution (bias priors from [`crate::Priors`]; a reference prior on
//! C_1 in the known-attitude mode) is found by Gauss–Newton; its covariance is the inverse
//! information. Each position's attitude is reported with `S_k Λ⁻¹ S_kᵀ`, the attitude at
//! the last sample with the gyros' transport from the last position.
//!
//! [`structural_observability`] runs taraz-filter's observability analysis on the stacked
//! position Jacobians (constant parameters: F = 0) to say which of (ε, b_a, b_g) the
//! positions determine at all.

use nalgebra::{DMatrix, DVector, Matrix3, Matrix3xX, UnitQuaternion, Vector3};
use taraz_imu::detect::{detect_static, DetectorOptions};
use taraz_imu::{ImuLog, ImuMeta, ImuSample};
use taraz_sins::{so3_exp, so3_log};

use crate::aligner::{Aligner, Method};
use crate::check::Checker;
use crate::coarse::coarse_align;
use crate::config::{AlignConfig, Mode};
use crate::error::AlignError;
use crate::result::{observability_flags, AlignResult, AttitudeEstimate, Consistency, Diagnostics};
use crate::rot::skew;

/// Seconds dropped at the inner ends of every quiet span: a safeguard in case the
/// detector's 1-s windows reach into the smooth start of a turn (angle ∝ t³). In the
/// tests the detector alone already stops short of the turns (a zero trim passes too).
pub const EDGE_TRIM_S: f64 = 1.0;
/// Gauss–Newton iterations at most.
const MAX_ITERATIONS: usize = 30;
/// Convergence: attitude step below this (rad).
const STEP_TOL: f64 = 1e-11;

/// A parameter counts as structurally observable when less than this part of it lies
/// outside the observable subspace (a tenth: at most 10 % of its prior can hide there).
pub const HIDDEN_LIMIT: f64 = 0.1;

/// Names of the structural parameters (ε NED, b_a, b_g body) in
/// [`StructuralObservability`].
pub const PARAMETER_NAMES: [&str; 9] = [
    "eps_n", "eps_e", "eps_d", "b_ax", "b_ay", "b_az", "b_gx", "b_gy", "b_gz",
];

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

/// The attitude of one static position.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PositionAttitude {
    /// Start and end of the span the means cover (s, relative to the first sample).
    pub span: (f64, f64),
    /// C_b^n of the position with the covariance of its error (NED, rad²).
    pub attitude: AttitudeEstimate,
}

/// Which parameters the positions determine (taraz-filter's observability analysis of
/// the stacked position Jacobians, F = 0), in the order of [`PARAMETER_NAMES`].
#[derive(Debug, Clone, PartialEq)]
pub struct StructuralObservability {
    /// Rank of the stacked Jacobian (9: everything observable).
    pub rank: usize,
    /// Per parameter, the length of its prior-scaled unit vector outside the observable
    /// subspace: 0 determined by the positions, 1 not at all (a body-frame bias that is
    /// horizontal up to a tilt of 0.5° shows ~0.01).
    pub hidden: [f64; 9],
    /// Per parameter: `hidden` below [`HIDDEN_LIMIT`].
    pub observable: [bool; 9],
    /// The unobservable directions as named combinations (e.g. `eps_d + 0.6 b_gx …`).
    pub unobservable: Vec<String>,
}

/// The gyros' integral over samples `from..to`: Q = C_{b(end)}^{b(start)},
/// M = ∫ C_{b(t)}^{b(end)} dt, the covariance of the rotation error the gyro white noise
/// leaves (body at the end, rad²: ∫ C_{b(t)}^{b(end)} diag(ARW²) C_{b(t)}^{b(end)}ᵀ dt)
/// and the elapsed time.
pub(crate) struct Transport {
    pub q: Matrix3<f64>,
    pub m: Matrix3<f64>,
    pub noise: Matrix3<f64>,
    pub dt: f64,
}

pub(crate) fn transport(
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

/// The static positions of `samples`: quiet spans of the static detector at least
/// `cfg.min_duration` long after trimming [`EDGE_TRIM_S`] at the ends that do not touch
/// the ends of the log.
pub fn find_positions(
    cfg: &AlignConfig,
    samples: &[ImuSample],
) -> Result<Vec<Position>, AlignError> {
    let s = samples;
    let n = s.len();
    if n < 2 {
        return Err(AlignError::TooShort {
            samples: n,
            duration: 0.0,
            min_duration: cfg.min_duration,
        });
    }
    let dt = (s[n - 1].t - s[0].t) / (n - 1) as f64;
    let log = ImuLog {
        samples: s.to_vec(),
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
        if duration < cfg.min_duration {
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
            cfg.min_duration
        )));
    }
    Ok(out)
}

/// The solution of the position model before it becomes an [`AlignResult`].
#[derive(Debug, Clone, PartialEq)]
pub struct PositionSolution {
    /// The positions used.
    pub positions: Vec<Position>,
    /// C_b^n of position 1.
    pub c_first: Matrix3<f64>,
    /// C_b^n and error covariance (NED, rad²) of every position, in order.
    pub attitudes: Vec<(Matrix3<f64>, Matrix3<f64>)>,
    /// C_b^n at the last sample.
    pub c_end: Matrix3<f64>,
    /// Covariance (NED, rad²) of the attitude error at the last sample.
    pub cov_end: Matrix3<f64>,
    /// [b_a; b_g] (body, SI).
    pub bias: nalgebra::SVector<f64, 6>,
    /// Posterior covariance of (ε_1, b_a, b_g) (the transport noise marginalised).
    pub cov: nalgebra::SMatrix<f64, 9, 9>,
    /// Measurement χ² at the solution (6 per position).
    pub chi2: f64,
    /// Gauss–Newton iterations used.
    pub iterations: usize,
    /// Which of (ε, b_a, b_g) the positions determine.
    pub structure: StructuralObservability,
}

/// Solves the position model of the module docs for `positions` (in time order, disjoint)
/// of `samples`.
pub fn solve_positions(
    cfg: &AlignConfig,
    samples: &[ImuSample],
    positions: &[Position],
) -> Result<PositionSolution, AlignError> {
    let np = positions.len();
    if np == 0 {
        return Err(AlignError::Degenerate("no static position".into()));
    }
    if positions.windows(2).any(|w| w[1].first < w[0].end) {
        return Err(AlignError::Degenerate(
            "positions overlap or are out of order".into(),
        ));
    }
    let dim = 9 + 3 * (np - 1);
    let s = samples;
    let g_n = cfg.earth.gravity_n(&cfg.position);
    let w_n = cfg.earth.omega_ie_n(cfg.position.lat);
    let (arw, vrw) = (cfg.noise.gyro_arw(), cfg.noise.accel_vrw());
    let arw2 = Matrix3::from_diagonal(&arw.component_mul(&arw));
    let p1 = positions[0];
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
    // [ε slot (stays zero: it lives in c1), b_a, b_g, n_2 … n_N]
    let mut x = DVector::<f64>::zeros(dim);
    let mut prior_info = DMatrix::<f64>::zeros(dim, dim);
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

    // every position: C_k, S_k = ∂ε_k/∂p (3×dim), and the nav-frame covariance of the
    // transport noise n_k of its gap (identity for position 1: no gap)
    let chain = |c1: &Matrix3<f64>, x: &DVector<f64>| {
        let b_g = x.fixed_rows::<3>(6).into_owned();
        let mut out: Vec<(Matrix3<f64>, Matrix3xX<f64>, Matrix3<f64>)> = Vec::with_capacity(np);
        let mut sk = Matrix3xX::<f64>::zeros(dim);
        sk.view_mut((0, 0), (3, 3)).copy_from(&Matrix3::identity());
        out.push((*c1, sk, Matrix3::identity()));
        for k in 1..np {
            let (c_prev, s_prev, _) = &out[k - 1];
            let n = x.fixed_rows::<3>(9 + 3 * (k - 1)).into_owned();
            let tr = transport(s, positions[k - 1].end, positions[k].first, &b_g, &arw2);
            let ek = e_of(tr.dt);
            let ck = so3_exp(&n) * ek.transpose() * c_prev * tr.q;
            let mut sk = ek.transpose() * s_prev;
            let bias_term = -(ck * tr.m);
            for r in 0..3 {
                for c in 0..3 {
                    sk[(r, 6 + c)] += bias_term[(r, c)];
                }
                sk[(r, 9 + 3 * (k - 1) + r)] += 1.0;
            }
            out.push((ck, sk, ck * tr.noise * ck.transpose()));
        }
        out
    };

    // position k's measurement Jacobian (6×dim) and residual
    let measurement = |ck: &Matrix3<f64>, sk: &Matrix3xX<f64>, x: &DVector<f64>, p: &Position| {
        let ct = ck.transpose();
        let mut h = DMatrix::<f64>::zeros(6, dim);
        let hw = ct * skew(&w_n) * sk;
        let hf = -(ct * skew(&g_n)) * sk;
        h.view_mut((0, 0), (3, dim)).copy_from(&hw);
        h.view_mut((3, 0), (3, dim)).copy_from(&hf);
        for i in 0..3 {
            h[(i, 6 + i)] += 1.0;
            h[(3 + i, 3 + i)] += 1.0;
        }
        let b_a = x.fixed_rows::<3>(3).into_owned();
        let b_g = x.fixed_rows::<3>(6).into_owned();
        let rw = p.mean_gyro - (ct * w_n + b_g);
        let rf = p.mean_accel - (-(ct * g_n) + b_a);
        let mut r = DVector::<f64>::zeros(6);
        r.fixed_rows_mut::<3>(0).copy_from(&rw);
        r.fixed_rows_mut::<3>(3).copy_from(&rf);
        let mut w = DVector::<f64>::zeros(6);
        for i in 0..3 {
            w[i] = p.duration / (arw[i] * arw[i]);
            w[3 + i] = p.duration / (vrw[i] * vrw[i]);
        }
        (h, r, w)
    };

    type Normal = (DMatrix<f64>, DVector<f64>, f64, Vec<DMatrix<f64>>);
    // normal equations at the current estimate: (Λ, rhs, χ² of the measurements, H_k)
    let normal = |c1: &Matrix3<f64>, x: &DVector<f64>| -> Result<Normal, AlignError> {
        let ch = chain(c1, x);
        let mut lam = prior_info.clone();
        for (k, (_, _, nk)) in ch.iter().enumerate().skip(1) {
            let ni = nk.try_inverse().ok_or_else(|| {
                AlignError::Degenerate("multi-position: zero transport noise".into())
            })?;
            let o = 9 + 3 * (k - 1);
            lam.view_mut((o, o), (3, 3)).copy_from(&ni);
        }
        let mut rhs = -(&lam * x);
        if let Some(r) = &reference {
            let e_ref = so3_log(&(r * c1.transpose()))?;
            for i in 0..3 {
                rhs[i] += prior_info[(i, i)] * e_ref[i];
            }
        }
        let mut chi2 = 0.0;
        let mut hs = Vec::with_capacity(np);
        for ((ck, sk, _), p) in ch.iter().zip(positions) {
            let (h, r, w) = measurement(ck, sk, x, p);
            let wh = DMatrix::from_diagonal(&w) * &h;
            lam += h.transpose() * &wh;
            rhs += wh.transpose() * &r;
            chi2 += r.component_mul(&r).dot(&w);
            hs.push(h);
        }
        Ok((lam, rhs, chi2, hs))
    };
    let singular = || AlignError::Degenerate("multi-position: singular information".into());

    let mut iterations = 0;
    loop {
        let (lam, rhs, _, _) = normal(&c1, &x)?;
        let dx = lam.cholesky().ok_or_else(singular)?.solve(&rhs);
        if !dx.iter().all(|v| v.is_finite()) {
            return Err(AlignError::NonFinite { index: None });
        }
        let de = dx.fixed_rows::<3>(0).into_owned();
        c1 = so3_exp(&de) * c1;
        for i in 3..dim {
            x[i] += dx[i];
        }
        iterations += 1;
        if de.norm() < STEP_TOL || iterations >= MAX_ITERATIONS {
            break;
        }
    }
    let (lam, _, chi2, hs) = normal(&c1, &x)?;
    let cov = lam.cholesky().ok_or_else(singular)?.inverse();
    let ch = chain(&c1, &x);
    let attitudes: Vec<(Matrix3<f64>, Matrix3<f64>)> = ch
        .iter()
        .map(|(ck, sk, _)| (*ck, sk * &cov * sk.transpose()))
        .collect();

    // the last position, then the gyros to the last sample
    let last = positions[np - 1];
    let (c_k, s_k, _) = &ch[np - 1];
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
    let cov_end = &s_end * &cov * s_end.transpose() + c_end * tr.noise * c_end.transpose();
    Ok(PositionSolution {
        positions: positions.to_vec(),
        c_first: c1,
        attitudes,
        c_end,
        cov_end,
        bias: nalgebra::SVector::<f64, 6>::from_fn(|i, _| x[3 + i]),
        cov: nalgebra::SMatrix::<f64, 9, 9>::from_fn(|r, c| cov[(r, c)]),
        chi2,
        iterations,
        structure: structural_observability(cfg, &hs)?,
    })
}

/// taraz-filter's observability analysis of the stacked position Jacobians `hs` (each
/// 6×dim, the columns of (ε_1, b_a, b_g) used; the transport noise is a nuisance with a
/// prior, not a structural unknown), the parameters constant (F = 0), the biases in units
/// of their priors, tilt in σ_ba/g and heading in σ_bg/(Ω cos L).
pub fn structural_observability(
    cfg: &AlignConfig,
    hs: &[DMatrix<f64>],
) -> Result<StructuralObservability, AlignError> {
    let rows = 6 * hs.len();
    let mut h = DMatrix::<f64>::zeros(rows, 9);
    for (k, hk) in hs.iter().enumerate() {
        h.view_mut((6 * k, 0), (6, 9))
            .copy_from(&hk.view((0, 0), (6, 9)));
    }
    // tilt in units of σ_ba/g, heading in units of σ_bg/(Ω cos L): the attitude errors
    // the prior biases can hide, so that a bias and the angle it trades with weigh alike
    let g = cfg.earth.gravity(cfg.position.lat, cfg.position.height);
    let wh = cfg.earth.omega_ie * cfg.position.lat.cos().abs().max(1e-3);
    let scale = DVector::from_fn(9, |i, _| match i {
        0 | 1 => cfg.priors.accel_bias / g,
        2 => cfg.priors.gyro_bias / wh,
        3..=5 => cfg.priors.accel_bias,
        _ => cfg.priors.gyro_bias,
    });
    let o = taraz_filter::observability(&DMatrix::zeros(9, 9), &h, Some(&scale))
        .map_err(|e| AlignError::Degenerate(format!("observability analysis: {e}")))?;
    // the part of each unit parameter (prior-scaled) outside the observable subspace
    let mut hidden = [0.0; 9];
    for (i, h) in hidden.iter_mut().enumerate() {
        let seen: f64 = o.observable.iter().map(|b| b[i] * b[i]).sum();
        *h = (1.0 - seen).max(0.0).sqrt();
    }
    Ok(StructuralObservability {
        rank: o.rank,
        observable: hidden.map(|h| h < HIDDEN_LIMIT),
        hidden,
        unobservable: o
            .unobservable
            .iter()
            .map(|v| taraz_filter::describe(v, &PARAMETER_NAMES))
            .collect(),
    })
}

/// The [`AlignResult`] of a position solution (shared by the two- and multi-position
/// aligners).
pub(crate) fn position_result(
    method: Method,
    cfg: &AlignConfig,
    checker: &Checker,
    samples: &[ImuSample],
    sol: &PositionSolution,
) -> Result<AlignResult, AlignError> {
    let bias_cov = sol.cov.fixed_view::<6, 6>(3, 3).into_owned();
    let k = sol.positions.len();
    let t0 = samples.first().map_or(0.0, |s| s.t);
    let positions = sol
        .positions
        .iter()
        .zip(&sol.attitudes)
        .map(|(p, (c, cov))| {
            Ok(PositionAttitude {
                span: (samples[p.first].t - t0, samples[p.end - 1].t - t0),
                attitude: AttitudeEstimate::new(*c, *cov)?,
            })
        })
        .collect::<Result<Vec<_>, AlignError>>()?;
    Ok(AlignResult {
        method,
        mode: cfg.mode.name(),
        attitude: AttitudeEstimate::new(sol.c_end, sol.cov_end)?,
        accel_bias: sol.bias.fixed_rows::<3>(0).into_owned(),
        gyro_bias: sol.bias.fixed_rows::<3>(3).into_owned(),
        bias_cov,
        observability: observability_flags(
            &bias_cov,
            &cfg.bias_prior_sigma(),
            cfg.unobservable_ratio,
        ),
        history: None,
        positions,
        diagnostics: Diagnostics {
            updates: k,
            nis_mean: sol.chi2 / k as f64,
            nis_dof: 6,
            samples: checker.index,
            duration: checker.duration(),
            input_static: None,
            span_start: 0.0,
            consistency: Consistency {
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

/// The multi-position aligner: buffers the samples, then (in [`Aligner::finish`]) detects
/// the static positions and solves the model of the module docs with all of them.
#[derive(Debug, Clone)]
pub struct MultiPositionAligner {
    pub(crate) cfg: AlignConfig,
    pub(crate) checker: Checker,
    pub(crate) samples: Vec<ImuSample>,
}

impl MultiPositionAligner {
    /// Aligner for `cfg`. Known-attitude mode: the reference is the attitude of the first
    /// position (the log must start at rest) and enters as a prior of σ `sigma`.
    pub fn new(cfg: &AlignConfig) -> Result<Self, AlignError> {
        cfg.validate()?;
        Ok(Self {
            cfg: cfg.clone(),
            checker: Checker::default(),
            samples: Vec::new(),
        })
    }

    /// The static positions of the samples pushed so far ([`find_positions`]).
    pub fn positions(&self) -> Result<Vec<Position>, AlignError> {
        self.checker.require(self.cfg.min_duration)?;
        find_positions(&self.cfg, &self.samples)
    }

    /// Solves the model with every position.
    pub fn solve(&self) -> Result<PositionSolution, AlignError> {
        solve_positions(&self.cfg, &self.samples, &self.positions()?)
    }
}

impl Aligner for MultiPositionAligner {
    fn method(&self) -> Method {
        Method::MultiPosition
    }

    fn push(&mut self, sample: &ImuSample) -> Result<(), AlignError> {
        self.checker.check(sample)?;
        self.samples.push(*sample);
        Ok(())
    }

    fn finish(&mut self) -> Result<AlignResult, AlignError> {
        let sol = self.solve()?;
        position_result(
            Method::MultiPosition,
            &self.cfg,
            &self.checker,
            &self.samples,
            &sol,
        )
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
