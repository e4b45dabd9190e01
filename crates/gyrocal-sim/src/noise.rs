//! IEEE Std 952-1997 gyro noise terms, a generator for each, and the analytic Allan
//! variance of what the generator produces.
//!
//! Units: the public parameters are in the continuous-time units engineers quote
//! (deg/√h, deg/h, deg/h/√h, deg/h²); internally everything is deg and s.
//!
//! Allan variance of the terms (IEEE 952 Annex C, eq. C.2 summed):
//! `σ²(τ) = 3Q²/τ² + N²/τ + (2 ln2/π) B² + K²τ/3 + R²τ²/2`.

use crate::rng::Rng;
use serde::{Deserialize, Serialize};

/// Gaussian–Markov components per factor of 10 in correlation time used to synthesize
/// flicker (1/f) rate noise. Three per decade keeps the PSD within about 1 % of 1/f.
const FLICKER_PER_DECADE: f64 = 3.0;

/// The five IEEE-952 noise terms of one gyro axis.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NoiseParams {
    /// Angle quantization Q in deg (white angle noise; σ² = 3Q²/τ²).
    pub quantization_deg: f64,
    /// Angle random walk N in deg/√h (white rate noise; σ² = N²/τ).
    pub arw_deg_per_sqrt_h: f64,
    /// Bias instability B in deg/h (flicker rate noise; Allan floor 0.664·B).
    pub bias_instability_deg_per_h: f64,
    /// Rate random walk K in deg/h/√h (σ² = K²τ/3).
    pub rrw_deg_per_h_per_sqrt_h: f64,
    /// Rate ramp R in deg/h² (σ² = R²τ²/2).
    pub rate_ramp_deg_per_h2: f64,
}

impl Default for NoiseParams {
    /// Close to an IIM-42652: rate noise density 0.0038 deg/s/√Hz (datasheet) is
    /// N = 0.228 deg/√h; bias instability and rate random walk typical of consumer-grade
    /// MEMS gyros, placing the Allan minimum near the seed's τ ≈ 10–20 s.
    fn default() -> Self {
        Self {
            quantization_deg: 0.0,
            arw_deg_per_sqrt_h: 0.228,
            bias_instability_deg_per_h: 5.0,
            rrw_deg_per_h_per_sqrt_h: 40.0,
            rate_ramp_deg_per_h2: 0.0,
        }
    }
}

/// The terms in deg and s: N in deg/√s, B in deg/s, K in deg/s/√s, R in deg/s².
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SiTerms {
    /// Q, deg.
    pub q_deg: f64,
    /// N, deg/√s (= deg/s/√Hz).
    pub n_deg_per_sqrt_s: f64,
    /// B, deg/s.
    pub b_dps: f64,
    /// K, deg/s/√s.
    pub k_dps_per_sqrt_s: f64,
    /// R, deg/s².
    pub r_dps_per_s: f64,
}

impl NoiseParams {
    /// All terms zero.
    pub const ZERO: NoiseParams = NoiseParams {
        quantization_deg: 0.0,
        arw_deg_per_sqrt_h: 0.0,
        bias_instability_deg_per_h: 0.0,
        rrw_deg_per_h_per_sqrt_h: 0.0,
        rate_ramp_deg_per_h2: 0.0,
    };

    /// Converts to deg and s: deg/√h ÷ 60, deg/h ÷ 3600, deg/h/√h ÷ 216000, deg/h² ÷ 3600².
    pub fn si(&self) -> SiTerms {
        SiTerms {
            q_deg: self.quantization_deg,
            n_deg_per_sqrt_s: self.arw_deg_per_sqrt_h / 60.0,
            b_dps: self.bias_instability_deg_per_h / 3600.0,
            k_dps_per_sqrt_s: self.rrw_deg_per_h_per_sqrt_h / 216_000.0,
            r_dps_per_s: self.rate_ramp_deg_per_h2 / (3600.0 * 3600.0),
        }
    }

    /// IEEE-952 Allan variance of the ideal terms, (deg/s)², at `tau_s`.
    pub fn ieee_avar(&self, tau_s: f64) -> f64 {
        let t = self.si();
        3.0 * t.q_deg.powi(2) / tau_s.powi(2)
            + t.n_deg_per_sqrt_s.powi(2) / tau_s
            + 2.0 * std::f64::consts::LN_2 / std::f64::consts::PI * t.b_dps.powi(2)
            + t.k_dps_per_sqrt_s.powi(2) * tau_s / 3.0
            + t.r_dps_per_s.powi(2) * tau_s.powi(2) / 2.0
    }

    /// τ (s) at the minimum of the white + random-walk Allan curve, √3·N/K; `None`
    /// without rate random walk.
    pub fn arw_rrw_minimum_tau_s(&self) -> Option<f64> {
        let t = self.si();
        (t.k_dps_per_sqrt_s > 0.0).then(|| 3f64.sqrt() * t.n_deg_per_sqrt_s / t.k_dps_per_sqrt_s)
    }

    /// Whether every term is finite and non-negative.
    pub fn validate(&self) -> Result<(), String> {
        for (name, v) in [
            ("quantization_deg", self.quantization_deg),
            ("arw_deg_per_sqrt_h", self.arw_deg_per_sqrt_h),
            (
                "bias_instability_deg_per_h",
                self.bias_instability_deg_per_h,
            ),
            ("rrw_deg_per_h_per_sqrt_h", self.rrw_deg_per_h_per_sqrt_h),
            ("rate_ramp_deg_per_h2", self.rate_ramp_deg_per_h2),
        ] {
            if !v.is_finite() || v < 0.0 {
                return Err(format!(
                    "noise term {name} must be a finite number >= 0, got {v}"
                ));
            }
        }
        Ok(())
    }
}

/// One first-order Gauss–Markov component of the flicker synthesis.
#[derive(Clone, Debug)]
struct Markov {
    phi: f64,
    drive: f64,
    state: f64,
    /// Correlation time, s.
    tc_s: f64,
}

/// Flicker components: correlation times `T_k` log-spaced (ratio `r`) from τ0/2 up to
/// 10× the session, each with variance `σ² = B² ln r / π`, so that the sum of their
/// Lorentzian spectra `2σ²T/(1+(2πfT)²)` approximates the flicker spectrum `B²/(2πf)` of
/// IEEE 952 (whose Allan floor is `(2 ln 2/π) B²`) across the band.
fn flicker_components(b_dps: f64, tau0_s: f64, duration_s: f64) -> Vec<(f64, f64)> {
    if b_dps <= 0.0 {
        return Vec::new();
    }
    let ratio = 10f64.powf(1.0 / FLICKER_PER_DECADE);
    let var = b_dps * b_dps * ratio.ln() / std::f64::consts::PI;
    let t_max = 10.0 * duration_s.max(tau0_s);
    let mut tc = 0.5 * tau0_s;
    let mut out = Vec::new();
    while tc <= t_max * ratio.sqrt() {
        out.push((tc, var));
        tc *= ratio;
    }
    out
}

/// Allan variance at `τ = m·τ0` of the sampled Gauss–Markov (AR(1)) rate process
/// `y_k = φ y_{k−1} + w_k` with variance `var`, `φ = e^{−τ0/T}`:
/// `(4D(m) − D(2m)) / (2m²)`, where `D(m) = var·[m + 2φ(m(1−φ) − (1−φ^m))/(1−φ)²]` is the
/// variance of a sum of `m` consecutive samples (autocovariance `var·φ^|j|`).
fn markov_avar(var: f64, tc_s: f64, tau0_s: f64, tau_s: f64) -> f64 {
    let one_minus_phi = -(-tau0_s / tc_s).exp_m1();
    let phi = 1.0 - one_minus_phi;
    let d = |m: f64| {
        let one_minus_phi_m = -(-m * tau0_s / tc_s).exp_m1();
        var * (m + 2.0 * phi * (m * one_minus_phi - one_minus_phi_m) / one_minus_phi.powi(2))
    };
    let m = tau_s / tau0_s;
    (4.0 * d(m) - d(2.0 * m)) / (2.0 * m * m)
}

/// Generates the noise rate (deg/s) of one axis, sample by sample.
#[derive(Clone, Debug)]
pub struct NoiseGen {
    rng: Rng,
    tau0_s: f64,
    white_sigma_dps: f64,
    q_deg: f64,
    prev_angle_noise_deg: f64,
    flicker: Vec<Markov>,
    rrw_step_dps: f64,
    rrw_bias_dps: f64,
    ramp_dps_per_s: f64,
    k: u64,
}

impl NoiseGen {
    /// A generator at `rate_hz` for a session of `duration_s` (sets the longest flicker
    /// correlation time).
    pub fn new(params: &NoiseParams, rate_hz: f64, duration_s: f64, mut rng: Rng) -> Self {
        let t = params.si();
        let tau0 = 1.0 / rate_hz;
        let flicker = flicker_components(t.b_dps, tau0, duration_s)
            .into_iter()
            .map(|(tc, var)| {
                let phi = (-tau0 / tc).exp();
                Markov {
                    phi,
                    drive: (var * (1.0 - phi * phi)).sqrt(),
                    // stationary start: no warm-up transient
                    state: var.sqrt() * rng.normal(),
                    tc_s: tc,
                }
            })
            .collect();
        let prev = t.q_deg * rng.normal();
        Self {
            rng,
            tau0_s: tau0,
            white_sigma_dps: t.n_deg_per_sqrt_s * rate_hz.sqrt(),
            q_deg: t.q_deg,
            prev_angle_noise_deg: prev,
            flicker,
            rrw_step_dps: t.k_dps_per_sqrt_s * tau0.sqrt(),
            rrw_bias_dps: 0.0,
            ramp_dps_per_s: t.r_dps_per_s,
            k: 0,
        }
    }

    /// The next sample's noise rate, deg/s.
    pub fn next_dps(&mut self) -> f64 {
        let rng = &mut self.rng;
        let mut y = self.white_sigma_dps * rng.normal();
        if self.q_deg > 0.0 {
            let a = self.q_deg * rng.normal();
            y += (a - self.prev_angle_noise_deg) / self.tau0_s;
            self.prev_angle_noise_deg = a;
        }
        for m in &mut self.flicker {
            m.state = m.phi * m.state + m.drive * rng.normal();
            y += m.state;
        }
        if self.rrw_step_dps > 0.0 {
            self.rrw_bias_dps += self.rrw_step_dps * rng.normal();
            y += self.rrw_bias_dps;
        }
        y += self.ramp_dps_per_s * self.k as f64 * self.tau0_s;
        self.k += 1;
        y
    }

    /// The correlation times (s) of the flicker components.
    pub fn flicker_times_s(&self) -> Vec<f64> {
        self.flicker.iter().map(|m| m.tc_s).collect()
    }
}

/// The Allan variance, (deg/s)², of what [`NoiseGen`] produces at `rate_hz` for a session
/// of `duration_s`, plus white noise of per-sample variance `extra_white_var_dps2` (e.g. ADC
/// rounding, LSB²/12): the IEEE terms with the flicker term replaced by the exact sum over
/// its Gauss–Markov components.
pub fn generator_avar(
    params: &NoiseParams,
    rate_hz: f64,
    duration_s: f64,
    extra_white_var_dps2: f64,
    tau_s: f64,
) -> f64 {
    let t = params.si();
    let tau0_s = 1.0 / rate_hz;
    let flicker: f64 = flicker_components(t.b_dps, tau0_s, duration_s)
        .iter()
        .map(|&(tc, var)| markov_avar(var, tc, tau0_s, tau_s))
        .sum();
    3.0 * t.q_deg.powi(2) / tau_s.powi(2)
        + (t.n_deg_per_sqrt_s.powi(2) + extra_white_var_dps2 / rate_hz) / tau_s
        + flicker
        + t.k_dps_per_sqrt_s.powi(2) * tau_s / 3.0
        + t.r_dps_per_s.powi(2) * tau_s.powi(2) / 2.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flicker_sum_has_the_ieee_floor() {
        // Mid-band, the Gauss–Markov sum's Allan variance is the flicker floor.
        let p = NoiseParams {
            bias_instability_deg_per_h: 10.0,
            ..NoiseParams::ZERO
        };
        let floor = p.ieee_avar(1.0);
        for tau in [10.0, 100.0, 1000.0] {
            let v = generator_avar(&p, 100.0, 1e5, 0.0, tau);
            assert!((v / floor - 1.0).abs() < 0.03, "tau {tau}: {v} vs {floor}");
        }
    }

    #[test]
    fn unit_conversions() {
        let p = NoiseParams {
            quantization_deg: 1e-3,
            arw_deg_per_sqrt_h: 0.6,
            bias_instability_deg_per_h: 36.0,
            rrw_deg_per_h_per_sqrt_h: 216.0,
            rate_ramp_deg_per_h2: 3600.0 * 3600.0,
        };
        let s = p.si();
        assert!((s.n_deg_per_sqrt_s - 0.01).abs() < 1e-15);
        assert!((s.b_dps - 0.01).abs() < 1e-15);
        assert!((s.k_dps_per_sqrt_s - 0.001).abs() < 1e-15);
        assert!((s.r_dps_per_s - 1.0).abs() < 1e-12);
    }
}
