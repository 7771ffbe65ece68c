//! The aligners' result type.

use nalgebra::{Matrix3, Matrix6, UnitQuaternion, Vector3, Vector6};
use taraz_sins::Attitude;

pub use crate::aligner::Method;
use crate::error::AlignError;
use crate::rot::attitude_of;

/// Estimated attitude (body FRD → NED) with the covariance of its error ε.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AttitudeEstimate {
    /// C_b^n (a rotation by construction).
    pub attitude: Attitude,
    /// 3×3 covariance of the attitude error ε (NED, rad²).
    pub cov: Matrix3<f64>,
}

impl AttitudeEstimate {
    /// From a rotation matrix C_b^n; a matrix that is not a rotation is an error.
    pub fn new(c_b_n: Matrix3<f64>, cov: Matrix3<f64>) -> Result<Self, AlignError> {
        Ok(Self {
            attitude: attitude_of(&c_b_n)?,
            cov,
        })
    }
    /// C_b^n.
    pub fn c_b_n(&self) -> Matrix3<f64> {
        self.attitude.c_b_n()
    }
    /// Euler ZYX angles [roll, pitch, yaw], rad.
    pub fn euler(&self) -> Vector3<f64> {
        self.attitude.euler().to_vector()
    }
    /// Unit quaternion of C_b^n (Hamilton, body → nav).
    pub fn quaternion(&self) -> UnitQuaternion<f64> {
        self.attitude.quaternion()
    }
    /// 1σ of ε (NED), rad.
    pub fn sigma(&self) -> Vector3<f64> {
        self.cov.diagonal().map(|v| v.max(0.0).sqrt())
    }
    /// Attitude error ε = −log(Ĉ Cᵀ) against a true attitude, rad (NED).
    pub fn error_against(&self, truth: &Attitude) -> Vector3<f64> {
        taraz_sins::attitude_error(&self.attitude, truth)
    }
    /// Euler-angle differences (estimate − truth) [roll, pitch, yaw], rad, wrapped.
    pub fn euler_error_against(&self, truth: &Attitude) -> Vector3<f64> {
        let d = self.euler() - truth.euler().to_vector();
        let wrap = |a: f64| {
            (a + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI
        };
        Vector3::new(wrap(d[0]), wrap(d[1]), wrap(d[2]))
    }
    /// NEES of the attitude against the truth, `εᵀ P⁻¹ ε` over the components whose σ is
    /// below `max_sigma` (rad; e.g. π/2 to drop an unknown heading); `None` when none
    /// is, or the block is singular. Returns (NEES, dimension).
    pub fn nees(&self, truth: &Attitude, max_sigma: f64) -> Option<(f64, usize)> {
        let e = self.error_against(truth);
        let s = self.sigma();
        let idx: Vec<usize> = (0..3).filter(|&i| s[i] < max_sigma).collect();
        nees_over(&idx, |i| e[i], |i, j| self.cov[(i, j)])
    }
}

/// NEES of the error components `idx` with covariance entries `cov(i, j)`.
fn nees_over(
    idx: &[usize],
    err: impl Fn(usize) -> f64,
    cov: impl Fn(usize, usize) -> f64,
) -> Option<(f64, usize)> {
    if idx.is_empty() {
        return None;
    }
    let k = idx.len();
    let p = nalgebra::DMatrix::from_fn(k, k, |r, c| cov(idx[r], idx[c]));
    let e = nalgebra::DVector::from_fn(k, |r, _| err(idx[r]));
    let chol = p.cholesky()?;
    let x = chol.solve(&e);
    Some((e.dot(&x), k))
}

/// Observability verdict of one bias component.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Observability {
    /// True when the component was estimated from the data.
    pub observable: bool,
    /// Posterior σ / prior σ.
    pub ratio: f64,
}

/// One row of the optional time history (one per measurement update).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HistoryRow {
    /// Time since the first sample, s.
    pub t: f64,
    /// Euler estimate [roll, pitch, yaw], rad.
    pub euler: Vector3<f64>,
    /// 1σ of ε (NED), rad.
    pub attitude_sigma: Vector3<f64>,
    /// Bias estimates [b_a (m/s²); b_g (rad/s)], body.
    pub bias: Vector6<f64>,
    /// Their 1σ.
    pub bias_sigma: Vector6<f64>,
}

/// The consistency monitor: how the filter's innovations compare with its own claims.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Consistency {
    /// 99.9 % two-sided band of the mean NIS over the updates:
    /// `χ²(dof·K)/K` quantiles 0.0005 and 0.9995.
    pub nis_band: (f64, f64),
    /// Lag-1 autocorrelation of the normalised innovations (each component `ν/√S`
    /// against its value at the previous update); white innovations give ≈ N(0, 1/n).
    pub whiteness_lag1: f64,
    /// Number of innovation pairs `n` behind [`Self::whiteness_lag1`].
    pub innovation_pairs: usize,
}

impl Consistency {
    /// `|ρ₁|` bound for white innovations: 4/√n (≈ 6e-5 false alarm).
    pub fn whiteness_bound(&self) -> f64 {
        4.0 / (self.innovation_pairs.max(1) as f64).sqrt()
    }
}

/// A warning that the model does not fit the data: a stable code and a sentence.
#[derive(Debug, Clone, PartialEq)]
pub struct AlignWarning {
    /// Stable identifier, e.g. `nis-high`.
    pub code: &'static str,
    /// What was seen and what to do.
    pub message: String,
}

/// Filter diagnostics.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Diagnostics {
    /// Number of measurement updates.
    pub updates: usize,
    /// Mean normalised innovation squared per update.
    pub nis_mean: f64,
    /// Degrees of freedom of each update's NIS (measurement dimension).
    pub nis_dof: usize,
    /// Samples used.
    pub samples: usize,
    /// Duration used, s.
    pub duration: f64,
    /// Static-detector verdict on the input: `Some(true)` static, `None` not checked
    /// (streamed input).
    pub input_static: Option<bool>,
    /// Start of the span used (s, relative to the first sample of the given input).
    pub span_start: f64,
    /// The consistency monitor (default for analytic aligners, which have no
    /// innovations).
    pub consistency: Consistency,
}

/// Output of an aligner.
#[derive(Debug, Clone, PartialEq)]
pub struct AlignResult {
    /// Which method.
    pub method: Method,
    /// `known-attitude` or `unknown-attitude`.
    pub mode: &'static str,
    /// Attitude estimate.
    pub attitude: AttitudeEstimate,
    /// Accelerometer bias, body, m/s² (measured = true + bias).
    pub accel_bias: Vector3<f64>,
    /// Gyro bias, body, rad/s.
    pub gyro_bias: Vector3<f64>,
    /// Covariance of [b_a; b_g] (SI²).
    pub bias_cov: Matrix6<f64>,
    /// Per-component observability of [b_a; b_g] (body x, y, z).
    pub observability: [Observability; 6],
    /// Time histories when requested.
    pub history: Option<Vec<HistoryRow>>,
    /// The attitude of each static position (two-/multi-position methods; else empty).
    pub positions: Vec<crate::multi_position::PositionAttitude>,
    /// Diagnostics.
    pub diagnostics: Diagnostics,
}

impl AlignResult {
    /// Misfit warnings from the consistency monitor: a mean NIS above its 99.9 % band and
    /// above twice its degrees of freedom (the filter's noise model is far too
    /// optimistic for these data: re-run with the noise from the data, or treat the
    /// estimates as unreliable), innovations that are not white (|ρ₁| above 4/√n: an
    /// unmodelled disturbance, e.g. motion or a wrong sample rate). Empty when the filter
    /// fits (the lower side of the NIS band is not a misfit: pseudo-measurements such as an
    /// exact position or reference are legitimately below it).
    pub fn warnings(&self) -> Vec<AlignWarning> {
        let d = &self.diagnostics;
        let c = &d.consistency;
        let mut out = Vec::new();
        if d.updates == 0 {
            return out;
        }
        if d.nis_mean > c.nis_band.1 && d.nis_mean > 2.0 * d.nis_dof as f64 {
            out.push(AlignWarning {
                code: "nis-high",
                message: format!(
                    "mean NIS {:.1} over {} updates is far above its band [{:.2}, {:.2}] \
                     ({} dof): the filter's noise model does not fit the data; re-run with the \
                     noise from the data or treat the estimates as unreliable",
                    d.nis_mean, d.updates, c.nis_band.0, c.nis_band.1, d.nis_dof
                ),
            });
        }
        if c.innovation_pairs > 0 && c.whiteness_lag1.abs() > c.whiteness_bound() {
            out.push(AlignWarning {
                code: "innovations-not-white",
                message: format!(
                    "lag-1 autocorrelation of the innovations {:.3} exceeds {:.3} \
                     (white: |ρ| < 4/√{}): an unmodelled disturbance (motion, vibration) or a \
                     wrong noise model",
                    c.whiteness_lag1,
                    c.whiteness_bound(),
                    c.innovation_pairs
                ),
            });
        }
        out
    }

    /// 1σ of [b_a; b_g].
    pub fn bias_sigma(&self) -> Vector6<f64> {
        self.bias_cov.diagonal().map(|v| v.max(0.0).sqrt())
    }

    /// Bias estimate, `None` for components flagged unobservable (so they are never
    /// printed as estimated).
    pub fn observable_bias(&self) -> [Option<f64>; 6] {
        let b = [
            self.accel_bias[0],
            self.accel_bias[1],
            self.accel_bias[2],
            self.gyro_bias[0],
            self.gyro_bias[1],
            self.gyro_bias[2],
        ];
        let mut out = [None; 6];
        for i in 0..6 {
            if self.observability[i].observable {
                out[i] = Some(b[i]);
            }
        }
        out
    }

    /// NEES of the bias estimate against the truth over the observable components;
    /// returns (NEES, dimension). `None` when no component is observable or the
    /// covariance block is singular.
    pub fn bias_nees(
        &self,
        true_accel: &Vector3<f64>,
        true_gyro: &Vector3<f64>,
    ) -> Option<(f64, usize)> {
        let idx: Vec<usize> = (0..6)
            .filter(|&i| self.observability[i].observable)
            .collect();
        let e_full = Vector6::new(
            self.accel_bias[0] - true_accel[0],
            self.accel_bias[1] - true_accel[1],
            self.accel_bias[2] - true_accel[2],
            self.gyro_bias[0] - true_gyro[0],
            self.gyro_bias[1] - true_gyro[1],
            self.gyro_bias[2] - true_gyro[2],
        );
        nees_over(&idx, |i| e_full[i], |i, j| self.bias_cov[(i, j)])
    }
}

/// Per-component flags: unobservable when posterior σ > ratio × prior σ.
pub(crate) fn observability_flags(
    post: &Matrix6<f64>,
    prior_sigma: &Vector6<f64>,
    ratio: f64,
) -> [Observability; 6] {
    let mut out = [Observability {
        observable: true,
        ratio: 0.0,
    }; 6];
    for (i, o) in out.iter_mut().enumerate() {
        let r = post[(i, i)].max(0.0).sqrt() / prior_sigma[i];
        *o = Observability {
            observable: r <= ratio,
            ratio: r,
        };
    }
    out
}
