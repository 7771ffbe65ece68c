//! Traditional fine alignment: the 15-state error model of eq. 16 (`taraz_sins::Sins15`)
//! augmented with 3 constant reference-attitude error states (`taraz_filter::Augmented`),
//! driven by [`FineAligner`]; nominal state by `taraz_sins::SummedStrapdown`
//! (`Strapdown` on summed increments); measurements: position fix, zero velocity and,
//! when known, the reference attitude.
//!
//! State (18): [δr (l, L, h: rad, rad, m), δV (NED, m/s), ε (NED, rad), β_a (body, m/s²),
//! β_g (body, rad/s), ν (NED, rad)], where δr, δV, ε are estimated − true, β = b − b̂ is
//! the bias still left in the compensated measurements (so eq. 16's +C_b^n β_a and
//! −C_b^n β_g hold with measured = true + bias), and ν is the constant error of the
//! reference attitude (zero, with zero variance, in the unknown-attitude mode). ν lives in
//! the filter only (`AugmentedNominal` retains it at injection).
//!
//! Linearisation: at the stationary specific force f^n = −g^n (the body is known to be at
//! rest; the noisy interval mean Ĉ f̄ would put a spurious horizontal f^n into [f^n×] ε,
//! coupling the large heading variance of the unknown mode into δV and faking
//! observability of the level/accel-bias and heading/east-gyro directions), and at the
//! *first* attitude estimate: moving the linearisation point with every correction makes
//! the body-frame bias mapping C_b^n time-varying in the model — a fake rotation that
//! leaks information into the unobservable directions (measured in the unknown mode,
//! navigation grade: σ of the horizontal accel biases fell from 1414 µg to 16 µg). With F
//! constant, the driver computes (Φ, Q_d) once per interval length.

use nalgebra::{Matrix3, Matrix6, SMatrix, Vector3, Vector6};
use taraz_filter::{Augmented, AugmentedNominal, CovarianceStore, UpdateOptions};
use taraz_sins::error_model::{OperatingPoint, Sins15};
use taraz_sins::{
    Attitude, Increments, NavState, PositionFix, ReferenceAttitude, SinsNominal, Strapdown,
    SummedStrapdown, ZeroVelocity,
};

use crate::aligner::{Method, Start};
use crate::coarse::{bias_attitude_jacobian, vertical_accel_second_order_var};
use crate::config::{AlignConfig, Mode};
use crate::driver::{block3, cap_sigma, measure, FineAligner, FineModel, FineState, Monitor};
use crate::error::AlignError;
use crate::inertial::MotionLinearization;
use crate::report::HEADING_SIGMA_LIMIT;

/// 15-state model plus 3 constant reference-error states.
pub type TraditionalProcess = Augmented<Sins15, 15, 12, 3, 18>;
/// SINS nominal state plus the retained reference-error estimate.
pub type TraditionalNominal = AugmentedNominal<SinsNominal, 15, 3, 18>;
/// The traditional aligner: [`TraditionalModel`] in the [`FineAligner`] driver.
pub type TraditionalAligner = FineAligner<TraditionalModel, 18, 0>;

/// What the traditional aligner adds to the framework (see the module docs).
#[derive(Debug, Clone)]
pub struct TraditionalModel {
    process: TraditionalProcess,
    mechanisation: SummedStrapdown,
    position: PositionFix,
    velocity: ZeroVelocity,
    reference: Option<ReferenceAttitude>,
    moving: bool,
    method: Method,
    g_n: Vector3<f64>,
    /// Unknown mode with a start heading σ above [`HEADING_SIGMA_LIMIT`]: the start's
    /// heading variance, rad² (reported as is; see [`TraditionalAligner::from_start`]).
    heading_unobservable: Option<f64>,
    gyro_prior: f64,
    /// Unknown mode: [`vertical_accel_second_order_var`], m²/s⁴ (0 with a reference).
    vertical_accel_var: f64,
    /// Moving base: the first-estimate linearisation point along the motion.
    motion: Option<MotionLinearization>,
}

/// Samples per nominal step of the moving-base variant ([`TraditionalAligner::moving_base`]):
/// the multi-sample coning/sculling update (`taraz_sins::ConingSculling`), the nonlinear
/// strapdown step at a quarter of the sample rate. Four, not two: the coning drift is the
/// same for 1, 2 and 4 samples per block (`taraz-sins/tests/multi_sample.rs`), the
/// moving-base Monte Carlo is unchanged to 3 digits, and the cost per sample is 1.63× the
/// traditional aligner's in instructions against 2.00× with two (docs/performance.md).
pub const MOVING_BASE_SUBSAMPLES: usize = 4;

/// Factor on the start's white-noise σ in the traditional aligner's prior (see
/// [`TraditionalAligner::from_start`]).
pub const START_NOISE_INFLATION: f64 = 10.0;

/// Largest heading σ of the traditional aligner's prior, rad (see
/// [`TraditionalAligner::from_start`]).
pub const HEADING_PRIOR_LIMIT: f64 = 1.0;

pub(crate) fn mech_err(e: taraz_sins::MechanisationError) -> AlignError {
    AlignError::Degenerate(format!("mechanisation: {e}"))
}

pub(crate) fn attitude_of(c_b_n: &Matrix3<f64>) -> Result<Attitude, AlignError> {
    Attitude::from_c_b_n(c_b_n)
        .map_err(|e| AlignError::Config(format!("start attitude is not a rotation: {e}")))
}

/// Operating point at rest: v = 0, f^b = C_n^b (−g^n).
pub(crate) fn rest_point(cfg: &AlignConfig, c_b_n: &Matrix3<f64>) -> OperatingPoint {
    let g_n = cfg.earth.gravity_n(&cfg.position);
    OperatingPoint {
        pos: cfg.position,
        v_n: Vector3::zeros(),
        c_b_n: *c_b_n,
        f_b: -(c_b_n.transpose() * g_n),
    }
}

impl TraditionalAligner {
    /// The moving-base variant (sway, vibration): the same 15 (+3)-state model, but the
    /// nominal state is integrated in blocks of [`MOVING_BASE_SUBSAMPLES`] samples with
    /// the sub-samples' coning and sculling (`SummedStrapdown::compensated`; 2 or 1 when
    /// the update interval is not a multiple), the covariance is propagated once per
    /// update with `F` re-evaluated at the current nominal attitude (the attitude really
    /// turns, so the first-estimate rule of the static aligner does not apply) and
    /// discretised by the second-order series. Start from the inertial-frame coarse
    /// solution at the first sample.
    pub fn moving_base(cfg: &AlignConfig, start: &Start) -> Result<Self, AlignError> {
        let mut c = cfg.clone();
        // the largest of 4, 2, 1 that divides the update interval
        c.nominal_interval = [MOVING_BASE_SUBSAMPLES, 2, 1]
            .into_iter()
            .find(|n| cfg.update_interval % n == 0)
            .unwrap_or(1);
        c.cov_interval = cfg.update_interval;
        let mut a = Self::from_start(&c, start)?;
        let m = a.model_mut();
        m.mechanisation =
            SummedStrapdown::compensated(Strapdown::new(cfg.earth), c.nominal_interval);
        m.moving = true;
        m.motion = Some(MotionLinearization::new(
            &start.c_b_n,
            cfg.earth.omega_ie_n(cfg.position.lat),
        ));
        m.method = Method::Inertial;
        m.process.inner.method = taraz_filter::Discretization::SecondOrderPsd;
        Ok(a)
    }

    /// Start from `initial` C_b^n ([`Start::given`]: no start noise).
    pub fn new(cfg: &AlignConfig, initial: &Matrix3<f64>) -> Result<Self, AlignError> {
        Self::from_start(cfg, &Start::given(*initial))
    }

    /// Start from `start`: the reference in the known-attitude mode, an analytic (coarse)
    /// solution otherwise. Unknown mode: the start's error is the bias-driven part
    /// `ε₀ = J b` ([`bias_attitude_jacobian`]: the coarse attitude absorbs the horizontal
    /// accelerometer and the east gyro bias) plus its white-noise part, so
    /// `P₀(ε, ε) = J P_b Jᵀ + κ² N`, `P₀(ε, b) = J P_b` — with independent blocks the level
    /// σ would come out below the accelerometer-bias floor, and without `N` the heading σ
    /// would ignore the gyro white noise. The EKF re-uses the data the start came from, so
    /// the white-noise part is inflated (κ = 10, [`START_NOISE_INFLATION`]): the data are
    /// not counted twice (posterior ≥ 0.995 of the data-only σ; with κ = 1 the heading σ
    /// came out at floor/√2), while the EKF stays in its small-angle domain.
    ///
    /// When the start's heading σ (√(J P_b Jᵀ + N)_DD) exceeds [`HEADING_SIGMA_LIMIT`],
    /// the linearisation does not hold: the neglected second-order terms of the heading
    /// error, δψ²/2·Ω cos L (cos δψ ≈ 1) and δψ·β_g (the bias rotated by the heading error,
    /// β_g ≈ δψ·Ω cos L at the coarse start), are ≈ 1.5 δψ of the first-order δψ·Ω cos L,
    /// over 25 % at 1σ. The EKF still runs (its level and vertical biases stay honest), but
    /// the heading is reported with the start's σ (capped at π) and the gyro biases at
    /// their prior, i.e. unobservable — the heading as the coarse and proposed methods
    /// report it; the vertical gyro bias goes too (the wrong-heading EKF corrupts it). Measured (docs/paper-reproduction.md, field grid): heading NEES
    /// 19-95 and bias NEES up to 10⁷ on industrial MEMS, horizontal gyro-bias NEES 90-200 at
    /// σ_ψ ≈ 46° before; in band at σ_ψ ≤ 4.8°.
    pub fn from_start(cfg: &AlignConfig, start: &Start) -> Result<Self, AlignError> {
        cfg.validate()?;
        let initial = &start.c_b_n;
        let attitude = attitude_of(initial)?;
        let position = PositionFix::from_metres(
            cfg.position,
            Vector3::repeat(cfg.position_sigma),
            &cfg.earth,
        );
        let mut p = SMatrix::<f64, 18, 18>::zeros();
        for i in 0..3 {
            p[(i, i)] = position.sigma[i].powi(2);
            p[(3 + i, 3 + i)] = cfg.priors.velocity.powi(2);
            p[(9 + i, 9 + i)] = cfg.priors.accel_bias.powi(2);
            p[(12 + i, 12 + i)] = cfg.priors.gyro_bias.powi(2);
        }
        let mut heading_unobservable = None;
        let reference = match &cfg.mode {
            Mode::KnownAttitude { reference, sigma } => {
                // the nominal starts at the reference, so ε₀ = ν exactly.
                let s2 = sigma * sigma;
                for i in 0..3 {
                    for (r, c) in [(6, 6), (15, 15), (6, 15), (15, 6)] {
                        p[(r + i, c + i)] = s2;
                    }
                }
                Some(ReferenceAttitude::new(
                    attitude_of(reference)?,
                    cfg.attitude_white_sigma,
                ))
            }
            Mode::UnknownAttitude => {
                let j = bias_attitude_jacobian(cfg, initial);
                let pb = p.fixed_view::<6, 6>(9, 9).into_owned();
                let pee = j * pb * j.transpose()
                    + start.noise_cov * (START_NOISE_INFLATION * START_NOISE_INFLATION);
                let peb = j * pb;
                let heading_var = (j * pb * j.transpose() + start.noise_cov)[(2, 2)];
                if heading_var.max(0.0).sqrt() > HEADING_SIGMA_LIMIT {
                    heading_unobservable = Some(heading_var);
                }
                p.fixed_view_mut::<3, 3>(6, 6).copy_from(&pee);
                p.fixed_view_mut::<3, 6>(6, 9).copy_from(&peb);
                p.fixed_view_mut::<6, 3>(9, 6).copy_from(&peb.transpose());
                // a linearised heading error beyond ~1 rad is meaningless (the EKF would
                // corrupt the level through the Earth-rate coupling: roll 11° on a MEMS
                // log with a heading σ of π); such a heading is reported unobservable
                cap_sigma(&mut p, 8, HEADING_PRIOR_LIMIT);
                None
            }
        };
        let sins = Sins15::new(cfg.earth, cfg.noise, rest_point(cfg, initial));
        let model = TraditionalModel {
            process: Augmented::constants(sins),
            mechanisation: SummedStrapdown::new(Strapdown::new(cfg.earth), cfg.nominal_interval),
            position,
            velocity: ZeroVelocity {
                sigma_m_s: cfg.velocity_sigma,
            },
            reference,
            moving: false,
            method: Method::Traditional,
            g_n: cfg.earth.gravity_n(&cfg.position),
            heading_unobservable,
            gyro_prior: cfg.priors.gyro_bias,
            vertical_accel_var: if reference.is_none() {
                vertical_accel_second_order_var(cfg)
            } else {
                0.0
            },
            motion: None,
        };
        let nominal =
            AugmentedNominal::new(SinsNominal::new(NavState::at_rest(cfg.position, attitude)));
        FineAligner::with_model(cfg, model, nominal, p)
    }
}

impl FineModel<18, 0> for TraditionalModel {
    type Nominal = TraditionalNominal;
    type Process = TraditionalProcess;

    fn method(&self) -> Method {
        self.method
    }

    fn process(&self) -> &TraditionalProcess {
        &self.process
    }

    /// Moving base: `F` at the start attitude carried along by the measured gyros
    /// (`inertial::MotionLinearization`: the sway, not the filter's corrections), with the
    /// specific force of a body that only rotates, f^b = Cᵀ (−g^n) (the noisy measured mean
    /// would leak heading variance into δV, as at rest).
    fn relinearize(&mut self, _nominal: &TraditionalNominal) -> bool {
        let Some(motion) = self.motion.as_mut() else {
            return false;
        };
        let c = motion.point();
        let p = &mut self.process.inner.point;
        p.c_b_n = c;
        p.f_b = -(c.transpose() * self.g_n);
        true
    }

    fn sample(
        &mut self,
        nominal: &mut TraditionalNominal,
        dt: f64,
        gyro: &Vector3<f64>,
        accel: &Vector3<f64>,
    ) -> Result<(), AlignError> {
        if dt == 0.0 {
            return Ok(());
        }
        let nav = &mut nominal.inner;
        if let Some(motion) = self.motion.as_mut() {
            motion.add(&(gyro * dt), dt);
        }
        let inc = nav.compensate(&Increments::from_rates(accel, gyro, dt));
        if let Some(next) = self.mechanisation.push(&nav.nav, &inc).map_err(mech_err)? {
            nav.nav = next;
        }
        Ok(())
    }

    fn update(
        &self,
        state: FineState<TraditionalNominal, 18>,
        options: &UpdateOptions,
        monitor: &mut Monitor,
    ) -> Result<FineState<TraditionalNominal, 18>, AlignError> {
        let mut state = measure(state, &self.position, options, monitor)?;
        state = measure(state, &self.velocity, options, monitor)?;
        if let Some(reference) = &self.reference {
            state = measure(state, reference, options, monitor)?;
        }
        Ok(state)
    }

    fn nis_dof(&self) -> usize {
        if self.reference.is_some() {
            9
        } else {
            6
        }
    }

    fn bias(&self, state: &FineState<TraditionalNominal, 18>) -> (Vector6<f64>, Matrix6<f64>) {
        let n = &state.nominal.inner;
        let x = state.error.mean();
        let (a, g) = (n.accel_bias, n.gyro_bias);
        let b = Vector6::new(a[0], a[1], a[2], g[0], g[1], g[2]) + x.fixed_rows::<6>(9);
        let mut cov = state.error.cov().fixed_view::<6, 6>(9, 9).into_owned();
        if self.vertical_accel_var > 0.0 {
            // the second-order level error along the vertical (nav D accel)
            let c = n.nav.attitude.c_b_n();
            let v = c.row(2).transpose();
            let mut a = cov.fixed_view_mut::<3, 3>(0, 0);
            a += v * v.transpose() * self.vertical_accel_var;
        }
        if self.heading_unobservable.is_some() {
            // heading not small: the gyro biases are at their prior, uncorrelated with the
            // rest (see `from_start`): the horizontal ones are rotated by the unknown
            // heading, and the vertical one is corrupted through the wrong-heading
            // linearisation (field grid, industrial MEMS: its NEES 2.5 to 10⁶)
            let c = n.nav.attitude.c_b_n();
            let mut rot = Matrix6::zeros();
            rot.fixed_view_mut::<3, 3>(0, 0).copy_from(&c);
            rot.fixed_view_mut::<3, 3>(3, 3).copy_from(&c);
            let mut cn = rot * cov * rot.transpose();
            for i in [3, 4, 5] {
                for j in 0..6 {
                    cn[(i, j)] = 0.0;
                    cn[(j, i)] = 0.0;
                }
                cn[(i, i)] = self.gyro_prior * self.gyro_prior;
            }
            cov = taraz_filter::symmetrize(&(rot.transpose() * cn * rot));
        }
        (b, cov)
    }

    fn attitude(
        &self,
        state: &FineState<TraditionalNominal, 18>,
        _bias_cov: &Matrix6<f64>,
    ) -> (Matrix3<f64>, Matrix3<f64>) {
        let mut cov = block3(&state.error.cov(), 6);
        let mut c_b_n = state.nominal.inner.nav.attitude.c_b_n();
        if self.moving {
            // the samples of the open block (fewer than MOVING_BASE_SUBSAMPLES): the
            // attitude at the last sample, not at the last block's end
            let mut m = self.mechanisation;
            if let Ok(Some(s)) = m.flush(&state.nominal.inner.nav) {
                c_b_n = s.attitude.c_b_n();
            }
        }
        if let Some(var) = self.heading_unobservable {
            // the start's heading σ, capped at π (≥ 90° reads "unknown"), uncorrelated
            for j in 0..3 {
                cov[(2, j)] = 0.0;
                cov[(j, 2)] = 0.0;
            }
            cov[(2, 2)] = var.min(std::f64::consts::PI * std::f64::consts::PI);
        }
        (c_b_n, cov)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use taraz_earth::Geodetic;
    use taraz_filter::ProcessJacobian;
    use taraz_sins::error_model::ImuNoise;

    /// The three classic unobservable directions at rest (tilt ↔ horizontal accel bias
    /// with the gyro biases that keep the tilt constant; heading ↔ east gyro bias) leave
    /// δr and δV untouched for all time: Φ(t) u has zero velocity part — through the
    /// aligner's own process model (Sins15 augmented, discretised by the framework).
    #[test]
    fn static_unobservable_directions() {
        let pos = Geodetic::from_degrees(34.35, 58.68, 1000.0);
        let noise = ImuNoise::isotropic(1e-4, 1e-6, 0.0, 0.0).unwrap();
        let cfg = AlignConfig::new(pos, Mode::UnknownAttitude, noise);
        let c = Attitude::from_euler(0.01, -0.03, 0.5).c_b_n();
        let process: TraditionalProcess =
            Augmented::constants(Sins15::new(cfg.earth, cfg.noise, rest_point(&cfg, &c)));
        let phi = process
            .discrete(&SMatrix::zeros(), &SMatrix::zeros(), 1.0)
            .unwrap()
            .phi;
        let om = cfg.earth.omega_ie;
        let (l, g) = (pos.lat, cfg.earth.gravity(pos.lat, pos.height));
        let d = 1e-4;
        let ct = c.transpose();
        let dirs = [
            (
                Vector3::new(0.0, d, 0.0),
                Vector3::new(-g * d, 0.0, 0.0),
                Vector3::new(-om * l.sin() * d, 0.0, -om * l.cos() * d),
            ),
            (
                Vector3::new(d, 0.0, 0.0),
                Vector3::new(0.0, g * d, 0.0),
                Vector3::new(0.0, om * l.sin() * d, 0.0),
            ),
            (
                Vector3::new(0.0, 0.0, d),
                Vector3::zeros(),
                Vector3::new(0.0, om * l.cos() * d, 0.0),
            ),
        ];
        for (k, (eps, ba_n, bg_n)) in dirs.iter().enumerate() {
            let mut u = SMatrix::<f64, 18, 1>::zeros();
            u.fixed_rows_mut::<3>(6).copy_from(eps);
            u.fixed_rows_mut::<3>(9).copy_from(&(ct * ba_n));
            u.fixed_rows_mut::<3>(12).copy_from(&(ct * bg_n));
            let mut x = u;
            let mut worst: f64 = 0.0;
            for _ in 0..600 {
                x = phi * x;
                worst = worst.max(x.fixed_rows::<3>(3).norm());
            }
            // g·d = 1e-3 m/s² of accel bias would give |δV| ≈ 0.6 m/s after 600 s if it
            // were observable; the null directions give round-off only.
            assert!(worst < 1e-12, "direction {k}: |δV| reached {worst:e}");
            assert!((x.fixed_rows::<3>(6) - eps).norm() < 1e-8);
        }
        // a tilt *without* the matching accel bias is observable: δV grows like g·d·t
        let mut u = SMatrix::<f64, 18, 1>::zeros();
        u[7] = d;
        let x = phi * u;
        assert!(
            (x[3] - g * d).abs() < 1e-3 * g * d,
            "δV_N after 1 s: {}",
            x[3]
        );
    }
}
