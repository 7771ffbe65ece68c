//! State augmentation: a process model with `K` extra states appended, constants or random
//! walks, optionally driving the original states through a coupling matrix.
//!
//! ```text
//! x_a = [x; c],   ẋ = F x + C c + G w,   ċ = w_c  (spectral density diag(walk))
//! F_a = [[F, C], [0, 0]],   Q_a = [[G Q Gᵀ, 0], [0, diag(walk)]],  G_a = I
//! ```
//!
//! Typical uses: unknown constant calibration parameters (scale factors, a reference-attitude
//! error) estimated by the same filter. `NK` must equal `N + K` (checked at compile time
//! when [`Augmented::new`] is instantiated; stable Rust cannot compute `N + K` in a type).
//! The nominal side is [`AugmentedNominal`]: it injects the first `N` error states into the
//! inner nominal and keeps the `K` extra estimates in the filter ([`Inject::retained`]).

use nalgebra::{SMatrix, SVector};

use crate::discretize::{discretize, DiscreteModel, Discretization};
use crate::error::Result;
use crate::filters::Inject;
use crate::model::{dense_covariance, Linearization, ProcessJacobian, ProcessModel};

/// Process model `P` (state `N`, noise input `W`) augmented with `K` states; total `NK`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Augmented<P, const N: usize, const W: usize, const K: usize, const NK: usize> {
    /// The original model.
    pub inner: P,
    /// `C` (N×K): how the extra states enter `ẋ` (zero for nuisance constants that only
    /// enter the measurements).
    pub coupling: SMatrix<f64, N, K>,
    /// Random-walk spectral density of each extra state (units² / s; 0 = constant).
    pub walk: SVector<f64, K>,
}

impl<P, const N: usize, const W: usize, const K: usize, const NK: usize> Augmented<P, N, W, K, NK> {
    const DIMENSIONS_ADD_UP: () = assert!(N + K == NK, "Augmented: NK must equal N + K");

    /// `K` constant states that do not drive the model (`C = 0`, no random walk).
    pub fn constants(inner: P) -> Self {
        Self::new(inner, SMatrix::zeros(), SVector::zeros())
    }

    /// Augmentation with coupling `C` and random-walk densities `walk`.
    pub fn new(inner: P, coupling: SMatrix<f64, N, K>, walk: SVector<f64, K>) -> Self {
        #[allow(clippy::let_unit_value)]
        let () = Self::DIMENSIONS_ADD_UP;
        Self {
            inner,
            coupling,
            walk,
        }
    }

    fn uncoupled(&self) -> bool {
        self.coupling.iter().all(|&c| c == 0.0)
    }
}

/// Top-left `N×N` part of an `NK`-state step.
fn inner_step<const N: usize, const NK: usize>(step: &DiscreteModel<NK>) -> DiscreteModel<N> {
    DiscreteModel {
        phi: step.phi.fixed_view::<N, N>(0, 0).into_owned(),
        qd: step.qd.fixed_view::<N, N>(0, 0).into_owned(),
    }
}

impl<P, const N: usize, const W: usize, const K: usize, const NK: usize, const U: usize>
    ProcessModel<NK, U> for Augmented<P, N, W, K, NK>
where
    P: ProcessJacobian<N, W, U>,
{
    /// Inner propagation of the first `N` states plus `C c dt` (first order in the
    /// coupling); the extra states are unchanged. Filters use
    /// [`ProcessJacobian::propagate_with`], which is exact for linear models.
    fn propagate(&self, x: &SVector<f64, NK>, u: &SVector<f64, U>, dt: f64) -> SVector<f64, NK> {
        let top: SVector<f64, N> = x.fixed_rows::<N>(0).into_owned();
        let c: SVector<f64, K> = x.fixed_rows::<K>(N).into_owned();
        let mut out = *x;
        out.fixed_rows_mut::<N>(0)
            .copy_from(&(self.inner.propagate(&top, u, dt) + self.coupling * c * dt));
        out
    }
}

impl<P, const N: usize, const W: usize, const K: usize, const NK: usize, const U: usize>
    ProcessJacobian<NK, NK, U> for Augmented<P, N, W, K, NK>
where
    P: ProcessJacobian<N, W, U>,
{
    /// Continuous inner linearisation → `(F_a, I, Q_a)` as in the module docs. A discrete
    /// inner linearisation `(Φ, Q_d)` gives `Φ_a = [[Φ, Φ C dt], [0, I]]` (first order in
    /// the coupling) and `Q_d,a = diag(Q_d, walk dt)`.
    fn linearize(
        &self,
        x: &SVector<f64, NK>,
        u: &SVector<f64, U>,
        dt: f64,
    ) -> Linearization<NK, NK> {
        let top: SVector<f64, N> = x.fixed_rows::<N>(0).into_owned();
        match self.inner.linearize(&top, u, dt) {
            Linearization::Continuous { f, g, q } => {
                let mut fa = SMatrix::<f64, NK, NK>::zeros();
                fa.fixed_view_mut::<N, N>(0, 0).copy_from(&f);
                fa.fixed_view_mut::<N, K>(0, N).copy_from(&self.coupling);
                let mut qa = SMatrix::<f64, NK, NK>::zeros();
                qa.fixed_view_mut::<N, N>(0, 0)
                    .copy_from(&(g * q * g.transpose()));
                for i in 0..K {
                    qa[(N + i, N + i)] = self.walk[i];
                }
                Linearization::Continuous {
                    f: fa,
                    g: SMatrix::identity(),
                    q: qa,
                }
            }
            Linearization::Discrete(d) => {
                let mut phi = SMatrix::<f64, NK, NK>::identity();
                phi.fixed_view_mut::<N, N>(0, 0).copy_from(&d.phi);
                phi.fixed_view_mut::<N, K>(0, N)
                    .copy_from(&(d.phi * self.coupling * dt));
                let mut qd = SMatrix::<f64, NK, NK>::zeros();
                qd.fixed_view_mut::<N, N>(0, 0).copy_from(&d.qd);
                for i in 0..K {
                    qd[(N + i, N + i)] = self.walk[i] * dt;
                }
                Linearization::Discrete(DiscreteModel { phi, qd })
            }
        }
    }

    fn discretization(&self) -> Discretization {
        self.inner.discretization()
    }

    /// Uncoupled (`C = 0`): `Φ_a = diag(Φ, I)`, `Q_d,a = diag(Q_d, walk dt)` with the inner
    /// model's own `(Φ, Q_d)` (exact: `F_a` and `Q_a` are block diagonal), so any structure
    /// the inner discretisation guarantees survives for its covariance hook. Coupled: the
    /// augmented linearisation, discretised with [`Self::discretization`].
    fn discrete(
        &self,
        x: &SVector<f64, NK>,
        u: &SVector<f64, U>,
        dt: f64,
    ) -> Result<DiscreteModel<NK>> {
        if !self.uncoupled() {
            return match self.linearize(x, u, dt) {
                Linearization::Continuous { f, g, q } => {
                    discretize(&f, &g, &q, dt, self.discretization())
                }
                Linearization::Discrete(d) => Ok(d),
            };
        }
        let top: SVector<f64, N> = x.fixed_rows::<N>(0).into_owned();
        let d = self.inner.discrete(&top, u, dt)?;
        let mut phi = SMatrix::<f64, NK, NK>::identity();
        phi.fixed_view_mut::<N, N>(0, 0).copy_from(&d.phi);
        let mut qd = SMatrix::<f64, NK, NK>::zeros();
        qd.fixed_view_mut::<N, N>(0, 0).copy_from(&d.qd);
        for i in 0..K {
            qd[(N + i, N + i)] = self.walk[i] * dt;
        }
        Ok(DiscreteModel { phi, qd })
    }

    /// Inner mean propagation with the inner block of `step`, plus `Γ c` (`Γ` the
    /// top-right block of `Φ_a`); the extra states are unchanged.
    fn propagate_with(
        &self,
        x: &SVector<f64, NK>,
        u: &SVector<f64, U>,
        dt: f64,
        step: &DiscreteModel<NK>,
    ) -> SVector<f64, NK> {
        let top: SVector<f64, N> = x.fixed_rows::<N>(0).into_owned();
        let c: SVector<f64, K> = x.fixed_rows::<K>(N).into_owned();
        let gamma = step.phi.fixed_view::<N, K>(0, N);
        let mut out = *x;
        out.fixed_rows_mut::<N>(0).copy_from(
            &(self
                .inner
                .propagate_with(&top, u, dt, &inner_step::<N, NK>(step))
                + gamma * c),
        );
        out
    }

    /// Uncoupled (`C = 0`): the inner model's own hook on the `N×N` block, `Φ P_xc` for the
    /// cross block and `P_cc + Q_d,cc` for the extra states; coupled: dense.
    fn propagate_covariance(
        &self,
        p: &SMatrix<f64, NK, NK>,
        step: &DiscreteModel<NK>,
    ) -> SMatrix<f64, NK, NK> {
        if !self.uncoupled() {
            return dense_covariance(p, step);
        }
        let inner = inner_step::<N, NK>(step);
        let pxx: SMatrix<f64, N, N> = p.fixed_view::<N, N>(0, 0).into_owned();
        let pxc = inner.phi * p.fixed_view::<N, K>(0, N);
        let mut out = *p;
        out.fixed_view_mut::<N, N>(0, 0)
            .copy_from(&self.inner.propagate_covariance(&pxx, &inner));
        out.fixed_view_mut::<N, K>(0, N).copy_from(&pxc);
        out.fixed_view_mut::<K, N>(N, 0).copy_from(&pxc.transpose());
        let qcc = step.qd.fixed_view::<K, K>(N, N);
        let pcc = p.fixed_view::<K, K>(N, N) + qcc;
        let pcc = (pcc + pcc.transpose()) * 0.5;
        out.fixed_view_mut::<K, K>(N, N).copy_from(&pcc);
        out
    }
}

/// Nominal state of an augmented error-state filter: the inner nominal `T` plus `K`
/// extra states that live only in the filter (their estimate is retained, not injected).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AugmentedNominal<T, const N: usize, const K: usize, const NK: usize> {
    /// The inner nominal state.
    pub inner: T,
}

impl<T, const N: usize, const K: usize, const NK: usize> AugmentedNominal<T, N, K, NK> {
    const DIMENSIONS_ADD_UP: () = assert!(N + K == NK, "AugmentedNominal: NK must equal N + K");

    /// Wraps `inner`.
    pub fn new(inner: T) -> Self {
        #[allow(clippy::let_unit_value)]
        let () = Self::DIMENSIONS_ADD_UP;
        Self { inner }
    }
}

impl<T: Inject<N>, const N: usize, const K: usize, const NK: usize> Inject<NK>
    for AugmentedNominal<T, N, K, NK>
{
    fn inject(&mut self, delta: &SVector<f64, NK>) {
        let top: SVector<f64, N> = delta.fixed_rows::<N>(0).into_owned();
        self.inner.inject(&top);
    }

    /// The inner nominal's retained part for the first `N` states; the `K` extra
    /// estimates stay in the filter.
    fn retained(&self, delta: &SVector<f64, NK>) -> SVector<f64, NK> {
        let top: SVector<f64, N> = delta.fixed_rows::<N>(0).into_owned();
        let mut out = *delta;
        out.fixed_rows_mut::<N>(0)
            .copy_from(&self.inner.retained(&top));
        out
    }
}
