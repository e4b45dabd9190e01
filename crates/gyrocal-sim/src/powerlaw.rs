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

/// Power-law noise of phase PSD ∝ f^b by Kasdin & Walter's filter (Proc. IEEE FCS 1992,
/// eq. 5; allantools `Noise.generateNoise`): white Gaussian noise of variance `qd`
/// convolved with `h_0 = 1, h_k = h_{k−1}·(k − 1 − b/2)/k`, `nr` samples (b = 0 white PM,
/// −1 flicker PM, −2 white FM, −3 flicker FM, −4 random-walk FM). The convolution is done
/// by FFT on 2·nr points (zero-padded, so it is the linear, causal one): O(nr log nr).
pub fn kasdin_power_law(nr: usize, qd: f64, b: f64, seed: u64) -> Vec<f64> {
    if nr == 0 {
        return Vec::new();
    }
    let mut rng = Rng::new(seed);
    let mut w = vec![0.0; nr];
    rng.fill_normal_ziggurat(&mut w);
    let sd = qd.max(0.0).sqrt();
    let mut h = vec![0.0; nr];
    h[0] = 1.0;
    for k in 1..nr {
        h[k] = h[k - 1] * ((k as f64 - 1.0) - b / 2.0) / k as f64;
    }
    causal_convolution(&w, &h)
        .into_iter()
        .map(|v| sd * v)
        .collect()
}

/// The first `a.len()` terms of the linear convolution of `a` and `b` (equal lengths),
/// `c_i = Σ_{k≤i} b_k a_{i−k}`, by FFT on 2n points.
fn causal_convolution(a: &[f64], b: &[f64]) -> Vec<f64> {
    use rustfft::num_complex::Complex64;
    let n = a.len();
    let len = 2 * n;
    let mut planner = rustfft::FftPlanner::<f64>::new();
    let fwd = planner.plan_fft_forward(len);
    let inv = planner.plan_fft_inverse(len);
    let pad = |v: &[f64]| -> Vec<Complex64> {
        let mut out = vec![Complex64::new(0.0, 0.0); len];
        for (o, &x) in out.iter_mut().zip(v) {
            o.re = x;
        }
        out
    };
    let (mut fa, mut fb) = (pad(a), pad(b));
    fwd.process(&mut fa);
    fwd.process(&mut fb);
    for (x, y) in fa.iter_mut().zip(&fb) {
        *x *= y;
    }
    inv.process(&mut fa);
    fa[..n].iter().map(|c| c.re / len as f64).collect()
}

/// The closed-form deviations of Kasdin & Walter noise of phase-PSD exponent `b` from
/// white noise of variance `qd` (allantools 2024.6's `Noise` methods): the PSD levels
/// `g_b = 2 qd (2π)^b τ0^(b+1)` (phase) and `h_a = 2 qd (2π)^a τ0^(a−1)`, a = b + 2
/// (frequency), and ADEV, MDEV from SP 1065 Table 6 (Dawkins et al. 2007 for flicker PM
/// with f_h = 1/(2τ0); Benkler 2015 Table 1 for MDEV of flicker FM).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KasdinTheory {
    /// Variance of the white noise the filter shapes.
    pub qd: f64,
    /// Phase-PSD exponent (0, −1, −2, −3, −4).
    pub b: i32,
}

impl KasdinTheory {
    /// Phase PSD level g_b.
    pub fn phase_psd(&self, tau0: f64) -> f64 {
        let b = f64::from(self.b);
        self.qd * 2.0 * (2.0 * std::f64::consts::PI).powf(b) * tau0.powf(b + 1.0)
    }

    /// Frequency PSD level h_a, a = b + 2.
    pub fn frequency_psd(&self, tau0: f64) -> f64 {
        let a = f64::from(self.b) + 2.0;
        self.qd * 2.0 * (2.0 * std::f64::consts::PI).powf(a) * tau0.powf(a - 1.0)
    }

    /// τ exponent of AVAR (`None` outside b = 0 … −4).
    pub fn c_avar(&self) -> Option<f64> {
        Some(match self.b {
            -4 => 1.0,
            -3 => 0.0,
            -2 => -1.0,
            -1 | 0 => -2.0,
            _ => return None,
        })
    }

    /// τ exponent of MVAR.
    pub fn c_mvar(&self) -> Option<f64> {
        Some(match self.b {
            -4 => 1.0,
            -3 => 0.0,
            -2 => -1.0,
            -1 => -2.0,
            0 => -3.0,
            _ => return None,
        })
    }

    /// `sqrt(coefficient · h_a)` of ADEV at τ (the coefficient of τ^c in AVAR/h_a).
    pub fn adev_prefactor(&self, tau0: f64, tau: f64) -> Option<f64> {
        use std::f64::consts::{LN_2, PI};
        let f_h = 0.5 / tau0;
        let coeff = match self.b {
            0 => 3.0 * f_h / (4.0 * PI * PI),
            -1 => {
                let gamma = 0.577_215_664_901_532_9;
                (3.0 * gamma - LN_2 + 3.0 * (2.0 * PI * f_h * tau).ln()) / (4.0 * PI * PI)
            }
            -2 => 0.5,
            -3 => 2.0 * LN_2,
            -4 => 2.0 * PI * PI / 3.0,
            _ => return None,
        };
        Some((coeff * self.frequency_psd(tau0)).sqrt())
    }

    /// `sqrt(coefficient · h_a)` of MDEV.
    pub fn mdev_prefactor(&self, tau0: f64) -> Option<f64> {
        use std::f64::consts::{LN_2, PI};
        let coeff = match self.b {
            0 => 3.0 / (8.0 * PI * PI),
            -1 => (24.0 * LN_2 - 9.0 * 3f64.ln()) / 8.0 / (PI * PI),
            -2 => 0.25,
            -3 => 27.0 / 20.0 * LN_2,
            -4 => 11.0 / 20.0 * PI * PI,
            _ => return None,
        };
        Some((coeff * self.frequency_psd(tau0)).sqrt())
    }

    /// `sqrt(coefficient · g_b · (2π)²)` of PDEV (Vernotte et al. 2016 Table I).
    pub fn pdev_prefactor(&self, tau0: f64) -> Option<f64> {
        use std::f64::consts::PI;
        let coeff = match self.b {
            0 => 3.0 / (2.0 * PI * PI),
            -1 => (3.0 * 16f64.ln() - 1.0) / 2.0 / (PI * PI),
            -2 => 3.0 / 5.0,
            -3 => 2.0 * (7.0 - 16f64.ln()) / 5.0,
            -4 => 26.0 / 35.0 * PI * PI,
            _ => return None,
        };
        Some((coeff * self.phase_psd(tau0) * (2.0 * PI).powi(2)).sqrt())
    }

    /// Expected ADEV at τ: `prefactor · τ^(c/2)`.
    pub fn adev(&self, tau0: f64, tau: f64) -> Option<f64> {
        Some(self.adev_prefactor(tau0, tau)? * tau.powf(self.c_avar()? / 2.0))
    }

    /// Expected MDEV at τ.
    pub fn mdev(&self, tau0: f64, tau: f64) -> Option<f64> {
        Some(self.mdev_prefactor(tau0)? * tau.powf(self.c_mvar()? / 2.0))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kasdin_with_b_minus_2_is_a_random_walk() {
        // b = −2: h_k = 1 for every k, the running sum of the white noise (FFT rounding)
        let x = kasdin_power_law(50, 4.0, -2.0, 9);
        let mut rng = Rng::new(9);
        let mut w = vec![0.0; 50];
        rng.fill_normal_ziggurat(&mut w);
        let mut acc = 0.0;
        for i in 0..50 {
            acc += 2.0 * w[i];
            assert!((x[i] - acc).abs() < 1e-9);
        }
    }

    #[test]
    fn the_fft_convolution_is_the_direct_one() {
        let a: Vec<f64> = (0..37).map(|i| ((i * 7) % 11) as f64 - 5.0).collect();
        let b: Vec<f64> = (0..37).map(|i| 1.0 / (1.0 + i as f64)).collect();
        let c = causal_convolution(&a, &b);
        for i in 0..37 {
            let d: f64 = (0..=i).map(|k| b[k] * a[i - k]).sum();
            assert!((c[i] - d).abs() < 1e-12, "{i}: {} vs {d}", c[i]);
        }
    }

    #[test]
    fn white_fm_theory_is_sqrt_h0_over_2tau() {
        // b = -2 (white FM): h_0 = 2 qd / τ0, ADEV² = h_0 / (2τ)
        let t = KasdinTheory { qd: 3.0, b: -2 };
        let h0: f64 = 2.0 * 3.0 / 0.5;
        assert!((t.adev(0.5, 4.0).unwrap() - (h0 / 8.0).sqrt()).abs() < 1e-12);
        assert!((t.mdev(0.5, 4.0).unwrap() - (h0 / 16.0).sqrt()).abs() < 1e-12);
        assert_eq!(KasdinTheory { qd: 1.0, b: 1 }.adev(1.0, 1.0), None);
    }

    #[test]
    fn pink_has_the_length_asked_and_is_seeded() {
        assert_eq!(voss_pink(1000, 80, 1).len(), 1000);
        assert_eq!(voss_pink(10, 4, 2), voss_pink(10, 4, 2));
    }
}
