//! # gyrocal-report — the test report, written from the data
//!
//! One self-contained `report.html` (inline SVG and CSS, no network, prints to PDF) with
//! the lab procedure's sections: set-up, Allan characterization, temperature characterization,
//! calibration tables, verification, anomalies, conclusions. Beside it, `figures/*.svg`
//! (and `*.png`, rendered in pure Rust) and `tables/*.csv`.
#![deny(missing_docs)]

mod html;
pub mod png;

pub use html::allan_figure;

use gyrocal_cal::{CalFile, CalResult, Manifest, Session};
use gyrocal_noise::NoiseFit;
use gyrocal_stats::Row;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Pass/fail thresholds of the conclusions (defaults shown in the report; a TOML file can
/// change them).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Requirements {
    /// Largest |mean error| of a static session after calibration, deg/s.
    pub max_static_bias_dps: f64,
    /// Largest |mean error| of a rotation session after calibration, in % of its rate.
    pub max_rate_error_pct: f64,
    /// Largest angle random walk, deg/√h.
    pub max_arw_deg_per_sqrt_h: f64,
    /// Largest bias instability, deg/h.
    pub max_bias_instability_deg_per_h: f64,
    /// Temperature range the calibration must cover, °C.
    pub temp_range_c: [f64; 2],
    /// The rate the attitude filter reads the gyro, Hz, for its discrete parameters
    /// (`None`: the long static log's rate).
    pub filter_rate_hz: Option<f64>,
    /// Largest 1σ dead-reckoning angle error, deg, after the given propagation time, s:
    /// `[deg, s]` (`None`: not judged).
    pub max_dead_reckoning_deg_at_s: Option<[f64; 2]>,
}

impl Default for Requirements {
    fn default() -> Self {
        Self {
            max_static_bias_dps: 0.05,
            max_rate_error_pct: 0.5,
            max_arw_deg_per_sqrt_h: 0.5,
            max_bias_instability_deg_per_h: 10.0,
            temp_range_c: [-15.0, 40.0],
            filter_rate_hz: None,
            max_dead_reckoning_deg_at_s: None,
        }
    }
}

impl Requirements {
    /// Parses a TOML file's text (the parser's error names the line and column).
    pub fn from_toml(text: &str) -> Result<Self, toml::de::Error> {
        toml::from_str(text)
    }
}

/// Noise characterization of one axis of the long static log.
#[derive(Clone, Debug)]
pub struct AxisNoise {
    /// Column name.
    pub column: String,
    /// Samples.
    pub samples: usize,
    /// Sample rate, Hz.
    pub rate_hz: f64,
    /// OADEV rows.
    pub rows: Vec<Row>,
    /// Fitted terms.
    pub fit: NoiseFit,
}

/// Everything the report is made from.
pub struct ReportInput<'a> {
    /// The campaign.
    pub manifest: &'a Manifest,
    /// Its sessions.
    pub sessions: &'a [Session],
    /// The calibration reported (joint fit, or a given cal.json).
    pub cal: &'a CalFile,
    /// The joint fit, for the bands on the plots.
    pub joint: &'a CalResult,
    /// The lab procedure's method, side by side, when the campaign supports it.
    pub lab: Option<&'a CalResult>,
    /// Noise characterization of a long static log, per axis.
    pub noise: &'a [AxisNoise],
    /// Path of that log.
    pub noise_source: Option<String>,
    /// Thresholds.
    pub requirements: &'a Requirements,
    /// The file the thresholds came from (`None`: the defaults).
    pub requirements_source: Option<String>,
    /// Who wrote it ("gyrocal 0.1.0 report", "gyrocal demo").
    pub generator: String,
}

/// Pass/fail of one requirement.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Verdict {
    /// What was required.
    pub requirement: String,
    /// What was measured.
    pub measured: String,
    /// Whether it passed (false when not evaluated).
    pub pass: bool,
    /// Whether the data to judge it were there; `measured` says what was missing.
    pub evaluated: bool,
}

/// What was written.
#[derive(Clone, Debug, PartialEq)]
pub struct ReportOutput {
    /// `DIR/report.html`.
    pub html: PathBuf,
    /// Figure files (SVG, and PNG when made).
    pub figures: Vec<PathBuf>,
    /// Table files (CSV).
    pub tables: Vec<PathBuf>,
    /// Conclusions.
    pub verdicts: Vec<Verdict>,
    /// Anomalies found.
    pub anomalies: Vec<String>,
    /// Notes (e.g. PNG skipped).
    pub notes: Vec<String>,
}

/// Removes the figures (`.svg`, `.png`) and tables (`.csv`) in `dir` that are not among
/// `figures` and `tables` (an earlier report's, of sessions or axes no longer there);
/// returns how many. Other files are left alone.
fn remove_stale(
    dir: &Path,
    figures: &[std::path::PathBuf],
    tables: &[std::path::PathBuf],
) -> std::io::Result<usize> {
    let mut removed = 0;
    for (sub, exts, keep) in [
        ("figures", &["svg", "png"][..], figures),
        ("tables", &["csv"][..], tables),
    ] {
        for entry in std::fs::read_dir(dir.join(sub))? {
            let path = entry?.path();
            let ours = path
                .extension()
                .and_then(|e| e.to_str())
                .is_some_and(|e| exts.contains(&e));
            if ours && !keep.contains(&path) {
                std::fs::remove_file(&path)?;
                removed += 1;
            }
        }
    }
    Ok(removed)
}

/// Writes the report into `dir`; PNG copies of the figures if `png`.
pub fn write_report(input: &ReportInput, dir: &Path, png: bool) -> std::io::Result<ReportOutput> {
    std::fs::create_dir_all(dir.join("figures"))?;
    std::fs::create_dir_all(dir.join("tables"))?;
    let built = html::build(input);
    let mut figures = Vec::new();
    for (name, svg) in &built.figures {
        let p = dir.join("figures").join(format!("{name}.svg"));
        std::fs::write(&p, svg)?;
        figures.push(p);
    }
    let mut notes = Vec::new();
    if png {
        match png::convert_all(&figures) {
            Ok(pngs) => figures.extend(pngs),
            Err(e) => notes.push(format!("PNG figures skipped: {e}")),
        }
    }
    let mut tables = Vec::new();
    for (name, csv) in &built.tables {
        let p = dir.join("tables").join(format!("{name}.csv"));
        std::fs::write(&p, csv)?;
        tables.push(p);
    }
    let html_path = dir.join("report.html");
    std::fs::write(&html_path, &built.html)?;
    let stale = remove_stale(dir, &figures, &tables)?;
    if stale > 0 {
        notes.push(format!(
            "removed {stale} figure and table files an earlier report left that this one does not write"
        ));
    }
    Ok(ReportOutput {
        html: html_path,
        figures,
        tables,
        verdicts: built.verdicts,
        anomalies: built.anomalies,
        notes,
    })
}
