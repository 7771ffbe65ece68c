//! Shared checker for the Jacobian tests (`tests/jacobian_fd.rs`,
//! `tests/jacobian_paper_printed.rs`): random operating points, central-difference
//! Jacobians of the exact error rates (`error_model::exact`), and the tolerance model.
//!
//! # Finite-difference scheme and tolerances
//!
//! Central differences of the exact error rates at zero error, step
//! `h_j = ∛ε_mach · scale_j` (`taraz_filter::numeric_jacobian` at `x = 0`), with
//! `scale = [1, 1, 1e6 | 1e4 ×3 | 1 ×3 | 1e3 ×3 | 1e2 ×3]`, i.e. `h = 6.1e-6 rad` for
//! δl, δL, ε; `6.1 m` for δh; `0.061 m/s` for δV; `6.1e-3 m/s²` for δf; `6.1e-4 rad/s` for δω.
//!
//! * Rounding: each rate component is computed with absolute error ≲ a few ulps of the
//!   largest quantity in its computation, the row scale `S_i` (position rows `|V|`/radius,
//!   velocity rows `|f| + g + …`, attitude rows `|ω_ib| + |ω_in|`, from which `Ċ` is built);
//!   the difference quotient therefore carries `≲ K ε_mach S_i / h_j` with `K = 64` (a
//!   generous count of ulps for the ~20 flops per rate).
//! * Truncation: `h_j² f‴/6`. Relative to the first derivative this is about
//!   `(h_j/ℓ_j)²` with `ℓ_j` the length scale of the variable: for latitude the sharpest
//!   terms are `tan L`, `sec² L`, whose third derivative is ≲ `6 sec⁴ L` times their first,
//!   giving `h²·sec²L ≈ (6.1e-6)²·131 ≈ 5e-9` at |L| = 85°; `ℓ ≈ R` for height
//!   (`(6/6.4e6)² ≈ 1e-12`); `ℓ ≈ 1 rad` for ε (`4e-11`). The rates are exactly quadratic
//!   in V and affine in δf, δω (at ε = 0), so their truncation error vanishes.
//!   `RTOL = 1e-7` leaves a ≥ 20× margin. (Measured: over 20 000 random states the largest
//!   `|A − N|/tol` is 0.048, worst near |L| = 85°.)
//!
//! Tolerance on entry (i, j): `tol_ij = K ε_mach S_i / h_j + RTOL · max(|A_ij|, |N_ij|)`.
//!
//! # The latitude column: Richardson extrapolation
//!
//! With the step above the δL column's rounding term `K ε S_att / h` (≈ 9e-10 s⁻¹ at the busy
//! point, `S_att ≈ 0.38 rad/s` because ε̇ is built from `ω_ib`) resolves the small
//! `F_er(2,2) = v_N M′/(M+h)²` (≈ 3e-7) only to 0.28 %. That column is therefore computed
//! by Richardson extrapolation of two central differences with the larger steps
//! `H_L = 1e-3 rad` and `H_L/2`: `R = (4 D(H/2) − D(H))/3 = f′ − H⁴ f⁽⁵⁾/480 + …`.
//! * Rounding: `(4/3)·2 + 1/3 = 3` times that of `D(H)`, i.e. the model's step for this
//!   column is the effective `h_L = H_L/3` ([`steps15`]): 164× less rounding than before,
//!   `F_er(2,2)` resolved to ≈ 5e-5.
//! * Truncation: the rates depend on L̂ through `tan L̂`, `sec L̂`, the radii and gravity;
//!   near the pole `tan L ≈ 1/d`, `d = π/2 − L`, so `|f⁽⁵⁾/f′| ≈ 5!/d⁴` = 2.1e6 at
//!   |L| = 85° and the relative error is `H⁴·2.1e6/480 ≈ 4.4e-9`, 23× below `RTOL`.
//!   (Plain central differences with `H_L` would leave `H² |f‴/f′|/6 ≈ H²/d² ≈ 1.3e-4`.)

#![allow(dead_code)]

use nalgebra::{Matrix3, SMatrix, SVector, Vector3};
use proptest::prelude::*;
use taraz_earth::{Earth, Geodetic};
use taraz_filter::numeric_jacobian;
use taraz_sins::error_model::exact::{error_rates, FiniteError, TruePoint};
use taraz_sins::Attitude;

/// Rounding constant (ulps) of the tolerance model.
pub const K_ROUND: f64 = 64.0;
/// Relative truncation allowance.
pub const RTOL: f64 = 1e-7;

/// Per-state scale for the FD step (see module docs).
pub fn scales15() -> SVector<f64, 15> {
    SVector::<f64, 15>::from_column_slice(&[
        1.0, 1.0, 1e6, 1e4, 1e4, 1e4, 1.0, 1.0, 1.0, 1e3, 1e3, 1e3, 1e2, 1e2, 1e2,
    ])
}

/// Richardson base step `H_L` (rad) of the δL column (see module docs).
pub const LAT_RICHARDSON_STEP: f64 = 1e-3;

/// Effective steps of the rounding model: those `numeric_jacobian` uses at x = 0, and
/// `H_L/3` for the Richardson-extrapolated δL column.
pub fn steps15() -> SVector<f64, 15> {
    let mut h = scales15() * f64::EPSILON.cbrt();
    h[1] = LAT_RICHARDSON_STEP / 3.0;
    h
}

/// Exact nonlinear error rates as a function of the 15-vector
/// `[δr, δV, ε, δf, δω]` (the last two are the uncompensated biases b_a, b_g of eq. 16);
/// bias rows are zero (eq. 15).
pub fn rates15(earth: &Earth, truth: &TruePoint, x: &SVector<f64, 15>) -> SVector<f64, 15> {
    let v = |k: usize| Vector3::new(x[k], x[k + 1], x[k + 2]);
    let err = FiniteError {
        dr: v(0),
        dv: v(3),
        eps: v(6),
        df: v(9),
        dw: v(12),
    };
    let (a, b, c) = error_rates(earth, truth, &err);
    let mut out = SVector::<f64, 15>::zeros();
    out.fixed_rows_mut::<3>(0).copy_from(&a);
    out.fixed_rows_mut::<3>(3).copy_from(&b);
    out.fixed_rows_mut::<3>(6).copy_from(&c);
    out
}

/// Central-difference Jacobian (15×15) of [`rates15`] at zero error.
pub fn fd15(earth: &Earth, truth: &TruePoint) -> SMatrix<f64, 15, 15> {
    let f = |x: &SVector<f64, 15>| rates15(earth, truth, x);
    let mut j = numeric_jacobian(f, &SVector::zeros(), &scales15());
    // δL column: Richardson extrapolation of central differences (module docs).
    let central = |h: f64| {
        let mut e = SVector::<f64, 15>::zeros();
        e[1] = h;
        (f(&e) - f(&(-e))) / (2.0 * h)
    };
    let h = LAT_RICHARDSON_STEP;
    j.set_column(1, &((4.0 * central(0.5 * h) - central(h)) / 3.0));
    j
}

/// Row scales `S_i` of the rounding model (see module docs).
pub fn row_scales15(earth: &Earth, truth: &TruePoint) -> SVector<f64, 15> {
    let (m, n) = earth.radii(truth.pos.lat);
    let h = truth.pos.height;
    let v = truth.v_n;
    let mut s = SVector::<f64, 15>::zeros();
    s[0] = (v[1].abs() + 1.0) / ((n + h) * truth.pos.lat.cos());
    s[1] = (v[0].abs() + 1.0) / (m + h);
    s[2] = v[2].abs() + 1.0;
    let s_vel = truth.f_b.norm() + 20.0;
    let s_att = truth.w_ib_b.norm() + earth.omega_in_n(&truth.pos, &v).norm() + 1e-3;
    for i in 0..3 {
        s[3 + i] = s_vel;
        s[6 + i] = s_att;
        // bias rows: both sides are exactly zero
        s[9 + i] = 0.0;
        s[12 + i] = 0.0;
    }
    s
}

/// Tolerance matrix for comparing analytic `a` with numeric `num` (rows `R` of a model,
/// columns `C`), given row scales and column steps.
pub fn tolerance<const R: usize, const C: usize>(
    a: &SMatrix<f64, R, C>,
    num: &SMatrix<f64, R, C>,
    row_scale: &SVector<f64, R>,
    step: &SVector<f64, C>,
) -> SMatrix<f64, R, C> {
    SMatrix::<f64, R, C>::from_fn(|i, j| {
        K_ROUND * f64::EPSILON * row_scale[i] / step[j]
            + RTOL * a[(i, j)].abs().max(num[(i, j)].abs())
    })
}

/// Entries where `|a − num| > tol`: `(i, j, a, num, tol)`.
pub fn violations<const R: usize, const C: usize>(
    a: &SMatrix<f64, R, C>,
    num: &SMatrix<f64, R, C>,
    row_scale: &SVector<f64, R>,
    step: &SVector<f64, C>,
) -> Vec<(usize, usize, f64, f64, f64)> {
    let tol = tolerance(a, num, row_scale, step);
    let mut out = Vec::new();
    for i in 0..R {
        for j in 0..C {
            let d = (a[(i, j)] - num[(i, j)]).abs();
            if d > tol[(i, j)] || !d.is_finite() {
                out.push((i, j, a[(i, j)], num[(i, j)], tol[(i, j)]));
            }
        }
    }
    out
}

/// Largest `|a − num| / tol` (for reporting margins).
pub fn worst_ratio<const R: usize, const C: usize>(
    a: &SMatrix<f64, R, C>,
    num: &SMatrix<f64, R, C>,
    row_scale: &SVector<f64, R>,
    step: &SVector<f64, C>,
) -> f64 {
    let tol = tolerance(a, num, row_scale, step);
    let mut w: f64 = 0.0;
    for i in 0..R {
        for j in 0..C {
            w = w.max((a[(i, j)] - num[(i, j)]).abs() / tol[(i, j)]);
        }
    }
    w
}

/// A 3×3 sub-block of a 15×15 matrix.
pub fn block(m: &SMatrix<f64, 15, 15>, r: usize, c: usize) -> Matrix3<f64> {
    m.fixed_view::<3, 3>(r, c).into_owned()
}

/// Random flight operating point: |lat| ≤ 85°, h ∈ [−500, 20000] m, each velocity
/// component in [−300, 300] m/s, any attitude, |f| ≲ 3g (each component ≤ 17 m/s²),
/// |ω| ≲ 1 rad/s (each component ≤ 0.577 rad/s).
pub fn arb_point() -> impl Strategy<Value = TruePoint> {
    use std::f64::consts::{FRAC_PI_2, PI};
    let deg = PI / 180.0;
    (
        (-85.0 * deg..85.0 * deg, -PI..PI, -500.0f64..20000.0),
        proptest::array::uniform3(-300.0f64..300.0),
        (-PI..PI, -FRAC_PI_2..FRAC_PI_2, -PI..PI),
        proptest::array::uniform3(-17.0f64..17.0),
        proptest::array::uniform3(-0.577f64..0.577),
    )
        .prop_map(|((lat, lon, h), v, (r, p, y), f, w)| TruePoint {
            pos: Geodetic {
                lat,
                lon,
                height: h,
            },
            v_n: Vector3::from(v),
            c_b_n: Attitude::from_euler(r, p, y).c_b_n(),
            f_b: Vector3::from(f),
            w_ib_b: Vector3::from(w),
        })
}

/// A fixed, deliberately "busy" operating point (all velocity components large, high
/// latitude, climbing flight) used by deterministic tests.
pub fn busy_point() -> TruePoint {
    TruePoint {
        pos: Geodetic::from_degrees(62.0, 24.0, 9000.0),
        v_n: Vector3::new(240.0, -180.0, 60.0),
        c_b_n: Attitude::from_euler(0.3, -0.2, 2.0).c_b_n(),
        f_b: Vector3::new(3.0, -2.0, -14.0),
        w_ib_b: Vector3::new(0.2, -0.1, 0.3),
    }
}
