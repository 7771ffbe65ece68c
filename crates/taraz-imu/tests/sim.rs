//! Simulator tests: analytic truth, noise statistics, exact discretisation, determinism.

use nalgebra::{Matrix3, Vector3};
use taraz_earth::{normal_gravity, Earth, Geodetic, OMEGA_IE};
use taraz_filter::chi2_quantile;
use taraz_imu::sim::{right_jacobian, Scenario, SensorNoise, Sway, Vibration};
use taraz_imu::spec::units::{DEG, DEG_PER_H, MICRO_G};
use taraz_imu::{GaussMarkov, ImuErrorSpec, SensorErrors};
use taraz_sins::{so3_log, Attitude};

fn pos() -> Geodetic {
    Geodetic::from_degrees(35.7, 51.4, 1200.0)
}

/// C_b^n = Rz(ψ) Ry(θ) Rx(φ), written out independently of taraz-sins.
fn c_b_n(roll: f64, pitch: f64, yaw: f64) -> Matrix3<f64> {
    let (sr, cr) = roll.sin_cos();
    let (sp, cp) = pitch.sin_cos();
    let (sy, cy) = yaw.sin_cos();
    let rz = Matrix3::new(cy, -sy, 0.0, sy, cy, 0.0, 0.0, 0.0, 1.0);
    let ry = Matrix3::new(cp, 0.0, sp, 0.0, 1.0, 0.0, -sp, 0.0, cp);
    let rx = Matrix3::new(1.0, 0.0, 0.0, 0.0, cr, -sr, 0.0, sr, cr);
    rz * ry * rx
}

#[test]
fn error_free_mean_equals_analytic_outputs() {
    let (r, p, y) = (2.0 * DEG, -3.0 * DEG, 130.0 * DEG);
    let sc = Scenario::new(
        pos(),
        Attitude::from_euler(r, p, y),
        10.0,
        100.0,
        ImuErrorSpec::ideal(),
        1,
    );
    let log = sc.run().unwrap();
    assert_eq!(log.len(), 1000);
    let c_n_b = c_b_n(r, p, y).transpose();
    let lat = pos().lat;
    let g_n = Vector3::new(0.0, 0.0, normal_gravity(lat, pos().height));
    let w_ie_n = Vector3::new(OMEGA_IE * lat.cos(), 0.0, -OMEGA_IE * lat.sin());
    let f_expected = -(c_n_b * g_n);
    let w_expected = c_n_b * w_ie_n;
    // Only rounding separates the two: the mean of 1000 equal terms is exact to ~1000 ulp
    // (relative 1.1e-13), so a relative bound of 1e-12.
    assert!((log.mean_accel().unwrap() - f_expected).norm() < 1e-12 * f_expected.norm());
    assert!((log.mean_gyro().unwrap() - w_expected).norm() < 1e-12 * w_expected.norm());
}

#[test]
fn white_noise_std_matches_spec_within_chi2_bound() {
    let arw = 0.05;
    let vrw = 0.05;
    let spec = ImuErrorSpec::white_noise(arw, vrw);
    let rate = 200.0;
    let n = 100_000;
    let sc = Scenario::new(
        pos(),
        Attitude::from_euler(0.01, 0.02, 1.0),
        n as f64 / rate,
        rate,
        spec.clone(),
        7,
    );
    let (_, f0, w0) = sc.truth(0.0);
    let log = sc.run().unwrap();
    assert_eq!(log.len(), n);
    let dt = 1.0 / rate;
    let nu = (n - 1) as f64;
    // Two-sided bound at total probability 1e-6 per axis: s²/σ² ∈ [χ²_lo, χ²_hi]/ν.
    let (lo, hi) = (
        chi2_quantile(0.5e-6, nu).unwrap() / nu,
        chi2_quantile(1.0 - 0.5e-6, nu).unwrap() / nu,
    );
    for (sensor, sigma, truth) in [
        ("gyro", spec.gyro.white / dt.sqrt(), w0),
        ("accel", spec.accel.white / dt.sqrt(), f0),
    ] {
        for k in 0..3 {
            let x: Vec<f64> = log
                .samples
                .iter()
                .map(|s| if sensor == "gyro" { s.gyro[k] } else { s.accel[k] } - truth[k])
                .collect();
            let m = x.iter().sum::<f64>() / n as f64;
            let s2 = x.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / nu;
            let ratio = s2 / (sigma * sigma);
            assert!(
                ratio > lo && ratio < hi,
                "{sensor}[{k}]: s²/σ² = {ratio}, bound [{lo}, {hi}]"
            );
            // The mean is N(0, σ²/n): 5σ bound.
            assert!(
                m.abs() < 5.0 * sigma / (n as f64).sqrt(),
                "{sensor}[{k}] mean {m}"
            );
        }
    }
}

#[test]
fn gauss_markov_autocorrelation_matches_exponential() {
    let tau_c = 0.2; // s
    let dt = 0.01; // 20 samples per correlation time
    let spec = SensorErrors {
        bias_instability: Some(GaussMarkov {
            sigma: 1.0,
            tau: tau_c,
        }),
        ..SensorErrors::IDEAL
    };
    let n = 200_000usize;
    let mut gen = SensorNoise::new(&spec, dt, 99, 0).unwrap();
    let zero = Vector3::zeros();
    let xs: Vec<Vector3<f64>> = (0..n).map(|_| gen.apply(&zero)).collect();
    let a = (-dt / tau_c).exp();
    for axis in 0..3 {
        let x: Vec<f64> = xs.iter().map(|v| v[axis]).collect();
        let m = x.iter().sum::<f64>() / n as f64;
        let c0 = x.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / n as f64;
        // Stationary variance σ² = 1: the variance estimate of an AR(1) series has relative
        // sd √(2(1+a²)/(n(1−a²))) ≈ 0.0325; 5 sd bound.
        let sd_var = (2.0 * (1.0 + a * a) / (n as f64 * (1.0 - a * a))).sqrt();
        assert!(
            (c0 - 1.0).abs() < 5.0 * sd_var,
            "axis {axis}: variance {c0}"
        );
        for lag in [10usize, 20, 40] {
            let ck = (0..n - lag)
                .map(|i| (x[i] - m) * (x[i + lag] - m))
                .sum::<f64>()
                / n as f64;
            let rho = ck / c0;
            let expect = (-(lag as f64) * dt / tau_c).exp();
            // Bartlett's variance of the sample autocorrelation of an AR(1) process:
            // var ρ̂_k ≈ [(1 + a²)(1 − a^{2k})/(1 − a²) − 2k a^{2k}] / n; 5 sd bound.
            let a2k = a.powi(2 * lag as i32);
            let var =
                ((1.0 + a * a) * (1.0 - a2k) / (1.0 - a * a) - 2.0 * lag as f64 * a2k) / n as f64;
            assert!(
                (rho - expect).abs() < 5.0 * var.sqrt(),
                "axis {axis} lag {lag}: rho {rho} vs {expect} (sd {})",
                var.sqrt()
            );
        }
    }
}

#[test]
fn random_walk_variance_grows_linearly() {
    // b_k = K √dt Σ w: Var(b_k) = K² k dt; check over 400 independent runs at k = 1000.
    let k_rw = 2.0;
    let dt = 0.01;
    let spec = SensorErrors {
        random_walk: k_rw,
        ..SensorErrors::IDEAL
    };
    let runs = 400;
    let steps = 1000;
    let mut acc = 0.0;
    for seed in 0..runs {
        let mut gen = SensorNoise::new(&spec, dt, seed, 0).unwrap();
        for _ in 0..steps {
            gen.apply(&Vector3::zeros());
        }
        acc += gen.current_bias().norm_squared();
    }
    let var = acc / (3.0 * runs as f64);
    let expect = k_rw * k_rw * steps as f64 * dt;
    // 1200 squared normals: the ratio has sd √(2/1200) = 0.041; 5 sd bound.
    assert!(
        (var / expect - 1.0).abs() < 5.0 * (2.0f64 / 1200.0).sqrt(),
        "{var} vs {expect}"
    );
}

#[test]
fn same_seed_same_bits_and_pinned_values() {
    let spec = ImuErrorSpec::tactical();
    let sc = Scenario::new(
        pos(),
        Attitude::from_euler(0.0, 0.0, 0.5),
        1.0,
        100.0,
        spec,
        2024,
    );
    let a = sc.run().unwrap();
    let b: Vec<_> = sc.iter().unwrap().collect();
    assert_eq!(a.samples, b, "batch and streaming must agree bit for bit");
    let mut other = sc.clone();
    other.seed = 2025;
    assert_ne!(a.samples, other.run().unwrap().samples);

    // Pinned: white noise N = 1 at dt = 1 (σ = 1) from seed 42 — ChaCha12 stream 1 +
    // StandardNormal. A change here means the output is no longer reproducible.
    let mut gen = SensorNoise::new(&SensorErrors::white_only(1.0), 1.0, 42, 0).unwrap();
    let v0 = gen.apply(&Vector3::zeros());
    let v1 = gen.apply(&Vector3::zeros());
    let pinned: [f64; 6] = PINNED;
    let got = [v0.x, v0.y, v0.z, v1.x, v1.y, v1.z];
    for (g, p) in got.iter().zip(pinned.iter()) {
        assert_eq!(g.to_bits(), p.to_bits(), "got {got:?}");
    }
}

const PINNED: [f64; 6] = [
    -0.7547059462109226,
    -0.10641773100742762,
    -1.7897253985398256,
    0.7873255859924121,
    -0.5521348156443341,
    -0.8408624546080965,
];

#[test]
fn turn_on_bias_and_scale_factor_are_applied() {
    let mut spec = ImuErrorSpec::ideal()
        .with_gyro_bias(Vector3::new(2.0, 1.5, 2.5) * DEG_PER_H)
        .with_accel_bias(Vector3::new(250.0, -200.0, -250.0) * MICRO_G);
    spec.accel.scale_factor = Vector3::new(1e-3, 0.0, -2e-3);
    spec.gyro.bias_sigma = 1.0 * DEG_PER_H;
    let sc = Scenario::new(
        pos(),
        Attitude::from_euler(0.1, -0.05, 2.0),
        1.0,
        50.0,
        spec.clone(),
        3,
    );
    let it = sc.iter().unwrap();
    let on = it.turn_on();
    let (_, f, w) = sc.truth(0.0);
    let log = sc.run().unwrap();
    let s = log.samples[10];
    // Exact model: measured = (1 + s) ⊙ true + b; only rounding differs.
    let f_exp = f + f.component_mul(&spec.accel.scale_factor) + spec.accel.bias;
    assert!((s.accel - f_exp).norm() < 1e-13);
    assert!((s.gyro - (w + on.gyro_bias)).norm() < 1e-18);
    // The turn-on draw is bias + σ·N(0,1): it differs from the fixed bias (σ > 0).
    assert!((on.gyro_bias - spec.gyro.bias).norm() > 0.0);
}

#[test]
fn sway_rates_are_the_derivative_of_the_attitude() {
    let sway = Sway {
        amplitude: Vector3::new(0.02, 0.015, 0.01),
        period: Vector3::new(3.0, 4.0, 5.0),
        phase: Vector3::new(0.1, 0.7, 1.3),
        window: None,
    };
    let mut sc = Scenario::new(
        pos(),
        Attitude::from_euler(0.1, 0.2, 0.3),
        1.0,
        100.0,
        ImuErrorSpec::ideal(),
        0,
    );
    sc = sc.with_sway(sway).with_sway(Sway::burst(
        Vector3::new(0.01, 0.0, 0.0),
        Vector3::new(1.0, 1.0, 1.0),
        0.5,
        2.5,
    ));
    let earth = Earth::default();
    for &t in &[0.37, 1.1, 1.9, 2.4] {
        let h = 1e-4;
        let (a0, _, _) = sc.truth(t - h);
        let (a1, _, _) = sc.truth(t + h);
        let (att, f, w) = sc.truth(t);
        // ω_nb^b from the attitude: log(C(t−h)ᵀ C(t+h)) / 2h, error O(h² ω³) ≈ 1e-10.
        let w_nb = so3_log(&(a0.c_b_n().transpose() * a1.c_b_n())).unwrap() / (2.0 * h);
        let w_ie_b = att.c_n_b() * earth.omega_ie_n(pos().lat);
        assert!(
            (w - w_ie_b - w_nb).norm() < 1e-8,
            "t = {t}: {}",
            (w - w_ie_b - w_nb).norm()
        );
        let f_exp = -(att.c_n_b() * earth.gravity_n(&pos()));
        assert!((f - f_exp).norm() < 1e-12);
    }
    // The right Jacobian is the identity at zero and matches J_r ≈ I − [θ×]/2 to first order.
    let th = Vector3::new(1e-3, -2e-3, 0.5e-3);
    let jr = right_jacobian(&th);
    let lin = Matrix3::identity() - taraz_sins::skew(&th) * 0.5;
    // Remainder: c₂[θ×]² with c₂ ≤ 1/6 and ‖[θ×]²‖_F ≤ √2|θ|², plus |θ|⁴/24: < 0.25 |θ|².
    assert!((jr - lin).norm() < 0.25 * th.norm_squared());
    assert!((jr - lin).norm() > 0.0);
}

#[test]
fn vibration_has_the_requested_rms_and_zero_mean() {
    let vib = Vibration::new(0.1, 0.01, 5.0, 20.0);
    let sc = Scenario::new(
        pos(),
        Attitude::identity(),
        100.0,
        200.0,
        ImuErrorSpec::ideal(),
        5,
    )
    .with_vibration(vib);
    let (_, f0, w0) = sc.truth(0.0);
    let log = sc.run().unwrap();
    let n = log.len() as f64;
    for k in 0..3 {
        let ms_a = log
            .samples
            .iter()
            .map(|s| (s.accel[k] - f0[k]).powi(2))
            .sum::<f64>()
            / n;
        let ms_g = log
            .samples
            .iter()
            .map(|s| (s.gyro[k] - w0[k]).powi(2))
            .sum::<f64>()
            / n;
        // 16 sinusoids of random frequency: the mean square over 100 s (≥ 500 periods)
        // equals K a²/2 up to cross terms of relative size ~1/(2π Δf T) < 1 %, plus the
        // random draw of frequencies (distinct frequencies ⇒ no systematic error); 10 %.
        assert!(
            (ms_a.sqrt() / 0.1 - 1.0).abs() < 0.1,
            "accel rms {}",
            ms_a.sqrt()
        );
        assert!(
            (ms_g.sqrt() / 0.01 - 1.0).abs() < 0.1,
            "gyro rms {}",
            ms_g.sqrt()
        );
    }
}

#[test]
fn bad_scenarios_are_errors() {
    let mut sc = Scenario::new(
        pos(),
        Attitude::identity(),
        10.0,
        0.0,
        ImuErrorSpec::ideal(),
        0,
    );
    assert!(sc.run().is_err());
    sc.rate_hz = 100.0;
    sc.duration = f64::NAN;
    assert!(sc.run().is_err());
    sc.duration = 1.0;
    sc.errors.gyro.white = -1.0;
    assert!(sc.run().is_err());
    sc.errors = ImuErrorSpec::ideal();
    sc.sway.push(Sway::new(
        Vector3::new(0.1, 0.1, 0.1),
        Vector3::new(0.0, 1.0, 1.0),
    ));
    assert!(sc.run().is_err());
}

#[test]
fn presets_hold_the_required_numbers() {
    let tac = ImuErrorSpec::tactical();
    assert!((tac.arw_deg_sqrt_h() - 0.05).abs() < 1e-12);
    assert!((tac.vrw_m_s_sqrt_h() - 0.05).abs() < 1e-12);
    let nav = ImuErrorSpec::navigation();
    assert!((nav.arw_deg_sqrt_h() - 0.002).abs() < 1e-12);
    assert!((nav.vrw_m_s_sqrt_h() - 0.0025).abs() < 1e-12);
    for g in taraz_imu::Grade::ALL {
        g.spec().validate().unwrap();
        assert_eq!(g.name().parse::<taraz_imu::Grade>().unwrap(), g);
    }
    // Densities: 1 °/√h = 60 °/h/√Hz, so both entry points agree.
    let a = ImuErrorSpec::white_noise(0.05, 0.05);
    let b = ImuErrorSpec::white_noise_density(0.05 * 60.0, 0.05 / 60.0 / MICRO_G);
    assert!((a.gyro.white - b.gyro.white).abs() < 1e-18);
    assert!((a.accel.white - b.accel.white).abs() < 1e-15);
    assert!((DEG * 60.0 - std::f64::consts::PI / 3.0).abs() < 1e-15);
}

// ---- pose schedules --------------------------------------------------------------------

mod poses {
    use nalgebra::{Matrix3, UnitQuaternion, Vector3};
    use taraz_earth::{Earth, Geodetic};
    use taraz_imu::sim::{PoseScenario, PoseSchedule, Wobble};
    use taraz_imu::{ImuErrorSpec, SensorErrors};

    fn scenario(errors: ImuErrorSpec, omega_ie: f64) -> PoseScenario {
        let schedule = PoseSchedule::random(6, 2.0, 1.5, 4)
            .with_initial_static(3.0)
            .with_wobble(Wobble {
                pose: 2,
                axis: Vector3::new(0.3, -1.0, 0.5),
                amplitude: 0.05,
                period: 0.4,
                start: 0.3,
                duration: 1.2,
            });
        let mut s = PoseScenario::new(
            Geodetic::from_degrees(30.0, 0.0, 0.0),
            schedule,
            100.0,
            errors,
            9,
        );
        s.earth = Earth {
            omega_ie,
            ..Earth::default()
        };
        s
    }

    /// No coning from the simulator: with the Earth rate off every piece of motion turns
    /// about one body axis, so the product of exp(Δθ_k) over the log reproduces the final
    /// attitude to rounding (n ≈ 1650 products: ~1e-13), and a static pose reads −C_n^b g
    /// (Gauss–Legendre of a constant) to the rounding of the time stamps.
    #[test]
    fn increments_are_exact_and_static_poses_read_gravity() {
        let sc = scenario(ImuErrorSpec::ideal(), 0.0);
        let run = sc.run().unwrap();
        let mut q = UnitQuaternion::identity();
        for s in &run.log.samples {
            q *= UnitQuaternion::from_scaled_axis(s.gyro * run.log.dt);
        }
        let c0 = sc.schedule.poses[0].c_b_n();
        let c_end = sc.schedule.poses[5].c_b_n();
        let err = (c0 * q.to_rotation_matrix().into_inner() - c_end).norm();
        assert!(err < 1e-12, "attitude from increments off by {err:e}");
        // Each increment on its own (not only their product): during the first turn
        // exp(Δθ_k) = C(t_k − dt)ᵀ C(t_k) to rounding (a midpoint-rate increment would be
        // off by φ''' dt³/24 ≈ 1e-6 rad).
        let (_, turn0) = sc.schedule.pose_window(0).unwrap();
        for s in run
            .log
            .samples
            .iter()
            .filter(|s| s.t > turn0 + 0.005 && s.t < turn0 + 1.5)
        {
            let c_a = sc.attitude_at(s.t - run.log.dt).c_b_n();
            let c_b = sc.attitude_at(s.t).c_b_n();
            let rel = taraz_sins::so3_log(&(c_a.transpose() * c_b)).unwrap();
            let e = (rel - s.gyro * run.log.dt).norm();
            assert!(e < 1e-14, "t {}: increment off by {e:e} rad", s.t);
        }
        let (a, b) = sc.schedule.pose_window(4).unwrap();
        let g_n = sc.earth.gravity_n(&sc.position);
        let f_true = -(sc.schedule.poses[4].c_b_n().transpose() * g_n);
        for s in run
            .log
            .samples
            .iter()
            .filter(|s| s.t > a + 0.01 && s.t <= b)
        {
            // Exact but for the time stamps: the window [k dt, (k+1) dt) differs from dt by
            // up to 2 ulp(t) ≈ 3.6e-15 s at t ≈ 15 s, 3.6e-13 of dt, i.e. ≈ 3.5e-12 m/s².
            let e = (s.accel - f_true).norm();
            assert!(e < 1e-11, "t {} error {e:e}", s.t);
        }
    }

    /// Misalignment, scale and bias go through the spec: measured = (I + diag s)(I + Γ) true
    /// + b on a static pose (noise-free, exact to rounding).
    #[test]
    fn misalignment_scale_and_bias_applied_through_the_spec() {
        let gamma = Matrix3::new(0.0, 1e-3, -2e-3, 3e-3, 0.0, 1e-3, -1e-3, 2e-3, 0.0);
        let accel = SensorErrors {
            misalignment: gamma,
            scale_factor: Vector3::new(1e-3, -2e-3, 3e-3),
            bias: Vector3::new(0.1, 0.2, -0.3),
            ..SensorErrors::IDEAL
        };
        let spec = ImuErrorSpec {
            accel,
            ..ImuErrorSpec::ideal()
        };
        let ideal = scenario(ImuErrorSpec::ideal(), 7.292115e-5).run().unwrap();
        let sc = scenario(spec, 7.292115e-5);
        let run = sc.run().unwrap();
        let m = Matrix3::from_diagonal(&Vector3::new(1.001, 0.998, 1.003))
            * (Matrix3::identity() + gamma);
        for (s, t) in run.log.samples.iter().zip(&ideal.log.samples).step_by(37) {
            let want = m * t.accel + Vector3::new(0.1, 0.2, -0.3);
            assert!((s.accel - want).norm() < 1e-13);
            assert_eq!(s.gyro, t.gyro);
        }
        // A diagonal in Γ is a typed error (scale errors belong in scale_factor).
        let mut bad = ImuErrorSpec::ideal();
        bad.gyro.misalignment[(1, 1)] = 1e-3;
        let e = scenario(bad, 0.0).run().unwrap_err();
        assert!(e.to_string().contains("gyro.misalignment"), "{e}");
    }
}
