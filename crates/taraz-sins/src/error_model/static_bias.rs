//! One bias sample from a static IMU sample (paper eq. 23, corrected for the sign).

use nalgebra::{Matrix3, Vector3};
use taraz_earth::{Earth, Geodetic};

/// Bias sample `(b_a, b_g)` (m/s², rad/s, body FRD) from one static measurement pair
/// `f_meas`, `w_meas` at known position and attitude `c_b_n` (paper eq. 23, corrected).
///
/// At rest `V = V̇ = 0` and `ω_nb = 0`, so eq. 3-4 give the true sensor values
/// `f^b = −C_n^b g^n` and `ω_ib^b = C_n^b ω_ie^n`. With the project sensor model
/// (measured = true + bias + noise):
///
/// ```text
/// b_a = f̃ + C_n^b g^n,     b_g = ω̃ − C_n^b ω_ie^n.
/// ```
///
/// The printed eq. 23, `b_a = C_n^b [0,0,g] − f`, is off by `2 C_n^b g^n` under either
/// sign convention (at rest a level accelerometer reads `[0, 0, −g]`); its gyro line
/// `b_g = C_n^b ω_ie^n − ω̃` is right for the paper's prose model (true = measured + bias)
/// and is the negative of ours. Averaging these samples gives eq. 24.
pub fn static_bias_sample(
    earth: &Earth,
    pos: &Geodetic,
    c_b_n: &Matrix3<f64>,
    f_meas: &Vector3<f64>,
    w_meas: &Vector3<f64>,
) -> (Vector3<f64>, Vector3<f64>) {
    StaticBiasSampler::new(earth, pos, c_b_n).sample(f_meas, w_meas)
}

/// [`static_bias_sample`] with the body-frame gravity and Earth rate precomputed for a
/// fixed site and attitude: `C_n^b g^n` and `C_n^b ω_ie^n` once, then two additions per
/// sample (the proposed aligner's step 1 runs it on every sample).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StaticBiasSampler {
    /// `C_n^b g^n`, m/s² (body).
    pub g_b: Vector3<f64>,
    /// `C_n^b ω_ie^n`, rad/s (body).
    pub w_ie_b: Vector3<f64>,
}

impl StaticBiasSampler {
    /// Terms at `pos` for the attitude `c_b_n` (body → NED).
    pub fn new(earth: &Earth, pos: &Geodetic, c_b_n: &Matrix3<f64>) -> Self {
        let c_n_b = c_b_n.transpose();
        Self {
            g_b: c_n_b * earth.gravity_n(pos),
            w_ie_b: c_n_b * earth.omega_ie_n(pos.lat),
        }
    }

    /// `(b_a, b_g) = (f̃ + C_n^b g^n, ω̃ − C_n^b ω_ie^n)` (eq. 23, project sign).
    #[inline]
    pub fn sample(
        &self,
        f_meas: &Vector3<f64>,
        w_meas: &Vector3<f64>,
    ) -> (Vector3<f64>, Vector3<f64>) {
        (f_meas + self.g_b, w_meas - self.w_ie_b)
    }
}
