//! `gyrocal noise`: IEEE-952 noise terms per axis, the averaging window, Kalibr export.

use crate::write_text;
use anyhow::{bail, Result};
use clap::Args;
use gyrocal_io::ReadOptions;
use gyrocal_noise::log::{characterize_log, LogError, LogOptions, LogWarning, Progress};
use gyrocal_noise::record::{series_out, NoiseFile};
use gyrocal_noise::{NoiseFit, Settings, Term, TERMS};
use gyrocal_plot::Figure;
use gyrocal_stats::Row;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

const AFTER_HELP: &str = "\
Examples:
  # the three axes of a long static log, with JSON, a Kalibr file and a plot
  gyrocal noise static_long.csv --json noise.json --kalibr imu.yaml --plot noise.svg
  # a raw .npy of one axis at 100 Hz
  gyrocal noise gx.npy --rate 100
  # a curve another tool wrote (tau, then one deviation column per axis, in deg/h)
  gyrocal noise --curve allan.csv --units deg/h --column gx --column gy --column gz

Fits the overlapping Allan variance (octave taus) with the IEEE-952 terms
3Q^2/tau^2 + N^2/tau + (2 ln2/pi) B^2 + K^2 tau/3 + R^2 tau^2/2 and up to two first-order
Gauss-Markov terms sigma^2 (T/tau)^2 (2tau/T - 3 + 4e^(-tau/T) - e^(-2tau/T)), by
non-negative least squares with weights from the intervals' EDF plus a model-error variance
(a real sensor's misfit widens every standard error instead of dominating the fit). The
terms are chosen by AICc; the fit range is chosen from the data (the sensor's filter region
at short tau is left out) and printed. Units: N deg/sqrt(h), B deg/h, K deg/h/sqrt(h),
R deg/h^2, Q deg, Gauss-Markov sigma deg/s and correlation time s. A Gauss-Markov term
below the white-noise region (its tail there is white noise) is counted in N, one slower
than the rate-random-walk region in K, one whose bump forms the floor in B; the table
says which. A term the data cannot show is not identifiable (null in JSON) with the
reason. The classic slope read-offs are printed beside. The recommended averaging window is the tau at
the minimum of the fitted curve, with the measured deviation there. Rows lost from a
capture are missing samples (gap-tolerant estimate, count reported); a log whose temp_c
drifts over 1 degC gets a warning.";

/// Logs from this many samples print their progress.
const LONG_LOG_SAMPLES: usize = 1_000_000;

/// Noise terms (IEEE-952 Q, N, B, K, R and Gauss-Markov) with standard errors, the fit range, and the averaging window.
#[derive(Args, Debug)]
#[command(after_help = AFTER_HELP)]
pub struct NoiseArgs {
    /// A long static log: session CSV, .txt/.dat or .npy.
    #[arg(required_unless_present = "curve")]
    pub file: Option<PathBuf>,
    /// Fit an Allan deviation curve you already have instead of a log: a table of tau_s
    /// and adev, optionally ci_low/ci_high or edf (Stable32, allantools, MATLAB allanvar,
    /// imu_utils, allan_variance_ros exports).
    #[arg(long, value_name = "FILE", conflicts_with = "file")]
    pub curve: Option<PathBuf>,
    /// Unit of the curve's deviations.
    #[arg(long, value_name = "UNIT", default_value = "deg/s", requires = "curve", value_parser = ["deg/s", "deg/h", "rad/s"])]
    pub units: String,
    /// The curve's values are Allan variances (MATLAB allanvar's avar), not deviations.
    #[arg(long, requires = "curve")]
    pub curve_avar: bool,
    /// Confidence level of the curve's ci_low/ci_high (their EDF is solved from it).
    #[arg(long, value_name = "LEVEL", default_value_t = gyrocal_stats::DEFAULT_CI_LEVEL, requires = "curve", value_parser = crate::units::parse_ci_level)]
    pub curve_ci: f64,
    /// Sample rate in Hz (required for .npy; overrides the CSV's time_s spacing).
    #[arg(long, value_name = "HZ", allow_hyphen_values = true, value_parser = crate::units::parse_rate_hz)]
    pub rate: Option<f64>,
    /// Column to analyse (repeatable; default gx_dps, gy_dps, gz_dps); with --curve, the
    /// deviation column(s) of a multi-axis table (a header name or a field number).
    #[arg(long = "column", value_name = "NAME")]
    pub columns: Vec<String>,
    /// Columns, units and separators of the file.
    #[command(flatten)]
    pub input: crate::input::InputArgs,
    /// Also accept NaN values as missing samples (time gaps, rows lost from a capture, are
    /// always accepted: the gap-tolerant Allan deviation is used and the count reported).
    #[arg(long)]
    pub allow_gaps: bool,
    /// Write the results as JSON ("-" for stdout).
    #[arg(long, value_name = "PATH")]
    pub json: Option<PathBuf>,
    /// Write a Kalibr imu.yaml (gyroscope part; worst axis).
    #[arg(long, value_name = "PATH")]
    pub kalibr: Option<PathBuf>,
    /// Write the Allan deviation with the fitted terms (.svg or .png)
    #[arg(long, value_name = "PATH.svg|.png")]
    pub plot: Option<PathBuf>,
    /// Standard errors by parametric bootstrap: simulate N logs of the fitted model (same
    /// rate and length), refit each, and take the spread. Slower, but it includes the
    /// correlation between τ that the fit's covariance leaves out (it matters for K).
    #[arg(long, value_name = "N", default_value_t = 0)]
    pub bootstrap: usize,
    /// Dead reckoning's bias window: the bias is the mean of this many seconds before the
    /// rate is integrated (default: the recommended averaging window).
    #[arg(long, value_name = "S", value_parser = crate::units::parse_positive_s)]
    pub bias_window_s: Option<f64>,
    /// A calibration (cal.json of `gyrocal fit`): dead reckoning also with the bias taken
    /// from it, known to its calibrated bias's 1 sigma at --temp-c (series x, y, z in
    /// order).
    #[arg(long, value_name = "cal.json")]
    pub cal: Option<PathBuf>,
    /// The temperature for --cal's bias uncertainty, degC (default: the log's mean, or the
    /// middle of the calibrated range).
    #[arg(long, value_name = "DEGC", requires = "cal", allow_hyphen_values = true, value_parser = crate::units::parse_operating_temp_c)]
    pub temp_c: Option<f64>,
    /// The estimator of the coefficients: "allan" (weighted least squares of the Allan
    /// variance, each point by its EDF) or "gmwm" (the generalized method of wavelet
    /// moments: the same points weighted by their full covariance, on the structure the
    /// Allan fit chose)
    #[arg(long, value_name = "allan|gmwm", default_value = "allan", value_parser = |s: &str| s.parse::<gyrocal_noise::Estimator>())]
    pub estimator: gyrocal_noise::Estimator,
    /// Read and fit one axis at a time (the file read once per axis), so that memory holds
    /// one axis: automatic for session CSV files over 2 GB (a 24 h log at 1 kHz)
    #[arg(long)]
    pub one_axis_at_a_time: bool,
}

/// One fitted series: column, samples, Allan rows, fit.
type FittedSeries = (String, usize, Vec<Row>, NoiseFit);

/// EDF ν whose chi-square interval at `level` has the ratio `hi/lo` (SP 1065 eq. 45
/// inverted; the ratio falls with ν), by bisection in ln ν.
fn edf_from_interval(lo: f64, hi: f64, level: f64) -> Option<f64> {
    use gyrocal_stats::chi2::chi2_ppf;
    let target = hi / lo;
    if !(target > 1.0 && target.is_finite()) {
        return None;
    }
    let p = (1.0 - level) / 2.0;
    let ratio = |nu: f64| (chi2_ppf(1.0 - p, nu) / chi2_ppf(p, nu)).sqrt();
    let (mut a, mut b) = (0.0f64, 25.0f64);
    if ratio(b.exp()) > target {
        return Some(b.exp());
    }
    for _ in 0..80 {
        let m = 0.5 * (a + b);
        if ratio(m.exp()) > target {
            a = m;
        } else {
            b = m;
        }
    }
    Some((0.5 * (a + b)).exp())
}

/// `gyrocal noise --curve`: one curve read from a table (`column` of a multi-axis one).
fn curve_rows(a: &NoiseArgs, path: &Path, column: Option<&str>) -> Result<(Vec<Row>, f64)> {
    let mut pts = gyrocal_io::read_curve(path, column)?;
    if a.curve_avar {
        for p in &mut pts {
            p.dev = p.dev.sqrt();
            p.ci_low = p.ci_low.map(f64::sqrt);
            p.ci_high = p.ci_high.map(f64::sqrt);
        }
    }
    let to_dps = match a.units.as_str() {
        "deg/h" => 1.0 / 3600.0,
        "rad/s" => 180.0 / std::f64::consts::PI,
        _ => 1.0,
    };
    let rate = a.rate.unwrap_or(1.0 / pts[0].tau_s);
    let rows = pts
        .iter()
        .map(|p| {
            let edf = p.edf.or_else(|| {
                p.ci_low
                    .zip(p.ci_high)
                    .and_then(|(lo, hi)| edf_from_interval(lo, hi, a.curve_ci))
            });
            Row {
                m: (p.tau_s * rate).round().max(1.0) as usize,
                tau_s: p.tau_s,
                dev: p.dev * to_dps,
                n: 0,
                noise: None,
                edf,
                ci_low: p.ci_low.map(|v| v * to_dps),
                ci_high: p.ci_high.map(|v| v * to_dps),
            }
        })
        .collect();
    Ok((rows, rate))
}

pub fn run(a: NoiseArgs) -> Result<()> {
    if let Some(path) = &a.curve {
        let columns: Vec<Option<&str>> = if a.columns.is_empty() {
            vec![None]
        } else {
            a.columns.iter().map(|c| Some(c.as_str())).collect()
        };
        let mut fits = Vec::new();
        let mut rate = 0.0;
        for c in columns {
            let (rows, r) = curve_rows(&a, path, c)?;
            rate = r;
            let f = gyrocal_noise::fit_with(&rows, r, 0, a.estimator).map_err(|e| {
                anyhow::anyhow!(
                    "{}: {}{e}",
                    path.display(),
                    c.map_or(String::new(), |c| format!("column '{c}': "))
                )
            })?;
            let mut f = f;
            if let Some(tb) = a.bias_window_s {
                f.dead_reckoning = Some(f.dead_reckoning(r, None, tb));
            }
            fits.push((c.unwrap_or("curve").to_string(), 0, rows, f));
        }
        return output(
            &a,
            path,
            rate,
            "curve fit (relative least squares where the curve has no intervals)".into(),
            None,
            fits,
        );
    }
    let file = a.file.as_deref().unwrap_or(Path::new("-"));
    let opts = LogOptions {
        read: a.input.options(ReadOptions {
            rate_hz: a.rate,
            columns: a.columns.clone(),
            allow_gaps: a.allow_gaps,
            allow_time_gaps: true,
            ..ReadOptions::default()
        })?,
        settings: Settings {
            ci_level: gyrocal_stats::DEFAULT_CI_LEVEL,
            bias_window_s: a.bias_window_s,
            estimator: a.estimator,
        },
        bootstrap: a.bootstrap,
        one_axis_at_a_time: a.one_axis_at_a_time,
    };
    let t0 = std::time::Instant::now();
    let progress = |p: Progress<'_>| {
        match p {
        Progress::Warning(w) => eprintln!("gyrocal: warning: {}", warning_text(file, w)),
        Progress::Reading { column } => eprintln!(
            "gyrocal: {}: reading {column} (one axis at a time)",
            file.display()
        ),
        Progress::Read {
            axes,
            samples,
            rate_hz,
        } if samples >= LONG_LOG_SAMPLES => crate::step(
            "noise",
            &t0,
            &format!("{axes} axes of {samples} samples at {rate_hz} Hz read; Allan deviation and the noise fit"),
        ),
        Progress::Bootstrap { column, replicates } => {
            eprintln!("gyrocal: {column}: bootstrap with {replicates} simulated logs")
        }
        Progress::Done { column, samples } if samples >= LONG_LOG_SAMPLES => {
            crate::step("noise", &t0, &format!("{column} done"))
        }
        _ => {}
    }
    };
    let log = characterize_log(file, &opts, &progress).map_err(|e| log_error(file, e))?;
    let fits = log
        .axes
        .into_iter()
        .map(|x| (x.column, x.samples, x.rows, x.fit))
        .collect();
    output(
        &a,
        file,
        log.rate_hz,
        gyrocal_noise::record::stderr_method(a.bootstrap),
        log.temperature,
        fits,
    )
}

/// An error of the log's characterization in this command's words: the reader's names its
/// file and line itself, the others are named by `file`.
pub(crate) fn log_error(file: &Path, e: LogError) -> anyhow::Error {
    match e {
        LogError::Input(e) => e.into(),
        LogError::TooFewReplicates { replicates } => anyhow::anyhow!(
            "--bootstrap needs at least {} replicates for a usable spread, got {replicates}",
            gyrocal_noise::log::MIN_BOOTSTRAP
        ),
        e => anyhow::anyhow!("{}: {e}", file.display()),
    }
}

/// A warning of the log's characterization in this command's words.
pub(crate) fn warning_text(file: &Path, w: &LogWarning) -> String {
    match w {
        LogWarning::Read(w) => w.clone(),
        LogWarning::ImplausibleArw {
            column,
            arw_deg_per_sqrt_h,
        } => format!(
            "{}: column '{column}': N = {arw_deg_per_sqrt_h:.3e} deg/sqrt(h) is far below any MEMS gyro's (0.1 .. 10): if the rates are in rad/s they were read as deg/s; give --rate-unit rad/s",
            file.display()
        ),
        w => format!("{}: {w}", file.display()),
    }
}

/// Writes the JSON, Kalibr file, plot and table of fitted series.
fn output(
    a: &NoiseArgs,
    file: &Path,
    rate_hz: f64,
    stderr_method: String,
    temperature: Option<gyrocal_io::temperature::TemperatureSummary>,
    mut fits: Vec<FittedSeries>,
) -> Result<()> {
    let ci = gyrocal_stats::DEFAULT_CI_LEVEL;
    if let Some(path) = &a.cal {
        let cal = crate::cal::load_cal(path)?;
        if fits.len() != 3 {
            bail!(
                "--cal gives the bias of three axes (x, y, z); {} has {} series",
                file.display(),
                fits.len()
            );
        }
        let temp_c = match (a.temp_c, &temperature, cal.temp_range_c) {
            (Some(t), _, _) => t,
            (None, Some(t), _) => t.mean_c,
            (None, None, Some([lo, hi])) => 0.5 * (lo + hi),
            (None, None, None) => 25.0,
        };
        let sigma = cal.bias_sigma_dps(temp_c).ok_or_else(|| {
            anyhow::anyhow!(
                "{}: no covariance (method {}), so no bias uncertainty for dead reckoning; fit with --method joint",
                path.display(),
                cal.title()
            )
        })?;
        for ((_, _, _, f), s) in fits.iter_mut().zip(sigma) {
            let model = f.model.clone();
            if let Some(dr) = f.dead_reckoning.as_mut() {
                dr.with_calibrated_bias(&model, &path.display().to_string(), temp_c, s);
            }
        }
    }
    let out = NoiseFile::new(
        &file.display().to_string(),
        rate_hz,
        ci,
        stderr_method,
        temperature,
        fits.iter()
            .map(|(c, n, rows, f)| series_out(c, *n, rate_hz, rows, f))
            .collect(),
    );
    if let Some(p) = &a.json {
        write_text(p, &(serde_json::to_string_pretty(&out)? + "\n"))?;
    }
    if let Some(p) = &a.kalibr {
        write_text(p, &out.kalibr_yaml())?;
    }
    if let Some(p) = &a.plot {
        let fig = gyrocal_report::allan_figure(
            "Allan deviation and fitted noise terms",
            &fits
                .iter()
                .map(|(c, _, r, f)| (c.as_str(), r.as_slice(), f))
                .collect::<Vec<_>>(),
        );
        write_plot(p, &fig)?;
    }
    if a.json.as_deref().is_none_or(|p| p.as_os_str() != "-") {
        print!("{}", table(&out, &fits));
    }
    Ok(())
}

fn write_plot(p: &Path, fig: &Figure) -> Result<()> {
    gyrocal_plot::png::save_figure(p, fig, 900, 600).map_err(|e| anyhow::anyhow!("--plot {e}"))
}

fn fmt_term(v: Option<f64>) -> String {
    v.map_or_else(|| "-".into(), fmt_sig)
}

/// Four significant digits, plain or scientific by magnitude.
fn fmt_sig(x: f64) -> String {
    if x == 0.0 || (1e-3..1e5).contains(&x.abs()) {
        let digits = (3 - x.abs().log10().floor() as i32).clamp(0, 6) as usize;
        format!("{x:.digits$}")
    } else {
        format!("{x:.3e}")
    }
}

/// The readable table.
pub fn table(out: &NoiseFile, fits: &[FittedSeries]) -> String {
    let mut s = String::new();
    if let Some(t) = &out.temperature {
        let _ = writeln!(
            s,
            "# temperature: mean {:.2} degC, drift {:+.2} degC, range {:.2} degC{}",
            t.mean_c,
            t.drift_c,
            t.range_c,
            if t.warning.is_some() {
                " - WARNING: the long-tau terms include the thermal drift"
            } else {
                ""
            }
        );
    }
    for (o, (_, _, _, f)) in out.series.iter().zip(fits) {
        let _ = if o.samples > 0 {
            writeln!(
                s,
                "# noise terms of {} (deg/s), {} samples at {} Hz, {} OADEV points",
                o.column, o.samples, out.rate_hz, f.points
            )
        } else {
            writeln!(
                s,
                "# noise terms of {} (deg/s), from a curve of {} points",
                o.column, f.points
            )
        };
        let _ = writeln!(
            s,
            "{:<22} {:>12} {:>12}  {:<14} slope method",
            "term", "value", "stderr", "unit"
        );
        for &t in &TERMS {
            let e = f.get(t);
            let slope = match t {
                Term::AngleRandomWalk => o.slope_method.arw_deg_per_sqrt_h.map(|v| {
                    format!(
                        "{v:.4} (slope -1/2 at tau {} s)",
                        o.slope_method.arw_tau_s.unwrap_or(f64::NAN)
                    )
                }),
                Term::BiasInstability => Some(format!(
                    "{:.4} (floor/0.664 at tau {} s)",
                    o.slope_method.bias_instability_deg_per_h,
                    o.slope_method.bias_instability_tau_s
                )),
                Term::RateRandomWalk => o.slope_method.rrw_deg_per_h_per_sqrt_h.map(|v| {
                    format!(
                        "{v:.4} (slope +1/2 at tau {} s)",
                        o.slope_method.rrw_tau_s.unwrap_or(f64::NAN)
                    )
                }),
                _ => None,
            }
            .unwrap_or_else(|| "-".into());
            let _ = writeln!(
                s,
                "{:<22} {:>12} {:>12}  {:<14} {}",
                t.name(),
                fmt_term(e.value),
                fmt_term(e.stderr),
                t.unit(),
                slope
            );
            if let Some(n) = &e.note {
                let _ = writeln!(s, "    {n}");
            }
        }
        for g in &f.gauss_markov {
            let _ = writeln!(
                s,
                "{:<22} {:>12} {:>12}  {:<14} correlation time {} s{}",
                "Gauss-Markov sigma",
                fmt_term(Some(g.sigma_dps)),
                fmt_term(g.sigma_dps_stderr),
                "deg/s",
                fmt_sig(g.tau_c_s),
                gyrocal_noise::counted_in_words(g.counted_in)
            );
        }
        for n in &f.notes {
            let _ = writeln!(s, "note: {n}");
        }
        let _ = writeln!(
            s,
            "recommended averaging window: {:.3} s = {} samples at {} Hz, leaving {:.3e} deg/s ({}){}; the lab procedure chose 10 s",
            o.recommended_window_s,
            o.recommended_window_samples,
            out.rate_hz,
            o.recommended_window_residual_dps,
            if o.recommended_window_residual_measured {
                "the measured Allan deviation there: the fit lies outside its interval"
            } else {
                "Allan deviation there"
            },
            if o.recommended_window_at_edge { " — at the longest tau measured: a longer log may justify a longer window" } else { "" }
        );
        if let Some(dr) = &f.dead_reckoning {
            let _ = write!(
                s,
                "dead reckoning (1-sigma angle error, bias the mean of the {} s before):",
                fmt_sig(dr.bias_window_s)
            );
            for t in gyrocal_noise::dead_reckoning::MARKS_S {
                let (v, band) = f.dead_reckoning_at(t, dr.bias_window_s);
                let _ = write!(
                    s,
                    " {}: {} deg{}{};",
                    gyrocal_noise::plan::human_duration(t),
                    fmt_sig(v),
                    match band {
                        [Some(lo), Some(hi)] => format!(" [{} .. {}]", fmt_sig(lo), fmt_sig(hi)),
                        _ => String::new(),
                    },
                    if t > f.fit_tau_range_s[1] {
                        " (extrapolated)"
                    } else {
                        ""
                    }
                );
            }
            let _ = writeln!(s);
            if let Some(c) = &dr.calibrated {
                let _ = write!(
                    s,
                    "dead reckoning with {}'s bias (1-sigma {} deg/s at {:.1} degC):",
                    c.source,
                    fmt_sig(c.bias_sigma_dps),
                    c.temp_c
                );
                for t in gyrocal_noise::dead_reckoning::MARKS_S {
                    let v = gyrocal_noise::dead_reckoning::calibrated_variance(
                        &f.model,
                        t,
                        c.bias_sigma_dps,
                    )
                    .sqrt();
                    let _ = write!(
                        s,
                        " {}: {} deg;",
                        gyrocal_noise::plan::human_duration(t),
                        fmt_sig(v)
                    );
                }
                let _ = writeln!(s);
            }
        }
        let _ = writeln!(
            s,
            "fit over tau {} .. {} s: chi2/dof {:.3}, model error {:.3}, rms log residual {:.3}; {}\n",
            fmt_sig(o.fit_tau_range_s[0]),
            fmt_sig(o.fit_tau_range_s[1]),
            o.fit_residual,
            o.fit_model_error,
            o.fit_rms_log_residual,
            o.fit_selection
        );
    }
    s
}
