//! The paper's proposed fine alignment (section 5, Table 1), on the framework.
//!
//! Step 1 (eq. 23-24, project sign convention measured = true + bias): every sample gives
//! a bias sample (`taraz_sins::error_model::StaticBiasSampler`)
//!   b_a,i = f̃_i + C_n^b g^n,   b_g,i = ω̃_i − C_n^b ω_ie^n
//! with C_n^b the reference attitude (known-attitude mode) or the coarse attitude from the
//! same data (unknown-attitude mode), and the estimate is their running mean b̄.
//! The paper's eq. 23 (b_a = C_n^b g − f, b_g = C_n^b ω_ie − ω̃) is the same with its
//! opposite bias sign (f = f̃ + b_a).
//!
//! Step 2 (eq. 25): the 6-state model `taraz_sins::Sins6` [δV, ε], augmented with 3
//! constant reference-error states ν (known-attitude mode), driven by [`FineAligner`].
//! U = [b̄_a; b̄_g] enters by compensating the nominal mechanisation (f̃ − b̄_a, ω̃ − b̄_g),
//! which is eq. 25's B·U term moved into the nominal state; the nominal is advanced by
//! `taraz_sins::FixedSite` (the at-rest fast path) every `nominal_interval` samples on the
//! summed increments. Measurements: zero velocity and, when known, the reference attitude
//! (z = ε − ν).

use nalgebra::{Matrix3, Matrix6, SMatrix, Vector3, Vector6};
use taraz_filter::{Augmented, AugmentedNominal, CovarianceStore, UpdateOptions};
use taraz_sins::error_model::{Sins6, StaticBiasSampler};
use taraz_sins::{
    skew, AttitudeNominal, FixedSite, IncrementBlocks, Increments, ReferenceAttitude, ZeroVelocity,
};

use crate::aligner::{Method, Start};
use crate::coarse::{bias_attitude_jacobian, vertical_accel_second_order_var};
use crate::config::{AlignConfig, BiasCovModel, Mode};
use crate::driver::{block3, cap_at_pi, measure, FineAligner, FineModel, FineState, Monitor};
use crate::error::AlignError;
use crate::report::HEADING_SIGMA_LIMIT;
use crate::traditional::{attitude_of, rest_point};

/// 6-state model of eq. 25 plus 3 constant reference-error states (coupled in the known
/// mode, see [`ProposedModel`]).
pub type ProposedProcess = Augmented<Sins6, 6, 6, 3, 9>;
/// Velocity/attitude nominal plus the retained reference-error estimate.
pub type ProposedNominal = AugmentedNominal<AttitudeNominal, 6, 3, 9>;
/// The proposed aligner: [`ProposedModel`] in the [`FineAligner`] driver.
pub type ProposedAligner = FineAligner<ProposedModel, 9, 6>;

/// Running mean and second moments of the step-1 bias samples (shifted by the first
/// sample for accuracy).
#[derive(Debug, Clone, Default)]
struct BiasMeans {
    n: usize,
    shift: Vector6<f64>,
    sum: Vector6<f64>,
    /// upper triangle of Σ d dᵀ, row-major (21 entries)
    sum_sq: [f64; 21],
}

impl BiasMeans {
    #[inline]
    fn push(&mut self, b: &Vector6<f64>) {
        if self.n == 0 {
            self.shift = *b;
        }
        let d = b - self.shift;
        self.sum += d;
        let mut k = 0;
        for i in 0..6 {
            for j in i..6 {
                self.sum_sq[k] += d[i] * d[j];
                k += 1;
            }
        }
        self.n += 1;
    }

    fn mean(&self) -> Vector6<f64> {
        if self.n == 0 {
            Vector6::zeros()
        } else {
            self.shift + self.sum / self.n as f64
        }
    }

    /// Sample covariance of the mean (sample covariance / n).
    fn cov_of_mean(&self) -> Matrix6<f64> {
        let n = self.n.max(1) as f64;
        let d = self.sum / n;
        let mut s = Matrix6::zeros();
        let mut k = 0;
        for i in 0..6 {
            for j in i..6 {
                let v = (self.sum_sq[k] - n * d[i] * d[j]) / (n - 1.0).max(1.0);
                s[(i, j)] = v;
                s[(j, i)] = v;
                k += 1;
            }
        }
        s / n
    }
}

/// Second moments (E[(cos δψ − 1)²], E[sin² δψ]) of the coarse heading error at rest,
/// δψ = the angle of (Ω cos L + b_N, b_E) with b_N, b_E ~ N(0, s²) (the nav-horizontal
/// gyro error, bias prior and white noise of the mean): the projected normal density
/// 2π p(θ) = e^{−μ²/2} + √(2π) μ cos θ e^{−μ² sin²θ/2} Φ(μ cos θ), μ = Ω cos L/s,
/// integrated by the midpoint rule (periodic: 720 nodes converge fast). → (1.5, 0.5),
/// the uniform heading's, as μ → 0; → (0, 0) as μ → ∞.
pub(crate) fn heading_error_moments(mu: f64) -> (f64, f64) {
    const N: usize = 720;
    let (mut m_n, mut m_e, mut norm) = (0.0, 0.0, 0.0);
    for k in 0..N {
        let th = -std::f64::consts::PI + 2.0 * std::f64::consts::PI * (k as f64 + 0.5) / N as f64;
        let (sn, cs) = th.sin_cos();
        let a = mu * cs;
        // p(θ) ∝ e^{−μ²/2} + √(2π) a e^{−μ² sin²θ/2} Φ(a)
        let p = (-0.5 * mu * mu).exp()
            + (2.0 * std::f64::consts::PI).sqrt()
                * a
                * (-0.5 * mu * mu * sn * sn).exp()
                * normal_cdf(a);
        norm += p;
        m_n += p * (cs - 1.0).powi(2);
        m_e += p * sn * sn;
    }
    (m_n / norm, m_e / norm)
}

/// Standard normal CDF Φ(x) = (1 + erf(x/√2))/2, erf by Abramowitz & Stegun 7.1.26
/// (|error| < 1.5e-7).
fn normal_cdf(x: f64) -> f64 {
    let z = x.abs() / std::f64::consts::SQRT_2;
    let t = 1.0 / (1.0 + 0.327_591_1 * z);
    let poly = t
        * (0.254_829_592
            + t * (-0.284_496_736
                + t * (1.421_413_741 + t * (-1.453_152_027 + t * 1.061_405_429))));
    let erf = 1.0 - poly * (-z * z).exp();
    0.5 * (1.0 + erf.copysign(x))
}

/// What the proposed aligner adds to the framework (see the module docs).
#[derive(Debug, Clone)]
pub struct ProposedModel {
    process: ProposedProcess,
    site: FixedSite,
    sampler: StaticBiasSampler,
    step1: BiasMeans,
    duration: f64,
    blocks: IncrementBlocks,
    velocity: ZeroVelocity,
    reference: Option<ReferenceAttitude>,
    ref_sigma: f64,
    cov_model: BiasCovModel,
    vrw: Vector3<f64>,
    arw: Vector3<f64>,
    prior_sigma: Vector6<f64>,
    c_step1: Matrix3<f64>,
    bias_jacobian: SMatrix<f64, 3, 6>,
    start_noise: Matrix3<f64>,
    /// Unknown mode, start heading σ above [`HEADING_SIGMA_LIMIT`]: the north gyro bias is
    /// not read from step 1 (see `bias_estimate`).
    heading_unobservable: bool,
    /// Unknown mode: [`vertical_accel_second_order_var`], m²/s⁴.
    vertical_accel_var: f64,
}

impl ProposedAligner {
    /// `c_b_n`: the attitude used by step 1 and as step 2's start ([`Start::given`]).
    pub fn new(cfg: &AlignConfig, c_b_n: &Matrix3<f64>) -> Result<Self, AlignError> {
        Self::from_start(cfg, &Start::given(*c_b_n))
    }

    /// Start from `start` (the reference in the known-attitude mode, the coarse solution
    /// otherwise). Unknown mode: step 1 uses the same attitude, so its bias means absorb
    /// the bias-driven part of the start error (added back to the attitude covariance at
    /// the end, see `unobservable_attitude_cov`); step 2 starts with the start's
    /// white-noise covariance only (counting the bias part there too would count it twice),
    /// and the reported attitude is the start's, with its covariance (see `attitude`).
    pub fn from_start(cfg: &AlignConfig, start: &Start) -> Result<Self, AlignError> {
        cfg.validate()?;
        let c_b_n = &start.c_b_n;
        let attitude = attitude_of(c_b_n)?;
        let bias_jacobian = bias_attitude_jacobian(cfg, c_b_n);
        let prior_sigma = cfg.bias_prior_sigma();
        let start_cov = bias_jacobian
            * Matrix6::from_diagonal(&prior_sigma.map(|s| s * s))
            * bias_jacobian.transpose()
            + start.noise_cov;
        let heading_unobservable = matches!(cfg.mode, Mode::UnknownAttitude)
            && start_cov[(2, 2)].max(0.0).sqrt() > HEADING_SIGMA_LIMIT;
        let site = FixedSite::new(&cfg.earth, &cfg.position);
        let mut p = SMatrix::<f64, 9, 9>::zeros();
        let sins = Sins6::new(cfg.earth, cfg.noise, rest_point(cfg, c_b_n));
        let (process, reference, ref_sigma) = match &cfg.mode {
            Mode::KnownAttitude { reference, sigma } => {
                let s2 = sigma * sigma;
                for i in 0..3 {
                    for (r, c) in [(3, 3), (6, 6), (3, 6), (6, 3)] {
                        p[(r + i, c + i)] = s2;
                    }
                }
                // Step 1 used the reference: b̄ = b + J ν (see `bias`), so the compensated
                // nominal is driven by the residual −J ν, which enters through eq. 25's
                // B = [[C, 0], [0, −C]]: −B J ν = [[g^n×]; [ω_ie^n×]] ν. Without this
                // coupling the zero-velocity updates would seem to measure the tilt itself,
                // while they measure ε − ν (the levelling follows the reference).
                let mut coupling = SMatrix::<f64, 6, 3>::zeros();
                coupling
                    .fixed_view_mut::<3, 3>(0, 0)
                    .copy_from(&skew(&site.g_n));
                coupling
                    .fixed_view_mut::<3, 3>(3, 0)
                    .copy_from(&skew(&site.w_ie_n));
                (
                    Augmented::new(sins, coupling, Vector3::zeros()),
                    Some(ReferenceAttitude::new(
                        attitude_of(reference)?,
                        cfg.attitude_white_sigma,
                    )),
                    *sigma,
                )
            }
            Mode::UnknownAttitude => {
                // residual attitude error of the coarse solution after step-1 compensation:
                // its white-noise part
                p.fixed_view_mut::<3, 3>(3, 3).copy_from(&start.noise_cov);
                (Augmented::constants(sins), None, 0.0)
            }
        };
        for i in 0..3 {
            p[(i, i)] = cfg.priors.velocity.powi(2);
        }
        let model = ProposedModel {
            process,
            site,
            sampler: StaticBiasSampler::new(&cfg.earth, &cfg.position, c_b_n),
            step1: BiasMeans::default(),
            duration: 0.0,
            blocks: IncrementBlocks::new(cfg.nominal_interval),
            velocity: ZeroVelocity {
                sigma_m_s: cfg.velocity_sigma,
            },
            reference,
            ref_sigma,
            cov_model: cfg.bias_cov_model,
            vrw: cfg.noise.accel_vrw(),
            arw: cfg.noise.gyro_arw(),
            prior_sigma,
            c_step1: *c_b_n,
            bias_jacobian,
            start_noise: start.noise_cov,
            heading_unobservable,
            vertical_accel_var: vertical_accel_second_order_var(cfg),
        };
        let nominal = AugmentedNominal::new(AttitudeNominal {
            v_n: Vector3::zeros(),
            attitude,
        });
        FineAligner::with_model(cfg, model, nominal, p)
    }

    /// Current running mean U = [b̄_a; b̄_g] (eq. 24).
    pub fn bias_mean(&self) -> Vector6<f64> {
        self.model().step1.mean()
    }
}

impl ProposedModel {
    /// Block-diagonal body→nav rotation of the 6 bias components (step-1 attitude).
    fn nav_rotation(&self) -> Matrix6<f64> {
        let c = self.c_step1;
        let mut rot = Matrix6::zeros();
        rot.fixed_view_mut::<3, 3>(0, 0).copy_from(&c);
        rot.fixed_view_mut::<3, 3>(3, 3).copy_from(&c);
        rot
    }

    /// Step-1 estimate and its covariance (noise part per [`BiasCovModel`], plus the
    /// reference-error part J σ_ref² Jᵀ in the known mode, plus the prior variance of the
    /// nav components that are zero by construction in the unknown mode).
    fn bias_estimate(&self) -> (Vector6<f64>, Matrix6<f64>) {
        let mut mean = self.step1.mean();
        let mut cov = match self.cov_model {
            BiasCovModel::SampleCovariance => self.step1.cov_of_mean(),
            BiasCovModel::WhiteNoise => {
                let t = self.duration.max(1e-9);
                let mut s = Matrix6::zeros();
                for i in 0..3 {
                    s[(i, i)] = self.vrw[i] * self.vrw[i] / t;
                    s[(3 + i, 3 + i)] = self.arw[i] * self.arw[i] / t;
                }
                s
            }
        };
        let c_n_b = self.c_step1.transpose();
        match self.reference {
            Some(_) => {
                // b̄ shifts by [−C_n^b [g^n×]; C_n^b [ω_ie^n×]] ν
                let mut j = SMatrix::<f64, 6, 3>::zeros();
                j.fixed_view_mut::<3, 3>(0, 0)
                    .copy_from(&(-c_n_b * skew(&self.site.g_n)));
                j.fixed_view_mut::<3, 3>(3, 0)
                    .copy_from(&(c_n_b * skew(&self.site.w_ie_n)));
                cov += j * j.transpose() * (self.ref_sigma * self.ref_sigma);
            }
            None => {
                // Nav components u = (a_N, a_E, g_E) are zero by construction (coarse
                // attitude from the same data): step 1 carries no information on them.
                // Posterior = prior fused with step 1's information on the observable
                // nav components (a_D, g_N, g_D) only, in information form, so it can
                // never exceed the prior: Λ = P₀⁻¹ + Rᵀ Λ₁ R.
                // With the start heading σ above HEADING_SIGMA_LIMIT the nav north axis is
                // not known in the body: g_N (rotated into the body by the heading error,
                // a δψ·b_g term the linear model lacks) is not read either.
                let rot = self.nav_rotation();
                let cn = rot * cov * rot.transpose();
                let obs: &[usize] = if self.heading_unobservable {
                    &[2, 5]
                } else {
                    &[2, 3, 5]
                };
                let k = obs.len();
                let sub = nalgebra::DMatrix::from_fn(k, k, |i, j| cn[(obs[i], obs[j])]);
                let mut info_prior = Matrix6::from_diagonal(
                    &self
                        .prior_sigma
                        .map(|s| 1.0 / (s * s).max(f64::MIN_POSITIVE)),
                );
                let mut leak_var = [0.0; 2];
                if self.heading_unobservable {
                    // The coarse heading puts the mean horizontal gyro output on north, so
                    // the nav-horizontal gyro-bias error is Ω cos L (cos δψ − 1, sin δψ):
                    // second moments `heading_error_moments` (1.5 and 0.5 (Ω cos L)² for a
                    // uniform δψ; a Gaussian δψ of the start's σ_ψ gave NEES 1.17 at σ_ψ 46°),
                    // below the prior. They leak into the vertical body axis
                    // through its tilt from the true level, which the coarse tilt estimates
                    // with the error of the accelerometer-bias prior, σ_t per axis:
                    // E|ĉ_h|² = |c_h|² + 2σ_t², so |ĉ_h|² − 2σ_t² (≥ 0) is used (that
                    // tilt error's own leak, Ω cos L·σ_t, is in `step1_leak`; counting it
                    // again through |ĉ_h|² made the vertical gyro-bias NEES 0.40 on
                    // industrial MEMS at 7200 °/h).
                    let wh = self.site.w_ie_n[0].abs();
                    let mut lam = Matrix6::zeros();
                    for i in 0..6 {
                        lam[(i, i)] = info_prior[(i, i)];
                    }
                    let s_g = (self.prior_sigma[3].powi(2)
                        + self.arw.max().powi(2) / self.duration.max(1e-9))
                    .sqrt();
                    let (m_n, m_e) = heading_error_moments(wh / s_g.max(f64::MIN_POSITIVE));
                    for (i, m) in [(3, m_n), (4, m_e)] {
                        let v = (m * wh * wh).min(self.prior_sigma[i] * self.prior_sigma[i]);
                        lam[(i, i)] = 1.0 / v.max(f64::MIN_POSITIVE);
                        leak_var[i - 3] = v;
                    }
                    let rot = self.nav_rotation();
                    info_prior = rot.transpose() * lam * rot;
                }
                // What step 1 measures: the coarse attitude error ε = J b rotates gravity and
                // the Earth rate into the nav bias samples, b̂ⁿ = R b + [[−[gⁿ×]]; [ωⁿ×]] J b
                // (first order); the vertical gyro row picks up −Ω cos L·a_N/g, the
                // unobservable north accelerometer bias (navigation loose, 600 s: that term
                // is 0.6× the ARW/√T of the mean and made the vertical gyro-bias NEES 1.7).
                let h = rot + self.step1_leak();
                let fused = sub.try_inverse().and_then(|li| {
                    let mut ln = Matrix6::zeros();
                    for i in 0..k {
                        for j in 0..k {
                            ln[(obs[i], obs[j])] = li[(i, j)];
                        }
                    }
                    let p = (info_prior + h.transpose() * ln * h).try_inverse()?;
                    Some((p, h.transpose() * ln * (rot * mean)))
                });
                cov = match fused {
                    Some((c, info_z)) => {
                        // the estimate that goes with this covariance is the posterior mean
                        // (prior mean 0), not the raw step-1 mean: the raw mean's error is
                        // larger by 1/(1 − r²) with r = σ/σ_prior, 4 % at the observability
                        // threshold (navigation loose, 600 s: vertical gyro NEES 1.10 over
                        // 800 runs at 100 Hz with the raw mean). Not with the heading
                        // unknown: there the raw nav-horizontal gyro error is modelled by
                        // its moments above, which describe the raw mean.
                        if !self.heading_unobservable {
                            mean = c * info_z;
                        }
                        taraz_filter::symmetrize(&c)
                    }
                    // singular step-1 covariance: the prior alone is the posterior
                    None => Matrix6::from_diagonal(&self.prior_sigma.map(|s| s * s)),
                };
                // the second-order level error along the vertical (nav D accel)
                let rot = self.nav_rotation();
                let mut d = Matrix6::zeros();
                d[(2, 2)] = self.vertical_accel_var;
                cov += rot.transpose() * d * rot;
                if self.heading_unobservable {
                    // the leak through the true tilt (see above): remove the 2σ_t² part of
                    // |ĉ_h|² from the vertical body axis (after the fusion: scaling the
                    // nav-horizontal variances instead made the information matrix
                    // ill-conditioned, 1e26 against 30, when the tilt error dominates)
                    let up = (0..3)
                        .max_by(|&a, &b| {
                            self.c_step1[(2, a)]
                                .abs()
                                .total_cmp(&self.c_step1[(2, b)].abs())
                        })
                        .unwrap_or(2);
                    let (cn, ce) = (self.c_step1[(0, up)], self.c_step1[(1, up)]);
                    let h2 = cn * cn + ce * ce;
                    let keep = if h2 > 0.0 {
                        (1.0 - 2.0 * self.tilt_error_var() / h2).max(0.0)
                    } else {
                        0.0
                    };
                    let removed = (1.0 - keep) * (cn * cn * leak_var[0] + ce * ce * leak_var[1]);
                    let k = 3 + up;
                    cov[(k, k)] = (cov[(k, k)] - removed).max(0.0);
                    // which body axis is north is not known: the horizontal body gyro
                    // biases (those not mostly vertical) are reported at their prior
                    for i in 3..6 {
                        if self.c_step1[(2, i - 3)].abs() < std::f64::consts::FRAC_1_SQRT_2 {
                            for j in 0..6 {
                                cov[(i, j)] = 0.0;
                                cov[(j, i)] = 0.0;
                            }
                            cov[(i, i)] = self.prior_sigma[i] * self.prior_sigma[i];
                        }
                    }
                }
            }
        }
        (mean, cov)
    }

    /// Variance (rad², per horizontal axis) of the coarse tilt error: the horizontal
    /// accelerometer-bias prior and the mean's white noise over g.
    fn tilt_error_var(&self) -> f64 {
        let g = self.site.g_n.norm();
        let vrw = self.vrw.max();
        (self.prior_sigma[0].powi(2) + vrw * vrw / self.duration.max(1e-9)) / (g * g)
    }

    /// Unknown mode: how the start's bias-driven attitude error ε = J b enters the step-1
    /// nav means, `[[−[gⁿ×] J]; [[ω_ieⁿ×] J]]` (6×6 over the body biases): the accelerometer
    /// samples see ε × gⁿ, the gyro samples ω_ieⁿ × ε.
    fn step1_leak(&self) -> Matrix6<f64> {
        let j = &self.bias_jacobian;
        let mut l = Matrix6::zeros();
        l.fixed_view_mut::<3, 6>(0, 0)
            .copy_from(&(-skew(&self.site.g_n) * j));
        l.fixed_view_mut::<3, 6>(3, 0)
            .copy_from(&(skew(&self.site.w_ie_n) * j));
        l
    }

    /// Unknown mode: attitude covariance due to the bias components the coarse attitude
    /// absorbed (u = (a_N, a_E, g_E) in nav axes, [`bias_attitude_jacobian`]), which
    /// step 2 cannot see because b̄ absorbed them too: `J P_b Jᵀ`.
    fn unobservable_attitude_cov(&self, bias_cov: &Matrix6<f64>) -> Matrix3<f64> {
        self.bias_jacobian * bias_cov * self.bias_jacobian.transpose()
    }

    fn advance_nominal(&self, nominal: &mut AttitudeNominal, sum: &Increments) {
        let u = self.step1.mean();
        let inc = Increments {
            dtheta: sum.dtheta - u.fixed_rows::<3>(3) * sum.dt,
            dv: sum.dv - u.fixed_rows::<3>(0) * sum.dt,
            dt: sum.dt,
        };
        self.site
            .step(&mut nominal.v_n, &mut nominal.attitude, &inc);
    }
}

impl FineModel<9, 6> for ProposedModel {
    type Nominal = ProposedNominal;
    type Process = ProposedProcess;

    fn method(&self) -> Method {
        Method::Proposed
    }

    fn process(&self) -> &ProposedProcess {
        &self.process
    }

    fn sample(
        &mut self,
        nominal: &mut ProposedNominal,
        dt: f64,
        gyro: &Vector3<f64>,
        accel: &Vector3<f64>,
    ) -> Result<(), AlignError> {
        let (a, g) = self.sampler.sample(accel, gyro);
        self.step1
            .push(&Vector6::new(a[0], a[1], a[2], g[0], g[1], g[2]));
        if dt == 0.0 {
            return Ok(());
        }
        self.duration += dt;
        if let Some(sum) = self.blocks.add(&Increments::from_rates(accel, gyro, dt)) {
            self.advance_nominal(&mut nominal.inner, &sum);
        }
        Ok(())
    }

    fn update(
        &self,
        state: FineState<ProposedNominal, 9>,
        options: &UpdateOptions,
        monitor: &mut Monitor,
    ) -> Result<FineState<ProposedNominal, 9>, AlignError> {
        let mut state = measure(state, &self.velocity, options, monitor)?;
        if let Some(reference) = &self.reference {
            state = measure(state, reference, options, monitor)?;
        }
        Ok(state)
    }

    fn nis_dof(&self) -> usize {
        if self.reference.is_some() {
            6
        } else {
            3
        }
    }

    fn bias(&self, _state: &FineState<ProposedNominal, 9>) -> (Vector6<f64>, Matrix6<f64>) {
        self.bias_estimate()
    }

    fn attitude(
        &self,
        state: &FineState<ProposedNominal, 9>,
        bias_cov: &Matrix6<f64>,
    ) -> (Matrix3<f64>, Matrix3<f64>) {
        if self.reference.is_none() {
            // Unknown mode: step 1's means come from the start attitude, so the compensated
            // data agree with it exactly and step 2's apparent levelling and gyrocompassing
            // carry no information (its model lacks the bias that b̄ absorbed); it only
            // adds the noise of its own fit (field grid, navigation tight: heading error
            // RMS 0.056° against the start's 0.049°, level NEES 2.8 on 2 dof). The start
            // attitude is reported, with its covariance: white-noise part plus bias-driven
            // part.
            let mut cov = self.start_noise + self.unobservable_attitude_cov(bias_cov);
            // a heading σ beyond π means "unknown": cap it there
            cap_at_pi(&mut cov, 2);
            return (self.c_step1, cov);
        }
        (
            state.nominal.inner.attitude.c_b_n(),
            block3(&state.error.cov(), 3),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The projected-normal moments against a direct Monte Carlo of the angle of
    /// (μ + x, y), x, y ~ N(0, 1), and their uniform (μ = 0) limit.
    #[test]
    fn heading_error_moments_match_the_angle_distribution() {
        use rand::SeedableRng;
        use rand_distr::{Distribution, StandardNormal};
        let (a, b) = heading_error_moments(0.0);
        assert!((a - 1.5).abs() < 1e-9 && (b - 0.5).abs() < 1e-9, "{a} {b}");
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        for mu in [0.5, 1.24, 3.0] {
            let n = 200_000;
            let (mut sn, mut se) = (0.0, 0.0);
            for _ in 0..n {
                let x: f64 = StandardNormal.sample(&mut rng);
                let y: f64 = StandardNormal.sample(&mut rng);
                let th = y.atan2(mu + x);
                sn += (th.cos() - 1.0).powi(2);
                se += th.sin().powi(2);
            }
            let (m_n, m_e) = heading_error_moments(mu);
            // 200k samples: relative standard error of these means < 0.5 %; 2 % allowed
            let (d_n, d_e) = (sn / n as f64 / m_n - 1.0, se / n as f64 / m_e - 1.0);
            assert!(
                d_n.abs() < 0.02 && d_e.abs() < 0.02,
                "μ {mu}: {d_n:e} {d_e:e}"
            );
        }
    }
}
