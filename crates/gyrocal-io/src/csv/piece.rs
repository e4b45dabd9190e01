//! A piece of lines parsed into columns: the general path, which gives every error, and the
//! dispatch to the plain path.

use super::*;

/// What one piece of a batch gives: its columns, the time at its ends, the counts of its
/// spacings, the spacings that may be gaps, and its first error.
#[derive(Default)]
pub(super) struct Piece {
    pub(super) values: Vec<Vec<f64>>,
    pub(super) temp: Vec<f64>,
    pub(super) rows: usize,
    /// (time, line) of the first and last rows.
    pub(super) first: Option<(f64, usize)>,
    pub(super) last: Option<(f64, usize)>,
    pub(super) spacings: HashMap<u64, u32, FastHash>,
    /// Spacings over [`GAP_FACTOR`] times `reference_dt`, in order
    /// (`row` counted within the piece).
    pub(super) wide: Vec<Spacing>,
    /// The spacing `wide` is measured from: the 1st percentile, or the smallest where no
    /// spacing exceeds it by [`GAP_FACTOR`].
    pub(super) reference_dt: f64,
    pub(super) order: Option<Disorder>,
    pub(super) field_error: Option<InputError>,
    /// Lines skipped as a partial last line.
    pub(super) skipped: Vec<usize>,
    /// Lines read (newlines).
    pub(super) lines: usize,
    /// Scratch: the rows' times and lines, their spacings, and a copy to select from.
    pub(super) times: Vec<f64>,
    pub(super) lines_of: Vec<usize>,
    pub(super) dts: Vec<f64>,
    pub(super) select: Vec<f64>,
}

impl Piece {
    /// An empty piece of `n_values` columns that reuses the buffers of `old` (a piece
    /// already gathered), so that a long file does not fault in fresh pages for every
    /// piece.
    pub(super) fn reuse(old: Piece, n_values: usize) -> Piece {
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
    pub(super) fn push_row(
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
    pub(super) fn rebase(&mut self, base: usize) {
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
pub(super) struct FastHash;

impl std::hash::BuildHasher for FastHash {
    type Hasher = FastHasher;
    fn build_hasher(&self) -> FastHasher {
        FastHasher(0)
    }
}

#[derive(Clone, Copy)]
pub(super) struct FastHasher(u64);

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
pub(super) fn parse_piece(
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
pub(super) fn parse_piece_with(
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

/// Parses one data row: its time and temperature, and its rates into `values`.
pub(super) fn parse_row(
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

/// A line without its CR and surrounding blanks.
#[inline]
pub(super) fn trim_line(raw: &str) -> &str {
    trim_blanks(raw.strip_suffix('\r').unwrap_or(raw))
}

/// The high bit of each byte of `x` that equals `b` (exact: no carry between bytes).
#[inline(always)]
pub(super) fn byte_hits(x: u64, b: u8) -> u64 {
    const LOW7: u64 = 0x7F7F_7F7F_7F7F_7F7F;
    let v = x ^ u64::from_ne_bytes([b; 8]);
    !(((v & LOW7) + LOW7) | v | LOW7)
}

/// `line` split at the delimiter (an ASCII byte) into `out`, eight bytes at a time.
#[inline]
pub(super) fn split_fields<'a>(line: &'a str, delim: Delimiter, out: &mut Vec<&'a str>) {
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
