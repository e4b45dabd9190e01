//! Decimal numbers from text: the general field parser with its errors, and the fast paths for
//! the plain decimals of a log (from a field's bytes, and from a line's bytes in place).

use super::*;

/// [`parse_field`]'s value for a plain decimal without surrounding blanks, found without
/// building an error: the common case of every field of a log.
#[inline(always)]
pub(super) fn quick_field(s: &str) -> Option<f64> {
    fast_decimal(trim_blanks(s).as_bytes())
}

/// `s` without surrounding blanks, as `str::trim`, quicker where it starts and ends with a
/// visible ASCII character (every field and line of a plain log).
#[inline(always)]
pub(super) fn trim_blanks(s: &str) -> &str {
    let b = s.as_bytes();
    if b.first().is_some_and(u8::is_ascii_graphic) && b.last().is_some_and(u8::is_ascii_graphic) {
        s
    } else {
        s.trim()
    }
}

#[inline(never)]
pub(super) fn parse_field(
    path: &Path,
    line_no: usize,
    col: usize,
    name: &str,
    s: &str,
    allow_nan: bool,
) -> Result<f64, InputError> {
    let t = trim_blanks(s);
    if t.is_empty() {
        return Err(InputError::cell(
            path,
            line_no,
            col + 1,
            Some(name),
            "empty value",
        ));
    }
    match fast_decimal(t.as_bytes()).map_or_else(|| t.parse::<f64>(), Ok) {
        Ok(v) if v.is_nan() => {
            if allow_nan {
                Ok(v)
            } else {
                Err(InputError::cell(
                    path,
                    line_no,
                    col + 1,
                    Some(name),
                    "NaN value (a missing sample: allowing gaps takes it as one)",
                )
                .remedy(Remedy::AllowGaps))
            }
        }
        Ok(v) if v.is_infinite() => Err(InputError::cell(
            path,
            line_no,
            col + 1,
            Some(name),
            format!("infinite value '{t}'"),
        )),
        Ok(v) => Ok(v),
        Err(_) => Err(InputError::cell(
            path,
            line_no,
            col + 1,
            Some(name),
            format!("'{t}' is not a number"),
        )),
    }
}

/// Powers of ten that are exact in f64.
pub(super) const POW10: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
    1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
];

/// A plain decimal (`-12.0345`: sign, digits, at most one point, no exponent, at most 19
/// digits) whose digits fit in 2^53, as the exact quotient of two exact f64
/// (`digits / 10^fraction`), which IEEE division rounds correctly: the same value as
/// `str::parse`, found faster (Clinger's fast path). `None` for anything else. The whole of
/// `s` read by [`decimal_prefix`].
#[inline]
pub(super) fn fast_decimal(s: &[u8]) -> Option<f64> {
    decimal_prefix(s, 0)
        .filter(|&(_, end)| end == s.len())
        .map(|(v, _)| v)
}

/// The number written by eight ASCII digits (the first in the lowest byte), combined in
/// pairs, fours and eights with three multiplications.
#[inline]
pub(super) fn parse_eight_digits(w: u64) -> u64 {
    const MASK: u64 = 0x0000_00FF_0000_00FF;
    const MUL1: u64 = 100 + (1_000_000 << 32);
    const MUL2: u64 = 1 + (10_000 << 32);
    let v = w.wrapping_sub(0x3030_3030_3030_3030);
    let v = v.wrapping_mul(10).wrapping_add(v >> 8);
    (v & MASK)
        .wrapping_mul(MUL1)
        .wrapping_add(((v >> 16) & MASK).wrapping_mul(MUL2))
        >> 32
}

/// The plain decimal that starts at `text[at]`: an optional sign, digits, at most one
/// point, at most 19 digits in all (no u64 overflow), read up to the first other byte,
/// whose position comes with the value: `digits / 10^fraction` as [`fast_decimal`]
/// describes, `None` without a digit or beyond 2^53. Digits are read eight at a time where
/// `text` has eight bytes left.
#[inline]
pub(super) fn decimal_prefix(text: &[u8], mut at: usize) -> Option<(f64, usize)> {
    let neg = match text.get(at)? {
        b'-' => {
            at += 1;
            true
        }
        b'+' => {
            at += 1;
            false
        }
        _ => false,
    };
    let mut mantissa = 0u64;
    let mut digits = 0usize;
    at = digit_run(text, at, &mut mantissa, &mut digits)?;
    let mut fraction = 0;
    if text.get(at) == Some(&b'.') {
        let before = digits;
        at = digit_run(text, at + 1, &mut mantissa, &mut digits)?;
        fraction = digits - before;
    }
    if digits == 0 || mantissa > (1u64 << 53) {
        return None;
    }
    let v = mantissa as f64 / POW10[fraction];
    Some((if neg { -v } else { v }, at))
}

/// Adds the run of ASCII digits at `text[at..]` to `mantissa` (and their count to
/// `digits`, `None` beyond 19 in all); returns where the run stops.
#[inline(always)]
pub(super) fn digit_run(
    text: &[u8],
    mut at: usize,
    mantissa: &mut u64,
    digits: &mut usize,
) -> Option<usize> {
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
    while let Some(word) = text.get(at..at + 8) {
        let w = u64::from_le_bytes(word.try_into().ok()?);
        // the high bit of every byte that is not a digit (a borrow or carry only moves
        // upwards, past the first such byte)
        let not_digit = (w.wrapping_add(0x4646_4646_4646_4646)
            | w.wrapping_sub(0x3030_3030_3030_3030))
            & 0x8080_8080_8080_8080;
        let k = (not_digit.trailing_zeros() / 8) as usize;
        if *digits + k > 19 {
            return None;
        }
        if k == 8 {
            *mantissa = *mantissa * 100_000_000 + parse_eight_digits(w);
            *digits += 8;
            at += 8;
            continue;
        }
        if k > 0 {
            // the k digits as the last of eight, after leading zeros
            let padded = (w << (8 * (8 - k))) | (0x3030_3030_3030_3030 >> (8 * k));
            *mantissa = *mantissa * POW10_U64[k] + parse_eight_digits(padded);
            *digits += k;
        }
        return Some(at + k);
    }
    while let Some(&b) = text.get(at) {
        if !b.is_ascii_digit() {
            break;
        }
        if *digits == 19 {
            return None;
        }
        *mantissa = *mantissa * 10 + (b - b'0') as u64;
        *digits += 1;
        at += 1;
    }
    Some(at)
}
