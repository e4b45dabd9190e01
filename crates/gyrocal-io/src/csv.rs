//! Session CSV: `time_s`, rate columns in deg/s, `temp_c` in °C, any order, extra columns
//! ignored.
//!
//! The file is read in one streaming pass of [`BATCH_BYTES`] at a time, each batch cut at
//! a line end and parsed in pieces on every core while the batch before is gathered; only
//! the columns asked for are kept, as f64 columns. A plain line (ASCII, no blanks, plain
//! decimals) is read straight from its bytes; any other line by the general path, which
//! gives every error. The time column is not kept: its order is checked as it is read, its
//! spacings are counted by value (the median spacing is exact from the counts), and the
//! spacings that may be gaps are noted with their lines.

use crate::{
    check_rate, Dataset, Delimiter, InputError, RateUnit, ReadOptions, Series, TimeUnit,
    DEFAULT_RATE_COLUMNS, GAP_FACTOR,
};
use std::collections::HashMap;
use std::io::{Read, Seek, SeekFrom};
use std::path::Path;
use std::sync::Arc;

/// Bytes read and parsed at a time.
const BATCH_BYTES: usize = 4 << 20;

/// Distinct time spacings counted before the median falls back to keeping every spacing.
const MAX_DISTINCT_SPACINGS: usize = 1 << 20;

/// [`parse_field`]'s value for a plain decimal without surrounding blanks, found without
/// building an error: the common case of every field of a log.
#[inline(always)]
fn quick_field(s: &str) -> Option<f64> {
    fast_decimal(trim_blanks(s).as_bytes())
}

/// `s` without surrounding blanks, as `str::trim`, quicker where it starts and ends with a
/// visible ASCII character (every field and line of a plain log).
#[inline(always)]
fn trim_blanks(s: &str) -> &str {
    let b = s.as_bytes();
    if b.first().is_some_and(u8::is_ascii_graphic) && b.last().is_some_and(u8::is_ascii_graphic) {
        s
    } else {
        s.trim()
    }
}

#[inline(never)]
fn parse_field(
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
                    "NaN value (a missing sample: `gyrocal allan` and `gyrocal noise` take it as one with --allow-gaps)",
                ))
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
const POW10: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
    1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
];

/// A plain decimal (`-12.0345`: sign, digits, at most one point, no exponent, at most 19
/// digits) whose digits fit in 2^53, as the exact quotient of two exact f64
/// (`digits / 10^fraction`), which IEEE division rounds correctly: the same value as
/// `str::parse`, found faster (Clinger's fast path). `None` for anything else. The whole of
/// `s` read by [`decimal_prefix`].
#[inline]
fn fast_decimal(s: &[u8]) -> Option<f64> {
    decimal_prefix(s, 0)
        .filter(|&(_, end)| end == s.len())
        .map(|(v, _)| v)
}

/// The number written by eight ASCII digits (the first in the lowest byte), combined in
/// pairs, fours and eights with three multiplications.
#[inline]
fn parse_eight_digits(w: u64) -> u64 {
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

/// What a data line is read for: the header's names and the fields kept.
#[derive(Clone)]
struct Layout {
    names: Vec<String>,
    header_line: usize,
    delim: Delimiter,
    decimal_comma: bool,
    time: Option<usize>,
    time_name: String,
    time_scale: f64,
    /// The rate columns asked for: their names and field indices.
    wanted: Vec<String>,
    values: Vec<usize>,
    temp: Option<usize>,
    temp_name: String,
    rate_unit: Option<RateUnit>,
    allow_nan: bool,
}

impl Layout {
    /// The layout from the header line `line` (trimmed, line `line_no`), its delimiter
    /// given or detected from it.
    fn from_header_line(
        path: &Path,
        opts: &ReadOptions,
        line: &str,
        line_no: usize,
    ) -> Result<Layout, InputError> {
        let delim = opts.delimiter.unwrap_or_else(|| Delimiter::detect(line));
        let fields: Vec<&str> = line.split(delim.char()).collect();
        Layout::from_header(path, opts, &fields, line_no, delim)
    }

    /// The layout from the header row `fields` (line `line_no`), or the error that the
    /// header lacks a column asked for.
    fn from_header(
        path: &Path,
        opts: &ReadOptions,
        fields: &[&str],
        line_no: usize,
        delim: Delimiter,
    ) -> Result<Layout, InputError> {
        let names: Vec<String> = fields
            .iter()
            .map(|f| f.trim().trim_matches('"').to_string())
            .collect();
        let index = |name: &str| names.iter().position(|n| n == name);
        let mut wanted: Vec<String> = if opts.columns.is_empty() {
            DEFAULT_RATE_COLUMNS.iter().map(|s| s.to_string()).collect()
        } else {
            opts.columns.clone()
        };
        // rates in other units by their suffix: gx_rad_s, gx_mrad_s
        if opts.columns.is_empty() && index(&wanted[0]).is_none() {
            for suffix in ["_rad_s", "_mrad_s", "_deg_s"] {
                let alt: Vec<String> = ["gx", "gy", "gz"]
                    .iter()
                    .map(|a| format!("{a}{suffix}"))
                    .collect();
                if alt.iter().all(|c| index(c).is_some()) {
                    wanted = alt;
                    break;
                }
            }
        }
        let rate_unit = opts.rate_unit.or_else(|| RateUnit::from_suffix(&wanted[0]));
        // a time column in other units by its suffix: time_ms, time_us, time_ns
        let mut time_name: String = opts.time_column.clone().unwrap_or("time_s".into());
        if opts.time_column.is_none() && index(&time_name).is_none() {
            if let Some(t) = ["time_ms", "time_us", "time_ns"]
                .iter()
                .find(|t| index(t).is_some())
            {
                time_name = t.to_string();
            }
        }
        let time_unit = opts
            .time_unit
            .unwrap_or_else(|| TimeUnit::from_suffix(&time_name).unwrap_or(TimeUnit::S));
        let time = index(&time_name);
        let mut missing: Vec<String> = Vec::new();
        if time.is_none() && opts.rate_hz.is_none() {
            missing.push(time_name.clone());
        }
        let mut values = Vec::new();
        for w in &wanted {
            match index(w) {
                Some(k) => values.push(k),
                None => missing.push(w.clone()),
            }
        }
        if !missing.is_empty() {
            let hint = if names.len() == 1 {
                format!(
                    " (the header is one field when split at '{}': give --delimiter)",
                    delim.char().escape_default()
                )
            } else if time.is_none() {
                " (a file without timestamps is read as equally spaced samples when the sample rate is given; other names: --time-column and --gyro-columns, or time_column and columns in a campaign manifest)".to_string()
            } else {
                " (other names: --gyro-columns and --time-column, or columns and time_column in a campaign manifest)".to_string()
            };
            return Err(InputError::line(
                path,
                line_no,
                format!(
                    "header lacks column(s) {}; it has: {}{hint}",
                    missing.join(", "),
                    names.join(", ")
                ),
            ));
        }
        let temp_name = opts.temp_column.clone().unwrap_or("temp_c".into());
        if opts.temp_column.is_some() && index(&temp_name).is_none() {
            return Err(InputError::line(
                path,
                line_no,
                format!(
                    "header lacks the temperature column {temp_name}; it has: {}",
                    names.join(", ")
                ),
            ));
        }
        let temp = index(&temp_name);
        Ok(Layout {
            header_line: line_no,
            delim,
            decimal_comma: opts.decimal_comma.unwrap_or(false),
            time,
            time_name,
            time_scale: time_unit.seconds(),
            wanted,
            values,
            temp,
            temp_name,
            rate_unit,
            allow_nan: opts.allow_gaps,
            names,
        })
    }

    /// The error for a data row of `n` fields where the header has another number.
    fn field_count_error(&self, path: &Path, line_no: usize, n: usize) -> InputError {
        InputError::line(
            path,
            line_no,
            format!(
                "has {n} fields but the header (line {}) has {}",
                self.header_line,
                self.names.len()
            ),
        )
    }

    /// Field `k` of a row as numbers read it: with a decimal comma made a point when the
    /// file has them.
    fn number_text<'f>(&self, fields: &[&'f str], k: usize) -> std::borrow::Cow<'f, str> {
        if self.decimal_comma {
            std::borrow::Cow::Owned(fields[k].replace(',', "."))
        } else {
            std::borrow::Cow::Borrowed(fields[k])
        }
    }

    /// Whether the first data row's `fields` show a decimal comma: in a file not split at
    /// commas, a time or rate field like `0,25`.
    fn shows_decimal_comma(&self, fields: &[&str]) -> bool {
        self.delim != Delimiter::Comma
            && self.values.iter().chain(self.time.iter()).any(|&k| {
                fields.get(k).is_some_and(|f| {
                    let f = f.trim();
                    f.contains(',')
                        && !f.contains('.')
                        && f.replace(',', ".").parse::<f64>().is_ok()
                })
            })
    }
}

/// A spacing of the time column that may be a gap: the row after it (its index in the
/// file's rows and its line), the time before it and the line of that row.
#[derive(Clone, Copy, Debug)]
struct Spacing {
    row: usize,
    line: usize,
    dt: f64,
    prev_time: f64,
    prev_line: usize,
}

/// A row whose time does not increase: its line and time, the time and line before it.
#[derive(Clone, Copy, Debug)]
struct Disorder {
    line: usize,
    time: f64,
    prev_time: f64,
    prev_line: usize,
}

impl Disorder {
    /// The row (time, line) `now` out of order after `prev`, if it is.
    fn between(prev: (f64, usize), now: (f64, usize)) -> Option<Disorder> {
        (now.0 <= prev.0).then_some(Disorder {
            line: now.1,
            time: now.0,
            prev_time: prev.0,
            prev_line: prev.1,
        })
    }
}

/// What one piece of a batch gives: its columns, the time at its ends, the counts of its
/// spacings, the spacings that may be gaps, and its first error.
#[derive(Default)]
struct Piece {
    values: Vec<Vec<f64>>,
    temp: Vec<f64>,
    rows: usize,
    /// (time, line) of the first and last rows.
    first: Option<(f64, usize)>,
    last: Option<(f64, usize)>,
    spacings: HashMap<u64, u32, FastHash>,
    /// Spacings over [`GAP_FACTOR`] times `reference_dt`, in order
    /// (`row` counted within the piece).
    wide: Vec<Spacing>,
    /// The spacing `wide` is measured from: the 1st percentile, or the smallest where no
    /// spacing exceeds it by [`GAP_FACTOR`].
    reference_dt: f64,
    order: Option<Disorder>,
    field_error: Option<InputError>,
    /// Lines skipped as a partial last line.
    skipped: Vec<usize>,
    /// Lines read (newlines).
    lines: usize,
    /// Scratch: the rows' times and lines, their spacings, and a copy to select from.
    times: Vec<f64>,
    lines_of: Vec<usize>,
    dts: Vec<f64>,
    select: Vec<f64>,
}

impl Piece {
    /// An empty piece of `n_values` columns that reuses the buffers of `old` (a piece
    /// already gathered), so that a long file does not fault in fresh pages for every
    /// piece.
    fn reuse(old: Piece, n_values: usize) -> Piece {
        let Piece {
            mut values,
            mut temp,
            mut spacings,
            mut wide,
            mut skipped,
            mut times,
            mut lines_of,
            mut dts,
            mut select,
            ..
        } = old;
        values.resize_with(n_values, Vec::new);
        for v in values
            .iter_mut()
            .chain([&mut temp, &mut times, &mut dts, &mut select])
        {
            v.clear();
        }
        spacings.clear();
        wide.clear();
        skipped.clear();
        lines_of.clear();
        Piece {
            values,
            temp,
            spacings,
            wide,
            skipped,
            times,
            lines_of,
            dts,
            select,
            ..Piece::default()
        }
    }

    /// Appends one data row, line `line_no`: its (time, temperature) and rates.
    #[inline]
    fn push_row(
        &mut self,
        line_no: usize,
        (time, temp): (Option<f64>, Option<f64>),
        values: &[f64],
    ) {
        if let Some(t) = time {
            self.times.push(t);
            self.lines_of.push(line_no);
        }
        if let Some(t) = temp {
            self.temp.push(t);
        }
        for (col, &v) in self.values.iter_mut().zip(values) {
            col.push(v);
        }
        self.rows += 1;
    }

    /// Counts the piece's lines from `base` (they were counted from 0).
    fn rebase(&mut self, base: usize) {
        for l in [&mut self.first, &mut self.last].into_iter().flatten() {
            l.1 += base;
        }
        for s in &mut self.wide {
            s.line += base;
            s.prev_line += base;
        }
        if let Some(o) = &mut self.order {
            o.line += base;
            o.prev_line += base;
        }
        if let Some(l) = self.field_error.as_mut().and_then(|e| e.at.line.as_mut()) {
            *l += base;
        }
        for l in &mut self.skipped {
            *l += base;
        }
    }
}

/// A multiply-shift hash for f64 bit patterns (the std SipHash is several times slower,
/// and these keys are not chosen by an attacker who could profit from collisions).
#[derive(Clone, Copy, Default)]
struct FastHash;

impl std::hash::BuildHasher for FastHash {
    type Hasher = FastHasher;
    fn build_hasher(&self) -> FastHasher {
        FastHasher(0)
    }
}

#[derive(Clone, Copy)]
struct FastHasher(u64);

impl std::hash::Hasher for FastHasher {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = (self.0 ^ b as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15);
        }
    }
    fn write_u64(&mut self, v: u64) {
        self.0 = (v ^ (v >> 29)).wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ (v >> 32);
    }
}

/// Parses the complete lines of `text`, the first of them line `first_line`, at file
/// offset `offset`. With `partial_ok` (the file's last line, without a final newline) a
/// line that does not parse is skipped with a warning instead of being an error.
///
/// A plain line (ASCII, no blanks around it or its fields, plain decimals) is read by
/// [`plain_row`]; any other line, and any line that fails there, by the general path,
/// which gives the same values and every error.
fn parse_piece(
    path: &Path,
    lay: &Layout,
    text: &[u8],
    at: (usize, u64),
    partial_ok: bool,
    out: Piece,
) -> Piece {
    parse_piece_with(path, lay, text, at, partial_ok, true, out)
}

/// [`parse_piece`], with the plain-line path or (`plain` false, for the tests) without.
/// `at` is the first line's number and file offset; `out` an empty piece to fill.
fn parse_piece_with(
    path: &Path,
    lay: &Layout,
    text: &[u8],
    (first_line, offset): (usize, u64),
    partial_ok: bool,
    plain: bool,
    mut out: Piece,
) -> Piece {
    let plain = plain.then(|| PlainLayout::new(lay)).flatten();
    let mut split: Vec<&str> = Vec::with_capacity(lay.names.len());
    let mut row_values: Vec<f64> = Vec::with_capacity(lay.values.len());
    let mut pos = 0;
    let mut k = 0;
    while pos < text.len() {
        let end = memchr_newline(&text[pos..]).map_or(text.len(), |e| pos + e);
        let (line_start, raw) = (pos, &text[pos..end]);
        let line_no = first_line + k;
        let line_offset = offset + pos as u64;
        pos = end + 1;
        k += 1;
        out.lines = k;
        if let Some(pl) = &plain {
            if let Some(row) = plain_row(pl, text, line_start, end, &mut row_values) {
                out.push_row(line_no, row, &row_values);
                continue;
            }
        }
        let raw = match std::str::from_utf8(raw) {
            Ok(r) => r,
            Err(e) => {
                out.field_error = Some(utf8_error(path, line_offset, e));
                break;
            }
        };
        let line = trim_line(raw);
        if line.is_empty() || line.as_bytes()[0] == b'#' {
            continue;
        }
        split_fields(line, lay.delim, &mut split);
        let fields: &[&str] = &split;
        let skip = |out: &mut Piece| out.skipped.push(line_no);
        if fields.len() != lay.names.len() {
            if partial_ok {
                skip(&mut out);
                continue;
            }
            out.field_error = Some(lay.field_count_error(path, line_no, fields.len()));
            break;
        }
        match parse_row(path, lay, fields, line_no, &mut row_values) {
            Ok(row) => out.push_row(line_no, row, &row_values),
            Err(_) if partial_ok => skip(&mut out),
            Err(e) => {
                out.field_error = Some(e);
                break;
            }
        }
    }
    if lay.time.is_some() {
        let (times, lines_of) = (
            std::mem::take(&mut out.times),
            std::mem::take(&mut out.lines_of),
        );
        note_spacings(&times, &lines_of, &mut out);
        (out.times, out.lines_of) = (times, lines_of);
    }
    out
}

/// The position of the first newline in `bytes`.
#[inline]
fn memchr_newline(bytes: &[u8]) -> Option<usize> {
    memchr::memchr(b'\n', bytes)
}

/// What [`plain_row`] does with a field.
#[derive(Clone, Copy, PartialEq)]
enum Role {
    Skip,
    Time,
    Temp,
    /// The rate column at this index of [`Layout::values`].
    Value(usize),
}

/// A [`Layout`] as [`plain_row`] reads it: what each field is for.
struct PlainLayout {
    delim: u8,
    roles: Vec<Role>,
    time_scale: f64,
    values: usize,
}

impl PlainLayout {
    /// `None` where every line needs the general path (a decimal comma).
    fn new(lay: &Layout) -> Option<PlainLayout> {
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
fn plain_row(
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
fn next_delimiter(text: &[u8], mut at: usize, end: usize, delim: u8) -> Option<usize> {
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

/// The plain decimal that starts at `text[at]`: an optional sign, digits, at most one
/// point, at most 19 digits in all (no u64 overflow), read up to the first other byte,
/// whose position comes with the value: `digits / 10^fraction` as [`fast_decimal`]
/// describes, `None` without a digit or beyond 2^53. Digits are read eight at a time where
/// `text` has eight bytes left.
#[inline]
fn decimal_prefix(text: &[u8], mut at: usize) -> Option<(f64, usize)> {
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
fn digit_run(text: &[u8], mut at: usize, mantissa: &mut u64, digits: &mut usize) -> Option<usize> {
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

/// Parses one data row: its time and temperature, and its rates into `values`.
fn parse_row(
    path: &Path,
    lay: &Layout,
    fields: &[&str],
    line_no: usize,
    values: &mut Vec<f64>,
) -> Result<(Option<f64>, Option<f64>), InputError> {
    let field = |k: usize, name: &str, allow_nan: bool| {
        let text = lay.number_text(fields, k);
        match quick_field(&text) {
            Some(v) => Ok(v),
            None => parse_field(path, line_no, k, name, &text, allow_nan),
        }
    };
    let time = match lay.time {
        Some(k) => Some(field(k, &lay.time_name, false)? * lay.time_scale),
        None => None,
    };
    values.clear();
    for &k in &lay.values {
        values.push(field(k, &lay.names[k], lay.allow_nan)?);
    }
    let temp = match lay.temp {
        Some(k) => Some(field(k, &lay.temp_name, true)?),
        None => None,
    };
    Ok((time, temp))
}

/// The order check, spacing counts and wide spacings of one piece's times.
fn note_spacings(times: &[f64], lines: &[usize], out: &mut Piece) {
    out.first = times.first().map(|&t| (t, lines[0]));
    out.last = times.last().map(|&t| (t, lines[times.len() - 1]));
    let mut dts = std::mem::take(&mut out.dts);
    dts.clear();
    dts.extend(times.windows(2).map(|w| w[1] - w[0]));
    // the first time at or before the one before it (`t <= prev`, as a comparison of the
    // times: a difference of two large times may round to zero)
    out.order = times
        .windows(2)
        .position(|w| w[1] <= w[0])
        .and_then(|k| Disorder::between((times[k], lines[k]), (times[k + 1], lines[k + 1])));
    // the counts by value, a run of equal spacings at a time
    let mut run: Option<(u64, u32)> = None;
    for &dt in &dts {
        let bits = dt.to_bits();
        match &mut run {
            Some((b, n)) if *b == bits => *n += 1,
            _ => {
                if let Some((b, n)) = run.replace((bits, 1)) {
                    *out.spacings.entry(b).or_insert(0) += n;
                }
            }
        }
    }
    if let Some((b, n)) = run {
        *out.spacings.entry(b).or_insert(0) += n;
    }
    // where no spacing exceeds the smallest by GAP_FACTOR, none is wide from the smallest,
    // and the 1st percentile need not be selected
    let (lo, hi) = dts
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &d| {
            (lo.min(d), hi.max(d))
        });
    out.reference_dt = if hi <= GAP_FACTOR * lo {
        lo
    } else {
        percentile_1(&dts, &mut out.select)
    };
    let limit = GAP_FACTOR * out.reference_dt;
    for (k, &dt) in dts.iter().enumerate() {
        if dt > limit || limit.is_nan() {
            out.wide.push(Spacing {
                row: k + 1,
                line: lines[k + 1],
                dt,
                prev_time: times[k],
                prev_line: lines[k],
            });
        }
    }
    out.dts = dts;
}

/// The 1st percentile of `dts` (0 when there are none), selected in `scratch`.
fn percentile_1(dts: &[f64], scratch: &mut Vec<f64>) -> f64 {
    if dts.is_empty() {
        return 0.0;
    }
    scratch.clear();
    scratch.extend_from_slice(dts);
    let k = scratch.len() / 100;
    *scratch.select_nth_unstable_by(k, f64::total_cmp).1
}

/// The error for a time that does not increase.
fn order_error(path: &Path, lay: &Layout, d: Disorder) -> InputError {
    let name = &lay.time_name;
    let (t, prev, prev_line) = (d.time, d.prev_time, d.prev_line);
    let what = if t == prev {
        format!("{name} {t} repeats the previous row (line {prev_line})")
    } else {
        format!("{name} goes backwards: {t} after {prev} (line {prev_line})")
    };
    InputError::cell(path, d.line, lay.time.unwrap_or(0) + 1, Some(name), what)
}

/// A line without its CR and surrounding blanks.
#[inline]
fn trim_line(raw: &str) -> &str {
    trim_blanks(raw.strip_suffix('\r').unwrap_or(raw))
}

/// The high bit of each byte of `x` that equals `b` (exact: no carry between bytes).
#[inline(always)]
fn byte_hits(x: u64, b: u8) -> u64 {
    const LOW7: u64 = 0x7F7F_7F7F_7F7F_7F7F;
    let v = x ^ u64::from_ne_bytes([b; 8]);
    !(((v & LOW7) + LOW7) | v | LOW7)
}

/// `line` split at the delimiter (an ASCII byte) into `out`, eight bytes at a time.
#[inline]
fn split_fields<'a>(line: &'a str, delim: Delimiter, out: &mut Vec<&'a str>) {
    out.clear();
    let bytes = line.as_bytes();
    let d = delim.char() as u8;
    let mut start = 0;
    let (words, tail) = bytes.as_chunks::<8>();
    for (w, word) in words.iter().enumerate() {
        let mut hits = byte_hits(u64::from_le_bytes(*word), d);
        while hits != 0 {
            let i = w * 8 + (hits.trailing_zeros() / 8) as usize;
            out.push(&line[start..i]);
            start = i + 1;
            hits &= hits - 1;
        }
    }
    let base = words.len() * 8;
    for (j, &b) in tail.iter().enumerate() {
        if b == d {
            out.push(&line[start..base + j]);
            start = base + j + 1;
        }
    }
    out.push(&line[start..]);
}

/// The file's columns as they are gathered, batch by batch.
struct Gathered {
    values: Vec<Vec<f64>>,
    temp: Vec<f64>,
    rows: usize,
    last: Option<(f64, usize)>,
    spacings: HashMap<u64, u64, FastHash>,
    /// Every spacing, once the counts hold too many distinct values.
    all_spacings: Option<Vec<f64>>,
    wide: Vec<Spacing>,
    /// Pieces whose wide spacings were measured from a spacing over the one given, to be
    /// read again when the rate is known: (file offset, length, first line, first row).
    pieces: Vec<(u64, usize, usize, usize, f64)>,
    order: Option<Disorder>,
    warnings: Vec<String>,
    /// Distinct spacings counted before they are all kept instead.
    max_distinct: usize,
}

impl Gathered {
    fn new(lay: &Layout, max_distinct: usize) -> Gathered {
        Gathered {
            values: vec![Vec::new(); lay.values.len()],
            temp: Vec::new(),
            rows: 0,
            last: None,
            spacings: HashMap::with_hasher(FastHash),
            all_spacings: None,
            wide: Vec::new(),
            pieces: Vec::new(),
            order: None,
            warnings: Vec::new(),
            max_distinct,
        }
    }

    /// Room for `rows` rows in every column (and one more, for a phase made in place).
    fn reserve(&mut self, rows: usize) {
        for c in self
            .values
            .iter_mut()
            .chain(std::iter::once(&mut self.temp))
        {
            if !c.is_empty() {
                c.reserve_exact((rows + 1).saturating_sub(c.len()));
            }
        }
    }

    fn count_spacing(&mut self, bits: u64, n: u64) {
        match &mut self.all_spacings {
            Some(all) => all.extend(std::iter::repeat_n(f64::from_bits(bits), n as usize)),
            None => *self.spacings.entry(bits).or_insert(0) += n,
        }
        if self.all_spacings.is_none() && self.spacings.len() > self.max_distinct {
            let mut all = Vec::new();
            for (&b, &c) in &self.spacings {
                all.extend(std::iter::repeat_n(f64::from_bits(b), c as usize));
            }
            self.spacings.clear();
            self.all_spacings = Some(all);
        }
    }

    /// Appends one piece (in file order), read from `offset` (`len` bytes).
    fn add(&mut self, p: &mut Piece, at: (u64, usize, usize)) -> Result<(), InputError> {
        if let Some(e) = p.field_error.take() {
            return Err(e);
        }
        if let (Some((t, line)), Some((prev, prev_line))) = (p.first, self.last) {
            let dt = t - prev;
            if self.order.is_none() {
                self.order = Disorder::between((prev, prev_line), (t, line));
            }
            self.count_spacing(dt.to_bits(), 1);
            self.wide.push(Spacing {
                row: self.rows,
                line,
                dt,
                prev_time: prev,
                prev_line,
            });
        }
        if self.order.is_none() {
            self.order = p.order;
        }
        for (&b, &c) in &p.spacings {
            self.count_spacing(b, c as u64);
        }
        let first_row = self.rows;
        self.wide.extend(p.wide.iter().map(|s| Spacing {
            row: s.row + first_row,
            ..*s
        }));
        if p.rows > 0 {
            self.pieces
                .push((at.0, at.1, at.2, first_row, p.reference_dt));
        }
        for (col, v) in self.values.iter_mut().zip(&p.values) {
            col.extend_from_slice(v);
        }
        self.temp.extend_from_slice(&p.temp);
        self.rows += p.rows;
        if p.last.is_some() {
            self.last = p.last;
        }
        Ok(())
    }

    /// The median spacing, `dts[len/2]` of the sorted spacings.
    fn median_spacing(&mut self) -> f64 {
        if let Some(all) = &mut self.all_spacings {
            let k = all.len() / 2;
            return *all.select_nth_unstable_by(k, f64::total_cmp).1;
        }
        let mut counts: Vec<(f64, u64)> = self
            .spacings
            .iter()
            .map(|(&b, &c)| (f64::from_bits(b), c))
            .collect();
        counts.sort_by(|a, b| a.0.total_cmp(&b.0));
        let total: u64 = counts.iter().map(|c| c.1).sum();
        let k = total / 2;
        let mut seen = 0;
        for (dt, c) in counts {
            seen += c;
            if seen > k {
                return dt;
            }
        }
        f64::NAN
    }
}

/// The number of CPUs, asked once.
fn threads() -> usize {
    static THREADS: std::sync::OnceLock<usize> = std::sync::OnceLock::new();
    *THREADS.get_or_init(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
}

/// Cuts `text` (whole lines) into up to `n` pieces of whole lines: (byte start, text).
fn cut_lines(text: &[u8], n: usize) -> Vec<(usize, &[u8])> {
    let mut out = Vec::with_capacity(n);
    let mut start = 0;
    for k in 1..n {
        let target = text.len() * k / n;
        if target <= start {
            continue;
        }
        let end = match memchr_newline(&text[target..]) {
            Some(p) => target + p + 1,
            None => text.len(),
        };
        out.push((start, &text[start..end]));
        start = end;
    }
    if start < text.len() || out.is_empty() {
        out.push((start, &text[start..]));
    }
    out
}

/// The streaming reader's state between batches.
struct Reader<'a> {
    path: &'a Path,
    opts: &'a ReadOptions,
    layout: Option<Arc<Layout>>,
    gathered: Option<Gathered>,
    /// The file has a non-blank byte.
    any_text: bool,
    /// The file's length, from which the columns' final length is guessed once a batch
    /// is read (so that they are not grown by doubling).
    file_len: u64,
    tuning: Tuning,
    /// Pieces gathered already, whose buffers the next batch's pieces reuse.
    spare: Vec<Piece>,
    /// The header and the decimal separator are known (the layout is then shared with the
    /// threads, no longer changed).
    ready: bool,
}

/// The reader's sizes: [`BATCH_BYTES`] and [`MAX_DISTINCT_SPACINGS`] (smaller in tests, so
/// that small files cross every boundary).
#[derive(Clone, Copy, Debug)]
struct Tuning {
    batch_bytes: usize,
    max_distinct: usize,
}

/// A batch whose data lines are being parsed, in pieces, on threads of a scope.
struct InFlight<'scope> {
    /// The batch's text, returned for reuse once its pieces are parsed.
    text: Arc<Vec<u8>>,
    /// Lines read before the data lines (the header, comments), already handled.
    head_lines: usize,
    /// The file offset where the data lines start, and their length.
    at: u64,
    len: usize,
    /// (start within the data lines, length) of each piece, with its thread.
    pieces: Vec<(usize, usize)>,
    handles: Vec<std::thread::ScopedJoinHandle<'scope, Piece>>,
}

impl<'a> Reader<'a> {
    /// Whether the header and the decimal separator are known, so that a batch's lines
    /// are all data (or comments).
    fn ready(&self) -> bool {
        self.ready
    }

    /// Starts on a batch of complete lines `text` (its first line is `line`, at file
    /// offset `offset`; `partial_ok` for the file's last line without a newline). Until
    /// [`Reader::ready`], its header and comment lines are read here, line by line, and
    /// `line` must count every line before (no batch in flight). Its data lines are cut
    /// into pieces, one per core, parsed on threads of `s`.
    fn start<'scope>(
        &mut self,
        s: &'scope std::thread::Scope<'scope, '_>,
        text: Vec<u8>,
        (mut line, offset): (usize, u64),
        partial_ok: bool,
    ) -> Result<InFlight<'scope>, InputError>
    where
        'a: 'scope,
    {
        let first_line = line;
        self.any_text |= !text.trim_ascii().is_empty();
        let mut from = 0;
        let mut at = offset;
        // the header, and the first data row's decimal comma, line by line
        while !self.ready() {
            let rest = &text[from..];
            let Some(end) = memchr_newline(rest)
                .map(|e| e + 1)
                .or((!rest.is_empty()).then_some(rest.len()))
            else {
                break;
            };
            let l = trim_line(utf8(self.path, &rest[..end], at)?.trim_end_matches('\n'));
            if l.is_empty() || l.starts_with('#') {
                from += end;
                line += 1;
                at += end as u64;
                continue;
            }
            match &mut self.layout {
                None => {
                    let lay = Layout::from_header_line(self.path, self.opts, l, line)?;
                    self.gathered = Some(Gathered::new(&lay, self.tuning.max_distinct));
                    self.ready = self.opts.decimal_comma.is_some();
                    self.layout = Some(Arc::new(lay));
                    from += end;
                    line += 1;
                    at += end as u64;
                }
                Some(lay) => {
                    // the first data row (read again as data below); no thread holds the
                    // layout yet, so this changes it in place
                    let lay = Arc::make_mut(lay);
                    let fields: Vec<&str> = l.split(lay.delim.char()).collect();
                    lay.decimal_comma = lay.shows_decimal_comma(&fields);
                    self.ready = true;
                }
            }
        }
        let mut flight = InFlight {
            text: Arc::new(Vec::new()),
            head_lines: line - first_line,
            at,
            len: text.len() - from,
            pieces: Vec::new(),
            handles: Vec::new(),
        };
        let Some(lay) = self
            .layout
            .as_ref()
            .filter(|_| self.ready && from < text.len())
        else {
            flight.text = Arc::new(text);
            return Ok(flight);
        };
        flight.pieces = cut_lines(&text[from..], if partial_ok { 1 } else { threads() })
            .iter()
            .map(|&(start, p)| (start, p.len()))
            .collect();
        let text = Arc::new(text);
        let n_values = lay.values.len();
        let path = self.path;
        for &(start, len) in &flight.pieces {
            let (text, lay) = (Arc::clone(&text), Arc::clone(lay));
            let empty = Piece::reuse(self.spare.pop().unwrap_or_default(), n_values);
            let span = from + start..from + start + len;
            let at = at + start as u64;
            flight.handles.push(
                s.spawn(move || parse_piece(path, &lay, &text[span], (0, at), partial_ok, empty)),
            );
        }
        flight.text = text;
        Ok(flight)
    }

    /// Gathers a started batch's pieces in file order (its lines counted from `*line`,
    /// which it advances), and hands its text back through `spare`.
    fn finish_batch(
        &mut self,
        flight: InFlight<'_>,
        line: &mut usize,
        spare: &std::sync::mpsc::Sender<Vec<u8>>,
    ) -> Result<(), InputError> {
        *line += flight.head_lines;
        let path = self.path;
        if let Some(g) = &mut self.gathered {
            let reserve = g.rows == 0;
            for (h, &(start, len)) in flight.handles.into_iter().zip(&flight.pieces) {
                // a panicking piece must not pass for an empty one: its rows would be lost
                let mut piece = h.join().unwrap_or_else(|p| std::panic::resume_unwind(p));
                piece.rebase(*line);
                for l in &piece.skipped {
                    g.warnings.push(format!(
                        "{}:{l}: skipped a partial last line (file cut short?)",
                        path.display()
                    ));
                }
                let lines = piece.lines;
                g.add(&mut piece, (flight.at + start as u64, len, *line))?;
                *line += lines;
                self.spare.push(piece);
            }
            if reserve && g.rows > 0 {
                let read = flight.at + flight.len as u64;
                let rows = (g.rows as f64 * self.file_len as f64 / read as f64 * 1.02) as usize;
                g.reserve(rows + 1024);
            }
        }
        if let Ok(text) = Arc::try_unwrap(flight.text) {
            let _ = spare.send(text);
        }
        Ok(())
    }
}

pub(crate) fn read_session(path: &Path, opts: &ReadOptions) -> Result<Dataset, InputError> {
    let tuning = Tuning {
        batch_bytes: BATCH_BYTES,
        max_distinct: MAX_DISTINCT_SPACINGS,
    };
    read_session_in(path, opts, tuning)
}

/// One batch for [`Reader::batch`]: whole lines (or the file's last line, without a
/// newline, when `tail`), from file offset `offset`.
struct Batch {
    text: Vec<u8>,
    offset: u64,
    tail: bool,
}

/// [`read_session`] in batches of `tuning.batch_bytes`: one thread reads and checks the
/// text while the others parse the batch before.
fn read_session_in(path: &Path, opts: &ReadOptions, tuning: Tuning) -> Result<Dataset, InputError> {
    if path.is_dir() {
        return Err(InputError::file(
            path,
            "is a directory, expected a data file",
        ));
    }
    let file = std::fs::File::open(path).map_err(|e| cannot_read(path, e))?;
    let mut reader = Reader {
        path,
        opts,
        layout: None,
        gathered: None,
        any_text: false,
        file_len: file.metadata().map_or(0, |m| m.len()),
        tuning,
        spare: Vec::new(),
        ready: false,
    };
    std::thread::scope(|s| -> Result<(), InputError> {
        let (batches, received) = std::sync::mpsc::sync_channel(1);
        let (spare, spares) = std::sync::mpsc::channel::<Vec<u8>>();
        s.spawn(move || read_batches(path, file, tuning.batch_bytes, batches, spares));
        let mut line = 1;
        // one batch parses while the one before is gathered
        let mut pending: Option<InFlight> = None;
        for batch in received {
            let b = batch?;
            if !reader.ready() {
                if let Some(p) = pending.take() {
                    reader.finish_batch(p, &mut line, &spare)?;
                }
            }
            let next = reader.start(s, b.text, (line, b.offset), b.tail)?;
            if let Some(p) = pending.replace(next) {
                reader.finish_batch(p, &mut line, &spare)?;
            }
        }
        if let Some(p) = pending.take() {
            reader.finish_batch(p, &mut line, &spare)?;
        }
        Ok(())
    })?;
    finish(path, opts, reader)
}

fn cannot_read(path: &Path, e: std::io::Error) -> InputError {
    InputError::file(path, format!("cannot read: {e}"))
}

/// Reads `file` in batches of whole lines (their text is checked as UTF-8 as it is
/// parsed) into `out`; the buffers
/// come back through `spares`. Stops at the end, at an error (sent), or when the
/// receiver is gone.
fn read_batches(
    path: &Path,
    mut file: std::fs::File,
    batch_bytes: usize,
    out: std::sync::mpsc::SyncSender<Result<Batch, InputError>>,
    spares: std::sync::mpsc::Receiver<Vec<u8>>,
) {
    let mut rest: Vec<u8> = Vec::new();
    let mut offset = 0u64;
    let mut first = true;
    loop {
        let mut buf = spares.try_recv().unwrap_or_default();
        buf.clear();
        buf.extend_from_slice(&rest);
        let want = batch_bytes as u64;
        let eof = match (&mut file).take(want).read_to_end(&mut buf) {
            Ok(n) => (n as u64) < want,
            Err(e) => {
                let _ = out.send(Err(cannot_read(path, e)));
                return;
            }
        };
        if std::mem::take(&mut first) && buf.starts_with("\u{feff}".as_bytes()) {
            buf.drain(..3);
            offset = 3;
        }
        let cut = match buf.iter().rposition(|&b| b == b'\n') {
            Some(p) => p + 1,
            None if eof => 0,
            None => {
                rest = buf;
                continue;
            }
        };
        rest.clear();
        rest.extend_from_slice(&buf[cut..]);
        buf.truncate(cut);
        let send = |text: Vec<u8>, offset: u64, tail: bool| {
            out.send(Ok(Batch { text, offset, tail })).is_err()
        };
        if send(buf, offset, false) {
            return;
        }
        offset += cut as u64;
        if eof {
            if !rest.is_empty() {
                send(std::mem::take(&mut rest), offset, true);
            }
            return;
        }
    }
}

/// The error naming the first byte (counted from the file's start) that is not UTF-8.
fn utf8_error(path: &Path, offset: u64, e: std::str::Utf8Error) -> InputError {
    InputError::file(
        path,
        format!(
            "is not UTF-8 text (byte {}); binary data must be a .npy file",
            offset as usize + e.valid_up_to()
        ),
    )
}

/// `bytes` as text, or the error naming the first byte that is not UTF-8.
fn utf8<'a>(path: &Path, bytes: &'a [u8], offset: u64) -> Result<&'a str, InputError> {
    std::str::from_utf8(bytes).map_err(|e| utf8_error(path, offset, e))
}

/// The error for a file read to its end without a header row (`any_text`: it had
/// comments).
fn no_header(path: &Path, any_text: bool) -> InputError {
    InputError::file(
        path,
        if any_text {
            "contains only comments: expected a header row and data rows"
        } else {
            "is empty: expected a header row (time_s,gx_dps,gy_dps,gz_dps,temp_c) and data rows"
        },
    )
}

/// The error for a header without data rows.
fn no_rows(path: &Path, lay: &Layout) -> InputError {
    InputError::line(path, lay.header_line, "has a header but no data rows")
}

/// The checks that need the whole file (order, rate, gaps) and the dataset.
fn finish(path: &Path, opts: &ReadOptions, reader: Reader) -> Result<Dataset, InputError> {
    let (Some(lay), Some(mut g)) = (reader.layout, reader.gathered) else {
        return Err(no_header(path, reader.any_text));
    };
    // every piece's thread has ended: this is the one holder left
    let lay = Arc::unwrap_or_clone(lay);
    if g.rows == 0 {
        return Err(no_rows(path, &lay));
    }
    if let Some(d) = g.order.take() {
        return Err(order_error(path, &lay, d));
    }
    let (rate_hz, rate_source) = match opts.rate_hz {
        Some(r) => (check_rate(path, r)?, "--rate"),
        None => {
            if g.rows < 2 {
                return Err(InputError::file(
                    path,
                    "has a single data row: cannot infer the sample rate (give --rate)",
                ));
            }
            let median = g.median_spacing();
            (
                check_rate(path, snap_rate(1.0 / median))?,
                "median time_s spacing",
            )
        }
    };
    let mut warnings = std::mem::take(&mut g.warnings);
    let gaps = if lay.time.is_some() {
        gaps(path, &lay, &mut g, rate_hz)?
    } else {
        Vec::new()
    };
    if !(gaps.is_empty() || opts.allow_gaps || opts.allow_time_gaps) {
        let (s, lost) = gaps[0];
        return Err(InputError::cell(
            path,
            s.line,
            lay.time.unwrap_or(0) + 1,
            Some(&lay.time_name),
            format!(
                "gap of {} s after time_s {} (line {}): about {lost} samples missing at {rate_hz} Hz (use --allow-gaps for a gap-tolerant estimate)",
                s.dt, s.prev_time, s.prev_line
            ),
        ));
    }
    let gap_samples: usize = gaps.iter().map(|g| g.1).sum();
    let mut series = std::mem::take(&mut g.values);
    let mut temps = std::mem::take(&mut g.temp);
    if gap_samples > 0 {
        for s in &mut series {
            *s = fill_gaps(s, &gaps);
        }
        if lay.temp.is_some() {
            temps = fill_gaps(&temps, &gaps);
        }
    }
    let missing = series.first().map_or(0, |s| crate::count_missing(s));
    if gap_samples > 0 {
        warnings.push(format!(
            "{}: {gap_samples} samples missing in time gaps, filled as missing",
            path.display()
        ));
    }
    let time_name = &lay.time_name;
    if opts.rate_hz.is_none() && !(1.0..=100_000.0).contains(&rate_hz) {
        warnings.push(format!(
            "{}: {time_name} spacing gives {rate_hz} Hz, outside 1 Hz .. 100 kHz: if {time_name} is not in seconds, give --time-unit ms, us or ns (or --rate)",
            path.display()
        ));
    }
    if lay.decimal_comma && opts.decimal_comma.is_none() {
        warnings.push(format!(
            "{}: read with '{}' between fields and a decimal comma (detected; --delimiter and --decimal-comma set them)",
            path.display(),
            lay.delim.char().escape_default()
        ));
    }
    Ok(Dataset {
        rate_hz,
        rate_source,
        series: lay
            .wanted
            .into_iter()
            .zip(series)
            .map(|(column, values)| Series {
                column,
                values: crate::to_dps(values, lay.rate_unit),
            })
            .collect(),
        temp_c: lay.temp.map(|_| temps),
        missing,
        rate_unit: lay.rate_unit,
        warnings,
    })
}

/// The time gaps at `rate_hz`: spacings over [`GAP_FACTOR`] sample intervals, with the
/// samples each lost, in file order. Pieces whose wide spacings were measured from a
/// spacing over the sample interval are read again for theirs.
fn gaps(
    path: &Path,
    lay: &Layout,
    g: &mut Gathered,
    rate_hz: f64,
) -> Result<Vec<(Spacing, usize)>, InputError> {
    let tau0 = 1.0 / rate_hz;
    let mut file: Option<std::fs::File> = None;
    let limit = GAP_FACTOR * tau0;
    let mut wide = std::mem::take(&mut g.wide);
    for &(offset, len, first_line, first_row, reference) in &g.pieces {
        if reference <= tau0 {
            continue;
        }
        let mut bytes = vec![0; len];
        let f = match &mut file {
            Some(f) => f,
            None => file.insert(std::fs::File::open(path).map_err(|e| cannot_read(path, e))?),
        };
        f.seek(SeekFrom::Start(offset))
            .and_then(|_| f.read_exact(&mut bytes))
            .map_err(|e| cannot_read(path, e))?;
        let text = utf8(path, &bytes, offset)?;
        let (mut again, rows) = parse_piece_times(path, lay, text, first_line);
        wide.retain(|s| s.row <= first_row || s.row >= first_row + rows);
        for s in &mut again {
            s.row += first_row;
        }
        wide.extend(again);
    }
    wide.sort_by_key(|s| s.row);
    Ok(wide
        .into_iter()
        .filter(|s| s.dt > limit)
        .map(|s| (s, ((s.dt / tau0).round() as usize).saturating_sub(1)))
        .collect())
}

/// Every spacing within one piece (rows counted within it) and its rows, for [`gaps`].
fn parse_piece_times(
    path: &Path,
    lay: &Layout,
    text: &str,
    first_line: usize,
) -> (Vec<Spacing>, usize) {
    let mut fields: Vec<&str> = Vec::new();
    let mut prev: Option<(f64, usize)> = None;
    let mut out = Vec::new();
    let mut row = 0;
    for (k, raw) in text.split_terminator('\n').enumerate() {
        let line_no = first_line + k;
        let line = trim_line(raw);
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        split_fields(line, lay.delim, &mut fields);
        let Some(k) = lay.time else { break };
        let f = lay.number_text(&fields, k);
        let Ok(t) = parse_field(path, line_no, k, &lay.time_name, &f, false) else {
            break;
        };
        let t = t * lay.time_scale;
        if let Some((pt, pl)) = prev {
            out.push(Spacing {
                row,
                line: line_no,
                dt: t - pt,
                prev_time: pt,
                prev_line: pl,
            });
        }
        prev = Some((t, line_no));
        row += 1;
    }
    (out, row)
}

/// `v` with `lost` NaN inserted before each gap's row.
fn fill_gaps(v: &[f64], gaps: &[(Spacing, usize)]) -> Vec<f64> {
    let lost: usize = gaps.iter().map(|g| g.1).sum();
    let mut out = Vec::with_capacity(v.len() + lost);
    let mut from = 0;
    for (s, n) in gaps {
        out.extend_from_slice(&v[from..s.row]);
        out.extend(std::iter::repeat_n(f64::NAN, *n));
        from = s.row;
    }
    out.extend_from_slice(&v[from..]);
    out
}
/// The inverse of a spacing read from decimal text carries float noise (10 Hz comes out as
/// 10.000000000000568); keep 9 significant digits, far beyond any lab clock's accuracy.
fn snap_rate(rate_hz: f64) -> f64 {
    if !(rate_hz.is_finite() && rate_hz > 0.0) {
        return rate_hz;
    }
    let e = rate_hz.log10().floor() as i32;
    let scale = 10f64.powi(8 - e);
    (rate_hz * scale).round() / scale
}

/// What [`rewrite_session`] read: the rate columns replaced, their unit (converted to
/// deg/s before the rewrite), the data rows and anything the user should know.
#[derive(Clone, Debug, PartialEq)]
pub struct Rewritten {
    /// The rate columns, in the order given to the rewrite.
    pub columns: Vec<String>,
    /// The unit the rates were read in; `None` when unknown (values as in the file).
    pub rate_unit: Option<RateUnit>,
    /// Data rows rewritten.
    pub rows: usize,
    /// Things the user should know that did not stop the rewrite (a partial last line).
    pub warnings: Vec<String>,
}

/// Why [`rewrite_session`] stopped: the input (where in it), or the output.
#[derive(Debug)]
pub enum RewriteError {
    /// The input file, as [`crate::read`] reports it, or a row the rewrite refused.
    Input(InputError),
    /// Writing the output failed.
    Write(std::io::Error),
}

impl std::fmt::Display for RewriteError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            RewriteError::Input(e) => e.fmt(f),
            RewriteError::Write(e) => write!(f, "cannot write: {e}"),
        }
    }
}

impl std::error::Error for RewriteError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            RewriteError::Input(e) => Some(e),
            RewriteError::Write(e) => Some(e),
        }
    }
}

impl From<InputError> for RewriteError {
    fn from(e: InputError) -> Self {
        RewriteError::Input(e)
    }
}

/// What [`rewrite_session`] does to a row: its rates (deg/s), its temperature (°C, when the
/// file has the column) and its line in; out the new rates followed by the values of the
/// extra columns, or why the row is refused.
pub type RateMap<'a> = dyn FnMut(&[f64], Option<f64>, usize) -> Result<Vec<f64>, String> + 'a;

/// Copies the session CSV `path` to `out` line by line, in one streaming pass (memory
/// does not grow with the log): comments and blank lines verbatim (CR of CRLF removed),
/// the header and every other column as read (fields trimmed), each data row's rate
/// columns replaced by `rates(rate_dps, temp_c, line)`, the rates in deg/s (a decimal
/// comma stays one). Rows are checked as [`crate::read`] checks them (numbers, time order);
/// time gaps are rows the capture lost and are no error. `rates` refuses a row with a
/// message, which comes back as that line's error. `extra_columns` are appended to the
/// header and each row takes their values from the end of what `rates` returns. A partial
/// last line (no final newline) that does not parse is left out with a warning.
pub fn rewrite_session(
    path: &Path,
    opts: &ReadOptions,
    extra_columns: &[String],
    out: &mut dyn std::io::Write,
    rates: &mut RateMap<'_>,
) -> Result<Rewritten, RewriteError> {
    if path.is_dir() {
        return Err(InputError::file(path, "is a directory, expected a data file").into());
    }
    let file = std::fs::File::open(path).map_err(|e| cannot_read(path, e))?;
    std::thread::scope(|s| {
        let (batches, received) = std::sync::mpsc::sync_channel(1);
        let (spare, spares) = std::sync::mpsc::channel::<Vec<u8>>();
        s.spawn(move || read_batches(path, file, BATCH_BYTES, batches, spares));
        let mut rw = Rewriter {
            path,
            opts,
            extra_columns,
            lay: None,
            decimal_checked: false,
            prev: None,
            rows: 0,
            warnings: Vec::new(),
            line: 1,
            any_text: false,
        };
        for batch in received {
            let b = batch?;
            rw.batch(utf8(path, &b.text, b.offset)?, b.tail, out, rates)?;
            let _ = spare.send(b.text);
        }
        let Some(lay) = rw.lay else {
            return Err(no_header(path, rw.any_text).into());
        };
        if rw.rows == 0 {
            return Err(no_rows(path, &lay).into());
        }
        out.flush().map_err(RewriteError::Write)?;
        Ok(Rewritten {
            columns: lay.wanted,
            rate_unit: lay.rate_unit,
            rows: rw.rows,
            warnings: rw.warnings,
        })
    })
}

/// The rate columns a session CSV's header gives for `opts` and their unit, read from the
/// lines up to the header alone (for a tool that writes something before it streams the
/// file, as `gyrocal apply`).
pub fn session_columns(
    path: &Path,
    opts: &ReadOptions,
) -> Result<(Vec<String>, Option<RateUnit>), InputError> {
    use std::io::BufRead;
    let file = std::fs::File::open(path).map_err(|e| cannot_read(path, e))?;
    let mut lines = std::io::BufReader::new(file).lines();
    let mut line_no = 0;
    while let Some(l) = lines.next().transpose().map_err(|e| cannot_read(path, e))? {
        line_no += 1;
        let t = l.trim_start_matches('\u{feff}').trim();
        if t.is_empty() || t.starts_with('#') {
            continue;
        }
        let lay = Layout::from_header_line(path, opts, t, line_no)?;
        return Ok((lay.wanted, lay.rate_unit));
    }
    Err(InputError::file(
        path,
        "has no header row: expected time_s,gx_dps,gy_dps,gz_dps,temp_c",
    ))
}

/// [`rewrite_session`]'s state between batches.
struct Rewriter<'a> {
    path: &'a Path,
    opts: &'a ReadOptions,
    extra_columns: &'a [String],
    lay: Option<Layout>,
    decimal_checked: bool,
    /// The previous row's time and line.
    prev: Option<(f64, usize)>,
    rows: usize,
    warnings: Vec<String>,
    /// The next line's number.
    line: usize,
    any_text: bool,
}

impl Rewriter<'_> {
    fn batch(
        &mut self,
        text: &str,
        tail: bool,
        out: &mut dyn std::io::Write,
        rates: &mut RateMap<'_>,
    ) -> Result<(), RewriteError> {
        let w = |r: std::io::Result<()>| r.map_err(RewriteError::Write);
        let mut split: Vec<&str> = Vec::new();
        let mut values: Vec<f64> = Vec::new();
        for raw in text.split_terminator('\n') {
            let line_no = self.line;
            self.line += 1;
            let l = raw.strip_suffix('\r').unwrap_or(raw);
            let t = l.trim();
            self.any_text |= !t.is_empty();
            if t.is_empty() || t.starts_with('#') {
                w(writeln!(out, "{l}"))?;
                continue;
            }
            let Some(lay) = &mut self.lay else {
                let lay = Layout::from_header_line(self.path, self.opts, t, line_no)?;
                let names: Vec<&str> = lay
                    .names
                    .iter()
                    .map(String::as_str)
                    .chain(self.extra_columns.iter().map(String::as_str))
                    .collect();
                w(writeln!(
                    out,
                    "{}",
                    names.join(&lay.delim.char().to_string())
                ))?;
                self.decimal_checked = self.opts.decimal_comma.is_some();
                self.lay = Some(lay);
                continue;
            };
            split_fields(t, lay.delim, &mut split);
            if !self.decimal_checked {
                lay.decimal_comma = lay.shows_decimal_comma(&split);
                self.decimal_checked = true;
            }
            let fields: &[&str] = &split;
            let parsed = if fields.len() != lay.names.len() {
                Err(lay.field_count_error(self.path, line_no, fields.len()))
            } else {
                parse_row(self.path, lay, fields, line_no, &mut values)
            };
            let (time, temp) = match parsed {
                Ok(v) => v,
                Err(_) if tail => {
                    self.warnings.push(format!(
                        "{}:{line_no}: skipped a partial last line (file cut short?)",
                        self.path.display()
                    ));
                    continue;
                }
                Err(e) => return Err(e.into()),
            };
            if let (Some(t), Some(prev)) = (time, self.prev) {
                if let Some(d) = Disorder::between(prev, (t, line_no)) {
                    return Err(order_error(self.path, lay, d).into());
                }
            }
            if let Some(t) = time {
                self.prev = Some((t, line_no));
            }
            crate::scale_to_dps(&mut values, lay.rate_unit);
            let new = rates(&values, temp, line_no)
                .map_err(|m| InputError::line(self.path, line_no, m))?;
            let mut written: Vec<String> = split.iter().map(|f| f.trim().to_string()).collect();
            // a decimal comma stays one; the extra columns take it where any rate had it
            let text = |v: f64, comma: bool| {
                let v = format!("{v}");
                if comma {
                    v.replace('.', ",")
                } else {
                    v
                }
            };
            let commas: Vec<bool> = lay
                .values
                .iter()
                .map(|&k| lay.delim != Delimiter::Comma && written[k].contains(','))
                .collect();
            let comma = commas.contains(&true);
            for ((&k, &v), &c) in lay.values.iter().zip(&new).zip(&commas) {
                written[k] = text(v, c);
            }
            written.extend(new.iter().skip(lay.values.len()).map(|&v| text(v, comma)));
            w(writeln!(
                out,
                "{}",
                written.join(&lay.delim.char().to_string())
            ))?;
            self.rows += 1;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The fast path gives `str::parse`'s bits wherever it answers, and answers for the
    /// plain decimals of a log.
    #[test]
    fn fast_decimals_equal_the_standard_parse() {
        let mut cases: Vec<String> = [
            "0",
            "-0",
            "+0",
            "0.0",
            "-0.0",
            ".5",
            "5.",
            "-.5",
            ".",
            "-",
            "+",
            "",
            "1.2.3",
            "1e3",
            "12a",
            " 1",
            "0.35858154296875",
            "-0.274658203125",
            "24.9849",
            "14399.999000",
            "9007199254740992",
            "9007199254740993",
            "123456789.123456789",
            "0.00000000000000000000001",
            "99999999999999999999",
            "1234567890123456789",
            "00000000000000000001.5",
            "٣",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        let mut state = 0x2545_F491_4F6C_DD1Du64;
        for _ in 0..20_000 {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            let digits = (state % 20) as usize + 1;
            let point = (state >> 8) as usize % (digits + 2);
            let mut t = String::new();
            if state & (1 << 40) != 0 {
                t.push('-');
            }
            for k in 0..digits {
                if k == point {
                    t.push('.');
                }
                t.push((b'0' + ((state >> (k % 60)) % 10) as u8) as char);
            }
            cases.push(t);
        }
        let mut answered = 0;
        for c in &cases {
            if let Some(v) = fast_decimal(c.as_bytes()) {
                let want: f64 = c
                    .parse()
                    .unwrap_or_else(|_| panic!("{c:?} parsed fast only"));
                assert_eq!(v.to_bits(), want.to_bits(), "{c:?}");
                answered += 1;
            }
        }
        assert!(answered > cases.len() / 2, "{answered} of {}", cases.len());
        for plain in [
            "0.35858154296875",
            "-0.274658203125",
            "24.9849",
            "14399.999000",
            "-0.0",
        ] {
            assert!(fast_decimal(plain.as_bytes()).is_some(), "{plain}");
        }
        for not in [
            ".",
            "-",
            "",
            "1e3",
            "1.2.3",
            " 1",
            "12a",
            "99999999999999999999",
        ] {
            assert!(fast_decimal(not.as_bytes()).is_none(), "{not:?}");
        }
    }

    /// A session CSV in `dir` with `text`, read in batches of every size given and in one:
    /// the same dataset or the same error each time.
    fn read_every_way(name: &str, text: &str, opts: &ReadOptions) -> Result<Dataset, InputError> {
        let path =
            std::env::temp_dir().join(format!("gyrocal_io_{}_{name}.csv", std::process::id()));
        std::fs::write(&path, text).unwrap();
        let whole = read_session(&path, opts);
        for batch_bytes in [16, 64, 100, 257, 1000, 4096] {
            for max_distinct in [1, 3, 1 << 20] {
                let tuning = Tuning {
                    batch_bytes,
                    max_distinct,
                };
                let got = read_session_in(&path, opts, tuning);
                // as text: NaN (a missing sample) is not equal to itself
                let (a, b) = (format!("{got:?}"), format!("{whole:?}"));
                if a != b {
                    let at = a.bytes().zip(b.bytes()).take_while(|(x, y)| x == y).count();
                    let near =
                        |s: &str| s[at.saturating_sub(60)..(at + 60).min(s.len())].to_string();
                    panic!(
                        "{name}: batches of {batch_bytes} B, {max_distinct} spacings:\n{}\nvs\n{}",
                        near(&a),
                        near(&b)
                    );
                }
            }
        }
        let _ = std::fs::remove_file(&path);
        whole
    }

    /// A log of `rows` rows at 100 Hz with comments, blank and CRLF lines among them, the
    /// rows in `slow` at 50 Hz instead (every spacing there a gap of one sample).
    fn log(rows: usize, slow: std::ops::Range<usize>) -> String {
        let mut t = 0.0;
        let mut out = String::from("# a comment\n\ntime_s,gx_dps,gy_dps,gz_dps,temp_c\n");
        for i in 0..rows {
            if i % 37 == 5 {
                out.push_str("# mid-file comment\n");
            }
            if i % 53 == 7 {
                out.push('\n');
            }
            let end = if i % 11 == 0 { "\r\n" } else { "\n" };
            // blanks around a row and its fields: trimmed as str::trim does
            let (pre, post) = if i % 41 == 3 { ("  ", " \t") } else { ("", "") };
            out.push_str(&format!(
                "{pre}{t:.2},{:.5}, {},-0.0{},{:.3}{post}{end}",
                (i as f64 * 0.37).sin() * 0.01,
                i % 7,
                i % 3,
                25.0 + i as f64 * 1e-3
            ));
            t += if slow.contains(&i) { 0.02 } else { 0.01 };
        }
        out
    }

    #[test]
    fn batches_and_pieces_read_as_one() {
        let opts = ReadOptions::default();
        let ds = read_every_way("plain", &log(700, 0..0), &opts).unwrap();
        assert_eq!(ds.rate_hz, 100.0);
        assert_eq!(ds.series[0].values.len(), 700);
        assert_eq!(ds.temp_c.as_ref().unwrap().len(), 700);
        // a stretch at half the rate: gaps everywhere in it, also where a whole piece
        // lies inside it (its own spacings all twice the sample interval)
        let slow = log(900, 300..600);
        let e = read_every_way("slow", &slow, &opts).unwrap_err();
        assert!(e.message.starts_with("gap of 0.0"), "{e}");
        let gappy = ReadOptions {
            allow_time_gaps: true,
            ..ReadOptions::default()
        };
        let ds = read_every_way("slow_allowed", &slow, &gappy).unwrap();
        assert_eq!(ds.series[0].values.len(), 900 + 300);
        assert!(
            ds.warnings[0].contains("300 samples missing"),
            "{:?}",
            ds.warnings
        );
        // a partial last line (no final newline) is skipped, a cut number too
        let mut cut = log(300, 0..0);
        cut.push_str("3.00,0.1,2");
        let ds = read_every_way("cut", &cut, &opts).unwrap();
        assert_eq!(ds.series[0].values.len(), 300);
        assert!(
            ds.warnings[0].contains("partial last line"),
            "{:?}",
            ds.warnings
        );
    }

    #[test]
    fn errors_name_the_same_line_however_the_file_is_cut() {
        let opts = ReadOptions::default();
        let text = log(500, 0..0);
        let lines: Vec<&str> = text.split_inclusive('\n').collect();
        // a data row near line 400: a repeated time, a wrong field count, a bad number
        let is_data = |l: &str| l.starts_with(|c: char| c.is_ascii_digit());
        let row = (399..).find(|&k| is_data(lines[k])).unwrap();
        let later = (450..).find(|&k| is_data(lines[k])).unwrap();
        let with = |new: String| {
            let mut l = lines.clone();
            l[row] = &new;
            l.concat()
        };
        let prev = lines[..row].iter().rev().find(|l| is_data(l)).unwrap();
        let prev_time = prev.split(',').next().unwrap();
        let repeat = with(format!("{prev_time},0.1,1,2,25\n"));
        let e = read_every_way("repeat", &repeat, &opts).unwrap_err();
        assert_eq!(
            (e.at.line, e.at.column.clone()),
            (Some(row + 1), Some((1, Some("time_s".into()))))
        );
        assert!(e.message.contains("repeats the previous row"), "{e}");
        let short = with("4.00,0.1,1\n".into());
        let e = read_every_way("short", &short, &opts).unwrap_err();
        assert_eq!(e.at.line, Some(row + 1));
        assert!(e.message.contains("has 3 fields"), "{e}");
        let bad = with(format!("{prev_time}5,0.1,x,2,25\n"));
        let e = read_every_way("bad", &bad, &opts).unwrap_err();
        assert_eq!(e.at.line, Some(row + 1));
        assert!(e.message.contains("'x' is not a number"), "{e}");
        // a field error anywhere comes before a time out of order earlier in the file
        let both = {
            let mut l: Vec<String> = with(format!("{prev_time},0.1,1,2,25\n"))
                .split_inclusive('\n')
                .map(str::to_string)
                .collect();
            l[later] = "9999,0.1,y,2,25\n".into();
            l.concat()
        };
        let e = read_every_way("both", &both, &opts).unwrap_err();
        assert_eq!(e.at.line, Some(later + 1), "{e}");
        // a byte that is not UTF-8 is named by its place in the file
        let mut bytes = text.clone().into_bytes();
        bytes[3000] = 0xFF;
        let path = std::env::temp_dir().join(format!("gyrocal_io_{}_bin.csv", std::process::id()));
        std::fs::write(&path, &bytes).unwrap();
        for batch_bytes in [64, 1000, BATCH_BYTES] {
            let tuning = Tuning {
                batch_bytes,
                max_distinct: 16,
            };
            let e = read_session_in(&path, &opts, tuning).unwrap_err();
            assert!(e.message.contains("(byte 3000)"), "{e}");
        }
        let _ = std::fs::remove_file(&path);
    }
}

#[cfg(test)]
mod plain_tests {
    use super::*;

    /// What a parsed piece gives, bit for bit: values, temperatures, first row, rows, lines
    /// and error.
    type Outcome = (
        Vec<Vec<u64>>,
        Vec<u64>,
        Option<(u64, usize)>,
        usize,
        usize,
        Option<String>,
    );

    fn outcome(p: Piece) -> Outcome {
        let bits = |c: &[f64]| c.iter().map(|v| v.to_bits()).collect();
        (
            p.values.iter().map(|c| bits(c)).collect(),
            bits(&p.temp),
            p.first.map(|(t, l)| (t.to_bits(), l)),
            p.rows,
            p.lines,
            p.field_error.map(|e| e.to_string()),
        )
    }

    /// Every line the plain path reads gives what the general path gives, and every line
    /// it declines the general path reads (or refuses) as before.
    #[test]
    fn plain_lines_read_as_the_general_path() {
        let path = Path::new("plain.csv");
        let opts = ReadOptions {
            columns: vec!["gz_dps".into(), "gx_dps".into()],
            ..ReadOptions::default()
        };
        let lay =
            Layout::from_header_line(path, &opts, "seq,time_ms,gx_dps,gy_dps,gz_dps,temp_c", 1)
                .unwrap();
        let lines = [
            "0,0.000000,0.35858154296875,-0.274658203125,0.1068115234375,24.9849",
            "1,1.000000,+0.5,-0.0,-.25,25",
            "2,2,1e-3,0,2.5E2,25.1",
            "3,3.0, 0.1,0,0.2,25.2",
            "4,4.0,0.1 ,0,0.2,25.2\r",
            "5,5.0,0.1,0,0.2,25.3\r",
            "  6,6.0,0.1,0,0.2,25.3",
            "7,7.0,0.1,0,0.2,25.3\t",
            "8,8.0,0.1,0,0.2",
            "9,9.0,0.1,0,0.2,25.4,",
            "10,10.0,,0,0.2,25.4",
            "11,11.0,nan,0,0.2,25.4",
            "12,12.0,0.1,x,0.2,25.4",
            "13,13.0,0.1,0,0.2,NaN",
            "# a comment, with commas,,,",
            "",
            "14,14.0,0.100000000000000000001,0,0.2,25.5",
            "15,15.0,0.1,0,0.2,25.5 # note",
            "16,16.0,99999999999999999999,0,0.2,25.5",
            "17,17.0,0.1,0,0.2,25.5",
        ];
        for line in lines {
            let text = format!("{line}\n");
            let read = |plain: bool| {
                let p = parse_piece_with(
                    path,
                    &lay,
                    text.as_bytes(),
                    (7, 100),
                    false,
                    plain,
                    Piece::default(),
                );
                outcome(p)
            };
            assert_eq!(read(true), read(false), "{line:?}");
        }
        // the plain path does read the plain lines (its values are those of str::parse)
        let plain = PlainLayout::new(&lay).unwrap();
        let p = plain_row(
            &plain,
            lines[0].as_bytes(),
            0,
            lines[0].len(),
            &mut Vec::new(),
        );
        assert_eq!(p, Some((Some(0.0), Some(24.9849))));
        let mut v = Vec::new();
        let p = plain_row(&plain, b"5,5.0,0.1,0,0.2,25.3\r", 0, 21, &mut v);
        assert_eq!((p, v), (Some((Some(5e-3), Some(25.3))), vec![0.2, 0.1]));
    }

    /// A random field: mostly plain decimals of 0 to 22 digits, sometimes with a sign, an
    /// exponent, blanks, letters, a byte that is not ASCII or nothing at all.
    fn random_field(next: &mut impl FnMut() -> u64) -> Vec<u8> {
        let mut f = Vec::new();
        match next() % 8 {
            0 => f.push(b'-'),
            1 => f.push(b'+'),
            _ => {}
        }
        let (int, frac) = ((next() % 12) as usize, (next() % 23) as usize);
        f.extend((0..int).map(|_| b'0' + (next() % 10) as u8));
        if !next().is_multiple_of(4) {
            f.push(b'.');
            f.extend((0..frac).map(|_| b'0' + (next() % 10) as u8));
        }
        match next() % 40 {
            0 => f.extend_from_slice(b"e-3"),
            1 => f.insert(0, b' '),
            2 => f.push(b' '),
            3 => f.push(b'x'),
            4 => f.extend_from_slice("\u{b0}".as_bytes()),
            5 => f.clear(),
            6 => f.push(b'.'),
            _ => {}
        }
        f
    }

    /// Random lines, read as one piece: the plain path and the general path give the same
    /// values, rows and error, and a plain decimal followed by any byte reads as the field
    /// alone does.
    #[test]
    fn random_lines_read_as_the_general_path() {
        let mut state = 0x9E37_79B9_7F4A_7C15u64;
        let mut next = move || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            state >> 33
        };
        let path = Path::new("random.csv");
        let opts = ReadOptions {
            allow_gaps: true,
            ..ReadOptions::default()
        };
        let lay = Layout::from_header_line(path, &opts, "time_s,gx_dps,gy_dps,gz_dps,temp_c,x", 1)
            .unwrap();
        for _ in 0..300 {
            let mut text = Vec::new();
            for row in 0..40 {
                let fields = if next().is_multiple_of(50) { 5 } else { 6 };
                for k in 0..fields {
                    if k > 0 {
                        text.push(b',');
                    }
                    if k == 0 {
                        text.extend_from_slice(format!("{row}.5").as_bytes());
                    } else {
                        text.extend(random_field(&mut next));
                    }
                }
                text.extend_from_slice(if next().is_multiple_of(5) {
                    b"\r\n"
                } else {
                    b"\n"
                });
            }
            let read = |plain: bool| {
                let p = parse_piece_with(path, &lay, &text, (2, 0), false, plain, Piece::default());
                outcome(p)
            };
            assert_eq!(
                read(true),
                read(false),
                "{}",
                String::from_utf8_lossy(&text)
            );
        }
        let mut plain = 0;
        for _ in 0..20_000 {
            let field = random_field(&mut next);
            let mut text = field.clone();
            text.push(b',');
            text.extend((0..next() % 12).map(|_| (next() % 256) as u8));
            let prefix = decimal_prefix(&text, 0).filter(|&(_, end)| end == field.len());
            // the bytes after the field change nothing, and the value is str::parse's
            let want = fast_decimal(&field);
            plain += usize::from(want.is_some());
            assert_eq!(
                prefix.map(|p| p.0.to_bits()),
                want.map(f64::to_bits),
                "{:?}",
                String::from_utf8_lossy(&field)
            );
            if let Some(v) = want {
                let parsed: f64 = std::str::from_utf8(&field).unwrap().parse().unwrap();
                assert_eq!(v.to_bits(), parsed.to_bits(), "{parsed}");
            }
        }
        assert!(plain > 10_000, "{plain}");
        // 20 digits overflow a u64 (18446744073709551617 would wrap to 1)
        for big in ["18446744073709551617", "-18446744073709551617"] {
            assert_eq!(fast_decimal(big.as_bytes()), None);
            assert_eq!(decimal_prefix(big.as_bytes(), 0), None);
        }
    }
}
