//! Property test of the whole command line: for arbitrary bytes as the log (raw bytes,
//! near-valid CSV with random damage, or KF-GINS text) and arbitrary option values from
//! a small grammar, `align`, `allan` and `calibrate`
//!
//! * exit 0, 2 (bad input) or 3 (misfit) — never 101 (a panic), 1, or a signal;
//! * on exit 2 print one `taraz: …` line on stderr and nothing on stdout, and leave the
//!   directory byte for byte as it was (no output, no temporary);
//! * otherwise write nothing but the requested outputs;
//! * never change an input (the log, and pre-existing outputs unless the command
//!   succeeded and was asked to replace them).
//!
//! The built binary is run (CARGO_BIN_EXE_taraz); the case count is small so the test
//! stays well under a minute.

use std::cell::RefCell;
use std::collections::BTreeMap;
use std::fs;
use std::io::Write;

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use proptest::prelude::*;
use proptest::test_runner::TestRunner;
use tempfile::TempDir;

mod common;
use common::{snapshot, TARAZ};

/// A deterministic "noise" in [-1, 1) from a counter (keeps the strategies shrinkable).
fn jitter(seed: u64, k: u64) -> f64 {
    let mut x = seed ^ k.wrapping_mul(0x9E37_79B9_7F4A_7C15);
    x ^= x >> 33;
    x = x.wrapping_mul(0xFF51_AFD7_ED55_8CCD);
    x ^= x >> 33;
    (x >> 11) as f64 / (1u64 << 52) as f64 - 1.0
}

/// Damage applied to a near-valid log.
#[derive(Debug, Clone)]
enum Damage {
    /// Replace the field at (line fraction, field) by a token.
    Field(f64, usize, &'static str),
    /// Delete the line at a fraction of the log.
    DropLine(f64),
    /// Duplicate the line at a fraction of the log.
    RepeatLine(f64),
    /// Insert raw bytes at a fraction of the text.
    Bytes(f64, Vec<u8>),
    /// Cut the text at a fraction.
    Truncate(f64),
}

const TOKENS: &[&str] = &[
    "", "nan", "NaN", "inf", "-inf", "1e308", "-1e308", "abc", "0x10", "1,5", "+", "-0", "1e-320",
    "9.81", "-9.81", "0", "100000",
];

fn damage() -> impl Strategy<Value = Damage> {
    prop_oneof![
        (0.0..1.0f64, 0usize..8, prop::sample::select(TOKENS))
            .prop_map(|(a, b, c)| Damage::Field(a, b, c)),
        (0.0..1.0f64).prop_map(Damage::DropLine),
        (0.0..1.0f64).prop_map(Damage::RepeatLine),
        (0.0..1.0f64, prop::collection::vec(any::<u8>(), 1..8))
            .prop_map(|(a, b)| Damage::Bytes(a, b)),
        (0.0..1.0f64).prop_map(Damage::Truncate),
    ]
}

/// A log at rest (small gyro and accelerometer noise around Earth-like values) in one of
/// a few layouts, then damaged.
fn near_valid() -> impl Strategy<Value = (Vec<u8>, bool)> {
    (
        0usize..4,
        prop_oneof![1 => 0usize..500, 3 => 500usize..1500],
        any::<u64>(),
        prop_oneof![1 => Just(vec![]), 1 => prop::collection::vec(damage(), 1..4)],
    )
        .prop_map(|(layout, rows, seed, damages)| {
            let (header, sep, scale): (&str, char, f64) = match layout {
                0 => ("t,gx,gy,gz,ax,ay,az", ',', 1.0),
                1 => (
                    "time;gyro_x_deg_s;gyro_y_deg_s;gyro_z_deg_s;accel_x_g;accel_y_g;accel_z_g",
                    ';',
                    0.1,
                ),
                2 => ("t,theta_x,theta_y,theta_z,dv_x,dv_y,dv_z", ',', 0.02),
                // KF-GINS: increments, space separated, no header.
                _ => ("", ' ', 0.02),
            };
            let mut lines: Vec<String> = Vec::new();
            if !header.is_empty() {
                lines.push(header.to_string());
            }
            for k in 0..rows as u64 {
                let j = |c: u64| jitter(seed, 7 * k + c);
                let v = [
                    k as f64 * 0.02,
                    (1e-5 + 1e-4 * j(1)) * scale,
                    (2e-5 + 1e-4 * j(2)) * scale,
                    (-3e-5 + 1e-4 * j(3)) * scale,
                    (0.1 + 1e-3 * j(4)) * scale,
                    (-0.2 + 1e-3 * j(5)) * scale,
                    (-9.79 + 1e-3 * j(6)) * scale,
                ];
                let s: Vec<String> = v.iter().map(|x| x.to_string()).collect();
                lines.push(s.join(&sep.to_string()));
            }
            for d in &damages {
                let at = |f: f64, n: usize| ((f * n as f64) as usize).min(n.saturating_sub(1));
                match d {
                    Damage::Field(f, i, tok) if !lines.is_empty() => {
                        let l = at(*f, lines.len());
                        let mut fields: Vec<String> =
                            lines[l].split(sep).map(str::to_string).collect();
                        let i = i % fields.len().max(1);
                        if i < fields.len() {
                            fields[i] = tok.to_string();
                        }
                        lines[l] = fields.join(&sep.to_string());
                    }
                    Damage::DropLine(f) if !lines.is_empty() => {
                        lines.remove(at(*f, lines.len()));
                    }
                    Damage::RepeatLine(f) if !lines.is_empty() => {
                        let l = at(*f, lines.len());
                        lines.insert(l, lines[l].clone());
                    }
                    _ => {}
                }
            }
            let mut bytes = lines.join("\n").into_bytes();
            bytes.push(b'\n');
            for d in &damages {
                match d {
                    Damage::Bytes(f, b) => {
                        let at = (f * bytes.len() as f64) as usize;
                        bytes.splice(at..at, b.iter().copied());
                    }
                    Damage::Truncate(f) => bytes.truncate((f * bytes.len() as f64) as usize),
                    _ => {}
                }
            }
            (bytes, layout == 3)
        })
}

/// The log's bytes, and whether they are KF-GINS text.
fn log_bytes() -> impl Strategy<Value = (Vec<u8>, bool)> {
    prop_oneof![
        1 => prop::collection::vec(any::<u8>(), 0..2000).prop_map(|b| (b, false)),
        4 => near_valid(),
    ]
}

/// Option values that are out of range or not numbers.
fn bad() -> impl Strategy<Value = String> {
    prop_oneof![
        prop::sample::select(&["0", "-1", "1e308", "nan", "inf", "abc", "", "1e9"][..])
            .prop_map(str::to_string),
        (-1000.0..1000.0f64).prop_map(|v| v.to_string()),
    ]
}

/// Mostly a value in `lo..hi`, sometimes a bad one.
fn num(lo: f64, hi: f64) -> impl Strategy<Value = String> {
    prop_oneof![12 => (lo..hi).prop_map(|v| v.to_string()), 1 => bad()]
}

/// `--name=value` with probability `p`.
fn maybe(
    p: f64,
    name: &'static str,
    value: impl Strategy<Value = String>,
) -> impl Strategy<Value = Vec<String>> {
    prop::option::weighted(p, value)
        .prop_map(move |v| v.map(|v| vec![format!("--{name}={v}")]).unwrap_or_default())
}

fn flag(p: f64, name: &'static str) -> impl Strategy<Value = Vec<String>> {
    prop::bool::weighted(p).prop_map(move |b| if b { vec![format!("--{name}")] } else { vec![] })
}

fn words(list: &'static [&'static str]) -> impl Strategy<Value = String> {
    prop::sample::select(list).prop_map(str::to_string)
}

/// Options shared by the log readers (each rarely: most runs read the log as written).
fn log_options() -> impl Strategy<Value = Vec<String>> {
    (
        maybe(0.05, "format", words(&["csv", "kfgins", "xml"])),
        maybe(
            0.05,
            "gyro-units",
            words(&["rad/s", "deg/s", "deg/h", "furlongs"]),
        ),
        maybe(0.05, "accel-units", words(&["m/s2", "g"])),
        maybe(0.05, "angle-units", words(&["rad", "deg"])),
        maybe(
            0.05,
            "axes",
            words(&["frd", "rfu", "flu", "x=y,y=x,z=z", "x=-x,y=y,z=z", "bogus"]),
        ),
        maybe(
            0.05,
            "columns",
            words(&["t,gx,gy,gz,ax,ay,az", "t,gx,gx,gx,ax,ay,az", "a,b"]),
        ),
        flag(0.05, "increments"),
        flag(0.2, "allow-gaps"),
    )
        .prop_map(|(a, b, c, d, e, f, g, h)| [a, b, c, d, e, f, g, h].concat())
}

fn align_options() -> impl Strategy<Value = Vec<String>> {
    (
        (num(-89.0, 89.0), num(-180.0, 360.0), num(-500.0, 3000.0)),
        maybe(
            0.5,
            "method",
            words(&[
                "coarse",
                "traditional",
                "proposed",
                "all",
                "auto",
                "inertial",
                "two-position",
            ]),
        ),
        maybe(
            0.2,
            "attitude",
            (num(-180.0, 180.0), num(-89.0, 89.0), num(0.0, 360.0))
                .prop_map(|(a, b, c)| format!("{a},{b},{c}")),
        ),
        maybe(
            0.2,
            "grade",
            words(&["tactical", "consumer-mems", "navigation", "junk"]),
        ),
        prop::option::weighted(0.2, (num(0.001, 5.0), num(0.001, 5.0))),
        maybe(
            0.2,
            "window",
            (num(0.0, 20.0), num(10.0, 40.0)).prop_map(|(a, b)| format!("{a}:{b}")),
        ),
        flag(0.2, "auto-window"),
        maybe(0.1, "prior-gyro-bias", num(0.01, 100.0)),
    )
        .prop_map(|(site, a, b, c, noise, d, e, f)| {
            let mut v = vec![
                format!("--lat={}", site.0),
                format!("--lon={}", site.1),
                format!("--height={}", site.2),
            ];
            if let Some((arw, vrw)) = noise {
                v.push(format!("--arw={arw}"));
                v.push(format!("--vrw={vrw}"));
            }
            [v, a, b, c, d, e, f].concat()
        })
}

fn allan_options() -> impl Strategy<Value = Vec<String>> {
    maybe(
        0.3,
        "points-per-decade",
        words(&["0", "1", "10", "100", "1000", "-3", "x"]),
    )
}

fn calibrate_options() -> impl Strategy<Value = Vec<String>> {
    (
        prop_oneof![
            3 => num(9.7, 9.9).prop_map(|g| vec![format!("--gravity={g}")]),
            3 => num(-89.0, 89.0).prop_map(|l| vec![format!("--lat={l}")]),
            1 => Just(vec![]),
        ],
        maybe(0.3, "init-static", num(1.0, 20.0)),
        prop::option::weighted(0.1, (num(1e-4, 1e-2), num(1e-4, 1e-2))),
    )
        .prop_map(|(g, i, counts)| {
            let c = counts
                .map(|(a, b)| {
                    vec![
                        "--counts".into(),
                        format!("--accel-per-count={a}"),
                        format!("--gyro-per-count={b}"),
                    ]
                })
                .unwrap_or_default();
            [g, i, c].concat()
        })
}

/// One command of the property: which subcommand, its options, the outputs asked for,
/// whether the log comes on stdin, whether the outputs exist beforehand.
#[derive(Debug, Clone)]
struct Run {
    command: &'static str,
    options: Vec<String>,
    json: bool,
    plot: Option<&'static str>,
    stdin: bool,
    preexisting: bool,
}

fn run_strategy() -> impl Strategy<Value = Run> {
    let cmd = prop_oneof![
        (align_options(), log_options()).prop_map(|(a, b)| ("align", [a, b].concat())),
        (allan_options(), log_options()).prop_map(|(a, b)| ("allan", [a, b].concat())),
        (calibrate_options(), log_options()).prop_map(|(a, b)| ("calibrate", [a, b].concat())),
    ];
    (
        cmd,
        any::<bool>(),
        prop::option::weighted(
            0.3,
            prop::sample::select(&["plot.png", "plot.png", "plot.svg", "plot.svg", "plot.txt"][..]),
        ),
        prop::bool::weighted(0.2),
        prop::bool::weighted(0.3),
    )
        .prop_map(|((command, options), json, plot, stdin, preexisting)| Run {
            command,
            options,
            json,
            plot,
            stdin,
            preexisting,
        })
}

const PREVIOUS: &[u8] = b"previous content\n";

/// Runs `r` on `log` in a fresh directory, checks the properties, returns the exit code.
fn check(log: &[u8], kfgins: bool, r: &Run) -> Result<i32, TestCaseError> {
    let dir = TempDir::new().unwrap();
    let d = dir.path();
    fs::write(d.join("log.txt"), log).unwrap();
    let mut requested = Vec::new();
    if r.json {
        requested.push("out.json");
    }
    if let Some(p) = r.plot {
        requested.push(p);
    }
    if r.preexisting {
        for p in &requested {
            fs::write(d.join(p), PREVIOUS).unwrap();
        }
    }
    let mut args: Vec<String> = vec![
        r.command.into(),
        if r.stdin {
            "-".into()
        } else {
            "log.txt".into()
        },
    ];
    args.extend(r.options.iter().cloned());
    if kfgins && !args.iter().any(|a| a.starts_with("--format")) {
        args.push("--format=kfgins".into());
    }
    if r.json {
        args.extend(["--json".into(), "out.json".into()]);
    }
    if let Some(p) = r.plot {
        args.extend(["--plot".into(), p.into()]);
    }
    let before = snapshot(d);
    let mut child = Command::new(TARAZ)
        .current_dir(d)
        .args(&args)
        .stdin(if r.stdin {
            Stdio::piped()
        } else {
            Stdio::null()
        })
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    if let Some(mut sin) = child.stdin.take() {
        let bytes = log.to_vec();
        // The command may stop reading early (bad header): a broken pipe is fine.
        std::thread::spawn(move || {
            let _ = sin.write_all(&bytes);
        });
    }
    // A hung command fails the property (and is killed), rather than hanging the suite.
    let t0 = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if t0.elapsed() > Duration::from_secs(60) {
            let _ = child.kill();
            return Err(TestCaseError::fail(format!(
                "{args:?}: still running after 60 s"
            )));
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    let code = out.status.code();
    if std::env::var_os("CLI_PROPERTY_TRACE").is_some() {
        eprintln!(
            "TRACE {} {code:?} {}",
            r.command,
            err.lines()
                .next()
                .unwrap_or("")
                .chars()
                .take(100)
                .collect::<String>()
        );
    }
    prop_assert!(
        matches!(code, Some(0 | 2 | 3)),
        "{args:?}: status {} (stderr {err})",
        out.status
    );
    let after = snapshot(d);
    prop_assert_eq!(
        &after["log.txt"],
        &before["log.txt"],
        "{:?}: the log changed",
        args
    );
    for name in after.keys() {
        prop_assert!(
            before.contains_key(name) || requested.contains(&name.as_str()),
            "{:?}: wrote {} (not requested); stderr {}",
            args,
            name,
            err
        );
    }
    if code == Some(2) {
        prop_assert!(out.stdout.is_empty(), "{:?}: stdout on exit 2", args);
        prop_assert_eq!(err.lines().count(), 1, "{:?}: {}", args, err);
        prop_assert!(err.starts_with("taraz: "), "{:?}: {}", args, err);
        prop_assert_eq!(
            &after,
            &before,
            "{:?}: exit 2 changed the directory ({})",
            args,
            err
        );
    } else {
        // Success or misfit: every requested output is written (replacing what was there).
        for p in &requested {
            prop_assert!(after.contains_key(*p), "{:?}: {} not written", args, p);
            prop_assert!(after[*p] != PREVIOUS, "{:?}: {} not replaced", args, p);
        }
    }
    Ok(code.unwrap_or(-1))
}

#[test]
fn every_command_exits_0_2_or_3_writes_only_its_outputs_and_keeps_its_inputs() {
    let mut runner = TestRunner::new(ProptestConfig {
        cases: 128,
        ..ProptestConfig::default()
    });
    let codes = RefCell::new(BTreeMap::<i32, usize>::new());
    let strategy = (log_bytes(), prop::collection::vec(run_strategy(), 1..3));
    let result = runner.run(&strategy, |((log, kfgins), runs)| {
        for r in &runs {
            let code = check(&log, kfgins, r)?;
            *codes.borrow_mut().entry(code).or_default() += 1;
        }
        Ok(())
    });
    if let Err(e) = result {
        panic!("{e}");
    }
    // Not vacuous: some runs get through the reader and the options to a result (exit 0;
    // about one in eight with this grammar), most are refused (exit 2).
    let codes = codes.into_inner();
    eprintln!("exit codes over the runs: {codes:?}");
    assert!(
        codes.get(&0).copied().unwrap_or(0) >= 1,
        "no run succeeded: {codes:?}"
    );
    assert!(
        codes.get(&2).copied().unwrap_or(0) >= 10,
        "too few refusals: {codes:?}"
    );
}
