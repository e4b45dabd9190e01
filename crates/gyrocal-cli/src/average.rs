//! `gyrocal average`: the lab procedure's moving-average "circular queue" applied to a log.

use anyhow::{bail, Context, Result};
use clap::Args;
use gyrocal_filter::MovingAverage;
use gyrocal_io::{read, ReadOptions};
use std::path::PathBuf;

/// Largest window, samples (65536: 512 KiB of f64 on the stack).
pub const MAX_WINDOW: usize = 1 << 16;

const AFTER_HELP: &str = "\
Examples:
  # the lab procedure's 10 s window
  gyrocal average static_25c.csv --window-s 10 --out static_25c_avg.csv
  gyrocal average static_25c.csv --window-samples 100 --out avg.csv

Each output row is the mean of the last N samples (fewer while the queue fills), the same
no_std filter the firmware runs. Output: time_s, the averaged columns, temp_c. Rows lost
from the capture (a time gap) restart the queue after the gap and have no output row.";

/// Moving average of the last N samples of each rate column.
#[derive(Args, Debug)]
#[command(after_help = AFTER_HELP)]
pub struct AverageArgs {
    /// Session CSV.
    pub file: PathBuf,
    /// Window in seconds (rounded to samples at the log's rate).
    #[arg(
        long,
        value_name = "S",
        conflicts_with = "window_samples",
        required_unless_present = "window_samples",
        allow_hyphen_values = true,
        value_parser = crate::units::parse_positive_s
    )]
    pub window_s: Option<f64>,
    /// Window in samples.
    #[arg(long, value_name = "N", allow_hyphen_values = true, value_parser = crate::units::parse_window_samples)]
    pub window_samples: Option<usize>,
    /// Output CSV.
    #[arg(long, value_name = "OUT.csv")]
    pub out: PathBuf,
    /// Columns to average (default gx_dps, gy_dps, gz_dps).
    #[arg(long = "column", value_name = "NAME")]
    pub columns: Vec<String>,
    /// Columns, units and separators of the file.
    #[command(flatten)]
    pub input: crate::input::InputArgs,
}

pub fn run(a: AverageArgs) -> Result<()> {
    let opts = a.input.options(ReadOptions {
        columns: a.columns.clone(),
        allow_time_gaps: true,
        ..ReadOptions::default()
    })?;
    let ds = read(&a.file, &opts)?;
    for w in &ds.warnings {
        eprintln!("gyrocal: warning: {w}");
    }
    let window = match (a.window_s, a.window_samples) {
        (_, Some(n)) => n,
        (Some(s), None) => (s * ds.rate_hz).round().max(1.0) as usize,
        (None, None) => bail!("give --window-s or --window-samples"),
    };
    if window == 0 || window > MAX_WINDOW {
        bail!("the window must be 1..={MAX_WINDOW} samples, got {window}");
    }
    let n = ds.series[0].values.len();
    if window > n {
        bail!(
            "{}: the window of {window} samples is longer than the log ({n} samples)",
            a.file.display()
        );
    }
    // a sample lost in a time gap restarts every queue: a mean spans contiguous samples only
    let lost: Vec<bool> = (0..n)
        .map(|k| ds.series.iter().any(|s| !s.values[k].is_finite()))
        .collect();
    let gaps = (0..n)
        .filter(|&k| lost[k] && (k == 0 || !lost[k - 1]))
        .count();
    let mut filtered: Vec<Vec<f64>> = Vec::with_capacity(ds.series.len());
    for s in &ds.series {
        let mut f: MovingAverage<f64, MAX_WINDOW> =
            MovingAverage::new(window).map_err(|e| anyhow::anyhow!("{e}"))?;
        filtered.push(
            s.values
                .iter()
                .zip(&lost)
                .map(|(&v, &gone)| {
                    if gone {
                        f.reset();
                        f64::NAN
                    } else {
                        f.push(v)
                    }
                })
                .collect(),
        );
    }
    let format = gyrocal_io::SessionFormat {
        seq: false,
        time_decimals: gyrocal_io::time_decimals(ds.rate_hz),
        rate_columns: ds.series.iter().map(|s| s.column.clone()).collect(),
        temp: ds.temp_c.is_some(),
        temp_decimals: None,
    };
    let metadata = [format!(
        "gyrocal {} average of {}: moving mean of the last {window} samples ({} s at {} Hz)",
        env!("CARGO_PKG_VERSION"),
        a.file.display(),
        window as f64 / ds.rate_hz,
        ds.rate_hz
    )];
    let cannot_write = || format!("{}: cannot write", a.out.display());
    let mut w = gyrocal_io::SessionWriter::new(crate::create_file(&a.out)?, format, &metadata)
        .with_context(cannot_write)?;
    let mut rates = vec![0.0; filtered.len()];
    for k in (0..n).filter(|&k| !lost[k]) {
        for (r, f) in rates.iter_mut().zip(&filtered) {
            *r = f[k];
        }
        let temp = ds.temp_c.as_ref().map(|t| t[k]);
        w.row(k as u64, k as f64 / ds.rate_hz, &rates, temp)
            .with_context(cannot_write)?;
    }
    w.finish().with_context(cannot_write)?;
    let rows = lost.iter().filter(|l| !**l).count();
    eprintln!(
        "gyrocal: wrote {} ({rows} rows, window {window} samples = {} s{})",
        a.out.display(),
        window as f64 / ds.rate_hz,
        if gaps > 0 {
            format!("; the queue restarted after {gaps} time gap(s)")
        } else {
            String::new()
        }
    );
    Ok(())
}
