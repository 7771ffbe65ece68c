//! `taraz align` on a stationary but vibrating log (issues 11 and 13): the static methods
//! refuse it in one line naming the tones (frequency, angle) and `--method inertial`;
//! `--method auto` picks the inertial method and says why; noise from the data says it
//! cannot resolve the white noise and names the flags to give; `auto` picks
//! two-position on examples/scenarios/two-position-turn.toml.

use std::fs;
use std::path::{Path, PathBuf};

use serde_json::Value;
use tempfile::TempDir;

mod common;
use common::taraz;

fn scenarios() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/scenarios")
}

/// Simulates examples/scenarios/`name` (with `duration_s` replaced when given) into `dir`.
fn simulate(dir: &Path, name: &str, duration_s: Option<f64>) -> PathBuf {
    let text = fs::read_to_string(scenarios().join(name)).unwrap();
    let text: String = text
        .lines()
        .map(|l| match duration_s {
            Some(d) if l.trim_start().starts_with("duration_s") => format!("duration_s = {d}"),
            _ => l.to_string(),
        })
        .collect::<Vec<_>>()
        .join("\n");
    common::simulate_toml(dir, &text, &format!("{name}.csv"))
}

const IDLING_SITE: [&str; 6] = ["--lat", "48.1", "--lon", "11.6", "--height", "520"];

/// The string under `key` anywhere in the JSON document.
fn find_str<'a>(j: &'a Value, key: &str) -> Option<&'a str> {
    match j {
        Value::Object(m) => m
            .get(key)
            .and_then(Value::as_str)
            .or_else(|| m.values().find_map(|v| find_str(v, key))),
        Value::Array(a) => a.iter().find_map(|v| find_str(v, key)),
        _ => None,
    }
}

fn stderr_of(out: &std::process::Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// Every static method (and `all`) refuses the idling vehicle: exit 2, one line naming
/// the 13 and 27 Hz tones with their angle amplitudes and `--method inertial`.
#[test]
fn static_methods_refuse_a_vibrating_log() {
    let dir = TempDir::new().unwrap();
    let log = simulate(dir.path(), "idling-vehicle.toml", Some(60.0));
    for method in ["coarse", "traditional", "proposed", "all"] {
        let out = taraz()
            .arg("align")
            .arg(&log)
            .args(IDLING_SITE)
            .args(["--method", method, "--arw", "0.001", "--vrw", "0.0025"])
            .output()
            .unwrap();
        let err = stderr_of(&out);
        assert_eq!(out.status.code(), Some(2), "{method}: {err}");
        assert_eq!(
            err.trim_end().lines().count(),
            1,
            "{method}: one line: {err}"
        );
        for part in [
            "vibrate",
            "13.0 Hz ±0.0",
            "27.0 Hz ±0.0",
            "--method inertial",
        ] {
            assert!(err.contains(part), "{method}: `{part}` missing: {err}");
        }
    }
}

/// `--method auto` on the idling vehicle: without given noise, exit 2 saying the data
/// cannot resolve the white noise and naming `--arw`/`--vrw`; with them, the inertial
/// method, and the JSON's `method_selection` says why (the vibration).
#[test]
fn auto_picks_inertial_on_a_vibrating_log() {
    let dir = TempDir::new().unwrap();
    let log = simulate(dir.path(), "idling-vehicle.toml", Some(60.0));
    let out = taraz()
        .arg("align")
        .arg(&log)
        .args(IDLING_SITE)
        .args(["--method", "auto"])
        .output()
        .unwrap();
    let err = stderr_of(&out);
    assert_eq!(out.status.code(), Some(2), "{err}");
    for part in ["cannot resolve the white noise", "--arw", "--vrw"] {
        assert!(err.contains(part), "`{part}` missing: {err}");
    }
    let out = taraz()
        .arg("align")
        .arg(&log)
        .args(IDLING_SITE)
        .args(["--method", "auto", "--arw", "0.001", "--vrw", "0.0025"])
        .args(["--prior-gyro-bias", "0.01", "--prior-accel-bias", "25"])
        .args(["--json", "-"])
        .output()
        .unwrap();
    let err = stderr_of(&out);
    let j: Value = serde_json::from_slice(&out.stdout)
        .unwrap_or_else(|e| panic!("{e}: status {:?}, {err}", out.status));
    let why = find_str(&j, "method_selection").unwrap();
    assert!(why.contains("vibrate") && why.contains("13.0 Hz"), "{why}");
    assert!(why.contains("moving-base"), "{why}");
    let text = serde_json::to_string(&j).unwrap();
    assert!(text.contains("\"inertial\""), "{text}");
    // The white noise the vibration hides is not printed as a number (the σ·√dt fallback
    // there is the tones' 1.6 °/s): null per hidden axis, with the τ the tones reach.
    let seen = &j["white_noise_seen"];
    assert!(
        seen["arw_deg_sqrt_h"]
            .as_array()
            .unwrap()
            .iter()
            .all(Value::is_null),
        "{seen}"
    );
    assert!(
        seen["unresolved_below_tau_s"].as_f64().unwrap() > 0.0,
        "{seen}"
    );
}

/// `--method auto` on examples/scenarios/two-position-turn.toml: two-position, saying
/// it saw two static positions joined by a 180° turn.
#[test]
fn auto_picks_two_position_on_a_half_turn() {
    let dir = TempDir::new().unwrap();
    let log = simulate(dir.path(), "two-position-turn.toml", None);
    let out = taraz()
        .arg("align")
        .arg(&log)
        .args(["--lat", "45", "--lon", "7", "--height", "250"])
        .args(["--method", "auto", "--arw", "0.03", "--vrw", "0.03"])
        .args(["--json", "-"])
        .output()
        .unwrap();
    let err = stderr_of(&out);
    assert!(out.status.success(), "{err}");
    let j: Value = serde_json::from_slice(&out.stdout).unwrap();
    let why = find_str(&j, "method_selection").unwrap();
    assert!(
        why.contains("2 static positions") && why.contains("180.0°"),
        "{why}"
    );
    let text = serde_json::to_string(&j).unwrap();
    assert!(text.contains("\"two-position\""), "{text}");
}
