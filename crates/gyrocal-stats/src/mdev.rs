//! Modified Allan deviation (MDEV) at one τ or many, and its fast form for noise
//! identification.

use crate::mem::{F64Buf, Runs};
use crate::par;
use crate::phase::{mean, neumaier, PHASE_CHUNKS};
use crate::simd::{simd_dispatch, F4};
use crate::sweep::{blocked_sweep, second_difference_sum, sweep_blocks, Sweep};
use crate::Stat;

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
/// `MDEV_STRETCH` (4096) windows (and 64·m) starts from a direct m-term sum, so rounding builds
/// up over a bounded number of steps.
pub struct Mdev<'a> {
    x: &'a [f64],
    w4: std::sync::OnceLock<F64Buf>,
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

/// The third differences of the prefix sum, `Σ_{j=i0}^{i1-1} (P[j+3m] − 3P[j+2m] +
/// 3P[j+m] − P[j])²` ([`Mdev::for_noise_id_many`]'s sweep).
pub(crate) struct PrefixThird;

impl Sweep for PrefixThird {
    // windows j < n = N - 3m + 1 (the prefix sum has N + 1 values)
    const SPAN: usize = 3;

    /// Four vectors of partial sums, accumulated with fused multiply-adds.
    #[inline(always)]
    fn one<V: F4>(p: Runs, m: usize, i0: usize, i1: usize) -> f64 {
        const L: usize = 16;
        let full = (i1 - i0) / L * L;
        let w = [
            p.run(i0, full),
            p.run(i0 + m, full),
            p.run(i0 + 2 * m, full),
            p.run(i0 + 3 * m, full),
        ];
        let minus_three = V::splat(-3.0);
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
                let e = minus_three.mul_add(c - b, d - a);
                *ak = e.mul_add(e, *ak);
            }
        }
        prefix_third_finish(p, m, i0 + full, i1, acc)
    }

    /// [`PrefixThird::one`] at two factors: `P[j]` is loaded once for both (seven loads
    /// for two terms instead of eight); each factor's bits are [`PrefixThird::one`]'s.
    #[inline(always)]
    fn pair<V: F4>(p: Runs, m1: usize, m2: usize, i0: usize, i1: usize) -> (f64, f64) {
        const L: usize = 16;
        let full = (i1 - i0) / L * L;
        let w0 = p.run(i0, full);
        let w = |m: usize| {
            [
                p.run(i0 + m, full),
                p.run(i0 + 2 * m, full),
                p.run(i0 + 3 * m, full),
            ]
        };
        let ([x1, y1, z1], [x2, y2, z2]) = (w(m1), w(m2));
        let minus_three = V::splat(-3.0);
        let mut acc1 = [V::splat(0.0); 4];
        let mut acc2 = [V::splat(0.0); 4];
        let chunks = w0
            .chunks_exact(L)
            .zip(
                x1.chunks_exact(L)
                    .zip(y1.chunks_exact(L))
                    .zip(z1.chunks_exact(L)),
            )
            .zip(
                x2.chunks_exact(L)
                    .zip(y2.chunks_exact(L))
                    .zip(z2.chunks_exact(L)),
            );
        for ((q0, ((q1, q2), q3)), ((r1, r2), r3)) in chunks {
            for k in 0..4 {
                let s = 4 * k..4 * k + 4;
                let a = V::load(&q0[s.clone()]);
                let (b, c, d) = (
                    V::load(&q1[s.clone()]),
                    V::load(&q2[s.clone()]),
                    V::load(&q3[s.clone()]),
                );
                let e = minus_three.mul_add(c - b, d - a);
                acc1[k] = e.mul_add(e, acc1[k]);
                let (b, c, d) = (
                    V::load(&r1[s.clone()]),
                    V::load(&r2[s.clone()]),
                    V::load(&r3[s]),
                );
                let e = minus_three.mul_add(c - b, d - a);
                acc2[k] = e.mul_add(e, acc2[k]);
            }
        }
        (
            prefix_third_finish(p, m1, i0 + full, i1, acc1),
            prefix_third_finish(p, m2, i0 + full, i1, acc2),
        )
    }
}

/// The end of [`PrefixThird`]'s sums: the partial-sum vectors in a short tree, plus the
/// windows `i0..i1` one by one.
#[inline(always)]
fn prefix_third_finish<V: F4>(p: Runs, m: usize, i0: usize, i1: usize, acc: [V; 4]) -> f64 {
    let n = i1 - i0;
    let rest = p
        .run(i0, n)
        .iter()
        .zip(p.run(i0 + m, n))
        .zip(p.run(i0 + 2 * m, n))
        .zip(p.run(i0 + 3 * m, n));
    let mut t = 0.0;
    for (((&a, &b), &c), &d) in rest {
        let e = (-3.0f64).mul_add(c - b, d - a);
        t = e.mul_add(e, t);
    }
    ((acc[0] + acc[1]) + (acc[2] + acc[3])).sum() + t
}

simd_dispatch! {
    /// [`Mdev::for_noise_id_many`]'s sums over windows `lo..hi`, block by block.
    fn prefix_blocks<V>(p: Runs, ms: &[usize], lo: usize, hi: usize) -> Vec<f64> {
        sweep_blocks::<V, PrefixThird>(p, ms, lo, hi)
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
    /// sweep (as [`oadev_many`](crate::oadev_many)) over the third differences of the compensated prefix sum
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
            .map(|&m| PrefixThird::starts(p.len(), m))
            .max()
            .unwrap_or(0);
        let shifted = PrefixThird::wants_shifted(p.len(), ms);
        let sums = blocked_sweep(&p, ms, windows, shifted, prefix_blocks);
        ms.iter()
            .enumerate()
            .map(|(k, &m)| {
                if m == 0 || n_pts < 3 * m + 1 {
                    return (f64::NAN, 0);
                }
                let n = n_pts - 3 * m + 1;
                (mdev_from_sum(sums[k], m, tau0, n), n)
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
                Some(&**self.w4.get_or_init(|| window4(x)))
            } else {
                self.w4.get().map(|w| &**w)
            };
            mod_allan_sumsq(x, shared, m, n)
        };
        (mdev_from_sum(s, m, tau0, n), n)
    }
}

/// `Mod σ(τ) = sqrt(Σ v² / (2 m² τ² n))` from the sum of the `n` squared window sums.
fn mdev_from_sum(s: f64, m: usize, tau0: f64, n: usize) -> f64 {
    let mf = m as f64;
    let tau = mf * tau0;
    (s / (2.0 * mf * mf * tau * tau * n as f64)).sqrt()
}

/// `W[i] = ((x[i] + x[i+1]) + x[i+2]) + x[i+3]` for i in 0..N-3, filled in parallel
/// pieces (the page faults of fresh memory are most of its cost). `W[0]` is on a 64-byte
/// boundary, so the stretches (which start at multiples of four) read `W[j + c·m]` with
/// aligned loads when m is a multiple of four (octave τ from m = 4).
fn window4(x: &[f64]) -> F64Buf {
    let n = x.len().saturating_sub(3);
    let mut w = F64Buf::aligned_zeros(n);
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
    second_difference_sum::<V, false>(Runs::Plain(x), m, j, j + m)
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

/// Where a stretch reads its W values: the shared sums, or its own buffers, made block by
/// block (allocated only then: zeroing 32 KiB per stretch that never needs them is not
/// free).
enum WSource<'a> {
    Shared(&'a [f64]),
    Local(Box<[[f64; 4 * MDEV_ADV]; 4]>),
}

impl<'a> WSource<'a> {
    fn new(w4: Option<&'a [f64]>) -> WSource<'a> {
        match w4 {
            Some(w) => WSource::Shared(w),
            None => WSource::Local(Box::new([[0.0; 4 * MDEV_ADV]; 4])),
        }
    }
}

/// The W values of `len` advances from window `j`: `W[j + c·m ..][..4·len]`, c = 0..3,
/// from the shared sums or made into the local buffers (the same operations, so the same
/// bits).
#[inline(always)]
fn regions<'a, V: crate::simd::F4>(
    x: &[f64],
    src: &'a mut WSource,
    m: usize,
    j: usize,
    len: usize,
) -> [&'a [f64]; 4] {
    let l = 4 * len;
    match src {
        WSource::Shared(w) => [
            &w[j..j + l],
            &w[j + m..j + m + l],
            &w[j + 2 * m..j + 2 * m + l],
            &w[j + 3 * m..j + 3 * m + l],
        ],
        WSource::Local(bufs) => {
            for (c, b) in bufs.iter_mut().enumerate() {
                w4_fill::<V>(x, j + c * m, &mut b[..l]);
            }
            let [b0, b1, b2, b3] = &**bufs;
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
    src: &mut WSource,
    m: usize,
    three: V,
) -> (f64, f64) {
    while st.left > 0 {
        let len = st.left.min(MDEV_ADV);
        let w = regions::<V>(x, src, m, st.j, len);
        stretch_block(&mut st, w, three);
    }
    ((st.s + st.v * st.v).sum(), st.v.lanes()[3])
}

/// Windows from which one τ's stretches are cut four ways (two pairs, on two threads when
/// the τ is not already one of several computed in parallel).
const MDEV_PARALLEL_MIN: usize = 1 << 18;

/// `Σ_{j=0}^{n-1} v_j²` for [`Mdev`] (n ≥ 64), `w4` its shared window sums if made. The
/// stretches go in pairs (two chains side by side), the pairs through [`par::map`]; the
/// stretch sums are added in stretch order, so the bits depend on (m, n) alone.
fn mod_allan_sumsq(x: &[f64], w4: Option<&[f64]>, m: usize, n: usize) -> f64 {
    let quads = n / 4; // windows 0 .. 4·quads in vectors, the rest one by one
    let min_per = (m / 4).max(16); // a stretch's start is an m-term sum
    let mut per = (MDEV_STRETCH.max(64 * m) / 4).min(quads); // steps per stretch
    if n >= MDEV_PARALLEL_MIN && quads / per < 4 && quads >= 4 * min_per {
        per = quads / 4;
    } else if per == quads && quads >= 2 * min_per {
        // at least two stretches, for two chains, when a start is cheap
        per = quads / 2;
    }
    let count = quads / per; // the last stretch takes the leftover steps
    let layout = (per, quads, count);
    let pairs: Vec<usize> = (0..count).step_by(2).collect();
    let sums = par::map(&pairs, |&k| stretch_pair(x, w4, m, k, layout));
    let mut total = 0.0;
    let mut last_v = 0.0;
    for ((sa, va), b) in sums {
        total += sa;
        last_v = va;
        if let Some((sb, vb)) = b {
            total += sb;
            last_v = vb;
        }
    }
    // the windows past the last whole vector, on from the last stretch's last lane
    let done = quads * 4;
    if done < n {
        total += mdev_chain(x, m, done - 1, n, last_v) - last_v * last_v;
    }
    total
}

simd_dispatch! {
    /// Stretches `k` and `k + 1` (if there is one) of [`mod_allan_sumsq`], side by side:
    /// each one's `Σv²` and last `v`.
    fn stretch_pair<V>(
        x: &[f64],
        w4: Option<&[f64]>,
        m: usize,
        k: usize,
        layout: (usize, usize, usize),
    ) -> ((f64, f64), Option<(f64, f64)>) {
        let three = V::splat(3.0);
        let mut src_a = WSource::new(w4);
        let mut a = stretch_start::<V>(x, m, k, layout);
        if k + 1 == layout.2 {
            return (stretch_finish(a, x, &mut src_a, m, three), None);
        }
        let mut src_b = WSource::new(w4);
        let mut b = stretch_start::<V>(x, m, k + 1, layout);
        while a.left > 0 && b.left > 0 {
            let len = a.left.min(b.left).min(MDEV_ADV);
            let wa = regions::<V>(x, &mut src_a, m, a.j, len);
            let wb = regions::<V>(x, &mut src_b, m, b.j, len);
            for ((((a0, a1), a2), a3), (((b0, b1), b2), b3)) in quad_chunks(wa).zip(quad_chunks(wb)) {
                stretch_advance(&mut a, [a0, a1, a2, a3], three);
                stretch_advance(&mut b, [b0, b1, b2, b3], three);
            }
            a.j += 4 * len;
            a.left -= len;
            b.j += 4 * len;
            b.left -= len;
        }
        (
            stretch_finish(a, x, &mut src_a, m, three),
            Some(stretch_finish(b, x, &mut src_b, m, three)),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mdev_gives_the_same_bits_before_and_after_its_shared_sums_exist() {
        let x = crate::test_walk(8, 40_003, 5e2);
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

    /// The prefix-sum sweep over [`Shifted`](crate::mem::Shifted) copies gives the bits of
    /// the sweep over the prefix sum itself, and of one factor at a time.
    #[test]
    fn the_prefix_sweep_over_shifted_copies_gives_the_same_bits() {
        let p = centred_prefix(&crate::test_walk(12, 4_001, -3e3));
        let ms: Vec<usize> = (1..p.len() / 3).rev().step_by(2).collect();
        let plain = blocked_sweep(&p, &ms, p.len(), false, prefix_blocks);
        let shifted = blocked_sweep(&p, &ms, p.len(), true, prefix_blocks);
        assert!(plain
            .iter()
            .zip(&shifted)
            .all(|(a, b)| a.to_bits() == b.to_bits()));
        // factors swept in pairs give the bits of each alone
        for (k, &m) in ms.iter().enumerate().step_by(37) {
            let alone = blocked_sweep(&p, &[m], p.len(), false, prefix_blocks)[0];
            assert_eq!(alone.to_bits(), plain[k].to_bits(), "m {m}");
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
}
