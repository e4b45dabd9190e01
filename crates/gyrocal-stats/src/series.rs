//! One path from a series to its rows, for every front end (`gyrocal allan`, the Python
//! package): the checks (enough samples; finite values; missing samples only where gaps
//! are allowed and the statistic has a gap-tolerant estimator), rate to phase, and the
//! gap-tolerant estimator ([`crate::analyze_with_gaps`]) where samples are missing.

use crate::{analyze, analyze_with_gaps, rate_into_phase, Row, Stat};
use gyrocal_buf::F64Buf;
use std::borrow::Cow;

/// The values of a series.
#[derive(Debug)]
pub enum SeriesData<'a> {
    /// Rate samples (deg/s for a gyro); an owned series becomes its phase in place.
    Rate(Cow<'a, [f64]>),
    /// Phase points (deg for a gyro).
    Phase(Cow<'a, [f64]>),
    /// The phase of a rate series formed already (N + 1 points of N finite samples, as
    /// [`crate::rate_to_phase_finite`] gives it).
    RatePhase(F64Buf),
}

impl SeriesData<'_> {
    /// Samples in the series as given: rate samples, or phase points.
    pub fn samples(&self) -> usize {
        match self {
            SeriesData::Rate(v) | SeriesData::Phase(v) => v.len(),
            SeriesData::RatePhase(p) => p.len().saturating_sub(1),
        }
    }

    /// Whether the series is phase (else rate).
    pub fn is_phase(&self) -> bool {
        matches!(self, SeriesData::Phase(_))
    }

    /// Phase points the statistic sees: N + 1 for N rate samples.
    pub fn phase_points(&self) -> usize {
        if self.is_phase() {
            self.samples()
        } else {
            self.samples() + 1
        }
    }

    /// Fewest samples with a deviation: 2 rate samples, 3 phase points.
    pub fn fewest_samples(&self) -> usize {
        if self.is_phase() {
            3
        } else {
            2
        }
    }
}

/// How to analyze a series.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SeriesSpec {
    /// The statistic.
    pub stat: Stat,
    /// Sample rate, Hz.
    pub rate_hz: f64,
    /// Confidence level of the intervals (0..1).
    pub ci_level: f64,
    /// Whether NaN samples are missing samples (the gap-tolerant ADEV/OADEV) rather than
    /// an error.
    pub allow_gaps: bool,
}

/// Why a series cannot be analyzed.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum SeriesError {
    /// Fewer samples than the statistic needs.
    TooShort {
        /// Samples given.
        samples: usize,
        /// Fewest needed.
        needed: usize,
    },
    /// A NaN sample where gaps are not allowed.
    Missing {
        /// Its index.
        index: usize,
    },
    /// An infinite sample.
    NotFinite {
        /// Its index.
        index: usize,
        /// Its value.
        value: f64,
    },
    /// Gaps allowed with a statistic that has no gap-tolerant estimator.
    NoGapEstimator {
        /// The statistic asked.
        stat: Stat,
    },
}

impl std::fmt::Display for SeriesError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SeriesError::TooShort { samples, needed } => {
                write!(f, "{samples} sample(s); at least {needed} are needed")
            }
            SeriesError::Missing { index } => write!(
                f,
                "sample {index} is NaN (a missing sample, which the gap-tolerant ADEV/OADEV takes as one where gaps are allowed)"
            ),
            SeriesError::NotFinite { index, value } => write!(f, "sample {index} is {value}"),
            SeriesError::NoGapEstimator { stat } => write!(
                f,
                "missing samples are supported for adev and oadev only (the gap-tolerant estimator of allantools' gradev), not {}",
                stat.name()
            ),
        }
    }
}

impl std::error::Error for SeriesError {}

/// What [`analyze_series`] gives.
#[derive(Debug)]
pub struct SeriesAnalysis {
    /// One row per averaging factor that has a deviation.
    pub rows: Vec<Row>,
    /// Samples in the series (rate samples, or phase points).
    pub samples: usize,
    /// Missing (NaN) samples.
    pub missing: usize,
    /// The gap-free series' phase, for a caller that uses it again or lets the process
    /// end with it (handing a long log's pages back one by one costs more than exiting).
    pub phase: Option<F64Buf>,
}

/// The statistic of `data` at the averaging factors `ms` (from [`crate::averaging_factors`]
/// or [`crate::stat_factors_of_taus`] for [`SeriesData::phase_points`]): checked, turned
/// into phase where it is rate, and through the gap-tolerant estimator where samples are
/// missing.
pub fn analyze_series(
    data: SeriesData<'_>,
    spec: &SeriesSpec,
    ms: &[usize],
) -> Result<SeriesAnalysis, SeriesError> {
    if spec.allow_gaps && !matches!(spec.stat, Stat::Adev | Stat::Oadev) {
        return Err(SeriesError::NoGapEstimator { stat: spec.stat });
    }
    let (samples, needed) = (data.samples(), data.fewest_samples());
    if samples < needed {
        return Err(SeriesError::TooShort { samples, needed });
    }
    let is_phase = data.is_phase();
    let values = match data {
        SeriesData::RatePhase(phase) => {
            let rows = analyze(spec.stat, &phase, spec.rate_hz, ms, spec.ci_level);
            return Ok(SeriesAnalysis {
                rows,
                samples,
                missing: 0,
                phase: Some(phase),
            });
        }
        SeriesData::Rate(v) | SeriesData::Phase(v) => v,
    };
    let mut missing = 0;
    for (index, &value) in values.iter().enumerate() {
        if value.is_nan() {
            if !spec.allow_gaps {
                return Err(SeriesError::Missing { index });
            }
            missing += 1;
        } else if value.is_infinite() {
            return Err(SeriesError::NotFinite { index, value });
        }
    }
    if missing > 0 {
        let rows = analyze_with_gaps(
            spec.stat,
            &values,
            is_phase,
            spec.rate_hz,
            ms,
            spec.ci_level,
        );
        return Ok(SeriesAnalysis {
            rows,
            samples,
            missing,
            phase: None,
        });
    }
    let phase: F64Buf = if is_phase {
        values.into_owned().into()
    } else {
        rate_into_phase(values.into_owned(), spec.rate_hz).into()
    };
    let rows = analyze(spec.stat, &phase, spec.rate_hz, ms, spec.ci_level);
    Ok(SeriesAnalysis {
        rows,
        samples,
        missing: 0,
        phase: Some(phase),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{averaging_factors, rate_to_phase, TauSpec};

    fn spec(stat: Stat, allow_gaps: bool) -> SeriesSpec {
        SeriesSpec {
            stat,
            rate_hz: 10.0,
            ci_level: 0.683,
            allow_gaps,
        }
    }

    fn rates(n: usize) -> Vec<f64> {
        (0..n).map(|k| ((k * 7919) % 13) as f64 * 0.01).collect()
    }

    #[test]
    fn rate_phase_and_formed_phase_give_the_same_rows() {
        let r = rates(500);
        let ms = averaging_factors(Stat::Oadev, &TauSpec::Octave, 501, 10.0);
        let s = spec(Stat::Oadev, false);
        let a = analyze_series(SeriesData::Rate(Cow::Borrowed(&r)), &s, &ms).unwrap();
        let phase = rate_to_phase(&r, 10.0);
        let b = analyze_series(SeriesData::Phase(Cow::Owned(phase.clone())), &s, &ms).unwrap();
        let c = analyze_series(SeriesData::RatePhase(phase.into()), &s, &ms).unwrap();
        assert_eq!(a.rows, b.rows);
        assert_eq!(a.rows, c.rows);
        assert_eq!((a.samples, b.samples, c.samples), (500, 501, 500));
        let owned = analyze_series(SeriesData::Rate(Cow::Owned(r)), &s, &ms).unwrap();
        assert_eq!(owned.rows, a.rows);
    }

    #[test]
    fn missing_samples_take_the_gap_tolerant_estimator_where_allowed() {
        let mut r = rates(500);
        r[100] = f64::NAN;
        let ms = averaging_factors(Stat::Oadev, &TauSpec::Octave, 501, 10.0);
        let e = analyze_series(
            SeriesData::Rate(Cow::Borrowed(&r)),
            &spec(Stat::Oadev, false),
            &ms,
        );
        assert_eq!(e.unwrap_err(), SeriesError::Missing { index: 100 });
        let a = analyze_series(
            SeriesData::Rate(Cow::Borrowed(&r)),
            &spec(Stat::Oadev, true),
            &ms,
        )
        .unwrap();
        assert_eq!(a.missing, 1);
        let want = analyze_with_gaps(Stat::Oadev, &r, false, 10.0, &ms, 0.683);
        assert_eq!(a.rows, want);
        let e = analyze_series(
            SeriesData::Rate(Cow::Borrowed(&r)),
            &spec(Stat::Mdev, true),
            &ms,
        );
        assert_eq!(
            e.unwrap_err(),
            SeriesError::NoGapEstimator { stat: Stat::Mdev }
        );
        r[7] = f64::NEG_INFINITY;
        let e = analyze_series(
            SeriesData::Rate(Cow::Borrowed(&r)),
            &spec(Stat::Oadev, true),
            &ms,
        );
        assert_eq!(
            e.unwrap_err(),
            SeriesError::NotFinite {
                index: 7,
                value: f64::NEG_INFINITY
            }
        );
    }

    #[test]
    fn too_short_says_how_many_are_needed() {
        let e = analyze_series(
            SeriesData::Phase(Cow::Owned(vec![0.0, 1.0])),
            &spec(Stat::Oadev, false),
            &[],
        );
        assert_eq!(
            e.unwrap_err().to_string(),
            "2 sample(s); at least 3 are needed"
        );
        let e = analyze_series(
            SeriesData::Rate(Cow::Owned(vec![0.0])),
            &spec(Stat::Oadev, false),
            &[],
        );
        assert_eq!(
            e.unwrap_err(),
            SeriesError::TooShort {
                samples: 1,
                needed: 2
            }
        );
    }
}
