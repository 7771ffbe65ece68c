//! Reader / writer tests: formats, units, axes, round trip, streaming, typed errors.

use std::io::{BufReader, Read};

use nalgebra::Vector3;
use taraz_imu::io::{
    read_csv_str, read_kf_gins, write_csv, write_kf_gins, AccelUnit, ColumnNames, GyroUnit,
    ImuReader, ReadOptions,
};
use taraz_imu::spec::units::{DEG, G0};
use taraz_imu::{
    AxisMap, DataForm, ImuError, ImuIncrement, ImuLog, ImuSample, Loc, StaticChecks, TimingRules,
};

fn sample(t: f64, g: [f64; 3], a: [f64; 3]) -> ImuSample {
    ImuSample::new(t, Vector3::from(g), Vector3::from(a))
}

fn static_csv(n: usize, header: &str, g: f64, a: f64) -> String {
    let mut s = format!("{header}\n");
    for k in 0..n {
        s.push_str(&format!(
            "{},{},{},{},{},{},{}\n",
            k as f64 * 0.01,
            g,
            -g,
            0.5 * g,
            0.01 * a,
            -0.02 * a,
            -a
        ));
    }
    s
}

#[test]
fn rate_increment_conversion_is_lossless_to_rounding() {
    let s = sample(1.0, [0.1, -2e-5, 3.3], [9.81, -0.02, 1e-7]);
    for dt in [0.005, 0.01, 1.0 / 3.0] {
        let back = s.to_increment(dt).to_rate(dt);
        // One multiply and one divide: at most 2 roundings, relative 2.3e-16.
        for k in 0..3 {
            assert!((back.gyro[k] - s.gyro[k]).abs() <= 2.3e-16 * s.gyro[k].abs());
            assert!((back.accel[k] - s.accel[k]).abs() <= 2.3e-16 * s.accel[k].abs());
        }
        assert_eq!(back.t, s.t);
    }
    // Power-of-two interval: exact.
    assert_eq!(s.to_increment(0.0078125).to_rate(0.0078125), s);
    let inc = ImuIncrement {
        t: 0.01,
        dtheta: Vector3::new(1e-5, 0.0, 0.0),
        dv: Vector3::new(0.0, 0.0, -0.0981),
    };
    let log = ImuLog::from_increments(&[inc], 0.01).unwrap();
    assert!((log.samples[0].accel.z + 9.81).abs() < 1e-12);
}

#[test]
fn csv_round_trip_is_exact() {
    let vals = [
        0.1,
        -2.0e-5,
        std::f64::consts::PI,
        1e-300,
        -9.80665,
        6.02e23,
        0.0,
        -0.0,
        1.0 / 3.0,
        5e-324,
    ];
    let samples: Vec<ImuSample> = (0..vals.len())
        .map(|k| {
            let v = |j: usize| vals[(k + j) % vals.len()] * [1.0, -1.7][j % 2];
            sample(
                k as f64 * 0.005 + 0.1,
                [v(0), v(1), v(2)],
                [v(3), v(4), v(5)],
            )
        })
        .collect();
    let log = ImuLog::new(samples, 0.005).unwrap();
    let mut buf = Vec::new();
    write_csv(&mut buf, &log, DataForm::Rate).unwrap();
    let text = String::from_utf8(buf).unwrap();
    let back = read_csv_str(&text, &ReadOptions::default()).unwrap();
    assert_eq!(back.samples.len(), log.samples.len());
    for (a, b) in back.samples.iter().zip(&log.samples) {
        for (x, y) in [
            a.t, a.gyro.x, a.gyro.y, a.gyro.z, a.accel.x, a.accel.y, a.accel.z,
        ]
        .iter()
        .zip([
            b.t, b.gyro.x, b.gyro.y, b.gyro.z, b.accel.x, b.accel.y, b.accel.z,
        ]) {
            assert_eq!(x.to_bits(), y.to_bits(), "{x} vs {y}");
        }
    }
    // Increment form: written with the nominal dt, read back with the actual intervals
    // (equal to dt here up to the rounding of the time stamps).
    let mut buf = Vec::new();
    write_csv(&mut buf, &log, DataForm::Increment).unwrap();
    let back = read_csv_str(std::str::from_utf8(&buf).unwrap(), &ReadOptions::default()).unwrap();
    for (a, b) in back.samples.iter().zip(&log.samples) {
        // Relative error from t_k − t_{k−1} vs dt: a few ulp of t / dt ≈ 1e-14.
        assert!((a.gyro - b.gyro).norm() <= 1e-13 * b.gyro.norm() + 1e-300);
    }
}

#[test]
fn kf_gins_round_trip_and_rates() {
    let n = 50;
    let samples: Vec<ImuSample> = (1..=n)
        .map(|k| sample(k as f64 * 0.005, [1e-3, -2e-3, 7e-5], [0.1, -0.2, -9.8]))
        .collect();
    let log = ImuLog::new(samples, 0.005).unwrap();
    let mut buf = Vec::new();
    write_kf_gins(&mut buf, &log).unwrap();
    let back = read_kf_gins(&buf[..], &ReadOptions::default()).unwrap();
    assert_eq!(back.len(), n);
    assert!((back.dt - 0.005).abs() < 1e-15);
    for (a, b) in back.samples.iter().zip(&log.samples) {
        assert!(
            (a.accel - b.accel).norm() < 1e-11,
            "{:?} vs {:?}",
            a.accel,
            b.accel
        );
        assert!((a.gyro - b.gyro).norm() < 1e-15);
    }
}

#[test]
fn header_names_and_units() {
    // The shared data file's names: unit suffixes rad/s and m/s² are recognised.
    let text = static_csv(
        5,
        "t_s,gx_rad_s,gy_rad_s,gz_rad_s,ax_m_s2,ay_m_s2,az_m_s2",
        1e-3,
        9.8,
    );
    let log = read_csv_str(&text, &ReadOptions::default()).unwrap();
    assert_eq!(log.samples[1].gyro.x, 1e-3);
    assert_eq!(log.samples[1].accel.z, -9.8);
    assert!((log.dt - 0.01).abs() < 1e-15);
    // pyins-style names, gyro deg/s and accel g by suffix.
    let text = static_csv(
        5,
        "time,gyro_x_deg_s,gyro_y_deg_s,gyro_z_deg_s,accel_x_g,accel_y_g,accel_z_g",
        1.0,
        1.0,
    );
    let log = read_csv_str(&text, &ReadOptions::default()).unwrap();
    assert!((log.samples[0].gyro.x - DEG).abs() < 1e-18);
    assert!((log.samples[0].accel.z + G0).abs() < 1e-15);
    // Explicit units override; extra columns are ignored; column order is free.
    let text = "temp,az,ay,ax,gz,gy,gx,t\n20,-1,0,0,0,0,3600,0\n20,-1,0,0,0,0,3600,0.01\n";
    let opts = ReadOptions {
        gyro_unit: Some(GyroUnit::DegPerH),
        accel_unit: Some(AccelUnit::G),
        ..Default::default()
    };
    let log = read_csv_str(text, &opts).unwrap();
    assert!((log.samples[0].gyro.x - DEG).abs() < 1e-18);
    assert!((log.samples[0].accel.z + G0).abs() < 1e-15);
    // Increment columns → rates, dividing by the interval.
    let text = "t,theta_x,theta_y,theta_z,dv_x,dv_y,dv_z\n0,1e-5,0,0,0,0,-0.0981\n0.01,1e-5,0,0,0,0,-0.0981\n";
    let log = read_csv_str(text, &ReadOptions::default()).unwrap();
    assert!((log.samples[1].gyro.x - 1e-3).abs() < 1e-15);
    assert!((log.samples[1].accel.z + 9.81).abs() < 1e-12);
    assert_eq!(log.meta.form, DataForm::Increment);
    // Explicit column names.
    let text = "a,b,c,d,e,f,g\n0,1,2,3,4,5,6\n1,1,2,3,4,5,6\n";
    let cols = ColumnNames {
        time: "a".into(),
        gyro: ["b".into(), "c".into(), "d".into()],
        accel: ["e".into(), "f".into(), "g".into()],
    };
    let log = read_csv_str(
        text,
        &ReadOptions {
            columns: Some(cols),
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(log.samples[1].accel, Vector3::new(4.0, 5.0, 6.0));
    // Units parse from strings.
    assert_eq!("deg/s".parse::<GyroUnit>().unwrap(), GyroUnit::DegPerS);
    assert_eq!("m/s^2".parse::<AccelUnit>().unwrap(), AccelUnit::MPerS2);
    assert!("furlong".parse::<GyroUnit>().is_err());
}

#[test]
fn axis_maps() {
    let rfu: AxisMap = "rfu".parse().unwrap();
    let general: AxisMap = "x=y, y=x, z=-z".parse().unwrap();
    assert_eq!(rfu, general);
    assert_eq!("enu".parse::<AxisMap>().unwrap(), rfu);
    assert_eq!(general.to_string().parse::<AxisMap>().unwrap(), general);
    // An RFU sensor at rest, level, facing north: f = [0, 0, +g] (z up), x right.
    let v = Vector3::new(1.0, 2.0, 3.0);
    assert_eq!(rfu.apply(&v), Vector3::new(2.0, 1.0, -3.0));
    assert_eq!(rfu.apply_inverse(&rfu.apply(&v)), v);
    assert!((rfu.matrix().determinant() - 1.0).abs() < 1e-15);
    let flu: AxisMap = "flu".parse().unwrap();
    assert_eq!(flu.apply(&v), Vector3::new(1.0, -2.0, -3.0));
    assert!("frd".parse::<AxisMap>().unwrap().is_identity());
    // Applied on read.
    let text = "t,gx,gy,gz,ax,ay,az\n0,1,2,3,0,0,9.8\n0.01,1,2,3,0,0,9.8\n";
    let log = read_csv_str(
        text,
        &ReadOptions {
            axis_map: rfu,
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(log.samples[0].accel, Vector3::new(0.0, 0.0, -9.8));
    assert_eq!(log.samples[0].gyro, Vector3::new(2.0, 1.0, -3.0));
    // Errors are clear, one line.
    for bad in [
        "x=y,y=y,z=z",
        "x=y,y=x,z=z",
        "x=y,y=x",
        "q=x,y=y,z=z",
        "x=w,y=y,z=z",
        "x=x,x=y,z=z",
        "",
    ] {
        let e = bad.parse::<AxisMap>().unwrap_err();
        let msg = e.to_string();
        assert!(matches!(e, ImuError::AxisMap { .. }), "{bad}: {msg}");
        assert!(!msg.contains('\n') && msg.contains("expected"), "{msg}");
    }
}

fn err_of(text: &str, opts: &ReadOptions) -> ImuError {
    match read_csv_str(text, opts) {
        Err(e) => {
            let msg = e.to_string();
            assert!(!msg.contains('\n'), "multi-line message: {msg}");
            assert!(
                msg.contains("expected"),
                "message without expectation: {msg}"
            );
            e
        }
        Ok(log) => panic!("accepted bad input, {} samples", log.len()),
    }
}

fn line_of(e: &ImuError) -> Option<usize> {
    let s = format!("{e:?}");
    // Every reader error carries Loc::Line(n).
    let i = s.find("Line(")?;
    s[i + 5..].split(')').next()?.parse().ok()
}

#[test]
fn typed_errors_name_the_line() {
    let d = ReadOptions::default();
    let h = "t,gx,gy,gz,ax,ay,az\n";
    let ok_row = |t: f64| format!("{t},0,0,0,0,0,-9.8\n");
    assert!(matches!(err_of("", &d), ImuError::Empty { .. }));
    assert!(matches!(
        err_of("\n\n# only a comment\n", &d),
        ImuError::Empty { .. }
    ));
    assert!(matches!(err_of(h, &d), ImuError::Empty { .. }));
    let e = err_of("0,0,0,0,0,0,-9.8\n0.01,0,0,0,0,0,-9.8\n", &d);
    assert!(matches!(e, ImuError::MissingHeader { .. }) && line_of(&e) == Some(1));
    let e = err_of("t,gx,gy,gz,ax,ay\n0,0,0,0,0,0\n", &d);
    assert!(matches!(e, ImuError::UnknownColumns { .. }), "{e}");
    assert!(e.to_string().contains("accel z"), "{e}");
    let e = err_of(&format!("{h}{}0.01,0,0,0,0,0\n", ok_row(0.0)), &d);
    assert!(
        matches!(
            e,
            ImuError::ColumnCount {
                expected: 7,
                found: 6,
                ..
            }
        ) && line_of(&e) == Some(3),
        "{e}"
    );
    let e = err_of(&format!("{h}{}0.01,0,0,zero,0,0,-9.8\n", ok_row(0.0)), &d);
    assert!(
        matches!(e, ImuError::ParseNumber { .. }) && line_of(&e) == Some(3),
        "{e}"
    );
    assert!(e.to_string().contains("'gz'"), "{e}");
    let e = err_of(&format!("{h}{}0.01,0,0,NaN,0,0,-9.8\n", ok_row(0.0)), &d);
    assert!(
        matches!(e, ImuError::NonFinite { .. }) && line_of(&e) == Some(3),
        "{e}"
    );
    let e = err_of(
        &format!("{h}{}{}0.02,0,0,inf,0,0,-9.8\n", ok_row(0.0), ok_row(0.01)),
        &d,
    );
    assert!(
        matches!(e, ImuError::NonFinite { .. }) && line_of(&e) == Some(4),
        "{e}"
    );
    let e = err_of(
        &format!("{h}{}{}{}", ok_row(0.0), ok_row(0.01), ok_row(0.01)),
        &d,
    );
    assert!(
        matches!(e, ImuError::TimeNotIncreasing { .. }) && line_of(&e) == Some(4),
        "{e}"
    );
    let e = err_of(
        &format!("{h}{}{}{}", ok_row(0.0), ok_row(0.01), ok_row(0.005)),
        &d,
    );
    assert!(
        matches!(e, ImuError::OutOfOrder { .. }) && line_of(&e) == Some(4),
        "{e}"
    );
    let gap = format!(
        "{h}{}{}{}{}",
        ok_row(0.0),
        ok_row(0.01),
        ok_row(0.02),
        ok_row(0.05)
    );
    let e = err_of(&gap, &d);
    assert!(
        matches!(e, ImuError::Gap { .. }) && line_of(&e) == Some(5),
        "{e}"
    );
    let allow = ReadOptions {
        timing: TimingRules {
            allow_gaps: true,
            ..Default::default()
        },
        ..Default::default()
    };
    assert_eq!(read_csv_str(&gap, &allow).unwrap().len(), 4);
    let e = err_of(
        &format!("{h}{}{}{}", ok_row(0.0), ok_row(0.01), ok_row(0.012)),
        &d,
    );
    assert!(
        matches!(e, ImuError::RateInconsistent { .. }) && line_of(&e) == Some(4),
        "{e}"
    );
    // Declared 200 Hz but the data are 100 Hz.
    let e = err_of(
        &format!("{h}{}{}", ok_row(0.0), ok_row(0.01)),
        &ReadOptions {
            nominal_dt: Some(0.005),
            ..Default::default()
        },
    );
    assert!(
        matches!(e, ImuError::RateInconsistent { .. }) && line_of(&e) == Some(3),
        "{e}"
    );
    let e = err_of(&format!("{h}{}", ok_row(0.0)), &d);
    assert!(matches!(e, ImuError::TooLittleData { .. }), "{e}");
    let mut bytes = format!("{h}{}", ok_row(0.0)).into_bytes();
    bytes.extend_from_slice(b"0.01,0,0,0,\xff\xfe,0,-9.8\n");
    match taraz_imu::io::read_csv(&bytes[..], &d) {
        Err(e @ ImuError::NotUtf8 { .. }) => assert_eq!(line_of(&e), Some(3)),
        other => panic!("{other:?}"),
    }
    assert!(matches!(
        ReadOptions {
            nominal_dt: Some(-1.0),
            ..Default::default()
        },
        ReadOptions { .. }
    ));
    assert!(ImuReader::csv(
        h.as_bytes(),
        ReadOptions {
            nominal_dt: Some(-1.0),
            ..Default::default()
        }
    )
    .is_err());
}

#[test]
fn static_plausibility_suggests_the_cause() {
    // Accelerometer in g read as m/s².
    let log = read_csv_str(
        &static_csv(100, "t,gx,gy,gz,ax,ay,az", 1e-4, 1.0),
        &ReadOptions::default(),
    )
    .unwrap();
    let e = log.check_static(&StaticChecks::default()).unwrap_err();
    assert!(
        matches!(e, ImuError::GravityMismatch { .. }) && e.to_string().contains("in g"),
        "{e}"
    );
    // Increments read as rates: |f| ≈ g dt.
    let log = read_csv_str(
        &static_csv(100, "t,gx,gy,gz,ax,ay,az", 1e-6, 9.8 * 0.01),
        &ReadOptions::default(),
    )
    .unwrap();
    let e = log.check_static(&StaticChecks::default()).unwrap_err();
    assert!(e.to_string().contains("increments"), "{e}");
    // A 0.4 °/s MEMS bias in deg/s read as rad/s: 0.4·√(1.5) = 0.49 rad/s... use 1 deg/s.
    let log = read_csv_str(
        &static_csv(100, "t,gx,gy,gz,ax,ay,az", 1.0, 9.8),
        &ReadOptions::default(),
    )
    .unwrap();
    let e = log.check_static(&StaticChecks::default()).unwrap_err();
    assert!(
        matches!(e, ImuError::GyroTooLarge { .. }) && e.to_string().contains("deg/s"),
        "{e}"
    );
    // Read with the right unit it passes.
    let opts = ReadOptions {
        gyro_unit: Some(GyroUnit::DegPerS),
        ..Default::default()
    };
    let log = read_csv_str(&static_csv(100, "t,gx,gy,gz,ax,ay,az", 1.0, 9.8), &opts).unwrap();
    log.check_static(&StaticChecks::default()).unwrap();
    log.validate(&TimingRules::default()).unwrap();
    // require_* checks.
    let e = log.require_duration(60.0, "fine alignment").unwrap_err();
    assert!(
        matches!(e, ImuError::TooLittleData { .. }) && e.to_string().contains("60 s"),
        "{e}"
    );
    log.require_duration(1.0, "x").unwrap();
    assert!(log.require_samples(101, "x").is_err());
    log.require_samples(100, "x").unwrap();
}

#[test]
fn in_memory_validation_names_the_sample() {
    let mk = |ts: &[f64]| {
        ImuLog::new(
            ts.iter()
                .map(|&t| sample(t, [0.0; 3], [0.0, 0.0, -9.8]))
                .collect(),
            0.01,
        )
        .unwrap()
    };
    let r = TimingRules::default();
    mk(&[0.0, 0.01, 0.02, 0.03]).validate(&r).unwrap();
    let e = mk(&[0.0, 0.01, 0.01]).validate(&r).unwrap_err();
    assert!(
        matches!(
            e,
            ImuError::TimeNotIncreasing {
                loc: Loc::Sample(2),
                ..
            }
        ),
        "{e}"
    );
    let e = mk(&[0.0, 0.01, 0.05]).validate(&r).unwrap_err();
    assert!(
        matches!(
            e,
            ImuError::Gap {
                loc: Loc::Sample(2),
                ..
            }
        ),
        "{e}"
    );
    assert!(e.to_string().starts_with("sample 2"), "{e}");
    // Mean interval 0.0105 vs nominal 0.01 (5 %): inconsistent rate.
    let ts: Vec<f64> = (0..100).map(|k| k as f64 * 0.0105).collect();
    assert!(matches!(
        mk(&ts).validate(&r),
        Err(ImuError::RateInconsistent { .. })
    ));
    let mut bad = mk(&[0.0, 0.01]);
    bad.samples[1].gyro.y = f64::NAN;
    assert!(matches!(
        bad.validate(&r),
        Err(ImuError::NonFinite {
            loc: Loc::Sample(1),
            ..
        })
    ));
    assert!(mk(&[]).validate(&r).is_err());
}

/// A `Read` that generates a 200 Hz CSV log line by line (never holds the whole text).
struct Generated {
    k: usize,
    n: usize,
    line: Vec<u8>,
    pos: usize,
}

impl Read for Generated {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        if self.pos >= self.line.len() {
            if self.k > self.n {
                return Ok(0);
            }
            self.line = if self.k == 0 {
                b"t,gx,gy,gz,ax,ay,az\n".to_vec()
            } else {
                let t = (self.k - 1) as f64 * 0.005;
                format!("{t},1e-5,-2e-5,3e-5,0.01,-0.02,-9.8\n").into_bytes()
            };
            self.pos = 0;
            self.k += 1;
        }
        let m = buf.len().min(self.line.len() - self.pos);
        buf[..m].copy_from_slice(&self.line[self.pos..self.pos + m]);
        self.pos += m;
        Ok(m)
    }
}

#[test]
fn one_hour_at_200_hz_streams() {
    let n = 720_000;
    let src = BufReader::new(Generated {
        k: 0,
        n,
        line: Vec::new(),
        pos: 0,
    });
    let reader = ImuReader::csv(src, ReadOptions::default()).unwrap();
    let mut count = 0usize;
    let mut sum_az = 0.0;
    for s in reader {
        let s = s.unwrap();
        count += 1;
        sum_az += s.accel.z;
    }
    assert_eq!(count, n);
    assert!((sum_az / n as f64 + 9.8).abs() < 1e-9);
}
