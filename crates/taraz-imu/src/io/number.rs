//! Exact decimal-to-`f64` conversion for the plain numbers IMU logs hold (the reader's fast
//! path; docs/imu-data.md "Which parts are hand-written").
//!
//! Accepted: `[+-] digits [. digits] [(e|E) [+-] 1–3 digits]` with at least one digit,
//! at most 19 significant digits and a decimal exponent within ±27 after moving the
//! point. That is a subset of what `str::parse::<f64>` accepts; anything else (`inf`,
//! `nan`, longer or larger numbers, other characters) gives `None`, and the caller uses
//! `str::parse`. The result is the correctly rounded `f64`, bit-identical to
//! `str::parse`: with m < 10^19 the significand and 5^k < 2^63 (k ≤ 27), the value
//! m·10^e = m·5^e·2^e (e ≥ 0) or m/5^k·2^−k (e = −k) is formed exactly in 128-bit integers
//! (quotient and a remainder flag), rounded once to 53 bits (nearest, ties to even), and
//! scaled by a power of two (exact: the results lie far inside the normal range).

/// 5^k for k = 0..=27 (5^27 < 2^63).
const POW5: [u64; 28] = {
    let mut t = [1u64; 28];
    let mut k = 1;
    while k < 28 {
        t[k] = t[k - 1] * 5;
        k += 1;
    }
    t
};

/// Largest |decimal exponent| handled (5^27 < 2^63 < 5^28).
const MAX_EXP10: i32 = 27;

/// Most significant digits handled (10^19 < 2^64).
const MAX_DIGITS: u32 = 19;

/// 2^e for a normal exponent (−1022 ≤ e ≤ 1023).
#[inline]
fn pow2(e: i32) -> f64 {
    f64::from_bits(((1023 + e) as u64) << 52)
}

/// `n · 2^e` rounded to the nearest `f64`, ties to even; `sticky`: the exact value has
/// non-zero bits below `n` (so a half-way `n` rounds up). `n > 0`; when `sticky`, `n` has
/// at least 55 bits.
#[inline]
fn round_scaled(n: u128, sticky: bool, e: i32) -> f64 {
    let bits = 128 - n.leading_zeros() as i32;
    if bits <= 53 {
        return (n as u64) as f64 * pow2(e);
    }
    let shift = bits - 53;
    let mut mant = (n >> shift) as u64;
    let rem = n & ((1u128 << shift) - 1);
    let half = 1u128 << (shift - 1);
    if rem > half || (rem == half && (sticky || mant & 1 == 1)) {
        mant += 1; // at most 2^53: still exact
    }
    mant as f64 * pow2(e + shift)
}

/// Eight ASCII digits (little-endian load) as their value, `None` if any byte is not a
/// digit.
#[inline]
fn eight_digits(b: &[u8; 8]) -> Option<u64> {
    let v = u64::from_le_bytes(*b);
    let lo = v.wrapping_sub(0x3030_3030_3030_3030); // '0' → 0; bytes < '0' borrow (top bit)
    let hi = v.wrapping_add(0x4646_4646_4646_4646); // bytes > '9' carry into the top bit
    if (lo | hi) & 0x8080_8080_8080_8080 != 0 {
        return None;
    }
    // pairs, then quadruples, then the eight digits (most significant digit first in text)
    let x = lo.wrapping_mul(10).wrapping_add(lo >> 8);
    let a = (x & 0x0000_00ff_0000_00ff).wrapping_mul(100 + (1_000_000 << 32));
    let b = ((x >> 16) & 0x0000_00ff_0000_00ff).wrapping_mul(1 + (10_000 << 32));
    Some(a.wrapping_add(b) >> 32)
}

/// A run of digits from `i`, appended to the significand `m` (`nd` significant digits so
/// far; leading zeros are not counted while `m` is 0). Returns the end of the run, or
/// `None` past [`MAX_DIGITS`].
#[inline]
fn digits(s: &[u8], mut i: usize, m: &mut u64, nd: &mut u32) -> Option<usize> {
    if *m == 0 {
        while s.get(i) == Some(&b'0') {
            i += 1;
        }
    }
    while *nd + 8 <= MAX_DIGITS {
        let Some(chunk) = s.get(i..i + 8) else { break };
        let Some(v) = eight_digits(chunk.try_into().ok()?) else {
            break;
        };
        *m = *m * 100_000_000 + v;
        *nd += 8;
        i += 8;
    }
    while let Some(&c) = s.get(i) {
        let d = c.wrapping_sub(b'0');
        if d > 9 {
            break;
        }
        if *nd == MAX_DIGITS {
            return None;
        }
        *m = *m * 10 + u64::from(d);
        // a zero before the first non-zero digit is not significant
        if *m != 0 {
            *nd += 1;
        }
        i += 1;
    }
    Some(i)
}

/// The number at the start of `s` and its length in bytes, for the plain form in the
/// module docs; `None` otherwise (use `str::parse`). The caller checks what follows.
#[inline]
pub(crate) fn parse_prefix(s: &[u8]) -> Option<(f64, usize)> {
    let (neg, mut i) = match s.first()? {
        b'-' => (true, 1),
        b'+' => (false, 1),
        _ => (false, 0),
    };
    let (mut m, mut nd) = (0u64, 0u32);
    let int_start = i;
    i = digits(s, i, &mut m, &mut nd)?;
    let mut any = i > int_start;
    let mut exp: i32 = 0;
    if s.get(i) == Some(&b'.') {
        let frac_start = i + 1;
        i = digits(s, frac_start, &mut m, &mut nd)?;
        any |= i > frac_start;
        exp = -((i - frac_start) as i32);
    }
    if !any {
        return None;
    }
    if s.get(i).is_some_and(|&c| c | 0x20 == b'e') {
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
        let start = i;
        let mut e: i32 = 0;
        while let Some(&c) = s.get(i) {
            let d = c.wrapping_sub(b'0');
            if d > 9 {
                break;
            }
            if i - start == 3 {
                return None;
            }
            e = e * 10 + i32::from(d);
            i += 1;
        }
        if i == start {
            return None;
        }
        exp += if eneg { -e } else { e };
    }
    let v = if m == 0 {
        0.0
    } else if exp >= 0 {
        if exp > MAX_EXP10 {
            return None;
        }
        round_scaled(u128::from(m) * u128::from(POW5[exp as usize]), false, exp)
    } else {
        if exp < -MAX_EXP10 {
            return None;
        }
        let k = (-exp) as usize;
        let d = u128::from(POW5[k]);
        // shift so that the quotient has ≥ 55 bits (53 + round bit + one spare)
        let bm = 64 - m.leading_zeros() as i32;
        let bd = 128 - d.leading_zeros() as i32;
        let sh = (55 + bd - bm).max(0);
        let num = u128::from(m) << sh;
        let q = num / d;
        round_scaled(q, num != q * d, -sh - k as i32)
    };
    Some((if neg { -v } else { v }, i))
}

#[cfg(test)]
mod tests {
    use super::parse_prefix;
    use proptest::prelude::*;

    /// The fast path, when it takes a string, gives `str::parse`'s bits and reads it all.
    fn same_as_std(s: &str) -> bool {
        match parse_prefix(s.as_bytes()) {
            Some((v, k)) => {
                let want: f64 = s.parse().unwrap();
                assert_eq!(k, s.len(), "{s}: length");
                assert_eq!(v.to_bits(), want.to_bits(), "{s}: {v:e} vs std {want:e}");
                true
            }
            None => false,
        }
    }

    #[test]
    fn hard_cases_match_str_parse_or_fall_back() {
        // taken by the fast path: ties, 2^53 neighbours, 17–19 digits, signs, exponents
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
            "-0.00019933033039253297",
            "-9.786008087103363",
            "1.7976931348623157e2",
            "1.2345678901e-04",
            "123456789012345678e-9",
            "0.000000000000000000000000001", // 1e-27
            "4.35e15",
            "00000000000000000000000000012.5", // leading zeros are not digits
        ] {
            assert!(same_as_std(s), "{s}: expected the fast path to take it");
        }
        // left to str::parse (which refuses or handles them): non-finite words, too
        // many digits, exponents outside ±27, malformed text
        for s in [
            "inf",
            "-inf",
            "+infinity",
            "nan",
            "NaN",
            "",
            "-",
            ".",
            "e5",
            "1e",
            "1e+",
            "12345678901234567890", // 20 digits
            "0.10000000000000000000",
            "1e28",
            "1e-28",
            "2.2250738585072014e-308",
            "4.9406564584124654e-324",
            "1.7976931348623157e308",
            "1e0001",
        ] {
            assert_eq!(parse_prefix(s.as_bytes()), None, "{s}");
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
            same_as_std(&format!("{}", x));
            same_as_std(&format!("{:e}", x));
            same_as_std(&format!("{:.*e}", prec, x));
        }

        /// IMU-sized values in every form the writers produce.
        #[test]
        fn imu_values(x in -1e3f64..1e3, scale in -9i32..4, prec in 0usize..20) {
            let v = x * 10f64.powi(scale);
            // |v| ≥ 1e-9: at most 9 + 17 fraction digits, exponent ≥ −27
            prop_assume!(v.abs() >= 1e-9);
            let (shortest, fixed, sci) =
                (format!("{}", v), format!("{:.*}", prec, v), format!("{:.*e}", prec, v));
            let taken = same_as_std(&shortest);
            prop_assert!(taken, "shortest form not taken");
            same_as_std(&fixed);
            let taken = same_as_std(&sci) || prec > 18;
            prop_assert!(taken, "exponent form not taken");
        }

        /// Random digit strings: significand up to 19 digits anywhere around the point,
        /// exponents around the limits.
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
