//! IMU data benchmarks: CSV read rate (lines/s), the reader against its alternatives on
//! one file, and Allan deviation of 10^6 samples.
//!
//! Run: `cargo bench --bench imu -- --warm-up-time 1 --measurement-time 3`
//! (`-- imu_read_compare` for the reader comparison only).
use std::fs::File;
use std::hint::black_box;
use std::io::{BufRead, BufReader, Read};
use std::path::Path;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use taraz_earth::Geodetic;
use taraz_imu::allan::{allan_deviation, AllanOptions};
use taraz_imu::io::{write_csv, ImuReader, ReadOptions};
use taraz_imu::sim::{Scenario, SensorNoise};
use taraz_imu::{DataForm, ImuErrorSpec, SensorErrors};
use taraz_sins::Attitude;

const LINES: usize = 100_000; // 500 s at 200 Hz

fn simulated_log() -> taraz_imu::ImuLog {
    let sc = Scenario::new(
        Geodetic::from_degrees(35.7, 51.4, 1200.0),
        Attitude::from_euler(0.01, -0.02, 1.0),
        LINES as f64 / 200.0,
        200.0,
        ImuErrorSpec::tactical(),
        1,
    );
    sc.run().expect("valid scenario")
}

/// The same samples with 11 significant digits, like the shared ADIS16405 file.
fn fixed_digits_csv(log: &taraz_imu::ImuLog) -> String {
    let mut s = String::from("t_s,gx_rad_s,gy_rad_s,gz_rad_s,ax_m_s2,ay_m_s2,az_m_s2\n");
    for x in &log.samples {
        s.push_str(&format!(
            "{:.6},{:.10e},{:.10e},{:.10e},{:.10e},{:.10e},{:.10e}\n",
            x.t, x.gyro.x, x.gyro.y, x.gyro.z, x.accel.x, x.accel.y, x.accel.z
        ));
    }
    s
}

fn csv_read(c: &mut Criterion) {
    let log = simulated_log();
    let mut shortest = Vec::new();
    write_csv(&mut shortest, &log, DataForm::Rate).expect("in-memory write");
    let fixed = fixed_digits_csv(&log).into_bytes();
    let mut g = c.benchmark_group("imu_csv_read");
    g.throughput(Throughput::Elements(LINES as u64));
    for (name, text) in [("shortest_roundtrip", &shortest), ("11_digits", &fixed)] {
        g.bench_with_input(BenchmarkId::new("lines", name), text, |b, text| {
            b.iter(|| {
                let r = ImuReader::csv(&text[..], ReadOptions::default()).expect("header");
                let mut n = 0usize;
                for s in r {
                    black_box(s.expect("valid"));
                    n += 1;
                }
                assert_eq!(n, LINES);
            })
        });
    }
    g.finish();
}

/// Lines in the comparison file: 2000 s at 200 Hz.
const CMP_LINES: usize = 400_000;

/// Sum of the seven numbers of every data line, read with `str::parse` on fields split
/// with `str::split` (lines from `BufRead::read_until`, one reused buffer).
fn split_str_parse(path: &Path) -> (usize, f64) {
    let mut src = BufReader::new(File::open(path).expect("bench file"));
    let mut buf = Vec::with_capacity(256);
    let (mut n, mut sum) = (0usize, 0.0);
    src.read_until(b'\n', &mut buf).expect("header");
    loop {
        buf.clear();
        if src.read_until(b'\n', &mut buf).expect("read") == 0 {
            break;
        }
        let line = std::str::from_utf8(&buf).expect("utf-8").trim_end();
        for f in line.split(',') {
            sum += f.trim().parse::<f64>().expect("number");
        }
        n += 1;
    }
    (n, sum)
}

/// The same with the `csv` crate's `ByteRecord` for the splitting.
fn csv_byte_record(path: &Path) -> (usize, f64) {
    let mut rdr = csv::ReaderBuilder::new()
        .has_headers(true)
        .from_reader(File::open(path).expect("bench file"));
    let mut rec = csv::ByteRecord::new();
    let (mut n, mut sum) = (0usize, 0.0);
    while rdr.read_byte_record(&mut rec).expect("record") {
        for f in rec.iter() {
            sum += std::str::from_utf8(f)
                .expect("utf-8")
                .parse::<f64>()
                .expect("number");
        }
        n += 1;
    }
    (n, sum)
}

/// The bound: read the file in 64 KiB blocks and count the newlines.
fn plain_read(path: &Path) -> usize {
    let mut f = File::open(path).expect("bench file");
    let mut buf = vec![0u8; 1 << 16];
    let mut lines = 0usize;
    loop {
        let k = f.read(&mut buf).expect("read");
        if k == 0 {
            break;
        }
        lines += buf[..k].iter().filter(|&&b| b == b'\n').count();
    }
    lines
}

/// Every field of the file's data lines, as text (for the number-parsing comparison).
fn fields_of(path: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(path).expect("bench file");
    text.lines()
        .skip(1)
        .flat_map(|l| l.split(',').map(str::to_string).collect::<Vec<_>>())
        .collect()
}

/// Exact powers of ten representable in an `f64` (10^0 ..= 10^22).
const CLINGER_POW10: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
    1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
];

/// The reader's former hand-written fast path (Clinger: significant digits ≤ 2^53, decimal
/// exponent within ±22, one exact multiplication or division), kept here only as the
/// baseline of the number-parsing comparison.
fn clinger(s: &[u8]) -> Option<f64> {
    let mut i = 0;
    let neg = match s.first() {
        Some(b'-') => {
            i = 1;
            true
        }
        Some(b'+') => {
            i = 1;
            false
        }
        _ => false,
    };
    let mut m: u64 = 0;
    let mut digits = 0u32; // significant digits accumulated in m
    let mut any = false;
    let mut exp: i32 = 0;
    while let Some(&c) = s.get(i) {
        if !c.is_ascii_digit() {
            break;
        }
        any = true;
        if m != 0 || c != b'0' {
            digits += 1;
            if digits > 19 {
                return None;
            }
            m = m * 10 + u64::from(c - b'0');
        }
        i += 1;
    }
    if s.get(i) == Some(&b'.') {
        i += 1;
        while let Some(&c) = s.get(i) {
            if !c.is_ascii_digit() {
                break;
            }
            any = true;
            if m != 0 || c != b'0' {
                digits += 1;
                if digits > 19 {
                    return None;
                }
                m = m * 10 + u64::from(c - b'0');
            }
            exp -= 1;
            i += 1;
        }
    }
    if !any {
        return None;
    }
    if matches!(s.get(i), Some(b'e' | b'E')) {
        i += 1;
        let eneg = match s.get(i) {
            Some(b'-') => {
                i += 1;
                true
            }
            Some(b'+') => {
                i += 1;
                false
            }
            _ => false,
        };
        let mut e: i32 = 0;
        let mut edigits = 0;
        while let Some(&c) = s.get(i) {
            if !c.is_ascii_digit() {
                break;
            }
            edigits += 1;
            if edigits > 4 {
                return None;
            }
            e = e * 10 + i32::from(c - b'0');
            i += 1;
        }
        if edigits == 0 {
            return None;
        }
        exp += if eneg { -e } else { e };
    }
    if i != s.len() || m > (1u64 << 53) {
        return None;
    }
    let mf = m as f64;
    let v = if m == 0 {
        0.0
    } else if (0..=22).contains(&exp) {
        mf * CLINGER_POW10[exp as usize]
    } else if (-22..0).contains(&exp) {
        mf / CLINGER_POW10[(-exp) as usize]
    } else {
        return None;
    };
    Some(if neg { -v } else { v })
}

/// The reader against its alternatives on one generated file (two number formats).
fn read_compare(c: &mut Criterion) {
    let sc = Scenario::new(
        Geodetic::from_degrees(35.7, 51.4, 1200.0),
        Attitude::from_euler(0.01, -0.02, 1.0),
        CMP_LINES as f64 / 200.0,
        200.0,
        ImuErrorSpec::tactical(),
        2,
    );
    let log = sc.run().expect("valid scenario");
    let dir = tempfile::tempdir().expect("temporary directory");
    let shortest = dir.path().join("shortest.csv");
    write_csv(
        std::io::BufWriter::new(File::create(&shortest).expect("create")),
        &log,
        DataForm::Rate,
    )
    .expect("write");
    let fixed = dir.path().join("11_digits.csv");
    std::fs::write(&fixed, fixed_digits_csv(&log)).expect("write");
    for (name, path) in [("shortest_roundtrip", &shortest), ("11_digits", &fixed)] {
        let bytes = std::fs::metadata(path).expect("stat").len();
        eprintln!(
            "imu_read_compare/{name}: {CMP_LINES} lines, {bytes} bytes ({:.1} bytes/line)",
            bytes as f64 / CMP_LINES as f64
        );
        let mut g = c.benchmark_group(format!("imu_read_compare/{name}"));
        g.throughput(Throughput::Elements(CMP_LINES as u64));
        g.sample_size(10);
        g.bench_function("plain_read_count_newlines", |b| {
            b.iter(|| assert_eq!(plain_read(path), CMP_LINES + 1))
        });
        g.bench_function("taraz_reader", |b| {
            b.iter(|| {
                let src = BufReader::new(File::open(path).expect("bench file"));
                let r = ImuReader::csv(src, ReadOptions::default()).expect("header");
                let mut n = 0usize;
                for s in r {
                    black_box(s.expect("valid"));
                    n += 1;
                }
                assert_eq!(n, CMP_LINES);
            })
        });
        g.bench_function("split_str_parse", |b| {
            b.iter(|| assert_eq!(black_box(split_str_parse(path)).0, CMP_LINES))
        });
        g.bench_function("csv_byte_record_str_parse", |b| {
            b.iter(|| assert_eq!(black_box(csv_byte_record(path)).0, CMP_LINES))
        });
        // Number parsing alone, on the file's fields held in memory.
        let fields = fields_of(path);
        g.bench_function("numbers_str_parse", |b| {
            b.iter(|| {
                let mut s = 0.0;
                for f in &fields {
                    s += f.parse::<f64>().expect("number");
                }
                black_box(s)
            })
        });
        g.bench_function("numbers_clinger_then_str_parse", |b| {
            b.iter(|| {
                let mut s = 0.0;
                for f in &fields {
                    s += clinger(f.as_bytes())
                        .or_else(|| f.parse::<f64>().ok())
                        .expect("number");
                }
                black_box(s)
            })
        });
        g.bench_function("numbers_fast_float2", |b| {
            b.iter(|| {
                let mut s = 0.0;
                for f in &fields {
                    s += fast_float2::parse::<f64, _>(f.as_bytes()).expect("number");
                }
                black_box(s)
            })
        });
        g.bench_function("numbers_lexical_core", |b| {
            b.iter(|| {
                let mut s = 0.0;
                for f in &fields {
                    s += lexical_core::parse::<f64>(f.as_bytes()).expect("number");
                }
                black_box(s)
            })
        });
        g.finish();
    }
}

fn allan(c: &mut Criterion) {
    let n = 1_000_000;
    let spec = SensorErrors {
        white: 1e-3,
        ..SensorErrors::IDEAL
    };
    let mut gen = SensorNoise::new(&spec, 0.01, 3, 0).expect("valid spec");
    let x: Vec<f64> = (0..n)
        .map(|_| gen.apply(&nalgebra::Vector3::zeros()).x)
        .collect();
    let mut g = c.benchmark_group("imu_allan");
    g.throughput(Throughput::Elements(n as u64));
    g.bench_function("adev_1e6_samples_10_per_decade", |b| {
        b.iter(|| black_box(allan_deviation(&x, 0.01, &AllanOptions::default()).expect("ok")))
    });
    g.finish();
}

fn simulate(c: &mut Criterion) {
    let sc = Scenario::new(
        Geodetic::from_degrees(35.7, 51.4, 1200.0),
        Attitude::identity(),
        100.0,
        200.0,
        ImuErrorSpec::tactical(),
        9,
    );
    let mut g = c.benchmark_group("imu_simulate");
    g.throughput(Throughput::Elements(sc.n_samples() as u64));
    g.bench_function("static_tactical_20000_samples", |b| {
        b.iter(|| {
            let it = sc.iter().expect("valid");
            black_box(it.fold(0.0, |acc, s| acc + s.accel.z))
        })
    });
    g.finish();
}

criterion_group!(benches, csv_read, read_compare, allan, simulate);
criterion_main!(benches);
