//! The blocked sweep engine: sums over starting points for many averaging factors at once,
//! walked in blocks so that the streams of different τ share memory reads, combined in an
//! order that depends on N alone (the same bits for a factor alone or with others). The
//! OADEV/TOTDEV second differences ([`SecondDiff`]) and MDEV's prefix sums run on it.

use crate::mem::{Runs, Shifted};
use crate::par;
use crate::simd::{simd_dispatch, F4};

/// A blocked sweep: `blocks(runs, ms, lo, hi)`, the per-factor sums over starting points
/// `lo..hi` of the series `x`, run on [`sweep_tasks`] over `0..starts`, each factor's task
/// sums added in task order. With `shifted` ([`Sweep::wants_shifted`]) it reads
/// [`Shifted`] copies of `x` (the same values: the same bits) and takes the factors by
/// m mod 4, so that consecutive τ read the same copies and their streams stay in L1 (a
/// factor's sum does not depend on the order the factors are taken in).
pub(crate) fn blocked_sweep<F>(
    x: &[f64],
    ms: &[usize],
    starts: usize,
    shifted: bool,
    blocks: F,
) -> Vec<f64>
where
    F: Fn(Runs, &[usize], usize, usize) -> Vec<f64> + Sync,
{
    if !shifted {
        let sums = sweep_tasks(starts, |lo, hi| blocks(Runs::Plain(x), ms, lo, hi));
        return (0..ms.len()).map(|k| total_of(&sums, k)).collect();
    }
    let shifted = Shifted::new(x);
    let mut order: Vec<usize> = (0..ms.len()).collect();
    order.sort_by_key(|&k| ms[k] % 4);
    let taken: Vec<usize> = order.iter().map(|&k| ms[k]).collect();
    let sums = sweep_tasks(starts, |lo, hi| {
        blocks(Runs::Shifted(&shifted), &taken, lo, hi)
    });
    let mut out = vec![0.0; ms.len()];
    for (j, &k) in order.iter().enumerate() {
        out[k] = total_of(&sums, j);
    }
    out
}

/// Factor `k`'s sum over the tasks of a sweep, in task order.
fn total_of(sums: &[Vec<f64>], k: usize) -> f64 {
    sums.iter().map(|t| t[k]).sum()
}

/// [`second_difference_sums`] at one m, its tasks one after another (no threads inside
/// an analysis's own): the same bits.
pub(crate) fn second_difference_sum_one(x: &[f64], m: usize) -> f64 {
    sweep_bounds(x.len())
        .map(|(lo, hi)| oadev_blocks(Runs::Plain(x), &[m], lo, hi)[0])
        .sum()
}

/// A blocked sweep reads the series from [`Shifted`] copies (aligned loads) when its terms
/// number at least this many times N: making the copies costs about 4N stores.
const SHIFTED_MIN_WORK: usize = 64;

/// Starting points summed together for every τ in [`oadev_many`] (three 8 KiB streams, so
/// that a τ's streams and the next one's, one sample on, stay in L1).
pub(crate) const OADEV_BLOCK: usize = 1024;

/// The tasks of a blocked sweep ([`oadev_many`]) over starting points `0..n_pts`, as
/// `(lo, hi)`: at most 16, each a whole number of blocks and at least 8 of them. The cut
/// depends on `n_pts` alone.
fn sweep_bounds(n_pts: usize) -> impl Iterator<Item = (usize, usize)> {
    let len = n_pts.div_ceil(16).div_ceil(OADEV_BLOCK).max(8) * OADEV_BLOCK;
    (0..n_pts.div_ceil(len)).map(move |g| (g * len, ((g + 1) * len).min(n_pts)))
}

/// Runs `blocks(lo, hi)` (per-τ sums over starting points `lo..hi`) on the tasks of
/// [`sweep_bounds`], in parallel, and returns each task's sums in task order.
fn sweep_tasks<F: Fn(usize, usize) -> Vec<f64> + Sync>(n_pts: usize, blocks: F) -> Vec<Vec<f64>> {
    let tasks: Vec<(usize, usize)> = sweep_bounds(n_pts).collect();
    par::map(&tasks, |&(lo, hi)| blocks(lo, hi))
}

/// A sum of squared differences that a blocked sweep ([`sweep_blocks`]) computes at many
/// factors: its kernels at one factor and at two sharing their first stream, which must
/// give each factor the same bits.
pub(crate) trait Sweep {
    /// A term at starting point i reads `x[i..=i + SPAN·m]`.
    const SPAN: usize;
    /// The starting points `0..starts` of factor `m`'s terms in a series of `len` values.
    #[inline(always)]
    fn starts(len: usize, m: usize) -> usize {
        len.saturating_sub(Self::SPAN * m)
    }
    /// Whether a sweep at `ms` over `len` values should read [`Shifted`] copies: when its
    /// terms number [`SHIFTED_MIN_WORK`]·len or more.
    fn wants_shifted(len: usize, ms: &[usize]) -> bool {
        let terms: usize = ms.iter().map(|&m| Self::starts(len, m)).sum();
        terms >= SHIFTED_MIN_WORK * len
    }
    /// The sum over starting points `i0..i1` at factor `m`.
    fn one<V: F4>(x: Runs, m: usize, i0: usize, i1: usize) -> f64;
    /// [`Sweep::one`] at `m1` and at `m2`, over the same starting points.
    fn pair<V: F4>(x: Runs, m1: usize, m2: usize, i0: usize, i1: usize) -> (f64, f64);
}

/// The sums of `S` at every factor of `ms` over starting points `lo..hi`, a block of
/// `OADEV_BLOCK` at a time, each block summed for every factor before the next (the streams
/// of neighbouring factors stay in L1); two factors that both have the whole block go
/// together through [`Sweep::pair`].
#[inline(always)]
pub(crate) fn sweep_blocks<V: F4, S: Sweep>(
    x: Runs,
    ms: &[usize],
    lo: usize,
    hi: usize,
) -> Vec<f64> {
    let len = x.len();
    let mut acc = vec![0.0f64; ms.len()];
    let mut b = lo;
    while b < hi {
        let be = (b + OADEV_BLOCK).min(hi);
        let end = |m: usize| be.min(S::starts(len, m));
        let mut k = 0;
        while k < ms.len() {
            let m = ms[k];
            if let Some(&m2) = ms.get(k + 1) {
                if m > 0 && m2 > 0 && end(m) == be && end(m2) == be {
                    let (s1, s2) = S::pair::<V>(x, m, m2, b, be);
                    acc[k] += s1;
                    acc[k + 1] += s2;
                    k += 2;
                    continue;
                }
            }
            if m > 0 && end(m) > b {
                acc[k] += S::one::<V>(x, m, b, end(m));
            }
            k += 1;
        }
        b = be;
    }
    acc
}

simd_dispatch! {
    /// [`oadev_many`]'s sums over starting points `lo..hi`, block by block.
    pub(crate) fn oadev_blocks<V>(x: Runs, ms: &[usize], lo: usize, hi: usize) -> Vec<f64> {
        sweep_blocks::<V, SecondDiff>(x, ms, lo, hi)
    }
}

/// OADEV's and TOTDEV's squared second differences `Σ (x[i+2m] - 2x[i+m] + x[i])²`.
pub(crate) struct SecondDiff;

impl Sweep for SecondDiff {
    const SPAN: usize = 2;

    #[inline(always)]
    fn one<V: F4>(x: Runs, m: usize, i0: usize, i1: usize) -> f64 {
        second_difference_sum::<V, true>(x, m, i0, i1)
    }

    /// Five loads for two terms instead of six (`x[i]` is shared); each factor's
    /// operations, and so its bits, are those of [`second_difference_sum`].
    #[inline(always)]
    fn pair<V: F4>(x: Runs, m1: usize, m2: usize, i0: usize, i1: usize) -> (f64, f64) {
        const L: usize = 16;
        let full = (i1 - i0) / L * L;
        let c = x.run(i0, full);
        let (a1, b1) = (x.run(i0 + 2 * m1, full), x.run(i0 + m1, full));
        let (a2, b2) = (x.run(i0 + 2 * m2, full), x.run(i0 + m2, full));
        let minus_two = V::splat(-2.0);
        let mut acc1 = [V::splat(0.0); 4];
        let mut acc2 = [V::splat(0.0); 4];
        let chunks = c
            .chunks_exact(L)
            .zip(a1.chunks_exact(L).zip(b1.chunks_exact(L)))
            .zip(a2.chunks_exact(L).zip(b2.chunks_exact(L)));
        for ((qc, (qa1, qb1)), (qa2, qb2)) in chunks {
            for k in 0..4 {
                let r = 4 * k..4 * k + 4;
                let vc = V::load(&qc[r.clone()]);
                let v1 = minus_two.mul_add(V::load(&qb1[r.clone()]), V::load(&qa1[r.clone()])) + vc;
                acc1[k] = v1.mul_add(v1, acc1[k]);
                let v2 = minus_two.mul_add(V::load(&qb2[r.clone()]), V::load(&qa2[r])) + vc;
                acc2[k] = v2.mul_add(v2, acc2[k]);
            }
        }
        (
            second_difference_finish::<V, true>(x, m1, i0 + full, i1, acc1),
            second_difference_finish::<V, true>(x, m2, i0 + full, i1, acc2),
        )
    }
}

/// `Σ_{i=i0}^{i1-1} f(x[i+2m] - 2x[i+m] + x[i])`, `f` the square (`SQ`, OADEV's and
/// TOTDEV's sum, accumulated with fused multiply-adds) or the identity (MDEV's window), in
/// four vectors of partial sums: the loop runs at two loads a cycle, and the sums combine in
/// a short tree (this runs once per block and τ, so its end matters too). `x[i+2m] - 2x[i+m]`
/// is one fused step with the same value (`2x` is exact).
#[inline(always)]
pub(crate) fn second_difference_sum<V: F4, const SQ: bool>(
    x: Runs,
    m: usize,
    i0: usize,
    i1: usize,
) -> f64 {
    const L: usize = 16;
    let full = (i1 - i0) / L * L;
    let (a, b, c) = (
        x.run(i0 + 2 * m, full),
        x.run(i0 + m, full),
        x.run(i0, full),
    );
    let minus_two = V::splat(-2.0);
    let mut acc = [V::splat(0.0); 4];
    let chunks = a
        .chunks_exact(L)
        .zip(b.chunks_exact(L))
        .zip(c.chunks_exact(L));
    for ((qa, qb), qc) in chunks {
        for (k, ak) in acc.iter_mut().enumerate() {
            let r = 4 * k..4 * k + 4;
            let v = minus_two.mul_add(V::load(&qb[r.clone()]), V::load(&qa[r.clone()]))
                + V::load(&qc[r]);
            *ak = if SQ { v.mul_add(v, *ak) } else { *ak + v };
        }
    }
    second_difference_finish::<V, SQ>(x, m, i0 + full, i1, acc)
}

/// The end of [`second_difference_sum`]: the four partial-sum vectors in a short tree,
/// plus the terms at starting points `i0..i1` one by one.
#[inline(always)]
fn second_difference_finish<V: F4, const SQ: bool>(
    x: Runs,
    m: usize,
    i0: usize,
    i1: usize,
    acc: [V; 4],
) -> f64 {
    let n = i1 - i0;
    let (a, b, c) = (x.run(i0 + 2 * m, n), x.run(i0 + m, n), x.run(i0, n));
    let mut s = 0.0;
    for ((&va, &vb), &vc) in a.iter().zip(b).zip(c) {
        let v = va - 2.0 * vb + vc;
        s = if SQ { v.mul_add(v, s) } else { s + v };
    }
    ((acc[0] + acc[1]) + (acc[2] + acc[3])).sum() + s
}
