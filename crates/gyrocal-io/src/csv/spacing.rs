//! Time order, spacing and gaps: the spacings counted as a piece is parsed, the disorder
//! found, and the gaps and the sample rate read from them.

use super::*;

/// A spacing of the time column that may be a gap: the row after it (its index in the
/// file's rows and its line), the time before it and the line of that row.
#[derive(Clone, Copy, Debug)]
pub(super) struct Spacing {
    pub(super) row: usize,
    pub(super) line: usize,
    pub(super) dt: f64,
    pub(super) prev_time: f64,
    pub(super) prev_line: usize,
}

/// A row whose time does not increase: its line and time, the time and line before it.
#[derive(Clone, Copy, Debug)]
pub(super) struct Disorder {
    pub(super) line: usize,
    pub(super) time: f64,
    pub(super) prev_time: f64,
    pub(super) prev_line: usize,
}

impl Disorder {
    /// The row (time, line) `now` out of order after `prev`, if it is.
    pub(super) fn between(prev: (f64, usize), now: (f64, usize)) -> Option<Disorder> {
        (now.0 <= prev.0).then_some(Disorder {
            line: now.1,
            time: now.0,
            prev_time: prev.0,
            prev_line: prev.1,
        })
    }
}

/// The order check, spacing counts and wide spacings of one piece's times.
pub(super) fn note_spacings(times: &[f64], lines: &[usize], out: &mut Piece) {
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
pub(super) fn percentile_1(dts: &[f64], scratch: &mut Vec<f64>) -> f64 {
    if dts.is_empty() {
        return 0.0;
    }
    scratch.clear();
    scratch.extend_from_slice(dts);
    let k = scratch.len() / 100;
    *scratch.select_nth_unstable_by(k, f64::total_cmp).1
}

/// The error for a time that does not increase.
pub(super) fn order_error(path: &Path, lay: &Layout, d: Disorder) -> InputError {
    let name = &lay.time_name;
    let (t, prev, prev_line) = (d.time, d.prev_time, d.prev_line);
    let what = if t == prev {
        format!("{name} {t} repeats the previous row (line {prev_line})")
    } else {
        format!("{name} goes backwards: {t} after {prev} (line {prev_line})")
    };
    InputError::cell(path, d.line, lay.time.unwrap_or(0) + 1, Some(name), what)
}

/// The time gaps at `rate_hz`: spacings over [`GAP_FACTOR`] sample intervals, with the
/// samples each lost, in file order. Pieces whose wide spacings were measured from a
/// spacing over the sample interval are read again for theirs.
pub(super) fn gaps(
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
pub(super) fn parse_piece_times(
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
pub(super) fn fill_gaps(v: &[f64], gaps: &[(Spacing, usize)]) -> Vec<f64> {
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
pub(super) fn snap_rate(rate_hz: f64) -> f64 {
    if !(rate_hz.is_finite() && rate_hz > 0.0) {
        return rate_hz;
    }
    let e = rate_hz.log10().floor() as i32;
    let scale = 10f64.powi(8 - e);
    (rate_hz * scale).round() / scale
}
