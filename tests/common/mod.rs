//! Helpers shared by the command-line tests. Each `tests/cli*.rs` is a crate of its own
//! and uses a part of this module, hence the `dead_code` allowance.
#![allow(dead_code)]

use std::collections::BTreeMap;
use std::fs;
use std::path::{Path, PathBuf};

/// The built binary.
pub const TARAZ: &str = env!("CARGO_BIN_EXE_taraz");

/// `taraz` as an `assert_cmd` command.
pub fn taraz() -> assert_cmd::Command {
    assert_cmd::Command::cargo_bin("taraz").unwrap()
}

/// The site of [`scenario`], as `align` options.
pub const SITE: [&str; 6] = ["--lat", "34.35", "--lon", "58.68", "--height", "1000"];

/// A static scenario at [`SITE`], 50 Hz, roll 1°, pitch −2°, yaw 30°, ARW 0.05 °/√h,
/// VRW 0.05 m/s/√h; with `biases`, accelerometer biases (250, −200, −250) µg and gyro
/// biases (2, 1.5, 2.5) °/h.
pub fn scenario(name: &str, duration_s: f64, seed: u64, biases: bool) -> String {
    let mut s = format!(
        r#"
name = "{name}"
duration_s = {duration_s:?}
rate_hz = 50.0
seed = {seed}
[position]
lat_deg = 34.35
lon_deg = 58.68
height_m = 1000.0
[attitude]
roll_deg = 1.0
pitch_deg = -2.0
yaw_deg = 30.0
[errors]
arw_deg_sqrt_h = 0.05
vrw_m_s_sqrt_h = 0.05
"#
    );
    if biases {
        s.push_str("accel_bias_ug = [250.0, -200.0, -250.0]\ngyro_bias_deg_h = [2.0, 1.5, 2.5]\n");
    }
    s
}

/// Writes `toml` to `dir/NAME.toml` and simulates it into `dir/NAME` (no truth file);
/// returns the log's path.
pub fn simulate_toml(dir: &Path, toml: &str, name: &str) -> PathBuf {
    let sc = dir.join(format!("{name}.toml"));
    fs::write(&sc, toml).unwrap();
    let log = dir.join(name);
    taraz()
        .args(["simulate", "--scenario"])
        .arg(&sc)
        .arg("-o")
        .arg(&log)
        .assert()
        .success();
    log
}

/// Every file below `dir` (recursively) with its bytes; directories as `name/`.
pub fn snapshot(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut m = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in fs::read_dir(&d).unwrap() {
            let e = e.unwrap();
            let p = e.path();
            let name = p.strip_prefix(dir).unwrap().to_string_lossy().into_owned();
            if e.file_type().unwrap().is_dir() {
                m.insert(format!("{name}/"), Vec::new());
                stack.push(p);
            } else {
                m.insert(name, fs::read(&p).unwrap());
            }
        }
    }
    m
}

/// Writes `log` as a rate CSV at `path`.
pub fn write_log(path: &Path, log: &taraz_imu::ImuLog) {
    let mut buf = Vec::new();
    taraz_imu::io::write_csv(&mut buf, log, taraz_imu::DataForm::Rate).unwrap();
    fs::write(path, buf).unwrap();
}
