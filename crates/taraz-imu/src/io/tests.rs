//! Reader messages (what the user most likely did, what to do instead) and the in-place /
//! copied line paths.

use super::*;
use crate::validate::StaticChecks;

/// `n` rows of a static log at `rate_hz`, time stamps `k / rate` (or an epoch 1.7e9 s +
/// `k / rate` when `t_scale` is not 1) times `t_scale` (1 = seconds), rates `g` (gyro) and
/// `f` (accel) in the rate or increment columns.
fn csv(header: &str, n: usize, rate_hz: f64, t_scale: f64, g: f64, f: f64) -> String {
    let mut s = format!("{header}\n");
    let t0 = if t_scale == 1.0 { 0.0 } else { 1.7e9 };
    for k in 0..n {
        let t = (t0 + k as f64 / rate_hz) * t_scale;
        s.push_str(&format!(
            "{t},{g},{},{},{},{},{}\n",
            -g,
            0.5 * g,
            0.01 * f,
            -0.02 * f,
            -f
        ));
    }
    s
}

fn err(text: &[u8], opts: &ReadOptions) -> String {
    match read_csv(text, opts) {
        Err(e) => {
            let m = e.to_string();
            assert!(!m.contains('\n'), "one line: {m}");
            m
        }
        Ok(log) => panic!("accepted, {} samples", log.len()),
    }
}

const H: &str = "t,gx,gy,gz,ax,ay,az";

fn rows(ts: &[f64]) -> String {
    let mut s = format!("{H}\n");
    for t in ts {
        s.push_str(&format!("{t},0,0,0,0,0,-9.8\n"));
    }
    s
}

#[test]
fn swapped_rows_are_out_of_order_not_a_gap() {
    // Rows 4 and 5 (t = 0.01, 0.015) swapped: the interval 0.005 -> 0.015 looks like a gap.
    let text = rows(&[0.0, 0.005, 0.015, 0.01, 0.02]);
    let m = err(text.as_bytes(), &ReadOptions::default());
    assert!(m.starts_with("line 5: rows out of order"), "{m}");
    assert!(
        m.contains("t = 0.01 s is not after t = 0.015 s") && m.contains("sort"),
        "{m}"
    );
    assert!(!m.contains("gap"), "{m}");
    // The same in memory (sample 3 follows sample 2).
    let log = ImuLog::new(
        [0.0, 0.005, 0.015, 0.01, 0.02]
            .iter()
            .map(|&t| ImuSample::new(t, Vector3::zeros(), Vector3::new(0.0, 0.0, -9.8)))
            .collect(),
        0.005,
    )
    .unwrap();
    let e = log.validate(&TimingRules::default()).unwrap_err();
    assert!(
        matches!(
            e,
            ImuError::OutOfOrder {
                loc: Loc::Sample(3),
                ..
            }
        ),
        "{e}"
    );
    // Time going backwards with gaps allowed is out of order too; a repeated time stamp is
    // a duplicated row.
    let gaps = ReadOptions {
        timing: TimingRules {
            allow_gaps: true,
            ..Default::default()
        },
        ..Default::default()
    };
    let m = err(rows(&[0.0, 0.01, 0.05, 0.03]).as_bytes(), &gaps);
    assert!(m.starts_with("line 5: rows out of order"), "{m}");
    let m = err(rows(&[0.0, 0.01, 0.01]).as_bytes(), &gaps);
    assert!(
        m.starts_with("line 4:") && m.contains("duplicated row"),
        "{m}"
    );
    // A real gap is still a gap, with 4 significant digits and the flag to allow it.
    let m = err(
        rows(&[0.0, 0.005, 0.01, 0.03, 0.035]).as_bytes(),
        &ReadOptions::default(),
    );
    assert!(
        m.starts_with("line 5: gap of 0.02 s after t = 0.01 s (3 missing samples?)"),
        "{m}"
    );
    assert!(m.contains("--allow-gaps"), "{m}");
}

#[test]
fn cr_only_line_endings_are_named() {
    let small = rows(&[0.0, 0.01, 0.02]).replace('\n', "\r");
    let m = err(small.as_bytes(), &ReadOptions::default());
    assert!(m.starts_with("line 1: lines end with CR only"), "{m}");
    assert!(m.contains("tr '\\r' '\\n'"), "{m}");
    // Longer than MAX_LINE as one "line": still named, not "longer than 65536 bytes".
    let ts: Vec<f64> = (0..5000).map(|k| k as f64 * 0.01).collect();
    let big = rows(&ts).replace('\n', "\r");
    assert!(big.len() > MAX_LINE);
    let m = err(big.as_bytes(), &ReadOptions::default());
    assert!(m.starts_with("line 1: lines end with CR only"), "{m}");
    // CR LF is fine.
    let crlf = rows(&ts).replace('\n', "\r\n");
    assert_eq!(
        read_csv(crlf.as_bytes(), &ReadOptions::default())
            .unwrap()
            .len(),
        5000
    );
}

fn utf16(text: &str, big_endian: bool, bom: bool) -> Vec<u8> {
    let mut out = Vec::new();
    let units = bom.then_some(0xfeff).into_iter().chain(text.encode_utf16());
    for u in units {
        out.extend_from_slice(&if big_endian {
            u.to_be_bytes()
        } else {
            u.to_le_bytes()
        });
    }
    out
}

#[test]
fn utf16_files_are_named_with_the_conversion() {
    let text = rows(&[0.0, 0.01, 0.02]);
    for (be, bom, name) in [
        (false, true, "UTF-16 little-endian"),
        (false, false, "UTF-16 little-endian"),
        (true, true, "UTF-16 big-endian"),
        (true, false, "UTF-16 big-endian"),
    ] {
        let m = err(&utf16(&text, be, bom), &ReadOptions::default());
        assert!(
            m.starts_with(&format!("line 1: the file is {name} text")),
            "{m}"
        );
        assert!(m.contains("iconv -f UTF-16"), "{m}");
    }
    // KF-GINS text (no header) in UTF-16: the first data line says so too.
    let kf = utf16(
        "0.01 0 0 0 0 0 -0.098\n0.02 0 0 0 0 0 -0.098\n",
        false,
        false,
    );
    let m = read_kf_gins(&kf[..], &ReadOptions::default())
        .unwrap_err()
        .to_string();
    assert!(
        m.starts_with("line 1: the file is UTF-16 little-endian"),
        "{m}"
    );
    // Plain invalid UTF-8 is still NotUtf8.
    let mut bad = rows(&[0.0, 0.01]).into_bytes();
    bad.extend_from_slice(b"0.02,0,0,0,\xff,0,-9.8\n");
    let m = err(&bad, &ReadOptions::default());
    assert!(m.starts_with("line 4: text is not valid UTF-8"), "{m}");
}

#[test]
fn rates_in_increment_columns_and_vice_versa() {
    let checks = StaticChecks::default();
    let inc = "t,dtheta_x,dtheta_y,dtheta_z,dv_x,dv_y,dv_z";
    // Rates written under increment names, at 100 Hz (g / dt = 981, close to 1000 mg) and
    // 200 Hz: the hint names the columns, not mg.
    for rate in [100.0, 200.0] {
        let log =
            read_csv_str(&csv(inc, 200, rate, 1.0, 1e-4, G0), &ReadOptions::default()).unwrap();
        let m = log.check_static(&checks).unwrap_err().to_string();
        assert!(
            m.contains("the increment columns hold rates"),
            "{rate} Hz: {m}"
        );
        assert!(!m.contains("mg"), "{m}");
    }
    // Increments written under rate names: |f| = g dt.
    let log = read_csv_str(
        &csv(H, 200, 100.0, 1.0, 1e-6, G0 * 0.01),
        &ReadOptions::default(),
    )
    .unwrap();
    let m = log.check_static(&checks).unwrap_err().to_string();
    assert!(
        m.contains("the rate columns hold increments") && m.contains("--increments"),
        "{m}"
    );
    // An accelerometer in mg in rate columns at 100 Hz is still "mg".
    let log = read_csv_str(
        &csv(H, 200, 100.0, 1.0, 1e-4, 1000.0),
        &ReadOptions::default(),
    )
    .unwrap();
    let m = log.check_static(&checks).unwrap_err().to_string();
    assert!(m.contains("probably in mg"), "{m}");
}

#[test]
fn mean_checks_name_the_span_with_four_digits() {
    // m/s² read as g: |mean f| = 9.80665 * 9.795 * |(0.01, -0.02, -1)| = 96.08...
    let opts = ReadOptions {
        accel_unit: Some(AccelUnit::G),
        ..Default::default()
    };
    let text = csv(H, 300, 200.0, 1.0, 1e-4, 9.795);
    let m = read_csv_str(&text, &opts)
        .unwrap()
        .check_static(&StaticChecks::default())
        .unwrap_err()
        .to_string();
    assert!(
        m.starts_with("samples 0-299 (t = 0..1.495 s): mean |f| = 96.08 m/s^2"),
        "{m}"
    );
    assert!(m.contains("expected about 9.807 m/s^2"), "{m}");
    let m = read_csv_str(&csv(H, 300, 200.0, 1.0, 1.0, 9.8), &ReadOptions::default())
        .unwrap()
        .check_static(&StaticChecks::default())
        .unwrap_err()
        .to_string();
    assert!(m.starts_with("samples 0-299 (t = "), "{m}");
    assert!(m.contains("mean |omega| = 1.5 rad/s"), "{m}");
}

#[test]
fn sig_keeps_four_significant_digits() {
    for (x, want) in [
        (0.019999999999999574, "0.02"),
        (96.06091928066871, "96.06"),
        (9.80665, "9.807"),
        (1961.33, "1961"),
        (200.0, "200"),
        (0.005, "0.005"),
        (-0.0075, "-0.0075"),
        (1.0e-6, "1.000e-6"),
        (5.0e6, "5.000e6"),
        (0.0, "0"),
    ] {
        assert_eq!(crate::error::Sig(x).to_string(), want, "{x}");
    }
}

#[test]
fn epoch_time_stamps_in_ms_us_ns_are_named() {
    for (scale, unit, div) in [
        (1e3, "milliseconds", "1000"),
        (1e6, "microseconds", "1.000e6"),
        (1e9, "nanoseconds", "1.000e9"),
    ] {
        let text = csv(H, 50, 200.0, scale, 1e-4, 9.8);
        let m = err(text.as_bytes(), &ReadOptions::default());
        assert!(m.starts_with("line 3: time stamps step by"), "{m}");
        assert!(
            m.contains(&format!("they look like {unit} (200 Hz)")),
            "{m}"
        );
        assert!(
            m.contains(&format!("divide the time column by {div}")),
            "{m}"
        );
    }
    // With the unit given, the same file reads, in seconds.
    let opts = ReadOptions {
        time_unit: Some(TimeUnit::Us),
        ..Default::default()
    };
    let log = read_csv_str(&csv(H, 50, 200.0, 1e6, 1e-4, 9.8), &opts).unwrap();
    // The epoch 1.7e9 s is held to 2.4e-7 s in an f64 (the test data round twice).
    assert!((log.dt - 0.005).abs() < 1e-6, "{}", log.dt);
    assert!((log.samples[0].t - 1.7e9).abs() < 1e-6);
    // Genuinely slow data can be read by saying the unit is seconds.
    let slow = ReadOptions {
        time_unit: Some(TimeUnit::S),
        ..Default::default()
    };
    assert_eq!(
        read_csv_str(&rows(&[0.0, 2.0, 4.0]), &slow).unwrap().len(),
        3
    );
    assert!(read_csv_str(&rows(&[0.0, 2.0, 4.0]), &ReadOptions::default()).is_err());
    // 1 Hz is still accepted as seconds.
    assert_eq!(
        read_csv_str(&rows(&[0.0, 1.0, 2.0]), &ReadOptions::default())
            .unwrap()
            .len(),
        3
    );
    assert_eq!("µs".parse::<TimeUnit>().unwrap(), TimeUnit::Us);
    assert!("min".parse::<TimeUnit>().is_err());
}

#[test]
fn duplicate_columns_are_refused_by_name() {
    let text = "t,gx,gy,gz,ax,ay,az,gy\n0,0,0,0,0,0,-9.8,0\n0.01,0,0,0,0,0,-9.8,0\n";
    let m = err(text.as_bytes(), &ReadOptions::default());
    assert_eq!(
        m,
        "line 1: column 'gy' appears twice in the header (columns 3 and 8), expected each column once; rename or remove one of them"
    );
    let text = rows(&[0.0, 0.01]);
    let cols = |names: [&str; 7]| ReadOptions {
        columns: Some(ColumnNames {
            time: names[0].to_string(),
            gyro: [
                names[1].to_string(),
                names[2].to_string(),
                names[3].to_string(),
            ],
            accel: [
                names[4].to_string(),
                names[5].to_string(),
                names[6].to_string(),
            ],
        }),
        ..Default::default()
    };
    let m = err(
        text.as_bytes(),
        &cols(["t", "gx", "gx", "gz", "ax", "ay", "az"]),
    );
    assert!(
        m.starts_with("line 1: column 'gx' is given for both gyro x and gyro y"),
        "{m}"
    );
    let m = err(
        text.as_bytes(),
        &cols(["t", "gx", "gy", "gz", "ax", "ay", "t"]),
    );
    assert!(
        m.contains("column 't' is given for both time and accel z"),
        "{m}"
    );
    assert!(read_csv(
        text.as_bytes(),
        &cols(["t", "gx", "gy", "gz", "ax", "ay", "az"])
    )
    .is_ok());
}

/// A line that crosses the end of the source's buffer is copied (slow path); the result is
/// the same as parsing in place.
#[test]
fn lines_across_buffer_ends_read_the_same() {
    let mut text = String::from("# comment\n\nt;gx;gy;gz;ax;ay;az;temp\n");
    for k in 0..500 {
        let t = k as f64 * 0.01;
        text.push_str(&format!(
            "{t}; {:e};{};{};{};{} ;{};25.{k}\n",
            1e-4 * (k as f64).sin(),
            -2e-4,
            3e-5 * k as f64,
            0.01,
            -0.02,
            -9.8 + 1e-3 * (k as f64).cos()
        ));
        if k % 7 == 0 {
            text.push_str("# mid comment\n");
        }
    }
    let whole = read_csv_str(&text, &ReadOptions::default()).unwrap();
    for cap in [1, 2, 17, 64, 255] {
        let src = std::io::BufReader::with_capacity(cap, text.as_bytes());
        let small = read_csv(src, &ReadOptions::default()).unwrap();
        assert_eq!(small.samples, whole.samples, "capacity {cap}");
    }
    // Errors name the same line on both paths.
    let bad = text.replacen("0.05; ", "0.05; x", 1);
    let want = read_csv_str(&bad, &ReadOptions::default()).unwrap_err();
    let got = read_csv(
        std::io::BufReader::with_capacity(5, bad.as_bytes()),
        &ReadOptions::default(),
    )
    .unwrap_err();
    assert_eq!(got, want);
    assert!(
        want.to_string()
            .starts_with("line 10: column 'gx' holds 'x"),
        "{want}"
    );
}

/// The one-pass fast path (`parse_line_fast`) gives what the general `parse_line` gives —
/// the same samples, or the same error on the same line — for lines it takes and lines it
/// must leave alone. A 1-byte buffer never holds a whole line, so every line there goes
/// through `parse_line`.
#[test]
fn fast_path_gives_the_general_paths_rows_and_errors() {
    let good = |k: usize| format!("{},1e-4,-2e-4,3e-5,0.01,-0.02,-9.8", k as f64 * 0.01);
    let read = |text: &str, cap: usize| {
        read_csv(
            std::io::BufReader::with_capacity(cap, text.as_bytes()),
            &ReadOptions::default(),
        )
        .map(|l| l.samples)
    };
    // line 4 of each file is the variant (header, two good rows before it, one after)
    let variants = [
        "0.02,1e-4,-2e-4,3e-5,0.01,-0.02,-9.8,7", // an extra field
        "0.02,1e-4,-2e-4,3e-5,0.01,-0.02",        // a field missing
        "0.02,1e-4,-2e-4,3e-5,0.01,-0.02,-9.8,",  // a trailing delimiter
        "0.02,1e-4,,3e-5,0.01,-0.02,-9.8",        // an empty field
        "0.02, 1e-4,-2e-4,3e-5,0.01,-0.02,-9.8 ", // spaces (trimmed by parse_line)
        "0.02,1e-4,-2e-4,3e-5,0.01,-0.02,-9.8\r", // CR LF
        "0.02,inf,-2e-4,3e-5,0.01,-0.02,-9.8",    // non-finite word
        "0.02,1e400,-2e-4,3e-5,0.01,-0.02,-9.8",  // overflow
        "0.02,1e-4,-2e-4,3e-5,0.01,-0.02,-9.8e",  // malformed exponent
        "0.02,0x1,-2e-4,3e-5,0.01,-0.02,-9.8",    // not decimal
        "0.02,1e-4;-2e-4,3e-5,0.01,-0.02,-9.8",   // another delimiter inside
        "#0.02,1e-4,-2e-4,3e-5,0.01,-0.02,-9.8",  // a comment
        "0.02,1.000000000000000000000001,0,0,0,0,-9.8", // 25 digits
    ];
    for v in variants {
        let text = format!(
            "t,gx,gy,gz,ax,ay,az\n{}\n{}\n{v}\n{}\n",
            good(0),
            good(1),
            good(3)
        );
        assert_eq!(read(&text, 8192), read(&text, 1), "{v:?}");
    }
    // an unread first column: a comment or odd text there must not pass as data
    for v in [
        "#c,0.02,1e-4,-2e-4,3e-5,0.01,-0.02,-9.8",
        "é,0.02,1e-4,-2e-4,3e-5,0.01,-0.02,-9.8",
        "x y,0.02,1e-4,-2e-4,3e-5,0.01,-0.02,-9.8",
        "\t,0.02,1e-4,-2e-4,3e-5,0.01,-0.02,-9.8",
    ] {
        let text = format!(
            "id,t,gx,gy,gz,ax,ay,az\na,{}\nb,{}\n{v}\nc,{}\n",
            good(0),
            good(1),
            good(3)
        );
        assert_eq!(read(&text, 8192), read(&text, 1), "{v:?}");
    }
    // bytes that are not UTF-8 in the unread column: the general path names them
    let mut bytes = format!("id,t,gx,gy,gz,ax,ay,az\na,{}\nb,{}\n", good(0), good(1)).into_bytes();
    bytes.extend_from_slice(b"\xff,");
    bytes.extend_from_slice(format!("{}\n", good(2)).as_bytes());
    let read_bytes = |cap: usize| {
        read_csv(
            std::io::BufReader::with_capacity(cap, &bytes[..]),
            &ReadOptions::default(),
        )
        .map(|l| l.samples)
    };
    let slow = read_bytes(1);
    assert!(slow.is_err(), "{slow:?}");
    assert_eq!(read_bytes(8192), slow);
}
