//! The JSON record of one fitted series: what `gyrocal noise --json` writes per axis and
//! `gyrocal.noise()` returns in Python, from one definition; and the noise file around the
//! records ([`NoiseFile`]).

use crate::{Level, NoiseFit, Term, TERMS};
use gyrocal_stats::Row;
use serde::Serialize;
use std::collections::BTreeMap;
use std::fmt::Write as _;

/// The JSON record of one series (the contract of `gyrocal noise --json`).
#[derive(Serialize, Debug)]
pub struct NoiseSeriesOut {
    /// The series' column name.
    pub column: String,
    /// Samples in the series.
    pub samples: usize,
    /// The series' sample rate, Hz.
    pub rate_hz: f64,
    /// Samples missing (lost frames, time gaps, NaN): the gap-tolerant estimate was used.
    pub missing_samples: usize,
    /// Every term of the model as `<key>`, `<key>_stderr`, `<key>_ci68` and `<key>_ci95`
    /// ([`Term::key`], [`crate::TermEstimate::interval`]).
    #[serde(flatten)]
    pub terms: TermValues,
    /// The averaging window the data justify, s.
    pub recommended_window_s: f64,
    /// The window in samples.
    pub recommended_window_samples: usize,
    /// The noise left at the window, deg/s: the model's deviation, or the measured one
    /// where the model lies outside the measurement's interval.
    pub recommended_window_residual_dps: f64,
    /// Whether the residual is the measured deviation (the fit lay outside its interval).
    pub recommended_window_residual_measured: bool,
    /// The window is at the edge of the fitted range.
    pub recommended_window_at_edge: bool,
    /// The measured OADEV at exactly the recommended window, with its interval.
    pub recommended_window_measured_dps: Option<f64>,
    /// Its interval, deg/s.
    pub recommended_window_measured_ci_dps: [Option<f64>; 2],
    /// The Gauss–Markov terms.
    pub gauss_markov: Vec<crate::GaussMarkov>,
    /// The fitted τ range, s.
    pub fit_tau_range_s: [f64; 2],
    /// τ where the white noise ends, s.
    pub white_noise_tau_s: Option<f64>,
    /// The fit's model-error variance.
    pub fit_model_error: f64,
    /// The estimator of the coefficients: "allan" or "gmwm".
    pub fit_estimator: crate::Estimator,
    /// How the terms were chosen.
    pub fit_selection: String,
    /// Notes of the fit.
    pub fit_notes: Vec<String>,
    /// χ² per degree of freedom.
    pub fit_residual: f64,
    /// RMS of the log residuals.
    pub fit_rms_log_residual: f64,
    /// Points fitted.
    pub fit_points: usize,
    /// Notes per term.
    pub notes: BTreeMap<&'static str, String>,
    /// The slope read-off values.
    pub slope_method: crate::SlopeReadoff,
    /// The angle error of gyro-only propagation (null for a fit that has none).
    pub dead_reckoning: Option<crate::DeadReckoning>,
    /// The fitted model's own coefficients (N without the band limits' tails, B the flicker
    /// floor alone, every Gauss–Markov term), from which the planner, the filter export and
    /// the dead-reckoning figure are computed.
    pub fitted_model: FittedModel,
    /// The information bound per term letter (Q, N, B, K, R): the smallest relative
    /// standard error of the term (as reported, or as it would be were it identifiable)
    /// any unbiased estimator could state from this log if the fitted model were the truth
    /// ([`crate::NoiseFit::information_bound`]); null for a term the fitted model does not
    /// have, and for a curve without its log.
    pub information_bound_relative_stderr: BTreeMap<&'static str, Option<f64>>,
    /// The Allan points.
    pub allan: AllanPoints,
}

/// The model's terms, written from the term list in its order: `<key>`, `<key>_stderr`,
/// `<key>_ci68` and `<key>_ci95` per term, and beside bias instability the τ where the
/// slope read-off found it.
#[derive(Debug)]
pub struct TermValues {
    /// The estimates, in [`TERMS`] order.
    pub values: Vec<crate::TermEstimate>,
    /// τ of the Allan floor the slope read-off took B from, s.
    pub bias_instability_tau_s: f64,
}

impl TermValues {
    /// The value of `t`.
    pub fn get(&self, t: Term) -> Option<f64> {
        self.values
            .iter()
            .find(|v| v.term == t)
            .and_then(|v| v.value)
    }
}

impl Serialize for TermValues {
    fn serialize<S: serde::Serializer>(&self, ser: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let mut m = ser.serialize_map(None)?;
        for e in &self.values {
            let t = e.term;
            m.serialize_entry(t.key(), &e.value)?;
            m.serialize_entry(&format!("{}_stderr", t.key()), &e.stderr)?;
            m.serialize_entry(&format!("{}_ci68", t.key()), &e.interval(Level::P68))?;
            m.serialize_entry(&format!("{}_ci95", t.key()), &e.interval(Level::P95))?;
            if t == Term::BiasInstability {
                m.serialize_entry("bias_instability_tau_s", &self.bias_instability_tau_s)?;
            }
        }
        m.end()
    }
}

/// The measured curve and the model on it.
#[derive(Serialize, Debug)]
pub struct AllanPoints {
    /// τ, s.
    pub tau_s: Vec<f64>,
    /// OADEV, deg/s.
    pub oadev_dps: Vec<f64>,
    /// Lower bounds, deg/s.
    pub ci_low_dps: Vec<Option<f64>>,
    /// Upper bounds, deg/s.
    pub ci_high_dps: Vec<Option<f64>>,
    /// The fitted model's deviation at every `tau_s` (null below the fit range).
    pub fit_dps: Vec<Option<f64>>,
}

/// The model every record's terms belong to, as the noise file states it.
pub const MODEL_FORMULA: &str = "sigma^2(tau) = 3Q^2/tau^2 + N^2/tau + (2ln2/pi)B^2 + K^2 tau/3 + R^2 tau^2/2 + sum_k sigma_k^2 (T_k/tau)^2 (2tau/T_k - 3 + 4exp(-tau/T_k) - exp(-2tau/T_k)) (IEEE Std 952-1997 Annex C, with first-order Gauss-Markov terms)";

/// How the standard errors of a characterized log were found.
pub fn stderr_method(bootstrap: usize) -> String {
    if bootstrap > 0 {
        format!("parametric bootstrap, {bootstrap} replicates; never below the information bound")
    } else {
        "fit covariance (sandwich; neighbouring tau correlated; model error included); never below the information bound".into()
    }
}

/// The noise file (`gyrocal noise --json`): the log, how it was fitted, its temperature
/// and one record per series.
#[derive(Serialize, Debug)]
pub struct NoiseFile {
    /// `"gyrocal-noise"`: what the planner and the filter export check.
    pub format: &'static str,
    /// The file's format version.
    pub format_version: u32,
    /// The log.
    pub input: String,
    /// Sample rate, Hz.
    pub rate_hz: f64,
    /// Confidence level of the Allan intervals.
    pub ci_level: f64,
    /// [`MODEL_FORMULA`].
    pub model: &'static str,
    /// "fit covariance …" or "parametric bootstrap, N replicates" ([`stderr_method`]).
    pub stderr_method: String,
    /// The log's temperature and the drift warning (null without a temp_c column).
    pub temperature: Option<gyrocal_io::temperature::TemperatureSummary>,
    /// One record per series.
    pub series: Vec<NoiseSeriesOut>,
}

impl NoiseFile {
    /// The noise file of `series` records fitted on `input`.
    pub fn new(
        input: &str,
        rate_hz: f64,
        ci_level: f64,
        stderr_method: String,
        temperature: Option<gyrocal_io::temperature::TemperatureSummary>,
        series: Vec<NoiseSeriesOut>,
    ) -> Self {
        NoiseFile {
            format: NOISE_FORMAT,
            format_version: NOISE_FORMAT_VERSION,
            input: input.to_string(),
            rate_hz,
            ci_level,
            model: MODEL_FORMULA,
            stderr_method,
            temperature,
            series,
        }
    }

    /// The gyroscope part of a Kalibr IMU noise model (`imu.yaml`): the continuous-time
    /// densities of the worst axis, N in rad/s/√Hz (N deg/√h ÷ 60, in rad) and K in
    /// rad/s²/√Hz (K deg/h/√h ÷ 216000, in rad), as measured; the accelerometer lines left
    /// to fill in.
    pub fn kalibr_yaml(&self) -> String {
        let deg2rad = std::f64::consts::PI / 180.0;
        let worst = |get: &dyn Fn(&NoiseSeriesOut) -> Option<f64>| {
            self.series
                .iter()
                .filter_map(get)
                .fold(None, |m: Option<f64>, v| Some(m.map_or(v, |m| m.max(v))))
        };
        // N deg/sqrt(h) -> deg/s/sqrt(Hz): /60; K deg/h/sqrt(h) -> deg/s^2/sqrt(Hz): /216000
        let nd = worst(&|s| s.terms.get(Term::AngleRandomWalk)).map(|n| n / 60.0 * deg2rad);
        let rw = worst(&|s| s.terms.get(Term::RateRandomWalk)).map(|k| k / 216_000.0 * deg2rad);
        let mut y = String::new();
        let _ = writeln!(
            y,
            "# Kalibr IMU noise model, gyroscope part, from `gyrocal noise {}`.",
            self.input
        );
        let _ = writeln!(
            y,
            "# Continuous-time densities of the worst of the {} axes (Kalibr's convention):",
            self.series.len()
        );
        let _ = writeln!(
            y,
            "#   gyroscope_noise_density = N (angle random walk), rad/s/sqrt(Hz)"
        );
        let _ = writeln!(
            y,
            "#   gyroscope_random_walk   = K (rate random walk),  rad/s^2/sqrt(Hz)"
        );
        let _ = writeln!(
            y,
            "# Values are as measured, not inflated; Kalibr's wiki suggests inflating for"
        );
        let _ = writeln!(
            y,
            "# unmodelled effects (vibration, temperature) — decide that per application."
        );
        let _ = writeln!(
            y,
            "# Accelerometer terms are not measured by gyrocal: fill them in before use."
        );
        let _ = writeln!(y, "rostopic: /imu0");
        let _ = writeln!(y, "update_rate: {}", self.rate_hz);
        match nd {
            Some(v) => {
                let _ = writeln!(y, "gyroscope_noise_density: {v:.6e}");
            }
            None => {
                let _ = writeln!(
                    y,
                    "# gyroscope_noise_density: not identifiable from this log"
                );
            }
        }
        match rw {
            Some(v) => {
                let _ = writeln!(y, "gyroscope_random_walk: {v:.6e}");
            }
            None => {
                let _ = writeln!(
                    y,
                    "# gyroscope_random_walk: not identifiable from this log (record longer)"
                );
            }
        }
        let _ = writeln!(y, "# accelerometer_noise_density: <fill in>");
        let _ = writeln!(y, "# accelerometer_random_walk: <fill in>");
        y
    }

    /// The noise file of a characterized log.
    pub fn of_log(input: &str, log: &crate::log::LogNoise, opts: &crate::log::LogOptions) -> Self {
        let series = log
            .axes
            .iter()
            .map(|a| series_out(&a.column, a.samples, log.rate_hz, &a.rows, &a.fit))
            .collect();
        Self::new(
            input,
            log.rate_hz,
            opts.settings.ci_level,
            stderr_method(opts.bootstrap),
            log.temperature.clone(),
            series,
        )
    }
}

/// The JSON record of one fitted series.
pub fn series_out(
    column: &str,
    samples: usize,
    rate_hz: f64,
    rows: &[Row],
    f: &NoiseFit,
) -> NoiseSeriesOut {
    NoiseSeriesOut {
        column: column.to_string(),
        samples,
        rate_hz,
        missing_samples: f.missing_samples,
        terms: TermValues {
            values: TERMS.iter().map(|&t| f.get(t).clone()).collect(),
            bias_instability_tau_s: f.slope.bias_instability_tau_s,
        },
        recommended_window_s: f.window.tau_s,
        recommended_window_samples: f.window.samples,
        recommended_window_residual_dps: f.window.residual_dps,
        recommended_window_residual_measured: f.window.residual_measured,
        recommended_window_at_edge: f.window.at_edge,
        recommended_window_measured_dps: f.window.measured_dps,
        recommended_window_measured_ci_dps: [
            f.window.measured_ci_low_dps,
            f.window.measured_ci_high_dps,
        ],
        gauss_markov: f.gauss_markov.clone(),
        fit_tau_range_s: f.fit_tau_range_s,
        white_noise_tau_s: f.white_noise_tau_s,
        fit_model_error: f.model_error,
        fit_estimator: f.estimator,
        fit_selection: f.selection.clone(),
        fit_notes: f.notes.clone(),
        fit_residual: f.chi2_per_dof,
        fit_rms_log_residual: f.rms_log_residual,
        fit_points: f.points,
        notes: TERMS
            .iter()
            .filter_map(|&t| f.get(t).note.clone().map(|n| (t.key(), n)))
            .collect(),
        slope_method: f.slope.clone(),
        dead_reckoning: f.dead_reckoning.clone(),
        fitted_model: FittedModel::of(&f.model),
        information_bound_relative_stderr: TERMS
            .iter()
            .zip(f.information_bound)
            .map(|(t, b)| (t.letter(), b))
            .collect(),
        allan: AllanPoints {
            tau_s: rows.iter().map(|r| r.tau_s).collect(),
            oadev_dps: rows.iter().map(|r| r.dev).collect(),
            ci_low_dps: rows.iter().map(|r| r.ci_low).collect(),
            ci_high_dps: rows.iter().map(|r| r.ci_high).collect(),
            fit_dps: f.fitted_dps.clone(),
        },
    }
}

/// The fitted model's coefficients in reported units: the IEEE-952 terms as the model has
/// them (white noise without the Gauss–Markov tails, the flicker floor without the bumps)
/// and every Gauss–Markov term.
#[derive(Serialize, serde::Deserialize, Debug, Clone, PartialEq)]
pub struct FittedModel {
    /// Q, deg.
    pub quantization_deg: f64,
    /// White-noise N, deg/√h.
    pub white_arw_deg_per_sqrt_h: f64,
    /// Flicker B, deg/h.
    pub flicker_bias_instability_deg_per_h: f64,
    /// K, deg/h/√h.
    pub rrw_deg_per_h_per_sqrt_h: f64,
    /// R, deg/h².
    pub rate_ramp_deg_per_h2: f64,
    /// Gauss–Markov terms.
    pub gauss_markov: Vec<GaussMarkovTerm>,
}

/// One Gauss–Markov term of [`FittedModel`].
#[derive(Serialize, serde::Deserialize, Debug, Clone, Copy, PartialEq)]
pub struct GaussMarkovTerm {
    /// σ, deg/s.
    pub sigma_dps: f64,
    /// Correlation time, s.
    pub tau_c_s: f64,
}

impl FittedModel {
    /// The record of `model`.
    pub fn of(model: &crate::Model) -> Self {
        let v = |t: Term| model.reported(t);
        FittedModel {
            quantization_deg: v(Term::Quantization),
            white_arw_deg_per_sqrt_h: v(Term::AngleRandomWalk),
            flicker_bias_instability_deg_per_h: v(Term::BiasInstability),
            rrw_deg_per_h_per_sqrt_h: v(Term::RateRandomWalk),
            rate_ramp_deg_per_h2: v(Term::RateRamp),
            gauss_markov: model
                .gauss_markov
                .iter()
                .map(|&(s2, t)| GaussMarkovTerm {
                    sigma_dps: s2.sqrt(),
                    tau_c_s: t,
                })
                .collect(),
        }
    }

    /// The model in deg/s units.
    pub fn model(&self) -> crate::Model {
        let vals = [
            self.quantization_deg,
            self.white_arw_deg_per_sqrt_h,
            self.flicker_bias_instability_deg_per_h,
            self.rrw_deg_per_h_per_sqrt_h,
            self.rate_ramp_deg_per_h2,
        ];
        let mut ieee = [0.0; crate::N_TERMS];
        for (k, (&t, v)) in TERMS.iter().zip(vals).enumerate() {
            ieee[k] = (v / t.to_reported()).powi(2);
        }
        let mut gauss_markov: Vec<(f64, f64)> = self
            .gauss_markov
            .iter()
            .map(|g| (g.sigma_dps * g.sigma_dps, g.tau_c_s))
            .collect();
        gauss_markov.sort_by(|a, b| a.1.total_cmp(&b.1));
        crate::Model { ieee, gauss_markov }
    }
}

/// The `format` key of a `gyrocal noise --json` file.
pub const NOISE_FORMAT: &str = "gyrocal-noise";
/// The `format_version` key of a `gyrocal noise --json` file this build writes and reads.
pub const NOISE_FORMAT_VERSION: u32 = 1;

/// What the planner and the filter export read of a series record.
#[derive(serde::Deserialize, Debug, Clone)]
pub struct SeriesIn {
    /// The series' column name.
    pub column: String,
    /// The series' sample rate, Hz.
    pub rate_hz: f64,
    /// N, deg/√h (with the band limits' tails).
    pub arw_deg_per_sqrt_h: Option<f64>,
    /// Its standard error.
    pub arw_deg_per_sqrt_h_stderr: Option<f64>,
    /// B, deg/h.
    pub bias_instability_deg_per_h: Option<f64>,
    /// Its standard error.
    pub bias_instability_deg_per_h_stderr: Option<f64>,
    /// τ of the measured floor, s.
    pub bias_instability_tau_s: f64,
    /// K, deg/h/√h.
    pub rrw_deg_per_h_per_sqrt_h: Option<f64>,
    /// Its standard error.
    pub rrw_deg_per_h_per_sqrt_h_stderr: Option<f64>,
    /// Q, deg.
    pub quantization_deg: Option<f64>,
    /// Its standard error.
    pub quantization_deg_stderr: Option<f64>,
    /// R, deg/h².
    pub rate_ramp_deg_per_h2: Option<f64>,
    /// The Gauss–Markov terms as reported.
    pub gauss_markov: Vec<GaussMarkovIn>,
    /// The model's own coefficients.
    pub fitted_model: FittedModel,
    /// The fitted τ range, s.
    pub fit_tau_range_s: [f64; 2],
    /// The recommended averaging window, s.
    pub recommended_window_s: f64,
    /// Samples of the log (0 for a curve).
    pub samples: usize,
    /// The measured curve.
    pub allan: AllanIn,
}

/// A reported Gauss–Markov term.
#[derive(serde::Deserialize, Debug, Clone)]
pub struct GaussMarkovIn {
    /// σ, deg/s.
    pub sigma_dps: f64,
    /// Its standard error.
    pub sigma_dps_stderr: Option<f64>,
    /// Correlation time, s.
    pub tau_c_s: f64,
    /// The term it is counted in.
    pub counted_in: Option<String>,
}

/// The measured curve of a record.
#[derive(serde::Deserialize, Debug, Clone)]
pub struct AllanIn {
    /// τ, s.
    pub tau_s: Vec<f64>,
    /// OADEV, deg/s.
    pub oadev_dps: Vec<f64>,
    /// Upper bounds (68 %), deg/s.
    pub ci_high_dps: Vec<Option<f64>>,
}

impl SeriesIn {
    /// What a record of this fit would read as (without writing and reading it): for the
    /// report, which has the fit in hand.
    pub fn of(column: &str, samples: usize, rate_hz: f64, rows: &[Row], f: &NoiseFit) -> Self {
        let v = |t| f.get(t).value;
        let e = |t| f.get(t).stderr;
        SeriesIn {
            column: column.to_string(),
            rate_hz,
            arw_deg_per_sqrt_h: v(Term::AngleRandomWalk),
            arw_deg_per_sqrt_h_stderr: e(Term::AngleRandomWalk),
            bias_instability_deg_per_h: v(Term::BiasInstability),
            bias_instability_deg_per_h_stderr: e(Term::BiasInstability),
            bias_instability_tau_s: f.slope.bias_instability_tau_s,
            rrw_deg_per_h_per_sqrt_h: v(Term::RateRandomWalk),
            rrw_deg_per_h_per_sqrt_h_stderr: e(Term::RateRandomWalk),
            quantization_deg: v(Term::Quantization),
            quantization_deg_stderr: e(Term::Quantization),
            rate_ramp_deg_per_h2: v(Term::RateRamp),
            gauss_markov: f
                .gauss_markov
                .iter()
                .map(|g| GaussMarkovIn {
                    sigma_dps: g.sigma_dps,
                    sigma_dps_stderr: g.sigma_dps_stderr,
                    tau_c_s: g.tau_c_s,
                    counted_in: g.counted_in.map(str::to_string),
                })
                .collect(),
            fitted_model: FittedModel::of(&f.model),
            fit_tau_range_s: f.fit_tau_range_s,
            recommended_window_s: f.window.tau_s,
            samples,
            allan: AllanIn {
                tau_s: rows.iter().map(|r| r.tau_s).collect(),
                oadev_dps: rows.iter().map(|r| r.dev).collect(),
                ci_high_dps: rows.iter().map(|r| r.ci_high).collect(),
            },
        }
    }

    /// The measured curve as rows (upper bounds only).
    pub fn rows(&self) -> Vec<Row> {
        self.allan
            .tau_s
            .iter()
            .zip(&self.allan.oadev_dps)
            .zip(&self.allan.ci_high_dps)
            .map(|((&tau_s, &dev), &ci_high)| Row {
                m: (tau_s * self.rate_hz).round().max(1.0) as usize,
                tau_s,
                dev,
                n: 0,
                noise: None,
                edf: None,
                ci_low: None,
                ci_high,
            })
            .collect()
    }

    /// Duration of the log, s (`None` for a curve).
    pub fn duration_s(&self) -> Option<f64> {
        (self.samples > 0).then(|| self.samples as f64 / self.rate_hz)
    }
}

/// A `gyrocal noise --json` file as the planner and the filter export read it.
#[derive(serde::Deserialize, Debug, Clone)]
pub struct NoiseFileIn {
    /// The series' sample rate, Hz.
    pub rate_hz: f64,
    /// Confidence level of the intervals.
    pub ci_level: f64,
    /// The series.
    pub series: Vec<SeriesIn>,
}

/// Why a noise file cannot be read.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum RecordError {
    /// Not JSON, or a key is missing or of the wrong type (serde's message, with line and
    /// column).
    Json(String),
    /// Not a `gyrocal noise` file: no `format` key or another one.
    NotNoiseFile(Option<String>),
    /// A `gyrocal noise` file of another format version.
    Version(Option<u64>),
    /// The intervals are not at 68.3 %: the overbound needs the 1σ bounds.
    CiLevel(f64),
}

impl std::fmt::Display for RecordError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            RecordError::Json(e) => write!(f, "{e}"),
            RecordError::NotNoiseFile(None) => {
                f.write_str("not a gyrocal noise file: it has no \"format\" key (write it with gyrocal noise --json)")
            }
            RecordError::NotNoiseFile(Some(k)) => {
                write!(f, "not a gyrocal noise file: \"format\" is \"{k}\", not \"{NOISE_FORMAT}\"")
            }
            RecordError::Version(v) => write!(
                f,
                "a gyrocal noise file of format version {}, this gyrocal reads version {NOISE_FORMAT_VERSION}: write it again with this gyrocal's noise --json",
                v.map_or("(none)".to_string(), |v| v.to_string())
            ),
            RecordError::CiLevel(l) => write!(
                f,
                "the file's intervals are at {l}, not 0.683: the overbound needs the 1-sigma bounds"
            ),
        }
    }
}

impl std::error::Error for RecordError {}

/// Reads a `gyrocal noise --json` file's text: its format and version checked first, then
/// the keys.
pub fn parse_noise_file(text: &str) -> Result<NoiseFileIn, RecordError> {
    let v: serde_json::Value =
        serde_json::from_str(text).map_err(|e| RecordError::Json(e.to_string()))?;
    match v.get("format").and_then(|f| f.as_str()) {
        Some(NOISE_FORMAT) => {}
        other => return Err(RecordError::NotNoiseFile(other.map(str::to_string))),
    }
    let version = v.get("format_version").and_then(|f| f.as_u64());
    if version != Some(u64::from(NOISE_FORMAT_VERSION)) {
        return Err(RecordError::Version(version));
    }
    let file: NoiseFileIn =
        serde_json::from_value(v).map_err(|e| RecordError::Json(e.to_string()))?;
    if (file.ci_level - gyrocal_stats::DEFAULT_CI_LEVEL).abs() > 1e-9 {
        return Err(RecordError::CiLevel(file.ci_level));
    }
    Ok(file)
}

/// Reads the series of a whole `gyrocal noise --json` file ([`parse_noise_file`]) or one
/// series record (what `gyrocal.noise()` returns in Python): a text with a top-level
/// `series` key is a file.
pub fn parse_records(text: &str) -> Result<Vec<SeriesIn>, RecordError> {
    let v: serde_json::Value =
        serde_json::from_str(text).map_err(|e| RecordError::Json(e.to_string()))?;
    if v.get("series").is_some() {
        return Ok(parse_noise_file(text)?.series);
    }
    let one: SeriesIn = serde_json::from_value(v).map_err(|e| RecordError::Json(e.to_string()))?;
    Ok(vec![one])
}
