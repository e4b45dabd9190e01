//! A log's temperature column: its summary, and the settled-temperature rule that the
//! calibration's session check and the noise analysis share (a drift, the mean of the last
//! tenth minus the mean of the first, of at most [`MAX_DRIFT_C`]). A gyro's bias follows
//! its temperature, so a log that warms or cools shows the thermal drift at long τ as rate
//! random walk, rate ramp or a raised floor.

use serde::Serialize;

/// Largest temperature drift within a log for it to count as settled, °C.
pub const MAX_DRIFT_C: f64 = 1.0;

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

/// The summary of `temp_c`, with a warning beyond [`MAX_DRIFT_C`]; `None` without
/// readings.
pub fn summarize(temp_c: &[f64]) -> Option<TemperatureSummary> {
    let (n, sum, lo, hi, first, last, tenth) = if temp_c.iter().all(|t| t.is_finite()) {
        every_reading(temp_c)?
    } else {
        finite_readings(temp_c)?
    };
    let drift_c = last / tenth as f64 - first / tenth as f64;
    let limit = MAX_DRIFT_C;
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

/// (count, sum, smallest, largest, sum of the first tenth, sum of the last tenth, a tenth's
/// count) of readings that are all finite; sums in reading order, as
/// [`finite_readings`] gives them.
fn every_reading(temp_c: &[f64]) -> Option<(usize, f64, f64, f64, f64, f64, usize)> {
    const L: usize = 8;
    let n = temp_c.len();
    if n < 2 {
        return None;
    }
    let add = |s: &[f64]| s.iter().fold(0.0, |a, t| a + t);
    // the extremes in independent lanes (exact in any order)
    let (mut lo, mut hi) = ([f64::INFINITY; L], [f64::NEG_INFINITY; L]);
    let (chunks, rest) = temp_c.as_chunks::<L>();
    for c in chunks {
        for l in 0..L {
            lo[l] = if c[l] < lo[l] { c[l] } else { lo[l] };
            hi[l] = if c[l] > hi[l] { c[l] } else { hi[l] };
        }
    }
    let lo = rest.iter().chain(&lo).fold(f64::INFINITY, |a, &t| a.min(t));
    let hi = rest
        .iter()
        .chain(&hi)
        .fold(f64::NEG_INFINITY, |a, &t| a.max(t));
    let tenth = (n / 10).max(1);
    let (first, last) = (add(&temp_c[..tenth]), add(&temp_c[n - tenth..]));
    Some((n, add(temp_c), lo, hi, first, last, tenth))
}

/// [`every_reading`] of the finite readings among others, walked rather than copied (a
/// long log's temperature column is as large as a rate column).
fn finite_readings(temp_c: &[f64]) -> Option<(usize, f64, f64, f64, f64, f64, usize)> {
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
    Some((n, sum, lo, hi, first, last, tenth))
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
        // with a missing reading the same summary, of the others
        let mut gappy = warming.clone();
        gappy.insert(500, f64::NAN);
        assert_eq!(summarize(&gappy), summarize(&warming));
        assert_eq!(every_reading(&warming), finite_readings(&warming));
    }
}
