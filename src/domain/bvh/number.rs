//! An exact fast path for the numbers motion capture files are made of:
//! fixed-point decimals such as `-86.024900` (an optional `-`, digits, an
//! optional dot and digits, no exponent).
//!
//! Exactness: the digits form an integer mantissa `m` (at most 19
//! significant digits, so it fits a `u64`) and the dot a power `10^k`. When `m < 2^53` and
//! `k <= 22` both are exact `f64`s, and IEEE division rounds their exact
//! quotient once, correctly: the result is the `f64` nearest the decimal,
//! which is what `str::parse::<f64>` returns. Every other form (more digits,
//! exponents, `+`, `inf`, ...) is left to the general parser.

use super::parse::is_ws;

/// `10^k` for `k` in `0..=22`: every one is exactly representable in `f64`
/// (`5^22 < 2^53`).
const POW10: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
    1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
];

/// Most significant digits (before and after the dot together, leading
/// zeros not counted) the fast path reads: 19 decimal digits always fit a
/// `u64`.
const MAX_DIGITS: usize = 19;

/// Most digits after the dot: `10^22` is the largest exact power of ten.
const MAX_DECIMALS: usize = 22;

/// Largest mantissa an `f64` holds exactly: `2^53`.
const MAX_EXACT_MANTISSA: u64 = 1 << 53;

/// The value of the fixed-point number at the start of `bytes` and its
/// length in bytes, when the number is in the fast path's form and ends at
/// the end of `bytes` or at BVH whitespace (space, tab, CR, LF, form feed,
/// vertical tab); `None` otherwise (the caller falls back to the general parser, which also
/// reports errors). The value equals `str::parse::<f64>` of the same text
/// bit for bit.
#[inline]
pub fn fixed_point(bytes: &[u8]) -> Option<(f64, usize)> {
    let negative = bytes.first() == Some(&b'-');
    let mut pos = usize::from(negative);
    let mut mantissa: u64 = 0;
    let mut digits = 0usize;
    let mut significant = 0usize;
    let mut decimals = 0usize;
    let mut seen_dot = false;
    while let Some(&b) = bytes.get(pos) {
        if b.is_ascii_digit() {
            // Leading zeros add nothing to the mantissa: only significant
            // digits count against the u64.
            if mantissa != 0 || b != b'0' {
                if significant == MAX_DIGITS {
                    return None;
                }
                significant += 1;
            }
            mantissa = mantissa * 10 + u64::from(b - b'0');
            digits += 1;
            decimals += usize::from(seen_dot);
        } else if b == b'.' && !seen_dot {
            seen_dot = true;
        } else if is_ws(b) {
            break;
        } else {
            return None;
        }
        pos += 1;
    }
    if digits == 0 || mantissa >= MAX_EXACT_MANTISSA || decimals > MAX_DECIMALS {
        return None;
    }
    let magnitude = mantissa as f64 / POW10[decimals];
    Some((if negative { -magnitude } else { magnitude }, pos))
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// The fast path's answer for a whole token, checked against the
    /// standard library whenever it gives one.
    fn agrees(text: &str) -> Option<f64> {
        let (v, n) = fixed_point(text.as_bytes())?;
        assert_eq!(n, text.len(), "{text:?} read whole");
        let std: f64 = text.parse().expect("the standard parser reads it");
        assert_eq!(v.to_bits(), std.to_bits(), "{text:?}: {v:e} vs {std:e}");
        Some(v)
    }

    #[test]
    fn the_common_forms_take_the_fast_path_exactly() {
        for text in [
            "0",
            "-0",
            "0.0",
            "-0.0",
            "-0.000000",
            "1.",
            "-1.",
            ".5",
            "-.5",
            "007.250",
            "86.024900",
            "-86.024900",
            "0.0333333",
            "9007199254740991",
            "0.9007199254740991",
            "0.0000000000000000001",
            "0.0000000000000000000001",
            "000000000000000000000000.5",
        ] {
            assert!(agrees(text).is_some(), "{text:?} takes the fast path");
        }
        assert_eq!(agrees("-0.0").map(f64::to_bits), Some((-0.0f64).to_bits()));
    }

    #[test]
    fn everything_else_falls_back() {
        for text in [
            "",
            "-",
            ".",
            "-.",
            "+1.0",
            "1e5",
            "1.5E-3",
            "inf",
            "NaN",
            "1..2",
            "1.2.3",
            "--1",
            "1-",
            "0x10",
            "1,5",
            // 2^53: exact here, but the bound is what keeps the proof simple.
            "9007199254740992",
            // 20 significant digits: past the u64 mantissa.
            "1.2345678901234567890",
            "12345678901234567890",
            // 23 decimals: past the exact powers of ten.
            "0.00000000000000000000001",
        ] {
            assert_eq!(fixed_point(text.as_bytes()), None, "{text:?} falls back");
        }
    }

    #[test]
    fn the_number_ends_where_the_caller_says() {
        assert_eq!(fixed_point(b"1.25 7"), Some((1.25, 4)));
        assert_eq!(fixed_point(b"-3\n"), Some((-3.0, 2)));
        assert_eq!(fixed_point(b"1.25x"), None);
    }

    /// Decimal strings of every length the fast path reads and a few past
    /// it: a sign or none, leading zeros, digits on either side of an
    /// optional dot.
    fn decimal() -> impl Strategy<Value = String> {
        (
            any::<bool>(),
            "[0-9]{0,21}",
            prop::option::of("[0-9]{0,21}"),
        )
            .prop_map(|(negative, int, frac)| {
                let mut s = String::new();
                if negative {
                    s.push('-');
                }
                s.push_str(&int);
                if let Some(f) = frac {
                    s.push('.');
                    s.push_str(&f);
                }
                s
            })
    }

    /// Long significands (17 to 19 significant digits) where rounding is
    /// hardest, with the dot anywhere.
    fn long_significand() -> impl Strategy<Value = String> {
        ("[1-9][0-9]{16,18}", 0usize..=19, "0{0,3}").prop_map(|(digits, dot, zeros)| {
            let dot = dot.min(digits.len());
            format!("{zeros}{}.{}", &digits[..dot], &digits[dot..])
        })
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(4000))]

        #[test]
        fn any_decimal_is_read_as_the_standard_library_reads_it(text in decimal()) {
            let digits = text.bytes().filter(u8::is_ascii_digit).count();
            let fast = fixed_point(text.as_bytes());
            if let Some((v, n)) = fast {
                prop_assert_eq!(n, text.len());
                let std: f64 = text.parse().expect("a decimal with digits parses");
                prop_assert_eq!(v.to_bits(), std.to_bits(), "{}", text);
                // The parser's general path accepts the same text alike, so
                // taking the fast path changes no answer.
                let general = fast_float2::parse_partial::<f64, _>(text.as_bytes());
                prop_assert_eq!(general.map(|(g, m)| (g.to_bits(), m)).ok(), Some((v.to_bits(), n)));
            }
            // Short numbers with digits must not fall back needlessly.
            if (1..=15).contains(&digits) {
                prop_assert!(fast.is_some(), "{} fell back", text);
            }
        }

        #[test]
        fn long_significands_are_exact_or_fall_back(text in long_significand()) {
            if let Some((v, _)) = fixed_point(text.as_bytes()) {
                let std: f64 = text.parse().expect("parses");
                prop_assert_eq!(v.to_bits(), std.to_bits(), "{}", text);
            }
        }
    }
}
