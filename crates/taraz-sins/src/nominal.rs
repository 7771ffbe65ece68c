//! Nominal (full) states of the error-state filters, with the feedback (injection) of the
//! estimated errors in the conventions of `docs/conventions.md`.
//!
//! * [`SinsNominal`] — navigation state plus the compensated sensor biases; absorbs the
//!   15-state error `[δr (l, L, h), δV, ε, b_a, b_g]` of eq. 16.
//! * [`AttitudeNominal`] — velocity and attitude; absorbs the 6-state error `[δV, ε]` of
//!   eq. 25.
//!
//! Errors are estimated − true (`r̂ = r + δr`, `V̂ = V + δV`, `Ĉ = exp(−[ε×]) C`), so the
//! navigation part is *removed*: `r ← r̂ − δr`, `V ← V̂ − δV`, `C ← exp([ε×]) Ĉ`. The bias
//! states are the residual biases `b − b̂` (true − compensated) of the compensated data, so
//! they are *added*: `b̂ ← b̂ + x_b`.

use nalgebra::{SVector, Vector3};
use taraz_filter::Inject;

use crate::attitude::{quat_exp, Attitude};
use crate::mechanisation::Increments;
use crate::nav::NavState;

/// Nominal state of the 15-state error filter: the navigation state the mechanisation
/// integrates and the sensor biases it compensates (sensor convention, measured − true:
/// accelerometer m/s², gyro rad/s, body frame).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SinsNominal {
    /// Navigation state (position, NED velocity, C_b^n).
    pub nav: NavState,
    /// Compensated accelerometer bias `b̂_a`, m/s² (body).
    pub accel_bias: Vector3<f64>,
    /// Compensated gyro bias `b̂_g`, rad/s (body).
    pub gyro_bias: Vector3<f64>,
}

impl SinsNominal {
    /// Nominal state `nav` with zero bias estimates (raw measurements).
    pub fn new(nav: NavState) -> Self {
        Self {
            nav,
            accel_bias: Vector3::zeros(),
            gyro_bias: Vector3::zeros(),
        }
    }

    /// Raw increments corrected by the bias estimates: `Δθ − b̂_g Δt`, `Δv − b̂_a Δt`
    /// (biases held constant over the interval). The mechanisation should integrate these.
    pub fn compensate(&self, inc: &Increments) -> Increments {
        Increments {
            dtheta: inc.dtheta - self.gyro_bias * inc.dt,
            dv: inc.dv - self.accel_bias * inc.dt,
            dt: inc.dt,
        }
    }
}

/// `C ← exp([ε×]) Ĉ`, re-normalised.
fn correct_attitude(attitude: &Attitude, eps: &Vector3<f64>) -> Attitude {
    let mut q = quat_exp(eps) * attitude.quaternion();
    q.renormalize();
    Attitude::from_unit_quaternion(q)
}

impl Inject<15> for SinsNominal {
    /// `[l, L, h] ← [l̂, L̂, ĥ] − δr`, `V ← V̂ − δV`, `C ← exp([ε×]) Ĉ`,
    /// `b̂_a ← b̂_a + x_ba`, `b̂_g ← b̂_g + x_bg`.
    fn inject(&mut self, d: &SVector<f64, 15>) {
        self.nav.pos.lon -= d[0];
        self.nav.pos.lat -= d[1];
        self.nav.pos.height -= d[2];
        self.nav.v_n -= d.fixed_rows::<3>(3);
        let eps: Vector3<f64> = d.fixed_rows::<3>(6).into_owned();
        self.nav.attitude = correct_attitude(&self.nav.attitude, &eps);
        self.accel_bias += d.fixed_rows::<3>(9);
        self.gyro_bias += d.fixed_rows::<3>(12);
    }
}

/// Nominal state of the 6-state error filter of eq. 25: NED velocity (m/s) and C_b^n.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AttitudeNominal {
    /// NED velocity, m/s.
    pub v_n: Vector3<f64>,
    /// Attitude C_b^n.
    pub attitude: Attitude,
}

impl Inject<6> for AttitudeNominal {
    /// `V ← V̂ − δV`, `C ← exp([ε×]) Ĉ` for the error `[δV, ε]`.
    fn inject(&mut self, d: &SVector<f64, 6>) {
        self.v_n -= d.fixed_rows::<3>(0);
        let eps: Vector3<f64> = d.fixed_rows::<3>(3).into_owned();
        self.attitude = correct_attitude(&self.attitude, &eps);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::attitude::{apply_attitude_error, attitude_error};
    use taraz_earth::Geodetic;

    fn truth() -> SinsNominal {
        SinsNominal {
            nav: NavState {
                pos: Geodetic::from_degrees(35.7, 51.4, 1200.0),
                v_n: Vector3::new(0.3, -0.2, 0.05),
                attitude: Attitude::from_euler(0.1, -0.2, 2.5),
            },
            accel_bias: Vector3::new(1e-3, -2e-3, 3e-3),
            gyro_bias: Vector3::new(1e-6, 2e-6, -3e-6),
        }
    }

    /// Builds the nominal with a known error `d` in the convention of the module docs and
    /// checks that injecting `d` restores the truth. Tolerance 1e-12: a handful of roundings
    /// of O(1) quantities (lat/lon ≲ 1 rad, quaternion entries ≤ 1); the height (1200 m)
    /// and velocity are compared in relative terms.
    #[test]
    fn inject_known_error_restores_truth() {
        let t = truth();
        let dr = Vector3::new(2e-6, -1e-6, 4.0);
        let dv = Vector3::new(0.02, -0.01, 0.03);
        let eps = Vector3::new(1e-3, -2e-3, 5e-2);
        let dba = Vector3::new(1e-4, -1e-4, 2e-4); // residual b − b̂
        let dbg = Vector3::new(-1e-7, 2e-7, 1e-7);
        let mut est = t;
        est.nav.pos.lon += dr[0];
        est.nav.pos.lat += dr[1];
        est.nav.pos.height += dr[2];
        est.nav.v_n += dv;
        est.nav.attitude = apply_attitude_error(&t.nav.attitude, &eps);
        est.accel_bias -= dba;
        est.gyro_bias -= dbg;
        assert!((attitude_error(&est.nav.attitude, &t.nav.attitude) - eps).norm() < 1e-15);
        let mut d = SVector::<f64, 15>::zeros();
        d.fixed_rows_mut::<3>(0).copy_from(&dr);
        d.fixed_rows_mut::<3>(3).copy_from(&dv);
        d.fixed_rows_mut::<3>(6).copy_from(&eps);
        d.fixed_rows_mut::<3>(9).copy_from(&dba);
        d.fixed_rows_mut::<3>(12).copy_from(&dbg);
        let mut fixed = est;
        fixed.inject(&d);
        assert!((fixed.nav.pos.lon - t.nav.pos.lon).abs() < 1e-12);
        assert!((fixed.nav.pos.lat - t.nav.pos.lat).abs() < 1e-12);
        assert!((fixed.nav.pos.height - t.nav.pos.height).abs() < 1e-12 * 1200.0);
        assert!((fixed.nav.v_n - t.nav.v_n).norm() < 1e-12);
        assert!(fixed.nav.attitude.angle_to(&t.nav.attitude) < 1e-12);
        assert!((fixed.accel_bias - t.accel_bias).norm() < 1e-12);
        assert!((fixed.gyro_bias - t.gyro_bias).norm() < 1e-12);
        // The opposite attitude sign doubles the error instead.
        let mut wrong = est;
        d.fixed_rows_mut::<3>(6).copy_from(&(-eps));
        wrong.inject(&d);
        assert!(wrong.nav.attitude.angle_to(&t.nav.attitude) > 1.9 * eps.norm());
    }

    #[test]
    fn attitude_nominal_inject_restores_truth() {
        let t = AttitudeNominal {
            v_n: Vector3::new(0.1, 0.0, -0.2),
            attitude: Attitude::from_euler(-2.3, 0.6, 2.77),
        };
        let dv = Vector3::new(-0.05, 0.02, 0.01);
        let eps = Vector3::new(-3e-2, 1e-2, 0.2);
        let est = AttitudeNominal {
            v_n: t.v_n + dv,
            attitude: apply_attitude_error(&t.attitude, &eps),
        };
        let mut d = SVector::<f64, 6>::zeros();
        d.fixed_rows_mut::<3>(0).copy_from(&dv);
        d.fixed_rows_mut::<3>(3).copy_from(&eps);
        let mut fixed = est;
        fixed.inject(&d);
        assert!((fixed.v_n - t.v_n).norm() < 1e-12);
        assert!(fixed.attitude.angle_to(&t.attitude) < 1e-12);
        // the quaternion stays unit to rounding
        assert!((fixed.attitude.quaternion().norm() - 1.0).abs() < 1e-15);
    }

    #[test]
    fn compensate_subtracts_bias_times_dt() {
        let n = truth();
        let inc = Increments {
            dtheta: Vector3::new(1e-4, 2e-4, 3e-4),
            dv: Vector3::new(0.01, 0.02, -0.098),
            dt: 0.01,
        };
        let c = n.compensate(&inc);
        assert_eq!(c.dt, inc.dt);
        assert_eq!(c.dtheta, inc.dtheta - n.gyro_bias * 0.01);
        assert_eq!(c.dv, inc.dv - n.accel_bias * 0.01);
    }
}
