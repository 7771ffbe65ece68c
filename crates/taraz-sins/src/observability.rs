//! INS side of the observability analysis ([`taraz_filter::observability()`]): state names
//! and the scaling that makes the 15 error states comparable.
//!
//! Scaled coordinates `x_SI = D x_s` (`D = diag(scale)`): position errors in metres
//! (east `(N+h) cos L · δl`, north `(M+h) · δL`, height), velocity in m/s, attitude in
//! rad, accelerometer biases as `b_a/g` (the tilt, rad, that they mimic) and gyro biases
//! as `b_g/Ω_ie` (in Earth rates, Ω_ie = [`OMEGA_IE`]). The 6-state model (`[δV, ε]`) is
//! already in comparable SI units and needs no scale.

use nalgebra::DVector;
use taraz_earth::{Earth, Geodetic, OMEGA_IE};

/// Names of the 15 scaled error states `[δp, δV, ε, b_a/g, b_g/Ω]` (eq. 16 order).
pub const NAMES15: [&str; 15] = [
    "δp_E", "δp_N", "δh", "δv_N", "δv_E", "δv_D", "ε_N", "ε_E", "ε_D", "b_ax/g", "b_ay/g",
    "b_az/g", "b_gx/Ω", "b_gy/Ω", "b_gz/Ω",
];

/// Names of the 6 error states `[δV, ε]` (eq. 25 order).
pub const NAMES6: [&str; 6] = ["δv_N", "δv_E", "δv_D", "ε_N", "ε_E", "ε_D"];

/// Diagonal `D` of `x_SI = D x_s` for the 15-state model at `pos`: `1/((N+h) cos L)` and
/// `1/(M+h)` for the longitude and latitude errors (rad per metre), 1 for height,
/// velocity and attitude, the local gravity `g` for the accelerometer biases (m/s² per
/// rad of tilt) and [`OMEGA_IE`] for the gyro biases (rad/s per Earth rate).
pub fn state_scale15(earth: &Earth, pos: &Geodetic) -> DVector<f64> {
    let g = earth.gravity(pos.lat, pos.height);
    let (m, nr) = earth.radii(pos.lat);
    let mut d = DVector::repeat(15, 1.0);
    d[0] = 1.0 / ((nr + pos.height) * pos.lat.cos());
    d[1] = 1.0 / (m + pos.height);
    for i in 9..12 {
        d[i] = g;
    }
    for i in 12..15 {
        d[i] = OMEGA_IE;
    }
    d
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error_model::f15;
    use crate::{stationary_sensor_outputs, Attitude};
    use nalgebra::{DMatrix, Vector3};
    use taraz_filter::observability;

    /// The scale maps a metre of east/north position to the right angle and a unit
    /// scaled bias to g / Ω_ie (exact: the same expressions).
    #[test]
    fn scale_values() {
        let earth = Earth::default();
        let pos = Geodetic::from_degrees(34.35, 58.68, 1000.0);
        let d = state_scale15(&earth, &pos);
        let (m, n) = earth.radii(pos.lat);
        assert_eq!(d[0], 1.0 / ((n + 1000.0) * pos.lat.cos()));
        assert_eq!(d[1], 1.0 / (m + 1000.0));
        assert_eq!(d[2], 1.0);
        assert_eq!(d[8], 1.0);
        assert_eq!(d[10], earth.gravity(pos.lat, 1000.0));
        assert_eq!(d[14], OMEGA_IE);
        assert_eq!(&NAMES15[3..9], &NAMES6[..]);
    }

    /// The static 15-state model with velocity measured has rank 9 (position,
    /// and the three tilt/heading combinations with the biases, are unobservable); with
    /// position too, 12. Scaling changes no rank.
    #[test]
    fn static_model_ranks() {
        let earth = Earth::default();
        let pos = Geodetic::from_degrees(34.35, 58.68, 1000.0);
        let att = Attitude::from_euler(0.01, -0.03, 0.5);
        let (f_b, _) = stationary_sensor_outputs(&earth, &pos, &att);
        let f = f15(&earth, &pos, &Vector3::zeros(), &att.c_b_n(), &f_b);
        let f = DMatrix::from_fn(15, 15, |i, j| f[(i, j)]);
        let h = |rows: &[usize]| {
            let mut h = DMatrix::zeros(rows.len(), 15);
            for (r, &c) in rows.iter().enumerate() {
                h[(r, c)] = 1.0;
            }
            h
        };
        let d = state_scale15(&earth, &pos);
        for (rows, rank) in [(vec![3, 4, 5], 9), (vec![0, 1, 2, 3, 4, 5], 12)] {
            let o = observability(&f, &h(&rows), Some(&d)).unwrap();
            assert_eq!(o.rank, rank);
            assert_eq!(o.unobservable.len(), 15 - rank);
        }
    }
}
