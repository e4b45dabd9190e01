//! # gyrocal-cal — temperature calibration of a three-axis gyro
//!
//! The lab procedure's model (§3.2), per axis: `calibrated = S(T)·measured − B(T)`, with S
//! (dimensionless) and B (deg/s) polynomials in the sensor temperature T (°C).
//!
//! * [`Method::LabProcedure`] reproduces the lab procedure's Excel steps exactly: sessions sorted by
//!   mean temperature form groups (a new group where a session's mean is over 2.5 °C from
//!   the group's first); per axis and group with a static session and a rotation about the
//!   axis, the OLS slope of true on measured over their samples, at the mean temp_c of
//!   those samples; S(T) the OLS line through (temperature, slope); Bias(T) the OLS line
//!   through each static session's (mean temp_c, mean measured).
//! * [`Method::Joint`] (default) fits the same model properly: weighted least squares over
//!   every sample of every session at once with its own temperature, polynomial orders by
//!   leave-one-temperature-out cross-validation, and cluster-robust standard errors. The
//!   lab procedure's Bias(T) is the static mean `B/S`, not `B`, so it is off by `B·(1 − 1/S)`
//!   (about 5 % of the bias for S ≈ 1.05): the summary reports the difference.
#![deny(missing_docs)]
// Index loops in the small dense solvers read like the textbook formulas.
#![allow(clippy::needless_range_loop)]

pub mod apply;
pub mod checks;
pub mod error;
pub mod export;
pub mod fit;
pub mod linalg;
pub mod manifest;
pub mod thermal;

pub use apply::{Applier, ApplyError, RangeCounts};
pub use checks::{check, median, CheckLimits, SessionChecks};
pub use error::{CalError, Curve, OptionConflict, Shortfall};
pub use fit::{
    cross_validate, errors, fit_joint_axis, fit_lab_axis, temperature_groups, valid_folds,
    without_group, AxisFit, CvCandidate, Method, Model, Orders, AXES, MAX_CV_ORDER,
};
pub use manifest::{load_sessions, mean, variance, Manifest, RateUnit, Session, Truth};

use error::cal_file;
use fit::support;
use gyrocal_model::{AxisCal, Calibration, Extrapolation, Poly};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The `format` tag of cal.json.
pub const FORMAT: &str = "gyrocal-calibration/1";

/// Fit options.
#[derive(Clone, Debug, PartialEq)]
pub struct FitOptions {
    /// Which fit.
    pub method: Method,
    /// Force the order of B(T) (joint only).
    pub order_bias: Option<usize>,
    /// Force the order of S(T) (joint only).
    pub order_sens: Option<usize>,
    /// Diagonal (per-axis) or full matrix model.
    pub model: Model,
    /// Check thresholds.
    pub limits: CheckLimits,
    /// S(T) of an earlier calibration, kept: only B(T) is fitted.
    pub sensitivity_from: Option<FixedSensitivity>,
    /// What the calibration does outside its range (written to cal.json).
    pub extrapolation: Extrapolation,
}

/// The default extrapolation: the tangent at the range's end for [`DEFAULT_MARGIN_C`] °C,
/// then held (docs/calibration.md gives the held-out measurements behind it).
pub const DEFAULT_EXTRAPOLATION: Extrapolation = Extrapolation::Linear {
    margin_c: DEFAULT_MARGIN_C,
};

/// How far beyond the calibrated range the default extrapolation follows the tangent, °C.
pub const DEFAULT_MARGIN_C: f64 = 10.0;

/// cal.json's `extrapolation`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ExtrapolationPolicy {
    /// Hold the value at the range's end (a file without the key).
    #[default]
    Clamp,
    /// The tangent at the range's end for `extrapolation_margin_c` °C, then held.
    Linear,
}

impl std::str::FromStr for ExtrapolationPolicy {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "clamp" => Ok(ExtrapolationPolicy::Clamp),
            "linear" => Ok(ExtrapolationPolicy::Linear),
            _ => Err(format!(
                "unknown extrapolation '{s}': use linear (the tangent at the range's end for a margin, then held) or clamp"
            )),
        }
    }
}

impl ExtrapolationPolicy {
    /// The model's extrapolation with a `linear` margin of `margin_c` °C.
    pub fn with_margin(self, margin_c: f64) -> Extrapolation {
        match self {
            ExtrapolationPolicy::Clamp => Extrapolation::Clamp,
            ExtrapolationPolicy::Linear => Extrapolation::Linear { margin_c },
        }
    }
}

impl Default for FitOptions {
    fn default() -> Self {
        Self {
            method: Method::Joint,
            order_bias: None,
            order_sens: None,
            model: Model::Diagonal,
            limits: CheckLimits::default(),
            sensitivity_from: None,
            extrapolation: DEFAULT_EXTRAPOLATION,
        }
    }
}

/// Mean and RMS of calibration error per axis, deg/s.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ErrorStats {
    /// Mean of (value − true), x y z.
    pub mean_error_dps: [f64; 3],
    /// RMS of (value − true), x y z.
    pub rms_error_dps: [f64; 3],
}

fn error_stats(per_axis: [Vec<f64>; 3]) -> ErrorStats {
    let m = |v: &Vec<f64>| mean(v);
    let r = |v: &Vec<f64>| (v.iter().map(|e| e * e).sum::<f64>() / v.len().max(1) as f64).sqrt();
    ErrorStats {
        mean_error_dps: [m(&per_axis[0]), m(&per_axis[1]), m(&per_axis[2])],
        rms_error_dps: [r(&per_axis[0]), r(&per_axis[1]), r(&per_axis[2])],
    }
}

/// One session (or segment, or ramp bin) in cal.json.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SessionReport {
    /// File as in the manifest.
    pub file: String,
    /// The part of the file: a segment's rows, a ramp bin; absent for a whole file.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub part: Option<String>,
    /// Samples.
    pub samples: usize,
    /// Sample rate, Hz.
    pub rate_hz: f64,
    /// Mean sensor temperature, °C (null without a temperature column).
    pub mean_temp_c: Option<f64>,
    /// Platform truth, deg/s (for a turn, its mean rate: angle / duration).
    pub true_rate_dps: [f64; 3],
    /// A turn's true angle, deg.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub true_angle_deg: Option<[f64; 3]>,
    /// A turn's integrated measured angle, deg.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub angle_before_deg: Option<[f64; 3]>,
    /// A turn's integrated calibrated angle, deg.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub angle_after_deg: Option<[f64; 3]>,
    /// Reference thermometer, °C.
    pub ref_temp_c: Option<f64>,
    /// Raw measured − true.
    pub before: ErrorStats,
    /// Calibrated − true.
    pub after: ErrorStats,
    /// Check results.
    pub checks: SessionChecks,
    /// A verification session, left out of the fit.
    #[serde(default)]
    pub verify: bool,
}

impl SessionReport {
    /// The file, with the part of it when it is a segment or a ramp bin.
    pub fn name(&self) -> String {
        manifest::part_name(&self.file, self.part.as_deref())
    }
}

/// One axis in cal.json.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AxisOut {
    /// S(T), ascending powers of temp_c.
    pub sensitivity: Vec<f64>,
    /// B(T), deg/s, ascending powers of temp_c.
    pub bias_dps: Vec<f64>,
    /// Standard errors of `sensitivity` (null where not estimable).
    #[serde(default)]
    pub sensitivity_stderr: Vec<Option<f64>>,
    /// Standard errors of `bias_dps`, deg/s.
    #[serde(default)]
    pub bias_stderr_dps: Vec<Option<f64>>,
    /// Cross-axis coefficients on the measured x, y, z (`"model": "matrix"`; own entry 0).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub cross_axis: Vec<f64>,
    /// Their standard errors.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub cross_axis_stderr: Vec<Option<f64>>,
    /// Covariance of (sensitivity…, bias_dps…) in that order, ascending powers of temp_c
    /// (null: the method gives none, as the lab procedure's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub covariance: Option<Vec<Vec<f64>>>,
    /// How far a session's bias lies from B(T) beyond the coefficients' uncertainty, deg/s:
    /// the larger of the joint fit's session-to-session scatter and the model error its
    /// cross-validation shows.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bias_model_error_dps: Option<f64>,
    /// The thermal-hysteresis term `h` of `B(T, Ṫ) = B(T) + h·Ṫ`, deg/s per °C/min, with `Ṫ`
    /// over the file's `temp_rate_window_s` (absent: none, the bias a function of T alone).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bias_dps_per_c_per_min: Option<f64>,
    /// Its standard error.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bias_dps_per_c_per_min_stderr: Option<f64>,
}

/// cal.json's `axes`: exactly x, y and z.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Axes {
    /// x.
    pub x: AxisOut,
    /// y.
    pub y: AxisOut,
    /// z.
    pub z: AxisOut,
}

impl Axes {
    /// From a function of the axis index (0 = x, 1 = y, 2 = z).
    pub fn from_fn(mut f: impl FnMut(usize) -> AxisOut) -> Axes {
        Axes {
            x: f(0),
            y: f(1),
            z: f(2),
        }
    }

    /// The axes in order, as an array.
    pub fn all(&self) -> [&AxisOut; 3] {
        [&self.x, &self.y, &self.z]
    }

    /// The axis named `name` (`x`, `y` or `z`).
    pub fn get(&self, name: &str) -> Option<&AxisOut> {
        AXES.iter().position(|n| *n == name).map(|k| self.all()[k])
    }

    /// (name, axis) in order.
    pub fn iter(&self) -> impl Iterator<Item = (&'static str, &AxisOut)> {
        AXES.iter().copied().zip(self.all())
    }

    /// The axes in order.
    pub fn values(&self) -> impl Iterator<Item = &AxisOut> {
        self.all().into_iter()
    }
}

impl std::ops::Index<usize> for Axes {
    type Output = AxisOut;
    /// Axis `k` (0 = x, 1 = y, 2 = z).
    fn index(&self, k: usize) -> &AxisOut {
        self.all()[k]
    }
}

impl std::ops::Index<&str> for Axes {
    type Output = AxisOut;
    /// The axis named `x`, `y` or `z` (names from [`AXES`]; another is a programming error).
    fn index(&self, name: &str) -> &AxisOut {
        match name {
            "x" => &self.x,
            "y" => &self.y,
            "z" => &self.z,
            _ => panic!("no axis '{name}': x, y or z"),
        }
    }
}

/// The 1σ uncertainty of one axis's calibration at one temperature.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AxisUncertainty {
    /// σ of S(T), dimensionless (coefficients only).
    pub sensitivity: f64,
    /// σ of the calibrated bias B(T) for a new session, deg/s: the coefficients' and the
    /// model error in quadrature.
    pub bias_dps: f64,
    /// Covariance of S(T) and B(T) from the coefficients, deg/s.
    pub cov_sensitivity_bias_dps: f64,
}

impl AxisOut {
    /// The 1σ uncertainty at a [`gyrocal_model::TempPoint`] (the model's evaluation point, so outside the
    /// range it follows the same tangent as the value), from the coefficient covariance
    /// `gᵀΣg` with `g_j = e^j + j·e^(j−1)·d` (`e` the evaluation temperature, `d` the
    /// distance along the tangent) and the model error; `None` without a covariance.
    pub fn uncertainty_at(&self, p: gyrocal_model::TempPoint) -> Option<AxisUncertainty> {
        let (ps, pb) = (self.sensitivity.len(), self.bias_dps.len());
        let (gs, gb) = (p.gradient(ps), p.gradient(pb));
        let (gs, gb) = (gs.get(..ps)?, gb.get(..pb)?);
        let q = |a: &[f64], b: &[f64], of_s: (bool, bool)| self.form(a, b, of_s);
        let model = self.bias_model_error_dps.unwrap_or(0.0);
        Some(AxisUncertainty {
            sensitivity: q(gs, gs, (true, true))?.max(0.0).sqrt(),
            bias_dps: (q(gb, gb, (false, false))?.max(0.0) + model * model).sqrt(),
            cov_sensitivity_bias_dps: q(gs, gb, (true, false))?,
        })
    }

    /// `aᵀ·Σ·b` over the coefficient covariance (S(T)'s coefficients first, then B(T)'s):
    /// `a` and `b` are gradients over S(T)'s coefficients where `of_s` says so, else over
    /// B(T)'s; `None` without a covariance of the polynomials' size.
    pub fn form(&self, a: &[f64], b: &[f64], of_s: (bool, bool)) -> Option<f64> {
        let cov = self.covariance.as_ref()?;
        let (ps, pb) = (self.sensitivity.len(), self.bias_dps.len());
        if cov.len() != ps + pb || cov.iter().any(|r| r.len() != ps + pb) {
            return None;
        }
        let off = |s: bool| if s { 0 } else { ps };
        let (ao, bo) = (off(of_s.0), off(of_s.1));
        let mut acc = 0.0;
        for (i, x) in a.iter().enumerate() {
            for (j, y) in b.iter().enumerate() {
                acc += x * cov.get(ao + i)?.get(bo + j)? * y;
            }
        }
        Some(acc)
    }

    /// The standard error `√(gᵀΣg)` of a linear function of S(T)'s coefficients (`of_s`)
    /// or B(T)'s with gradient `g`; `None` without a covariance.
    pub fn sigma_of(&self, g: &[f64], of_s: bool) -> Option<f64> {
        Some(self.form(g, g, (of_s, of_s))?.max(0.0).sqrt())
    }

    /// The 1σ uncertainty of the calibrated rate `S(T)·m − B(T) (+ Σ C_j·m_j)` of axis
    /// `axis` for the measured rates `measured_dps` at `p`, deg/s:
    /// `√(m²σ_S² + σ_B² − 2m·cov(S, B) + Σ_j m_j² σ_Cj²)` (cross-axis terms as
    /// independent); `None` without a covariance.
    pub fn rate_sigma_dps(
        &self,
        axis: usize,
        measured_dps: [f64; 3],
        p: gyrocal_model::TempPoint,
    ) -> Option<f64> {
        let u = self.uncertainty_at(p)?;
        let m = measured_dps[axis];
        let mut var = m * m * u.sensitivity * u.sensitivity + u.bias_dps * u.bias_dps
            - 2.0 * m * u.cov_sensitivity_bias_dps;
        for (j, se) in self.cross_axis_stderr.iter().enumerate() {
            if j != axis {
                var += (measured_dps[j] * se.unwrap_or(0.0)).powi(2);
            }
        }
        Some(var.max(0.0).sqrt())
    }
}

/// Cross-validation of one axis.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AxisCv {
    /// RMS of the held-out sessions' mean calibration error with the chosen orders, deg/s
    /// (null: nothing could be held out).
    pub rms_dps: Option<f64>,
    /// The model error cross-validation shows: the root of the held-out mean square error
    /// beyond the fold fits' coefficient uncertainty and the sessions' white noise
    /// ([`fit::cross_validate`]), 0 when there is none, deg/s (null: nothing held out).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub model_error_dps: Option<f64>,
    /// Chosen orders of S and B.
    pub sensitivity_order: usize,
    /// Chosen order of B.
    pub bias_order: usize,
    /// How the orders were chosen.
    pub chosen_by: String,
    /// Every candidate tried: (sensitivity order, bias order, RMS deg/s, folds).
    pub candidates: Vec<(usize, usize, Option<f64>, usize)>,
}

/// The comparison of the joint fit with the lab procedure, per axis.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MethodComparison {
    /// Largest |S_joint − S_lab| over the calibrated range.
    pub max_sensitivity_diff: f64,
    /// Largest |B_joint − B_lab| over the range, deg/s.
    pub max_bias_diff_dps: f64,
    /// RMS calibration error over all sessions with the lab procedure's coefficients, deg/s.
    pub lab_rms_error_dps: f64,
    /// The same with the joint coefficients, deg/s.
    pub joint_rms_error_dps: f64,
}

/// cal.json.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CalFile {
    /// [`FORMAT`].
    pub format: String,
    /// Sensor from the manifest.
    pub sensor: Option<String>,
    /// `joint`, `lab` (the lab procedure's method) or `bias-only`; [`CalFile::title`]
    /// is the name to show.
    pub method: Method,
    /// The method in words, for people reading the file.
    #[serde(default)]
    pub method_title: String,
    /// `diagonal` (default) or `matrix`.
    #[serde(default)]
    pub model: Model,
    /// `[low, high]` °C, the range the coefficients were fitted over. `null`: a
    /// calibration at one temperature (the sessions had no temperature), constant S and B,
    /// applied without temp_c.
    pub temp_range_c: Option<[f64; 2]>,
    /// Outside `temp_range_c`: `clamp` (the value at the range's end, held; a file without
    /// the key) or `linear` (the tangent at the end for `extrapolation_margin_c`, then held).
    #[serde(default)]
    pub extrapolation: ExtrapolationPolicy,
    /// How far the `linear` policy follows the tangent beyond the range, °C.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub extrapolation_margin_c: Option<f64>,
    /// Where S(T) came from when it was not fitted (a bias-only calibration).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sensitivity_source: Option<String>,
    /// x, y, z.
    pub axes: Axes,
    /// Per session, before and after.
    #[serde(default)]
    pub sessions: Vec<SessionReport>,
    /// Leave-one-temperature-out RMS error per axis (joint), deg/s.
    #[serde(default)]
    pub cross_validation_dps: Option<BTreeMap<String, AxisCv>>,
    /// The lab procedure's per-temperature slopes per axis: [[temp_c, slope], …].
    #[serde(default)]
    pub lab_slopes: BTreeMap<String, Vec<[f64; 2]>>,
    /// Joint vs the lab procedure, per axis (when both could be fitted).
    #[serde(default)]
    pub comparison: Option<BTreeMap<String, MethodComparison>>,
    /// Thermal lag: warming against cooling (or early against late) residual bias per axis.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub thermal_lag: Option<BTreeMap<String, thermal::ThermalLag>>,
    /// The window of the temperature's rate of change `Ṫ` (°C/min) of the axes'
    /// hysteresis terms, s ([`gyrocal_model::TempRate`]; absent: no term).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub temp_rate_window_s: Option<f64>,
    /// gyrocal version that wrote the file.
    #[serde(default)]
    pub gyrocal_version: String,
}

impl CalFile {
    /// The calibrated temperature range in words: `-15.8 .. 40.6 degC`, or that there is
    /// none.
    pub fn temp_range_text(&self) -> String {
        match self.temp_range_c {
            Some([lo, hi]) => format!("{lo:.1} .. {hi:.1} degC"),
            None => "one temperature (the sessions had no temp_c)".into(),
        }
    }

    /// The method as the product names it in reports and summaries.
    pub fn title(&self) -> &str {
        self.method.title()
    }

    /// Parses and validates cal.json text (`what` names it in messages).
    pub fn parse(text: &str, what: &str) -> Result<CalFile, CalError> {
        let mut c: CalFile = serde_json::from_str(text)
            .or_else(|e| cal_file(what, format!("not a gyrocal calibration file: {e}")))?;
        c.method_title = c.method.title().into();
        if c.format != FORMAT {
            return cal_file(what, format!("format '{}' is not {FORMAT}", c.format));
        }
        if let Some([lo, hi]) = c.temp_range_c {
            if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
                return cal_file(what, format!("temp_range_c [{lo}, {hi}] is not a range"));
            }
        } else if c
            .axes
            .values()
            .any(|a| a.sensitivity.len() > 1 || a.bias_dps.len() > 1)
        {
            return cal_file(
                what,
                "temp_range_c is null (a calibration at one temperature) but the coefficients depend on temperature",
            );
        }
        c.model().map_err(|e| e.within(what))?;
        Ok(c)
    }

    /// The temperatures of the lab procedure's slope columns: the distinct slope temperatures over
    /// all axes (within [`fit::GROUP_TOLERANCE_C`]), ascending.
    pub fn slope_temperatures(&self) -> Vec<f64> {
        let mut ts: Vec<f64> = self
            .lab_slopes
            .values()
            .flat_map(|v| v.iter().map(|p| p[0]))
            .collect();
        ts.sort_by(f64::total_cmp);
        let mut cols: Vec<f64> = Vec::new();
        for t in ts {
            if cols
                .last()
                .is_none_or(|&l| (t - l).abs() > fit::GROUP_TOLERANCE_C)
            {
                cols.push(t);
            }
        }
        cols
    }

    /// The lab procedure's slope of `axis` in the column at `temp_c`, if that axis has one there.
    pub fn slope_at(&self, axis: &str, temp_c: f64) -> Option<f64> {
        self.lab_slopes
            .get(axis)?
            .iter()
            .find(|p| (p[0] - temp_c).abs() <= fit::GROUP_TOLERANCE_C)
            .map(|p| p[1])
    }

    /// The extrapolation policy of the file.
    pub fn extrapolation(&self) -> Result<Extrapolation, CalError> {
        match (self.extrapolation, self.extrapolation_margin_c) {
            (ExtrapolationPolicy::Clamp, None) => Ok(Extrapolation::Clamp),
            (ExtrapolationPolicy::Linear, Some(m)) if m.is_finite() && m >= 0.0 => {
                Ok(Extrapolation::Linear { margin_c: m })
            }
            (ExtrapolationPolicy::Linear, Some(m)) => cal_file(
                "extrapolation_margin_c",
                format!("must be a finite number of degC, 0 or more, got {m}"),
            ),
            (ExtrapolationPolicy::Linear, None) => cal_file(
                "extrapolation",
                "\"linear\" needs extrapolation_margin_c (degC)",
            ),
            (ExtrapolationPolicy::Clamp, Some(_)) => cal_file(
                "extrapolation_margin_c",
                "goes with extrapolation \"linear\"; this file says \"clamp\"",
            ),
        }
    }

    /// The extrapolation in words, for summaries and the report.
    pub fn extrapolation_text(&self) -> String {
        match self.extrapolation() {
            Ok(Extrapolation::Linear { margin_c }) => format!(
                "outside the range: the tangent at the nearer end for {margin_c} degC, then held"
            ),
            _ => "outside the range: the value at the nearer end, held (clamped)".into(),
        }
    }

    /// The shared no_std model.
    pub fn model(&self) -> Result<Calibration, CalError> {
        let extrapolation = self.extrapolation()?;
        let mut axes = [AxisCal::IDENTITY; 3];
        for (i, (name, a)) in self.axes.iter().enumerate() {
            if a.sensitivity
                .iter()
                .chain(&a.bias_dps)
                .any(|v| !v.is_finite())
            {
                return cal_file(
                    format!("axes.{name}"),
                    "coefficients must be finite numbers",
                );
            }
            let mut cross = [0.0; 3];
            match a.cross_axis.len() {
                0 => {}
                3 if a.cross_axis.iter().all(|v| v.is_finite()) && a.cross_axis[i] == 0.0 => {
                    cross.copy_from_slice(&a.cross_axis)
                }
                _ => {
                    return cal_file(
                        format!("axes.{name}.cross_axis"),
                        format!("must be three finite numbers [x, y, z] with {name} itself 0"),
                    )
                }
            }
            axes[i] = AxisCal {
                sensitivity: Poly::new(&a.sensitivity)
                    .or_else(|e| cal_file(format!("axes.{name}.sensitivity"), e.to_string()))?,
                bias_dps: Poly::new(&a.bias_dps)
                    .or_else(|e| cal_file(format!("axes.{name}.bias_dps"), e.to_string()))?,
                cross,
            };
        }
        let rate_term = match self.temp_rate_window_s {
            None => None,
            Some(w) if w.is_finite() && w > 0.0 => {
                let h = self
                    .axes
                    .all()
                    .map(|a| a.bias_dps_per_c_per_min.unwrap_or(0.0));
                if !h.iter().all(|v| v.is_finite()) {
                    return cal_file(
                        "axes.*.bias_dps_per_c_per_min".to_string(),
                        "must be finite numbers",
                    );
                }
                Some(gyrocal_model::RateTerm {
                    window_s: w,
                    bias_dps_per_c_per_min: h,
                })
            }
            Some(w) => {
                return cal_file(
                    "temp_rate_window_s".to_string(),
                    format!("must be a positive number of seconds, got {w}"),
                )
            }
        };
        Ok(Calibration {
            temp_range_c: self.temp_range_c.unwrap_or(UNBOUNDED_C),
            extrapolation,
            axes,
            rate_term,
        })
    }
}

/// Everything `gyrocal fit` produces.
#[derive(Clone, Debug)]
pub struct CalResult {
    /// cal.json.
    pub file: CalFile,
    /// Fitted axes of the chosen method (with covariances).
    pub axes: Vec<AxisFit>,
    /// The lab procedure's fit, when the campaign supports it.
    pub lab_axes: Option<Vec<AxisFit>>,
    /// Warnings (not errors) for the user.
    pub warnings: Vec<String>,
}

fn opt(v: &[f64]) -> Vec<Option<f64>> {
    v.iter().map(|x| x.is_finite().then_some(*x)).collect()
}

/// A campaign checked for a fit: the sessions fitted (verification sessions left out),
/// their temperature groups, whether they carry temperatures, and the warnings so far.
struct Checked {
    sessions: Vec<Session>,
    groups: Vec<Vec<usize>>,
    has_temp: bool,
    warnings: Vec<String>,
}

/// The lab procedure's lines where the campaign allows them: the slope table (always), the
/// three axes' fits, or why an axis could not be fitted.
struct LabFit {
    slopes: BTreeMap<String, Vec<[f64; 2]>>,
    axes: Option<Vec<AxisFit>>,
    err: Option<CalError>,
}

/// Fits a campaign: the campaign checked (`validate`), the method chosen
/// (`choose_method`), what it can determine (`check_support`), the lab procedure's lines
/// (`lab_fit`), the fit of the method (`fit_axes`) and the calibration file assembled with
/// its session reports, comparison and thermal-lag check (`assemble`).
pub fn calibrate(
    m: &Manifest,
    all_sessions: &[Session],
    o: &FitOptions,
) -> Result<CalResult, CalError> {
    let mut c = validate(m, all_sessions, o)?;
    let (method, fixed) = choose_method(&mut c, o)?;
    check_support(m, &mut c, o, method, fixed.is_some())?;
    let range = temp_range(&c);
    let lab = lab_fit(&c);
    let (mut axes, mut cv) = fit_axes(
        m,
        &mut c,
        o,
        method,
        fixed.as_ref(),
        &lab,
        range.unwrap_or(UNBOUNDED_C),
    )?;
    let trials = match (&mut cv, c.has_temp, range) {
        (Some(cv), true, Some(r)) => hysteresis(&c, &mut axes, cv, o, fixed.as_ref(), r),
        _ => BTreeMap::new(),
    };
    let mut result = assemble(
        m,
        all_sessions,
        c,
        o,
        (method, fixed),
        range,
        lab,
        (axes, cv),
    );
    if let Some(lag) = &mut result.file.thermal_lag {
        for (name, trial) in trials {
            result.warnings.push(format!("{name}: {}", trial.summary()));
            if let Some(l) = lag.get_mut(&name) {
                l.hysteresis = Some(trial);
            }
        }
    }
    Ok(result)
}

/// The thermal-hysteresis model, tried where the thermal-lag check flags an axis of the fit
/// as it stands: for each window of [`manifest::RATE_WINDOWS_S`], the axis's chosen orders
/// with a term `h·Ṫ` in the bias, cross-validated on the same folds as without it. The
/// window with the lowest total held-out error over the flagged axes is taken; an axis
/// keeps the term (refitted on every session) only where it lowers that axis's held-out
/// error. Returns each flagged axis's trial.
fn hysteresis(
    c: &Checked,
    axes: &mut [AxisFit],
    cv: &mut BTreeMap<String, AxisCv>,
    o: &FitOptions,
    fixed: Option<&FixedSensitivity>,
    range: [f64; 2],
) -> BTreeMap<String, thermal::HysteresisTrial> {
    let (sessions, groups) = (&c.sessions[..], &c.groups);
    let model = Calibration {
        temp_range_c: range,
        extrapolation: o.extrapolation,
        axes: [axes[0].model(), axes[1].model(), axes[2].model()],
        rate_term: None,
    };
    let flagged: Vec<usize> = thermal::check(sessions, &model)
        .iter()
        .filter(|(_, l)| l.significant)
        .filter_map(|(n, _)| AXES.iter().position(|a| a == n))
        .collect();
    let all: Vec<usize> = (0..sessions.len()).collect();
    // per flagged axis: its orders, folds, held-out error without the term, and with it
    // at each window
    let mut tried = Vec::new();
    for &axis in &flagged {
        let Some(a) = cv.get(AXES[axis]) else {
            continue;
        };
        let base = Orders::new(
            a.sensitivity_order,
            a.bias_order,
            o.model == Model::Matrix,
            fixed.map(|f| f.polys[axis]),
        );
        let folds = fit::valid_folds(sessions, groups, axis, base);
        if folds.is_empty() {
            continue;
        }
        let without = cross_validate(sessions, groups, &folds, axis, base, range).rms_dps;
        let with: Vec<f64> = (0..manifest::RATE_WINDOWS_S.len())
            .map(|w| {
                let o = Orders {
                    rate_window: Some(w),
                    ..base
                };
                cross_validate(sessions, groups, &folds, axis, o, range).rms_dps
            })
            .collect();
        if without.is_finite() {
            tried.push((axis, base, without, with));
        }
    }
    let total = |w: usize| -> f64 {
        tried
            .iter()
            .map(|(_, _, without, with)| {
                let v = if with[w].is_finite() {
                    with[w].min(*without)
                } else {
                    *without
                };
                v * v
            })
            .sum()
    };
    let Some(best) =
        (0..manifest::RATE_WINDOWS_S.len()).min_by(|&a, &b| total(a).total_cmp(&total(b)))
    else {
        return BTreeMap::new();
    };
    let mut out = BTreeMap::new();
    for (axis, base, without, with) in tried {
        let o = Orders {
            rate_window: Some(best),
            ..base
        };
        let Ok(mut f) = fit_joint_axis(sessions, &all, axis, o) else {
            continue;
        };
        if let Some(fs) = fixed {
            fs.lend_stderr(&mut f, axis);
        }
        let Some(r) = f.rate_term else {
            continue;
        };
        let adopted = with[best].is_finite() && with[best] < without;
        if adopted {
            axes[axis] = f;
            if let Some(a) = cv.get_mut(AXES[axis]) {
                a.rms_dps = Some(with[best]);
                a.chosen_by.push_str(&format!(
                    "; with a thermal-hysteresis term over {:.0} min",
                    r.window_s / 60.0
                ));
            }
        }
        out.insert(
            AXES[axis].to_string(),
            thermal::HysteresisTrial {
                window_s: r.window_s,
                held_out_rms_dps: [without, with[best]],
                bias_dps_per_c_per_min: [r.bias_dps_per_c_per_min, r.stderr],
                adopted,
            },
        );
    }
    out
}

/// The campaign's sessions checked for a fit: some to fit, a temperature column in all or
/// none, temperatures for the lab procedure's method.
fn validate(m: &Manifest, all_sessions: &[Session], o: &FitOptions) -> Result<Checked, CalError> {
    // verification sessions (`verify = true`) stay out of the fit; all are reported
    let fit_sessions: Vec<Session> = all_sessions
        .iter()
        .filter(|s| !s.entry.verify)
        .cloned()
        .collect();
    let sessions = &fit_sessions[..];
    if sessions.is_empty() {
        return Err(Shortfall::NoSessions {
            manifest: m.path.clone(),
            verification: all_sessions.len(),
        }
        .into());
    }
    let mut warnings = Vec::new();
    for s in sessions {
        warnings.extend(s.warnings.iter().cloned());
    }
    // a temperature column in every session, or in none (a one-temperature calibration)
    let with_temp = all_sessions.iter().filter(|s| s.has_temp).count();
    if with_temp != 0 && with_temp != all_sessions.len() {
        let s = all_sessions
            .iter()
            .find(|s| !s.has_temp)
            .unwrap_or(&all_sessions[0]);
        return Err(Shortfall::TemperatureMissing {
            manifest: m.path.clone(),
            session: s.entry.file.clone(),
        }
        .into());
    }
    let has_temp = with_temp > 0;
    if !has_temp && o.method == Method::LabProcedure {
        return Err(Shortfall::LabNeedsTemperatures {
            manifest: m.path.clone(),
        }
        .into());
    }
    let groups = temperature_groups(&fit_sessions);
    Ok(Checked {
        sessions: fit_sessions,
        groups,
        has_temp,
        warnings,
    })
}

/// The method the campaign gets (a given S(T), or no turn at all, makes the fit bias-only)
/// and the S(T) it keeps fixed.
fn choose_method(
    c: &mut Checked,
    o: &FitOptions,
) -> Result<(Method, Option<FixedSensitivity>), CalError> {
    let (sessions, warnings) = (&c.sessions, &mut c.warnings);
    let mut method = o.method;
    let fixed = match (&o.sensitivity_from, method) {
        (Some(_), Method::LabProcedure) => {
            return Err(OptionConflict::SensitivityFromWithLabProcedure.into())
        }
        (Some(f), _) => {
            method = Method::BiasOnly;
            Some(f.clone())
        }
        (None, Method::BiasOnly) => Some(FixedSensitivity::unity()),
        (None, Method::Joint) if !sessions.iter().any(|s| (0..3).any(|a| s.rotates_about(a))) => {
            warnings.push("no session turns: a bias-only calibration, B(T) per axis with S = 1; an earlier calibration given as the sensitivity source keeps its S(T)".into());
            method = Method::BiasOnly;
            Some(FixedSensitivity::unity())
        }
        (None, _) => None,
    };
    Ok((method, fixed))
}

/// What the campaign can determine: a rotation about every axis where S is fitted, the
/// matrix model's rotations about one axis alone; warnings for what it determines poorly.
fn check_support(
    m: &Manifest,
    c: &mut Checked,
    o: &FitOptions,
    method: Method,
    fixed: bool,
) -> Result<(), CalError> {
    let (sessions, groups, has_temp) = (&c.sessions[..], &c.groups, c.has_temp);
    let warnings = &mut c.warnings;
    let all: Vec<usize> = (0..sessions.len()).collect();
    // what the campaign can determine
    if groups.len() < 2 {
        if has_temp {
            warnings.push(format!(
                "all sessions are at one temperature (about {:.1} degC): S and B are fitted as constants; record static sessions at other temperatures (the lab procedure: -16, 10, 25, 40 degC) and rotations at two of them for their temperature dependence",
                sessions[0].mean_temp_c()
            ));
        } else {
            warnings.push("the sessions have no temperature column: S and B are fitted as constants, a calibration at one temperature".into());
        }
    }
    if !fixed {
        for (axis, name) in AXES.iter().enumerate() {
            let (rot, _) = support(sessions, groups, &all, axis);
            if rot == 0 {
                return Err(Shortfall::NoRotation {
                    manifest: m.path.clone(),
                    axis: name,
                }
                .into());
            }
            if rot == 1 && groups.len() > 1 {
                warnings.push(format!(
                    "rotations about {name} at one temperature only: S_{name}(T) is fitted as a constant; record a rotation at a second temperature to see its temperature dependence"
                ));
            }
            if let Some(s) = sessions
                .iter()
                .find(|s| s.is_turn() && s.rotates_about(axis))
            {
                let mean_dps = s.true_rate_dps()[axis];
                if mean_dps.abs() < 1.0 {
                    warnings.push(format!(
                        "{}: the turn about {name} averages {mean_dps:.3} deg/s: a slow turn weighs the bias heavily in its angle; turn faster",
                        s.name()
                    ));
                }
            }
        }
    }
    if o.model == Model::Matrix {
        if method != Method::Joint {
            return Err(OptionConflict::MatrixModelNeedsJoint.into());
        }
        // a cross-axis term on axis j is measured by a rotation about j alone
        for (axis, name) in AXES.iter().enumerate() {
            if !sessions.iter().any(|s| s.rotates_about_only(axis)) {
                warnings.push(format!(
                    "{}: no rotation about {name} alone, so the other axes' cross-axis terms on {name} are not fitted (null in cal.json, 0 when applied); record one to measure them",
                    m.path.display()
                ));
            }
        }
    }
    if sessions.iter().any(|s| {
        matches!(
            s.truth,
            Truth::Angle {
                uncertainty_deg: 0.0,
                ..
            }
        )
    }) {
        warnings.push("turn angles are taken as exact (no angle_uncertainty_deg): the sensitivity's standard error counts only the rate noise integrated over each turn; give angle_uncertainty_deg (a hand turn to a mark is good to about 0.5 to 1 deg)".into());
    }
    if !sessions.iter().any(Session::is_static) {
        warnings.push("no static session: the bias rests on the rotation sessions alone".into());
    }
    Ok(())
}

/// The temperatures the sessions span, °C (`None` without temperatures).
fn temp_range(c: &Checked) -> Option<[f64; 2]> {
    let sessions = &c.sessions;
    if c.has_temp {
        let lo = sessions
            .iter()
            .flat_map(|s| s.temp_c.iter().copied())
            .fold(f64::INFINITY, f64::min);
        let hi = sessions
            .iter()
            .flat_map(|s| s.temp_c.iter().copied())
            .fold(f64::NEG_INFINITY, f64::max);
        Some([lo, hi])
    } else {
        None
    }
}

/// The lab procedure's lines per axis, fitted wherever the campaign allows.
fn lab_fit(c: &Checked) -> LabFit {
    let (sessions, groups) = (&c.sessions[..], &c.groups);
    let mut lab_slopes = BTreeMap::new();
    let mut lab_axes = Vec::new();
    let mut lab_err = None;
    for axis in 0..3 {
        match fit_lab_axis(sessions, groups, axis) {
            Ok((f, sl)) => {
                lab_slopes.insert(
                    AXES[axis].to_string(),
                    sl.iter().map(|&(t, s)| [t, s]).collect(),
                );
                lab_axes.push(f);
            }
            Err(e) => {
                lab_slopes.insert(
                    AXES[axis].to_string(),
                    groups
                        .iter()
                        .filter_map(|g| fit::lab_group_slope(sessions, g, axis))
                        .map(|(t, s)| [t, s])
                        .collect(),
                );
                lab_err = Some(e);
            }
        }
    }
    LabFit {
        slopes: lab_slopes,
        axes: (lab_axes.len() == 3 && c.has_temp).then_some(lab_axes),
        err: lab_err,
    }
}

/// The method's fit of the three axes, with the cross-validation of the joint fit.
#[allow(clippy::type_complexity)]
fn fit_axes(
    m: &Manifest,
    c: &mut Checked,
    o: &FitOptions,
    method: Method,
    fixed: Option<&FixedSensitivity>,
    lab: &LabFit,
    clamp_range: [f64; 2],
) -> Result<(Vec<AxisFit>, Option<BTreeMap<String, AxisCv>>), CalError> {
    let (sessions, groups) = (&c.sessions[..], &c.groups);
    let (mut axes, cv) = match method {
        Method::LabProcedure => {
            if o.order_bias.is_some() || o.order_sens.is_some() {
                return Err(OptionConflict::OrdersWithLabProcedure.into());
            }
            match &lab.axes {
                Some(a) => (a.clone(), None),
                None => {
                    return Err(lab.err.clone().unwrap_or_else(|| {
                        Shortfall::LabNeedsTemperatures {
                            manifest: m.path.clone(),
                        }
                        .into()
                    }))
                }
            }
        }
        Method::Joint | Method::BiasOnly => {
            if fixed.is_some() && o.order_sens.is_some() {
                return Err(OptionConflict::SensitivityOrderWithBiasOnly.into());
            }
            let mut axes = Vec::new();
            let mut cvs = BTreeMap::new();
            for axis in 0..3 {
                let (f, cv) = joint_axis_with_orders(
                    sessions,
                    groups,
                    axis,
                    o,
                    clamp_range,
                    fixed.map(|f| f.polys[axis]),
                )?;
                axes.push(f);
                cvs.insert(AXES[axis].to_string(), cv);
            }
            (axes, Some(cvs))
        }
    };
    if let Some(f) = fixed {
        for (axis, a) in axes.iter_mut().enumerate() {
            f.lend_stderr(a, axis);
        }
    }
    for (axis, a) in axes.iter().enumerate() {
        if a.sensitivity.first().is_some_and(|&s0| s0 < 0.0) && a.sensitivity.len() == 1 {
            c.warnings.push(format!(
                "the sensitivity of {} is negative ({:.4}): the sign of its rotations disagrees with the sensor's axis; check the sign of true_rate_dps / true_angle_deg (right-hand rule about the sensor's {} axis)",
                AXES[axis],
                a.sensitivity[0],
                AXES[axis]
            ));
        }
    }
    Ok((axes, cv))
}

/// The calibration file and the result: the model, the session reports, the comparison of
/// the methods, the thermal-lag check.
#[allow(clippy::too_many_arguments, clippy::type_complexity)]
fn assemble(
    m: &Manifest,
    all_sessions: &[Session],
    c: Checked,
    o: &FitOptions,
    (method, fixed): (Method, Option<FixedSensitivity>),
    range: Option<[f64; 2]>,
    lab: LabFit,
    (axes, cv): (Vec<AxisFit>, Option<BTreeMap<String, AxisCv>>),
) -> CalResult {
    let Checked {
        sessions,
        has_temp,
        mut warnings,
        ..
    } = c;
    let sessions = &sessions[..];
    let clamp_range = range.unwrap_or(UNBOUNDED_C);
    let LabFit {
        slopes: lab_slopes,
        axes: lab_axes,
        ..
    } = lab;
    let rate_window_s = axes.iter().find_map(|a| a.rate_term.map(|r| r.window_s));
    let model = Calibration {
        temp_range_c: clamp_range,
        extrapolation: o.extrapolation,
        axes: [axes[0].model(), axes[1].model(), axes[2].model()],
        rate_term: rate_window_s.map(|w| gyrocal_model::RateTerm {
            window_s: w,
            bias_dps_per_c_per_min: [0, 1, 2]
                .map(|k| axes[k].rate_term.map_or(0.0, |r| r.bias_dps_per_c_per_min)),
        }),
    };
    let reports = session_reports(all_sessions, &model, &o.limits);
    let comparison = match (&lab_axes, method, range) {
        (Some(lab), Method::Joint, Some(r)) => Some(compare(sessions, lab, &axes, r)),
        _ => None,
    };
    let thermal_lag = if has_temp {
        let lag = thermal::check(sessions, &model);
        for (name, l) in &lag {
            if l.significant {
                warnings.push(format!("{name}: {}", l.summary()));
            }
        }
        (!lag.is_empty()).then_some(lag)
    } else {
        None
    };
    let file = CalFile {
        format: FORMAT.into(),
        sensor: m.sensor.clone(),
        method,
        method_title: method.title().into(),
        model: o.model,
        temp_range_c: range,
        extrapolation: match o.extrapolation {
            Extrapolation::Clamp => ExtrapolationPolicy::Clamp,
            Extrapolation::Linear { .. } => ExtrapolationPolicy::Linear,
        },
        extrapolation_margin_c: match o.extrapolation {
            Extrapolation::Clamp => None,
            Extrapolation::Linear { margin_c } => Some(margin_c),
        },
        sensitivity_source: fixed.as_ref().map(|f| f.source.clone()),
        axes: Axes::from_fn(|k| {
            let (n, f) = (&AXES[k], &axes[k]);
            AxisOut {
                sensitivity: f.sensitivity.clone(),
                bias_dps: f.bias_dps.clone(),
                sensitivity_stderr: opt(&f.sensitivity_stderr),
                bias_stderr_dps: opt(&f.bias_stderr_dps),
                cross_axis: if o.model == Model::Matrix {
                    f.cross.clone()
                } else {
                    Vec::new()
                },
                cross_axis_stderr: if o.model == Model::Matrix {
                    opt(&f.cross_stderr)
                } else {
                    Vec::new()
                },
                covariance: f.sb_covariance(),
                bias_model_error_dps: f.session_scatter_dps.is_finite().then(|| {
                    let cv = cv
                        .as_ref()
                        .and_then(|c| c.get(*n))
                        .and_then(|c| c.model_error_dps)
                        .unwrap_or(0.0);
                    f.session_scatter_dps.max(cv)
                }),
                bias_dps_per_c_per_min: f.rate_term.map(|r| r.bias_dps_per_c_per_min),
                bias_dps_per_c_per_min_stderr: f.rate_term.map(|r| r.stderr),
            }
        }),
        sessions: reports,
        cross_validation_dps: cv,
        lab_slopes,
        comparison,
        thermal_lag,
        temp_rate_window_s: rate_window_s,
        gyrocal_version: env!("CARGO_PKG_VERSION").into(),
    };
    CalResult {
        file,
        axes,
        lab_axes,
        warnings,
    }
}

/// The clamp range of a calibration without temperature: none.
pub const UNBOUNDED_C: [f64; 2] = [f64::NEG_INFINITY, f64::INFINITY];

impl FixedSensitivity {
    /// Gives `a`, a fit of `axis` with this S(T), what the source knew of S(T): its
    /// standard errors and variances (covariances between its coefficients are not kept
    /// in cal.json's stderr).
    fn lend_stderr(&self, a: &mut AxisFit, axis: usize) {
        a.sensitivity_stderr = self.stderr[axis].clone();
        for (k, se) in self.stderr[axis].iter().enumerate() {
            if let Some(row) = a.cov.get_mut(k) {
                if let Some(v) = row.get_mut(k) {
                    *v = if se.is_finite() { se * se } else { 0.0 };
                }
            }
        }
    }
}

/// S(T) per axis taken as given by a bias-only calibration.
#[derive(Clone, Debug, PartialEq)]
pub struct FixedSensitivity {
    /// Where it came from, for cal.json and the report.
    pub source: String,
    /// S(T) of x, y, z.
    pub polys: [Poly; 3],
    /// Their standard errors, where the source knew them.
    pub stderr: [Vec<f64>; 3],
}

impl FixedSensitivity {
    /// S = 1 on every axis: the sensor's nominal scale.
    pub fn unity() -> Self {
        FixedSensitivity {
            source: "1 (nominal: no rotation measured it)".into(),
            polys: [Poly::constant(1.0); 3],
            stderr: [vec![f64::NAN], vec![f64::NAN], vec![f64::NAN]],
        }
    }

    /// S(T) of an earlier calibration (`what` names it).
    pub fn from_cal(c: &CalFile, what: &str) -> Result<Self, CalError> {
        let m = c.model().map_err(|e| e.within(what))?;
        let se = |n: &str| -> Vec<f64> {
            c.axes[n]
                .sensitivity_stderr
                .iter()
                .map(|v| v.unwrap_or(f64::NAN))
                .collect()
        };
        Ok(FixedSensitivity {
            source: format!("{what} ({})", c.title()),
            polys: [0, 1, 2].map(|a| m.axes[a].sensitivity),
            stderr: [se("x"), se("y"), se("z")],
        })
    }
}

/// A polynomial's highest term is kept only beyond this many standard errors from zero in
/// the fit of all sessions (after cross-validation chose the orders).
pub const ORDER_Z: f64 = 2.0;

/// A term of one order more than cross-validation chose is added where the fit of all
/// sessions puts it beyond this many standard errors from zero.
pub const ORDER_UP_Z: f64 = 4.0;

/// The cross-validated orders `start`, checked against the fit of all sessions (the
/// sandwich covariance of the random-effect model): raised while a term of one order more
/// in B(T), then in S(T), is beyond [`ORDER_UP_Z`] standard errors from zero (a curvature
/// the whole campaign shows, which holding out the end temperatures cannot judge: a
/// quadratic through three temperatures extrapolated to the fourth), then lowered, not
/// below a straight line, while the highest term of B(T), then of S(T), is within
/// [`ORDER_Z`] (a curvature the held-out temperatures favoured by chance). Only orders
/// among the candidates are taken. Returns the orders, whether they moved, and the fit of
/// all sessions at them (`None` if it failed: the caller's fit says why).
fn significant_orders(
    sessions: &[Session],
    all: &[usize],
    axis: usize,
    start: CvCandidate,
    cands: &[CvCandidate],
) -> (CvCandidate, bool, Option<AxisFit>) {
    // each candidate with the fit of all sessions at its orders
    let candidate = |o: Orders| -> Option<(CvCandidate, AxisFit)> {
        let c = cands.iter().find(|d| d.orders == o)?.clone();
        let f = fit_joint_axis(sessions, all, axis, o).ok()?;
        Some((c, f))
    };
    // |highest coefficient| / its standard error (basis-free: the highest power's)
    let t_bias = |f: &AxisFit| {
        f.bias_dps[f.bias_dps.len() - 1].abs() / f.bias_stderr_dps[f.bias_stderr_dps.len() - 1]
    };
    let t_sens = |f: &AxisFit| {
        f.sensitivity[f.sensitivity.len() - 1].abs()
            / f.sensitivity_stderr[f.sensitivity_stderr.len() - 1]
    };
    let mut c = start.clone();
    let mut f = fit_joint_axis(sessions, all, axis, start.orders).ok();
    loop {
        let o = c.orders;
        let up_b = candidate(Orders {
            bias: o.bias + 1,
            ..o
        })
        .filter(|(_, g)| t_bias(g) > ORDER_UP_Z);
        let up_s = || {
            candidate(Orders {
                sensitivity: o.sensitivity + 1,
                ..o
            })
            .filter(|(_, g)| o.fixed_sensitivity.is_none() && t_sens(g) > ORDER_UP_Z)
        };
        match up_b.or_else(up_s) {
            Some((d, g)) => (c, f) = (d, Some(g)),
            None => break,
        }
    }
    while let Some(cur) = &f {
        let o = c.orders;
        let down = if o.bias > 1 && t_bias(cur) <= ORDER_Z {
            candidate(Orders {
                bias: o.bias - 1,
                ..o
            })
        } else if o.fixed_sensitivity.is_none() && o.sensitivity > 1 && t_sens(cur) <= ORDER_Z {
            candidate(Orders {
                sensitivity: o.sensitivity - 1,
                ..o
            })
        } else {
            None
        };
        match down {
            Some((d, g)) => (c, f) = (d, Some(g)),
            None => break,
        }
    }
    let moved = c.orders != start.orders;
    (c, moved, f)
}

/// Before/after errors and checks of every session under `model` (sample temperatures
/// clamped to its range).
pub fn session_reports(
    sessions: &[Session],
    model: &Calibration,
    limits: &CheckLimits,
) -> Vec<SessionReport> {
    sessions
        .iter()
        .map(|s| {
            let truth = s.true_rate_dps();
            let calibrated_angle = |a: usize| {
                (0..s.len())
                    .map(|k| {
                        let m3 = [0, 1, 2].map(|j| s.rate_dps[j][k]);
                        model.apply(m3, s.temp_c[k]).rate_dps[a]
                    })
                    .sum::<f64>()
                    / s.rate_hz
            };
            SessionReport {
                file: s.entry.file.clone(),
                part: s.part.clone(),
                samples: s.len(),
                rate_hz: s.rate_hz,
                mean_temp_c: s.has_temp.then(|| s.mean_temp_c()),
                true_rate_dps: truth,
                true_angle_deg: s.true_angle_deg(),
                angle_before_deg: s.is_turn().then(|| s.measured_angle_deg()),
                angle_after_deg: s.is_turn().then(|| [0, 1, 2].map(calibrated_angle)),
                ref_temp_c: s.entry.ref_temp_c,
                before: error_stats([0, 1, 2].map(|a| {
                    fit::as_known(s, s.rate_dps[a].iter().map(|v| v - truth[a]).collect())
                })),
                after: error_stats([0, 1, 2].map(|a| errors(s, a, model))),
                checks: check(s, limits),
                verify: s.entry.verify,
            }
        })
        .collect()
}

fn joint_axis_with_orders(
    sessions: &[Session],
    groups: &[Vec<usize>],
    axis: usize,
    o: &FitOptions,
    range: [f64; 2],
    fixed: Option<Poly>,
) -> Result<(AxisFit, AxisCv), CalError> {
    let all: Vec<usize> = (0..sessions.len()).collect();
    let (rot, n_groups) = support(sessions, groups, &all, axis);
    let name = AXES[axis];
    if let Some(k) = o.order_sens {
        if k + 1 > rot {
            return Err(Shortfall::OrderNeedsTemperatures {
                axis: name,
                curve: Curve::Sensitivity,
                order: k,
                have: rot,
            }
            .into());
        }
    }
    if let Some(k) = o.order_bias {
        if k + 1 > n_groups {
            return Err(Shortfall::OrderNeedsTemperatures {
                axis: name,
                curve: Curve::Bias,
                order: k,
                have: n_groups,
            }
            .into());
        }
    }
    // candidate orders: what leave-one-temperature-out can still judge
    let sens_cands: Vec<usize> = match o.order_sens {
        _ if fixed.is_some() => vec![0],
        Some(k) => vec![k],
        None if rot >= 3 => (0..=MAX_CV_ORDER.min(rot - 2)).collect(),
        None => vec![rot - 1],
    };
    let bias_cands: Vec<usize> = match o.order_bias {
        Some(k) => vec![k],
        None if n_groups >= 3 => (0..=MAX_CV_ORDER.min(n_groups - 2)).collect(),
        None => vec![n_groups - 1],
    };
    let cross = o.model == Model::Matrix;
    let max = Orders::new(
        *sens_cands.iter().max().unwrap_or(&0),
        *bias_cands.iter().max().unwrap_or(&0),
        cross,
        fixed,
    );
    let folds = fit::valid_folds(sessions, groups, axis, max);
    let held: Vec<String> = folds
        .iter()
        .map(|&g| {
            format!(
                "{:.1}",
                mean(
                    &groups[g]
                        .iter()
                        .map(|&i| sessions[i].mean_temp_c())
                        .collect::<Vec<_>>()
                )
            )
        })
        .collect();
    let mut cands = Vec::new();
    if !folds.is_empty() {
        for &s in &sens_cands {
            for &b in &bias_cands {
                cands.push(cross_validate(
                    sessions,
                    groups,
                    &folds,
                    axis,
                    Orders::new(s, b, cross, fixed),
                    range,
                ));
            }
        }
    }
    let best = cands
        .iter()
        .map(|c| c.rms_dps)
        .filter(|v| v.is_finite())
        .fold(f64::INFINITY, f64::min);
    // parsimony: the lowest total order within 5 % of the best held-out error
    let chosen = cands
        .iter()
        .filter(|c| c.rms_dps.is_finite() && c.rms_dps <= 1.05 * best)
        .min_by_key(|c| (c.orders.sensitivity + c.orders.bias, c.orders.bias))
        .cloned();
    // the fit of all sessions at the chosen orders, where the order check made it already
    let mut checked_fit = None;
    let (chosen, chosen_by) = match chosen {
        Some(c) if cands.len() > 1 => {
            let (c, dropped, f) = significant_orders(sessions, &all, axis, c, &cands);
            checked_fit = f;
            let why = if dropped {
                "; then checked against the fit of all sessions: a curvature kept beyond 2 standard errors, added beyond 4"
            } else {
                ""
            };
            (
                c,
                format!("leave-one-temperature-out cross-validation holding out {} degC (lowest order within 5 % of the best{why})", held.join(", ")),
            )
        }
        Some(c) => (
            c,
            if o.order_sens.is_some() || o.order_bias.is_some() {
                format!("given orders; held out {} degC", held.join(", "))
            } else {
                format!(
                    "the only orders the temperatures allow; held out {} degC",
                    held.join(", ")
                )
            },
        ),
        None => (
            CvCandidate {
                orders: Orders::new(
                    o.order_sens.unwrap_or(1.min(rot.saturating_sub(1))),
                    o.order_bias.unwrap_or(1.min(n_groups - 1)),
                    cross,
                    fixed,
                ),
                rms_dps: f64::NAN,
                excess_dps2: f64::NAN,
                folds: 0,
            },
            if n_groups == 1 {
                "one temperature: constants".to_string()
            } else {
                "no temperature can be held out and still determine the model: straight lines, as the lab procedure".to_string()
            },
        ),
    };
    let f = match checked_fit {
        Some(f) => f,
        None => fit_joint_axis(sessions, &all, axis, chosen.orders)?,
    };
    let cv = AxisCv {
        rms_dps: chosen.rms_dps.is_finite().then_some(chosen.rms_dps),
        model_error_dps: chosen
            .excess_dps2
            .is_finite()
            .then(|| chosen.excess_dps2.max(0.0).sqrt()),
        sensitivity_order: f.sensitivity.len() - 1,
        bias_order: chosen.orders.bias,
        chosen_by,
        candidates: cands
            .iter()
            .map(|c| {
                (
                    c.orders.sensitivity,
                    c.orders.bias,
                    c.rms_dps.is_finite().then_some(c.rms_dps),
                    c.folds,
                )
            })
            .collect(),
    };
    Ok((f, cv))
}

fn compare(
    sessions: &[Session],
    lab: &[AxisFit],
    joint: &[AxisFit],
    range: [f64; 2],
) -> BTreeMap<String, MethodComparison> {
    let mut out = BTreeMap::new();
    for axis in 0..3 {
        let (ms, mj) = (lab[axis].model(), joint[axis].model());
        let grid: Vec<f64> = (0..=50)
            .map(|k| range[0] + (range[1] - range[0]) * k as f64 / 50.0)
            .collect();
        let ds = grid
            .iter()
            .map(|&t| (ms.sensitivity.eval(t) - mj.sensitivity.eval(t)).abs())
            .fold(0.0, f64::max);
        let db = grid
            .iter()
            .map(|&t| (ms.bias_dps.eval(t) - mj.bias_dps.eval(t)).abs())
            .fold(0.0, f64::max);
        let rms = |m: &AxisCal| {
            let (mut sq, mut n) = (0.0, 0usize);
            for s in sessions {
                for e in errors(s, axis, &fit::clamped(*m, range)) {
                    sq += e * e;
                    n += 1;
                }
            }
            (sq / n.max(1) as f64).sqrt()
        };
        out.insert(
            AXES[axis].to_string(),
            MethodComparison {
                max_sensitivity_diff: ds,
                max_bias_diff_dps: db,
                lab_rms_error_dps: rms(&ms),
                joint_rms_error_dps: rms(&mj),
            },
        );
    }
    out
}

/// A polynomial as the lab procedure writes it: `-0.0009231 * T(°C) + 1.05`, highest power first,
/// four significant digits.
pub fn equation(c: &[f64]) -> String {
    let mut s = String::new();
    for (k, &v) in c.iter().enumerate().rev() {
        let mag = fmt_sig(v.abs());
        let term = match k {
            0 => mag,
            1 => format!("{mag} * T(°C)"),
            _ => format!("{mag} * T(°C)^{k}"),
        };
        if s.is_empty() {
            if v < 0.0 {
                s.push('-');
            }
            s.push_str(&term);
        } else {
            s.push_str(if v < 0.0 { " - " } else { " + " });
            s.push_str(&term);
        }
    }
    s
}

/// `value ± error` with the error rounded to two significant digits and the value to the
/// same decimal place (`0.2283 ± 0.0001946` → `0.22830 ± 0.00019`); scientific notation,
/// with a shared exponent, outside 1e-5 .. 1e6. A zero or non-finite error leaves the value
/// as [`fmt_sig`] gives it.
pub fn fmt_pm(value: f64, err: f64) -> String {
    if !(err.is_finite() && err > 0.0 && value.is_finite()) {
        return fmt_sig(value);
    }
    let e_err = err.log10().floor() as i32;
    let mag = value.abs().max(err).log10().floor() as i32;
    if (-5..6).contains(&mag) {
        let decimals = (1 - e_err).max(0) as usize;
        format!("{value:.decimals$} ± {err:.decimals$}")
    } else {
        let scale = 10f64.powi(mag);
        let decimals = (1 - e_err + mag).max(0) as usize;
        format!(
            "({:.decimals$} ± {:.decimals$})e{mag}",
            value / scale,
            err / scale
        )
    }
}

/// Four significant digits, plain notation where reasonable.
pub fn fmt_sig(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let e = v.abs().log10().floor() as i32;
    if (-5..6).contains(&e) {
        let decimals = (3 - e).max(0) as usize;
        let t = format!("{v:.decimals$}");
        if t.contains('.') {
            t.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            t
        }
    } else {
        format!("{v:.3e}")
    }
}

/// The lab procedure's two tables (Axis | Slope at each temperature | Sensitivity equation; Axis |
/// Bias equation) for a calibration.
pub fn lab_tables(c: &CalFile) -> String {
    use std::fmt::Write;
    let mut out = String::new();
    let cols = c.slope_temperatures();
    let _ = write!(out, "{:<5}", "Axis");
    for t in &cols {
        let _ = write!(out, " {:>15}", format!("Slope ({t:.1} °C)"));
    }
    let _ = writeln!(out, "  Sensitivity equation — {}", c.title());
    for name in AXES {
        let _ = write!(out, "{:<5}", name.to_uppercase());
        for &t in &cols {
            let v = c.slope_at(name, t).map(fmt_sig);
            let _ = write!(out, " {:>15}", v.unwrap_or_else(|| "-".into()));
        }
        let a = &c.axes[name];
        let _ = writeln!(
            out,
            "  {}_sens = {}",
            name.to_uppercase(),
            equation(&a.sensitivity)
        );
    }
    let _ = writeln!(out, "\n{:<5}  Bias equation, deg/s — {}", "Axis", c.title());
    for name in AXES {
        let _ = writeln!(
            out,
            "{:<5}  Bias = {}",
            name.to_uppercase(),
            equation(&c.axes[name].bias_dps)
        );
    }
    out
}

#[cfg(test)]
mod fmt_tests {
    use super::fmt_pm;

    #[test]
    fn value_and_error_share_the_error_s_two_digits() {
        assert_eq!(fmt_pm(0.2283, 0.0001946), "0.22830 ± 0.00019");
        assert_eq!(fmt_pm(26.92, 3.327), "26.9 ± 3.3");
        assert_eq!(fmt_pm(2.434, 0.003132), "2.4340 ± 0.0031");
        assert_eq!(fmt_pm(185.7, 34.9), "186 ± 35");
        assert_eq!(fmt_pm(1.5e-7, 2.0e-8), "(1.50 ± 0.20)e-7");
        assert_eq!(fmt_pm(5.0, 0.0), "5");
    }
}
