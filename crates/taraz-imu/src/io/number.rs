//! Decimal-to-`f64` conversion for the reader's fast path (docs/imu-data.md "Which parts
//! are hand-written"): the `fast-float2` crate (Eisel–Lemire with a big-decimal fallback,
//! correctly rounded, bit-identical to `str::parse::<f64>`): 1.1–1.4 × faster than
//! `str::parse` on 11-digit text, within the noise on 17-digit text, and not slower than
//! the hand-written exact conversion tried in its place. Non-finite results
//! (`inf`, `nan`, overflow) are not taken: the caller then uses `str::parse` and its
//! `NonFinite` error.

/// The finite number at the start of `s` and its length in bytes; `None` when `s` does not
/// start with one. The caller checks what follows.
#[inline]
pub(crate) fn parse_prefix(s: &[u8]) -> Option<(f64, usize)> {
    match fast_float2::parse_partial::<f64, _>(s) {
        Ok((v, k)) if k > 0 && v.is_finite() => Some((v, k)),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::parse_prefix;
    use proptest::prelude::*;

    /// The fast path, when it takes a string, gives `str::parse`'s bits and reads it all;
    /// `true` when it took it, or when `str::parse` overflows it to ±inf (which the fast
    /// path must leave alone).
    fn same_as_std(s: &str) -> bool {
        match parse_prefix(s.as_bytes()) {
            Some((v, k)) => {
                let want: f64 = s.parse().unwrap();
                assert_eq!(k, s.len(), "{s}: length");
                assert_eq!(v.to_bits(), want.to_bits(), "{s}: {v:e} vs std {want:e}");
                true
            }
            None => s.parse::<f64>().is_ok_and(|v| v.is_infinite()),
        }
    }

    #[test]
    fn hard_cases_match_str_parse_or_fall_back() {
        // ties, 2^53 neighbours, 17–23 digits, signs, exponents, subnormals, the extremes
        for s in [
            "0",
            "-0",
            "+0.0",
            "-0.000",
            "0.1",
            "0.005",
            "1.",
            ".5",
            "-.5e1",
            "1e22",
            "1e23",
            "1E+05",
            "1e-27",
            "9007199254740993",    // 2^53 + 1: tie, to even (down)
            "9007199254740995",    // 2^53 + 3: tie, to even (up)
            "9007199254740992.5",  // below half of a 2-ulp step
            "18014398509481985",   // 2^54 + 1
            "9999999999999999999", // 19 digits
            "12345678901234567890123",
            "0.10000000000000000000",
            "-0.00019933033039253297",
            "-9.786008087103363",
            "1.2345678901e-04",
            "00000000000000000000000000012.5",
            "2.2250738585072014e-308", // smallest normal
            "4.9406564584124654e-324", // smallest subnormal
            "2.4703282292062328e-324", // rounds up to it
            "1.7976931348623157e308",  // largest finite
            "1e0001",
        ] {
            assert!(same_as_std(s), "{s}: expected the fast path to take it");
        }
        // non-finite words and overflow are left to str::parse (NonFinite error)
        for s in ["inf", "-inf", "+infinity", "nan", "NaN", "1e400", "-1e400"] {
            assert_eq!(parse_prefix(s.as_bytes()), None, "{s}");
        }
        // malformed text is not a whole number (the reader then names the field)
        for s in [
            "", "-", ".", "e5", "1e", "1e+", "1.5.3", "0x10", "1_000", " 1",
        ] {
            assert!(s.parse::<f64>().is_err());
            assert_eq!(crate::io::parse_plain_decimal(s.as_bytes()), None, "{s}");
        }
        // a prefix: the caller sees where the number ends
        assert_eq!(parse_prefix(b"1.5,2"), Some((1.5, 3)));
        assert_eq!(parse_prefix(b"-2e3 "), Some((-2000.0, 4)));
        assert_eq!(parse_prefix(b"7x"), Some((7.0, 1)));
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(20_000))]

        /// Any finite double written shortest, in exponent form, or with a fixed number of
        /// significant digits.
        #[test]
        fn doubles_as_text(bits in any::<u64>(), prec in 0usize..20) {
            let x = f64::from_bits(bits);
            prop_assume!(x.is_finite());
            let (a, b, c) = (format!("{}", x), format!("{:e}", x), format!("{:.*e}", prec, x));
            let taken = same_as_std(&a) && same_as_std(&b) && same_as_std(&c);
            prop_assert!(taken, "a finite double's text not taken");
        }

        /// IMU-sized values in every form the writers produce.
        #[test]
        fn imu_values(x in -1e3f64..1e3, scale in -9i32..4, prec in 0usize..20) {
            let v = x * 10f64.powi(scale);
            let (shortest, fixed, sci) =
                (format!("{}", v), format!("{:.*}", prec, v), format!("{:.*e}", prec, v));
            let taken = same_as_std(&shortest);
            prop_assert!(taken, "shortest form not taken");
            let taken = same_as_std(&fixed) && same_as_std(&sci);
            prop_assert!(taken, "fixed or exponent form not taken");
        }

        /// Random digit strings: up to 26 digits anywhere around the point, exponents
        /// from −40 to 40.
        #[test]
        fn digit_strings(neg in any::<bool>(), int in "[0-9]{0,12}", frac in "[0-9]{0,14}",
                         exp in proptest::option::of(-40i32..40)) {
            let mut s = String::new();
            if neg { s.push('-'); }
            s.push_str(&int);
            s.push('.');
            s.push_str(&frac);
            if let Some(e) = exp { s.push_str(&format!("e{}", e)); }
            same_as_std(&s);
        }
    }
}
