//! # gyrocal-noise — IEEE Std 952 noise terms from the Allan variance
//!
//! The overlapping Allan variance of a gyro is modelled as (IEEE Std 952-1997, Annex C):
//!
//! `σ²(τ) = 3Q²/τ² + N²/τ + (2 ln2/π)·B² + K²τ/3 + R²τ²/2`
//!
//! with Q angle quantization (deg), N angle random walk (deg/√s), B bias instability
//! (deg/s), K rate random walk (deg/s/√s) and R rate ramp (deg/s²). The model is linear in
//! `c = (Q², N², B², K², R²)`, so [`fit`] solves a weighted **non-negative** least-squares
//! problem exactly (every subset of active terms, keep the best feasible one). Weights are
//! the inverse variance of each AVAR estimate, `Var(σ̂²) ≈ 2σ⁴/ν` with ν the EDF of the
//! interval (Greenhall), iterated with the model's σ² instead of the noisy estimate
//! (IRLS, so low points are not over-weighted). Standard errors come from the covariance
//! `(AᵀWA)⁻¹`, inflated by the reduced χ² when it exceeds 1 (neighbouring τ are
//! correlated; the inflation keeps the errors honest), and pass to the terms by the delta
//! method `se(√c) = se(c)/(2√c)`.
//!
//! A term is reported only if it is **identifiable**: positive at two standard errors
//! and contributing at least [`MIN_SHARE`] of σ² at some measured τ. Otherwise the result
//! says why (e.g. a log too short to show rate random walk) instead of printing a number.
//!
//! The classic slope read-offs are computed alongside as a cross-check: N from the point
//! where the log-log slope is nearest −½ (`N = σ(τ)·√τ`, the −½ line at τ = 1 s), B from
//! the minimum (`B = σ_min / √(2 ln2/π) = σ_min / 0.664`), K from the point where the slope
//! is nearest +½ (`K = σ(τ)·√(3/τ)`, the +½ line at τ = 3 s).
//!
//! The recommended averaging window is the τ at the minimum of the fitted σ(τ) within the
//! measured range: averaging longer than that lets rate random walk (and drift) back in.
#![deny(missing_docs)]
// Index loops in the small QR solver read like the textbook algorithm.
#![allow(clippy::needless_range_loop)]

use gyrocal_stats::Row;
use serde::Serialize;

/// Smallest share of the model σ² a term must reach at some measured τ to be identifiable.
pub const MIN_SHARE: f64 = 0.2;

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

/// All terms, model order.
pub const TERMS: [Term; 5] = [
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
    fn needs(self) -> &'static str {
        match self {
            Term::Quantization => "is below the white noise at the shortest tau (a higher sample rate would show it)",
            Term::AngleRandomWalk => "is hidden at the shortest tau measured",
            Term::BiasInstability => "shows no flat floor between the random walks",
            Term::RateRandomWalk => "needs a longer log: the curve does not rise with slope +1/2 within the measured tau",
            Term::RateRamp => "needs a longer log: the curve does not rise with slope +1 within the measured tau",
        }
    }
}

/// One fitted term, in reported units.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TermEstimate {
    /// Which term.
    pub term: Term,
    /// Value in [`Term::unit`], or `None` when not identifiable.
    pub value: Option<f64>,
    /// Standard error in the same unit.
    pub stderr: Option<f64>,
    /// Largest share of σ² the term takes at a measured τ (0..1).
    pub max_share: f64,
    /// Why there is no value.
    pub note: Option<String>,
}

/// The classic graphical read-offs, reported units.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SlopeReadoff {
    /// N, deg/√h, from the point nearest slope −½ (if any point has slope within ±0.25).
    pub arw_deg_per_sqrt_h: Option<f64>,
    /// τ of that point, s.
    pub arw_tau_s: Option<f64>,
    /// B = σ_min/0.664, deg/h.
    pub bias_instability_deg_per_h: f64,
    /// τ at the measured minimum, s.
    pub bias_instability_tau_s: f64,
    /// K, deg/h/√h, from the point nearest slope +½ (if any point has slope within ±0.25).
    pub rrw_deg_per_h_per_sqrt_h: Option<f64>,
    /// τ of that point, s.
    pub rrw_tau_s: Option<f64>,
}

/// The averaging window the data justify.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Window {
    /// τ at the minimum of the fitted σ(τ), s.
    pub tau_s: f64,
    /// Samples at the log's rate.
    pub samples: usize,
    /// Fitted Allan deviation there, deg/s: the noise left after averaging that long.
    pub residual_dps: f64,
    /// Whether the minimum is at the longest measured τ (the curve is still falling: the
    /// log is too short to say where averaging stops paying).
    pub at_edge: bool,
}

/// The result for one series.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct NoiseFit {
    /// Q, N, B, K, R in model order.
    pub terms: Vec<TermEstimate>,
    /// Fitted `c = term²` in deg/s-based units, model order (0 for inactive terms).
    pub coeffs: [f64; 5],
    /// Reduced χ² of the weighted fit (≈1 if the model and the EDF are right).
    pub chi2_per_dof: f64,
    /// RMS of ln(σ_measured/σ_fitted) over the points: the typical relative misfit.
    pub rms_log_residual: f64,
    /// Points used.
    pub points: usize,
    /// The slope read-offs.
    pub slope: SlopeReadoff,
    /// The recommended window.
    pub window: Window,
}

impl NoiseFit {
    /// The estimate of `term`.
    pub fn get(&self, term: Term) -> &TermEstimate {
        &self.terms[TERMS.iter().position(|&t| t == term).unwrap_or(0)]
    }

    /// Fitted σ²(τ), (deg/s)².
    pub fn avar(&self, tau_s: f64) -> f64 {
        model(&self.coeffs, tau_s)
    }

    /// One term's σ²(τ) contribution, (deg/s)².
    pub fn term_avar(&self, term: Term, tau_s: f64) -> f64 {
        let i = TERMS.iter().position(|&t| t == term).unwrap_or(0);
        self.coeffs[i] * term.basis(tau_s)
    }
}

/// `c = (Q², N², B², K², R²)`, deg/s-based units.
type Coeffs = [f64; 5];
/// Covariance of [`Coeffs`].
type Cov = [[f64; 5]; 5];

fn model(c: &Coeffs, tau: f64) -> f64 {
    TERMS.iter().zip(c).map(|(t, c)| c * t.basis(tau)).sum()
}

/// A fit that could not be made.
#[derive(Clone, Debug, PartialEq)]
pub struct FitError(pub String);

impl std::fmt::Display for FitError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}
impl std::error::Error for FitError {}

/// Weighted least squares on the `active` columns by modified Gram–Schmidt QR of the
/// √w-scaled, column-normalised design. Returns coefficients and covariance (full 5×5, zero
/// outside the active set), or `None` if the columns are dependent.
fn wls(taus: &[f64], y: &[f64], w: &[f64], active: &[usize]) -> Option<(Coeffs, Cov)> {
    let n = taus.len();
    let p = active.len();
    if p == 0 || n < p {
        return None;
    }
    // columns of √w·A, normalised
    let mut q: Vec<Vec<f64>> = active
        .iter()
        .map(|&j| {
            (0..n)
                .map(|i| w[i].sqrt() * TERMS[j].basis(taus[i]))
                .collect()
        })
        .collect();
    let scale: Vec<f64> = q
        .iter()
        .map(|c| c.iter().map(|v| v * v).sum::<f64>().sqrt())
        .collect();
    if scale.iter().any(|&s| !(s > 0.0 && s.is_finite())) {
        return None;
    }
    for (c, s) in q.iter_mut().zip(&scale) {
        c.iter_mut().for_each(|v| *v /= s);
    }
    let mut r = vec![vec![0.0; p]; p];
    for k in 0..p {
        for j in 0..k {
            let d: f64 = (0..n).map(|i| q[j][i] * q[k][i]).sum();
            r[j][k] = d;
            for i in 0..n {
                q[k][i] -= d * q[j][i];
            }
        }
        let norm = q[k].iter().map(|v| v * v).sum::<f64>().sqrt();
        if norm < 1e-10 {
            return None;
        }
        r[k][k] = norm;
        q[k].iter_mut().for_each(|v| *v /= norm);
    }
    let wy: Vec<f64> = (0..n).map(|i| w[i].sqrt() * y[i]).collect();
    let qty: Vec<f64> = (0..p)
        .map(|k| (0..n).map(|i| q[k][i] * wy[i]).sum())
        .collect();
    // back substitution R b = Qᵀ√w y; R⁻¹ for the covariance R⁻¹R⁻ᵀ
    let mut rinv = vec![vec![0.0; p]; p];
    for col in 0..p {
        for row in (0..=col).rev() {
            let mut s = if row == col { 1.0 } else { 0.0 };
            for k in row + 1..=col {
                s -= r[row][k] * rinv[k][col];
            }
            rinv[row][col] = s / r[row][row];
        }
    }
    let mut coef = [0.0; 5];
    let mut cov = [[0.0; 5]; 5];
    for a in 0..p {
        let b: f64 = (a..p).map(|k| rinv[a][k] * qty[k]).sum();
        coef[active[a]] = b / scale[a];
        for bb in 0..p {
            let c: f64 = (a.max(bb)..p).map(|k| rinv[a][k] * rinv[bb][k]).sum();
            cov[active[a]][active[bb]] = c / (scale[a] * scale[bb]);
        }
    }
    Some((coef, cov))
}

/// Exact NNLS for five unknowns: the best weighted fit over all subsets of terms whose
/// unconstrained solution is non-negative.
fn nnls(taus: &[f64], y: &[f64], w: &[f64]) -> Option<(Coeffs, Cov, Vec<usize>)> {
    let mut best: Option<(f64, Coeffs, Cov, Vec<usize>)> = None;
    for mask in 1u32..32 {
        let active: Vec<usize> = (0..5).filter(|j| mask & (1 << j) != 0).collect();
        let Some((c, cov)) = wls(taus, y, w, &active) else {
            continue;
        };
        if active.iter().any(|&j| c[j] < 0.0) {
            continue;
        }
        let rss: f64 = (0..taus.len())
            .map(|i| w[i] * (y[i] - model(&c, taus[i])).powi(2))
            .sum();
        if best.as_ref().is_none_or(|b| rss < b.0) {
            best = Some((rss, c, cov, active));
        }
    }
    best.map(|(_, c, cov, a)| (c, cov, a))
}

/// Fits the IEEE-952 terms to overlapping-ADEV rows (deg/s) of a series sampled at
/// `rate_hz` with `n_samples` samples. Rows need `edf` for weights; rows without are given
/// the conservative `ν = N/m − 1`.
pub fn fit(rows: &[Row], rate_hz: f64, n_samples: usize) -> Result<NoiseFit, FitError> {
    let pts: Vec<(f64, f64, f64)> = rows
        .iter()
        .filter(|r| r.dev.is_finite() && r.dev > 0.0 && r.tau_s > 0.0)
        .map(|r| {
            let edf = r
                .edf
                .filter(|e| e.is_finite() && *e > 0.0)
                .unwrap_or_else(|| ((n_samples / r.m.max(1)) as f64 - 1.0).max(1.0));
            (r.tau_s, r.dev, edf)
        })
        .collect();
    if pts.len() < 3 && !rows.is_empty() && rows.iter().all(|r| r.dev == 0.0) {
        return Err(FitError(
            "every Allan deviation is zero: the series is constant (a stuck or disconnected sensor?)".into(),
        ));
    }
    if pts.len() < 3 {
        return Err(FitError(format!(
            "need Allan deviations at 3 or more tau to fit noise terms, got {} (is the log long enough? {} samples)",
            pts.len(),
            n_samples
        )));
    }
    let taus: Vec<f64> = pts.iter().map(|p| p.0).collect();
    let y: Vec<f64> = pts.iter().map(|p| p.1 * p.1).collect();
    let edf: Vec<f64> = pts.iter().map(|p| p.2).collect();
    let mut w: Vec<f64> = (0..y.len()).map(|i| edf[i] / (2.0 * y[i] * y[i])).collect();
    let mut sol =
        nnls(&taus, &y, &w).ok_or_else(|| FitError("the noise-term fit is singular".into()))?;
    for _ in 0..4 {
        let (c, _, _) = &sol;
        w = (0..y.len())
            .map(|i| {
                let m = model(c, taus[i]).max(1e-300);
                edf[i] / (2.0 * m * m)
            })
            .collect();
        sol =
            nnls(&taus, &y, &w).ok_or_else(|| FitError("the noise-term fit is singular".into()))?;
    }
    let (c, mut cov, active) = sol;
    let n = y.len();
    let dof = n.saturating_sub(active.len()).max(1);
    let chi2: f64 = (0..n)
        .map(|i| w[i] * (y[i] - model(&c, taus[i])).powi(2))
        .sum();
    let chi2_per_dof = chi2 / dof as f64;
    let inflate = chi2_per_dof.max(1.0);
    for row in cov.iter_mut() {
        for v in row.iter_mut() {
            *v *= inflate;
        }
    }
    let rms_log_residual = ((0..n)
        .map(|i| (0.5 * (y[i] / model(&c, taus[i]).max(1e-300)).ln()).powi(2))
        .sum::<f64>()
        / n as f64)
        .sqrt();
    let terms = TERMS
        .iter()
        .enumerate()
        .map(|(j, &term)| {
            let max_share = taus
                .iter()
                .map(|&t| c[j] * term.basis(t) / model(&c, t).max(1e-300))
                .fold(0.0, f64::max);
            let se_c = cov[j][j].max(0.0).sqrt();
            let significant = c[j] > 2.0 * se_c;
            if c[j] > 0.0 && significant && max_share >= MIN_SHARE {
                let v = c[j].sqrt();
                TermEstimate {
                    term,
                    value: Some(v * term.to_reported()),
                    stderr: Some(se_c / (2.0 * v) * term.to_reported()),
                    max_share,
                    note: None,
                }
            } else {
                let why = if c[j] == 0.0 {
                    format!("not identifiable: the fit finds no {} (the data {})", term.name(), term.needs())
                } else if !significant {
                    format!(
                        "not identifiable: {} = {:.3e} {} is within 2 standard errors of zero",
                        term.name(),
                        c[j].sqrt() * term.to_reported(),
                        term.unit()
                    )
                } else {
                    format!(
                        "not identifiable: {} never exceeds {:.0} % of the variance at a measured tau (the data {})",
                        term.name(),
                        MIN_SHARE * 100.0,
                        term.needs()
                    )
                };
                TermEstimate {
                    term,
                    value: None,
                    stderr: None,
                    max_share,
                    note: Some(why),
                }
            }
        })
        .collect();
    let slope = slope_readoff(&pts);
    let window = recommended_window(&c, &taus, rate_hz);
    Ok(NoiseFit {
        terms,
        coeffs: c,
        chi2_per_dof,
        rms_log_residual,
        points: n,
        slope,
        window,
    })
}

/// The graphical method on measured points `(τ, σ, edf)`.
fn slope_readoff(pts: &[(f64, f64, f64)]) -> SlopeReadoff {
    // local log-log slope at each interior point (central difference)
    let slopes: Vec<(usize, f64)> = (1..pts.len().saturating_sub(1))
        .map(|i| {
            let (t0, s0, _) = pts[i - 1];
            let (t1, s1, _) = pts[i + 1];
            (i, (s1 / s0).ln() / (t1 / t0).ln())
        })
        .collect();
    let nearest = |target: f64| {
        slopes
            .iter()
            .filter(|(_, s)| (s - target).abs() <= 0.25)
            .min_by(|a, b| (a.1 - target).abs().total_cmp(&(b.1 - target).abs()))
            .map(|&(i, _)| i)
    };
    let arw = nearest(-0.5).map(|i| (pts[i].1 * pts[i].0.sqrt() * 60.0, pts[i].0));
    let rrw = nearest(0.5).map(|i| (pts[i].1 * (3.0 / pts[i].0).sqrt() * 216_000.0, pts[i].0));
    let (imin, min) = pts
        .iter()
        .enumerate()
        .min_by(|a, b| a.1 .1.total_cmp(&b.1 .1))
        .map(|(i, p)| (i, p.1))
        .unwrap_or((0, f64::NAN));
    SlopeReadoff {
        arw_deg_per_sqrt_h: arw.map(|a| a.0),
        arw_tau_s: arw.map(|a| a.1),
        bias_instability_deg_per_h: min / FLICKER_FLOOR.sqrt() * 3600.0,
        bias_instability_tau_s: pts.get(imin).map_or(f64::NAN, |p| p.0),
        rrw_deg_per_h_per_sqrt_h: rrw.map(|a| a.0),
        rrw_tau_s: rrw.map(|a| a.1),
    }
}

/// τ minimizing the fitted σ²(τ) over the measured range (log-spaced search, then golden
/// section), rounded to whole samples.
fn recommended_window(c: &[f64; 5], taus: &[f64], rate_hz: f64) -> Window {
    let lo = taus.iter().cloned().fold(f64::INFINITY, f64::min);
    let hi = taus.iter().cloned().fold(0.0, f64::max);
    let (llo, lhi) = (lo.ln(), hi.ln());
    let steps = 400;
    let at = |k: usize| (llo + (lhi - llo) * k as f64 / steps as f64).exp();
    let kbest = (0..=steps)
        .min_by(|&a, &b| model(c, at(a)).total_cmp(&model(c, at(b))))
        .unwrap_or(0);
    let (mut a, mut b) = (
        at(kbest.saturating_sub(1)).ln(),
        at((kbest + 1).min(steps)).ln(),
    );
    let g = (5f64.sqrt() - 1.0) / 2.0;
    for _ in 0..60 {
        let x1 = b - g * (b - a);
        let x2 = a + g * (b - a);
        if model(c, x1.exp()) < model(c, x2.exp()) {
            b = x2;
        } else {
            a = x1;
        }
    }
    let tau = (0.5 * (a + b)).exp();
    let samples = ((tau * rate_hz).round() as usize).max(1);
    let tau_s = samples as f64 / rate_hz;
    Window {
        tau_s,
        samples,
        residual_dps: model(c, tau_s).sqrt(),
        at_edge: kbest == steps,
    }
}

/// Overlapping Allan deviation at octave τ (with intervals at `ci_level`) of a rate series
/// in deg/s, and the noise-term fit on it: the whole of `gyrocal noise` for one axis.
pub fn characterize(
    rate_dps: &[f64],
    rate_hz: f64,
    ci_level: f64,
) -> Result<(Vec<Row>, NoiseFit), FitError> {
    use gyrocal_stats::{analyze, averaging_factors, rate_to_phase, Stat, TauSpec};
    if rate_dps.len() < 16 {
        return Err(FitError(format!(
            "{} samples are too few to characterize noise (at least 16)",
            rate_dps.len()
        )));
    }
    let phase = rate_to_phase(rate_dps, rate_hz);
    let ms = averaging_factors(Stat::Oadev, &TauSpec::Octave, phase.len(), rate_hz);
    let rows = analyze(Stat::Oadev, &phase, rate_hz, &ms, ci_level);
    let f = fit(&rows, rate_hz, rate_dps.len())?;
    Ok((rows, f))
}
