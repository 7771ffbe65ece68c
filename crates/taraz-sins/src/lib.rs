//! Strapdown inertial navigation in the NED frame: attitude representations, the
//! continuous-time mechanisation of the paper's eq. 3-5 and a discrete strapdown
//! integrator, plus the linearised error models (module [`error_model`]).
//!
//! Conventions (see `docs/conventions.md`): navigation frame NED, body frame FRD,
//! `c_b_n` = C_b^n (`v_n = c_b_n * v_b`), Euler ZYX (`C_b^n = Rz(yaw) Ry(pitch) Rx(roll)`),
//! attitude error `Ĉ = exp(−[ε×]) C ≈ (I − [ε×]) C` (eq. 6-7), position state order
//! `[l, L, h]`, SI units throughout.

#![warn(missing_docs)]

pub mod attitude;
pub mod error_model;
pub mod fixed_site;
pub mod measurements;
pub mod mechanisation;
pub mod nav;
pub mod nominal;
pub mod observability;

use nalgebra::{Matrix3, Vector3};

pub use attitude::{
    apply_attitude_error, attitude_error, euler_error_jacobian, so3_exp, so3_log, Attitude,
    AttitudeError, Euler,
};
pub use fixed_site::FixedSite;
pub use measurements::{PositionFix, ReferenceAttitude, ZeroVelocity};
pub use mechanisation::{
    nav_rates, CompensatedIncrements, ConingSculling, IncrementBlocks, Increments,
    MechanisationError, NavRates, Strapdown, SummedStrapdown,
};
pub use nav::{stationary_sensor_outputs, NavState};
pub use nominal::{AttitudeNominal, SinsNominal};

/// Skew-symmetric (cross-product) matrix `[v×]`: `skew(v) * u = v × u`.
///
/// For `v = ε = [ε_N, ε_E, ε_D]` this is the paper's `E^n` (eq. 7).
pub fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}
