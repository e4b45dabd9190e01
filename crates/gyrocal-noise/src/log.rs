//! A log file characterized, for every front end (`gyrocal noise`, the report, the Python
//! package): read with every axis at once and each fitted on its own thread, or one axis
//! at a time for a session CSV too large to hold; the temperature summary; the missing
//! samples and an implausibly low white noise as warnings; every axis through
//! [`characterize_with`]; and, when asked, the parametric bootstrap of the standard errors.

use crate::{bootstrap_stderr, characterize_with, FitError, NoiseFit, Settings, Term};
use gyrocal_io::temperature::{summarize, TemperatureSummary};
use gyrocal_io::{read, Format, InputError, RateUnit, ReadOptions, Series};
use gyrocal_stats::Row;
use std::path::Path;

/// Above this size a session CSV is read and fitted one axis at a time: a 24 h log at
/// 1 kHz holds 691 MB of f64 per axis.
pub const AXIS_AT_A_TIME_BYTES: u64 = 2_000_000_000;

/// An angle random walk below this (deg/√h) suggests rad/s read as deg/s: MEMS gyros are
/// 0.1 .. 10 deg/√h, navigation-grade fibre-optic gyros 0.001 .. 0.01.
pub const IMPLAUSIBLE_ARW_DEG_PER_SQRT_H: f64 = 0.005;

/// Fewest bootstrap replicates for a usable spread.
pub const MIN_BOOTSTRAP: usize = 10;

/// How to characterize a log.
#[derive(Clone, Debug, Default)]
pub struct LogOptions {
    /// How to read it (columns, rate, units, gaps).
    pub read: ReadOptions,
    /// The fit's settings.
    pub settings: Settings,
    /// Parametric bootstrap replicates for the standard errors; 0 keeps the fit's
    /// covariance.
    pub bootstrap: usize,
    /// Read and fit one axis at a time whatever the size (a session CSV above
    /// [`AXIS_AT_A_TIME_BYTES`] always is).
    pub one_axis_at_a_time: bool,
}

/// One axis characterized.
#[derive(Clone, Debug)]
pub struct FittedAxis {
    /// Its column.
    pub column: String,
    /// Samples, missing ones included.
    pub samples: usize,
    /// The octave OADEV rows with their intervals.
    pub rows: Vec<Row>,
    /// The fit.
    pub fit: NoiseFit,
}

/// Something a user should know about the log, found while it was characterized.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum LogWarning {
    /// The reader's warning (a partial last line, an assumed rate, …).
    Read(String),
    /// The temperature drifts beyond the settled-temperature limit.
    Temperature(String),
    /// Samples missing in a column (lost frames, time gaps): the gap-tolerant deviation.
    Missing {
        /// The column.
        column: String,
        /// Missing samples.
        missing: usize,
        /// Samples in all.
        samples: usize,
    },
    /// A white noise far below any MEMS gyro's, as rates in rad/s read as deg/s give.
    ImplausibleArw {
        /// The column.
        column: String,
        /// Its N, deg/√h.
        arw_deg_per_sqrt_h: f64,
    },
}

impl std::fmt::Display for LogWarning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            LogWarning::Read(w) | LogWarning::Temperature(w) => f.write_str(w),
            LogWarning::Missing {
                column,
                missing,
                samples,
            } => write!(
                f,
                "column '{column}': {missing} of {samples} samples missing (lost frames or time gaps): gap-tolerant Allan deviation"
            ),
            LogWarning::ImplausibleArw {
                column,
                arw_deg_per_sqrt_h,
            } => write!(
                f,
                "column '{column}': N = {arw_deg_per_sqrt_h:.3e} deg/sqrt(h) is far below any MEMS gyro's (0.1 .. 10): if the rates are in rad/s they were read as deg/s; give their unit as rad/s"
            ),
        }
    }
}

/// What happens while a log is characterized, for a front end that shows progress.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum Progress<'a> {
    /// A warning, as it is found (also kept in [`LogNoise::warnings`]).
    Warning(&'a LogWarning),
    /// One column is being read (one axis at a time).
    Reading {
        /// The column.
        column: &'a str,
    },
    /// The axes are read; their fits begin.
    Read {
        /// Axes read.
        axes: usize,
        /// Samples per axis.
        samples: usize,
        /// Sample rate, Hz.
        rate_hz: f64,
    },
    /// A bootstrap begins.
    Bootstrap {
        /// The column.
        column: &'a str,
        /// Replicates.
        replicates: usize,
    },
    /// An axis is done.
    Done {
        /// The column.
        column: &'a str,
        /// Its samples.
        samples: usize,
    },
}

/// A characterized log.
#[derive(Clone, Debug)]
pub struct LogNoise {
    /// Sample rate, Hz.
    pub rate_hz: f64,
    /// The rates' unit as the file or the options said (`None`: deg/s assumed).
    pub rate_unit: Option<RateUnit>,
    /// The temperature column's summary (`None` without one).
    pub temperature: Option<TemperatureSummary>,
    /// Every warning, in the order found.
    pub warnings: Vec<LogWarning>,
    /// The axes, in column order.
    pub axes: Vec<FittedAxis>,
}

/// Why a log could not be characterized.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum LogError {
    /// The file could not be read (with file:line:column).
    Input(InputError),
    /// An axis could not be fitted.
    Fit {
        /// The column.
        column: String,
        /// Why.
        error: FitError,
    },
    /// The bootstrap of an axis failed.
    Bootstrap {
        /// The column.
        column: String,
        /// Why.
        error: FitError,
    },
    /// Fewer bootstrap replicates than [`MIN_BOOTSTRAP`].
    TooFewReplicates {
        /// Replicates asked.
        replicates: usize,
    },
}

impl std::fmt::Display for LogError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            LogError::Input(e) => e.fmt(f),
            LogError::Fit { column, error } => write!(f, "column '{column}': {error}"),
            LogError::Bootstrap { column, error } => {
                write!(f, "column '{column}': bootstrap: {error}")
            }
            LogError::TooFewReplicates { replicates } => write!(
                f,
                "the bootstrap needs at least {MIN_BOOTSTRAP} replicates for a usable spread, got {replicates}"
            ),
        }
    }
}

impl std::error::Error for LogError {}

impl From<InputError> for LogError {
    fn from(e: InputError) -> Self {
        LogError::Input(e)
    }
}

/// The log at `path` characterized axis by axis ([`characterize_with`]), with the
/// temperature summary and the warnings; `progress` hears of each step as it happens (from
/// the axes' threads too).
pub fn characterize_log(
    path: &Path,
    opts: &LogOptions,
    progress: &(dyn Fn(Progress<'_>) + Sync),
) -> Result<LogNoise, LogError> {
    if opts.bootstrap > 0 && opts.bootstrap < MIN_BOOTSTRAP {
        return Err(LogError::TooFewReplicates {
            replicates: opts.bootstrap,
        });
    }
    let size = std::fs::metadata(path).map_or(0, |m| m.len());
    let one_at_a_time = Format::of(path) == Format::SessionCsv
        && (opts.one_axis_at_a_time || size > AXIS_AT_A_TIME_BYTES);
    let mut warnings = Vec::new();
    let mut log = if one_at_a_time {
        axis_at_a_time(path, opts, progress, &mut warnings)?
    } else {
        all_axes(path, opts, progress, &mut warnings)?
    };
    if log.rate_unit.is_none_or(|u| u == RateUnit::Dps) {
        for a in &log.axes {
            if let Some(n) = a
                .fit
                .get(Term::AngleRandomWalk)
                .value
                .filter(|&n| n < IMPLAUSIBLE_ARW_DEG_PER_SQRT_H)
            {
                let w = LogWarning::ImplausibleArw {
                    column: a.column.clone(),
                    arw_deg_per_sqrt_h: n,
                };
                warn(progress, &mut warnings, w);
            }
        }
    }
    log.warnings = warnings;
    Ok(log)
}

/// A warning told to `progress` as it is found, and kept.
fn warn(progress: &(dyn Fn(Progress<'_>) + Sync), warnings: &mut Vec<LogWarning>, w: LogWarning) {
    progress(Progress::Warning(&w));
    warnings.push(w);
}

/// The reader's warnings and the temperature summary of a dataset just read.
fn after_read(
    ds: &mut gyrocal_io::Dataset,
    progress: &(dyn Fn(Progress<'_>) + Sync),
    warnings: &mut Vec<LogWarning>,
) -> Option<TemperatureSummary> {
    for w in std::mem::take(&mut ds.warnings) {
        warn(progress, warnings, LogWarning::Read(w));
    }
    let t = ds.temp_c.take().as_deref().and_then(summarize);
    if let Some(w) = t.as_ref().and_then(|t| t.warning.clone()) {
        warn(progress, warnings, LogWarning::Temperature(w));
    }
    t
}

/// Every axis read at once and fitted on its own thread.
fn all_axes(
    path: &Path,
    opts: &LogOptions,
    progress: &(dyn Fn(Progress<'_>) + Sync),
    warnings: &mut Vec<LogWarning>,
) -> Result<LogNoise, LogError> {
    let mut ds = read(path, &opts.read)?;
    let temperature = after_read(&mut ds, progress, warnings);
    read_done(&ds, progress);
    for s in &ds.series {
        if let Some(w) = missing(s) {
            warn(progress, warnings, w);
        }
    }
    let (rate_hz, rate_unit) = (ds.rate_hz, ds.rate_unit);
    // one thread per axis: each fit is independent and takes about a second on a long log
    let results: Vec<Result<FittedAxis, LogError>> = std::thread::scope(|sc| {
        let handles: Vec<_> = ds
            .series
            .into_iter()
            .enumerate()
            .map(|(k, s)| {
                sc.spawn(move || {
                    gyrocal_stats::same_float_environment();
                    fit_axis(s, rate_hz, k, opts, progress)
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().unwrap_or_else(|e| std::panic::resume_unwind(e)))
            .collect()
    });
    Ok(LogNoise {
        rate_hz,
        rate_unit,
        temperature,
        warnings: Vec::new(),
        axes: results.into_iter().collect::<Result<_, _>>()?,
    })
}

/// Each axis read and fitted in turn (the file read once per axis), so that memory holds
/// one axis.
fn axis_at_a_time(
    path: &Path,
    opts: &LogOptions,
    progress: &(dyn Fn(Progress<'_>) + Sync),
    warnings: &mut Vec<LogWarning>,
) -> Result<LogNoise, LogError> {
    let columns: Vec<String> = if opts.read.columns.is_empty() {
        gyrocal_io::DEFAULT_RATE_COLUMNS
            .iter()
            .map(|c| c.to_string())
            .collect()
    } else {
        opts.read.columns.clone()
    };
    let mut out: Option<LogNoise> = None;
    for (k, column) in columns.iter().enumerate() {
        progress(Progress::Reading { column });
        let mut ds = read(
            path,
            &ReadOptions {
                columns: vec![column.clone()],
                ..opts.read.clone()
            },
        )?;
        let log = match out.as_mut() {
            Some(log) => {
                ds.warnings.clear();
                ds.temp_c = None;
                log
            }
            None => {
                let temperature = after_read(&mut ds, progress, warnings);
                out.insert(LogNoise {
                    rate_hz: ds.rate_hz,
                    rate_unit: ds.rate_unit,
                    temperature,
                    warnings: Vec::new(),
                    axes: Vec::new(),
                })
            }
        };
        read_done(&ds, progress);
        for s in ds.series {
            if let Some(w) = missing(&s) {
                warn(progress, warnings, w);
            }
            log.axes.push(fit_axis(s, ds.rate_hz, k, opts, progress)?);
        }
    }
    Ok(out.expect("DEFAULT_RATE_COLUMNS is not empty"))
}

fn read_done(ds: &gyrocal_io::Dataset, progress: &(dyn Fn(Progress<'_>) + Sync)) {
    progress(Progress::Read {
        axes: ds.series.len(),
        samples: ds.series.first().map_or(0, |s| s.values.len()),
        rate_hz: ds.rate_hz,
    });
}

/// The warning for a column with missing samples.
fn missing(s: &Series) -> Option<LogWarning> {
    let missing = s.values.iter().filter(|v| !v.is_finite()).count();
    (missing > 0).then(|| LogWarning::Missing {
        column: s.column.clone(),
        missing,
        samples: s.values.len(),
    })
}

/// One axis characterized (its values become the phase), with the bootstrap if asked.
fn fit_axis(
    s: Series,
    rate_hz: f64,
    k: usize,
    opts: &LogOptions,
    progress: &(dyn Fn(Progress<'_>) + Sync),
) -> Result<FittedAxis, LogError> {
    let samples = s.values.len();
    let column = s.column;
    let (rows, mut fit) =
        characterize_with(s.values, rate_hz, &opts.settings).map_err(|error| LogError::Fit {
            column: column.clone(),
            error,
        })?;
    if opts.bootstrap > 0 {
        progress(Progress::Bootstrap {
            column: &column,
            replicates: opts.bootstrap,
        });
        bootstrap_stderr(
            &mut fit,
            samples,
            rate_hz,
            opts.bootstrap,
            0xB007 + k as u64,
        )
        .map_err(|error| LogError::Bootstrap {
            column: column.clone(),
            error,
        })?;
    }
    progress(Progress::Done {
        column: &column,
        samples,
    });
    Ok(FittedAxis {
        column,
        samples,
        rows,
        fit,
    })
}
