//! Theo1 (SP 1065 eq. 30) in O(N log N) per τ.
//!
//! With h = m/2 and k = h − δ the sum of eq. 30 is
//! `S = Σ_{k=1}^{h} (1/k) Σ_{i=0}^{N−m−1} T(i,k)²`, `T(i,k) = x_i + x_{i+m} − x_{i+k} − x_{i+m−k}`.
//! Expanding `T²` leaves four sums of squares (prefix sums) and six sums of lagged
//! products over the window of i. Each is the full autocorrelation of the series at
//! lag k, m − k, m or m − 2k, less a correction at the window's ends. Five corrections are
//! autocorrelations of the first and last m samples. The sixth, `Σ x_{i+k} x_{i+m−k}`, loses
//! the pairs whose centre lies within h of an end: a triangle of pairs, summed by divide
//! and conquer over blocks of cross-correlations (O(m log² m)). Every correlation is an FFT.
//!
//! Expanding products loses the digits that the differences in `T` would keep, in
//! proportion to the size of x against the size of `T`. `T` is unchanged by adding a line
//! to x, and a term only sees m + 1 consecutive samples, so the i window is cut into
//! stretches of [`STRETCH_FACTOR`]·m terms. Each stretch, with the m samples after it,
//! has its own least-squares line removed before its products are formed. The stretch sums
//! add up to S exactly (in exact arithmetic). Short m use the direct double sum.

use crate::par;
use rustfft::num_complex::Complex64;
use rustfft::FftPlanner;
use std::sync::Mutex;

/// Below this h = m/2 the direct O(N·h) sum is the faster one.
const DIRECT_MAX_H: usize = 28;

/// Terms per stretch as a multiple of m: longer stretches amortise the end corrections,
/// shorter ones keep x small against `T`.
const STRETCH_FACTOR: usize = 6;

/// Cross-correlation blocks of at most this many products are summed directly.
const DIRECT_PRODUCTS: usize = 4096;

/// `Σ_{i=0}^{N−m−1} Σ_{k=1}^{m/2} T(i,k)²/k` of SP 1065 eq. 30 (m even, N > m).
pub(crate) fn theo1_sum(x: &[f64], m: usize) -> f64 {
    let h = m / 2;
    let n_terms = x.len() - m;
    if h <= DIRECT_MAX_H {
        return direct_sum(x, m);
    }
    let stretch = STRETCH_FACTOR * m;
    let starts: Vec<usize> = (0..n_terms).step_by(stretch).collect();
    par::map(&starts, |&s| {
        let count = stretch.min(n_terms - s);
        stretch_sum(&x[s..s + count + m], m)
    })
    .iter()
    .sum()
}

/// The double sum of eq. 30 as written, O(N·m/2).
pub(crate) fn direct_sum(x: &[f64], m: usize) -> f64 {
    let h = m / 2;
    let weights: Vec<f64> = (0..h).map(|d| 1.0 / (h - d) as f64).collect();
    let mut s = 0.0;
    for i in 0..x.len() - m {
        let a = x[i] + x[i + m];
        let mut inner = 0.0;
        for (d, w) in weights.iter().enumerate() {
            let v = a - x[i + h - d] - x[i + h + d];
            inner += w * v * v;
        }
        s += inner;
    }
    s
}

/// The eq. 30 sum over every term that lies within `seg` (`seg.len() − m` terms), from
/// the segment's lagged products after removing its least-squares line.
fn stretch_sum(seg: &[f64], m: usize) -> f64 {
    let h = m / 2;
    let len = seg.len();
    let n = len - m;
    let z = detrended(seg);
    // prefix sums of squares: sq(a, b) = Σ_{a ≤ j < b} z_j²
    let mut prefix = Vec::with_capacity(len + 1);
    let mut acc = 0.0;
    prefix.push(0.0);
    for v in &z {
        acc += v * v;
        prefix.push(acc);
    }
    let sq = |a: usize, b: usize| prefix[b] - prefix[a];
    let full = autocorrelation(&z, m + 1);
    let (head, tail) = autocorrelation_pair(&z[..m], &z[n..]);
    let mut rev: Vec<f64> = z[len + 1 - m..].to_vec();
    rev.reverse();
    let tri_head = centre_limited_autocorrelation(&z[..m - 1]);
    let tri_tail = centre_limited_autocorrelation(&rev);
    let sq_fixed = sq(0, n) + sq(m, len);
    let mut s = 0.0;
    for k in 1..=h {
        let squares = sq_fixed + sq(k, n + k) + sq(m - k, n + m - k);
        let e = m - 2 * k;
        let cross = full[m]
            - (full[k] - tail[k])
            - (full[m - k] - tail[m - k])
            - (full[m - k] - head[m - k])
            - (full[k] - head[k])
            + (full[e] - tri_head[e] - tri_tail[e]);
        s += (squares + 2.0 * cross) / k as f64;
    }
    s
}

/// `x` less its least-squares line over the sample index.
fn detrended(x: &[f64]) -> Vec<f64> {
    let n = x.len() as f64;
    let tm = (n - 1.0) / 2.0;
    let xm = x.iter().sum::<f64>() / n;
    let (mut sxy, mut sxx) = (0.0, 0.0);
    for (i, v) in x.iter().enumerate() {
        let t = i as f64 - tm;
        sxy += t * (v - xm);
        sxx += t * t;
    }
    let slope = if sxx > 0.0 { sxy / sxx } else { 0.0 };
    x.iter()
        .enumerate()
        .map(|(i, v)| (v - xm) - slope * (i as f64 - tm))
        .collect()
}

/// One planner for every thread, so that each FFT length's twiddles are held once, with
/// the lengths it holds plans for.
static PLANNER: Mutex<Option<(FftPlanner<f64>, Vec<usize>)>> = Mutex::new(None);

/// The most FFT points whose plans are kept (16 bytes of twiddles each): a long-lived
/// process (the Python module) does not keep a long series' plans for ever.
const KEPT_PLAN_POINTS: usize = 1 << 23;

/// Forward FFT of `buf` in place, or the unscaled inverse (`conj ∘ FFT ∘ conj`, so that one
/// plan per length serves both).
fn fft(buf: &mut [Complex64], inverse: bool) {
    let len = buf.len();
    let plan = {
        let mut guard = PLANNER.lock().unwrap_or_else(|e| e.into_inner());
        let (planner, lengths) = guard.get_or_insert_with(|| (FftPlanner::new(), Vec::new()));
        if !lengths.contains(&len) {
            if lengths.iter().sum::<usize>() + len > KEPT_PLAN_POINTS {
                *planner = FftPlanner::new();
                lengths.clear();
            }
            lengths.push(len);
        }
        planner.plan_fft_forward(len)
    };
    if inverse {
        buf.iter_mut().for_each(|c| *c = c.conj());
        plan.process(buf);
        buf.iter_mut().for_each(|c| *c = c.conj());
    } else {
        plan.process(buf);
    }
}

/// `R(ℓ) = Σ_j z_j z_{j+ℓ}` for ℓ in 0..lags.
fn autocorrelation(z: &[f64], lags: usize) -> Vec<f64> {
    let size = (z.len() + lags).next_power_of_two();
    let mut buf = vec![Complex64::new(0.0, 0.0); size];
    for (b, v) in buf.iter_mut().zip(z) {
        b.re = *v;
    }
    fft(&mut buf, false);
    for b in &mut buf {
        *b = Complex64::new(b.norm_sqr(), 0.0);
    }
    fft(&mut buf, true);
    let scale = 1.0 / size as f64;
    buf[..lags].iter().map(|b| b.re * scale).collect()
}

/// The autocorrelations of two real series of equal length at every lag, from one
/// complex FFT of `a + i·b` and one inverse.
fn autocorrelation_pair(a: &[f64], b: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let len = a.len();
    let size = (2 * len).next_power_of_two();
    let mut buf = vec![Complex64::new(0.0, 0.0); size];
    for (j, c) in buf.iter_mut().enumerate().take(len) {
        *c = Complex64::new(a[j], b[j]);
    }
    fft(&mut buf, false);
    // with X = FFT(a + i·b): A_k = (X_k + X*_{−k})/2, B_k = (X_k − X*_{−k})/2i, and the
    // spectrum of the pair of autocorrelations is |A_k|² + i·|B_k|² (even in k)
    pair_spectra(&mut buf, |fa, fb| {
        Complex64::new(fa.norm_sqr(), fb.norm_sqr())
    });
    fft(&mut buf, true);
    let scale = 1.0 / size as f64;
    (
        buf[..len].iter().map(|c| c.re * scale).collect(),
        buf[..len].iter().map(|c| c.im * scale).collect(),
    )
}

/// Replaces the spectrum `X` of `a + i·b` (a, b real) by `f(A_k, B_k)` at every k, where
/// `A_k = (X_k + X*_{−k})/2` and `B_k = (X_k − X*_{−k})/2i` are the spectra of a and b.
/// `f(A_{−k}, B_{−k})` must be `f(A_k, B_k)*` or the result must be wanted as is.
fn pair_spectra(buf: &mut [Complex64], f: impl Fn(Complex64, Complex64) -> Complex64) {
    let size = buf.len();
    let split = |x: Complex64, y: Complex64| {
        (
            (x + y.conj()) * 0.5,
            (x - y.conj()) * Complex64::new(0.0, -0.5),
        )
    };
    let (a0, b0) = split(buf[0], buf[0]);
    buf[0] = f(a0, b0);
    for k in 1..=size / 2 {
        let (x, y) = (buf[k], buf[size - k]);
        let (ak, bk) = split(x, y);
        let (an, bn) = split(y, x);
        buf[k] = f(ak, bk);
        buf[size - k] = f(an, bn);
    }
}

/// `C(e) = Σ_{u ≤ v, v − u = e, u + v < n} a_u a_v` for e in 0..n (n = a.len()): the
/// autocorrelation restricted to pairs centred in the first half. The first ⌈n/2⌉ samples
/// pair freely; the pairs across the halves form a triangle.
fn centre_limited_autocorrelation(a: &[f64]) -> Vec<f64> {
    let n = a.len();
    let n1 = n.div_ceil(2);
    let mut out = vec![0.0; n];
    let first = autocorrelation(&a[..n1], n1);
    for (o, v) in out.iter_mut().zip(first) {
        *o += v;
    }
    // u in [0, n1), v in [n1, n), u + v < n: lag v − u lands at out[v − u]
    cut_cross(a, 0, n1, n1, n - n1, n, &mut out, 0);
    out
}

/// Adds `a_u a_v` to `out[v − u − base]` for u in [u0, u0+nu), v in [v0, v0+nv) with
/// u + v < limit (v > u throughout).
#[allow(clippy::too_many_arguments)]
fn cut_cross(
    a: &[f64],
    u0: usize,
    nu: usize,
    v0: usize,
    nv: usize,
    limit: usize,
    out: &mut [f64],
    base: usize,
) {
    if nu == 0 || nv == 0 || u0 + v0 >= limit {
        return;
    }
    if u0 + nu - 1 + v0 + nv - 1 < limit {
        return full_cross(&a[u0..u0 + nu], &a[v0..v0 + nv], v0 - u0 - base, out);
    }
    if nu * nv <= DIRECT_PRODUCTS {
        for u in u0..u0 + nu {
            let top = limit.saturating_sub(u).min(v0 + nv);
            for v in v0..top {
                out[v - u - base] += a[u] * a[v];
            }
        }
        return;
    }
    if nu >= nv {
        let half = nu / 2;
        cut_cross(a, u0, half, v0, nv, limit, out, base);
        cut_cross(a, u0 + half, nu - half, v0, nv, limit, out, base);
    } else {
        let half = nv / 2;
        cut_cross(a, u0, nu, v0, half, limit, out, base);
        cut_cross(a, u0, nu, v0 + half, nv - half, limit, out, base);
    }
}

/// Adds every `p_i q_j` to `out[offset + j − i]` (offset ≥ p.len() − 1).
fn full_cross(p: &[f64], q: &[f64], offset: usize, out: &mut [f64]) {
    let (np, nq) = (p.len(), q.len());
    if np * nq <= DIRECT_PRODUCTS {
        for (i, pv) in p.iter().enumerate() {
            let row = &mut out[offset - i..offset - i + nq];
            for (o, qv) in row.iter_mut().zip(q) {
                *o += pv * qv;
            }
        }
        return;
    }
    // c(d) = Σ_i p_i q_{i+d} for d in (−np, nq): spectrum conj(P)·Q of p + i·q
    let size = (np + nq).next_power_of_two();
    let mut buf = vec![Complex64::new(0.0, 0.0); size];
    for (j, c) in buf.iter_mut().enumerate().take(np.max(nq)) {
        *c = Complex64::new(
            p.get(j).copied().unwrap_or(0.0),
            q.get(j).copied().unwrap_or(0.0),
        );
    }
    fft(&mut buf, false);
    pair_spectra(&mut buf, |fp, fq| fp.conj() * fq);
    fft(&mut buf, true);
    let scale = 1.0 / size as f64;
    for d in 0..nq {
        out[offset + d] += buf[d].re * scale;
    }
    for d in 1..np {
        out[offset - d] += buf[size - d].re * scale;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn walk(seed: u64, n: usize, order: usize) -> Vec<f64> {
        let mut u = crate::test_uniform(seed);
        let mut v: Vec<f64> = (0..n).map(|_| u()).collect();
        for _ in 0..order {
            let mut acc = 0.0;
            for x in &mut v {
                acc += *x;
                *x = acc;
            }
        }
        v
    }

    #[test]
    fn centre_limited_autocorrelation_is_the_triangle() {
        for n in [1usize, 2, 3, 7, 64, 65, 200, 301] {
            let a = walk(n as u64, n, 0);
            let got = centre_limited_autocorrelation(&a);
            for e in 0..n {
                let want: f64 = (0..n)
                    .filter(|&u| u + e < n && 2 * u + e < n)
                    .map(|u| a[u] * a[u + e])
                    .sum();
                assert!((got[e] - want).abs() < 1e-12, "n {n} e {e}");
            }
        }
    }

    /// White phase, random-walk phase, random-walk frequency and its integral, m from
    /// just above the direct range to N/2, over one and several stretches.
    #[test]
    fn fast_sum_equals_the_direct_sum() {
        for order in 0..=3 {
            let x = walk(7 + order as u64, 3000, order);
            for m in [2 * DIRECT_MAX_H + 2, 256, 500, 1000, 1500] {
                let (want, got) = (direct_sum(&x, m), theo1_sum(&x, m));
                let rel = ((got - want) / want).abs();
                assert!(
                    rel < 1e-11,
                    "order {order} m {m}: {got} vs {want} ({rel:e})"
                );
            }
        }
    }
}
