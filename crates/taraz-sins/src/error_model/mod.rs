//! Linearised SINS error models: the paper's eq. 8-16 (15 states) and eq. 25 (6 states).
//!
//! # Conventions
//!
//! * Errors are estimated − true (eq. 6): `r̂ = r + δr`, `V̂ = V + δV`, and the attitude
//!   error `ε = [ε_N, ε_E, ε_D]` is defined by `Ĉ_b^n = (I − [ε×]) C_b^n` (eq. 6-7),
//!   exactly `Ĉ = exp(−[ε×]) C`.
//! * `δr = [δl, δL, δh]` (longitude, latitude in rad, height in m); `δV`, `ε` in NED.
//! * Sensor model: measured = true + bias + noise, `f̃ = f + b_a + n_a`,
//!   `ω̃ = ω + b_g + n_g` (body FRD). A sensor error `δf = f̂ − f` enters `δV̇` through
//!   `+C_b^n`, a gyro error `δω = ω̂ − ω` enters `ε̇` through `−C_b^n`.
//! * 15-state order `[δr, δV, ε, b_a, b_g]` ([`IDX_POS`] … [`IDX_BG`]).
//!
//! Every block is the exact Jacobian of the nonlinear mechanisation of eq. 3-5; the
//! property tests in `tests/jacobian_fd.rs` compare each against central finite
//! differences of `mechanisation::nav_rates`, and `tests/jacobian_paper_printed.rs`
//! shows each entry where the printed paper is wrong (listed in `docs/errata.md`):
//! `F_vr12`, `F_vr32`, `F_vr33` (eq. 12), `F_er32` (eq. 14) and the noise input of eq. 16.
//!
//! # Continuous-time model
//!
//! `ẋ = F x + G w` with `w` white of spectral density `Q` ([`ImuNoise`]); discretise with
//! the filter crate (Van Loan). For the 6-state model of eq. 25 there is also the control
//! input `B U` ([`b6`]).
//!
//! ```
//! use nalgebra::{SVector, Vector3};
//! use taraz_earth::{Earth, Geodetic};
//! use taraz_filter::{Ekf, Gaussian, UpdateOptions};
//! use taraz_sins::error_model::{f15, g15, ImuNoise, OperatingPoint, Sins6};
//! use taraz_sins::{stationary_sensor_outputs, Attitude};
//!
//! let earth = Earth::default();
//! let pos = Geodetic::from_degrees(35.7, 51.4, 1200.0);
//! let att = Attitude::from_euler(0.01, -0.02, 0.8);
//! let (f_b, _w_b) = stationary_sensor_outputs(&earth, &pos, &att);
//! let (c, v) = (att.c_b_n(), Vector3::zeros());
//!
//! // 15-state continuous model (eq. 16, corrected)
//! let f = f15(&earth, &pos, &v, &c, &f_b);
//! let g = g15(&c);
//! assert_eq!(f[(3, 9)], c[(0, 0)]); // b_a enters δV̇ through +C_b^n
//!
//! // 6-state model (eq. 25) in the filter, raw measurements: U = [b̄_a; b̄_g]
//! let noise = ImuNoise::isotropic(1e-3, 1e-6, 0.0, 0.0)?;
//! let model = Sins6::new(earth, noise, OperatingPoint { pos, v_n: v, c_b_n: c, f_b });
//! let prior = Gaussian::<6>::from_std(SVector::zeros(), SVector::repeat(1e-2))?;
//! let u = SVector::<f64, 6>::zeros();
//! let _post = Ekf::new(UpdateOptions::default()).predict(&prior, &model, &u, 0.01)?;
//! # let _ = g;
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod blocks;
pub mod exact;
mod models;
mod noise;
mod process;
pub mod sparse;
mod static_bias;

pub use blocks::{
    accel_input, f_er, f_ev, f_rr, f_rv, f_vr, f_vv, fn_cross, gyro_input, neg_omega_in_cross,
    LocalTerms,
};
pub use models::{
    b6, f15, f6, g15, g6, ErrorBlocks, Matrix15, Matrix15x12, Matrix6, IDX_ATT, IDX_BA, IDX_BG,
    IDX_POS, IDX_VEL,
};
pub use noise::ImuNoise;
pub use process::{OperatingPoint, Sins15, Sins6};
pub use static_bias::{static_bias_sample, StaticBiasSampler};

use nalgebra::Vector3;

/// Errors of the error-model constructors.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ErrorModelError {
    /// A noise density is negative or not finite.
    #[error("noise density `{what}` must be finite and non-negative, got {value:?}")]
    InvalidNoise {
        /// Which density.
        what: &'static str,
        /// The offending per-axis values.
        value: Vector3<f64>,
    },
}
