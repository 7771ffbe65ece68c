//! Error-state measurement models ([`taraz_filter::ErrorMeasurement`]) on the nominal states
//! of [`crate::nominal`]: zero velocity, a position fix and a reference attitude.
//!
//! Each returns the residual `z ⊖ ẑ(nominal)` in the error convention (estimated − true),
//! so that `residual ≈ H δx + v`, together with `H` and `R`:
//!
//! | model | nominal | residual | `H` |
//! |---|---|---|---|
//! | [`ZeroVelocity`] | [`SinsNominal`] (15) | `v̂_n` (m/s) | `[0 I 0 0 0]` |
//! | [`ZeroVelocity`] | [`AttitudeNominal`] (6) | `v̂_n` | `[I 0]` |
//! | [`PositionFix`] | [`SinsNominal`] (15) | `[l̂ − l, L̂ − L, ĥ − h]` (rad, rad, m) | `[I 0 0 0 0]` |
//! | [`ReferenceAttitude`] | [`SinsNominal`] / [`AttitudeNominal`] | `attitude_error(Ĉ, C_ref)` (rad) | `I` at ε |
//!
//! On an [`AugmentedNominal`] (`K` extra states kept in the filter) zero velocity and the
//! position fix pad `H` with zeros. [`ReferenceAttitude`] on
//! `AugmentedNominal<SinsNominal, 15, 3, 18>` and `AugmentedNominal<AttitudeNominal, 6, 3, 9>`
//! reads the three extra states as the **reference-attitude error ν** (`C_ref =
//! exp(−[ν×]) C`, i.e. ν in the same convention as ε), so its residual is `ε − ν` to
//! first order and `H` has `+I` at ε and `−I` at ν
//! ([`ReferenceAttitude::jacobian_with_reference_error`]). For other augmentations build
//! `H` with that helper and call [`taraz_filter::ErrorState::update`] directly.

use nalgebra::{Matrix3, SMatrix, SVector, Vector3};
use taraz_earth::{Earth, Geodetic};
use taraz_filter::{AugmentedNominal, ErrorMeasurement};

use crate::attitude::{attitude_error, Attitude, AttitudeError};
use crate::nominal::{AttitudeNominal, SinsNominal};

/// `H` (3×N) with `I` at columns `at..at + 3`.
fn identity_at<const N: usize>(at: usize) -> SMatrix<f64, 3, N> {
    let mut h = SMatrix::<f64, 3, N>::zeros();
    h.fixed_view_mut::<3, 3>(0, at)
        .copy_from(&Matrix3::identity());
    h
}

/// `h` (3×N) padded with `NK − N` zero columns.
fn pad<const N: usize, const NK: usize>(h: &SMatrix<f64, 3, N>) -> SMatrix<f64, 3, NK> {
    let mut out = SMatrix::<f64, 3, NK>::zeros();
    out.fixed_view_mut::<3, N>(0, 0).copy_from(h);
    out
}

/// `σ² I` (3×3).
fn isotropic(sigma: f64) -> Matrix3<f64> {
    Matrix3::identity() * (sigma * sigma)
}

/// Wrap an angle difference to (−π, π].
fn wrap_pi(a: f64) -> f64 {
    let w = a.rem_euclid(std::f64::consts::TAU);
    if w > std::f64::consts::PI {
        w - std::f64::consts::TAU
    } else {
        w
    }
}

/// Zero-velocity update: the vehicle is at rest, so the measured NED velocity is 0 with
/// white noise of standard deviation `sigma_m_s` (m/s) per axis; residual `v̂_n − 0 = δV`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ZeroVelocity {
    /// Standard deviation of the zero-velocity pseudo-measurement per axis, m/s.
    pub sigma_m_s: f64,
}

impl ErrorMeasurement<SinsNominal, 15, 3> for ZeroVelocity {
    fn residual(&self, nominal: &SinsNominal) -> SVector<f64, 3> {
        nominal.nav.v_n
    }
    /// `[0 I 0 0 0]`.
    fn jacobian(&self, _nominal: &SinsNominal) -> SMatrix<f64, 3, 15> {
        identity_at(3)
    }
    fn noise(&self, _nominal: &SinsNominal) -> Matrix3<f64> {
        isotropic(self.sigma_m_s)
    }
}

impl ErrorMeasurement<AttitudeNominal, 6, 3> for ZeroVelocity {
    fn residual(&self, nominal: &AttitudeNominal) -> SVector<f64, 3> {
        nominal.v_n
    }
    /// `[I 0]`.
    fn jacobian(&self, _nominal: &AttitudeNominal) -> SMatrix<f64, 3, 6> {
        identity_at(0)
    }
    fn noise(&self, _nominal: &AttitudeNominal) -> Matrix3<f64> {
        isotropic(self.sigma_m_s)
    }
}

impl<T, const N: usize, const K: usize, const NK: usize>
    ErrorMeasurement<AugmentedNominal<T, N, K, NK>, NK, 3> for ZeroVelocity
where
    ZeroVelocity: ErrorMeasurement<T, N, 3>,
{
    fn residual(&self, nominal: &AugmentedNominal<T, N, K, NK>) -> SVector<f64, 3> {
        ErrorMeasurement::<T, N, 3>::residual(self, &nominal.inner)
    }
    /// The inner `H` padded with zeros for the extra states.
    fn jacobian(&self, nominal: &AugmentedNominal<T, N, K, NK>) -> SMatrix<f64, 3, NK> {
        pad(&ErrorMeasurement::<T, N, 3>::jacobian(self, &nominal.inner))
    }
    fn noise(&self, _nominal: &AugmentedNominal<T, N, K, NK>) -> Matrix3<f64> {
        isotropic(self.sigma_m_s)
    }
}

/// Position fix `pos` (e.g. a surveyed point) with standard deviations `sigma` in state
/// units `[σ_l, σ_L, σ_h]` (rad, rad, m); residual `[l̂ − l, L̂ − L, ĥ − h]` (longitude
/// difference wrapped to (−π, π]) `= δr`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PositionFix {
    /// The measured position.
    pub pos: Geodetic,
    /// Standard deviations `[σ_l, σ_L, σ_h]` in rad, rad, m.
    pub sigma: Vector3<f64>,
}

impl PositionFix {
    /// Fix with standard deviations in metres `sigma_m = [σ_east, σ_north, σ_up]` (the
    /// directions of `l`, `L`, `h`), converted to state units with the radii at the fix:
    /// `σ_l = σ_east / ((N + h) cos L)`, `σ_L = σ_north / (M + h)`, `σ_h = σ_up`.
    /// At a pole `σ_l` is infinite (longitude is unobservable there).
    pub fn from_metres(pos: Geodetic, sigma_m: Vector3<f64>, earth: &Earth) -> Self {
        let (m, n) = earth.radii(pos.lat);
        let h = pos.height;
        Self {
            pos,
            sigma: Vector3::new(
                sigma_m[0] / ((n + h) * pos.lat.cos()),
                sigma_m[1] / (m + h),
                sigma_m[2],
            ),
        }
    }
}

impl ErrorMeasurement<SinsNominal, 15, 3> for PositionFix {
    fn residual(&self, nominal: &SinsNominal) -> SVector<f64, 3> {
        let p = &nominal.nav.pos;
        Vector3::new(
            wrap_pi(p.lon - self.pos.lon),
            p.lat - self.pos.lat,
            p.height - self.pos.height,
        )
    }
    /// `[I 0 0 0 0]`.
    fn jacobian(&self, _nominal: &SinsNominal) -> SMatrix<f64, 3, 15> {
        identity_at(0)
    }
    /// `diag(σ_l², σ_L², σ_h²)`.
    fn noise(&self, _nominal: &SinsNominal) -> Matrix3<f64> {
        Matrix3::from_diagonal(&self.sigma.component_mul(&self.sigma))
    }
}

impl<T, const N: usize, const K: usize, const NK: usize>
    ErrorMeasurement<AugmentedNominal<T, N, K, NK>, NK, 3> for PositionFix
where
    PositionFix: ErrorMeasurement<T, N, 3>,
{
    fn residual(&self, nominal: &AugmentedNominal<T, N, K, NK>) -> SVector<f64, 3> {
        ErrorMeasurement::<T, N, 3>::residual(self, &nominal.inner)
    }
    /// The inner `H` padded with zeros for the extra states.
    fn jacobian(&self, nominal: &AugmentedNominal<T, N, K, NK>) -> SMatrix<f64, 3, NK> {
        pad(&ErrorMeasurement::<T, N, 3>::jacobian(self, &nominal.inner))
    }
    fn noise(&self, nominal: &AugmentedNominal<T, N, K, NK>) -> Matrix3<f64> {
        ErrorMeasurement::<T, N, 3>::noise(self, &nominal.inner)
    }
}

/// Reference attitude `c_b_n` (C_b^n, e.g. from an optical transfer) with standard
/// deviation `sigma_rad` per axis; residual `z = attitude_error(Ĉ, C_ref)` (rad, NED).
///
/// For a nominal with error ε (`Ĉ = exp(−[ε×]) C`) and a reference with error ν
/// (`C_ref = exp(−[ν×]) C`), `z = −log(exp(−[ε×]) exp([ν×])) = ε − ν + O(|ε||ν|)`; `H` is the
/// first-order `I` at ε (and `−I` at ν when ν is a state). The exact derivative differs from
/// `I` by `½[z×] + O(|z|²)`, i.e. relatively by ≈ `|z|/2` (5e-4 for a 1 mrad residual).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReferenceAttitude {
    /// The reference attitude C_b^n.
    pub c_b_n: Attitude,
    /// Standard deviation per axis, rad.
    pub sigma_rad: f64,
}

impl ReferenceAttitude {
    /// Reference from an attitude.
    pub fn new(c_b_n: Attitude, sigma_rad: f64) -> Self {
        Self { c_b_n, sigma_rad }
    }

    /// Reference from a DCM C_b^n; errors unless it is a proper rotation
    /// ([`Attitude::from_c_b_n`]).
    pub fn from_matrix(c_b_n: &Matrix3<f64>, sigma_rad: f64) -> Result<Self, AttitudeError> {
        Ok(Self::new(Attitude::from_c_b_n(c_b_n)?, sigma_rad))
    }

    /// `z = attitude_error(Ĉ, C_ref)` for a nominal attitude `Ĉ`.
    pub fn residual_of(&self, estimate: &Attitude) -> Vector3<f64> {
        attitude_error(estimate, &self.c_b_n)
    }

    /// `H` (3×N) with `+I` at the attitude error columns `eps_index..eps_index + 3`.
    ///
    /// # Panics
    /// If `eps_index + 3 > N` (a programming error: the indices are fixed by the model).
    pub fn jacobian_at<const N: usize>(eps_index: usize) -> SMatrix<f64, 3, N> {
        identity_at(eps_index)
    }

    /// `H` (3×N) with `+I` at ε (`eps_index..+3`) and `−I` at the reference error ν
    /// (`nu_index..+3`): the Jacobian of `z ≈ ε − ν` on a state augmented with ν.
    ///
    /// # Panics
    /// If either block does not fit in `N` columns, or they overlap.
    pub fn jacobian_with_reference_error<const N: usize>(
        eps_index: usize,
        nu_index: usize,
    ) -> SMatrix<f64, 3, N> {
        assert!(
            eps_index + 3 <= nu_index || nu_index + 3 <= eps_index,
            "ε and ν blocks overlap"
        );
        identity_at::<N>(eps_index) - identity_at::<N>(nu_index)
    }

    fn r(&self) -> Matrix3<f64> {
        isotropic(self.sigma_rad)
    }
}

impl ErrorMeasurement<SinsNominal, 15, 3> for ReferenceAttitude {
    fn residual(&self, nominal: &SinsNominal) -> SVector<f64, 3> {
        self.residual_of(&nominal.nav.attitude)
    }
    /// `I` at ε (columns 6..9).
    fn jacobian(&self, _nominal: &SinsNominal) -> SMatrix<f64, 3, 15> {
        Self::jacobian_at(6)
    }
    fn noise(&self, _nominal: &SinsNominal) -> Matrix3<f64> {
        self.r()
    }
}

impl ErrorMeasurement<AttitudeNominal, 6, 3> for ReferenceAttitude {
    fn residual(&self, nominal: &AttitudeNominal) -> SVector<f64, 3> {
        self.residual_of(&nominal.attitude)
    }
    /// `I` at ε (columns 3..6).
    fn jacobian(&self, _nominal: &AttitudeNominal) -> SMatrix<f64, 3, 6> {
        Self::jacobian_at(3)
    }
    fn noise(&self, _nominal: &AttitudeNominal) -> Matrix3<f64> {
        self.r()
    }
}

impl ErrorMeasurement<AugmentedNominal<SinsNominal, 15, 3, 18>, 18, 3> for ReferenceAttitude {
    fn residual(&self, nominal: &AugmentedNominal<SinsNominal, 15, 3, 18>) -> SVector<f64, 3> {
        self.residual_of(&nominal.inner.nav.attitude)
    }
    /// `+I` at ε (columns 6..9), `−I` at the reference error ν (columns 15..18).
    fn jacobian(&self, _nominal: &AugmentedNominal<SinsNominal, 15, 3, 18>) -> SMatrix<f64, 3, 18> {
        Self::jacobian_with_reference_error(6, 15)
    }
    fn noise(&self, _nominal: &AugmentedNominal<SinsNominal, 15, 3, 18>) -> Matrix3<f64> {
        self.r()
    }
}

impl ErrorMeasurement<AugmentedNominal<AttitudeNominal, 6, 3, 9>, 9, 3> for ReferenceAttitude {
    fn residual(&self, nominal: &AugmentedNominal<AttitudeNominal, 6, 3, 9>) -> SVector<f64, 3> {
        self.residual_of(&nominal.inner.attitude)
    }
    /// `+I` at ε (columns 3..6), `−I` at the reference error ν (columns 6..9).
    fn jacobian(
        &self,
        _nominal: &AugmentedNominal<AttitudeNominal, 6, 3, 9>,
    ) -> SMatrix<f64, 3, 9> {
        Self::jacobian_with_reference_error(3, 6)
    }
    fn noise(&self, _nominal: &AugmentedNominal<AttitudeNominal, 6, 3, 9>) -> Matrix3<f64> {
        self.r()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::attitude::apply_attitude_error;
    use crate::nav::NavState;
    use taraz_filter::Inject;

    type Aug18 = AugmentedNominal<SinsNominal, 15, 3, 18>;
    type Aug9 = AugmentedNominal<AttitudeNominal, 6, 3, 9>;

    /// Truth and a nominal carrying a small known error (attitude 1e-4 rad, so the
    /// first-order attitude `H` is off by ≈ |z|/2 = 5e-5 from the exact derivative).
    fn nominal15() -> SinsNominal {
        let truth = NavState {
            pos: Geodetic::from_degrees(35.7, 179.99999, 1200.0),
            v_n: Vector3::zeros(),
            attitude: Attitude::from_euler(0.1, -0.2, 2.5),
        };
        SinsNominal {
            nav: NavState {
                pos: Geodetic {
                    lat: truth.pos.lat + 1e-7,
                    lon: truth.pos.lon - 2e-7,
                    height: truth.pos.height + 3.0,
                },
                v_n: Vector3::new(0.02, -0.01, 0.005),
                attitude: apply_attitude_error(&truth.attitude, &Vector3::new(3e-5, -5e-5, 8e-5)),
            },
            accel_bias: Vector3::new(1e-3, 0.0, -1e-3),
            gyro_bias: Vector3::new(1e-6, 0.0, 0.0),
        }
    }

    fn reference() -> ReferenceAttitude {
        ReferenceAttitude::new(Attitude::from_euler(0.1, -0.2, 2.5), 1e-4)
    }

    fn fix() -> PositionFix {
        PositionFix {
            pos: Geodetic::from_degrees(35.7, 179.99999, 1200.0),
            sigma: Vector3::new(1e-7, 1e-7, 1.0),
        }
    }

    /// Central differences of the residual under injected errors: the nominal with extra
    /// error `+s e_j` is `inject(−s e_j)`, so `H[:, j] ≈ (r(inject(−s e_j)) − r(inject(+s e_j))) / 2s`.
    fn fd<T, Z, const N: usize, const M: usize>(
        z: &Z,
        n: &T,
        step: &SVector<f64, N>,
    ) -> SMatrix<f64, M, N>
    where
        T: Inject<N> + Clone,
        Z: ErrorMeasurement<T, N, M>,
    {
        let mut h = SMatrix::<f64, M, N>::zeros();
        for j in 0..N {
            let mut d = SVector::<f64, N>::zeros();
            d[j] = step[j];
            let (mut plus, mut minus) = (n.clone(), n.clone());
            plus.inject(&(-d));
            minus.inject(&d);
            h.set_column(
                j,
                &((z.residual(&plus) - z.residual(&minus)) / (2.0 * step[j])),
            );
        }
        h
    }

    /// Steps: 1e-7 rad of lon/lat, 1 m, 1e-3 m/s, 1e-6 rad, 1e-4 (bias units).
    fn steps15() -> SVector<f64, 15> {
        SVector::<f64, 15>::from_fn(|i, _| match i {
            0 | 1 => 1e-7,
            2 => 1.0,
            3..=5 => 1e-3,
            6..=8 => 1e-6,
            _ => 1e-4,
        })
    }

    /// Tolerances: position and velocity residuals are linear in the injected error, so
    /// the differences are exact up to rounding of the residual (≈ 4e-16 rad of a 3 rad
    /// longitude / 1e-7 step ≈ 4e-9; heights 1e-13 / 1 m); the attitude residual is
    /// nonlinear with `|∂z/∂ε − I| ≈ |z|/2 ≤ 6e-5` at |z| ≈ 1e-4 (rounding 1e-16/1e-6).
    const TOL_LINEAR: f64 = 1e-8;
    const TOL_ATT: f64 = 1e-4;

    #[test]
    fn zero_velocity_h_matches_finite_differences() {
        let n = nominal15();
        let z = ZeroVelocity { sigma_m_s: 0.01 };
        let h = ErrorMeasurement::<SinsNominal, 15, 3>::jacobian(&z, &n);
        assert!((h - fd(&z, &n, &steps15())).abs().max() < TOL_LINEAR);
        assert_eq!(
            ErrorMeasurement::<SinsNominal, 15, 3>::residual(&z, &n),
            n.nav.v_n
        );
        assert_eq!(
            ErrorMeasurement::<SinsNominal, 15, 3>::noise(&z, &n),
            Matrix3::identity() * 1e-4
        );

        let a = AttitudeNominal {
            v_n: n.nav.v_n,
            attitude: n.nav.attitude,
        };
        let s6 = SVector::<f64, 6>::from_fn(|i, _| if i < 3 { 1e-3 } else { 1e-6 });
        let h6 = ErrorMeasurement::<AttitudeNominal, 6, 3>::jacobian(&z, &a);
        assert!((h6 - fd(&z, &a, &s6)).abs().max() < TOL_LINEAR);

        // Augmented: padded with zeros; the extra (retained) states do not move the nominal.
        let aug = Aug18::new(n);
        let s18 = SVector::<f64, 18>::from_fn(|i, _| if i < 15 { steps15()[i] } else { 1e-4 });
        let h18 = ErrorMeasurement::<Aug18, 18, 3>::jacobian(&z, &aug);
        assert!((h18 - fd(&z, &aug, &s18)).abs().max() < TOL_LINEAR);
        assert_eq!(h18.fixed_view::<3, 15>(0, 0), h);
        let aug9 = Aug9::new(a);
        let s9 = SVector::<f64, 9>::from_fn(|i, _| if i < 3 { 1e-3 } else { 1e-6 });
        let h9 = ErrorMeasurement::<Aug9, 9, 3>::jacobian(&z, &aug9);
        assert!((h9 - fd(&z, &aug9, &s9)).abs().max() < TOL_LINEAR);
    }

    #[test]
    fn position_fix_h_matches_finite_differences() {
        let n = nominal15();
        let z = fix();
        let h = ErrorMeasurement::<SinsNominal, 15, 3>::jacobian(&z, &n);
        assert!((h - fd(&z, &n, &steps15())).abs().max() < TOL_LINEAR);
        // residual = δr, with the longitude wrapped across the antimeridian
        let r = ErrorMeasurement::<SinsNominal, 15, 3>::residual(&z, &n);
        assert!((r - Vector3::new(-2e-7, 1e-7, 3.0)).norm() < 1e-12);
        let mut across = n;
        across.nav.pos.lon = z.pos.lon + 3e-7 - std::f64::consts::TAU;
        let r = ErrorMeasurement::<SinsNominal, 15, 3>::residual(&z, &across);
        assert!((r[0] - 3e-7).abs() < 1e-14);

        let aug = Aug18::new(n);
        let s18 = SVector::<f64, 18>::from_fn(|i, _| if i < 15 { steps15()[i] } else { 1e-4 });
        let h18 = ErrorMeasurement::<Aug18, 18, 3>::jacobian(&z, &aug);
        assert!((h18 - fd(&z, &aug, &s18)).abs().max() < TOL_LINEAR);
    }

    #[test]
    fn position_fix_from_metres_uses_the_radii() {
        let earth = Earth::default();
        let pos = Geodetic::from_degrees(60.0, 10.0, 100.0);
        let f = PositionFix::from_metres(pos, Vector3::new(2.0, 3.0, 4.0), &earth);
        let (m, n) = earth.radii(pos.lat);
        // 2 m east at 60° is 2 m / ((N + h) cos 60°): twice the angle of 2 m at the equator.
        assert!((f.sigma[0] * (n + 100.0) * 0.5 - 2.0).abs() < 1e-12);
        assert!((f.sigma[1] * (m + 100.0) - 3.0).abs() < 1e-12);
        assert_eq!(f.sigma[2], 4.0);
    }

    #[test]
    fn reference_attitude_h_matches_finite_differences() {
        let n = nominal15();
        let z = reference();
        // residual = ε of the nominal (reference exact)
        let r = ErrorMeasurement::<SinsNominal, 15, 3>::residual(&z, &n);
        assert!((r - Vector3::new(3e-5, -5e-5, 8e-5)).norm() < 1e-15);
        let h = ErrorMeasurement::<SinsNominal, 15, 3>::jacobian(&z, &n);
        assert!((h - fd(&z, &n, &steps15())).abs().max() < TOL_ATT);

        let a = AttitudeNominal {
            v_n: n.nav.v_n,
            attitude: n.nav.attitude,
        };
        let s6 = SVector::<f64, 6>::from_fn(|i, _| if i < 3 { 1e-3 } else { 1e-6 });
        let h6 = ErrorMeasurement::<AttitudeNominal, 6, 3>::jacobian(&z, &a);
        assert!((h6 - fd(&z, &a, &s6)).abs().max() < TOL_ATT);

        // Augmented with the reference error ν: the ε columns by injection; the ν columns by
        // perturbing the reference itself, C_ref = exp(−[ν×]) C (ν is not injected).
        let nu_cols = |att: &Attitude| {
            let mut hn = Matrix3::zeros();
            for j in 0..3 {
                let mut e = Vector3::zeros();
                e[j] = 1e-6;
                let zp = ReferenceAttitude::new(apply_attitude_error(&z.c_b_n, &e), 1e-4);
                let zm = ReferenceAttitude::new(apply_attitude_error(&z.c_b_n, &(-e)), 1e-4);
                hn.set_column(j, &((zp.residual_of(att) - zm.residual_of(att)) / 2e-6));
            }
            hn
        };
        let aug = Aug18::new(n);
        let h18 = ErrorMeasurement::<Aug18, 18, 3>::jacobian(&z, &aug);
        let s18 = SVector::<f64, 18>::from_fn(|i, _| if i < 15 { steps15()[i] } else { 1e-4 });
        let fd18 = fd(&z, &aug, &s18);
        assert!(
            (h18.fixed_view::<3, 15>(0, 0) - fd18.fixed_view::<3, 15>(0, 0))
                .abs()
                .max()
                < TOL_ATT
        );
        assert!(
            (h18.fixed_view::<3, 3>(0, 15) - nu_cols(&n.nav.attitude))
                .abs()
                .max()
                < TOL_ATT
        );
        assert_eq!(h18.fixed_view::<3, 3>(0, 15), -Matrix3::identity());

        let aug9 = Aug9::new(a);
        let h9 = ErrorMeasurement::<Aug9, 9, 3>::jacobian(&z, &aug9);
        let s9 = SVector::<f64, 9>::from_fn(|i, _| if i < 3 { 1e-3 } else { 1e-6 });
        let fd9 = fd(&z, &aug9, &s9);
        assert!(
            (h9.fixed_view::<3, 6>(0, 0) - fd9.fixed_view::<3, 6>(0, 0))
                .abs()
                .max()
                < TOL_ATT
        );
        assert!(
            (h9.fixed_view::<3, 3>(0, 6) - nu_cols(&a.attitude))
                .abs()
                .max()
                < TOL_ATT
        );
    }

    #[test]
    fn reference_from_matrix_rejects_non_rotations() {
        assert!(ReferenceAttitude::from_matrix(&(Matrix3::identity() * 2.0), 1e-3).is_err());
        let ok = ReferenceAttitude::from_matrix(&reference().c_b_n.c_b_n(), 1e-3);
        assert!(ok.is_ok_and(|r| r.c_b_n.angle_to(&reference().c_b_n) < 1e-15));
    }

    #[test]
    #[should_panic(expected = "overlap")]
    fn overlapping_blocks_panic() {
        let _ = ReferenceAttitude::jacobian_with_reference_error::<9>(3, 4);
    }
}
