//! Rate ("frequency") samples to phase and back, and the compensated sums behind them.

use crate::mem::F64Buf;
use crate::par;
use crate::simd::avx2_dispatch;

/// Rate ("frequency") data to phase: `x = [0, cumsum(y - mean(y))·τ0]` (allantools
/// `frequency2phase`, Stable32 convention). `N` rate samples give `N + 1` phase samples.
pub fn rate_to_phase(rate: &[f64], rate_hz: f64) -> Vec<f64> {
    let mut out = crate::mem::zeroed(rate.len() + 1);
    phase_from(rate, rate_hz, mean(rate), &mut out);
    out
}

/// [`rate_to_phase`] of rate samples read in place (e.g. a mapped file), or `None` if they
/// hold a NaN or an infinity (their mean is then not finite), for the caller to report.
/// The phase starts on a 64-byte boundary (aligned loads in the sweeps).
pub fn rate_to_phase_finite(rate: &[f64], rate_hz: f64) -> Option<F64Buf> {
    let mean = mean(rate);
    mean.is_finite().then(|| {
        let mut out = F64Buf::aligned_zeros(rate.len() + 1);
        phase_from(rate, rate_hz, mean, &mut out);
        out
    })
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

/// [`rate_to_phase`] into `out` (N + 1 values, fresh memory), the pieces written in
/// parallel.
fn phase_from(rate: &[f64], rate_hz: f64, mean: f64, out: &mut [f64]) {
    let tau0 = 1.0 / rate_hz;
    let (len, starts) = phase_starts(rate, mean);
    // two pieces a task, their chains side by side (each piece's bits as on its own)
    let mut pieces: Vec<RatePiece> = rate
        .chunks(len)
        .zip(out.chunks_mut(len))
        .zip(starts)
        .map(|((r, o), st)| (r, (o, st)))
        .collect();
    let tasks: Vec<std::sync::Mutex<&mut [RatePiece]>> =
        pieces.chunks_mut(2).map(std::sync::Mutex::new).collect();
    let ends = par::map(&tasks, |t| {
        let mut t = t.lock().unwrap_or_else(|e| e.into_inner());
        match &mut **t {
            [(r1, (o1, st1)), (r2, (o2, st2))] => {
                let (e1, e2) = running_sums_into(r1, o1, *st1, r2, o2, *st2, mean, tau0);
                vec![e1, e2]
            }
            pieces => pieces
                .iter_mut()
                .map(|(r, (o, (s, c)))| running_sum_into(r, o, mean, tau0, *s, *c))
                .collect(),
        }
    });
    drop(tasks);
    let (s, c) = ends
        .last()
        .and_then(|e| e.last())
        .copied()
        .unwrap_or((0.0, 0.0));
    let n = rate.len();
    out[n] = (s + c) * tau0;
}

/// [`rate_to_phase`] in place: the rate buffer becomes the phase (one more element, which
/// needs no reallocation if the buffer has room for it), so a long log is held once.
///
/// `x[k] = τ0·Σ_{i<k} d_i`, `d_i = y_i − ȳ`, is a Neumaier-compensated running sum, exact
/// to about an ulp however long the log. A long log is cut into `PHASE_CHUNKS` (4) pieces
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
/// A piece of the rates and [`Piece`], its phase.
type RatePiece<'a> = (&'a [f64], Piece<'a>);

/// Pieces of [`rate_into_phase`] for a long log.
pub(crate) const PHASE_CHUNKS: usize = 4;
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
pub(crate) fn neumaier(s: f64, c: f64, d: f64) -> (f64, f64) {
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

/// [`running_sum_into`] over two pieces at once, their chains interleaved in one loop (the
/// chain `s + d` is a latency-bound add; two hide each other's latency). Each piece's
/// operations are those it has alone.
#[allow(clippy::too_many_arguments)]
fn running_sums_into(
    r1: &[f64],
    o1: &mut [f64],
    (mut s1, mut c1): (f64, f64),
    r2: &[f64],
    o2: &mut [f64],
    (mut s2, mut c2): (f64, f64),
    mean: f64,
    tau0: f64,
) -> ((f64, f64), (f64, f64)) {
    let both = r1.len().min(r2.len());
    let (h1, t1) = o1.split_at_mut(both);
    let (h2, t2) = o2.split_at_mut(both);
    for (((&y1, p1), &y2), p2) in r1.iter().zip(h1.iter_mut()).zip(r2).zip(h2.iter_mut()) {
        *p1 = (s1 + c1) * tau0;
        *p2 = (s2 + c2) * tau0;
        (s1, c1) = neumaier(s1, c1, y1 - mean);
        (s2, c2) = neumaier(s2, c2, y2 - mean);
    }
    (
        running_sum_into(&r1[both..], t1, mean, tau0, s1, c1),
        running_sum_into(&r2[both..], t2, mean, tau0, s2, c2),
    )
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

/// Arithmetic mean by pairwise summation. A long slice's two halves are summed on two
/// threads: the same split, so the same bits.
pub fn mean(v: &[f64]) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    let sum = if v.len() >= PHASE_PARALLEL_MIN {
        let (a, b) = v.split_at(v.len() / 2);
        let halves = par::map(&[a, b], |h| pairwise_sum(h));
        halves[0] + halves[1]
    } else {
        pairwise_sum(v)
    };
    sum / v.len() as f64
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
    fn mean_is_pairwise_accurate() {
        let mut u = crate::test_uniform(6);
        // one thread, and the two halves on two (the bits of one pairwise sum)
        for n in [100_003, PHASE_PARALLEL_MIN + 77] {
            let y: Vec<f64> = (0..n).map(|_| 1e3 + u()).collect();
            let (mut hi, mut lo) = (0.0, 0.0);
            for &v in &y {
                (hi, lo) = two_sum_dd(hi, lo, v, 0.0);
            }
            let exact = (hi + lo) / y.len() as f64;
            assert!((mean(&y) - exact).abs() <= 4.0 * f64::EPSILON * exact);
            let serial = pairwise_sum(&y) / n as f64;
            assert_eq!(mean(&y).to_bits(), serial.to_bits());
        }
    }
}
