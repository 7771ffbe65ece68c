//! One heading rule for every method (issue 11, taraz_align::report): a heading that is
//! not observable (σ above `HEADING_SIGMA_LIMIT` = 10°, or gyro-bias limit ≥ the Earth
//! rate) is not claimed — text `—` with the raw value and no `±`, JSON
//! `attitude_deg.heading` and `attitude_sigma_deg.heading` null with
//! `heading_unknown_reason`; a claimed heading keeps its value and σ and a null reason.

use std::fs;
use std::path::{Path, PathBuf};

use assert_cmd::Command;
use serde_json::Value;
use taraz_earth::Geodetic;
use taraz_imu::sim::Scenario;
use taraz_imu::units::DEG;
use taraz_imu::{DataForm, ImuErrorSpec};
use taraz_sins::Attitude;
use tempfile::TempDir;

const SITE: [&str; 6] = ["--lat", "34.35", "--lon", "58.68", "--height", "1000"];

/// Tactical white noise (ARW 0.05 °/√h, VRW 0.05 m/s/√h), no bias, 120 s at rest.
fn log(dir: &Path) -> PathBuf {
    let site = Geodetic::from_degrees(34.35, 58.68, 1000.0);
    let att = Attitude::from_euler(1.0 * DEG, -2.0 * DEG, 30.0 * DEG);
    let spec = ImuErrorSpec::white_noise(0.05, 0.05);
    let log = Scenario::new(site, att, 120.0, 100.0, spec, 21)
        .run()
        .unwrap();
    let p = dir.join("tactical.csv");
    let mut buf = Vec::new();
    taraz_imu::io::write_csv(&mut buf, &log, DataForm::Rate).unwrap();
    fs::write(&p, buf).unwrap();
    p
}

fn align(p: &Path, prior_gyro_deg_h: &str, json: bool) -> (i32, String) {
    let mut c = Command::cargo_bin("taraz").unwrap();
    c.arg("align").arg(p).args(SITE).args([
        "--method",
        "all",
        "--prior-gyro-bias",
        prior_gyro_deg_h,
    ]);
    if json {
        c.args(["--json", "-"]);
    }
    let out = c.output().unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
    )
}

/// The heading line of `method`'s block in the text report.
fn heading_line(text: &str, method: &str) -> String {
    let block = text
        .split(&format!("[{method}]"))
        .nth(1)
        .unwrap_or_else(|| panic!("no [{method}] block in {text}"));
    block
        .lines()
        .find(|l| l.trim_start().starts_with("heading"))
        .unwrap()
        .to_string()
}

#[test]
fn heading_above_the_limit_has_no_value_and_no_sigma_in_every_method() {
    let dir = TempDir::new().unwrap();
    let p = log(dir.path());
    // 10 °/h against Ω cos L = 12.4 °/h: σ_ψ ≈ 46°; 0.1 °/h: σ_ψ ≈ 1.2° (the ARW floor)
    for (prior, claimed) in [("10", false), ("0.1", true)] {
        let (code, out) = align(&p, prior, true);
        assert!(code == 0 || code == 3, "exit {code}: {out}");
        let j: Value = serde_json::from_str(&out).unwrap();
        for m in ["coarse", "traditional", "proposed"] {
            let r = &j["methods"][m];
            assert!(r["error"].is_null(), "{m}: {}", r["error"]);
            let (h, s, why) = (
                &r["attitude_deg"]["heading"],
                &r["attitude_sigma_deg"]["heading"],
                &r["heading_unknown_reason"],
            );
            // today's keys stay, with null for what is not claimed
            assert!(r["heading_raw_deg"].is_f64(), "{m}");
            assert!(r["attitude_sigma_deg"]["roll"].is_f64(), "{m}");
            if claimed {
                assert!(h.is_f64() && s.is_f64() && why.is_null(), "{m}: {r}");
                assert!(s.as_f64().unwrap() < 10.0, "{m}: σ {s}");
            } else {
                assert!(h.is_null() && s.is_null(), "{m}: {r}");
                let why = why.as_str().unwrap();
                assert!(why.starts_with("unobservable"), "{m}: {why}");
                assert_eq!(why, r["observability"]["heading"]["reason"], "{m}");
            }
        }
        let (_, text) = align(&p, prior, false);
        for m in ["coarse", "traditional", "proposed"] {
            let line = heading_line(&text, m);
            assert_eq!(line.contains('±'), claimed, "{m}: {line}");
            assert_eq!(
                line.contains("unknown, not claimed"),
                !claimed,
                "{m}: {line}"
            );
        }
    }
}
