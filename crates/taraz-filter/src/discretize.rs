//! Discretisation of continuous-time linear(ised) dynamics
//! `ẋ = F x + G w`, `E[w(t) w(τ)ᵀ] = Q δ(t − τ)` over a step `dt`:
//! `Φ = e^{F dt}`, `Q_d = ∫₀^dt e^{F s} G Q Gᵀ e^{Fᵀ s} ds`.

use nalgebra::{DMatrix, RealField, SMatrix};

use crate::error::{FilterError, Result};
use crate::gaussian::symmetrize;
use crate::linalg::{check_finite_t as check_finite, from_f64};

/// Method used to obtain `(Φ, Q_d)` from `(F, G, Q, dt)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Discretization {
    /// Exact for constant `F, G, Q` over the step (Van Loan 1978), see [`van_loan`].
    #[default]
    VanLoan,
    /// First-order series: `Φ = I + F dt`, `Q_d = Q_c dt`; errors `O(dt²)`.
    FirstOrder,
    /// Second-order series: `Φ = I + F dt + F² dt²/2`,
    /// `Q_d = Q_c dt + (F Q_c + Q_c Fᵀ) dt²/2`; errors `O(dt³)`. This `Q_d` is indefinite
    /// once `‖F‖ dt` couples a strongly driven state into a weakly driven one (see
    /// [`Discretization::SecondOrderPsd`]).
    SecondOrder,
    /// `Φ` as [`Discretization::SecondOrder`], `Q_d = ∫₀^dt (I + F s) Q_c (I + F s)ᵀ ds
    /// = Q_c dt + (F Q_c + Q_c Fᵀ) dt²/2 + F Q_c Fᵀ dt³/3`: the second-order series plus the
    /// `F Q_c Fᵀ` part of the third-order term, positive semi-definite by construction;
    /// errors `O(dt³)`. For two states `ẋ₂ = a x₁`, noise densities `q₁, q₂`, the
    /// second-order `Q_d` has determinant `q₁ q₂ dt² − a² q₁² dt⁴/4 < 0` once
    /// `q₂ < a² q₁ dt²/4`; this one adds `a² q₁² dt⁴/3`.
    SecondOrderPsd,
}

/// A discrete linear(ised) transition `x_{k+1} = Φ x_k + w_k`, `Cov(w_k) = Q_d`, in the
/// real scalar `T` (`f64` default).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DiscreteModel<const N: usize, T: RealField + Copy = f64> {
    /// State transition matrix `Φ` (dimensionless per state units).
    pub phi: SMatrix<T, N, N>,
    /// Discrete process noise covariance `Q_d` (state units²).
    pub qd: SMatrix<T, N, N>,
}

fn check_inputs<T: RealField + Copy, const N: usize, const W: usize>(
    f: &SMatrix<T, N, N>,
    g: &SMatrix<T, N, W>,
    q: &SMatrix<T, W, W>,
    dt: T,
) -> Result<SMatrix<T, N, N>> {
    check_finite(f.as_slice(), "F")?;
    check_finite(g.as_slice(), "G")?;
    check_finite(q.as_slice(), "Q")?;
    if !(dt >= T::zero() && check_finite(&[dt], "dt").is_ok()) {
        return Err(FilterError::InvalidArgument("dt must be finite and ≥ 0"));
    }
    Ok(g * q * g.transpose())
}

/// Van Loan's method: exact `(Φ, Q_d)` for constant `F` (N×N), `G` (N×W) and spectral
/// density `Q` (W×W, units² per Hz) over `dt` seconds.
///
/// With `A = [[−F, G Q Gᵀ], [0, Fᵀ]]·dt` and `e^A = [[·, M₁₂], [0, M₂₂]]`:
/// `Φ = M₂₂ᵀ`, `Q_d = Φ M₁₂`. The `2N×2N` exponential is taken with nalgebra's
/// scaling-and-squaring Padé `exp()` on a dynamic matrix; `Q_d` is symmetrised.
pub fn van_loan<T: RealField + Copy, const N: usize, const W: usize>(
    f: &SMatrix<T, N, N>,
    g: &SMatrix<T, N, W>,
    q: &SMatrix<T, W, W>,
    dt: T,
) -> Result<DiscreteModel<N, T>> {
    let qc = check_inputs(f, g, q, dt)?;
    let mut a = DMatrix::<T>::zeros(2 * N, 2 * N);
    a.view_mut((0, 0), (N, N)).copy_from(&(-f * dt));
    a.view_mut((0, N), (N, N)).copy_from(&(qc * dt));
    a.view_mut((N, N), (N, N)).copy_from(&(f.transpose() * dt));
    let e = a.exp();
    let phi = SMatrix::<T, N, N>::from_fn(|i, j| e[(N + j, N + i)]);
    let m12 = SMatrix::<T, N, N>::from_fn(|i, j| e[(i, N + j)]);
    let qd = symmetrize(&(phi * m12));
    check_finite(phi.as_slice(), "Φ")?;
    check_finite(qd.as_slice(), "Q_d")?;
    Ok(DiscreteModel { phi, qd })
}

/// Truncated-series discretisation of order 1 or 2 (see [`Discretization`]).
///
/// Error: the first neglected terms are `F² dt²/2` in `Φ` and
/// `(F Q_c + Q_c Fᵀ) dt²/2` in `Q_d` for order 1 (so `O(dt²)`), and `F³ dt³/6`,
/// `(F² Q_c + 2 F Q_c Fᵀ + Q_c F²ᵀ) dt³/6` for order 2 (`O(dt³)`); the series is
/// accurate when `‖F‖ dt ≪ 1`. `Q_d` of order 2 may be indefinite for large steps.
pub fn series<T: RealField + Copy, const N: usize, const W: usize>(
    f: &SMatrix<T, N, N>,
    g: &SMatrix<T, N, W>,
    q: &SMatrix<T, W, W>,
    dt: T,
    order: u8,
) -> Result<DiscreteModel<N, T>> {
    let qc = check_inputs(f, g, q, dt)?;
    let i = SMatrix::<T, N, N>::identity();
    match order {
        1 => Ok(DiscreteModel {
            phi: i + f * dt,
            qd: qc * dt,
        }),
        2 => {
            let fq = f * qc;
            Ok(DiscreteModel {
                phi: i + f * dt + f * f * (from_f64::<T>(0.5) * dt * dt),
                qd: symmetrize(&(qc * dt + (fq + fq.transpose()) * (from_f64::<T>(0.5) * dt * dt))),
            })
        }
        _ => Err(FilterError::InvalidArgument("series order must be 1 or 2")),
    }
}

/// [`Discretization::SecondOrderPsd`]: `Φ = I + F dt + F² dt²/2`,
/// `Q_d = Q_c dt + (F Q_c + Q_c Fᵀ) dt²/2 + F Q_c Fᵀ dt³/3` (`Q_c = G Q Gᵀ`), symmetrised.
pub fn series_psd<T: RealField + Copy, const N: usize, const W: usize>(
    f: &SMatrix<T, N, N>,
    g: &SMatrix<T, N, W>,
    q: &SMatrix<T, W, W>,
    dt: T,
) -> Result<DiscreteModel<N, T>> {
    let qc = check_inputs(f, g, q, dt)?;
    let i = SMatrix::<T, N, N>::identity();
    let fq = f * qc;
    let half_dt2 = from_f64::<T>(0.5) * dt * dt;
    let qd = qc * dt
        + (fq + fq.transpose()) * half_dt2
        + fq * f.transpose() * (dt * dt * dt / from_f64::<T>(3.0));
    Ok(DiscreteModel {
        phi: i + f * dt + f * f * half_dt2,
        qd: symmetrize(&qd),
    })
}

/// Taylor-series discretisation of arbitrary order for a process noise already mapped to
/// the state, `q_c = G Q Gᵀ` (N×N, state units² per Hz), over `dt` seconds:
/// `Φ = Σ_{k=0}^{order} (F dt)ᵏ/k!` (Horner form) and
/// `Q_d = Σ_{n=0}^{order−1} dt^{n+1}/(n+1)! Lⁿ(q_c)`, `L(X) = F X + X Fᵀ`, which is the exact
/// series of `∫₀^dt e^{F s} q_c e^{Fᵀ s} ds` truncated at `dt^order`.
///
/// Allocation-free and several times cheaper than [`van_loan`] for small `N`; accurate when
/// `‖F‖ dt ≪ 1` or `F` is (nearly) nilpotent along its large entries (e.g. an INS error
/// model at rest: the first neglected terms are `O((‖F‖ dt)^{order+1}/(order+1)!)`).
/// Errors on non-finite input, `dt < 0` or `order == 0`; `Q_d` is symmetrised.
pub fn series_taylor<T: RealField + Copy, const N: usize>(
    f: &SMatrix<T, N, N>,
    q_c: &SMatrix<T, N, N>,
    dt: T,
    order: usize,
) -> Result<DiscreteModel<N, T>> {
    check_finite(f.as_slice(), "F")?;
    check_finite(q_c.as_slice(), "Q")?;
    if !(dt >= T::zero() && check_finite(&[dt], "dt").is_ok()) {
        return Err(FilterError::InvalidArgument("dt must be finite and ≥ 0"));
    }
    if order == 0 {
        return Err(FilterError::InvalidArgument("series order must be ≥ 1"));
    }
    let fd = f * dt;
    let eye = SMatrix::<T, N, N>::identity();
    let mut phi = eye;
    for k in (1..=order).rev() {
        phi = eye + fd * phi * (T::one() / from_f64::<T>(k as f64));
    }
    let mut m = *q_c;
    let mut qd = m * dt;
    let mut coef = dt;
    for n in 1..order {
        let fm = f * m;
        m = fm + fm.transpose();
        coef *= dt / from_f64::<T>(n as f64 + 1.0);
        qd += m * coef;
    }
    Ok(DiscreteModel {
        phi,
        qd: symmetrize(&qd),
    })
}

/// Discretises with the chosen method (dispatches to [`van_loan`] or [`series`]).
pub fn discretize<T: RealField + Copy, const N: usize, const W: usize>(
    f: &SMatrix<T, N, N>,
    g: &SMatrix<T, N, W>,
    q: &SMatrix<T, W, W>,
    dt: T,
    method: Discretization,
) -> Result<DiscreteModel<N, T>> {
    match method {
        Discretization::VanLoan => van_loan(f, g, q, dt),
        Discretization::FirstOrder => series(f, g, q, dt, 1),
        Discretization::SecondOrder => series(f, g, q, dt, 2),
        Discretization::SecondOrderPsd => series_psd(f, g, q, dt),
    }
}
