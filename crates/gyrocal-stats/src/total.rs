//! The modified total family, MTOTDEV (SP 1065 eq. 27, and TTOTDEV through it) and
//! HTOTDEV (eq. 29), in O(N) per τ.
//!
//! Both statistics take each of the `n = N − 3m + 1` subsequences of `3m` points, remove
//! their half-average linear trend (`z_u = s[i+u] − b_i·u`), extend them by uninverted even
//! reflection to `x* = [rev z, z, rev z]` (9m points), and sum the squares of the 6m second
//! differences of m-point sums, `D_ij = S_j − 2S_{j+m} + S_{j+2m}`, `S_k = Σ_{q<m} x*[k+q]`.
//! Done that way a τ costs O(N·m).
//!
//! Here the sum `Σ_i Σ_j D_ij²` is taken in closed form. With `P` the prefix sums of the
//! series and `W(p) = Σ_{p'<p} x*[p']`, `D_ij = −W(j) + 3W(j+m) − 3W(j+2m) + W(j+3m)`, and
//! `W` is `Z − Z(3m−p)`, `Z + Z(p−3m)` or `3Z − Z(9m−p)` on the three thirds of `x*`, where
//! `Z(t) = P[i+t] − P[i] − b_i·t(t−1)/2` and `Z = Z(3m)`. So for `j = r·m + k` in one of the
//! six regions `r` (k = 0..m), `D_ij` is four "moving" prefix values `P[i + T ± k]` plus
//! `F0(i) + F1(i)·k + F2(i)·k²`, where the `F_p` are fixed combinations of `P[i]`,
//! `P[i+h1]`, `P[i+h2]`, `P[i+3m]` (the trend `b_i` is one too). Writing
//! `D = U(i+k) + V(i−k) + G_i(k)`, the sums of `U²` and `V²` are weighted sums along one
//! index, `Σ_k G²` is a quadratic form in the four fixed prefix values (one for all
//! regions), `Σ U·G` and `Σ V·G` are sliding moments (`Σ_k k^p U(i+k)`, p ≤ 2), and
//! `Σ U·V` runs along anti-diagonals, a prefix sum over every other index. Each is O(1)
//! per subsequence and region.
//!
//! The prefix sums are large next to the `D` they combine into (the expansion of `D²`
//! cancels), so they are taken block by block over `2m` subsequences at a time, from a
//! series less the straight line through the means of the block's two halves: the statistic
//! is unchanged by a linear term (its detrend removes it), and the prefix values stay
//! within a small factor of `D`. Short τ (m below [`DIRECT_BELOW`]) take the direct sum.

use crate::par;
use crate::simd::avx2_dispatch;

/// Below this m the direct O(m) sum per subsequence is cheaper than the closed form.
const DIRECT_BELOW: usize = 8;

/// Subsequences per block, as a multiple of m (and at least [`MIN_BLOCK`]).
const BLOCK_PER_M: usize = 2;

/// Fewest subsequences in a block.
const MIN_BLOCK: usize = 64;

/// Modified total deviation, SP 1065 eq. 27: `Mod Tot σ²(τ) = Σ_i mean_j(D_ij/m)² /
/// (2 τ² n)` over the `n = N − 3m + 1` subsequences (see the module's description).
pub fn mod_total(x: &[f64], tau0: f64, m: usize) -> (f64, usize) {
    if m == 0 || x.len() < 3 * m {
        return (f64::NAN, 0);
    }
    let n = x.len() - 3 * m + 1;
    let mf = m as f64;
    let total = reflected_sumsq(x, m) / (mf * mf * 6.0 * mf);
    let tau = mf * tau0;
    ((total / (2.0 * tau * tau * n as f64)).sqrt(), n)
}

/// Hadamard total deviation, SP 1065 eq. 29, on rate data `y` (N_y points): the same
/// construction applied to 3m-point rate subsequences,
/// `Htot σ²(τ) = Σ_i (1/6) mean_j(D_ij/m)² / (N_y − 3m + 1)`. No bias correction (as
/// allantools and Stable32's "no bias" runs).
pub fn hadamard_total(y: &[f64], m: usize) -> (f64, usize) {
    if m == 0 || y.len() < 3 * m {
        return (f64::NAN, 0);
    }
    let n = y.len() - 3 * m + 1;
    let mf = m as f64;
    let total = reflected_sumsq(y, m) / (mf * mf * 36.0 * mf);
    ((total / n as f64).sqrt(), n)
}

/// `Σ_i Σ_j D_ij²` over every subsequence of `s` (`s.len() ≥ 3m`, m ≥ 1).
fn reflected_sumsq(s: &[f64], m: usize) -> f64 {
    let n = s.len() - 3 * m + 1;
    if m < DIRECT_BELOW {
        return direct_sumsq(s, m, 0, n);
    }
    let layout = Layout::new(m);
    let block = (BLOCK_PER_M * m).max(MIN_BLOCK);
    let starts: Vec<usize> = (0..n).step_by(block).collect();
    // two pieces per thread, each a run of whole blocks; sums added in block order
    let pieces = (2 * par::threads()).min(starts.len()).max(1);
    let per = starts.len().div_ceil(pieces);
    let groups: Vec<&[usize]> = starts.chunks(per).collect();
    let sums = par::map(&groups, |group| {
        let mut scratch = Scratch::default();
        group
            .iter()
            .map(|&i0| {
                let len = block.min(n - i0);
                scratch.prefix(&s[i0..i0 + len + 3 * m - 1]);
                block_sum(&layout, &mut scratch, len)
            })
            .collect::<Vec<f64>>()
    });
    sums.iter().flatten().sum()
}

/// `Σ_{i=i0}^{i1-1} Σ_j D_ij²` the direct way: each subsequence detrended, reflected and
/// swept with sliding m-point sums, O(m) per subsequence.
fn direct_sumsq(s: &[f64], m: usize, i0: usize, i1: usize) -> f64 {
    let mut buf = vec![0.0; 9 * m];
    let mut total = 0.0;
    for i in i0..i1 {
        let xs = &s[i..i + 3 * m];
        let slope = half_average_slope(xs, m);
        for (k, &v) in xs.iter().enumerate() {
            buf[3 * m + k] = v - slope * k as f64;
        }
        total += reflected_second_difference_sumsq(&mut buf, m);
    }
    total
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

/// The half-average split of a 3m-point subsequence: the first half's length `h1`, where
/// the second half starts (`h2`), and the distance between the halves' centres, in samples
/// (SP 1065 section 5.2.12; allantools' convention).
fn halves(m: usize) -> (usize, usize, f64) {
    let l = 3 * m;
    let dist = if l % 2 == 1 {
        0.5 * (l as f64 - 1.0) + 1.0
    } else {
        0.5 * l as f64
    };
    (l / 2, l.div_ceil(2), dist)
}

/// Slope between the means of the first and last halves of a 3m-point subsequence,
/// per sample.
fn half_average_slope(xs: &[f64], m: usize) -> f64 {
    let (h1, h2, dist) = halves(m);
    let mean1 = xs[..h1].iter().sum::<f64>() / h1 as f64;
    let mean2 = xs[h2..].iter().sum::<f64>() / (3 * m - h2) as f64;
    (mean2 - mean1) / dist
}

/// One region `j = r·m + k`, k = 0..m, of the closed form: `D_ij = Σ_plus w·P[i+T+k] +
/// Σ_minus w·P[i+T−k] + Σ_f (c_f0 + c_f1·k + c_f2·k²)·P[i + off_f]`.
struct Region {
    plus: Vec<(usize, f64)>,
    minus: Vec<(usize, f64)>,
    fixed: [[f64; 3]; 4],
}

/// The six regions of one m, and the fixed offsets `0, h1, h2, 3m` their `F_p` read.
struct Layout {
    m: usize,
    fixed_off: [usize; 4],
    regions: Vec<Region>,
    /// `Σ_regions Σ_k G(k)²` as a quadratic form in the four fixed prefix values.
    g_form: [[f64; 4]; 4],
}

/// A block's detrended prefix sums and the work arrays of [`Layout::block_sum`].
#[derive(Default)]
struct Scratch {
    p: Vec<f64>,
    u: Vec<f64>,
    v: Vec<f64>,
    parity: Vec<f64>,
    moments: Vec<[f64; 6]>,
}

impl Scratch {
    /// `p[q] = Σ_{q'<q} (x[q'] − line(q'))`, q = 0..=len, the line through the means of
    /// the two halves of `x` (a line through two samples would leave their noise in every
    /// value).
    fn prefix(&mut self, x: &[f64]) {
        let half = x.len() / 2;
        let (x0, slope) = if half == 0 {
            (x[0], 0.0)
        } else {
            let first = x[..half].iter().sum::<f64>() / half as f64;
            let second = x[x.len() - half..].iter().sum::<f64>() / half as f64;
            let slope = (second - first) / (x.len() - half) as f64;
            (first - slope * (half as f64 - 1.0) / 2.0, slope)
        };
        self.p.clear();
        self.p.reserve(x.len() + 1);
        let mut acc = 0.0;
        self.p.push(0.0);
        for (q, &v) in x.iter().enumerate() {
            acc += v - x0 - slope * q as f64;
            self.p.push(acc);
        }
    }
}

impl Layout {
    fn new(m: usize) -> Layout {
        let l = 3 * m;
        let (h1, h2, dist) = halves(m);
        let kappa_last = 1.0 / ((l - h2) as f64 * dist);
        let kappa_first = 1.0 / (h1 as f64 * dist);
        let lf = l as f64;
        let regions: Vec<Region> = (0..6)
            .map(|r| {
                let (mut plus, mut minus) = (Vec::new(), Vec::new());
                let mut zeta = 0.0;
                let (mut wsum, mut rho) = (0.0, [0.0f64; 3]);
                for (c, b) in [-1.0, 3.0, -3.0, 1.0].into_iter().enumerate() {
                    let s = r + c;
                    // (T, sign of k, weight): W on the left, middle or right third of x*
                    let (t, sign, w) = if s < 3 {
                        zeta += b;
                        ((3 - s) * m, -1.0, -b)
                    } else if s < 6 {
                        zeta += b;
                        ((s - 3) * m, 1.0, b)
                    } else {
                        zeta += 3.0 * b;
                        ((9 - s) * m, -1.0, -b)
                    };
                    if sign > 0.0 {
                        plus.push((t, w));
                    } else {
                        minus.push((t, w));
                    }
                    // Z(t ± k) carries −b_i·(T ± k)(T ± k − 1)/2
                    let tf = t as f64;
                    wsum += w;
                    rho[0] += w * (tf * tf - tf) / 2.0;
                    rho[1] += w * sign * (2.0 * tf - 1.0) / 2.0;
                    rho[2] += w / 2.0;
                }
                rho[0] += zeta * (lf * lf - lf) / 2.0;
                // offsets 0, h1, h2, 3m; b_i = κ_l (P[i+3m] − P[i+h2]) − κ_f (P[i+h1] − P[i])
                let mut fixed = [[0.0; 3]; 4];
                fixed[0][0] = -wsum - zeta;
                fixed[3][0] = zeta;
                for p in 0..3 {
                    fixed[3][p] -= kappa_last * rho[p];
                    fixed[2][p] += kappa_last * rho[p];
                    fixed[1][p] += kappa_first * rho[p];
                    fixed[0][p] -= kappa_first * rho[p];
                }
                Region { plus, minus, fixed }
            })
            .collect();
        let s = power_sums(m as f64);
        let mut g_form = [[0.0; 4]; 4];
        for reg in &regions {
            for (f, cf) in reg.fixed.iter().enumerate() {
                for (g, cg) in reg.fixed.iter().enumerate() {
                    for p in 0..3 {
                        for q in 0..3 {
                            g_form[f][g] += cf[p] * cg[q] * s[p + q];
                        }
                    }
                }
            }
        }
        Layout {
            m,
            fixed_off: [0, h1, h2, l],
            regions,
            g_form,
        }
    }
}

avx2_dispatch! {
    /// `Σ_{i<len} Σ_j D_ij²` of one block from its prefix sums `scratch.p`
    /// (`len + 3m` values).
    fn block_sum(lay: &Layout, sc: &mut Scratch, len: usize) -> f64 {
        let this = lay;
        let k_len = this.m;
        let nq = len + k_len - 1;
        let a = k_len as f64 - 1.0;
        let lim = len.min(k_len);
        let mut total = 0.0;
        for li in 0..len {
            let pf: [f64; 4] = std::array::from_fn(|f| sc.p[li + this.fixed_off[f]]);
            for (f, row) in this.g_form.iter().enumerate() {
                total += pf[f] * (row[0] * pf[0] + row[1] * pf[1] + row[2] * pf[2] + row[3] * pf[3]);
            }
        }
        for reg in &this.regions {
            fill_terms(&mut sc.u, &sc.p, &reg.plus, 0, nq);
            fill_terms(&mut sc.v, &sc.p, &reg.minus, k_len - 1, nq);
            let (u, v) = (&sc.u[..nq], &sc.v[..nq]);
            // one pass: Σ U² + Σ V² (q = li + k is reached by min(q+1, nq−q, len, K)
            // pairs), every-other-index prefix sums of v, and the moment prefix sums
            // `Σ_{q'<q} q'^p·u[q']`, `… v[q']`, p = 0..2
            sc.parity.resize(nq, 0.0);
            sc.moments.resize(nq + 1, [0.0; 6]);
            sc.moments[0] = [0.0; 6];
            let mut sq = 0.0;
            let mut par = [0.0f64; 2];
            let mut mom = [0.0f64; 6];
            for (q, ((&uq, &vq), (pq, mq))) in u
                .iter()
                .zip(v)
                .zip(sc.parity.iter_mut().zip(&mut sc.moments[1..=nq]))
                .enumerate()
            {
                let count = (q + 1).min(nq - q).min(lim) as f64;
                sq += count * (uq * uq + vq * vq);
                par[q & 1] += vq;
                *pq = par[q & 1];
                let qf = q as f64;
                let (qu, qv) = (qf * uq, qf * vq);
                mom[0] += uq;
                mom[1] += qu;
                mom[2] += qf * qu;
                mom[3] += vq;
                mom[4] += qv;
                mom[5] += qf * qv;
                *mq = mom;
            }
            // Σ U·V: V(li, k) = v[li + K − 1 − k], so for q = li + k the v index is
            // 2·li + K − 1 − q, every other index as li runs from lo to hi
            let parity = &sc.parity;
            let mut uv = 0.0;
            for (q, &uq) in u.iter().enumerate() {
                let lo = (q + 1).saturating_sub(k_len);
                let hi = q.min(len - 1);
                let top = 2 * hi + k_len - 1 - q;
                let bottom = 2 * lo + k_len - 1 - q;
                let below = if bottom >= 2 { parity[bottom - 2] } else { 0.0 };
                uv += uq * (parity[top] - below);
            }
            // per subsequence: G = F0 + F1 k + F2 k² and its products with U and V. With
            // `d_p = Σ_{q<li+K} − Σ_{q<li}` of the moment sums and c = li,
            // `Σ_k G(k)·U(li+k) = d0·(F0 − c F1 + c² F2) + d1·(F1 − 2c F2) + d2·F2`, and the
            // same for V with G written in V's k' = K − 1 − k
            let p = &sc.p;
            let moments = &sc.moments;
            let mut g = 0.0;
            for li in 0..len {
                let mut f = [0.0f64; 3];
                for (off, c) in this.fixed_off.iter().zip(&reg.fixed) {
                    let pv = p[li + off];
                    f[0] += c[0] * pv;
                    f[1] += c[1] * pv;
                    f[2] += c[2] * pv;
                }
                let (m0, m1) = (&moments[li], &moments[li + k_len]);
                let d: [f64; 6] = std::array::from_fn(|t| m1[t] - m0[t]);
                let c = li as f64;
                let ug = d[0] * (f[0] - c * f[1] + c * c * f[2])
                    + d[1] * (f[1] - 2.0 * c * f[2])
                    + d[2] * f[2];
                // in k', G = F0 + F1 (a − k') + F2 (a − k')²
                let (v0, v1) = (f[0] + a * f[1] + a * a * f[2], -f[1] - 2.0 * a * f[2]);
                let vg = d[3] * (v0 - c * v1 + c * c * f[2])
                    + d[4] * (v1 - 2.0 * c * f[2])
                    + d[5] * f[2];
                g += ug + vg;
            }
            total += sq + 2.0 * uv + 2.0 * g;
        }
        total
    }
}

/// `out[q] = Σ_terms w·p[q + T − back]`, q = 0..nq (terms not empty).
#[inline(always)]
fn fill_terms(out: &mut Vec<f64>, p: &[f64], terms: &[(usize, f64)], back: usize, nq: usize) {
    out.resize(nq, 0.0);
    let out = &mut out[..nq];
    let src = |t: usize| &p[t - back..t - back + nq];
    let (t, w) = terms[0];
    for (o, &pv) in out.iter_mut().zip(src(t)) {
        *o = w * pv;
    }
    for &(t, w) in &terms[1..] {
        for (o, &pv) in out.iter_mut().zip(src(t)) {
            *o += w * pv;
        }
    }
}

/// `Σ_{k<K} k^p` for p = 0..4 (Faulhaber).
fn power_sums(k: f64) -> [f64; 5] {
    let n = k - 1.0;
    let s1 = n * (n + 1.0) / 2.0;
    let s2 = n * (n + 1.0) * (2.0 * n + 1.0) / 6.0;
    let s4 = n * (n + 1.0) * (2.0 * n + 1.0) * (3.0 * n * n + 3.0 * n - 1.0) / 30.0;
    [k, s1, s2, s1 * s1, s4]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rel(a: f64, b: f64) -> f64 {
        (a - b).abs() / b.abs().max(1e-300)
    }

    /// The closed form against the direct sum, block by block and whole, on a random
    /// walk with an offset and a quadratic drift, at m where blocks are short and long.
    #[test]
    fn the_closed_form_equals_the_direct_sum() {
        for (seed, n) in [(3u64, 2_000usize), (5, 777), (8, 301)] {
            let walk = crate::test_walk(seed, n, 0.0);
            let x: Vec<f64> = walk
                .iter()
                .enumerate()
                .map(|(i, w)| 1e3 + 0.05 * w + 3e-6 * (i as f64).powi(2))
                .collect();
            for m in [1usize, 2, 7, 8, 9, 10, 16, 33, 64, 99, 100, n / 3] {
                if 3 * m > n {
                    continue;
                }
                let want = direct_sumsq(&x, m, 0, n - 3 * m + 1);
                // one block of the closed form, even at m = 1
                let len = (n - 3 * m + 1).min((BLOCK_PER_M * m).max(MIN_BLOCK));
                let layout = Layout::new(m);
                let mut sc = Scratch::default();
                sc.prefix(&x[..len + 3 * m - 1]);
                let got = block_sum(&layout, &mut sc, len);
                let one = direct_sumsq(&x, m, 0, len);
                assert!(rel(got, one) < 1e-10, "n {n} m {m}: {got} vs {one}");
                let fast = reflected_sumsq(&x, m);
                assert!(rel(fast, want) < 1e-10, "n {n} m {m}: {fast} vs {want}");
            }
        }
    }

    /// The closed form against the direct sum taken on the series less its first value
    /// (the direct sum loses digits to a large offset; the statistic does not change),
    /// on four kinds of phase: a random walk with offset and quadratic drift, white
    /// noise, an integrated walk, and a small walk on a large offset and a steep line.
    #[test]
    fn the_closed_form_holds_its_digits_at_every_m() {
        let n = 6_000;
        let walk = crate::test_walk(9, n, 0.0);
        let mut acc = 0.0;
        for kind in 0..4 {
            let x: Vec<f64> = walk
                .iter()
                .enumerate()
                .map(|(i, w)| match kind {
                    0 => 1e3 + 0.05 * w + 2e-9 * (i as f64).powi(2),
                    1 => *w - walk[i.saturating_sub(1)],
                    2 => {
                        acc += w;
                        acc
                    }
                    _ => 1e6 + 1e-3 * w + 1e-2 * i as f64,
                })
                .collect();
            let shifted: Vec<f64> = x.iter().map(|v| v - x[0]).collect();
            let mut m = DIRECT_BELOW;
            while 3 * m <= n {
                let want = direct_sumsq(&shifted, m, 0, n - 3 * m + 1);
                let got = reflected_sumsq(&x, m);
                assert!(rel(got, want) < 1e-11, "kind {kind} m {m}: {got} vs {want}");
                m = m * 3 / 2;
            }
        }
    }
}
