//! The moving average against a naive mean, over every window 1..=256, and over long runs.
use gyrocal_filter::{MovingAverage, WindowError};

use gyrocal_testkit::Rng;

fn naive_mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

#[test]
fn every_window_matches_naive_mean_f64_and_i16() {
    let mut rng = Rng::new(42);
    let data_f: Vec<f64> = (0..700).map(|_| 1e3 * (rng.uniform() - 0.3)).collect();
    let data_i: Vec<i16> = (0..700)
        .map(|_| (rng.next_u64() % 65536) as u16 as i16)
        .collect();
    for window in 1..=256usize {
        let mut ff: MovingAverage<f64, 256> = MovingAverage::new(window).unwrap();
        let mut fi: MovingAverage<i16, 256> = MovingAverage::new(window).unwrap();
        for k in 0..data_f.len() {
            let lo = (k + 1).saturating_sub(window);
            let want = naive_mean(&data_f[lo..=k]);
            let got = ff.push(data_f[k]);
            assert!(
                (got - want).abs() <= 1e-12 * want.abs().max(1.0),
                "f64 window {window} k {k}: {got} vs {want}"
            );
            let ints: Vec<f64> = data_i[lo..=k].iter().map(|&v| f64::from(v)).collect();
            let want_i = naive_mean(&ints);
            let got_i = fi.push(data_i[k]);
            assert!(
                (got_i - want_i).abs() <= 1e-9,
                "i16 window {window} k {k}: {got_i} vs {want_i}"
            );
            assert_eq!(ff.len(), (k + 1).min(window));
        }
        assert!(ff.is_full());
    }
}

#[test]
fn output_while_filling_is_mean_so_far() {
    let mut f: MovingAverage<f32, 8> = MovingAverage::new(4).unwrap();
    assert_eq!(f.mean(), None);
    assert_eq!(f.push(2.0), 2.0);
    assert_eq!(f.push(4.0), 3.0);
    assert_eq!(f.push(6.0), 4.0);
    assert_eq!(f.push(8.0), 5.0);
    assert_eq!(f.push(10.0), 7.0);
    f.reset();
    assert!(f.is_empty());
    assert_eq!(f.push(-1.0), -1.0);
}

#[test]
fn bad_windows_are_errors() {
    assert_eq!(
        MovingAverage::<f32, 16>::new(0).unwrap_err(),
        WindowError {
            window: 0,
            capacity: 16
        }
    );
    assert!(MovingAverage::<f32, 16>::new(17).is_err());
    let mut f = MovingAverage::<i16, 16>::new(16).unwrap();
    assert!(f.set_window(20).is_err());
    assert!(f.set_window(3).is_ok());
    assert_eq!(f.window(), 3);
}

/// 2e7 float samples with a large offset and a large swing: a plain running sum drifts by
/// many ULPs; the re-summed one stays within rounding of the exact window mean.
#[test]
fn no_drift_over_long_float_runs() {
    let mut rng = Rng::new(7);
    const W: usize = 100;
    let mut f: MovingAverage<f32, W> = MovingAverage::new(W).unwrap();
    let mut plain = 0.0f32;
    let mut ring = [0.0f32; W];
    let mut last = [0.0f32; W];
    let n = 20_000_000usize;
    for k in 0..n {
        let x =
            (1000.0 + 500.0 * (rng.uniform() - 0.5) + if k % 2 == 0 { 1e4 } else { -1e4 }) as f32;
        f.push(x);
        plain += x - ring[k % W];
        ring[k % W] = x;
        last[k % W] = x;
    }
    let exact: f64 = last.iter().map(|&v| f64::from(v)).sum::<f64>() / W as f64;
    let got = f.mean().unwrap();
    assert!(
        (got - exact).abs() < 1e-9 * exact.abs(),
        "filter drifted: {got} vs {exact}"
    );
    // The naive running f32 sum is what the filter exists to avoid: show it really drifts.
    let naive = f64::from(plain) / W as f64;
    assert!((naive - exact).abs() > 1e3 * (got - exact).abs().max(1e-12));
}

/// Integer counts: exact after 5e7 full-scale samples.
#[test]
fn integer_accumulator_is_exact_forever() {
    let mut f: MovingAverage<i16, 256> = MovingAverage::new(256).unwrap();
    let mut rng = Rng::new(9);
    let mut last = [0i16; 256];
    for k in 0..50_000_000usize {
        let x = if rng.next_u64() & 1 == 0 {
            i16::MAX
        } else {
            i16::MIN
        };
        f.push(x);
        last[k % 256] = x;
    }
    let exact = last.iter().map(|&v| i64::from(v)).sum::<i64>() as f64 / 256.0;
    assert_eq!(f.mean().unwrap(), exact);
}
