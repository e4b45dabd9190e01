//! The Allan-variance model: the IEEE Std 952 terms and first-order Gauss–Markov terms.

use serde::Serialize;

/// `2 ln 2 / π`: the flicker (bias instability) Allan variance floor factor;
/// `√(2 ln2/π) = 0.6643`.
pub const FLICKER_FLOOR: f64 = 2.0 * std::f64::consts::LN_2 / std::f64::consts::PI;

/// The five terms in the order of the model.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Term {
    /// Angle quantization Q.
    Quantization,
    /// Angle random walk N.
    AngleRandomWalk,
    /// Bias instability B.
    BiasInstability,
    /// Rate random walk K.
    RateRandomWalk,
    /// Rate ramp R.
    RateRamp,
}

/// How many IEEE-952 terms the model has.
pub const N_TERMS: usize = 5;

/// All terms, model order.
pub const TERMS: [Term; N_TERMS] = [
    Term::Quantization,
    Term::AngleRandomWalk,
    Term::BiasInstability,
    Term::RateRandomWalk,
    Term::RateRamp,
];

impl Term {
    /// Basis function: the factor multiplying `c = term²` in σ²(τ).
    pub fn basis(self, tau_s: f64) -> f64 {
        match self {
            Term::Quantization => 3.0 / (tau_s * tau_s),
            Term::AngleRandomWalk => 1.0 / tau_s,
            Term::BiasInstability => FLICKER_FLOOR,
            Term::RateRandomWalk => tau_s / 3.0,
            Term::RateRamp => tau_s * tau_s / 2.0,
        }
    }

    /// Factor from the term in deg/s-based units (deg, deg/√s, deg/s, deg/s/√s, deg/s²)
    /// to the reported units (deg, deg/√h, deg/h, deg/h/√h, deg/h²).
    pub fn to_reported(self) -> f64 {
        match self {
            Term::Quantization => 1.0,
            Term::AngleRandomWalk => 60.0,
            Term::BiasInstability => 3600.0,
            Term::RateRandomWalk => 3600.0 * 60.0,
            Term::RateRamp => 3600.0 * 3600.0,
        }
    }

    /// Reported unit.
    pub fn unit(self) -> &'static str {
        match self {
            Term::Quantization => "deg",
            Term::AngleRandomWalk => "deg/sqrt(h)",
            Term::BiasInstability => "deg/h",
            Term::RateRandomWalk => "deg/h/sqrt(h)",
            Term::RateRamp => "deg/h^2",
        }
    }

    /// JSON key of the reported value (unit in the name).
    pub fn key(self) -> &'static str {
        match self {
            Term::Quantization => "quantization_deg",
            Term::AngleRandomWalk => "arw_deg_per_sqrt_h",
            Term::BiasInstability => "bias_instability_deg_per_h",
            Term::RateRandomWalk => "rrw_deg_per_h_per_sqrt_h",
            Term::RateRamp => "rate_ramp_deg_per_h2",
        }
    }

    /// Position in [`TERMS`] (and in [`Model::ieee`]).
    pub fn index(self) -> usize {
        self as usize
    }

    /// The letter of IEEE Std 952 (Q, N, B, K, R): `gyrocal plan --target B=20%`.
    pub fn letter(self) -> &'static str {
        match self {
            Term::Quantization => "Q",
            Term::AngleRandomWalk => "N",
            Term::BiasInstability => "B",
            Term::RateRandomWalk => "K",
            Term::RateRamp => "R",
        }
    }

    /// Human name.
    pub fn name(self) -> &'static str {
        match self {
            Term::Quantization => "quantization Q",
            Term::AngleRandomWalk => "angle random walk N",
            Term::BiasInstability => "bias instability B",
            Term::RateRandomWalk => "rate random walk K",
            Term::RateRamp => "rate ramp R",
        }
    }

    /// What a log needs to show this term (for "not identifiable" messages).
    pub(crate) fn needs(self) -> &'static str {
        match self {
            Term::Quantization => "is below the white noise at the shortest tau (a higher sample rate would show it)",
            Term::AngleRandomWalk => "is hidden at the shortest tau measured",
            Term::BiasInstability => "shows no flat floor between the random walks",
            Term::RateRandomWalk => "needs a longer log: the curve does not rise with slope +1/2 within the measured tau",
            Term::RateRamp => "needs a longer log: the curve does not rise with slope +1 within the measured tau",
        }
    }
}

/// Allan variance of a first-order Gauss–Markov (exponentially correlated) rate process
/// with variance `σ² = 1` and correlation time `tau_c_s`, at averaging time `tau_s`
/// (IEEE Std 952-1997 Annex C, C.2.6):
///
/// `σ²(τ) = σ² (T/τ)² (2τ/T − 3 + 4 e^{−τ/T} − e^{−2τ/T})`
///
/// It rises as `(2/3) σ² τ/T` below the correlation time T (like rate random walk) and
/// falls as `2σ²T/τ` above it (like white noise of `N² = 2σ²T`); its deviation peaks near
/// τ = 1.89 T at 0.62 σ. For `τ/T < 0.01` the series
/// `(2/3)x − x²/2 + 7x³/30 − x⁴/12` (x = τ/T) avoids the cancellation.
pub fn gauss_markov_avar(tau_s: f64, tau_c_s: f64) -> f64 {
    let x = tau_s / tau_c_s;
    if x < 1e-2 {
        x * (2.0 / 3.0 - x * (0.5 - x * (7.0 / 30.0 - x / 12.0)))
    } else {
        (2.0 * x - 3.0 + 4.0 * (-x).exp() - (-2.0 * x).exp()) / (x * x)
    }
}

/// `∂/∂ln T` of [`gauss_markov_avar`]: with `x = τ/T`, `−x·g′(x)` where `g` is the bracket
/// over `x²`, i.e. `(2(2x − 3 + 4e^{−x} − e^{−2x}) − x(2 − 4e^{−x} + 2e^{−2x}))/x²`; for
/// `x < 0.01` the series `−(2/3)x + x² − 7x³/10 + x⁴/3`.
pub fn gauss_markov_avar_dln_tau_c(tau_s: f64, tau_c_s: f64) -> f64 {
    let x = tau_s / tau_c_s;
    if x < 1e-2 {
        x * (-2.0 / 3.0 + x * (1.0 - x * (0.7 - x / 3.0)))
    } else {
        let (e1, e2) = ((-x).exp(), (-2.0 * x).exp());
        (2.0 * (2.0 * x - 3.0 + 4.0 * e1 - e2) - x * (2.0 - 4.0 * e1 + 2.0 * e2)) / (x * x)
    }
}

/// A fitted Allan-variance model in deg/s units: `c = (Q², N_w², B², K², R²)` for the
/// IEEE-952 terms (deg, deg/√s, deg/s, deg/s/√s, deg/s² squared) and `(σ², T)` for each
/// Gauss–Markov term ((deg/s)², s).
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Model {
    /// IEEE-952 coefficients, model order; `N_w²` is the white noise without the tails of
    /// Gauss–Markov terms.
    pub ieee: [f64; N_TERMS],
    /// Gauss–Markov terms as `(σ², T)`, ascending T.
    pub gauss_markov: Vec<(f64, f64)>,
}

impl Model {
    /// σ²(τ), (deg/s)².
    pub fn avar(&self, tau_s: f64) -> f64 {
        TERMS
            .iter()
            .zip(&self.ieee)
            .map(|(t, c)| c * t.basis(tau_s))
            .sum::<f64>()
            + self
                .gauss_markov
                .iter()
                .map(|&(s2, t)| s2 * gauss_markov_avar(tau_s, t))
                .sum::<f64>()
    }

    /// The IEEE term's value in its reported unit ([`Term::unit`]): `√c` scaled.
    pub fn reported(&self, term: Term) -> f64 {
        self.ieee[term.index()].max(0.0).sqrt() * term.to_reported()
    }

    /// Local log-log slope `d ln σ²/d ln τ` of the model at `tau_s`.
    pub fn avar_slope(&self, tau_s: f64) -> f64 {
        let h = 1e-3;
        ((self.avar(tau_s * (1.0 + h))).ln() - (self.avar(tau_s / (1.0 + h))).ln())
            / (2.0 * (1.0 + h).ln())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn term_index_is_its_place_in_the_list() {
        for (i, t) in TERMS.iter().enumerate() {
            assert_eq!(t.index(), i);
        }
    }

    #[test]
    fn gauss_markov_limits_and_derivative() {
        // below T it rises as (2/3)τ/T, above it falls as 2T/τ; both forms meet at x = 0.01
        assert!((gauss_markov_avar(1e-4, 1.0) / (2.0 / 3.0 * 1e-4) - 1.0).abs() < 1e-3);
        assert!((gauss_markov_avar(1e4, 1.0) / (2.0 / 1e4) - 1.0).abs() < 2e-3);
        let (a, b) = (
            gauss_markov_avar(0.0099999, 1.0),
            gauss_markov_avar(0.0100001, 1.0),
        );
        assert!((a / b - 1.0).abs() < 1e-4, "{a} {b}");
        // the analytic d/d ln T against a central difference (h = 1e-3: the closed form
        // cancels near x = 0.01, so a smaller step would measure its rounding)
        for x in [1e-3, 0.0099, 0.0101, 0.3, 1.0, 1.89, 7.0, 50.0] {
            let h: f64 = 1e-3;
            let num =
                (gauss_markov_avar(x, h.exp()) - gauss_markov_avar(x, (-h).exp())) / (2.0 * h);
            let ana = gauss_markov_avar_dln_tau_c(x, 1.0);
            assert!(
                (ana - num).abs() <= 1e-5 * num.abs() + 1e-7,
                "x {x}: {ana} vs {num}"
            );
        }
    }
}
