//! The angle error of gyro-only propagation ("dead reckoning"): the rate integrated for
//! `t` seconds, its bias taken as the mean of the `T_b` seconds before.
//!
//! With `x(s)` the integrated rate (the phase, deg), the error after `t` is the linear
//! functional
//!
//! `e(t) = [x(t) − x(0)] − r·[x(0) − x(−T_b)]`, `r = t/T_b`,
//!
//! which annihilates a constant rate. With the (generalized) phase structure function
//! `D(τ) = E[(x(s+τ) − x(s))²]` of each term,
//!
//! `E[e²] = (1 + r)·D(t) + r(1 + r)·D(T_b) − r·D(t + T_b)`,
//!
//! the same combination that gives the Allan variance as `(4D(τ) − D(2τ))/(2τ²)`. Per unit
//! coefficient of the model of [`crate::Model`]:
//!
//! | term | `D(τ)` | `E[e²]` |
//! |---|---|---|
//! | Q² (white angle) | `2` (τ > 0) | `2(1 + r + r²)` |
//! | N² (white rate) | `τ` | `t + t²/T_b` |
//! | B² (flicker rate, one-sided `S(f) = B²/(πf)`) | `−τ² ln τ / π` | `(T_b²/π)·r(1+r)·[(1+r) ln(1+r) − r ln r]` |
//! | K² (random-walk rate) | `−τ³/6` | `t²(t + T_b)/3` |
//! | σ², T (Gauss–Markov) | `2σ²T²·f(τ/T)`, `f(x) = x − 1 + e^{−x}` | the combination of `f` |
//! | R² (rate ramp, deterministic) | | `((t² + t·T_b)/2)²` |
//!
//! Each `D` reproduces its term's Allan variance in the combination above (IEEE Std
//! 952-1997 Annex C; flicker as in Barnes et al. 1971, NBS TN 394), so the error follows
//! from the same fitted model as the Allan curve. As `T_b → ∞` the white term gives the
//! classic `N·√t`. The measured figure ([`measured_sigma_deg`]) takes the same functional
//! over every window of the log, with no model at all.

use crate::model::{Model, N_TERMS, TERMS};
use crate::Term;

/// `E[e²]` per unit coefficient of IEEE term `term` (deg² per (coefficient unit)).
pub fn term_variance(term: Term, t_s: f64, tb_s: f64) -> f64 {
    let r = t_s / tb_s;
    match term {
        Term::Quantization => 2.0 * (1.0 + r + r * r),
        Term::AngleRandomWalk => t_s + t_s * t_s / tb_s,
        Term::BiasInstability => {
            let xl = if r > 0.0 { r * r.ln() } else { 0.0 };
            tb_s * tb_s / std::f64::consts::PI * r * (1.0 + r) * ((1.0 + r) * r.ln_1p() - xl)
        }
        Term::RateRandomWalk => t_s * t_s * (t_s + tb_s) / 3.0,
        Term::RateRamp => {
            let d = 0.5 * (t_s * t_s + t_s * tb_s);
            d * d
        }
    }
}

/// `E[e²]` of a Gauss–Markov term of unit variance and correlation time `tau_c_s`:
/// `2T²[(1+r) f(a) + r(1+r) f(b) − r f(a+b)]`, `a = t/T`, `b = T_b/T`. Where `a + b` is
/// small the quadratic parts cancel exactly and the series `f(x) = Σ_{n≥3} (−x)ⁿ/n!` is
/// summed from its cubic term.
pub fn gauss_markov_variance(t_s: f64, tb_s: f64, tau_c_s: f64) -> f64 {
    let (a, b) = (t_s / tau_c_s, tb_s / tau_c_s);
    let r = t_s / tb_s;
    let bracket = if a + b < 0.5 {
        // Σ_{n≥3} (−1)ⁿ/n! [(1+r)aⁿ + r(1+r)bⁿ − r(a+b)ⁿ]
        let (mut pa, mut pb, mut pab) = (a * a, b * b, (a + b) * (a + b));
        let mut fact = 2.0;
        let mut sum = 0.0;
        for n in 3..40 {
            pa *= a;
            pb *= b;
            pab *= a + b;
            fact *= n as f64;
            let term = ((1.0 + r) * pa + r * (1.0 + r) * pb - r * pab) / fact;
            sum += if n % 2 == 1 { -term } else { term };
            if term.abs() < 1e-18 * sum.abs() {
                break;
            }
        }
        sum
    } else {
        let f = |x: f64| x + (-x).exp_m1();
        (1.0 + r) * f(a) + r * (1.0 + r) * f(b) - r * f(a + b)
    };
    (2.0 * tau_c_s * tau_c_s * bracket).max(0.0)
}

/// `E[e²]` (deg²) of `model` after `t_s` seconds, bias from the `tb_s` seconds before.
pub fn model_variance(model: &Model, t_s: f64, tb_s: f64) -> f64 {
    TERMS
        .iter()
        .zip(&model.ieee)
        .map(|(&term, &c)| c.max(0.0) * term_variance(term, t_s, tb_s))
        .sum::<f64>()
        + model
            .gauss_markov
            .iter()
            .map(|&(s2, tc)| s2 * gauss_markov_variance(t_s, tb_s, tc))
            .sum::<f64>()
}

/// `E[e²]` (deg²) of `model` after `t_s` seconds with the bias taken from a calibration
/// known to `sigma_bias_dps` (1σ) instead of the log: the rate integrated from the start,
/// `e(t) = x(t) − x(0) − b̂·t`,
///
/// `E[e²] = 2Q² + N²t + K²t³/3 + (Rt²/2)² + Σ 2σ²T²(t/T − 1 + e^{−t/T}) + σ_B² t²`
///
/// (the white angle at both ends, the white rate, the rate's random walk and ramp from the
/// start, each Gauss–Markov term's integral in steady state, and the calibration's bias
/// error growing linearly). Flicker has no finite variance of its own here: how far a
/// session's bias lies from the calibration is `σ_B`, whose model error is the sessions'
/// scatter, so the bias instability is in it.
pub fn calibrated_variance(model: &Model, t_s: f64, sigma_bias_dps: f64) -> f64 {
    let t = t_s;
    let per_term: f64 = TERMS
        .iter()
        .zip(&model.ieee)
        .map(|(&term, &c)| {
            c.max(0.0)
                * match term {
                    Term::Quantization => 2.0,
                    Term::AngleRandomWalk => t,
                    Term::BiasInstability => 0.0,
                    Term::RateRandomWalk => t * t * t / 3.0,
                    Term::RateRamp => (0.5 * t * t).powi(2),
                }
        })
        .sum();
    let gm: f64 = model
        .gauss_markov
        .iter()
        .map(|&(s2, tc)| {
            let x = t / tc;
            s2 * 2.0 * tc * tc * (x + (-x).exp_m1())
        })
        .sum();
    per_term + gm + (sigma_bias_dps * t).powi(2)
}

/// The dead reckoning with the bias from a calibration, beside the table's own.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct CalibratedBias {
    /// The calibration file.
    pub source: String,
    /// The temperature its bias uncertainty is taken at, °C.
    pub temp_c: f64,
    /// The calibrated bias's 1σ there, deg/s.
    pub bias_sigma_dps: f64,
    /// 1σ angle error after each of the table's `t_s`, deg ([`calibrated_variance`]).
    pub sigma_deg: Vec<f64>,
}

impl DeadReckoning {
    /// Adds the propagation with the bias from a calibration known to `bias_sigma_dps`.
    pub fn with_calibrated_bias(
        &mut self,
        model: &Model,
        source: &str,
        temp_c: f64,
        bias_sigma_dps: f64,
    ) {
        self.calibrated = Some(CalibratedBias {
            source: source.to_string(),
            temp_c,
            bias_sigma_dps,
            sigma_deg: self
                .t_s
                .iter()
                .map(|&t| calibrated_variance(model, t, bias_sigma_dps).sqrt())
                .collect(),
        });
    }
}

/// The 1σ angle error, deg, of gyro-only propagation under `model` ([`model_variance`]).
pub fn model_sigma_deg(model: &Model, t_s: f64, tb_s: f64) -> f64 {
    model_variance(model, t_s, tb_s).sqrt()
}

/// The model-free figure from a log: the RMS over every window of
/// `e = [x(i+n_t) − x(i)] − (n_t/n_b)[x(i) − x(i−n_b)]` (deg), `x` the phase (N + 1
/// points, deg) and `gaps[i]` the number of missing samples before point `i` (windows
/// that hold one are skipped). `None` when fewer than `2(n_t + n_b)` starting points are
/// left (the estimate would rest on less than about one independent window).
pub fn measured_sigma_deg(x: &[f64], gaps: Option<&[u32]>, n_t: usize, n_b: usize) -> Option<f64> {
    let n = x.len().checked_sub(1)?;
    if n_t == 0 || n_b == 0 || n < 2 * (n_t + n_b) {
        return None;
    }
    let r = n_t as f64 / n_b as f64;
    let (mut sum, mut count) = (0.0, 0usize);
    for i in n_b..=n - n_t {
        if gaps.is_some_and(|g| g[i + n_t] != g[i - n_b]) {
            continue;
        }
        let e = (x[i + n_t] - x[i]) - r * (x[i] - x[i - n_b]);
        sum += e * e;
        count += 1;
    }
    (count >= n_t + n_b).then(|| (sum / count as f64).sqrt())
}

/// The dead-reckoning table of one series.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct DeadReckoning {
    /// The bias is the mean of this many seconds before the propagation starts, s.
    pub bias_window_s: f64,
    /// Propagation times, s (octaves from 1 s).
    pub t_s: Vec<f64>,
    /// 1σ angle error of the fitted model after `t_s`, deg.
    pub sigma_deg: Vec<f64>,
    /// Its 68 % band from the terms' uncertainty (`[lo, hi]`, deg; null when the fit has
    /// no covariance).
    pub sigma_deg_ci: Vec<[Option<f64>; 2]>,
    /// The same figure taken from the log itself (every window; null where the log is too
    /// short for it or for a curve), deg.
    pub sigma_deg_measured: Vec<Option<f64>>,
    /// `t_s` beyond the longest fitted τ: the model is continued past what the log showed.
    pub extrapolated: Vec<bool>,
    /// The same propagation with the bias from a calibration (`gyrocal noise --cal`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub calibrated: Option<CalibratedBias>,
}

/// The propagation times: octaves from 1 s (or from the first octave of whole samples at
/// a rate below 1 Hz) to at least `t_max_s` and one orbit of a low Earth orbit (95 min).
pub fn times_s(rate_hz: f64, t_max_s: f64) -> Vec<f64> {
    let mut t = 1.0;
    while t * rate_hz < 1.0 - 1e-9 {
        t *= 2.0;
    }
    let end = t_max_s.max(ORBIT_S);
    let mut out = vec![t];
    while t < end {
        t *= 2.0;
        out.push(t);
    }
    out
}

/// One low-Earth orbit, s: the longest a star tracker is typically blinded (eclipse).
pub const ORBIT_S: f64 = 95.0 * 60.0;

/// The propagation times the report and text mark: 1 min, 10 min, one orbit.
pub const MARKS_S: [f64; 3] = [60.0, 600.0, ORBIT_S];

/// Gradient of `E[e²]` with respect to the fit's free parameters.
pub(crate) fn variance_gradient(
    c: &[f64],
    gm_tau: &[f64],
    params: &[crate::fit::Param],
    t_s: f64,
    tb_s: f64,
) -> Vec<f64> {
    use crate::fit::Param;
    params
        .iter()
        .map(|&p| match p {
            Param::Coef(j) if j < N_TERMS => term_variance(TERMS[j], t_s, tb_s),
            Param::Coef(j) => gauss_markov_variance(t_s, tb_s, gm_tau[j - N_TERMS]),
            Param::LnTau(k) => {
                let h: f64 = 1e-4;
                let tc = gm_tau[k];
                c[N_TERMS + k]
                    * (gauss_markov_variance(t_s, tb_s, tc * h.exp())
                        - gauss_markov_variance(t_s, tb_s, tc * (-h).exp()))
                    / (2.0 * h)
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    #[test]
    fn with_a_calibrated_bias_the_error_grows_with_the_bias_known_to_sigma_b() {
        use crate::model::Model;
        let n2 = 1e-4; // (deg/√s)²
        let mut m = Model::default();
        m.ieee[Term::AngleRandomWalk.index()] = n2;
        let sb = 1e-3;
        for t in [1.0, 60.0, 600.0] {
            let v = super::calibrated_variance(&m, t, sb);
            assert!((v - (n2 * t + (sb * t).powi(2))).abs() < 1e-15 * v.max(1.0));
        }
        // a Gauss–Markov term: a bias for t ≪ T (σ²t²), white noise for t ≫ T (2σ²Tt)
        let mut g = Model::default();
        g.gauss_markov.push((4e-6, 100.0));
        let short = super::calibrated_variance(&g, 0.1, 0.0);
        assert!((short / (4e-6 * 0.01) - 1.0).abs() < 1e-3, "{short}");
        let long = super::calibrated_variance(&g, 1e6, 0.0);
        assert!(
            (long / (2.0 * 4e-6 * 100.0 * 1e6) - 1.0).abs() < 1e-3,
            "{long}"
        );
    }

    use super::*;

    type StructureFn = Box<dyn Fn(f64) -> f64>;

    /// Each IEEE term's (generalized) phase structure function per unit coefficient.
    fn structure_functions() -> Vec<(Term, StructureFn)> {
        vec![
            (Term::Quantization, Box::new(|_| 2.0)),
            (Term::AngleRandomWalk, Box::new(|x| x)),
            (
                Term::BiasInstability,
                Box::new(|x: f64| -x * x * x.ln() / std::f64::consts::PI),
            ),
            (Term::RateRandomWalk, Box::new(|x: f64| -x * x * x / 6.0)),
        ]
    }

    /// `E[e²]` from a term's structure function `d` by the combination itself.
    fn combo(d: &dyn Fn(f64) -> f64, t: f64, tb: f64) -> f64 {
        let r = t / tb;
        (1.0 + r) * d(t) + r * (1.0 + r) * d(tb) - r * d(t + tb)
    }

    #[test]
    fn closed_forms_are_the_structure_function_combination() {
        for &(t, tb) in &[(1.0, 10.0), (60.0, 10.0), (600.0, 2.5), (3.0, 3.0)] {
            let cases = structure_functions();
            for (term, d) in &cases {
                let a = term_variance(*term, t, tb);
                let b = combo(d.as_ref(), t, tb);
                assert!(
                    (a - b).abs() <= 1e-9 * b.abs(),
                    "{term:?} {t} {tb}: {a} {b}"
                );
            }
            for tc in [0.01, 1.0, 7.0, 1e3, 1e6] {
                let d = |x: f64| 2.0 * tc * tc * (x / tc - 1.0 + (-x / tc).exp());
                let a = gauss_markov_variance(t, tb, tc);
                let b = combo(&d, t, tb);
                // the direct combination cancels for T ≫ t + T_b: compare there with the
                // random-walk limit K² = 2σ²/T instead
                if (t + tb) / tc < 0.01 {
                    let k = 2.0 / tc * term_variance(Term::RateRandomWalk, t, tb);
                    assert!((a / k - 1.0).abs() < 0.02, "tc {tc}: {a} {k}");
                } else {
                    assert!((a - b).abs() <= 1e-6 * b.abs(), "tc {tc} {t} {tb}: {a} {b}");
                }
            }
        }
    }

    #[test]
    fn each_structure_function_gives_its_allan_variance() {
        // (4 D(τ) − D(2τ)) / (2τ²) is the term's basis
        let tau = 7.0;
        let cases = structure_functions();
        for (term, d) in &cases {
            let avar = (4.0 * d(tau) - d(2.0 * tau)) / (2.0 * tau * tau);
            assert!((avar / term.basis(tau) - 1.0).abs() < 1e-12, "{term:?}");
        }
    }

    #[test]
    fn series_and_direct_forms_meet() {
        for tc in [1.0, 3.0, 100.0] {
            let t = 0.2499 * tc;
            let (a, b) = (
                gauss_markov_variance(t, t, tc),
                gauss_markov_variance(t * 1.0008, t * 1.0008, tc),
            );
            assert!((b / a - 1.0).abs() < 5e-3, "{tc}: {a} {b}");
        }
    }

    #[test]
    fn white_noise_tends_to_n_sqrt_t() {
        // N²(t + t²/T_b) → N² t as the bias window grows
        let v = term_variance(Term::AngleRandomWalk, 100.0, 1e9);
        assert!((v / 100.0 - 1.0).abs() < 1e-6);
    }
}
