//! Mechanisation: eq. 3-5 in continuous time, ideal stationary sensor outputs, and the
//! discrete strapdown integrator (stationary hold, convergence against a fine RK4
//! reference of eq. 3-5, coning/sculling under classical coning motion).

use nalgebra::{Matrix3, SVector, Vector3};
use proptest::prelude::*;
use taraz_earth::{Earth, Geodetic};
use taraz_sins::attitude::Attitude;
use taraz_sins::mechanisation::MechanisationError;
use taraz_sins::*;

fn ref_pos() -> Geodetic {
    Geodetic::from_degrees(50.0, 45.0, 0.0)
}

#[test]
fn stationary_outputs_reference_values() {
    let earth = Earth::default();
    let att = Attitude::from_euler_degrees(-10.0, 20.0, 219.0);
    let (f, w) = stationary_sensor_outputs(&earth, &ref_pos(), &att);
    let w_ref = Vector3::new(-1.512466533e-5, 4.032846208e-5, -5.884176886e-5);
    let f_ref = Vector3::new(3.3554577505, 1.6008702602, -9.0789864020);
    // Required: agreement to 1e-9 (accelerometer values carry 10 decimals, so half a unit
    // of the last digit is 5e-11).
    assert!((w - w_ref).amax() < 1e-9, "{w:?}");
    assert!((f - f_ref).amax() < 1e-9, "{f:?}");
    // The gyro values carry 10 significant digits (last digit 1e-14 rad/s): a 1e-9 bound
    // would accept anything, so also check them to a unit of their last digit.
    assert!((w - w_ref).amax() < 1e-14);
    // Magnitudes are the Earth's.
    assert!((w.norm() - earth.omega_ie).abs() < 1e-19);
    assert!((f.norm() - earth.gravity(ref_pos().lat, 0.0)).abs() < 1e-14);
}

#[test]
fn nav_rates_vanish_at_rest() {
    let earth = Earth::default();
    let pos = ref_pos();
    let att = Attitude::from_euler_degrees(-10.0, 20.0, 219.0);
    let (f, w) = stationary_sensor_outputs(&earth, &pos, &att);
    let r = nav_rates(&earth, &pos, &Vector3::zeros(), &att.c_b_n(), &f, &w);
    assert_eq!(r.pos_dot, Vector3::zeros());
    // Rounding of C (C_n^b g) with g ≈ 9.81: a few ulps of 10.
    assert!(r.v_dot.amax() < 1e-14);
    // Rounding of C (C_n^b ω) with ω ≈ 7e-5.
    assert!(r.c_b_n_dot.amax() < 1e-19);
}

/// The paper's eq. 3 velocity equation, transcribed component by component.
fn paper_v_dot(
    earth: &Earth,
    pos: &Geodetic,
    v: &Vector3<f64>,
    f_n: &Vector3<f64>,
) -> Vector3<f64> {
    let (m, n) = earth.radii(pos.lat);
    let (h, l) = (pos.height, pos.lat);
    let w = earth.omega_ie;
    let (vn, ve, vd) = (v[0], v[1], v[2]);
    let k = 2.0 * w + ve / ((n + h) * l.cos());
    let g = earth.gravity(l, h);
    f_n + Vector3::new(
        -ve * k * l.sin() + vn * vd / (m + h),
        vn * k * l.sin() + vd * k * l.cos(),
        -ve * k * l.cos() - vn * vn / (m + h) + g,
    )
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// nav_rates' vector form equals the paper's printed component form of eq. 3, and
    /// Ċ = C [ω_nb×] with ω_nb^b = ω_ib^b − C_n^b ω_in^n (eq. 4-5).
    #[test]
    fn nav_rates_match_paper_eq_3_to_5(
        lat in -1.4f64..1.4, lon in -3.0f64..3.0, h in -100.0f64..5000.0,
        vn in -200.0f64..200.0, ve in -200.0f64..200.0, vd in -20.0f64..20.0,
        r in -3.0f64..3.0, p in -1.5f64..1.5, y in -3.0f64..3.0,
        fx in -20.0f64..20.0, fy in -20.0f64..20.0, fz in -20.0f64..20.0,
        wx in -1.0f64..1.0, wy in -1.0f64..1.0, wz in -1.0f64..1.0,
    ) {
        let earth = Earth::default();
        let pos = Geodetic { lat, lon, height: h };
        let v = Vector3::new(vn, ve, vd);
        let c = Attitude::from_euler(r, p, y).c_b_n();
        let f = Vector3::new(fx, fy, fz);
        let w = Vector3::new(wx, wy, wz);
        let rates = nav_rates(&earth, &pos, &v, &c, &f, &w);
        let expect = paper_v_dot(&earth, &pos, &v, &(c * f));
        // Rounding of terms up to |C f| ≈ 35 m/s²: ~1e-14.
        prop_assert!((rates.v_dot - expect).amax() < 1e-13);
        let (m, n) = earth.radii(lat);
        prop_assert!((rates.pos_dot[0] - ve / ((n + h) * lat.cos())).abs() < 1e-18);
        prop_assert!((rates.pos_dot[1] - vn / (m + h)).abs() < 1e-18);
        prop_assert_eq!(rates.pos_dot[2], -vd);
        // Cᵀ Ċ is skew and equals [ω_nb×].
        let k = c.transpose() * rates.c_b_n_dot;
        prop_assert!((k + k.transpose()).amax() < 1e-14);
        let w_nb = w - c.transpose() * earth.omega_in_n(&pos, &v);
        prop_assert!((k - skew(&w_nb)).amax() < 1e-14);
    }
}

/// Run `n` steps of the integrator at rest with ideal increments or rates.
fn hold(use_increments: bool, n: usize, dt: f64) -> (NavState, NavState) {
    let earth = Earth::default();
    let sd = Strapdown::new(earth);
    let pos = ref_pos();
    let att = Attitude::from_euler_degrees(-10.0, 20.0, 219.0);
    let (f, w) = stationary_sensor_outputs(&earth, &pos, &att);
    let s0 = NavState::at_rest(pos, att);
    let inc = Increments::from_rates(&f, &w, dt);
    let mut s = s0;
    for k in 0..n {
        s = if use_increments {
            let prev = if k > 0 { Some(&inc) } else { None };
            sd.step_increments(&s, &inc, prev).unwrap()
        } else {
            sd.step_rates(&s, &f, &w, dt).unwrap()
        };
    }
    (s0, s)
}

/// Horizontal (north, east) and vertical position differences in metres.
fn pos_err(earth: &Earth, a: &Geodetic, b: &Geodetic) -> (f64, f64) {
    let (m, n) = earth.radii(a.lat);
    let dn = (b.lat - a.lat) * (m + a.height);
    let de = (b.lon - a.lon) * (n + a.height) * a.lat.cos();
    (dn.hypot(de), (b.height - a.height).abs())
}

#[test]
fn perfect_sensors_at_rest_stay_put_for_an_hour() {
    // Requirement: 3600 s at 10 Hz, within 1e-3 m horizontally, 1e-2 m vertically,
    // 1e-6 m/s and 1e-8°. At rest the discrete update is exact up to rounding (see the
    // mechanisation module docs), so only rounding (~1e-16 relative per step, amplified by
    // the vertical-channel instability, e-folding time ≈ 570 s) remains.
    let earth = Earth::default();
    for use_inc in [true, false] {
        let (s0, s) = hold(use_inc, 36_000, 0.1);
        let (dh, dv) = pos_err(&earth, &s0.pos, &s.pos);
        assert!(dh < 1e-3, "horizontal {dh}");
        assert!(dv < 1e-2, "vertical {dv}");
        assert!(s.v_n.amax() < 1e-6, "velocity {:?}", s.v_n);
        let ang = s.attitude.angle_to(&s0.attitude).to_degrees();
        assert!(ang < 1e-8, "attitude {ang}°");
        println!(
            "hold inc={use_inc}: dh {dh:e} m, dv {dv:e} m, v {:e} m/s, att {ang:e} deg",
            s.v_n.amax()
        );
    }
}

#[test]
fn integrator_converges_to_eq_3_5_at_second_order() {
    // A turning, climbing, accelerating vehicle: constant body rates and specific force,
    // so rate samples are exact inputs. RK4 with h = 2 ms over 20 s has error ~ h⁴ ≈ 1e-11
    // relative, far below the strapdown errors compared here.
    let earth = Earth::default();
    let s0 = NavState {
        pos: Geodetic::from_degrees(40.0, 10.0, 500.0),
        v_n: Vector3::new(60.0, 30.0, -2.0),
        attitude: Attitude::from_euler_degrees(5.0, 3.0, 30.0),
    };
    let f = Vector3::new(1.0, 0.8, -9.9);
    let w = Vector3::new(0.01, -0.005, 0.05);
    let t_end = 20.0;
    let reference = rk4_reference_tv(&earth, &s0, &|_| (f, w), t_end, 10_000);
    let sd = Strapdown::new(earth);
    let run = |n: usize| {
        let dt = t_end / n as f64;
        let mut s = s0;
        for _ in 0..n {
            s = sd.step_rates(&s, &f, &w, dt).unwrap();
        }
        let (dh, dv) = pos_err(&earth, &reference.pos, &s.pos);
        let vel = (s.v_n - reference.v_n).norm();
        let att = s.attitude.angle_to(&reference.attitude);
        (dh.hypot(dv), vel, att)
    };
    let coarse = run(200); // 10 Hz
    let fine = run(400); // 20 Hz
    println!("10 Hz: {coarse:?}; 20 Hz: {fine:?}");
    // Second-order method: halving Δt divides the error by ≈ 4 (3 allows for higher-order
    // terms). Attitude is exact for constant body rates except through ω_in, which also
    // converges at second order.
    assert!(coarse.0 / fine.0 > 3.0, "position {coarse:?} {fine:?}");
    assert!(coarse.1 / fine.1 > 3.0, "velocity {coarse:?} {fine:?}");
    assert!(coarse.2 / fine.2 > 3.0, "attitude {coarse:?} {fine:?}");
    // And the 20 Hz errors are small in absolute terms.
    assert!(fine.0 < 0.1 && fine.1 < 1e-2 && fine.2 < 1e-6, "{fine:?}");
}

/// Classical coning: body quaternion q(t) = [cos(α/2), 0, sin(α/2) cos Ωt, sin(α/2) sin Ωt]
/// relative to a fixed frame, body rate ω = [−2Ω sin²(α/2), −Ω sin α sin Ωt, Ω sin α cos Ωt].
struct Coning {
    alpha: f64,
    big_omega: f64,
    base: Attitude,
}

impl Coning {
    fn attitude(&self, t: f64) -> Attitude {
        let (s, c) = (0.5 * self.alpha).sin_cos();
        let (so, co) = (self.big_omega * t).sin_cos();
        let q = nalgebra::Quaternion::new(c, 0.0, s * co, s * so);
        self.base.compose(&Attitude::from_quaternion(&q).unwrap())
    }
    /// Exact Δθ = ∫ ω dt over [t0, t1].
    fn dtheta(&self, t0: f64, t1: f64) -> Vector3<f64> {
        let (a, o) = (self.alpha, self.big_omega);
        Vector3::new(
            -2.0 * o * (0.5 * a).sin().powi(2) * (t1 - t0),
            a.sin() * ((o * t1).cos() - (o * t0).cos()),
            a.sin() * ((o * t1).sin() - (o * t0).sin()),
        )
    }
    /// Δv = ∫ −C_n^b(t) g^n dt by 5-point Gauss–Legendre on 4 sub-intervals (error
    /// ~ (Ω Δt/4)^10, negligible).
    fn dv(&self, g_n: &Vector3<f64>, t0: f64, t1: f64) -> Vector3<f64> {
        let x = [
            0.0,
            -0.538_469_310_105_683,
            0.538_469_310_105_683,
            -0.906_179_845_938_664,
            0.906_179_845_938_664,
        ];
        let wts = [
            0.568_888_888_888_889,
            0.478_628_670_499_366,
            0.478_628_670_499_366,
            0.236_926_885_056_189,
            0.236_926_885_056_189,
        ];
        let m = 4;
        let h = (t1 - t0) / m as f64;
        let mut acc = Vector3::zeros();
        for j in 0..m {
            let mid = t0 + (j as f64 + 0.5) * h;
            for (xi, wi) in x.iter().zip(wts.iter()) {
                let t = mid + 0.5 * h * xi;
                acc += -self.attitude(t).nav_to_body(g_n) * (0.5 * h * wi);
            }
        }
        acc
    }
}

fn coning_run(corrections: bool, dt: f64, t_end: f64) -> (f64, f64) {
    // Non-rotating Earth so the true nav frame is fixed and the body stays at rest.
    let earth = Earth {
        omega_ie: 0.0,
        ..Earth::default()
    };
    let pos = ref_pos();
    let cone = Coning {
        alpha: 2f64.to_radians(),
        big_omega: 2.0 * std::f64::consts::PI * 2.0,
        base: Attitude::from_euler(0.1, -0.2, 0.7),
    };
    let g_n = earth.gravity_n(&pos);
    let sd = Strapdown {
        earth,
        coning_sculling: corrections,
    };
    let n = (t_end / dt).round() as usize;
    let s0 = NavState::at_rest(pos, cone.attitude(0.0));
    let mut s = s0;
    let mut prev: Option<Increments> = None;
    let mut incs = Vec::with_capacity(n);
    for k in 0..n {
        let (t0, t1) = (k as f64 * dt, (k + 1) as f64 * dt);
        let inc = Increments {
            dtheta: cone.dtheta(t0, t1),
            dv: cone.dv(&g_n, t0, t1),
            dt,
        };
        s = sd.step_increments(&s, &inc, prev.as_ref()).unwrap();
        prev = Some(inc);
        incs.push(inc);
    }
    // The sequence helper does the same bookkeeping.
    let s2 = sd.run_increments(&s0, &incs).unwrap();
    assert_eq!(s2, s);
    let att = s.attitude.angle_to(&cone.attitude(t_end));
    (att, s.v_n.norm())
}

#[test]
fn coning_and_sculling_corrections_work_under_coning_motion() {
    // 2° half-cone at 2 Hz sampled at 100 Hz (ΩΔt ≈ 0.126) for 10 s. Without correction the
    // rotation vector misses the coning term and the attitude drifts steadily (measured
    // 2.0e-4 rad); the single-previous-sample correction cancels the leading, O(Δt²), part of
    // the drift rate (measured 8.4e-7 rad, and ×1/13 for Δt/2). The velocity error comes
    // from gravity seen through the coning body (a sculling-type term): 9.7e-3 vs 6.4e-5 m/s.
    let (att_raw, vel_raw) = coning_run(false, 0.01, 10.0);
    let (att_cor, vel_cor) = coning_run(true, 0.01, 10.0);
    let (att_half, _) = coning_run(true, 0.005, 10.0);
    println!("coning: raw {att_raw:e} rad {vel_raw:e} m/s; corrected {att_cor:e} rad {vel_cor:e} m/s; dt/2 {att_half:e}");
    assert!(att_cor < 0.05 * att_raw, "{att_cor} vs {att_raw}");
    assert!(vel_cor < 0.05 * vel_raw, "{vel_cor} vs {vel_raw}");
    // Higher than second order with the correction: halving Δt divides the drift by > 8.
    assert!(att_cor / att_half > 8.0, "{att_cor} / {att_half}");
}

#[test]
fn increments_and_rates_agree_for_constant_inputs() {
    let earth = Earth::default();
    let sd = Strapdown::new(earth);
    let s0 = NavState {
        pos: Geodetic::from_degrees(-30.0, 100.0, 50.0),
        v_n: Vector3::new(10.0, -5.0, 0.5),
        attitude: Attitude::from_euler(0.2, 0.1, -1.0),
    };
    let f = Vector3::new(0.3, -0.2, -9.7);
    let w = Vector3::new(0.02, 0.01, -0.03);
    let inc = Increments::from_rates(&f, &w, 0.01);
    let a = sd.step_rates(&s0, &f, &w, 0.01).unwrap();
    // With a previous constant sample the coning/sculling terms are Δθ×Δθ = 0 and
    // Δθ×Δv + Δv×Δθ = 0 exactly.
    let b = sd.step_increments(&s0, &inc, Some(&inc)).unwrap();
    assert!((a.v_n - b.v_n).amax() < 1e-15);
    assert!(a.attitude.angle_to(&b.attitude) < 1e-15);
    assert_eq!(a.pos, b.pos);
}

#[test]
fn invalid_inputs_are_errors() {
    let sd = Strapdown::default();
    let s0 = NavState::at_rest(ref_pos(), Attitude::identity());
    let z = Vector3::zeros();
    assert_eq!(
        sd.step_rates(&s0, &z, &z, 0.0),
        Err(MechanisationError::BadTimeStep(0.0))
    );
    assert!(matches!(
        sd.step_rates(&s0, &Vector3::new(f64::NAN, 0.0, 0.0), &z, 0.1),
        Err(MechanisationError::NonFiniteInput)
    ));
    let pole = NavState::at_rest(Geodetic::from_degrees(90.0, 0.0, 0.0), Attitude::identity());
    assert!(matches!(
        sd.step_rates(&pole, &z, &z, 0.1),
        Err(MechanisationError::BadState(_))
    ));
}

/// Rounding bound of the closed-form stationary checks, in units of `ε = f64::EPSILON`
/// (= 2u) times the magnitude of the vector involved (|g| for f and v̇, Ω for ω and Ċ).
///
/// Longest chain of roundings on O(|g|) (resp. O(Ω)) quantities, first-order bound
/// `γ_n = n u` (Higham §3.1): the unit quaternion's norm deviation (2u, ×2 as the rotation
/// scales by |q|²: 4u); nalgebra's rotation `v + w t + q_v × t`, `t = 2 q_v × v` (two
/// cross products and two sums: 8u); the DCM from the quaternion (entries `1 − 2(y² + z²)`
/// etc., 4u each) applied in a 3-term dot product (3 · 4u + 3u); the final sum with `g^n`
/// or `ω_in^n` (1u) — 4 + 8 + 15 + 1 = 28u → 14 ε; the norms (sqrt of a sum of squares:
/// ≤ 2u) stay within that. The previous fixed 1e-14 (≈ 4.6 ε|g|) was below this and failed
/// at 4.9 ε|g| (|v̇| = 1.066e-14); a scan of 4·10⁵ random positions and attitudes (both
/// ellipsoids) found at most 6.6 ε|g| for v̇, 5.7 ε|g| for |f| − g, 5.9 εΩ for |ω| − Ω and
/// 4.2 εΩ for Ċ, all below 14 ε.
const STATIONARY_ROUNDING_EPS: f64 = 14.0;

/// Ideal stationary outputs have norms g and Ω and make eq. 3-5 vanish, to rounding.
fn stationary_closed_form(earth: &Earth, pos: &Geodetic, att: &Attitude) -> Result<(), String> {
    let (f, w) = stationary_sensor_outputs(earth, pos, att);
    let g = earth.gravity(pos.lat, pos.height);
    let tol_g = STATIONARY_ROUNDING_EPS * f64::EPSILON * g;
    let tol_w = STATIONARY_ROUNDING_EPS * f64::EPSILON * earth.omega_ie;
    let rates = nav_rates(earth, pos, &Vector3::zeros(), &att.c_b_n(), &f, &w);
    let checks = [
        ("|ω| − Ω", (w.norm() - earth.omega_ie).abs(), tol_w),
        ("|f| − g", (f.norm() - g).abs(), tol_g),
        ("|v̇|", rates.v_dot.amax(), tol_g),
        ("|Ċ|", rates.c_b_n_dot.amax(), tol_w),
    ];
    for (what, value, tol) in checks {
        if value > tol {
            return Err(format!(
                "{what} = {value:e} > {tol:e} at {pos:?}, {:?}",
                att.euler()
            ));
        }
    }
    Ok(())
}

/// Regression: the case that failed the former fixed bound (|v̇| = 1.066e-14 > 1e-14), at
/// lat 0, h 41.3 m, Euler (−2.322, 0.603, 2.769) as reported (rounded to the printed digits,
/// so this exact input rounds differently; the bound covers the reported value too).
#[test]
fn stationary_regression_lat0_h41() {
    let earth = Earth::default();
    let pos = Geodetic {
        lat: 0.0,
        lon: 0.0,
        height: 41.3,
    };
    let att = Attitude::from_euler(-2.322, 0.603, 2.769);
    stationary_closed_form(&earth, &pos, &att).unwrap();
    let g = earth.gravity(0.0, 41.3);
    assert!(1.066e-14 <= STATIONARY_ROUNDING_EPS * f64::EPSILON * g);
    for paper in [false, true] {
        let earth = if paper {
            Earth::paper()
        } else {
            Earth::default()
        };
        for lon in [-3.0, 0.0, 3.0] {
            let pos = Geodetic {
                lat: 0.0,
                lon,
                height: 41.3,
            };
            stationary_closed_form(&earth, &pos, &att).unwrap();
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(12))]

    /// Anywhere (|L| ≤ 80°) and in any attitude, ideal stationary outputs make the
    /// continuous equations vanish (bounds: [`stationary_closed_form`]) and the discrete
    /// integrator hold still for 600 s at 10 Hz. The attitude picks up ~1e-16 rad
    /// of rounding per step (≈ 1e-15 t rad), so the horizontal error grows like
    /// g · 1e-15 · t³/6 ≈ 4e-7 m after 600 s (a few times that for unlucky rounding):
    /// bounds 2e-5 m, 1e-7 m/s, 1e-11 rad.
    #[test]
    fn stationary_anywhere(
        lat in -1.4f64..1.4, lon in -3.1f64..3.1, h in -100.0f64..3000.0,
        r in -3.1f64..3.1, p in -1.5f64..1.5, y in -3.1f64..3.1,
        paper in prop::bool::ANY,
    ) {
        let earth = if paper { Earth::paper() } else { Earth::default() };
        let pos = Geodetic { lat, lon, height: h };
        let att = Attitude::from_euler(r, p, y);
        let (f, w) = stationary_sensor_outputs(&earth, &pos, &att);
        if let Err(e) = stationary_closed_form(&earth, &pos, &att) {
            return Err(TestCaseError::fail(e));
        }
        let sd = Strapdown::new(earth);
        let mut s = NavState::at_rest(pos, att);
        let inc = Increments::from_rates(&f, &w, 0.1);
        for k in 0..6000 {
            let prev = if k > 0 { Some(&inc) } else { None };
            s = sd.step_increments(&s, &inc, prev).unwrap();
        }
        let (dh, dv) = pos_err(&earth, &pos, &s.pos);
        prop_assert!(dh < 2e-5 && dv < 1e-6, "{dh} {dv}");
        prop_assert!(s.v_n.amax() < 1e-7, "{:?}", s.v_n);
        prop_assert!(s.attitude.angle_to(&att) < 1e-11);
    }
}

/// Reference integration of eq. 3-5 by classical RK4 on (l, L, h, V, C) with time-varying
/// inputs `f(t)`, `ω(t)`.
fn rk4_reference_tv(
    earth: &Earth,
    s0: &NavState,
    inputs: &dyn Fn(f64) -> (Vector3<f64>, Vector3<f64>),
    t_end: f64,
    n: usize,
) -> NavState {
    type X = SVector<f64, 15>;
    let pack = |p: &Vector3<f64>, v: &Vector3<f64>, c: &Matrix3<f64>| {
        let mut x = X::zeros();
        x.fixed_rows_mut::<3>(0).copy_from(p);
        x.fixed_rows_mut::<3>(3).copy_from(v);
        x.rows_mut(6, 9).copy_from_slice(c.as_slice());
        x
    };
    let deriv = |t: f64, x: &X| {
        let p = Geodetic::from_llh_vector(&x.fixed_rows::<3>(0).into_owned());
        let v: Vector3<f64> = x.fixed_rows::<3>(3).into_owned();
        let c = Matrix3::from_column_slice(x.rows(6, 9).as_slice());
        let (f, w) = inputs(t);
        let r = nav_rates(earth, &p, &v, &c, &f, &w);
        pack(&r.pos_dot, &r.v_dot, &r.c_b_n_dot)
    };
    let h = t_end / n as f64;
    let mut x = pack(&s0.pos.to_llh_vector(), &s0.v_n, &s0.attitude.c_b_n());
    for k in 0..n {
        let t = k as f64 * h;
        let k1 = deriv(t, &x);
        let k2 = deriv(t + h / 2.0, &(x + k1 * (h / 2.0)));
        let k3 = deriv(t + h / 2.0, &(x + k2 * (h / 2.0)));
        let k4 = deriv(t + h, &(x + k3 * h));
        x += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
    }
    NavState {
        pos: Geodetic::from_llh_vector(&x.fixed_rows::<3>(0).into_owned()),
        v_n: x.fixed_rows::<3>(3).into_owned(),
        attitude: Attitude::from_c_b_n_nearest(&Matrix3::from_column_slice(
            x.rows(6, 9).as_slice(),
        ))
        .unwrap(),
    }
}

#[test]
fn sculling_correction_works_under_sculling_motion() {
    // Classical sculling: roll oscillation φ = A sin Ωt in phase with a lateral specific
    // force B cos Ωt; the product rectifies into a steady vertical velocity drift that a
    // sampled integrator without the sculling term misses. Truth: RK4 of eq. 3-5 with the
    // continuous inputs at h = 1 ms ((Ωh)⁴ ≈ 2.5e-9 relative per step, negligible).
    // Increments are the exact integrals of the inputs.
    let (a, big_omega, b) = (0.05, 2.0 * std::f64::consts::PI * 2.0, 2.0);
    let inputs = move |t: f64| {
        let c = (big_omega * t).cos();
        (
            Vector3::new(0.0, b * c, -9.8),
            Vector3::new(a * big_omega * c, 0.0, 0.0),
        )
    };
    let earth = Earth::default();
    let s0 = NavState::at_rest(ref_pos(), Attitude::from_euler(0.0, 0.0, 0.3));
    let t_end = 10.0;
    let truth = rk4_reference_tv(&earth, &s0, &inputs, t_end, 10_000);
    let run = |corr: bool| {
        let sd = Strapdown {
            earth,
            coning_sculling: corr,
        };
        let dt = 0.01;
        let mut s = s0;
        let mut prev: Option<Increments> = None;
        for k in 0..1000 {
            let (t0, t1) = (k as f64 * dt, (k + 1) as f64 * dt);
            let ds = (big_omega * t1).sin() - (big_omega * t0).sin();
            let inc = Increments {
                dtheta: Vector3::new(a * ds, 0.0, 0.0),
                dv: Vector3::new(0.0, b / big_omega * ds, -9.8 * dt),
                dt,
            };
            s = sd.step_increments(&s, &inc, prev.as_ref()).unwrap();
            prev = Some(inc);
        }
        (s.v_n - truth.v_n).norm()
    };
    let raw = run(false);
    let cor = run(true);
    println!("sculling: raw {raw:e} m/s, corrected {cor:e} m/s");
    // Measured: 1.6e-4 m/s without, 5.6e-7 m/s with the correction (the residual is the
    // higher-order part of the rectification, ΩΔt ≈ 0.13 here).
    assert!(cor < 0.1 * raw, "{cor} vs {raw}");
}
