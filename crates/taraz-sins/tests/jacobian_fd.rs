//! The error models against central finite differences of the nonlinear mechanisation.
//!
//! The reference is `error_model::exact::error_rates`: the exact nonlinear error dynamics
//! built on `nav_rates` (eq. 3-5) under the error definitions of eq. 6-7 (position and
//! velocity additive, `Ĉ = exp(−[ε×]) C`, sensor errors `δf = f̂ − f`, `δω = ω̂ − ω`), with
//! `ε̇` obtained exactly from `Ṙ Rᵀ`, `R = Ĉ Cᵀ` (validated here against a time difference
//! of `ε = −log(Ĉ Cᵀ)`). The finite-difference steps and the tolerance model (rounding
//! `K ε S_i / h_j` + truncation `RTOL·|J_ij|`) are derived in `jacobian_support/mod.rs`.

mod jacobian_support;

use jacobian_support::*;
use nalgebra::{Matrix3, SMatrix, SVector, Vector3};
use proptest::prelude::*;
use taraz_earth::{Earth, Geodetic};
use taraz_filter::{van_loan, Linearization, ProcessJacobian, ProcessModel};
use taraz_sins::error_model::exact::{error_rates, left_jacobian_inverse, FiniteError, TruePoint};
use taraz_sins::error_model::*;
use taraz_sins::{apply_attitude_error, attitude_error, stationary_sensor_outputs, Attitude};

fn analytic15(earth: &Earth, t: &TruePoint) -> SMatrix<f64, 15, 15> {
    f15(earth, &t.pos, &t.v_n, &t.c_b_n, &t.f_b)
}

fn assert_agree<const R: usize, const C: usize>(
    what: &str,
    a: &SMatrix<f64, R, C>,
    n: &SMatrix<f64, R, C>,
    s: &SVector<f64, R>,
    h: &SVector<f64, C>,
) {
    let v = violations(a, n, s, h);
    assert!(
        v.is_empty(),
        "{what}: (row, col, analytic, numeric, tol) = {v:?}"
    );
}

/// Rows/columns `[δV, ε]` (indices 3..9) of a 15-state quantity.
fn sub6(m: &SMatrix<f64, 15, 15>, c0: usize) -> SMatrix<f64, 6, 6> {
    m.fixed_view::<6, 6>(3, c0).into_owned()
}

fn sub6_vec(v: &SVector<f64, 15>, r0: usize) -> SVector<f64, 6> {
    v.fixed_rows::<6>(r0).into_owned()
}

// ---------------------------------------------------------------------------------------
// The reference itself: exact ε̇ extraction.

/// `J_l(φ)⁻¹ vee(Ṙ Rᵀ)` recovers `φ̇` for `R(t) = exp([φ(t)×])`, checked with a central time
/// difference of `R` (step τ = 1e-5: truncation `τ²·|φ̇|·O(1)` ≈ 1e-10, rounding
/// `ε/τ` ≈ 2e-11; tolerance 1e-8).
#[test]
fn left_jacobian_inverse_recovers_rate() {
    let phi0 = Vector3::new(0.7, -1.1, 0.4);
    let phi1 = Vector3::new(0.3, 0.2, -0.5);
    let tau = 1e-5;
    let r = |t: f64| taraz_sins::so3_exp(&(phi0 + phi1 * t));
    let r_dot = (r(tau) - r(-tau)) / (2.0 * tau);
    let w = r_dot * r(0.0).transpose();
    let omega = 0.5
        * Vector3::new(
            w[(2, 1)] - w[(1, 2)],
            w[(0, 2)] - w[(2, 0)],
            w[(1, 0)] - w[(0, 1)],
        );
    let got = left_jacobian_inverse(&phi0) * omega;
    assert!((got - phi1).norm() < 1e-8, "{got} vs {phi1}");
    // and the series branch agrees with the closed form at the switch-over
    let p = Vector3::new(1e-3, 0.0, 0.0) * 0.999_999;
    let q = Vector3::new(1e-3, 0.0, 0.0) * 1.000_001;
    assert!((left_jacobian_inverse(&p) - left_jacobian_inverse(&q)).norm() < 1e-8);
}

/// `error_rates`' ε̇ equals the time derivative of `ε(t) = −log(Ĉ(t) C(t)ᵀ)` for a *large*
/// attitude error (0.6 rad), with Ĉ(t), C(t) advanced over ±τ by `exp(±τ[ω_nb×])` (the
/// first-order error of that step is even in τ, so the central difference is `O(τ²)`:
/// τ = 1e-4 s, |ω| ≈ 0.5 rad/s → ≈ 1e-9; rounding ε/τ ≈ 2e-12; tolerance 1e-7 rad/s).
#[test]
fn exact_eps_dot_matches_time_derivative_of_log() {
    let earth = Earth::default();
    let t = busy_point();
    let eps = Vector3::new(0.3, -0.4, 0.35);
    let err = FiniteError {
        eps,
        dw: Vector3::new(0.01, -0.02, 0.005),
        dv: Vector3::new(3.0, -2.0, 1.0),
        dr: Vector3::new(1e-4, -2e-4, 50.0),
        ..Default::default()
    };
    let (_, _, eps_dot) = error_rates(&earth, &t, &err);

    let truth = Attitude::from_c_b_n(&t.c_b_n).unwrap();
    let est = apply_attitude_error(&truth, &eps);
    let pos_hat = Geodetic {
        lon: t.pos.lon + err.dr[0],
        lat: t.pos.lat + err.dr[1],
        height: t.pos.height + err.dr[2],
    };
    let w_nb_true = t.w_ib_b - t.c_b_n.transpose() * earth.omega_in_n(&t.pos, &t.v_n);
    let c_hat = est.c_b_n();
    let w_nb_est =
        (t.w_ib_b + err.dw) - c_hat.transpose() * earth.omega_in_n(&pos_hat, &(t.v_n + err.dv));
    let tau = 1e-4;
    let at = |s: f64| {
        let c = t.c_b_n * taraz_sins::so3_exp(&(w_nb_true * s));
        let ch = c_hat * taraz_sins::so3_exp(&(w_nb_est * s));
        attitude_error(
            &Attitude::from_c_b_n(&ch).unwrap(),
            &Attitude::from_c_b_n(&c).unwrap(),
        )
    };
    let fd = (at(tau) - at(-tau)) / (2.0 * tau);
    assert!((fd - eps_dot).norm() < 1e-7, "fd {fd} vs exact {eps_dot}");
    // The small-angle extraction −vee(asym(Ṙ)) would be visibly wrong at this error size,
    // so the test above really exercises the exact formula.
    let naive = {
        let rates_e = taraz_sins::nav_rates(
            &earth,
            &pos_hat,
            &(t.v_n + err.dv),
            &c_hat,
            &(t.f_b),
            &(t.w_ib_b + err.dw),
        );
        let rates_t = taraz_sins::nav_rates(&earth, &t.pos, &t.v_n, &t.c_b_n, &t.f_b, &t.w_ib_b);
        let rd = rates_e.c_b_n_dot * t.c_b_n.transpose() + c_hat * rates_t.c_b_n_dot.transpose();
        -0.5 * Vector3::new(
            rd[(2, 1)] - rd[(1, 2)],
            rd[(0, 2)] - rd[(2, 0)],
            rd[(1, 0)] - rd[(0, 1)],
        )
    };
    assert!(
        (naive - eps_dot).norm() > 1e-4,
        "the exact formula must matter at 0.6 rad"
    );
}

// ---------------------------------------------------------------------------------------
// Property tests: every entry of every block.

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// All 225 entries of the 15-state F (eq. 16, corrected) agree with finite differences,
    /// including every structural zero.
    #[test]
    fn f15_matches_finite_differences(t in arb_point()) {
        let earth = Earth::default();
        let a = analytic15(&earth, &t);
        let n = fd15(&earth, &t);
        assert_agree("F15", &a, &n, &row_scales15(&earth, &t), &steps15());
    }

    /// The same with the paper's ellipsoid (eq. 1) and with the Earth rate switched off
    /// (so the transport-rate terms are checked alone).
    #[test]
    fn f15_matches_finite_differences_other_earths(t in arb_point(), no_rate in any::<bool>()) {
        let mut earth = Earth::paper();
        if no_rate {
            earth.omega_ie = 0.0;
        }
        let a = analytic15(&earth, &t);
        let n = fd15(&earth, &t);
        assert_agree("F15 (paper ellipsoid)", &a, &n, &row_scales15(&earth, &t), &steps15());
    }

    /// Each named block function, called on its own, equals the matching FD block.
    #[test]
    fn named_blocks_match_finite_differences(t in arb_point()) {
        let earth = Earth::default();
        let n = fd15(&earth, &t);
        let s = row_scales15(&earth, &t);
        let h = steps15();
        let (p, v) = (&t.pos, &t.v_n);
        let named: [(&str, Matrix3<f64>, usize, usize); 10] = [
            ("F_rr (eq. 9)", f_rr(&earth, p, v), IDX_POS, IDX_POS),
            ("F_rv (eq. 9)", f_rv(&earth, p, v), IDX_POS, IDX_VEL),
            ("F_vr (eq. 12)", f_vr(&earth, p, v), IDX_VEL, IDX_POS),
            ("F_vv (eq. 12)", f_vv(&earth, p, v), IDX_VEL, IDX_VEL),
            ("(f^n x) (eq. 11)", fn_cross(&t.c_b_n, &t.f_b), IDX_VEL, IDX_ATT),
            ("C_b^n accel input (eq. 11)", accel_input(&t.c_b_n), IDX_VEL, IDX_BA),
            ("F_er (eq. 14)", f_er(&earth, p, v), IDX_ATT, IDX_POS),
            ("F_ev (eq. 14)", f_ev(&earth, p, v), IDX_ATT, IDX_VEL),
            ("-(w_in x) (eq. 13)", neg_omega_in_cross(&earth, p, v), IDX_ATT, IDX_ATT),
            ("-C_b^n gyro input (eq. 13)", gyro_input(&t.c_b_n), IDX_ATT, IDX_BG),
        ];
        for (name, a, r, c) in named {
            let nb = block(&n, r, c);
            let sb = s.fixed_rows::<3>(r).into_owned();
            let hb = h.fixed_rows::<3>(c).into_owned();
            assert_agree(name, &a, &nb, &sb, &hb);
        }
        // LocalTerms methods are what the free functions use; check one path too.
        let lt = LocalTerms::new(&earth, p);
        prop_assert_eq!(lt.f_vr(v), f_vr(&earth, p, v));
        prop_assert_eq!(lt.f_er(v), f_er(&earth, p, v));
    }

    /// Noise input G (eq. 16, corrected): the white-noise columns [n_a, n_g] are the
    /// FD derivatives of the error rates w.r.t. the sensor errors (they enter exactly like
    /// the biases), and those derivatives are zero on the bias rows; the bias-random-walk
    /// columns are [0; I] on the bias rows only (ḃ = w_b, eq. 15 plus random walk).
    #[test]
    fn g15_matches_finite_differences(t in arb_point()) {
        let earth = Earth::default();
        let g = g15(&t.c_b_n);
        let n = fd15(&earth, &t);
        let g_sensor: SMatrix<f64, 15, 6> = g.fixed_view::<15, 6>(0, 0).into_owned();
        let n_sensor: SMatrix<f64, 15, 6> = n.fixed_view::<15, 6>(0, IDX_BA).into_owned();
        let h6 = steps15().fixed_rows::<6>(IDX_BA).into_owned();
        assert_agree("G15 sensor columns", &g_sensor, &n_sensor, &row_scales15(&earth, &t), &h6);
        let mut rw = SMatrix::<f64, 15, 6>::zeros();
        rw.fixed_view_mut::<6, 6>(IDX_BA, 0).copy_from(&SMatrix::<f64, 6, 6>::identity());
        prop_assert_eq!(g.fixed_view::<15, 6>(0, 6).into_owned(), rw);
    }

    /// The 6-state model of eq. 25: F6 = ∂[δV̇, ε̇]/∂[δV, ε] and B6 = ∂[δV̇, ε̇]/∂[δf, δω]
    /// against FD (position error held at zero: the position is known).
    #[test]
    fn f6_b6_match_finite_differences(t in arb_point()) {
        let earth = Earth::default();
        let n = fd15(&earth, &t);
        let s = row_scales15(&earth, &t);
        let s6 = sub6_vec(&s, 3);
        let h = steps15();
        assert_agree("F6", &f6(&earth, &t.pos, &t.v_n, &t.c_b_n, &t.f_b), &sub6(&n, 3), &s6, &sub6_vec(&h, 3));
        assert_agree("B6", &b6(&t.c_b_n), &sub6(&n, 9), &s6, &sub6_vec(&h, 9));
        prop_assert_eq!(g6(&t.c_b_n), b6(&t.c_b_n));
    }

    /// The noise-free static bias sample (eq. 23, corrected) returns the injected biases.
    #[test]
    fn static_bias_sample_recovers_biases(
        lat in -85.0f64..85.0, r in -3.1f64..3.1, p in -1.5f64..1.5, y in -3.1f64..3.1,
        ba in proptest::array::uniform3(-0.05f64..0.05),
        bg in proptest::array::uniform3(-1e-4f64..1e-4),
    ) {
        let earth = Earth::default();
        let pos = Geodetic::from_degrees(lat, 10.0, 300.0);
        let att = Attitude::from_euler(r, p, y);
        let (f, w) = stationary_sensor_outputs(&earth, &pos, &att);
        let (ba, bg) = (Vector3::from(ba), Vector3::from(bg));
        let (ea, eg) = static_bias_sample(&earth, &pos, &att.c_b_n(), &(f + ba), &(w + bg));
        // rounding of g (≈ 10 m/s²) and ω_ie (7e-5 rad/s) through one rotation
        prop_assert!((ea - ba).norm() < 1e-13);
        prop_assert!((eg - bg).norm() < 1e-18);
    }
}

// ---------------------------------------------------------------------------------------
// The checker has teeth.

fn mutation_points() -> Vec<TruePoint> {
    let mut pts = vec![busy_point()];
    let mut runner = proptest::test_runner::TestRunner::deterministic();
    let strat = arb_point();
    for _ in 0..3 {
        pts.push(proptest::strategy::ValueTree::current(
            &strat.new_tree(&mut runner).unwrap(),
        ));
    }
    pts
}

/// Mutate each entry alone by `±10·tol_ij` (the relative part of `tol` is included); the
/// comparison must flag exactly that entry and nothing else. Where `tol_ij = 0` (bias rows,
/// compared exactly) the mutation is the smallest positive normal f64.
fn check_mutations<const R: usize, const C: usize>(
    what: &str,
    a: &SMatrix<f64, R, C>,
    n: &SMatrix<f64, R, C>,
    s: &SVector<f64, R>,
    h: &SVector<f64, C>,
) {
    assert!(
        violations(a, n, s, h).is_empty(),
        "{what}: unmutated must pass"
    );
    let tol = tolerance(a, n, s, h);
    for i in 0..R {
        for j in 0..C {
            for sign in [1.0, -1.0] {
                let mut m = *a;
                let delta = sign * (10.0 * tol[(i, j)]).max(f64::MIN_POSITIVE);
                m[(i, j)] += delta;
                let v = violations(&m, n, s, h);
                assert!(
                    v.len() == 1 && v[0].0 == i && v[0].1 == j,
                    "{what}: mutation of ({i},{j}) by {delta:e} not detected alone: {v:?}"
                );
            }
        }
    }
}

#[test]
fn mutation_of_any_single_entry_is_detected() {
    let earth = Earth::default();
    for t in mutation_points() {
        let n = fd15(&earth, &t);
        let s = row_scales15(&earth, &t);
        let h = steps15();
        check_mutations("F15", &analytic15(&earth, &t), &n, &s, &h);
        let g_sensor: SMatrix<f64, 15, 6> = g15(&t.c_b_n).fixed_view::<15, 6>(0, 0).into_owned();
        let n_sensor: SMatrix<f64, 15, 6> = n.fixed_view::<15, 6>(0, IDX_BA).into_owned();
        check_mutations(
            "G15",
            &g_sensor,
            &n_sensor,
            &s,
            &h.fixed_rows::<6>(IDX_BA).into_owned(),
        );
        let s6 = sub6_vec(&s, 3);
        check_mutations(
            "F6",
            &f6(&earth, &t.pos, &t.v_n, &t.c_b_n, &t.f_b),
            &sub6(&n, 3),
            &s6,
            &sub6_vec(&h, 3),
        );
        check_mutations("B6", &b6(&t.c_b_n), &sub6(&n, 9), &s6, &sub6_vec(&h, 9));
    }
}

/// The tolerance is not loose: at the busy flight point every nonzero entry of F15 is
/// resolved to better than 5e-4 relative (most to ~1e-6; the weakest, `F_er(2,2)` =
/// `F15[(7, 1)]`, to ≈ 5e-5 thanks to the Richardson δL column), so a wrong or missing
/// term larger than 5e-4 of its entry fails `f15_matches_finite_differences`.
#[test]
fn tolerance_resolves_every_nonzero_entry_to_5e_4() {
    let earth = Earth::default();
    let t = busy_point();
    let a = analytic15(&earth, &t);
    let n = fd15(&earth, &t);
    let tol = tolerance(&a, &n, &row_scales15(&earth, &t), &steps15());
    let mut count = 0;
    for i in 0..15 {
        for j in 0..15 {
            if a[(i, j)] != 0.0 {
                count += 1;
                assert!(
                    tol[(i, j)] + (a[(i, j)] - n[(i, j)]).abs() < 5e-4 * a[(i, j)].abs(),
                    "({i},{j}): a = {:e}, tol = {:e}",
                    a[(i, j)],
                    tol[(i, j)]
                );
            }
        }
    }
    // 9 structural blocks: F_rr 4, F_rv 3, F_vr 6, F_vv 8, f×, C, F_er 6, F_ev 3, ω×, C
    assert!(count >= 55, "only {count} nonzero entries");
}

/// `F_er(2,2) = v_N M′/(M+h)²` (`F15[(7, 1)]`, the δL → ε_E term), mutated by 5e-4 of
/// itself, fails the comparison at the busy point (it survived at the former 0.28 %
/// resolution).
#[test]
fn f_er_22_mutated_by_5e_4_is_detected() {
    let earth = Earth::default();
    let t = busy_point();
    let a = analytic15(&earth, &t);
    let n = fd15(&earth, &t);
    let (s, h) = (row_scales15(&earth, &t), steps15());
    assert!(violations(&a, &n, &s, &h).is_empty());
    let lt = LocalTerms::new(&earth, &t.pos);
    assert_eq!(a[(7, 1)], lt.f_er(&t.v_n)[(1, 1)]);
    for sign in [1.0, -1.0] {
        let mut m = a;
        m[(7, 1)] *= 1.0 + sign * 5e-4;
        let v = violations(&m, &n, &s, &h);
        assert!(v.len() == 1 && (v[0].0, v[0].1) == (7, 1), "{v:?}");
    }
}

// ---------------------------------------------------------------------------------------
// Eq. 25: the sign and meaning of the control input U.

const UG: f64 = 9.80665e-6; // 1 µg in m/s²
const DEG_H: f64 = std::f64::consts::PI / 180.0 / 3600.0; // 1 °/h in rad/s

fn static_truth(earth: &Earth) -> (TruePoint, Vector3<f64>, Vector3<f64>) {
    let pos = Geodetic::from_degrees(35.7, 51.4, 1200.0);
    let att = Attitude::from_euler(0.02, -0.015, 0.8);
    let (f, w) = stationary_sensor_outputs(earth, &pos, &att);
    let t = TruePoint {
        pos,
        v_n: Vector3::zeros(),
        c_b_n: att.c_b_n(),
        f_b: f,
        w_ib_b: w,
    };
    // the paper's biases (§6), third gyro value 2.5 °/h (see errata)
    let ba = Vector3::new(250.0, -200.0, -250.0) * UG;
    let bg = Vector3::new(2.0, 1.5, 2.5) * DEG_H;
    (t, ba, bg)
}

/// RK4 integration of the exact nonlinear error (static truth is constant in time).
fn integrate_exact(
    earth: &Earth,
    t: &TruePoint,
    x0: &SVector<f64, 15>,
    total: f64,
    dt: f64,
) -> SVector<f64, 15> {
    let mut x = *x0;
    let steps = (total / dt).round() as usize;
    let rate = |x: &SVector<f64, 15>| rates15(earth, t, x);
    for _ in 0..steps {
        let k1 = rate(&x);
        let k2 = rate(&(x + k1 * (dt / 2.0)));
        let k3 = rate(&(x + k2 * (dt / 2.0)));
        let k4 = rate(&(x + k3 * dt));
        x += (k1 + 2.0 * k2 + 2.0 * k3 + k4) * (dt / 6.0);
    }
    x
}

/// Mechanisation on raw measurements (f̃ = f + b_a, ω̃ = ω + b_g): the exact error rate at
/// zero navigation error is `B6 U` with `U = [b̄_a; b̄_g]` from the static bias samples
/// (measured − true), and the opposite sign is off by `2|B6 U|`.
#[test]
fn eq25_control_is_the_bias_estimate_with_raw_measurements() {
    let earth = Earth::default();
    let (t, ba, bg) = static_truth(&earth);
    let (ua, ug) = static_bias_sample(&earth, &t.pos, &t.c_b_n, &(t.f_b + ba), &(t.w_ib_b + bg));
    let mut u = SVector::<f64, 6>::zeros();
    u.fixed_rows_mut::<3>(0).copy_from(&ua);
    u.fixed_rows_mut::<3>(3).copy_from(&ug);
    let mut x = SVector::<f64, 15>::zeros();
    x.fixed_rows_mut::<3>(IDX_BA).copy_from(&ba); // raw measurements: δf = b_a, δω = b_g
    x.fixed_rows_mut::<3>(IDX_BG).copy_from(&bg);
    let exact = sub6_vec(&rates15(&earth, &t, &x), 3);
    let b = b6(&t.c_b_n);
    // both sides ~|b| (2.5e-3 m/s², 1.2e-5 rad/s); rounding of g·ε_mach ≈ 1e-15
    assert!((exact - b * u).norm() < 1e-13, "{exact} vs {}", b * u);
    assert!((exact - b * (-u)).norm() > 1.9 * (b * u).norm());

    // End to end over 20 s: RK4 of the exact error vs the discretised 6-state model
    // Φ·0 + Γ U. Second-order effects are ~|ε| ≈ 2e-4 relative; tolerance 2e-3 relative.
    let x20 = integrate_exact(&earth, &t, &x, 20.0, 0.05);
    let noise = ImuNoise::isotropic(0.0, 0.0, 0.0, 0.0).unwrap();
    let m = Sins6::new(
        earth,
        noise,
        OperatingPoint {
            pos: t.pos,
            v_n: t.v_n,
            c_b_n: t.c_b_n,
            f_b: t.f_b,
        },
    );
    let lin = m.propagate(&SVector::zeros(), &u, 20.0);
    let ex = sub6_vec(&x20, 3);
    assert!(
        (lin - ex).norm() < 2e-3 * ex.norm(),
        "linear {lin} vs exact {ex}"
    );
    let wrong = m.propagate(&SVector::zeros(), &(-u), 20.0);
    assert!((wrong - ex).norm() > 1.5 * ex.norm());
}

/// Mechanisation on corrected measurements (f̃ − b̄_a, ω̃ − b̄_g): the control input is the
/// residual `b − b̄` (zero when b̄ is exact); feeding `U = b̄` again would double count.
#[test]
fn eq25_control_is_the_residual_with_corrected_measurements() {
    let earth = Earth::default();
    let (t, ba, bg) = static_truth(&earth);
    // an imperfect estimate: off by 30 µg and 0.1 °/h per axis
    let ba_bar = ba + Vector3::new(30.0, -30.0, 30.0) * UG;
    let bg_bar = bg + Vector3::new(-0.1, 0.1, 0.1) * DEG_H;
    let mut x = SVector::<f64, 15>::zeros();
    // corrected measurement error: (f + b_a − b̄_a) − f = b_a − b̄_a
    x.fixed_rows_mut::<3>(IDX_BA).copy_from(&(ba - ba_bar));
    x.fixed_rows_mut::<3>(IDX_BG).copy_from(&(bg - bg_bar));
    let exact = sub6_vec(&rates15(&earth, &t, &x), 3);
    let mut resid = SVector::<f64, 6>::zeros();
    resid.fixed_rows_mut::<3>(0).copy_from(&(ba - ba_bar));
    resid.fixed_rows_mut::<3>(3).copy_from(&(bg - bg_bar));
    let b = b6(&t.c_b_n);
    assert!((exact - b * resid).norm() < 1e-13);
    let mut ubar = SVector::<f64, 6>::zeros();
    ubar.fixed_rows_mut::<3>(0).copy_from(&ba_bar);
    ubar.fixed_rows_mut::<3>(3).copy_from(&bg_bar);
    assert!((exact - b * ubar).norm() > 5.0 * exact.norm());
}

// ---------------------------------------------------------------------------------------
// The filter-trait wrappers.

#[test]
fn sins15_linearization_and_propagation() {
    let earth = Earth::default();
    let t = busy_point();
    let noise = ImuNoise::isotropic(1e-3, 1e-5, 1e-5, 1e-7).unwrap();
    let op = OperatingPoint {
        pos: t.pos,
        v_n: t.v_n,
        c_b_n: t.c_b_n,
        f_b: t.f_b,
    };
    let m = Sins15::new(earth, noise, op);
    let x = SVector::<f64, 15>::from_fn(|i, _| 1e-3 * (i as f64 + 1.0));
    let u = SVector::<f64, 0>::zeros();
    match m.linearize(&x, &u, 0.01) {
        Linearization::Continuous { f, g, q } => {
            assert_eq!(f, analytic15(&earth, &t));
            assert_eq!(g, g15(&t.c_b_n));
            assert_eq!(q, noise.q15());
        }
        Linearization::Discrete(_) => panic!("expected a continuous linearisation"),
    }
    let d = m.discrete(&x, &u, 0.01).unwrap();
    let vl = van_loan(&analytic15(&earth, &t), &g15(&t.c_b_n), &noise.q15(), 0.01).unwrap();
    assert_eq!(d.phi, vl.phi);
    assert_eq!(m.propagate(&x, &u, 0.01), vl.phi * x);
}

/// 15-state model end to end at rest: 60 s of the exact nonlinear error (RK4) against
/// `Φ(60 s) δx₀` from `Sins15`. Initial errors are small (ε ~ 1e-4 rad), so second-order
/// terms are ~1e-4 relative; tolerance 2e-3 of each block's norm.
#[test]
fn sins15_propagation_matches_nonlinear_error_at_rest() {
    let earth = Earth::default();
    let (t, ba, bg) = static_truth(&earth);
    let mut x0 = SVector::<f64, 15>::zeros();
    x0.fixed_rows_mut::<3>(IDX_POS)
        .copy_from(&Vector3::new(2e-7, -1e-7, 3.0));
    x0.fixed_rows_mut::<3>(IDX_VEL)
        .copy_from(&Vector3::new(0.02, -0.01, 0.015));
    x0.fixed_rows_mut::<3>(IDX_ATT)
        .copy_from(&Vector3::new(1e-4, -2e-4, 5e-4));
    x0.fixed_rows_mut::<3>(IDX_BA).copy_from(&ba);
    x0.fixed_rows_mut::<3>(IDX_BG).copy_from(&bg);
    let ex = integrate_exact(&earth, &t, &x0, 60.0, 0.05);
    let noise = ImuNoise::isotropic(0.0, 0.0, 0.0, 0.0).unwrap();
    let m = Sins15::new(
        earth,
        noise,
        OperatingPoint {
            pos: t.pos,
            v_n: t.v_n,
            c_b_n: t.c_b_n,
            f_b: t.f_b,
        },
    );
    let lin = m.propagate(&x0, &SVector::<f64, 0>::zeros(), 60.0);
    for (k, name) in [
        (IDX_POS, "pos"),
        (IDX_VEL, "vel"),
        (IDX_ATT, "att"),
        (IDX_BA, "ba"),
        (IDX_BG, "bg"),
    ] {
        let (l, e) = (lin.fixed_rows::<3>(k), ex.fixed_rows::<3>(k));
        assert!(
            (l - e).norm() <= 2e-3 * e.norm() + 1e-15,
            "{name}: linear {l} vs exact {e}"
        );
    }
}

#[test]
fn sins6_control_discretisation() {
    let earth = Earth::default();
    let t = busy_point();
    let op = OperatingPoint {
        pos: t.pos,
        v_n: t.v_n,
        c_b_n: t.c_b_n,
        f_b: t.f_b,
    };
    let noise = ImuNoise::isotropic(1e-3, 1e-5, 0.0, 0.0).unwrap();
    let m = Sins6::new(earth, noise, op);
    let dt = 0.01;
    let (phi, gamma) = m.control_discrete(dt).unwrap();
    let f = f6(&earth, &t.pos, &t.v_n, &t.c_b_n, &t.f_b);
    let b = b6(&t.c_b_n);
    let vl = van_loan(&f, &g6(&t.c_b_n), &noise.q6(), dt).unwrap();
    assert!((phi - vl.phi).norm() < 1e-14);
    // Γ = B dt + F B dt²/2 + F² B dt³/6 + …; ‖F‖ ≈ 13 s⁻¹ (f×), so the next term is
    // ‖F³B‖dt⁴/24 ≈ 1e-7·‖B dt‖·… ; compare with tolerance 1e-8.
    let series = b * dt + f * b * (dt * dt / 2.0) + f * f * b * (dt.powi(3) / 6.0);
    assert!(
        (gamma - series).norm() < 1e-8,
        "{}",
        (gamma - series).norm()
    );
    let x = SVector::<f64, 6>::from_fn(|i, _| 1e-3 * (i as f64 - 2.0));
    let u = SVector::<f64, 6>::from_fn(|i, _| 1e-4 * (i as f64 + 1.0));
    assert_eq!(m.propagate(&x, &u, dt), phi * x + gamma * u);
    assert!(m.control_discrete(f64::NAN).is_none());
    assert!(m.propagate(&x, &u, -1.0).iter().all(|v| v.is_nan()));
}

#[test]
fn imu_noise_validation_and_densities() {
    assert!(ImuNoise::isotropic(-1.0, 0.0, 0.0, 0.0).is_err());
    assert!(ImuNoise::isotropic(0.0, f64::NAN, 0.0, 0.0).is_err());
    assert!(ImuNoise::new(
        Vector3::zeros(),
        Vector3::zeros(),
        Vector3::new(0.0, -1e-9, 0.0),
        Vector3::zeros()
    )
    .is_err());
    let n = ImuNoise::new(
        Vector3::new(1.0, 2.0, 3.0),
        Vector3::new(4.0, 5.0, 6.0),
        Vector3::new(7.0, 8.0, 9.0),
        Vector3::new(10.0, 11.0, 12.0),
    )
    .unwrap();
    let q = n.q15();
    for i in 0..12 {
        assert_eq!(q[(i, i)], ((i + 1) as f64).powi(2));
    }
    assert_eq!(q.iter().filter(|v| **v != 0.0).count(), 12);
    assert_eq!(n.q6(), q.fixed_view::<6, 6>(0, 0).into_owned());
}
