//! Applying a calibration to samples: the one entry point the CLI's `apply`, Python's
//! `gyrocal.apply` and the report use. It evaluates the shared no_std model (with the
//! file's extrapolation policy) and counts the samples whose temperature lay outside the
//! calibrated range, within the linear margin or beyond it.

use crate::{AxisOut, CalFile, AXES};
use gyrocal_model::{Calibration, Extrapolation, RangeUse};

/// What stops a sample from being calibrated.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum ApplyError {
    /// The temperature is NaN.
    TempNotANumber,
    /// No temperature for a calibration that depends on it.
    NoTemperature,
    /// No sample rate for a calibration with a thermal-hysteresis term (its temperature
    /// rate needs the time between samples).
    NoSampleRate,
}

impl std::fmt::Display for ApplyError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            ApplyError::TempNotANumber => "the temperature is not a number",
            ApplyError::NoTemperature => "the calibration needs each sample's temperature (degC)",
            ApplyError::NoSampleRate => "the calibration has a thermal-hysteresis term, whose rate of change of the temperature needs the sample rate (Hz)",
        })
    }
}

impl std::error::Error for ApplyError {}

/// Samples counted by where their temperature lay against the calibrated range.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RangeCounts {
    /// Inside the range.
    pub inside: usize,
    /// Outside, within the linear margin: S and B followed the tangent.
    pub extrapolated: usize,
    /// Beyond the margin (or outside a clamping calibration): S and B held.
    pub held: usize,
}

impl RangeCounts {
    /// Samples counted.
    pub fn total(&self) -> usize {
        self.inside + self.extrapolated + self.held
    }
}

/// A calibration ready to apply sample by sample.
#[derive(Clone, Debug)]
pub struct Applier {
    model: Calibration,
    axes: Option<[AxisOut; 3]>,
    range_text: String,
    needs_temp: bool,
    /// The temperature's rate of change, for a calibration with a hysteresis term.
    temp_rate: Option<gyrocal_model::TempRate>,
    /// Time between samples, s (for the temperature's rate).
    period_s: Option<f64>,
    /// Where the temperatures of the samples calibrated so far lay.
    pub counts: RangeCounts,
}

impl CalFile {
    /// The 1σ of the calibrated bias of each axis (deg/s) for a new session at `temp_c`,
    /// where the model evaluates it (the extrapolation policy outside the range): the
    /// attitude filter's initial bias uncertainty. `None` without a covariance.
    pub fn bias_sigma_dps(&self, temp_c: f64) -> Option<[f64; 3]> {
        let (p, _) = self.model().ok()?.temp_point(temp_c);
        let [x, y, z] = AXES.map(|n| {
            self.axes
                .get(n)
                .and_then(|a| a.uncertainty_at(p))
                .map(|u| u.bias_dps)
        });
        Some([x?, y?, z?])
    }

    /// An [`Applier`] for this file.
    pub fn applier(&self) -> Result<Applier, crate::CalError> {
        let axes = AXES.map(|n| self.axes.get(n).cloned());
        let model = self.model()?;
        Ok(Applier {
            temp_rate: model
                .rate_term
                .map(|r| gyrocal_model::TempRate::new(r.window_s)),
            period_s: None,
            model,
            axes: match axes {
                [Some(x), Some(y), Some(z)] => Some([x, y, z]),
                _ => None,
            },
            range_text: self.temp_range_text(),
            needs_temp: self.temp_range_c.is_some(),
            counts: RangeCounts::default(),
        })
    }
}

impl Applier {
    /// Whether each sample needs its temperature (the calibration depends on it).
    pub fn needs_temp(&self) -> bool {
        self.needs_temp
    }

    /// Whether [`Applier::row`] needs the sample rate ([`Applier::set_rate_hz`]): the
    /// calibration has a thermal-hysteresis term.
    pub fn needs_rate_hz(&self) -> bool {
        self.temp_rate.is_some()
    }

    /// The rate of the samples given to [`Applier::row`], in order, Hz.
    pub fn set_rate_hz(&mut self, rate_hz: f64) {
        self.period_s = (rate_hz.is_finite() && rate_hz > 0.0).then(|| 1.0 / rate_hz);
    }

    /// The model applied.
    pub fn model(&self) -> &Calibration {
        &self.model
    }

    /// Calibrates one sample (x, y, z deg/s) at `temp_c` (°C; `None` is allowed only for a
    /// calibration at one temperature): `S(T)·measured − B(T)` (+ cross-axis terms), and
    /// with a thermal-hysteresis term `− h·Ṫ`, `Ṫ` from the temperatures of the samples
    /// given so far (in order, at [`Applier::set_rate_hz`]).
    pub fn row(&mut self, rate_dps: [f64; 3], temp_c: Option<f64>) -> Result<[f64; 3], ApplyError> {
        let t = match temp_c {
            Some(t) if t.is_nan() => return Err(ApplyError::TempNotANumber),
            Some(t) => t,
            None if self.needs_temp => return Err(ApplyError::NoTemperature),
            None => 0.0,
        };
        let temp_rate = match (&mut self.temp_rate, self.period_s) {
            (None, _) => 0.0,
            (Some(f), Some(dt)) => f.update(t, dt),
            (Some(_), None) => return Err(ApplyError::NoSampleRate),
        };
        let out = self.model.apply_with_rate(rate_dps, t, temp_rate);
        match out.range {
            RangeUse::Inside => self.counts.inside += 1,
            RangeUse::Extrapolated => self.counts.extrapolated += 1,
            RangeUse::Held => self.counts.held += 1,
        }
        Ok(out.rate_dps)
    }

    /// The 1σ uncertainty of each calibrated rate of a sample (deg/s) at `temp_c`
    /// ([`AxisOut::rate_sigma_dps`], evaluated where the model evaluates S and B); `None`
    /// when the file has no covariance (the lab procedure's method) or no temperature is
    /// given to a calibration that needs one.
    pub fn sigma_dps(&self, rate_dps: [f64; 3], temp_c: Option<f64>) -> Option<[f64; 3]> {
        let axes = self.axes.as_ref()?;
        let t = match temp_c {
            Some(t) => t,
            None if self.needs_temp => return None,
            None => 0.0,
        };
        let (p, _) = self.model.temp_point(t);
        let [x, y, z] = [0, 1, 2].map(|k| axes[k].rate_sigma_dps(k, rate_dps, p));
        Some([x?, y?, z?])
    }

    /// The warnings the counts call for: samples extrapolated, samples held.
    pub fn warnings(&self) -> Vec<String> {
        let n = self.counts.total();
        let range = &self.range_text;
        let mut w = Vec::new();
        match self.model.extrapolation {
            Extrapolation::Clamp => {
                if self.counts.held > 0 {
                    w.push(format!(
                        "{} of {n} samples had temperatures outside the calibrated range {range} and were clamped to it",
                        self.counts.held
                    ));
                }
            }
            Extrapolation::Linear { margin_c } => {
                if self.counts.extrapolated > 0 {
                    w.push(format!(
                        "{} of {n} samples had temperatures outside the calibrated range {range}, within {margin_c} degC of it: S and B were extrapolated along the tangent at the range's end",
                        self.counts.extrapolated
                    ));
                }
                if self.counts.held > 0 {
                    w.push(format!(
                        "{} of {n} samples had temperatures more than {margin_c} degC outside the calibrated range {range}: S and B were held at their values {margin_c} degC beyond it (clamped)",
                        self.counts.held
                    ));
                }
            }
        }
        w
    }
}
