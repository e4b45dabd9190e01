//! NBS14 published values (Riley / SP 1065), gyrocal's noise identification against
//! Stable32's, and each fast estimator against a slow, obviously-correct formula on
//! seeded random data.

mod common;
use common::*;
use gyrocal_stats::{deviations, identify, rate_to_phase, Stat};

fn nbs14_sets() -> Vec<(&'static str, Vec<f64>)> {
    vec![
        ("10pt", read_column("nbs14/nbs14_10pt_phase.txt")),
        (
            "1000pt",
            rate_to_phase(&read_column("nbs14/nbs14_1000pt_freq.txt"), 1.0),
        ),
    ]
}

#[test]
fn nbs14_published_values() {
    let text = std::fs::read_to_string(refdata("nbs14/nbs14_expected.csv")).unwrap();
    let sets = nbs14_sets();
    let mut checked = 0;
    for line in text
        .lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
    {
        let f: Vec<&str> = line.splitn(5, ',').collect();
        let (set, stat, tau, want, note) = (
            f[0],
            f[1],
            f[2].parse::<f64>().unwrap(),
            f[3].parse::<f64>().unwrap(),
            f[4],
        );
        let Ok(stat) = stat.parse::<Stat>() else {
            continue;
        }; // stdev_sample: not a gyrocal statistic
           // published HTOTDEV values are bias-corrected; gyrocal's (as allantools') are not
        if stat == Stat::Htotdev && note.contains("bias") && tau > 1.0 {
            continue;
        }
        let phase = &sets.iter().find(|(n, _)| *n == set).unwrap().1;
        let m = tau.round() as usize;
        let p = deviations(stat, phase, 1.0, &[m]);
        assert_eq!(p.len(), 1, "{line}");
        // the expected values carry 4 to 7 significant digits
        let digits = f[3]
            .trim_start_matches('-')
            .split(['e', 'E'])
            .next()
            .unwrap()
            .replace('.', "")
            .trim_start_matches('0')
            .len();
        let tol = 0.6 * 10f64.powi(1 - digits as i32);
        let got = if stat == Stat::Htotdev && note.contains("sqrt(0.995)") {
            p[0].dev / 0.995f64.sqrt()
        } else {
            p[0].dev
        };
        assert!(
            rel_err(got, want) < tol.max(1e-7),
            "{line}: got {got:e} (rel {:e})",
            rel_err(got, want)
        );
        checked += 1;
    }
    assert!(checked >= 40, "checked {checked}");
}

/// Stable32's noise type at each τ of the tables with CIs, against gyrocal's own
/// identification (lag-1 ACF where ≥ 30 points remain, else B1/R(n)).
#[test]
fn noise_identification_agrees_with_stable32() {
    let ocxo: Vec<f64> = read_column("ocxo/ocxo_frequency.txt")
        .iter()
        .map(|f| (f - 1e7) / 1e7)
        .collect();
    let ocxo = rate_to_phase(&ocxo, 1.0);
    let gps = read_column("gps/gps_1pps_phase_data.txt.gz");
    let tic = read_column("keysight53230a_tic/tic_phase.txt");
    let pd = read_column("phasedat/PHASE.DAT");
    let cases: Vec<(&[f64], &str, u32)> = vec![
        (&ocxo, "ocxo/oadev_octave.txt", 2),
        (&ocxo, "ocxo/mdev_octave.txt", 2),
        (&ocxo, "ocxo/hdev_octave.txt", 3),
        (&ocxo, "ocxo/ohdev_octave.txt", 3),
        (&gps, "gps/stable32_OADEV_octave.txt", 2),
        (&gps, "gps/stable32_HDEV_octave.txt", 3),
        (&tic, "keysight53230a_tic/tic_oadev.txt", 2),
        (&tic, "keysight53230a_tic/tic_hdev.txt", 3),
        (&pd, "phasedat/phase_dat_oadev_octave.txt", 2),
    ];
    let cases_for_rows = cases.clone();
    let (mut acf_total, mut acf_agree, mut other_total, mut other_agree) = (0, 0, 0, 0);
    let mut disagreements = Vec::new();
    for (phase, table, dmax) in cases {
        for r in read_table(table) {
            let Some(alpha) = r.alpha else { continue };
            let Some(nid) = identify(phase, 1.0, r.af, dmax) else {
                continue;
            };
            let acf = phase.len() / r.af >= 30;
            let ok = nid.alpha == alpha;
            if acf {
                acf_total += 1;
                acf_agree += ok as usize;
            } else {
                other_total += 1;
                other_agree += ok as usize;
            }
            if !ok {
                disagreements.push(format!(
                    "{table} AF={} gyrocal {} Stable32 {alpha} ({:?}, {:.2})",
                    r.af, nid.alpha, nid.method, nid.alpha_float
                ));
            }
        }
    }
    eprintln!("lag-1 ACF: {acf_agree}/{acf_total} agree; B1/R(n): {other_agree}/{other_total}");
    for d in &disagreements {
        eprintln!("  {d}");
    }
    // what `analyze` reports where few points remain: B1, overruled where the measured
    // slope contradicts it; no reported type may be contradicted by the curve
    let (mut rows_total, mut rows_agree, mut overruled) = (0, 0, 0);
    for (phase, table, _) in &cases_for_rows {
        let t = read_table(table);
        let stat: Stat = table
            .rsplit('/')
            .next()
            .and_then(|f| {
                ["oadev", "mdev", "ohdev", "hdev"]
                    .into_iter()
                    .find(|s| f.to_lowercase().contains(s))
            })
            .and_then(|s| s.parse().ok())
            .unwrap();
        let ms: Vec<usize> = t.iter().map(|r| r.af).collect();
        let rows = gyrocal_stats::analyze(stat, phase, 1.0, &ms, 0.683);
        let taus: Vec<f64> = rows.iter().map(|r| r.tau_s).collect();
        let devs: Vec<f64> = rows.iter().map(|r| r.dev).collect();
        for (k, (r, row)) in t.iter().zip(&rows).enumerate() {
            let (Some(alpha), Some(nid)) = (r.alpha, row.noise) else {
                continue;
            };
            if phase.len() / r.af >= 30 {
                continue;
            }
            rows_total += 1;
            rows_agree += (nid.alpha == alpha) as usize;
            if nid.alpha != alpha {
                let (a, b) = (k.saturating_sub(1), (k + 1).min(taus.len() - 1));
                let measured = (devs[b] / devs[a]).ln() / (taus[b] / taus[a]).ln();
                eprintln!(
                    "  {table} AF={}: gyrocal {} ({:?}), Stable32 {alpha} implying slope {:.2}, measured {measured:.2}",
                    r.af,
                    nid.alpha,
                    nid.method,
                    gyrocal_stats::noise_id::dev_slope(stat, alpha).unwrap_or(f64::NAN)
                );
            }
            overruled += (nid.method == gyrocal_stats::NoiseIdMethod::Slope) as usize;
            let (a, b) = (k.saturating_sub(1), (k + 1).min(taus.len() - 1));
            let measured = (devs[b] / devs[a]).ln() / (taus[b] / taus[a]).ln();
            let implied = gyrocal_stats::noise_id::dev_slope(stat, nid.alpha).unwrap();
            // the reported type is within the tolerance of the measured slope, or no type
            // is nearer (a slope steeper than any type's)
            let nearest = (-4..=2)
                .filter_map(|a| gyrocal_stats::noise_id::dev_slope(stat, a))
                .map(|s| (s - measured).abs())
                .fold(f64::INFINITY, f64::min);
            assert!(
                (measured - implied).abs()
                    <= (gyrocal_stats::noise_id::SLOPE_CONTRADICTION + 1e-12).max(nearest + 1e-12),
                "{table} AF={}: reported type {} implies slope {implied}, the curve has {measured}",
                r.af,
                nid.alpha
            );
        }
    }
    eprintln!("rows with fewer than 30 points: {rows_agree}/{rows_total} agree with Stable32, {overruled} B1 types overruled by the slope");
    assert!(rows_total >= 20);
    assert!(
        rows_agree >= 18,
        "{rows_agree}/{rows_total} agree with Stable32"
    );
    assert!(acf_total >= 50);
    // the ACF method is deterministic: it must agree wherever its estimate is not on a
    // rounding boundary (Stable32 rounds the same quantity)
    assert!(acf_agree * 100 >= acf_total * 95, "{acf_agree}/{acf_total}");
}

/// The lag-1 ACF at long τ on the Cs 5071A log (556 990 s of phase; every 1000th value is
/// shipped, which holds every point the ACF reads at τ ≥ 1000 s): Stable32's type at every
/// τ of its decade tables with at least 30 points. At τ = 10⁴ s (56 points) a quadratic
/// removed first makes the random walk read as white phase noise, as allantools has it;
/// Stable32, the curve's slope (−0.55) and gyrocal read white rate noise.
#[test]
fn long_tau_noise_identification_on_the_cs5071a_log() {
    use gyrocal_stats::noise_id::{acf_detail_with, acf_noise_id, Trend};
    let every = 1000;
    let x = read_column("cs5071a/5071A_phase_every1000.txt");
    assert_eq!(x.len(), 557);
    let mut checked = 0;
    for (table, dmax) in [
        ("adev", 2),
        ("oadev", 2),
        ("mdev", 2),
        ("hdev", 3),
        ("ohdev", 3),
    ] {
        for r in read_table(&format!("cs5071a/{table}_decade.txt")) {
            if r.af < every || x.len().div_ceil(r.af / every) < 30 {
                continue;
            }
            let m = r.af / every;
            let got = acf_noise_id(&x, m, dmax).expect("30 points or more");
            assert_eq!(Some(got.alpha), r.alpha, "{table} AF {}", r.af);
            checked += 1;
        }
    }
    assert_eq!(checked, 20);
    let detrended = acf_detail_with(&x, 10, true, 0, 2, Trend::Removed).unwrap();
    let kept = acf_detail_with(&x, 10, true, 0, 2, Trend::Kept).unwrap();
    assert_eq!((detrended.alpha, detrended.d), (2, 0), "{detrended:?}");
    assert_eq!(kept.alpha, 0, "{kept:?}");
}

// ---- naive reference formulas ------------------------------------------------------

fn random_phase(seed: u64, n: usize, walk: bool) -> Vec<f64> {
    let mut g = gyrocal_testkit::Rng::new(seed);
    let mut acc = 0.0;
    (0..n)
        .map(|_| {
            let v = g.normal();
            if walk {
                acc += v;
                acc
            } else {
                v
            }
        })
        .collect()
}

/// MDEV straight from SP 1065 eq. 14.
fn mdev_naive(x: &[f64], tau0: f64, m: usize) -> f64 {
    let n = x.len();
    let mut s = 0.0;
    let terms = n - 3 * m + 1;
    for j in 0..terms {
        let mut inner = 0.0;
        for i in j..j + m {
            inner += x[i + 2 * m] - 2.0 * x[i + m] + x[i];
        }
        s += inner * inner;
    }
    let tau = m as f64 * tau0;
    (s / (2.0 * (m * m) as f64 * tau * tau * terms as f64)).sqrt()
}

/// The half-average trend of a 3m-point subsequence (SP 1065 section 5.2.12), removed,
/// and the result extended by uninverted even reflection to 9m points.
fn detrended_reflection(xs: &[f64], m: usize) -> Vec<f64> {
    let h1 = 3 * m / 2;
    let h2 = (3 * m).div_ceil(2);
    let m1: f64 = xs[..h1].iter().sum::<f64>() / h1 as f64;
    let m2: f64 = xs[h2..].iter().sum::<f64>() / (3 * m - h2) as f64;
    let dist = if (3 * m) % 2 == 1 {
        0.5 * (3 * m - 1) as f64 + 1.0
    } else {
        1.5 * m as f64
    };
    let slope = (m2 - m1) / dist;
    let x0: Vec<f64> = xs
        .iter()
        .enumerate()
        .map(|(k, v)| v - slope * k as f64)
        .collect();
    let mut star: Vec<f64> = x0.iter().rev().copied().collect();
    star.extend(&x0);
    star.extend(x0.iter().rev());
    star
}

/// `Σ_j z_j²` over the 6m second differences of m-point means of a 9m-point sequence.
fn second_differences_of_means(star: &[f64], m: usize) -> f64 {
    let mean = |a: usize| star[a..a + m].iter().sum::<f64>() / m as f64;
    (0..6 * m)
        .map(|j| (mean(j) - 2.0 * mean(j + m) + mean(j + 2 * m)).powi(2))
        .sum()
}

/// MTOTDEV straight from SP 1065 eq. 27, with an explicit 9m array and explicit means.
fn mtotdev_naive(x: &[f64], tau0: f64, m: usize) -> f64 {
    let n = x.len();
    let mut total = 0.0;
    for i in 0..=n - 3 * m {
        let star = detrended_reflection(&x[i..i + 3 * m], m);
        total += second_differences_of_means(&star, m) / (6.0 * m as f64);
    }
    let tau = m as f64 * tau0;
    (total / (2.0 * tau * tau * (n - 3 * m + 1) as f64)).sqrt()
}

/// HTOTDEV straight from SP 1065 eq. 29 on the rate `y = Δx/τ0`, m ≥ 2 (at m = 1 it is
/// the overlapping Hadamard deviation).
fn htotdev_naive(x: &[f64], tau0: f64, m: usize) -> f64 {
    let y: Vec<f64> = x.windows(2).map(|w| (w[1] - w[0]) / tau0).collect();
    let n = y.len();
    let mut total = 0.0;
    for i in 0..=n - 3 * m {
        let star = detrended_reflection(&y[i..i + 3 * m], m);
        total += second_differences_of_means(&star, m) / (6.0 * m as f64) / 6.0;
    }
    (total / (n - 3 * m + 1) as f64).sqrt()
}

/// PDEV straight from its definition (allantools 2024.6 `calc_pdev_phase`), m ≥ 2.
fn pdev_naive(x: &[f64], tau0: f64, m: usize) -> f64 {
    let terms = x.len() - 2 * m;
    let a = (m as f64 - 1.0) / 2.0;
    let s: f64 = (0..terms)
        .map(|i| {
            (0..m)
                .map(|k| (a - k as f64) * (x[i + k] - x[i + k + m]))
                .sum::<f64>()
                .powi(2)
        })
        .sum();
    let tau = m as f64 * tau0;
    (72.0 * s / (terms as f64 * (m as f64).powi(4) * tau * tau)).sqrt()
}

fn mtie_naive(x: &[f64], m: usize) -> f64 {
    (0..x.len() - m)
        .map(|i| {
            let w = &x[i..=i + m];
            w.iter().copied().fold(f64::MIN, f64::max) - w.iter().copied().fold(f64::MAX, f64::min)
        })
        .fold(0.0, f64::max)
}

/// TOTDEV with the reflected series built explicitly (SP 1065 eq. 25).
fn totdev_naive(x: &[f64], tau0: f64, m: usize) -> f64 {
    let n = x.len();
    let mut ext: Vec<f64> = (1..n - 1).rev().map(|j| 2.0 * x[0] - x[j]).collect();
    let off = ext.len();
    ext.extend(x);
    ext.extend((1..n - 1).map(|j| 2.0 * x[n - 1] - x[n - 1 - j]));
    let mut s = 0.0;
    for i in 1..n - 1 {
        let c = off + i;
        let v = ext[c - m] - 2.0 * ext[c] + ext[c + m];
        s += v * v;
    }
    let tau = m as f64 * tau0;
    (s / (2.0 * tau * tau * (n - 2) as f64)).sqrt()
}

#[test]
fn fast_estimators_equal_naive_formulas_on_random_data() {
    for seed in 1..=6u64 {
        for &(n, walk) in &[(97usize, false), (256, true), (301, false)] {
            let x = random_phase(seed * 31 + n as u64, n, walk);
            let tau0 = 0.1;
            for m in 1..=n / 4 {
                let check = |stat: Stat, want: f64| {
                    let got = deviations(stat, &x, 1.0 / tau0, &[m]);
                    if let Some(p) = got.first() {
                        assert!(
                            rel_err(p.dev, want) < 1e-9,
                            "seed {seed} n {n} m {m} {stat}: {} vs {want}",
                            p.dev
                        );
                    }
                };
                if 3 * m < n {
                    check(Stat::Mdev, mdev_naive(&x, tau0, m));
                }
                if 3 * m <= n && m <= 40 {
                    check(Stat::Mtotdev, mtotdev_naive(&x, tau0, m));
                }
                if m >= 2 && 3 * m < n && m <= 40 {
                    check(Stat::Htotdev, htotdev_naive(&x, tau0, m));
                }
                if m >= 2 && 2 * m < n {
                    check(Stat::Pdev, pdev_naive(&x, tau0, m));
                }
                if m % 2 == 0 && 2 * m <= n {
                    check(Stat::Theo1, theo1_naive(&x, tau0, m));
                }
                check(Stat::Mtie, mtie_naive(&x, m));
                check(Stat::Totdev, totdev_naive(&x, tau0, m));
            }
        }
    }
}

/// MTOTDEV, TTOTDEV and HTOTDEV at every kind of m (the direct sum below 8, one block of
/// the closed form, many blocks, one region longer than the data's remainder) against
/// the naive formulas, on a random walk riding on a large offset and a quadratic drift.
#[test]
fn total_family_equals_naive_formulas_at_long_tau() {
    let n = 1_501;
    let walk = random_phase(11, n, true);
    let x: Vec<f64> = walk
        .iter()
        .enumerate()
        .map(|(i, w)| 1e3 + 0.05 * w + 2e-9 * (i as f64).powi(2))
        .collect();
    let tau0 = 0.5;
    let ms = [2usize, 7, 8, 9, 31, 64, 100, 250, 499];
    for stat in [Stat::Mtotdev, Stat::Ttotdev, Stat::Htotdev] {
        let got = deviations(stat, &x, 1.0 / tau0, &ms);
        assert_eq!(got.len(), ms.len(), "{stat}");
        for (p, &m) in got.iter().zip(&ms) {
            let tau = m as f64 * tau0;
            let want = match stat {
                Stat::Mtotdev => mtotdev_naive(&x, tau0, m),
                Stat::Ttotdev => tau * mtotdev_naive(&x, tau0, m) / 3f64.sqrt(),
                _ => htotdev_naive(&x, tau0, m),
            };
            assert!(
                rel_err(p.dev, want) < 1e-9,
                "{stat} m {m}: {} vs {want} ({:e})",
                p.dev,
                rel_err(p.dev, want)
            );
        }
    }
}

/// `stat` of `x` at every m of `ms` within `tol` (relative) of `naive(m)`.
fn assert_naive(
    stat: Stat,
    x: &[f64],
    tau0: f64,
    ms: &[usize],
    tol: f64,
    naive: impl Fn(usize) -> f64,
) {
    let got = deviations(stat, x, 1.0 / tau0, ms);
    assert_eq!(got.len(), ms.len(), "{stat}");
    for (p, &m) in got.iter().zip(ms) {
        let want = naive(m);
        let rel = rel_err(p.dev, want);
        assert!(rel < tol, "{stat} m {m}: {} vs {want} ({rel:e})", p.dev);
    }
}

/// OADEV straight from SP 1065 eq. 11.
fn oadev_naive(x: &[f64], tau0: f64, m: usize) -> f64 {
    let terms = x.len() - 2 * m;
    let s: f64 = (0..terms)
        .map(|i| (x[i + 2 * m] - 2.0 * x[i + m] + x[i]).powi(2))
        .sum();
    let tau = m as f64 * tau0;
    (s / (2.0 * tau * tau * terms as f64)).sqrt()
}

/// The fast paths that only long series reach (MDEV's parallel recursions, the blocked
/// many-τ OADEV sweep, TOTDEV's unreflected middle) against the naive formulas, on a
/// random walk riding on a large offset and a quadratic drift, all τ in one call.
#[test]
fn long_series_fast_paths_equal_naive_formulas() {
    let n = 60_001;
    let walk = random_phase(7, n, true);
    let x: Vec<f64> = walk
        .iter()
        .enumerate()
        .map(|(i, w)| 1e3 + 0.05 * w + 2e-9 * (i as f64).powi(2))
        .collect();
    let tau0 = 0.01;
    let ms = [1usize, 2, 3, 5, 16, 61, 100, 1000, 4096, 9999, 20_000];
    for (stat, tol) in [
        (Stat::Mdev, 1e-9),
        (Stat::Oadev, 1e-11),
        (Stat::Totdev, 1e-11),
    ] {
        let got = deviations(stat, &x, 1.0 / tau0, &ms);
        let usable: Vec<usize> = ms
            .iter()
            .copied()
            .filter(|&m| stat != Stat::Mdev || 3 * m < n)
            .collect();
        assert_eq!(got.len(), usable.len(), "{stat}");
        for (p, &m) in got.iter().zip(&usable) {
            assert_eq!(p.m, m);
            let want = match stat {
                Stat::Mdev => mdev_naive(&x, tau0, m),
                Stat::Oadev => oadev_naive(&x, tau0, m),
                _ => totdev_naive(&x, tau0, m),
            };
            assert!(
                rel_err(p.dev, want) < tol,
                "{stat} m {m}: {} vs {want} ({:e})",
                p.dev,
                rel_err(p.dev, want)
            );
            // one τ at a time gives the same bits as many at once
            let single = deviations(stat, &x, 1.0 / tau0, &[m]);
            assert_eq!(single[0].dev.to_bits(), p.dev.to_bits(), "{stat} m {m}");
        }
    }
    // PDEV's sliding sums over many stretches (m from 2 to beyond the stretch length)
    for m in [2usize, 5, 64, 1000, 2047] {
        let got = deviations(Stat::Pdev, &x[..20_001], 1.0 / tau0, &[m]);
        let want = pdev_naive(&x[..20_001], tau0, m);
        assert!(
            rel_err(got[0].dev, want) < 1e-9,
            "pdev m {m}: {} vs {want} ({:e})",
            got[0].dev,
            rel_err(got[0].dev, want)
        );
    }
    // Theo1 from the direct sum to the FFT products over one and many stretches
    let even = [2usize, 16, 56, 58, 130, 1000, 4096, 20_000, 30_000];
    assert_naive(Stat::Theo1, &x, tau0, &even, 1e-9, |m| {
        theo1_naive(&x, tau0, m)
    });
    // TOTDEV beyond N/2, where the middle terms are reflected on both sides
    let big = [30_000usize, 30_001, 45_000, 59_999];
    assert_naive(Stat::Totdev, &x, tau0, &big, 1e-11, |m| {
        totdev_naive(&x, tau0, m)
    });
}
