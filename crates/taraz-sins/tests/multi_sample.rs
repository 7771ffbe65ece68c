//! Multi-sub-sample coning/sculling (`ConingSculling`, `SummedStrapdown::compensated`)
//! against the one-sample update (`Strapdown::run_increments`) on classical coning motion.
//!
//! Truth: a body at rest at a fixed site with `C_b^n(t) = Q(t)`, `Q(t)` the classical cone
//! of half-angle `a` about body z at frequency Ω: `q(t) = [cos(a/2), sin(a/2) cos Ωt,
//! sin(a/2) sin Ωt, 0]`, body rate `ω_nb^b = Ω (−sin a sin Ωt, sin a cos Ωt, −(1 − cos a))`.
//! The attitude is periodic (no net rotation), while the body-rate z component integrates
//! to `−Ω (1 − cos a) t`: an algorithm that misses part of the coning `½ ∫ α × ω dt` drifts
//! about the cone axis (here nav down, i.e. a heading drift). The sensors see
//! `ω_ib^b = ω_nb^b + Cᵀ ω_ie^n` and `f^b = −Cᵀ g^n` (gravity turning on the cone: the
//! sculling input); the increments are 6-point Gauss–Legendre integrals of these
//! (exact to degree 11 in the step, ≈ 1e-16 relative here), the simulator's convention.
//!
//! Theory (leading order in `x = Ω h`, h the sample interval): the one-sample update
//! (`Δθ_{k−1} × Δθ_k / 12`) drifts at `a² Ω x⁴ / 60`; the two-sample block (Savage's
//! recursive sums, `(1/12) Δθ₀ × Δθ₁ + (7/12) Δθ₁ × Δθ₂` per block of `T = 2h`) equals
//! Miller's `(2/3) Δθ₁ × Δθ₂` for linear rates, whose drift is `a² Ω (Ω T)⁴ / 960` — the
//! same number. Without the coning term the drift is `a² Ω x² / 12` (second order).

use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use taraz_earth::{Earth, Geodetic};
use taraz_sins::{
    attitude_error, Attitude, ConingSculling, Increments, NavState, Strapdown, SummedStrapdown,
};

fn site() -> Geodetic {
    Geodetic::from_degrees(34.0, 58.0, 100.0)
}

struct Cone {
    a: f64,
    omega: f64,
}

impl Cone {
    fn q(&self, t: f64) -> UnitQuaternion<f64> {
        let (c, s) = ((self.a / 2.0).cos(), (self.a / 2.0).sin());
        let p = self.omega * t;
        UnitQuaternion::from_quaternion(Quaternion::new(c, s * p.cos(), s * p.sin(), 0.0))
    }
    fn w_nb_b(&self, t: f64) -> Vector3<f64> {
        let p = self.omega * t;
        self.omega
            * Vector3::new(
                -self.a.sin() * p.sin(),
                self.a.sin() * p.cos(),
                -(1.0 - self.a.cos()),
            )
    }
    /// Exact body increments of the interval `(t0, t0 + h]`.
    fn increments(&self, earth: &Earth, t0: f64, h: f64) -> Increments {
        // 6-point Gauss–Legendre nodes and weights on [−1, 1]
        const X: [f64; 3] = [
            0.238_619_186_083_196_9,
            0.661_209_386_466_264_5,
            0.932_469_514_203_152,
        ];
        const W: [f64; 3] = [
            0.467_913_934_572_691,
            0.360_761_573_048_138_6,
            0.171_324_492_379_170_3,
        ];
        let pos = site();
        let (w_ie, g) = (earth.omega_ie_n(pos.lat), earth.gravity_n(&pos));
        let (mut dth, mut dv) = (Vector3::zeros(), Vector3::zeros());
        for (x, w) in X.iter().zip(W) {
            for t in [t0 + 0.5 * h * (1.0 - x), t0 + 0.5 * h * (1.0 + x)] {
                let ct = self.q(t).inverse();
                dth += 0.5 * h * w * (self.w_nb_b(t) + ct * w_ie);
                dv += 0.5 * h * w * (-(ct * g));
            }
        }
        Increments {
            dtheta: dth,
            dv,
            dt: h,
        }
    }
}

/// What a run ends with: the attitude error about the cone axis (nav down, rad) and the
/// velocity error (m/s), after `periods` cone periods at `per_period` samples each.
#[derive(Debug, Clone, Copy)]
struct End {
    heading: f64,
    v: Vector3<f64>,
}

#[derive(Clone, Copy)]
enum Integrator {
    /// `Strapdown::run_increments` (one step per sample, two-sample terms across samples).
    OneSample,
    /// `SummedStrapdown::compensated(_, n)`.
    Block(usize),
    /// `SummedStrapdown::new(_, n)` (plain sums, no within-block terms).
    Summed(usize),
}

fn run(cone: &Cone, per_period: usize, periods: usize, how: Integrator, sd: Strapdown) -> End {
    let earth = sd.earth;
    let h = 2.0 * std::f64::consts::PI / cone.omega / per_period as f64;
    let n = per_period * periods;
    let incs: Vec<Increments> = (0..n)
        .map(|k| cone.increments(&earth, k as f64 * h, h))
        .collect();
    let s0 = NavState::at_rest(site(), Attitude::from_unit_quaternion(cone.q(0.0)));
    let s = match how {
        Integrator::OneSample => sd.run_increments(&s0, &incs).unwrap(),
        Integrator::Block(every) | Integrator::Summed(every) => {
            let mut m = match how {
                Integrator::Block(_) => SummedStrapdown::compensated(sd, every),
                _ => SummedStrapdown::new(sd, every),
            };
            let mut s = s0;
            for inc in &incs {
                if let Some(next) = m.push(&s, inc).unwrap() {
                    s = next;
                }
            }
            assert_eq!(m.flush(&s).unwrap(), None, "whole blocks per period");
            s
        }
    };
    let t_end = n as f64 * h;
    let truth = Attitude::from_unit_quaternion(cone.q(t_end));
    let e = attitude_error(&s.attitude, &truth);
    End {
        heading: e[2],
        v: s.v_n,
    }
}

/// `a² Ω (Ω h)⁴ / 60` over `t` seconds (rad).
fn theory(cone: &Cone, h: f64, t: f64) -> f64 {
    cone.a * cone.a * cone.omega * (cone.omega * h).powi(4) / 60.0 * t
}

const CONE: Cone = Cone {
    a: 0.02,
    omega: 2.0 * std::f64::consts::PI * 2.0,
};

/// The drift over the second half of a run of `2 · periods` cone periods (the first
/// sample has no predecessor, so every run starts with a one-step offset of ≈ a² x³/12
/// rad, 6.6e-8 at x = 0.126, which the difference cancels): `(heading, v_D)`.
fn drift(per_period: usize, periods: usize, how: Integrator, sd: Strapdown) -> (f64, f64) {
    let a = run(&CONE, per_period, periods, how, sd);
    let b = run(&CONE, per_period, 2 * periods, how, sd);
    (b.heading - a.heading, b.v[2] - a.v[2])
}

/// The two-sample block drifts as the one-sample update does and as theory says, to
/// fourth order in the step; plain sums (no within-block coning) drift at second order.
#[test]
fn coning_drift_two_sample_equals_one_sample_fourth_order() {
    let sd = Strapdown::default();
    let periods = 50; // 25 s, measured over the second 25 s
    let t = periods as f64 / 2.0;
    let mut drifts = Vec::new();
    for per_period in [50, 100] {
        let h = 0.5 / per_period as f64;
        let one = drift(per_period, periods, Integrator::OneSample, sd).0;
        let two = drift(per_period, periods, Integrator::Block(2), sd).0;
        let th = theory(&CONE, h, t);
        eprintln!("h = {h}: one-sample {one:.5e}, two-sample {two:.5e}, theory {th:.5e} rad");
        // the leading term; the exact-in-x one-step error differs by −0.2 % at x = Ωh =
        // 0.126, the Earth-rate terms and the quadrature are far below: 2 %
        for (name, e) in [("one-sample", one), ("two-sample", two)] {
            assert!(
                (e.abs() - th).abs() < 0.02 * th,
                "{name} at h = {h}: drift {e:e} against theory {th:e}"
            );
        }
        // and the two agree (same leading coefficient, see the module docs): 1 %
        assert!((two - one).abs() < 0.01 * th, "{two:e} vs {one:e}");
        drifts.push(two);
    }
    // halving the step: 2⁴ = 16 (15.98 from the exact one-step error at these x)
    let ratio = drifts[0] / drifts[1];
    eprintln!("error order: drift ratio {ratio:.3} for h/2");
    assert!((ratio - 16.0).abs() < 0.8, "error order: ratio {ratio}");
    // plain sums over two samples (`SummedStrapdown::new`, the at-rest path): the
    // within-block coning ½ Δθ₁ × Δθ₂ is missing; second-order drift, 17× the fourth-order
    // one at this step
    let summed = drift(50, periods, Integrator::Summed(2), sd).0;
    eprintln!("plain two-sample sums: {summed:.4e} rad");
    assert!(summed.abs() > 10.0 * theory(&CONE, 0.01, t));
}

/// Four samples per block: the same coning drift (the within-block pairs are the
/// second-order BCH terms of the per-sample quaternion products; the third-order ones
/// have no component along the cone axis).
#[test]
fn four_sample_blocks_same_coning_drift() {
    let sd = Strapdown::default();
    let t = 25.0;
    let one = drift(100, 50, Integrator::OneSample, sd).0;
    let four = drift(100, 50, Integrator::Block(4), sd).0;
    let th = theory(&CONE, 0.005, t);
    eprintln!("four-sample {four:.5e}, one-sample {one:.5e}, theory {th:.5e} rad");
    assert!((four - one).abs() < 0.01 * th, "{four:e} vs {one:e}");
}

/// Sculling: gravity turning on the cone is a rectified specific-force input; the exact
/// motion keeps v = 0. The two-sample block's vertical-velocity drift is fourth order in
/// the step (halving h: 16×), 1.7e-6 m/s over 25 s at x = 0.126; with the coning and
/// sculling terms off (`Strapdown::coning_sculling = false`) it is second order and
/// > 100× larger.
#[test]
fn sculling_drift_fourth_order() {
    let sd = Strapdown::default();
    let periods = 50;
    let d1 = drift(50, periods, Integrator::Block(2), sd).1;
    let d2 = drift(100, periods, Integrator::Block(2), sd).1;
    let one = drift(50, periods, Integrator::OneSample, sd).1;
    let off = drift(
        50,
        periods,
        Integrator::Block(2),
        Strapdown {
            coning_sculling: false,
            ..sd
        },
    )
    .1;
    eprintln!(
        "v_D drift over 25 s: two-sample {d1:.4e} (h/2: {d2:.4e}, ratio {:.2}), one-sample {one:.4e}, terms off {off:.4e} m/s",
        d1 / d2
    );
    // the fourth-order ratio 16 with its O(x²) correction (measured 15.97): 12-20
    let ratio = d1 / d2;
    assert!((12.0..20.0).contains(&ratio), "order: ratio {ratio}");
    assert!(d1.abs() < 1e-5);
    assert!(off.abs() > 100.0 * d1.abs());
}

/// One sample per compensated block is the one-sample update (up to rounding: the
/// recursive form computes `½ (Δθ₀/6) × Δθ₁` for `Δθ₀ × Δθ₁ / 12`).
#[test]
fn one_sample_blocks_are_the_one_sample_update() {
    let sd = Strapdown::default();
    let a = run(&CONE, 50, 10, Integrator::OneSample, sd);
    let b = run(&CONE, 50, 10, Integrator::Block(1), sd);
    assert!((a.heading - b.heading).abs() < 1e-13, "{a:?} {b:?}");
    assert!((a.v - b.v).norm() < 1e-12);
}

/// At rest the increments are parallel: every coning and sculling term vanishes and a
/// block of 10 holds the state as `SummedStrapdown::new` does (an hour at 100 Hz).
#[test]
fn compensated_blocks_hold_at_rest() {
    let sd = Strapdown::default();
    let att = Attitude::from_euler(0.02, -0.01, 1.0);
    let (f, w) = taraz_sins::stationary_sensor_outputs(&sd.earth, &site(), &att);
    let inc = Increments::from_rates(&f, &w, 0.01);
    let s0 = NavState::at_rest(site(), att);
    let mut m = SummedStrapdown::compensated(sd, 10);
    let mut s = s0;
    for _ in 0..360_000 {
        if let Some(next) = m.push(&s, &inc).unwrap() {
            s = next;
        }
    }
    // the bounds of tests/summed_strapdown.rs (rounding through the vertical channel and
    // the Schuler loop): 1e-8° ≈ 1.7e-10 rad, 1e-6 m/s
    let e = attitude_error(&s.attitude, &att);
    assert!(e.norm() < 1.7e-10, "attitude {e:?}");
    assert!(s.v_n.norm() < 1e-6, "velocity {:?}", s.v_n);
    // the terms of parallel increments: rounding of (7/6) Δθ × Δθ only
    let mut c = ConingSculling::new();
    c.add(&inc);
    c.add(&inc);
    let b = c.take().unwrap();
    let (th, v) = (inc.dtheta.norm(), inc.dv.norm());
    assert!(b.coning.norm() < 1e-15 * th * th && b.sculling.norm() < 1e-15 * th * v);
    assert_eq!(c.pending(), 0);
}

/// A bad sample is rejected without touching the open block; a block completes every
/// `every` samples and `flush` takes a partial one.
#[test]
fn compensated_blocks_bookkeeping() {
    let sd = Strapdown::default();
    let earth = sd.earth;
    let mut m = SummedStrapdown::compensated(sd, 2);
    let s = NavState::at_rest(site(), Attitude::from_unit_quaternion(CONE.q(0.0)));
    let inc = CONE.increments(&earth, 0.0, 0.01);
    assert_eq!(m.push(&s, &inc).unwrap(), None);
    assert_eq!(m.pending(), 1);
    assert!(m.push(&s, &Increments { dt: 0.0, ..inc }).is_err());
    let nan = Increments {
        dv: Vector3::new(f64::NAN, 0.0, 0.0),
        ..inc
    };
    assert!(m.push(&s, &nan).is_err());
    assert_eq!(m.pending(), 1);
    let inc2 = CONE.increments(&earth, 0.01, 0.01);
    assert!(m.push(&s, &inc2).unwrap().is_some());
    assert_eq!(m.pending(), 0);
    assert_eq!(m.flush(&s).unwrap(), None);
    m.push(&s, &inc).unwrap();
    assert!(m.flush(&s).unwrap().is_some());
    assert_eq!(m.pending(), 0);
}
