//! Field-mode (unknown-attitude) Monte Carlo: biases drawn from the prior every run, NEES
//! of what each static method calls observable inside its χ² band, σ_heading never below
//! the white-noise floor. Small grid at 10 Hz (the statistics depend on the white-noise
//! densities and T, not the rate; 10 Hz keeps a cell of 60 runs × 600 s under a second).
//! The large grid is in docs/paper-reproduction.md (example `field_mc`).

use nalgebra::Vector3;
use taraz_imu::Grade;
use taraz_scenario::field::{
    field_cell, field_run, field_stats, tilt_heading_error, FieldCell, FieldCellStats, PriorLevel,
    FIELD_METHODS,
};
use taraz_sins::Attitude;

const RUNS: usize = 60;

/// Band probability for one check, Bonferroni-corrected for the number of checks so that
/// the whole test has a 5 % false-alarm rate when every σ is honest (the seeds are fixed,
/// so the outcome is deterministic; the correction is what makes a pass meaningful).
fn level_for(checks: usize) -> f64 {
    1.0 - 0.05 / checks as f64
}

fn cell(grade: Grade, prior: PriorLevel, duration: f64) -> FieldCell {
    FieldCell {
        grade,
        prior,
        duration,
        rate_hz: 10.0,
    }
}

/// Checks of one cell: attitude (joint, level, heading) and bias NEES inside the band, σ_ψ at or above the
/// ARW floor. Returns the list of failures (empty = pass).
fn check(st: &FieldCellStats, methods: &[&str]) -> Vec<String> {
    let mut bad = Vec::new();
    let c = &st.cell;
    let tag = format!("{} {} {:.0} s", c.grade.name(), c.prior.name(), c.duration);
    // ARW-only floor ARW/√T/(Ω cos L): the heading information of gyro means at rest; the
    // VRW term of heading_floor is the inertial-frame methods' (a static solution has no
    // heading information in the accelerometers) and is reported, not required.
    let s = c.scenario().unwrap();
    let arw_floor =
        s.noise.gyro_arw().max() / s.duration.sqrt() / (s.earth.omega_ie * s.position.lat.cos());
    for m in st
        .methods
        .iter()
        .filter(|m| methods.contains(&m.method.name()))
    {
        let name = m.method.name();
        if m.failures > 0 {
            bad.push(format!(
                "{tag} {name}: {} runs failed ({:?})",
                m.failures, m.first_failure
            ));
        }
        // the joint attitude NEES, its level and heading parts (a 3-dof mean hides one
        // component far off), the bias NEES
        for (what, stat) in [
            ("attitude", &m.attitude),
            ("level", &m.level),
            ("heading", &m.heading),
            ("bias", &m.bias),
        ] {
            if let Some(x) = stat {
                if !x.inside() {
                    bad.push(format!(
                        "{tag} {name}: {what} NEES {:.3} (dim {:.1}) outside [{:.3}, {:.3}]",
                        x.mean, x.dim, x.band.0, x.band.1
                    ));
                }
            }
        }
        // 1 % for T: the aligners' duration is (samples − 1)/rate or samples/rate
        if m.heading_sigma_min < 0.99 * arw_floor {
            bad.push(format!(
                "{tag} {name}: σ_ψ {:.3e} below the ARW floor {:.3e}",
                m.heading_sigma_min, arw_floor
            ));
        }
    }
    bad
}

fn grid(cells: &[(Grade, PriorLevel)], durations: &[f64], methods: &[&str]) -> Vec<String> {
    let checks = cells.len() * durations.len() * methods.len() * 5;
    let level = level_for(checks);
    let mut bad = Vec::new();
    for &(g, p) in cells {
        for &d in durations {
            let st = field_cell(cell(g, p, d), RUNS, 1, level).unwrap();
            // the attitude NEES must include the heading wherever the method claims it
            for m in &st.methods {
                if let (Some(a), Some(_)) = (m.attitude, m.heading) {
                    assert_eq!(
                        a.dim, 3.0,
                        "{:?}: heading claimed but not in the NEES",
                        m.method
                    );
                }
            }
            bad.extend(check(&st, methods));
        }
    }
    bad
}

/// The cells where the three static methods are honest today: navigation and tactical
/// grades at every prior (σ_ψ from 0.02° to 46°; above `HEADING_SIGMA_LIMIT` no method
/// claims the heading, and the fine methods report the horizontal gyro biases
/// unobservable), industrial MEMS at the tight and default priors (heading uniform), 120 s
/// and 600 s; industrial MEMS at the loose prior for the coarse and proposed methods (the
/// traditional EKF diverges there in 1-3 of 60 runs: `field_grid_known_failures`).
#[test]
fn field_grid_nees_inside_band() {
    use PriorLevel::*;
    let cells = [
        (Grade::Navigation, Tight),
        (Grade::Navigation, Default),
        (Grade::Navigation, Loose),
        (Grade::Tactical, Tight),
        (Grade::Tactical, Default),
        (Grade::Tactical, Loose),
        (Grade::IndustrialMems, Tight),
        (Grade::IndustrialMems, Default),
    ];
    let mut bad = grid(
        &cells,
        &[120.0, 600.0],
        &["coarse", "traditional", "proposed"],
    );
    bad.extend(grid(
        &[(Grade::IndustrialMems, Loose)],
        &[120.0, 600.0],
        &["coarse", "proposed"],
    ));
    assert!(bad.is_empty(), "{}", bad.join("\n"));
}

/// The field Monte Carlo counts what the report claims: at the tactical loose prior
/// (σ_ψ ≈ 46° > `HEADING_SIGMA_LIMIT`) no method claims the heading, so no heading NEES
/// is taken and the joint attitude NEES is over the tilt (2 dof); at the tight prior
/// (σ_ψ ≈ 1.4°) every method claims it (3 dof). Counting σ < 90° instead put the heading
/// NEES of all three methods at 1.21-1.23, on or above the band's edge (the error is not
/// Gaussian at 46°).
#[test]
fn field_mc_counts_only_claimed_components() {
    for (prior, dim) in [(PriorLevel::Loose, 2.0), (PriorLevel::Tight, 3.0)] {
        let st = field_cell(cell(Grade::Tactical, prior, 120.0), 20, 1, 0.95).unwrap();
        for m in &st.methods {
            assert_eq!(
                m.heading.is_some(),
                dim == 3.0,
                "{:?} {:?}",
                prior,
                m.method
            );
            assert_eq!(m.attitude.unwrap().dim, dim, "{:?} {:?}", prior, m.method);
        }
    }
}

/// Proposed method at small σ (navigation and tactical, tight prior): its step 2 moves
/// the nominal attitude without information in the unknown mode, so the attitude it
/// reports must be the start's (the step-2 attitude gave level NEES 2.8-2.9 on 2 dof,
/// joint 3.4-4.1 on 3, with the start's covariance). 200 runs per cell: the grid test's
/// Bonferroni band at 60 runs is too wide to see a 30 % excess.
#[test]
fn proposed_small_sigma_attitude_in_band() {
    let level = level_for(2 * 3);
    let mut bad = Vec::new();
    for g in [Grade::Navigation, Grade::Tactical] {
        let st = field_cell(cell(g, PriorLevel::Tight, 120.0), 200, 1, level).unwrap();
        let m = st
            .methods
            .iter()
            .find(|m| m.method.name() == "proposed")
            .unwrap();
        for (what, x) in [
            ("attitude", m.attitude),
            ("level", m.level),
            ("heading", m.heading),
        ] {
            let x = x.unwrap();
            if !x.inside() {
                bad.push(format!(
                    "{}: {what} NEES {:.3} outside [{:.3}, {:.3}]",
                    g.name(),
                    x.mean,
                    x.band.0,
                    x.band.1
                ));
            }
        }
    }
    assert!(bad.is_empty(), "{}", bad.join("\n"));
}

/// Vertical accelerometer bias on industrial MEMS (16 mg prior, level error ~1°): the
/// second-order level error g|δθ|²/2 is not in the linear covariance; without its term
/// (`vertical_accel_second_order_var`) a few runs with an estimated tilt near zero claim
/// σ = 0.2 mg against a 7 mg error (mean NEES 9.2 over 200 runs). One-sided: the term is
/// the unconditional second moment and comes out conservative (mean 0.69 on the
/// traditional vertical accelerometer bias, docs/paper-reproduction.md).
#[test]
fn industrial_vertical_accel_bias_not_overconfident() {
    let level = level_for(2);
    let st = field_cell(
        cell(Grade::IndustrialMems, PriorLevel::Default, 120.0),
        200,
        1,
        level,
    )
    .unwrap();
    for m in &st.methods[1..] {
        let b = m.bias.unwrap();
        assert!(
            b.mean <= b.band.1,
            "{:?}: bias NEES {:.3} (dim {:.1}) above {:.3}",
            m.method,
            b.mean,
            b.dim,
            b.band.1
        );
    }
}

/// The coarse method over every grid cell, industrial grade included (heading unknown
/// there: its σ reads ≥ 90° and leaves the NEES; the tilt stays checked).
#[test]
fn field_grid_coarse_everywhere() {
    let mut cells = Vec::new();
    for g in [Grade::Navigation, Grade::Tactical, Grade::IndustrialMems] {
        for p in PriorLevel::ALL {
            cells.push((g, p));
        }
    }
    let bad = grid(&cells, &[120.0], &["coarse"]);
    assert!(bad.is_empty(), "{}", bad.join("\n"));
    // gyro-bias prior 72-7200 °/h against Ω cos L = 12.4 °/h: the coarse heading is
    // uniform (error RMS ≈ π/√3), so its σ must read "unknown" (≥ 90°), not claim a value
    for p in PriorLevel::ALL {
        let st = field_cell(cell(Grade::IndustrialMems, p, 120.0), 5, 1, 0.95).unwrap();
        let coarse = &st.methods[0];
        assert!(
            coarse.heading.is_none(),
            "{:?}: heading claimed, σ_ψ min {:.2} rad",
            p,
            coarse.heading_sigma_min
        );
    }
}

/// The cell outside its band today (docs/paper-reproduction.md, field-mode grid, has the
/// numbers and causes): the traditional method on industrial MEMS at the loose prior
/// (7200 °/h, 160 mg), whose EKF diverges to a non-finite navigation state in 1-3 of 60
/// runs at 10 Hz (none of 200 at 100 Hz; a run that goes far off is flagged unreliable
/// by the NIS monitor and claims nothing). Run with `--ignored`.
#[test]
#[ignore = "traditional EKF divergence at a 7200 °/h prior, see docs/paper-reproduction.md"]
fn field_grid_known_failures() {
    let cells = [(Grade::IndustrialMems, PriorLevel::Loose)];
    let bad = grid(&cells, &[120.0, 600.0], &["traditional"]);
    assert!(bad.is_empty(), "{}", bad.join("\n"));
}

/// Why the biases must be drawn: with the biases fixed at zero (what the old unknown-mode
/// Monte Carlo did in effect, σ carrying a prior the truth does not follow), the bias
/// NEES falls far below its band — "conservative" is all it can say. The same statistics
/// with drawn biases sit inside (field_grid_nees_inside_band).
#[test]
fn fixed_biases_only_show_conservative() {
    let c = cell(Grade::Tactical, PriorLevel::Default, 120.0);
    let s = c.scenario().unwrap();
    let mut runs = Vec::new();
    for seed in 1..=RUNS as u64 {
        let zero = taraz_align::Priors {
            gyro_bias: 0.0,
            accel_bias: 0.0,
            ..s.priors
        };
        // true biases zero, the filters keep the cell's priors
        let r = taraz_scenario::field::field_run_with_draw(&s, seed, &zero).unwrap();
        assert_eq!(r.gyro_bias, Vector3::zeros());
        runs.push(r);
    }
    let st = field_stats(c, &s, &runs, 0.95);
    let trad = &st.methods[1];
    let b = trad.bias.unwrap();
    assert!(
        b.mean < b.band.0,
        "fixed biases: NEES {} not below {}",
        b.mean,
        b.band.0
    );
}

/// The tilt/heading split recovers a known tilt and a large heading error, where
/// −log(Ĉ Cᵀ) mixes the heading into the level components.
#[test]
fn tilt_heading_split_recovers_tilt_under_large_heading_error() {
    let truth = Attitude::from_euler(0.01, -0.02, 0.5);
    let tilt = Vector3::new(2e-3, -1e-3, 0.0);
    for psi in [0.0, 0.3, 2.0, 3.1, -2.5] {
        // Ĉ = exp(−[ε_t×]) exp(−[ψ e_D ×]) C
        let rz = nalgebra::Rotation3::new(Vector3::new(0.0, 0.0, -psi));
        let rt = nalgebra::Rotation3::new(-tilt);
        let est = rt.matrix() * rz.matrix() * truth.c_b_n();
        let e = tilt_heading_error(&est, &truth.c_b_n());
        assert!(
            (e[0] - tilt[0]).abs() < 1e-12 && (e[1] - tilt[1]).abs() < 1e-12,
            "ψ {psi}: {e}"
        );
        assert!((e[2] - psi).abs() < 1e-12, "ψ {psi}: {e}");
    }
}

/// Every method of the field set runs on one seed and the biases are drawn from the prior
/// (seeded: the same seed gives the same draw).
#[test]
fn field_run_draws_biases_from_the_prior() {
    let s = cell(Grade::Tactical, PriorLevel::Default, 30.0)
        .scenario()
        .unwrap();
    let a = field_run(&s, 7).unwrap();
    let b = field_run(&s, 7).unwrap();
    let c = field_run(&s, 8).unwrap();
    assert_eq!(a.gyro_bias, b.gyro_bias);
    assert_ne!(a.gyro_bias, c.gyro_bias);
    assert_eq!(a.outcomes.len(), FIELD_METHODS.len());
    // a 1 °/h prior draws ≈ 1 °/h biases: 200 draws' RMS within 15 % (χ²(600) spread 4 %)
    let mut ss = 0.0;
    for seed in 0..200 {
        ss += field_run_bias(&s, seed).norm_squared();
    }
    let rms = (ss / 600.0).sqrt();
    assert!((rms / s.priors.gyro_bias - 1.0).abs() < 0.15, "{rms}");
}

fn field_run_bias(s: &taraz_scenario::Scenario, seed: u64) -> Vector3<f64> {
    taraz_scenario::field::drawn_biases(s, seed).unwrap().1
}
