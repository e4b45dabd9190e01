//! # gyrocal-stats — the Allan family, with noise identification and confidence intervals
//!
//! Frequency-stability statistics as defined in NIST SP 1065 (Riley 2008), with the
//! conventions of Stable32 and allantools 2024.6 (phase from rate data, τ selection,
//! number of terms), checked against both in the tests. For a gyroscope the "frequency"
//! is the rate in deg/s and the "phase" is the angle in deg.
//!
//! ```
//! use gyrocal_stats::{analyze, rate_to_phase, averaging_factors, Stat, TauSpec};
//! // 1000 samples of a constant-plus-alternating rate at 10 Hz
//! let rate_dps: Vec<f64> = (0..1000).map(|i| 0.01 + if i % 2 == 0 { 1e-3 } else { -1e-3 }).collect();
//! let phase_deg = rate_to_phase(&rate_dps, 10.0);
//! let ms = averaging_factors(Stat::Oadev, &TauSpec::Octave, phase_deg.len(), 10.0);
//! let rows = analyze(Stat::Oadev, &phase_deg, 10.0, &ms, 0.683);
//! assert_eq!(rows[0].tau_s, 0.1);
//! assert!((rows[0].dev - 2e-3 / 2f64.sqrt()).abs() < 1e-12);
//! ```
#![deny(missing_docs)]

pub mod chi2;
mod dev;
pub mod edf;
pub mod mask;
mod mdev;
pub mod mem;
pub mod noise_id;
mod par;
mod phase;
pub mod psd;
pub mod realtime;
mod simd;
mod stat;
pub mod stream;
mod sweep;
mod tau;
mod theo;
mod total;

/// Starts the worker threads of the parallel computations now (else they start on first
/// use), so that a short run overlaps their start with its reading of the input.
pub fn start_threads() {
    par::start();
}

pub use dev::{
    allan, allan_with_gaps_rate, deviations, groslambert, hadamard, mtie, oadev_many, parabolic,
    theo1, tie_rms, total, DevPoint,
};
pub use mdev::{mod_allan, Mdev};
pub use noise_id::{identify, noise_name, NoiseId, NoiseIdMethod};
pub use phase::{mean, phase_to_rate, rate_into_phase, rate_to_phase, rate_to_phase_finite};
pub use stat::{Stat, UnknownStat};
pub use tau::{
    averaging_factors, factors_of_taus, keyword_taus, reduce_factors, series_len,
    stat_factors_of_taus, TauSpec, TauSpecError,
};
pub use total::{hadamard_total, mod_total};

/// The default confidence level, Stable32's "Confidence Factor = 0.683" (one sigma).
pub const DEFAULT_CI_LEVEL: f64 = 0.683;

/// One row of an analysis: the deviation with its noise type, EDF and interval.
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    /// Averaging factor m.
    pub m: usize,
    /// Averaging time τ in seconds.
    pub tau_s: f64,
    /// Deviation (input rate units; time-domain statistics in angle units).
    pub dev: f64,
    /// Number of terms (Stable32 `#`).
    pub n: usize,
    /// Identified noise type at this τ, if identification was possible.
    pub noise: Option<NoiseId>,
    /// Equivalent degrees of freedom.
    pub edf: Option<f64>,
    /// Lower bound of the confidence interval.
    pub ci_low: Option<f64>,
    /// Upper bound of the confidence interval.
    pub ci_high: Option<f64>,
}

/// Chi-square confidence interval on a deviation with `edf` degrees of freedom at
/// confidence `level` (SP 1065 eq. 45): `σ·sqrt(ν/χ²(1-p))`, `σ·sqrt(ν/χ²(p))`,
/// `p = (1 - level)/2`.
pub fn confidence_interval(dev: f64, edf: f64, level: f64) -> (f64, f64) {
    let p = (1.0 - level).abs().min(level.abs()) / 2.0;
    let lo = chi2::chi2_ppf(1.0 - p, edf);
    let hi = chi2::chi2_ppf(p, edf);
    (dev * (edf / lo).sqrt(), dev * (edf / hi).sqrt())
}

/// Computes `stat` on `phase` at factors `ms`, identifies the noise type at each τ, and
/// attaches EDF and a chi-square interval at `ci_level`. MTIE and TIE rms have no interval.
pub fn analyze(stat: Stat, phase: &[f64], rate_hz: f64, ms: &[usize], ci_level: f64) -> Vec<Row> {
    // the factor the noise is identified at (Theo1's τ is 0.75·m·τ0)
    let m_id = |m: usize| {
        if stat == Stat::Theo1 {
            ((0.75 * m as f64).round() as usize).max(1)
        } else {
            m
        }
    };
    // τ that B1 will identify (fewer than 30 decimated points)
    let b1_taus = ms
        .iter()
        .filter(|&&m| phase.len().div_ceil(m_id(m).max(1)) < 30)
        .count();
    let mdev = mdev::Mdev::for_stat(phase, stat, ms.len(), b1_taus);
    let points = dev::deviations_with(stat, phase, rate_hz, ms, &mdev);
    let tau0 = 1.0 / rate_hz;
    let dmax = stat.difference_order();
    let ids: Vec<usize> = points.iter().map(|p| m_id(p.m)).collect();
    // lag-1 ACF for every τ from shared sweeps of the phase; B1 where it has no answer
    let acf = dmax.map_or_else(Vec::new, |d| noise_id::acf_many(phase, &ids, d));
    // B1 (and R(n)) for the τ the ACF could not identify, the row's own value known
    let rest: Vec<usize> = match dmax {
        Some(_) => (0..points.len()).filter(|&k| acf[k].is_none()).collect(),
        None => Vec::new(),
    };
    let known: Vec<noise_id::Known> = rest
        .iter()
        .map(|&k| noise_id::Known {
            oadev: (stat == Stat::Oadev).then_some(points[k].dev),
            mdev: (stat == Stat::Mdev).then_some(points[k].dev),
        })
        .collect();
    let rest_ids: Vec<usize> = rest.iter().map(|&k| ids[k]).collect();
    let b1 = noise_id::b1_many(phase, tau0, &rest_ids, &known, &mdev);
    let mut noise: Vec<Option<NoiseId>> = acf;
    noise.resize(points.len(), None);
    for (&k, id) in rest.iter().zip(b1) {
        noise[k] = id;
    }
    // a B1 type the measured curve contradicts would give a wrong EDF and interval
    let taus: Vec<f64> = points.iter().map(|p| p.tau_s).collect();
    let devs: Vec<f64> = points.iter().map(|p| p.dev).collect();
    for &k in &rest {
        noise[k] = noise[k].map(|id| noise_id::slope_check(stat, &taus, &devs, k, id));
    }
    let items: Vec<(&DevPoint, Option<NoiseId>)> = points.iter().zip(noise).collect();
    par::map(&items, |&(p, noise)| {
        with_interval(stat, p, noise, phase.len(), ci_level)
    })
}

/// Gap-tolerant ADEV or OADEV (as allantools' `gradev`) of `values` holding NaN for missing
/// samples: phase data (`is_phase`) through [`deviations`], whose estimator skips the
/// terms that touch a missing point; rate data through [`allan_with_gaps_rate`] (pairs of
/// adjacent m-sample means without a missing sample). No noise identification, so the rows
/// have no EDF and no interval. Other statistics have no gap-tolerant form: an empty result.
pub fn analyze_with_gaps(
    stat: Stat,
    values: &[f64],
    is_phase: bool,
    rate_hz: f64,
    ms: &[usize],
    ci_level: f64,
) -> Vec<Row> {
    if !matches!(stat, Stat::Adev | Stat::Oadev) {
        return Vec::new();
    }
    let n_phase = if is_phase {
        values.len()
    } else {
        values.len() + 1
    };
    let points: Vec<DevPoint> = if is_phase {
        deviations(stat, values, rate_hz, ms)
    } else {
        let stride_of = |m: usize| if stat == Stat::Adev { m } else { 1 };
        ms.iter()
            .map(|&m| {
                let (dev, n) = allan_with_gaps_rate(values, m, stride_of(m));
                DevPoint {
                    m,
                    tau_s: m as f64 / rate_hz,
                    dev,
                    n,
                }
            })
            .filter(|p| p.n >= 2 && p.dev.is_finite())
            .collect()
    };
    points
        .iter()
        .map(|p| with_interval(stat, p, None, n_phase, ci_level))
        .collect()
}

/// Attaches the EDF and interval for a given noise type (e.g. one taken from a Stable32
/// table, or identified by [`identify`]).
pub fn with_interval(
    stat: Stat,
    p: &DevPoint,
    noise: Option<NoiseId>,
    n_phase: usize,
    ci_level: f64,
) -> Row {
    let edf = noise.and_then(|nid| edf::edf(stat, nid.alpha, p.m, n_phase));
    let (ci_low, ci_high) = match edf {
        Some(e) => {
            let (l, h) = confidence_interval(p.dev, e, ci_level);
            (
                Some(l).filter(|v| v.is_finite()),
                Some(h).filter(|v| v.is_finite()),
            )
        }
        None => (None, None),
    };
    Row {
        m: p.m,
        tau_s: p.tau_s,
        dev: p.dev,
        n: p.n,
        noise,
        edf,
        ci_low,
        ci_high,
    }
}

/// Bias factor `B` of the total estimators, for a variance corrected as `σ²/B`
/// (Stable32's "bias-removed" runs):
///
/// * MTOTDEV / TTOTDEV (Howe & Vernotte 1999; Riley, "CI2" table): 0.94, 0.83, 0.73, 0.70,
///   0.69 for α = 2, 1, 0, -1, -2.
/// * HTOTDEV (Howe et al., PTTI 2000, Table 4): `1 + a` with a = -0.005, -0.149, -0.229,
///   -0.283, -0.321 for α = 0 … -4; 1 at m = 1, where HTOTDEV is OHDEV.
///
/// `None` where no factor is defined (other statistics are unbiased or not corrected).
pub fn bias_factor(stat: Stat, alpha: i32, m: usize) -> Option<f64> {
    match stat {
        Stat::Mtotdev | Stat::Ttotdev => match alpha {
            2 => Some(0.94),
            1 => Some(0.83),
            0 => Some(0.73),
            -1 => Some(0.70),
            -2 => Some(0.69),
            _ => None,
        },
        Stat::Htotdev if m == 1 => Some(1.0),
        Stat::Htotdev => match alpha {
            0 => Some(1.0 - 0.005),
            -1 => Some(1.0 - 0.149),
            -2 => Some(1.0 - 0.229),
            -3 => Some(1.0 - 0.283),
            -4 => Some(1.0 - 0.321),
            _ => None,
        },
        _ => None,
    }
}

/// Uniform values in [-0.5, 0.5) from a 64-bit LCG: the unit tests' deterministic data.
#[cfg(test)]
pub(crate) fn test_uniform(seed: u64) -> impl FnMut() -> f64 {
    let mut s = seed;
    move || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    }
}

/// `offset` plus a random walk of `n` steps of [`test_uniform`]`(seed)`: phase with white
/// rate noise, the unit tests' usual series.
#[cfg(test)]
pub(crate) fn test_walk(seed: u64, n: usize, offset: f64) -> Vec<f64> {
    let mut u = test_uniform(seed);
    let mut acc = offset;
    (0..n)
        .map(|_| {
            acc += u();
            acc
        })
        .collect()
}
