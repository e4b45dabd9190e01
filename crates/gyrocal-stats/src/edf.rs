//! Equivalent degrees of freedom (EDF) of the variance estimators.
//!
//! * ADEV, OADEV, MDEV, TDEV, HDEV, OHDEV: Greenhall & Riley's combined algorithm,
//!   "Uncertainty of stability variances based on finite differences", PTTI 2003
//!   (Greenhall 2004, eqs. 7–13 and Tables 1–3), as used by Stable32.
//! * TOTDEV: SP 1065 Table 7, `edf = b·N/m - c`.
//! * MTOTDEV, TTOTDEV: SP 1065 Table 8, `edf = b·N/m - c`.
//! * HTOTDEV: the overlapping Hadamard EDF (the Hadamard total estimator has at least the
//!   degrees of freedom of OHDEV; used as a conservative stand-in, see `htotdev`).
//! * Theo1: Howe & Peppler 2003 / SP 1065 eq. 50, with r = 0.75·m.

use crate::Stat;

/// Generalized autocovariance of the continuous power-law process (Greenhall eq. 7).
fn sw(t: f64, alpha: i32) -> f64 {
    let t = t.abs();
    let tl = |p: i32| if t == 0.0 { 0.0 } else { t.powi(p) * t.ln() };
    match alpha {
        2 => -t,
        1 => tl(2),
        0 => t.powi(3),
        -1 => -tl(4),
        -2 => -t.powi(5),
        -3 => tl(6),
        -4 => t.powi(7),
        _ => f64::NAN,
    }
}

/// Greenhall eq. 8 (F = ∞ means an unfiltered, α+2 process).
fn sx(t: f64, f: f64, alpha: i32) -> f64 {
    if f.is_infinite() {
        return sw(t, alpha + 2);
    }
    f * f * (2.0 * sw(t, alpha) - sw(t - 1.0 / f, alpha) - sw(t + 1.0 / f, alpha))
}

/// Greenhall eq. 9: d-th difference covariance.
fn sz(t: f64, f: f64, alpha: i32, d: u32) -> f64 {
    let s = |u: f64| sx(u, f, alpha);
    match d {
        1 => 2.0 * s(t) - s(t - 1.0) - s(t + 1.0),
        2 => 6.0 * s(t) - 4.0 * s(t - 1.0) - 4.0 * s(t + 1.0) + s(t - 2.0) + s(t + 2.0),
        3 => {
            20.0 * s(t) - 15.0 * s(t - 1.0) - 15.0 * s(t + 1.0)
                + 6.0 * s(t - 2.0)
                + 6.0 * s(t + 2.0)
                - s(t - 3.0)
                - s(t + 3.0)
        }
        _ => f64::NAN,
    }
}

/// Greenhall eq. 10.
fn basic_sum(j: f64, m_terms: f64, s: f64, f: f64, alpha: i32, d: u32) -> f64 {
    let mut sum =
        sz(0.0, f, alpha, d).powi(2) + (1.0 - j / m_terms) * sz(j / s, f, alpha, d).powi(2);
    let mut k = 1.0;
    while k < j {
        sum += 2.0 * (1.0 - k / m_terms) * sz(k / s, f, alpha, d).powi(2);
        k += 1.0;
    }
    sum
}

/// Greenhall Table 1 (modified variances): (a0, a1) by α (row) and d (column).
fn table1(alpha: i32, d: u32) -> Option<(f64, f64)> {
    let t: [[(f64, f64); 3]; 7] = [
        [
            (2.0 / 3.0, 1.0 / 3.0),
            (7.0 / 9.0, 0.5),
            (22.0 / 25.0, 2.0 / 3.0),
        ],
        [(0.840, 0.345), (0.997, 0.616), (1.141, 0.843)],
        [(1.079, 0.368), (1.033, 0.607), (1.184, 0.848)],
        [(f64::NAN, f64::NAN), (1.048, 0.534), (1.180, 0.816)],
        [(f64::NAN, f64::NAN), (1.302, 0.535), (1.175, 0.777)],
        [(f64::NAN, f64::NAN), (f64::NAN, f64::NAN), (1.194, 0.703)],
        [(f64::NAN, f64::NAN), (f64::NAN, f64::NAN), (1.489, 0.702)],
    ];
    pick(&t, alpha, d)
}

/// Greenhall Table 2 (unmodified variances).
fn table2(alpha: i32, d: u32) -> Option<(f64, f64)> {
    let t: [[(f64, f64); 3]; 7] = [
        [(1.5, 0.5), (35.0 / 18.0, 1.0), (231.0 / 100.0, 1.5)],
        [(78.6, 25.2), (790.0, 410.0), (9950.0, 6520.0)],
        [
            (2.0 / 3.0, 1.0 / 6.0),
            (2.0 / 3.0, 1.0 / 3.0),
            (7.0 / 9.0, 0.5),
        ],
        [(f64::NAN, f64::NAN), (0.852, 0.375), (0.997, 0.617)],
        [(f64::NAN, f64::NAN), (1.079, 0.368), (1.033, 0.607)],
        [(f64::NAN, f64::NAN), (f64::NAN, f64::NAN), (1.053, 0.553)],
        [(f64::NAN, f64::NAN), (f64::NAN, f64::NAN), (1.302, 0.535)],
    ];
    pick(&t, alpha, d)
}

/// Greenhall Table 3 (flicker PM log factor), α = 1 only.
fn table3(d: u32) -> Option<(f64, f64)> {
    [(6.0, 4.0), (15.23, 12.0), (47.8, 40.0)]
        .get(d.checked_sub(1)? as usize)
        .copied()
}

fn pick(t: &[[(f64, f64); 3]; 7], alpha: i32, d: u32) -> Option<(f64, f64)> {
    let row = usize::try_from(2 - alpha).ok()?;
    let col = usize::try_from(d.checked_sub(1)?).ok()?;
    let v = *t.get(row)?.get(col)?;
    v.0.is_finite().then_some(v)
}

fn binom(n: u32, k: u32) -> f64 {
    (0..k).fold(1.0, |acc, i| acc * (n - i) as f64 / (i + 1) as f64)
}

/// Greenhall–Riley combined EDF for a variance based on d-th differences.
///
/// `n_phase` is the number of phase samples, `m` the averaging factor; `overlapping` selects
/// stride τ0 (else τ); `modified` selects MVAR-type prefiltering. `None` where the
/// algorithm is undefined (α + 2d ≤ 1, too few points).
pub fn greenhall(
    alpha: i32,
    d: u32,
    m: usize,
    n_phase: usize,
    overlapping: bool,
    modified: bool,
) -> Option<f64> {
    if alpha + 2 * d as i32 <= 1 || m == 0 {
        return None;
    }
    let mf = m as f64;
    let f = if modified { 1.0 } else { mf };
    let s = if overlapping { mf } else { 1.0 };
    let l = mf / f + mf * d as f64;
    let n = n_phase as f64;
    if n < l {
        return None;
    }
    let m_terms = 1.0 + (s * (n - l) / mf).floor();
    let j = m_terms.min((d as f64 + 1.0) * s);
    let j_max = 100.0;
    let r = m_terms / s;
    let df = d as f64;
    let inv = if modified {
        if j <= j_max {
            basic_sum(j, m_terms, s, 1.0, alpha, d) / (sz(0.0, 1.0, alpha, d).powi(2) * m_terms)
        } else if r > df + 1.0 {
            let (a0, a1) = table1(alpha, d)?;
            (a0 - a1 / r) / r
        } else {
            let mp = j_max / r;
            basic_sum(j_max, j_max, mp, 1.0, alpha, d) / (sz(0.0, 1.0, alpha, d).powi(2) * j_max)
        }
    } else if alpha <= 0 {
        if j <= j_max {
            let mp = if mf * (df + 1.0) <= j_max {
                mf
            } else {
                f64::INFINITY
            };
            basic_sum(j, m_terms, s, mp, alpha, d) / (sz(0.0, mp, alpha, d).powi(2) * m_terms)
        } else if r > df + 1.0 {
            let (a0, a1) = table2(alpha, d)?;
            (a0 - a1 / r) / r
        } else {
            let mp = j_max / r;
            basic_sum(j_max, j_max, mp, f64::INFINITY, alpha, d)
                / (sz(0.0, f64::INFINITY, alpha, d).powi(2) * j_max)
        }
    } else if alpha == 1 {
        if j <= j_max {
            basic_sum(j, m_terms, s, mf, 1, d) / (sz(0.0, mf, 1, d).powi(2) * m_terms)
        } else if r > df + 1.0 {
            let (a0, a1) = table2(1, d)?;
            let (b0, b1) = table3(d)?;
            (a0 - a1 / r) / ((b0 + b1 * mf.ln()).powi(2) * r)
        } else {
            let mp = j_max / r;
            let (b0, b1) = table3(d)?;
            basic_sum(j_max, j_max, mp, mp, 1, d) / ((b0 + b1 * mf.ln()).powi(2) * j_max)
        }
    } else if alpha == 2 {
        let k = r.ceil();
        if k <= df {
            let mut sum = 0.0;
            let mut kk = 1.0;
            while kk < k {
                sum += (1.0 - kk / r) * binom(2 * d, d - kk as u32).powi(2);
                kk += 1.0;
            }
            (1.0 + 2.0 * sum / binom(2 * d, d).powi(2)) / m_terms
        } else {
            let a0 = binom(4 * d, 2 * d) / binom(2 * d, d).powi(2);
            let a1 = df / 2.0;
            (a0 - a1 / r) / m_terms
        }
    } else {
        return None;
    };
    let edf = 1.0 / inv;
    (edf.is_finite() && edf > 0.0).then_some(edf)
}

/// TOTDEV EDF, SP 1065 Table 7: `b·N/m - c` for α = 0, -1, -2 (N phase points). For the
/// phase noises (α = 1, 2), where Table 7 gives nothing, the OADEV Greenhall EDF is used.
pub fn totdev(alpha: i32, m: usize, n_phase: usize) -> Option<f64> {
    let (b, c) = match alpha {
        0 => (1.50, 0.0),
        -1 => (1.17, 0.22),
        -2 => (0.93, 0.36),
        _ => return greenhall(alpha, 2, m, n_phase, true, false),
    };
    positive(b * n_phase as f64 / m as f64 - c)
}

/// MTOTDEV / TTOTDEV EDF, SP 1065 Table 8: `b·N/m - c`, α = 2 … -2.
pub fn mtotdev(alpha: i32, m: usize, n_phase: usize) -> Option<f64> {
    let (b, c) = match alpha {
        2 => (1.90, 2.1),
        1 => (1.20, 1.40),
        0 => (1.10, 1.2),
        -1 => (0.85, 0.50),
        -2 => (0.75, 0.31),
        _ => return None,
    };
    positive(b * n_phase as f64 / m as f64 - c)
}

/// Theo1 EDF (Howe & Peppler 2003; SP 1065 eq. 50) with r = 0.75·m, N phase points.
pub fn theo1(alpha: i32, m: usize, n_phase: usize) -> Option<f64> {
    let n = n_phase as f64;
    let t = 0.75 * m as f64;
    let edf = match alpha {
        2 => (0.86 * (n + 1.0) * (n - 4.0 * t / 3.0)) / (n - t) * (t / (t + 1.14)),
        1 => {
            (4.798 * n * n - 6.374 * n * t + 12.387 * t) / ((t + 36.6).sqrt() * (n - t))
                * (t / (t + 0.3))
        }
        0 => ((4.1 * n + 0.8) / t - (3.1 * n + 6.5) / n) * (t.powf(1.5) / (t.powf(1.5) + 5.2)),
        -1 => (2.0 * n * n - 1.3 * n * t - 3.5 * t) / (n * t) * (t.powi(3) / (t.powi(3) + 2.3)),
        -2 => {
            let a = 4.4 * n;
            (a - 2.0) / (2.9 * t)
                * (((a - 1.0).powi(2) - 8.6 * t * (a - 1.0) + 11.4 * t * t) / (a - 3.0).powi(2))
        }
        _ => return None,
    };
    positive(edf)
}

/// The "simple" EDF approximations of Stable32 for the overlapping Allan variance (Riley,
/// "Confidence intervals and bias corrections for the Stable32 variance functions", 2000,
/// Table 2; allantools `edf_simple`), N phase points, averaging factor m:
///
/// * α = 2: `(N+1)(N−2m) / (2(N−m))`
/// * α = 1: `exp(sqrt(ln((N−1)/(2m)) · ln((2m+1)(N−1)/4)))`
/// * α = 0: `(3(N−1)/(2m) − 2(N−2)/N) · 4m²/(4m²+5)`
/// * α = −1: `2(N−2)/(2.3N−4.9)` at m = 1, else `5N²/(4m(N+3m))`
/// * α = −2: `(N−2)/(m(N−3)²) · ((N−1)² − 3m(N−1) + 4m²)`
///
/// Any other α (or none): N − 1, as allantools.
pub fn simple(alpha: Option<i32>, m: usize, n_phase: usize) -> f64 {
    let n = n_phase as f64;
    let m = m as f64;
    match alpha {
        Some(2) => (n + 1.0) * (n - 2.0 * m) / (2.0 * (n - m)),
        Some(1) => {
            let a = (n - 1.0) / (2.0 * m);
            let b = (2.0 * m + 1.0) * (n - 1.0) / 4.0;
            (a.ln() * b.ln()).sqrt().exp()
        }
        Some(0) => {
            (3.0 * (n - 1.0) / (2.0 * m) - 2.0 * (n - 2.0) / n)
                * (4.0 * m * m / (4.0 * m * m + 5.0))
        }
        Some(-1) if m == 1.0 => 2.0 * (n - 2.0) / (2.3 * n - 4.9),
        Some(-1) => 5.0 * n * n / (4.0 * m * (n + 3.0 * m)),
        Some(-2) => {
            (n - 2.0) / (m * (n - 3.0).powi(2))
                * ((n - 1.0).powi(2) - 3.0 * m * (n - 1.0) + 4.0 * m * m)
        }
        _ => n - 1.0,
    }
}

fn positive(v: f64) -> Option<f64> {
    (v.is_finite() && v > 0.0).then_some(v)
}

/// EDF of `stat` at averaging factor `m` on `n_phase` phase points for noise type `alpha`.
/// `None` for MTIE and TIE rms (no interval) and where the formulas are undefined.
pub fn edf(stat: Stat, alpha: i32, m: usize, n_phase: usize) -> Option<f64> {
    match stat {
        Stat::Adev => greenhall(alpha, 2, m, n_phase, false, false),
        Stat::Oadev => greenhall(alpha, 2, m, n_phase, true, false),
        Stat::Mdev | Stat::Tdev => greenhall(alpha, 2, m, n_phase, true, true),
        Stat::Hdev => greenhall(alpha, 3, m, n_phase, false, false),
        Stat::Ohdev | Stat::Htotdev => greenhall(alpha, 3, m, n_phase, true, false),
        Stat::Totdev => totdev(alpha, m, n_phase),
        Stat::Mtotdev | Stat::Ttotdev => mtotdev(alpha, m, n_phase),
        Stat::Theo1 => theo1(alpha, m, n_phase),
        // no EDF for PDEV in allantools 2024.6, and none implemented here yet
        Stat::Pdev | Stat::Mtie | Stat::Tierms => None,
    }
}
