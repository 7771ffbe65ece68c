//! Issue 11: the `monte-carlo` command counts what the report claims (one rule with
//! `align` and the field Monte Carlo, `taraz_scenario::field::Claims`): a heading σ
//! above `HEADING_SIGMA_LIMIT` (10°) is not in the attitude NEES nor in the mean σ, and
//! the output says how many runs claimed a heading; `align`'s text and JSON quote the
//! same reason (with the same heading σ) for a heading not claimed.

use std::fs;

use assert_cmd::Command;
use serde_json::Value;
use taraz_earth::Geodetic;
use taraz_imu::sim::Scenario;
use taraz_imu::units::DEG;
use taraz_imu::{DataForm, ImuErrorSpec};
use taraz_sins::Attitude;
use tempfile::TempDir;

fn mc(mode: &str, json: bool) -> String {
    let mut c = Command::cargo_bin("taraz").unwrap();
    c.args([
        "monte-carlo",
        "--runs",
        "3",
        "--duration",
        "30",
        "--quiet",
        "--mode",
        mode,
    ]);
    if json {
        c.arg("--json");
    }
    let out = c.output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

/// Unknown attitude over 30 s: heading σ of tens of degrees (tactical gyro-bias prior
/// 10 °/h against Ω cos L ≈ 12.4 °/h) — below the old 90° cut, above 10° — so no run
/// claims it and the NEES has the tilt's 2 dof; with the attitude given every run claims
/// it (3 dof). Text and JSON say the same.
#[test]
fn monte_carlo_counts_only_claimed_headings() {
    for (mode, claimed, dim) in [("unknown-attitude", 0, 2.0), ("known-attitude", 3, 3.0)] {
        let j: Value = serde_json::from_str(&mc(mode, true)).unwrap();
        let text = mc(mode, false);
        for m in ["traditional", "proposed"] {
            let s = &j["methods"][m];
            assert_eq!(s["heading_claimed_runs"], claimed, "{mode} {m}");
            assert_eq!(s["attitude_nees_dim"].as_f64().unwrap(), dim, "{mode} {m}");
            let sig = s["attitude_sigma_deg"].as_array().unwrap();
            assert_eq!(sig[2].is_null(), claimed == 0, "{mode} {m}: {sig:?}");
            assert!(sig[0].as_f64().unwrap() > 0.0, "{mode} {m}");
        }
        let line = format!("heading claimed in {claimed}/3 runs");
        assert_eq!(text.matches(&line).count(), 2, "{mode}: {text}");
        let att: Vec<&str> = text
            .lines()
            .filter(|l| l.trim_start().starts_with("attitude:"))
            .collect();
        assert_eq!(att.len(), 2, "{mode}: {text}");
        for l in att {
            assert!(l.contains(&format!("(dim {dim:.1})")), "{mode}: {l}");
            assert_eq!(l.contains(", —]°"), claimed == 0, "{mode}: {l}");
        }
    }
}

/// The heading reason of `align` (it quotes the heading σ): the text's observability line
/// is the JSON's `heading_unknown_reason` (and `observability.heading.reason`) verbatim.
#[test]
fn align_text_and_json_quote_the_same_heading_reason() {
    let dir = TempDir::new().unwrap();
    let site = Geodetic::from_degrees(34.35, 58.68, 1000.0);
    let att = Attitude::from_euler(1.0 * DEG, -2.0 * DEG, 30.0 * DEG);
    let log = Scenario::new(
        site,
        att,
        60.0,
        50.0,
        ImuErrorSpec::white_noise(0.05, 0.05),
        7,
    )
    .run()
    .unwrap();
    let p = dir.path().join("log.csv");
    let mut buf = Vec::new();
    taraz_imu::io::write_csv(&mut buf, &log, DataForm::Rate).unwrap();
    fs::write(&p, buf).unwrap();
    let run = |json: bool| {
        let mut c = Command::cargo_bin("taraz").unwrap();
        c.arg("align").arg(&p).args([
            "--lat", "34.35", "--lon", "58.68", "--height", "1000", "--method", "all",
        ]);
        if json {
            c.args(["--json", "-"]);
        }
        String::from_utf8(c.output().unwrap().stdout).unwrap()
    };
    let j: Value = serde_json::from_str(&run(true)).unwrap();
    let text = run(false);
    for m in ["coarse", "traditional", "proposed"] {
        let r = &j["methods"][m];
        let why = r["heading_unknown_reason"]
            .as_str()
            .unwrap_or_else(|| panic!("{m}: {r}"));
        assert!(why.contains("heading σ"), "{m}: {why}");
        assert_eq!(why, r["observability"]["heading"]["reason"], "{m}");
        let block = text.split(&format!("[{m}]")).nth(1).unwrap();
        let line = block
            .lines()
            .find(|l| l.trim_start().starts_with("heading:"))
            .unwrap_or_else(|| panic!("{m}: {block}"));
        assert_eq!(line.trim_start(), format!("heading: {why}"), "{m}");
    }
}
