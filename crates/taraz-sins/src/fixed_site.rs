//! At-rest fast path of the mechanisation: attitude and velocity at a fixed, known site.
//!
//! Static alignment knows the position; the 6-state model of eq. 25 has no position
//! error. [`FixedSite`] precomputes the nav-frame terms once (g^n, ω_ie^n at the site) and
//! drops the transport rate ω_en^n = O(|V|/R) (≈ 10⁻¹⁰ rad/s for V at the mm/s level that
//! zero-velocity updates keep), so one step is two small rotations and a velocity update:
//!
//! ```text
//! C_k = exp(−[ζ×]) C_{k−1} exp([Δθ ×]),   ζ = ω_ie^n Δt
//! V_k = V_{k−1} + C_{k−1} (Δv + ½ Δθ × Δv) − ½ ζ × (C_{k−1} Δv) + (g^n − 2 ω_ie^n × V_{k−1}) Δt
//! ```
//!
//! with `Δθ`, `Δv` the (summed) body increments over `Δt`: the first-order part of
//! [`crate::Strapdown`]'s velocity update (rotation compensation of the body and of the
//! nav frame). At rest the first-order terms cancel exactly; the neglected second-order
//! terms leave `¼ ζ×(ζ×g^n)`-sized errors, ≈ 1.3·10⁻¹¹ m/s per 0.1-s step.

use nalgebra::Vector3;
use taraz_earth::{Earth, Geodetic};

use crate::attitude::{quat_exp, Attitude};
use crate::mechanisation::Increments;

/// Mechanisation at a fixed site (see the module docs). Cheap to copy.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FixedSite {
    /// Gravity in NED at the site, m/s².
    pub g_n: Vector3<f64>,
    /// Earth rate in NED at the site, rad/s.
    pub w_ie_n: Vector3<f64>,
}

impl FixedSite {
    /// Terms at `pos` on `earth`.
    pub fn new(earth: &Earth, pos: &Geodetic) -> Self {
        Self {
            g_n: earth.gravity_n(pos),
            w_ie_n: earth.omega_ie_n(pos.lat),
        }
    }

    /// One step: updates `v_n` (NED, m/s) and the attitude in place with the increments
    /// `inc` (quaternion product, re-normalised).
    #[inline]
    pub fn step(&self, v_n: &mut Vector3<f64>, attitude: &mut Attitude, inc: &Increments) {
        let dt = inc.dt;
        let c_b_n = attitude.c_b_n();
        let zeta = self.w_ie_n * dt;
        let n0 = c_b_n * inc.dv;
        let dv_sf = c_b_n * (inc.dv + inc.dtheta.cross(&inc.dv) * 0.5) - zeta.cross(&n0) * 0.5;
        let coriolis = (self.w_ie_n * 2.0).cross(v_n);
        *v_n += dv_sf + (self.g_n - coriolis) * dt;
        let mut q = quat_exp(&(-zeta)) * attitude.quaternion() * quat_exp(&inc.dtheta);
        q.renormalize();
        *attitude = Attitude::from_unit_quaternion(q);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{stationary_sensor_outputs, Attitude};

    /// Ideal stationary increments leave the state at rest: the Earth rotation seen by the
    /// gyros cancels the nav-frame rotation, C f^b = −g^n cancels gravity and the two
    /// first-order rotation terms cancel. What is left over an hour is the neglected
    /// second-order term, ¼|ζ|² g Δt per step (ζ = Ω Δt): bound 2× that sum. Dropping a
    /// rotation-compensation term leaves ½ Ω cos L g Δt per step (≈ 10⁻¹ m/s after the
    /// hour); a wrong sign on a rotation or on g^n far more.
    #[test]
    fn ideal_rest_stays_at_rest() {
        let earth = Earth::default();
        let pos = Geodetic::from_degrees(34.0, 58.0, 900.0);
        let att = Attitude::from_euler_degrees(2.0, -3.0, 120.0);
        let (f_b, w_b) = stationary_sensor_outputs(&earth, &pos, &att);
        let site = FixedSite::new(&earth, &pos);
        let (mut v, mut c) = (Vector3::zeros(), att);
        let inc = Increments::from_rates(&f_b, &w_b, 0.1);
        for _ in 0..36_000 {
            site.step(&mut v, &mut c, &inc);
        }
        let zeta = earth.omega_ie * 0.1;
        let bound = 2.0 * 36_000.0 * 0.25 * zeta * zeta * site.g_n.z * 0.1;
        assert!(v.norm() < bound, "|V| = {:e} > {bound:e}", v.norm());
        // the two rotations cancel exactly; rounding adds a few ulps per step, so the
        // bound is 36 000 steps × 8 ε.
        let drift = c.angle_to(&att);
        assert!(
            drift < 36_000.0 * 8.0 * f64::EPSILON,
            "attitude drift {drift:e}"
        );
    }
}
