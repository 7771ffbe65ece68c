//! The error models as `taraz-filter` process models ([`Sins15`], eq. 16; [`Sins6`], eq. 25).

use nalgebra::{DMatrix, Matrix3, SMatrix, SVector, Vector3};
use taraz_earth::{Earth, Geodetic};
use taraz_filter::{
    dense_covariance, discretize, DiscreteModel, Discretization, Linearization, ProcessJacobian,
    ProcessModel,
};

use super::models::{b6, g15, g6, ErrorBlocks, Matrix6, IDX_BA};
use super::sparse::{
    propagate_covariance_15, propagate_covariance_15_dense_phi, propagate_covariance_6,
    Transition15,
};
use super::ImuNoise;

/// Nominal (estimated) navigation point at which the error model is linearised: position,
/// NED velocity (m/s), C_b^n and the body specific force the mechanisation uses (m/s²).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OperatingPoint {
    /// Geodetic position.
    pub pos: Geodetic,
    /// NED velocity, m/s.
    pub v_n: Vector3<f64>,
    /// C_b^n (body → NED).
    pub c_b_n: Matrix3<f64>,
    /// Body specific force, m/s².
    pub f_b: Vector3<f64>,
}

impl OperatingPoint {
    /// All error-model blocks at this point.
    pub fn blocks(&self, earth: &Earth) -> ErrorBlocks {
        ErrorBlocks::new(earth, &self.pos, &self.v_n, &self.c_b_n, &self.f_b)
    }
}

/// The 15-state error model of eq. 16 (corrected), state
/// `[δr (l, L, h), δV (NED), ε (NED), b_a (body), b_g (body)]` (see [`super::f15`]),
/// noise `w = [n_a, n_g, w_ba, w_bg]` (see [`super::g15`], [`ImuNoise::q15`]).
///
/// As a [`ProcessJacobian`] it linearises to the continuous `(F, G, Q)` at
/// [`Sins15::point`] (the state argument is the error, which does not enter `F`), and
/// [`ProcessModel::propagate`] maps the error mean by `Φ = e^{F dt}`. Update the operating
/// point from the mechanisation before each prediction.
///
/// Filter hooks: [`ProcessJacobian::propagate_with`] is `Φ δx` with the step's `Φ` (one
/// discretisation per prediction, or a cached step), and
/// [`ProcessJacobian::propagate_covariance`] is the block kernel of
/// [`super::sparse::propagate_covariance_15`] (equal to the dense product to rounding,
/// `tests/hooks.rs`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sins15 {
    /// Earth model (must be the one the mechanisation uses).
    pub earth: Earth,
    /// Sensor noise densities.
    pub noise: ImuNoise,
    /// Linearisation point.
    pub point: OperatingPoint,
    /// Discretisation method (default Van Loan).
    pub method: Discretization,
}

impl Sins15 {
    /// Model at `point` with Van Loan discretisation.
    pub fn new(earth: Earth, noise: ImuNoise, point: OperatingPoint) -> Self {
        Self {
            earth,
            noise,
            point,
            method: Discretization::VanLoan,
        }
    }

    /// `(F, G, Q)` of the continuous model at the operating point.
    pub fn continuous(
        &self,
    ) -> (
        SMatrix<f64, 15, 15>,
        SMatrix<f64, 15, 12>,
        SMatrix<f64, 12, 12>,
    ) {
        (
            self.point.blocks(&self.earth).f15(),
            g15(&self.point.c_b_n),
            self.noise.q15(),
        )
    }
}

impl ProcessModel<15> for Sins15 {
    /// `Φ(dt) δx`; NaN if the discretisation fails (non-finite model or `dt`), which the
    /// filter reports as an error.
    fn propagate(&self, x: &SVector<f64, 15>, _u: &SVector<f64, 0>, dt: f64) -> SVector<f64, 15> {
        let (f, g, q) = self.continuous();
        match discretize(&f, &g, &q, dt, self.method) {
            Ok(d) => d.phi * x,
            Err(_) => SVector::repeat(f64::NAN),
        }
    }
}

impl ProcessJacobian<15, 12> for Sins15 {
    fn linearize(
        &self,
        _x: &SVector<f64, 15>,
        _u: &SVector<f64, 0>,
        _dt: f64,
    ) -> Linearization<15, 12> {
        let (f, g, q) = self.continuous();
        Linearization::Continuous { f, g, q }
    }

    fn discretization(&self) -> Discretization {
        self.method
    }

    /// The discretised `(Φ, Q_d)` with the bias rows of `Φ` set to their exact value
    /// `[0 I]` (constant biases, eq. 15: every power of `F` has zero bias rows). Van Loan's
    /// Padé solve can leave ~1e-21 rounding artefacts there, which would otherwise keep the
    /// block kernel from being used.
    fn discrete(
        &self,
        x: &SVector<f64, 15>,
        u: &SVector<f64, 0>,
        dt: f64,
    ) -> taraz_filter::Result<DiscreteModel<15>> {
        let (f, g, q) = match self.linearize(x, u, dt) {
            Linearization::Continuous { f, g, q } => (f, g, q),
            Linearization::Discrete(d) => return Ok(d),
        };
        let mut d = discretize(&f, &g, &q, dt, self.method)?;
        for row in IDX_BA..15 {
            for col in 0..15 {
                d.phi[(row, col)] = if row == col { 1.0 } else { 0.0 };
            }
        }
        Ok(d)
    }

    /// `Φ δx` with the step's `Φ` (no second discretisation).
    fn propagate_with(
        &self,
        x: &SVector<f64, 15>,
        _u: &SVector<f64, 0>,
        _dt: f64,
        step: &DiscreteModel<15>,
    ) -> SVector<f64, 15> {
        step.phi * x
    }

    /// The block kernel [`propagate_covariance_15`] (skips the `[0 I]` bias rows of `Φ`,
    /// ≈ 2× fewer multiply-adds) when `Φ` has that structure up to rounding artefacts that
    /// cannot change the result ([`Transition15::from_dense_for`]); dense
    /// [`dense_covariance`] otherwise (e.g. a caller-built step with bias dynamics).
    fn propagate_covariance(
        &self,
        p: &SMatrix<f64, 15, 15>,
        step: &DiscreteModel<15>,
    ) -> SMatrix<f64, 15, 15> {
        if let Some(out) = propagate_covariance_15_dense_phi(p, &step.phi, &step.qd) {
            return out;
        }
        match Transition15::from_dense_for(&step.phi, p) {
            Ok(t) => propagate_covariance_15(p, &t, &step.qd),
            Err(_) => dense_covariance(p, step),
        }
    }
}

/// The 6-state error model of eq. 25, state `[δV (NED), ε (NED)]`, control
/// `U = [u_a; u_g]` (body, m/s² and rad/s) entering through `B` ([`super::b6`]), noise
/// `[n_a; n_g]` through the same matrix with density [`ImuNoise::q6`].
///
/// `U` is the sensor error left in the measurements the mechanisation uses (measured −
/// true): `U = [b̄_a; b̄_g]` if the mechanisation runs on raw measurements, `U = 0` if it
/// runs on measurements already corrected by `b̄` (see [`super::b6`]). `U` is held
/// constant over a step; [`ProcessModel::propagate`] returns `Φ δx + Γ U` with the exact
/// `Γ = ∫₀^dt e^{F s} ds B`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sins6 {
    /// Earth model (must be the one the mechanisation uses).
    pub earth: Earth,
    /// Sensor noise densities (bias random walks are not used).
    pub noise: ImuNoise,
    /// Linearisation point (the paper uses `v_n = 0`).
    pub point: OperatingPoint,
    /// Discretisation method of `(Φ, Q_d)` for the covariance (default Van Loan).
    pub method: Discretization,
}

impl Sins6 {
    /// Model at `point` with Van Loan discretisation.
    pub fn new(earth: Earth, noise: ImuNoise, point: OperatingPoint) -> Self {
        Self {
            earth,
            noise,
            point,
            method: Discretization::VanLoan,
        }
    }

    /// `(F, G, Q)` of the continuous model at the operating point (`G = B`).
    pub fn continuous(&self) -> (Matrix6, Matrix6, Matrix6) {
        (
            self.point.blocks(&self.earth).f6(),
            g6(&self.point.c_b_n),
            self.noise.q6(),
        )
    }

    /// Exact zero-order-hold discretisation `(Φ, Γ)` over `dt` s: the top blocks of
    /// `exp([[F, B], [0, 0]] dt)`, so `δx_{k+1} = Φ δx_k + Γ U` for `U` constant over the
    /// step. `None` if `dt` or the model is not finite or `dt < 0`.
    pub fn control_discrete(&self, dt: f64) -> Option<(Matrix6, Matrix6)> {
        let f = self.point.blocks(&self.earth).f6();
        let b = b6(&self.point.c_b_n);
        if !(dt.is_finite() && dt >= 0.0) || f.iter().chain(b.iter()).any(|v| !v.is_finite()) {
            return None;
        }
        let mut a = DMatrix::<f64>::zeros(12, 12);
        a.view_mut((0, 0), (6, 6)).copy_from(&(f * dt));
        a.view_mut((0, 6), (6, 6)).copy_from(&(b * dt));
        let e = a.exp();
        let phi = Matrix6::from_fn(|i, j| e[(i, j)]);
        let gamma = Matrix6::from_fn(|i, j| e[(i, 6 + j)]);
        Some((phi, gamma))
    }
}

impl ProcessModel<6, 6> for Sins6 {
    /// `Φ δx + Γ U` (exact for `U` constant over `dt`); NaN on a non-finite model or `dt`.
    fn propagate(&self, x: &SVector<f64, 6>, u: &SVector<f64, 6>, dt: f64) -> SVector<f64, 6> {
        match self.control_discrete(dt) {
            Some((phi, gamma)) => phi * x + gamma * u,
            None => SVector::repeat(f64::NAN),
        }
    }
}

impl ProcessJacobian<6, 6, 6> for Sins6 {
    fn linearize(
        &self,
        _x: &SVector<f64, 6>,
        _u: &SVector<f64, 6>,
        _dt: f64,
    ) -> Linearization<6, 6> {
        let (f, g, q) = self.continuous();
        Linearization::Continuous { f, g, q }
    }

    fn discretization(&self) -> Discretization {
        self.method
    }

    /// `Φ δx` with the step's `Φ`, **without** the control term: in the aligners the
    /// control `U` (the bias left in the data) enters the nominal state through the
    /// mechanisation, so the error mean is propagated homogeneously.
    /// [`ProcessModel::propagate`] keeps the exact `Φ δx + Γ U` form for callers that
    /// propagate the error with `U` themselves.
    fn propagate_with(
        &self,
        x: &SVector<f64, 6>,
        _u: &SVector<f64, 6>,
        _dt: f64,
        step: &DiscreteModel<6>,
    ) -> SVector<f64, 6> {
        step.phi * x
    }

    /// [`propagate_covariance_6`] (`Φ (P Φᵀ)`, exactly symmetric).
    fn propagate_covariance(
        &self,
        p: &SMatrix<f64, 6, 6>,
        step: &DiscreteModel<6>,
    ) -> SMatrix<f64, 6, 6> {
        propagate_covariance_6(p, &step.phi, &step.qd)
    }
}
