//! # gyrocal-fleet — many units at once
//!
//! A fleet is a set of units (redundant gyros of one satellite, a batch of parts), each
//! with the noise record of `gyrocal noise --json` and, where there is one, the
//! calibration of `gyrocal fit`. [`summarize`] puts them in one table, a row per unit and
//! axis ([`Metric`] gives the columns), takes the fleet's median and spread per metric and
//! axis, flags the outliers by a robust rule, and judges each unit against the report's
//! [`Requirements`].
//!
//! **Outliers.** The modified z-score of Iglewicz & Hoaglin (1993),
//! `z = 0.6745·(x − median)/MAD`, flagged at `|z| > 3.5` ([`OUTLIER_Z`]), over the units'
//! values of one measured term on one axis; scale terms (N, B, K, σ, τ_c) on log₁₀, where
//! a unit twice as noisy as the others is as far off whatever the level. Where half the
//! units or more share one value (MAD = 0) the mean absolute deviation takes its place
//! (`1.2533·MeanAD` for `MAD/0.6745`). A unit's own standard error, where its record gives
//! one, is added in quadrature to the spread it is judged by, so a tight cluster of six
//! does not flag a unit its own measurement cannot place. What is derived from the terms
//! (the window, the dead-reckoning error) is tabled, not judged. Fewer than
//! [`MIN_UNITS`] units: no outliers.
//!
//! Units come from folders ([`load_dir`]), a manifest ([`load_manifest`]) or raw logs
//! ([`characterize_logs`], every core); a unit that cannot be read is a [`UnitError`]
//! that names it, and the others are still summarized.
#![deny(missing_docs)]

mod html;

pub use html::page;

use gyrocal_cal::{median, CalFile};
use gyrocal_noise::record::SeriesIn;
use gyrocal_report::Requirements;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The outlier threshold on the modified z-score.
pub const OUTLIER_Z: f64 = 3.5;
/// Fewest units for which outliers are judged.
pub const MIN_UNITS: usize = 4;
/// The propagation time of the dead-reckoning column, s.
pub const DEAD_RECKONING_T_S: f64 = 600.0;
/// Axis names in the order of a unit's three series.
pub const AXES: [&str; 3] = ["x", "y", "z"];

/// One unit: its name, its noise series and its calibration.
#[derive(Clone, Debug)]
pub struct Unit {
    /// The unit's name (unique in a fleet).
    pub name: String,
    /// The noise series, x, y, z (or as many as the record has).
    pub noise: Vec<SeriesIn>,
    /// The calibration, if the unit has one.
    pub cal: Option<CalFile>,
    /// Where it came from.
    pub source: PathBuf,
}

/// Why a unit is left out.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum UnitErrorKind {
    /// The folder has no noise.json.
    NoNoiseFile,
    /// A file cannot be read.
    Read(String),
    /// noise.json is not a readable noise record (another version, not JSON…).
    Noise(String),
    /// cal.json is not a readable calibration.
    Cal(String),
    /// Another unit already has this name.
    DuplicateName,
    /// The log could not be characterized.
    Log(String),
}

/// A unit left out, by name.
#[derive(Clone, Debug, PartialEq)]
pub struct UnitError {
    /// The unit's name.
    pub unit: String,
    /// The file at fault.
    pub path: PathBuf,
    /// What went wrong.
    pub kind: UnitErrorKind,
}

impl std::fmt::Display for UnitError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let p = self.path.display();
        write!(f, "unit '{}': ", self.unit)?;
        match &self.kind {
            UnitErrorKind::NoNoiseFile => {
                write!(
                    f,
                    "{p} has no noise.json (write it with gyrocal noise --json)"
                )
            }
            UnitErrorKind::Read(e) => write!(f, "{p}: {e}"),
            UnitErrorKind::Noise(e) => write!(f, "{p}: {e}"),
            UnitErrorKind::Cal(e) => write!(f, "{p}: {e}"),
            UnitErrorKind::DuplicateName => write!(
                f,
                "{p}: another unit already has this name; give each unit its own"
            ),
            UnitErrorKind::Log(e) => write!(f, "{p}: {e}"),
        }
    }
}

impl std::error::Error for UnitError {}

fn unit_error(unit: &str, path: &Path, kind: UnitErrorKind) -> UnitError {
    UnitError {
        unit: unit.to_string(),
        path: path.to_path_buf(),
        kind,
    }
}

/// Reads a unit from its noise.json and optional cal.json.
pub fn load_unit(name: &str, noise: &Path, cal: Option<&Path>) -> Result<Unit, UnitError> {
    let text = std::fs::read_to_string(noise)
        .map_err(|e| unit_error(name, noise, UnitErrorKind::Read(e.to_string())))?;
    let file = gyrocal_noise::record::parse_noise_file(&text)
        .map_err(|e| unit_error(name, noise, UnitErrorKind::Noise(e.to_string())))?;
    let cal = match cal {
        Some(c) => {
            let text = std::fs::read_to_string(c)
                .map_err(|e| unit_error(name, c, UnitErrorKind::Read(e.to_string())))?;
            Some(
                CalFile::parse(&text, &c.display().to_string())
                    .map_err(|e| unit_error(name, c, UnitErrorKind::Cal(e.to_string())))?,
            )
        }
        None => None,
    };
    Ok(Unit {
        name: name.to_string(),
        noise: file.series,
        cal,
        source: noise.to_path_buf(),
    })
}

/// A unit folder: `noise.json` and, if present, `cal.json`; the folder's name is the
/// unit's.
pub fn load_dir(dir: &Path) -> Result<Unit, UnitError> {
    let name = dir.file_name().map_or_else(
        || dir.display().to_string(),
        |n| n.to_string_lossy().into_owned(),
    );
    let noise = dir.join("noise.json");
    if !noise.is_file() {
        return Err(unit_error(&name, dir, UnitErrorKind::NoNoiseFile));
    }
    let cal = dir.join("cal.json");
    load_unit(&name, &noise, cal.is_file().then_some(cal.as_path()))
}

/// `fleet.toml`: `[[unit]]` tables of `name`, `noise` and optional `cal` (paths relative
/// to the manifest).
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct ManifestToml {
    unit: Vec<UnitToml>,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct UnitToml {
    name: String,
    noise: PathBuf,
    cal: Option<PathBuf>,
}

/// Why a manifest cannot be read at all.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum ManifestError {
    /// The file cannot be read.
    Read(PathBuf, String),
    /// Not valid TOML or not the manifest's keys (the parser's line and column).
    Toml(PathBuf, String),
}

impl std::fmt::Display for ManifestError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ManifestError::Read(p, e) => write!(f, "{}: {e}", p.display()),
            ManifestError::Toml(p, e) => write!(
                f,
                "{}: not a fleet manifest ([[unit]] name, noise, cal): {e}",
                p.display()
            ),
        }
    }
}

impl std::error::Error for ManifestError {}

/// The units of a manifest, each read or its error.
pub fn load_manifest(path: &Path) -> Result<Vec<Result<Unit, UnitError>>, ManifestError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| ManifestError::Read(path.to_path_buf(), e.to_string()))?;
    let m: ManifestToml = toml::from_str(&text)
        .map_err(|e| ManifestError::Toml(path.to_path_buf(), e.to_string()))?;
    let base = path.parent().unwrap_or(Path::new("."));
    Ok(m.unit
        .par_iter()
        .map(|u| {
            let cal = u.cal.as_ref().map(|c| base.join(c));
            load_unit(&u.name, &base.join(&u.noise), cal.as_deref())
        })
        .collect())
}

/// The unit names of raw logs: each file's stem, or where stems repeat (`sn001/log.csv`,
/// `sn002/log.csv`) each folder's name (the path itself where there is none).
pub fn unit_names(paths: &[PathBuf]) -> Vec<String> {
    let name = |p: &Path, folder: bool| {
        let part = if folder {
            p.parent().and_then(Path::file_name)
        } else {
            p.file_stem()
        };
        part.map_or_else(
            || p.display().to_string(),
            |n| n.to_string_lossy().into_owned(),
        )
    };
    let stems: Vec<String> = paths.iter().map(|p| name(p, false)).collect();
    let repeated = (1..stems.len()).any(|k| stems[..k].contains(&stems[k]));
    if repeated {
        paths.iter().map(|p| name(p, true)).collect()
    } else {
        stems
    }
}

/// Characterizes raw logs (session CSV, text or .npy), one unit each, as `gyrocal noise`
/// does with `settings`; the units named by [`unit_names`]. The logs go one after another:
/// each is already fitted on every core (an axis per thread, the statistics on rayon's
/// pool), and a log characterized inside a rayon job would block that worker on its axis
/// threads while they wait for the pool.
pub fn characterize_logs(
    paths: &[PathBuf],
    settings: &gyrocal_noise::Settings,
) -> Vec<Result<Unit, UnitError>> {
    let names = unit_names(paths);
    paths
        .iter()
        .zip(&names)
        .map(|(p, name)| characterize_log(name, p, settings))
        .collect()
}

/// One log as a unit ([`gyrocal_noise::log::characterize_log`]).
pub fn characterize_log(
    name: &str,
    path: &Path,
    settings: &gyrocal_noise::Settings,
) -> Result<Unit, UnitError> {
    let opts = gyrocal_noise::log::LogOptions {
        settings: *settings,
        ..gyrocal_noise::log::LogOptions::default()
    };
    let log = gyrocal_noise::log::characterize_log(path, &opts, &|_| {})
        .map_err(|e| unit_error(name, path, UnitErrorKind::Log(e.to_string())))?;
    let noise = log
        .axes
        .iter()
        .map(|a| SeriesIn::of(&a.column, a.samples, log.rate_hz, &a.rows, &a.fit))
        .collect();
    Ok(Unit {
        name: name.to_string(),
        noise,
        cal: None,
        source: path.to_path_buf(),
    })
}

/// A unit given as data (what Python's `gyrocal.fleet` gathers from its tasks): its name,
/// its series records (each what `gyrocal.noise` returns, or a whole noise file's text)
/// and its calibration's text.
pub fn unit_from_records(
    name: &str,
    records: &[String],
    cal: Option<&str>,
) -> Result<Unit, UnitError> {
    let here = Path::new(name);
    let mut noise = Vec::new();
    for r in records {
        noise.extend(
            gyrocal_noise::record::parse_records(r)
                .map_err(|e| unit_error(name, here, UnitErrorKind::Noise(e.to_string())))?,
        );
    }
    let cal = cal
        .map(|c| CalFile::parse(c, name))
        .transpose()
        .map_err(|e| unit_error(name, here, UnitErrorKind::Cal(e.to_string())))?;
    Ok(Unit {
        name: name.to_string(),
        noise,
        cal,
        source: here.to_path_buf(),
    })
}

/// A unit whose task failed (a log that could not be characterized), by name.
pub fn failed_unit(name: &str, message: &str) -> UnitError {
    unit_error(
        name,
        Path::new(name),
        UnitErrorKind::Log(message.to_string()),
    )
}

/// Keeps the first unit of each name; the later ones become [`UnitErrorKind::DuplicateName`].
pub fn dedupe(results: Vec<Result<Unit, UnitError>>) -> (Vec<Unit>, Vec<UnitError>) {
    let mut units: Vec<Unit> = Vec::new();
    let mut errors = Vec::new();
    for r in results {
        match r {
            Ok(u) if units.iter().any(|v| v.name == u.name) => {
                errors.push(unit_error(&u.name, &u.source, UnitErrorKind::DuplicateName))
            }
            Ok(u) => units.push(u),
            Err(e) => errors.push(e),
        }
    }
    (units, errors)
}

/// A column of the fleet table.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Metric {
    /// N, deg/√h.
    ArwDegPerSqrtH,
    /// B, deg/h.
    BiasInstabilityDegPerH,
    /// K, deg/h/√h.
    RrwDegPerHPerSqrtH,
    /// The largest Gauss–Markov term's σ, deg/s.
    GaussMarkovSigmaDps,
    /// Its correlation time, s.
    GaussMarkovTauCS,
    /// The recommended averaging window, s.
    RecommendedWindowS,
    /// The 1σ dead-reckoning angle error after [`DEAD_RECKONING_T_S`], deg.
    DeadReckoning10MinDeg,
    /// S at the reference temperature.
    SensitivityAtRef,
    /// dS/dT at the reference temperature, per °C.
    SensitivitySlopePerC,
    /// B at the reference temperature, deg/s.
    BiasAtRefDps,
    /// dB/dT at the reference temperature, deg/s per °C.
    BiasSlopeDpsPerC,
}

impl Metric {
    /// Every metric, in the table's order.
    pub const ALL: [Metric; 11] = [
        Metric::ArwDegPerSqrtH,
        Metric::BiasInstabilityDegPerH,
        Metric::RrwDegPerHPerSqrtH,
        Metric::GaussMarkovSigmaDps,
        Metric::GaussMarkovTauCS,
        Metric::RecommendedWindowS,
        Metric::DeadReckoning10MinDeg,
        Metric::SensitivityAtRef,
        Metric::SensitivitySlopePerC,
        Metric::BiasAtRefDps,
        Metric::BiasSlopeDpsPerC,
    ];

    /// The CSV column and JSON key.
    pub fn key(self) -> &'static str {
        match self {
            Metric::ArwDegPerSqrtH => "arw_deg_per_sqrt_h",
            Metric::BiasInstabilityDegPerH => "bias_instability_deg_per_h",
            Metric::RrwDegPerHPerSqrtH => "rrw_deg_per_h_per_sqrt_h",
            Metric::GaussMarkovSigmaDps => "gauss_markov_sigma_dps",
            Metric::GaussMarkovTauCS => "gauss_markov_tau_c_s",
            Metric::RecommendedWindowS => "recommended_window_s",
            Metric::DeadReckoning10MinDeg => "dead_reckoning_600s_deg",
            Metric::SensitivityAtRef => "sensitivity_at_ref",
            Metric::SensitivitySlopePerC => "sensitivity_slope_per_c",
            Metric::BiasAtRefDps => "bias_at_ref_dps",
            Metric::BiasSlopeDpsPerC => "bias_slope_dps_per_c",
        }
    }

    /// The name to show, with its unit.
    pub fn title(self) -> &'static str {
        match self {
            Metric::ArwDegPerSqrtH => "N (deg/√h)",
            Metric::BiasInstabilityDegPerH => "B (deg/h)",
            Metric::RrwDegPerHPerSqrtH => "K (deg/h/√h)",
            Metric::GaussMarkovSigmaDps => "Gauss–Markov σ (deg/s)",
            Metric::GaussMarkovTauCS => "Gauss–Markov τc (s)",
            Metric::RecommendedWindowS => "recommended window (s)",
            Metric::DeadReckoning10MinDeg => "dead reckoning σ at 10 min (deg)",
            Metric::SensitivityAtRef => "S at the reference temperature",
            Metric::SensitivitySlopePerC => "dS/dT (1/°C)",
            Metric::BiasAtRefDps => "B(T) at the reference temperature (deg/s)",
            Metric::BiasSlopeDpsPerC => "dB/dT (deg/s/°C)",
        }
    }

    /// Whether outliers are judged on it: the measured terms and the calibration's, not
    /// what is derived from them (the window, the dead-reckoning error), which follows.
    pub fn is_judged(self) -> bool {
        !matches!(
            self,
            Metric::RecommendedWindowS | Metric::DeadReckoning10MinDeg
        )
    }

    /// Whether the metric is a positive scale, judged on log₁₀.
    pub fn is_scale(self) -> bool {
        !matches!(
            self,
            Metric::SensitivityAtRef
                | Metric::SensitivitySlopePerC
                | Metric::BiasAtRefDps
                | Metric::BiasSlopeDpsPerC
        )
    }
}

/// One unit's axis: its value of every metric it has.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Row {
    /// The unit.
    pub unit: String,
    /// x, y or z (or the series' column beyond three).
    pub axis: String,
    /// The series' column.
    pub column: String,
    /// Metric key → value (a metric the unit lacks is absent).
    pub values: BTreeMap<Metric, f64>,
    /// Metric key → the value's standard error, where the record gives one.
    pub stderr: BTreeMap<Metric, f64>,
}

/// The fleet's median and spread of one metric on one axis.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Spread {
    /// The metric.
    pub metric: Metric,
    /// The axis.
    pub axis: String,
    /// Units with a value.
    pub units: usize,
    /// Median.
    pub median: f64,
    /// Median absolute deviation, in the metric's units (on log₁₀ for a scale metric).
    pub mad: f64,
    /// 10th and 90th percentiles.
    pub p10_p90: [f64; 2],
}

/// A unit flagged on one metric and axis.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Outlier {
    /// The unit.
    pub unit: String,
    /// The axis.
    pub axis: String,
    /// The metric that makes it one.
    pub metric: Metric,
    /// Its value.
    pub value: f64,
    /// The fleet's median.
    pub median: f64,
    /// The modified z-score.
    pub z: f64,
}

/// One requirement judged for one unit.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Verdict {
    /// The unit.
    pub unit: String,
    /// The requirement in words.
    pub requirement: String,
    /// What the unit shows.
    pub measured: String,
    /// Whether it passes.
    pub pass: bool,
}

/// The fleet's summary: what `gyrocal fleet` writes as JSON.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Summary {
    /// `"gyrocal-fleet"`.
    pub format: &'static str,
    /// 1.
    pub format_version: u32,
    /// The units summarized.
    pub units: Vec<String>,
    /// The reference temperature of the calibration columns, °C.
    pub ref_temp_c: f64,
    /// The rule that flags outliers, in words.
    pub outlier_rule: String,
    /// A row per unit and axis.
    pub rows: Vec<Row>,
    /// Median and spread per metric and axis.
    pub spread: Vec<Spread>,
    /// The outliers.
    pub outliers: Vec<Outlier>,
    /// Pass/fail per unit, when requirements are given.
    pub verdicts: Vec<Verdict>,
    /// The units left out, by name.
    pub failed: Vec<String>,
}

fn percentile(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let x = p * (sorted.len() - 1) as f64;
    let (lo, hi) = (x.floor() as usize, x.ceil() as usize);
    sorted[lo] + (sorted[hi] - sorted[lo]) * (x - lo as f64)
}

/// A unit's values of one series, and their standard errors where known.
fn series_values(
    s: &SeriesIn,
    cal: Option<(&CalFile, usize)>,
    ref_temp_c: f64,
    tb_s: Option<f64>,
) -> (BTreeMap<Metric, f64>, BTreeMap<Metric, f64>) {
    let mut v = BTreeMap::new();
    let mut se = BTreeMap::new();
    let mut put = |m: Metric, x: Option<f64>, e: Option<f64>| {
        if let Some(x) = x.filter(|x| x.is_finite()) {
            v.insert(m, x);
            if let Some(e) = e.filter(|e| e.is_finite() && *e >= 0.0) {
                se.insert(m, e);
            }
        }
    };
    put(
        Metric::ArwDegPerSqrtH,
        s.arw_deg_per_sqrt_h,
        s.arw_deg_per_sqrt_h_stderr,
    );
    put(
        Metric::BiasInstabilityDegPerH,
        s.bias_instability_deg_per_h,
        s.bias_instability_deg_per_h_stderr,
    );
    put(
        Metric::RrwDegPerHPerSqrtH,
        s.rrw_deg_per_h_per_sqrt_h,
        s.rrw_deg_per_h_per_sqrt_h_stderr,
    );
    let gm = s
        .gauss_markov
        .iter()
        .max_by(|a, b| a.sigma_dps.total_cmp(&b.sigma_dps));
    put(
        Metric::GaussMarkovSigmaDps,
        gm.map(|g| g.sigma_dps),
        gm.and_then(|g| g.sigma_dps_stderr),
    );
    put(Metric::GaussMarkovTauCS, gm.map(|g| g.tau_c_s), None);
    put(
        Metric::RecommendedWindowS,
        Some(s.recommended_window_s),
        None,
    );
    let tb = tb_s.unwrap_or(s.recommended_window_s);
    put(
        Metric::DeadReckoning10MinDeg,
        (tb > 0.0).then(|| {
            gyrocal_noise::dead_reckoning::model_sigma_deg(
                &s.fitted_model.model(),
                DEAD_RECKONING_T_S,
                tb,
            )
        }),
        None,
    );
    if let Some((c, axis)) = cal {
        if let Some(a) = c.axes.get(AXES[axis]) {
            // value and slope at T_ref, and their standard errors from the covariance
            let t = gyrocal_model::TempPoint::at(ref_temp_c);
            // a parsed cal.json's polynomials have 1 to MAX_COEFFS coefficients
            let at = |coef: &[f64]| {
                gyrocal_model::Poly::new(coef)
                    .map_or((f64::NAN, f64::NAN), |p| p.eval_with_slope(t.at_c))
            };
            let sigma = |g: [f64; gyrocal_model::MAX_COEFFS], n: usize, of_s: bool| {
                a.sigma_of(g.get(..n)?, of_s)
            };
            let (ps, pb) = (a.sensitivity.len(), a.bias_dps.len());
            let (s0, ds) = at(&a.sensitivity);
            let (b0, db) = at(&a.bias_dps);
            put(
                Metric::SensitivityAtRef,
                Some(s0),
                sigma(t.gradient(ps), ps, true),
            );
            put(
                Metric::SensitivitySlopePerC,
                Some(ds),
                sigma(t.slope_gradient(ps), ps, true),
            );
            put(
                Metric::BiasAtRefDps,
                Some(b0),
                sigma(t.gradient(pb), pb, false),
            );
            put(
                Metric::BiasSlopeDpsPerC,
                Some(db),
                sigma(t.slope_gradient(pb), pb, false),
            );
        }
    }
    (v, se)
}

/// The fleet's table, spread, outliers and verdicts. `ref_temp_c` is where S and B are
/// read off the calibrations; `bias_window_s` the dead-reckoning bias window (`None`: each
/// unit's recommended window); `spec` the requirements to judge (`None`: none).
pub fn summarize(
    units: &[Unit],
    failed: &[UnitError],
    ref_temp_c: f64,
    bias_window_s: Option<f64>,
    spec: Option<&Requirements>,
) -> Summary {
    let mut rows = Vec::new();
    for u in units {
        for (k, s) in u.noise.iter().enumerate() {
            let axis = AXES
                .get(k)
                .map_or_else(|| s.column.clone(), |a| a.to_string());
            let cal = u.cal.as_ref().filter(|_| k < 3).map(|c| (c, k));
            let (values, stderr) = series_values(s, cal, ref_temp_c, bias_window_s);
            rows.push(Row {
                unit: u.name.clone(),
                axis,
                column: s.column.clone(),
                values,
                stderr,
            });
        }
    }
    let mut axes: Vec<String> = Vec::new();
    for r in &rows {
        if !axes.contains(&r.axis) {
            axes.push(r.axis.clone());
        }
    }
    let mut spread = Vec::new();
    let mut outliers = Vec::new();
    for axis in &axes {
        for m in Metric::ALL {
            let pts: Vec<(&str, f64, Option<f64>)> = rows
                .iter()
                .filter(|r| &r.axis == axis)
                .filter_map(|r| {
                    r.values
                        .get(&m)
                        .map(|&v| (r.unit.as_str(), v, r.stderr.get(&m).copied()))
                })
                .filter(|(_, v, _)| !m.is_scale() || *v > 0.0)
                .collect();
            if pts.is_empty() {
                continue;
            }
            let tr = |v: f64| if m.is_scale() { v.log10() } else { v };
            let mut xs: Vec<f64> = pts.iter().map(|p| tr(p.1)).collect();
            let med = median(&mut xs);
            let sorted = xs.clone();
            let mut dev: Vec<f64> = xs.iter().map(|x| (x - med).abs()).collect();
            let mad = median(&mut dev);
            let mean_ad = dev.iter().sum::<f64>() / dev.len() as f64;
            let back = |v: f64| if m.is_scale() { 10f64.powf(v) } else { v };
            spread.push(Spread {
                metric: m,
                axis: axis.clone(),
                units: pts.len(),
                median: back(med),
                mad,
                p10_p90: [
                    back(percentile(&sorted, 0.1)),
                    back(percentile(&sorted, 0.9)),
                ],
            });
            if pts.len() < MIN_UNITS || !m.is_judged() {
                continue;
            }
            let scale = if mad > 0.0 {
                mad / 0.6745
            } else {
                1.2533 * mean_ad
            };
            for (unit, v, se) in &pts {
                // the unit's own standard error widens the spread it is judged by: a
                // value the fleet's tight cluster misses but its measurement cannot
                // place is no outlier
                let se_t = se.map_or(0.0, |e| {
                    if m.is_scale() {
                        e / (v * std::f64::consts::LN_10)
                    } else {
                        e
                    }
                });
                let width = (scale * scale + se_t * se_t).sqrt();
                if width.is_nan() || width <= 0.0 {
                    continue;
                }
                let z = (tr(*v) - med) / width;
                if z.abs() > OUTLIER_Z {
                    outliers.push(Outlier {
                        unit: unit.to_string(),
                        axis: axis.clone(),
                        metric: m,
                        value: *v,
                        median: back(med),
                        z,
                    });
                }
            }
        }
    }
    let verdicts = spec.map_or_else(Vec::new, |r| judge(units, &rows, r));
    Summary {
        format: "gyrocal-fleet",
        format_version: 1,
        units: units.iter().map(|u| u.name.clone()).collect(),
        ref_temp_c,
        outlier_rule: format!(
            "modified z-score (x - median) / sqrt((MAD/0.6745)^2 + stderr^2) over the units of one measured term and axis (log10 of scale terms; 1.2533 x the mean absolute deviation where MAD is 0; the unit's own standard error where its record gives one), |z| > {OUTLIER_Z}, with {MIN_UNITS} units or more"
        ),
        rows,
        spread,
        outliers,
        verdicts,
        failed: failed.iter().map(|e| e.unit.clone()).collect(),
    }
}

/// Each unit against the requirements the fleet's data can judge: N and B on every axis,
/// the dead-reckoning error where asked, and with a calibration its range and its
/// sessions' errors after calibration.
fn judge(units: &[Unit], rows: &[Row], r: &Requirements) -> Vec<Verdict> {
    let mut out = Vec::new();
    for u in units {
        let mine: Vec<&Row> = rows.iter().filter(|x| x.unit == u.name).collect();
        let worst = |m: Metric| {
            mine.iter()
                .filter_map(|x| x.values.get(&m).map(|&v| (v, x.axis.as_str())))
                .max_by(|a, b| a.0.total_cmp(&b.0))
        };
        let mut push = |requirement: String, measured: String, pass: bool| {
            out.push(Verdict {
                unit: u.name.clone(),
                requirement,
                measured,
                pass,
            })
        };
        for (m, max, what) in [
            (Metric::ArwDegPerSqrtH, r.max_arw_deg_per_sqrt_h, "N"),
            (
                Metric::BiasInstabilityDegPerH,
                r.max_bias_instability_deg_per_h,
                "B",
            ),
        ] {
            match worst(m) {
                Some((v, axis)) => push(
                    format!("{what} ≤ {max} {}", unit_of(m)),
                    format!("{v:.4} on {axis}"),
                    v <= max,
                ),
                None => push(
                    format!("{what} ≤ {max} {}", unit_of(m)),
                    "not identifiable".into(),
                    false,
                ),
            }
        }
        if let Some([deg, t]) = r.max_dead_reckoning_deg_at_s {
            let worst = u
                .noise
                .iter()
                .map(|s| {
                    gyrocal_noise::dead_reckoning::model_sigma_deg(
                        &s.fitted_model.model(),
                        t,
                        s.recommended_window_s,
                    )
                })
                .fold(f64::NAN, f64::max);
            push(
                format!("dead reckoning σ ≤ {deg} deg after {t} s"),
                format!("{worst:.4} deg"),
                worst <= deg,
            );
        }
        if let Some(c) = &u.cal {
            let [lo, hi] = r.temp_range_c;
            match c.temp_range_c {
                Some([a, b]) => push(
                    format!("calibration covers {lo} … {hi} °C"),
                    format!("{a:.1} … {b:.1} °C"),
                    a <= lo && b >= hi,
                ),
                None => push(
                    format!("calibration covers {lo} … {hi} °C"),
                    "one temperature".into(),
                    false,
                ),
            }
            let static_worst = c
                .sessions
                .iter()
                .filter(|s| s.true_rate_dps == [0.0; 3])
                .flat_map(|s| s.after.mean_error_dps.iter().map(|e| e.abs()))
                .fold(0.0, f64::max);
            if c.sessions.iter().any(|s| s.true_rate_dps == [0.0; 3]) {
                push(
                    format!(
                        "static bias after calibration ≤ {} deg/s",
                        r.max_static_bias_dps
                    ),
                    format!("{static_worst:.4} deg/s"),
                    static_worst <= r.max_static_bias_dps,
                );
            }
        }
    }
    out
}

fn unit_of(m: Metric) -> &'static str {
    match m {
        Metric::ArwDegPerSqrtH => "deg/√h",
        Metric::BiasInstabilityDegPerH => "deg/h",
        _ => "",
    }
}

/// The table as CSV: a row per unit and axis, a column per metric (units in the keys),
/// then `outlier` naming the metrics that flag the row.
pub fn to_csv(s: &Summary) -> String {
    let mut out = String::from("unit,axis,column");
    for m in Metric::ALL {
        out.push(',');
        out.push_str(m.key());
    }
    out.push_str(",outlier\n");
    for r in &s.rows {
        out.push_str(&format!(
            "{},{},{}",
            csv_field(&r.unit),
            r.axis,
            csv_field(&r.column)
        ));
        for m in Metric::ALL {
            out.push(',');
            if let Some(v) = r.values.get(&m) {
                out.push_str(&format!("{v}"));
            }
        }
        let flags: Vec<&str> = s
            .outliers
            .iter()
            .filter(|o| o.unit == r.unit && o.axis == r.axis)
            .map(|o| o.metric.key())
            .collect();
        out.push(',');
        out.push_str(&flags.join(" "));
        out.push('\n');
    }
    out
}

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// The summary in words for a terminal: the spread per metric and axis, the outliers, the
/// verdicts and the units left out.
pub fn text(s: &Summary, failed: &[UnitError]) -> String {
    use std::fmt::Write as _;
    let mut t = String::new();
    let _ = writeln!(
        t,
        "# fleet of {} units (S and B at {} degC)",
        s.units.len(),
        s.ref_temp_c
    );
    let _ = writeln!(t, "metric,axis,units,median,p10,p90");
    for sp in &s.spread {
        let _ = writeln!(
            t,
            "{},{},{},{:.6e},{:.6e},{:.6e}",
            sp.metric.key(),
            sp.axis,
            sp.units,
            sp.median,
            sp.p10_p90[0],
            sp.p10_p90[1]
        );
    }
    let _ = writeln!(t, "\n# outliers ({})", s.outlier_rule);
    if s.outliers.is_empty() {
        let _ = writeln!(t, "none");
    }
    for o in &s.outliers {
        let _ = writeln!(
            t,
            "{} {}: {} = {:.6e} (fleet median {:.6e}, z = {:+.1})",
            o.unit,
            o.axis,
            o.metric.key(),
            o.value,
            o.median,
            o.z
        );
    }
    if !s.verdicts.is_empty() {
        let _ = writeln!(t, "\n# requirements");
        for u in &s.units {
            let mine: Vec<&Verdict> = s.verdicts.iter().filter(|v| &v.unit == u).collect();
            let fails: Vec<String> = mine
                .iter()
                .filter(|v| !v.pass)
                .map(|v| format!("{} ({})", v.requirement, v.measured))
                .collect();
            if fails.is_empty() {
                let _ = writeln!(t, "{u}: pass ({} requirements)", mine.len());
            } else {
                let _ = writeln!(t, "{u}: FAIL: {}", fails.join("; "));
            }
        }
    }
    if !failed.is_empty() {
        let _ = writeln!(t, "\n# left out");
        for e in failed {
            let _ = writeln!(t, "{e}");
        }
    }
    t
}
