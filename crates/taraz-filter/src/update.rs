//! Low-level linear(ised) predict and update steps on explicit matrices.
//!
//! Everything else in the crate (the trait-based [`Kf`](crate::Kf), [`Ekf`](crate::Ekf)
//! and [`ErrorState`](crate::ErrorState)) is built on these functions. They are pure:
//! the input state is borrowed and a new one returned, so an `Err` leaves the caller's
//! state untouched.

use nalgebra::{Cholesky, SMatrix, SVector};

use crate::chi2::chi2_quantile;
use crate::error::{check_finite, FilterError, Result};
use crate::gaussian::{symmetrize, Gaussian};

/// How the posterior covariance is formed from the gain `K`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum CovarianceUpdate {
    /// Joseph form `P⁺ = (I − KH) P (I − KH)ᵀ + K R Kᵀ` (default). Valid for any gain
    /// and a sum of positive semi-definite terms, so rounding cannot make it indefinite.
    #[default]
    Joseph,
    /// Short ("optimal gain") form `P⁺ = (I − KH) P`. Cheaper, but only correct for the
    /// optimal gain and not symmetry- or definiteness-preserving under rounding.
    Short,
}

/// χ² innovation gate: a measurement whose NIS exceeds the threshold is rejected.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Gate {
    /// Threshold is the χ² quantile of this probability with `M` degrees of freedom
    /// (e.g. `0.997`), computed at each update.
    Probability(f64),
    /// Fixed NIS threshold (dimensionless); precompute it with
    /// [`chi2_quantile`](crate::chi2_quantile) to save the quantile evaluation.
    Threshold(f64),
}

impl Gate {
    /// NIS threshold for a measurement with `dof` components.
    pub fn threshold(&self, dof: usize) -> Result<f64> {
        match *self {
            Gate::Probability(p) => chi2_quantile(p, dof as f64),
            Gate::Threshold(t) if t > 0.0 && !t.is_nan() => Ok(t),
            Gate::Threshold(_) => Err(FilterError::InvalidArgument("gate threshold must be > 0")),
        }
    }
}

/// Options of a measurement update.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct UpdateOptions {
    /// Covariance update form (default Joseph).
    pub form: CovarianceUpdate,
    /// Process the components one at a time as scalar updates (requires diagonal `R`;
    /// avoids the `M×M` inverse). Gives the same posterior as the batch update up to
    /// rounding.
    pub sequential: bool,
    /// Optional χ² gate on the (batch) NIS; `None` accepts every measurement.
    pub gate: Option<Gate>,
}

impl UpdateOptions {
    /// Returns the options with the short covariance form selected.
    pub fn short_form(mut self) -> Self {
        self.form = CovarianceUpdate::Short;
        self
    }
    /// Returns the options with sequential scalar processing switched on.
    pub fn sequential(mut self) -> Self {
        self.sequential = true;
        self
    }
    /// Returns the options with the given χ² gate.
    pub fn with_gate(mut self, gate: Gate) -> Self {
        self.gate = Some(gate);
        self
    }
}

/// Whether an update was applied or rejected by the gate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum UpdateOutcome {
    /// The measurement was used.
    Applied,
    /// The gate rejected the measurement; the returned state equals the prior.
    Rejected {
        /// Normalised innovation squared of the rejected measurement.
        nis: f64,
        /// Gate threshold it exceeded.
        threshold: f64,
    },
}

/// Diagnostics returned with every update (from the prior, i.e. batch quantities even
/// for sequential processing).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UpdateReport<const M: usize> {
    /// Innovation `ν = z ⊖ ẑ` (measurement units).
    pub innovation: SVector<f64, M>,
    /// Innovation covariance `S = H P Hᵀ + R`.
    pub s: SMatrix<f64, M, M>,
    /// Normalised innovation squared `νᵀ S⁻¹ ν` (dimensionless, ~χ²(M)).
    pub nis: f64,
    /// Applied or rejected.
    pub outcome: UpdateOutcome,
}

impl<const M: usize> UpdateReport<M> {
    /// `true` when the measurement was applied.
    pub fn is_applied(&self) -> bool {
        self.outcome == UpdateOutcome::Applied
    }
}

/// Result of an update: the posterior (equal to the prior when gated out) and the report.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Updated<const N: usize, const M: usize> {
    /// Posterior state.
    pub state: Gaussian<N>,
    /// Innovation diagnostics.
    pub report: UpdateReport<M>,
}

/// Discrete prediction `x⁻ = Φ x + B u`, `P⁻ = Φ P Φᵀ + Q_d` (symmetrised).
///
/// `bu` is the already multiplied control term `B·u` (state units), `None` for none.
pub fn predict_discrete<const N: usize>(
    state: &Gaussian<N>,
    phi: &SMatrix<f64, N, N>,
    qd: &SMatrix<f64, N, N>,
    bu: Option<&SVector<f64, N>>,
) -> Result<Gaussian<N>> {
    check_finite(phi.as_slice(), "Φ")?;
    check_finite(qd.as_slice(), "Q_d")?;
    let mut mean = phi * state.mean;
    if let Some(bu) = bu {
        check_finite(bu.as_slice(), "B·u")?;
        mean += bu;
    }
    let cov = symmetrize(&(phi_p_phi_t(phi, &state.cov) + qd));
    check_finite(mean.as_slice(), "predicted mean")?;
    check_finite(cov.as_slice(), "predicted covariance")?;
    Ok(Gaussian { mean, cov })
}

/// Linear(ised) update with measurement `z`, prediction `z_pred = h(x̂)`, Jacobian `H`
/// and noise `R`; the innovation is the plain difference `z − z_pred`. For angles or
/// other manifolds compute the residual yourself and call [`update_with_innovation`].
pub fn update_linear<const N: usize, const M: usize>(
    prior: &Gaussian<N>,
    z: &SVector<f64, M>,
    z_pred: &SVector<f64, M>,
    h: &SMatrix<f64, M, N>,
    r: &SMatrix<f64, M, M>,
    options: &UpdateOptions,
) -> Result<Updated<N, M>> {
    update_with_innovation(prior, &(z - z_pred), h, r, options)
}

/// Update from an already formed innovation `ν = z ⊖ ẑ` (see [`update_linear`]).
///
/// Computes `S = H P Hᵀ + R`, its Cholesky factor, the NIS, applies the gate, then the
/// gain `K = P Hᵀ S⁻¹`, `x⁺ = x + K ν` and the covariance in the chosen form (batch or
/// sequential scalar updates).
pub fn update_with_innovation<const N: usize, const M: usize>(
    prior: &Gaussian<N>,
    innovation: &SVector<f64, M>,
    h: &SMatrix<f64, M, N>,
    r: &SMatrix<f64, M, M>,
    options: &UpdateOptions,
) -> Result<Updated<N, M>> {
    check_finite(innovation.as_slice(), "innovation")?;
    check_finite(h.as_slice(), "H")?;
    check_finite(r.as_slice(), "R")?;
    check_finite(prior.mean.as_slice(), "prior mean")?;
    check_finite(prior.cov.as_slice(), "prior covariance")?;
    let mut ph_t = SMatrix::<f64, N, M>::zeros();
    for i in 0..M {
        ph_t.set_column(i, &mul_sparse(&prior.cov, &h.row(i).transpose()));
    }
    let s = symmetrize(&(h * ph_t + r));
    if options.sequential && options.gate.is_none() {
        // no gate to decide before the update: the NIS is the sum of the scalar NIS
        // (νᵀ S⁻¹ ν factorises over the sequential updates), no M×M factorisation
        let (state, nis) = sequential_update(prior, innovation, h, r, options.form)?;
        if !nis.is_finite() {
            return Err(FilterError::NonFinite("NIS"));
        }
        return Ok(Updated {
            state,
            report: UpdateReport {
                innovation: *innovation,
                s,
                nis,
                outcome: UpdateOutcome::Applied,
            },
        });
    }
    let chol = Cholesky::new(s).ok_or(FilterError::InnovationNotPositiveDefinite)?;
    let nis = innovation.dot(&chol.solve(innovation));
    if !nis.is_finite() {
        return Err(FilterError::NonFinite("NIS"));
    }
    let mut report = UpdateReport {
        innovation: *innovation,
        s,
        nis,
        outcome: UpdateOutcome::Applied,
    };
    if let Some(gate) = options.gate {
        let threshold = gate.threshold(M)?;
        if nis > threshold {
            report.outcome = UpdateOutcome::Rejected { nis, threshold };
            return Ok(Updated {
                state: *prior,
                report,
            });
        }
    }
    let state = if options.sequential {
        sequential_update(prior, innovation, h, r, options.form)?.0
    } else {
        // K = P Hᵀ S⁻¹ = (S⁻¹ H P)ᵀ since P and S are symmetric.
        let k = chol.solve(&ph_t.transpose()).transpose();
        update_with_gain(prior, innovation, h, r, &k, options.form)?
    };
    Ok(Updated { state, report })
}

/// Applies an explicitly given gain `K` (optimal or not): `x⁺ = x + K ν` and the
/// covariance in the chosen `form`. With a suboptimal gain only the Joseph form gives
/// the true posterior covariance.
pub fn update_with_gain<const N: usize, const M: usize>(
    prior: &Gaussian<N>,
    innovation: &SVector<f64, M>,
    h: &SMatrix<f64, M, N>,
    r: &SMatrix<f64, M, M>,
    k: &SMatrix<f64, N, M>,
    form: CovarianceUpdate,
) -> Result<Gaussian<N>> {
    check_finite(k.as_slice(), "gain")?;
    let mean = prior.mean + k * innovation;
    let a = SMatrix::<f64, N, N>::identity() - k * h;
    let cov = match form {
        CovarianceUpdate::Joseph => {
            symmetrize(&(a * prior.cov * a.transpose() + k * r * k.transpose()))
        }
        CovarianceUpdate::Short => a * prior.cov,
    };
    check_finite(mean.as_slice(), "posterior mean")?;
    check_finite(cov.as_slice(), "posterior covariance")?;
    Ok(Gaussian { mean, cov })
}

/// Sequential scalar processing for diagonal `R`: the innovation of component `i` is
/// re-linearised as `νᵢ − Hᵢ (x_{i} − x₀)` so the result equals the batch update.
fn sequential_update<const N: usize, const M: usize>(
    prior: &Gaussian<N>,
    innovation: &SVector<f64, M>,
    h: &SMatrix<f64, M, N>,
    r: &SMatrix<f64, M, M>,
    form: CovarianceUpdate,
) -> Result<(Gaussian<N>, f64)> {
    for i in 0..M {
        for j in 0..M {
            if i != j && r[(i, j)] != 0.0 {
                return Err(FilterError::NonDiagonalNoise);
            }
        }
    }
    let mut mean = prior.mean;
    let mut cov = prior.cov;
    let mut nis = 0.0;
    for i in 0..M {
        let hi = h.row(i).transpose(); // N×1
        let ri = r[(i, i)];
        let nu = innovation[i] - hi.dot(&(mean - prior.mean));
        let p_h = mul_sparse(&cov, &hi);
        let si = hi.dot(&p_h) + ri;
        if si.is_nan() || si <= 0.0 {
            return Err(FilterError::InnovationNotPositiveDefinite);
        }
        let k = p_h / si;
        mean += k * nu;
        nis += nu * nu / si;
        match form {
            CovarianceUpdate::Joseph => joseph_rank_one_in_place(&mut cov, &k, &p_h, &hi, ri),
            CovarianceUpdate::Short => cov.ger(-1.0, &k, &p_h, 1.0),
        }
    }
    check_finite(mean.as_slice(), "posterior mean")?;
    check_finite(cov.as_slice(), "posterior covariance")?;
    Ok((Gaussian { mean, cov }, nis))
}

/// Joseph form for a scalar measurement in O(N²), in place (no N×N temporaries):
/// `(I − k hᵀ) P (I − k hᵀ)ᵀ + r k kᵀ = A + (r k − A h) kᵀ` with `A = P − k (P h)ᵀ`,
/// then symmetrised.
fn joseph_rank_one_in_place<const N: usize>(
    cov: &mut SMatrix<f64, N, N>,
    k: &SVector<f64, N>,
    p_h: &SVector<f64, N>,
    h: &SVector<f64, N>,
    r: f64,
) {
    cov.ger(-1.0, k, p_h, 1.0);
    let a_h = mul_sparse(cov, h);
    cov.ger(1.0, &(k * r - a_h), k, 1.0);
    for j in 0..N {
        for i in 0..j {
            let v = 0.5 * (cov[(i, j)] + cov[(j, i)]);
            cov[(i, j)] = v;
            cov[(j, i)] = v;
        }
    }
}

/// `P h` skipping the zero entries of `h` (measurement rows are usually sparse: a
/// zero-velocity row has 1 non-zero of 15); exact, since the inputs are checked finite.
fn mul_sparse<const N: usize>(p: &SMatrix<f64, N, N>, h: &SVector<f64, N>) -> SVector<f64, N> {
    let mut out = SVector::<f64, N>::zeros();
    for (j, &c) in h.iter().enumerate() {
        if c != 0.0 {
            out.axpy(c, &p.column(j), 1.0);
        }
    }
    out
}

/// In-place scalar linear update `z = h·x + w`, `Var(w) = r`, with a sparse row `h` given
/// as `(state index, coefficient)` pairs: innovation `ν = z − h·x̂`, Joseph-form covariance
/// in O(N·nnz + N²) (no N×N products). Returns the NIS `ν²/s`.
///
/// For hot loops that process many scalar measurements (e.g. zero-velocity or attitude
/// components); [`UpdateOptions::sequential`] gives the same result for a dense `H`.
/// Errors (leaving `mean`/`cov` untouched): index out of range, non-finite `z`/`r`/`h`,
/// or innovation variance `s ≤ 0`.
pub fn update_scalar_sparse<const N: usize>(
    mean: &mut SVector<f64, N>,
    cov: &mut SMatrix<f64, N, N>,
    h: &[(usize, f64)],
    z: f64,
    r: f64,
) -> Result<f64> {
    if !(z.is_finite() && r.is_finite()) || h.iter().any(|&(_, c)| !c.is_finite()) {
        return Err(FilterError::InvalidArgument(
            "non-finite scalar measurement",
        ));
    }
    if h.iter().any(|&(i, _)| i >= N) {
        return Err(FilterError::InvalidArgument(
            "measurement index out of range",
        ));
    }
    let mut p_h = SVector::<f64, N>::zeros();
    let mut h_dense = SVector::<f64, N>::zeros();
    let mut hx = 0.0;
    for &(i, c) in h {
        p_h += cov.column(i) * c;
        h_dense[i] += c;
        hx += c * mean[i];
    }
    let s = h_dense.dot(&p_h) + r;
    if s.is_nan() || s <= 0.0 {
        return Err(FilterError::InnovationNotPositiveDefinite);
    }
    let k = p_h / s;
    let nu = z - hx;
    *mean += k * nu;
    // A h for sparse h: (P − k p_hᵀ) h = p_h − k (p_h·h).
    let a = *cov - k * p_h.transpose();
    let mut a_h = SVector::<f64, N>::zeros();
    for &(i, c) in h {
        a_h += a.column(i) * c;
    }
    *cov = symmetrize(&(a - a_h * k.transpose() + k * k.transpose() * r));
    Ok(nu * nu / s)
}

/// `Φ P Φᵀ` with nalgebra (default build).
#[cfg(not(feature = "faer"))]
pub(crate) fn phi_p_phi_t<const N: usize>(
    phi: &SMatrix<f64, N, N>,
    p: &SMatrix<f64, N, N>,
) -> SMatrix<f64, N, N> {
    phi * p * phi.transpose()
}

/// `Φ P Φᵀ` with faer's matmul on zero-copy views of the column-major nalgebra storage
/// (feature `faer`; measured ~1.8× faster than nalgebra for 15×15, docs/performance.md).
#[cfg(feature = "faer")]
pub(crate) fn phi_p_phi_t<const N: usize>(
    phi: &SMatrix<f64, N, N>,
    p: &SMatrix<f64, N, N>,
) -> SMatrix<f64, N, N> {
    use faer::linalg::matmul::matmul;
    use faer::{Accum, MatMut, MatRef, Par};
    let mut tmp = SMatrix::<f64, N, N>::zeros();
    let mut out = SMatrix::<f64, N, N>::zeros();
    let phi_f = MatRef::from_column_major_slice(phi.as_slice(), N, N);
    let p_f = MatRef::from_column_major_slice(p.as_slice(), N, N);
    matmul(
        MatMut::from_column_major_slice_mut(tmp.as_mut_slice(), N, N),
        Accum::Replace,
        phi_f,
        p_f,
        1.0,
        Par::Seq,
    );
    let tmp_f = MatRef::from_column_major_slice(tmp.as_slice(), N, N);
    matmul(
        MatMut::from_column_major_slice_mut(out.as_mut_slice(), N, N),
        Accum::Replace,
        tmp_f,
        phi_f.transpose(),
        1.0,
        Par::Seq,
    );
    out
}

#[cfg(all(test, feature = "faer"))]
mod faer_tests {
    use nalgebra::SMatrix;

    /// The faer path computes the same product as nalgebra up to rounding (different
    /// summation order: ~N ulps of the O(N) entries).
    #[test]
    fn faer_product_matches_nalgebra() {
        let phi =
            SMatrix::<f64, 15, 15>::from_fn(|i, j| ((i * 7 + j * 3) % 11) as f64 / 11.0 - 0.5);
        let a = SMatrix::<f64, 15, 15>::from_fn(|i, j| ((i * 5 + j * 13) % 17) as f64 / 17.0);
        let p = a * a.transpose();
        let ours = super::phi_p_phi_t(&phi, &p);
        let reference = phi * p * phi.transpose();
        assert!((ours - reference).amax() <= 1e-13 * reference.amax());
    }
}
