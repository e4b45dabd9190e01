//! # gyrocal-io — the data contract
//!
//! Reads what a lab records into named series of rate (deg/s) or angle (deg) samples:
//!
//! * **Session CSV** — a header naming columns in any order: `time_s`, `gx_dps`, `gy_dps`,
//!   `gz_dps`, `temp_c` (others, e.g. `seq`, are ignored; other names can be asked for).
//!   `#` lines are comments; a UTF-8 BOM and CRLF endings are accepted. `time_s` must
//!   increase strictly; the rate is the inverse of the median spacing unless given. A
//!   spacing over 1.5× nominal is a gap. A file without a time column is read as equally
//!   spaced samples at a given rate.
//!   A last line cut short by a crash (no final newline, wrong field count or a cut number)
//!   is skipped with a warning.
//! * **Plain text** (`.txt`, `.dat`, as Stable32 and allantools read): one number per line
//!   (the first field of the line), `#` comments.
//! * **NumPy `.npy`** — 1-D float64/float32/int16/int32 (little or big endian), or 2-D
//!   (C or Fortran order) with a column index; memory-mapped, not read whole.
//!
//! Every error says what and where: `file:line:column: message`.
#![deny(missing_docs)]

pub mod campaign;
mod csv;
mod curve;
mod error;
mod npy;
mod platform;
pub mod temperature;
mod text;
mod units;

pub use csv::{
    create_file, rewrite_session, session_columns, time_decimals, RateMap, RewriteError, Rewritten,
    SessionFormat, SessionWriter,
};
pub use curve::{read_curve, CurvePoint};
pub use error::{InputError, Location, Remedy};
pub use npy::{npy_rate_view, NotStreamable, NpyArray, NpyCounts, NpyDtype, Streamable};
pub use units::{Delimiter, RateUnit, TimeUnit};

use std::path::Path;

/// Columns analysed by default in a session CSV: the three gyro axes in deg/s.
pub const DEFAULT_RATE_COLUMNS: [&str; 3] = ["gx_dps", "gy_dps", "gz_dps"];

/// A gap is a time step over this many nominal sample intervals.
pub const GAP_FACTOR: f64 = 1.5;

/// What to read and how.
#[derive(Clone, Debug, Default)]
pub struct ReadOptions {
    /// Sample rate in Hz; required for `.npy`, overrides the CSV's median spacing.
    pub rate_hz: Option<f64>,
    /// Session CSV columns to read (default [`DEFAULT_RATE_COLUMNS`]); for `.npy`, a single
    /// numeric column index of a 2-D array.
    pub columns: Vec<String>,
    /// Accept NaN values and time gaps: missing samples become NaN and are counted.
    pub allow_gaps: bool,
    /// Accept time gaps (rows lost from a capture: dropped frames, a pulled cable) as
    /// missing samples even when NaN values are refused; implied by `allow_gaps`.
    pub allow_time_gaps: bool,
    /// Session CSV time column, seconds (default `time_s`). A file without it is read as
    /// equally spaced samples when `rate_hz` is given.
    pub time_column: Option<String>,
    /// Session CSV temperature column, °C (default `temp_c`).
    pub temp_column: Option<String>,
    /// Field separator of a session CSV (default: detected from the header: `,`, `;`, tab).
    pub delimiter: Option<Delimiter>,
    /// Decimal comma (`0,25`) in a `;`- or tab-separated file (default: detected).
    pub decimal_comma: Option<bool>,
    /// Unit of the rate columns (default: from the column names' suffix, `_dps`,
    /// `_rad_s`, `_mrad_s`); the series come out in deg/s.
    pub rate_unit: Option<RateUnit>,
    /// Unit of the time column (default: from its suffix, `_s`, `_ms`, `_us`, `_ns`).
    pub time_unit: Option<TimeUnit>,
}

/// One named series of equally spaced samples.
#[derive(Clone, Debug, PartialEq)]
pub struct Series {
    /// Column name (`gx_dps`, …; `value` for plain text, `column N` for `.npy`).
    pub column: String,
    /// Samples; NaN marks a missing sample (only with `allow_gaps`).
    pub values: Vec<f64>,
}

/// The series read from one file.
#[derive(Clone, Debug, PartialEq)]
pub struct Dataset {
    /// Sample rate in Hz.
    pub rate_hz: f64,
    /// The series, in the order asked for.
    pub series: Vec<Series>,
    /// Temperature per sample in °C, when the file has a `temp_c` column.
    pub temp_c: Option<Vec<f64>>,
    /// Samples missing (NaN or in time gaps), counted over the first series.
    pub missing: usize,
    /// The unit the series were read in and converted to deg/s from; `None` when unknown
    /// (values as they are in the file).
    pub rate_unit: Option<RateUnit>,
    /// Things the user should know that did not stop the read.
    pub warnings: Vec<String>,
}

impl Dataset {
    /// Which samples a time gap filled in: every series and the temperature missing.
    pub fn gap_mask(&self) -> Vec<bool> {
        let n = self.series.first().map_or(0, |s| s.values.len());
        (0..n)
            .map(|i| {
                !(self.temp_c.as_ref().is_some_and(|t| t[i].is_finite())
                    || self.series.iter().any(|s| s.values[i].is_finite()))
            })
            .collect()
    }

    /// Removes the samples that a time gap filled in (every series and the temperature
    /// missing: rows lost from the capture), for commands that work row by row; returns how
    /// many there were.
    pub fn drop_gap_rows(&mut self) -> usize {
        let keep: Vec<bool> = self.gap_mask().iter().map(|g| !g).collect();
        let lost = keep.iter().filter(|k| !**k).count();
        if lost > 0 {
            let pick = |v: &mut Vec<f64>| {
                let mut k = keep.iter();
                v.retain(|_| *k.next().unwrap_or(&true));
            };
            for s in &mut self.series {
                pick(&mut s.values);
            }
            if let Some(t) = self.temp_c.as_mut() {
                pick(t);
            }
        }
        lost
    }
}

/// Which reader a path goes to, by extension: `.npy`, `.txt`/`.dat` (plain text), otherwise
/// session CSV.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// Session CSV.
    SessionCsv,
    /// One number per line.
    PlainText,
    /// NumPy array.
    Npy,
}

impl Format {
    /// Format of `path` by its extension.
    pub fn of(path: &Path) -> Format {
        match path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase)
            .as_deref()
        {
            Some("npy") => Format::Npy,
            Some("txt") | Some("dat") => Format::PlainText,
            _ => Format::SessionCsv,
        }
    }
}

pub(crate) fn check_rate(path: &Path, rate_hz: f64) -> Result<f64, InputError> {
    if rate_hz.is_finite() && rate_hz > 0.0 {
        Ok(rate_hz)
    } else {
        Err(InputError::file(
            path,
            format!("the sample rate must be a positive number of Hz, got {rate_hz}"),
        ))
    }
}

pub(crate) fn read_text_file(path: &Path) -> Result<String, InputError> {
    if path.is_dir() {
        return Err(InputError::file(
            path,
            "is a directory, expected a data file",
        ));
    }
    let bytes =
        std::fs::read(path).map_err(|e| InputError::file(path, format!("cannot read: {e}")))?;
    let text = String::from_utf8(bytes).map_err(|e| {
        InputError::file(
            path,
            format!(
                "is not UTF-8 text (byte {}); binary data must be a .npy file",
                e.utf8_error().valid_up_to()
            ),
        )
    })?;
    Ok(text
        .strip_prefix('\u{feff}')
        .map(str::to_string)
        .unwrap_or(text))
}

/// Reads `path` by its format.
pub fn read(path: &Path, opts: &ReadOptions) -> Result<Dataset, InputError> {
    if let Some(r) = opts.rate_hz {
        check_rate(path, r)?;
    }
    match Format::of(path) {
        Format::SessionCsv => csv::read_session(path, opts),
        Format::PlainText => text::read_plain(path, opts),
        Format::Npy => npy::read_npy_series(path, opts),
    }
}

/// `values` in `unit`, as deg/s (unchanged for deg/s or an unknown unit).
pub(crate) fn to_dps(mut values: Vec<f64>, unit: Option<RateUnit>) -> Vec<f64> {
    scale_to_dps(&mut values, unit);
    values
}

/// `values` in `unit` made deg/s in place (unchanged for deg/s or an unknown unit).
pub(crate) fn scale_to_dps(values: &mut [f64], unit: Option<RateUnit>) {
    if let Some(u) = unit.filter(|u| *u != RateUnit::Dps) {
        let k = u.dps_per_unit();
        values.iter_mut().for_each(|v| *v *= k);
    }
}

/// Samples missing as NaN in `values`.
pub fn count_missing(values: &[f64]) -> usize {
    values.iter().filter(|v| v.is_nan()).count()
}
