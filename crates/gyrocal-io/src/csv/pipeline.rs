//! The streaming read: one thread reads batches of whole lines and checks their text while
//! the others parse the batch before in pieces; the pieces gathered into the dataset.

use super::*;

/// The file's columns as they are gathered, batch by batch.
pub(super) struct Gathered {
    pub(super) values: Vec<Vec<f64>>,
    pub(super) temp: Vec<f64>,
    pub(super) rows: usize,
    pub(super) last: Option<(f64, usize)>,
    pub(super) spacings: HashMap<u64, u64, FastHash>,
    /// Every spacing, once the counts hold too many distinct values.
    pub(super) all_spacings: Option<Vec<f64>>,
    pub(super) wide: Vec<Spacing>,
    /// Pieces whose wide spacings were measured from a spacing over the one given, to be
    /// read again when the rate is known: (file offset, length, first line, first row).
    pub(super) pieces: Vec<(u64, usize, usize, usize, f64)>,
    pub(super) order: Option<Disorder>,
    pub(super) warnings: Vec<String>,
    /// Distinct spacings counted before they are all kept instead.
    pub(super) max_distinct: usize,
}

impl Gathered {
    pub(super) fn new(lay: &Layout, max_distinct: usize) -> Gathered {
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
    pub(super) fn reserve(&mut self, rows: usize) {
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

    pub(super) fn count_spacing(&mut self, bits: u64, n: u64) {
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
    pub(super) fn add(&mut self, p: &mut Piece, at: (u64, usize, usize)) -> Result<(), InputError> {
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
    pub(super) fn median_spacing(&mut self) -> f64 {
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
pub(super) fn threads() -> usize {
    static THREADS: std::sync::OnceLock<usize> = std::sync::OnceLock::new();
    *THREADS.get_or_init(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
}

/// Cuts `text` (whole lines) into up to `n` pieces of whole lines: (byte start, text).
pub(super) fn cut_lines(text: &[u8], n: usize) -> Vec<(usize, &[u8])> {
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
pub(super) struct Reader<'a> {
    pub(super) path: &'a Path,
    pub(super) opts: &'a ReadOptions,
    pub(super) layout: Option<Arc<Layout>>,
    pub(super) gathered: Option<Gathered>,
    /// The file has a non-blank byte.
    pub(super) any_text: bool,
    /// The file's length, from which the columns' final length is guessed once a batch
    /// is read (so that they are not grown by doubling).
    pub(super) file_len: u64,
    pub(super) tuning: Tuning,
    /// Pieces gathered already, whose buffers the next batch's pieces reuse.
    pub(super) spare: Vec<Piece>,
    /// The header and the decimal separator are known (the layout is then shared with the
    /// threads, no longer changed).
    pub(super) ready: bool,
}

/// The reader's sizes: [`BATCH_BYTES`] and [`MAX_DISTINCT_SPACINGS`] (smaller in tests, so
/// that small files cross every boundary).
#[derive(Clone, Copy, Debug)]
pub(super) struct Tuning {
    pub(super) batch_bytes: usize,
    pub(super) max_distinct: usize,
}

/// A batch whose data lines are being parsed, in pieces, on threads of a scope.
pub(super) struct InFlight<'scope> {
    /// The batch's text, returned for reuse once its pieces are parsed.
    pub(super) text: Arc<Vec<u8>>,
    /// Lines read before the data lines (the header, comments), already handled.
    pub(super) head_lines: usize,
    /// The file offset where the data lines start, and their length.
    pub(super) at: u64,
    pub(super) len: usize,
    /// (start within the data lines, length) of each piece, with its thread.
    pub(super) pieces: Vec<(usize, usize)>,
    pub(super) handles: Vec<std::thread::ScopedJoinHandle<'scope, Piece>>,
}

impl<'a> Reader<'a> {
    /// Whether the header and the decimal separator are known, so that a batch's lines
    /// are all data (or comments).
    pub(super) fn ready(&self) -> bool {
        self.ready
    }

    /// Starts on a batch of complete lines `text` (its first line is `line`, at file
    /// offset `offset`; `partial_ok` for the file's last line without a newline). Until
    /// [`Reader::ready`], its header and comment lines are read here, line by line, and
    /// `line` must count every line before (no batch in flight). Its data lines are cut
    /// into pieces, one per core, parsed on threads of `s`.
    pub(super) fn start<'scope>(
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
    pub(super) fn finish_batch(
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
pub(super) struct Batch {
    pub(super) text: Vec<u8>,
    pub(super) offset: u64,
    pub(super) tail: bool,
}

/// [`read_session`] in batches of `tuning.batch_bytes`: one thread reads and checks the
/// text while the others parse the batch before.
pub(super) fn read_session_in(
    path: &Path,
    opts: &ReadOptions,
    tuning: Tuning,
) -> Result<Dataset, InputError> {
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

pub(super) fn cannot_read(path: &Path, e: std::io::Error) -> InputError {
    InputError::file(path, format!("cannot read: {e}"))
}

/// Reads `file` in batches of whole lines (their text is checked as UTF-8 as it is
/// parsed) into `out`; the buffers
/// come back through `spares`. Stops at the end, at an error (sent), or when the
/// receiver is gone.
pub(super) fn read_batches(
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
pub(super) fn utf8_error(path: &Path, offset: u64, e: std::str::Utf8Error) -> InputError {
    InputError::file(
        path,
        format!(
            "is not UTF-8 text (byte {}); binary data must be a .npy file",
            offset as usize + e.valid_up_to()
        ),
    )
}

/// `bytes` as text, or the error naming the first byte that is not UTF-8.
pub(super) fn utf8<'a>(path: &Path, bytes: &'a [u8], offset: u64) -> Result<&'a str, InputError> {
    std::str::from_utf8(bytes).map_err(|e| utf8_error(path, offset, e))
}

/// The error for a file read to its end without a header row (`any_text`: it had
/// comments).
pub(super) fn no_header(path: &Path, any_text: bool) -> InputError {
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
pub(super) fn no_rows(path: &Path, lay: &Layout) -> InputError {
    InputError::line(path, lay.header_line, "has a header but no data rows")
}

/// The checks that need the whole file (order, rate, gaps) and the dataset.
pub(super) fn finish(
    path: &Path,
    opts: &ReadOptions,
    reader: Reader,
) -> Result<Dataset, InputError> {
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
    let rate_hz = match opts.rate_hz {
        Some(r) => check_rate(path, r)?,
        None => {
            if g.rows < 2 {
                return Err(InputError::file(
                    path,
                    "has a single data row: cannot infer the sample rate; give it",
                )
                .remedy(Remedy::SampleRate));
            }
            check_rate(path, snap_rate(1.0 / g.median_spacing()))?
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
                "gap of {} s after time_s {} (line {}): about {lost} samples missing at {rate_hz} Hz (allowing gaps gives a gap-tolerant estimate)",
                s.dt, s.prev_time, s.prev_line
            ),
        )
        .remedy(Remedy::AllowGaps));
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
            "{}: {time_name} spacing gives {rate_hz} Hz, outside 1 Hz .. 100 kHz: if {time_name} is not in seconds, give its unit (ms, us or ns) or the sample rate",
            path.display()
        ));
    }
    if lay.decimal_comma && opts.decimal_comma.is_none() {
        warnings.push(format!(
            "{}: read with '{}' between fields and a decimal comma (detected; the delimiter and decimal-comma settings override it)",
            path.display(),
            lay.delim.char().escape_default()
        ));
    }
    Ok(Dataset {
        rate_hz,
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
