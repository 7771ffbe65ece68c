//! Multi-position calibration on simulated consumer-grade data (tests/support).

mod support;

use nalgebra::Vector3;
use taraz_calib::{
    apply, apply_log, calibrate, CalibError, CalibOptions, Calibration, InputUnits, Sensor,
};
use taraz_imu::sim::{PoseSchedule, Wobble};
use taraz_imu::units::{DEG, MILLI_G};
use taraz_sins::Attitude;

const PPM: f64 = 1e-6;
const MRAD: f64 = 1e-3;

/// Tolerances of the issue: scale 100 ppm, misalignment 0.2 mrad, accelerometer bias 1 mg.
/// The fit's own 1σ for 36 poses of 3 s at 70 µg/√Hz (~2.2 s of each pose is used) is
/// 20-45 ppm for the scales, 0.03-0.06 mrad for the misalignments and 0.02 mg for the
/// biases (docs/calibration.md): the scale bound is only ~2.5σ, so σ < tolerance/2 is
/// asserted too — a covariance that grew (fewer usable samples, a worse design) fails here
/// rather than passing by luck, and the errors are checked against the tolerance.
fn check_parameters(cal: &Calibration, rep: &taraz_calib::CalibrationReport) {
    let (ta, tg) = support::truth();
    let a = support::accel_vector(&cal.accel);
    let g = support::gyro_vector(&cal.gyro);
    for i in 0..9 {
        let (tol, what) = match i {
            0..=2 => (0.2 * MRAD, "misalignment (rad)"),
            3..=5 => (100.0 * PPM * ta[i], "scale"),
            _ => (1.0 * MILLI_G, "bias (m/s²)"),
        };
        let err = a[i] - ta[i];
        let sigma = rep.accel_covariance[(i, i)].sqrt();
        assert!(err.abs() < tol, "accel {i} {what}: error {err:e} > {tol:e}");
        assert!(
            sigma < tol / 2.0,
            "accel {i}: σ {sigma:e} vs tolerance {tol:e}"
        );
    }
    for i in 0..9 {
        let tol = if i < 6 {
            0.2 * MRAD
        } else {
            100.0 * PPM * tg[i]
        };
        let err = g[i] - tg[i];
        let sigma = rep.gyro_covariance[(i, i)].sqrt();
        assert!(err.abs() < tol, "gyro {i}: error {err:e} > {tol:e}");
        assert!(
            sigma < tol / 2.0,
            "gyro {i}: σ {sigma:e} vs tolerance {tol:e}"
        );
    }
    // Gyro bias: mean of the ~9 s initial interval less the modelled Earth rate there,
    // σ = 0.0028°/s/√Hz/√9 s ≈ 1e-3 °/s per axis (plus the north angle's part): the norm of
    // three such errors stays below 0.005 °/s (≈ 3× its RMS of 1.7e-3).
    let bg = cal.gyro.bias - support::spec().gyro.bias;
    assert!(
        bg.norm() < 0.005 * DEG,
        "gyro bias error {:?} °/s",
        bg / DEG
    );
}

/// Expected accelerometer residual RMS from white noise alone: the residual of interval j
/// is the noise of its mean along gravity, σ/√N_j (σ the per-sample white noise).
fn noise_level(rep: &taraz_calib::CalibrationReport, dt: f64) -> f64 {
    let s = support::spec().accel.white_sigma(dt);
    let v = rep
        .intervals
        .iter()
        .map(|iv| s * s / (iv.end - iv.first) as f64)
        .sum::<f64>()
        / rep.intervals.len() as f64;
    v.sqrt()
}

#[test]
fn consumer_imu_36_poses_recovered_within_tolerances() {
    let sim = support::simulate(support::schedule(36, 3.0, 7), 7);
    let rep = calibrate(&sim.log, &support::options()).expect("calibrates");
    assert_eq!(rep.intervals.len(), 36, "one static interval per pose");
    check_parameters(&rep.calibration, &rep);
    // Residual at the noise level: within 1.2× the white noise of the interval means
    // (the fit removes 9 of 36 degrees of freedom, so the expectation is √(27/36) ≈ 0.87×).
    let noise = noise_level(&rep, sim.log.dt);
    let after = rep.calibration.accel.residual_rms;
    assert!(
        after < 1.2 * noise,
        "accel residual {after:e} vs noise {noise:e}"
    );
    assert!(rep.calibration.accel.residual_rms_before > 50.0 * noise);
    // Gyro: the angle residual budget per turn (RMS over the two axes ⊥ gravity):
    // accelerometer directions at both ends √2·√2·(σ_mean/g) ≈ 0.9e-4 rad; ARW
    // 4.9e-5 rad/√s over ~2.2 s ≈ 1.0e-4; bias noise 1.7e-5 rad/s × 2.2 s ≈ 0.4e-4 (the
    // Earth rate is modelled). In quadrature ≈ 1.4e-4 rad: bound 2×.
    let g_after = rep.calibration.gyro.residual_rms;
    assert!(g_after < 2.8e-4, "gyro residual {g_after:e} rad");
    assert!(rep.calibration.gyro.residual_rms_before > 20.0 * g_after);
}

/// Parameter NEES over 10 runs (new poses and noise each), with the covariance as reported.
/// Accelerometer: the residuals are whitened by the noise measured within the static
/// intervals (≈ 7900 samples, so effectively known): the NEES is χ²(9) per run and the
/// mean of 10 runs lies in the χ²(90)/10 band (99 %); the fit's χ² is χ²(27) per run
/// (99.9 % band) and the measured noise matches the simulated one (σ of its estimate
/// 1/√(2·7900) ≈ 0.8 %: bound 4 %), and the χ² summed over the runs lies in its band. Gyro: σ̂² from 2·35 − 10 = 60 residual dof, so the
/// NEES follows 9·F(9, 60) (mean 9.31, variance 23.1): normal band of the 10-run mean at
/// 99 %, ±2.576·√(23.1/10).
#[test]
fn parameter_nees_in_its_band() {
    let runs = 10;
    let (ta, tg) = support::truth();
    let (mut sum_a, mut sum_g, mut sum_chi2, mut sum_dof) = (0.0, 0.0, 0.0, 0.0);
    for run in 0..runs {
        let seed = 500 + run as u64;
        let sim = support::simulate(support::schedule(36, 3.0, seed), seed);
        let rep = calibrate(&sim.log, &support::options()).expect("calibrates");
        let dof = rep.accel_dof as f64;
        assert_eq!(rep.accel_dof, rep.intervals.len() - 9);
        let lo = taraz_filter::chi2_quantile(0.0005, dof).unwrap();
        let hi = taraz_filter::chi2_quantile(0.9995, dof).unwrap();
        assert!(
            lo < rep.accel_chi2 && rep.accel_chi2 < hi,
            "run {run}: χ² {} outside [{lo}, {hi}]",
            rep.accel_chi2
        );
        sum_chi2 += rep.accel_chi2;
        sum_dof += dof;
        let s = support::spec().accel.white_sigma(sim.log.dt);
        for i in 0..3 {
            let r = rep.accel_noise_sd[i] / s;
            assert!((r - 1.0).abs() < 0.04, "run {run}: noise ratio {r}");
        }
        let a = support::accel_vector(&rep.calibration.accel);
        sum_a += support::nees(&a, &ta, &rep.accel_covariance);
        let g = support::gyro_vector(&rep.calibration.gyro);
        sum_g += support::nees(&g, &tg, &rep.gyro_covariance);
    }
    // The fit χ² summed over the runs is χ²(Σ dof) (≈ 270): its 99 % band is ±20 %, so a
    // noise model off by 25 % in variance fails here even where the NEES band cannot tell.
    let lo = taraz_filter::chi2_quantile(0.005, sum_dof).unwrap();
    let hi = taraz_filter::chi2_quantile(0.995, sum_dof).unwrap();
    assert!(
        lo < sum_chi2 && sum_chi2 < hi,
        "Σχ² {sum_chi2} outside [{lo}, {hi}] for {sum_dof} dof"
    );
    let (lo, hi) = taraz_filter::nees_band(9, runs, 0.99).unwrap();
    let ma = sum_a / runs as f64;
    assert!(lo < ma && ma < hi, "accel NEES {ma} outside [{lo}, {hi}]");
    let mg = sum_g / runs as f64;
    let (mean, var) = (9.0 * 60.0 / 58.0, 23.1);
    let half = 2.576 * (var / runs as f64).sqrt();
    assert!(
        (mg - mean).abs() < half,
        "gyro NEES {mg} outside {mean} ± {half}"
    );
}

/// A tactical gyro sees the Earth rate (15 °/h against a 1 °/h bias): without it in the
/// model the fit is biased (the initial-interval bias holds pose 0's Earth rate, every
/// other pose differs by up to 2Ω), with `latitude` given it is consistent.
#[test]
fn earth_rate_matters_for_a_tactical_gyro() {
    let spec = support::spec_tactical();
    let tg = support::gyro_truth(&spec);
    let sim = support::simulate_spec(support::schedule(36, 3.0, 31), 31, spec.clone());
    let with = calibrate(&sim.log, &support::options()).expect("calibrates");
    let mut o = support::options();
    o.latitude = None;
    let without = calibrate(&sim.log, &o).expect("calibrates");
    let gw = support::gyro_vector(&with.calibration.gyro);
    let go = support::gyro_vector(&without.calibration.gyro);
    // χ²(9) 99.9 % quantile 27.9 (σ̂ with 60 dof makes the tail slightly heavier).
    let nw = support::nees(&gw, &tg, &with.gyro_covariance);
    assert!(nw < 27.9, "with the Earth rate: NEES {nw}");
    // Without it the residual is no longer at the noise level (measured 1.8e-4 against
    // 4.8e-5 rad: the unmodelled Ω·(C_k − C_0) over ~2.3 s of integration per turn) and the
    // estimate is off by many of the σ's the right model achieves (measured NEES ≈ 10³);
    // its own σ̂ grows with the residual, which hides the bias from its own NEES.
    let (rw, ro) = (
        with.calibration.gyro.residual_rms,
        without.calibration.gyro.residual_rms,
    );
    assert!(ro > 2.5 * rw, "residual without {ro:e} vs with {rw:e}");
    let off = support::nees(&go, &tg, &with.gyro_covariance);
    eprintln!("NEES with {nw:.1}; without, against the right covariance {off:.1}");
    assert!(off > 100.0, "without the Earth rate: {off}");
    // The bias: the Earth rate removed, within 5σ of the truth.
    let eb = with.calibration.gyro.bias - spec.gyro.bias;
    for i in 0..3 {
        assert!(
            eb[i].abs() < 5.0 * with.calibration.gyro.bias_sigma[i],
            "bias {i}: error {} σ {}",
            eb[i],
            with.calibration.gyro.bias_sigma[i]
        );
    }
}

fn expect_degenerate(e: CalibError, sensor: Sensor, must: &[&str]) -> Vec<String> {
    match e {
        CalibError::Degenerate {
            sensor: s,
            undetermined,
            ..
        } => {
            assert_eq!(s, sensor);
            for m in must {
                assert!(
                    undetermined.iter().any(|u| u == m),
                    "{m} not in {undetermined:?}"
                );
            }
            undetermined
        }
        other => panic!("expected Degenerate, got {other}"),
    }
}

#[test]
fn rotations_about_one_axis_are_a_named_error() {
    // Roll only: gravity stays in the body y-z plane, the x accelerometer only ever reads
    // its bias, so its scale, bias and the misalignments on its row are undetermined.
    let poses = (0..12)
        .map(|i| Attitude::from_euler(i as f64 * 30.0 * DEG, 0.0, 0.0))
        .collect();
    let sim = support::simulate(
        PoseSchedule::new(poses, 3.0, 1.5).with_initial_static(10.0),
        1,
    );
    let e = calibrate(&sim.log, &support::options()).unwrap_err();
    let msg = e.to_string();
    let und = expect_degenerate(
        e,
        Sensor::Accelerometer,
        &[
            "accel.scale[0]",
            "accel.bias[0]",
            "accel.misalignment[0][1]",
            "accel.misalignment[0][2]",
        ],
    );
    assert!(!und.iter().any(|u| u == "accel.scale[1]"), "{und:?}");
    assert!(
        msg.contains("accel.scale[0]") && msg.contains("poses"),
        "{msg}"
    );
}

#[test]
fn fewer_than_nine_poses_is_a_named_error() {
    let sim = support::simulate(support::schedule(7, 3.0, 3), 3);
    let e = calibrate(&sim.log, &support::options()).unwrap_err();
    match &e {
        CalibError::Degenerate {
            n_intervals, rank, ..
        } => {
            assert_eq!(*n_intervals, 7);
            assert!(*rank <= 7);
        }
        other => panic!("expected Degenerate, got {other}"),
    }
    expect_degenerate(e, Sensor::Accelerometer, &[]);
}

#[test]
fn turns_never_about_gyro_z_leave_it_undetermined() {
    // Accelerometer-rich poses (gravity all over the sphere) reached only by turns about
    // body x and body y: the z gyro never turns, so its scale is undetermined.
    let mut c = Attitude::identity();
    let mut poses = vec![c];
    for i in 0..30 {
        let angle =
            (40.0 + 37.0 * ((i * 7) % 5) as f64) * DEG * if i % 3 == 0 { -1.0 } else { 1.0 };
        let step = if i % 2 == 0 {
            Attitude::from_euler(angle, 0.0, 0.0)
        } else {
            Attitude::from_euler(0.0, angle * 0.5, 0.0)
        };
        c = c.compose(&step);
        poses.push(c);
    }
    let sim = support::simulate(
        PoseSchedule::new(poses, 3.0, 1.5).with_initial_static(10.0),
        2,
    );
    let e = calibrate(&sim.log, &support::options()).unwrap_err();
    let und = expect_degenerate(e, Sensor::Gyro, &["gyro.scale[2]"]);
    assert!(!und.iter().any(|u| u == "gyro.scale[0]"), "{und:?}");
}

#[test]
fn a_pose_with_motion_is_dropped_and_reported() {
    let schedule = support::schedule(36, 3.0, 7).with_wobble(Wobble {
        pose: 12,
        axis: Vector3::new(1.0, 1.0, 0.0),
        amplitude: 2.0 * DEG,
        period: 0.7,
        start: 0.6,
        duration: 1.8,
    });
    let (w0, w1) = schedule.pose_window(12).unwrap();
    let sim = support::simulate(schedule, 7);
    let rep = calibrate(&sim.log, &support::options()).expect("calibrates");
    // The wobbled pose leaves at most fragments shorter than min_interval: 35 intervals.
    assert_eq!(rep.intervals.len(), 35);
    assert!(rep
        .intervals
        .iter()
        .all(|iv| !iv.overlaps(w0 + 0.6, w0 + 2.4)));
    assert!(rep.disturbed.iter().any(|d| d.overlaps(w0 + 0.6, w0 + 2.4)));
    let fragments = rep.rejected.iter().filter(|r| r.overlaps(w0, w1)).count();
    assert!(fragments <= 2);
    check_parameters(&rep.calibration, &rep);
}

#[test]
fn calibration_file_round_trips_and_apply_removes_the_errors() {
    let sim = support::simulate(support::schedule(36, 3.0, 11), 11);
    let rep = calibrate(&sim.log, &support::options()).expect("calibrates");
    let cal = &rep.calibration;
    let path = std::env::temp_dir().join(format!("taraz-calib-test-{}.json", std::process::id()));
    cal.write(&path).unwrap();
    let back = Calibration::read(&path).unwrap();
    std::fs::remove_file(&path).ok();
    // JSON keeps f64 exactly (shortest round-trip digits); the residual in degrees goes
    // through to_degrees/to_radians, one rounding each.
    assert_eq!(back.accel.misalignment, cal.accel.misalignment);
    assert_eq!(back.gyro.scale, cal.gyro.scale);
    assert_eq!(back.static_intervals, cal.static_intervals);
    assert!((back.gyro.residual_rms / cal.gyro.residual_rms - 1.0).abs() < 1e-15);
    let json = cal.to_json();
    for key in [
        "misalignment",
        "scale",
        "bias",
        "misalignment_sigma",
        "scale_sigma",
        "bias_sigma",
    ] {
        assert!(
            json["accel"][key].is_array() && json["gyro"][key].is_array(),
            "{key}"
        );
    }
    assert!(json["accel"]["residual_rms_m_s2_before"].is_number());
    assert!(json["gyro"]["residual_rms_deg"].is_number());
    // apply: accel = T K (f − b) per sample; on every static interval |f| − g is at the
    // noise of its mean.
    let s = sim.log.samples[3];
    let a = apply(&back, &s);
    let want = cal.accel.misalignment * (s.accel - cal.accel.bias).component_mul(&cal.accel.scale);
    assert!((a.accel - want).norm() < 1e-12);
    let out = apply_log(&back, &sim.log);
    let noise = noise_level(&rep, sim.log.dt);
    for iv in &rep.intervals {
        let m = out.samples[iv.first..iv.end]
            .iter()
            .map(|x| x.accel)
            .sum::<Vector3<f64>>()
            / (iv.end - iv.first) as f64;
        assert!((m.norm() - cal.gravity).abs() < 5.0 * noise);
    }
    // A damaged file is a typed error naming what is wrong.
    let e =
        Calibration::from_json_str(r#"{"format":"taraz-calibration","version":1}"#).unwrap_err();
    assert!(matches!(e, CalibError::File { .. }), "{e}");
}

#[test]
fn raw_counts_give_scales_per_count_and_biases_in_counts() {
    let sim = support::simulate(support::schedule(36, 3.0, 7), 7);
    let (na, ng) = (9.80665 / 2048.0, DEG / 16.4);
    let mut counts = sim.log.clone();
    for s in &mut counts.samples {
        s.accel /= na;
        s.gyro /= ng;
    }
    let mut opts = support::options();
    opts.units = InputUnits::Counts {
        accel_per_count: na,
        gyro_per_count: ng,
    };
    let rc = calibrate(&counts, &opts).expect("calibrates counts");
    let rs = calibrate(&sim.log, &support::options()).expect("calibrates SI");
    let (c, s) = (&rc.calibration, &rs.calibration);
    // Same problem up to the unit change: scales × nominal, biases ÷ nominal, to the LM's
    // convergence tolerance (relative ~1e-9 of the parameters).
    for i in 0..3 {
        assert!((c.accel.scale[i] / (s.accel.scale[i] * na) - 1.0).abs() < 1e-8);
        assert!((c.accel.bias[i] * na - s.accel.bias[i]).abs() < 1e-7);
        assert!((c.gyro.scale[i] / (s.gyro.scale[i] * ng) - 1.0).abs() < 1e-8);
        assert!((c.accel.bias_sigma[i] * na / s.accel.bias_sigma[i] - 1.0).abs() < 1e-5);
    }
    // Applied to counts it gives SI.
    let a = apply(c, &counts.samples[0]).accel;
    let b = apply(s, &sim.log.samples[0]).accel;
    assert!((a - b).norm() < 1e-6);
}

#[test]
fn bad_options_and_a_moving_start_are_typed_errors() {
    let sim = support::simulate(support::schedule(12, 3.0, 5), 5);
    let mut o = CalibOptions::new(f64::NAN);
    let e = calibrate(&sim.log, &o).unwrap_err();
    assert!(
        matches!(&e, CalibError::InvalidOption { name, .. } if name == "gravity"),
        "{e}"
    );
    o = support::options();
    o.init_static = 20.0; // the first pose lasts 10 s
    let e = calibrate(&sim.log, &o).unwrap_err();
    assert!(matches!(e, CalibError::InitialNotStatic { .. }), "{e}");
}
