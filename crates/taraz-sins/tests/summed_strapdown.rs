//! `SummedStrapdown`: exact equivalence with `Strapdown` for `every = 1`, and the at-rest
//! hold over an hour at 100 Hz with `every = 10`.

use nalgebra::Vector3;
use taraz_earth::{Earth, Geodetic};
use taraz_sins::{
    stationary_sensor_outputs, Attitude, Increments, MechanisationError, NavState, Strapdown,
    SummedStrapdown,
};

fn pos() -> Geodetic {
    Geodetic::from_degrees(34.35, 58.68, 1000.0)
}

/// Horizontal and vertical position differences in metres.
fn pos_err(earth: &Earth, a: &Geodetic, b: &Geodetic) -> (f64, f64) {
    let (m, n) = earth.radii(a.lat);
    let dn = (b.lat - a.lat) * (m + a.height);
    let de = (b.lon - a.lon) * (n + a.height) * a.lat.cos();
    (dn.hypot(de), (b.height - a.height).abs())
}

/// Non-constant increments (a wobbling, accelerating body), so coning/sculling matter.
fn moving_increments(n: usize) -> Vec<Increments> {
    (0..n)
        .map(|k| {
            let t = k as f64 * 0.01;
            Increments {
                dtheta: Vector3::new(0.02 * (3.0 * t).sin(), 0.01 * (5.0 * t).cos(), 0.003) * 0.01,
                dv: Vector3::new(0.5 * t.cos(), 0.2, -9.8 + 0.1 * (2.0 * t).sin()) * 0.01,
                dt: 0.01,
            }
        })
        .collect()
}

#[test]
fn every_one_is_exactly_strapdown() {
    let sd = Strapdown::default();
    let s0 = NavState::at_rest(pos(), Attitude::from_euler(0.1, -0.2, 2.0));
    let incs = moving_increments(500);
    let reference = sd.run_increments(&s0, &incs).unwrap();
    let mut summed = SummedStrapdown::new(sd, 1);
    let mut s = s0;
    for inc in &incs {
        s = summed
            .push(&s, inc)
            .unwrap()
            .expect("every sample completes a block");
    }
    assert_eq!(s, reference);
    assert_eq!(summed.flush(&s).unwrap(), None);
}

#[test]
fn blocks_complete_every_n_samples_and_flush_takes_the_rest() {
    let sd = Strapdown::default();
    let s0 = NavState::at_rest(pos(), Attitude::identity());
    let incs = moving_increments(25);
    let mut summed = SummedStrapdown::new(sd, 10);
    let mut s = s0;
    let mut completed = 0;
    for (k, inc) in incs.iter().enumerate() {
        if let Some(next) = summed.push(&s, inc).unwrap() {
            s = next;
            completed += 1;
            assert_eq!(k % 10, 9);
        }
    }
    assert_eq!((completed, summed.pending()), (2, 5));
    // the two full blocks are one step each on the summed increments
    let sum = |r: std::ops::Range<usize>| {
        incs[r].iter().fold(
            Increments {
                dtheta: Vector3::zeros(),
                dv: Vector3::zeros(),
                dt: 0.0,
            },
            |a, b| Increments {
                dtheta: a.dtheta + b.dtheta,
                dv: a.dv + b.dv,
                dt: a.dt + b.dt,
            },
        )
    };
    let (b0, b1, b2) = (sum(0..10), sum(10..20), sum(20..25));
    let expect = sd.run_increments(&s0, &[b0, b1]).unwrap();
    assert!((s.v_n - expect.v_n).amax() < 1e-15 && s.attitude.angle_to(&expect.attitude) < 1e-15);
    let flushed = summed.flush(&s).unwrap().expect("5 samples pending");
    let expect = sd.step_increments(&expect, &b2, Some(&b1)).unwrap();
    assert!((flushed.v_n - expect.v_n).amax() < 1e-15);
    assert_eq!(summed.pending(), 0);
    // bad samples are rejected without touching the open block
    assert!(summed.push(&s, &Increments { dt: 0.0, ..incs[0] }).is_err());
    let nan = Increments {
        dv: Vector3::new(f64::NAN, 0.0, 0.0),
        ..incs[0]
    };
    assert_eq!(
        summed.push(&s, &nan),
        Err(MechanisationError::NonFiniteInput)
    );
    assert_eq!(summed.pending(), 0);
}

/// One hour at 100 Hz at rest, `every = 10`: 36 000 steps of 0.1 s. At rest the block's
/// sub-increments are parallel, so the dropped intra-block coning/sculling is exactly 0 and
/// only rounding remains, as for `Strapdown` at 10 Hz (tests/mechanisation.rs, same bounds:
/// ~1e-16 relative per step, amplified by the vertical channel, e-folding ≈ 570 s, and the
/// Schuler loop): 1e-3 m horizontal, 1e-2 m vertical, 1e-6 m/s, 1e-8°. Summing 10 equal
/// increments differs from the 10 Hz increment by a few ulps, i.e. a rounding-level input
/// error. It must also agree with per-sample `Strapdown` at 100 Hz within the same bounds.
#[test]
fn at_rest_for_an_hour_at_100_hz_every_10() {
    let earth = Earth::default();
    let att = Attitude::from_euler_degrees(-10.0, 20.0, 219.0);
    let s0 = NavState::at_rest(pos(), att);
    let (f, w) = stationary_sensor_outputs(&earth, &pos(), &att);
    let inc = Increments::from_rates(&f, &w, 0.01);
    let sd = Strapdown::new(earth);
    let mut summed = SummedStrapdown::new(sd, 10);
    let (mut s, mut per_sample) = (s0, s0);
    let mut prev: Option<Increments> = None;
    let mut steps = 0;
    for _ in 0..360_000 {
        if let Some(next) = summed.push(&s, &inc).unwrap() {
            s = next;
            steps += 1;
        }
        per_sample = sd
            .step_increments(&per_sample, &inc, prev.as_ref())
            .unwrap();
        prev = Some(inc);
    }
    assert_eq!(steps, 36_000);
    for (name, x) in [("summed", &s), ("per-sample", &per_sample)] {
        let (dh, dv) = pos_err(&earth, &s0.pos, &x.pos);
        let ang = x.attitude.angle_to(&att).to_degrees();
        println!(
            "{name}: dh {dh:e} m, dv {dv:e} m, v {:e} m/s, att {ang:e}°",
            x.v_n.amax()
        );
        assert!(dh < 1e-3 && dv < 1e-2, "{name}: {dh} {dv}");
        assert!(x.v_n.amax() < 1e-6, "{name}: {:?}", x.v_n);
        assert!(ang < 1e-8, "{name}: {ang}°");
    }
    let (dh, dv) = pos_err(&earth, &per_sample.pos, &s.pos);
    assert!(dh < 1e-3 && dv < 1e-2);
}
