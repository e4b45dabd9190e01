//! The generalized method of wavelet moments (GMWM; Guerrier, Skaloud, Stebler and
//! Victoria-Feser, "Wavelet-variance-based estimation for composite stochastic processes",
//! JASA 108 (2013) 776–787), on the points of the Allan fit.
//!
//! At dyadic scales τⱼ = 2ʲτ₀ the Haar wavelet variance of a rate series is half its
//! overlapping Allan variance (Percival and Walden 2000, §8.6), so the octave OADEV points
//! are the wavelet moments up to a constant factor, and the model's wavelet variance is half
//! the model's Allan variance. The estimator minimises
//!
//! `(ν̂ − ν(θ))ᵀ Ω (ν̂ − ν(θ))`,   Ω = V⁻¹,
//!
//! with V the covariance of ν̂ across scales, taken at a first-stage estimate (the paper's
//! two-step estimator): here the Allan fit's model, the points' variances `2ν²/EDF`
//! (Greenhall) plus the Allan fit's model-error variance, and the correlation between
//! octaves of [`crate::fit`]'s table for the local noise type. Unlike the Allan fit, which
//! weights each point alone, GMWM uses the whole covariance: neighbouring octaves share
//! most of their data, and the weight of their common information is counted once.
//! With V = LLᵀ the criterion is the least squares of the whitened system `L⁻¹ν̂ ≈ L⁻¹Aθ`,
//! solved for the non-negative linear coefficients by NNLS; the Gauss–Markov correlation
//! times start from the Allan fit's and are refined on the criterion. The covariance of θ
//! is the GMM one for the optimal weight, `(JᵀV⁻¹J)⁻¹`.

use crate::fit::{self, Candidate, Param, Point};
use crate::model::N_TERMS;
use crate::solve::{inverse, nnls};

/// Forward substitution: `x` with `L x = b`, L lower triangular.
fn solve_lower(l: &[Vec<f64>], b: &[f64]) -> Vec<f64> {
    let mut x = vec![0.0; b.len()];
    for i in 0..b.len() {
        let s: f64 = (0..i).map(|k| l[i][k] * x[k]).sum();
        x[i] = (b[i] - s) / l[i][i];
    }
    x
}

/// The GMWM fit of the points `pts` with the structure of the Allan fit `first` (its
/// Gauss–Markov terms, the covariance at its model), and the covariance of the free
/// parameters; `None` for points without intervals (no V to weight by) or a singular
/// system.
pub(crate) fn gmwm(
    pts: &[Point],
    first: &Candidate,
) -> Option<(Candidate, Vec<Param>, Vec<Vec<f64>>)> {
    if pts.iter().any(|p| p.var_rel <= 0.0) || pts.len() < 3 {
        return None;
    }
    let n = pts.len();
    let terms = first.terms;
    // V in linear units: D L_rel (D L_rel)ᵀ with D = diag(m), L_rel the relative factor
    let l_rel = fit::covariance_factor(pts, &fit::alphas(pts, &first.m), first.s2, true);
    let l: Vec<Vec<f64>> = (0..n)
        .map(|i| (0..n).map(|j| first.m[i] * l_rel[i][j]).collect())
        .collect();
    let y: Vec<f64> = pts.iter().map(|p| p.avar).collect();
    let zy = solve_lower(&l, &y);
    let ones = vec![1.0; n];
    let fit_at = |gm_tau: &[f64]| -> Option<Candidate> {
        let p = N_TERMS + gm_tau.len();
        let cols: Vec<Vec<f64>> = (0..p)
            .map(|j| {
                let raw: Vec<f64> = if j < N_TERMS && !terms.uses(j) {
                    vec![0.0; n]
                } else {
                    pts.iter().map(|q| fit::column(j, gm_tau, q.tau)).collect()
                };
                solve_lower(&l, &raw)
            })
            .collect();
        let c = nnls(&cols, &zy, &ones);
        let m: Vec<f64> = (0..n)
            .map(|i| {
                (0..p)
                    .map(|j| c[j] * fit::column(j, gm_tau, pts[i].tau))
                    .sum::<f64>()
            })
            .collect();
        if m.iter().any(|v| !(*v > 0.0 && v.is_finite())) {
            return None;
        }
        let q: f64 = (0..n)
            .map(|i| {
                let r = zy[i] - (0..p).map(|j| c[j] * cols[j][i]).sum::<f64>();
                r * r
            })
            .sum();
        let k = c.iter().filter(|&&v| v > 0.0).count()
            + c[N_TERMS..].iter().filter(|&&v| v > 0.0).count();
        Some(Candidate {
            gm_tau: gm_tau.to_vec(),
            c,
            m,
            s2: first.s2,
            nll: q,
            k,
            aicc: q + 2.0 * k as f64,
            terms,
        })
    };
    let mut best = fit_at(&first.gm_tau)?;
    // each correlation time refined on the criterion by golden section in ln T, ±1 octave
    for which in 0..first.gm_tau.len() {
        let base = best.gm_tau.clone();
        let at = |lt: f64| {
            let mut t = base.clone();
            t[which] = lt.exp();
            fit_at(&t)
        };
        let l0 = base[which].ln();
        let (mut a, mut b) = (l0 - std::f64::consts::LN_2, l0 + std::f64::consts::LN_2);
        let g = (5f64.sqrt() - 1.0) / 2.0;
        for _ in 0..20 {
            let (x1, x2) = (b - g * (b - a), a + g * (b - a));
            let (f1, f2) = (at(x1), at(x2));
            let q = |f: &Option<Candidate>| f.as_ref().map_or(f64::INFINITY, |c| c.nll);
            if q(&f1) < q(&f2) {
                b = x2;
            } else {
                a = x1;
            }
            for f in [f1, f2].into_iter().flatten() {
                if f.nll < best.nll {
                    best = f;
                }
            }
        }
    }
    let params = fit::free_params(&best);
    let q = params.len();
    if q == 0 || n < q {
        return None;
    }
    // whitened Jacobian of m in the parameters, then (JᵀV⁻¹J)⁻¹
    let jac: Vec<Vec<f64>> = params
        .iter()
        .map(|&p| {
            let raw: Vec<f64> = pts
                .iter()
                .map(|pt| fit::model_derivative(&best, p, pt.tau))
                .collect();
            solve_lower(&l, &raw)
        })
        .collect();
    let info: Vec<Vec<f64>> = (0..q)
        .map(|a| {
            (0..q)
                .map(|b| (0..n).map(|i| jac[a][i] * jac[b][i]).sum())
                .collect()
        })
        .collect();
    let cov = inverse(&info)?;
    Some((best, params, cov))
}
