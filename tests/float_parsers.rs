//! The number parsers compared for the reader (docs/imu-data.md "Which parts are
//! hand-written"): `str::parse::<f64>`, the reader's own plain-decimal path, and the
//! crates `fast-float2` and `lexical-core`, on the hard cases — 17–19 digit significands,
//! ties at 2^53, subnormals, extreme exponents, signs, non-finite words. Every parser that
//! accepts a text must give `str::parse`'s bits; what each does with `inf`/`nan` is
//! recorded (the reader refuses non-finite values whichever parser reads them).

use taraz_imu::io::parse_plain_decimal;

const HARD: [&str; 24] = [
    "0",
    "-0",
    "+0.0",
    "9007199254740993",
    "9007199254740995",
    "9007199254740992.5",
    "18014398509481985",
    "9999999999999999999",
    "12345678901234567890123", // 23 digits
    "-0.00019933033039253297",
    "-9.786008087103363",
    "1.2345678901e-04",
    "1e22",
    "1e23",
    "1e-27",
    "2.2250738585072014e-308", // smallest normal
    "2.2250738585072011e-308", // largest subnormal region
    "4.9406564584124654e-324", // smallest subnormal
    "2.4703282292062328e-324", // just above half of it: rounds up
    "1.7976931348623157e308",  // largest finite
    "1.7976931348623158e308",  // still rounds to it
    "0.1000000000000000055511151231257827021181583404541015625", // exact 0.1
    "-1.5e-10",
    "123.456e+05",
];

#[test]
fn every_parser_gives_str_parse_bits_on_the_hard_cases() {
    for s in HARD {
        let want: f64 = s.parse().unwrap();
        let ff: f64 = fast_float2::parse(s.as_bytes()).unwrap();
        let lx: f64 = lexical_core::parse(s.as_bytes()).unwrap();
        assert_eq!(ff.to_bits(), want.to_bits(), "fast-float2 on {s}");
        assert_eq!(lx.to_bits(), want.to_bits(), "lexical-core on {s}");
        // the reader's own path takes the plain, short cases and leaves the rest
        if let Some(v) = parse_plain_decimal(s.as_bytes()) {
            assert_eq!(v.to_bits(), want.to_bits(), "taraz plain decimal on {s}");
        }
    }
    // the reader's own path takes what IMU logs hold (17-digit shortest round-trip text)
    for s in &HARD[..15] {
        if s.len() < 23 {
            assert!(parse_plain_decimal(s.as_bytes()).is_some(), "{s}");
        }
    }
}

#[test]
fn non_finite_words_and_overflow() {
    for s in ["inf", "-inf", "infinity", "NaN", "nan"] {
        let want: f64 = s.parse().unwrap();
        assert!(!want.is_finite(), "str::parse reads {s} as non-finite");
        // the crates read them too (non-finite): the reader's finite check refuses them
        let ff: f64 = fast_float2::parse(s.as_bytes()).unwrap();
        assert!(!ff.is_finite(), "fast-float2 on {s}");
        // the reader's own path never produces a non-finite value
        assert_eq!(parse_plain_decimal(s.as_bytes()), None, "{s}");
    }
    // overflow to infinity: str::parse gives inf (the reader's NonFinite error)
    let big: f64 = "1e400".parse().unwrap();
    assert!(big.is_infinite());
    assert_eq!(parse_plain_decimal(b"1e400"), None);
    for s in ["", "-", ".", "e5", "1e", "1.5.3", "0x10", "1_000", " 1"] {
        assert!(s.parse::<f64>().is_err(), "{s}");
        assert_eq!(parse_plain_decimal(s.as_bytes()), None, "{s}");
    }
}
