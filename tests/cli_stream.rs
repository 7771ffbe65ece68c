//! The streamed `taraz align FILE` (passes over the file, memory bounded by the span)
//! against the in-memory path (`--in-memory`, hidden; the whole log loaded as before):
//! the same logs must give byte-identical stdout (JSON or text report), the same exit
//! status and the same error message.
//!
//! Byte identity is the bound, not a tolerance: every statistic the streamed path feeds
//! into a printed number is bit-identical to the in-memory one (plain sums in sample
//! order for the means, the grade and the sanity checks; the same samples, in the same
//! order and with the same time stamps, into the aligners; the Allan noise from the same
//! samples while the span is under `NOISE_PREFIX_SAMPLES`). The one place that differs in
//! rounding — the Welford/Chan-merged span statistics behind the detector thresholds, the
//! prior floors and the attitude-change tests — only decides comparisons far from their
//! thresholds on these logs, so it cannot change a printed digit here.
//!
//! Logs are short (120 s at 50 Hz, well under the prefix cap) to keep the suite fast.

use std::fs;
use std::path::{Path, PathBuf};
use std::process::Output;

use tempfile::TempDir;

mod common;
use common::{taraz, SITE};

/// 120 s at 50 Hz with biases.
fn scenario() -> String {
    common::scenario("stream-test", 120.0, 11, true)
}

/// A sway burst of two whole periods (the attitude returns to where it was).
fn burst(start: f64) -> String {
    format!(
        "\n[[sway]]\namplitude_deg = [0.5, 0.3, 0.2]\nperiod_s = [2.0, 2.0, 2.0]\nstart_s = {start}\nend_s = {}\n",
        start + 4.0
    )
}

/// Simulates the scenario + `extra` TOML into `dir/name`.
fn simulate(dir: &Path, extra: &str, name: &str) -> PathBuf {
    common::simulate_toml(dir, &format!("{}{extra}", scenario()), name)
}

fn align(log: &Path, args: &[&str], in_memory: bool) -> Output {
    let mut c = taraz();
    c.arg("align").arg(log).args(SITE).args(args);
    // files up to 16 MiB are read into memory by default: stream every file here
    c.arg(if in_memory {
        "--in-memory"
    } else {
        "--stream-above=0"
    });
    c.output().unwrap()
}

/// Runs both paths; asserts the same status, stdout and stderr; returns the streamed run.
fn same(log: &Path, args: &[&str]) -> Output {
    let s = align(log, args, false);
    let m = align(log, args, true);
    let text = |o: &Output| {
        format!(
            "status {:?}\nstdout:\n{}\nstderr:\n{}",
            o.status.code(),
            String::from_utf8_lossy(&o.stdout),
            String::from_utf8_lossy(&o.stderr)
        )
    };
    assert_eq!(s.status.code(), m.status.code(), "{args:?}\n{}", text(&s));
    assert!(
        s.stdout == m.stdout,
        "{args:?}: stdout differs\nstreamed {}\nin memory {}",
        text(&s),
        text(&m)
    );
    assert_eq!(
        String::from_utf8_lossy(&s.stderr),
        String::from_utf8_lossy(&m.stderr),
        "{args:?}"
    );
    s
}

fn json(o: &Output) -> serde_json::Value {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice(&o.stdout).unwrap()
}

#[test]
fn static_log_gives_the_same_json_and_report_for_every_static_method() {
    let dir = TempDir::new().unwrap();
    let log = simulate(dir.path(), "", "static.csv");
    for method in ["proposed", "traditional", "coarse", "all"] {
        let j = json(&same(&log, &["--method", method, "--json", "-"]));
        assert_eq!(j["settings"]["span_selection"], "whole log", "{method}");
        json(&same(
            &log,
            &["--method", method, "--json", "-", "--attitude", "1,-2,30"],
        ));
    }
    // the text report, and the same with a grade and given noise
    let o = same(&log, &["--method", "all"]);
    assert!(o.status.success() && !o.stdout.is_empty());
    json(&same(
        &log,
        &[
            "--grade", "tactical", "--arw", "0.05", "--vrw", "0.05", "--json", "-",
        ],
    ));
    // the whole log as an auto window, and one given window
    let j = json(&same(&log, &["--auto-window", "--json", "-"]));
    assert_eq!(
        j["settings"]["span_selection"],
        "auto-window (whole log is quiet)"
    );
    let j = json(&same(
        &log,
        &["--window", "20.01:87.3", "--method", "all", "--json", "-"],
    ));
    assert_eq!(j["settings"]["span_selection"], "--window");
    // a window holding the whole log
    let j = json(&same(&log, &["--window", "0:1000", "--json", "-"]));
    assert_eq!(j["settings"]["span_selection"], "--window");
}

#[test]
fn quiet_spans_split_by_bursts_are_joined_the_same_way() {
    let dir = TempDir::new().unwrap();
    let log = simulate(
        dir.path(),
        &format!("{}{}", burst(50.0), burst(80.0)),
        "bursts.csv",
    );
    let j = json(&same(
        &log,
        &["--auto-window", "--method", "all", "--json", "-"],
    ));
    assert_eq!(
        j["settings"]["span_selection"],
        "auto-window (quiet spans joined across short bursts)"
    );
    assert_eq!(j["spans_used_s"].as_array().unwrap().len(), 3);
    // a longer shortest span: the middle one (25 s) is dropped, the others do not join
    // (the gap is then longer than 10 s)
    let j = json(&same(
        &log,
        &["--auto-window", "--min-quiet", "30", "--json", "-"],
    ));
    assert_eq!(
        j["settings"]["span_selection"],
        "auto-window (longest quiet span)"
    );
    // given windows joined across a burst, and a window inside a burst
    let j = json(&same(
        &log,
        &["--window", "2:48", "--window", "56:78", "--json", "-"],
    ));
    assert_eq!(j["settings"]["span_selection"], "several --window (joined)");
    let o = same(&log, &["--window", "58:78", "--window", "2:48"]);
    assert!(o.status.success());
    // the text report with the quiet spans listed
    assert!(same(&log, &["--auto-window"]).status.success());
}

#[test]
fn refusals_have_the_same_status_and_message() {
    let dir = TempDir::new().unwrap();
    let bumped = simulate(dir.path(), &burst(100.0), "bumped.csv");
    // disturbed but mostly quiet: refused naming the interval
    let o = same(&bumped, &[]);
    assert_eq!(o.status.code(), Some(2));
    assert!(o.stdout.is_empty());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("--auto-window"), "{err}");
    // moving throughout (the refusal describes the motion: read in memory to phrase it)
    let sway = simulate(
        dir.path(),
        "\n[[sway]]\namplitude_deg = [0.5, 0.3, 0.2]\nperiod_s = [2.0, 3.0, 5.0]\n",
        "sway.csv",
    );
    for args in [&[][..], &["--auto-window"][..], &["--method", "all"][..]] {
        let o = same(&sway, args);
        assert_eq!(o.status.code(), Some(2), "{args:?}");
    }
    // windows the log does not hold, overlapping, differing in attitude, malformed
    let cases: [&[&str]; 5] = [
        &["--window", "200:300"],
        &["--window", "10:60", "--window", "50:90"],
        &["--window", "10:99", "--window", "101:108"],
        &["--window", "a:2"],
        &["--auto-window", "--min-quiet", "200"],
    ];
    for args in cases {
        let o = same(&bumped, args);
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        assert!(o.stdout.is_empty(), "{args:?}");
    }
    // a log that is not at rest for the reader's checks (|f| far from g): increments
    // read as rates
    let bad = dir.path().join("bad.csv");
    let text = fs::read_to_string(dir.path().join("bumped.csv")).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap();
    let scaled: Vec<String> = lines
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
            let row: Vec<String> = v
                .iter()
                .enumerate()
                .map(|(k, x)| {
                    if k >= 4 {
                        (x * 0.02).to_string()
                    } else {
                        x.to_string()
                    }
                })
                .collect();
            row.join(",")
        })
        .collect();
    fs::write(&bad, format!("{header}\n{}\n", scaled.join("\n"))).unwrap();
    let o = same(&bad, &[]);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn plots_are_the_same() {
    let dir = TempDir::new().unwrap();
    let log = simulate(dir.path(), &burst(60.0), "plot.csv");
    let (a, b) = (dir.path().join("s.svg"), dir.path().join("m.svg"));
    for (p, mem) in [(&a, false), (&b, true)] {
        let o = align(
            &log,
            &[
                "--auto-window",
                "--method",
                "all",
                "--plot",
                p.to_str().unwrap(),
                "--json",
                "-",
            ],
            mem,
        );
        json(&o);
    }
    assert!(fs::read(&a).unwrap() == fs::read(&b).unwrap());
}

#[test]
fn stdin_with_one_window_keeps_only_the_window_and_gives_the_same_json() {
    let dir = TempDir::new().unwrap();
    let log = simulate(dir.path(), &burst(60.0), "stdin.csv");
    let run = |args: &[&str], in_memory: bool| {
        let mut c = taraz();
        c.args(["align", "-"]).args(SITE).args(args);
        if in_memory {
            c.arg("--in-memory");
        }
        c.pipe_stdin(&log).unwrap().output().unwrap()
    };
    for args in [
        &["--window", "5:55", "--method", "all", "--json", "-"][..],
        &["--window", "5:55", "--attitude", "1,-2,30", "--json", "-"][..],
        &["--window", "70:115"][..],
        // refused the same way: a window the log does not hold, a moving log
        &["--window", "300:400"][..],
        &["--window", "a:b"][..],
    ] {
        let (s, m) = (run(args, false), run(args, true));
        assert_eq!(s.status.code(), m.status.code(), "{args:?}");
        assert!(s.stdout == m.stdout, "{args:?}");
        assert_eq!(s.stderr, m.stderr, "{args:?}");
    }
    let j = json(&run(&["--window", "5:55", "--json", "-"], false));
    assert_eq!(j["settings"]["span_selection"], "--window");
    // the same as the file read in passes
    let f = json(&align(&log, &["--window", "5:55", "--json", "-"], false));
    assert_eq!(j["attitude_deg"], f["attitude_deg"]);
    assert_eq!(j["accel_bias_ug"], f["accel_bias_ug"]);
}

#[test]
fn kf_gins_increments_give_the_same_json() {
    let dir = TempDir::new().unwrap();
    let sc = dir.path().join("k.toml");
    fs::write(&sc, format!("{}{}", scenario(), burst(40.0))).unwrap();
    let log = dir.path().join("k.txt");
    taraz()
        .args(["simulate", "--format", "kfgins", "--scenario"])
        .arg(&sc)
        .arg("-o")
        .arg(&log)
        .assert()
        .success();
    for args in [
        &["--format", "kfgins", "--auto-window", "--json", "-"][..],
        &[
            "--format", "kfgins", "--window", "50:110", "--method", "all", "--json", "-",
        ][..],
        &["--format", "kfgins"][..],
    ] {
        same(&log, args);
    }
}
