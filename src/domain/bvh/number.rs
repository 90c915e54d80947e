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
    let start = usize::from(negative);
    let (mantissa, mut pos) = digits_from(bytes, start, 0);
    let int_digits = pos - start;
    let mut decimals = 0;
    let mut mantissa = mantissa;
    if bytes.get(pos) == Some(&b'.') {
        let (m, end) = digits_from(bytes, pos + 1, mantissa);
        decimals = end - (pos + 1);
        mantissa = m;
        pos = end;
    }
    if bytes.get(pos).is_some_and(|&b| !is_ws(b)) {
        return None;
    }
    let digits = int_digits + decimals;
    // Up to 19 digits cannot overflow; past that the wrapped mantissa is
    // right only if leading zeros make up the excess (rare: check then).
    if digits == 0
        || (digits > MAX_DIGITS && significant_digits(&bytes[start..pos]) > MAX_DIGITS)
        || mantissa >= MAX_EXACT_MANTISSA
        || decimals > MAX_DECIMALS
    {
        return None;
    }
    let magnitude = mantissa as f64 / POW10[decimals];
    Some((if negative { -magnitude } else { magnitude }, pos))
}

/// `10^n` for `n` in `0..=8`, as integers.
const POW10_U64: [u64; 9] = [
    1,
    10,
    100,
    1_000,
    10_000,
    100_000,
    1_000_000,
    10_000_000,
    100_000_000,
];

/// Reads ASCII digits from `pos` into `mantissa` (wrapping on overflow,
/// which the caller rules out); returns the mantissa and where the digits
/// end. Eight bytes at a time while eight remain (a capture's numbers
/// have runs of 1 to 8 digits), then byte by byte.
#[inline(always)]
fn digits_from(bytes: &[u8], mut pos: usize, mut mantissa: u64) -> (u64, usize) {
    while let Some(chunk) = bytes.get(pos..pos + 8) {
        let mut word = [0u8; 8];
        word.copy_from_slice(chunk);
        let (value, n) = leading_digits(u64::from_le_bytes(word));
        mantissa = mantissa.wrapping_mul(POW10_U64[n]).wrapping_add(value);
        pos += n;
        if n < 8 {
            return (mantissa, pos);
        }
    }
    while let Some(&b) = bytes.get(pos) {
        let digit = b.wrapping_sub(b'0');
        if digit > 9 {
            break;
        }
        mantissa = mantissa.wrapping_mul(10).wrapping_add(u64::from(digit));
        pos += 1;
    }
    (mantissa, pos)
}

/// The value and count of the ASCII digits that start the eight bytes of
/// `word` (first byte lowest), in a few word operations.
#[inline(always)]
fn leading_digits(word: u64) -> (u64, usize) {
    const ONES: u64 = 0x0101_0101_0101_0101;
    const HIGH_BITS: u64 = 0x8080_8080_8080_8080;
    // Per byte: b - '0' is 0..=9 for a digit. Below '0' it borrows (high
    // bit set); above '9', adding 0x76 sets the high bit. Borrows and
    // carries only reach bytes after the first non-digit, which are
    // ignored.
    let less = word.wrapping_sub(ONES * u64::from(b'0'));
    let not_digit = (less | less.wrapping_add(ONES * 0x76)) & HIGH_BITS;
    let n = (not_digit.trailing_zeros() / 8) as usize;
    if n == 0 {
        return (0, 0);
    }
    // The n digit values moved to the top bytes; the zero bytes below act
    // as leading zeros of an eight-digit number.
    let mut v = less << (8 * (8 - n));
    // Pairs: byte 2i becomes 10 * d(2i) + d(2i+1).
    v = v.wrapping_mul(10).wrapping_add(v >> 8);
    // Pairs 0 and 2 times 10^6 and 10^2, pairs 1 and 3 times 10^4 and 1,
    // summed in the upper half.
    const PAIRS: u64 = 0x0000_00FF_0000_00FF;
    const SCALE_EVEN: u64 = 100 + (1_000_000 << 32);
    const SCALE_ODD: u64 = 1 + (10_000 << 32);
    let value = (v & PAIRS)
        .wrapping_mul(SCALE_EVEN)
        .wrapping_add(((v >> 16) & PAIRS).wrapping_mul(SCALE_ODD))
        >> 32;
    (value, n)
}

/// Digits of a number without its leading zeros (and without the dot).
#[cold]
fn significant_digits(number: &[u8]) -> usize {
    number
        .iter()
        .filter(|b| b.is_ascii_digit())
        .skip_while(|&&b| b == b'0')
        .count()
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
    fn eight_bytes_at_a_time_read_every_run_length() {
        for text in [
            "x",
            "7 ",
            "12.",
            "0123456-",
            "98765432",
            "00000009",
            "9999999 ",
            "3\n456789",
        ] {
            let mut word = [b' '; 8];
            word[..text.len()].copy_from_slice(text.as_bytes());
            let n = text.bytes().take_while(u8::is_ascii_digit).count();
            let value = text[..n].parse::<u64>().unwrap_or(0);
            assert_eq!(
                leading_digits(u64::from_le_bytes(word)),
                (value, n),
                "{text:?}"
            );
        }
        // Bytes far from the digits, below and above.
        for b in [0u8, b'/', b':', 0x7f, 0x80, 0xff] {
            let word = u64::from_le_bytes([b'4', b'2', b, b'1', b'1', b'1', b'1', b'1']);
            assert_eq!(leading_digits(word), (42, 2), "{b:#x}");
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
            // Followed by more text, as in a file: the same answer.
            let in_file = format!("{text} 12345678.25\n");
            prop_assert_eq!(fixed_point(in_file.as_bytes()), fast);
            // Short numbers with digits must not fall back needlessly.
            if (1..=15).contains(&digits) {
                prop_assert!(fast.is_some(), "{} fell back", text);
            }
        }

        #[test]
        fn long_significands_are_exact_or_fall_back(text in long_significand()) {
            let fast = fixed_point(text.as_bytes());
            if let Some((v, _)) = fast {
                let std: f64 = text.parse().expect("parses");
                prop_assert_eq!(v.to_bits(), std.to_bits(), "{}", text);
            }
            let in_file = format!("{text}\t-0.5 ");
            prop_assert_eq!(fixed_point(in_file.as_bytes()), fast);
        }
    }
}
