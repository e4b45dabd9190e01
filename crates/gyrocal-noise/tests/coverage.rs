//! The stated intervals as probabilities: the small version of `benches/noise_accuracy.py`.
//! Simulated logs of known truth go through `characterize`; the share of logs whose 68 %
//! and 95 % intervals (`TermEstimate::interval`) cover the true term must be near the
//! level: within 50–90 % for the 68 % interval (with 48 logs, the binomial spread at 68 %
//! is ±7 %) and at least 82 % for the 95 % interval.
use gyrocal_noise::{characterize, characterize_with, Estimator, Level, Settings, Term};
use gyrocal_sim::{
    simulate_session, Motion, NoiseParams, Rng, SensorConfig, SessionSpec, TempProfile,
};

/// Sessions per case: three axes each, 48 logs.
const SESSIONS: u64 = 16;

/// White noise, flicker and a rate random walk that a 3.6 h log at 10 Hz shows.
const WITH_RRW: NoiseParams = NoiseParams {
    arw_deg_per_sqrt_h: 0.5,
    bias_instability_deg_per_h: 5.0,
    rrw_deg_per_h_per_sqrt_h: 30.0,
    ..NoiseParams::ZERO
};

/// A 10 Hz sensor with the `noise` terms, an LSB far below its noise.
fn sensor(noise: NoiseParams) -> SensorConfig {
    SensorConfig {
        rate_hz: 10.0,
        full_scale_dps: 15.625,
        noise,
        temp_noise_c: 0.0,
        ..SensorConfig::default()
    }
}

/// A static session of `samples` at 25 °C.
fn static_spec(samples: usize) -> SessionSpec {
    SessionSpec {
        file: "s.csv".into(),
        samples,
        temp: TempProfile::Constant { temp_c: 25.0 },
        motion: Motion::Static,
        verify: false,
    }
}

/// Coverage counts per term: (logs reporting it, 68 % covers, 95 % covers).
fn coverage(
    cfg: &SensorConfig,
    samples: usize,
    truth: &[(Term, f64)],
) -> Vec<(usize, usize, usize)> {
    let mut out = vec![(0, 0, 0); truth.len()];
    for seed in 0..SESSIONS {
        let log = simulate_session(cfg, &static_spec(samples), &mut Rng::new(100 + seed));
        for axis in 0..3 {
            let (_, f) = characterize(&log.rate_dps[axis], cfg.rate_hz, 0.683).unwrap();
            for (k, &(term, v)) in truth.iter().enumerate() {
                let e = f.get(term);
                let (Some(i68), Some(i95)) = (e.interval(Level::P68), e.interval(Level::P95))
                else {
                    continue;
                };
                out[k].0 += 1;
                out[k].1 += usize::from(i68[0] <= v && v <= i68[1]);
                out[k].2 += usize::from(i95[0] <= v && v <= i95[1]);
            }
        }
    }
    out
}

fn check(name: &str, truth: &[(Term, f64)], got: &[(usize, usize, usize)], min_reported: usize) {
    for (&(term, v), &(n, c68, c95)) in truth.iter().zip(got) {
        let msg = format!(
            "{name}: {} = {v}: reported {n}, 68 % covers {c68}, 95 % covers {c95}",
            term.name()
        );
        eprintln!("{msg}");
        assert!(n >= min_reported, "{msg}");
        let (p68, p95) = (c68 as f64 / n as f64, c95 as f64 / n as f64);
        assert!((0.5..=0.9).contains(&p68), "{msg}");
        assert!(p95 >= 0.82, "{msg}");
    }
}

#[test]
fn white_noise_and_flicker_intervals_cover_the_truth() {
    let noise = NoiseParams {
        arw_deg_per_sqrt_h: 0.5,
        bias_instability_deg_per_h: 10.0,
        ..NoiseParams::ZERO
    };
    let cfg = sensor(noise);
    let truth = [
        (Term::AngleRandomWalk, cfg.output_arw_deg_per_sqrt_h()),
        (Term::BiasInstability, noise.bias_instability_deg_per_h),
    ];
    let got = coverage(&cfg, 1 << 17, &truth);
    check("white and flicker", &truth, &got, 40);
}

#[test]
fn rate_random_walk_intervals_cover_the_truth() {
    let noise = WITH_RRW;
    let cfg = sensor(noise);
    let truth = [
        (Term::AngleRandomWalk, cfg.output_arw_deg_per_sqrt_h()),
        (Term::RateRandomWalk, noise.rrw_deg_per_h_per_sqrt_h),
    ];
    let got = coverage(&cfg, 1 << 17, &truth);
    check("white, flicker and rate random walk", &truth, &got, 24);
}

/// GMWM on the same points: the same terms within a few of their standard errors of the
/// Allan fit's, standard errors of the same order, and the estimator stated.
#[test]
fn gmwm_agrees_with_the_allan_fit_within_its_standard_errors() {
    let noise = WITH_RRW;
    let cfg = sensor(noise);
    let log = simulate_session(&cfg, &static_spec(1 << 17), &mut Rng::new(7));
    let gmwm = Settings {
        estimator: Estimator::Gmwm,
        ..Settings::default()
    };
    for axis in 0..3 {
        let (_, a) = characterize(&log.rate_dps[axis], cfg.rate_hz, 0.683).unwrap();
        let (_, g) = characterize_with(log.rate_dps[axis].clone(), cfg.rate_hz, &gmwm).unwrap();
        assert_eq!(g.estimator, Estimator::Gmwm);
        assert!(g.selection.starts_with("GMWM"), "{}", g.selection);
        for term in [Term::AngleRandomWalk, Term::BiasInstability] {
            let (ea, eg) = (a.get(term), g.get(term));
            let msg = format!("axis {axis}: allan {ea:?} gmwm {eg:?}");
            let (va, vg) = (ea.value.unwrap(), eg.value.unwrap());
            let (sa, sg) = (ea.stderr.unwrap(), eg.stderr.unwrap());
            assert!((va - vg).abs() <= 3.0 * sa.max(sg), "{msg}");
            assert!(sg > 0.3 * sa && sg < 3.0 * sa, "{msg}");
        }
    }
}

/// A rate ramp is a drift the log must show: on logs of white noise, flicker and rate
/// random walk (no ramp) the fitted model holds one in at most a tenth of them (a
/// non-negative fit alone keeps a chance ramp in about half, and it takes K's rise), and a
/// log with a true ramp reports it.
#[test]
fn a_rate_ramp_is_fitted_only_where_the_log_shows_one() {
    let cfg = sensor(WITH_RRW);
    let ramp = Term::RateRamp.index();
    let mut with_ramp = 0;
    let mut logs = 0;
    for seed in 0..SESSIONS {
        let log = simulate_session(&cfg, &static_spec(1 << 17), &mut Rng::new(300 + seed));
        for axis in 0..3 {
            let (_, f) = characterize(&log.rate_dps[axis], cfg.rate_hz, 0.683).unwrap();
            with_ramp += usize::from(f.model.ieee[ramp] > 0.0);
            logs += 1;
        }
    }
    eprintln!("a rate ramp in {with_ramp} of {logs} logs without one");
    assert!(
        with_ramp * 10 <= logs,
        "a rate ramp in {with_ramp} of {logs} logs"
    );
    let drifting = sensor(NoiseParams {
        rate_ramp_deg_per_h2: 400.0,
        ..WITH_RRW
    });
    let log = simulate_session(&drifting, &static_spec(1 << 17), &mut Rng::new(7));
    for axis in 0..3 {
        let (_, f) = characterize(&log.rate_dps[axis], drifting.rate_hz, 0.683).unwrap();
        let r = f.get(Term::RateRamp);
        assert!(r.value.is_some(), "axis {axis}: {:?}", f.terms);
    }
}

/// The information bound (`gyrocal_noise::bound`) against the spread of the estimates: on
/// 48 logs of white noise, flicker and rate random walk, the fitted coefficients of N, B
/// and K scatter about the truth by no less than 0.8 times the bound at the truth (an
/// estimator cannot beat it; 48 logs measure a spread to about ±10 %) and by no more
/// than twice it, and no stated standard error lies below the bound the fit states.
#[test]
fn the_spread_of_the_estimates_is_at_or_above_the_information_bound() {
    use gyrocal_noise::{bound, Model};
    let noise = WITH_RRW;
    let cfg = sensor(noise);
    let samples = 1usize << 17;
    let truth = [
        (Term::AngleRandomWalk, cfg.output_arw_deg_per_sqrt_h()),
        (Term::BiasInstability, noise.bias_instability_deg_per_h),
        (Term::RateRandomWalk, noise.rrw_deg_per_h_per_sqrt_h),
    ];
    let mut ieee = [0.0; 5];
    for &(t, v) in &truth {
        ieee[t.index()] = (v / t.to_reported()).powi(2);
    }
    let model = Model {
        ieee,
        gauss_markov: vec![],
    };
    let duration_s = samples as f64 / cfg.rate_hz;
    let at_truth = bound::relative_stderr_bound(&model, cfg.rate_hz, duration_s, cfg.rate_hz / 2.0);
    let mut sq = [0.0; 3];
    let mut logs = 0;
    for seed in 0..SESSIONS {
        let log = simulate_session(&cfg, &static_spec(samples), &mut Rng::new(500 + seed));
        for axis in 0..3 {
            let (_, f) = characterize(&log.rate_dps[axis], cfg.rate_hz, 0.683).unwrap();
            let stated_bound = f.information_bound;
            for (k, &(t, v)) in truth.iter().enumerate() {
                sq[k] += (f.model.reported(t) / v - 1.0).powi(2);
                let e = f.get(t);
                if let (Some(val), Some(se), Some(b)) = (e.value, e.stderr, stated_bound[t.index()])
                {
                    assert!(
                        se >= b * val * (1.0 - 1e-12),
                        "{}: {e:?} bound {b}",
                        t.name()
                    );
                }
            }
            logs += 1;
        }
    }
    for (k, &(t, _)) in truth.iter().enumerate() {
        let spread = (sq[k] / logs as f64).sqrt();
        let b = at_truth[t.index()].unwrap();
        eprintln!(
            "{}: RMS relative error {spread:.4}, information bound {b:.4}",
            t.name()
        );
        assert!(
            spread >= 0.8 * b && spread <= 2.0 * b,
            "{}: {spread} vs {b}",
            t.name()
        );
    }
}
