//! `gyrocal fit`, `gyrocal apply`, `gyrocal export`: temperature calibration.

use crate::write_text;
use anyhow::{bail, Context, Result};
use clap::Args;
use gyrocal_cal::export::{export, Format};
use gyrocal_cal::{
    calibrate, lab_tables, load_sessions, CalFile, FitOptions, Manifest, Method, AXES,
};
use gyrocal_io::ReadOptions;
use std::fmt::Write as _;
use std::io::Write;
use std::path::{Path, PathBuf};

const FIT_HELP: &str = "\
Examples:
  # joint fit (default), polynomial orders by cross-validation
  gyrocal fit campaign.toml --out cal.json
  gyrocal fit campaign.toml --out cal_lab.json --method lab
  gyrocal fit campaign.toml --out cal.json --order-bias 2 --order-sens 1
  # with misalignment (cross-axis) terms
  gyrocal fit campaign.toml --out cal.json --model matrix
  # static sessions or a temperature ramp only: B(T), keeping an earlier S(T)
  gyrocal fit campaign.toml --out cal_bias.json --sensitivity-from cal.json

The manifest lists each session with its platform truth:
  sensor = \"IIM-42652 SN 0042\"
  [[session]]
  file = \"static_25c.csv\"          # relative to the manifest
  true_rate_dps = [0.0, 0.0, 0.0]  # x, y, z
  ref_temp_c = 25.0                # optional external thermometer
  [[session]]                      # a turn by a known angle (by hand, to a mark)
  file = \"turn_x.csv\"
  true_angle_deg = [360.0, 0.0, 0.0]
  [[session]]                      # raw counts, no time column, cut into segments
  file = \"ferraris.csv\"
  rate_unit = \"counts\"             # dps (default), rad/s, mrad/s, counts
  counts_per_dps = 16.4
  columns = [\"gyr_x\", \"gyr_y\", \"gyr_z\"]
  rate_hz = 204.8
  segments = [{ rows = [0, 1061], true_rate_dps = [0.0, 0.0, 0.0] },
              { rows = [2089, 3394], true_angle_deg = [360.0, 0.0, 0.0] }]
A static session spanning 3 degC or more is a temperature ramp, cut into 0.5 degC bins
(cross-validated by temperature band, and checked for thermal lag). Without a temp_c
column the calibration is at one temperature (constant S and B; temp_range_c null).

Model per axis: calibrated = S(T) * measured - B(T), T = temp_c of each sample.
cal.json coefficients are ascending powers of temp_c (degC); bias in deg/s.";

/// Fit bias(T) and sensitivity(T) per axis from a campaign of static and rotating sessions.
#[derive(Args, Debug)]
#[command(after_help = FIT_HELP)]
pub struct FitArgs {
    /// Campaign manifest (TOML).
    pub campaign: PathBuf,
    /// Output calibration file.
    #[arg(long, value_name = "cal.json")]
    pub out: PathBuf,
    /// joint (weighted least squares, default), lab (the lab procedure's Excel steps:
    /// two-point slope per temperature) or bias-only (B(T) alone, S = 1 or
    /// --sensitivity-from; chosen by itself when no session turns).
    #[arg(long, default_value = "joint")]
    pub method: Method,
    /// Keep S(T) of an earlier calibration and fit only B(T) (static sessions, temperature
    /// ramps).
    #[arg(long, value_name = "cal.json")]
    pub sensitivity_from: Option<PathBuf>,
    /// diagonal (one sensitivity per axis) or matrix (plus constant cross-axis terms:
    /// misalignment, each term measured by a rotation about the other axis alone; joint
    /// only).
    #[arg(long, default_value = "diagonal")]
    pub model: gyrocal_cal::Model,
    /// Order of the bias polynomial B(T) (joint; default by cross-validation).
    #[arg(long, value_name = "K")]
    pub order_bias: Option<usize>,
    /// Order of the sensitivity polynomial S(T) (joint; default by cross-validation).
    #[arg(long, value_name = "K")]
    pub order_sens: Option<usize>,
    /// Outside the calibrated range: linear (the tangent at the range's end for
    /// --extrapolation-margin-c, then held) or clamp (held at the range's end).
    #[arg(long, default_value = "linear")]
    pub extrapolation: gyrocal_cal::ExtrapolationPolicy,
    /// How far beyond the calibrated range the linear extrapolation follows the tangent, degC.
    #[arg(long, value_name = "DEGC", default_value_t = gyrocal_cal::DEFAULT_MARGIN_C, value_parser = crate::units::parse_margin_c)]
    pub extrapolation_margin_c: f64,
    /// Largest temperature drift within a session before it is flagged, degC.
    #[arg(long, value_name = "DEGC", default_value_t = 1.0)]
    pub max_drift_c: f64,
    /// Largest difference from ref_temp_c before it is flagged, degC.
    #[arg(long, value_name = "DEGC", default_value_t = 3.0)]
    pub max_ref_diff_c: f64,
}

/// The library's error in this command's words: the fit options by their flags.
fn in_flags(e: gyrocal_cal::CalError) -> anyhow::Error {
    use gyrocal_cal::{CalError as E, Curve, OptionConflict as O, Shortfall as S};
    let text = match &e {
        E::Options(O::OrdersWithLabProcedure) => "--order-bias and --order-sens apply to --method joint; the lab procedure's method fits straight lines".to_string(),
        E::Options(O::SensitivityOrderWithBiasOnly) => "--order-sens does not apply to a bias-only calibration: S(T) is given, not fitted".to_string(),
        E::Options(O::SensitivityFromWithLabProcedure) => "--sensitivity-from goes with --method joint: the lab procedure's method measures S from its rotations".to_string(),
        E::Options(O::MatrixModelNeedsJoint) => "--model matrix needs --method joint: the lab procedure and the bias-only calibration fit one sensitivity per axis".to_string(),
        E::Campaign(S::OrderNeedsTemperatures { axis, curve: Curve::Sensitivity, order, have }) => format!(
            "--order-sens {order} needs rotations about {axis} at {} or more temperatures; the campaign has {have}",
            order + 1
        ),
        E::Campaign(S::OrderNeedsTemperatures { curve: Curve::Bias, order, have, .. }) => format!(
            "--order-bias {order} needs sessions at {} or more temperatures; the campaign has {have}",
            order + 1
        ),
        E::Campaign(S::NoRotation { .. }) => format!("{e} (--sensitivity-from)"),
        E::Campaign(S::LabNeedsTemperatures { .. }) => format!("{e} (--method joint)"),
        _ => return e.into(),
    };
    anyhow::anyhow!(text)
}

pub fn run_fit(a: FitArgs) -> Result<()> {
    let m = Manifest::load(&a.campaign)?;
    let sessions = load_sessions(&m)?;
    let sensitivity_from = match &a.sensitivity_from {
        Some(p) => Some(gyrocal_cal::FixedSensitivity::from_cal(
            &load_cal(p)?,
            &p.display().to_string(),
        )?),
        None => None,
    };
    let mut opts = FitOptions {
        method: a.method,
        order_bias: a.order_bias,
        order_sens: a.order_sens,
        model: a.model,
        sensitivity_from,
        extrapolation: a.extrapolation.with_margin(a.extrapolation_margin_c),
        ..FitOptions::default()
    };
    opts.limits.max_drift_c = a.max_drift_c;
    opts.limits.max_ref_diff_c = a.max_ref_diff_c;
    let r = calibrate(&m, &sessions, &opts).map_err(in_flags)?;
    for w in &r.warnings {
        eprintln!("gyrocal: warning: {w}");
    }
    write_text(&a.out, &(serde_json::to_string_pretty(&r.file)? + "\n"))?;
    print!("{}", summary(&r.file));
    eprintln!("gyrocal: wrote {}", a.out.display());
    Ok(())
}

/// The stdout summary of a fit: the lab procedure's tables, standard errors, sessions, checks.
pub fn summary(c: &CalFile) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# calibration by {}, {} sessions, temperatures {}",
        c.title(),
        c.sessions.len(),
        c.temp_range_text()
    );
    if c.temp_range_c.is_some() {
        let _ = writeln!(s, "# {}", c.extrapolation_text());
    }
    if let Some(src) = &c.sensitivity_source {
        let _ = writeln!(s, "# S(T) not fitted: taken from {src}");
    }
    s.push_str(&lab_tables(c));
    let _ = writeln!(s, "\nstandard errors (ascending powers of T):");
    for n in AXES {
        let a = &c.axes[n];
        let f = |v: &[Option<f64>]| {
            v.iter()
                .map(|x| x.map_or("-".into(), gyrocal_cal::fmt_sig))
                .collect::<Vec<_>>()
                .join(", ")
        };
        let _ = writeln!(
            s,
            "  {}: sensitivity [{}]; bias [{}] deg/s",
            n.to_uppercase(),
            f(&a.sensitivity_stderr),
            f(&a.bias_stderr_dps)
        );
    }
    if c.model == gyrocal_cal::Model::Matrix {
        let _ = writeln!(s, "\ncross-axis terms (calibrated_i += C_ij * measured_j):");
        for (i, n) in AXES.iter().enumerate() {
            let a = &c.axes[*n];
            let f = |k: usize| {
                let se = a.cross_axis_stderr.get(k).copied().flatten();
                let v = a.cross_axis.get(k).copied().unwrap_or(0.0);
                match se {
                    _ if k == i => "-".to_string(),
                    Some(e) => gyrocal_cal::fmt_pm(v, e),
                    None => "not fitted".to_string(),
                }
            };
            let _ = writeln!(
                s,
                "  {}: C_x {}, C_y {}, C_z {}",
                n.to_uppercase(),
                f(0),
                f(1),
                f(2)
            );
        }
    }
    if let Some(cv) = &c.cross_validation_dps {
        let _ = writeln!(s, "\nleave-one-temperature-out cross-validation:");
        for n in AXES {
            if let Some(v) = cv.get(n) {
                let _ = writeln!(
                    s,
                    "  {}: {} with S order {}, B order {} ({})",
                    n.to_uppercase(),
                    v.rms_dps.map_or("not cross-validated".into(), |r| format!(
                        "held-out RMS {r:.4} deg/s"
                    )),
                    v.sensitivity_order,
                    v.bias_order,
                    v.chosen_by
                );
            }
        }
    }
    if let Some(cmp) = &c.comparison {
        let _ = writeln!(
            s,
            "\njoint vs the lab procedure's method (over {}):",
            c.temp_range_text()
        );
        for n in AXES {
            if let Some(v) = cmp.get(n) {
                let _ = writeln!(s, "  {}: max |dS| {:.5}, max |dB| {:.4} deg/s; RMS error over all sessions: lab procedure {:.4}, joint {:.4} deg/s", n.to_uppercase(), v.max_sensitivity_diff, v.max_bias_diff_dps, v.lab_rms_error_dps, v.joint_rms_error_dps);
            }
        }
    }
    if let Some(lag) = &c.thermal_lag {
        let _ = writeln!(s, "\nthermal lag (ramp bins):");
        for (n, l) in lag {
            let _ = writeln!(s, "  {}: {}", n.to_uppercase(), l.summary());
        }
    }
    let _ = writeln!(
        s,
        "\n{:<28} {:>8} {:>8}  {:>26}  {:>26}",
        "session", "samples", "T degC", "mean error before x/y/z", "mean error after x/y/z"
    );
    for r in &c.sessions {
        let f = |v: [f64; 3]| format!("{:+.3}/{:+.3}/{:+.3}", v[0], v[1], v[2]);
        let name = r.name();
        let _ = writeln!(
            s,
            "{:<28} {:>8} {:>8}  {:>26}  {:>26}",
            name,
            r.samples,
            r.mean_temp_c.map_or("-".into(), |t| format!("{t:.2}")),
            f(r.before.mean_error_dps),
            f(r.after.mean_error_dps)
        );
        if let (Some(t), Some(b), Some(a)) =
            (r.true_angle_deg, r.angle_before_deg, r.angle_after_deg)
        {
            let g = |v: [f64; 3]| format!("{:+.2}/{:+.2}/{:+.2}", v[0], v[1], v[2]);
            let _ = writeln!(
                s,
                "    turn x/y/z: true {} deg, measured {} deg, calibrated {} deg",
                g(t),
                g(b),
                g(a)
            );
        }
        for finding in &r.checks.findings {
            let _ = writeln!(s, "    ! {finding}");
        }
    }
    s
}

pub fn load_cal(p: &Path) -> Result<CalFile> {
    let text = std::fs::read_to_string(p)
        .with_context(|| format!("{}: cannot read the calibration file", p.display()))?;
    Ok(CalFile::parse(&text, &p.display().to_string())?)
}

/// Apply a calibration to a session CSV, sample by sample, with each sample's temperature.
#[derive(Args, Debug)]
#[command(
    after_help = "Examples:\n  gyrocal apply --cal cal.json rot_x_13.6dps_25c.csv --out rot_x_cal.csv\n  gyrocal apply --cal cal.json raw.csv --out cal.csv --gyro-columns gyr_x,gyr_y,gyr_z --rate-unit counts --counts-per-dps 16.4 --rate 204.8\n\nReplaces gx_dps, gy_dps, gz_dps (or the --gyro-columns) with S(T)*measured - B(T) in deg/s; every\nother column and comment is kept. Outside the calibrated range the file's extrapolation\napplies (linear: the tangent at the range's end for its margin, then held; clamp: held);\nwarnings count the samples extrapolated and held. A calibration at one temperature (temp_range_c null) needs no temp_c."
)]
pub struct ApplyArgs {
    /// Calibration file from `gyrocal fit`.
    #[arg(long, value_name = "cal.json")]
    pub cal: PathBuf,
    /// Session CSV.
    #[arg(value_name = "INPUT")]
    pub file: PathBuf,
    /// Output CSV.
    #[arg(long, value_name = "OUT.csv")]
    pub out: PathBuf,
    /// Columns, units and separators of the file.
    #[command(flatten)]
    pub input: crate::input::InputArgs,
    /// Sample rate, Hz (for a file without a time_s column).
    #[arg(long, value_name = "HZ", value_parser = crate::units::parse_rate_hz)]
    pub rate: Option<f64>,
    /// Also write each calibrated rate's 1σ uncertainty (deg/s), in a column
    /// `<column>_stderr` after the others: the coefficients' covariance and the
    /// calibration's model error at the sample's temperature and rate.
    #[arg(long)]
    pub stderr: bool,
}

pub fn run_apply(a: ApplyArgs) -> Result<()> {
    let cal = load_cal(&a.cal)?;
    let mut applier = cal.applier()?;
    if !(a.input.gyro_columns.is_empty() || a.input.gyro_columns.len() == 3) {
        bail!(
            "--gyro-columns names the x, y and z rate columns: three names, got {}",
            a.input.gyro_columns.len()
        );
    }
    let options = a.input.options(ReadOptions {
        allow_time_gaps: true,
        rate_hz: a.rate,
        ..ReadOptions::default()
    })?;
    let (columns, rate_unit) = gyrocal_io::session_columns(&a.file, &options)?;
    if applier.needs_rate_hz() {
        // the hysteresis term's temperature rate needs the time between rows
        let rate_hz = match a.rate {
            Some(r) => r,
            None => gyrocal_io::read(&a.file, &options)?.rate_hz,
        };
        applier.set_rate_hz(rate_hz);
    }
    // written beside the output and renamed over it at the end: a refused row leaves no
    // half-calibrated file
    let partial = a.out.with_extension("partial");
    let file = crate::create_file(&partial)?;
    let mut w = std::io::BufWriter::new(file);
    writeln!(
        w,
        "# calibrated by gyrocal {} apply with {} (method {}, temperatures {})",
        env!("CARGO_PKG_VERSION"),
        a.cal.display(),
        cal.title(),
        cal.temp_range_text()
    )?;
    if let Some(unit) = rate_unit.filter(|u| *u != gyrocal_cal::RateUnit::Dps) {
        writeln!(
            w,
            "# {} were in {}; they are calibrated deg/s now",
            columns.join(", "),
            unit.name()
        )?;
    }
    if a.stderr {
        writeln!(
            w,
            "# *_stderr: 1 sigma of each calibrated rate, deg/s (the coefficients' covariance and the calibration's model error at the sample's temperature and rate)"
        )?;
    }
    let temp_name = a.input.temp_column.as_deref().unwrap_or("temp_c");
    // rows lost from the capture (time gaps) have nothing to calibrate: the file's own rows
    // are calibrated one by one, as they stream through
    if a.stderr && cal.axes.values().any(|x| x.covariance.is_none()) {
        bail!(
            "{}: --stderr needs the coefficients' covariance, which this calibration does not have (method {}); fit with --method joint",
            a.cal.display(),
            cal.title()
        );
    }
    let extra: Vec<String> = if a.stderr {
        columns.iter().map(|c| format!("{c}_stderr")).collect()
    } else {
        Vec::new()
    };
    let done =
        gyrocal_io::rewrite_session(&a.file, &options, &extra, &mut w, &mut |rates, temp, _| {
            let &[x, y, z] = rates else {
                return Err(format!(
                    "{} rate columns, the calibration needs three",
                    rates.len()
                ));
            };
            match applier.row([x, y, z], temp) {
                Ok(out) if a.stderr => {
                    let sigma = applier.sigma_dps([x, y, z], temp).unwrap_or([f64::NAN; 3]);
                    Ok(out.iter().chain(&sigma).copied().collect())
                }
                Ok(out) => Ok(out.to_vec()),
                Err(gyrocal_cal::ApplyError::TempNotANumber) => {
                    Err(format!("{temp_name} is not a number"))
                }
                Err(e @ gyrocal_cal::ApplyError::NoSampleRate) => Err(e.to_string()),
                Err(e) => Err(format!("no {temp_name} column: {e}")),
            }
        });
    let done = match done {
        Ok(d) => d,
        Err(e) => {
            drop(w);
            let _ = std::fs::remove_file(&partial);
            return Err(e.into());
        }
    };
    drop(w);
    for w in &done.warnings {
        eprintln!("gyrocal: warning: {w}");
    }
    std::fs::rename(&partial, &a.out)
        .with_context(|| format!("{}: cannot write", a.out.display()))?;
    let n = done.rows;
    for w in applier.warnings() {
        eprintln!("gyrocal: warning: {w}");
    }
    eprintln!(
        "gyrocal: wrote {} ({n} samples calibrated)",
        a.out.display()
    );
    Ok(())
}

/// Export a calibration as a C header (STM32CubeIDE), Rust const (gyrocal-model) or JSON,
/// or the noise terms as attitude-filter parameters.
#[derive(Args, Debug)]
#[command(
    after_help = "Examples:\n  gyrocal export --cal cal.json --format c --out Core/Inc/gyro_cal.h\n  gyrocal export --cal cal.json --format rust --out firmware/nucleo-l476rg/src/cal.rs\n  gyrocal export --noise noise.json --format filter-json --filter-rate-hz 10 --out filter.json\n  gyrocal export --noise noise.json --format filter-c --filter-rate-hz 10 --board-window 100 --out Core/Inc/gyro_noise.h\n  gyrocal export --noise noise.json --cal cal.json --temp-c 20 --format filter-json --out filter.json\n\nThe C header of a calibration defines static inline void gyro_cal_apply(const float measured_dps[3],\nfloat temp_c, float calibrated_dps[3]) with the file's extrapolation and Horner evaluation (C99).\nThe filter formats give, per axis, the Farrenkopf model's continuous sigma_v (rad/sqrt(s)) and\nsigma_u (rad/s/sqrt(s)), Gauss-Markov states, the discrete process noise at 1/filter-rate-hz,\nand an overbound covering the measured curve's upper 68 % bounds (SI units, units in every name);\nwith --cal, the bias state's initial 1 sigma (the calibrated bias's uncertainty at --temp-c)."
)]
pub struct ExportArgs {
    /// Calibration file from `gyrocal fit` (formats c, rust, json); with --noise and a
    /// filter format, the bias state's initial 1σ comes from its calibrated bias
    /// uncertainty.
    #[arg(long, value_name = "cal.json", required_unless_present = "noise")]
    pub cal: Option<PathBuf>,
    /// The temperature the filter starts at, for the initial bias 1σ from --cal, degC
    /// (default: the middle of the calibrated range).
    #[arg(long, value_name = "DEGC", allow_hyphen_values = true, value_parser = crate::units::parse_operating_temp_c)]
    pub temp_c: Option<f64>,
    /// Noise file from `gyrocal noise --json` (formats filter-json, filter-c, filter-yaml).
    #[arg(long, value_name = "noise.json")]
    pub noise: Option<PathBuf>,
    /// c, rust or json (a calibration); filter-json, filter-c or filter-yaml (noise terms).
    #[arg(long, value_parser = ["c", "rust", "json", "filter-json", "filter-c", "filter-yaml"])]
    pub format: String,
    /// The rate the attitude filter reads the gyro, Hz (filter formats; default the log's).
    #[arg(long, value_name = "F", allow_hyphen_values = true, value_parser = crate::units::parse_rate_hz)]
    pub filter_rate_hz: Option<f64>,
    /// The board averages W samples (the lab procedure's moving average) before the filter
    /// reads them: say what that does to the stream (filter formats).
    #[arg(long, value_name = "W", value_parser = clap::value_parser!(u32).range(1..))]
    pub board_window: Option<u32>,
    /// Output file ("-" for stdout).
    #[arg(long, value_name = "PATH")]
    pub out: PathBuf,
}

pub fn run_export(a: ExportArgs) -> Result<()> {
    let filter = a.format.starts_with("filter-");
    match (&a.cal, &a.noise) {
        (Some(cal), None) => {
            if filter {
                bail!(
                    "--format {} exports noise terms: give --noise noise.json, not --cal",
                    a.format
                );
            }
            let format: Format = a.format.parse().map_err(|e: String| anyhow::anyhow!(e))?;
            let cal = load_cal(cal)?;
            write_text(&a.out, &export(&cal, format))
        }
        (cal, Some(noise)) => {
            if !filter {
                bail!("--format {} exports a calibration: give --cal cal.json alone, or a filter format (filter-json, filter-c, filter-yaml) for --noise", a.format);
            }
            let file = crate::plan::load_noise_file(noise)?;
            let rate = a.filter_rate_hz.unwrap_or(file.rate_hz);
            let mut p = gyrocal_noise::filter::filter_params(
                &file.series,
                rate,
                a.board_window.map(|w| w as usize),
            )
            .map_err(|e| anyhow::anyhow!("{}: {e}", noise.display()))?;
            if let Some(path) = cal {
                let c = load_cal(path)?;
                if file.series.len() != 3 {
                    bail!(
                        "{}: {} series; --cal gives the initial bias of three axes (x, y, z)",
                        noise.display(),
                        file.series.len()
                    );
                }
                let temp_c = match (a.temp_c, c.temp_range_c) {
                    (Some(t), _) => t,
                    (None, Some([lo, hi])) => 0.5 * (lo + hi),
                    (None, None) => 25.0,
                };
                let sigma = c.bias_sigma_dps(temp_c).ok_or_else(|| {
                    anyhow::anyhow!(
                        "{}: no covariance (method {}), so no initial bias uncertainty; fit with --method joint",
                        path.display(),
                        c.title()
                    )
                })?;
                p.set_initial_bias(&sigma, temp_c, &path.display().to_string());
            }
            let text = match a.format.as_str() {
                "filter-json" => serde_json::to_string_pretty(&p)? + "\n",
                "filter-c" => gyrocal_noise::filter::to_c(&p, &noise.display().to_string()),
                _ => gyrocal_noise::filter::to_yaml(&p),
            };
            write_text(&a.out, &text)
        }
        _ => bail!("give --cal cal.json or --noise noise.json"),
    }
}
