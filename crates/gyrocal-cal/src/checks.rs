//! Checks on each session, with numbers: settled temperature, agreement with the reference
//! thermometer, outliers, enough samples.

use crate::manifest::{mean, Session};
use serde::{Deserialize, Serialize};

/// Thresholds of the checks.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct CheckLimits {
    /// Largest change of the mean temperature between the first and last tenth of a
    /// session, °C (thermal lag, self-heating).
    pub max_drift_c: f64,
    /// Largest |mean temp_c − ref_temp_c|, °C (the lab procedure's §5: a sensor damaged by soldering).
    pub max_ref_diff_c: f64,
    /// A sample is an outlier beyond this many robust standard deviations (1.4826·MAD)
    /// from the session's median.
    pub outlier_sigma: f64,
    /// Fewest samples per session (the lab procedure asks for at least 1000).
    pub min_samples: usize,
}

impl Default for CheckLimits {
    fn default() -> Self {
        Self {
            max_drift_c: gyrocal_io::temperature::MAX_DRIFT_C,
            max_ref_diff_c: 3.0,
            outlier_sigma: 6.0,
            min_samples: 1000,
        }
    }
}

/// What the checks found for one session.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SessionChecks {
    /// Mean of the last tenth minus mean of the first tenth of temp_c, °C.
    pub temp_drift_c: f64,
    /// Mean temp_c − ref_temp_c, °C, if a reference was given.
    pub ref_temp_diff_c: Option<f64>,
    /// Outlier samples per axis.
    pub outliers: [usize; 3],
    /// Samples.
    pub samples: usize,
    /// Human-readable findings; empty when all is well.
    pub findings: Vec<String>,
}

/// The median of `v` (sorted in place; NaN when empty).
pub fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n == 0 {
        f64::NAN
    } else if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// Robust outlier count: `|x − median| > k·1.4826·MAD`; a MAD of zero (quantized, very
/// quiet data) counts nothing.
pub fn count_outliers(v: &[f64], k: f64) -> usize {
    let mut c = v.to_vec();
    let med = median(&mut c);
    let mut dev: Vec<f64> = v.iter().map(|x| (x - med).abs()).collect();
    let mad = median(&mut dev) * 1.4826;
    if mad.is_nan() || mad <= 0.0 {
        return 0;
    }
    v.iter().filter(|x| (*x - med).abs() > k * mad).count()
}

/// Runs the checks on one session.
pub fn check(s: &Session, lim: &CheckLimits) -> SessionChecks {
    let n = s.len();
    let tenth = (n / 10).max(1);
    let drift = mean(&s.temp_c[n - tenth..]) - mean(&s.temp_c[..tenth]);
    let ref_diff = s
        .entry
        .ref_temp_c
        .filter(|_| s.has_temp)
        .map(|r| s.mean_temp_c() - r);
    // a hand turn's rate is not constant: nothing to call an outlier
    let outliers = [0, 1, 2].map(|a| {
        if s.is_turn() {
            0
        } else {
            count_outliers(&s.rate_dps[a], lim.outlier_sigma)
        }
    });
    let mut findings = Vec::new();
    if drift.abs() > lim.max_drift_c {
        findings.push(format!(
            "temperature not settled: drifted {drift:+.2} degC within the session (limit {} degC): thermal lag or self-heating; wait longer before recording",
            lim.max_drift_c
        ));
    }
    if let Some(d) = ref_diff {
        if d.abs() > lim.max_ref_diff_c {
            findings.push(format!(
                "sensor temperature {:.2} degC differs from the reference thermometer {:.2} degC by {d:+.2} degC (limit {} degC): check the sensor (the lab procedure's section 5: soldering heat can damage it) and the thermometer",
                s.mean_temp_c(),
                s.entry.ref_temp_c.unwrap_or(f64::NAN),
                lim.max_ref_diff_c
            ));
        }
    }
    for (a, &o) in outliers.iter().enumerate() {
        if o > 0 {
            findings.push(format!(
                "{o} outlier sample(s) on {} (over {} robust sigma from the median)",
                ["gx_dps", "gy_dps", "gz_dps"][a],
                lim.outlier_sigma
            ));
        }
    }
    if n < lim.min_samples {
        findings.push(format!(
            "only {n} samples (the procedure asks for at least {})",
            lim.min_samples
        ));
    }
    SessionChecks {
        temp_drift_c: drift,
        ref_temp_diff_c: ref_diff,
        outliers,
        samples: n,
        findings,
    }
}
