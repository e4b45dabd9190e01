//! How long to record: the log length at which the noise fit pins a term down to a wanted
//! relative standard error.
//!
//! The expected Allan curve of a prior model on a log of duration `D` at `rate_hz` has, at
//! each octave τ, the value `σ²(τ)` of the model and the EDF of Greenhall's algorithm for
//! the noise type the model's slope gives there (integer α, [`gyrocal_stats::edf`]). That
//! curve is fitted exactly as `gyrocal noise` fits a measured one ([`crate::fit()`]: the same
//! τ up to `D/5`, weights, model selection, identifiability rules and sandwich covariance
//! with correlated octaves), so the standard error it states is the one `gyrocal noise`
//! would state for a log of that length whose curve is the expected one. The shortest
//! duration that reaches the target is found on a grid of quarter octaves in `D` and then
//! by bisection; a term counts as reached only where the fit would report it at all
//! (positive at two standard errors, at least [`crate::MIN_SHARE`] of the variance at some
//! fitted τ) and stays reached over the next half octave of `D`, which skips the small
//! steps a new octave of τ makes.
//!
//! Beside it, the information bound's length ([`duration_for_bound`]): the shortest log at
//! which no unbiased estimator could state the term within the target if the prior is the
//! truth ([`crate::bound`]); the fit's length is at or above it.

use crate::{fit, FitError, Model, NoiseFit, Term, TERMS};
use gyrocal_stats::{edf, Row, Stat};
use std::fmt::Write as _;

/// Shortest log the planner considers, s.
pub const MIN_DURATION_S: f64 = 10.0;
/// Longest log the planner considers, s (one year).
pub const MAX_DURATION_S: f64 = 365.0 * 86_400.0;

/// Why a plan cannot be made.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum PlanError {
    /// The sample rate is not a positive number of Hz.
    BadRate(f64),
    /// A target is not a relative error between 0 and 1 (exclusive).
    BadTarget {
        /// The term.
        term: Term,
        /// The value given (a fraction).
        relative_stderr: f64,
    },
    /// The prior does not have the term a target asks for.
    TermNotInPrior(Term),
    /// The prior has no noise at all.
    EmptyPrior,
    /// A duration is not a positive number of seconds.
    BadDuration(f64),
}

impl std::fmt::Display for PlanError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            PlanError::BadRate(r) => write!(f, "the sample rate must be a positive number of Hz, got {r}"),
            PlanError::BadTarget { term, relative_stderr } => write!(
                f,
                "the target for {} must be a relative standard error above 0 % and below 100 %, got {} %",
                term.name(),
                relative_stderr * 100.0
            ),
            PlanError::TermNotInPrior(t) => write!(
                f,
                "the prior has no {} (it is zero or not identifiable there): give its expected value to plan for it",
                t.name()
            ),
            PlanError::EmptyPrior => f.write_str("the prior has no noise term: nothing to plan"),
            PlanError::BadDuration(d) => write!(f, "the duration must be a positive number of seconds, got {d}"),
        }
    }
}

impl std::error::Error for PlanError {}

/// The expected octave Allan curve (OADEV, deg/s) of `model` on a log of `duration_s` at
/// `rate_hz`, with Greenhall's EDF for the noise type of the model's slope at each τ.
pub fn expected_rows(model: &Model, rate_hz: f64, duration_s: f64) -> Vec<Row> {
    let n = (duration_s * rate_hz).round().max(2.0) as usize;
    let ms = gyrocal_stats::averaging_factors(
        Stat::Oadev,
        &gyrocal_stats::TauSpec::Octave,
        n + 1,
        rate_hz,
    );
    ms.iter()
        .filter_map(|&m| {
            let tau = m as f64 / rate_hz;
            let avar = model.avar(tau);
            let alpha = fit::alpha_of_slope(model.avar_slope(tau)).round() as i32;
            let e = edf::edf(Stat::Oadev, alpha.clamp(-2, 2), m, n + 1)?;
            (avar > 0.0 && avar.is_finite()).then(|| Row {
                m,
                tau_s: tau,
                dev: avar.sqrt(),
                n: (n + 1).saturating_sub(2 * m),
                noise: None,
                edf: Some(e),
                ci_low: None,
                ci_high: None,
            })
        })
        .collect()
}

/// The fit `gyrocal noise` would make of the expected curve of `model` on a log of
/// `duration_s` ([`expected_rows`]).
///
/// The curve is the prior's own, so the model selection of [`crate::fit()`] would return
/// the prior's structure; it is fitted with that structure given (its Gauss–Markov terms'
/// correlation times refined, the range from the first τ), which is the same fit without
/// the search over thousands of candidate models.
pub fn expected_fit(model: &Model, rate_hz: f64, duration_s: f64) -> Result<NoiseFit, FitError> {
    let n = (duration_s * rate_hz).round().max(2.0) as usize;
    let rows = expected_rows(model, rate_hz, duration_s);
    let lo = rows.first().map_or(0.0, |r| r.tau_s);
    crate::fit_structured(&rows, rate_hz, n, lo, model)
}

/// The relative standard error (stderr / value) `f` states for `term`, or `None` where it
/// does not report the term.
pub fn relative_stderr(f: &NoiseFit, term: Term) -> Option<f64> {
    let e = f.get(term);
    e.value
        .zip(e.stderr)
        .filter(|(v, _)| *v > 0.0)
        .map(|(v, s)| s / v)
}

/// Checks a prior and rate for planning.
fn check(model: &Model, rate_hz: f64) -> Result<(), PlanError> {
    if !(rate_hz > 0.0 && rate_hz.is_finite()) {
        return Err(PlanError::BadRate(rate_hz));
    }
    if model.ieee.iter().all(|&c| c <= 0.0) && model.gauss_markov.iter().all(|g| g.0 <= 0.0) {
        return Err(PlanError::EmptyPrior);
    }
    Ok(())
}

/// Whether the term has a non-zero coefficient in the prior.
fn in_prior(model: &Model, term: Term) -> bool {
    model.ieee[term.index()] > 0.0
        || (term == Term::AngleRandomWalk && !model.gauss_markov.is_empty())
        || (term == Term::BiasInstability && !model.gauss_markov.is_empty())
}

/// The shortest log (s) at `rate_hz` whose fit states `term` within `target` relative
/// standard error, or `None` if no log up to [`MAX_DURATION_S`] does.
pub fn duration_for(
    model: &Model,
    rate_hz: f64,
    term: Term,
    target: f64,
) -> Result<Option<f64>, PlanError> {
    check(model, rate_hz)?;
    if !(target > 0.0 && target < 1.0) {
        return Err(PlanError::BadTarget {
            term,
            relative_stderr: target,
        });
    }
    if !in_prior(model, term) {
        return Err(PlanError::TermNotInPrior(term));
    }
    let reached = |d: f64| {
        expected_fit(model, rate_hz, d)
            .ok()
            .and_then(|f| relative_stderr(&f, term))
            .is_some_and(|r| r <= target)
    };
    Ok(shortest(rate_hz, reached))
}

/// The shortest log (s) at `rate_hz` that is `reached` and stays so: on a grid of quarter
/// octaves in `D` from [`MIN_DURATION_S`] (or 64 samples), the first length reached
/// together with the next two, then bisection in `ln D` from the length before; `None` if
/// none up to [`MAX_DURATION_S`] is.
fn shortest(rate_hz: f64, reached: impl Fn(f64) -> bool) -> Option<f64> {
    let start = MIN_DURATION_S.max(64.0 / rate_hz);
    let step = 2f64.powf(0.25);
    let grid: Vec<f64> = (0..)
        .map(|k| start * step.powi(k))
        .take_while(|&d| d <= MAX_DURATION_S * step)
        .collect();
    // each grid length tried once, and only as far as the first one that stays reached
    let mut ok: Vec<Option<bool>> = vec![None; grid.len()];
    let mut at = |i: usize| *ok[i].get_or_insert_with(|| reached(grid[i]));
    let k = (0..grid.len()).find(|&k| (k..(k + 3).min(grid.len())).all(&mut at))?;
    if k == 0 {
        return Some(grid[0]);
    }
    let (mut lo, mut hi) = (grid[k - 1], grid[k]);
    for _ in 0..10 {
        let mid = (lo * hi).sqrt();
        if reached(mid) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    Some(hi)
}

/// One term's expected precision on a log of a given length ([`at_duration`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TermAt {
    /// The term.
    pub term: Term,
    /// The relative standard error the fit would state ([`relative_stderr`] of the
    /// expected fit); `None` for a term it would not report.
    pub relative_stderr: Option<f64>,
    /// Its information bound ([`NoiseFit::information_bound`] of the expected fit); `None`
    /// for a term the prior does not have.
    pub information_bound: Option<f64>,
}

/// The expected precision of every term on a log of `duration_s`, in [`TERMS`] order.
pub fn at_duration(model: &Model, rate_hz: f64, duration_s: f64) -> Result<Vec<TermAt>, PlanError> {
    check(model, rate_hz)?;
    if !(duration_s > 0.0 && duration_s.is_finite()) {
        return Err(PlanError::BadDuration(duration_s));
    }
    let f = expected_fit(model, rate_hz, duration_s);
    let bound = bound_of(model, rate_hz, duration_s, f.as_ref().ok());
    Ok(TERMS
        .iter()
        .map(|&term| TermAt {
            term,
            relative_stderr: f.as_ref().ok().and_then(|f| relative_stderr(f, term)),
            information_bound: bound[term.index()],
        })
        .collect())
}

/// The information bound on every term's relative standard error for a log of
/// `duration_s` at `rate_hz`, in [`TERMS`] order: [`NoiseFit::information_bound`] of the
/// expected fit `fit` (a term as the fit would report it, Gauss–Markov tails counted in N
/// included; the spectrum up to the Nyquist frequency), or, without one, of the prior's
/// IEEE terms alone ([`crate::bound::relative_stderr_bound`]); `None` for a term the prior
/// does not have.
fn bound_of(
    model: &Model,
    rate_hz: f64,
    duration_s: f64,
    fit: Option<&NoiseFit>,
) -> [Option<f64>; crate::N_TERMS] {
    fit.map_or_else(
        || crate::bound::relative_stderr_bound(model, rate_hz, duration_s, rate_hz / 2.0),
        |f| f.information_bound,
    )
}

/// The shortest log (s) at `rate_hz` at which the information bound on `term`
/// ([`NoiseFit::information_bound`] of the expected fit) is at most `target`, on the grid
/// of [`duration_for`]; `None` if no log up to [`MAX_DURATION_S`] reaches it.
pub fn duration_for_bound(model: &Model, rate_hz: f64, term: Term, target: f64) -> Option<f64> {
    shortest(rate_hz, |d| {
        let f = expected_fit(model, rate_hz, d).ok();
        bound_of(model, rate_hz, d, f.as_ref())[term.index()].is_some_and(|r| r <= target)
    })
}

/// The largest rate random walk K (deg/s/√s) the measured curve allows: the line
/// `K²τ/3` under every upper bound of the curve, `min_τ ci_high(τ)·√(3/τ)` (or under the
/// deviations themselves where there are no bounds). The classic +½-slope tangent, as an
/// upper bound for a K the fit cannot see.
pub fn rrw_upper_bound_dps(rows: &[Row]) -> Option<f64> {
    rows.iter()
        .filter_map(|r| {
            let hi = r.ci_high.unwrap_or(r.dev);
            (hi.is_finite() && hi > 0.0 && r.tau_s > 0.0).then(|| hi * (3.0 / r.tau_s).sqrt())
        })
        .reduce(f64::min)
}

/// The largest rate random walk K (deg/s/√s) a fit that does not identify K leaves
/// possible: the tangent bound [`rrw_upper_bound_dps`], or the model's own fitted K where
/// that is larger (a fit through several points can pass above one point's upper bound).
pub fn rrw_allowed_dps(model: &Model, rows: &[Row]) -> Option<f64> {
    let fitted = model.ieee[Term::RateRandomWalk.index()].sqrt();
    rrw_upper_bound_dps(rows).map(|k| k.max(fitted))
}

/// A planned log length for one target.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Planned {
    /// The term (its letter in JSON).
    #[serde(serialize_with = "letter")]
    pub term: Term,
    /// The relative 1σ standard error wanted.
    pub relative_stderr: f64,
    /// The shortest log that reaches it, s (`None`: none up to [`MAX_DURATION_S`]).
    pub duration_s: Option<f64>,
    /// The length the expected curve's fit gives ([`duration_for`]), s.
    pub expected_curve_duration_s: Option<f64>,
    /// The spread of the term over logs of `duration_s` simulated from the prior and
    /// characterized as `gyrocal noise` does (the 16–84 % half-range over the true value).
    pub simulated_relative_stderr: Option<f64>,
    /// The share of those logs whose fit reports the term at all.
    pub simulated_reported_share: Option<f64>,
    /// Logs simulated.
    pub replicates: usize,
    /// The shortest log at which no unbiased estimator could state the term within the
    /// target if the prior is the truth ([`crate::bound`]), s: the information bound's
    /// length, at or below `duration_s` (`None`: none up to [`MAX_DURATION_S`], or a term
    /// the prior has only as Gauss–Markov tails).
    pub information_bound_duration_s: Option<f64>,
}

/// The share of simulated logs that must report the term for their spread to count.
pub const MIN_REPORTED_SHARE: f64 = 0.5;

/// The spread of `term` over `replicates` logs of `duration_s` at `rate_hz` simulated from
/// `model` (the bootstrap's generator: its IEEE terms and Gauss–Markov terms, seeded) and
/// characterized as `gyrocal noise` does: (the spread of the reported values, [`robust_sd`],
/// over the true value; the share of logs that report the term).
pub fn simulated_spread(
    model: &Model,
    rate_hz: f64,
    duration_s: f64,
    term: Term,
    replicates: usize,
    seed: u64,
) -> (Option<f64>, f64) {
    use rayon::prelude::*;
    let truth = expected_fit(model, rate_hz, duration_s.max(MIN_DURATION_S) * 64.0)
        .ok()
        .and_then(|f| f.get(term).value)
        .unwrap_or_else(|| model.reported(term));
    let n = (duration_s * rate_hz).round() as usize;
    let mut rng = gyrocal_sim::Rng::new(seed);
    let streams: Vec<gyrocal_sim::Rng> = (0..replicates).map(|k| rng.fork(k as u64)).collect();
    gyrocal_stats::pool();
    let vals: Vec<Option<f64>> = streams
        .into_par_iter()
        .map(|stream| {
            let mut y = vec![0.0; n];
            crate::bootstrap::generator(model, rate_hz, duration_s, stream).fill_fast_dps(&mut y);
            crate::characterize_owned(y, rate_hz, gyrocal_stats::DEFAULT_CI_LEVEL)
                .ok()
                .and_then(|(_, f)| f.get(term).value)
        })
        .collect();
    let mut got: Vec<f64> = vals.iter().flatten().copied().collect();
    let share = got.len() as f64 / replicates.max(1) as f64;
    if got.len() < 3 || truth.is_nan() || truth <= 0.0 {
        return (None, share);
    }
    got.sort_by(f64::total_cmp);
    (Some(robust_sd(&got) / truth), share)
}

/// Half the distance between the 15.87 % and 84.13 % points of sorted values (linear
/// interpolation): the standard deviation of a normal sample, and not carried away by
/// the rare fit that goes astray on a short log.
pub fn robust_sd(sorted: &[f64]) -> f64 {
    let q = |p: f64| {
        let x = p * (sorted.len() - 1) as f64;
        let (i, f) = (x.floor() as usize, x - x.floor());
        sorted[i] + (sorted[(i + 1).min(sorted.len() - 1)] - sorted[i]) * f
    };
    0.5 * (q(0.8413) - q(0.1587))
}

/// The log length for a target: [`duration_for`] on the expected curve `D₀`, then, with
/// `replicates > 0`, the lengths `D₀·2^(k/2)` from `D₀/2` up (to [`MAX_DURATION_S`]) each
/// simulated ([`simulated_spread`], the same seed at every length so that the lengths are
/// compared on the same draws) until one has at least [`MIN_REPORTED_SHARE`] of its logs
/// reporting the term with a spread at or below the target; then the length between it and
/// the one before where the spread's power law in `D` meets the target, if that one meets
/// it too. The length with its simulated spread. With `replicates = 0`, `D₀` alone.
pub fn plan(
    model: &Model,
    rate_hz: f64,
    term: Term,
    target: f64,
    replicates: usize,
    seed: u64,
) -> Result<Planned, PlanError> {
    let expected = duration_for(model, rate_hz, term, target)?;
    let mut out = Planned {
        term,
        relative_stderr: target,
        duration_s: expected,
        expected_curve_duration_s: expected,
        simulated_relative_stderr: None,
        simulated_reported_share: None,
        replicates,
        information_bound_duration_s: duration_for_bound(model, rate_hz, term, target),
    };
    let Some(d0) = expected else {
        return Ok(out);
    };
    if replicates == 0 {
        return Ok(out);
    }
    let start = MIN_DURATION_S.max(64.0 / rate_hz);
    let ok = |spread: Option<f64>, share: f64| {
        share >= MIN_REPORTED_SHARE && spread.is_some_and(|s| s <= target)
    };
    let mut before: Option<(f64, f64)> = None;
    let mut k = -2;
    loop {
        let d = (d0 * 2f64.powf(k as f64 / 2.0)).max(start);
        if d > MAX_DURATION_S {
            out.duration_s = None;
            return Ok(out);
        }
        let (spread, share) = simulated_spread(model, rate_hz, d, term, replicates, seed);
        out.duration_s = Some(d);
        out.simulated_relative_stderr = spread;
        out.simulated_reported_share = Some(share);
        if ok(spread, share) {
            // between the last length that missed only on the spread and this one, the
            // length where the spread's power law in D meets the target
            if let (Some((d1, s1)), Some(s2)) = (before, spread) {
                if s1 > target && s2 < s1 {
                    let mid = d1 * (s1 / target).powf((d / d1).ln() / (s1 / s2).ln());
                    if mid > d1 && mid < d {
                        let (sm, shm) =
                            simulated_spread(model, rate_hz, mid, term, replicates, seed);
                        if ok(sm, shm) {
                            out.duration_s = Some(mid);
                            out.simulated_relative_stderr = sm;
                            out.simulated_reported_share = Some(shm);
                        }
                    }
                }
            }
            return Ok(out);
        }
        before = (share >= MIN_REPORTED_SHARE)
            .then_some(spread)
            .flatten()
            .map(|s| (d, s));
        k += 1;
    }
}

fn letter<S: serde::Serializer>(t: &Term, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_str(t.letter())
}

/// The relative standard error at which the fit reports K at all: K² positive at two
/// standard errors is `σ(K)/K < 1/4`.
pub const K_REPORTED_AT: f64 = 0.25;

/// The fitted model with, where the fit does not identify K, the largest K its measured
/// curve allows ([`rrw_allowed_dps`]): the prior for planning a log that would show it;
/// `None` for a K-less fit whose curve gives no bound.
pub fn prior_with_rrw_bound(f: &NoiseFit, rows: &[Row]) -> Option<Model> {
    let mut prior = f.model.clone();
    if f.get(Term::RateRandomWalk).value.is_none() {
        let k = rrw_allowed_dps(&prior, rows)?;
        prior.ieee[Term::RateRandomWalk.index()] = k * k;
    }
    Some(prior)
}

/// Adds to the note of an unidentified rate random walk how long a log would show it:
/// the largest K the measured curve allows put into the fitted model
/// ([`prior_with_rrw_bound`]), and the length at which the fit would report a K that
/// large ([`duration_for`] at [`K_REPORTED_AT`]); and, for a log of `n_samples` whose
/// information bound on that K ([`crate::bound`], the fit's band) is above
/// [`K_REPORTED_AT`], that no estimator could report it from this log.
pub fn note_missing_rrw(f: &mut NoiseFit, rows: &[Row], rate_hz: f64, n_samples: usize) {
    let j = Term::RateRandomWalk.index();
    if f.terms[j].value.is_some() {
        return;
    }
    let Some(prior) = prior_with_rrw_bound(f, rows) else {
        return;
    };
    let Ok(Some(d)) = duration_for(&prior, rate_hz, Term::RateRandomWalk, K_REPORTED_AT) else {
        return;
    };
    let k = prior.reported(Term::RateRandomWalk);
    let mut add = format!(
        "; the curve allows K up to {k:.4} {} (its upper 68 % bounds): a log of about {} at this rate would show a K of {k:.4} {} or more",
        Term::RateRandomWalk.unit(),
        human_duration(d),
        Term::RateRandomWalk.unit()
    );
    let bound = (n_samples > 0)
        .then(|| {
            crate::bound::relative_stderr_bound(
                &prior,
                rate_hz,
                n_samples as f64 / rate_hz,
                crate::fit_band_hz(f.fit_tau_range_s[0]),
            )[j]
        })
        .flatten();
    if let Some(b) = bound.filter(|&b| b > K_REPORTED_AT) {
        let _ = write!(
            add,
            "; at that K no estimator could state it within {:.0} % from this log (its information bound is {:.0} %)",
            K_REPORTED_AT * 100.0,
            b * 100.0
        );
    }
    if let Some(n) = &mut f.terms[j].note {
        n.push_str(&add);
    }
}

/// A duration as seconds, minutes, hours and minutes, or days.
pub fn human_duration(s: f64) -> String {
    if s < 60.0 {
        format!("{s:.0} s")
    } else if s < 3600.0 {
        format!("{:.0} min", s / 60.0)
    } else if s < 86_400.0 * 2.0 {
        let m = (s / 60.0).round() as u64;
        format!("{} h {:02} min", m / 60, m % 60)
    } else {
        format!("{:.1} days", s / 86_400.0)
    }
}
