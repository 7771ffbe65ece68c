//! End-to-end tests of the data subcommands (`simulate`, `align`, `allan`,
//! `observability`) through the real binary.
//!
//! Logs are short (120 s at 50 Hz) to keep the suite fast; every tolerance is a reported
//! 3σ or a stated numerical bound.

use std::fs;
use std::path::{Path, PathBuf};

use serde_json::Value;
use tempfile::TempDir;

mod common;
use common::{taraz, write_log, SITE};

/// The test scenario: 120 s at 50 Hz with biases.
fn scenario() -> String {
    common::scenario("test-paper-short", 120.0, 7, true)
}

/// Simulates the test scenario into `dir`; returns (log, truth JSON) paths.
fn simulate(dir: &Path, extra: &[&str], name: &str) -> (PathBuf, PathBuf) {
    let sc = dir.join("scenario.toml");
    fs::write(&sc, scenario()).unwrap();
    let log = dir.join(name);
    let truth = dir.join(format!("{name}.truth.json"));
    taraz()
        .arg("simulate")
        .arg("--scenario")
        .arg(&sc)
        .arg("-o")
        .arg(&log)
        .arg("--truth")
        .arg(&truth)
        .args(extra)
        .assert()
        .success();
    (log, truth)
}

fn read_json(p: &Path) -> Value {
    serde_json::from_str(&fs::read_to_string(p).unwrap()).unwrap()
}

/// Runs `align` with JSON to stdout and returns it.
fn align_json(log: &Path, extra: &[&str]) -> Value {
    let out = taraz()
        .arg("align")
        .arg(log)
        .args(SITE)
        .args(["--json", "-"])
        .args(extra)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "align failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

fn wrap(a: f64) -> f64 {
    (a + 180.0).rem_euclid(360.0) - 180.0
}

/// Every non-null estimate is within 3 reported σ of the truth; returns how many were
/// checked.
fn check_within_3_sigma(j: &Value, truth: &Value, check_heading: bool) -> usize {
    let mut n = 0;
    for (k, name) in ["roll", "pitch", "heading"].iter().enumerate() {
        if k == 2 && !check_heading {
            continue;
        }
        let est = &j["attitude_deg"][name];
        if est.is_null() {
            continue;
        }
        let err = wrap(f(est) - f(&truth["attitude_deg"][name]));
        let s = f(&j["attitude_sigma_deg"][name]);
        assert!(
            err.abs() <= 3.0 * s,
            "{name}: error {err}° > 3σ = {}°",
            3.0 * s
        );
        n += 1;
    }
    for key in ["accel_bias_ug", "gyro_bias_deg_h"] {
        for i in 0..3 {
            let est = &j[key][i];
            if est.is_null() {
                continue;
            }
            let err = f(est) - f(&truth[key][i]);
            let s = f(&j[format!("{key}_sigma")][i]);
            assert!(
                err.abs() <= 3.0 * s,
                "{key}[{i}]: error {err} > 3σ = {}",
                3.0 * s
            );
            n += 1;
        }
    }
    n
}

#[test]
fn simulate_then_align_known_attitude_recovers_truth_within_3_sigma() {
    let dir = TempDir::new().unwrap();
    let (log, truth) = simulate(dir.path(), &[], "log.csv");
    let truth = read_json(&truth);
    for method in ["proposed", "traditional"] {
        let j = align_json(&log, &["--attitude", "1,-2,30", "--method", method]);
        assert_eq!(j["settings"]["mode"], "known-attitude");
        // Known attitude: every bias component is observable and reported.
        for key in ["accel_bias_ug", "gyro_bias_deg_h"] {
            assert!(
                j[key].as_array().unwrap().iter().all(|v| !v.is_null()),
                "{method} {key}"
            );
        }
        let checked = check_within_3_sigma(&j, &truth, true);
        assert_eq!(checked, 9, "{method}: all 3 angles and 6 biases checked");
        // The window used is the whole log: [0, 119.98] s.
        let w = j["window_s"].as_array().unwrap();
        assert_eq!(f(&w[0]), 0.0);
        assert!((f(&w[1]) - 119.98).abs() < 1e-9);
    }
}

#[test]
fn simulate_then_align_unknown_attitude_flags_unobservable_and_recovers_the_rest() {
    let dir = TempDir::new().unwrap();
    let (log, truth) = simulate(dir.path(), &[], "log.csv");
    let truth = read_json(&truth);
    let j = align_json(&log, &[]);
    assert_eq!(j["settings"]["mode"], "unknown-attitude");
    // Without a known attitude the horizontal accelerometer biases are not observable
    // (at roll 1°, pitch −2° the body x, y axes are nearly horizontal).
    assert!(j["accel_bias_ug"][0].is_null());
    assert!(j["accel_bias_ug"][1].is_null());
    assert!(!j["accel_bias_ug"][2].is_null());
    // Heading: the east gyro bias (prior 10 °/h) is not separable from a heading error and
    // is comparable with the horizontal Earth rate 12.4 °/h at 34.35°: unobservable.
    assert!(j["attitude_deg"]["heading"].is_null());
    assert_eq!(j["observability"]["heading"]["observable"], false);
    // Level σ includes the horizontal accelerometer-bias prior: ≥ atan(2000 µg / g)
    // (g = 9.796 m/s² at the site; 1 % margin for the rounding of g).
    let floor = (2000e-6 * 9.80665 / 9.796f64).atan().to_degrees();
    assert!(f(&j["attitude_sigma_deg"]["roll"]) >= 0.99 * floor);
    let checked = check_within_3_sigma(&j, &truth, true);
    assert!(
        checked >= 3,
        "roll, pitch and the vertical accel bias at least"
    );
}

#[test]
fn kf_gins_and_increment_csv_give_the_same_answer_as_rate_csv() {
    let dir = TempDir::new().unwrap();
    let (rate, _) = simulate(dir.path(), &[], "rate.csv");
    let (kf, _) = simulate(dir.path(), &["--format", "kfgins"], "log.txt");
    let (inc, _) = simulate(dir.path(), &["--increments"], "inc.csv");
    let a = align_json(
        &rate,
        &["--attitude", "1,-2,30", "--arw", "0.05", "--vrw", "0.05"],
    );
    let b = align_json(
        &kf,
        &[
            "--format",
            "kfgins",
            "--attitude",
            "1,-2,30",
            "--arw",
            "0.05",
            "--vrw",
            "0.05",
        ],
    );
    let c = align_json(
        &inc,
        &["--attitude", "1,-2,30", "--arw", "0.05", "--vrw", "0.05"],
    );
    for other in [&b, &c] {
        for i in 0..3 {
            // Increments are rate × dt written in shortest round-trip decimal and divided
            // back: relative rounding ~1e-15, far below 1e-6 µg on a 250 µg bias.
            let d = f(&a["accel_bias_ug"][i]) - f(&other["accel_bias_ug"][i]);
            assert!(d.abs() < 1e-6, "accel {i}: {d}");
            let d = f(&a["gyro_bias_deg_h"][i]) - f(&other["gyro_bias_deg_h"][i]);
            assert!(d.abs() < 1e-8, "gyro {i}: {d}");
        }
    }
}

#[test]
fn rfu_log_remapped_with_axes_rfu_matches_the_frd_original() {
    let dir = TempDir::new().unwrap();
    let (frd, _) = simulate(dir.path(), &[], "frd.csv");
    // Rewrite in RFU sensor axes: body = (sensor_y, sensor_x, −sensor_z), so
    // sensor = (body_y, body_x, −body_z).
    let text = fs::read_to_string(&frd).unwrap();
    let mut out = String::from("t,gx,gy,gz,ax,ay,az\n");
    for line in text.lines().skip(1) {
        let v: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
        let row = [v[0], v[2], v[1], -v[3], v[5], v[4], -v[6]];
        let s: Vec<String> = row.iter().map(|x| format!("{x:?}")).collect();
        out.push_str(&s.join(","));
        out.push('\n');
    }
    let rfu = dir.path().join("rfu.csv");
    fs::write(&rfu, out).unwrap();
    let args = ["--attitude", "1,-2,30", "--arw", "0.05", "--vrw", "0.05"];
    let a = align_json(&frd, &args);
    let mut with_axes = args.to_vec();
    with_axes.extend(["--axes", "rfu"]);
    let b = align_json(&rfu, &with_axes);
    // The remap is exact (copies and sign flips): identical numbers.
    for key in ["accel_bias_ug", "gyro_bias_deg_h", "accel_bias_ug_sigma"] {
        assert_eq!(a[key], b[key], "{key}");
    }
    assert_eq!(a["attitude_deg"], b["attitude_deg"]);
    // And without the remap the given attitude disagrees with the accelerometers: refused
    // (sanity check `attitude-tilt`, exit 2), so the test can fail.
    let c = taraz()
        .arg("align")
        .arg(&rfu)
        .args(SITE)
        .args(args)
        .output()
        .unwrap();
    assert_eq!(c.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&c.stderr).contains("[attitude-tilt]"));
}

/// One bad-input case: file content (or raw bytes) and the words the message must have.
struct Bad {
    name: &'static str,
    bytes: Vec<u8>,
    extra: &'static [&'static str],
    expect: &'static [&'static str],
}

fn good_rows(n: usize) -> String {
    let mut s = String::new();
    for k in 0..n {
        let t = k as f64 * 0.02;
        s.push_str(&format!("{t},1e-5,2e-5,-3e-5,0.1,-0.2,-9.79\n"));
    }
    s
}

#[test]
fn every_bad_input_class_exits_2_naming_the_problem_and_leaves_no_output() {
    let header = "t,gx,gy,gz,ax,ay,az\n";
    let ok = good_rows(600);
    let mut cases = vec![
        Bad {
            name: "empty",
            bytes: b"".to_vec(),
            extra: &[],
            expect: &["line 1", "empty"],
        },
        Bad {
            name: "no header",
            bytes: ok.clone().into_bytes(),
            extra: &[],
            expect: &["line 1", "no header"],
        },
        Bad {
            name: "unknown columns",
            bytes: format!("time,a,b,c,d,e,f\n{ok}").into_bytes(),
            extra: &[],
            expect: &["line 1", "gyro x"],
        },
        Bad {
            name: "column count",
            bytes: format!("{header}{}0.2,1,2,3\n", good_rows(10)).into_bytes(),
            extra: &[],
            expect: &["line 12", "found 4 fields, expected 7"],
        },
        Bad {
            name: "not a number",
            bytes: format!("{header}{}0.2,1e-5,abc,0,0,0,-9.8\n", good_rows(10)).into_bytes(),
            extra: &[],
            expect: &["line 12", "'abc'"],
        },
        Bad {
            name: "non-finite",
            bytes: format!("{header}{}0.2,1e-5,NaN,0,0,0,-9.8\n", good_rows(10)).into_bytes(),
            extra: &[],
            expect: &["line 12", "finite"],
        },
        Bad {
            name: "time not increasing",
            bytes: format!("{header}{}0.1,1e-5,0,0,0,0,-9.8\n", good_rows(10)).into_bytes(),
            extra: &[],
            expect: &["line 12", "not after"],
        },
        Bad {
            name: "gap",
            bytes: format!("{header}{}5.0,1e-5,0,0,0,0,-9.8\n", good_rows(10)).into_bytes(),
            extra: &[],
            expect: &["line 12", "gap"],
        },
        Bad {
            name: "rate inconsistent",
            bytes: format!("{header}{}0.181,1e-5,0,0,0,0,-9.8\n", good_rows(10)).into_bytes(),
            extra: &[],
            expect: &["line 12", "inconsistent"],
        },
        Bad {
            name: "one row",
            bytes: format!("{header}0,0,0,0,0,0,-9.8\n").into_bytes(),
            extra: &[],
            expect: &["line 2", "2 data rows"],
        },
        Bad {
            name: "accel in g read as m/s2",
            bytes: format!(
                "{header}{}",
                ok.replace("0.1,-0.2,-9.79", "0.01,-0.02,-0.998")
            )
            .into_bytes(),
            extra: &[],
            expect: &["sample", "accel unit 'g'"],
        },
        Bad {
            name: "bad axis map",
            bytes: format!("{header}{ok}").into_bytes(),
            extra: &["--axes", "x=y,y=y,z=z"],
            expect: &["axis map", "twice"],
        },
        Bad {
            name: "bad unit",
            bytes: format!("{header}{ok}").into_bytes(),
            extra: &["--gyro-units", "furlongs"],
            expect: &["furlongs", "rad/s"],
        },
        Bad {
            name: "bad window",
            bytes: format!("{header}{ok}").into_bytes(),
            extra: &["--window", "50:60"],
            expect: &["--window", "0 samples"],
        },
    ];
    let mut not_utf8 = format!("{header}{}", good_rows(10)).into_bytes();
    not_utf8.extend_from_slice(b"0.2,\xff\xfe,0,0,0,0,-9.8\n");
    cases.push(Bad {
        name: "not utf-8",
        bytes: not_utf8,
        extra: &[],
        expect: &["line 12", "UTF-8"],
    });
    let dir = TempDir::new().unwrap();
    for c in &cases {
        let log = dir.path().join("bad.csv");
        fs::write(&log, &c.bytes).unwrap();
        let json = dir.path().join("out.json");
        let plot = dir.path().join("out.png");
        let out = taraz()
            .arg("align")
            .arg(&log)
            .args(SITE)
            .arg("--json")
            .arg(&json)
            .arg("--plot")
            .arg(&plot)
            .args(c.extra)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{}: stderr {err}", c.name);
        assert!(out.stdout.is_empty(), "{}: stdout not empty", c.name);
        assert_eq!(
            err.lines().count(),
            1,
            "{}: one-line message, got {err}",
            c.name
        );
        for e in c.expect {
            assert!(err.contains(e), "{}: '{e}' not in: {err}", c.name);
        }
        assert!(
            !json.exists() && !plot.exists(),
            "{}: output left behind",
            c.name
        );
        // No temporary files either.
        let left: Vec<_> = fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(left.len(), 1, "{}: {left:?}", c.name);
    }
}

#[test]
fn missing_files_and_bad_scenarios_exit_2_without_partial_output() {
    let dir = TempDir::new().unwrap();
    let out = taraz()
        .arg("align")
        .arg(dir.path().join("nope.csv"))
        .args(SITE)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("cannot open"));
    // Scenario with a typo'd key: TOML error names it; no log written.
    let sc = dir.path().join("bad.toml");
    fs::write(&sc, scenario().replace("rate_hz", "rate_hzz")).unwrap();
    let log = dir.path().join("log.csv");
    let out = taraz()
        .args(["simulate", "--scenario"])
        .arg(&sc)
        .arg("-o")
        .arg(&log)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(out.stdout.is_empty());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("rate_hzz") || err.contains("rate_hz"), "{err}");
    assert!(!log.exists());
    // Out-of-range simulator parameter (negative rate).
    fs::write(&sc, scenario().replace("rate_hz = 50.0", "rate_hz = -5.0")).unwrap();
    let out = taraz()
        .args(["simulate", "--scenario"])
        .arg(&sc)
        .arg("-o")
        .arg(&log)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("rate_hz"));
    assert!(!log.exists());
    // Unwritable output (directory does not exist): exit 2, nothing left.
    fs::write(&sc, scenario()).unwrap();
    let out = taraz()
        .args(["simulate", "--scenario"])
        .arg(&sc)
        .arg("-o")
        .arg(dir.path().join("no/such/dir/log.csv"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("cannot write"));
}

/// Width and height from a PNG's IHDR chunk (after checking the signature).
fn png_size(p: &Path) -> (u32, u32) {
    let b = fs::read(p).unwrap();
    assert_eq!(&b[..8], b"\x89PNG\r\n\x1a\n", "PNG signature");
    assert_eq!(&b[12..16], b"IHDR");
    let w = u32::from_be_bytes([b[16], b[17], b[18], b[19]]);
    let h = u32::from_be_bytes([b[20], b[21], b[22], b[23]]);
    (w, h)
}

fn check_svg(p: &Path, w: u32, h: u32) {
    let s = fs::read_to_string(p).unwrap();
    let start = s.find("<svg").expect("an <svg element");
    assert!(s[..start].trim().is_empty() || s[..start].trim_start().starts_with("<?xml"));
    assert!(s.trim_end().ends_with("</svg>"), "closed svg");
    assert!(s.contains(&format!("width=\"{w}\"")) && s.contains(&format!("height=\"{h}\"")));
    // Well-formed enough: tags balance in count.
    assert_eq!(s.matches("<svg").count(), s.matches("</svg>").count());
    assert!(s.contains("<text"), "has labels");
}

#[test]
fn plots_are_written_as_png_and_svg_with_the_expected_size() {
    let dir = TempDir::new().unwrap();
    let (log, truth) = simulate(dir.path(), &[], "log.csv");
    let png = dir.path().join("align.png");
    let svg = dir.path().join("align.svg");
    for p in [&png, &svg] {
        taraz()
            .arg("align")
            .arg(&log)
            .args(SITE)
            .args(["--attitude", "1,-2,30", "--truth"])
            .arg(&truth)
            .arg("--plot")
            .arg(p)
            .assert()
            .success();
    }
    assert_eq!(png_size(&png), (1500, 1100));
    check_svg(&svg, 1500, 1100);
    let apng = dir.path().join("allan.png");
    let asvg = dir.path().join("allan.svg");
    for p in [&apng, &asvg] {
        taraz()
            .arg("allan")
            .arg(&log)
            .arg("--plot")
            .arg(p)
            .assert()
            .success();
    }
    assert_eq!(png_size(&apng), (1400, 650));
    check_svg(&asvg, 1400, 650);
    // Unknown extension: exit 2 before any work.
    let out = taraz()
        .arg("allan")
        .arg(&log)
        .arg("--plot")
        .arg(dir.path().join("x.gif"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(!dir.path().join("x.gif").exists());
}

#[test]
fn allan_recovers_the_simulated_white_noise() {
    let dir = TempDir::new().unwrap();
    let (log, _) = simulate(dir.path(), &[], "log.csv");
    let out = taraz()
        .arg("allan")
        .arg(&log)
        .args(["--json", "-"])
        .output()
        .unwrap();
    assert!(out.status.success());
    let j: Value = serde_json::from_slice(&out.stdout).unwrap();
    for (sensor, truth) in [("gyro", 0.05), ("accel", 0.05)] {
        for ax in ["x", "y", "z"] {
            let n = f(&j[sensor][ax]["white"]);
            // 6000 samples: the −1/2-slope points use ≥ 20 clusters each (≈ ±10 % per
            // point), averaged over several τ; 20 % is a safe bound.
            assert!((n / truth - 1.0).abs() < 0.2, "{sensor} {ax}: N = {n}");
        }
    }
}

#[test]
fn adis16405_fixture_is_level_with_biases_and_heading_unobservable() {
    let fixture = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("crates/taraz-imu/tests/data/adis16405-static-30s.csv");
    // Calgary, where the data were recorded (the file does not say; README of the fixture).
    let out = taraz()
        .arg("align")
        .arg(&fixture)
        .args([
            "--lat",
            "51.08",
            "--lon",
            "-114.13",
            "--height",
            "1100",
            "--auto-window",
        ])
        .args(["--json", "-"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let j: Value = serde_json::from_slice(&out.stdout).unwrap();
    // Level: the table was level to well under a degree.
    assert!(f(&j["attitude_deg"]["roll"]).abs() < 1.0);
    assert!(f(&j["attitude_deg"]["pitch"]).abs() < 1.0);
    // Heading: a 2 °/√h MEMS gyro over ~20 s cannot see the 9.4 °/h horizontal Earth rate.
    assert!(j["attitude_deg"]["heading"].is_null());
    assert_eq!(j["observability"]["heading"]["observable"], false);
    let reason = j["observability"]["heading"]["reason"].as_str().unwrap();
    assert!(
        reason.contains("unobservable") && reason.contains("Earth rate"),
        "{reason}"
    );
    // The vertical accelerometer bias is reported, with its σ.
    assert!(!j["accel_bias_ug"][2].is_null());
    assert!(f(&j["accel_bias_ug_sigma"][2]) > 0.0);
    // The quiet span lies inside the 30 s log.
    let w = j["window_s"].as_array().unwrap();
    assert!(f(&w[0]) >= 0.0 && f(&w[1]) <= 29.99 + 1e-9 && f(&w[1]) > f(&w[0]));
    // The text report says the same.
    let out = taraz()
        .arg("align")
        .arg(&fixture)
        .args([
            "--lat",
            "51.08",
            "--lon",
            "-114.13",
            "--height",
            "1100",
            "--auto-window",
        ])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("heading: unobservable"), "{text}");
}

#[test]
fn disturbed_log_is_refused_whole_and_aligned_on_its_quiet_span() {
    let dir = TempDir::new().unwrap();
    let sc = dir.path().join("bumped.toml");
    // The test scenario with a 10 s sway burst (someone bumps the table) at 100..110 s.
    let text = format!(
        "{}\n[[sway]]\namplitude_deg = [0.5, 0.3, 0.2]\nperiod_s = [2.0, 3.0, 5.0]\nstart_s = 100.0\nend_s = 110.0\n",
        scenario()
    );
    fs::write(&sc, text).unwrap();
    let log = dir.path().join("bumped.csv");
    let truth = dir.path().join("bumped.json");
    taraz()
        .args(["simulate", "--scenario"])
        .arg(&sc)
        .arg("-o")
        .arg(&log)
        .arg("--truth")
        .arg(&truth)
        .assert()
        .success();
    let out = taraz().arg("align").arg(&log).args(SITE).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("not static") && err.contains("--auto-window"),
        "{err}"
    );
    let j = align_json(&log, &["--auto-window", "--attitude", "1,-2,30"]);
    let w = j["window_s"].as_array().unwrap();
    // The quiet span found lies before the burst (the longest one: 0 .. ~100 s); the
    // detector's 1 s windows may trim up to a window on each side.
    assert!(
        f(&w[0]) < 1.0 && f(&w[1]) <= 100.0 && f(&w[1]) > 95.0,
        "{w:?}"
    );
    let checked = check_within_3_sigma(&j, &read_json(&truth), true);
    assert_eq!(checked, 9);
}

fn observability_rank(extra: &[&str]) -> (u64, Vec<String>) {
    let out = taraz()
        .arg("observability")
        .args(extra)
        .args(["--json", "-"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let j: Value = serde_json::from_slice(&out.stdout).unwrap();
    let dirs = j["unobservable_directions"]
        .as_array()
        .unwrap()
        .iter()
        .map(|d| d.as_str().unwrap().to_string())
        .collect();
    (j["rank"].as_u64().unwrap(), dirs)
}

#[test]
fn observability_ranks_of_the_static_model() {
    // 15 states at rest, velocity only: longitude, latitude and height errors (each with
    // the bias combination that mimics its gravity / Earth-rate effect), two tilt/
    // accelerometer-bias combinations and one heading/gyro-bias combination: rank 9.
    let (r, dirs) = observability_rank(&["--observe", "velocity"]);
    assert_eq!(r, 9);
    assert_eq!(dirs.len(), 6);
    assert!(dirs.iter().any(|d| d == "δp_E"), "{dirs:?}");
    // Adding position: the three position directions become observable: rank 12.
    let (r, dirs) = observability_rank(&["--observe", "velocity,position"]);
    assert_eq!(r, 12);
    assert!(dirs.iter().all(|d| d.contains("ε_")), "{dirs:?}");
    // Velocity and attitude (the paper's known-attitude set-up): every bias observable,
    // only the position stays unobservable: rank 12.
    let (r, dirs) = observability_rank(&["--observe", "velocity,attitude"]);
    assert_eq!(r, 12);
    assert!(
        dirs.iter()
            .all(|d| d.starts_with("δp_") || d.starts_with("δh")),
        "{dirs:?}"
    );
    // The 6-state model of eq. 25 is fully observable from velocity.
    let (r, _) = observability_rank(&["--states", "6", "--observe", "velocity"]);
    assert_eq!(r, 6);
    // Position with the 6-state model is a usage error.
    let out = taraz()
        .args(["observability", "--states", "6", "--observe", "position"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn every_subcommand_has_help() {
    for sub in ["align", "simulate", "allan", "observability"] {
        let out = taraz().args([sub, "--help"]).output().unwrap();
        assert!(out.status.success(), "{sub}");
        assert!(
            String::from_utf8_lossy(&out.stdout).contains("Usage"),
            "{sub}"
        );
    }
    // A usage error (missing --lat) is exit 2 from clap.
    let out = taraz().args(["align", "x.csv"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn monte_carlo_plot_is_written_and_a_bad_extension_exits_2_before_any_run() {
    let dir = TempDir::new().unwrap();
    let png = dir.path().join("mc.png");
    let svg = dir.path().join("mc.svg");
    for (p, method) in [(&png, "traditional"), (&svg, "proposed")] {
        taraz()
            .args(["monte-carlo", "--runs", "3", "--duration", "30", "--quiet"])
            .args(["--plot-method", method, "--plot"])
            .arg(p)
            .assert()
            .success();
    }
    assert_eq!(png_size(&png), (1500, 1100));
    check_svg(&svg, 1500, 1100);
    let bad = dir.path().join("mc.gif");
    let out = taraz()
        .args(["monte-carlo", "--runs", "3", "--duration", "30", "--plot"])
        .arg(&bad)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(out.stdout.is_empty(), "nothing on stdout for a usage error");
    assert!(!bad.exists());
}

#[test]
fn method_all_reports_every_method_in_json_and_text() {
    let dir = TempDir::new().unwrap();
    let (log, _) = simulate(dir.path(), &[], "log.csv");
    let j = align_json(&log, &["--method", "all"]);
    for m in ["coarse", "traditional", "proposed"] {
        assert_eq!(j["methods"][m]["method"], m, "{m}");
        assert!(j["methods"][m]["error"].is_null(), "{m}");
    }
    // the top level is the last filter method's report
    assert_eq!(j["method"], "proposed");
    assert_eq!(j["settings"]["method"], "all");
    assert_eq!(
        j["methods"]["coarse"]["observability"]["accel_biases"]["observable"],
        false
    );
    let out = taraz()
        .arg("align")
        .arg(&log)
        .args(SITE)
        .args(["--method", "all"])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    for m in ["[coarse]", "[traditional]", "[proposed]"] {
        assert!(text.contains(m), "{m} missing: {text}");
    }
}

#[test]
fn monte_carlo_json_has_the_attitude_nees() {
    let out = taraz()
        .args([
            "monte-carlo",
            "--runs",
            "4",
            "--duration",
            "30",
            "--quiet",
            "--json",
        ])
        .output()
        .unwrap();
    assert!(out.status.success());
    let j: Value = serde_json::from_slice(&out.stdout).unwrap();
    for m in ["traditional", "proposed"] {
        let s = &j["methods"][m];
        assert!(f(&s["attitude_nees_mean"]) > 0.0, "{m}");
        let band = s["attitude_nees_band"].as_array().unwrap();
        assert!(f(&band[0]) < f(&band[1]), "{m}");
        let sig = s["attitude_sigma_deg"].as_array().unwrap();
        assert_eq!(sig.len(), 3);
        assert!(sig.iter().all(|v| f(v) > 0.0), "{m}");
    }
}

/// A consumer-grade IMU with 1000 ppm accelerometer scale errors, 1 mrad misalignments and
/// 10 mg biases (the calibration tests' IMU).
fn consumer_spec() -> taraz_imu::ImuErrorSpec {
    use nalgebra::{Matrix3, Vector3};
    use taraz_imu::units::{accel_density_ug_sqrt_hz, gyro_density_deg_s_sqrt_hz, DEG, MILLI_G};
    use taraz_imu::{ImuErrorSpec, SensorErrors};
    let mut accel = SensorErrors::white_only(accel_density_ug_sqrt_hz(70.0));
    accel.scale_factor = Vector3::new(1000e-6, -1000e-6, 1000e-6);
    accel.misalignment = Matrix3::new(0.0, 1e-3, -1e-3, 0.0, 0.0, 1e-3, 0.0, 0.0, 0.0);
    accel.bias = Vector3::new(10.0, -10.0, 10.0) * MILLI_G;
    let mut gyro = SensorErrors::white_only(gyro_density_deg_s_sqrt_hz(0.0028));
    gyro.bias = Vector3::new(0.5, -0.5, 0.5) * DEG;
    ImuErrorSpec {
        name: "cli test".into(),
        gyro,
        accel,
    }
}

/// `taraz calibrate` on a simulated 24-pose log (1000 ppm scale errors, 10 mg biases):
/// the JSON holds the documented keys, the |f| − g residual drops by more than 10× (the
/// accuracy itself is taraz-calib's tests); a single-pose log is a usage error.
#[test]
fn calibrate_a_pose_log() {
    use nalgebra::{Matrix3, Vector3};
    use taraz_imu::sim::{PoseScenario, PoseSchedule};
    use taraz_imu::units::{accel_density_ug_sqrt_hz, gyro_density_deg_s_sqrt_hz, DEG, MILLI_G};
    use taraz_imu::{ImuErrorSpec, SensorErrors};
    let mut accel = SensorErrors::white_only(accel_density_ug_sqrt_hz(70.0));
    accel.scale_factor = Vector3::new(1000e-6, -1000e-6, 1000e-6);
    accel.misalignment = Matrix3::new(0.0, 1e-3, -1e-3, 0.0, 0.0, 1e-3, 0.0, 0.0, 0.0);
    accel.bias = Vector3::new(10.0, -10.0, 10.0) * MILLI_G;
    let mut gyro = SensorErrors::white_only(gyro_density_deg_s_sqrt_hz(0.0028));
    gyro.bias = Vector3::new(0.5, -0.5, 0.5) * DEG;
    let spec = ImuErrorSpec {
        name: "cli test".into(),
        gyro,
        accel,
    };
    let pos = taraz_earth::Geodetic::from_degrees(45.0, 10.0, 100.0);
    let schedule = PoseSchedule::random(24, 3.0, 1.5, 3).with_initial_static(10.0);
    let run = PoseScenario::new(pos, schedule, 100.0, spec, 3)
        .run()
        .unwrap();
    let dir = TempDir::new().unwrap();
    let log = dir.path().join("poses.csv");
    write_log(&log, &run.log);
    let out = taraz()
        .arg("calibrate")
        .arg(&log)
        .args(["--lat", "45", "--height", "100", "--json", "-"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let j: Value = serde_json::from_slice(&out.stdout).unwrap();
    for key in ["misalignment", "scale", "bias"] {
        assert!(j["accel"][key].is_array(), "accel.{key}");
        assert!(
            j["accel"][format!("{key}_sigma")].is_array(),
            "accel.{key}_sigma"
        );
        assert!(j["gyro"][key].is_array(), "gyro.{key}");
    }
    assert!(j["static_intervals"].as_array().unwrap().len() >= 20);
    let after = j["accel"]["residual_rms_m_s2"].as_f64().unwrap();
    let before = j["accel"]["residual_rms_m_s2_before"].as_f64().unwrap();
    assert!(after < 0.1 * before, "residual {before} → {after}");
    // the static log of the other tests has one pose: the fit is degenerate
    let (static_log, _) = simulate(dir.path(), &[], "static.csv");
    let out = taraz()
        .arg("calibrate")
        .arg(&static_log)
        .args(["--lat", "34.35", "--height", "1000"])
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(out.stdout.is_empty());
}

/// `align --calibration FILE` applies a `taraz calibrate` result on read: on a static log
/// of the same IMU, level (accelerometer z reads (1 + 1000 ppm)(−g) + 10 mg: an apparent
/// bias of 10 mg − 1 mg = 9 mg) the vertical accelerometer "bias" drops to the calibration's
/// own error
/// (σ ≈ 0.02 mg from the fit, plus the aligner's σ): below 0.5 mg.
#[test]
fn align_with_a_calibration_file() {
    use taraz_imu::sim::{PoseScenario, PoseSchedule, Scenario};
    use taraz_sins::Attitude;
    let dir = TempDir::new().unwrap();
    let pos = taraz_earth::Geodetic::from_degrees(45.0, 10.0, 100.0);
    let schedule = PoseSchedule::random(36, 3.0, 1.5, 5).with_initial_static(10.0);
    let run = PoseScenario::new(pos, schedule, 100.0, consumer_spec(), 5)
        .run()
        .unwrap();
    let poses = dir.path().join("poses.csv");
    write_log(&poses, &run.log);
    let cal = dir.path().join("cal.json");
    taraz()
        .arg("calibrate")
        .arg(&poses)
        .args(["--lat", "45", "--height", "100", "--json"])
        .arg(&cal)
        .assert()
        .success();
    let level = Scenario::new(pos, Attitude::identity(), 60.0, 100.0, consumer_spec(), 6)
        .run()
        .unwrap();
    let log = dir.path().join("static.csv");
    write_log(&log, &level);
    let site = [
        "--lat", "45", "--lon", "10", "--height", "100", "--json", "-",
    ];
    let z_bias = |extra: &[&str]| -> f64 {
        let out = taraz()
            .arg("align")
            .arg(&log)
            .args(site)
            .args(extra)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let j: Value = serde_json::from_slice(&out.stdout).unwrap();
        j["accel_bias_ug"][2].as_f64().unwrap()
    };
    let raw = z_bias(&[]);
    let cal_arg = cal.to_str().unwrap();
    let calibrated = z_bias(&["--calibration", cal_arg]);
    assert!(
        (raw - 9_000.0).abs() < 500.0,
        "uncalibrated z bias {raw} µg"
    );
    assert!(
        calibrated.abs() < 500.0,
        "calibrated z bias {calibrated} µg"
    );
    // a missing calibration file is a usage error naming the flag
    let out = taraz()
        .arg("align")
        .arg(&log)
        .args(site)
        .args(["--calibration", "/nonexistent/cal.json"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--calibration"));
}

/// Runs `taraz ARGS` with stdout a pipe whose read end is closed before the first write
/// and TMPDIR set to `tmp`; returns the exit status and stderr.
#[cfg(unix)]
fn run_with_closed_stdout(
    args: &[&std::ffi::OsStr],
    tmp: &Path,
) -> (std::process::ExitStatus, String) {
    use std::io::Read;
    use std::process::Stdio;
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_taraz"))
        .args(args)
        .env("TMPDIR", tmp)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let mut err = String::new();
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut err)
        .unwrap();
    (child.wait().unwrap(), err)
}

#[cfg(unix)]
#[test]
fn a_closed_stdout_ends_quietly_by_sigpipe_not_a_panic() {
    use std::os::unix::process::ExitStatusExt;
    let dir = TempDir::new().unwrap();
    let (log, _) = simulate(dir.path(), &[], "pipe.csv");
    let os = |s: &'static str| std::ffi::OsStr::new(s);
    let mut align: Vec<&std::ffi::OsStr> = vec![os("align"), log.as_os_str()];
    align.extend(SITE.iter().map(|s| os(s)));
    let mut align_json = align.clone();
    align_json.extend([os("--json"), os("-")]);
    for args in [
        vec![os("reproduce"), os("--duration"), os("60")],
        align,
        align_json,
    ] {
        // The process dies by SIGPIPE while copying `--json -` out of its temporary file:
        // that file must not be left behind (it was, in $TMPDIR, before its name was
        // removed at staging).
        let tmp = TempDir::new().unwrap();
        let (status, err) = run_with_closed_stdout(&args, tmp.path());
        let left: Vec<_> = fs::read_dir(tmp.path()).unwrap().collect();
        assert!(left.is_empty(), "{args:?}: left in TMPDIR: {left:?}");
        assert_ne!(status.code(), Some(101), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        // SIGPIPE is 13 on Linux and macOS.
        assert_eq!(status.signal(), Some(13), "{args:?}: {status:?} {err}");
        assert!(err.is_empty(), "{args:?}: {err}");
    }
}

/// Runs `taraz ARGS`, expecting exit 2 with one line on stderr containing `needle` and
/// nothing on stdout.
fn expect_usage(args: &[&std::ffi::OsStr], needle: &str) {
    let out = taraz().args(args).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
    assert!(out.stdout.is_empty(), "{args:?}: stdout not empty");
    assert_eq!(err.lines().count(), 1, "{args:?}: {err}");
    assert!(err.contains(needle), "{args:?}: {err}");
}

/// `align LOG SITE EXTRA…` as OS strings.
fn align_args<'a>(log: &'a Path, extra: &[&'a std::ffi::OsStr]) -> Vec<&'a std::ffi::OsStr> {
    let mut v: Vec<&std::ffi::OsStr> = vec!["align".as_ref(), log.as_os_str()];
    v.extend(SITE.iter().map(std::ffi::OsStr::new));
    v.extend_from_slice(extra);
    v
}

#[test]
fn an_output_that_is_an_input_or_another_output_is_refused_and_nothing_changes() {
    let dir = TempDir::new().unwrap();
    let (log, truth) = simulate(dir.path(), &[], "keep.csv");
    let before = fs::read(&log).unwrap();
    let truth_before = fs::read(&truth).unwrap();
    let os = |s: &'static str| std::ffi::OsStr::new(s);
    // The same file by another spelling and through a hard link: identity, not strings.
    let dotted = dir.path().join(".").join("keep.csv");
    let linked = dir.path().join("linked.csv");
    fs::hard_link(&log, &linked).unwrap();
    for out in [log.as_os_str(), dotted.as_os_str(), linked.as_os_str()] {
        expect_usage(
            &align_args(&log, &[os("--json"), out]),
            "same file as the log",
        );
    }
    expect_usage(
        &align_args(
            &log,
            &[
                os("--truth"),
                truth.as_os_str(),
                os("--json"),
                truth.as_os_str(),
            ],
        ),
        "same file as --truth",
    );
    let png = dir.path().join("twice.png");
    expect_usage(
        &align_args(
            &log,
            &[os("--json"), png.as_os_str(), os("--plot"), png.as_os_str()],
        ),
        "same file as --json",
    );
    assert!(!png.exists());
    expect_usage(
        &[
            os("allan"),
            log.as_os_str(),
            os("--json"),
            dotted.as_os_str(),
        ],
        "same file as the log",
    );
    assert_eq!(fs::read(&log).unwrap(), before, "the log was changed");
    assert_eq!(
        fs::read(&truth).unwrap(),
        truth_before,
        "the truth was changed"
    );
    // simulate: the log and the truth on one new file, or over the scenario.
    let sc = dir.path().join("scenario.toml");
    let x = dir.path().join("x.csv");
    fn sim<'a>(sc: &'a Path, o: &'a Path, t: &'a Path) -> Vec<&'a std::ffi::OsStr> {
        let os = |s: &'static str| std::ffi::OsStr::new(s);
        vec![
            os("simulate"),
            os("--scenario"),
            sc.as_os_str(),
            os("-o"),
            o.as_os_str(),
            os("--truth"),
            t.as_os_str(),
        ]
    }
    expect_usage(&sim(&sc, &x, &x), "same file as -o");
    assert!(!x.exists());
    let sc_before = fs::read(&sc).unwrap();
    expect_usage(&sim(&sc, &sc, &x), "same file as --scenario");
    assert_eq!(fs::read(&sc).unwrap(), sc_before);
    // Only the files made above are in the directory (no temporaries).
    let mut names: Vec<String> = fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(
        names,
        [
            "keep.csv",
            "keep.csv.truth.json",
            "linked.csv",
            "scenario.toml"
        ]
    );
}

#[test]
fn several_outputs_are_written_all_or_nothing() {
    let dir = TempDir::new().unwrap();
    let (log, _) = simulate(dir.path(), &[], "all.csv");
    let os = |s: &'static str| std::ffi::OsStr::new(s);
    let a = dir.path().join("a.json");
    fs::write(&a, "old\n").unwrap();
    let bad = dir.path().join("nodir").join("x.png");
    expect_usage(
        &align_args(
            &log,
            &[os("--json"), a.as_os_str(), os("--plot"), bad.as_os_str()],
        ),
        "does not exist",
    );
    assert_eq!(
        fs::read_to_string(&a).unwrap(),
        "old\n",
        "--json was written"
    );
    // The plot staged first, the JSON failing: the plot is not written either.
    let png = dir.path().join("p.png");
    let bad_json = dir.path().join("nodir").join("x.json");
    expect_usage(
        &align_args(
            &log,
            &[
                os("--json"),
                bad_json.as_os_str(),
                os("--plot"),
                png.as_os_str(),
            ],
        ),
        "does not exist",
    );
    assert!(!png.exists(), "--plot was written");
    let mut names: Vec<String> = fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(
        names,
        ["a.json", "all.csv", "all.csv.truth.json", "scenario.toml"]
    );
    // Both good: both written; a replaced file keeps its permissions.
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        fs::set_permissions(&a, fs::Permissions::from_mode(0o640)).unwrap();
        taraz()
            .args(align_args(
                &log,
                &[os("--json"), a.as_os_str(), os("--plot"), png.as_os_str()],
            ))
            .assert()
            .success();
        assert_eq!(
            fs::metadata(&a).unwrap().permissions().mode() & 0o777,
            0o640
        );
        assert!(read_json(&a).is_object());
        assert!(png_size(&png).0 > 0);
    }
}

#[cfg(unix)]
#[test]
fn non_regular_outputs_are_written_in_place() {
    use std::os::unix::fs::FileTypeExt;
    let dir = TempDir::new().unwrap();
    let (log, _) = simulate(dir.path(), &[], "dev.csv");
    let os = |s: &'static str| std::ffi::OsStr::new(s);
    taraz()
        .args(align_args(&log, &[os("--json"), os("/dev/null")]))
        .assert()
        .success();
    assert!(fs::metadata("/dev/null")
        .unwrap()
        .file_type()
        .is_char_device());
    // A FIFO stays a FIFO and its reader gets the JSON.
    let fifo = dir.path().join("out.fifo");
    let st = std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap();
    assert!(st.success());
    let reader = {
        let fifo = fifo.clone();
        std::thread::spawn(move || fs::read_to_string(fifo).unwrap())
    };
    let out = taraz()
        .args(align_args(&log, &[os("--json"), fifo.as_os_str()]))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        fs::symlink_metadata(&fifo).unwrap().file_type().is_fifo(),
        "the FIFO was replaced"
    );
    let text = reader.join().unwrap();
    let v: Value = serde_json::from_str(&text).unwrap();
    assert!(v.is_object());
}

#[test]
fn dash_reads_the_log_from_stdin() {
    let dir = TempDir::new().unwrap();
    let (log, _) = simulate(dir.path(), &[], "stdin.csv");
    let from_file = align_json(&log, &[]);
    let out = taraz()
        .args(["align", "-"])
        .args(SITE)
        .args(["--json", "-"])
        .pipe_stdin(&log)
        .unwrap()
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let from_stdin: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(from_stdin["accel_bias_ug"], from_file["accel_bias_ug"]);
    assert_eq!(from_stdin["gyro_bias_deg_h"], from_file["gyro_bias_deg_h"]);
    assert_eq!(from_stdin["samples_used"], 6000);
    let out = taraz()
        .args(["allan", "-", "--json", "-"])
        .pipe_stdin(&log)
        .unwrap()
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["samples"], 6000);
    // A bad stdin is named as such (exit 2, one line).
    let out = taraz()
        .args(["allan", "-"])
        .write_stdin("t,gx,gy,gz,ax,ay,az\n0,a,0,0,0,0,9.8\n")
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(out.stdout.is_empty());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.starts_with("taraz: stdin: "), "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
}

/// A filter far outside its NIS band is a misfit: the ADIS16405 fixture (white noise
/// ≈ 2.5 °/√h, 0.2–0.3 m/s/√h) through the traditional aligner told ARW 0.02 °/√h and
/// VRW 0.002 m/s/√h writes its report and JSON with `warnings` (code `nis-high`), calls
/// nothing observable and exits 3; with the noise from the data (the default) it fits and
/// exits 0 — its bias priors raised to what the data shows (gyro ≥ |ω̄| − Ω).
#[test]
fn a_misfit_filter_warns_and_exits_3() {
    let log = "crates/taraz-imu/tests/data/adis16405-static-30s.csv";
    let site = [
        "--lat",
        "51.08",
        "--lon",
        "-114.13",
        "--height",
        "1100",
        "--auto-window",
    ];
    let out = taraz()
        .args(["align", log])
        .args(site)
        .args(["--method", "traditional", "--arw", "0.02", "--vrw", "0.002"])
        .args(["--json", "-"])
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(3),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let j: Value = serde_json::from_slice(&out.stdout).unwrap();
    let w = j["warnings"].as_array().unwrap();
    assert!(w.iter().any(|w| w["code"] == "nis-high"), "{w:?}");
    for c in ["roll", "pitch", "accel_bias_z"] {
        assert_eq!(j["observability"][c]["observable"], false, "{c}");
    }
    assert!(String::from_utf8_lossy(&out.stderr).contains("does not fit"));
    let out = taraz()
        .args(["align", log])
        .args(site)
        .args(["--method", "traditional", "--json", "-"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0));
    let j: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(j["warnings"].as_array().unwrap().is_empty());
    assert!(j["settings"]["prior_gyro_bias_deg_h"].as_f64().unwrap() > 1000.0);
}
