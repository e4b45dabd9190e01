//! Thermal lag on temperature ramps: does the bias depend on the way the temperature went?
//!
//! The sensor's temperature reading lags the die (or the die lags the board) when the
//! temperature changes fast, so the bias read against temp_c differs between warming and
//! cooling: hysteresis. After the fit, each ramp bin's mean calibration error (calibrated −
//! true, deg/s) is a residual. Over the temperatures both directions cover, the mean
//! residual of the warming bins is compared with that of the cooling bins; a ramp that only
//! warms (or only cools) compares its early and late bins where they overlap. The difference
//! counts as significant beyond 3 standard errors, the error from the bins' scatter
//! `sqrt(s_a²/k_a + s_b²/k_b)`.

use crate::fit::AXES;
use crate::manifest::{mean, variance, Session};
use gyrocal_model::Calibration;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// A difference beyond this many standard errors is reported.
pub const LAG_SIGMAS: f64 = 3.0;

/// Fewest bins on each side of a comparison.
pub const MIN_BINS: usize = 2;

/// The comparison for one axis.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ThermalLag {
    /// What was compared: `warming - cooling` or `early - late`.
    pub compared: String,
    /// Temperatures both sides cover, °C.
    pub overlap_c: [f64; 2],
    /// Mean residual of the first side minus the second, deg/s.
    pub difference_dps: f64,
    /// Its standard error, deg/s.
    pub stderr_dps: f64,
    /// Bins on each side.
    pub bins: [usize; 2],
    /// The difference as a temperature offset: difference / (d static reading / dT), °C
    /// (null where the bias does not change with temperature).
    pub equivalent_lag_c: Option<f64>,
    /// Beyond [`LAG_SIGMAS`] standard errors.
    pub significant: bool,
    /// Where the lag was significant without it: the thermal-hysteresis model
    /// `B(T) + h·Ṫ` tried, and whether it was kept.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hysteresis: Option<HysteresisTrial>,
}

/// A thermal-hysteresis term tried on one axis: `B(T, Ṫ) = B(T) + h·Ṫ`, `Ṫ` the reported
/// temperature's rate of change over a window, kept only if it lowers the cross-validated
/// held-out error.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct HysteresisTrial {
    /// The window of `Ṫ` with the lowest held-out error, s.
    pub window_s: f64,
    /// The held-out RMS error without the term and with it at that window, deg/s (the same
    /// folds).
    pub held_out_rms_dps: [f64; 2],
    /// `h` at that window, deg/s per °C/min, and its standard error.
    pub bias_dps_per_c_per_min: [f64; 2],
    /// Whether the calibration uses it (it lowered the held-out error).
    pub adopted: bool,
}

impl HysteresisTrial {
    /// One line with the numbers.
    pub fn summary(&self) -> String {
        let [without, with] = self.held_out_rms_dps;
        let [h, se] = self.bias_dps_per_c_per_min;
        let model = format!(
            "a thermal-hysteresis term B(T) + h*dT/dt (dT/dt over {:.0} min, h = {} deg/s per degC/min)",
            self.window_s / 60.0,
            crate::fmt_pm(h, se)
        );
        if self.adopted {
            format!("{model} lowers the held-out error from {without:.4} to {with:.4} deg/s: used")
        } else {
            format!("{model} does not lower the held-out error ({with:.4} against {without:.4} deg/s without it): not used")
        }
    }
}

impl ThermalLag {
    /// One line with the numbers.
    pub fn summary(&self) -> String {
        let lag = self
            .equivalent_lag_c
            .map(|l| format!(" (as if the temperature reading were off by {l:+.2} degC)"))
            .unwrap_or_default();
        let verdict = if self.significant {
            "thermal lag: the bias depends on the way the temperature goes; ramp more slowly, let the sensor settle, or calibrate with the direction of use"
        } else {
            "within the noise"
        };
        format!(
            "bias {} = {} deg/s over {:.1} .. {:.1} degC ({} and {} ramp bins){lag}: {verdict}",
            self.compared,
            crate::fmt_pm(self.difference_dps, self.stderr_dps),
            self.overlap_c[0],
            self.overlap_c[1],
            self.bins[0],
            self.bins[1]
        )
    }
}

struct Bin {
    temp_c: f64,
    order: (usize, f64),
    direction: i8,
    resid_dps: [f64; 3],
}

/// The comparison per axis, for the ramp bins of `sessions` under `model`; empty without
/// ramps or without two sides that overlap in temperature.
pub fn check(sessions: &[Session], model: &Calibration) -> BTreeMap<String, ThermalLag> {
    let mut bins: Vec<Bin> = sessions
        .iter()
        .filter_map(|s| {
            let r = s.ramp?;
            Some(Bin {
                temp_c: s.mean_temp_c(),
                order: (r.session, r.start_s),
                direction: r.direction,
                resid_dps: [0, 1, 2].map(|a| mean(&crate::fit::errors(s, a, model))),
            })
        })
        .collect();
    let mut out = BTreeMap::new();
    if bins.len() < 2 * MIN_BINS {
        return out;
    }
    let warm: Vec<&Bin> = bins.iter().filter(|b| b.direction > 0).collect();
    let cool: Vec<&Bin> = bins.iter().filter(|b| b.direction < 0).collect();
    let (compared, a, b) = if overlap(&warm, &cool).is_some() {
        ("warming - cooling", warm, cool)
    } else {
        bins.sort_by(|x, y| {
            x.order
                .0
                .cmp(&y.order.0)
                .then(x.order.1.total_cmp(&y.order.1))
        });
        let half = bins.len() / 2;
        let (early, late) = bins.split_at(half);
        (
            "early - late",
            early.iter().collect(),
            late.iter().collect(),
        )
    };
    let Some((lo, hi)) = overlap(&a, &b) else {
        return out;
    };
    let inside = |v: &[&Bin]| -> Vec<[f64; 3]> {
        v.iter()
            .filter(|b| b.temp_c >= lo && b.temp_c <= hi)
            .map(|b| b.resid_dps)
            .collect()
    };
    let (ra, rb) = (inside(&a), inside(&b));
    if ra.len() < MIN_BINS || rb.len() < MIN_BINS {
        return out;
    }
    for (axis, name) in AXES.iter().enumerate() {
        let xa: Vec<f64> = ra.iter().map(|r| r[axis]).collect();
        let xb: Vec<f64> = rb.iter().map(|r| r[axis]).collect();
        let d = mean(&xa) - mean(&xb);
        let se = (variance(&xa) / xa.len() as f64 + variance(&xb) / xb.len() as f64).sqrt();
        // d(static reading)/dT of the fitted model at the middle of the overlap
        let mid = 0.5 * (lo + hi);
        let h = (0.25 * (hi - lo)).max(0.05);
        let reading = |t: f64| model.axes[axis].predict_measured(0.0, t);
        let slope = (reading(mid + h) - reading(mid - h)) / (2.0 * h);
        // calibrated residual = S·reading − B, so a residual d is S·d of reading
        let s_mid = model.axes[axis].sensitivity.eval(mid);
        // meaningful only where the bias changes enough over the overlap to explain it
        let lag = (slope.abs() > 1e-12 && s_mid != 0.0)
            .then(|| -d / s_mid / slope)
            .filter(|l| l.abs() <= hi - lo);
        out.insert(
            name.to_string(),
            ThermalLag {
                compared: compared.into(),
                overlap_c: [lo, hi],
                difference_dps: d,
                stderr_dps: se,
                bins: [xa.len(), xb.len()],
                equivalent_lag_c: lag,
                significant: se.is_finite() && d.abs() > LAG_SIGMAS * se,
                hysteresis: None,
            },
        );
    }
    out
}

fn overlap(a: &[&Bin], b: &[&Bin]) -> Option<(f64, f64)> {
    if a.len() < MIN_BINS || b.len() < MIN_BINS {
        return None;
    }
    let range = |v: &[&Bin]| {
        v.iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), b| {
                (l.min(b.temp_c), h.max(b.temp_c))
            })
    };
    let (la, ha) = range(a);
    let (lb, hb) = range(b);
    let (lo, hi) = (la.max(lb), ha.min(hb));
    (hi > lo).then_some((lo, hi))
}
