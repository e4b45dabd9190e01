//! Allan and modified Allan deviation from a one-sided rate PSD (allantools 2024.6
//! `psd2allan`; SP 1065 eq. 65 and 66; Benkler et al., Metrologia 2015).
//!
//! `σ²_y(τ) = 2 ∫₀^{f_h} S_y(f) |H(f)|² df` with `|H_A(f)|² = sin⁴(πfτ)/(πfτ)²` for the Allan
//! variance and `|H_M(f)|² = sin⁶(πfτ)/(πfτ)⁴` for the modified one (the modified form at
//! τ = m·τ0 in the large-m limit, as allantools).

/// Which deviation [`psd_to_allan`] computes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PsdKind {
    /// Allan deviation.
    Adev,
    /// Modified Allan deviation.
    Mdev,
}

/// How many points each PSD interval is split into before integrating.
const OVERSAMPLING: usize = 4;

/// Deviations from `s_y`, a one-sided PSD at frequencies `k·df` (k = 0, 1, …), in
/// (rate unit)²/Hz. The PSD is first resampled 4× finer by a not-a-knot cubic spline (as
/// scipy's `interp1d(kind='cubic')`), τ0 = 1/f_max, and τ runs over `base^k` up to
/// `n = 1/(2·df·τ0)` (every integer m below n when `base ≤ 1`); the integral is Simpson's
/// rule (scipy's `simpson`, with Cartwright's last-interval correction on an even count).
/// Returns (τ in s, deviation); empty for fewer than 4 PSD values or a non-positive `df`.
pub fn psd_to_allan(s_y: &[f64], df: f64, kind: PsdKind, base: f64) -> (Vec<f64>, Vec<f64>) {
    let n_in = s_y.len();
    if n_in < 4 || df.is_nan() || df <= 0.0 {
        return (Vec::new(), Vec::new());
    }
    // the spline through (k·df0, s_y[k]) read at j·df for j = 1 .. (n_in - 1)·4
    let spline = NotAKnot::new(s_y);
    let n_fine = (n_in - 1) * OVERSAMPLING;
    let mut f = Vec::with_capacity(n_fine + 1);
    let mut s = Vec::with_capacity(n_fine + 1);
    f.push(0.0);
    s.push(0.0);
    for j in 1..=n_fine {
        let u = j as f64 / OVERSAMPLING as f64;
        s.push(spline.at(u));
        f.push(j as f64 * df / OVERSAMPLING as f64);
    }
    let f_max = f[n_fine];
    let tau0 = 1.0 / f_max;
    let n = 1.0 / df / tau0 / 2.0;
    let mut ms: Vec<f64> = if base > 1.0 {
        let kmax = (n.ln() / base.ln()).floor().max(0.0) as i32;
        let mut v: Vec<f64> = (0..kmax).map(|k| base.powi(k).round_ties_even()).collect();
        v.push(n.round_ties_even());
        v
    } else {
        (1..n.ceil() as usize).map(|m| m as f64).collect()
    };
    ms.sort_by(f64::total_cmp);
    ms.dedup();
    let exponent = match kind {
        PsdKind::Adev => 1,
        PsdKind::Mdev => 2,
    };
    let h = f[1] - f[0];
    let taus: Vec<f64> = ms.iter().map(|m| m * tau0).collect();
    let devs = taus
        .iter()
        .map(|&tau| {
            let g: Vec<f64> = f
                .iter()
                .zip(&s)
                .map(|(&fk, &sk)| {
                    if fk == 0.0 {
                        return 0.0;
                    }
                    let a = std::f64::consts::PI * fk * tau;
                    let r = a.sin().powi(exponent + 1) / a.powi(exponent);
                    sk * r * r
                })
                .collect();
            (2.0 * simpson_uniform(&g, h)).sqrt()
        })
        .collect();
    (taus, devs)
}

/// Simpson's rule on equally spaced samples; with an even number of samples the last
/// interval is the parabola through the last three (Cartwright 2017, as scipy ≥ 1.11).
fn simpson_uniform(y: &[f64], h: f64) -> f64 {
    let n = y.len();
    match n {
        0 | 1 => 0.0,
        2 => 0.5 * h * (y[0] + y[1]),
        _ => {
            let odd_end = if n % 2 == 1 { n } else { n - 1 };
            let mut s = y[0] + y[odd_end - 1];
            for (i, v) in y.iter().enumerate().take(odd_end - 1).skip(1) {
                s += if i % 2 == 1 { 4.0 * v } else { 2.0 * v };
            }
            let mut total = s * h / 3.0;
            if n.is_multiple_of(2) {
                total += h * (5.0 * y[n - 1] + 8.0 * y[n - 2] - y[n - 3]) / 12.0;
            }
            total
        }
    }
}

/// The not-a-knot cubic spline through `(k, y[k])`, k = 0 … n−1 (unit spacing): second
/// derivatives `M` from `M_{k−1} + 4M_k + M_{k+1} = 6(y_{k−1} − 2y_k + y_{k+1})` with the
/// third derivative continuous at the second and the last-but-one knot, which gives
/// `6M_1 = r_1` and `6M_{n−2} = r_{n−2}` directly; the rest is tridiagonal (Thomas).
struct NotAKnot<'a> {
    y: &'a [f64],
    m2: Vec<f64>,
}

impl<'a> NotAKnot<'a> {
    fn new(y: &'a [f64]) -> Self {
        let n = y.len();
        let r = |k: usize| 6.0 * (y[k - 1] - 2.0 * y[k] + y[k + 1]);
        let mut m2 = vec![0.0; n];
        if n == 4 {
            // one cubic through all four points: M linear
            m2[1] = r(1) / 6.0;
            m2[2] = r(2) / 6.0;
        } else {
            m2[1] = r(1) / 6.0;
            m2[n - 2] = r(n - 2) / 6.0;
            // unknowns M_2 .. M_{n-3}: M_{k-1} + 4 M_k + M_{k+1} = r_k
            let lo = 2;
            let hi = n - 3;
            if hi >= lo {
                let len = hi - lo + 1;
                let mut c = vec![0.0; len];
                let mut d = vec![0.0; len];
                for j in 0..len {
                    let k = lo + j;
                    let mut rhs = r(k);
                    if k == lo {
                        rhs -= m2[1];
                    }
                    if k == hi {
                        rhs -= m2[n - 2];
                    }
                    let (b, a) = (4.0, if j == 0 { 0.0 } else { 1.0 });
                    let denom = b - a * if j == 0 { 0.0 } else { c[j - 1] };
                    c[j] = 1.0 / denom;
                    d[j] = (rhs - a * if j == 0 { 0.0 } else { d[j - 1] }) / denom;
                }
                for j in (0..len).rev() {
                    let next = if j + 1 < len { m2[lo + j + 1] } else { 0.0 };
                    m2[lo + j] = d[j] - if j + 1 < len { c[j] * next } else { 0.0 };
                }
            }
        }
        m2[0] = 2.0 * m2[1] - m2[2];
        m2[n - 1] = 2.0 * m2[n - 2] - m2[n - 3];
        NotAKnot { y, m2 }
    }

    fn at(&self, u: f64) -> f64 {
        let n = self.y.len();
        let k = (u.floor() as usize).min(n - 2);
        let t = u - k as f64;
        let (y0, y1, m0, m1) = (self.y[k], self.y[k + 1], self.m2[k], self.m2[k + 1]);
        let a = 1.0 - t;
        a * y0 + t * y1 + ((a * a * a - a) * m0 + (t * t * t - t) * m1) / 6.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_spline_reproduces_a_cubic_exactly() {
        let y: Vec<f64> = (0..9)
            .map(|k| {
                let x = k as f64;
                0.5 * x * x * x - 2.0 * x * x + x - 3.0
            })
            .collect();
        let s = NotAKnot::new(&y);
        for j in 0..=32 {
            let x = j as f64 / 4.0;
            let want = 0.5 * x * x * x - 2.0 * x * x + x - 3.0;
            assert!(
                (s.at(x) - want).abs() < 1e-9,
                "x={x}: {} vs {want}",
                s.at(x)
            );
        }
    }

    #[test]
    fn simpson_is_exact_on_cubics_with_either_parity() {
        for n in [5usize, 6, 9, 10] {
            let h = 0.1;
            let y: Vec<f64> = (0..n).map(|k| (k as f64 * h).powi(2)).collect();
            let x_end = (n - 1) as f64 * h;
            assert!((simpson_uniform(&y, h) - x_end.powi(3) / 3.0).abs() < 1e-12);
        }
    }

    #[test]
    fn white_rate_noise_gives_sqrt_h0_over_2tau() {
        // S_y = h0 (white FM): ADEV = sqrt(h0 / (2τ)), MDEV = sqrt(h0 / (4τ)) (SP 1065 Table 6)
        let h0 = 1e-24;
        let s = vec![h0; 10_001];
        let (taus, adev) = psd_to_allan(&s, 1.0, PsdKind::Adev, 2.0);
        let (_, mdev) = psd_to_allan(&s, 1.0, PsdKind::Mdev, 2.0);
        for k in 2..taus.len() - 2 {
            let a = (h0 / (2.0 * taus[k])).sqrt();
            let m = (h0 / (4.0 * taus[k])).sqrt();
            assert!(
                (adev[k] / a - 1.0).abs() < 0.02,
                "tau {} adev {} vs {a}",
                taus[k],
                adev[k]
            );
            assert!(
                (mdev[k] / m - 1.0).abs() < 0.05,
                "tau {} mdev {} vs {m}",
                taus[k],
                mdev[k]
            );
        }
    }
}
