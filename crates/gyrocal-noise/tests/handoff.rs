//! The hand-off to the attitude filter: the dead-reckoning figure against Monte Carlo and
//! against the log itself, the planner against simulation.
use gyrocal_noise::dead_reckoning::{measured_sigma_deg, model_sigma_deg};
use gyrocal_noise::plan::{plan, simulated_spread};
use gyrocal_noise::record::{FittedModel, GaussMarkovTerm};
use gyrocal_noise::{characterize_owned, Model, Term};
use gyrocal_sim::{GaussMarkovParams, NoiseGen, NoiseParams, Rng, SignalPath};

fn model_of(p: &NoiseParams, gm: &[GaussMarkovParams]) -> Model {
    FittedModel {
        quantization_deg: p.quantization_deg,
        white_arw_deg_per_sqrt_h: p.arw_deg_per_sqrt_h,
        flicker_bias_instability_deg_per_h: p.bias_instability_deg_per_h,
        rrw_deg_per_h_per_sqrt_h: p.rrw_deg_per_h_per_sqrt_h,
        rate_ramp_deg_per_h2: p.rate_ramp_deg_per_h2,
        gauss_markov: gm
            .iter()
            .map(|g| GaussMarkovTerm {
                sigma_dps: g.sigma_dps,
                tau_c_s: g.tau_c_s,
            })
            .collect(),
    }
    .model()
}

fn log(p: &NoiseParams, gm: &[GaussMarkovParams], rate: f64, dur: f64, seed: u64) -> Vec<f64> {
    let n = (rate * dur) as usize;
    let mut g = NoiseGen::with_sensor(p, gm, &SignalPath::default(), rate, dur, Rng::new(seed));
    let mut y = vec![0.0; n];
    g.fill_fast_dps(&mut y);
    y
}

fn phase(y: &[f64], rate: f64) -> Vec<f64> {
    gyrocal_stats::rate_to_phase(y, rate)
}

fn params(n: f64, b: f64, k: f64) -> NoiseParams {
    NoiseParams {
        quantization_deg: 0.0,
        arw_deg_per_sqrt_h: n,
        bias_instability_deg_per_h: b,
        rrw_deg_per_h_per_sqrt_h: k,
        rate_ramp_deg_per_h2: 0.0,
    }
}

/// The closed form of the true model against the mean square of the model-free figure
/// over simulated logs, for each term alone and all together.
#[test]
fn closed_form_matches_monte_carlo_for_each_term() {
    let (rate, dur, tb) = (5.0, 4.0 * 3600.0, 20.0);
    let gm = [GaussMarkovParams {
        sigma_dps: 0.01,
        tau_c_s: 30.0,
    }];
    let cases: [(&str, NoiseParams, &[GaussMarkovParams]); 5] = [
        ("white", params(0.3, 0.0, 0.0), &[]),
        ("flicker", params(0.05, 8.0, 0.0), &[]),
        ("rate random walk", params(0.05, 0.0, 30.0), &[]),
        ("Gauss-Markov", params(0.05, 0.0, 0.0), &gm),
        ("all", params(0.3, 8.0, 30.0), &gm),
    ];
    for (name, p, g) in cases {
        let model = model_of(&p, g);
        let reps = 12;
        for t in [2.0, 16.0, 128.0, 512.0] {
            let (nt, nb) = ((t * rate) as usize, (tb * rate) as usize);
            let ms: f64 = (0..reps)
                .map(|k| {
                    let x = phase(&log(&p, g, rate, dur, 77 + k), rate);
                    measured_sigma_deg(&x, None, nt, nb).unwrap().powi(2)
                })
                .sum::<f64>()
                / reps as f64;
            let want = model_sigma_deg(&model, t, tb);
            let got = ms.sqrt();
            assert!(
                (got / want - 1.0).abs() < 0.12,
                "{name} t {t}: Monte Carlo {got} deg, closed form {want} deg"
            );
        }
    }
}

/// `gyrocal noise`'s dead-reckoning figure (the fitted model) against the same log's
/// model-free figure, up to a twentieth of the log.
#[test]
fn fitted_dead_reckoning_matches_the_log() {
    let (rate, dur) = (10.0, 6.0 * 3600.0);
    let gm = [GaussMarkovParams {
        sigma_dps: 0.004,
        tau_c_s: 5.0,
    }];
    let p = params(0.25, 6.0, 25.0);
    let (_, f) = characterize_owned(log(&p, &gm, rate, dur, 5), rate, 0.683).unwrap();
    let dr = f.dead_reckoning.as_ref().unwrap();
    assert_eq!(dr.bias_window_s, f.window.tau_s);
    let mut checked = 0;
    for (k, &t) in dr.t_s.iter().enumerate() {
        if t > dur / 20.0 {
            assert!(dr.t_s.last().copied().unwrap() >= dur / 10.0);
            break;
        }
        let m = dr.sigma_deg_measured[k].unwrap();
        let [lo, hi] = dr.sigma_deg_ci[k];
        assert!(lo.unwrap() < dr.sigma_deg[k] && dr.sigma_deg[k] < hi.unwrap());
        assert!(
            (dr.sigma_deg[k] / m - 1.0).abs() < 0.2,
            "t {t}: model {} deg, log {m} deg",
            dr.sigma_deg[k]
        );
        assert!(!dr.extrapolated[k]);
        checked += 1;
    }
    assert!(checked >= 8);
}

/// With the bias known (T_b → ∞) white noise gives N·√t.
#[test]
fn white_noise_gives_n_sqrt_t() {
    let model = model_of(&params(0.6, 0.0, 0.0), &[]);
    for t in [1.0f64, 60.0, 3600.0] {
        let want = 0.6 / 60.0 * t.sqrt();
        let got = model_sigma_deg(&model, t, 1e12);
        assert!((got / want - 1.0).abs() < 1e-6, "{got} {want}");
    }
}

/// Logs of the planned length (the simulation-checked plan), simulated afresh from the
/// prior and characterized as `gyrocal noise` does, spread the term by about the target.
#[test]
fn planned_length_gives_the_target_spread() {
    let p = params(0.4, 10.0, 0.0);
    let model = model_of(&p, &[]);
    let rate = 10.0;
    for (term, target) in [(Term::AngleRandomWalk, 0.03), (Term::BiasInstability, 0.25)] {
        let planned = plan(&model, rate, term, target, 24, 11).unwrap();
        let d = planned.duration_s.unwrap();
        assert!(d >= planned.expected_curve_duration_s.unwrap() * 0.25);
        // fresh logs, not the planner's own
        let (spread, share) = simulated_spread(&model, rate, d, term, 40, 3);
        let s = spread.unwrap();
        assert!(share >= 0.3, "{term:?}: reported in {share} of the logs");
        assert!(
            s / target > 0.5 && s / target < 2.0,
            "{term:?}: planned {d} s, spread {s} for a target of {target}"
        );
    }
}

/// A log too short for K says how long a log would show the K its curve still allows.
#[test]
fn an_unidentified_k_says_how_long_to_record() {
    let (rate, dur) = (10.0, 600.0);
    let (_, f) =
        characterize_owned(log(&params(0.3, 5.0, 40.0), &[], rate, dur, 8), rate, 0.683).unwrap();
    let k = f.get(Term::RateRandomWalk);
    assert!(k.value.is_none());
    let note = k.note.as_deref().unwrap();
    assert!(
        note.contains("a log of about") && note.contains("would show a K of"),
        "{note}"
    );
}

/// The K a fit leaves possible is never below its own fitted K: a fit through several
/// points can pass above the tangent under one point's upper bound.
#[test]
fn the_k_a_curve_allows_is_at_least_the_fitted_k() {
    use gyrocal_noise::plan::{rrw_allowed_dps, rrw_upper_bound_dps};
    use gyrocal_stats::Row;
    let k_dps = 4e-5;
    let row = |tau_s: f64, dev: f64| Row {
        m: 1,
        tau_s,
        dev,
        n: 10,
        noise: None,
        edf: Some(5.0),
        ci_low: Some(0.8 * dev),
        ci_high: Some(1.2 * dev),
    };
    // a last point below the K line: the tangent under its bound is smaller than K
    let rows = [
        row(100.0, 1e-3),
        row(1000.0, 1e-3),
        row(2000.0, 0.5 * k_dps * (2000.0f64 / 3.0).sqrt()),
    ];
    let mut model = model_of(&params(0.3, 5.0, 0.0), &[]);
    model.ieee[Term::RateRandomWalk.index()] = k_dps * k_dps;
    let tangent = rrw_upper_bound_dps(&rows).unwrap();
    assert!(tangent < k_dps, "{tangent}");
    assert_eq!(rrw_allowed_dps(&model, &rows), Some(k_dps));
    // a K-less model: the tangent
    model.ieee[Term::RateRandomWalk.index()] = 0.0;
    assert_eq!(rrw_allowed_dps(&model, &rows), Some(tangent));
}
