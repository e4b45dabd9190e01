//! Streaming OADEV of integer counts equals the in-memory estimator.
use gyrocal_stats::stream::{oadev_counts, CountSource};
use gyrocal_stats::{analyze, averaging_factors, rate_to_phase, NoiseIdMethod, Stat, TauSpec};

struct Mem(Vec<i64>);
impl CountSource for Mem {
    fn len(&self) -> usize {
        self.0.len()
    }
    fn read(&self, start: usize, out: &mut [i64]) -> std::io::Result<usize> {
        let end = (start + out.len()).min(self.0.len());
        let n = end.saturating_sub(start);
        out[..n].copy_from_slice(&self.0[start..end]);
        Ok(n)
    }
}

fn counts(n: usize, seed: u64, walk: bool) -> Vec<i64> {
    let mut rng = gyrocal_testkit::Rng::new(seed);
    let mut w = 0.0f64;
    (0..n)
        .map(|_| {
            let u = rng.uniform() - 0.5;
            w += 0.02 * u;
            (300.0 * u + if walk { 50.0 * w } else { 0.0 } + 1234.0).round() as i64
        })
        .collect()
}

#[test]
fn streaming_equals_in_memory() {
    for (n, walk, rate) in [
        (100_000usize, false, 100.0),
        (70_001, true, 10.0),
        (5, false, 1.0),
    ] {
        let y = counts(n, n as u64, walk);
        let yf: Vec<f64> = y.iter().map(|&v| v as f64).collect();
        let phase = rate_to_phase(&yf, rate);
        let ms = averaging_factors(Stat::Oadev, &TauSpec::Octave, phase.len(), rate);
        let mem = analyze(Stat::Oadev, &phase, rate, &ms, 0.683);
        let st = oadev_counts(&Mem(y.clone()), rate, &ms, 0.683).unwrap();
        assert_eq!(st.len(), mem.len(), "n {n}");
        for (a, b) in st.iter().zip(&mem) {
            assert_eq!((a.m, a.n), (b.m, b.n));
            assert!(
                (a.dev / b.dev - 1.0).abs() < 1e-11,
                "n {n} m {}: {} vs {}",
                a.m,
                a.dev,
                b.dev
            );
            let (Some(na), Some(nb)) = (a.noise, b.noise) else {
                assert_eq!(a.noise.is_some(), b.noise.is_some(), "n {n} m {}", a.m);
                continue;
            };
            if nb.method == NoiseIdMethod::Acf {
                assert_eq!(na.alpha, nb.alpha, "n {n} m {}", a.m);
                assert!((na.alpha_float - nb.alpha_float).abs() < 1e-9);
                assert!((a.ci_low.unwrap() / b.ci_low.unwrap() - 1.0).abs() < 1e-11);
            } else if nb.alpha < 1 {
                // B1 without the R(n) split agrees wherever the noise is not phase noise
                assert_eq!(na.alpha, nb.alpha, "n {n} m {}", a.m);
            }
        }
    }
}
