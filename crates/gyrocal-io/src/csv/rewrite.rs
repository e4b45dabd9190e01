//! Copying a session CSV with its rate columns rewritten (`gyrocal apply`), in one streaming
//! pass.

use super::*;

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
pub(super) struct Rewriter<'a> {
    pub(super) path: &'a Path,
    pub(super) opts: &'a ReadOptions,
    pub(super) extra_columns: &'a [String],
    pub(super) lay: Option<Layout>,
    pub(super) decimal_checked: bool,
    /// The previous row's time and line.
    pub(super) prev: Option<(f64, usize)>,
    pub(super) rows: usize,
    pub(super) warnings: Vec<String>,
    /// The next line's number.
    pub(super) line: usize,
    pub(super) any_text: bool,
}

impl Rewriter<'_> {
    pub(super) fn batch(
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
