//! The planner checked by simulation: for each prior and target, the planned log length,
//! then `R` logs of that length simulated from the prior and characterized as `gyrocal
//! noise` does (fresh draws, not the planner's own); each term's spread over the true
//! value beside the target: the 16–84 % half-range, as the planner measures it, and the
//! plain standard deviation.
//! `cargo bench -p gyrocal-noise --bench plan_accuracy -- [R]`
use gyrocal_noise::plan::{plan, relative_stderr};
use gyrocal_noise::record::{FittedModel, GaussMarkovTerm};
use gyrocal_noise::{characterize_owned, Model, Term};
use gyrocal_sim::{GaussMarkovParams, NoiseGen, NoiseParams, Rng, SignalPath};
use rayon::prelude::*;

struct Prior {
    name: &'static str,
    rate_hz: f64,
    params: NoiseParams,
    gm: Vec<GaussMarkovParams>,
    path: SignalPath,
}

fn model_of(p: &Prior) -> Model {
    FittedModel {
        quantization_deg: p.params.quantization_deg,
        white_arw_deg_per_sqrt_h: p.params.arw_deg_per_sqrt_h,
        flicker_bias_instability_deg_per_h: p.params.bias_instability_deg_per_h,
        rrw_deg_per_h_per_sqrt_h: p.params.rrw_deg_per_h_per_sqrt_h,
        rate_ramp_deg_per_h2: p.params.rate_ramp_deg_per_h2,
        gauss_markov: p
            .gm
            .iter()
            .map(|g| GaussMarkovTerm {
                sigma_dps: g.sigma_dps,
                tau_c_s: g.tau_c_s,
            })
            .collect(),
    }
    .model()
}

fn main() {
    let reps: usize = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(40);
    let priors = vec![
        Prior {
            name: "IIM-42652-like, 100 Hz",
            rate_hz: 100.0,
            params: NoiseParams::default(),
            gm: vec![],
            path: SignalPath::default(),
        },
        Prior {
            name: "ADIS16405-like, 100 Hz",
            rate_hz: 100.0,
            params: NoiseParams {
                quantization_deg: 0.0,
                arw_deg_per_sqrt_h: 2.0,
                bias_instability_deg_per_h: 25.0,
                rrw_deg_per_h_per_sqrt_h: 100.0,
                rate_ramp_deg_per_h2: 0.0,
            },
            gm: vec![],
            path: SignalPath::default(),
        },
        Prior {
            name: "phone-like, 10 Hz",
            rate_hz: 10.0,
            params: NoiseParams {
                quantization_deg: 0.0,
                arw_deg_per_sqrt_h: 0.6,
                bias_instability_deg_per_h: 20.0,
                rrw_deg_per_h_per_sqrt_h: 150.0,
                rate_ramp_deg_per_h2: 0.0,
            },
            gm: vec![],
            path: SignalPath::default(),
        },
    ];
    let targets = [
        (Term::AngleRandomWalk, 0.02),
        (Term::BiasInstability, 0.2),
        (Term::RateRandomWalk, 0.2),
    ];
    println!("| prior | term | target | planned log | simulated spread | ratio | identified |");
    println!("|---|---|---|---|---|---|---|");
    for p in &priors {
        let model = model_of(p);
        for &(term, target) in &targets {
            let Ok(planned) = plan(&model, p.rate_hz, term, target, 40, 7) else {
                println!("| {} | {:?} | {target} | error | | | |", p.name, term);
                continue;
            };
            let Some(d) = planned.duration_s else {
                println!("| {} | {:?} | {target} | none | | | |", p.name, term);
                continue;
            };
            let n = (d * p.rate_hz).round() as usize;
            let truth = model.reported(term);
            let vals: Vec<Option<(f64, Option<f64>)>> = (0..reps)
                .into_par_iter()
                .map(|k| {
                    let mut g = NoiseGen::with_sensor(
                        &p.params,
                        &p.gm,
                        &p.path,
                        p.rate_hz,
                        d,
                        Rng::new(1000 + k as u64),
                    );
                    let mut y = vec![0.0; n];
                    g.fill_fast_dps(&mut y);
                    let (_, f) = characterize_owned(y, p.rate_hz, 0.683).ok()?;
                    let e = f.get(term);
                    e.value.map(|v| (v, relative_stderr(&f, term)))
                })
                .collect();
            let got: Vec<f64> = vals.iter().flatten().map(|v| v.0).collect();
            let m = got.iter().sum::<f64>() / got.len().max(1) as f64;
            let rmse = (got.iter().map(|v| (v - truth).powi(2)).sum::<f64>()
                / got.len().max(1) as f64)
                .sqrt();
            let sd = (got.iter().map(|v| (v - m).powi(2)).sum::<f64>()
                / (got.len().max(2) - 1) as f64)
                .sqrt();
            let mut sorted = got.clone();
            sorted.sort_by(f64::total_cmp);
            let robust = gyrocal_noise::plan::robust_sd(&sorted);
            let stated: Vec<f64> = vals.iter().flatten().filter_map(|v| v.1).collect();
            let st = stated.iter().sum::<f64>() / stated.len().max(1) as f64;
            println!(
                "| {} | {:?} | {:.0} % | {:.0} s (curve {:.0} s) | robust {:.1} % sd {:.1} % rmse {:.1} % (stated {:.1} %) mean {:.3} truth {:.3} | {:.2} | {}/{} |",
                p.name, term, target * 100.0, d, planned.expected_curve_duration_s.unwrap_or(0.0), robust / truth * 100.0, sd / truth * 100.0, rmse / truth * 100.0, st * 100.0, m, truth,
                robust / truth / target, got.len(), reps
            );
        }
    }
}
