//! Classic power-law noise generators of the time-and-frequency literature, behind the
//! Python package's allantools-compatible `noise` module and `Noise` class.

use crate::Rng;

/// Pink (flicker, 1/f) noise by the Voss–McCartney algorithm (allantools `noise.pink`):
/// `depth` rows of Gaussian values, row c replaced every 2^c samples (c = the number of
/// trailing zeros of the sample's index in its block), each output the rows' sum plus a
/// fresh Gaussian.
pub fn voss_pink(n: usize, depth: usize, seed: u64) -> Vec<f64> {
    let depth = depth.max(1);
    let mut rng = Rng::new(seed);
    let fresh = |rng: &mut Rng| -> Vec<f64> {
        let mut v = vec![0.0; depth];
        rng.fill_normal_ziggurat(&mut v);
        v
    };
    let mut values = fresh(&mut rng);
    let mut smooth = fresh(&mut rng);
    let mut source = fresh(&mut rng);
    let mut sum: f64 = values.iter().sum();
    let mut i = 0;
    let mut out = Vec::with_capacity(n);
    while out.len() < n {
        out.push(sum + smooth[i]);
        i += 1;
        if i == depth {
            i = 0;
            smooth = fresh(&mut rng);
            source = fresh(&mut rng);
            continue;
        }
        let c = (i.trailing_zeros() as usize).min(depth - 1);
        sum += source[i] - values[c];
        values[c] = source[i];
    }
    out
}

/// Power-law noise of PSD ∝ f^b by Kasdin & Walter's filter (Proc. IEEE FCS 1992, eq. 5;
/// allantools `Noise.generateNoise`): white Gaussian noise of variance `qd` convolved with
/// `h_0 = 1, h_k = h_{k−1}·(k − 1 − b/2)/k`, `nr` samples (b = 0 white, −1 flicker, −2 random
/// walk of the phase, …).
pub fn kasdin_power_law(nr: usize, qd: f64, b: f64, seed: u64) -> Vec<f64> {
    let mut rng = Rng::new(seed);
    let mut w = vec![0.0; nr];
    rng.fill_normal_ziggurat(&mut w);
    let sd = qd.max(0.0).sqrt();
    let mut h = vec![0.0; nr];
    if nr > 0 {
        h[0] = 1.0;
    }
    for k in 1..nr {
        h[k] = h[k - 1] * ((k as f64 - 1.0) - b / 2.0) / k as f64;
    }
    (0..nr)
        .map(|i| sd * (0..=i).map(|k| h[k] * w[i - k]).sum::<f64>())
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kasdin_with_b_minus_2_is_a_random_walk() {
        // b = −2: h_k = 1 for every k, the running sum of the white noise
        let x = kasdin_power_law(50, 4.0, -2.0, 9);
        let mut rng = Rng::new(9);
        let mut w = vec![0.0; 50];
        rng.fill_normal_ziggurat(&mut w);
        let mut acc = 0.0;
        for i in 0..50 {
            acc += 2.0 * w[i];
            assert!((x[i] - acc).abs() < 1e-12);
        }
    }

    #[test]
    fn pink_has_the_length_asked_and_is_seeded() {
        assert_eq!(voss_pink(1000, 80, 1).len(), 1000);
        assert_eq!(voss_pink(10, 4, 2), voss_pink(10, 4, 2));
    }
}
