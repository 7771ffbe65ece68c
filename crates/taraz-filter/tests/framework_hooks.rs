//! The framework hooks: `propagate_with` / `propagate_covariance` (discretise once, the
//! model's covariance kernel is the one used), `Ekf::predict_step`,
//! `ErrorState::{predict_model, update_with}`, `Inject::retained`, `Augmented` and
//! `AugmentedNominal`.

use std::cell::Cell;

use approx::assert_relative_eq;
use nalgebra::{Matrix1, Matrix2, Matrix4, SMatrix, SVector, Vector1, Vector2, Vector3, Vector4};
use taraz_filter::*;

/// Damped oscillator `ẋ = F x + G w` (rad, rad/s), ω = 2 rad/s, ζ = 0.3.
fn oscillator() -> LinearContinuous<2, 1> {
    LinearContinuous {
        f: Matrix2::new(0.0, 1.0, -4.0, -1.2),
        g: SMatrix::<f64, 2, 1>::new(0.0, 1.0),
        q: Matrix1::new(0.05),
        method: Discretization::VanLoan,
    }
}

/// A full SPD matrix `A Aᵀ + I/10` with entries of order 1.
fn spd<const N: usize>(seed: usize) -> SMatrix<f64, N, N> {
    let a = SMatrix::<f64, N, N>::from_fn(|i, j| {
        (((i * 7 + j * 13 + seed * 5) % 17) as f64) / 17.0 - 0.4
    });
    a * a.transpose() + SMatrix::identity() * 0.1
}

/// The oscillator with counters: `linearize` calls (each discretisation goes through it)
/// and covariance-hook calls. Its `propagate` discretises (like `LinearContinuous`), its
/// `propagate_with` uses the step; its covariance hook is the dense product scaled by a
/// recognisable factor, so a test can see whether the hook's output is the one returned.
struct Counting {
    inner: LinearContinuous<2, 1>,
    linearizations: Cell<usize>,
    hook_calls: Cell<usize>,
    hook_factor: f64,
}

impl Counting {
    fn new(hook_factor: f64) -> Self {
        Self {
            inner: oscillator(),
            linearizations: Cell::new(0),
            hook_calls: Cell::new(0),
            hook_factor,
        }
    }
}

impl ProcessModel<2> for Counting {
    fn propagate(&self, x: &Vector2<f64>, u: &SVector<f64, 0>, dt: f64) -> Vector2<f64> {
        match self.discrete(x, u, dt) {
            Ok(d) => d.phi * x,
            Err(_) => Vector2::repeat(f64::NAN),
        }
    }
}

impl ProcessJacobian<2, 1> for Counting {
    fn linearize(&self, x: &Vector2<f64>, u: &SVector<f64, 0>, dt: f64) -> Linearization<2, 1> {
        self.linearizations.set(self.linearizations.get() + 1);
        self.inner.linearize(x, u, dt)
    }
    fn propagate_with(
        &self,
        _x: &Vector2<f64>,
        _u: &SVector<f64, 0>,
        _dt: f64,
        step: &DiscreteModel<2>,
    ) -> Vector2<f64> {
        step.phi * _x
    }
    fn propagate_covariance(&self, p: &Matrix2<f64>, step: &DiscreteModel<2>) -> Matrix2<f64> {
        self.hook_calls.set(self.hook_calls.get() + 1);
        dense_covariance(p, step) * self.hook_factor
    }
}

fn prior2() -> Gaussian<2> {
    Gaussian::new(Vector2::new(0.3, -0.1), spd::<2>(1)).unwrap()
}

/// `predict_step` with the model's own discretisation is `predict` (same operations, so
/// bit-identical), and `predict` discretises exactly once per call.
#[test]
fn predict_step_equals_predict_and_discretises_once() {
    let ekf = Ekf::default();
    let u = SVector::<f64, 0>::zeros();
    let dt = 0.1;
    let s = prior2();
    // Reference model (LinearContinuous) with the plain hooks.
    let model = oscillator();
    let step = model.discrete(&s.mean, &u, dt).unwrap();
    let a = ekf.predict(&s, &model, &u, dt).unwrap();
    let b = ekf.predict_step(&s, &model, &u, dt, &step).unwrap();
    assert_eq!(a, b);
    // The covariance is the dense Φ P Φᵀ + Q_d and the mean Φ x.
    assert_eq!(b.cov, dense_covariance(&s.cov, &step));
    assert_eq!(b.mean, step.phi * s.mean);

    let counting = Counting::new(1.0);
    for call in 1..=3 {
        let p = ekf.predict(&s, &counting, &u, dt).unwrap();
        assert_eq!(
            counting.linearizations.get(),
            call,
            "one discretisation per predict"
        );
        assert_eq!(p, a);
    }
    let (_, d) = ekf.predict_with_transition(&s, &counting, &u, dt).unwrap();
    assert_eq!(counting.linearizations.get(), 4);
    assert_eq!(d, step);
    // With an already discretised step nothing is discretised.
    ekf.predict_step(&s, &counting, &u, dt, &step).unwrap();
    assert_eq!(counting.linearizations.get(), 4);
}

/// A model's `propagate_covariance` is what `Ekf::predict_step`, `Ekf::predict` and
/// `ErrorState::predict_model` return (the hook here scales the dense result by 3, which
/// no correct kernel would do, so the factor proves whose output was used).
#[test]
fn covariance_hook_is_used() {
    let u = SVector::<f64, 0>::zeros();
    let dt = 0.1;
    let s = prior2();
    let model = Counting::new(3.0);
    let step = oscillator().discrete(&s.mean, &u, dt).unwrap();
    let want = dense_covariance(&s.cov, &step) * 3.0;

    let p = Ekf::default()
        .predict_step(&s, &model, &u, dt, &step)
        .unwrap();
    assert_eq!(p.cov, want);
    assert_eq!(model.hook_calls.get(), 1);
    let p = Ekf::default().predict(&s, &model, &u, dt).unwrap();
    assert_eq!(p.cov, want);
    assert_eq!(model.hook_calls.get(), 2);

    #[derive(Clone, Debug, PartialEq)]
    struct Nom;
    impl Inject<2> for Nom {
        fn inject(&mut self, _d: &Vector2<f64>) {}
    }
    let mut es = ErrorState::new(Nom, s.cov).unwrap();
    es.error.mean = s.mean;
    let next = es.predict_model(Nom, &model, &u, dt, &step).unwrap();
    assert_eq!(model.hook_calls.get(), 3);
    assert_eq!(next.error.cov, want);
    assert_eq!(next.error.mean, step.phi * s.mean);
    assert_eq!(
        model.linearizations.get(),
        1,
        "only Ekf::predict discretised"
    );
}

/// Coupling C (2×2) and random walks of the two extra states (one constant).
fn coupling() -> SMatrix<f64, 2, 2> {
    SMatrix::<f64, 2, 2>::new(0.0, 0.0, 1.0, -0.5)
}

fn augmented() -> Augmented<LinearContinuous<2, 1>, 2, 1, 2, 4> {
    Augmented::new(oscillator(), coupling(), Vector2::new(1e-3, 0.0))
}

/// The hand-built 4-state model `F_a = [[F, C], [0, 0]]`, `G_a = I`,
/// `Q_a = diag(G Q Gᵀ, walk)`.
fn hand_built() -> LinearContinuous<4, 4> {
    let o = oscillator();
    let mut f = Matrix4::zeros();
    f.fixed_view_mut::<2, 2>(0, 0).copy_from(&o.f);
    f.fixed_view_mut::<2, 2>(0, 2).copy_from(&coupling());
    let mut q = Matrix4::zeros();
    q.fixed_view_mut::<2, 2>(0, 0)
        .copy_from(&(o.g * o.q * o.g.transpose()));
    q[(2, 2)] = 1e-3;
    LinearContinuous {
        f,
        g: Matrix4::identity(),
        q,
        method: Discretization::VanLoan,
    }
}

/// `Augmented` over a continuous inner model is the hand-built augmented model: both go
/// through Van Loan on the same 8×8 exponent, so the steps agree to rounding of the
/// exponential (1e-12 relative is ~10⁴ ulps, ample for a Padé of an O(1) matrix); the
/// predictions (different code paths: `Φ x + Γ c` and the dense hook vs `Φ_a x`) too.
#[test]
fn augmented_equals_hand_built_model() {
    let (aug, hand) = (augmented(), hand_built());
    let u = SVector::<f64, 0>::zeros();
    let x = Vector4::new(0.3, -0.1, 0.2, -0.4);
    for dt in [0.01, 0.1, 1.0] {
        let da = aug.discrete(&x, &u, dt).unwrap();
        let dh = hand.discrete(&x, &u, dt).unwrap();
        assert_relative_eq!(da.phi, dh.phi, max_relative = 1e-12, epsilon = 1e-15);
        assert_relative_eq!(da.qd, dh.qd, max_relative = 1e-12, epsilon = 1e-18);
        // The coupling shows in Φ_a's top-right block and the walk in Q_d,cc.
        assert!(da.phi.fixed_view::<2, 2>(0, 2).amax() > 1e-3 * dt);
        assert!(da.qd[(2, 2)] > 0.0 && da.qd[(3, 3)] == 0.0);

        let s = Gaussian::new(x, spd::<4>(2)).unwrap();
        let pa = Ekf::default().predict(&s, &aug, &u, dt).unwrap();
        let ph = Ekf::default().predict(&s, &hand, &u, dt).unwrap();
        assert_relative_eq!(pa.mean, ph.mean, max_relative = 1e-12, epsilon = 1e-15);
        assert_relative_eq!(pa.cov, ph.cov, max_relative = 1e-12, epsilon = 1e-15);
    }
}

/// `propagate_with` of `Augmented` is `Φ_a x` for a continuous and a discrete inner model
/// (tolerance: one product's rounding on O(1) numbers).
#[test]
fn augmented_propagate_with_is_phi_a_x() {
    let u = SVector::<f64, 0>::zeros();
    let x = Vector4::new(0.3, -0.1, 0.2, -0.4);
    let aug = augmented();
    let step = aug.discrete(&x, &u, 0.1).unwrap();
    assert_relative_eq!(
        aug.propagate_with(&x, &u, 0.1, &step),
        step.phi * x,
        epsilon = 1e-15
    );
    // Discrete inner model: Φ_a = [[Φ, Φ C dt], [0, I]].
    let inner = LinearDiscrete::new(
        Matrix2::new(1.0, 0.1, -0.4, 0.88),
        Matrix2::identity() * 1e-4,
    );
    let aug_d: Augmented<_, 2, 2, 2, 4> =
        Augmented::new(inner, coupling(), Vector2::new(1e-3, 0.0));
    let dt = 0.1;
    let step = aug_d.discrete(&x, &u, dt).unwrap();
    let mut want_phi = Matrix4::identity();
    want_phi.fixed_view_mut::<2, 2>(0, 0).copy_from(&inner.phi);
    want_phi
        .fixed_view_mut::<2, 2>(0, 2)
        .copy_from(&(inner.phi * coupling() * dt));
    assert_eq!(step.phi, want_phi);
    assert_eq!(step.qd[(2, 2)], 1e-3 * dt);
    assert_relative_eq!(
        aug_d.propagate_with(&x, &u, dt, &step),
        want_phi * x,
        epsilon = 1e-15
    );
}

/// The uncoupled fast path of `Augmented::propagate_covariance` equals the dense product
/// to rounding (a few ulps of the O(1) entries), with and without random walks, and
/// uses the inner model's own covariance hook on the `N×N` block.
#[test]
fn augmented_uncoupled_fast_path_equals_dense() {
    let u = SVector::<f64, 0>::zeros();
    let x = Vector4::new(0.3, -0.1, 0.2, -0.4);
    let p = spd::<4>(3);
    for walk in [Vector2::zeros(), Vector2::new(1e-3, 2e-2)] {
        let aug: Augmented<_, 2, 1, 2, 4> = Augmented::new(oscillator(), SMatrix::zeros(), walk);
        for dt in [0.01, 0.5] {
            let step = aug.discrete(&x, &u, dt).unwrap();
            let fast = aug.propagate_covariance(&p, &step);
            let dense = dense_covariance(&p, &step);
            assert_relative_eq!(fast, dense, epsilon = 1e-14 * dense.amax());
            assert_eq!(fast, fast.transpose());
        }
    }
    // The inner hook is used for the N×N block: a counting inner model whose hook scales
    // by 3 shows up in the top-left block only.
    let aug: Augmented<_, 2, 1, 1, 3> = Augmented::constants(Counting::new(3.0));
    let x3 = Vector3::new(0.3, -0.1, 0.2);
    let step = aug.discrete(&x3, &u, 0.1).unwrap();
    let p3 = spd::<3>(4);
    let fast = aug.propagate_covariance(&p3, &step);
    let dense = dense_covariance(&p3, &step);
    assert_eq!(aug.inner.hook_calls.get(), 1);
    assert_relative_eq!(
        fast.fixed_view::<2, 2>(0, 0).into_owned(),
        dense.fixed_view::<2, 2>(0, 0) * 3.0,
        epsilon = 1e-14
    );
    assert_relative_eq!(fast[(2, 2)], dense[(2, 2)], epsilon = 1e-14);
    assert_relative_eq!(
        fast.fixed_view::<2, 1>(0, 2).into_owned(),
        dense.fixed_view::<2, 1>(0, 2).into_owned(),
        epsilon = 1e-14
    );
}

/// Nominal position/velocity, error δx = nominal − true; optionally keeps its velocity
/// error in the filter (to check that `AugmentedNominal` forwards the inner `retained`).
#[derive(Clone, Debug, PartialEq)]
struct PosVel {
    p: f64,
    v: f64,
    keep_v: bool,
}

impl Inject<2> for PosVel {
    fn inject(&mut self, d: &Vector2<f64>) {
        self.p -= d[0];
        if !self.keep_v {
            self.v -= d[1];
        }
    }
    fn retained(&self, d: &Vector2<f64>) -> Vector2<f64> {
        Vector2::new(0.0, if self.keep_v { d[1] } else { 0.0 })
    }
}

/// `AugmentedNominal` injects the first `N` error states into the inner nominal and
/// leaves exactly the `K` extra estimates in the filter; the covariance is unchanged.
#[test]
fn augmented_nominal_injects_first_n_and_retains_last_k() {
    let nominal = AugmentedNominal::<_, 2, 2, 4>::new(PosVel {
        p: 10.0,
        v: 1.0,
        keep_v: false,
    });
    let mut es = ErrorState::new(nominal, spd::<4>(5)).unwrap();
    es.error.mean = Vector4::new(0.5, 0.25, -0.125, 2.0);
    let out = es.inject();
    assert_eq!(out.nominal.inner.p, 9.5);
    assert_eq!(out.nominal.inner.v, 0.75);
    assert_eq!(out.error.mean, Vector4::new(0.0, 0.0, -0.125, 2.0));
    assert_eq!(out.error.cov, es.error.cov);

    // The inner nominal's own retained part is forwarded.
    let nominal = AugmentedNominal::<_, 2, 2, 4>::new(PosVel {
        p: 10.0,
        v: 1.0,
        keep_v: true,
    });
    let mut es = ErrorState::new(nominal, spd::<4>(5)).unwrap();
    es.error.mean = Vector4::new(0.5, 0.25, -0.125, 2.0);
    let out = es.inject();
    assert_eq!(out.nominal.inner.p, 9.5);
    assert_eq!(out.nominal.inner.v, 1.0);
    assert_eq!(out.error.mean, Vector4::new(0.0, 0.25, -0.125, 2.0));

    // A plain nominal (default `retained`) resets everything.
    let mut es = ErrorState::new(
        PosVel {
            p: 0.0,
            v: 0.0,
            keep_v: false,
        },
        Matrix2::identity(),
    )
    .unwrap();
    es.error.mean = Vector2::new(1.0, 2.0);
    assert_eq!(es.inject().error.mean, Vector2::zeros());
}

/// Position fix `z` with σ = 0.1 m evaluated on the nominal: residual = p̂ − z.
struct PositionFix {
    z: f64,
}

impl ErrorMeasurement<PosVel, 2, 1> for PositionFix {
    fn residual(&self, nominal: &PosVel) -> Vector1<f64> {
        Vector1::new(nominal.p - self.z)
    }
    fn jacobian(&self, _nominal: &PosVel) -> SMatrix<f64, 1, 2> {
        SMatrix::<f64, 1, 2>::new(1.0, 0.0)
    }
    fn noise(&self, _nominal: &PosVel) -> Matrix1<f64> {
        Matrix1::new(0.01)
    }
}

/// `ErrorState::update_with` is `update` with the model's residual, `H` and `R`
/// (bit-identical: the same function on the same numbers).
#[test]
fn update_with_equals_update() {
    let nominal = PosVel {
        p: 3.0,
        v: 1.0,
        keep_v: false,
    };
    let mut es = ErrorState::new(nominal.clone(), spd::<2>(6)).unwrap();
    es.error.mean = Vector2::new(0.2, -0.1);
    let fix = PositionFix { z: 2.5 };
    for o in [
        UpdateOptions::default(),
        UpdateOptions::default().sequential(),
    ] {
        let (a, ra) = es.update_with(&fix, &o).unwrap();
        let (b, rb) = es
            .update(
                &Vector1::new(nominal.p - 2.5),
                &SMatrix::<f64, 1, 2>::new(1.0, 0.0),
                &Matrix1::new(0.01),
                &o,
            )
            .unwrap();
        assert_eq!(a, b);
        assert_eq!(ra, rb);
        assert_eq!(ra.innovation[0], 0.5 - 0.2);
        assert!(a.error.cov[(0, 0)] < es.error.cov[(0, 0)]);
    }
}
