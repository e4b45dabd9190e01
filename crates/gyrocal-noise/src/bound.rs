//! The information bound: the smallest relative standard error with which any unbiased
//! estimator can state each term of a noise model from a log of given length and rate,
//! if that model is the truth.
//!
//! A log of `n` samples at `f_s` Hz carries, at each Fourier frequency `f_k = k/T`
//! (`T = n/f_s`, `k = 1 … n/2`), a periodogram ordinate distributed as `S(f_k)·χ²₂/2`,
//! independent of the others to the order of Whittle's approximation (Whittle 1953;
//! Percival & Walden, *Spectral Analysis for Physical Applications*, 1993, §6.6; for
//! processes with stationary increments the ordinates of the differenced series, whose
//! transfer function cancels below). For parameters θ of the spectrum the Fisher
//! information is then
//!
//! `I_ab = Σ_k ∂ln S(f_k)/∂θ_a · ∂ln S(f_k)/∂θ_b`,
//!
//! and the Cramér–Rao bound is `(I⁻¹)_aa`. With `θ_j = ln c_j` for the model's squared
//! IEEE-952 coefficients and `ln σ²_k`, `ln T_k` for its Gauss–Markov terms (their
//! correlation times estimated too), `∂S/∂ln c_j` is the term's own spectrum and the
//! bound on the relative standard error of the term `√c_j` is `½·√(I⁻¹)_jj`.
//!
//! The spectra are IEEE Std 952-1997 Table C.1's (two-sided, rate in deg/s), the ones
//! whose Allan variances are [`Term::basis`]: `(2πf)² Q² T_s`, `N²`, `B²/(2πf)`,
//! `(K/2π)²/f²`, `R²/(2πf)³`, and `2σ²T/(1 + (2πfT)²)` for a Gauss–Markov term
//! ([`crate::gauss_markov_avar`]). Frequencies above `f_max` are left out: a fit that
//! starts at τ₀ sees the spectrum up to about `1/(2τ₀)`, and a sensor's filters shape what
//! lies above.
//!
//! The Allan fit uses the octave points' weights and correlations, not the periodogram,
//! so its standard errors are at or above this bound; the benchmark in README sets the
//! two side by side.

use crate::model::{Model, Term, N_TERMS, TERMS};
use crate::solve::inverse;

/// Ordinates summed one by one; above, in bands of [`BAND_RATIO`] in frequency.
const EXACT_ORDINATES: usize = 4096;
/// The width of a band of ordinates above [`EXACT_ORDINATES`] (ratio of its ends).
const BAND_RATIO: f64 = 1.01;

/// The spectrum of one IEEE-952 term per unit of its squared coefficient `c`, at `f_hz`,
/// (deg/s)²/Hz (IEEE Std 952-1997 Table C.1).
fn ieee_psd(term: Term, f_hz: f64, rate_hz: f64) -> f64 {
    let w = 2.0 * std::f64::consts::PI * f_hz;
    match term {
        Term::Quantization => w * w / rate_hz,
        Term::AngleRandomWalk => 1.0,
        Term::BiasInstability => 1.0 / w,
        Term::RateRandomWalk => 1.0 / (w * w),
        Term::RateRamp => 1.0 / (w * w * w),
    }
}

/// One parameter of the spectrum, in log form.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Param {
    /// `ln c` of an IEEE-952 term's squared coefficient.
    Ieee(Term),
    /// `ln σ²` of the model's Gauss–Markov term `k` ([`Model::gauss_markov`]).
    GaussMarkovVar(usize),
    /// `ln T` of the model's Gauss–Markov term `k`.
    GaussMarkovTau(usize),
}

/// The inverse of the Whittle Fisher information of a model's log-form parameters: the
/// Cramér–Rao bound on their covariance.
#[derive(Clone, Debug, PartialEq)]
pub struct Information {
    /// The parameters: every IEEE term the model has (`c > 0`), then `ln σ²` and `ln T`
    /// of every Gauss–Markov term.
    pub params: Vec<Param>,
    /// The bound on their covariance.
    pub cov: Vec<Vec<f64>>,
}

impl Information {
    /// The bound on the variance of a function of the parameters whose gradient in the
    /// log-form parameters is `grad` (the delta method, `gᵀ I⁻¹ g`); `None` if it is not a
    /// finite non-negative number.
    pub fn var(&self, grad: impl Fn(Param) -> f64) -> Option<f64> {
        let g: Vec<f64> = self.params.iter().map(|&p| grad(p)).collect();
        crate::fit::quadratic_form(&g, &self.cov)
    }
}

/// `∂S/∂θ` of the parameter at `f_hz`.
fn dpsd(model: &Model, p: Param, f_hz: f64, rate_hz: f64) -> f64 {
    let w = 2.0 * std::f64::consts::PI * f_hz;
    match p {
        Param::Ieee(t) => model.ieee[t.index()] * ieee_psd(t, f_hz, rate_hz),
        Param::GaussMarkovVar(k) => {
            let (s2, tc) = model.gauss_markov[k];
            2.0 * s2 * tc / (1.0 + (w * tc).powi(2))
        }
        Param::GaussMarkovTau(k) => {
            let (s2, tc) = model.gauss_markov[k];
            let x2 = (w * tc).powi(2);
            2.0 * s2 * tc * (1.0 - x2) / ((1.0 + x2) * (1.0 + x2))
        }
    }
}

/// The information of a log of `duration_s` at `rate_hz` on `model`'s parameters, over
/// the spectrum up to `f_max_hz` (at most the Nyquist frequency); `None` for a model
/// without noise, a log without an ordinate in the band, or a singular matrix.
pub fn information(
    model: &Model,
    rate_hz: f64,
    duration_s: f64,
    f_max_hz: f64,
) -> Option<Information> {
    let positive = |v: f64| v > 0.0 && v.is_finite();
    if !(positive(rate_hz) && positive(duration_s) && f_max_hz > 0.0) {
        return None;
    }
    let mut params: Vec<Param> = TERMS
        .iter()
        .filter(|t| model.ieee[t.index()] > 0.0)
        .map(|&t| Param::Ieee(t))
        .collect();
    for (k, g) in model.gauss_markov.iter().enumerate() {
        if g.0 > 0.0 && g.1 > 0.0 {
            params.extend([Param::GaussMarkovVar(k), Param::GaussMarkovTau(k)]);
        }
    }
    if params.is_empty() {
        return None;
    }
    let last = ((duration_s * f_max_hz.min(rate_hz / 2.0)).floor() as usize)
        .min((duration_s * rate_hz / 2.0).floor() as usize);
    if last == 0 {
        return None;
    }
    let p = params.len();
    let mut info = vec![vec![0.0; p]; p];
    let mut grad = vec![0.0; p];
    let mut add = |k: f64, count: f64| {
        let f = k / duration_s;
        for (g, &q) in grad.iter_mut().zip(&params) {
            *g = dpsd(model, q, f, rate_hz);
        }
        // the spectrum: each term's own, ∂S/∂ln c and ∂S/∂ln σ²
        let s: f64 = params
            .iter()
            .zip(&grad)
            .filter(|(q, _)| !matches!(q, Param::GaussMarkovTau(_)))
            .map(|(_, g)| g)
            .sum();
        if !(s > 0.0 && s.is_finite()) {
            return;
        }
        grad.iter_mut().for_each(|g| *g /= s);
        for a in 0..p {
            for b in 0..=a {
                info[a][b] += count * grad[a] * grad[b];
            }
        }
    };
    for k in 1..=last.min(EXACT_ORDINATES) {
        add(k as f64, 1.0);
    }
    let mut lo = EXACT_ORDINATES + 1;
    while lo <= last {
        let hi = (((lo as f64) * BAND_RATIO).ceil() as usize).clamp(lo + 1, last + 1);
        add((lo as f64 * (hi - 1) as f64).sqrt(), (hi - lo) as f64);
        lo = hi;
    }
    for a in 0..p {
        for b in 0..a {
            info[b][a] = info[a][b];
        }
    }
    let cov = inverse(&info)?;
    Some(Information { params, cov })
}

/// The information bound on the relative standard error (stderr / value) of each of the
/// model's IEEE-952 terms (in [`TERMS`] order; `None` for a term the model does not have,
/// or where the information matrix is singular), for a log of `duration_s` at `rate_hz`
/// and the spectrum up to `f_max_hz` (at most the Nyquist frequency): `½√(I⁻¹)_jj`.
pub fn relative_stderr_bound(
    model: &Model,
    rate_hz: f64,
    duration_s: f64,
    f_max_hz: f64,
) -> [Option<f64>; N_TERMS] {
    let mut out = [None; N_TERMS];
    if let Some(info) = information(model, rate_hz, duration_s, f_max_hz) {
        for &t in &TERMS {
            if info.params.contains(&Param::Ieee(t)) {
                let v = info.var(|p| f64::from(p == Param::Ieee(t)));
                out[t.index()] = v.filter(|&v| v > 0.0).map(|v| 0.5 * v.sqrt());
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn model(ieee: [f64; N_TERMS], gm: Vec<(f64, f64)>) -> Model {
        Model {
            ieee,
            gauss_markov: gm,
        }
    }

    #[test]
    fn white_noise_alone_is_bounded_by_its_ordinates() {
        // one parameter, every ordinate carries information 1 on ln N²: the bound on
        // σ(N)/N is ½·√(1/(n/2)) exactly
        let m = model([0.0, 1e-6, 0.0, 0.0, 0.0], vec![]);
        for n in [1000.0, 100_000.0, 4.0e6] {
            let r = relative_stderr_bound(&m, 10.0, n / 10.0, 5.0)[1].unwrap();
            let want = 0.5 * (2.0 / n).sqrt();
            assert!((r / want - 1.0).abs() < 2e-3, "n {n}: {r} vs {want}");
        }
    }

    #[test]
    fn a_term_alone_is_bounded_by_the_count_of_its_ordinates_in_the_band() {
        // K alone with the band cut at f_max: the ordinates 1..T·f_max each carry 1
        let m = model([0.0, 0.0, 0.0, 1e-9, 0.0], vec![]);
        let r = relative_stderr_bound(&m, 100.0, 3600.0, 0.1)[3].unwrap();
        assert!((r / (0.5 / 360f64.sqrt()) - 1.0).abs() < 1e-9, "{r}");
        // the band sum above the exact ordinates counts every ordinate once
        let r = relative_stderr_bound(&m, 100.0, 3600.0, 50.0)[3].unwrap();
        assert!((r / (0.5 / 180_000f64.sqrt()) - 1.0).abs() < 1e-9, "{r}");
    }

    #[test]
    fn the_bound_falls_with_the_log_and_rises_with_a_competing_term() {
        // K 6 deg/h/√h beside white noise and flicker: the longer log pins it better, and
        // a Gauss–Markov term near the flicker's band costs information on B
        let (n, b, k) = (0.2 / 60.0, 2.0 / 3600.0, 6.0 / 216_000.0);
        let plain = model([0.0, n * n, b * b, k * k, 0.0], vec![]);
        let with_gm = model(
            [0.0, n * n, b * b, k * k, 0.0],
            vec![(0.0005f64.powi(2), 10.0)],
        );
        let k6 = relative_stderr_bound(&plain, 100.0, 6.0 * 3600.0, 50.0);
        let k24 = relative_stderr_bound(&plain, 100.0, 24.0 * 3600.0, 50.0);
        let gm6 = relative_stderr_bound(&with_gm, 100.0, 6.0 * 3600.0, 50.0);
        assert!(k24[3].unwrap() < 0.6 * k6[3].unwrap(), "{k6:?} {k24:?}");
        assert!(gm6[2].unwrap() > 1.5 * k6[2].unwrap(), "{k6:?} {gm6:?}");
        assert!(k6[0].is_none() && k6[4].is_none());
    }

    #[test]
    fn a_model_of_gauss_markov_terms_alone_has_information() {
        // a band limit alone (no IEEE term): σ² and T both estimated, and the bound on its
        // white tail 2σ²T (the delta method on ln σ² + ln T) halves for a log 4× longer
        let m = model([0.0; N_TERMS], vec![(1e-4, 0.01)]);
        let tail = |d: f64| {
            let info = information(&m, 100.0, d, 50.0).unwrap();
            assert_eq!(info.params.len(), 2);
            info.var(|_| 1.0).unwrap().sqrt()
        };
        let (short, long) = (tail(3600.0), tail(14_400.0));
        assert!(short > 0.0 && short.is_finite(), "{short}");
        assert!((short / long - 2.0).abs() < 1e-3, "{short} {long}");
        assert!(relative_stderr_bound(&m, 100.0, 3600.0, 50.0)
            .iter()
            .all(Option::is_none));
    }

    #[test]
    fn the_banded_sum_matches_every_ordinate_summed() {
        // reference: the same Fisher matrix summed over all 1 080 000 ordinates of a 6 h
        // log at 100 Hz (numpy, float64) for white noise N 0.2 deg/√h, flicker B 2 deg/h,
        // K 6 deg/h/√h and a 0.0005 deg/s Gauss–Markov term at 10 s (σ² and T estimated)
        let (n, b, k) = (0.2 / 60.0, 2.0 / 3600.0, 6.0 / 216_000.0);
        let m = model(
            [0.0, n * n, b * b, k * k, 0.0],
            vec![(0.0005f64.powi(2), 10.0)],
        );
        let r = relative_stderr_bound(&m, 100.0, 21_600.0, 50.0);
        for (got, want) in [(r[1], 0.000_490_11), (r[2], 0.165_587), (r[3], 0.263_127)] {
            assert!((got.unwrap() / want - 1.0).abs() < 1e-4, "{r:?}");
        }
    }
}
