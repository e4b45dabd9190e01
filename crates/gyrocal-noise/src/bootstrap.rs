//! Standard errors by parametric bootstrap: the spread of the terms over logs simulated
//! from the fitted model.

use crate::{characterize_like, FitError, NoiseFit, Term, TERMS};
use rayon::prelude::*;

/// Replaces the fit's standard errors by the spread of `n` refits on logs simulated from
/// the fitted terms (seeded, so reproducible): `samples` at `rate_hz` per replicate, its
/// noise drawn a block at a time with ziggurat normals, each replicate fitted with the
/// structure of `f` ([`crate::refit`]), the standard error of a term the sample standard
/// deviation of its replicate values. Replicates are simulated and fitted in parallel (each
/// replicate's own statistics share the pool); the result does not depend on the threads.
/// A standard error stays at or above the term's information bound
/// ([`NoiseFit::floor_stderr_at_bound`]).
pub fn bootstrap_stderr(
    f: &mut NoiseFit,
    samples: usize,
    rate_hz: f64,
    n: usize,
    seed: u64,
) -> Result<(), FitError> {
    use gyrocal_sim::Rng;
    let duration = samples as f64 / rate_hz;
    let mut rng = Rng::new(seed);
    // each replicate's stream is forked in order, so the draws do not depend on which
    // thread simulates and fits which replicate
    let streams: Vec<Rng> = (0..n).map(|k| rng.fork(k as u64)).collect();
    let fitted = f.clone();
    gyrocal_stats::pool();
    let draws: Vec<[Option<f64>; TERMS.len()]> = streams
        .into_par_iter()
        .map(|stream| {
            let mut g = generator(&fitted.model, rate_hz, duration, stream);
            let mut y = vec![0.0; samples];
            g.fill_fast_dps(&mut y);
            let (_, fb) = characterize_like(y, rate_hz, gyrocal_stats::DEFAULT_CI_LEVEL, &fitted)?;
            Ok(TERMS.map(|t| fb.get(t).value))
        })
        .collect::<Result<_, FitError>>()?;
    for (j, e) in f.terms.iter_mut().enumerate() {
        let vals: Vec<f64> = draws.iter().filter_map(|d| d[j]).collect();
        if e.value.is_some() && vals.len() >= 2 {
            let m = vals.iter().sum::<f64>() / vals.len() as f64;
            let sd = (vals.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (vals.len() - 1) as f64)
                .sqrt();
            e.stderr = Some(sd);
        }
    }
    f.floor_stderr_at_bound();
    Ok(())
}

/// The simulator of `model` (its IEEE terms as fitted, the band limits' tails as the
/// Gauss–Markov terms they are) for `duration_s` at `rate_hz`.
pub(crate) fn generator(
    model: &crate::Model,
    rate_hz: f64,
    duration_s: f64,
    stream: gyrocal_sim::Rng,
) -> gyrocal_sim::NoiseGen {
    use gyrocal_sim::{GaussMarkovParams, NoiseGen, NoiseParams, SignalPath};
    let c = |t: Term| model.reported(t);
    let params = NoiseParams {
        quantization_deg: c(Term::Quantization),
        arw_deg_per_sqrt_h: c(Term::AngleRandomWalk),
        bias_instability_deg_per_h: c(Term::BiasInstability),
        rrw_deg_per_h_per_sqrt_h: c(Term::RateRandomWalk),
        rate_ramp_deg_per_h2: c(Term::RateRamp),
    };
    let gm: Vec<GaussMarkovParams> = model
        .gauss_markov
        .iter()
        .map(|&(s2, t)| GaussMarkovParams {
            sigma_dps: s2.sqrt(),
            tau_c_s: t,
        })
        .collect();
    NoiseGen::with_sensor(
        &params,
        &gm,
        &SignalPath::default(),
        rate_hz,
        duration_s,
        stream,
    )
}
