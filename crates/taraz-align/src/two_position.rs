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
//! turn rate: 100 ppm of scale on a 180° turn is 3·10⁻⁴ rad of heading). Positions
//! between the first and the last are ignored here (the transport runs through them);
//! [`crate::multi_position`] uses them all, with the same solver
//! ([`crate::multi_position::solve_positions`]).

use taraz_imu::ImuSample;

use crate::aligner::{Aligner, Method};
use crate::config::AlignConfig;
use crate::error::AlignError;
use crate::multi_position::{position_result, solve_positions, MultiPositionAligner};
pub use crate::multi_position::{Position, PositionSolution as TwoPositionSolution, EDGE_TRIM_S};
use crate::result::AlignResult;

/// The two-position aligner: buffers the samples, then (in [`Aligner::finish`]) detects
/// the static positions and solves the model of the module docs.
#[derive(Debug, Clone)]
pub struct TwoPositionAligner {
    /// The multi-position aligner's sample store and position finder; only the solve
    /// (first and last position) differs.
    inner: MultiPositionAligner,
}

impl TwoPositionAligner {
    /// Aligner for `cfg`. Known-attitude mode: the reference is taken as the attitude of
    /// the first position (the log must start at rest) and enters as a prior of σ `sigma`.
    pub fn new(cfg: &AlignConfig) -> Result<Self, AlignError> {
        Ok(Self {
            inner: MultiPositionAligner::new(cfg)?,
        })
    }

    /// The static positions of the samples pushed so far
    /// ([`crate::multi_position::find_positions`]).
    pub fn positions(&self) -> Result<Vec<Position>, AlignError> {
        self.inner.positions()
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
        solve_positions(&self.inner.cfg, &self.inner.samples, &positions)
    }
}

impl Aligner for TwoPositionAligner {
    fn method(&self) -> Method {
        Method::TwoPosition
    }

    fn push(&mut self, sample: &ImuSample) -> Result<(), AlignError> {
        self.inner.push(sample)
    }

    fn finish(&mut self) -> Result<AlignResult, AlignError> {
        let sol = self.solve()?;
        let m = &self.inner;
        position_result(Method::TwoPosition, &m.cfg, &m.checker, &m.samples, &sol)
    }
}
