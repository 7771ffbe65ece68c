//! The unknown-attitude σ of the proposed method's step 1 and the heading rule, checked by
//! the field Monte Carlo (`taraz_scenario::field`: true biases drawn from the filter's own
//! prior every run, 10 Hz — the statistics depend on the white-noise densities and T,
//! not the rate). The full grid is in crates/taraz-scenario/tests/field_mc.rs and
//! docs/paper-reproduction.md.

use taraz_align::report::{Component, MethodReport, HEADING_SIGMA_LIMIT};
use taraz_imu::Grade;
use taraz_scenario::field::{field_cell, field_run, FieldCell, FieldMethodStats, PriorLevel};

fn cell(grade: Grade, prior: PriorLevel, duration: f64) -> FieldCell {
    FieldCell {
        grade,
        prior,
        duration,
        rate_hz: 10.0,
    }
}

fn proposed(
    grade: Grade,
    prior: PriorLevel,
    duration: f64,
    runs: usize,
    level: f64,
) -> FieldMethodStats {
    let st = field_cell(cell(grade, prior, duration), runs, 1, level).unwrap();
    st.methods
        .into_iter()
        .find(|m| m.method.name() == "proposed")
        .unwrap()
}

/// Navigation grade, loose prior (0.03 °/h, 250 µg), 600 s: the coarse tilt error
/// ε_E = −a_N/g rotates the Earth rate into the vertical gyro-bias samples,
/// δb_gD = −Ω cos L·a_N/g (0.0031 °/h at 1σ against ARW/√T = 0.0049 °/h). Without that
/// term in the step-1 fusion (`step1_leak`) the vertical gyro-bias NEES was 1.25 (10 Hz)
/// and 1.71 (100 Hz) over 200 runs; with it 0.92-1.03. 400 runs: the 95 % band of a
/// 1-dof mean is [0.87, 1.14].
#[test]
fn vertical_gyro_bias_carries_the_tilt_leak() {
    let m = proposed(Grade::Navigation, PriorLevel::Loose, 600.0, 400, 0.95);
    let c = m.bias_component[5].expect("vertical gyro bias claimed");
    assert_eq!(c.runs, 400);
    assert!(
        c.inside(),
        "gyro z NEES {:.3} outside [{:.3}, {:.3}]",
        c.mean,
        c.band.0,
        c.band.1
    );
}

/// Tactical grade, loose prior (10 °/h against Ω cos L = 12.4 °/h, start σ_ψ ≈ 46°):
/// the nav-horizontal gyro-bias error Ω cos L (cos δψ − 1, sin δψ) leaks into the
/// vertical body gyro through the body tilt; with the second moments of a *uniform*
/// heading (1.5, 0.5) its NEES was 0.60 at 600 s, with those of δψ ~ N(0, σ_ψ²)
/// (`heading_error_moments`: 0.19, 0.36 at 46°) 1.02-1.17. 400 runs, two durations:
/// Bonferroni-corrected band.
#[test]
fn vertical_gyro_bias_at_a_large_heading_sigma_in_band() {
    for d in [120.0, 600.0] {
        let m = proposed(Grade::Tactical, PriorLevel::Loose, d, 400, 1.0 - 0.05 / 2.0);
        let c = m.bias_component[5].expect("vertical gyro bias claimed");
        assert!(
            c.inside(),
            "{d} s: gyro z NEES {:.3} outside [{:.3}, {:.3}]",
            c.mean,
            c.band.0,
            c.band.1
        );
    }
}

/// Industrial MEMS, loose prior (160 mg: coarse tilt error σ_t = 9° per axis, 4× the
/// body's 2.2° tilt): the horizontal Earth-rate error leaks into the vertical body gyro
/// through the *true* tilt, which the coarse tilt overestimates, E|ĉ_h|² = |c_h|² + 2σ_t².
/// Counting |ĉ_h|² (the tilt error's own leak Ω cos L·σ_t already in the step-1 fusion)
/// gave NEES 0.40; the unbiased |ĉ_h|² − 2σ_t² (clamped at 0, which keeps it
/// conservative here) 0.62. Not over-confident (upper band) and not more than 2×
/// conservative: the remaining gap is the clamp (docs/paper-reproduction.md).
#[test]
fn vertical_gyro_bias_tilt_not_counted_twice() {
    let m = proposed(Grade::IndustrialMems, PriorLevel::Loose, 600.0, 200, 0.95);
    let c = m.bias_component[5].expect("vertical gyro bias claimed");
    assert!(
        c.mean <= c.band.1 && c.mean >= 0.5,
        "gyro z NEES {:.3} (band [{:.3}, {:.3}])",
        c.mean,
        c.band.0,
        c.band.1
    );
}

/// One heading rule for every method: at σ_ψ ≈ 46° (tactical, loose prior) no method
/// claims the heading — no value and no σ in the report — and the verdict says why; at
/// σ_ψ ≈ 1.4° (tactical, tight) every method claims it with its σ.
#[test]
fn heading_above_the_limit_is_not_claimed_by_any_method() {
    for (prior, claimed) in [(PriorLevel::Loose, false), (PriorLevel::Tight, true)] {
        let s = cell(Grade::Tactical, prior, 120.0).scenario().unwrap();
        let run = field_run(&s, 3).unwrap();
        let mut cfg = s.config(3);
        cfg.mode = taraz_align::Mode::UnknownAttitude;
        for o in &run.outcomes {
            let o = o.as_ref().unwrap();
            let rep = MethodReport::new(&o.result, &cfg);
            let sig = rep.attitude_sigma();
            assert!(sig[0].is_some() && sig[1].is_some());
            assert_eq!(sig[2].is_some(), claimed, "{:?}", o.result.method);
            assert_eq!(rep.attitude()[2].is_some(), claimed);
            assert_eq!(rep.heading_unclaimed().is_none(), claimed);
            if !claimed {
                assert!(rep.euler_sigma[2] > HEADING_SIGMA_LIMIT);
                let v = rep
                    .verdicts
                    .iter()
                    .find(|v| v.component == Component::Heading)
                    .unwrap();
                assert!(
                    v.reason.to_string().starts_with("unobservable"),
                    "{}",
                    v.reason
                );
            }
        }
    }
}

/// The proposed method's bias estimate is the posterior mean that goes with its
/// covariance, for every component, claimed or not: at the navigation tight prior
/// (0.0003 °/h against ARW/√T = 0.011 °/h after 120 s) the raw step-1 means of the
/// unclaimed gyro biases are ≈ 30 σ off (NEES 10³ on gyro x); the posterior mean shrinks
/// them to the prior. 100 runs, 6 components: Bonferroni-corrected 1-dof bands.
#[test]
fn proposed_bias_estimate_goes_with_its_covariance() {
    let s = cell(Grade::Navigation, PriorLevel::Tight, 120.0)
        .scenario()
        .unwrap();
    let runs = 100;
    let mut nees = [0.0; 6];
    for seed in 1..=runs {
        let r = field_run(&s, seed).unwrap();
        let o = r.outcomes[2].as_ref().unwrap();
        assert_eq!(o.result.method.name(), "proposed");
        for (i, n) in nees.iter_mut().enumerate() {
            let (est, tru) = if i < 3 {
                (o.result.accel_bias[i], r.accel_bias[i])
            } else {
                (o.result.gyro_bias[i - 3], r.gyro_bias[i - 3])
            };
            *n += (est - tru).powi(2) / o.result.bias_cov[(i, i)] / runs as f64;
        }
    }
    let p = 0.05 / 6.0 / 2.0;
    let q = |p: f64| taraz_filter::chi2_quantile(p, runs as f64).unwrap() / runs as f64;
    let (lo, hi) = (q(p), q(1.0 - p));
    for (i, n) in nees.iter().enumerate() {
        assert!(
            *n >= lo && *n <= hi,
            "component {i}: NEES {n:.3} outside [{lo:.3}, {hi:.3}]"
        );
    }
}
