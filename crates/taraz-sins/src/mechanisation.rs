//! NED strapdown mechanisation: the continuous-time equations of the paper (eq. 3-5) and a
//! discrete integrator for rate samples or for angle/velocity increments.
//!
//! # Continuous time ([`nav_rates`])
//!
//! ```text
//! [l̇, L̇, ḣ] = [v_E/((N+h) cos L), v_N/(M+h), −v_D]                       (eq. 3)
//! V̇        = C_b^n f^b − (2 ω_ie^n + ω_en^n) × V + g^n,  g^n = [0, 0, g]  (eq. 3)
//! Ċ_b^n    = C_b^n [ω_nb^b ×],  ω_nb^b = ω_ib^b − C_n^b ω_in^n           (eq. 4-5)
//! ```
//!
//! The vector form of V̇ is algebraically the paper's component form (a test checks it
//! against the printed components).
//!
//! # Discrete time ([`Strapdown`])
//!
//! One step from `t_{k−1}` to `t_k = t_{k−1} + Δt` with body increments
//! `Δθ_k = ∫ ω_ib^b dt`, `Δv_k = ∫ f^b dt` (and optionally the previous sample's
//! `Δθ_{k−1}`, `Δv_{k−1}`):
//!
//! 1. Nav-frame terms (g^n, ω_ie^n, ω_en^n) are evaluated at the mid-interval state, found
//!    by a predictor pass with the terms at `t_{k−1}`.
//! 2. Velocity: with `u = Δv_k + δv_scul`, `δv_scul = (Δθ_{k−1} × Δv_k + Δv_{k−1} × Δθ_k) / 12`
//!    (sculling) and `ζ = ω_in^n Δt` (nav-frame rotation over the step),
//!    `V_k = V_{k−1} + Δv_sf^n + (g^n − (2ω_ie^n + ω_en^n) × V_mid) Δt` where
//!    `Δv_sf^n = ∫ C_b^n(t) f^b dt` is taken to second order in the rotations:
//!    `C (u + ½ Δθ×u + ⅙ Δθ×(Δθ×u)) − ½ ζ×(C u) − ⅓ ζ×(C (Δθ×u)) + ⅙ ζ×(ζ×(C u))`,
//!    `C = C_{k−1}` — the expansion of `∫₀¹ exp(−τ[ζ×]) C exp(τ[Δθ×]) dτ · u` (exact to
//!    second order for rates constant over the step). The first-order part is the usual
//!    rotation compensation `½ Δθ × Δv` and `−½ ζ ×` term; the second-order terms matter at
//!    rest, where dropping them leaves a spurious `¼ ζ×(ζ×g) Δt` (≈ 1e-11 m/s per 0.1-s step,
//!    1e-5 m/s after an hour once the vertical channel amplifies it).
//! 3. Position: trapezoidal in velocity with the radii at the mid-point latitude/height.
//! 4. Attitude: `C_k = exp(−[ζ×]) C_{k−1} exp([φ×])`, `φ = Δθ_k + Δθ_{k−1} × Δθ_k / 12`
//!    (coning correction), applied with quaternions.
//!
//! The coning and sculling terms are the single-previous-sample ("two-sample" across
//! consecutive intervals) forms of P. G. Savage, *Strapdown Inertial Navigation
//! Integration Algorithm Design*, Part 1 (attitude) and Part 2 (velocity and position),
//! J. Guidance, Control, and Dynamics 21(1) and 21(2), 1998 (see also the strapdown
//! computation chapter of Titterton & Weston, *Strapdown Inertial Navigation Technology*,
//! 2nd ed., 2004).
//! They assume the angular rate and specific force vary linearly across two consecutive
//! intervals. Rate samples ([`Strapdown::step_rates`]) are treated as constant over the
//! interval, so the increments are `ω Δt`, `f Δt` and the corrections vanish.
//!
//! Blocks of several samples ([`ConingSculling`], [`SummedStrapdown::compensated`],
//! [`Strapdown::step_compensated`]): the coning and sculling of the sub-samples are summed
//! at the sample rate (Savage's recursive form), and steps 1-4 run once per block with
//! `Δθ, Δv` the block sums and `φ = Σ Δθ + β`, `u = Σ Δv + δv_scul`.
//!
//! Exactness at rest: with ideal stationary increments `Δθ = Cᵀζ` the nav-frame rotation and
//! the body rotation cancel exactly (`C exp([Cᵀζ×]) = exp([ζ×]) C`), and in `Δv_sf^n` the
//! first-order (`½ Δθ×`, `−½ ζ×`) and second-order (`⅙, −⅓, ⅙`) rotation terms cancel, so
//! the state stays put up to rounding (tested over an hour at 10 Hz).

use nalgebra::{Matrix3, Vector3};
use taraz_earth::{Earth, Geodetic};

use crate::attitude::{quat_exp, Attitude};
use crate::nav::NavState;
use crate::skew;

/// Time derivatives of the navigation state (eq. 3-5).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NavRates {
    /// `[l̇, L̇, ḣ]` in rad/s, rad/s, m/s (state order `[l, L, h]`).
    pub pos_dot: Vector3<f64>,
    /// `V̇ = [v̇_N, v̇_E, v̇_D]`, m/s².
    pub v_dot: Vector3<f64>,
    /// `Ċ_b^n = C_b^n [ω_nb^b ×]`, 1/s.
    pub c_b_n_dot: Matrix3<f64>,
}

/// Continuous-time NED mechanisation (paper eq. 3-5): given position, NED velocity `v_n`
/// (m/s), C_b^n, specific force `f_b` (m/s²) and body rate `w_ib_b` (rad/s, both true
/// values in the body frame), return `[l̇, L̇, ḣ]`, `V̇` and `Ċ_b^n`. Singular at the poles.
pub fn nav_rates(
    earth: &Earth,
    pos: &Geodetic,
    v_n: &Vector3<f64>,
    c_b_n: &Matrix3<f64>,
    f_b: &Vector3<f64>,
    w_ib_b: &Vector3<f64>,
) -> NavRates {
    let w_ie = earth.omega_ie_n(pos.lat);
    let w_en = earth.omega_en_n(pos, v_n);
    let g_n = earth.gravity_n(pos);
    let pos_dot = earth.position_rates(pos, v_n);
    let v_dot = c_b_n * f_b - (2.0 * w_ie + w_en).cross(v_n) + g_n;
    let w_nb_b = w_ib_b - c_b_n.transpose() * (w_ie + w_en);
    let c_b_n_dot = c_b_n * skew(&w_nb_b);
    NavRates {
        pos_dot,
        v_dot,
        c_b_n_dot,
    }
}

/// Body-frame sensor increments over one interval `dt` (s): `dtheta = ∫ ω_ib^b dt` (rad),
/// `dv = ∫ f^b dt` (m/s), both integrated in the body frame as delivered by the IMU.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Increments {
    /// Angle increment Δθ, rad.
    pub dtheta: Vector3<f64>,
    /// Velocity increment Δv, m/s.
    pub dv: Vector3<f64>,
    /// Interval length Δt, s (> 0).
    pub dt: f64,
}

impl Increments {
    /// Increments of rates held constant over `dt`: `Δθ = ω dt`, `Δv = f dt`.
    pub fn from_rates(f_b: &Vector3<f64>, w_ib_b: &Vector3<f64>, dt: f64) -> Self {
        Self {
            dtheta: w_ib_b * dt,
            dv: f_b * dt,
            dt,
        }
    }
}

/// The body increments of one block of sub-samples with their coning and sculling sums
/// ([`ConingSculling`]), the input of [`Strapdown::step_compensated`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CompensatedIncrements {
    /// `α = Σ_l Δθ_l`, rad.
    pub dtheta: Vector3<f64>,
    /// `υ = Σ_l Δv_l`, m/s.
    pub dv: Vector3<f64>,
    /// Coning `β`, rad: the block's rotation vector is `φ = α + β`.
    pub coning: Vector3<f64>,
    /// Sculling `δv_scul`, m/s: `u = υ + δv_scul` (the rotation compensation `½ α × u`
    /// and the nav-frame terms are the step's).
    pub sculling: Vector3<f64>,
    /// Block length `Σ_l Δt_l`, s.
    pub dt: f64,
}

const NO_BLOCK: CompensatedIncrements = CompensatedIncrements {
    dtheta: Vector3::new(0.0, 0.0, 0.0),
    dv: Vector3::new(0.0, 0.0, 0.0),
    coning: Vector3::new(0.0, 0.0, 0.0),
    sculling: Vector3::new(0.0, 0.0, 0.0),
    dt: 0.0,
};

/// Multi-sub-sample coning and sculling: the body increments `Δθ_l`, `Δv_l` of the samples
/// of one block are summed at the sample rate with Savage's recursive high-rate terms
///
/// ```text
/// β      += ½ (α_{l−1} + Δθ_{l−1}/6) × Δθ_l
/// δv_scul += ½ [(α_{l−1} + Δθ_{l−1}/6) × Δv_l + (υ_{l−1} + Δv_{l−1}/6) × Δθ_l]
/// ```
///
/// (`α_{l−1}`, `υ_{l−1}` the sums so far in the block, `Δθ_{l−1}`, `Δv_{l−1}` the previous
/// sample, from the previous block at `l = 1`), so the nonlinear step
/// ([`Strapdown::step_compensated`]) runs once per block. Savage, *Strapdown Inertial
/// Navigation Integration Algorithm Design*, Part 1 eq. for β and Part 2 for the sculling
/// (J. Guidance, Control, and Dynamics 21(1), 21(2), 1998). One sample per block is
/// exactly the two-sample form of [`Strapdown::step_increments`] (`Δθ_{k−1} × Δθ_k / 12`);
/// two samples give `(1/12) Δθ₀ × Δθ₁ + (7/12) Δθ₁ × Δθ₂`, which for rates linear in time
/// equals Miller's/Ignagni's two-sample `(2/3) Δθ₁ × Δθ₂` (both exact to third order in the
/// step). Under classical coning (half-angle a, frequency Ω, sample interval h) the
/// attitude drift is `a² Ω (Ω h)⁴ / 60` with 1, 2 or 4 samples per block (measured in
/// `tests/multi_sample.rs`, within 0.2 %); the velocity error is fourth order in h too,
/// its coefficient growing with the block (the block's second-order rotation terms
/// `⅙ α × (α × u)` assume a constant rate). The third-order rotation-vector terms of the
/// block (`α × (α × ω)/12`) are dropped, `O(|α|³)` per block. At rest the increments are
/// parallel and every term vanishes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConingSculling {
    /// Accumulate `β` and `δv_scul` (`false`: plain sums, as [`IncrementBlocks`]).
    pub enabled: bool,
    sum: CompensatedIncrements,
    count: usize,
    last: Option<(Vector3<f64>, Vector3<f64>)>,
}

impl ConingSculling {
    /// An empty accumulator with the terms on.
    pub fn new() -> Self {
        Self {
            enabled: true,
            sum: NO_BLOCK,
            count: 0,
            last: None,
        }
    }

    /// Samples in the open block.
    pub fn pending(&self) -> usize {
        self.count
    }

    /// Adds one sample's increments (validated by the caller).
    #[inline]
    pub fn add(&mut self, inc: &Increments) {
        if self.enabled {
            let (pa, pv) = self
                .last
                .map_or((Vector3::zeros(), Vector3::zeros()), |(a, v)| {
                    (a / 6.0, v / 6.0)
                });
            let a = self.sum.dtheta + pa;
            let v = self.sum.dv + pv;
            self.sum.coning += 0.5 * a.cross(&inc.dtheta);
            self.sum.sculling += 0.5 * (a.cross(&inc.dv) + v.cross(&inc.dtheta));
        }
        self.sum.dtheta += inc.dtheta;
        self.sum.dv += inc.dv;
        self.sum.dt += inc.dt;
        self.count += 1;
        self.last = Some((inc.dtheta, inc.dv));
    }

    /// Takes the open block (`None` when empty); the last sample is kept for the next
    /// block's first term.
    pub fn take(&mut self) -> Option<CompensatedIncrements> {
        if self.count == 0 {
            return None;
        }
        self.count = 0;
        Some(std::mem::replace(&mut self.sum, NO_BLOCK))
    }
}

impl Default for ConingSculling {
    fn default() -> Self {
        Self::new()
    }
}

/// Errors of the discrete integrator.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MechanisationError {
    /// The time step is not a finite positive number.
    #[error("time step must be finite and > 0, got {0}")]
    BadTimeStep(f64),
    /// An input increment or rate is NaN or infinite.
    #[error("non-finite sensor input")]
    NonFiniteInput,
    /// The state left the domain of the NED mechanisation (non-finite, or at a pole).
    #[error("navigation state is non-finite or at a pole: {0:?}")]
    BadState(Geodetic),
}

/// Discrete NED strapdown integrator (see module docs for the algorithm and sources).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Strapdown {
    /// Earth model (radii, gravity, Earth rate).
    pub earth: Earth,
    /// Apply the coning and sculling corrections when a previous sample is given
    /// (default `true`). Rotation compensation `½ Δθ × Δv` is always applied.
    pub coning_sculling: bool,
}

impl Default for Strapdown {
    fn default() -> Self {
        Self::new(Earth::default())
    }
}

/// Nav-frame terms at one state.
struct NavTerms {
    g_n: Vector3<f64>,
    w_ie: Vector3<f64>,
    w_en: Vector3<f64>,
}

impl NavTerms {
    fn at(earth: &Earth, pos: &Geodetic, v_n: &Vector3<f64>) -> Self {
        Self {
            g_n: earth.gravity_n(pos),
            w_ie: earth.omega_ie_n(pos.lat),
            w_en: earth.omega_en_n(pos, v_n),
        }
    }
}

impl Strapdown {
    /// Integrator over `earth` with coning/sculling corrections on.
    pub fn new(earth: Earth) -> Self {
        Self {
            earth,
            coning_sculling: true,
        }
    }

    /// One step with rate samples `f_b` (m/s²) and `w_ib_b` (rad/s) held constant over `dt`.
    pub fn step_rates(
        &self,
        state: &NavState,
        f_b: &Vector3<f64>,
        w_ib_b: &Vector3<f64>,
        dt: f64,
    ) -> Result<NavState, MechanisationError> {
        self.step_increments(state, &Increments::from_rates(f_b, w_ib_b, dt), None)
    }

    /// One step with increments `inc` over `inc.dt`; `prev` = the previous interval's
    /// increments (for coning/sculling; `None` for the first sample).
    pub fn step_increments(
        &self,
        state: &NavState,
        inc: &Increments,
        prev: Option<&Increments>,
    ) -> Result<NavState, MechanisationError> {
        let dt = inc.dt;
        if !(dt.is_finite() && dt > 0.0) {
            return Err(MechanisationError::BadTimeStep(dt));
        }
        let finite = |v: &Vector3<f64>| v.iter().all(|x| x.is_finite());
        if !(finite(&inc.dtheta) && finite(&inc.dv)) {
            return Err(MechanisationError::NonFiniteInput);
        }
        check_state(state)?;

        // Body-frame corrections.
        let (coning, sculling) = match (prev, self.coning_sculling) {
            (Some(p), true) => {
                if !(finite(&p.dtheta) && finite(&p.dv)) {
                    return Err(MechanisationError::NonFiniteInput);
                }
                (
                    p.dtheta.cross(&inc.dtheta) / 12.0,
                    (p.dtheta.cross(&inc.dv) + p.dv.cross(&inc.dtheta)) / 12.0,
                )
            }
            _ => (Vector3::zeros(), Vector3::zeros()),
        };
        self.step_checked(
            state,
            &CompensatedIncrements {
                dtheta: inc.dtheta,
                dv: inc.dv,
                coning,
                sculling,
                dt,
            },
        )
    }

    /// One step over a block of sub-samples whose coning `β` and sculling `δv_scul` were
    /// summed at the sample rate ([`ConingSculling`]): rotation vector `φ = α + β`,
    /// velocity `u = υ + δv_scul`, then the nav-frame part as in
    /// [`Self::step_increments`]. [`Strapdown::coning_sculling`] is not consulted here
    /// (the accumulator applies it).
    pub fn step_compensated(
        &self,
        state: &NavState,
        block: &CompensatedIncrements,
    ) -> Result<NavState, MechanisationError> {
        let dt = block.dt;
        if !(dt.is_finite() && dt > 0.0) {
            return Err(MechanisationError::BadTimeStep(dt));
        }
        let finite = |v: &Vector3<f64>| v.iter().all(|x| x.is_finite());
        if !(finite(&block.dtheta)
            && finite(&block.dv)
            && finite(&block.coning)
            && finite(&block.sculling))
        {
            return Err(MechanisationError::NonFiniteInput);
        }
        check_state(state)?;
        self.step_checked(state, block)
    }

    /// The step proper on validated input.
    fn step_checked(
        &self,
        state: &NavState,
        block: &CompensatedIncrements,
    ) -> Result<NavState, MechanisationError> {
        let dt = block.dt;
        let u = block.dv + block.sculling;
        let phi = block.dtheta + block.coning;

        let c0 = state.attitude.c_b_n();
        let v0 = state.v_n;
        let p0 = state.pos;

        // Predictor: terms at t_{k−1}.
        let t0 = NavTerms::at(&self.earth, &p0, &v0);
        let v1_pred = self.velocity_update(&t0, &c0, &block.dtheta, &u, &v0, &v0, dt);
        let (p_mid, _) = self.position_update(&p0, &v0, &v1_pred, dt);
        let v_mid = 0.5 * (v0 + v1_pred);

        // Corrector: terms at mid-interval.
        let tm = NavTerms::at(&self.earth, &p_mid, &v_mid);
        let v1 = self.velocity_update(&tm, &c0, &block.dtheta, &u, &v0, &v_mid, dt);
        let (_, p1) = self.position_update(&p0, &v0, &v1, dt);

        // Attitude: C_k = exp(−[ζ×]) C_{k−1} exp([φ×]).
        let zeta = (tm.w_ie + tm.w_en) * dt;
        let mut q1 = quat_exp(&(-zeta)) * state.attitude.quaternion() * quat_exp(&phi);
        q1.renormalize();
        let out = NavState {
            pos: p1,
            v_n: v1,
            attitude: Attitude::from_unit_quaternion(q1),
        };
        check_state(&out)?;
        Ok(out)
    }

    /// Run a sequence of increments from `start`, passing each sample's predecessor for the
    /// coning/sculling corrections; returns the final state (`start` for an empty slice).
    pub fn run_increments(
        &self,
        start: &NavState,
        increments: &[Increments],
    ) -> Result<NavState, MechanisationError> {
        let mut s = *start;
        let mut prev: Option<&Increments> = None;
        for inc in increments {
            s = self.step_increments(&s, inc, prev)?;
            prev = Some(inc);
        }
        Ok(s)
    }

    /// `V_k` from the body increments and the nav-frame terms `t`, Coriolis evaluated with
    /// `v_c`. `u = Δv + δv_scul`.
    #[allow(clippy::too_many_arguments)]
    fn velocity_update(
        &self,
        t: &NavTerms,
        c0: &Matrix3<f64>,
        dtheta: &Vector3<f64>,
        u: &Vector3<f64>,
        v0: &Vector3<f64>,
        v_c: &Vector3<f64>,
        dt: f64,
    ) -> Vector3<f64> {
        let zeta = (t.w_ie + t.w_en) * dt;
        let a1 = dtheta.cross(u);
        let a2 = dtheta.cross(&a1);
        let n0 = c0 * u;
        let n1 = c0 * a1;
        let dv_sf_n =
            c0 * (u + 0.5 * a1 + a2 / 6.0) - 0.5 * zeta.cross(&n0) - zeta.cross(&n1) / 3.0
                + zeta.cross(&zeta.cross(&n0)) / 6.0;
        let dv_cor = (t.g_n - (2.0 * t.w_ie + t.w_en).cross(v_c)) * dt;
        v0 + dv_sf_n + dv_cor
    }

    /// Trapezoidal position update; returns `(mid-point, end)` positions.
    fn position_update(
        &self,
        p0: &Geodetic,
        v0: &Vector3<f64>,
        v1: &Vector3<f64>,
        dt: f64,
    ) -> (Geodetic, Geodetic) {
        let v_avg = 0.5 * (v0 + v1);
        let ell = &self.earth.ellipsoid;
        // Mid-point height and latitude (radii at the start), then end point with the radii
        // at the mid-point.
        let h_mid = p0.height - 0.5 * v_avg[2] * dt;
        let lat_mid = p0.lat + 0.5 * v_avg[0] / (ell.meridian_radius(p0.lat) + h_mid) * dt;
        let (m, n) = ell.radii(lat_mid);
        let lat_dot = v_avg[0] / (m + h_mid);
        let lon_dot = v_avg[1] / ((n + h_mid) * lat_mid.cos());
        let mid = Geodetic {
            lat: lat_mid,
            lon: p0.lon + 0.5 * lon_dot * dt,
            height: h_mid,
        };
        let end = Geodetic {
            lat: p0.lat + lat_dot * dt,
            lon: p0.lon + lon_dot * dt,
            height: p0.height - v_avg[2] * dt,
        };
        (mid, end)
    }
}

fn check_state(s: &NavState) -> Result<(), MechanisationError> {
    let p = s.pos;
    let ok = p.lat.is_finite()
        && p.lon.is_finite()
        && p.height.is_finite()
        && p.lat.abs() < std::f64::consts::FRAC_PI_2
        && s.v_n.iter().all(|x| x.is_finite());
    if ok {
        Ok(())
    } else {
        Err(MechanisationError::BadState(p))
    }
}

/// Sums consecutive increments in blocks of `every` samples (`0` is treated as `1`):
/// `Δθ`, `Δv` and `Δt` add. The at-rest fast paths ([`SummedStrapdown`],
/// [`crate::FixedSite`] in the aligners) integrate one block at a time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IncrementBlocks {
    /// Samples per block.
    pub every: usize,
    sum: Increments,
    count: usize,
}

const NO_INCREMENT: Increments = Increments {
    dtheta: Vector3::new(0.0, 0.0, 0.0),
    dv: Vector3::new(0.0, 0.0, 0.0),
    dt: 0.0,
};

impl IncrementBlocks {
    /// Blocks of `every` samples.
    pub fn new(every: usize) -> Self {
        Self {
            every,
            sum: NO_INCREMENT,
            count: 0,
        }
    }

    /// Number of samples in the open block.
    pub fn pending(&self) -> usize {
        self.count
    }

    /// Adds one sample; returns the completed block when this sample completes it.
    #[inline]
    pub fn add(&mut self, inc: &Increments) -> Option<Increments> {
        self.sum.dtheta += inc.dtheta;
        self.sum.dv += inc.dv;
        self.sum.dt += inc.dt;
        self.count += 1;
        if self.count < self.every.max(1) {
            None
        } else {
            self.count = 0;
            Some(std::mem::replace(&mut self.sum, NO_INCREMENT))
        }
    }

    /// Takes the open (partial) block, if any.
    pub fn take(&mut self) -> Option<Increments> {
        if self.count == 0 {
            return None;
        }
        self.count = 0;
        Some(std::mem::replace(&mut self.sum, NO_INCREMENT))
    }
}

/// At-rest fast path: sums the body increments of `every` consecutive samples and takes one
/// [`Strapdown::step_increments`] on the sum, i.e. the mechanisation runs at `1/every` of
/// the sample rate.
///
/// Across consecutive *blocks* the two-sample coning/sculling corrections are applied as
/// usual (the previous block's sum is passed as `prev`), so `every = 1` is exactly
/// [`Strapdown::run_increments`]. *Within* a block the samples' coning
/// `½ Σ_{i<j} Δθ_i × Δθ_j` and sculling `½ Σ_{i<j} (Δθ_i × Δv_j − Δv_i × Δθ_j)`-type terms
/// are dropped.
///
/// # Error at rest
///
/// At rest the true increments of a block are all equal (`Δθ_i = C_n^b ω_ie^n Δt`,
/// `Δv_i = −C_n^b g^n Δt`), so every dropped cross product vanishes identically and the
/// summed step is as exact as the per-sample one (both only round; the integrator is exact at
/// rest, see the module docs; `tests/summed_strapdown.rs` holds an hour at 100 Hz). The
/// dropped terms are `O(|Δθ|²)` with `Δθ` the summed rotation: for any sub-increments they
/// are at most `½ (Σ_i |Δθ_i|)²`, for Earth rate over `T = 0.1 s`
/// `(Ω T)²/2 = (7.29e-5 · 0.1)²/2 ≈ 2.7e-11 rad` per block (and exactly 0 for the parallel
/// increments at rest). With sensor noise the sub-increments are not parallel: for an angle
/// random walk `N_θ` (rad/√s) the dropped coning per block has size ≲ `N_θ² T`, e.g. ARW
/// 0.05 °/√h (1.45e-5 rad/√s), `T = 0.1 s`: 2e-11 rad per block, zero mean, a random walk
/// of ≈ 4e-9 rad after an hour (36 000 blocks) — 10⁵ times below the ARW's own
/// `N_θ √t ≈ 8.7e-4 rad`. Use it only while the vehicle is static (under real motion the
/// dropped coning is `O(|ω|² T²)`); a moving body takes [`SummedStrapdown::compensated`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SummedStrapdown {
    /// The integrator the summed blocks go through.
    pub strapdown: Strapdown,
    blocks: IncrementBlocks,
    prev: Option<Increments>,
    /// [`Self::compensated`]: the sub-samples' coning and sculling.
    sub: Option<ConingSculling>,
}

impl SummedStrapdown {
    /// Sums blocks of `every` samples through `strapdown`.
    pub fn new(strapdown: Strapdown, every: usize) -> Self {
        Self {
            strapdown,
            blocks: IncrementBlocks::new(every),
            prev: None,
            sub: None,
        }
    }

    /// The moving-body variant: blocks of `every` samples whose coning and sculling are
    /// summed at the sample rate ([`ConingSculling`], on when
    /// [`Strapdown::coning_sculling`] is), one [`Strapdown::step_compensated`] per block —
    /// the nonlinear step at `1/every` of the sample rate without the within-block error
    /// of [`Self::new`] under motion.
    pub fn compensated(strapdown: Strapdown, every: usize) -> Self {
        let sub = ConingSculling {
            enabled: strapdown.coning_sculling,
            ..ConingSculling::new()
        };
        Self {
            sub: Some(sub),
            ..Self::new(strapdown, every)
        }
    }

    /// Samples per block.
    pub fn every(&self) -> usize {
        self.blocks.every
    }

    /// Number of samples accumulated in the open block.
    pub fn pending(&self) -> usize {
        match &self.sub {
            Some(sub) => sub.pending(),
            None => self.blocks.pending(),
        }
    }

    /// Adds one sample. `state` is the navigation state at the start of the open block (the
    /// last state returned, or the initial state); it is read only when the block
    /// completes. Returns the state at the end of the block when this sample completes it,
    /// `None` otherwise. A sample with a bad `dt` or non-finite increments is rejected
    /// (error) without touching the open block; a failed step leaves the block open.
    pub fn push(
        &mut self,
        state: &NavState,
        inc: &Increments,
    ) -> Result<Option<NavState>, MechanisationError> {
        if !(inc.dt.is_finite() && inc.dt > 0.0) {
            return Err(MechanisationError::BadTimeStep(inc.dt));
        }
        if !(inc
            .dtheta
            .iter()
            .chain(inc.dv.iter())
            .all(|x| x.is_finite()))
        {
            return Err(MechanisationError::NonFiniteInput);
        }
        if let Some(sub) = self.sub.as_mut() {
            let before = *sub;
            sub.add(inc);
            if sub.pending() < self.blocks.every.max(1) {
                return Ok(None);
            }
            return self.step_sub(state, before);
        }
        let before = self.blocks;
        match self.blocks.add(inc) {
            Some(sum) => self.step_block(state, sum, before),
            None => Ok(None),
        }
    }

    /// One [`Strapdown::step_compensated`] on the open compensated block; on failure the
    /// accumulator is restored to `before`.
    fn step_sub(
        &mut self,
        state: &NavState,
        before: ConingSculling,
    ) -> Result<Option<NavState>, MechanisationError> {
        let Some(sub) = self.sub.as_mut() else {
            return Ok(None);
        };
        let Some(block) = sub.take() else {
            return Ok(None);
        };
        match self.strapdown.step_compensated(state, &block) {
            Ok(out) => Ok(Some(out)),
            Err(e) => {
                self.sub = Some(before);
                Err(e)
            }
        }
    }

    /// One `Strapdown` step on a completed block; on failure the block is restored to
    /// `before` (left open).
    fn step_block(
        &mut self,
        state: &NavState,
        sum: Increments,
        before: IncrementBlocks,
    ) -> Result<Option<NavState>, MechanisationError> {
        match self
            .strapdown
            .step_increments(state, &sum, self.prev.as_ref())
        {
            Ok(out) => {
                self.prev = Some(sum);
                Ok(Some(out))
            }
            Err(e) => {
                self.blocks = before;
                Err(e)
            }
        }
    }

    /// Integrates the open (partial) block, if any, from `state`; `None` when no sample is
    /// pending.
    pub fn flush(&mut self, state: &NavState) -> Result<Option<NavState>, MechanisationError> {
        if let Some(sub) = self.sub {
            return self.step_sub(state, sub);
        }
        let before = self.blocks;
        match self.blocks.take() {
            Some(sum) => self.step_block(state, sum, before),
            None => Ok(None),
        }
    }
}
