//! The bad-input catalogue, second part (the first is
//! `every_bad_input_class_exits_2_naming_the_problem_and_leaves_no_output` and its
//! neighbours in tests/cli.rs): option ranges, options that do not apply to a format,
//! plot-path and plot-write errors, outputs onto inputs across commands, misleading
//! messages, and SIGINT/SIGTERM during a write.
//!
//! Every class asserts the exit status, a one-line `taraz: …` message naming the option
//! or file (and, for ranges, the value and the accepted range), an empty stdout, and a
//! working directory that is byte for byte what it was: inputs unchanged, pre-existing
//! outputs unchanged, no new file, no temporary.

use std::ffi::OsString;
use std::fs;
use std::path::Path;
use std::process::{Command, Output};

use tempfile::TempDir;

mod common;
use common::{snapshot, SITE, TARAZ};

/// A short static scenario (60 s at 50 Hz, biases) for the log of the catalogue.
fn scenario() -> String {
    common::scenario("catalogue", 60.0, 3, true)
}

/// Content of the pre-existing outputs: an error must leave them as they are.
const PREVIOUS: &str = "previous content\n";

/// The catalogue's working directory: `log.csv` (a good static log), its truth
/// `truth.json`, `scenario.toml`, `const.csv` (a log without noise), `hard.csv` (a hard
/// link to `log.csv`), and the pre-existing outputs `out.json`, `out.png`.
fn workdir() -> TempDir {
    let dir = TempDir::new().unwrap();
    let d = dir.path();
    fs::write(d.join("scenario.toml"), scenario()).unwrap();
    let out = Command::new(TARAZ)
        .current_dir(d)
        .args(["simulate", "--scenario", "scenario.toml", "-o", "log.csv"])
        .args(["--truth", "truth.json"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let mut c = String::from("t,gx,gy,gz,ax,ay,az\n");
    for k in 0..3000 {
        c.push_str(&format!(
            "{:.2},1e-5,2e-5,-3e-5,0.1,-0.2,-9.79\n",
            k as f64 * 0.02
        ));
    }
    fs::write(d.join("const.csv"), c).unwrap();
    fs::hard_link(d.join("log.csv"), d.join("hard.csv")).unwrap();
    fs::write(d.join("out.json"), PREVIOUS).unwrap();
    fs::write(d.join("out.png"), PREVIOUS).unwrap();
    dir
}

/// One class: a command line (run in the working directory), the expected status and
/// the words the one-line message must contain.
struct Class {
    name: &'static str,
    args: Vec<String>,
    status: i32,
    expect: Vec<&'static str>,
}

fn class(name: &'static str, args: &[&str], status: i32, expect: &[&'static str]) -> Class {
    Class {
        name,
        args: args.iter().map(|s| s.to_string()).collect(),
        status,
        expect: expect.to_vec(),
    }
}

/// `align log.csv SITE EXTRA…`; an option of the site given in `extra` replaces it.
fn align(extra: &[&str]) -> Vec<String> {
    let mut v: Vec<String> = ["align", "log.csv"].iter().map(|s| s.to_string()).collect();
    for kv in SITE.chunks(2) {
        if !extra.contains(&kv[0]) {
            v.extend(kv.iter().map(|s| s.to_string()));
        }
    }
    v.extend(extra.iter().map(|s| s.to_string()));
    v
}

fn with_args(name: &'static str, args: Vec<String>, status: i32, expect: &[&'static str]) -> Class {
    Class {
        name,
        args,
        status,
        expect: expect.to_vec(),
    }
}

/// Runs the command in `dir`, checks status, message and stdout, and that `dir` is
/// unchanged.
fn check(dir: &Path, c: &Class, program: &str, pre: &[&str]) -> Output {
    let before = snapshot(dir);
    let out = Command::new(program)
        .current_dir(dir)
        .args(pre)
        .args(c.args.iter().map(OsString::from))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(
        out.status.code(),
        Some(c.status),
        "{}: stderr {err}",
        c.name
    );
    assert!(
        out.stdout.is_empty(),
        "{}: stdout not empty: {}",
        c.name,
        String::from_utf8_lossy(&out.stdout)
    );
    assert_eq!(
        err.lines().count(),
        1,
        "{}: one-line message, got {err}",
        c.name
    );
    assert!(err.starts_with("taraz: "), "{}: {err}", c.name);
    for e in &c.expect {
        assert!(err.contains(e), "{}: '{e}' not in: {err}", c.name);
    }
    assert!(
        !err.contains("Error(") && !err.contains("Os {"),
        "{}: debug text in the message: {err}",
        c.name
    );
    let after = snapshot(dir);
    assert_eq!(
        before.keys().collect::<Vec<_>>(),
        after.keys().collect::<Vec<_>>(),
        "{}: files added or removed",
        c.name
    );
    for (k, v) in &before {
        assert!(after[k] == *v, "{}: {k} was changed", c.name);
    }
    out
}

#[test]
fn every_out_of_range_option_exits_2_naming_the_option_the_value_and_the_range() {
    let dir = workdir();
    let classes = vec![
        with_args(
            "latitude",
            align(&["--lat", "91"]),
            2,
            &["--lat", "'91'", "[-90, 90] degrees"],
        ),
        with_args(
            "longitude",
            align(&["--lon", "400"]),
            2,
            &["--lon", "'400'", "[-180, 360] degrees"],
        ),
        with_args(
            "height",
            align(&["--height", "1e9"]),
            2,
            &["--height", "'1e9'", "[-10000, 20000] m"],
        ),
        with_args(
            "height NaN",
            align(&["--height", "NaN"]),
            2,
            &["--height", "'NaN'", "[-10000, 20000] m"],
        ),
        with_args(
            "latitude not a number",
            align(&["--lat", "north"]),
            2,
            &["--lat", "'north'", "not a number"],
        ),
        with_args(
            "attitude 1e308",
            align(&["--attitude", "1e308,0,0"]),
            2,
            &["--attitude", "roll", "1e308", "[-180, 180] degrees"],
        ),
        with_args(
            "pitch",
            align(&["--attitude", "1,95,0"]),
            2,
            &["--attitude", "pitch", "95", "[-90, 90]"],
        ),
        with_args(
            "attitude count",
            align(&["--attitude", "1,2"]),
            2,
            &["--attitude", "2 values", "ROLL,PITCH,YAW"],
        ),
        with_args(
            "attitude sigma",
            align(&["--attitude", "1,-2,30", "--attitude-sigma", "0"]),
            2,
            &["--attitude-sigma", "'0'", "(0, 10] degrees"],
        ),
        with_args(
            "arw",
            align(&["--arw=-1", "--vrw", "0.05"]),
            2,
            &["--arw", "'-1'", "(0, 100]"],
        ),
        with_args(
            "vrw",
            align(&["--arw", "0.05", "--vrw", "inf"]),
            2,
            &["--vrw", "'inf'", "(0, 100]"],
        ),
        with_args(
            "accel-bias prior",
            align(&["--prior-accel-bias", "1e308"]),
            2,
            &["--prior-accel-bias", "'1e308'", "(0, 1000000] µg"],
        ),
        with_args(
            "gyro-bias prior",
            align(&["--prior-gyro-bias", "0"]),
            2,
            &["--prior-gyro-bias", "'0'", "°/h"],
        ),
        class(
            "reproduce duration 1e9",
            &["reproduce", "--duration", "1e9"],
            2,
            &["--duration", "'1e9'", "[10, 86400] s"],
        ),
        class(
            "reproduce duration 0",
            &["reproduce", "--duration", "0"],
            2,
            &["--duration", "'0'", "[10, 86400] s"],
        ),
        class(
            "reproduce duration NaN",
            &["reproduce", "--duration", "NaN"],
            2,
            &["--duration", "'NaN'"],
        ),
        class(
            "monte-carlo duration inf",
            &["monte-carlo", "--duration", "inf"],
            2,
            &["--duration", "'inf'"],
        ),
        class(
            "monte-carlo runs",
            &["monte-carlo", "--runs", "1"],
            2,
            &["--runs", "'1'", "2..=100000"],
        ),
        class(
            "seed beyond 2^53",
            &["reproduce", "--seed", "18446744073709551615"],
            2,
            &["--seed", "18446744073709551615", "0..=9007199254740992"],
        ),
        class(
            "negative seed",
            &["monte-carlo", "--seed=-1"],
            2,
            &["--seed", "-1"],
        ),
        class(
            "simulate seed",
            &[
                "simulate",
                "--scenario",
                "scenario.toml",
                "-o",
                "new.csv",
                "--seed",
                "1e3",
            ],
            2,
            &["--seed", "'1e3'"],
        ),
        class(
            "reference sigma",
            &["reproduce", "--ref-sigma-arcsec=-1"],
            2,
            &["--ref-sigma-arcsec", "'-1'", "arcsec"],
        ),
        class(
            "unknown grade",
            &["reproduce", "--grade", "military"],
            2,
            &["grade 'military'", "tactical"],
        ),
        class(
            "gravity in g",
            &["calibrate", "log.csv", "--gravity", "1.0"],
            2,
            &["--gravity", "'1.0'", "[9, 10.5] m/s²"],
        ),
        class(
            "calibrate latitude",
            &["calibrate", "log.csv", "--lat", "-100"],
            2,
            &["--lat", "'-100'", "[-90, 90]"],
        ),
        class(
            "calibrate height",
            &["calibrate", "log.csv", "--lat", "45", "--height", "-2e4"],
            2,
            &["--height", "'-2e4'", "[-10000, 20000] m"],
        ),
        class(
            "initial static",
            &["calibrate", "log.csv", "--lat", "45", "--init-static", "0"],
            2,
            &["--init-static", "'0'"],
        ),
        class(
            "sensitivity per count",
            &[
                "calibrate",
                "log.csv",
                "--lat",
                "45",
                "--counts",
                "--accel-per-count",
                "0",
                "--gyro-per-count",
                "1e-4",
            ],
            2,
            &["--accel-per-count", "'0'", "per count"],
        ),
        class(
            "points per decade",
            &["allan", "log.csv", "--points-per-decade", "0"],
            2,
            &["--points-per-decade", "'0'", "1..=100"],
        ),
    ];
    for c in &classes {
        check(dir.path(), c, TARAZ, &[]);
    }
}

#[test]
fn options_that_do_not_apply_to_the_format_are_refused() {
    let dir = workdir();
    let classes = vec![
        with_args(
            "kfgins with gyro units",
            align(&[
                "--format",
                "kfgins",
                "--gyro-units",
                "deg/s",
                "--json",
                "out.json",
            ]),
            2,
            &["--gyro-units", "--format kfgins", "--angle-units"],
        ),
        class(
            "kfgins with accel units",
            &[
                "allan",
                "log.csv",
                "--format",
                "kfgins",
                "--accel-units",
                "g",
            ],
            2,
            &["--accel-units", "--format kfgins"],
        ),
        with_args(
            "increments with gyro units",
            align(&["--increments", "--gyro-units", "deg/s"]),
            2,
            &["--gyro-units", "--increments"],
        ),
        with_args(
            "angle units on a rate log",
            align(&["--angle-units", "deg", "--json", "out.json"]),
            2,
            &["--angle-units", "log.csv", "rates", "--gyro-units"],
        ),
        with_args(
            "kfgins with columns",
            align(&["--format", "kfgins", "--columns", "t,a,b,c,d,e,f"]),
            2,
            &["--columns", "KF-GINS"],
        ),
        with_args(
            "two noise sources",
            align(&["--noise-from-data", "--arw", "1", "--vrw", "1"]),
            2,
            &["--noise-from-data", "--arw"],
        ),
        with_args(
            "unknown method",
            align(&["--method", "magic"]),
            2,
            &["--method", "'magic'", "proposed"],
        ),
        with_args(
            "misspelt option",
            align(&["--latt", "3"]),
            2,
            &["'--latt'", "'--lat'"],
        ),
        class(
            "missing site",
            &["align", "log.csv"],
            2,
            &["--lat", "--lon", "--height"],
        ),
    ];
    for c in &classes {
        check(dir.path(), c, TARAZ, &[]);
    }
}

#[test]
fn outputs_onto_inputs_and_bad_plot_paths_are_refused_across_commands() {
    let dir = workdir();
    let classes = vec![
        class(
            "calibrate json onto the log",
            &["calibrate", "log.csv", "--lat", "45", "--json", "log.csv"],
            2,
            &["same file as the log"],
        ),
        class(
            "calibrate json onto its calibration input",
            &[
                "calibrate",
                "log.csv",
                "--lat",
                "45",
                "--calibration",
                "out.json",
                "--json",
                "./out.json",
            ],
            2,
            &["same file as --calibration"],
        ),
        class(
            "allan json onto a hard link of the log",
            &["allan", "log.csv", "--json", "hard.csv"],
            2,
            &["hard.csv", "same file as the log"],
        ),
        class(
            "allan json and plot on one file",
            &["allan", "log.csv", "--json", "out.png", "--plot", "out.png"],
            2,
            &["same file as --json"],
        ),
        class(
            "observability json onto the scenario",
            &[
                "observability",
                "--scenario",
                "scenario.toml",
                "--json",
                "scenario.toml",
            ],
            2,
            &["same file as --scenario"],
        ),
        with_args(
            "align json onto its calibration input",
            align(&["--calibration", "out.json", "--json", "out.json"]),
            2,
            &["same file as --calibration"],
        ),
        with_args(
            "align plot with a bad extension",
            align(&["--json", "out.json", "--plot", "out.jpg"]),
            2,
            &["out.jpg", "'.jpg'", ".png, .svg"],
        ),
        class(
            "allan plot in a missing directory",
            &[
                "allan",
                "log.csv",
                "--json",
                "out.json",
                "--plot",
                "nodir/x.png",
            ],
            2,
            &["nodir/x.png", "does not exist"],
        ),
        class(
            "calibrate plot with a bad extension",
            &[
                "calibrate",
                "log.csv",
                "--lat",
                "45",
                "--json",
                "out.json",
                "--plot",
                "c.pdf",
            ],
            2,
            &["c.pdf", "'.pdf'", ".png, .svg"],
        ),
        class(
            "simulate truth in a missing directory",
            &[
                "simulate",
                "--scenario",
                "scenario.toml",
                "-o",
                "out.json",
                "--truth",
                "nodir/t.json",
            ],
            2,
            &["nodir/t.json", "does not exist"],
        ),
        class(
            "monte-carlo plot in a missing directory",
            &[
                "monte-carlo",
                "--runs",
                "2",
                "--duration",
                "10",
                "--plot",
                "nodir/m.png",
            ],
            2,
            &["nodir/m.png", "does not exist"],
        ),
        class(
            "observability unknown measurement",
            &["observability", "--observe", "speed"],
            2,
            &["speed"],
        ),
    ];
    for c in &classes {
        check(dir.path(), c, TARAZ, &[]);
    }
}

#[test]
fn a_log_without_noise_says_to_give_the_noise() {
    let dir = workdir();
    let c = class(
        "noiseless log",
        &[
            "align",
            "const.csv",
            "--lat",
            "34.35",
            "--lon",
            "58.68",
            "--height",
            "1000",
            "--window",
            "0:50",
            "--json",
            "out.json",
        ],
        2,
        &["gyro output of the log is constant", "--arw", "--vrw"],
    );
    let out = check(dir.path(), &c, TARAZ, &[]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("noise.arw"), "{err}");
}

/// A plot that cannot be written (here: over the file-size limit, `ulimit -f`, with
/// SIGXFSZ ignored so the write fails with EFBIG) exits 2 with a sentence naming the
/// file, not the drawing backend's debug text; the JSON beside it is not written either.
#[cfg(unix)]
#[test]
fn a_plot_write_error_names_the_file_and_leaves_nothing() {
    let dir = workdir();
    // 25 600 bytes: above the JSON reports, below every plot (≥ 70 kB).
    let pre = [
        "-c",
        "trap '' XFSZ; ulimit -f 50; exec \"$0\" \"$@\"",
        TARAZ,
    ];
    let classes = vec![
        class(
            "allan png over the size limit",
            &["allan", "log.csv", "--json", "out.json", "--plot", "a.png"],
            2,
            &["cannot write the plot a.png", "File too large"],
        ),
        class(
            "allan svg over the size limit",
            &[
                "allan", "log.csv", "--json", "out.json", "--plot", "out.svg",
            ],
            2,
            &["cannot write the plot out.svg", "File too large"],
        ),
        with_args(
            "align plot over the size limit",
            align(&["--json", "out.json", "--plot", "out.png"]),
            2,
            &["cannot write the plot out.png", "File too large"],
        ),
    ];
    for c in &classes {
        check(dir.path(), c, "sh", &pre);
    }
}

/// SIGINT / SIGTERM while `simulate` streams a long log into its temporary file: the
/// temporary is removed and the process ends by the signal (shell status 130 / 143);
/// the directory holds exactly what it held before.
#[cfg(unix)]
#[test]
fn an_interrupt_removes_the_temporaries_and_ends_by_the_signal() {
    use std::os::unix::process::ExitStatusExt;
    use std::time::{Duration, Instant};
    let dir = TempDir::new().unwrap();
    let d = dir.path();
    // 2 h at 500 Hz: 3.6 million rows (≈ 300 MB), far longer than the wait below.
    let long = scenario()
        .replace("duration_s = 60.0", "duration_s = 7200.0")
        .replace("rate_hz = 50.0", "rate_hz = 500.0");
    fs::write(d.join("long.toml"), long).unwrap();
    fs::write(d.join("big.csv"), PREVIOUS).unwrap();
    for (sig, name) in [(libc::SIGINT, "SIGINT"), (libc::SIGTERM, "SIGTERM")] {
        let before = snapshot(d);
        let mut child = Command::new(TARAZ)
            .current_dir(d)
            .args(["simulate", "--scenario", "long.toml", "-o", "big.csv"])
            .args(["--truth", "big.json"])
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        // Wait for the temporary (`.big.csv.XXXXXX`) to appear and grow.
        let t0 = Instant::now();
        let tmp = loop {
            let found = fs::read_dir(d)
                .unwrap()
                .map(|e| e.unwrap().path())
                .find(|p| {
                    let n = p.file_name().unwrap().to_string_lossy().into_owned();
                    n.starts_with(".big.csv.")
                        && fs::metadata(p).map(|m| m.len() > 0).unwrap_or(false)
                });
            if let Some(p) = found {
                break p;
            }
            if let Some(st) = child.try_wait().unwrap() {
                panic!("{name}: simulate ended ({st}) before its temporary was seen");
            }
            assert!(
                t0.elapsed() < Duration::from_secs(60),
                "{name}: no temporary after 60 s"
            );
            std::thread::sleep(Duration::from_millis(20));
        };
        // SAFETY: sending a signal to our own child process by its id.
        let rc = unsafe { libc::kill(child.id() as libc::pid_t, sig) };
        assert_eq!(rc, 0);
        let out = child.wait_with_output().unwrap();
        assert_eq!(
            out.status.signal(),
            Some(sig),
            "{name}: {} stderr {}",
            out.status,
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(
            !tmp.exists(),
            "{name}: temporary {} left behind",
            tmp.display()
        );
        let after = snapshot(d);
        assert_eq!(before, after, "{name}: the directory changed");
    }
}
