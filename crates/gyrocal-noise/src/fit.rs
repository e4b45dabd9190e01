//! Fitting the model to a measured Allan variance: the weighted fit with a model-error
//! variance, the choice of Gauss–Markov terms, the fit range, and the covariance.

use crate::model::{gauss_markov_avar, gauss_markov_avar_dln_tau_c, Model, Term, N_TERMS, TERMS};
use crate::solve::{inverse, nnls};

/// One measured point: τ (s), AVAR (deg/s)², and the distribution of the estimate from its
/// EDF ν, `σ̂² = σ²·χ²_ν/ν`: the relative variance `2/ν` of σ̂² and the mean and variance
/// of `ln(σ̂²/σ²)` ([`gyrocal_stats::chi2::ln_chi2_moments`]); all 0 when the curve carries
/// no intervals.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Point {
    pub tau: f64,
    pub avar: f64,
    /// `Var(σ̂²)/σ⁴ = 2/ν`.
    pub var_rel: f64,
    /// `E[ln(σ̂²/σ²)] = ψ(ν/2) − ln(ν/2)` (≈ −1/ν).
    pub ln_bias: f64,
    /// `Var[ln σ̂²] = ψ′(ν/2)` (≈ 2/ν).
    pub ln_var: f64,
}

impl Point {
    /// A point of EDF `edf` (`None`: no intervals).
    pub fn new(tau: f64, avar: f64, edf: Option<f64>) -> Self {
        let (ln_bias, ln_var) = edf.map_or((0.0, 0.0), gyrocal_stats::chi2::ln_chi2_moments);
        Point {
            tau,
            avar,
            var_rel: edf.map_or(0.0, |e| 2.0 / e),
            ln_bias,
            ln_var,
        }
    }
}

/// Most Gauss–Markov terms the selection tries.
pub(crate) const MAX_GAUSS_MARKOV: usize = 2;

/// Which optional terms a fit may use.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Terms {
    /// Angle quantization (white angle noise, `3Q²/τ²`): a sample-level effect, fitted only
    /// when the range starts within [`QUANTIZATION_TAU0`] sample periods.
    pub quantization: bool,
    /// Rate ramp (`R²τ²/2`): a drift, not noise; it stays in a model only where it
    /// lowers AICc by [`GM_EVIDENCE`] ([`without_unearned_ramp`]).
    pub rate_ramp: bool,
}

/// Quantization is a candidate term only when the fit range starts at or below this many
/// sample periods: the first range starts there ([`RANGE_START_TAU0`]), so that a
/// quantization excess at the shortest τ is modelled from the start and the range can
/// grow into it; further out its `1/τ²` is lost under the white noise, and an unneeded
/// term there only trades places with N.
pub(crate) const QUANTIZATION_TAU0: f64 = 16.0;

impl Terms {
    /// The terms a fit range starting at `tau_lo_s` may use, at sample period `tau0_s`.
    pub fn from_start(tau_lo_s: f64, tau0_s: f64) -> Self {
        Terms {
            quantization: tau_lo_s <= QUANTIZATION_TAU0 * tau0_s * (1.0 + 1e-9),
            rate_ramp: true,
        }
    }

    /// Whether IEEE column `j` (in [`TERMS`] order) may be non-zero.
    pub fn uses(self, j: usize) -> bool {
        if j == Term::Quantization.index() {
            self.quantization
        } else if j == Term::RateRamp.index() {
            self.rate_ramp
        } else {
            true
        }
    }
}

/// One fitted model on a set of points.
#[derive(Clone, Debug)]
pub(crate) struct Candidate {
    /// Correlation times of the Gauss–Markov columns, s.
    pub gm_tau: Vec<f64>,
    /// Coefficients: five IEEE terms, then one σ² per Gauss–Markov column.
    pub c: Vec<f64>,
    /// Model AVAR at the points.
    pub m: Vec<f64>,
    /// Model-error variance (relative, on ln AVAR) added to every point's `Var[ln σ̂²]`.
    pub s2: f64,
    /// −2 ln L up to a constant: `Σ ln vᵢ + eᵢ²/vᵢ`, `eᵢ` the [`log_residual`].
    pub nll: f64,
    /// Free parameters: non-zero coefficients, their correlation times, the model error.
    pub k: usize,
    /// Corrected Akaike information criterion, `nll + 2k + 2k(k+1)/(n−k−1)`.
    pub aicc: f64,
    /// The optional terms the fit could use.
    pub terms: Terms,
}

impl Candidate {
    pub fn model(&self) -> Model {
        let mut ieee = [0.0; N_TERMS];
        ieee.copy_from_slice(&self.c[..N_TERMS]);
        let mut gauss_markov: Vec<(f64, f64)> = self
            .gm_tau
            .iter()
            .zip(&self.c[N_TERMS..])
            .filter(|(_, &c)| c > 0.0)
            .map(|(&t, &c)| (c, t))
            .collect();
        gauss_markov.sort_by(|a, b| a.1.total_cmp(&b.1));
        Model { ieee, gauss_markov }
    }
}

pub(crate) fn column(j: usize, gm_tau: &[f64], tau: f64) -> f64 {
    if j < N_TERMS {
        TERMS[j].basis(tau)
    } else {
        gauss_markov_avar(tau, gm_tau[j - N_TERMS])
    }
}

/// Log residual with the bias of `ln(χ²_ν/ν)` removed.
pub(crate) fn log_residual(p: &Point, m: f64) -> f64 {
    (p.avar / m).ln() - p.ln_bias
}

/// The model-error variance by moments: `s² ≥ 0` with `Σ eᵢ²/(Var[ln σ̂ᵢ²] + s²) = dof`.
fn model_error(e: &[f64], pts: &[Point], dof: usize) -> f64 {
    let dof = dof.max(1) as f64;
    let lhs = |s2: f64| -> f64 {
        e.iter()
            .zip(pts)
            .map(|(e, p)| e * e / (p.ln_var + s2).max(1e-300))
            .sum()
    };
    if pts.iter().all(|p| p.ln_var > 0.0) && lhs(0.0) <= dof {
        return 0.0;
    }
    let (mut lo, mut hi) = (0.0f64, e.iter().map(|e| e * e).sum::<f64>() / dof + 1e-12);
    for _ in 0..80 {
        let mid = 0.5 * (lo + hi);
        if lhs(mid) > dof {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// Noise exponent α at each point from the local slope of `avar` over τ (central
/// differences; one-sided at the ends).
pub(crate) fn alphas(pts: &[Point], avar: &[f64]) -> Vec<f64> {
    let n = pts.len();
    (0..n)
        .map(|i| {
            if n < 2 {
                return 0.0;
            }
            let (a, b) = (i.saturating_sub(1), (i + 1).min(n - 1));
            alpha_of_slope((avar[b] / avar[a]).ln() / (pts[b].tau / pts[a].tau).ln())
        })
        .collect()
}

/// The covariance of the points' ln σ² estimates, `Vᵢⱼ = ρᵢⱼ √(vᵢ vⱼ)`, `vᵢ = Var[ln σ̂ᵢ²] + s²`
/// (or, `linear`, of σ̂ᵢ²/σᵢ², `vᵢ = 2/νᵢ + s²`), ρ from [`correlation`] for the pair's
/// noise type, as its Cholesky factor. A matrix the interpolated table leaves indefinite
/// is shrunk towards the diagonal until it is not.
pub(crate) fn covariance_factor(
    pts: &[Point],
    alpha: &[f64],
    s2: f64,
    linear: bool,
) -> Vec<Vec<f64>> {
    let n = pts.len();
    let v: Vec<f64> = pts
        .iter()
        .map(|p| (if linear { p.var_rel } else { p.ln_var } + s2).max(1e-300))
        .collect();
    let mut shrink = 0.0;
    loop {
        let a: Vec<Vec<f64>> = (0..n)
            .map(|i| {
                (0..n)
                    .map(|j| {
                        let r = if i == j {
                            1.0
                        } else {
                            let lag = (pts[i].tau / pts[j].tau).log2().abs();
                            (1.0 - shrink) * correlation(0.5 * (alpha[i] + alpha[j]), lag)
                        };
                        r * (v[i] * v[j]).sqrt()
                    })
                    .collect()
            })
            .collect();
        if let Some(l) = cholesky(&a) {
            return l;
        }
        shrink = if shrink == 0.0 {
            0.05
        } else {
            (shrink * 2.0).min(1.0)
        };
    }
}

/// Lower Cholesky factor of a symmetric positive-definite matrix.
fn cholesky(a: &[Vec<f64>]) -> Option<Vec<Vec<f64>>> {
    let n = a.len();
    let mut l = vec![vec![0.0; n]; n];
    for i in 0..n {
        for j in 0..=i {
            let s: f64 = a[i][j] - (0..j).map(|k| l[i][k] * l[j][k]).sum::<f64>();
            if i == j {
                if s.is_nan() || s <= 1e-12 * a[i][i] {
                    return None;
                }
                l[i][i] = s.sqrt();
            } else {
                l[i][j] = s / l[j][j];
            }
        }
    }
    Some(l)
}

/// Non-negative least squares for fixed Gauss–Markov correlation times, iterated: the
/// residuals are relative to the model, `(yᵢ − mᵢ)/mᵢ ≈ ln(yᵢ/mᵢ)`, weighted by
/// `1/(Var[ln σ̂ᵢ²] + s²)`; `s²` re-estimated each round by moments. −2 ln L for the choice of
/// terms is that of the same independent residuals. The correlation between neighbouring
/// τ enters the standard errors ([`covariance`]), not the fit: a fit that trusts it
/// shifts a whole stretch of strongly correlated long-τ points at once and can leave all
/// of them on one side.
pub(crate) fn irls(pts: &[Point], gm_tau: &[f64], terms: Terms) -> Option<Candidate> {
    let n = pts.len();
    let p = N_TERMS + gm_tau.len();
    let cols: Vec<Vec<f64>> = (0..p)
        .map(|j| {
            if j < N_TERMS && !terms.uses(j) {
                return vec![0.0; n];
            }
            pts.iter().map(|q| column(j, gm_tau, q.tau)).collect()
        })
        .collect();
    let y: Vec<f64> = pts.iter().map(|q| q.avar).collect();
    let mut m = y.clone();
    let mut s2 = if pts.iter().all(|q| q.ln_var > 0.0) {
        0.0
    } else {
        0.01
    };
    let mut c = vec![0.0; p];
    let mut k = 1;
    for _ in 0..30 {
        let w: Vec<f64> = (0..n)
            .map(|i| 1.0 / (m[i] * m[i] * (pts[i].ln_var + s2).max(1e-300)))
            .collect();
        c = nnls(&cols, &y, &w);
        let m_new: Vec<f64> = (0..n)
            .map(|i| (0..p).map(|j| c[j] * cols[j][i]).sum::<f64>())
            .collect();
        if m_new.iter().any(|v| !(*v > 0.0 && v.is_finite())) {
            return None;
        }
        k = c.iter().filter(|&&v| v > 0.0).count()
            + c[N_TERMS..].iter().filter(|&&v| v > 0.0).count()
            + 1;
        let e: Vec<f64> = (0..n).map(|i| log_residual(&pts[i], m_new[i])).collect();
        let s2_new = model_error(&e, pts, n.saturating_sub(k));
        let change = (0..n)
            .map(|i| (m_new[i] / m[i] - 1.0).abs())
            .fold(0.0, f64::max);
        let done = change < 1e-7 && (s2_new - s2).abs() <= 1e-6 * s2 + 1e-14;
        m = m_new;
        s2 = s2_new;
        if done {
            break;
        }
    }
    let nll: f64 = (0..n)
        .map(|i| {
            let v = (pts[i].ln_var + s2).max(1e-300);
            let e = log_residual(&pts[i], m[i]);
            v.ln() + e * e / v
        })
        .sum();
    let aicc = if n > k + 1 {
        nll + 2.0 * k as f64 + 2.0 * (k * (k + 1)) as f64 / (n - k - 1) as f64
    } else {
        f64::INFINITY
    };
    Some(Candidate {
        gm_tau: gm_tau.to_vec(),
        c,
        m,
        s2,
        nll,
        k,
        aicc,
        terms,
    })
}

fn better(a: Option<Candidate>, b: Option<Candidate>) -> Option<Candidate> {
    match (a, b) {
        (Some(a), Some(b)) => Some(if b.aicc < a.aicc { b } else { a }),
        (a, b) => a.or(b),
    }
}

/// Golden-section refinement of one correlation time in ln T between two grid neighbours,
/// the others held, on −2 ln L (the parameter count does not change within the bracket).
fn refine(pts: &[Point], cand: Candidate, which: usize, step: f64, terms: Terms) -> Candidate {
    let base = cand.gm_tau.clone();
    let at = |lt: f64| {
        let mut t = base.clone();
        t[which] = lt.exp();
        irls(pts, &t, terms)
    };
    let l0 = base[which].ln();
    let (mut a, mut b) = (l0 - step, l0 + step);
    let g = (5f64.sqrt() - 1.0) / 2.0;
    let mut best = cand;
    for _ in 0..14 {
        let x1 = b - g * (b - a);
        let x2 = a + g * (b - a);
        let f1 = at(x1);
        let f2 = at(x2);
        let (n1, n2) = (
            f1.as_ref().map_or(f64::INFINITY, |c| c.nll),
            f2.as_ref().map_or(f64::INFINITY, |c| c.nll),
        );
        if n1 < n2 {
            b = x2;
        } else {
            a = x1;
        }
        for f in [f1, f2].into_iter().flatten() {
            if f.aicc < best.aicc {
                best = f;
            }
        }
    }
    best
}

/// `cand` without its rate ramp unless the ramp lowers AICc by more than [`GM_EVIDENCE`]:
/// the same columns refitted with the ramp's held at zero. A ramp is a drift, not noise;
/// at the long end of the range it competes with the rate random walk for the same few
/// points, and a ramp the non-negative fit keeps by chance (a true R of zero is positive
/// in half the draws, and a steeper chance rise at the last octaves fits a ramp better
/// than K) takes K's rise and leaves both within their errors, or K at zero. So it has
/// to earn its place as a Gauss–Markov term does, by the same evidence.
pub(crate) fn without_unearned_ramp(pts: &[Point], cand: Candidate) -> Candidate {
    let j = Term::RateRamp.index();
    if cand.c[j] == 0.0 {
        return cand;
    }
    let terms = Terms {
        rate_ramp: false,
        ..cand.terms
    };
    match irls(pts, &cand.gm_tau, terms) {
        Some(c) if c.aicc < cand.aicc + GM_EVIDENCE => c,
        _ => cand,
    }
}

/// A model with more Gauss–Markov terms replaces one with fewer only if it lowers AICc by
/// more than this: Akaike weights of at least e³ ≈ 20 : 1 (Burnham and Anderson 2002,
/// §2.6: at Δ 4–7 the other model has considerably less support). The IEEE-952 terms are
/// the default description; a correlated term has to earn its place.
pub(crate) const GM_EVIDENCE: f64 = 6.0;

/// The best model on `pts`: the IEEE-952 terms alone, then with one and with two
/// Gauss–Markov terms (correlation times on a half-octave grid from τ_min/8 to τ_max,
/// each refined), each replacing the simpler only by [`GM_EVIDENCE`]; and the number of
/// candidate models compared.
pub(crate) fn select(pts: &[Point], terms: Terms) -> Option<(Candidate, usize)> {
    let lo = pts.first()?.tau;
    let hi = pts.last()?.tau;
    let step = 0.5 * std::f64::consts::LN_2;
    let grid: Vec<f64> = (0..)
        .map(|j| lo / 8.0 * (step * j as f64).exp())
        .take_while(|&t| t <= hi * 1.0001)
        .collect();
    let mut count = 1;
    let mut best = irls(pts, &[], terms).map(|c| without_unearned_ramp(pts, c));
    let take = |best: Option<Candidate>, c: Candidate| {
        let c = without_unearned_ramp(pts, c);
        match best {
            Some(b) if c.aicc >= b.aicc - GM_EVIDENCE => Some(b),
            _ => Some(c),
        }
    };
    let mut one: Option<Candidate> = None;
    for &t in &grid {
        count += 1;
        one = better(one, irls(pts, &[t], terms));
    }
    if let Some(c) = one {
        best = take(best, refine(pts, c, 0, step, terms));
    }
    if MAX_GAUSS_MARKOV >= 2 && pts.len() >= 10 {
        let mut two: Option<Candidate> = None;
        for i in 0..grid.len() {
            for j in i + 2..grid.len() {
                count += 1;
                two = better(two, irls(pts, &[grid[i], grid[j]], terms));
            }
        }
        if let Some(c) = two {
            let c = refine(pts, c, 0, step, terms);
            best = take(best, refine(pts, c, 1, step, terms));
        }
    }
    best.map(|b| (b, count))
}

/// The fit range first covers the longest τ and this many decades below them ...
const RANGE_DECADES: f64 = 3.5;
/// ... or down to this many sample periods, whichever is shorter: a sensor's digital
/// filters (the IIM-42652's UI filter reaches down to ODR/40) shape the curve only below
/// a few of their time constants, and a start inside a correlated hump would leave its
/// rising side unpredictable.
const RANGE_START_TAU0: f64 = 16.0;
/// Points the first fit range holds at least.
const MIN_POINTS: usize = 8;
/// A shorter τ joins the fit range when the fit on the range predicts it within this many
/// standard deviations (its interval, the model error and the prediction's own
/// uncertainty together) ...
const PREDICT_SIGMAS: f64 = 3.0;
/// ... or within this much in ln σ² (about 10 % in deviation): a point the model predicts
/// that well is described by it, however tight its interval.
const PREDICT_LN_AVAR: f64 = 0.2;

/// The fit range's first point and the fit on it. The range starts with the longest τ and
/// [`RANGE_DECADES`] decades or [`RANGE_START_TAU0`] sample periods below them (at least
/// [`MIN_POINTS`] points) and grows one
/// shorter τ at a time while the model fitted so far predicts the next point. The points
/// it stops at are the sensor's bandwidth region (its filters, aliasing, vibration), which
/// the model does not describe; growing from the long end means an anomaly there cannot
/// mask itself by pulling the fit towards it.
pub(crate) fn fit_range(pts: &[Point], tau0_s: f64) -> Option<(usize, Candidate, usize)> {
    let terms = |lo: usize| Terms::from_start(pts[lo].tau, tau0_s);
    let hi = pts.last()?.tau;
    let limit = (hi / 10f64.powf(RANGE_DECADES)).min(RANGE_START_TAU0 * tau0_s);
    let mut lo = pts
        .iter()
        .rposition(|p| p.tau <= limit)
        .unwrap_or(0)
        .min(pts.len().saturating_sub(MIN_POINTS));
    let (mut cand, mut count) = select(&pts[lo..], terms(lo))?;
    while lo > 0 {
        let p = &pts[lo - 1];
        let e = log_residual(p, cand.model().avar(p.tau));
        let pred = prediction_var(&pts[lo..], &cand, p.tau).unwrap_or(f64::INFINITY);
        let tol = (PREDICT_SIGMAS * (p.ln_var + cand.s2 + pred).sqrt()).max(PREDICT_LN_AVAR);
        if e.is_nan() || e.abs() > tol {
            break;
        }
        let Some((next, k)) = select(&pts[lo - 1..], terms(lo - 1)) else {
            break;
        };
        lo -= 1;
        cand = next;
        count += k;
    }
    Some((lo, cand, count))
}

/// [`fit_range`] with the range's start `tau_lo_s`, the Gauss–Markov correlation times
/// `gm_tau` (each refined as [`select`] refines them) and whether a rate ramp is in the
/// model given: the same structure fitted again, and the fits it took.
pub(crate) fn refit_range(
    pts: &[Point],
    tau0_s: f64,
    tau_lo_s: f64,
    gm_tau: &[f64],
    rate_ramp: bool,
) -> Option<(usize, Candidate, usize)> {
    let lo = pts
        .iter()
        .position(|p| p.tau >= tau_lo_s * (1.0 - 1e-9))
        .unwrap_or(0)
        .min(pts.len().saturating_sub(MIN_POINTS.min(pts.len())));
    let terms = Terms {
        rate_ramp,
        ..Terms::from_start(pts[lo].tau, tau0_s)
    };
    let step = 0.5 * std::f64::consts::LN_2;
    let mut cand = irls(&pts[lo..], gm_tau, terms)?;
    for which in 0..gm_tau.len() {
        cand = refine(&pts[lo..], cand, which, step, terms);
    }
    Some((lo, cand, 1 + 28 * gm_tau.len()))
}

/// Correlation between the ln-AVAR estimates of two octave-spaced overlapping Allan
/// variances `lag` octaves apart, for power-law noise `S_y ∝ f^α`, α = 2, 1, 0, −1, −2
/// (rows), lags 1–6 (columns). Measured by simulation (800 series of 2^15 samples each,
/// octave τ from 1 to 1024 samples, allantools 2024.6 OADEV; mean over τ).
const OCTAVE_CORRELATION: [[f64; 6]; 5] = [
    [0.383, 0.503, 0.485, 0.507, 0.482, 0.480],
    [0.420, 0.306, 0.221, 0.148, 0.095, 0.051],
    [0.507, 0.178, 0.087, 0.047, 0.014, 0.0],
    [0.682, 0.286, 0.099, 0.037, 0.025, 0.027],
    [0.889, 0.688, 0.507, 0.376, 0.283, 0.207],
];

/// Power-law exponent α of the rate noise that a local AVAR slope μ = d ln σ²/d ln τ
/// implies: μ = −α − 1 for −2 ≤ α ≤ 0 (white, flicker and random-walk rate noise);
/// slopes steeper than −1 are white or flicker angle noise, α between 0 and 2.
pub(crate) fn alpha_of_slope(mu: f64) -> f64 {
    if mu < -1.0 {
        (-2.0 * (mu + 1.0)).min(2.0)
    } else {
        (-mu - 1.0).max(-2.0)
    }
}

/// [`OCTAVE_CORRELATION`] interpolated in α and in the lag (octaves, any real ≥ 0).
fn correlation(alpha: f64, lag: f64) -> f64 {
    if lag <= 1e-9 {
        return 1.0;
    }
    let row = |r: usize| -> f64 {
        let t = &OCTAVE_CORRELATION[r];
        if lag < 1.0 {
            1.0 + (t[0] - 1.0) * lag
        } else if lag >= 6.0 {
            t[5] * (-(lag - 6.0) / 2.0).exp()
        } else {
            let i = lag.floor() as usize;
            let f = lag - i as f64;
            t[i - 1] + (t[i.min(5)] - t[i - 1]) * f
        }
    };
    let pos = (2.0 - alpha.clamp(-2.0, 2.0)).min(4.0);
    let r0 = pos.floor() as usize;
    let f = pos - r0 as f64;
    if r0 >= 4 {
        row(4)
    } else {
        row(r0) * (1.0 - f) + row(r0 + 1) * f
    }
}

/// A free parameter of a fitted candidate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Param {
    /// Coefficient j (IEEE terms first, then one Gauss–Markov σ² per column).
    Coef(usize),
    /// ln T of Gauss–Markov column k.
    LnTau(usize),
}

/// The derivative of the model's Allan variance m(τ) with respect to one free parameter.
pub(crate) fn model_derivative(cand: &Candidate, p: Param, tau: f64) -> f64 {
    match p {
        Param::Coef(j) => column(j, &cand.gm_tau, tau),
        Param::LnTau(k) => cand.c[N_TERMS + k] * gauss_markov_avar_dln_tau_c(tau, cand.gm_tau[k]),
    }
}

/// Derivatives of ln m(τ) with respect to the free parameters.
fn gradient(cand: &Candidate, params: &[Param], tau: f64) -> Vec<f64> {
    let m = cand.model().avar(tau);
    params
        .iter()
        .map(|&p| model_derivative(cand, p, tau) / m)
        .collect()
}

/// Variance of the fitted ln σ² at `tau` from the parameters' covariance.
fn prediction_var(pts: &[Point], cand: &Candidate, tau: f64) -> Option<f64> {
    let (params, cov) = covariance(pts, cand)?;
    quadratic_form(&gradient(cand, &params, tau), &cov)
}

/// `gᵀ C g`: the variance of a function with gradient `g` of parameters with covariance
/// `C` (delta method); `None` if it is not a finite non-negative number.
pub(crate) fn quadratic_form(g: &[f64], cov: &[Vec<f64>]) -> Option<f64> {
    let v: f64 = (0..g.len())
        .map(|a| (0..g.len()).map(|b| g[a] * cov[a][b] * g[b]).sum::<f64>())
        .sum();
    (v.is_finite() && v >= 0.0).then_some(v)
}

/// The free parameters of a candidate: its non-zero coefficients, then the correlation
/// times of its non-zero Gauss–Markov columns.
pub(crate) fn free_params(cand: &Candidate) -> Vec<Param> {
    let g = cand.gm_tau.len();
    let mut params: Vec<Param> = (0..N_TERMS + g)
        .filter(|&j| cand.c[j] > 0.0)
        .map(Param::Coef)
        .collect();
    params.extend(
        (0..g)
            .filter(|&k| cand.c[N_TERMS + k] > 0.0)
            .map(Param::LnTau),
    );
    params
}

/// Covariance of the free parameters by the sandwich
/// `(JᵀWJ)⁻¹ (JᵀW) V (WJ) (JᵀWJ)⁻¹`: J the Jacobian of ln m, W = diag(1/vᵢ) the weights
/// the fit used, V the covariance of the points' ln σ² (see [`covariance_factor`]). The
/// model error s² makes the errors grow with the misfit, and the correlation makes them
/// honest about how little independent information neighbouring octaves carry.
pub(crate) fn covariance(pts: &[Point], cand: &Candidate) -> Option<(Vec<Param>, Vec<Vec<f64>>)> {
    let n = pts.len();
    let params = free_params(cand);
    let q = params.len();
    if q == 0 || n < q {
        return None;
    }
    let v: Vec<f64> = pts
        .iter()
        .map(|p| (p.ln_var + cand.s2).max(1e-300))
        .collect();
    let l = covariance_factor(pts, &alphas(pts, &cand.m), cand.s2, false);
    let jac: Vec<Vec<f64>> = pts.iter().map(|p| gradient(cand, &params, p.tau)).collect();
    let fisher: Vec<Vec<f64>> = (0..q)
        .map(|a| {
            (0..q)
                .map(|b| (0..n).map(|i| jac[i][a] * jac[i][b] / v[i]).sum())
                .collect()
        })
        .collect();
    let bread = inverse(&fisher)?;
    // V = L Lᵀ, so the meat is GᵀG with G = Lᵀ W J
    let gm: Vec<Vec<f64>> = (0..n)
        .map(|r| {
            (0..q)
                .map(|a| (r..n).map(|i| l[i][r] * jac[i][a] / v[i]).sum())
                .collect()
        })
        .collect();
    let meat: Vec<Vec<f64>> = (0..q)
        .map(|a| {
            (0..q)
                .map(|b| (0..n).map(|r| gm[r][a] * gm[r][b]).sum())
                .collect()
        })
        .collect();
    let mul = |x: &[Vec<f64>], y: &[Vec<f64>]| -> Vec<Vec<f64>> {
        (0..q)
            .map(|a| {
                (0..q)
                    .map(|b| (0..q).map(|k| x[a][k] * y[k][b]).sum())
                    .collect()
            })
            .collect()
    };
    Some((params, mul(&mul(&bread, &meat), &bread)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn correlation_table_is_interpolated_within_bounds() {
        assert_eq!(correlation(0.0, 0.0), 1.0);
        assert!((correlation(0.0, 1.0) - 0.507).abs() < 1e-12);
        assert!((correlation(-2.0, 2.0) - 0.688).abs() < 1e-12);
        let mid = correlation(-0.5, 1.0);
        assert!((mid - 0.5 * (0.507 + 0.682)).abs() < 1e-12);
        for a in [-3.0, -2.0, -1.3, 0.0, 0.7, 2.0, 5.0] {
            for l in [0.1, 0.5, 1.0, 2.5, 6.0, 9.0] {
                let r = correlation(a, l);
                assert!((0.0..=1.0).contains(&r), "{a} {l} {r}");
            }
        }
    }

    #[test]
    fn model_error_solves_its_moment_equation() {
        let pts: Vec<Point> = (0..10)
            .map(|i| Point::new(i as f64 + 1.0, 1.0, Some(2e4)))
            .collect();
        let e: Vec<f64> = (0..10).map(|i| 0.05 * ((i % 3) as f64 - 1.0)).collect();
        let s2 = model_error(&e, &pts, 7);
        let lhs: f64 = e.iter().map(|e| e * e / (pts[0].ln_var + s2)).sum();
        assert!((lhs - 7.0).abs() < 1e-6, "{lhs}");
        // consistent data: no model error
        let small: Vec<f64> = e.iter().map(|e| e * 1e-3).collect();
        assert_eq!(model_error(&small, &pts, 7), 0.0);
    }
}
