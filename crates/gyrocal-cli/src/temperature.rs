//! The temperature check of `gyrocal fit`, run on a log analysed for noise (`noise`,
//! `allan`): a gyro's bias follows its temperature, so a log that warms or cools shows the
//! thermal drift at long τ as rate random walk, rate ramp or a raised floor.

use gyrocal_cal::CheckLimits;
use serde::Serialize;

/// The log's temperature, °C.
#[derive(Serialize, Debug, Clone, PartialEq)]
pub struct TemperatureSummary {
    /// Mean temp_c, °C.
    pub mean_c: f64,
    /// Mean of the last tenth minus mean of the first tenth, °C (as `fit`'s check).
    pub drift_c: f64,
    /// Largest minus smallest reading, °C.
    pub range_c: f64,
    /// Set when the drift exceeds `fit`'s limit.
    pub warning: Option<String>,
}

/// The summary of `temp_c`, with a warning beyond [`CheckLimits::max_drift_c`]; `None`
/// without readings.
pub fn summarize(temp_c: &[f64]) -> Option<TemperatureSummary> {
    // the finite readings, walked twice rather than copied (a long log's temperature
    // column is as large as a rate column); sums in reading order
    let finite = || temp_c.iter().copied().filter(|t| t.is_finite());
    let (n, sum, lo, hi) = finite().fold(
        (0usize, 0.0, f64::INFINITY, f64::NEG_INFINITY),
        |(n, s, lo, hi), t| (n + 1, s + t, lo.min(t), hi.max(t)),
    );
    if n < 2 {
        return None;
    }
    let tenth = (n / 10).max(1);
    let (first, last) = finite().enumerate().fold((0.0, 0.0), |(f, l), (i, t)| {
        (
            if i < tenth { f + t } else { f },
            if i >= n - tenth { l + t } else { l },
        )
    });
    let drift_c = last / tenth as f64 - first / tenth as f64;
    let limit = CheckLimits::default().max_drift_c;
    let warning = (drift_c.abs() > limit).then(|| {
        format!(
            "temp_c drifts by {drift_c:+.2} degC over the log (mean of the last tenth minus the first; range {:.2} degC; the calibration's limit is {limit} degC): the bias follows temperature, so at long tau the rate random walk, rate ramp and floor show this thermal drift, not noise; record the noise log at a settled temperature, or calibrate B(T) and apply it first",
            hi - lo
        )
    });
    Some(TemperatureSummary {
        mean_c: sum / n as f64,
        drift_c,
        range_c: hi - lo,
        warning,
    })
}

/// [`summarize`], with its warning printed on stderr for `path`.
pub fn check(path: &std::path::Path, temp_c: Option<&[f64]>) -> Option<TemperatureSummary> {
    let t = temp_c.and_then(summarize);
    if let Some(w) = t.as_ref().and_then(|t| t.warning.as_ref()) {
        eprintln!("gyrocal: warning: {}: {w}", path.display());
    }
    t
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn drift_beyond_the_limit_warns() {
        let settled: Vec<f64> = (0..1000).map(|i| 25.0 + 0.01 * ((i % 7) as f64)).collect();
        assert!(summarize(&settled).unwrap().warning.is_none());
        let warming: Vec<f64> = (0..1000).map(|i| 20.0 + 5.0 * i as f64 / 1000.0).collect();
        let s = summarize(&warming).unwrap();
        assert!((s.drift_c - 4.5).abs() < 0.01, "{s:?}");
        assert!(s.warning.unwrap().contains("+4.50 degC"));
        assert!(summarize(&[]).is_none());
    }
}
