//! `gyrocal allan`: Allan-family deviations with noise identification and intervals.

use crate::units::{dev_unit, unit_token};
use anyhow::{bail, Context, Result};
use clap::Args;
use gyrocal_io::{read, Dataset, ReadOptions};
use gyrocal_plot::{Axis, Figure, Series as PlotSeries};
use gyrocal_stats::mem::F64Buf;
use gyrocal_stats::{
    analyze_series, averaging_factors, noise_name, Row, SeriesData, SeriesSpec, Stat, TauSpec,
};
use serde::Serialize;
use std::borrow::Cow;
use std::io::Write;
use std::path::{Path, PathBuf};

const AFTER_HELP: &str = "\
Examples:
  # overlapping ADEV of gx/gy/gz at octave taus
  gyrocal allan static_25c.csv
  gyrocal allan static_25c.csv --stat mdev --taus decade --json mdev.json --plot mdev.svg
  gyrocal allan long.npy --rate 100 --taus 0.1,1,10,100
  gyrocal allan PHASE.DAT --phase --rate 1 --stat totdev

Input: a session CSV (time_s, gx_dps, gy_dps, gz_dps, temp_c; rate from the median
time_s spacing), plain text (.txt/.dat, one value per line) or NumPy .npy (--rate needed).
Values are rates in deg/s unless --phase says they are angles in deg.
Rate data become angle as x = [0, cumsum(y - mean(y)) * tau0] (Stable32, allantools).

Exit status: 0 ok, 1 bad input (the message names file, line and column), 2 usage error.";

/// The help's end: the examples, then every statistic from its specification.
fn after_help() -> String {
    let mut s = String::from("Statistics (--stat; units for rates in deg/s):\n");
    for st in Stat::ALL {
        let spec = st.spec();
        let unit = if spec.time_domain { "deg" } else { "deg/s" };
        s.push_str(&format!("  {:<8} {} [{unit}]\n", spec.name, spec.help));
    }
    format!("{AFTER_HELP}\n\n{s}")
}

/// Allan-family deviations (ADEV, OADEV, MDEV, Hadamard, total, Theo1, MTIE…) with
/// noise identification and confidence intervals.
#[derive(Args, Debug)]
#[command(after_help = after_help())]
pub struct AllanArgs {
    /// Data file: session CSV, .txt/.dat (one value per line) or .npy.
    pub file: PathBuf,
    /// Statistic.
    #[arg(long, default_value = "oadev")]
    pub stat: Stat,
    /// Averaging times: octave, decade, all, or a comma-separated list in seconds.
    #[arg(long, default_value = "octave", allow_hyphen_values = true)]
    pub taus: TauSpec,
    /// Sample rate in Hz (required for .npy; overrides the CSV's time_s spacing).
    #[arg(long, value_name = "HZ", allow_hyphen_values = true, value_parser = crate::units::parse_rate_hz)]
    pub rate: Option<f64>,
    /// The values are angle ("phase") data in deg, not rate data in deg/s.
    #[arg(long)]
    pub phase: bool,
    /// Column to analyse (repeatable; default gx_dps, gy_dps, gz_dps; a 0-based index for .npy).
    #[arg(long = "column", value_name = "NAME")]
    pub columns: Vec<String>,
    /// Columns, units and separators of the file.
    #[command(flatten)]
    pub input: crate::input::InputArgs,
    /// Confidence level of the intervals (0.683 = one sigma, Stable32's default).
    #[arg(long = "ci", value_name = "LEVEL", default_value_t = gyrocal_stats::DEFAULT_CI_LEVEL, allow_hyphen_values = true, value_parser = crate::units::parse_ci_level)]
    pub ci_level: f64,
    /// Accept NaN and time gaps: gap-tolerant ADEV/OADEV (pairs of means without a missing
    /// sample, as allantools' gradev), the noise type and interval from the longest unbroken
    /// stretch; the same rule as `gyrocal noise`.
    #[arg(long)]
    pub allow_gaps: bool,
    /// Write the results as JSON ("-" for stdout).
    #[arg(long, value_name = "PATH")]
    pub json: Option<PathBuf>,
    /// Write the results as CSV.
    #[arg(long, value_name = "PATH")]
    pub csv: Option<PathBuf>,
    /// Stream a 1-D int16/int32 .npy from disk instead of loading it (oadev only; automatic
    /// above 4e7 samples): memory stays small for logs of 1e9 samples.
    #[arg(long)]
    pub stream: bool,
    /// Write a log-log plot (.svg or .png)
    #[arg(long, value_name = "PATH")]
    pub plot: Option<PathBuf>,
}

/// One analysed series, as written to JSON.
#[derive(Serialize, Debug)]
pub struct SeriesOut {
    pub column: String,
    pub unit: String,
    pub samples: usize,
    pub missing_samples: usize,
    pub m: Vec<usize>,
    pub tau_s: Vec<f64>,
    pub dev: Vec<f64>,
    pub n: Vec<usize>,
    pub alpha: Vec<Option<i32>>,
    pub noise_type: Vec<Option<&'static str>>,
    pub edf: Vec<Option<f64>>,
    pub ci_low: Vec<Option<f64>>,
    pub ci_high: Vec<Option<f64>>,
}

#[derive(Serialize, Debug)]
pub struct AllanOut {
    /// The statistic, written as its name ("oadev").
    #[serde(serialize_with = "stat_name")]
    pub stat: Stat,
    pub rate_hz: f64,
    pub ci_level: f64,
    pub input: String,
    pub data_type: &'static str,
    /// The log's temperature and the drift warning (null without a temp_c column).
    pub temperature: Option<crate::temperature::TemperatureSummary>,
    pub series: Vec<SeriesOut>,
}

pub fn run(a: AllanArgs) -> Result<()> {
    gyrocal_stats::start_threads();
    let spec = a.taus.clone();
    let rate_hz = a.rate;
    if a.allow_gaps && !matches!(a.stat, Stat::Adev | Stat::Oadev) {
        bail!("--allow-gaps supports --stat adev and oadev only (the gap-tolerant estimator of allantools' gradev)");
    }
    let opts = a.input.options(ReadOptions {
        rate_hz,
        columns: a.columns.clone(),
        allow_gaps: a.allow_gaps,
        ..ReadOptions::default()
    })?;
    let out = match try_stream(&a, &spec, rate_hz)? {
        Some(out) => out,
        None => match mapped_rate_phase(&a, &opts) {
            Some((ds, phase)) => compute(&a, ds, &spec, Some(phase))?,
            None => {
                let ds = read(&a.file, &opts)?;
                for w in &ds.warnings {
                    eprintln!("gyrocal: warning: {w}");
                }
                compute(&a, ds, &spec, None)?
            }
        },
    };
    let json_to_stdout = a.json.as_deref().is_some_and(|p| p.as_os_str() == "-");
    let json_path = a.json.as_ref().filter(|_| !json_to_stdout);
    let json_text = || -> Result<String> { Ok(serde_json::to_string_pretty(&out)? + "\n") };
    let write_json = |p: &PathBuf| -> Result<()> {
        std::fs::write(p, json_text()?).with_context(|| format!("cannot write {}", p.display()))
    };
    // the outputs are independent: a long JSON file is written while the rest is (a
    // short one takes less time than starting the thread)
    let long = out.series.iter().map(|s| s.tau_s.len()).sum::<usize>() > LONG_TABLE_ROWS;
    std::thread::scope(|s| -> Result<()> {
        let json_file = json_path
            .filter(|_| long)
            .map(|p| s.spawn(move || write_json(p)));
        if let Some(p) = json_path.filter(|_| !long) {
            write_json(p)?;
        }
        if json_to_stdout {
            std::io::stdout().write_all(json_text()?.as_bytes())?;
        }
        if let Some(p) = &a.csv {
            std::fs::write(p, to_csv(&out))
                .with_context(|| format!("cannot write {}", p.display()))?;
        }
        if let Some(p) = &a.plot {
            write_plot(p, &out)?;
        }
        if !json_to_stdout {
            print_table(&out)?;
        }
        match json_file.map(|h| h.join()) {
            Some(Ok(r)) => r,
            Some(Err(_)) => bail!("writing the JSON output failed"),
            None => Ok(()),
        }
    })
}

/// The phase of a plain float64 `.npy` of rates, formed straight from the mapped file (no
/// f64 copy of the rates first), with a one-series [`Dataset`] that stands for it. `None`
/// for every other input, and for a file with a NaN or infinity, so that the ordinary
/// reader reports it.
fn mapped_rate_phase(a: &AllanArgs, opts: &ReadOptions) -> Option<(Dataset, F64Buf)> {
    if a.phase {
        return None;
    }
    let (arr, rate_hz) = gyrocal_io::npy_rate_view(&a.file, opts)?;
    let phase = gyrocal_stats::rate_to_phase_finite(arr.f64_view()?, rate_hz)?;
    let ds = Dataset {
        rate_hz,
        series: vec![gyrocal_io::Series {
            column: "column 0".into(),
            values: Vec::new(),
        }],
        temp_c: None,
        missing: 0,
        rate_unit: None,
        warnings: Vec::new(),
    };
    Some((ds, phase))
}

/// The statistic for every series of `ds`; `ready` is the phase of its one series when
/// [`mapped_rate_phase`] formed it already.
fn compute(
    a: &AllanArgs,
    mut ds: Dataset,
    spec: &TauSpec,
    mut ready: Option<F64Buf>,
) -> Result<AllanOut> {
    let mut series = Vec::new();
    let rate_hz = ds.rate_hz;
    let how = SeriesSpec {
        stat: a.stat,
        rate_hz,
        ci_level: a.ci_level,
        allow_gaps: a.allow_gaps,
    };
    for s in &mut ds.series {
        // the values become the phase in place: a long log is held once
        let values = Cow::Owned(std::mem::take(&mut s.values));
        let data = match ready.take() {
            Some(p) => SeriesData::RatePhase(p),
            None if a.phase => SeriesData::Phase(values),
            None => SeriesData::Rate(values),
        };
        let n_phase = data.phase_points();
        let ms = averaging_factors(a.stat, spec, n_phase, rate_hz);
        let done = analyze_series(data, &how, &ms)
            .with_context(|| format!("{}: column '{}'", a.file.display(), s.column))?;
        // the process ends soon after; handing a long log's pages back to the kernel one
        // by one costs more than exiting with them (0.5 ms per 8 MB here)
        std::mem::forget(done.phase);
        let (rows, n_values, missing) = (done.rows, done.samples, done.missing);
        check_taus(a, spec, rate_hz, n_phase, &ms, &rows)?;
        if missing > 0 {
            eprintln!(
                "gyrocal: warning: {}: column '{}': {missing} of {n_values} samples missing; gap-tolerant {}, noise types and intervals from the longest unbroken stretch (as gyrocal noise)",
                a.file.display(),
                s.column,
                a.stat
            );
        }
        let unit = dev_unit(&s.column, ds.rate_unit.is_some(), a.phase, a.stat);
        series.push(series_out(&s.column, unit, n_values, missing, &rows));
    }
    let temperature = crate::temperature::check(&a.file, ds.temp_c.as_deref());
    Ok(AllanOut {
        stat: a.stat,
        rate_hz: ds.rate_hz,
        ci_level: a.ci_level,
        input: a.file.display().to_string(),
        data_type: if a.phase { "phase" } else { "rate" },
        temperature,
        series,
    })
}

fn series_out(column: &str, unit: &str, samples: usize, missing: usize, rows: &[Row]) -> SeriesOut {
    SeriesOut {
        column: column.to_string(),
        unit: unit.to_string(),
        samples,
        missing_samples: missing,
        m: rows.iter().map(|r| r.m).collect(),
        tau_s: rows.iter().map(|r| r.tau_s).collect(),
        dev: rows.iter().map(|r| r.dev).collect(),
        n: rows.iter().map(|r| r.n).collect(),
        alpha: rows.iter().map(|r| r.noise.map(|n| n.alpha)).collect(),
        noise_type: rows
            .iter()
            .map(|r| r.noise.map(|n| noise_name(n.alpha)))
            .collect(),
        edf: rows.iter().map(|r| r.edf).collect(),
        ci_low: rows.iter().map(|r| r.ci_low).collect(),
        ci_high: rows.iter().map(|r| r.ci_high).collect(),
    }
}

/// Above this many samples an integer `.npy` is streamed for OADEV instead of loaded (as
/// f64 phase it would take 16 bytes a sample).
pub const STREAM_MIN_SAMPLES: usize = 40_000_000;

struct Counts(gyrocal_io::NpyCounts);

impl gyrocal_stats::stream::CountSource for Counts {
    fn len(&self) -> usize {
        self.0.len()
    }
    fn read(&self, start: usize, out: &mut [i64]) -> std::io::Result<usize> {
        self.0.read(start, out)
    }
}

/// OADEV of a large integer `.npy` streamed from disk (`None` when the file does not
/// qualify and the ordinary path should run).
fn try_stream(a: &AllanArgs, spec: &TauSpec, rate_hz: Option<f64>) -> Result<Option<AllanOut>> {
    if gyrocal_io::Format::of(&a.file) != gyrocal_io::Format::Npy
        || a.phase
        || a.allow_gaps
        || a.columns.len() > 1
        || a.input.rate_unit.is_some()
    {
        if a.stream {
            bail!("--stream needs a 1-D int16/int32 .npy of rate counts, --stat oadev, no --phase or --allow-gaps");
        }
        return Ok(None);
    }
    let counts = match gyrocal_io::NpyCounts::open(&a.file)? {
        gyrocal_io::Streamable::Counts(c) => c,
        gyrocal_io::Streamable::Not(why) if a.stream => {
            bail!("{}: cannot stream {why}", a.file.display())
        }
        gyrocal_io::Streamable::Not(_) => return Ok(None),
    };
    if !(a.stream || counts.len() >= STREAM_MIN_SAMPLES) {
        return Ok(None);
    }
    if a.stat != Stat::Oadev {
        bail!(
            "{}: {} samples are streamed from disk, which supports --stat oadev only (as f64 phase they would need {:.1} GB)",
            a.file.display(),
            counts.len(),
            counts.len() as f64 * 16.0 / 1e9
        );
    }
    let Some(rate) = rate_hz else {
        bail!("{}: a .npy file needs --rate HZ", a.file.display());
    };
    let n = counts.len();
    if n < 2 {
        bail!("{}: {n} sample(s); at least 2 are needed", a.file.display());
    }
    let ms = averaging_factors(Stat::Oadev, spec, n + 1, rate);
    let rows = gyrocal_stats::stream::oadev_counts(&Counts(counts), rate, &ms, a.ci_level)
        .with_context(|| format!("{}: read failed", a.file.display()))?;
    if rows.is_empty() {
        bail!("{}: data too short for oadev", a.file.display());
    }
    eprintln!(
        "gyrocal: {}: {n} integer samples streamed from disk (oadev)",
        a.file.display()
    );
    Ok(Some(AllanOut {
        stat: Stat::Oadev,
        rate_hz: rate,
        ci_level: a.ci_level,
        input: a.file.display().to_string(),
        data_type: "rate",
        temperature: None,
        series: vec![series_out("column 0", "input rate units", n, 0, &rows)],
    }))
}

/// Explicitly requested τ must all be computable; an automatic list must give something.
fn check_taus(
    a: &AllanArgs,
    spec: &TauSpec,
    rate_hz: f64,
    n_phase: usize,
    ms: &[usize],
    rows: &[Row],
) -> Result<()> {
    let file = a.file.display();
    let samples = if a.phase { n_phase } else { n_phase - 1 };
    if let TauSpec::List(taus) = spec {
        for &tau in taus {
            let m = (tau * rate_hz).round_ties_even();
            if m < 1.0 {
                bail!(
                    "{file}: tau {tau} s is shorter than the sample interval {} s (rate {} Hz)",
                    1.0 / rate_hz,
                    rate_hz
                );
            }
            let m = m as usize;
            if !ms.contains(&m) || !rows.iter().any(|r| r.m == m) {
                bail!(
                    "{file}: data too short for tau {tau} s with {}: {samples} samples ({:.6} s at {} Hz); {}",
                    a.stat,
                    samples as f64 / rate_hz,
                    rate_hz,
                    needs(a.stat, m)
                );
            }
        }
    } else if rows.is_empty() {
        bail!("{file}: data too short for {}: {samples} samples give no averaging time with at least 2 terms", a.stat);
    }
    Ok(())
}

fn needs(stat: Stat, m: usize) -> String {
    let spec = stat.spec();
    if spec.even_m_only && m % 2 == 1 {
        return format!("{stat} needs an even averaging factor (m = {m})");
    }
    let phase_pts = spec.min_points(m);
    format!(
        "m = {m} needs at least {} phase points ({} rate samples)",
        phase_pts,
        phase_pts - 1
    )
}

fn fmt_opt(v: Option<f64>) -> String {
    v.map_or_else(|| "-".to_string(), |x| format!("{x:.4e}"))
}

/// Rows from which the outputs are formatted on a second thread.
const LONG_TABLE_ROWS: usize = 2000;

fn print_table(out: &AllanOut) -> Result<()> {
    let stdout = std::io::stdout();
    let mut w = std::io::BufWriter::new(stdout.lock());
    for s in &out.series {
        writeln!(
            w,
            "# {} of {} ({}), {} samples at {} Hz, {:.1} % confidence intervals",
            out.stat,
            s.column,
            s.unit,
            s.samples,
            out.rate_hz,
            out.ci_level * 100.0
        )?;
        writeln!(
            w,
            "{:>12} {:>12} {:>12} {:>12} {:>10} {:>6} {:>6}",
            "tau_s", "dev", "ci_low", "ci_high", "n", "alpha", "noise"
        )?;
        // a long table (--taus all) is formatted in two halves at once
        let rows = s.tau_s.len();
        let (head, tail) = std::thread::scope(|sc| {
            let tail = (rows > LONG_TABLE_ROWS).then(|| sc.spawn(|| table_rows(s, rows / 2..rows)));
            let head = table_rows(s, 0..if tail.is_some() { rows / 2 } else { rows });
            (head, tail.map(|h| h.join()))
        });
        w.write_all(head.as_bytes())?;
        match tail {
            Some(Ok(t)) => w.write_all(t.as_bytes())?,
            Some(Err(_)) => bail!("formatting the table failed"),
            None => {}
        }
        writeln!(w)?;
    }
    w.flush()?;
    Ok(())
}

/// Rows `range` of a series' table, one line each.
fn table_rows(s: &SeriesOut, range: std::ops::Range<usize>) -> String {
    use std::fmt::Write as _;
    let mut t = String::with_capacity(range.len() * 80);
    for i in range {
        // (writing to a String cannot fail)
        let _ = writeln!(
            t,
            "{:>12.6} {:>12.4e} {:>12} {:>12} {:>10} {:>6} {:>6}",
            s.tau_s[i],
            s.dev[i],
            fmt_opt(s.ci_low[i]),
            fmt_opt(s.ci_high[i]),
            s.n[i],
            s.alpha[i].map_or("-".into(), |a| a.to_string()),
            s.noise_type[i].unwrap_or("-").replace(' ', "")
        );
    }
    t
}

fn to_csv(out: &AllanOut) -> String {
    let tok = out.series.first().map_or("units", |s| unit_token(&s.unit));
    let mut o = format!("column,tau_s,m,dev_{tok},ci_low_{tok},ci_high_{tok},n,alpha,edf\n");
    let opt = |v: Option<f64>| v.map_or(String::new(), |x| format!("{x:e}"));
    for s in &out.series {
        for i in 0..s.tau_s.len() {
            o.push_str(&format!(
                "{},{},{},{:e},{},{},{},{},{}\n",
                s.column,
                s.tau_s[i],
                s.m[i],
                s.dev[i],
                opt(s.ci_low[i]),
                opt(s.ci_high[i]),
                s.n[i],
                s.alpha[i].map_or(String::new(), |a| a.to_string()),
                opt(s.edf[i])
            ));
        }
    }
    o
}

fn stat_name<S: serde::Serializer>(stat: &Stat, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_str(stat.name())
}

fn write_plot(path: &Path, out: &AllanOut) -> Result<()> {
    let unit = out
        .series
        .first()
        .map_or("input units", |s| s.unit.as_str());
    let title = out.stat.spec().title;
    let mut fig = Figure::new(
        &format!("{title} ({}, {} Hz)", out.input, out.rate_hz),
        Axis::log("averaging time τ (s)"),
        Axis::log(&format!("{title} ({unit})")),
    );
    for s in &out.series {
        let pts: Vec<(f64, f64)> = s.tau_s.iter().copied().zip(s.dev.iter().copied()).collect();
        let bars: Option<Vec<(f64, f64)>> = if s.ci_low.iter().any(Option::is_some) {
            Some(
                s.ci_low
                    .iter()
                    .zip(&s.ci_high)
                    .zip(&s.dev)
                    .map(|((l, h), d)| (l.unwrap_or(*d), h.unwrap_or(*d)))
                    .collect(),
            )
        } else {
            None
        };
        fig.series.push(PlotSeries::measured(&s.column, pts, bars));
    }
    gyrocal_plot::png::save_figure(path, &fig, 720, 480).map_err(|e| anyhow::anyhow!("--plot {e}"))
}
