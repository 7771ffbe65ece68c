//! The aligners' answers against the truth on short simulated runs: what each piece of the
//! composition must get right (bias means and compensation, mechanisation, measurements,
//! injection). Each check is a χ² statement with its quantile, so a sign flip anywhere in
//! the chain (bias compensation, C_n^b g^n of eq. 23, an injection sign) fails it by
//! orders of magnitude while an honest run fails it with probability ≈ 1e-4 per check.

use taraz_align::{align_both, AlignResult};
use taraz_filter::chi2_quantile;
use taraz_scenario::{Scenario, ScenarioMode};

fn short(duration: f64, mode: ScenarioMode) -> Scenario {
    let mut s = Scenario::paper();
    s.duration = duration;
    s.mode = mode;
    s
}

/// Upper bound of the mean NIS over `updates` updates of `dof` components: the 1 − 1e-4
/// quantile of χ²(dof·updates)/updates. Only the upper side is a test: the position fix
/// and the reference attitude are exact in the simulation (their stated noise, 0.1 m and
/// 0.01″, is not realised), so their NIS share sits below χ² by construction.
fn nis_upper(dof: usize, updates: usize) -> f64 {
    let k = (dof * updates) as f64;
    chi2_quantile(1.0 - 1e-4, k).unwrap() / updates as f64
}

fn check(name: &str, r: &AlignResult, s: &Scenario) {
    let d = &r.diagnostics;
    let hi = nis_upper(d.nis_dof, d.updates);
    assert!(
        d.nis_mean < hi,
        "{name}: mean NIS {} above {hi} ({} dof)",
        d.nis_mean,
        d.nis_dof
    );
    let (nees, dim) = r
        .bias_nees(&s.accel_bias, &s.gyro_bias)
        .expect("observable biases");
    let q = chi2_quantile(1.0 - 1e-4, dim as f64).unwrap();
    assert!(nees < q, "{name}: bias NEES {nees} ≥ {q} ({dim} dof)");
    let (nees, dim) = r
        .attitude
        .nees(&s.truth(), std::f64::consts::FRAC_PI_2)
        .expect("attitude NEES");
    let q = chi2_quantile(1.0 - 1e-4, dim as f64).unwrap();
    assert!(nees < q, "{name}: attitude NEES {nees} ≥ {q} ({dim} dof)");
}

/// Known attitude (the paper's calibration set-up), tactical grade, 60 s, three seeds.
#[test]
fn known_attitude_runs_are_consistent() {
    let s = short(
        60.0,
        ScenarioMode::KnownAttitude {
            sigma: 1e-5,
            offset: nalgebra::Vector3::zeros(),
        },
    );
    for seed in [1, 2, 3] {
        let (t, p) = align_both(s.stream(seed).unwrap(), &s.config(seed)).unwrap();
        check("traditional", &t, &s);
        check("proposed", &p, &s);
    }
}

/// Unknown attitude, tactical grade: the observable bias components and the attitude
/// (heading included: its σ carries the east gyro bias prior) cover the truth.
#[test]
fn unknown_attitude_runs_are_consistent() {
    let s = short(120.0, ScenarioMode::UnknownAttitude);
    for seed in [4, 5] {
        let (t, p) = align_both(s.stream(seed).unwrap(), &s.config(seed)).unwrap();
        for (name, r) in [("traditional", &t), ("proposed", &p)] {
            let (nees, dim) = r
                .bias_nees(&s.accel_bias, &s.gyro_bias)
                .expect("observable");
            let q = chi2_quantile(1.0 - 1e-4, dim as f64).unwrap();
            assert!(nees < q, "{name}: bias NEES {nees} ≥ {q} ({dim} dof)");
            let (nees, dim) = r.attitude.nees(&s.truth(), 1.0).expect("attitude");
            let q = chi2_quantile(1.0 - 1e-4, dim as f64).unwrap();
            assert!(nees < q, "{name}: attitude NEES {nees} ≥ {q} ({dim} dof)");
        }
    }
}

/// Issue "honest σ": a white-noise-only tactical log with a tight gyro-bias prior. The
/// heading cannot be known better than the white-noise floor
/// σ_ψ = √(ARW²/T + (4 VRW/(g T^1.5))²)/(Ω cos L) (≈ 1.8° here), so every method's heading
/// σ is at least (0.99×) that floor and its error within 4σ on each seed (before: the
/// fine aligners reported ≈ 0.07° from the prior alone, errors of 20-60σ).
#[test]
fn heading_sigma_respects_the_white_noise_floor() {
    use taraz_align::{align_methods, AlignConfig, Method, Mode, Priors};
    use taraz_imu::units::{DEG_PER_H, DEG_PER_SQRT_H, MICRO_G, MPS_PER_SQRT_H};
    use taraz_imu::{sim::Scenario as Sim, ImuErrorSpec};
    use taraz_sins::Attitude;
    let site = taraz_earth::Geodetic::from_degrees(34.246, 58.0, 380.0);
    let truth = Attitude::from_euler_degrees(0.36, 0.92, 90.66);
    let (arw, vrw) = (0.138, 0.2);
    let noise =
        taraz_align::config::white_noise(arw * DEG_PER_SQRT_H, vrw * MPS_PER_SQRT_H).unwrap();
    let mut cfg = AlignConfig::new(site, Mode::UnknownAttitude, noise);
    cfg.priors = Priors {
        accel_bias: 100.0 * MICRO_G,
        gyro_bias: 0.01 * DEG_PER_H,
        velocity: 0.01,
    };
    let t = 449.0;
    let g = cfg.earth.gravity(site.lat, site.height);
    let wh = cfg.earth.omega_ie * site.lat.cos();
    let (a, v) = (arw * DEG_PER_SQRT_H, vrw * MPS_PER_SQRT_H);
    let floor = (a * a / t + (4.0 * v / (g * t.powf(1.5))).powi(2)).sqrt() / wh;
    for seed in 1..=4 {
        let log = Sim::new(
            site,
            truth,
            t,
            100.0,
            ImuErrorSpec::white_noise(arw, vrw),
            seed,
        )
        .run()
        .unwrap();
        let res = align_methods(log.samples.iter(), &cfg, &Method::STATIC).unwrap();
        for r in res {
            let r = r.unwrap();
            let s = r.attitude.sigma()[2];
            let e = r.attitude.error_against(&truth)[2];
            assert!(
                s >= 0.99 * floor,
                "{:?}: heading σ {s} < floor {floor}",
                r.method
            );
            assert!(
                e.abs() < 4.0 * s,
                "{:?} seed {seed}: error {e} vs σ {s}",
                r.method
            );
        }
    }
}

/// The consistency monitor: a run whose noise model fits has no warnings and its mean NIS
/// inside (or, with the exact pseudo-measurements, below) its band; the same data with the
/// filter told a 10× smaller white noise warn `nis-high`.
#[test]
fn monitor_flags_a_misfit() {
    use taraz_align::{align, Method};
    let s = short(
        60.0,
        ScenarioMode::KnownAttitude {
            sigma: 1e-5,
            offset: nalgebra::Vector3::zeros(),
        },
    );
    let cfg = s.config(7);
    for m in [Method::Traditional, Method::Proposed] {
        let r = align(s.stream(7).unwrap(), &cfg, m).unwrap();
        assert!(r.warnings().is_empty(), "{m:?}: {:?}", r.warnings());
        let c = r.diagnostics.consistency;
        assert!(
            c.innovation_pairs > 100,
            "{m:?}: {} pairs",
            c.innovation_pairs
        );
        assert!(
            c.whiteness_lag1.abs() < c.whiteness_bound(),
            "{m:?}: ρ₁ {}",
            c.whiteness_lag1
        );
        let mut tight = cfg.clone();
        tight.noise = taraz_align::config::white_noise(
            cfg.noise.gyro_arw().max() / 10.0,
            cfg.noise.accel_vrw().max() / 10.0,
        )
        .unwrap();
        let r = align(s.stream(7).unwrap(), &tight, m).unwrap();
        let w = r.warnings();
        assert!(w.iter().any(|w| w.code == "nis-high"), "{m:?}: {w:?}");
    }
    // (a swaying log forced through the static aligner is *not* a misfit when the sensor
    // sits at the rotation centre: velocity stays zero and the mechanisation follows the
    // rotation — the detector, not the monitor, is what refuses it)
}
