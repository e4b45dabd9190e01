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
mod series;
mod simd;
mod stat;
pub mod stream;
mod sweep;
mod tau;
mod theo;
mod total;

/// Gives the calling thread the floating-point environment of the main thread, so that a
/// computation has the same bits on any thread. On Windows (GNU) the MinGW runtime sets the
/// main thread's x87 control word to 64-bit precision at start-up, while a new thread gets
/// the system's 53-bit one, and the C library's `exp` and `log` (x87 code) round
/// differently on the two: a noise fit on another thread differed from the same fit on the
/// main thread by 2e-12. `_fpreset` (the runtime's `fninit`) gives the thread the runtime's
/// word. Elsewhere it does nothing.
#[allow(unsafe_code)]
pub fn same_float_environment() {
    #[cfg(all(windows, target_env = "gnu"))]
    {
        extern "C" {
            fn _fpreset();
        }
        // SAFETY: _fpreset only resets the calling thread's x87 state, which no Rust code
        // relies on keeping.
        unsafe { _fpreset() }
    }
}

/// Starts the worker threads of the parallel computations now (else they start on first
/// use), so that a short run overlaps their start with its reading of the input.
pub fn start_threads() {
    par::start();
}

pub use par::pool;

pub use dev::{
    allan, allan_with_gaps_rate, deviations, groslambert, hadamard, mtie, oadev_many, parabolic,
    theo1, tie_rms, total, DevPoint,
};
pub use mdev::{mod_allan, Mdev};
pub use noise_id::{identify, noise_name, NoiseId, NoiseIdMethod};
pub use phase::{mean, phase_to_rate, rate_into_phase, rate_to_phase, rate_to_phase_finite};
pub use series::{analyze_series, SeriesAnalysis, SeriesData, SeriesError, SeriesSpec};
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

/// The longest stretch of `values` without a NaN (the first of equal length).
pub fn longest_valid_run(values: &[f64]) -> std::ops::Range<usize> {
    let (mut best, mut start) = (0..0, None::<usize>);
    for (i, v) in values.iter().chain(std::iter::once(&f64::NAN)).enumerate() {
        match (v.is_finite(), start) {
            (true, None) => start = Some(i),
            (false, Some(s0)) => {
                if i - s0 > best.len() {
                    best = s0..i;
                }
                start = None;
            }
            _ => {}
        }
    }
    best
}

/// Gap-tolerant ADEV or OADEV of `values` holding NaN for missing samples: the one gap
/// rule of `gyrocal allan --allow-gaps`, `gyrocal noise` and Python's
/// `gyrocal.allan(allow_gaps=True)`.
///
/// * The deviation: pairs of adjacent m-sample means that contain no missing sample (as
///   allantools' `gradev`; [`allan_with_gaps_rate`], stride m for ADEV, 1 for OADEV).
///   Phase data becomes rate first (a missing phase point makes its two rates missing).
/// * τ kept: OADEV with at least 2m terms (as many overlapping terms as a gap-free log
///   with four averages: fewer is less than two independent pairs); ADEV with 2 terms.
/// * The noise type at each τ from the longest unbroken stretch (lag-1 ACF or B1 of its
///   OADEV, from 8 averages of it; a τ too long for it takes the last type found), a B1
///   type the gap-tolerant curve's slope contradicts overruled as in [`analyze`].
/// * The EDF of that type for a gap-free series with as many terms (Greenhall's algorithm;
///   OADEV `N = n + 2m`, ADEV `N = (n + 1)m + 1`), and its chi-square interval: where the
///   gaps leave few windows, the interval is as wide as those few windows make it.
///
/// Other statistics have no gap-tolerant form: an empty result.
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
    let rate: Vec<f64>;
    let rate_dps: &[f64] = if is_phase {
        rate = values.windows(2).map(|w| (w[1] - w[0]) * rate_hz).collect();
        &rate
    } else {
        values
    };
    let run = &rate_dps[longest_valid_run(rate_dps)];
    let types: Vec<Option<NoiseId>> = if run.len() >= 16 {
        let phase = rate_to_phase(run, rate_hz);
        let run_ms: Vec<usize> = ms.iter().copied().filter(|&m| 8 * m <= run.len()).collect();
        let found = analyze(Stat::Oadev, &phase, rate_hz, &run_ms, ci_level);
        let mut last = None;
        ms.iter()
            .map(|&m| {
                if let Some(r) = found.iter().find(|r| r.m == m) {
                    last = r.noise.or(last);
                }
                last
            })
            .collect()
    } else {
        vec![None; ms.len()]
    };
    let stride = |m: usize| if stat == Stat::Adev { m } else { 1 };
    let enough = |m: usize, n: usize| {
        if stat == Stat::Adev {
            n >= 2
        } else {
            n >= 2 * m
        }
    };
    let points: Vec<(usize, f64, usize, Option<NoiseId>)> = ms
        .iter()
        .zip(&types)
        .map(|(&m, &t)| {
            let (dev, n) = allan_with_gaps_rate(rate_dps, m, stride(m));
            (m, dev, n, t)
        })
        .filter(|&(m, dev, n, _)| enough(m, n) && dev.is_finite())
        .collect();
    let taus: Vec<f64> = points.iter().map(|p| p.0 as f64 / rate_hz).collect();
    let devs: Vec<f64> = points.iter().map(|p| p.1).collect();
    points
        .iter()
        .enumerate()
        .map(|(k, &(m, dev, n, t))| {
            let noise = t.map(|id| noise_id::slope_check(stat, &taus, &devs, k, id));
            let n_equiv = if stat == Stat::Adev {
                (n + 1) * m + 1
            } else {
                n + 2 * m
            };
            let e = noise.and_then(|id| edf::edf(stat, id.alpha, m, n_equiv));
            let (ci_low, ci_high) = e.map_or((None, None), |e| {
                let (l, h) = confidence_interval(dev, e, ci_level);
                (
                    Some(l).filter(|v| v.is_finite()),
                    Some(h).filter(|v| v.is_finite()),
                )
            });
            Row {
                m,
                tau_s: m as f64 / rate_hz,
                dev,
                n,
                noise,
                edf: e,
                ci_low,
                ci_high,
            }
        })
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

/// Uniform values in [-0.5, 0.5) from the seeded test generator: the unit tests'
/// deterministic data.
#[cfg(test)]
pub(crate) fn test_uniform(seed: u64) -> impl FnMut() -> f64 {
    let mut rng = gyrocal_testkit::Rng::new(seed);
    move || rng.uniform() - 0.5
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
