//! The deviation estimators, on phase data.
//!
//! Notation: `x[i]` phase samples (i = 0..N), `τ0 = 1/rate`, `τ = m·τ0`. Every function
//! returns the deviation and `n`, the number of terms, which is Stable32's `#` column.
//! Results with `n < 2` are not reported (allantools' `remove_small_ns`).

use crate::simd::{avx2_dispatch, simd_dispatch};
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

/// Rate ("frequency") data to phase: `x = [0, cumsum(y - mean(y))·τ0]` (allantools
/// `frequency2phase`, Stable32 convention). `N` rate samples give `N + 1` phase samples.
pub fn rate_to_phase(rate: &[f64], rate_hz: f64) -> Vec<f64> {
    phase_from(rate, rate_hz, mean(rate))
}

/// [`rate_to_phase`] of rate samples read in place (e.g. a mapped file), or `None` if they
/// hold a NaN or an infinity (their mean is then not finite), for the caller to report.
pub fn rate_to_phase_finite(rate: &[f64], rate_hz: f64) -> Option<Vec<f64>> {
    let mean = mean(rate);
    mean.is_finite().then(|| phase_from(rate, rate_hz, mean))
}

/// The cut of a log of `n` rates into pieces and the compensated running sum each piece
/// starts from (see [`rate_into_phase`]).
fn phase_starts(rate: &[f64], mean: f64) -> (usize, Vec<(f64, f64)>) {
    let n = rate.len();
    let pieces = if n >= PHASE_PARALLEL_MIN {
        PHASE_CHUNKS
    } else {
        1
    };
    let len = n.div_ceil(pieces).max(1);
    // compensated totals of d over each piece but the last, then their running sums
    let chunks: Vec<&[f64]> = rate.chunks(len).collect();
    let totals = par::map(&chunks[..chunks.len().saturating_sub(1)], |c| {
        deviation_sum(c, mean)
    });
    let mut starts = vec![(0.0, 0.0)];
    for &(hi, lo) in &totals {
        let (s, c) = *starts.last().expect("starts is never empty");
        starts.push(two_sum_dd(s, c, hi, lo));
    }
    (len, starts)
}

/// [`rate_to_phase`] into fresh memory, the pieces written in parallel.
fn phase_from(rate: &[f64], rate_hz: f64, mean: f64) -> Vec<f64> {
    let tau0 = 1.0 / rate_hz;
    let (len, starts) = phase_starts(rate, mean);
    let mut out = crate::mem::zeroed(rate.len() + 1);
    let pieces: Vec<std::sync::Mutex<(&[f64], Piece)>> = rate
        .chunks(len)
        .zip(out.chunks_mut(len))
        .zip(starts)
        .map(|((r, o), st)| std::sync::Mutex::new((r, (o, st))))
        .collect();
    let ends = par::map(&pieces, |p| {
        let mut p = p.lock().unwrap_or_else(|e| e.into_inner());
        let (r, (o, (s, c))) = &mut *p;
        running_sum_into(r, o, mean, tau0, *s, *c)
    });
    drop(pieces);
    let (s, c) = ends.last().copied().unwrap_or((0.0, 0.0));
    let n = rate.len();
    out[n] = (s + c) * tau0;
    out
}

/// [`rate_to_phase`] in place: the rate buffer becomes the phase (one more element, which
/// needs no reallocation if the buffer has room for it), so a long log is held once.
///
/// `x[k] = τ0·Σ_{i<k} d_i`, `d_i = y_i − ȳ`, is a Neumaier-compensated running sum, exact
/// to about an ulp however long the log. A long log is cut into [`PHASE_CHUNKS`] pieces
/// (the cut depends on N only, so the bits do not depend on the machine): each piece's
/// own sum of `d` is found first, vectorized, and the running sums then run in parallel,
/// each piece starting from the compensated total of the pieces before it.
pub fn rate_into_phase(mut v: Vec<f64>, rate_hz: f64) -> Vec<f64> {
    let tau0 = 1.0 / rate_hz;
    let mean = mean(&v);
    let (len, starts) = phase_starts(&v, mean);
    let pieces: Vec<std::sync::Mutex<Piece>> = v
        .chunks_mut(len)
        .zip(starts)
        .map(std::sync::Mutex::new)
        .collect();
    let ends = par::map(&pieces, |p| {
        let mut p = p.lock().unwrap_or_else(|e| e.into_inner());
        let (slots, (s, c)) = &mut *p;
        running_sum(slots, mean, tau0, *s, *c)
    });
    drop(pieces);
    let (s, c) = ends.last().copied().unwrap_or((0.0, 0.0));
    v.push((s + c) * tau0);
    v
}

/// A piece of the log and the compensated sum `(s, c)` it starts from.
type Piece<'a> = (&'a mut [f64], (f64, f64));

/// Pieces of [`rate_into_phase`] for a long log.
const PHASE_CHUNKS: usize = 4;
/// Shorter logs are one piece.
const PHASE_PARALLEL_MIN: usize = 1 << 18;

/// The running sum of [`rate_into_phase`] over one piece, from the compensated state
/// `(s, c)`; returns the state after the piece.
fn running_sum(slots: &mut [f64], mean: f64, tau0: f64, mut s: f64, mut c: f64) -> (f64, f64) {
    for slot in slots.iter_mut() {
        let y = *slot;
        *slot = (s + c) * tau0;
        (s, c) = neumaier(s, c, y - mean);
    }
    (s, c)
}

/// Neumaier's step: `(s, c)` plus `d`.
#[inline(always)]
fn neumaier(s: f64, c: f64, d: f64) -> (f64, f64) {
    let t = s + d;
    let e = if s.abs() >= d.abs() {
        (s - t) + d
    } else {
        (d - t) + s
    };
    (t, c + e)
}

/// [`running_sum`] from `rate` into `out` (`out[k]` is the sum before `rate[k]`).
fn running_sum_into(
    rate: &[f64],
    out: &mut [f64],
    mean: f64,
    tau0: f64,
    mut s: f64,
    mut c: f64,
) -> (f64, f64) {
    for (&y, slot) in rate.iter().zip(out.iter_mut()) {
        *slot = (s + c) * tau0;
        (s, c) = neumaier(s, c, y - mean);
    }
    (s, c)
}

/// `a + b` as an unevaluated pair `(sum, error)` (Knuth's TwoSum: exact, no branch).
#[inline(always)]
fn two_sum(a: f64, b: f64) -> (f64, f64) {
    let s = a + b;
    let bb = s - a;
    (s, (a - (s - bb)) + (b - bb))
}

/// `(ah + al) + (bh + bl)` in double-double arithmetic.
fn two_sum_dd(ah: f64, al: f64, bh: f64, bl: f64) -> (f64, f64) {
    let (s, e) = two_sum(ah, bh);
    let e = e + (al + bl);
    two_sum(s, e)
}

/// `Σ (y_i − mean)` as `(sum, error)`: vectorized leaves of 256 terms (8 partial sums
/// each), the leaves added in double-double. A leaf's own rounding is that of a 32-term
/// sum of small values, so the total is good to about an ulp of the result.
fn deviation_sum(y: &[f64], mean: f64) -> (f64, f64) {
    y.chunks(256).fold((0.0, 0.0), |(hi, lo), leaf| {
        two_sum_dd(hi, lo, leaf_sum(leaf, mean), 0.0)
    })
}

/// Phase to rate: `y[i] = (x[i+1] - x[i])·rate` (allantools `phase2frequency`).
pub fn phase_to_rate(phase: &[f64], rate_hz: f64) -> Vec<f64> {
    phase.windows(2).map(|w| (w[1] - w[0]) * rate_hz).collect()
}

/// Arithmetic mean by pairwise summation.
pub fn mean(v: &[f64]) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    pairwise_sum(v) / v.len() as f64
}

/// Pairwise summation (error O(log N)·ε) with 8-lane leaves of up to 256 values.
fn pairwise_sum(v: &[f64]) -> f64 {
    if v.len() <= 256 {
        return leaf_sum(v, 0.0);
    }
    let (a, b) = v.split_at(v.len() / 2);
    pairwise_sum(a) + pairwise_sum(b)
}

avx2_dispatch! {
    /// `Σ (v_i − offset)` over a short slice (a leaf of [`pairwise_sum`] and of
    /// [`deviation_sum`]): 8 partial sums (vectorized), then the rest.
    fn leaf_sum(v: &[f64], offset: f64) -> f64 {
        const L: usize = 8;
        let mut acc = [0.0f64; L];
        let chunks = v.as_chunks::<L>().0;
        for q in chunks {
            for l in 0..L {
                acc[l] += q[l] - offset;
            }
        }
        let rest: f64 = v[chunks.len() * L..].iter().map(|x| x - offset).sum();
        acc.iter().sum::<f64>() + rest
    }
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
        let tau_s = if stat == Stat::Theo1 {
            0.75 * m as f64 * tau0
        } else {
            m as f64 * tau0
        };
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
            return ((s / (2.0 * n as f64)).sqrt() / tau, n);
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
    ((s / (2.0 * n as f64)).sqrt() / tau, n)
}

/// Overlapping Allan deviation (SP 1065 eq. 11) at every factor of `ms` in one sweep over
/// the phase, in parallel: `(dev, n)` per factor, `(NaN, 0)` where `N <= 2m`, NaN where a
/// term is not finite (use [`allan`] for the gap-tolerant estimator).
///
/// The phase is walked in blocks of [`OADEV_BLOCK`] starting points, and each block is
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
            ((s / (2.0 * n as f64)).sqrt() / (m as f64 * tau0), n)
        })
        .collect()
}

/// `Σ_{i=0}^{N-2m-1} (x[i+2m] - 2x[i+m] + x[i])²` for each m of `ms` (0 where there is
/// no term): [`oadev_many`]'s blocked sweep, which TOTDEV's unreflected middle shares.
fn second_difference_sums(x: &[f64], ms: &[usize]) -> Vec<f64> {
    let sums = sweep_tasks(x.len(), |lo, hi| oadev_blocks(x, ms, lo, hi));
    (0..ms.len())
        .map(|k| sums.iter().map(|t| t[k]).sum())
        .collect()
}

/// [`second_difference_sums`] at one m, its tasks one after another (no threads inside
/// an analysis's own): the same bits.
fn second_difference_sum_one(x: &[f64], m: usize) -> f64 {
    let n_pts = x.len();
    let len = sweep_task_len(n_pts);
    (0..n_pts.div_ceil(len))
        .map(|g| oadev_blocks(x, &[m], g * len, ((g + 1) * len).min(n_pts))[0])
        .sum()
}

/// Starting points summed together for every τ in [`oadev_many`] (three 8 KiB streams, so
/// that a τ's streams and the next one's, one sample on, stay in L1).
const OADEV_BLOCK: usize = 1024;

/// Starting points per parallel task of a blocked sweep ([`oadev_many`]): at most 16
/// tasks, each a whole number of blocks and at least 8 of them.
fn sweep_task_len(n_pts: usize) -> usize {
    n_pts.div_ceil(16).div_ceil(OADEV_BLOCK).max(8) * OADEV_BLOCK
}

/// Runs `blocks(lo, hi)` (per-τ sums over starting points `lo..hi`) on tasks that cover
/// `0..n_pts`, in parallel, and returns each task's sums in task order. The cut depends
/// on `n_pts` alone.
fn sweep_tasks<F: Fn(usize, usize) -> Vec<f64> + Sync>(n_pts: usize, blocks: F) -> Vec<Vec<f64>> {
    let len = sweep_task_len(n_pts);
    let tasks: Vec<usize> = (0..n_pts.div_ceil(len)).collect();
    par::map(&tasks, |&g| blocks(g * len, ((g + 1) * len).min(n_pts)))
}

simd_dispatch! {
    /// [`oadev_many`]'s sums over starting points `lo..hi`, block by block.
    fn oadev_blocks<V>(x: &[f64], ms: &[usize], lo: usize, hi: usize) -> Vec<f64> {
        let n_pts = x.len();
        let mut acc = vec![0.0f64; ms.len()];
        let mut b = lo;
        while b < hi {
            let be = (b + OADEV_BLOCK).min(hi);
            for (a, &m) in acc.iter_mut().zip(ms) {
                let end = be.min(n_pts.saturating_sub(2 * m));
                if m > 0 && end > b {
                    *a += second_difference_sum::<V, true>(x, m, b, end);
                }
            }
            b = be;
        }
        acc
    }
}

/// `Σ_{i=i0}^{i1-1} f(x[i+2m] - 2x[i+m] + x[i])`, `f` the square (`SQ`, OADEV's and
/// TOTDEV's sum) or the identity (MDEV's window), in four vectors of partial sums: the
/// loop runs at two loads a cycle, and the sums combine in a short tree (this runs once
/// per block and τ, so its end matters too).
#[inline(always)]
fn second_difference_sum<V: crate::simd::F4, const SQ: bool>(
    x: &[f64],
    m: usize,
    i0: usize,
    i1: usize,
) -> f64 {
    const L: usize = 16;
    let n = i1 - i0;
    let (a, b, c) = (&x[i0 + 2 * m..i1 + 2 * m], &x[i0 + m..i1 + m], &x[i0..i1]);
    let two = V::splat(2.0);
    let mut acc = [V::splat(0.0); 4];
    let chunks = a
        .chunks_exact(L)
        .zip(b.chunks_exact(L))
        .zip(c.chunks_exact(L));
    for ((qa, qb), qc) in chunks {
        for (k, ak) in acc.iter_mut().enumerate() {
            let r = 4 * k..4 * k + 4;
            let v = V::load(&qa[r.clone()]) - two * V::load(&qb[r.clone()]) + V::load(&qc[r]);
            *ak = *ak + if SQ { v * v } else { v };
        }
    }
    let tail = n - n % L;
    let mut s = 0.0;
    for ((&va, &vb), &vc) in a[tail..].iter().zip(&b[tail..]).zip(&c[tail..]) {
        let v = va - 2.0 * vb + vc;
        s += if SQ { v * v } else { v };
    }
    ((acc[0] + acc[1]) + (acc[2] + acc[3])).sum() + s
}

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

/// Modified Allan deviation, SP 1065 eq. 14:
/// `Mod σ²(τ) = Σ_j v_j² / (2 m² τ² n)`, `v_j = Σ_{i=j}^{j+m-1} (x[i+2m] - 2x[i+m] + x[i])`,
/// j = 0..n, n = N - 3m + 1. One τ; for several, [`Mdev`] shares its set-up.
pub fn mod_allan(x: &[f64], tau0: f64, m: usize) -> (f64, usize) {
    Mdev::new(x).at(tau0, m)
}

/// MDEV of one phase log at any number of τ, O(N) each.
///
/// The window sum slides, `v_{j+4} = v_j + E_j`, where
/// `E_j = Σ_{q<4} e_{j+q} = W[j+3m] − 3W[j+2m] + 3W[j+m] − W[j]` is the sum of four third
/// differences `e_j = x[j+3m] − 3x[j+2m] + 3x[j+m] − x[j]` (the recursion of allantools'
/// `calc_mtotdev` family and `adev_lib.c`, four steps at a time) and
/// `W[i] = x[i] + x[i+1] + x[i+2] + x[i+3]` is shared by every τ. Four consecutive `v` ride
/// in the lanes of one vector, two stretches of j at a time. Each stretch of at least
/// [`MDEV_STRETCH`] windows (and 64·m) starts from a direct m-term sum, so rounding builds
/// up over a bounded number of steps.
pub struct Mdev<'a> {
    x: &'a [f64],
    w4: std::sync::OnceLock<Vec<f64>>,
    calls: std::sync::atomic::AtomicUsize,
    /// Noise identification asks for MDEV at many τ: see [`Mdev::for_noise_id_many`].
    pub(crate) many_ids: bool,
}

/// B1 τ from which [`Mdev::for_noise_id_many`] takes its fast form.
const MDEV_MANY_IDS: usize = 16;

/// `P[k] = Σ_{i<k} (x_i − x̄)`, k = 0..=N, Neumaier-compensated.
fn centred_prefix(x: &[f64]) -> Vec<f64> {
    let c = mean(x);
    let mut p = crate::mem::vec_with_capacity(x.len() + 1);
    let (mut s, mut e) = (0.0, 0.0);
    p.push(0.0);
    for &v in x {
        (s, e) = neumaier(s, e, v - c);
        p.push(s + e);
    }
    p
}

/// `Σ_{j=i0}^{i1-1} (P[j+3m] − 3P[j+2m] + 3P[j+m] − P[j])²`, four vectors of partial sums.
#[inline(always)]
fn prefix_third_sumsq<V: crate::simd::F4>(p: &[f64], m: usize, i0: usize, i1: usize) -> f64 {
    const L: usize = 16;
    let n = i1 - i0;
    let r = |c: usize| &p[i0 + c * m..i1 + c * m];
    let w = [r(0), r(1), r(2), r(3)];
    let three = V::splat(3.0);
    let mut acc = [V::splat(0.0); 4];
    let chunks = w[0]
        .chunks_exact(L)
        .zip(w[1].chunks_exact(L))
        .zip(w[2].chunks_exact(L))
        .zip(w[3].chunks_exact(L));
    for (((q0, q1), q2), q3) in chunks {
        for (k, ak) in acc.iter_mut().enumerate() {
            let s = 4 * k..4 * k + 4;
            let (a, b) = (V::load(&q0[s.clone()]), V::load(&q1[s.clone()]));
            let (c, d) = (V::load(&q2[s.clone()]), V::load(&q3[s]));
            let e = (d - a) - three * (c - b);
            *ak = *ak + e * e;
        }
    }
    let tail = n / L * L;
    let mut t = 0.0;
    let rest = w[0][tail..]
        .iter()
        .zip(&w[1][tail..])
        .zip(&w[2][tail..])
        .zip(&w[3][tail..]);
    for (((&a, &b), &c), &d) in rest {
        let e = (d - a) - 3.0 * (c - b);
        t += e * e;
    }
    ((acc[0] + acc[1]) + (acc[2] + acc[3])).sum() + t
}

simd_dispatch! {
    /// [`Mdev::for_noise_id_many`]'s sums over windows `lo..hi`, block by block.
    fn prefix_blocks<V>(p: &[f64], ms: &[usize], lo: usize, hi: usize) -> Vec<f64> {
        let n_pts = p.len() - 1;
        let mut acc = vec![0.0f64; ms.len()];
        let mut b = lo;
        while b < hi {
            let be = (b + OADEV_BLOCK).min(hi);
            for (a, &m) in acc.iter_mut().zip(ms) {
                // windows j < n = N - 3m + 1
                let end = be.min((n_pts + 1).saturating_sub(3 * m));
                if m > 0 && end > b {
                    *a += prefix_third_sumsq::<V>(p, m, b, end);
                }
            }
            b = be;
        }
        acc
    }
}

/// τ computed by [`Mdev`] before it makes the shared sums.
const MDEV_LOCAL_CALLS: usize = 4;

/// Shortest stretch of windows in [`Mdev`].
const MDEV_STRETCH: usize = 4096;

impl<'a> Mdev<'a> {
    /// MDEV of the phase `x` (the shared window sums are made on first use).
    pub fn new(x: &'a [f64]) -> Mdev<'a> {
        Mdev {
            x,
            w4: std::sync::OnceLock::new(),
            calls: std::sync::atomic::AtomicUsize::new(0),
            many_ids: false,
        }
    }

    /// The MDEV set-up an analysis of `stat` at `taus` factors wants: shared sums from the
    /// start when MDEV itself is the statistic at several τ, else made only if needed.
    ///
    /// `b1_taus` is how many τ will be identified by B1, each of which may need MDEV for
    /// R(n): from [`MDEV_MANY_IDS`] of them on, those take [`Mdev::for_noise_id_many`]'s fast
    /// form (decided up front, so the result does not depend on which thread came first).
    pub(crate) fn for_stat(x: &'a [f64], stat: Stat, taus: usize, b1_taus: usize) -> Mdev<'a> {
        let mut m = if matches!(stat, Stat::Mdev | Stat::Tdev) && taus > MDEV_LOCAL_CALLS {
            Mdev::for_many(x)
        } else {
            Mdev::new(x)
        };
        m.many_ids = b1_taus >= MDEV_MANY_IDS;
        m
    }

    /// MDEV at each of `ms` for noise identification (B1's R(n) = MVAR/AVAR, compared
    /// with a boundary between two noise types). With many such τ they are one blocked
    /// sweep (as [`oadev_many`]) over the third differences of the compensated prefix sum
    /// `P[k] = Σ_{i<k} (x_i − x̄)`, `v_j = P[j+3m] − 3P[j+2m] + 3P[j+m] − P[j]`: no
    /// recursion, vectorized, streams shared between neighbouring τ. This form cancels:
    /// the relative error is about `ε·|P|/|v|` (≲ 1e-9 for the factors past N/30 that B1
    /// serves, even on drifting phase), far inside the decision margin; it is never the
    /// reported statistic, which [`Mdev::at`] computes exactly.
    pub(crate) fn for_noise_id_many(&self, tau0: f64, ms: &[usize]) -> Vec<(f64, usize)> {
        let x = self.x;
        let n_pts = x.len();
        if !self.many_ids {
            return ms.iter().map(|&m| self.at(tau0, m)).collect();
        }
        let p = centred_prefix(x);
        let windows = ms
            .iter()
            .map(|&m| (n_pts + 1).saturating_sub(3 * m))
            .max()
            .unwrap_or(0);
        let sums = sweep_tasks(windows, |lo, hi| prefix_blocks(&p, ms, lo, hi));
        ms.iter()
            .enumerate()
            .map(|(k, &m)| {
                if m == 0 || n_pts < 3 * m + 1 {
                    return (f64::NAN, 0);
                }
                let n = n_pts - 3 * m + 1;
                let s: f64 = sums.iter().map(|t| t[k]).sum();
                let mf = m as f64;
                let tau = mf * tau0;
                ((s / (2.0 * mf * mf * tau * tau * n as f64)).sqrt(), n)
            })
            .collect()
    }

    /// [`Mdev::new`] for many τ: the shared sums are made on the first τ.
    pub fn for_many(x: &'a [f64]) -> Mdev<'a> {
        let m = Mdev::new(x);
        m.calls
            .store(MDEV_LOCAL_CALLS, std::sync::atomic::Ordering::Relaxed);
        m
    }

    /// The deviation and the number of terms at factor `m`.
    pub fn at(&self, tau0: f64, m: usize) -> (f64, usize) {
        let x = self.x;
        let n_pts = x.len();
        if m == 0 || n_pts < 3 * m + 1 {
            return (f64::NAN, 0);
        }
        let n = n_pts - 3 * m + 1;
        let s = if n < 64 {
            mdev_chain(x, m, 0, n, mdev_window::<crate::simd::Sc>(x, m, 0))
        } else {
            // the shared sums pay for themselves after a few τ; until then each τ makes
            // the W values it reads block by block (the same values, so the same bits)
            let shared = if self
                .calls
                .fetch_add(1, std::sync::atomic::Ordering::Relaxed)
                >= MDEV_LOCAL_CALLS
            {
                Some(self.w4.get_or_init(|| window4(x)).as_slice())
            } else {
                self.w4.get().map(Vec::as_slice)
            };
            mod_allan_sumsq(x, shared, m, n)
        };
        let mf = m as f64;
        let tau = mf * tau0;
        ((s / (2.0 * mf * mf * tau * tau * n as f64)).sqrt(), n)
    }
}

/// `W[i] = ((x[i] + x[i+1]) + x[i+2]) + x[i+3]` for i in 0..N-3, filled in parallel
/// pieces (the page faults of fresh memory are most of its cost).
fn window4(x: &[f64]) -> Vec<f64> {
    let n = x.len().saturating_sub(3);
    let mut w = crate::mem::zeroed(n);
    let piece = n.div_ceil(PHASE_CHUNKS).max(1);
    let parts: Vec<std::sync::Mutex<(usize, &mut [f64])>> = w
        .chunks_mut(piece)
        .enumerate()
        .map(|(k, c)| std::sync::Mutex::new((k * piece, c)))
        .collect();
    par::map(&parts, |p| {
        let mut p = p.lock().unwrap_or_else(|e| e.into_inner());
        let (i0, out) = &mut *p;
        window4_into(x, *i0, out);
    });
    drop(parts);
    w
}

simd_dispatch! {
    /// `out[k] = W[i0 + k]` (see [`window4`]).
    fn window4_into<V>(x: &[f64], i0: usize, out: &mut [f64]) -> () {
        w4_fill::<V>(x, i0, out)
    }
}

/// `out[k] = W[i0 + k] = ((x[i] + x[i+1]) + x[i+2]) + x[i+3]`, i = i0 + k.
#[inline(always)]
fn w4_fill<V: crate::simd::F4>(x: &[f64], i0: usize, out: &mut [f64]) {
    let full = out.len() / 4 * 4;
    for (q, o) in out[..full].chunks_exact_mut(4).enumerate() {
        let i = i0 + 4 * q;
        let b = &x[i..i + 7];
        let s = ((V::load(b) + V::load(&b[1..])) + V::load(&b[2..])) + V::load(&b[3..]);
        s.store(o);
    }
    for (k, o) in out.iter_mut().enumerate().skip(full) {
        let i = i0 + k;
        *o = ((x[i] + x[i + 1]) + x[i + 2]) + x[i + 3];
    }
}

/// `v_j = Σ_{i=j}^{j+m-1} (x[i+2m] - 2x[i+m] + x[i])`, summed directly.
#[inline(always)]
fn mdev_window<V: crate::simd::F4>(x: &[f64], m: usize, j: usize) -> f64 {
    second_difference_sum::<V, false>(x, m, j, j + m)
}

/// The third difference `e_j`, so that `v_{j+1} = v_j + e_j`.
#[inline(always)]
fn mdev_step(x: &[f64], m: usize, j: usize) -> f64 {
    x[j + 3 * m] - 3.0 * x[j + 2 * m] + 3.0 * x[j + m] - x[j]
}

/// `Σ_{j=j0}^{j1-1} v_j²` by the recursion `v_{j+1} = v_j + e_j`, from `v = v_{j0}`.
#[inline(always)]
fn mdev_chain(x: &[f64], m: usize, j0: usize, j1: usize, mut v: f64) -> f64 {
    let mut s = 0.0;
    for j in j0..j1 {
        s += v * v;
        if j + 1 < j1 {
            v += mdev_step(x, m, j);
        }
    }
    s
}

/// One stretch of [`mod_allan_sumsq`]: its vector `(v_j, …, v_{j+3})` at window `j`, its
/// partial sums of `v²`, and the advances it has left.
struct Stretch<V> {
    v: V,
    s: V,
    j: usize,
    left: usize,
}

/// Advances per block of [`mod_allan_sumsq`] (the W values a block reads).
const MDEV_ADV: usize = 256;

/// Stretch `k` of [`mod_allan_sumsq`] (`per` steps, the last takes the leftover of `quads`),
/// its first four windows summed directly.
#[inline(always)]
fn stretch_start<V: crate::simd::F4>(
    x: &[f64],
    m: usize,
    k: usize,
    (per, quads, count): (usize, usize, usize),
) -> Stretch<V> {
    let j0 = k * per * 4;
    let steps = if k + 1 == count { quads - k * per } else { per };
    let mut v = [0.0f64; 4];
    v[0] = mdev_window::<V>(x, m, j0);
    for l in 1..4 {
        v[l] = v[l - 1] + mdev_step(x, m, j0 + l - 1);
    }
    Stretch {
        v: V::load(&v),
        s: V::splat(0.0),
        j: j0,
        left: steps - 1,
    }
}

/// The W values of `len` advances from window `j`: `W[j + c·m ..][..4·len]`, c = 0..3,
/// from the shared sums or made into `bufs` (the same operations, so the same bits).
#[inline(always)]
fn regions<'a, V: crate::simd::F4>(
    x: &[f64],
    w4: Option<&'a [f64]>,
    m: usize,
    j: usize,
    len: usize,
    bufs: &'a mut [[f64; 4 * MDEV_ADV]; 4],
) -> [&'a [f64]; 4] {
    let l = 4 * len;
    match w4 {
        Some(w) => [
            &w[j..j + l],
            &w[j + m..j + m + l],
            &w[j + 2 * m..j + 2 * m + l],
            &w[j + 3 * m..j + 3 * m + l],
        ],
        None => {
            for (c, b) in bufs.iter_mut().enumerate() {
                w4_fill::<V>(x, j + c * m, &mut b[..l]);
            }
            let [b0, b1, b2, b3] = &*bufs;
            [&b0[..l], &b1[..l], &b2[..l], &b3[..l]]
        }
    }
}

/// `s += v²; v += E` for one advance, `c` its W values at offsets 0, m, 2m, 3m.
#[inline(always)]
fn stretch_advance<V: crate::simd::F4>(st: &mut Stretch<V>, c: [&[f64]; 4], three: V) {
    st.s = st.s + st.v * st.v;
    let e = (V::load(c[3]) - V::load(c[0])) - three * (V::load(c[2]) - V::load(c[1]));
    st.v = st.v + e;
}

/// The four regions' values four at a time, side by side.
type Quad<'a> = (((&'a [f64], &'a [f64]), &'a [f64]), &'a [f64]);
#[inline(always)]
fn quad_chunks(w: [&[f64]; 4]) -> impl Iterator<Item = Quad<'_>> {
    w[0].chunks_exact(4)
        .zip(w[1].chunks_exact(4))
        .zip(w[2].chunks_exact(4))
        .zip(w[3].chunks_exact(4))
}

/// `len` advances of `st` over the W values `w`.
#[inline(always)]
fn stretch_block<V: crate::simd::F4>(st: &mut Stretch<V>, w: [&[f64]; 4], three: V) {
    for (((c0, c1), c2), c3) in quad_chunks(w) {
        stretch_advance(st, [c0, c1, c2, c3], three);
    }
    let len = w[0].len() / 4;
    st.j += 4 * len;
    st.left -= len;
}

/// Runs `st` to its end: `Σv²` over it and its last `v`.
#[inline(always)]
fn stretch_finish<V: crate::simd::F4>(
    mut st: Stretch<V>,
    x: &[f64],
    w4: Option<&[f64]>,
    m: usize,
    three: V,
    bufs: &mut [[f64; 4 * MDEV_ADV]; 4],
) -> (f64, f64) {
    while st.left > 0 {
        let len = st.left.min(MDEV_ADV);
        let w = regions::<V>(x, w4, m, st.j, len, bufs);
        stretch_block(&mut st, w, three);
    }
    ((st.s + st.v * st.v).sum(), st.v.lanes()[3])
}

simd_dispatch! {
    /// `Σ_{j=0}^{n-1} v_j²` for [`Mdev`] (n ≥ 64), `w4` its shared window sums if made.
    fn mod_allan_sumsq<V>(x: &[f64], w4: Option<&[f64]>, m: usize, n: usize) -> f64 {
        let quads = n / 4; // windows 0 .. 4·quads in vectors, the rest one by one
        let mut per = (MDEV_STRETCH.max(64 * m) / 4).min(quads); // steps per stretch
        if per == quads && quads >= 2 * (m / 4).max(16) {
            // at least two stretches, for two chains, when a start (m terms) is cheap
            per = quads / 2;
        }
        let count = quads / per; // the last stretch takes the leftover steps
        let layout = (per, quads, count);
        let three = V::splat(3.0);
        let mut bufs_a = [[0.0f64; 4 * MDEV_ADV]; 4];
        let mut bufs_b = [[0.0f64; 4 * MDEV_ADV]; 4];
        let mut total = 0.0;
        let mut last_v = 0.0;
        let mut k = 0;
        while k < count {
            let mut a = stretch_start::<V>(x, m, k, layout);
            if k + 1 < count {
                // two stretches side by side: two independent chains
                let mut b = stretch_start::<V>(x, m, k + 1, layout);
                while a.left > 0 && b.left > 0 {
                    let len = a.left.min(b.left).min(MDEV_ADV);
                    let wa = regions::<V>(x, w4, m, a.j, len, &mut bufs_a);
                    let wb = regions::<V>(x, w4, m, b.j, len, &mut bufs_b);
                    for ((((a0, a1), a2), a3), (((b0, b1), b2), b3)) in quad_chunks(wa).zip(quad_chunks(wb)) {
                        stretch_advance(&mut a, [a0, a1, a2, a3], three);
                        stretch_advance(&mut b, [b0, b1, b2, b3], three);
                    }
                    a.j += 4 * len;
                    a.left -= len;
                    b.j += 4 * len;
                    b.left -= len;
                }
                total += stretch_finish(a, x, w4, m, three, &mut bufs_a).0;
                let (sb, vb) = stretch_finish(b, x, w4, m, three, &mut bufs_b);
                total += sb;
                last_v = vb;
                k += 2;
            } else {
                let (sa, va) = stretch_finish(a, x, w4, m, three, &mut bufs_a);
                total += sa;
                last_v = va;
                k += 1;
            }
        }
        // the windows past the last whole vector, on from the last stretch's last lane
        let done = quads * 4;
        if done < n {
            total += mdev_chain(x, m, done - 1, n, last_v) - last_v * last_v;
        }
        total
    }
}

/// Total deviation, SP 1065 eq. 25: the phase is extended by reflection at both ends,
/// `x*[-j] = 2x[0] - x[j]`, `x*[N-1+j] = 2x[N-1] - x[N-1-j]`, and
/// `Tot σ²(τ) = Σ_{i=1}^{N-2} (x*[i-m] - 2x[i] + x*[i+m])² / (2 τ² (N-2))`.
/// The terms with `m ≤ i ≤ N-1-m` touch no reflection and are OADEV's sum.
pub fn total(x: &[f64], tau0: f64, m: usize) -> (f64, usize) {
    let n_pts = x.len();
    if m == 0 || n_pts < 3 || m >= n_pts {
        return (f64::NAN, 0);
    }
    let mid = if x.len() > 2 * m {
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

/// Sum over the 6m second differences of m-point window sums of the 9m-point sequence
/// `[rev(z), z, rev(z)]`, where `z` (3m points) is in `buf[3m..6m]` on entry.
/// Returns `Σ_j (S_j - 2S_{j+m} + S_{j+2m})²` with `S_k` the sum of `xstar[k..k+m]`.
fn reflected_second_difference_sumsq(buf: &mut [f64], m: usize) -> f64 {
    let l = 3 * m;
    for k in 0..l {
        let v = buf[l + k];
        buf[l - 1 - k] = v;
        buf[3 * l - 1 - k] = v;
    }
    let (mut s1, mut s2, mut s3) = (0.0, 0.0, 0.0);
    for k in 0..m {
        s1 += buf[k];
        s2 += buf[m + k];
        s3 += buf[2 * m + k];
    }
    let mut sum = 0.0;
    let v = s1 - 2.0 * s2 + s3;
    sum += v * v;
    for j in 1..6 * m {
        s1 += buf[j + m - 1] - buf[j - 1];
        s2 += buf[j + 2 * m - 1] - buf[j + m - 1];
        s3 += buf[j + 3 * m - 1] - buf[j + 2 * m - 1];
        let v = s1 - 2.0 * s2 + s3;
        sum += v * v;
    }
    sum
}

/// Slope between the means of the first and last halves of a 3m-point subsequence,
/// per sample (SP 1065 section 5.2.12; allantools' half-average convention).
fn half_average_slope(xs: &[f64], m: usize) -> f64 {
    let l = 3 * m;
    let h1 = l / 2;
    let h2 = l.div_ceil(2);
    let mean1 = xs[..h1].iter().sum::<f64>() / h1 as f64;
    let mean2 = xs[h2..].iter().sum::<f64>() / (l - h2) as f64;
    let dist = if l % 2 == 1 {
        0.5 * (l as f64 - 1.0) + 1.0
    } else {
        0.5 * l as f64
    };
    (mean2 - mean1) / dist
}

/// Modified total deviation, SP 1065 eq. 27. For each of the N - 3m + 1 subsequences of
/// 3m phase points: remove the half-average linear trend, extend by uninverted even
/// reflection to 9m points, and average the squares of the 6m second differences of
/// m-point means; `Mod Tot σ²(τ) = Σ_n mean_j(z²) / (2 τ² (N - 3m + 1))`.
/// O(m) per subsequence with sliding window sums.
pub fn mod_total(x: &[f64], tau0: f64, m: usize) -> (f64, usize) {
    let n_pts = x.len();
    if m == 0 || n_pts < 3 * m {
        return (f64::NAN, 0);
    }
    let n = n_pts - 3 * m + 1;
    let mut buf = vec![0.0; 9 * m];
    let mf = m as f64;
    let mut total = 0.0;
    for i in 0..n {
        let xs = &x[i..i + 3 * m];
        let slope = half_average_slope(xs, m);
        for (k, &v) in xs.iter().enumerate() {
            buf[3 * m + k] = v - slope * k as f64;
        }
        let sq = reflected_second_difference_sumsq(&mut buf, m) / (mf * mf);
        total += sq / (6.0 * mf);
    }
    let tau = mf * tau0;
    ((total / (2.0 * tau * tau * n as f64)).sqrt(), n)
}

/// Hadamard total deviation, SP 1065 eq. 29, on rate data `y` (N_y points): the same
/// detrend-and-reflect construction as MTOTDEV applied to 3m-point rate subsequences,
/// `Htot σ²(τ) = Σ_n (1/6) mean_j(z²) / (N_y - 3m + 1)`. No bias correction (as
/// allantools and Stable32's "no bias" runs).
pub fn hadamard_total(y: &[f64], m: usize) -> (f64, usize) {
    let n_pts = y.len();
    if m == 0 || n_pts < 3 * m {
        return (f64::NAN, 0);
    }
    let n = n_pts - 3 * m + 1;
    let mut buf = vec![0.0; 9 * m];
    let mf = m as f64;
    let centre = (3 * m / 2) as f64;
    let mut total = 0.0;
    for i in 0..n {
        let ys = &y[i..i + 3 * m];
        let slope = half_average_slope(ys, m);
        for (k, &v) in ys.iter().enumerate() {
            buf[3 * m + k] = v - slope * (k as f64 - centre);
        }
        let sq = reflected_second_difference_sumsq(&mut buf, m) / (mf * mf);
        total += sq / (36.0 * mf);
    }
    ((total / n as f64).sqrt(), n)
}

/// Theo1 deviation, SP 1065 eq. 30, m even:
/// `Theo1 σ²(0.75τ) = Σ_{i=0}^{N-m-1} Σ_{δ=0}^{m/2-1} (x[i] - x[i-δ+m/2] + x[i+m] - x[i+δ+m/2])²
/// / (m/2 - δ) / (0.75 (N - m) τ²)`; n = (N - m)·m/2 terms. No bias correction.
pub fn theo1(x: &[f64], tau0: f64, m: usize) -> (f64, usize) {
    let n_pts = x.len();
    if m == 0 || !m.is_multiple_of(2) || n_pts <= m {
        return (f64::NAN, 0);
    }
    let h = m / 2;
    let weights: Vec<f64> = (0..h).map(|d| 1.0 / (h - d) as f64).collect();
    let mut s = 0.0;
    for i in 0..n_pts - m {
        let a = x[i] + x[i + m];
        let mut inner = 0.0;
        for (d, w) in weights.iter().enumerate() {
            let v = a - x[i + h - d] - x[i + h + d];
            inner += w * v * v;
        }
        s += inner;
    }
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

#[cfg(test)]
mod tests {
    use super::*;

    /// The textbook compensated running sum, one piece, in exact-ish double-double.
    fn reference_phase(y: &[f64], tau0: f64) -> Vec<f64> {
        // mean in double-double
        let (mut hi, mut lo) = (0.0, 0.0);
        for &v in y {
            (hi, lo) = two_sum_dd(hi, lo, v, 0.0);
        }
        let mean = (hi + lo) / y.len() as f64;
        let (mut s, mut c) = (0.0, 0.0);
        let mut x = vec![0.0];
        for &v in y {
            (s, c) = two_sum_dd(s, c, v - mean, 0.0);
            x.push((s + c) * tau0);
        }
        x
    }

    #[test]
    fn pieced_parallel_phase_matches_one_compensated_sum() {
        let mut u = crate::test_uniform(5);
        // a gyro-like rate: a large bias, a slow drift, white noise; long enough for pieces
        let n = PHASE_PARALLEL_MIN * 2 + 12_345;
        let y: Vec<f64> = (0..n).map(|i| 250.0 + 1e-6 * i as f64 + u()).collect();
        let want = reference_phase(&y, 0.1);
        let got = rate_into_phase(y.clone(), 10.0);
        assert_eq!(got.len(), n + 1);
        // out of place, the same bits; a NaN anywhere is refused
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&rate_to_phase(&y, 10.0)), bits(&got));
        assert_eq!(bits(&rate_to_phase_finite(&y, 10.0).unwrap()), bits(&got));
        let mut bad = y.clone();
        bad[n / 3] = f64::NAN;
        assert!(rate_to_phase_finite(&bad, 10.0).is_none());
        bad[n / 3] = f64::INFINITY;
        assert!(rate_to_phase_finite(&bad, 10.0).is_none());
        let scale = want.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        for (k, (g, w)) in got.iter().zip(&want).enumerate() {
            // within a few ulp of the largest phase (the mean itself is rounded once)
            assert!(
                (g - w).abs() <= 8.0 * f64::EPSILON * scale,
                "x[{k}]: {g} vs {w}"
            );
        }
        // the piece boundaries add no step: second differences there match the reference
        let len = n.div_ceil(PHASE_CHUNKS);
        for b in (1..PHASE_CHUNKS).map(|p| p * len) {
            let d2 = |x: &[f64]| x[b + 1] - 2.0 * x[b] + x[b - 1];
            assert!((d2(&got) - d2(&want)).abs() < 1e-12, "boundary {b}");
        }
    }

    #[test]
    fn mdev_gives_the_same_bits_before_and_after_its_shared_sums_exist() {
        let mut u = crate::test_uniform(8);
        let mut acc = 0.0;
        let x: Vec<f64> = (0..40_003)
            .map(|_| {
                acc += u();
                5e2 + acc
            })
            .collect();
        for m in [1usize, 3, 17, 300, 4000, 13_000] {
            let mdev = Mdev::new(&x);
            // the first MDEV_LOCAL_CALLS make their W values block by block
            let bits: Vec<u64> = (0..MDEV_LOCAL_CALLS + 2)
                .map(|_| mdev.at(0.1, m).0.to_bits())
                .collect();
            assert!(mdev.w4.get().is_some(), "m {m}: the shared sums were made");
            assert!(bits.iter().all(|&b| b == bits[0]), "m {m}: {bits:?}");
        }
    }

    #[test]
    fn noise_id_mdev_from_the_prefix_sum_is_close_to_the_exact_one() {
        let mut u = crate::test_uniform(9);
        let (mut a1, mut a2) = (0.0, 0.0);
        // phase with an offset, a frequency drift and both walks: the hard case for P
        let n = 30_001;
        let x: Vec<f64> = (0..n)
            .map(|i| {
                a1 += u();
                a2 += a1;
                1e4 + 3.0 * a1 + 0.01 * a2 + 1e-5 * (i as f64).powi(2)
            })
            .collect();
        let ms: Vec<usize> = (n / 30..n / 3).step_by(97).collect();
        let mut fast = Mdev::new(&x);
        fast.many_ids = true;
        let got = fast.for_noise_id_many(0.1, &ms);
        for (&m, &(d, k)) in ms.iter().zip(&got) {
            let (want, kw) = Mdev::new(&x).at(0.1, m);
            assert_eq!(k, kw);
            assert!(((d - want) / want).abs() < 1e-9, "m {m}: {d} vs {want}");
        }
    }

    #[test]
    fn mean_is_pairwise_accurate() {
        let mut u = crate::test_uniform(6);
        let y: Vec<f64> = (0..100_003).map(|_| 1e3 + u()).collect();
        let (mut hi, mut lo) = (0.0, 0.0);
        for &v in &y {
            (hi, lo) = two_sum_dd(hi, lo, v, 0.0);
        }
        let exact = (hi + lo) / y.len() as f64;
        assert!((mean(&y) - exact).abs() <= 4.0 * f64::EPSILON * exact);
    }
}
