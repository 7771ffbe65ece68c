//! `taraz align` with the position methods through the real binary: a simulated log of
//! three static positions (headings 30°, 210°, 120°; 120 s each, 20-s turns about the
//! vertical; tactical grade, lat 45°) written as CSV.

use std::path::Path;

use assert_cmd::Command;
use nalgebra::Vector3;
use serde_json::Value;
use taraz_imu::sim::{PoseScenario, PoseSchedule};
use taraz_imu::units::{DEG_PER_H, MICRO_G};
use taraz_imu::{ImuErrorSpec, ImuLog};
use taraz_sins::Attitude;
use tempfile::TempDir;

const HEADINGS_DEG: [f64; 3] = [30.0, 210.0, 120.0];

fn positions_log(n_poses: usize) -> ImuLog {
    let site = taraz_earth::Geodetic::from_degrees(45.0, 10.0, 100.0);
    let poses = HEADINGS_DEG[..n_poses]
        .iter()
        .map(|h| Attitude::from_euler_degrees(0.5, -0.3, *h))
        .collect();
    let spec = ImuErrorSpec::white_noise(0.03, 0.05)
        .with_gyro_bias(Vector3::repeat(DEG_PER_H))
        .with_accel_bias(Vector3::repeat(100.0 * MICRO_G));
    PoseScenario::new(site, PoseSchedule::new(poses, 120.0, 20.0), 100.0, spec, 5)
        .run()
        .unwrap()
        .log
}

mod common;
use common::write_log;

/// Runs `align --method METHOD --json -` on `log`; the parsed JSON.
fn align_json(log: &Path, method: &str) -> Value {
    let out = Command::cargo_bin("taraz")
        .unwrap()
        .arg("align")
        .arg(log)
        .args(["--lat", "45", "--lon", "10", "--height", "100"])
        .args(["--method", method, "--arw", "0.03", "--vrw", "0.05"])
        .args(["--prior-gyro-bias", "3", "--prior-accel-bias", "1000"])
        .args(["--json", "-"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{method}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

fn heading_diff(a: f64, b: f64) -> f64 {
    (a - b + 180.0).rem_euclid(360.0) - 180.0
}

/// The keys `align` always has, the bias keys with their `_sigma` twins, and one entry
/// per position with its attitude and σ; each position's heading within 3σ (+ 0.01° of
/// the printed rounding) of its pose.
fn check_keys(j: &Value, method: &str, n_positions: usize) {
    assert_eq!(j["method"], method);
    for k in ["roll", "pitch", "heading"] {
        // a heading that is not claimed has no σ either (taraz_align::report, issue 11)
        let claimed = !j["attitude_deg"][k].is_null();
        assert_eq!(
            j["attitude_sigma_deg"][k].is_f64(),
            claimed,
            "attitude_sigma_deg.{k}"
        );
        assert!(j["attitude_deg"].get(k).is_some(), "attitude_deg.{k}");
    }
    assert_eq!(
        j["heading_unknown_reason"].is_string(),
        j["attitude_deg"]["heading"].is_null(),
        "heading_unknown_reason {}",
        j["heading_unknown_reason"]
    );
    for k in ["accel_bias_ug", "gyro_bias_deg_h"] {
        assert_eq!(j[k].as_array().map(Vec::len), Some(3), "{k}");
        let s = format!("{k}_sigma");
        assert!(
            j[&s].as_array().unwrap().iter().all(Value::is_f64),
            "{s}: {}",
            j[&s]
        );
    }
    let pos = j["positions"].as_array().expect("positions");
    assert_eq!(pos.len(), n_positions, "{method}: positions");
    for p in pos {
        assert_eq!(p["span_s"].as_array().map(Vec::len), Some(2));
        for k in ["roll", "pitch", "heading"] {
            assert!(p["attitude_deg"][k].is_f64() && p["attitude_sigma_deg"][k].is_f64());
        }
    }
}

/// Three positions: `two-position` uses the first and the last, `multi-position` all
/// three; every bias is observable (numbers, not null); each position's heading is its
/// pose's within 3σ.
#[test]
fn position_methods_report_every_position() {
    let dir = TempDir::new().unwrap();
    let path = dir.path().join("positions.csv");
    write_log(&path, &positions_log(3));
    for (method, used) in [
        ("two-position", vec![0, 2]),
        ("multi-position", vec![0, 1, 2]),
    ] {
        let j = align_json(&path, method);
        check_keys(&j, method, used.len());
        for k in ["accel_bias_ug", "gyro_bias_deg_h"] {
            assert!(
                j[k].as_array().unwrap().iter().all(Value::is_f64),
                "{method}: {k} {}",
                j[k]
            );
        }
        assert!(
            j["attitude_deg"]["heading"].is_f64(),
            "{method}: heading {}",
            j
        );
        for (p, &i) in j["positions"].as_array().unwrap().iter().zip(&used) {
            let h = p["attitude_deg"]["heading"].as_f64().unwrap();
            let s = p["attitude_sigma_deg"]["heading"].as_f64().unwrap();
            let d = heading_diff(h, HEADINGS_DEG[i]);
            assert!(
                d.abs() < 3.0 * s + 0.01,
                "{method} position {i}: {h}° (σ {s}°)"
            );
        }
    }
}

/// One position only (no turn): the heading and the horizontal biases are unobservable —
/// null in the JSON, their `_sigma` twins still numbers; the vertical biases are numbers.
#[test]
fn one_position_prints_null_where_unobservable() {
    let dir = TempDir::new().unwrap();
    let path = dir.path().join("one.csv");
    write_log(&path, &positions_log(1));
    let j = align_json(&path, "two-position");
    check_keys(&j, "two-position", 1);
    assert!(
        j["attitude_deg"]["heading"].is_null(),
        "{}",
        j["attitude_deg"]
    );
    for k in ["accel_bias_ug", "gyro_bias_deg_h"] {
        let v = j[k].as_array().unwrap();
        assert!(v[0].is_null() && v[1].is_null(), "{k}: {}", j[k]);
        assert!(v[2].is_f64(), "{k}: {}", j[k]);
    }
}
