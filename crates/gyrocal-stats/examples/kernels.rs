//! Per-kernel cost in nanoseconds per point, at several averaging factors: a benchmark
//! (never a test) for work on the hot loops; `benches/allan_vs_allantools.py` times the
//! whole `gyrocal allan` process against allantools.
//!
//!     cargo run --release -p gyrocal-stats --example kernels [N]
use std::time::Instant;

/// Best of five wall times, in seconds.
fn best(mut f: impl FnMut() -> f64) -> f64 {
    let mut t = f64::INFINITY;
    for _ in 0..5 {
        let t0 = Instant::now();
        std::hint::black_box(f());
        t = t.min(t0.elapsed().as_secs_f64());
    }
    t
}

fn main() {
    let n: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(1_000_000);
    // a random walk (white rate noise as phase), from a fixed LCG
    let mut s = 1u64;
    let mut acc = 0.0;
    let x: Vec<f64> = (0..n)
        .map(|_| {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            acc += (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
            acc
        })
        .collect();
    let rate: Vec<f64> = x.windows(2).map(|w| w[1] - w[0]).collect();
    let t = best(|| gyrocal_stats::rate_to_phase(&rate, 1.0)[n / 2]);
    println!("rate to phase: {:.3} ns/point", t / n as f64 * 1e9);
    let mdev = gyrocal_stats::Mdev::for_many(&x);
    println!(
        "{:>8} {:>12} {:>12} {:>12}",
        "m", "mdev ns/pt", "acf ns/pt", "oadev ns/pt"
    );
    for m in [1usize, 2, 4, 16, 64, 1024, n / 30] {
        let tm = best(|| mdev.at(1.0, m).0);
        let ta =
            best(|| gyrocal_stats::noise_id::acf_noise_id(&x, m, 2).map_or(0.0, |v| v.alpha_float));
        let to = best(|| gyrocal_stats::allan(&x, 1.0, m, 1).0);
        println!(
            "{m:>8} {:>12.3} {:>12.3} {:>12.3}",
            tm / (n - 3 * m) as f64 * 1e9,
            ta / (n / m) as f64 * 1e9,
            to / (n - 2 * m) as f64 * 1e9
        );
    }
    // every τ (`--taus all`, at most 2e5 points: N²/4 terms): the blocked OADEV sweep, in
    // ns per term on each core
    let all: Vec<usize> = (1..n.min(200_000) / 2).collect();
    let short = &x[..n.min(200_000)];
    let terms: usize = all.iter().map(|&m| short.len() - 2 * m).sum();
    let cores = std::thread::available_parallelism().map_or(1, |c| c.get());
    let t = best(|| gyrocal_stats::oadev_many(short, 1.0, &all)[0].0);
    println!(
        "OADEV at all {} tau: {:.1} ms, {:.3} ns/term/core",
        all.len(),
        t * 1e3,
        t / terms as f64 * 1e9 * cores as f64
    );
    let octave: Vec<usize> = (0..40)
        .map(|k| 1usize << k)
        .take_while(|&m| n / m >= 30)
        .collect();
    let t = best(|| {
        gyrocal_stats::noise_id::acf_many(&x, &octave, 2)[0].map_or(0.0, |v| v.alpha_float)
    });
    println!(
        "ACF noise ID at {} octave tau, shared sweeps: {:.3} ms",
        octave.len(),
        t * 1e3
    );
}
