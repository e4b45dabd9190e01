//! # gyrocal-noise — gyro noise terms from the Allan variance, as real sensors show them
//!
//! The overlapping Allan variance of a gyro is modelled as the IEEE Std 952-1997 (Annex C)
//! terms plus up to two first-order Gauss–Markov (exponentially correlated) terms:
//!
//! `σ²(τ) = 3Q²/τ² + N²/τ + (2 ln2/π)·B² + K²τ/3 + R²τ²/2 + Σₖ σₖ² G(τ/Tₖ)`
//!
//! with Q angle quantization (deg), N angle random walk (deg/√s), B bias instability
//! (deg/s), K rate random walk (deg/s/√s), R rate ramp (deg/s²), and Gauss–Markov terms of
//! variance σₖ² ((deg/s)²) and correlation time Tₖ (s), `G` as in [`gauss_markov_avar`].
//!
//! ## How the fit works ([`fit`])
//! * **Weights that survive a misfit.** Each point's estimate is `σ²·χ²_ν/ν` with ν its EDF
//!   (Greenhall), so its log has mean `ψ(ν/2) − ln(ν/2)` and variance `ψ′(ν/2)` (digamma,
//!   trigamma: −1/ν and 2/ν for large ν, and exact at the few degrees of freedom of the
//!   longest τ, where `2/ν` understates the variance by 30 % at ν = 3). Real sensors are
//!   not the model, and at short τ the intervals are so tight that any misfit there would
//!   dominate a plain χ² fit. So every point also carries a model-error variance `s²`,
//!   estimated with the fit (moments: `Σ eᵢ²/(ψ′(νᵢ/2) + s²)` equals the degrees of
//!   freedom). Where the model describes the curve, `s² = 0` and this is the
//!   χ² fit; where it does not, the fit becomes a relative (log) least squares and every
//!   standard error grows with the misfit.
//! * **Linear terms** by weighted non-negative least squares (Lawson–Hanson), iterated with
//!   the model's σ² in the weights (IRLS).
//! * **Gauss–Markov terms**: none, one or two, correlation times on a half-octave grid from
//!   τ_min/8 to τ_max and refined; the model with the lowest AICc wins (the parameters count
//!   the non-zero coefficients, the correlation times and `s²`), and a model with more
//!   Gauss–Markov terms must lower it by more than 6 (20 : 1 in Akaike weight). A rate
//!   ramp R, a drift rather than noise, must lower it by as much to stay: where it does
//!   not, the model is refitted without it (at the long end it competes with K for the
//!   same few points, and one kept by chance takes K's rise).
//!   Quantization is a candidate only when the range starts within 16 samples.
//! * **Fit range.** At short τ a real sensor's digital filters pull the curve below the
//!   white-noise line, and aliasing or vibration put bumps there. The range starts with the
//!   longest τ (up to T/5; longer τ have too few degrees of freedom and are shown, not
//!   fitted) and 16 samples or 3.5 decades below them, and grows one shorter τ at a time
//!   while the model fitted so far predicts the next point (within 3 standard deviations
//!   with the prediction's own uncertainty, or 10 % in deviation). The range is reported.
//! * **Standard errors** from the sandwich covariance with neighbouring octaves correlated
//!   as overlapping estimates are (a table by noise type, measured by simulation), the
//!   noise type at each τ from the model's slope; passed to the reported terms by the delta
//!   method. They hold the model error, so a poor fit cannot look precise, and none is
//!   below the term's information bound ([`bound`]: the Cramér–Rao bound of the log's
//!   spectrum under the fitted model, the smallest any unbiased estimator could state);
//!   the reporting rule below uses the larger of the two.
//!
//! ## What N, B and K mean
//! N is the white-noise level of the slope −½ region, `σ(τ)·√τ` there: the longest
//! stretch below the floor where the fitted slope is within [`WHITE_SLOPE_TOLERANCE`] of
//! −½. A Gauss–Markov term whose correlation time lies below that region (at most
//! [`BAND_LIMIT_SHARE`] of the region's start, or below the fit range) is the sensor's
//! band limit, or a hump whose tail is the −½ region itself (a phone gyro's): its tail at
//! τ ≫ T is white noise of `2σ²T`, so it is counted in N (`N² = N_w² + Σ 2σₖ²Tₖ`).
//! B is the bias instability of the floor: at the fitted curve's minimum τ_f (the
//! recommended window), `(2 ln2/π) B² = (2 ln2/π) B_f² + Σ σₖ² G(τ_f/Tₖ)` over the flicker
//! term `B_f` and the Gauss–Markov terms not counted in N whose bump, not their white
//! tail, forms the floor (`τ_f <` [`GAUSS_MARKOV_TAIL_X`]` T`) and that take at least
//! [`MIN_SHARE`] of σ² there.
//! A Gauss–Markov term slower than the rate-random-walk region (where the fitted curve
//! rises with slope +½; its correlation time at least 4× that region's end) rises there
//! as `σ²G(τ/T) ≈ (2σ²/T)·τ/3`: it is counted in K (`K² = K_m² + Σ 2σₖ²/Tₖ`).
//! Every Gauss–Markov term is reported beside N and B with `counted_in` naming the term it
//! is part of, if any; one that is neither stands alone. A term is reported only if it is positive at two standard errors and
//! takes at least [`MIN_SHARE`] of σ² at some τ of the fit range; otherwise the result
//! says why.
//!
//! The classic slope read-offs are computed alongside as a cross-check, over the fit range:
//! N from the point where the log-log slope is nearest −½ (`N = σ(τ)·√τ`, the −½ line at τ = 1 s), B from
//! the minimum (`B = σ_min / √(2 ln2/π) = σ_min / 0.664`), K from the point where the slope
//! is nearest +½ (`K = σ(τ)·√(3/τ)`, the +½ line at τ = 3 s).
//!
//! The recommended averaging window is the τ at the minimum of the fitted σ(τ) within the
//! fit range: averaging longer than that lets rate random walk (and drift) back in.
//!
//! [`characterize`] runs the whole chain on a rate series; a series with missing samples
//! goes through [`characterize_with_gaps`] (the gap-tolerant estimate).
#![deny(missing_docs)]
// Index loops in the small solvers read like the textbook algorithms.
#![allow(clippy::needless_range_loop)]

mod bootstrap;
pub mod bound;
pub mod dead_reckoning;
pub mod filter;
mod fit;
mod gmwm;
pub mod log;
mod model;
pub mod plan;

pub mod record;
mod solve;

pub use bootstrap::bootstrap_stderr;
pub use dead_reckoning::DeadReckoning;
pub use model::{
    gauss_markov_avar, gauss_markov_avar_dln_tau_c, Model, Term, FLICKER_FLOOR, N_TERMS, TERMS,
};

use fit::{covariance, fit_range, Param, Point};
use gyrocal_stats::Row;
use serde::Serialize;

/// Smallest share of the model σ² a term must reach at some τ of the fit range to be
/// identifiable.
pub const MIN_SHARE: f64 = 0.2;

/// A Gauss–Markov term whose correlation time is at most this share of the white-noise
/// region's τ is a band limit or a hump below it: its tail is white noise there, counted
/// in N.
pub const BAND_LIMIT_SHARE: f64 = 0.25;

/// Beyond this many correlation times a Gauss–Markov term's Allan variance is its white
/// tail, `σ²G(x) ≈ 2σ²/x` within 10 % (`G(x) = 2/x − 3/x² + …`): a floor there is the
/// tail's, not the term's bump, and the term is not counted in B.
pub const GAUSS_MARKOV_TAIL_X: f64 = 15.0;

/// The fit uses τ up to the log's duration divided by this.
pub const MAX_TAU_FRACTION_DIV: f64 = 5.0;

/// A term is reported only where its variance coefficient exceeds this many of its
/// standard errors; its intervals are conditional on that ([`TermEstimate::interval`]).
pub const REPORT_Z: f64 = 2.0;

/// One fitted term, in reported units.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TermEstimate {
    /// Which term.
    pub term: Term,
    /// Value in [`Term::unit`], or `None` when not identifiable.
    pub value: Option<f64>,
    /// Standard error in the same unit.
    pub stderr: Option<f64>,
    /// Largest share of σ² the term takes at a τ of the fit range (0..1).
    pub max_share: f64,
    /// Why there is no value.
    pub note: Option<String>,
}

/// How the model's coefficients are estimated from the Allan points.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Estimator {
    /// The weighted non-negative least squares of the Allan variance (each point weighted
    /// by its own EDF and the model error), terms chosen by AICc ([`fit`]).
    #[default]
    Allan,
    /// The generalized method of wavelet moments (Guerrier et al. 2013) on the same points
    /// and the structure the Allan fit chose, weighted by the points' full covariance.
    Gmwm,
}

impl std::str::FromStr for Estimator {
    type Err = String;

    /// `"allan"` or `"gmwm"`.
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "allan" => Ok(Estimator::Allan),
            "gmwm" => Ok(Estimator::Gmwm),
            _ => Err(format!("unknown estimator '{s}' (allan or gmwm)")),
        }
    }
}

/// The confidence level of a stated interval.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Level {
    /// 68.27 % (one standard error).
    P68,
    /// 95 % (1.96 standard errors).
    P95,
}

impl Level {
    /// The standard normal quantile `z` of the two-sided level.
    pub fn z(self) -> f64 {
        match self {
            Level::P68 => 1.0,
            Level::P95 => 1.959_963_984_540_054,
        }
    }

    /// The probability `α = 2·Q(z)` the interval leaves out.
    pub fn alpha(self) -> f64 {
        2.0 * gyrocal_stats::chi2::ln_normal_sf(self.z()).exp()
    }
}

impl TermEstimate {
    /// The interval at `level`, in [`Term::unit`], conditional on the term being reported.
    ///
    /// A term is reported only where its variance coefficient `c = v²` exceeds
    /// [`REPORT_Z`] standard errors `σ = 2·v·s` (the delta method on the value v and its
    /// standard error s), so a reported `ĉ` is a draw of `N(c, σ²)` given `ĉ > a = REPORT_Z·σ`,
    /// and a plain `ĉ ± zσ` would cover less often than it says (the values that pass are
    /// the high draws). The interval inverts the truncated normal's CDF, the post-selection
    /// pivot (Lee, Sun, Sun & Taylor, Ann. Statist. 44 (2016) 907, Theorem 5.2):
    ///
    /// ```text
    /// F(ĉ; μ) = 1 − Q((ĉ − μ)/σ) / Q((a − μ)/σ),   F(ĉ; μ_lo) = 1 − α/2,   F(ĉ; μ_hi) = α/2
    /// ```
    ///
    /// with `Q` the normal survival function, and is reported as `[√max(μ_lo, 0), √μ_hi]`.
    /// Far above the threshold it is `√(ĉ ± zσ)`; near it the lower bound reaches 0.
    pub fn interval(&self, level: Level) -> Option<[f64; 2]> {
        let (v, s) = (self.value?, self.stderr?);
        if !(v > 0.0 && s.is_finite() && s >= 0.0) {
            return None;
        }
        if s == 0.0 {
            return Some([v, v]);
        }
        let (c, sigma) = (v * v, 2.0 * v * s);
        let a = REPORT_Z * sigma;
        let ln_q = gyrocal_stats::chi2::ln_normal_sf;
        // ln of Q((ĉ−μ)/σ) / Q((a−μ)/σ), increasing in μ from −∞ to 0
        let ln_ratio = |mu: f64| ln_q((c - mu) / sigma) - ln_q((a - mu) / sigma);
        let alpha = level.alpha();
        let solve = |target: f64| -> f64 {
            let ln_target = target.ln();
            if ln_ratio(0.0) >= ln_target {
                return 0.0;
            }
            let (mut lo, mut hi) = (0.0, c + 40.0 * sigma);
            for _ in 0..200 {
                let mid = 0.5 * (lo + hi);
                if ln_ratio(mid) < ln_target {
                    lo = mid;
                } else {
                    hi = mid;
                }
                if hi - lo <= 1e-13 * hi {
                    break;
                }
            }
            0.5 * (lo + hi)
        };
        Some([solve(0.5 * alpha).sqrt(), solve(1.0 - 0.5 * alpha).sqrt()])
    }
}

/// A fitted first-order Gauss–Markov (exponentially correlated) term.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct GaussMarkov {
    /// Standard deviation of the correlated rate, deg/s.
    pub sigma_dps: f64,
    /// Its standard error, deg/s.
    pub sigma_dps_stderr: Option<f64>,
    /// Correlation time, s.
    pub tau_c_s: f64,
    /// Its standard error, s.
    pub tau_c_s_stderr: Option<f64>,
    /// The reported term it is counted in: `"arw_deg_per_sqrt_h"` for a term below the
    /// white-noise region (its tail `N² = 2σ²T`), `"rrw_deg_per_h_per_sqrt_h"` for one
    /// above the rate-random-walk region (its rise `K² = 2σ²/T`),
    /// `"bias_instability_deg_per_h"` for a bump that forms the floor, `None` for a term
    /// that stands alone.
    pub counted_in: Option<&'static str>,
    /// Largest share of σ² it takes at a τ of the fit range (0..1).
    pub max_share: f64,
}

/// What a Gauss–Markov term's [`GaussMarkov::counted_in`] means, in words for a table: ""
/// for a term that stands alone.
pub fn counted_in_words(counted_in: Option<&str>) -> &'static str {
    match counted_in {
        Some("arw_deg_per_sqrt_h") => " (below the white-noise region: its tail counted in N)",
        Some("rrw_deg_per_h_per_sqrt_h") => {
            " (above the rate-random-walk region: its rise counted in K)"
        }
        Some(_) => " (part of the floor: counted in B)",
        None => "",
    }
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
    /// τ at the minimum of the fitted σ(τ) within the fit range, s.
    pub tau_s: f64,
    /// Samples at the log's rate.
    pub samples: usize,
    /// The noise left after averaging that long, deg/s: the fitted Allan deviation there,
    /// or the measured one where the fit lies outside the measurement's interval
    /// ([`Window::residual_measured`]).
    pub residual_dps: f64,
    /// Whether [`Window::residual_dps`] is the measured deviation (the fitted one lay
    /// outside its interval) rather than the fitted one.
    pub residual_measured: bool,
    /// Whether the minimum is at the longest τ of the fit range (the curve is still
    /// falling: the log is too short to say where averaging stops paying).
    pub at_edge: bool,
    /// The measured overlapping Allan deviation at exactly this window, deg/s, with its
    /// interval (set by [`characterize`], which has the data).
    pub measured_dps: Option<f64>,
    /// Lower bound of the measured value's interval, deg/s.
    pub measured_ci_low_dps: Option<f64>,
    /// Upper bound of the measured value's interval, deg/s.
    pub measured_ci_high_dps: Option<f64>,
}

/// The result for one series.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct NoiseFit {
    /// Q, N, B, K, R in model order (N includes band-limit Gauss–Markov tails).
    pub terms: Vec<TermEstimate>,
    /// The Gauss–Markov terms, ascending correlation time.
    pub gauss_markov: Vec<GaussMarkov>,
    /// The fitted model in deg/s units.
    pub model: Model,
    /// τ range the fit used, s: `[first, last]`.
    pub fit_tau_range_s: [f64; 2],
    /// τ where the fitted curve first reaches slope −½ (the white-noise region), s.
    pub white_noise_tau_s: Option<f64>,
    /// χ² per degree of freedom against the intervals alone (≈1 when the model and the EDF
    /// are right; ≫ 1 on real sensors, whose curves the model only approximates); NaN for a
    /// curve without intervals.
    pub chi2_per_dof: f64,
    /// Relative standard deviation of σ² that the model does not explain (0 when it
    /// describes the curve within its intervals); added to every point's variance.
    pub model_error: f64,
    /// RMS of ln(σ_measured/σ_fitted) over the fit range: the typical relative misfit.
    pub rms_log_residual: f64,
    /// Points in the fit range.
    pub points: usize,
    /// Missing samples of the series ([`characterize_with_gaps`]); 0 otherwise.
    pub missing_samples: usize,
    /// Fitted σ(τ), deg/s, at every row given to [`fit`] (`None` below the fit range and
    /// for rows without a usable deviation).
    pub fitted_dps: Vec<Option<f64>>,
    /// The estimator of the coefficients.
    pub estimator: Estimator,
    /// How the model was chosen.
    pub selection: String,
    /// Remarks on the fit (the fit range, band limits).
    pub notes: Vec<String>,
    /// The slope read-offs.
    pub slope: SlopeReadoff,
    /// The recommended window.
    pub window: Window,
    /// The angle error of gyro-only propagation with this noise (set by [`characterize`]
    /// and [`fit`]; [`NoiseFit::dead_reckoning`] for another bias window).
    pub dead_reckoning: Option<DeadReckoning>,
    /// The information bound on the relative standard error of each term as the fit
    /// reports it, or would report it were it identifiable (in [`TERMS`] order; `None` for
    /// a term the fitted model does not have, and for a curve without its log): the
    /// smallest any unbiased estimator could state from the log's samples if the fitted
    /// model were the truth, over the band the fit sees, up to `1/(2τ₀)` with τ₀ the first
    /// fitted τ ([`bound::information`]). A term with Gauss–Markov members
    /// ([`GaussMarkov::counted_in`]) is bounded as the sum it reports, with their σ² and T
    /// as parameters (the delta method).
    #[serde(skip)]
    pub information_bound: [Option<f64>; N_TERMS],
    /// The fit's coefficients and their covariance, for quantities derived from the model.
    #[serde(skip)]
    pub(crate) cov: Option<FitCov>,
}

/// The fitted candidate's coefficients and the covariance of its free parameters.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct FitCov {
    /// Coefficients: five IEEE terms, then one σ² per Gauss–Markov column.
    pub c: Vec<f64>,
    /// The Gauss–Markov columns' correlation times, s.
    pub gm_tau: Vec<f64>,
    /// The free parameters.
    pub params: Vec<fit::Param>,
    /// Their covariance.
    pub cov: Vec<Vec<f64>>,
}

impl NoiseFit {
    /// The estimate of `term`.
    pub fn get(&self, term: Term) -> &TermEstimate {
        &self.terms[term.index()]
    }

    /// Raises every reported term's standard error to at least its information bound
    /// ([`NoiseFit::information_bound`]): an estimator that states less than the bound
    /// claims more than the log holds. The fit applies the same floor before its reporting
    /// rule (the sandwich covariance can state less where a competing term sits at zero
    /// on the non-negativity constraint); the bootstrap applies it to its spread.
    pub fn floor_stderr_at_bound(&mut self) {
        for (e, b) in self.terms.iter_mut().zip(self.information_bound) {
            if let (Some(v), Some(s), Some(b)) = (e.value, e.stderr, b) {
                e.stderr = Some(s.max(b * v));
            }
        }
    }

    /// Fitted σ²(τ), (deg/s)².
    pub fn avar(&self, tau_s: f64) -> f64 {
        self.model.avar(tau_s)
    }

    /// One reported term's σ²(τ), (deg/s)²: its asymptote line (N²/τ for N, with the band
    /// limits' tails).
    pub fn term_avar(&self, term: Term, tau_s: f64) -> f64 {
        let e = self.get(term);
        let v = e.value.unwrap_or(0.0) / term.to_reported();
        v * v * term.basis(tau_s)
    }

    /// The dead-reckoning table of this model ([`dead_reckoning`]): the 1σ angle error
    /// after integrating the rate for octave `t` from 1 s to at least a tenth of the log
    /// (`duration_s`; `None` for a curve) and one orbit, the bias the mean of the
    /// `bias_window_s` before; a 68 % band from the fit's covariance (delta method on
    /// `ln E[e²]`); `t` beyond the longest fitted τ marked extrapolated. The measured figure
    /// is left empty (the log is not at hand here; [`characterize`] fills it in).
    pub fn dead_reckoning(
        &self,
        rate_hz: f64,
        duration_s: Option<f64>,
        bias_window_s: f64,
    ) -> DeadReckoning {
        let t_s = dead_reckoning::times_s(rate_hz, duration_s.map_or(0.0, |d| d / 10.0));
        let mut sigma_deg = Vec::with_capacity(t_s.len());
        let mut sigma_deg_ci = Vec::with_capacity(t_s.len());
        for &t in &t_s {
            let (v, band) = self.dead_reckoning_at(t, bias_window_s);
            sigma_deg.push(v);
            sigma_deg_ci.push(band);
        }
        DeadReckoning {
            bias_window_s,
            extrapolated: t_s
                .iter()
                .map(|&t| t > self.fit_tau_range_s[1] * (1.0 + 1e-9))
                .collect(),
            sigma_deg_measured: vec![None; t_s.len()],
            t_s,
            sigma_deg,
            sigma_deg_ci,
            calibrated: None,
        }
    }

    /// The 1σ angle error (deg) after `t_s` with the bias from the `bias_window_s` before,
    /// and its 68 % band (see [`NoiseFit::dead_reckoning`]).
    pub fn dead_reckoning_at(&self, t_s: f64, bias_window_s: f64) -> (f64, [Option<f64>; 2]) {
        let v = dead_reckoning::model_variance(&self.model, t_s, bias_window_s);
        let band = self.cov.as_ref().and_then(|fc| {
            let g = dead_reckoning::variance_gradient(
                &fc.c,
                &fc.gm_tau,
                &fc.params,
                t_s,
                bias_window_s,
            );
            let se_ln = fit::quadratic_form(&g, &fc.cov)?.sqrt() / v;
            (v > 0.0 && se_ln.is_finite()).then(|| {
                [
                    Some(v.sqrt() * (-0.5 * se_ln).exp()),
                    Some(v.sqrt() * (0.5 * se_ln).exp()),
                ]
            })
        });
        (v.sqrt(), band.unwrap_or([None, None]))
    }

    /// Gauss–Markov term `k`'s σ²(τ), (deg/s)².
    pub fn gauss_markov_avar(&self, k: usize, tau_s: f64) -> f64 {
        self.gauss_markov.get(k).map_or(0.0, |g| {
            g.sigma_dps * g.sigma_dps * gauss_markov_avar(tau_s, g.tau_c_s)
        })
    }
}

/// Why a noise characterization could not be made.
#[derive(Clone, Debug, PartialEq)]
pub enum FitError {
    /// Fewer than 16 (valid) samples.
    TooFewSamples {
        /// Samples there are (valid ones, with gaps).
        samples: usize,
        /// Whether the count is of valid samples in a log with gaps.
        with_gaps: bool,
    },
    /// Every sample has the same value, deg/s: a stuck or disconnected sensor.
    ConstantSeries(f64),
    /// Every Allan deviation is zero.
    ZeroDeviations,
    /// Fewer than 3 usable Allan deviations.
    TooFewPoints {
        /// Usable points.
        points: usize,
        /// Samples of the log (0 for a curve).
        samples: usize,
    },
    /// The τ of a curve do not increase strictly.
    TauNotIncreasing,
    /// The least-squares system is singular.
    Singular,
    /// The bias window for dead reckoning is longer than the log.
    BiasWindowTooLong {
        /// The window asked for, s.
        window_s: f64,
        /// The log's duration, s.
        duration_s: f64,
    },
    /// The bias window for dead reckoning is not a positive number of seconds.
    BadBiasWindow(f64),
}

impl std::fmt::Display for FitError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            FitError::TooFewSamples { samples, with_gaps } => write!(
                f,
                "{samples} {}samples are too few to characterize noise (at least 16)",
                if *with_gaps { "valid " } else { "" }
            ),
            FitError::ConstantSeries(v) => write!(
                f,
                "every sample is {v} deg/s: the series is constant (a stuck or disconnected sensor?)"
            ),
            FitError::ZeroDeviations => f.write_str(
                "every Allan deviation is zero: the series is constant (a stuck or disconnected sensor?)",
            ),
            FitError::TooFewPoints { points, samples } => write!(
                f,
                "need Allan deviations at 3 or more tau to fit noise terms, got {points} (is the log long enough? {samples} samples)"
            ),
            FitError::TauNotIncreasing => f.write_str("tau must increase strictly from row to row"),
            FitError::Singular => f.write_str("the noise-term fit is singular"),
            FitError::BiasWindowTooLong { window_s, duration_s } => write!(
                f,
                "the bias window of {window_s} s is longer than the log ({duration_s} s): the bias cannot be averaged over more than the log holds"
            ),
            FitError::BadBiasWindow(w) => write!(
                f,
                "the bias window must be a positive number of seconds, got {w}"
            ),
        }
    }
}

impl std::error::Error for FitError {}

/// The white-noise region: the longest stretch of the fitted curve over `[lo, hi]` (up to
/// the floor) where the deviation's slope is within [`WHITE_SLOPE_TOLERANCE`] of −½, as
/// `[start, end]` (a log grid of 240 steps); where the slope never comes that close, the
/// point nearest −½ if it is within ¼ of it; `None` otherwise. Below the floor a curve
/// can have two such stretches, the white noise before a correlated hump and the hump's
/// white tail after it: the longer is the region the curve's N is read from.
fn white_region(model: &Model, lo: f64, hi: f64) -> Option<[f64; 2]> {
    slope_region(model, lo, hi, -0.5)
}

/// The longest stretch of the fitted curve over `[lo, hi]` where the deviation's log-log
/// slope is within [`WHITE_SLOPE_TOLERANCE`] of `slope` (see [`white_region`]).
fn slope_region(model: &Model, lo: f64, hi: f64, slope: f64) -> Option<[f64; 2]> {
    if hi.partial_cmp(&lo) != Some(std::cmp::Ordering::Greater) {
        return None;
    }
    let steps = 240;
    let grid: Vec<f64> = (0..=steps)
        .map(|k| (lo.ln() + (hi / lo).ln() * k as f64 / steps as f64).exp())
        .collect();
    let dist = |t: f64| (0.5 * model.avar_slope(t) - slope).abs();
    let near: Vec<bool> = grid
        .iter()
        .map(|&t| dist(t) <= WHITE_SLOPE_TOLERANCE)
        .collect();
    let mut best: Option<(usize, usize)> = None;
    let mut k = 0;
    while k < grid.len() {
        if !near[k] {
            k += 1;
            continue;
        }
        let start = k;
        while k + 1 < grid.len() && near[k + 1] {
            k += 1;
        }
        if best.is_none_or(|(a, b)| k - start >= b - a) {
            best = Some((start, k));
        }
        k += 1;
    }
    if let Some((a, b)) = best {
        return Some([grid[a], grid[b]]);
    }
    grid.iter()
        .copied()
        .min_by(|a, b| dist(*a).total_cmp(&dist(*b)))
        .filter(|&t| dist(t) <= 0.25)
        .map(|t| [t, t])
}

/// How close to −½ (or +½) the fitted deviation's slope stays over the white-noise (or
/// rate-random-walk) region.
pub const WHITE_SLOPE_TOLERANCE: f64 = 0.1;

/// Fits the model to overlapping-ADEV rows (deg/s) of a series sampled at `rate_hz` with
/// `n_samples` samples. Rows need `edf` for weights; rows without are given the
/// conservative `ν = N/m − 1`; with `n_samples = 0` (a curve without intervals) they get
/// no statistical weight and the fit is a relative least squares.
pub fn fit(rows: &[Row], rate_hz: f64, n_samples: usize) -> Result<NoiseFit, FitError> {
    fit_with(rows, rate_hz, n_samples, Estimator::Allan)
}

/// [`fit`] with the coefficients from `estimator`.
pub fn fit_with(
    rows: &[Row],
    rate_hz: f64,
    n_samples: usize,
    estimator: Estimator,
) -> Result<NoiseFit, FitError> {
    let mut f = fit_chosen(rows, rate_hz, n_samples, estimator)?;
    let duration = (n_samples > 0).then_some(n_samples as f64 / rate_hz);
    f.dead_reckoning = Some(f.dead_reckoning(rate_hz, duration, f.window.tau_s));
    Ok(f)
}

/// [`fit`] without the dead-reckoning table (for the callers that make it with the log at
/// hand): the model chosen, and an unidentified K's note on how long to record.
fn fit_chosen(
    rows: &[Row],
    rate_hz: f64,
    n_samples: usize,
    estimator: Estimator,
) -> Result<NoiseFit, FitError> {
    let mut f = fit_as(rows, rate_hz, n_samples, None, estimator)?;
    plan::note_missing_rrw(&mut f, rows, rate_hz, n_samples);
    Ok(f)
}

/// [`fit`] with the structure of an earlier fit `like`: its fit range and its
/// Gauss–Markov terms (their correlation times refined from `like`'s), without the choice
/// of model. A parametric bootstrap's replicates are fitted so: the spread of the terms
/// of the model that was chosen, at a few dozen weighted fits instead of thousands.
pub fn refit(
    rows: &[Row],
    rate_hz: f64,
    n_samples: usize,
    like: &NoiseFit,
) -> Result<NoiseFit, FitError> {
    fit_structured(
        rows,
        rate_hz,
        n_samples,
        like.fit_tau_range_s[0],
        &like.model,
    )
}

/// [`fit`] with a given structure: the fit range from `tau_lo_s`, and the Gauss–Markov
/// terms (their correlation times refined) and rate ramp, or its absence, of `like`,
/// without the choice of model (the planner's fit of an expected curve whose structure
/// is the prior's).
pub(crate) fn fit_structured(
    rows: &[Row],
    rate_hz: f64,
    n_samples: usize,
    tau_lo_s: f64,
    like: &Model,
) -> Result<NoiseFit, FitError> {
    fit_as(
        rows,
        rate_hz,
        n_samples,
        Some((tau_lo_s, like)),
        Estimator::Allan,
    )
}

fn fit_as(
    rows: &[Row],
    rate_hz: f64,
    n_samples: usize,
    like: Option<(f64, &Model)>,
    estimator: Estimator,
) -> Result<NoiseFit, FitError> {
    let usable = |r: &Row| r.dev.is_finite() && r.dev > 0.0 && r.tau_s > 0.0;
    let idx: Vec<usize> = (0..rows.len()).filter(|&i| usable(&rows[i])).collect();
    if idx.len() < 3 && !rows.is_empty() && rows.iter().all(|r| r.dev == 0.0) {
        return Err(FitError::ZeroDeviations);
    }
    if idx.len() < 3 {
        return Err(FitError::TooFewPoints {
            points: idx.len(),
            samples: n_samples,
        });
    }
    if idx.windows(2).any(|w| rows[w[1]].tau_s <= rows[w[0]].tau_s) {
        return Err(FitError::TauNotIncreasing);
    }
    let mut pts: Vec<Point> = idx
        .iter()
        .map(|&i| {
            let r = &rows[i];
            let edf = r.edf.filter(|e| e.is_finite() && *e > 0.0).or_else(|| {
                (n_samples > 0).then(|| ((n_samples / r.m.max(1)) as f64 - 1.0).max(1.0))
            });
            Point::new(r.tau_s, r.dev * r.dev, edf)
        })
        .collect();
    // τ beyond a fifth of the log hold fewer than about 5 degrees of freedom and no
    // reliable noise type: they are shown, not fitted
    let duration_s = n_samples as f64 / rate_hz;
    let fit_end = if n_samples > 0 {
        pts.iter()
            .rposition(|p| p.tau <= duration_s / MAX_TAU_FRACTION_DIV)
            .map_or(pts.len(), |i| (i + 1).max(3.min(pts.len())))
    } else {
        pts.len()
    };
    let fit_on = |pts: &[Point]| {
        match like {
            None => fit_range(&pts[..fit_end], 1.0 / rate_hz),
            Some((tau_lo, like)) => {
                let gm: Vec<f64> = like.gauss_markov.iter().map(|g| g.1).collect();
                let ramp = like.ieee[Term::RateRamp.index()] > 0.0;
                fit::refit_range(&pts[..fit_end], 1.0 / rate_hz, tau_lo, &gm, ramp)
            }
        }
        .ok_or(FitError::Singular)
    };
    let (mut lo, mut cand, mut candidates) = fit_on(&pts)?;
    // where fewer than 30 m-averages remain the noise type read from the data (B1) is
    // weak, and a phase noise read there would give a point the EDF of nearly every
    // overlapping term: such points weigh with the EDF of the fitted model's own noise
    // type at their τ, and the model is chosen again on the same fit range
    if n_samples > 0 {
        let model = cand.model();
        let mut changed = false;
        for (p, &i) in pts[..fit_end].iter_mut().zip(&idx) {
            let r = &rows[i];
            if n_samples / r.m.max(1) >= 30 || p.var_rel == 0.0 {
                continue;
            }
            let alpha = (-model.avar_slope(p.tau) - 1.0).round().clamp(-2.0, 1.0) as i32;
            if r.noise.is_none_or(|n| n.alpha == alpha) {
                continue;
            }
            if let Some(e) =
                gyrocal_stats::edf::edf(gyrocal_stats::Stat::Oadev, alpha, r.m, n_samples + 1)
                    .filter(|e| e.is_finite() && *e > 0.0)
            {
                *p = Point::new(p.tau, p.avar, Some(e));
                changed = true;
            }
        }
        if changed {
            match like {
                None => {
                    let range = &pts[lo..fit_end];
                    let terms = fit::Terms::from_start(range[0].tau, 1.0 / rate_hz);
                    let (c, k) = fit::select(range, terms).ok_or(FitError::Singular)?;
                    cand = c;
                    candidates += k;
                }
                Some(_) => (lo, cand, candidates) = fit_on(&pts)?,
            }
        }
    }
    let used = &pts[lo..fit_end];
    let gmwm = match estimator {
        Estimator::Allan => None,
        Estimator::Gmwm => gmwm::gmwm(used, &cand),
    };
    let gmwm_used = gmwm.is_some();
    let (cand, gmwm_cov) = match gmwm {
        Some((c, params, cov)) => (c, Some((params, cov))),
        None => (cand, None),
    };
    let model = cand.model();
    let (tau_lo, tau_hi) = (used[0].tau, used[used.len() - 1].tau);
    let n = used.len();
    let dof = n.saturating_sub(cand.k).max(1);
    let with_intervals = used.iter().filter(|p| p.ln_var > 0.0).count();
    let chi2_per_dof = if with_intervals == 0 {
        f64::NAN
    } else {
        used.iter()
            .zip(&cand.m)
            .filter(|(p, _)| p.ln_var > 0.0)
            .map(|(p, &m)| fit::log_residual(p, m).powi(2) / p.ln_var)
            .sum::<f64>()
            / dof as f64
    };
    let rms_log_residual = (used
        .iter()
        .zip(&cand.m)
        .map(|(p, &m)| (0.5 * (p.avar / m).ln()).powi(2))
        .sum::<f64>()
        / n as f64)
        .sqrt();
    let (params, cov) = gmwm_cov.unwrap_or_else(|| covariance(used, &cand).unwrap_or_default());
    let Reading {
        window,
        floor_tau,
        white,
        counted_in,
        squares,
    } = read_terms(&cand, &model, used, rate_hz, &params, &cov);
    let white_tau = white.map(|w| w[1]);
    let g = cand.gm_tau.len();
    let var_of = |grad: &dyn Fn(Param) -> f64| param_var(&params, &cov, grad);
    let share_of = |f: &dyn Fn(f64) -> f64| max_share(used, &model, f);
    // no standard error below the information bound (relative b on √c is 2b on c)
    let counted: Vec<(f64, Option<Term>)> =
        (0..g).map(|k| (cand.gm_tau[k], counted_in[k])).collect();
    let bounds = term_bounds(&model, &counted, floor_tau, tau_lo, rate_hz, n_samples);
    let mut terms = Vec::with_capacity(N_TERMS);
    for ((&term, sq), b) in TERMS.iter().zip(squares).zip(bounds) {
        let (c2, max_share) = (sq.c2, sq.max_share);
        let se_c = sq
            .var
            .map(|v| v.sqrt().max(b.map_or(0.0, |b| 2.0 * b * c2)));
        let significant = se_c.is_some_and(|s| c2 > REPORT_Z * s);
        terms.push(if c2 > 0.0 && significant && max_share >= MIN_SHARE {
            let v = c2.sqrt();
            TermEstimate {
                term,
                value: Some(v * term.to_reported()),
                stderr: se_c.map(|s| s / (2.0 * v) * term.to_reported()),
                max_share,
                note: None,
            }
        } else {
            let why = if c2 == 0.0 {
                format!(
                    "not identifiable: the fit finds no {} (the data {})",
                    term.name(),
                    term.needs()
                )
            } else if !significant {
                format!(
                    "not identifiable: {} = {:.3e} {} is within 2 standard errors of zero",
                    term.name(),
                    c2.sqrt() * term.to_reported(),
                    term.unit()
                )
            } else {
                format!(
                    "not identifiable: {} never exceeds {:.0} % of the variance at a tau of the fit range (the data {})",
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
        });
    }
    let mut gm_order: Vec<usize> = (0..g).filter(|&k| cand.c[N_TERMS + k] > 0.0).collect();
    gm_order.sort_by(|&a, &b| cand.gm_tau[a].total_cmp(&cand.gm_tau[b]));
    let gauss_markov: Vec<GaussMarkov> = gm_order
        .iter()
        .map(|&k| {
            let s2 = cand.c[N_TERMS + k];
            let t = cand.gm_tau[k];
            let sigma = s2.sqrt();
            let var_s2 = var_of(&|p| f64::from(p == Param::Coef(N_TERMS + k)));
            let var_lt = var_of(&|p| f64::from(p == Param::LnTau(k)));
            GaussMarkov {
                sigma_dps: sigma,
                sigma_dps_stderr: var_s2.map(|v| v.sqrt() / (2.0 * sigma)),
                tau_c_s: t,
                tau_c_s_stderr: var_lt.map(|v| v.sqrt() * t),
                counted_in: counted_in[k].map(|t| t.key()),
                max_share: share_of(&|x| s2 * gauss_markov_avar(x, t)),
            }
        })
        .collect();
    let mut notes = Vec::new();
    if estimator == Estimator::Gmwm && !gmwm_used {
        notes.push(
            "GMWM needs every point's EDF for its weight matrix (a curve without intervals has none) or the system was singular: the Allan fit's coefficients are reported".to_string(),
        );
    }
    if with_intervals == 0 {
        notes.push(
            "the curve carries no intervals or EDF: every point weighs the same in ln sigma^2 (a relative least squares; no EDF is assumed for a log of unknown length), and the standard errors come from the scatter about the fit".to_string(),
        );
    }
    // the floor constraint: B is a floor component, 0.664 B at most the fitted minimum
    let b = &mut terms[Term::BiasInstability.index()];
    let floor_dev = window.residual_dps;
    if let Some(v) = b.value {
        let cap = floor_dev / FLICKER_FLOOR.sqrt() * Term::BiasInstability.to_reported();
        if v > cap * (1.0 + 1e-9) {
            notes.push(format!(
                "bias instability B {v:.4e} deg/h exceeds the fitted minimum (0.664 B = {:.3e} deg/s > {floor_dev:.3e} deg/s): B is set to the floor, {cap:.4e} deg/h",
                v * FLICKER_FLOOR.sqrt() / Term::BiasInstability.to_reported()
            ));
            b.stderr = b.stderr.map(|e| e * cap / v);
            b.value = Some(cap);
        }
    }
    if lo > 0 {
        notes.push(format!(
            "fit range starts at tau {} s: the {} shorter tau are the sensor's bandwidth region (filters, aliasing, vibration), which the model does not describe",
            tau_lo, lo
        ));
    }
    for gm in &gauss_markov {
        match gm.counted_in {
            Some("arw_deg_per_sqrt_h") => notes.push(format!(
                "the Gauss-Markov term with correlation time {:.3e} s lies below the white-noise region: its tail there is white noise, counted in N",
                gm.tau_c_s
            )),
            Some("rrw_deg_per_h_per_sqrt_h") => notes.push(format!(
                "the Gauss-Markov term with correlation time {:.3e} s lies above the rate-random-walk region: its rise there is rate random walk (K^2 = 2 sigma^2/T), counted in K",
                gm.tau_c_s
            )),
            Some(_) => notes.push(format!(
                "the Gauss-Markov term with correlation time {:.3e} s forms part of the floor at tau {:.4e} s: its variance there is counted in B",
                gm.tau_c_s, floor_tau
            )),
            None => {}
        }
    }
    let mut fitted_dps = vec![None; rows.len()];
    for &i in &idx {
        if rows[i].tau_s >= tau_lo * (1.0 - 1e-12) {
            fitted_dps[i] = Some(model.avar(rows[i].tau_s).sqrt());
        }
    }
    let slope = slope_readoff(used);
    let fit_cov = (!params.is_empty()).then(|| FitCov {
        c: cand.c.clone(),
        gm_tau: cand.gm_tau.clone(),
        params: params.clone(),
        cov: cov.clone(),
    });
    Ok(NoiseFit {
        terms,
        gauss_markov,
        model,
        fit_tau_range_s: [tau_lo, tau_hi],
        white_noise_tau_s: white_tau,
        chi2_per_dof,
        model_error: cand.s2.sqrt(),
        rms_log_residual,
        points: n,
        missing_samples: 0,
        fitted_dps,
        estimator,
        selection: format!(
            "{}lowest AICc of {candidates} models (0-{} Gauss-Markov terms, every subset of non-negative terms; a Gauss-Markov term more, or a rate ramp, only where it lowers AICc by {})",
            if estimator == Estimator::Gmwm && gmwm_used {
                "GMWM (generalized method of wavelet moments, the octave points' full covariance) on the structure of the Allan fit's "
            } else {
                ""
            },
            fit::MAX_GAUSS_MARKOV,
            fit::GM_EVIDENCE
        ),
        notes,
        slope,
        window,
        dead_reckoning: None,
        information_bound: bounds,
        cov: fit_cov,
    })
}

/// The information bound on each reported term's relative standard error
/// ([`NoiseFit::information_bound`]) for `model`, whose Gauss–Markov terms are counted in
/// the terms `counted` gives by correlation time, the floor read at `floor_tau_s`, the fit
/// from `tau_lo_s` (the band up to `1/(2τ₀)`), `n_samples` at `rate_hz`.
fn term_bounds(
    model: &Model,
    counted: &[(f64, Option<Term>)],
    floor_tau_s: f64,
    tau_lo_s: f64,
    rate_hz: f64,
    n_samples: usize,
) -> [Option<f64>; N_TERMS] {
    let mut out = [None; N_TERMS];
    if n_samples == 0 {
        return out;
    }
    let duration_s = n_samples as f64 / rate_hz;
    let Some(info) = bound::information(model, rate_hz, duration_s, fit_band_hz(tau_lo_s)) else {
        return out;
    };
    for &term in &TERMS {
        let j = term.index();
        // the model's Gauss–Markov terms counted in this one, with their weights
        let members: Vec<(usize, (f64, f64))> = model
            .gauss_markov
            .iter()
            .enumerate()
            .filter(|(_, &(_, t))| {
                counted
                    .iter()
                    .any(|&(tc, into)| into == Some(term) && (tc / t - 1.0).abs() < 1e-9)
            })
            .map(|(k, &(_, t))| (k, counted_weight(term, t, floor_tau_s)))
            .collect();
        let gm = |k: usize| model.gauss_markov[k].0;
        let c2 = model.ieee[j].max(0.0) + members.iter().map(|&(k, w)| gm(k) * w.0).sum::<f64>();
        let has_term = info.params.contains(&bound::Param::Ieee(term)) || !members.is_empty();
        if c2.is_nan() || c2 <= 0.0 || !has_term {
            continue;
        }
        let member = |k: usize| members.iter().find(|m| m.0 == k).map(|m| m.1);
        let v = info.var(|p| match p {
            bound::Param::Ieee(t) if t == term => model.ieee[j],
            bound::Param::GaussMarkovVar(k) => member(k).map_or(0.0, |w| gm(k) * w.0),
            bound::Param::GaussMarkovTau(k) => member(k).map_or(0.0, |w| gm(k) * w.1),
            _ => 0.0,
        });
        out[j] = v
            .map(|v| v / (c2 * c2))
            .filter(|&v| v > 0.0 && v.is_finite())
            .map(|v| 0.5 * v.sqrt());
    }
    out
}

/// The highest frequency a fit from `tau_lo_s` sees, `1/(2τ₀)` Hz: the band of its
/// information bound.
pub(crate) fn fit_band_hz(tau_lo_s: f64) -> f64 {
    0.5 / tau_lo_s
}

/// A Gauss–Markov term's weight in the square of the reported term it is counted in (per
/// unit σ², deg/s units) and that weight's derivative in ln T, for correlation time
/// `tau_c_s` and the floor read at `floor_tau_s`: N takes the tail 2σ²T, K the rise
/// below T (`σ²G(τ/T) ≈ (2σ²/T)·τ/3` for τ ≪ T: `K² = 2σ²/T`), B the bump's σ² at the
/// floor over 2 ln2/π.
fn counted_weight(term: Term, tau_c_s: f64, floor_tau_s: f64) -> (f64, f64) {
    match term {
        Term::AngleRandomWalk => (2.0 * tau_c_s, 2.0 * tau_c_s),
        Term::RateRandomWalk => (2.0 / tau_c_s, -2.0 / tau_c_s),
        _ => (
            gauss_markov_avar(floor_tau_s, tau_c_s) / FLICKER_FLOOR,
            gauss_markov_avar_dln_tau_c(floor_tau_s, tau_c_s) / FLICKER_FLOOR,
        ),
    }
}

/// A fitted model read as the reported terms, before the reporting rules (significance,
/// share, the floor's cap).
struct Reading {
    /// The recommended window on the model.
    window: Window,
    /// The window within the fit range: the floor the terms are read at, s.
    floor_tau: f64,
    /// The white-noise region ([`white_region`]).
    white: Option<[f64; 2]>,
    /// The term each Gauss–Markov column is counted in.
    counted_in: Vec<Option<Term>>,
    /// Per term of [`TERMS`], its square with its members.
    squares: Vec<TermSquare>,
}

/// One reported term's square (deg/s units): the IEEE coefficient plus the Gauss–Markov
/// columns counted in it, its variance from the fit's covariance, and the largest share
/// of the model's variance it takes at a τ of the fit range.
struct TermSquare {
    c2: f64,
    var: Option<f64>,
    max_share: f64,
}

/// The variance of a linear combination of the fitted parameters (gradient `grad` per
/// parameter) under their covariance; `None` without a covariance.
fn param_var(params: &[Param], cov: &[Vec<f64>], grad: &dyn Fn(Param) -> f64) -> Option<f64> {
    if params.is_empty() {
        return None;
    }
    let g: Vec<f64> = params.iter().map(|&p| grad(p)).collect();
    fit::quadratic_form(&g, cov)
}

/// The largest share `f(τ)/σ²_model(τ)` over the points.
fn max_share(pts: &[Point], model: &Model, f: &dyn Fn(f64) -> f64) -> f64 {
    pts.iter()
        .map(|p| f(p.tau) / model.avar(p.tau).max(1e-300))
        .fold(0.0, f64::max)
}

/// Reads `cand` (its `model`), fitted on `used` (its covariance `params`, `cov`), as the
/// reported terms: the window and floor on the model, where each Gauss–Markov column is
/// counted, and each term's square with its variance and largest share.
fn read_terms(
    cand: &fit::Candidate,
    model: &Model,
    used: &[Point],
    rate_hz: f64,
    params: &[Param],
    cov: &[Vec<f64>],
) -> Reading {
    let (tau_lo, tau_hi) = (used[0].tau, used[used.len() - 1].tau);
    let window = recommended_window(model, tau_lo, tau_hi, rate_hz);
    let floor_tau = window.tau_s.clamp(tau_lo, tau_hi);
    let white = white_region(model, tau_lo, floor_tau);
    // the rate-random-walk region above the floor, where the curve rises with slope +½
    let rising = slope_region(model, floor_tau, tau_hi, 0.5);
    let g = cand.gm_tau.len();
    let gm_c = |k: usize| cand.c[N_TERMS + k];
    // a hump whose white tail is the −½ region even where flicker bends its slope: the tail
    // (2σ²T/τ from 4T to the floor) outweighs the white noise, over a longer stretch of τ
    // than the white noise has before the hump (from the range's start to T)
    let tail_is_the_white_region = |k: usize| {
        let t = cand.gm_tau[k];
        let tail_octaves = (floor_tau * BAND_LIMIT_SHARE / t).log2();
        let white_octaves = (t / tau_lo).log2();
        2.0 * gm_c(k) * t >= cand.c[Term::AngleRandomWalk.index()]
            && tail_octaves > white_octaves.max(0.0)
    };
    // which reported term each Gauss–Markov column is counted in: a term below the white
    // region (its tail there is white noise) in N, a bump that takes MIN_SHARE of the
    // floor in B, where the floor is the bump itself and not its white tail
    let counted_in: Vec<Option<Term>> = (0..g)
        .map(|k| {
            let t = cand.gm_tau[k];
            if gm_c(k) <= 0.0 {
                None
            } else if t <= tau_lo
                || white.is_some_and(|w| t <= BAND_LIMIT_SHARE * w[0])
                || tail_is_the_white_region(k)
            {
                Some(Term::AngleRandomWalk)
            } else if rising.is_some_and(|r| r[1] <= BAND_LIMIT_SHARE * t) {
                Some(Term::RateRandomWalk)
            } else if floor_tau < GAUSS_MARKOV_TAIL_X * t
                && gm_c(k) * gauss_markov_avar(floor_tau, t) >= MIN_SHARE * model.avar(floor_tau)
            {
                Some(Term::BiasInstability)
            } else {
                None
            }
        })
        .collect();
    let squares = TERMS
        .iter()
        .enumerate()
        .map(|(j, &term)| {
            let members: Vec<usize> = (0..g).filter(|&k| counted_in[k] == Some(term)).collect();
            let weight = |k: usize| counted_weight(term, cand.gm_tau[k], floor_tau);
            let c2 = cand.c[j] + members.iter().map(|&k| gm_c(k) * weight(k).0).sum::<f64>();
            let var = param_var(params, cov, &|p| match p {
                Param::Coef(i) if i == j => 1.0,
                Param::Coef(i) if i >= N_TERMS && members.contains(&(i - N_TERMS)) => {
                    weight(i - N_TERMS).0
                }
                Param::LnTau(k) if members.contains(&k) => gm_c(k) * weight(k).1,
                _ => 0.0,
            });
            let max_share = max_share(used, model, &|t| {
                cand.c[j] * term.basis(t)
                    + members
                        .iter()
                        .map(|&k| gm_c(k) * gauss_markov_avar(t, cand.gm_tau[k]))
                        .sum::<f64>()
            });
            TermSquare { c2, var, max_share }
        })
        .collect();
    Reading {
        window,
        floor_tau,
        white,
        counted_in,
        squares,
    }
}

/// The graphical method on the measured points of the fit range (below it a filter's
/// roll-off would read as a rising slope).
fn slope_readoff(pts: &[Point]) -> SlopeReadoff {
    let dev = |p: &Point| p.avar.sqrt();
    // local log-log slope at each interior point (central difference)
    let slopes: Vec<(usize, f64)> = (1..pts.len().saturating_sub(1))
        .map(|i| {
            let (a, b) = (&pts[i - 1], &pts[i + 1]);
            (i, (dev(b) / dev(a)).ln() / (b.tau / a.tau).ln())
        })
        .collect();
    let nearest = |target: f64| {
        slopes
            .iter()
            .filter(|(_, s)| (s - target).abs() <= 0.25)
            .min_by(|a, b| (a.1 - target).abs().total_cmp(&(b.1 - target).abs()))
            .map(|&(i, _)| i)
    };
    let arw = nearest(-0.5).map(|i| (dev(&pts[i]) * pts[i].tau.sqrt() * 60.0, pts[i].tau));
    let rrw = nearest(0.5).map(|i| {
        (
            dev(&pts[i]) * (3.0 / pts[i].tau).sqrt() * 216_000.0,
            pts[i].tau,
        )
    });
    let (imin, min) = pts
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.avar.total_cmp(&b.1.avar))
        .map(|(i, p)| (i, dev(p)))
        .unwrap_or((0, f64::NAN));
    SlopeReadoff {
        arw_deg_per_sqrt_h: arw.map(|a| a.0),
        arw_tau_s: arw.map(|a| a.1),
        bias_instability_deg_per_h: min / FLICKER_FLOOR.sqrt() * 3600.0,
        bias_instability_tau_s: pts.get(imin).map_or(f64::NAN, |p| p.tau),
        rrw_deg_per_h_per_sqrt_h: rrw.map(|a| a.0),
        rrw_tau_s: rrw.map(|a| a.1),
    }
}

/// τ minimizing the fitted σ²(τ) over `[lo, hi]` (log-spaced search, then golden section),
/// rounded to whole samples.
fn recommended_window(model: &Model, lo: f64, hi: f64, rate_hz: f64) -> Window {
    let (llo, lhi) = (lo.ln(), hi.ln());
    let steps = 400;
    let at = |k: usize| (llo + (lhi - llo) * k as f64 / steps as f64).exp();
    let kbest = (0..=steps)
        .min_by(|&a, &b| model.avar(at(a)).total_cmp(&model.avar(at(b))))
        .unwrap_or(0);
    let (mut a, mut b) = (
        at(kbest.saturating_sub(1)).ln(),
        at((kbest + 1).min(steps)).ln(),
    );
    let g = (5f64.sqrt() - 1.0) / 2.0;
    for _ in 0..60 {
        let x1 = b - g * (b - a);
        let x2 = a + g * (b - a);
        if model.avar(x1.exp()) < model.avar(x2.exp()) {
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
        residual_dps: model.avar(tau_s).sqrt(),
        residual_measured: false,
        at_edge: kbest == steps,
        measured_dps: None,
        measured_ci_low_dps: None,
        measured_ci_high_dps: None,
    }
}

/// The window never leaves more than this multiple of the smallest measured deviation
/// over the fit range.
pub const WINDOW_MAX_OVER_MEASURED_MIN: f64 = 1.15;

/// One measured overlapping Allan deviation at `m` samples with its interval, deg/s.
type Measured = Option<(f64, Option<f64>, Option<f64>)>;

/// Ties the recommended window to the log it came from: the measured deviation at the
/// window (`measure(m)`, with its interval) is stated beside the fitted one, and becomes
/// the residual where the fit lies outside that interval; a window whose measured
/// deviation exceeds [`WINDOW_MAX_OVER_MEASURED_MIN`] times the smallest measured
/// deviation of the fit range (a fitted minimum the data do not bear out) moves to that
/// measured minimum, with a note.
fn settle_window(
    f: &mut NoiseFit,
    rows: &[Row],
    rate_hz: f64,
    measure: &dyn Fn(usize) -> Measured,
) {
    let [lo, hi] = f.fit_tau_range_s;
    let in_range = |r: &&Row| {
        r.tau_s >= lo * (1.0 - 1e-9)
            && r.tau_s <= hi * (1.0 + 1e-9)
            && r.dev.is_finite()
            && r.dev > 0.0
    };
    let min_row = rows
        .iter()
        .filter(in_range)
        .min_by(|a, b| a.dev.total_cmp(&b.dev));
    let mut got = measure(f.window.samples);
    if let (Some((dev, ..)), Some(r)) = (got, min_row) {
        if dev > WINDOW_MAX_OVER_MEASURED_MIN * r.dev && r.m != f.window.samples {
            f.notes.push(format!(
                "the fitted curve's minimum at tau {:.4e} s leaves a measured {:.3e} deg/s, more than {} times the smallest measured deviation ({:.3e} deg/s at tau {:.4e} s): the window is that measured minimum",
                f.window.tau_s, dev, WINDOW_MAX_OVER_MEASURED_MIN, r.dev, r.tau_s
            ));
            f.window.samples = r.m;
            f.window.tau_s = r.m as f64 / rate_hz;
            f.window.residual_dps = f.model.avar(f.window.tau_s).sqrt();
            f.window.at_edge = r.tau_s >= hi * (1.0 - 1e-9);
            got = measure(r.m).or(Some((r.dev, r.ci_low, r.ci_high)));
        }
    }
    if let Some((dev, cl, ch)) = got {
        f.window.measured_dps = Some(dev);
        f.window.measured_ci_low_dps = cl;
        f.window.measured_ci_high_dps = ch;
        let outside = match (cl, ch) {
            (Some(l), Some(h)) => !(l..=h).contains(&f.window.residual_dps),
            _ => false,
        };
        if outside {
            f.window.residual_dps = dev;
            f.window.residual_measured = true;
        }
    }
}

/// What [`characterize_with`] is asked for besides the series.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Settings {
    /// Confidence level of the Allan intervals.
    pub ci_level: f64,
    /// Dead reckoning's bias window, s (`None`: the recommended averaging window).
    pub bias_window_s: Option<f64>,
    /// The estimator of the coefficients.
    pub estimator: Estimator,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            ci_level: gyrocal_stats::DEFAULT_CI_LEVEL,
            bias_window_s: None,
            estimator: Estimator::Allan,
        }
    }
}

/// Overlapping Allan deviation at octave τ (with intervals at `ci_level`) of a rate series
/// in deg/s, the model fit on it, and the measured deviation at the recommended window:
/// the whole of `gyrocal noise` for one axis. Missing samples (NaN: lost frames, time gaps)
/// go to [`characterize_with_gaps`].
pub fn characterize(
    rate_dps: &[f64],
    rate_hz: f64,
    ci_level: f64,
) -> Result<(Vec<Row>, NoiseFit), FitError> {
    characterize_with(rate_dps.to_vec(), rate_hz, &settings_at(ci_level))
}

fn settings_at(ci_level: f64) -> Settings {
    Settings {
        ci_level,
        ..Settings::default()
    }
}

/// [`characterize`] of a series it may take over: its values become the phase in place,
/// so a long log is held once.
pub fn characterize_owned(
    rate_dps: Vec<f64>,
    rate_hz: f64,
    ci_level: f64,
) -> Result<(Vec<Row>, NoiseFit), FitError> {
    characterize_with(rate_dps, rate_hz, &settings_at(ci_level))
}

/// [`characterize_owned`] with every setting: the Allan curve, the fit, the measured
/// deviation at the window, and the dead-reckoning table (model, band and the figure
/// measured on the log itself) for the settings' bias window.
pub fn characterize_with(
    rate_dps: Vec<f64>,
    rate_hz: f64,
    settings: &Settings,
) -> Result<(Vec<Row>, NoiseFit), FitError> {
    if !usable(&rate_dps)? {
        return characterize_gaps_with(&rate_dps, rate_hz, settings);
    }
    let phase = gyrocal_stats::rate_into_phase(rate_dps, rate_hz);
    characterize_phase(&phase, rate_hz, settings, None)
}

/// [`characterize_owned`] fitted with the structure of `like` ([`refit`]): a bootstrap
/// replicate of the series `like` was fitted on.
pub fn characterize_like(
    rate_dps: Vec<f64>,
    rate_hz: f64,
    ci_level: f64,
    like: &NoiseFit,
) -> Result<(Vec<Row>, NoiseFit), FitError> {
    if !usable(&rate_dps)? {
        return Err(FitError::TooFewSamples {
            samples: rate_dps.iter().filter(|v| v.is_finite()).count(),
            with_gaps: true,
        });
    }
    let phase = gyrocal_stats::rate_into_phase(rate_dps, rate_hz);
    characterize_phase(&phase, rate_hz, &settings_at(ci_level), Some(like))
}

/// Whether `rate_dps` can be characterized without gaps (`false`: it has missing
/// samples), or why it cannot be at all.
fn usable(rate_dps: &[f64]) -> Result<bool, FitError> {
    if rate_dps.len() < 16 {
        return Err(FitError::TooFewSamples {
            samples: rate_dps.len(),
            with_gaps: false,
        });
    }
    if rate_dps.iter().any(|v| !v.is_finite()) {
        return Ok(false);
    }
    if rate_dps.iter().all(|&v| v == rate_dps[0]) {
        return Err(FitError::ConstantSeries(rate_dps[0]));
    }
    Ok(true)
}

/// The bias window the settings ask for (the recommended window by default), checked
/// against the log's duration.
fn bias_window(f: &NoiseFit, settings: &Settings, duration_s: f64) -> Result<f64, FitError> {
    let tb = settings.bias_window_s.unwrap_or(f.window.tau_s);
    if !(tb > 0.0 && tb.is_finite()) {
        return Err(FitError::BadBiasWindow(tb));
    }
    if tb > duration_s {
        return Err(FitError::BiasWindowTooLong {
            window_s: tb,
            duration_s,
        });
    }
    Ok(tb)
}

/// The dead-reckoning table of `f` for the settings, with the figure measured on the phase
/// `x` (deg; `gaps` as in [`dead_reckoning::measured_sigma_deg`]).
fn dead_reckoning_of(
    f: &NoiseFit,
    x: &[f64],
    gaps: Option<&[u32]>,
    rate_hz: f64,
    settings: &Settings,
) -> Result<DeadReckoning, FitError> {
    let n = x.len() - 1;
    let duration_s = n as f64 / rate_hz;
    let tb = bias_window(f, settings, duration_s)?;
    let mut dr = f.dead_reckoning(rate_hz, Some(duration_s), tb);
    let n_b = ((tb * rate_hz).round() as usize).max(1);
    for (k, &t) in dr.t_s.iter().enumerate() {
        let n_t = (t * rate_hz).round() as usize;
        dr.sigma_deg_measured[k] = dead_reckoning::measured_sigma_deg(x, gaps, n_t, n_b);
    }
    Ok(dr)
}

/// [`characterize`] from the phase (N + 1 points) of a gap-free rate series, the model
/// chosen, or with the structure of `like`.
fn characterize_phase(
    phase: &[f64],
    rate_hz: f64,
    settings: &Settings,
    like: Option<&NoiseFit>,
) -> Result<(Vec<Row>, NoiseFit), FitError> {
    use gyrocal_stats::{analyze, averaging_factors, Stat, TauSpec};
    let ci_level = settings.ci_level;
    let ms = averaging_factors(Stat::Oadev, &TauSpec::Octave, phase.len(), rate_hz);
    let rows = analyze(Stat::Oadev, phase, rate_hz, &ms, ci_level);
    let n_samples = phase.len() - 1;
    if let Some(like) = like {
        let f = refit(&rows, rate_hz, n_samples, like)?;
        return Ok((rows, f));
    }
    let mut f = fit_chosen(&rows, rate_hz, n_samples, settings.estimator)?;
    settle_window(&mut f, &rows, rate_hz, &|m| {
        (2 * m < phase.len())
            .then(|| {
                analyze(Stat::Oadev, phase, rate_hz, &[m], ci_level)
                    .first()
                    .map(|r| (r.dev, r.ci_low, r.ci_high))
            })
            .flatten()
    });
    f.dead_reckoning = Some(dead_reckoning_of(&f, phase, None, rate_hz, settings)?);
    Ok((rows, f))
}

/// [`characterize`] of a series with missing samples (NaN): the gap-tolerant overlapping
/// Allan deviation (pairs of adjacent m-sample means that contain no missing sample, as
/// allantools' `gradev`), the noise type at each τ from the longest unbroken stretch (lag-1
/// ACF or B1 there; a τ too long for it takes the last type found), and the EDF of that type
/// for a gap-free series with as many overlapping terms (Greenhall's algorithm with
/// N = n + 2m, n the terms the gaps leave): where the gaps leave few windows, the interval
/// is as wide as those few windows make it.
pub fn characterize_with_gaps(
    rate_dps: &[f64],
    rate_hz: f64,
    ci_level: f64,
) -> Result<(Vec<Row>, NoiseFit), FitError> {
    characterize_gaps_with(rate_dps, rate_hz, &settings_at(ci_level))
}

/// [`characterize_with_gaps`] with every setting ([`characterize_with`]).
fn characterize_gaps_with(
    rate_dps: &[f64],
    rate_hz: f64,
    settings: &Settings,
) -> Result<(Vec<Row>, NoiseFit), FitError> {
    let ci_level = settings.ci_level;
    use gyrocal_stats::{
        allan_with_gaps_rate, analyze_with_gaps, averaging_factors, confidence_interval, edf,
        longest_valid_run, Stat, TauSpec,
    };
    let valid = rate_dps.iter().filter(|v| v.is_finite()).count();
    if valid < 16 {
        return Err(FitError::TooFewSamples {
            samples: valid,
            with_gaps: true,
        });
    }
    let run = longest_valid_run(rate_dps);
    let ms = averaging_factors(Stat::Oadev, &TauSpec::Octave, rate_dps.len() + 1, rate_hz);
    let rows = analyze_with_gaps(Stat::Oadev, rate_dps, false, rate_hz, &ms, ci_level);
    let mut f = fit_chosen(&rows, rate_hz, valid, settings.estimator)?;
    f.missing_samples = rate_dps.len() - valid;
    settle_window(&mut f, &rows, rate_hz, &|m| {
        let (dev, n) = allan_with_gaps_rate(rate_dps, m, 1);
        (n > 0 && dev.is_finite()).then(|| {
            let id = rows.iter().rev().find(|r| r.m <= m).and_then(|r| r.noise);
            let ci = id
                .and_then(|id| edf::edf(Stat::Oadev, id.alpha, m, n + 2 * m))
                .map(|e| confidence_interval(dev, e, ci_level));
            (dev, ci.map(|c| c.0), ci.map(|c| c.1))
        })
    });
    f.notes.push(format!(
        "{} of {} samples are missing: gap-tolerant overlapping Allan deviation, noise types from the longest unbroken stretch ({} samples)",
        rate_dps.len() - valid,
        rate_dps.len(),
        run.len()
    ));
    // the phase with the missing samples as zero rate, and the gaps before each point
    let mean = rate_dps.iter().filter(|v| v.is_finite()).sum::<f64>() / valid as f64;
    let mut x = Vec::with_capacity(rate_dps.len() + 1);
    let mut gaps = Vec::with_capacity(rate_dps.len() + 1);
    let (mut acc, mut missing) = (0.0, 0u32);
    x.push(0.0);
    gaps.push(0);
    for &v in rate_dps {
        if v.is_finite() {
            acc += (v - mean) / rate_hz;
        } else {
            missing += 1;
        }
        x.push(acc);
        gaps.push(missing);
    }
    f.dead_reckoning = Some(dead_reckoning_of(&f, &x, Some(&gaps), rate_hz, settings)?);
    Ok((rows, f))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn estimate(value: f64, stderr: f64) -> TermEstimate {
        TermEstimate {
            term: Term::BiasInstability,
            value: Some(value),
            stderr: Some(stderr),
            max_share: 1.0,
            note: None,
        }
    }

    #[test]
    fn far_above_the_threshold_the_interval_is_the_plain_one() {
        let (v, s) = (2.0, 0.002);
        for level in [Level::P68, Level::P95] {
            let [lo, hi] = estimate(v, s).interval(level).unwrap();
            let half = level.z() * 2.0 * v * s;
            assert!(
                (lo - (v * v - half).sqrt()).abs() < 1e-9,
                "{level:?} lo {lo}"
            );
            assert!(
                (hi - (v * v + half).sqrt()).abs() < 1e-9,
                "{level:?} hi {hi}"
            );
        }
        assert!((Level::P68.alpha() - 0.317_310_507_862_914).abs() < 1e-12);
        assert!((Level::P95.alpha() - 0.05).abs() < 1e-12);
    }

    /// Draws of `ĉ ~ N(c, σ²)` kept only above `REPORT_Z·σ`, as the fit reports them: the
    /// intervals cover the truth at their level among the kept draws, where the plain
    /// `ĉ ± zσ` does not.
    #[test]
    fn intervals_cover_at_their_level_among_the_reported_values() {
        let sigma = 1.0;
        let mut rng = gyrocal_sim::Rng::new(7);
        for c_true in [0.5, 1.0, 2.0, 3.0] {
            let (mut kept, mut cover68, mut cover95, mut plain68) = (0u32, 0u32, 0u32, 0u32);
            while kept < 10_000 {
                let c = c_true + sigma * rng.normal();
                if c <= REPORT_Z * sigma {
                    continue;
                }
                kept += 1;
                let (v, s) = (c.sqrt(), sigma / (2.0 * c.sqrt()));
                let e = estimate(v, s);
                let truth = c_true.sqrt();
                let [lo, hi] = e.interval(Level::P68).unwrap();
                cover68 += u32::from(lo <= truth && truth <= hi);
                let [lo, hi] = e.interval(Level::P95).unwrap();
                cover95 += u32::from(lo <= truth && truth <= hi);
                plain68 += u32::from((c - c_true).abs() <= sigma);
            }
            let share = |n: u32| f64::from(n) / f64::from(kept);
            assert!(
                (share(cover68) - 0.6827).abs() < 0.015,
                "c {c_true}: 68 % covers {}",
                share(cover68)
            );
            assert!(
                (share(cover95) - 0.95).abs() < 0.01,
                "c {c_true}: 95 % covers {}",
                share(cover95)
            );
            if c_true < REPORT_Z * sigma {
                assert!(
                    share(plain68) < 0.6,
                    "c {c_true}: plain covers {}",
                    share(plain68)
                );
            }
        }
    }
}
