//! `taraz align` on logs a user most likely got wrong: each case exits 2 with one line on
//! stderr that says what happened and what to do, and prints nothing on stdout.

use std::fs;
use std::path::Path;

use assert_cmd::Command;
use tempfile::TempDir;

const SITE: [&str; 6] = ["--lat", "34.35", "--lon", "58.68", "--height", "1000"];

/// A static log at `rate_hz` for `secs` seconds: header `header`, time `t0 + k / rate` in
/// units of `1 / t_scale` s, rate columns (or increments when `inc`) of a level IMU.
fn log_text(header: &str, rate_hz: f64, secs: f64, t0: f64, t_scale: f64, inc: bool) -> String {
    let mut s = format!("{header}\n");
    let dt = 1.0 / rate_hz;
    let k_of = if inc { dt } else { 1.0 };
    for k in 0..(secs * rate_hz) as usize {
        let t = (t0 + k as f64 / rate_hz) * t_scale;
        let (g, f) = ([6.0e-5, 1.0e-6, -4.1e-5], [0.01, -0.02, -9.795]);
        s.push_str(&format!(
            "{t},{},{},{},{},{},{}\n",
            g[0] * k_of,
            g[1] * k_of,
            g[2] * k_of,
            f[0] * k_of,
            f[1] * k_of,
            f[2] * k_of
        ));
    }
    s
}

const H: &str = "t,gx,gy,gz,ax,ay,az";

/// Runs `taraz align FILE SITE extra` on `bytes`; asserts exit 2, one stderr line, empty
/// stdout and an unchanged input; returns the message.
fn refused(bytes: &[u8], extra: &[&str]) -> String {
    let dir = TempDir::new().unwrap();
    let path = dir.path().join("log.csv");
    fs::write(&path, bytes).unwrap();
    let out = Command::cargo_bin("taraz")
        .unwrap()
        .arg("align")
        .arg(&path)
        .args(SITE)
        .args(extra)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr).to_string();
    assert_eq!(out.status.code(), Some(2), "stderr: {err}");
    assert!(
        out.stdout.is_empty(),
        "stdout: {}",
        String::from_utf8_lossy(&out.stdout)
    );
    assert_eq!(err.lines().count(), 1, "one line: {err}");
    assert_eq!(fs::read(Path::new(&path)).unwrap(), bytes, "input changed");
    err
}

#[test]
fn swapped_rows_say_sort_the_file() {
    let text = log_text(H, 100.0, 30.0, 0.0, 1.0, false);
    let mut lines: Vec<&str> = text.lines().collect();
    lines.swap(101, 102);
    let m = refused((lines.join("\n") + "\n").as_bytes(), &[]);
    assert!(
        m.contains("line 103: rows out of order: t = 1 s is not after t = 1.01 s"),
        "{m}"
    );
    assert!(m.contains("sort") && !m.contains("allow"), "{m}");
}

#[test]
fn cr_only_line_endings_are_named() {
    let text = log_text(H, 100.0, 30.0, 0.0, 1.0, false).replace('\n', "\r");
    let m = refused(text.as_bytes(), &[]);
    assert!(m.contains("line 1: lines end with CR only"), "{m}");
    assert!(!m.contains("longer than"), "{m}");
}

#[test]
fn utf16_is_named_with_iconv() {
    let text = log_text(H, 100.0, 30.0, 0.0, 1.0, false);
    let mut bytes = vec![0xff, 0xfe];
    for u in text.encode_utf16() {
        bytes.extend_from_slice(&u.to_le_bytes());
    }
    let m = refused(&bytes, &[]);
    assert!(m.contains("the file is UTF-16 little-endian text"), "{m}");
    assert!(m.contains("iconv -f UTF-16LE -t UTF-8"), "{m}");
}

#[test]
fn rates_in_increment_columns_are_named() {
    // 100 Hz: rates read as increments give |f| = g / dt = 980 m/s^2, close to 1000 (mg).
    let inc = "t,dtheta_x,dtheta_y,dtheta_z,dv_x,dv_y,dv_z";
    let m = refused(log_text(inc, 100.0, 30.0, 0.0, 1.0, false).as_bytes(), &[]);
    assert!(m.contains("the increment columns hold rates"), "{m}");
    assert!(!m.contains("mg"), "{m}");
    // And the other way round.
    let m = refused(log_text(H, 100.0, 30.0, 0.0, 1.0, true).as_bytes(), &[]);
    assert!(
        m.contains("the rate columns hold increments") && m.contains("--increments"),
        "{m}"
    );
}

#[test]
fn epoch_microseconds_are_named() {
    let m = refused(log_text(H, 200.0, 10.0, 1.7e9, 1e6, false).as_bytes(), &[]);
    assert!(m.contains("line 3: time stamps step by"), "{m}");
    assert!(m.contains("they look like microseconds (200 Hz)"), "{m}");
    assert!(m.contains("divide the time column by 1.000e6"), "{m}");
}

#[test]
fn mean_force_names_the_span_with_four_digits() {
    // m/s² data read as g.
    let m = refused(
        log_text(H, 100.0, 30.0, 0.0, 1.0, false).as_bytes(),
        &["--accel-units", "g"],
    );
    assert!(
        m.contains("samples 0-2999 (t = 0..29.99 s): mean |f| = 96.06 m/s^2"),
        "{m}"
    );
    assert!(m.contains("read as g"), "{m}");
}

#[test]
fn duplicate_columns_are_refused() {
    let text = log_text("t,gx,gy,gz,ax,ay,az,ax", 100.0, 30.0, 0.0, 1.0, false)
        .lines()
        .enumerate()
        .map(|(i, l)| {
            if i == 0 {
                l.to_string()
            } else {
                format!("{l},0")
            }
        })
        .collect::<Vec<_>>()
        .join("\n");
    let m = refused(text.as_bytes(), &[]);
    assert!(
        m.contains("column 'ax' appears twice in the header (columns 5 and 8)"),
        "{m}"
    );
    let text = log_text(H, 100.0, 30.0, 0.0, 1.0, false);
    let m = refused(text.as_bytes(), &["--columns", "t,gx,gx,gz,ax,ay,az"]);
    assert!(
        m.contains("column 'gx' is given for both gyro x and gyro y"),
        "{m}"
    );
}
