//! The JSON record of one fitted series: what `gyrocal noise --json` writes per axis and
//! `gyrocal.noise()` returns in Python, from one definition.

use crate::{NoiseFit, Term, TERMS};
use gyrocal_stats::Row;
use serde::Serialize;
use std::collections::BTreeMap;

/// The JSON record of one series (the contract of `gyrocal noise --json`).
#[derive(Serialize, Debug)]
pub struct NoiseSeriesOut {
    /// The series' column name.
    pub column: String,
    /// Samples in the series.
    pub samples: usize,
    /// Samples missing (lost frames, time gaps, NaN): the gap-tolerant estimate was used.
    pub missing_samples: usize,
    /// Every term of the model as `<key>` and `<key>_stderr` ([`Term::key`]).
    #[serde(flatten)]
    pub terms: TermValues,
    /// The averaging window the data justify, s.
    pub recommended_window_s: f64,
    /// The window in samples.
    pub recommended_window_samples: usize,
    /// The model's deviation at the window, deg/s.
    pub recommended_window_residual_dps: f64,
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
    /// The Allan points.
    pub allan: AllanPoints,
}

/// The model's terms, written from the term list in its order: `<key>` and `<key>_stderr`
/// per term, and beside bias instability the τ where the slope read-off found it.
#[derive(Debug)]
pub struct TermValues {
    /// (term, value, standard error), in [`TERMS`] order.
    pub values: Vec<(Term, Option<f64>, Option<f64>)>,
    /// τ of the Allan floor the slope read-off took B from, s.
    pub bias_instability_tau_s: f64,
}

impl TermValues {
    /// The value of `t`.
    pub fn get(&self, t: Term) -> Option<f64> {
        self.values.iter().find(|v| v.0 == t).and_then(|v| v.1)
    }
}

impl Serialize for TermValues {
    fn serialize<S: serde::Serializer>(&self, ser: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let mut m = ser.serialize_map(None)?;
        for &(t, v, e) in &self.values {
            m.serialize_entry(t.key(), &v)?;
            m.serialize_entry(&format!("{}_stderr", t.key()), &e)?;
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

/// The JSON record of one fitted series.
pub fn series_out(column: &str, samples: usize, rows: &[Row], f: &NoiseFit) -> NoiseSeriesOut {
    let v = |t| f.get(t).value;
    let e = |t| f.get(t).stderr;
    NoiseSeriesOut {
        column: column.to_string(),
        samples,
        missing_samples: f.missing_samples,
        terms: TermValues {
            values: TERMS.iter().map(|&t| (t, v(t), e(t))).collect(),
            bias_instability_tau_s: f.slope.bias_instability_tau_s,
        },
        recommended_window_s: f.window.tau_s,
        recommended_window_samples: f.window.samples,
        recommended_window_residual_dps: f.window.residual_dps,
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
        allan: AllanPoints {
            tau_s: rows.iter().map(|r| r.tau_s).collect(),
            oadev_dps: rows.iter().map(|r| r.dev).collect(),
            ci_low_dps: rows.iter().map(|r| r.ci_low).collect(),
            ci_high_dps: rows.iter().map(|r| r.ci_high).collect(),
            fit_dps: f.fitted_dps.clone(),
        },
    }
}
