//! Sigma-point filters: the scaled unscented transform (Julier & Uhlmann 1997/2004;
//! scaling of Julier 2002 and van der Merwe 2004, parameters `α, β, κ`) and the
//! third-degree spherical-radial cubature rule (Arasaratnam & Haykin 2009), in
//! covariance form ([`Ukf`], `f64`, over the crate's model traits) and in square-root
//! form ([`SqrtUkf`], any real scalar; van der Merwe & Wan 2001).

use nalgebra::{Cholesky, DMatrix, RealField, SMatrix, SVector};

use crate::error::{check_finite, FilterError, Result};
use crate::filters::{ErrorMeasurement, ErrorState, Inject};
use crate::gaussian::{symmetrize, Gaussian};
use crate::linalg::{
    check_finite_t, chol_rank1, fixed, from_f64, positive, psd_sqrt, report, sqrt_t, tria,
};
use crate::model::{MeasurementModel, ProcessJacobian, ProcessModel};
use crate::sqrt::SqrtGaussian;
use crate::update::{Gate, UpdateOptions, UpdateReport, Updated};

/// Sigma-point rule.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SigmaPoints {
    /// Scaled unscented transform: `λ = α²(n + κ) − n`, points `x̂`, `x̂ ± √(n+λ) Lᵢ`,
    /// weights `W₀ᵐ = λ/(n+λ)`, `W₀ᶜ = W₀ᵐ + 1 − α² + β`, `Wᵢ = 1/(2(n+λ))`.
    /// Requires `n + λ > 0`.
    Unscented {
        /// Spread `α ∈ (0, 1]`.
        alpha: f64,
        /// Prior-distribution parameter `β` (2 is optimal for a Gaussian).
        beta: f64,
        /// Secondary scaling `κ` (0 or `3 − n` are the usual choices).
        kappa: f64,
    },
    /// Cubature rule: `2n` points `x̂ ± √n Lᵢ`, equal weights `1/(2n)` (no centre point).
    Cubature,
}

impl Default for SigmaPoints {
    /// `α = 1, β = 2, κ = 0`: `λ = 0`, all weights non-negative (`W₀ᵐ = 0`, `W₀ᶜ = 2`),
    /// so the square-root form never downdates and the points spread `±√n σ` as the
    /// cubature rule's.
    fn default() -> Self {
        SigmaPoints::Unscented {
            alpha: 1.0,
            beta: 2.0,
            kappa: 0.0,
        }
    }
}

/// Weights of a sigma-point rule for dimension `n` (points: centre, then `+Lᵢ`, `−Lᵢ`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SigmaWeights<T: RealField + Copy = f64> {
    /// Spread `c = √(n+λ)` (points `x̂ ± c Lᵢ`).
    pub spread: T,
    /// Mean weight of the centre point.
    pub mean0: T,
    /// Covariance weight of the centre point.
    pub cov0: T,
    /// Weight of each of the other `2n` points (mean and covariance).
    pub other: T,
}

impl SigmaPoints {
    /// Weights for an `n`-dimensional state; `InvalidArgument` when `n + λ ≤ 0` or a
    /// parameter is not finite.
    pub fn weights<T: RealField + Copy>(&self, n: usize) -> Result<SigmaWeights<T>> {
        let nf = n as f64;
        if n == 0 {
            return Err(FilterError::InvalidArgument("sigma points need n ≥ 1"));
        }
        match *self {
            SigmaPoints::Unscented { alpha, beta, kappa } => {
                check_finite(&[alpha, beta, kappa], "sigma-point parameters")?;
                let lambda = alpha * alpha * (nf + kappa) - nf;
                let c = nf + lambda;
                if !positive(c) || alpha == 0.0 {
                    return Err(FilterError::InvalidArgument(
                        "unscented transform needs α ≠ 0 and n + λ > 0",
                    ));
                }
                Ok(SigmaWeights {
                    spread: from_f64(c.sqrt()),
                    mean0: from_f64(lambda / c),
                    cov0: from_f64(lambda / c + 1.0 - alpha * alpha + beta),
                    other: from_f64(0.5 / c),
                })
            }
            SigmaPoints::Cubature => Ok(SigmaWeights {
                spread: from_f64(nf.sqrt()),
                mean0: T::zero(),
                cov0: T::zero(),
                other: from_f64(0.5 / nf),
            }),
        }
    }

    fn has_centre(&self) -> bool {
        !matches!(self, SigmaPoints::Cubature)
    }
}

/// The `2n + 1` points `x̂`, `x̂ + c Lᵢ`, `x̂ − c Lᵢ` for any factor `L` (`L Lᵀ = P`).
pub fn sigma_points<T: RealField + Copy, const N: usize>(
    mean: &SVector<T, N>,
    factor: &SMatrix<T, N, N>,
    w: &SigmaWeights<T>,
) -> Vec<SVector<T, N>> {
    let mut pts = Vec::with_capacity(2 * N + 1);
    pts.push(*mean);
    for i in 0..N {
        pts.push(mean + factor.column(i) * w.spread);
    }
    for i in 0..N {
        pts.push(mean - factor.column(i) * w.spread);
    }
    pts
}

fn mean_weight<T: RealField + Copy>(w: &SigmaWeights<T>, i: usize) -> T {
    if i == 0 {
        w.mean0
    } else {
        w.other
    }
}

fn cov_weight<T: RealField + Copy>(w: &SigmaWeights<T>, i: usize) -> T {
    if i == 0 {
        w.cov0
    } else {
        w.other
    }
}

/// Weighted mean `Σ Wᵢᵐ yᵢ` written as `y_ref + Σ Wᵢᵐ (yᵢ ⊖ y_ref)` so a residual that
/// wraps (angles) averages correctly.
fn weighted_mean<T: RealField + Copy, const M: usize>(
    ys: &[SVector<T, M>],
    w: &SigmaWeights<T>,
    diff: &impl Fn(&SVector<T, M>, &SVector<T, M>) -> SVector<T, M>,
) -> SVector<T, M> {
    let y0 = ys[0];
    let mut acc = SVector::<T, M>::zeros();
    for (i, y) in ys.iter().enumerate() {
        acc += diff(y, &y0) * mean_weight(w, i);
    }
    y0 + acc
}

/// Unscented / cubature Kalman filter in covariance form (`f64`) over the crate's
/// [`ProcessModel`] / [`MeasurementModel`] traits: any model the EKF takes (without
/// its Jacobians) plugs in. Sigma points from the Cholesky factor of `P` (eigen-factor
/// when `P` is only semi-definite).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Ukf {
    /// Sigma-point rule.
    pub points: SigmaPoints,
    /// Optional χ² gate on the NIS (as [`UpdateOptions::gate`]).
    pub gate: Option<Gate>,
}

impl Ukf {
    /// Filter with the given rule and no gate.
    pub fn new(points: SigmaPoints) -> Self {
        Self { points, gate: None }
    }

    /// Filter with the gate of `options` (its covariance form and sequential flag do
    /// not apply to sigma-point updates).
    pub fn with_options(points: SigmaPoints, options: &UpdateOptions) -> Self {
        Self {
            points,
            gate: options.gate,
        }
    }

    /// Prediction `χᵢ⁻ = f(χᵢ, u, dt)`, `x⁻ = Σ Wᵢᵐ χᵢ⁻`,
    /// `P⁻ = Σ Wᵢᶜ (χᵢ⁻ − x⁻)(χᵢ⁻ − x⁻)ᵀ + Q_d` (additive noise `Q_d`, state units²).
    pub fn predict<P, const N: usize, const U: usize>(
        &self,
        state: &Gaussian<N>,
        model: &P,
        u: &SVector<f64, U>,
        dt: f64,
        qd: &SMatrix<f64, N, N>,
    ) -> Result<Gaussian<N>>
    where
        P: ProcessModel<N, U>,
    {
        check_finite(state.mean.as_slice(), "prior mean")?;
        check_finite(u.as_slice(), "control")?;
        check_finite(qd.as_slice(), "Q_d")?;
        let w = self.points.weights::<f64>(N)?;
        let l = psd_sqrt(&state.cov)?;
        let pts: Vec<_> = sigma_points(&state.mean, &l, &w)
            .iter()
            .map(|x| model.propagate(x, u, dt))
            .collect();
        for p in &pts {
            check_finite(p.as_slice(), "propagated sigma point")?;
        }
        let mean = weighted_mean(&pts, &w, &|a, b| a - b);
        let mut cov = *qd;
        for (i, p) in pts.iter().enumerate() {
            let d = p - mean;
            cov += d * d.transpose() * cov_weight(&w, i);
        }
        let cov = symmetrize(&cov);
        check_finite(cov.as_slice(), "predicted covariance")?;
        Ok(Gaussian { mean, cov })
    }

    /// As [`Self::predict`] with `Q_d` taken from the model's own discretisation at the
    /// prior mean ([`ProcessJacobian::discrete`]); its `Φ` is not used.
    pub fn predict_model<P, const N: usize, const W: usize, const U: usize>(
        &self,
        state: &Gaussian<N>,
        model: &P,
        u: &SVector<f64, U>,
        dt: f64,
    ) -> Result<Gaussian<N>>
    where
        P: ProcessJacobian<N, W, U>,
    {
        let step = model.discrete(&state.mean, u, dt)?;
        self.predict(state, model, u, dt, &step.qd)
    }

    /// Update with measurement `z`: `Zᵢ = h(χᵢ)`, `ẑ = Σ Wᵢᵐ Zᵢ` (through the model's
    /// residual, so wrapped angles average correctly), `S = Σ Wᵢᶜ ΔZᵢ ΔZᵢᵀ + R`,
    /// `C = Σ Wᵢᶜ Δχᵢ ΔZᵢᵀ`, `K = C S⁻¹`, `x⁺ = x + K ν`, `P⁺ = P − K S Kᵀ`.
    pub fn update<H, const N: usize, const M: usize>(
        &self,
        state: &Gaussian<N>,
        model: &H,
        z: &SVector<f64, M>,
    ) -> Result<Updated<N, M>>
    where
        H: MeasurementModel<N, M>,
    {
        check_finite(z.as_slice(), "measurement")?;
        let r = model.noise(&state.mean);
        let diff = |a: &SVector<f64, M>, b: &SVector<f64, M>| model.residual(a, b);
        let (upd, _) = self.update_fn(state, |x| model.predict(x), diff, z, &r)?;
        Ok(upd)
    }

    /// The sigma-point update on explicit functions: `h` the measurement function,
    /// `diff(a, b) = a ⊖ b`. Also returns the sigma-point cross covariance `C`.
    #[allow(clippy::type_complexity)]
    pub fn update_fn<const N: usize, const M: usize>(
        &self,
        state: &Gaussian<N>,
        h: impl Fn(&SVector<f64, N>) -> SVector<f64, M>,
        diff: impl Fn(&SVector<f64, M>, &SVector<f64, M>) -> SVector<f64, M>,
        z: &SVector<f64, M>,
        r: &SMatrix<f64, M, M>,
    ) -> Result<(Updated<N, M>, SMatrix<f64, N, M>)> {
        check_finite(state.mean.as_slice(), "prior mean")?;
        check_finite(r.as_slice(), "R")?;
        let w = self.points.weights::<f64>(N)?;
        let l = psd_sqrt(&state.cov)?;
        let chis = sigma_points(&state.mean, &l, &w);
        let zs: Vec<_> = chis.iter().map(&h).collect();
        for zi in &zs {
            check_finite(zi.as_slice(), "predicted measurement")?;
        }
        let zbar = weighted_mean(&zs, &w, &diff);
        let mut s = *r;
        let mut c = SMatrix::<f64, N, M>::zeros();
        for (i, (chi, zi)) in chis.iter().zip(&zs).enumerate() {
            let dz = diff(zi, &zbar);
            let wc = cov_weight(&w, i);
            s += dz * dz.transpose() * wc;
            c += (chi - state.mean) * dz.transpose() * wc;
        }
        let s = symmetrize(&s);
        let nu = diff(z, &zbar);
        let ch = Cholesky::new(s).ok_or(FilterError::InnovationNotPositiveDefinite)?;
        let nis = nu.dot(&ch.solve(&nu));
        let (rep, applied) = report(&nu, &s, nis, self.gate)?;
        if !applied {
            return Ok((
                Updated {
                    state: *state,
                    report: rep,
                },
                c,
            ));
        }
        let k = ch.solve(&c.transpose()).transpose();
        let mean = state.mean + k * nu;
        let cov = symmetrize(&(state.cov - k * s * k.transpose()));
        check_finite(mean.as_slice(), "posterior mean")?;
        check_finite(cov.as_slice(), "posterior covariance")?;
        Ok((
            Updated {
                state: Gaussian { mean, cov },
                report: rep,
            },
            c,
        ))
    }
}

/// An [`ErrorMeasurement`] whose residual can be predicted for a hypothesised error
/// `δx`, for sigma-point updates of an error-state filter
/// ([`ErrorState::update_unscented`]).
///
/// `predicted_residual(nominal, δx)` is the noise-free residual the measurement would
/// show if the error were `δx` (in the error's sign convention: `≈ H δx`, zero at
/// `δx = 0`). The default is the linear `H δx`, with which the unscented update equals
/// the EKF's; a nonlinear model overrides it (e.g. with the exact rotation of an
/// attitude error).
pub trait SigmaErrorMeasurement<T, const N: usize, const M: usize>:
    ErrorMeasurement<T, N, M>
{
    /// Noise-free residual for the error `delta` at the nominal state.
    fn predicted_residual(&self, nominal: &T, delta: &SVector<f64, N>) -> SVector<f64, M> {
        self.jacobian(nominal) * delta
    }
}

impl<T: Inject<N> + Clone, const N: usize> ErrorState<T, N> {
    /// Sigma-point update of the error state: sigma points `δxᵢ` of `𝒩(δx̂, P)`,
    /// `gᵢ = predicted_residual(nominal, δxᵢ)`, innovation `residual(nominal) − ḡ`;
    /// then as [`Ukf::update`]. Inject as after the EKF update ([`Self::inject`]).
    pub fn update_unscented<Z, const M: usize>(
        &self,
        ukf: &Ukf,
        model: &Z,
    ) -> Result<(Self, UpdateReport<M>)>
    where
        Z: SigmaErrorMeasurement<T, N, M>,
    {
        let residual = model.residual(&self.nominal);
        let r = model.noise(&self.nominal);
        let (upd, _) = ukf.update_fn(
            &self.error,
            |d| model.predicted_residual(&self.nominal, d),
            |a, b| a - b,
            &residual,
            &r,
        )?;
        Ok((
            Self {
                nominal: self.nominal.clone(),
                error: upd.state,
            },
            upd.report,
        ))
    }
}

/// Square-root unscented / cubature filter on a [`SqrtGaussian`] (any real scalar):
/// sigma points straight from `S`; `S⁻ = tria([√W (χᵢ − x̄)]ᵢ≥₁, L_Q)` followed by a
/// rank-one update (or downdate, `W₀ᶜ < 0`) with the centre point; measurement
/// `S_z` likewise, `K = C S_z⁻ᵀ S_z⁻¹`, `S⁺` = `S⁻` downdated by the columns of `K S_z`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SqrtUkf {
    /// Sigma-point rule.
    pub points: SigmaPoints,
    /// Optional χ² gate on the NIS.
    pub gate: Option<Gate>,
}

/// `tria([√w·(yᵢ − ȳ)]ᵢ≥₁, extra)` then the centre-point rank-one modification.
fn sqrt_cov<T: RealField + Copy, const M: usize>(
    devs: &[SVector<T, M>],
    w: &SigmaWeights<T>,
    extra: &SMatrix<T, M, M>,
) -> Result<SMatrix<T, M, M>> {
    let k = devs.len() - 1;
    let sw = sqrt_t(w.other);
    let mut pre = DMatrix::<T>::zeros(M, k + M);
    for (j, d) in devs.iter().skip(1).enumerate() {
        pre.column_mut(j).copy_from(&(d * sw));
    }
    pre.view_mut((0, k), (M, M)).copy_from(extra);
    let mut s: SMatrix<T, M, M> = fixed(&tria(&pre), 0, 0);
    if w.cov0 != T::zero() {
        let neg = w.cov0 < T::zero();
        let a = sqrt_t(if neg { -w.cov0 } else { w.cov0 });
        chol_rank1(&mut s, &(devs[0] * a), neg)?;
    }
    Ok(s)
}

impl SqrtUkf {
    /// Filter with the given rule and no gate.
    pub fn new(points: SigmaPoints) -> Self {
        Self { points, gate: None }
    }

    /// Prediction through `f` with additive noise factor `sqrt_qd` (`L_Q L_Qᵀ = Q_d`).
    pub fn predict_fn<T: RealField + Copy, const N: usize>(
        &self,
        state: &SqrtGaussian<N, T>,
        f: impl Fn(&SVector<T, N>) -> SVector<T, N>,
        sqrt_qd: &SMatrix<T, N, N>,
    ) -> Result<SqrtGaussian<N, T>> {
        check_finite_t(state.mean.as_slice(), "prior mean")?;
        check_finite_t(sqrt_qd.as_slice(), "Q_d factor")?;
        let w = self.points.weights::<T>(N)?;
        let pts: Vec<_> = sigma_points(&state.mean, &state.sqrt, &w)
            .iter()
            .map(&f)
            .collect();
        for p in &pts {
            check_finite_t(p.as_slice(), "propagated sigma point")?;
        }
        let mean = weighted_mean(&pts, &w, &|a, b| a - b);
        let devs: Vec<_> = pts.iter().map(|p| p - mean).collect();
        let s = sqrt_cov(&devs, &w, sqrt_qd)?;
        check_finite_t(s.as_slice(), "predicted covariance factor")?;
        Ok(SqrtGaussian { mean, sqrt: s })
    }

    /// Update through `h` with residual `diff(a, b) = a ⊖ b` and noise factor `sqrt_r`
    /// (`L_R L_Rᵀ = R`).
    pub fn update_fn<T: RealField + Copy, const N: usize, const M: usize>(
        &self,
        state: &SqrtGaussian<N, T>,
        h: impl Fn(&SVector<T, N>) -> SVector<T, M>,
        diff: impl Fn(&SVector<T, M>, &SVector<T, M>) -> SVector<T, M>,
        z: &SVector<T, M>,
        sqrt_r: &SMatrix<T, M, M>,
    ) -> Result<(SqrtGaussian<N, T>, UpdateReport<M>)> {
        check_finite_t(z.as_slice(), "measurement")?;
        check_finite_t(sqrt_r.as_slice(), "R factor")?;
        let w = self.points.weights::<T>(N)?;
        let chis = sigma_points(&state.mean, &state.sqrt, &w);
        let zs: Vec<_> = chis.iter().map(&h).collect();
        for zi in &zs {
            check_finite_t(zi.as_slice(), "predicted measurement")?;
        }
        let zbar = weighted_mean(&zs, &w, &diff);
        let dz: Vec<_> = zs.iter().map(|zi| diff(zi, &zbar)).collect();
        let sz = sqrt_cov(&dz, &w, sqrt_r)?;
        let mut c = SMatrix::<T, N, M>::zeros();
        for (i, (chi, d)) in chis.iter().zip(&dz).enumerate() {
            c += (chi - state.mean) * d.transpose() * cov_weight(&w, i);
        }
        let nu = diff(z, &zbar);
        let wv = sz
            .solve_lower_triangular(&nu)
            .ok_or(FilterError::InnovationNotPositiveDefinite)?;
        let nis = wv.dot(&wv);
        let (rep, applied) = report(&nu, &(sz * sz.transpose()), nis, self.gate)?;
        if !applied {
            return Ok((*state, rep));
        }
        // K = C S_z⁻ᵀ S_z⁻¹:  K S_z = C S_z⁻ᵀ  (=: U), solved as S_z Uᵀ = Cᵀ.
        let ut = sz
            .solve_lower_triangular(&c.transpose())
            .ok_or(FilterError::InnovationNotPositiveDefinite)?;
        let kk = sz
            .transpose()
            .solve_upper_triangular(&ut)
            .ok_or(FilterError::InnovationNotPositiveDefinite)?
            .transpose();
        let mean = state.mean + kk * nu;
        let mut s = state.sqrt;
        let u = ut.transpose();
        for j in 0..M {
            chol_rank1(&mut s, &u.column(j).into_owned(), true)?;
        }
        check_finite_t(mean.as_slice(), "posterior mean")?;
        check_finite_t(s.as_slice(), "posterior covariance factor")?;
        Ok((SqrtGaussian { mean, sqrt: s }, rep))
    }

    /// [`Self::predict_fn`] over a [`ProcessModel`] (`f64`); `qd` is factorised here.
    pub fn predict<P, const N: usize, const U: usize>(
        &self,
        state: &SqrtGaussian<N>,
        model: &P,
        u: &SVector<f64, U>,
        dt: f64,
        qd: &SMatrix<f64, N, N>,
    ) -> Result<SqrtGaussian<N>>
    where
        P: ProcessModel<N, U>,
    {
        check_finite(u.as_slice(), "control")?;
        let lq = psd_sqrt(qd)?;
        self.predict_fn(state, |x| model.propagate(x, u, dt), &lq)
    }

    /// [`Self::update_fn`] over a [`MeasurementModel`] (`f64`, its residual and `R`).
    pub fn update<H, const N: usize, const M: usize>(
        &self,
        state: &SqrtGaussian<N>,
        model: &H,
        z: &SVector<f64, M>,
    ) -> Result<(SqrtGaussian<N>, UpdateReport<M>)>
    where
        H: MeasurementModel<N, M>,
    {
        let r = model.noise(&state.mean);
        let lr = Cholesky::new(r)
            .ok_or(FilterError::InnovationNotPositiveDefinite)?
            .l();
        self.update_fn(
            state,
            |x| model.predict(x),
            |a, b| model.residual(a, b),
            z,
            &lr,
        )
    }
}

/// The SR-UKF's and UKF's `has_centre` is part of the rule; exposed for documentation
/// of the point count.
impl SigmaPoints {
    /// Number of points that carry weight: `2n + 1` (unscented) or `2n` (cubature).
    pub fn count(&self, n: usize) -> usize {
        if self.has_centre() {
            2 * n + 1
        } else {
            2 * n
        }
    }
}
