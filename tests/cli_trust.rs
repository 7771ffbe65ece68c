//! `taraz align` on simulated stand-ins for the user mistakes and motions of real logs
//! (issue 11): sanity checks (axes, units, time stamps, latitude sign, a wrong
//! `--attitude`), a log that moves throughout (sway, turntable), quiet spans split by
//! bursts, several windows, `--grade` with noise from the data, and the traditional
//! filter on 600 s of MEMS data. Every test asserts the exit status, the finding's code
//! and that the message names the fix.

use std::path::{Path, PathBuf};

use assert_cmd::Command;
use nalgebra::Vector3;
use serde_json::Value;
use taraz_earth::Geodetic;
use taraz_imu::sim::{Scenario, Sway};
use taraz_imu::units::{DEG, DEG_PER_H, MILLI_G};
use taraz_imu::{ImuErrorSpec, ImuLog, SensorErrors};
use taraz_sins::Attitude;
use tempfile::TempDir;

mod common;

const LAT: f64 = 34.246;
const SITE: [&str; 6] = ["--lat", "34.246", "--lon", "58.0", "--height", "380"];

fn taraz() -> Command {
    Command::cargo_bin("taraz").unwrap()
}

fn site() -> Geodetic {
    Geodetic::from_degrees(LAT, 58.0, 380.0)
}

fn attitude() -> Attitude {
    Attitude::from_euler(0.36 * DEG, 0.92 * DEG, 90.66 * DEG)
}

/// Tactical-grade stand-in: ARW 0.05 °/√h, VRW 0.05 m/s/√h, gyro bias 1 °/h, accel bias
/// 100 µg.
fn tactical() -> ImuErrorSpec {
    let mut s = ImuErrorSpec::white_noise(0.05, 0.05);
    s.gyro.bias = Vector3::new(1.0, -0.8, 0.6) * DEG_PER_H;
    s.accel.bias = Vector3::new(100.0, -80.0, 60.0) * taraz_imu::units::MICRO_G;
    s
}

fn sim(spec: ImuErrorSpec, att: Attitude, duration: f64, seed: u64) -> Scenario {
    Scenario::new(site(), att, duration, 100.0, spec, seed)
}

fn write(dir: &Path, name: &str, log: &ImuLog) -> PathBuf {
    let p = dir.join(name);
    common::write_log(&p, log);
    p
}

struct Run {
    code: i32,
    json: Option<Value>,
    stdout: String,
    stderr: String,
}

fn align(log: &Path, extra: &[&str]) -> Run {
    let out = taraz()
        .arg("align")
        .arg(log)
        .args(SITE)
        .args(["--json", "-"])
        .args(extra)
        .output()
        .unwrap();
    Run {
        code: out.status.code().unwrap_or(-1),
        json: serde_json::from_slice(&out.stdout).ok(),
        stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
    }
}

fn warning_codes(j: &Value) -> Vec<String> {
    j["warnings"]
        .as_array()
        .unwrap()
        .iter()
        .map(|w| w["code"].as_str().unwrap().to_string())
        .collect()
}

fn warning<'a>(j: &'a Value, code: &str) -> Option<&'a str> {
    j["warnings"]
        .as_array()?
        .iter()
        .find(|w| w["code"] == code)
        .and_then(|w| w["message"].as_str())
}

/// Asserts a bad-input refusal (exit 2) carrying `[code]` and naming `fix`.
fn assert_refused(r: &Run, code: &str, fix: &str) {
    assert_eq!(r.code, 2, "stdout {} stderr {}", r.stdout, r.stderr);
    assert!(r.stderr.contains(&format!("[{code}]")), "{}", r.stderr);
    assert!(r.stderr.contains(fix), "{}", r.stderr);
}

/// An RFU log read as FRD: gravity on +z → warning naming `--axes rfu`; read with
/// `--axes rfu` the warning is gone and the roll is the true one.
#[test]
fn rfu_axes_without_the_flag_warn_gravity_up() {
    let dir = TempDir::new().unwrap();
    let mut log = sim(tactical(), attitude(), 120.0, 1).run().unwrap();
    for s in &mut log.samples {
        // FRD → RFU: x_r = y_frd, y_f = x_frd, z_u = −z_frd
        s.gyro = Vector3::new(s.gyro[1], s.gyro[0], -s.gyro[2]);
        s.accel = Vector3::new(s.accel[1], s.accel[0], -s.accel[2]);
    }
    let p = write(dir.path(), "rfu.csv", &log);
    let r = align(&p, &[]);
    let j = r.json.expect(&r.stderr);
    let m = warning(&j, "gravity-up").expect("gravity-up warning");
    assert!(m.contains("--axes rfu"), "{m}");
    let r = align(&p, &["--axes", "rfu"]);
    let j = r.json.expect(&r.stderr);
    assert!(!warning_codes(&j).contains(&"gravity-up".to_string()));
    // roll within 0.05° of the truth (levelling σ with a 100 µg bias is ≈ 0.006°)
    let roll = j["attitude_deg"]["roll"].as_f64().unwrap();
    assert!((roll - 0.36).abs() < 0.05, "roll {roll}");
}

/// Gyro in deg/s read as rad/s (|ω̄| = 57.3 Ω along the Earth rate): exit 2 naming
/// `--gyro-units deg/s`; with the flag, accepted.
#[test]
fn gyro_deg_s_read_as_rad_s_is_refused_naming_the_flag() {
    let dir = TempDir::new().unwrap();
    let mut log = sim(tactical(), attitude(), 120.0, 2).run().unwrap();
    for s in &mut log.samples {
        s.gyro /= DEG;
    }
    let p = write(dir.path(), "degs.csv", &log);
    assert_refused(&align(&p, &[]), "gyro-units", "--gyro-units deg/s");
    let r = align(&p, &["--gyro-units", "deg/s"]);
    assert!(r.code == 0 || r.code == 3, "{}", r.stderr);
}

/// Accelerometer in g read as m/s²: exit 2 naming `--accel-units g`.
#[test]
fn accel_in_g_is_refused_naming_the_unit() {
    let dir = TempDir::new().unwrap();
    let mut log = sim(tactical(), attitude(), 60.0, 3).run().unwrap();
    for s in &mut log.samples {
        s.accel /= taraz_imu::units::G0;
    }
    let p = write(dir.path(), "g.csv", &log);
    // the reader's static check names the unit first (taraz_imu::validate)
    let r = align(&p, &[]);
    assert_eq!(r.code, 2, "{}", r.stderr);
    assert!(r.stderr.contains("--accel-units g"), "{}", r.stderr);
    let r = align(&p, &["--accel-units", "g"]);
    assert_eq!(r.code, 0, "{}", r.stderr);
}

/// 100 Hz stamped in milliseconds (a "0.1 Hz, 3.3 h" log): exit 2 naming the unit.
#[test]
fn millisecond_timestamps_are_refused() {
    let dir = TempDir::new().unwrap();
    let mut log = sim(tactical(), attitude(), 120.0, 4).run().unwrap();
    for s in &mut log.samples {
        s.t *= 1000.0;
    }
    log.dt *= 1000.0;
    let p = write(dir.path(), "ms.csv", &log);
    // refused by the reader (line 3: the first interval), naming the flag
    let r = align(&p, &[]);
    assert_eq!(r.code, 2, "{}", r.stderr);
    assert!(
        r.stderr.contains("milliseconds") && r.stderr.contains("--time-units ms"),
        "{}",
        r.stderr
    );
    // and read with the flag: a 100-Hz, 120-s log
    let r = align(&p, &["--time-units", "ms"]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let j = r.json.expect("json");
    assert!((j["rate_hz"].as_f64().unwrap() - 100.0).abs() < 1e-6, "{j}");
}

/// The wrong sign of `--lat` on a tactical gyro: exit 2 naming the right `--lat`.
#[test]
fn wrong_hemisphere_is_refused() {
    let dir = TempDir::new().unwrap();
    let log = sim(tactical(), attitude(), 120.0, 5).run().unwrap();
    let p = write(dir.path(), "site.csv", &log);
    let out = taraz()
        .arg("align")
        .arg(&p)
        .args(["--lat", "-34.246", "--lon", "58.0", "--height", "380"])
        .output()
        .unwrap();
    let r = Run {
        code: out.status.code().unwrap(),
        json: None,
        stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
    };
    assert_refused(&r, "wrong-hemisphere", "--lat 34.2460");
    // the right sign: accepted, no latitude finding
    let r = align(&p, &[]);
    let j = r.json.expect(&r.stderr);
    assert!(warning_codes(&j).iter().all(|c| !c.contains("latitude")));
}

/// `--attitude 180,0,0` on a level log: exit 2 saying what the accelerometers read.
#[test]
fn a_given_attitude_off_the_accelerometers_is_refused() {
    let dir = TempDir::new().unwrap();
    let log = sim(tactical(), attitude(), 120.0, 6).run().unwrap();
    let p = write(dir.path(), "known.csv", &log);
    assert_refused(
        &align(&p, &["--attitude", "180,0,0"]),
        "attitude-tilt",
        "check --attitude",
    );
    let r = align(&p, &["--attitude", "0.36,0.92,90.66"]);
    assert!(r.code == 0 || r.code == 3, "{}", r.stderr);
}

/// Continuous sway (2° about body x, period 8 s): the plain run and `--auto-window` are
/// refused as moving throughout, the message giving the rate amplitude (2π·2°/8 s ≈
/// 1.57 °/s peak) and the period, and naming `--method inertial`.
#[test]
fn a_swaying_log_is_refused_saying_what_it_saw() {
    let dir = TempDir::new().unwrap();
    let sway = Sway::new(
        Vector3::new(2.0 * DEG, 0.0, 0.0),
        Vector3::new(8.0, 8.0, 8.0),
    );
    let log = sim(tactical(), attitude(), 120.0, 7)
        .with_sway(sway)
        .run()
        .unwrap();
    let p = write(dir.path(), "sway.csv", &log);
    for extra in [&[][..], &["--auto-window"][..]] {
        let r = align(&p, extra);
        assert_eq!(r.code, 2, "{extra:?}: {}", r.stderr);
        assert!(r.stderr.contains("moves throughout"), "{}", r.stderr);
        assert!(r.stderr.contains("--method inertial"), "{}", r.stderr);
        let num_after = |key: &str| -> f64 {
            let i = r
                .stderr
                .find(key)
                .unwrap_or_else(|| panic!("{key}: {}", r.stderr))
                + key.len();
            let s: String = r.stderr[i..]
                .chars()
                .take_while(|c| c.is_ascii_digit() || *c == '.')
                .collect();
            s.parse().unwrap()
        };
        // block averaging over 0.1 s and the noise change the peak by < 5 %
        let amp = num_after("swing by ±");
        assert!((amp - 1.571).abs() < 0.08, "amplitude {amp}");
        let period = num_after("dominant period ");
        assert!((period - 8.0).abs() < 0.5, "period {period}");
    }
}

/// A 10 °/s turntable (level, about the vertical) with a tactical gyro: refused as a
/// steady turn (one turn per 36 s) naming `--method inertial`, with or without
/// `--auto-window`.
#[test]
fn a_turntable_is_refused_as_turning() {
    let dir = TempDir::new().unwrap();
    let level = Attitude::from_euler(0.0, 0.0, 0.0);
    let mut log = sim(tactical(), level, 120.0, 8).run().unwrap();
    let om = taraz_earth::Earth::default().omega_ie;
    let l = LAT * DEG;
    let rate = 10.0 * DEG;
    // body rate of a level body at heading ψ: C_nᵇ ω_ie + ψ̇ ẑ (z down, ψ about it)
    let earth_b = |psi: f64| {
        Vector3::new(
            om * l.cos() * psi.cos(),
            -om * l.cos() * psi.sin(),
            -om * l.sin(),
        )
    };
    let t0 = log.samples[0].t;
    for s in &mut log.samples {
        let psi = rate * (s.t - t0);
        s.gyro += earth_b(psi) - earth_b(0.0) + Vector3::new(0.0, 0.0, rate);
    }
    let p = write(dir.path(), "turntable.csv", &log);
    for extra in [&[][..], &["--auto-window"][..]] {
        let r = align(&p, extra);
        assert_refused(&r, "rotating", "--method inertial");
        assert!(r.stderr.contains("36.0 s"), "{}", r.stderr);
    }
}

/// 300 s quiet, split by two 4-s sway bursts that return to the base attitude: every
/// span is listed, the three are joined and aligned together (≈ 290 s used), and the
/// attitude is within 3σ of the truth.
#[test]
fn quiet_spans_split_by_bursts_are_joined() {
    let dir = TempDir::new().unwrap();
    let amp = Vector3::new(1.0, 0.5, 0.8) * DEG;
    let per = Vector3::new(1.0, 1.3, 0.9);
    let log = sim(tactical(), attitude(), 300.0, 9)
        .with_sway(Sway::burst(amp, per, 100.0, 104.0))
        .with_sway(Sway::burst(amp, per, 200.0, 204.0))
        .run()
        .unwrap();
    let p = write(dir.path(), "bursts.csv", &log);
    let r = align(&p, &["--auto-window"]);
    assert!(r.code == 0, "{}", r.stderr);
    let j = r.json.unwrap();
    assert_eq!(
        j["quiet_spans_s"].as_array().unwrap().len(),
        3,
        "{}",
        j["quiet_spans_s"]
    );
    let used = j["spans_used_s"].as_array().unwrap();
    assert_eq!(used.len(), 3, "{}", j["spans_used_s"]);
    let samples = j["samples_used"].as_u64().unwrap();
    // each burst plus the detector's 1-s windows around it costs < 8 s
    assert!(
        samples > 28_400 && samples < 29_700,
        "samples used {samples}"
    );
    for (k, name) in ["roll", "pitch"].iter().enumerate() {
        let est = j["attitude_deg"][name].as_f64().unwrap();
        let s = j["attitude_sigma_deg"][name].as_f64().unwrap();
        let truth = [0.36, 0.92][k];
        assert!((est - truth).abs() <= 3.0 * s, "{name} {est} ± {s}");
    }
    // --window twice over two quiet spans: used together
    let r = align(&p, &["--window", "0:99", "--window", "106:199"]);
    assert!(r.code == 0, "{}", r.stderr);
    let j = r.json.unwrap();
    assert_eq!(j["spans_used_s"].as_array().unwrap().len(), 2);
    // a moving-base method takes one continuous log only
    let r = align(
        &p,
        &[
            "--method", "inertial", "--window", "0:99", "--window", "106:199",
        ],
    );
    assert_eq!(r.code, 2);
    assert!(r.stderr.contains("static methods only"), "{}", r.stderr);
}

/// Two quiet spans with a 30° turn about the vertical between them: listed, not joined
/// (the longer one is used), and two windows across the turn are refused.
#[test]
fn a_real_move_between_spans_is_not_joined() {
    let dir = TempDir::new().unwrap();
    let level = |yaw: f64| Attitude::from_euler(0.0, 0.0, yaw * DEG);
    let a = sim(tactical(), level(30.0), 150.0, 10).run().unwrap();
    let b = sim(tactical(), level(60.0), 120.0, 11).run().unwrap();
    let gap = sim(tactical(), level(30.0), 5.0, 12).run().unwrap();
    let dt = a.dt;
    let mut samples = a.samples.clone();
    // 5 s turning at 6 °/s about body z (= down for a level body)
    for s in &gap.samples {
        let mut s = *s;
        s.gyro[2] += 6.0 * DEG;
        samples.push(s);
    }
    samples.extend(b.samples.iter().copied());
    for (k, s) in samples.iter_mut().enumerate() {
        s.t = k as f64 * dt;
    }
    let log = ImuLog::new(samples, dt).unwrap();
    let p = write(dir.path(), "move.csv", &log);
    let r = align(&p, &["--auto-window"]);
    assert!(r.code == 0, "{}", r.stderr);
    let j = r.json.unwrap();
    assert!(j["quiet_spans_s"].as_array().unwrap().len() >= 2);
    let used = j["spans_used_s"].as_array().unwrap();
    assert_eq!(used.len(), 1, "{used:?}");
    assert!(
        used[0][1].as_f64().unwrap() <= 150.5,
        "the longer (first) span: {used:?}"
    );
    let r = align(&p, &["--window", "0:149", "--window", "157:270"]);
    assert_eq!(r.code, 2);
    assert!(r.stderr.contains("differ in attitude"), "{}", r.stderr);
}

/// RLG-like log at rest (navigation preset, 0.002 °/√h, output in 2-arcsec pulses: the
/// quantisation adds ≈ 50× more white noise at 100 Hz than the datasheet ARW): `--grade navigation` sets the priors
/// only; the detector's thresholds come from the data, so the whole log is used, the
/// filter noise is the data's and the estimated grade is reported.
#[test]
fn rlg_like_log_with_grade_navigation_is_accepted_whole() {
    let dir = TempDir::new().unwrap();
    let spec = ImuErrorSpec::preset(taraz_imu::Grade::Navigation);
    let mut log = sim(spec, attitude(), 449.0, 13).run().unwrap();
    // pulse output: angle increments in whole 2-arcsec quanta, the remainder carried (as a
    // ring-laser gyro counts fringes), read back as rates
    let quantum = 2.0 / 3600.0 * DEG;
    let mut acc = Vector3::zeros();
    for s in &mut log.samples {
        acc += s.gyro * log.dt;
        let pulses = acc.map(|a: f64| (a / quantum).floor());
        acc -= pulses * quantum;
        s.gyro = pulses * quantum / log.dt;
    }
    let p = write(dir.path(), "rlg.csv", &log);
    let r = align(&p, &["--grade", "navigation"]);
    assert!(r.code == 0 || r.code == 3, "{}", r.stderr);
    let j = r.json.unwrap();
    assert_eq!(j["settings"]["span_selection"], "whole log");
    assert_eq!(j["samples_used"].as_u64().unwrap(), 44_900);
    assert!(j["settings"]["noise"]
        .as_str()
        .unwrap()
        .contains("from the data"));
    // the preset's priors: gyro bias ≈ 0.0042 °/h (0.003 turn-on ⊕ 0.003 instability)
    let pg = j["settings"]["prior_gyro_bias_deg_h"].as_f64().unwrap();
    assert!(pg < 0.01, "{pg}");
    assert!(j["grade_estimate"]["grade"].is_string());
    // combinable with --noise-from-data
    let r = align(&p, &["--grade", "navigation", "--noise-from-data"]);
    assert!(r.code == 0 || r.code == 3, "{}", r.stderr);
}

/// 600 s of an ADIS16405-like MEMS at rest (gyro bias ≈ 1500 °/h, accel bias ≈ 18 mg,
/// ARW 2 °/√h, VRW 0.2 m/s/√h): every static method runs (`--method all`), traditional
/// included; exit 0 (the filters fit: the bias priors are raised to what the data
/// show), the observable biases within 3σ, the gyro biases withheld (heading unknown).
#[test]
fn traditional_is_stable_on_600_s_of_mems() {
    let dir = TempDir::new().unwrap();
    let mut gyro = SensorErrors::white_only(taraz_imu::units::arw_deg_sqrt_h(2.0));
    gyro.bias = Vector3::new(1470.0, -1530.0, 900.0) * DEG_PER_H;
    let mut accel = SensorErrors::white_only(taraz_imu::units::vrw_m_s_sqrt_h(0.2));
    accel.bias = Vector3::new(18.0, -12.0, 15.0) * MILLI_G;
    let spec = ImuErrorSpec {
        name: "adis-like".into(),
        gyro,
        accel,
    };
    let log = sim(spec, attitude(), 600.0, 14).run().unwrap();
    let p = write(dir.path(), "adis.csv", &log);
    let r = align(&p, &["--method", "all"]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let j = r.json.unwrap();
    for m in ["coarse", "traditional", "proposed"] {
        assert!(
            j["methods"][m]["error"].is_null(),
            "{m}: {}",
            j["methods"][m]["error"]
        );
    }
    // the observable biases of the traditional filter within 3 reported σ of the truth
    let t = &j["methods"]["traditional"];
    let truth = [
        ("accel_bias_ug", [18_000.0, -12_000.0, 15_000.0]),
        ("gyro_bias_deg_h", [1470.0, -1530.0, 900.0]),
    ];
    let mut checked = 0;
    for (key, tv) in truth {
        for (i, tv) in tv.iter().enumerate() {
            if let Some(e) = t[key][i].as_f64() {
                let s = t[format!("{key}_sigma")][i].as_f64().unwrap();
                assert!((e - tv).abs() <= 3.0 * s, "{key}[{i}] {e} ± {s} vs {tv}");
                checked += 1;
            }
        }
    }
    // the gyro-bias prior (≈ 1500 °/h) ≫ Ω cos L: the heading is unknown, so the
    // traditional filter withholds its gyro biases (issue 11: its EKF, linearised about a
    // heading wrong by ~100°, claimed them with NEES up to 10⁶ in the field grid,
    // docs/paper-reproduction.md); the vertical accelerometer bias stays
    assert!(checked >= 1, "the vertical accel bias is observable");
    for i in 0..3 {
        assert!(
            t["gyro_bias_deg_h"][i].is_null(),
            "gyro bias {i} claimed with the heading unknown: {}",
            t["gyro_bias_deg_h"][i]
        );
    }
}
