//! The plain path: an ASCII line without blanks and with plain decimals, read straight from
//! its bytes.

use super::*;

/// The position of the first newline in `bytes`.
#[inline]
pub(super) fn memchr_newline(bytes: &[u8]) -> Option<usize> {
    memchr::memchr(b'\n', bytes)
}

/// What [`plain_row`] does with a field.
#[derive(Clone, Copy, PartialEq)]
pub(super) enum Role {
    Skip,
    Time,
    Temp,
    /// The rate column at this index of [`Layout::values`].
    Value(usize),
}

/// A [`Layout`] as [`plain_row`] reads it: what each field is for.
pub(super) struct PlainLayout {
    pub(super) delim: u8,
    pub(super) roles: Vec<Role>,
    pub(super) time_scale: f64,
    pub(super) values: usize,
}

impl PlainLayout {
    /// `None` where every line needs the general path (a decimal comma).
    pub(super) fn new(lay: &Layout) -> Option<PlainLayout> {
        let mut roles = vec![Role::Skip; lay.names.len()];
        for (j, &k) in lay.values.iter().enumerate() {
            roles[k] = Role::Value(j);
        }
        // a column that is both wins as the general path reads it: time, then rates
        if let Some(k) = lay.temp.filter(|&k| roles[k] == Role::Skip) {
            roles[k] = Role::Temp;
        }
        if let Some(k) = lay.time {
            roles[k] = Role::Time;
        }
        let aliased = lay.temp.is_some_and(|k| roles[k] != Role::Temp)
            || lay
                .values
                .iter()
                .enumerate()
                .any(|(j, &k)| roles[k] != Role::Value(j));
        (!lay.decimal_comma && !aliased).then(|| PlainLayout {
            delim: lay.delim.char() as u8,
            roles,
            time_scale: lay.time_scale,
            values: lay.values.len(),
        })
    }
}

/// One plain data line read straight from its bytes: the line `text[start..end]` (without
/// its newline, with or without a CR) is ASCII, starts and ends with a visible character
/// other than `#`, has the header's number of fields, and every field read is a plain
/// decimal (as [`fast_decimal`] reads it). Then the general path would trim nothing and
/// read the same values. The bytes after the line, up to `text.len()`, may be loaded but
/// are not read. Fills `values`; returns (time, temperature), or `None` for the general
/// path.
#[inline]
pub(super) fn plain_row(
    pl: &PlainLayout,
    text: &[u8],
    start: usize,
    end: usize,
    values: &mut Vec<f64>,
) -> Option<(Option<f64>, Option<f64>)> {
    let end = if end > start && text[end - 1] == b'\r' {
        end - 1
    } else {
        end
    };
    if end <= start {
        return None;
    }
    let (first, last) = (text[start], text[end - 1]);
    if !first.is_ascii_graphic() || first == b'#' || !last.is_ascii_graphic() {
        return None;
    }
    values.clear();
    values.resize(pl.values, 0.0);
    let (mut time, mut temp) = (None, None);
    let mut at = start;
    let fields = pl.roles.len();
    for (k, role) in pl.roles.iter().enumerate() {
        let stop = if *role == Role::Skip {
            next_delimiter(text, at, end, pl.delim)?
        } else {
            let (v, stop) = decimal_prefix(text, at)?;
            match *role {
                Role::Time => time = Some(v * pl.time_scale),
                Role::Temp => temp = Some(v),
                Role::Value(j) => values[j] = v,
                Role::Skip => {}
            }
            stop
        };
        if k + 1 == fields {
            return (stop == end).then_some((time, temp));
        }
        if stop >= end || text[stop] != pl.delim {
            return None;
        }
        at = stop + 1;
    }
    None
}

/// The first delimiter at or after `at` and before `end`, else `end`; `None` if a byte
/// before it is not ASCII. Eight bytes at a time where `text` has them.
#[inline]
pub(super) fn next_delimiter(text: &[u8], mut at: usize, end: usize, delim: u8) -> Option<usize> {
    const HIGH: u64 = 0x8080_8080_8080_8080;
    while at < end {
        let Some(word) = text.get(at..at + 8) else {
            break;
        };
        let x = u64::from_le_bytes(word.try_into().ok()?);
        // the bytes of this line only
        let keep = match end - at {
            n if n >= 8 => u64::MAX,
            n => (1u64 << (8 * n)) - 1,
        };
        let hits = byte_hits(x, delim) & keep;
        let high = x & HIGH & keep;
        if hits | high != 0 {
            let (d, h) = (hits.trailing_zeros(), high.trailing_zeros());
            // a byte that is not ASCII before the delimiter (or with no delimiter)
            return (d < h).then_some(at + (d / 8) as usize);
        }
        at += 8;
    }
    while at < end {
        let b = text[at];
        if b == delim {
            return Some(at);
        }
        if !b.is_ascii() {
            return None;
        }
        at += 1;
    }
    Some(end)
}
