//! Matrix-level adapters over the shared rotation primitives of `taraz_sins` (no rotation
//! math of its own). A matrix that is not a rotation is a typed error
//! ([`AlignError::Attitude`]), never silently replaced.
//!
//! Conventions (project-wide): C_b^n maps body (FRD) to navigation (NED); Euler ZYX
//! C_b^n = Rz(ψ) Ry(θ) Rx(φ); attitude error ε with Ĉ = exp(−[ε×]) C, ε = −log(Ĉ Cᵀ).

use nalgebra::{Matrix3, Vector3};
use taraz_sins::Attitude;

use crate::error::AlignError;

pub(crate) use taraz_sins::skew;

/// The attitude of a rotation matrix C_b^n (shared tolerance of `taraz_sins`).
pub(crate) fn attitude_of(c_b_n: &Matrix3<f64>) -> Result<Attitude, AlignError> {
    Ok(Attitude::from_c_b_n(c_b_n)?)
}

/// Euler ZYX angles (roll, pitch, yaw) of C_b^n, rad.
pub(crate) fn euler_from_dcm(c: &Matrix3<f64>) -> Result<Vector3<f64>, AlignError> {
    Ok(attitude_of(c)?.euler().to_vector())
}

/// Nearest rotation matrix (Frobenius norm); `None` for non-finite or rank-deficient input.
pub(crate) fn nearest_rotation(m: &Matrix3<f64>) -> Option<Matrix3<f64>> {
    Attitude::from_c_b_n_nearest(m).ok().map(|a| a.c_b_n())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_matrices_are_typed_errors() {
        let c = Attitude::from_euler(0.1, -0.2, 0.5).c_b_n();
        assert!((euler_from_dcm(&c).unwrap() - Vector3::new(0.1, -0.2, 0.5)).norm() < 1e-14);
        // a scaled rotation, a reflection and NaN are refused, not mapped to the identity
        for bad in [c * 1.01, -c, Matrix3::repeat(f64::NAN)] {
            assert!(matches!(euler_from_dcm(&bad), Err(AlignError::Attitude(_))));
        }
        let near = nearest_rotation(&(c * 1.01)).unwrap();
        assert!((near - c).amax() < 1e-12);
    }
}
