//! `taraz simulate` on the example scenarios (examples/scenarios/*.toml): every file loads
//! and simulates, the motion in the output is what the file says (poses and turn angles,
//! sway and vibration amplitudes from the signals), and a bad field value is a usage
//! error naming the field, the value and the accepted range.

use std::fs;
use std::path::{Path, PathBuf};

use assert_cmd::Command;
use nalgebra::Vector3;
use serde_json::Value;
use taraz_sins::{so3_log, Attitude};
use tempfile::TempDir;

fn taraz() -> Command {
    Command::cargo_bin("taraz").unwrap()
}

fn scenarios() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/scenarios")
}

/// Rows `[t, gx, gy, gz, ax, ay, az]` of a simulated CSV.
fn read_csv(p: &Path) -> Vec<[f64; 7]> {
    fs::read_to_string(p)
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
            [v[0], v[1], v[2], v[3], v[4], v[5], v[6]]
        })
        .collect()
}

/// Simulates `toml` (text) in `dir`; returns the samples and the truth JSON.
fn simulate_text(dir: &Path, name: &str, toml: &str) -> (Vec<[f64; 7]>, Value) {
    let sc = dir.join(format!("{name}.toml"));
    fs::write(&sc, toml).unwrap();
    let log = dir.join(format!("{name}.csv"));
    let truth = dir.join(format!("{name}.json"));
    taraz()
        .args(["simulate", "--scenario"])
        .arg(&sc)
        .arg("-o")
        .arg(&log)
        .arg("--truth")
        .arg(&truth)
        .assert()
        .success();
    let t: Value = serde_json::from_str(&fs::read_to_string(&truth).unwrap()).unwrap();
    (read_csv(&log), t)
}

fn example(name: &str) -> String {
    fs::read_to_string(scenarios().join(name)).unwrap()
}

/// The file with its `duration_s = …` line replaced (short runs for the smoke test).
fn with_duration(text: &str, seconds: f64) -> String {
    text.lines()
        .map(|l| {
            if l.trim_start().starts_with("duration_s") {
                format!("duration_s = {seconds}")
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
}

#[test]
fn every_example_scenario_loads_and_simulates() {
    let dir = TempDir::new().unwrap();
    let mut n = 0;
    for entry in fs::read_dir(scenarios()).unwrap() {
        let p = entry.unwrap().path();
        if p.extension().and_then(|e| e.to_str()) != Some("toml") {
            continue;
        }
        let text = fs::read_to_string(&p).unwrap();
        let schedule = text.contains("[schedule]");
        // Static/swaying files: 20 s are enough to load and simulate; schedules (whose
        // length is the schedule's) and files with a burst window are kept whole.
        let text = if schedule || text.contains("start_s") {
            text
        } else {
            with_duration(&text, 20.0)
        };
        let name = p.file_stem().unwrap().to_str().unwrap();
        let (rows, truth) = simulate_text(dir.path(), name, &text);
        let rate = truth["rate_hz"].as_f64().unwrap();
        let dur = truth["duration_s"].as_f64().unwrap();
        assert_eq!(rows.len(), (dur * rate).round() as usize, "{name}");
        assert_eq!(truth["samples"].as_u64().unwrap() as usize, rows.len());
        assert!(
            rows.iter().all(|r| r.iter().all(|v| v.is_finite())),
            "{name}"
        );
        assert_eq!(truth["poses"].is_array(), schedule, "{name}");
        n += 1;
    }
    assert!(n >= 9, "only {n} example scenarios found");
}

/// C_b^n from the truth JSON's pose entry.
fn pose_attitude(p: &Value) -> Attitude {
    let d = |k: &str| p[k].as_f64().unwrap().to_radians();
    Attitude::from_euler(d("roll_deg"), d("pitch_deg"), d("heading_deg"))
}

/// For a schedule: every pose window is quiet (gyro within `quiet` rad/s of the first
/// pose's mean, i.e. bias + Earth rate), except the poses in `moving`, and the rotation
/// integrated over each turn, ∫(ω − ω₀)dt, has the angle between the two poses (the turn
/// is about one body axis, so the integral is exact up to the gyro errors `rel` × angle
/// plus `abs`).
fn check_schedule(
    rows: &[[f64; 7]],
    truth: &Value,
    quiet: f64,
    moving: &[usize],
    rel: f64,
    abs: f64,
) -> Vec<f64> {
    let poses = truth["poses"].as_array().unwrap();
    let rate = truth["rate_hz"].as_f64().unwrap();
    let dt = 1.0 / rate;
    let win = |p: &Value| (p["start_s"].as_f64().unwrap(), p["end_s"].as_f64().unwrap());
    let gyro = |r: &[f64; 7]| Vector3::new(r[1], r[2], r[3]);
    let in_window = |t: f64, (a, b): (f64, f64)| t > a + dt && t <= b;
    let (a0, b0) = win(&poses[0]);
    let first: Vec<Vector3<f64>> = rows
        .iter()
        .filter(|r| in_window(r[0], (a0, b0)))
        .map(gyro)
        .collect();
    let w0 = first.iter().sum::<Vector3<f64>>() / first.len() as f64;
    let mut angles = Vec::new();
    for (i, p) in poses.iter().enumerate() {
        let w = win(p);
        let peak = rows
            .iter()
            .filter(|r| in_window(r[0], w))
            .map(|r| (gyro(r) - w0).norm())
            .fold(0.0, f64::max);
        if moving.contains(&i) {
            assert!(peak > 10.0 * quiet, "pose {i} should move: peak {peak}");
        } else {
            assert!(peak < quiet, "pose {i} is not quiet: peak {peak} rad/s");
        }
        if let Some(next) = poses.get(i + 1) {
            let (_, end) = w;
            let (start, _) = win(next);
            let turned: Vector3<f64> = rows
                .iter()
                .filter(|r| r[0] > end && r[0] <= start + 0.5 * dt)
                .map(|r| (gyro(r) - w0) * dt)
                .sum();
            let rel_c = pose_attitude(p).c_b_n().transpose() * pose_attitude(next).c_b_n();
            let want = so3_log(&rel_c).unwrap().norm();
            let got = turned.norm();
            assert!(
                (got - want).abs() < rel * want + abs,
                "turn {i}: integrated {got} rad, poses {want} rad apart"
            );
            angles.push(got);
        }
    }
    angles
}

#[test]
fn calibration_pose_set_has_its_poses_and_turns() {
    let dir = TempDir::new().unwrap();
    let (rows, truth) = simulate_text(dir.path(), "c36", &example("calib-36-poses.toml"));
    assert_eq!(truth["poses"].as_array().unwrap().len(), 36);
    // Consumer gyro: white noise 0.0028 °/s/√Hz → 4.9e-4 rad/s per sample at 100 Hz, so
    // 6σ ≈ 3e-3 rad/s; the Earth-rate change between poses ≤ 1.5e-4 rad/s. The turn
    // integral carries the 1000 ppm scale and 1 mrad misalignment errors (≤ 2e-3 × angle
    // ... 3e-3) and the noise √(150)·4.9e-4·0.01 ≈ 6e-5 rad plus the bias change.
    let angles = check_schedule(&rows, &truth, 3e-3, &[], 4e-3, 2e-3);
    assert_eq!(angles.len(), 35);
}

#[test]
fn hand_placed_poses_with_a_bump_in_pose_7() {
    let dir = TempDir::new().unwrap();
    let (rows, truth) = simulate_text(dir.path(), "hp", &example("calib-hand-placed.toml"));
    let poses = truth["poses"].as_array().unwrap();
    assert_eq!(poses.len(), 18);
    // First pose level (roll = pitch = 0 in the file).
    assert!(poses[0]["roll_deg"].as_f64().unwrap().abs() < 1e-9);
    // consumer-mems preset at 200 Hz: gyro noise 0.007 °/s/√Hz → 1.7e-3 rad/s per sample
    // and axis, |·| of three axes ≈ 3e-3, peaks over 800 samples ≈ 9e-3 (quiet bound 2e-2),
    // its turn-on bias is removed with the first pose's mean; the wobble in pose 7 peaks at
    // 2° · 2π/0.7 s ≈ 0.3 rad/s.
    check_schedule(&rows, &truth, 2e-2, &[7], 1e-2, 5e-3);
}

#[test]
fn two_position_turn_is_180_degrees_about_the_vertical() {
    let dir = TempDir::new().unwrap();
    let (rows, truth) = simulate_text(dir.path(), "tp", &example("two-position-turn.toml"));
    let poses = truth["poses"].as_array().unwrap();
    assert_eq!(poses.len(), 2);
    let h = |i: usize| poses[i]["heading_deg"].as_f64().unwrap();
    assert!((h(0) - 30.0).abs() < 1e-9);
    assert!(
        (h(1) - (-150.0)).abs() < 1e-9,
        "heading 210° = −150°: {}",
        h(1)
    );
    assert!((truth["duration_s"].as_f64().unwrap() - 620.0).abs() < 1e-9);
    // Tactical gyro, 0.03 °/√h: per-sample σ 8.7e-5 rad/s at 100 Hz; the turn integral's
    // errors: scale/misalignment of the tactical preset (≤ 300 ppm) × π, noise 1e-5 rad.
    let angles = check_schedule(&rows, &truth, 1e-3, &[], 1e-3, 1e-3);
    assert!(
        (angles[0] - std::f64::consts::PI).abs() < 5e-3,
        "{angles:?}"
    );
    // About the vertical: the integrated rotation is along gravity (the accelerometer
    // direction of pose 0) within the 0.8° roll / 0.5° pitch the poses share exactly.
    let dt = 0.01;
    let up: Vector3<f64> = rows
        .iter()
        .filter(|r| r[0] < 290.0)
        .map(|r| Vector3::new(r[4], r[5], r[6]))
        .sum::<Vector3<f64>>()
        .normalize();
    let turned: Vector3<f64> = rows
        .iter()
        .filter(|r| r[0] > 300.0 && r[0] <= 320.0 + 0.5 * dt)
        .map(|r| Vector3::new(r[1], r[2], r[3]) * dt)
        .sum();
    let c = turned.normalize().dot(&up).abs();
    assert!(c > 0.9999, "turn axis · up = {c}");
}

/// RMS of column `c` minus its mean.
fn rms_ac(rows: &[[f64; 7]], c: usize) -> f64 {
    let m = rows.iter().map(|r| r[c]).sum::<f64>() / rows.len() as f64;
    (rows.iter().map(|r| (r[c] - m).powi(2)).sum::<f64>() / rows.len() as f64).sqrt()
}

#[test]
fn moored_ship_sways_by_the_file_amplitudes() {
    let dir = TempDir::new().unwrap();
    let (rows, _) = simulate_text(dir.path(), "ship", &example("moored-ship.toml"));
    // θ_i = A_i sin(2πt/P_i + φ_i): the body rate is ≈ θ̇ (ω = J_r(θ)θ̇, the cross terms
    // ≤ |θ|·|θ̇|/2 ≈ 4 % of another axis's rate), RMS A·(2π/P)/√2 over the 600 s, which hold
    // 50, 40 and 20 whole periods. The Earth rate (≤ 7.3e-5 rad/s) is removed with the mean.
    for (c, a_deg, p) in [(1, 3.0f64, 12.0), (2, 5.0, 15.0), (3, 2.0, 30.0)] {
        let want = a_deg.to_radians() * 2.0 * std::f64::consts::PI / p / 2f64.sqrt();
        let got = rms_ac(&rows, c);
        assert!(
            (got / want - 1.0).abs() < 0.05,
            "axis {c}: rate RMS {got} vs {want}"
        );
    }
}

#[test]
fn idling_vehicle_vibrates_by_the_file_amplitudes() {
    let dir = TempDir::new().unwrap();
    let text = with_duration(&example("idling-vehicle.toml"), 60.0);
    let (rows, _) = simulate_text(dir.path(), "idle", &text);
    // Two tones per axis: 0.02° at 13 Hz and 0.01° at 27 Hz. Each sample is the mean
    // rate over dt = 5 ms, which scales a tone by sinc(π f dt): 0.993 and 0.970.
    let tone = |a_deg: f64, f: f64| {
        let x = std::f64::consts::PI * f * 0.005;
        a_deg.to_radians() * 2.0 * std::f64::consts::PI * f * x.sin() / x
    };
    let want = ((tone(0.02, 13.0).powi(2) + tone(0.01, 27.0).powi(2)) / 2.0).sqrt();
    for c in 1..=3 {
        let got = rms_ac(&rows, c);
        // Navigation-grade noise (0.001 °/√h) is negligible; 60 s hold whole periods of
        // both tones to < 0.1 %; 2 % covers the J_r cross terms (|θ| ≈ 4e-4 rad).
        assert!(
            (got / want - 1.0).abs() < 0.02,
            "gyro axis {c}: RMS {got} vs {want}"
        );
    }
    // Linear vibration 0.02 m/s² RMS per axis in 10-40 Hz, attenuated by the sample mean
    // (sinc ≥ 0.935 at 40 Hz), plus gravity turned by the tones (|θ| g ≈ 3.4e-3 m/s²):
    // within 10 %.
    for c in 4..=6 {
        let got = rms_ac(&rows, c);
        assert!(
            (got / 0.02 - 1.0).abs() < 0.10,
            "accel axis {c}: RMS {got} vs 0.02"
        );
    }
}

/// A minimal valid scenario to break one field at a time.
const BASE: &str = r#"
duration_s = 10.0
rate_hz = 100.0
[position]
lat_deg = 45.0
lon_deg = 7.0
height_m = 100.0
[attitude]
roll_deg = 0.0
pitch_deg = 0.0
yaw_deg = 0.0
[errors]
arw_deg_sqrt_h = 0.05
"#;

const POSES: &str = r#"
rate_hz = 100.0
[position]
lat_deg = 45.0
lon_deg = 7.0
height_m = 100.0
[schedule]
random_poses = 12
static_s = 3.0
transition_s = 1.5
"#;

fn expect_field_error(dir: &Path, name: &str, toml: &str, must: &[&str]) {
    let sc = dir.join(format!("{name}.toml"));
    fs::write(&sc, toml).unwrap();
    let out = taraz()
        .args(["simulate", "--scenario"])
        .arg(&sc)
        .arg("-o")
        .arg(dir.join(format!("{name}.csv")))
        .assert()
        .code(2)
        .get_output()
        .clone();
    let err = String::from_utf8_lossy(&out.stderr);
    for m in must {
        assert!(err.contains(m), "{name}: {m:?} not in {err}");
    }
    assert!(
        !dir.join(format!("{name}.csv")).exists(),
        "{name}: output left"
    );
}

#[test]
fn bad_field_values_are_named_errors() {
    let dir = TempDir::new().unwrap();
    let d = dir.path();
    // The baseline is valid (so the failures below are the edits).
    simulate_text(d, "ok", BASE);
    simulate_text(d, "ok_poses", POSES);
    let cases: Vec<(&str, String, Vec<&str>)> = vec![
        (
            "nan_lat",
            BASE.replace("lat_deg = 45.0", "lat_deg = nan"),
            vec!["position.lat_deg", "NaN", "-90..=90"],
        ),
        (
            "huge_bias",
            format!("{BASE}accel_bias_ug = [1e308, 0.0, 0.0]\n"),
            vec!["errors.accel_bias_ug[0]", "1e308", "µg"],
        ),
        (
            "high",
            BASE.replace("height_m = 100.0", "height_m = 1e9"),
            vec!["position.height_m", "= 1e9", "20000"],
        ),
        (
            "neg_arw",
            BASE.replace("arw_deg_sqrt_h = 0.05", "arw_deg_sqrt_h = -1.0"),
            vec!["errors.arw_deg_sqrt_h", "-1", "0..=100"],
        ),
        (
            "sway_period",
            format!("{BASE}[[sway]]\namplitude_deg = [1.0, 1.0, 1.0]\nperiod_s = [5.0, 0.0, 5.0]\n"),
            vec!["sway[0].period_s[1]", "= 0"],
        ),
        (
            "sway_both",
            format!(
                "{BASE}[[sway]]\namplitude_deg = [1.0, 1.0, 1.0]\nperiod_s = [5.0, 5.0, 5.0]\nfrequency_hz = [1.0, 1.0, 1.0]\n"
            ),
            vec!["period_s or frequency_hz"],
        ),
        (
            "vib_nyquist",
            format!("{BASE}[[vibration]]\naccel_rms_m_s2 = 0.1\nf_low_hz = 10.0\nf_high_hz = 80.0\n"),
            vec!["vibration[0].f_high_hz", "80", "Nyquist"],
        ),
        (
            "diag_misalignment",
            format!("{BASE}gyro_misalignment_mrad = [[1.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]\n"),
            vec!["errors.gyro_misalignment_mrad[0][0]", "diagonal"],
        ),
        (
            "two_units",
            format!("{BASE}accel_bias_ug = [1.0, 1.0, 1.0]\naccel_bias_mg = [1.0, 1.0, 1.0]\n"),
            vec!["errors.accel_bias_ug", "errors.accel_bias_mg", "not both"],
        ),
        (
            "zero_poses",
            POSES.replace("random_poses = 12", "random_poses = 0"),
            vec!["schedule.random_poses", "= 0", "1..=1000"],
        ),
        (
            "pose_pitch",
            POSES.replace("random_poses = 12", "pose = [[0.0, 0.0, 0.0], [0.0, 95.0, 0.0]]"),
            vec!["schedule.pose[1][1] (pitch)", "95", "-90..=90"],
        ),
        (
            "wobble_past_pose",
            format!(
                "{POSES}[[schedule.wobble]]\npose = 3\naxis = [1.0, 0.0, 0.0]\namplitude_deg = 1.0\nperiod_s = 0.5\nstart_s = 1.0\nduration_s = 2.5\n"
            ),
            vec!["schedule.wobble[0].duration_s", "2.5", "within the pose"],
        ),
        (
            "schedule_with_attitude",
            format!("{POSES}[attitude]\nroll_deg = 0.0\npitch_deg = 0.0\nyaw_deg = 0.0\n"),
            vec!["[attitude] does not apply"],
        ),
    ];
    for (name, toml, must) in &cases {
        expect_field_error(d, name, toml, must);
    }
}
