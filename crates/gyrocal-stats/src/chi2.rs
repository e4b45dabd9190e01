//! Chi-square quantiles for confidence intervals, and the normal tail they lean on.
//!
//! The interval on a deviation `σ` with `ν` equivalent degrees of freedom at confidence
//! `c` is (NIST SP 1065 eq. 45):
//!
//! ```text
//! σ_low  = σ · sqrt(ν / χ²(1 - (1-c)/2, ν))
//! σ_high = σ · sqrt(ν / χ²((1-c)/2, ν))
//! ```
//!
//! `χ²(p, ν)` is the inverse of the regularized lower incomplete gamma function
//! `P(ν/2, x/2)`, evaluated here by Newton iteration safeguarded by bisection.

/// Natural log of the gamma function, Lanczos approximation (g = 7, n = 9),
/// relative accuracy about 1e-15 for `x > 0`.
pub fn ln_gamma(x: f64) -> f64 {
    const G: f64 = 7.0;
    const C: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        // Reflection: Γ(x)Γ(1-x) = π / sin(πx)
        let s = (std::f64::consts::PI * x).sin();
        return (std::f64::consts::PI / s).abs().ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let mut a = C[0];
    let t = x + G + 0.5;
    for (i, c) in C.iter().enumerate().skip(1) {
        a += c / (x + i as f64);
    }
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + a.ln()
}

/// Regularized lower incomplete gamma `P(a, x)`, by its series for `x < a + 1` and by the
/// Lentz continued fraction of `Q = 1 - P` otherwise (Abramowitz & Stegun 6.5.29, 6.5.31).
pub fn gamma_p(a: f64, x: f64) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    let ln_pre = a * x.ln() - x - ln_gamma(a);
    if x < a + 1.0 {
        let mut term = 1.0 / a;
        let mut sum = term;
        let mut n = a;
        for _ in 0..100_000 {
            n += 1.0;
            term *= x / n;
            sum += term;
            if term.abs() < sum.abs() * 1e-17 {
                break;
            }
        }
        (sum.ln() + ln_pre).exp().min(1.0)
    } else {
        let tiny = 1e-300;
        let mut b = x + 1.0 - a;
        let mut c = 1.0 / tiny;
        let mut d = 1.0 / b;
        let mut h = d;
        for i in 1..100_000 {
            let an = -(i as f64) * (i as f64 - a);
            b += 2.0;
            d = an * d + b;
            if d.abs() < tiny {
                d = tiny;
            }
            c = b + an / c;
            if c.abs() < tiny {
                c = tiny;
            }
            d = 1.0 / d;
            let delta = d * c;
            h *= delta;
            if (delta - 1.0).abs() < 1e-16 {
                break;
            }
        }
        (1.0 - (ln_pre.exp() * h)).max(0.0)
    }
}

/// Chi-square cumulative distribution `P(X ≤ x)` for `dof` degrees of freedom.
pub fn chi2_cdf(x: f64, dof: f64) -> f64 {
    gamma_p(0.5 * dof, 0.5 * x)
}

/// Chi-square quantile: the `x` with `chi2_cdf(x, dof) = p`, for `0 < p < 1`, `dof > 0`.
///
/// Returns NaN for arguments outside that domain.
pub fn chi2_ppf(p: f64, dof: f64) -> f64 {
    if !(p > 0.0 && p < 1.0 && dof > 0.0 && dof.is_finite()) {
        return f64::NAN;
    }
    // Bracket the root geometrically, then Newton steps safeguarded by bisection
    // (geometric while the bracket spans orders of magnitude).
    let f = |x: f64| chi2_cdf(x, dof) - p;
    // Wilson–Hilferty estimate: the bracket starts around it (within a few percent for
    // the degrees of freedom of long logs, where each CDF evaluation is the costly part)
    let z = normal_ppf(p);
    let h = 2.0 / (9.0 * dof);
    let wh = dof * (1.0 - h + z * h.sqrt()).powi(3);
    let k = 0.5 * dof;
    let ln_norm = k * 2f64.ln() + ln_gamma(k);
    let pdf = |x: f64| ((k - 1.0) * x.ln() - 0.5 * x - ln_norm).exp();
    if dof >= 10.0 && wh > 0.0 {
        // Wilson–Hilferty is within about 1e-3 here and Newton converges quadratically: a
        // step below 1e-8·x leaves an error near 1e-16·x, so that step is the last (each
        // step is one CDF evaluation); anything odd falls back to the bracket
        let mut x = wh;
        for _ in 0..8 {
            let next = x - f(x) / pdf(x);
            if !(next.is_finite() && next > 0.0) {
                break;
            }
            if (next - x).abs() <= 1e-8 * x {
                return next;
            }
            x = next;
        }
    }
    let guess = if wh > 0.0 { wh } else { dof.max(1.0) };
    let (mut lo, mut hi) = (0.95 * guess, 1.05 * guess);
    while f(lo) > 0.0 {
        lo *= 0.5;
        if lo < 1e-300 {
            return 0.0;
        }
    }
    while f(hi) < 0.0 {
        hi *= 2.0;
        if !hi.is_finite() {
            return f64::INFINITY;
        }
    }
    let mut x = if wh > lo && wh < hi {
        wh
    } else {
        (lo * hi).sqrt()
    };
    for _ in 0..300 {
        let fx = f(x);
        if fx == 0.0 {
            return x;
        }
        if fx < 0.0 {
            lo = x;
        } else {
            hi = x;
        }
        let mut next = x - fx / pdf(x);
        if !(next > lo && next < hi) {
            next = if hi / lo > 4.0 {
                (lo * hi).sqrt()
            } else {
                0.5 * (lo + hi)
            };
        }
        if (next - x).abs() <= 1e-15 * x.abs() || hi - lo <= 1e-15 * hi {
            return next;
        }
        x = next;
    }
    x
}

/// Natural log of the standard normal survival function `Q(z) = P(Z > z)`, accurate in
/// relative terms far into the upper tail, where `Q` itself underflows (z > 38).
///
/// Below `z = 3`, `Q(z) = ½·(1 ∓ P(½, z²/2))` for `z ≷ 0` (`erf(x) = P(½, x²)`, A&S 7.1.1
/// with 6.5.17); from `z = 3`, the continued fraction of Mills' ratio (A&S 26.2.14):
/// `Q(z) = φ(z) / (z + 1/(z + 2/(z + 3/(z + …))))`, evaluated from 80 terms back.
pub fn ln_normal_sf(z: f64) -> f64 {
    if z.is_nan() {
        return f64::NAN;
    }
    if z >= 3.0 {
        let mut t = z;
        for k in (1..=80).rev() {
            t = z + k as f64 / t;
        }
        -0.5 * z * z - 0.5 * (2.0 * std::f64::consts::PI).ln() - t.ln()
    } else {
        let p = gamma_p(0.5, 0.5 * z * z);
        if z >= 0.0 {
            (0.5 * (1.0 - p)).ln()
        } else {
            (0.5 * (1.0 + p)).ln()
        }
    }
}

/// Standard normal quantile (Acklam's rational approximation, relative error < 1.2e-9);
/// used only as a starting point.
pub fn normal_ppf(p: f64) -> f64 {
    const A: [f64; 6] = [
        -3.969_683_028_665_376e1,
        2.209_460_984_245_205e2,
        -2.759_285_104_469_687e2,
        1.383_577_518_672_69e2,
        -3.066_479_806_614_716e1,
        2.506_628_277_459_239,
    ];
    const B: [f64; 5] = [
        -5.447_609_879_822_406e1,
        1.615_858_368_580_409e2,
        -1.556_989_798_598_866e2,
        6.680_131_188_771_972e1,
        -1.328_068_155_288_572e1,
    ];
    const C: [f64; 6] = [
        -7.784_894_002_430_293e-3,
        -3.223_964_580_411_365e-1,
        -2.400_758_277_161_838,
        -2.549_732_539_343_734,
        4.374_664_141_464_968,
        2.938_163_982_698_783,
    ];
    const D: [f64; 4] = [
        7.784_695_709_041_462e-3,
        3.224_671_290_700_398e-1,
        2.445_134_137_142_996,
        3.754_408_661_907_416,
    ];
    let pl = 0.02425;
    if p < pl {
        let q = (-2.0 * p.ln()).sqrt();
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    } else if p <= 1.0 - pl {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    } else {
        let q = (-2.0 * (1.0 - p).ln()).sqrt();
        -(((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    }
}

/// The mean and variance of `ln(χ²_ν/ν)`: `ψ(ν/2) − ln(ν/2)` and `ψ′(ν/2)` (digamma and
/// trigamma; the log of a gamma variate, e.g. Johnson, Kotz & Balakrishnan, *Continuous
/// Univariate Distributions* 1, §17.8). An Allan variance estimate with EDF `ν` is
/// `σ²·χ²_ν/ν`, so these are the bias and variance of its log: `−1/ν` and `2/ν` for large
/// `ν`, and at `ν = 3` −0.369 and 0.935 (against −0.333 and 0.667). An infinite `ν`
/// gives `(0, 0)`.
pub fn ln_chi2_moments(dof: f64) -> (f64, f64) {
    if dof.is_infinite() {
        return (0.0, 0.0);
    }
    let mut x = 0.5 * dof;
    let (mut mean, mut var) = (-x.ln(), 0.0);
    // ψ(x) = ψ(x+1) − 1/x and ψ′(x) = ψ′(x+1) + 1/x² up to x ≥ 16, then the asymptotic
    // series (Abramowitz & Stegun 6.3.18, 6.4.12)
    while x < 16.0 {
        mean -= 1.0 / x;
        var += 1.0 / (x * x);
        x += 1.0;
    }
    let r = 1.0 / (x * x);
    mean += x.ln() - 0.5 / x - r * (1.0 / 12.0 - r * (1.0 / 120.0 - r * (1.0 / 252.0 - r / 240.0)));
    var += 1.0 / x + 0.5 * r + r / x * (1.0 / 6.0 - r * (1.0 / 30.0 - r * (1.0 / 42.0 - r / 30.0)));
    (mean, var)
}

#[cfg(test)]
mod tests {
    #[test]
    fn ln_chi2_moments_known_values() {
        // ν = 2: ψ(1) = −γ, ψ′(1) = π²/6; ν = 1: ψ(½) − ln ½ = −γ − ln 2, ψ′(½) = π²/2
        let g = 0.577_215_664_901_532_9;
        let pi2 = std::f64::consts::PI.powi(2);
        let (m, v) = super::ln_chi2_moments(2.0);
        assert!(
            (m + g).abs() < 1e-13 && (v - pi2 / 6.0).abs() < 1e-13,
            "{m} {v}"
        );
        let (m, v) = super::ln_chi2_moments(1.0);
        let want = -g - std::f64::consts::LN_2;
        assert!(
            (m - want).abs() < 1e-13 && (v - pi2 / 2.0).abs() < 1e-13,
            "{m} {v}"
        );
        // large ν: −1/ν − 1/(3ν²) and 2/ν + 2/ν² + 4/(3ν³)
        let (m, v) = super::ln_chi2_moments(1e4);
        assert!((m + 1e-4 + 1e-8 / 3.0).abs() < 1e-15, "{m}");
        assert!((v - 2e-4 - 2e-8 - 4e-12 / 3.0).abs() < 1e-15, "{v}");
        assert_eq!(super::ln_chi2_moments(f64::INFINITY), (0.0, 0.0));
    }

    use super::*;

    #[test]
    fn ln_gamma_known_values() {
        assert!((ln_gamma(1.0)).abs() < 1e-14);
        assert!((ln_gamma(5.0) - 24f64.ln()).abs() < 1e-13);
        assert!((ln_gamma(0.5) - std::f64::consts::PI.sqrt().ln()).abs() < 1e-13);
    }

    #[test]
    fn chi2_quantiles_match_tables() {
        // scipy.stats.chi2.ppf reference values
        let cases = [
            (0.1585, 1.0, 0.039_990_068_795_612_93),
            (0.8415, 1.0, 1.988_479_039_791_410_5),
            (0.025, 10.0, 3.246_972_780_236_841_3),
            (0.975, 10.0, 20.483_177_350_807_388),
            (0.5, 2.5, 1.873_847_767_780_879_1),
            (0.1585, 1000.0, 955.265_736_866_774_7),
        ];
        for (p, k, want) in cases {
            let got = chi2_ppf(p, k);
            assert!(
                ((got - want) / want).abs() < 1e-9,
                "p={p} k={k} got {got} want {want}"
            );
        }
    }

    #[test]
    fn ppf_inverts_cdf() {
        for &k in &[0.7, 1.0, 3.3, 17.0, 250.0, 1e5] {
            for &p in &[1e-6, 0.01, 0.1585, 0.5, 0.8415, 0.999] {
                let x = chi2_ppf(p, k);
                let got = chi2_cdf(x, k);
                assert!((got - p).abs() < 1e-9 * p, "k={k} p={p} x={x} cdf={got}");
            }
        }
    }

    #[test]
    fn ln_normal_sf_matches_reference_values() {
        // scipy.special.log_ndtr(-z)
        let cases = [
            (-5.0, -2.866_516_129_637_629_4e-7),
            (-1.0, -0.172_753_779_023_449_9),
            (0.0, -std::f64::consts::LN_2),
            (0.5, -1.175_911_761_593_618_8),
            (1.0, -1.841_021_645_009_263_4),
            (2.0, -3.783_184_333_682_032),
            (2.999_999, -6.607_722_938_412_159),
            (3.0, -6.607_726_221_510_35),
            (5.0, -15.064_998_393_988_727),
            (10.0, -53.231_285_150_512_48),
            (40.0, -804.608_442_013_753_9),
            (500.0, -125_007.133_550_631_6),
        ];
        for (z, want) in cases {
            let got = ln_normal_sf(z);
            assert!(
                ((got - want) / want).abs() < 1e-9,
                "z={z} got {got} want {want}"
            );
        }
    }
}
