//! `taraz allan`: `--window`, `--yaml` (kalibr imu.yaml keys, continuous-time SI values),
//! the quantisation and CI keys of the JSON, through the real binary.

use std::fs;
use std::path::{Path, PathBuf};

use serde_json::Value;
use tempfile::TempDir;

mod common;
use common::taraz;

/// 400 s at 50 Hz, white noise only: ARW 0.05 °/√h, VRW 0.05 m/s/√h.
fn simulate(dir: &Path) -> PathBuf {
    common::simulate_toml(
        dir,
        &common::scenario("allan-white", 400.0, 3, false),
        "log.csv",
    )
}

fn yaml_value(text: &str, key: &str) -> f64 {
    let line = text
        .lines()
        .find(|l| l.starts_with(&format!("{key}:")))
        .unwrap_or_else(|| panic!("{key} missing in\n{text}"));
    line.split(':')
        .nth(1)
        .unwrap()
        .split('#')
        .next()
        .unwrap()
        .trim()
        .parse()
        .unwrap()
}

#[test]
fn yaml_carries_the_continuous_time_densities_of_the_window() {
    let dir = TempDir::new().unwrap();
    let log = simulate(dir.path());
    let yaml = dir.path().join("imu.yaml");
    let out = taraz()
        .arg("allan")
        .arg(&log)
        .args(["--window", "50:350", "--json", "-", "--yaml"])
        .arg(&yaml)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let j: Value = serde_json::from_slice(&out.stdout).unwrap();
    // the window: 300 s at 50 Hz
    let w = j["window_s"].as_array().unwrap();
    assert!(
        w[0].as_f64().unwrap() >= 50.0 && w[1].as_f64().unwrap() <= 350.0,
        "{w:?}"
    );
    assert!(
        (j["samples"].as_f64().unwrap() - 15001.0).abs() <= 1.0,
        "{}",
        j["samples"]
    );
    let y = fs::read_to_string(&yaml).unwrap();
    let arw = 0.05f64.to_radians() / 60.0; // rad/√s = rad/s/√Hz
    let vrw = 0.05 / 60.0; // m/s/√s = m/s²/√Hz
                           // largest of three axes, each within its CI: 3 × the largest reported white δ
    let mut dmax = 0.0f64;
    for s in ["gyro", "accel"] {
        for ax in ["x", "y", "z"] {
            dmax = dmax.max(j[s][ax]["white_ci_fraction"].as_f64().unwrap());
        }
    }
    assert!(dmax > 0.0 && dmax < 0.2, "δ {dmax}");
    let g = yaml_value(&y, "gyroscope_noise_density");
    let a = yaml_value(&y, "accelerometer_noise_density");
    assert!(
        (g / arw - 1.0).abs() < 3.0 * dmax,
        "gyro density {g} vs {arw}"
    );
    assert!(
        (a / vrw - 1.0).abs() < 3.0 * dmax,
        "accel density {a} vs {vrw}"
    );
    assert_eq!(yaml_value(&y, "update_rate"), 50.0);
    // no random walk simulated: the +1/2 slope is absent, the value is a stated bound
    let grw = yaml_value(&y, "gyroscope_random_walk");
    assert!(grw > 0.0);
    assert!(y
        .lines()
        .any(|l| l.starts_with("gyroscope_random_walk") && l.contains("upper bound")));
    // per-τ CI in the JSON, one per τ
    let c = &j["gyro"]["x"];
    assert_eq!(
        c["adev_ci_fraction"].as_array().unwrap().len(),
        c["tau_s"].as_array().unwrap().len()
    );
}

#[test]
fn window_outside_the_log_is_a_usage_error_and_writes_nothing() {
    let dir = TempDir::new().unwrap();
    let log = simulate(dir.path());
    let yaml = dir.path().join("imu.yaml");
    let out = taraz()
        .arg("allan")
        .arg(&log)
        .args(["--window", "900:1000", "--yaml"])
        .arg(&yaml)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--window") && err.contains("spans"), "{err}");
    assert!(!yaml.exists());
    let out = taraz()
        .arg("allan")
        .arg(&log)
        .args(["--window", "10:5"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
}

/// All or nothing: a YAML target in a missing directory fails the run and the JSON file
/// is not written either.
#[test]
fn yaml_failure_writes_no_json() {
    let dir = TempDir::new().unwrap();
    let log = simulate(dir.path());
    let json = dir.path().join("a.json");
    let out = taraz()
        .arg("allan")
        .arg(&log)
        .arg("--json")
        .arg(&json)
        .arg("--yaml")
        .arg(dir.path().join("missing/imu.yaml"))
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(!json.exists());
}
