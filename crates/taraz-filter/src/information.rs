//! Information form `Y = P⁻¹`, `y = P⁻¹ x̂`: measurement updates are additive and a
//! diffuse prior is `Y = 0` (no information), which the covariance forms cannot
//! represent. Generic over the real scalar `T` (`f64` default).

use nalgebra::{Cholesky, RealField, SMatrix, SVector};

use crate::error::{FilterError, Result};
use crate::gaussian::Gaussian;
use crate::linalg::{check_finite_t, dynamic, fixed, report, sym_t, to_f64};
use crate::update::{Gate, UpdateReport};

/// Information state `(y, Y)` with `Y = P⁻¹` symmetric positive semi-definite
/// (1/state units²) and `y = Y x̂` (1/state units).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Information<const N: usize, T: RealField + Copy = f64> {
    /// Information vector `y = Y x̂`.
    pub vector: SVector<T, N>,
    /// Information matrix `Y = P⁻¹`.
    pub matrix: SMatrix<T, N, N>,
}

impl<const N: usize, T: RealField + Copy> Information<N, T> {
    /// No information at all (diffuse prior, `P = ∞`).
    pub fn diffuse() -> Self {
        Self {
            vector: SVector::zeros(),
            matrix: SMatrix::zeros(),
        }
    }

    /// From mean and (positive definite) covariance: `Y = P⁻¹`, `y = Y x̂` (Cholesky).
    pub fn from_moments(mean: &SVector<T, N>, cov: &SMatrix<T, N, N>) -> Result<Self> {
        check_finite_t(mean.as_slice(), "mean")?;
        check_finite_t(cov.as_slice(), "covariance")?;
        let ch = Cholesky::new(*cov).ok_or(FilterError::Singular("covariance"))?;
        let y = sym_t(&ch.inverse());
        Ok(Self {
            vector: y * mean,
            matrix: y,
        })
    }

    /// Back to moments `(x̂, P) = (Y⁻¹ y, Y⁻¹)`; an error (`Singular`) while some
    /// direction is still unobserved (`Y` not positive definite).
    pub fn to_moments(&self) -> Result<(SVector<T, N>, SMatrix<T, N, N>)> {
        let ch = Cholesky::new(self.matrix).ok_or(FilterError::Singular("information matrix"))?;
        let p = sym_t(&ch.inverse());
        let x = ch.solve(&self.vector);
        check_finite_t(x.as_slice(), "mean")?;
        Ok((x, p))
    }

    /// Time update for `x⁺ = Φ x + B u + w`, `Cov(w) = Q_d` (any PSD, may be singular),
    /// `Φ` invertible: with `M = Φ⁻ᵀ Y Φ⁻¹`, `Y⁻ = (I + M Q_d)⁻¹ M` and
    /// `y⁻ = (I + M Q_d)⁻¹ (Φ⁻ᵀ y + M B u)` — the identity `(M⁻¹ + Q)⁻¹ = (I + M Q)⁻¹ M`
    /// holds without inverting `M`, so diffuse directions stay diffuse.
    pub fn predict(
        &self,
        phi: &SMatrix<T, N, N>,
        qd: &SMatrix<T, N, N>,
        bu: Option<&SVector<T, N>>,
    ) -> Result<Self> {
        check_finite_t(phi.as_slice(), "Φ")?;
        check_finite_t(qd.as_slice(), "Q_d")?;
        let phi_inv: SMatrix<T, N, N> = fixed(
            &dynamic(phi)
                .lu()
                .try_inverse()
                .ok_or(FilterError::Singular("Φ"))?,
            0,
            0,
        );
        let m = sym_t(&(phi_inv.transpose() * self.matrix * phi_inv));
        let mut rhs = phi_inv.transpose() * self.vector;
        if let Some(bu) = bu {
            check_finite_t(bu.as_slice(), "B·u")?;
            rhs += m * bu;
        }
        let a = SMatrix::<T, N, N>::identity() + m * qd;
        let a_lu = dynamic(&a).lu();
        let y_mat: SMatrix<T, N, N> = fixed(
            &a_lu
                .solve(&dynamic(&m))
                .ok_or(FilterError::Singular("I + M Q_d"))?,
            0,
            0,
        );
        let y_vec: SVector<T, N> = fixed(
            &a_lu
                .solve(&dynamic(&rhs))
                .ok_or(FilterError::Singular("I + M Q_d"))?,
            0,
            0,
        );
        let matrix = sym_t(&y_mat);
        check_finite_t(matrix.as_slice(), "predicted information")?;
        check_finite_t(y_vec.as_slice(), "predicted information vector")?;
        Ok(Self {
            vector: y_vec,
            matrix,
        })
    }

    /// Measurement update `z = H x + v`, `Cov(v) = R` (positive definite):
    /// `Y⁺ = Y + Hᵀ R⁻¹ H`, `y⁺ = y + Hᵀ R⁻¹ z`. Works from a diffuse prior.
    ///
    /// The report (innovation `z − H x̂`, `S`, NIS) needs the prior moments, so it is
    /// `None` while the prior `Y` is singular (and a gate is then not applied; gate
    /// only once the state is observed). With a report, a gated-out measurement returns
    /// the prior unchanged.
    pub fn update<const M: usize>(
        &self,
        z: &SVector<T, M>,
        h: &SMatrix<T, M, N>,
        r: &SMatrix<T, M, M>,
        gate: Option<Gate>,
    ) -> Result<(Self, Option<UpdateReport<M>>)> {
        check_finite_t(z.as_slice(), "measurement")?;
        check_finite_t(h.as_slice(), "H")?;
        check_finite_t(r.as_slice(), "R")?;
        let rch = Cholesky::new(*r).ok_or(FilterError::InnovationNotPositiveDefinite)?;
        let rep = match self.to_moments() {
            Ok((x, p)) => {
                let nu = z - h * x;
                let s = sym_t(&(h * p * h.transpose() + r));
                let sch = Cholesky::new(s).ok_or(FilterError::InnovationNotPositiveDefinite)?;
                let nis = nu.dot(&sch.solve(&nu));
                let (rep, applied) = report(&nu, &s, nis, gate)?;
                if !applied {
                    return Ok((*self, Some(rep)));
                }
                Some(rep)
            }
            Err(_) => None,
        };
        let ri_h = rch.solve(h);
        let matrix = sym_t(&(self.matrix + h.transpose() * ri_h));
        let vector = self.vector + h.transpose() * rch.solve(z);
        check_finite_t(matrix.as_slice(), "posterior information")?;
        check_finite_t(vector.as_slice(), "posterior information vector")?;
        Ok((Self { vector, matrix }, rep))
    }

    /// The same state in `f64`.
    pub fn to_f64(&self) -> Information<N, f64> {
        Information {
            vector: self.vector.map(to_f64),
            matrix: self.matrix.map(to_f64),
        }
    }
}

impl<const N: usize> Information<N, f64> {
    /// From a covariance-form [`Gaussian`] (`P` positive definite).
    pub fn from_gaussian(g: &Gaussian<N>) -> Result<Self> {
        Self::from_moments(&g.mean, &g.cov)
    }

    /// To the covariance form; `Singular` while some direction is unobserved.
    pub fn to_gaussian(&self) -> Result<Gaussian<N>> {
        let (mean, cov) = self.to_moments()?;
        Ok(Gaussian { mean, cov })
    }
}
