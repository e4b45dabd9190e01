//! The deviation estimators, on phase data.
//!
//! Notation: `x[i]` phase samples (i = 0..N), `τ0 = 1/rate`, `τ = m·τ0`. Every function
//! returns the deviation and `n`, the number of terms, which is Stable32's `#` column.
//! Results with `n < 2` are not reported (allantools' `remove_small_ns`).

use crate::mdev::Mdev;
use crate::phase::{mean, phase_to_rate};
use crate::simd::avx2_dispatch;
use crate::sweep::{blocked_sweep, oadev_blocks, second_difference_sum_one, SecondDiff, Sweep};
use crate::total::{hadamard_total, mod_total};
use crate::{par, Stat};

/// One point of a stability curve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DevPoint {
    /// Averaging factor (τ = m·τ0, Theo1: τ = 0.75·m·τ0).
    pub m: usize,
    /// Averaging time in seconds.
    pub tau_s: f64,
    /// The deviation, in the input's rate units (time-domain statistics: angle units).
    pub dev: f64,
    /// Number of terms in the estimator (Stable32's `#`).
    pub n: usize,
}

/// Computes `stat` at each averaging factor, in parallel across factors. Factors whose
/// estimator has fewer than two terms are dropped.
pub fn deviations(stat: Stat, phase: &[f64], rate_hz: f64, ms: &[usize]) -> Vec<DevPoint> {
    deviations_with(
        stat,
        phase,
        rate_hz,
        ms,
        &Mdev::for_stat(phase, stat, ms.len(), 0),
    )
}

/// [`deviations`] with MDEV's shared set-up for `phase` given.
pub(crate) fn deviations_with(
    stat: Stat,
    phase: &[f64],
    rate_hz: f64,
    ms: &[usize],
    mdev: &Mdev,
) -> Vec<DevPoint> {
    let freq = if stat == Stat::Htotdev {
        phase_to_rate(phase, rate_hz)
    } else {
        Vec::new()
    };
    let tau0 = 1.0 / rate_hz;
    let swept = if stat == Stat::Oadev {
        oadev_many(phase, tau0, ms)
    } else {
        Vec::new()
    };
    // TOTDEV's unreflected middle is OADEV's sum: all τ from one sweep
    let mids = if stat == Stat::Totdev {
        second_difference_sums(phase, ms)
    } else {
        Vec::new()
    };
    let items: Vec<(usize, usize)> = ms.iter().copied().enumerate().collect();
    par::map(&items, |&(k, m)| {
        let (dev, n) = match (swept.get(k), mids.get(k)) {
            (Some(&(dev, n)), _) if !dev.is_nan() || n == 0 => (dev, n),
            (_, Some(&mid)) if mid.is_finite() => total_with_middle(phase, tau0, m, mid),
            _ => one(stat, phase, &freq, mdev, tau0, m),
        };
        let tau_s = stat.spec().tau_factor * m as f64 * tau0;
        DevPoint { m, tau_s, dev, n }
    })
    .into_iter()
    .filter(|p| p.n >= 2 && p.dev.is_finite())
    .collect()
}

fn one(stat: Stat, x: &[f64], freq: &[f64], mdev: &Mdev, tau0: f64, m: usize) -> (f64, usize) {
    let tau = m as f64 * tau0;
    match stat {
        Stat::Adev => allan(x, tau0, m, m),
        Stat::Oadev => allan(x, tau0, m, 1),
        Stat::Mdev => mdev.at(tau0, m),
        Stat::Pdev => parabolic(x, tau0, m),
        Stat::Tdev => {
            let (d, n) = mdev.at(tau0, m);
            (tau * d / 3f64.sqrt(), n)
        }
        Stat::Hdev => hadamard(x, tau0, m, m),
        Stat::Ohdev => hadamard(x, tau0, m, 1),
        Stat::Totdev => total(x, tau0, m),
        Stat::Mtotdev => mod_total(x, tau0, m),
        Stat::Ttotdev => {
            let (d, n) = mod_total(x, tau0, m);
            (tau * d / 3f64.sqrt(), n)
        }
        Stat::Htotdev => {
            if m == 1 {
                hadamard(x, tau0, 1, 1)
            } else {
                hadamard_total(freq, m)
            }
        }
        Stat::Theo1 => theo1(x, tau0, m),
        Stat::Mtie => mtie(x, m),
        Stat::Tierms => tie_rms(x, m),
    }
}

/// Allan deviation with stride `stride` (m: ADEV, 1: OADEV), SP 1065 eq. 7 and 11:
/// `σ²(τ) = Σ (x[i+2m] - 2x[i+m] + x[i])² / (2 n τ²)`, i = 0, stride, … while i + 2m < N.
///
/// Phase samples that are NaN (missing) drop the terms that touch them and `n` counts the
/// terms that remain: the gap-tolerant estimator of allantools' `gradev`. Without gaps this
/// is the plain estimator. With stride 1 the sum is [`oadev_many`]'s, bit for bit.
pub fn allan(x: &[f64], tau0: f64, m: usize, stride: usize) -> (f64, usize) {
    let n_pts = x.len();
    if m == 0 || n_pts <= 2 * m {
        return (f64::NAN, 0);
    }
    let tau = m as f64 * tau0;
    if stride == 1 {
        // a NaN anywhere makes the sum NaN and falls back to the gap-tolerant loop below
        let s = second_difference_sum_one(x, m);
        if s.is_finite() {
            let n = n_pts - 2 * m;
            return (allan_from_sum(s, n, tau), n);
        }
    }
    let mut s = 0.0;
    let mut n = 0usize;
    let mut i = 0;
    while i + 2 * m < n_pts {
        let v = x[i + 2 * m] - 2.0 * x[i + m] + x[i];
        if v.is_finite() {
            s += v * v;
            n += 1;
        }
        i += stride;
    }
    if n == 0 {
        return (f64::NAN, 0);
    }
    (allan_from_sum(s, n, tau), n)
}

/// `σ(τ) = sqrt(Σ d² / (2n)) / τ` from the sum of `n` squared second differences of the
/// phase (SP 1065 eq. 11).
fn allan_from_sum(s: f64, n: usize, tau: f64) -> f64 {
    (s / (2.0 * n as f64)).sqrt() / tau
}

/// Overlapping Allan deviation (SP 1065 eq. 11) at every factor of `ms` in one sweep over
/// the phase, in parallel: `(dev, n)` per factor, `(NaN, 0)` where `N <= 2m`, NaN where a
/// term is not finite (use [`allan`] for the gap-tolerant estimator).
///
/// The phase is walked in blocks of `OADEV_BLOCK` (1024) starting points, and each block is
/// summed for every m before moving on. Per τ this is the same O(N) work as one pass per
/// τ, but the streams `x[i+m]`, `x[i+2m]` of different τ fall on the same addresses
/// (octave factors share `2m` with the next `m`), so memory is read about once per
/// distinct far offset instead of three times per τ. Block sums are combined in a fixed
/// order that depends on N alone: every m gets the same bits alone or with others.
pub fn oadev_many(x: &[f64], tau0: f64, ms: &[usize]) -> Vec<(f64, usize)> {
    let n_pts = x.len();
    let sums = second_difference_sums(x, ms);
    ms.iter()
        .zip(sums)
        .map(|(&m, s)| {
            if m == 0 || n_pts <= 2 * m {
                return (f64::NAN, 0);
            }
            let n = n_pts - 2 * m;
            (allan_from_sum(s, n, m as f64 * tau0), n)
        })
        .collect()
}

/// `Σ_{i=0}^{N-2m-1} (x[i+2m] - 2x[i+m] + x[i])²` for each m of `ms` (0 where there is
/// no term): [`oadev_many`]'s blocked sweep, which TOTDEV's unreflected middle shares.
fn second_difference_sums(x: &[f64], ms: &[usize]) -> Vec<f64> {
    let shifted = SecondDiff::wants_shifted(x.len(), ms);
    blocked_sweep(x, ms, x.len(), shifted, oadev_blocks)
}

/// Parabolic deviation (Vernotte et al., IEEE UFFC 2015 and 2020; allantools 2024.6):
/// `σ²_P(τ) = 72 Σ_{i=0}^{M−1} S_i² / (M m⁴ τ²)`, `S_i = Σ_{k=0}^{m−1} ((m−1)/2 − k)·(x[i+k] −
/// x[i+k+m])`, M = N − 2m terms; at m = 1 the sum vanishes and PDEV is OADEV. `S_i` slides
/// as `S_{i+1} = S_i − a·y_i + (a − m)·y_{i+m} + W_{i+1}` with `y_j = x[j] − x[j+m]`,
/// `a = (m−1)/2` and the window sum `W_i = Σ_{k<m} y_{i+k}`, each stretch of
/// 1024 terms started from direct sums, so rounding builds up over a bounded
/// number of steps: O(N + N·m/1024) per τ.
pub fn parabolic(x: &[f64], tau0: f64, m: usize) -> (f64, usize) {
    if m == 1 {
        return allan(x, tau0, 1, 1);
    }
    let n_pts = x.len();
    if m == 0 || n_pts < 2 * m + 1 {
        return (f64::NAN, 0);
    }
    let terms = n_pts - 2 * m;
    let a = (m as f64 - 1.0) / 2.0;
    let y = |j: usize| x[j] - x[j + m];
    let starts: Vec<usize> = (0..terms).step_by(PDEV_STRETCH).collect();
    let sums = par::map(&starts, |&i0| {
        let i1 = (i0 + PDEV_STRETCH).min(terms);
        let (mut s, mut w) = (0.0, 0.0);
        for k in 0..m {
            let v = y(i0 + k);
            s += (a - k as f64) * v;
            w += v;
        }
        let mut sum = 0.0;
        for i in i0..i1 {
            sum += s * s;
            if i + 1 < i1 {
                let (yi, yim) = (y(i), y(i + m));
                w += yim - yi;
                s += -a * yi + (a - m as f64) * yim + w;
            }
        }
        sum
    });
    let mf = m as f64;
    let tau = mf * tau0;
    let total: f64 = sums.iter().sum();
    (
        (72.0 * total / (terms as f64 * mf.powi(4) * tau * tau)).sqrt(),
        terms,
    )
}

/// Terms per stretch of [`parabolic`]'s recursion.
const PDEV_STRETCH: usize = 1024;

/// Hadamard deviation with stride (m: HDEV, 1: OHDEV), SP 1065 eq. 17 and 18:
/// `H σ²(τ) = Σ (x[i+3m] - 3x[i+2m] + 3x[i+m] - x[i])² / (6 n τ²)`.
pub fn hadamard(x: &[f64], tau0: f64, m: usize, stride: usize) -> (f64, usize) {
    let n_pts = x.len();
    if m == 0 || n_pts <= 3 * m {
        return (f64::NAN, 0);
    }
    let mut s = 0.0;
    let mut n = 0usize;
    let mut i = 0;
    while i + 3 * m < n_pts {
        let v = x[i + 3 * m] - 3.0 * x[i + 2 * m] + 3.0 * x[i + m] - x[i];
        s += v * v;
        n += 1;
        i += stride;
    }
    let tau = m as f64 * tau0;
    ((s / (6.0 * n as f64)).sqrt() / tau, n)
}

/// Total deviation, SP 1065 eq. 25: the phase is extended by reflection at both ends,
/// `x*[-j] = 2x[0] - x[j]`, `x*[N-1+j] = 2x[N-1] - x[N-1-j]`, and
/// `Tot σ²(τ) = Σ_{i=1}^{N-2} (x*[i-m] - 2x[i] + x*[i+m])² / (2 τ² (N-2))`.
/// The terms with `m ≤ i ≤ N-1-m` touch no reflection and are OADEV's sum.
pub fn total(x: &[f64], tau0: f64, m: usize) -> (f64, usize) {
    // (m = 0 and short logs: total_with_middle says NaN)
    let mid = if m > 0 && x.len() > 2 * m {
        second_difference_sum_one(x, m)
    } else {
        0.0
    };
    total_with_middle(x, tau0, m, mid)
}

/// [`total`] with the unreflected middle sum (OADEV's, [`second_difference_sums`]) given.
fn total_with_middle(x: &[f64], tau0: f64, m: usize, mid: f64) -> (f64, usize) {
    let n_pts = x.len();
    if m == 0 || n_pts < 3 || m >= n_pts {
        return (f64::NAN, 0);
    }
    let edges = total_edges(x, m);
    let n = n_pts - 2;
    let tau = m as f64 * tau0;
    (((mid + edges) / (2.0 * tau * tau * n as f64)).sqrt(), n)
}

avx2_dispatch! {
    /// [`total`]'s terms at the ends, where the phase is reflected (the middle, i from m
    /// to N-1-m, is OADEV's sum).
    fn total_edges(x: &[f64], m: usize) -> f64 {
        let last = x.len() - 1;
        let ext = |k: isize| -> f64 {
            if k < 0 {
                2.0 * x[0] - x[(-k) as usize]
            } else if k as usize > last {
                2.0 * x[last] - x[2 * last - k as usize]
            } else {
                x[k as usize]
            }
        };
        let term = |i: usize| {
            let ii = i as isize;
            let mi = m as isize;
            let v = ext(ii - mi) - 2.0 * x[i] + ext(ii + mi);
            v * v
        };
        // middle: i in [max(1, m), last - m], i.e. j = i - m in [0, last - 2m]
        let (lo, hi) = (m.max(1), last.saturating_sub(m));
        if last >= 2 * m && hi >= lo {
            // each end reflects one side only: i in 1..m has x*(i-m) = 2x[0] - x[m-i], and
            // i in last-m+1..last has x*(i+m) = 2x[last] - x[2·last-i-m]
            let k = m.saturating_sub(1);
            let c = &x[1..m.max(1)];
            let left = reflected_sumsq(c, &x[m + 1..m + 1 + k], c, x[0]);
            let c = &x[last + 1 - m..last];
            let right = reflected_sumsq(c, &x[last + 1 - 2 * m..last - m], c, x[last]);
            left + right
        } else if m < last {
            // m > last/2: i in 1..=last-m reflects on the left only, m..last on the right
            // only, and the i between on both sides
            let na = last - m;
            let a = reflected_sumsq(&x[1..=na], &x[1 + m..=last], &x[m - na..m], x[0]);
            let c = reflected_sumsq(&x[m..last], &x[..na], &x[na + 1..=2 * na], x[last]);
            a + c + (na + 1..m).map(term).sum::<f64>()
        } else {
            (1..last).map(term).sum::<f64>()
        }
    }
}

/// `Σ_j ((2·e − r_j) − 2·c_j + o_j)²` with `r_j = mirror[len-1-j]`: terms of TOTDEV where
/// one side is reflected about the end point `e`, `c` the centre samples, `o` the samples
/// m away on the other side, `mirror` the samples whose reflections stand in (8 partial
/// sums; the mirror read by chunks from the back, no copy).
#[inline(always)]
fn reflected_sumsq(c: &[f64], o: &[f64], mirror: &[f64], e: f64) -> f64 {
    const L: usize = 8;
    let n = c.len();
    let e2 = 2.0 * e;
    let mut acc = [0.0f64; L];
    let (qc, qo) = (c.as_chunks::<L>().0, o.as_chunks::<L>().0);
    for ((a, b), r) in qc.iter().zip(qo).zip(mirror.rchunks_exact(L)) {
        for l in 0..L {
            let v = (e2 - r[L - 1 - l]) - 2.0 * a[l] + b[l];
            acc[l] += v * v;
        }
    }
    let mut s = 0.0;
    for j in n / L * L..n {
        let v = (e2 - mirror[n - 1 - j]) - 2.0 * c[j] + o[j];
        s += v * v;
    }
    acc.iter().sum::<f64>() + s
}

/// Theo1 deviation, SP 1065 eq. 30, m even:
/// `Theo1 σ²(0.75τ) = Σ_{i=0}^{N-m-1} Σ_{δ=0}^{m/2-1} (x[i] - x[i-δ+m/2] + x[i+m] - x[i+δ+m/2])²
/// / (m/2 - δ) / (0.75 (N - m) τ²)`; n = (N - m)·m/2 terms. No bias correction. The double
/// sum costs O(N log N) per τ: lagged products by FFT over detrended stretches (module
/// `theo`), the sum as written for m ≤ 56.
pub fn theo1(x: &[f64], tau0: f64, m: usize) -> (f64, usize) {
    let n_pts = x.len();
    if m == 0 || !m.is_multiple_of(2) || n_pts <= m {
        return (f64::NAN, 0);
    }
    let h = m / 2;
    let s = crate::theo::theo1_sum(x, m);
    let tau = m as f64 * tau0;
    let n = (n_pts - m) * h;
    ((s / (0.75 * (n_pts - m) as f64 * tau * tau)).sqrt(), n)
}

/// Maximum time interval error, SP 1065 eq. 31: the largest peak-to-peak phase excursion
/// over any window of m + 1 points; n = N - m. O(N) per τ with monotone deques.
pub fn mtie(x: &[f64], m: usize) -> (f64, usize) {
    use std::collections::VecDeque;
    let n_pts = x.len();
    if m == 0 || n_pts <= m {
        return (f64::NAN, 0);
    }
    let w = m + 1;
    let mut maxq: VecDeque<usize> = VecDeque::new();
    let mut minq: VecDeque<usize> = VecDeque::new();
    let mut best = 0.0_f64;
    for i in 0..n_pts {
        while maxq.back().is_some_and(|&j| x[j] <= x[i]) {
            maxq.pop_back();
        }
        maxq.push_back(i);
        while minq.back().is_some_and(|&j| x[j] >= x[i]) {
            minq.pop_back();
        }
        minq.push_back(i);
        if i + 1 >= w {
            let start = i + 1 - w;
            while maxq.front().is_some_and(|&j| j < start) {
                maxq.pop_front();
            }
            while minq.front().is_some_and(|&j| j < start) {
                minq.pop_front();
            }
            best = best.max(x[maxq[0]] - x[minq[0]]);
        }
    }
    (best, n_pts - m)
}

/// RMS time interval error, SP 1065 eq. 32: `sqrt(mean((x[i+m] - x[i])²))`, n = N - m.
pub fn tie_rms(x: &[f64], m: usize) -> (f64, usize) {
    let n_pts = x.len();
    if m == 0 || n_pts <= m {
        return (f64::NAN, 0);
    }
    let n = n_pts - m;
    let s: f64 = (0..n).map(|i| (x[i + m] - x[i]).powi(2)).sum();
    ((s / n as f64).sqrt(), n)
}

/// Gap-tolerant Allan deviation on rate data holding NaN for missing samples:
/// `σ²(τ) = Σ (ȳ_{i+m} - ȳ_i)² / (2n)` over the pairs of adjacent m-sample means
/// (starting every `stride` samples) that contain no missing sample. Without gaps this is
/// exactly the phase-domain estimator. O(N) per τ with prefix sums.
pub fn allan_with_gaps_rate(y: &[f64], m: usize, stride: usize) -> (f64, usize) {
    let n_y = y.len();
    if m == 0 || n_y < 2 * m {
        return (f64::NAN, 0);
    }
    let mut sum = Vec::with_capacity(n_y + 1);
    let mut bad = Vec::with_capacity(n_y + 1);
    sum.push(0.0);
    bad.push(0usize);
    let valid: Vec<f64> = y.iter().filter(|v| v.is_finite()).copied().collect();
    let mu = mean(&valid);
    let (mut acc, mut nb) = (0.0, 0usize);
    for &v in y {
        if v.is_finite() {
            acc += v - mu;
        } else {
            nb += 1;
        }
        sum.push(acc);
        bad.push(nb);
    }
    let mf = m as f64;
    let (mut s, mut n) = (0.0, 0usize);
    let mut i = 0;
    while i + 2 * m <= n_y {
        if bad[i + 2 * m] == bad[i] {
            let a = (sum[i + m] - sum[i]) / mf;
            let b = (sum[i + 2 * m] - sum[i + m]) / mf;
            s += (b - a) * (b - a);
            n += 1;
        }
        i += stride;
    }
    if n == 0 {
        return (f64::NAN, 0);
    }
    ((s / (2.0 * n as f64)).sqrt(), n)
}

/// Groslambert covariance deviation (GCODEV; Vernotte et al., "The Groslambert
/// covariance", IEEE UFFC 2016; allantools 2024.6 `gcodev`): the overlapping Allan
/// covariance of two phase series measured against a common reference,
/// `Σ_i Δ²x₁[i]·Δ²x₂[i] / (2 n τ²)` with `Δ²x[i] = x[i+2m] − 2x[i+m] + x[i]`, `n = N − 2m`
/// terms over the shorter series. The covariance can be negative: this returns
/// `sqrt(|cov|)` (as allantools) and the covariance itself, whose sign says whether the
/// reference dominates.
pub fn groslambert(x1: &[f64], x2: &[f64], tau0: f64, m: usize) -> (f64, f64, usize) {
    let n_pts = x1.len().min(x2.len());
    if m == 0 || n_pts <= 2 * m {
        return (f64::NAN, f64::NAN, 0);
    }
    let n = n_pts - 2 * m;
    let d2 = |x: &[f64], i: usize| x[i + 2 * m] - 2.0 * x[i + m] + x[i];
    let s: f64 = (0..n).map(|i| d2(x1, i) * d2(x2, i)).sum();
    let tau = m as f64 * tau0;
    let cov = s / (2.0 * n as f64 * tau * tau);
    (cov.abs().sqrt(), cov, n)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Reading the [`Shifted`] copies, factors taken by m mod 4, gives each factor the
    /// bits of reading the series itself in the given order.
    #[test]
    fn a_sweep_over_shifted_copies_gives_the_same_bits() {
        let x = crate::test_walk(11, 5_003, 7e2);
        let ms: Vec<usize> = (0..x.len() / 2).rev().step_by(3).chain([1, 2, 4]).collect();
        let plain = blocked_sweep(&x, &ms, x.len(), false, oadev_blocks);
        let shifted = blocked_sweep(&x, &ms, x.len(), true, oadev_blocks);
        let bits = |v: &[f64]| v.iter().map(|d| d.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&plain), bits(&shifted));
        // and the many-τ call takes the copies and agrees with one τ at a time
        for ((d, _), &m) in oadev_many(&x, 1.0, &ms).iter().zip(&ms) {
            assert_eq!(
                d.to_bits(),
                oadev_many(&x, 1.0, &[m])[0].0.to_bits(),
                "m {m}"
            );
        }
    }
}
