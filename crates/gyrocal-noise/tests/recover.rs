//! `fit` recovers the simulator's known noise terms.
use gyrocal_noise::{fit, NoiseFit, Term};
use gyrocal_sim::{
    simulate_session, Motion, NoiseParams, Rng, SensorConfig, SessionSpec, TempProfile,
};
use gyrocal_stats::{analyze, averaging_factors, rate_to_phase, Stat, TauSpec};

/// A static log at 25 °C of `cfg` (all three axes).
fn static_log(cfg: &SensorConfig, samples: usize, seed: u64) -> gyrocal_sim::SessionLog {
    let spec = SessionSpec {
        file: "s.csv".into(),
        samples,
        temp: TempProfile::Constant { temp_c: 25.0 },
        motion: Motion::Static,
        verify: false,
    };
    simulate_session(cfg, &spec, &mut Rng::new(seed))
}

fn fit_sim(noise: NoiseParams, rate_hz: f64, samples: usize, seed: u64) -> Vec<NoiseFit> {
    let cfg = SensorConfig {
        rate_hz,
        full_scale_dps: 31.25,
        noise,
        ..SensorConfig::default()
    };
    let log = static_log(&cfg, samples, seed);
    (0..3)
        .map(|a| {
            let phase = rate_to_phase(&log.rate_dps[a], rate_hz);
            let ms = averaging_factors(Stat::Oadev, &TauSpec::Octave, phase.len(), rate_hz);
            let rows = analyze(Stat::Oadev, &phase, rate_hz, &ms, 0.683);
            fit(&rows, rate_hz, samples).unwrap()
        })
        .collect()
}

/// |got/want − 1|, infinite for a term not identified (the caller's assertion then prints
/// the fit).
fn rel(got: Option<f64>, want: f64) -> f64 {
    got.map_or(f64::INFINITY, |g| (g / want - 1.0).abs())
}

#[test]
fn four_hours_at_100hz_recovers_arw_bi_rrw_and_the_window() {
    let truth = NoiseParams::default();
    let min_tau = truth.arw_rrw_minimum_tau_s().unwrap();
    for seed in [1u64, 2] {
        for (axis, f) in fit_sim(truth, 100.0, 4 * 3600 * 100, seed)
            .iter()
            .enumerate()
        {
            let n = f.get(Term::AngleRandomWalk).value;
            let b = f.get(Term::BiasInstability).value;
            let k = f.get(Term::RateRandomWalk).value;
            let msg = format!(
                "seed {seed} axis {axis}: N {n:?} B {b:?} K {k:?} window {:?}",
                f.window
            );
            assert!(rel(n, truth.arw_deg_per_sqrt_h) < 0.05, "{msg}");
            assert!(rel(b, truth.bias_instability_deg_per_h) < 0.25, "{msg}");
            assert!(rel(k, truth.rrw_deg_per_h_per_sqrt_h) < 0.30, "{msg}");
            let ratio = f.window.tau_s / min_tau;
            assert!(
                (1.0 / 2.5..2.5).contains(&ratio),
                "{msg}: window ratio {ratio}"
            );
            assert_eq!(f.window.samples, (f.window.tau_s * 100.0).round() as usize);
            // standard errors are finite and smaller than the values
            for t in [
                Term::AngleRandomWalk,
                Term::BiasInstability,
                Term::RateRandomWalk,
            ] {
                let e = f.get(t);
                assert!(e.stderr.unwrap() < e.value.unwrap(), "{msg}: {e:?}");
            }
            // slope read-offs agree on N, the classic B reads the floor
            assert!(
                rel(f.slope.arw_deg_per_sqrt_h, truth.arw_deg_per_sqrt_h) < 0.15,
                "{msg}: {:?}",
                f.slope
            );
            assert!(
                f.chi2_per_dof.is_finite() && f.rms_log_residual < 0.5,
                "{msg}: {} {}",
                f.chi2_per_dof,
                f.rms_log_residual
            );
        }
    }
}

#[test]
fn short_log_says_rate_random_walk_is_not_identifiable() {
    let truth = NoiseParams {
        rrw_deg_per_h_per_sqrt_h: 2.0,
        ..NoiseParams::default()
    };
    // 10 minutes at 10 Hz: white noise and a hint of flicker, no rate random walk visible
    for f in fit_sim(truth, 10.0, 6000, 3) {
        let k = f.get(Term::RateRandomWalk);
        assert!(k.value.is_none(), "{k:?}");
        assert!(
            k.note.as_deref().unwrap().contains("not identifiable"),
            "{k:?}"
        );
        assert!(rel(f.get(Term::AngleRandomWalk).value, truth.arw_deg_per_sqrt_h) < 0.05);
        assert_eq!(f.get(Term::RateRamp).value, None);
    }
}

#[test]
fn quantization_and_ramp_when_present() {
    let truth = NoiseParams {
        quantization_deg: 5e-4,
        arw_deg_per_sqrt_h: 0.05,
        bias_instability_deg_per_h: 0.0,
        rrw_deg_per_h_per_sqrt_h: 0.0,
        rate_ramp_deg_per_h2: 2000.0,
    };
    for f in fit_sim(truth, 100.0, 360_000, 4) {
        assert!(
            rel(f.get(Term::Quantization).value, 5e-4) < 0.1,
            "{:?}",
            f.terms
        );
        assert!(
            rel(f.get(Term::RateRamp).value, 2000.0) < 0.5,
            "{:?}",
            f.terms
        );
    }
}

#[test]
fn too_few_points_is_an_error() {
    let e = fit(&[], 10.0, 3).unwrap_err();
    assert_eq!(
        e,
        gyrocal_noise::FitError::TooFewPoints {
            points: 0,
            samples: 3
        }
    );
    assert!(e.to_string().contains("3 or more"), "{e}");
    for v in [0.5, 0.3] {
        // 0.3 leaves rounding-level deviations after the mean is removed: still constant
        let e = gyrocal_noise::characterize(&[v; 2000], 10.0, 0.683).unwrap_err();
        assert!(e.to_string().contains("constant"), "{e}");
    }
}

#[test]
fn iim42652_signal_path_and_a_gauss_markov_hump_are_recovered() {
    use gyrocal_sim::{GaussMarkovParams, SignalPath};
    let truth = NoiseParams::default();
    let hump = GaussMarkovParams {
        sigma_dps: 0.002,
        tau_c_s: 2.0,
    };
    let rate_hz = 100.0;
    let mut b_reported = 0;
    for seed in [1u64, 2] {
        let cfg = SensorConfig {
            rate_hz,
            full_scale_dps: 31.25,
            noise: truth,
            gauss_markov: vec![hump],
            signal_path: SignalPath::LOW_NOISE,
            ..SensorConfig::default()
        };
        let log = static_log(&cfg, 4 * 3600 * 100, seed);
        for axis in 0..3 {
            let (rows, f) =
                gyrocal_noise::characterize(&log.rate_dps[axis], rate_hz, 0.683).unwrap();
            let msg = format!(
                "seed {seed} axis {axis}: {:?} gm {:?} range {:?}",
                f.terms, f.gauss_markov, f.fit_tau_range_s
            );
            // the filter pulls the shortest tau below the white-noise line
            let line = truth.arw_deg_per_sqrt_h / 60.0 / rows[0].tau_s.sqrt();
            assert!(rows[0].dev < 0.9 * line, "{msg}");
            let gm = f
                .gauss_markov
                .iter()
                .find(|g| (g.tau_c_s / hump.tau_c_s - 1.0).abs() < 0.3)
                .unwrap_or_else(|| panic!("no Gauss-Markov term near 2 s: {msg}"));
            assert!((gm.sigma_dps / hump.sigma_dps - 1.0).abs() < 0.2, "{msg}");
            // N is the white level before the hump unless the hump is counted in it
            let n_true = if gm.counted_in == Some("arw_deg_per_sqrt_h") {
                (truth.arw_deg_per_sqrt_h.powi(2)
                    + 2.0 * hump.sigma_dps.powi(2) * hump.tau_c_s * 3600.0)
                    .sqrt()
            } else {
                truth.arw_deg_per_sqrt_h
            };
            assert!(
                rel(f.get(Term::AngleRandomWalk).value, n_true) < 0.05,
                "{msg}"
            );
            // the hump's white tail is not part of the floor: B is the flicker alone, which
            // the tail beside it can leave within two standard errors of zero
            // (and pull it up: within three of its standard errors)
            let b = f.get(Term::BiasInstability);
            b_reported += usize::from(b.value.is_some());
            if let (Some(v), Some(se)) = (b.value, b.stderr) {
                assert!(
                    (v - truth.bias_instability_deg_per_h).abs() < 3.0 * se,
                    "{msg}"
                );
            }
            assert!(
                rel(
                    f.get(Term::RateRandomWalk).value,
                    truth.rrw_deg_per_h_per_sqrt_h
                ) < 0.30,
                "{msg}"
            );
            assert!(f.rms_log_residual < 0.2, "{msg}");
        }
    }
    assert!(b_reported >= 4, "B reported on {b_reported} of 6 axes");
}

/// A Gauss-Markov term slower than the log (T = 20000 s, a 4 h log) rises like rate random
/// walk over every fitted tau, sigma^2 G(tau/T) ~ (2 sigma^2/T) tau/3: K is reported as
/// sqrt(2 sigma^2/T), whether the fit models it as K or as that term counted in K.
#[test]
fn a_gauss_markov_term_slower_than_the_log_is_rate_random_walk() {
    use gyrocal_sim::GaussMarkovParams;
    let truth = NoiseParams {
        arw_deg_per_sqrt_h: 0.228,
        bias_instability_deg_per_h: 5.0,
        ..NoiseParams::ZERO
    };
    let slow = GaussMarkovParams {
        sigma_dps: 0.02,
        tau_c_s: 20_000.0,
    };
    let k_equiv = (2.0 * slow.sigma_dps.powi(2) / slow.tau_c_s).sqrt() * 216_000.0;
    let rate_hz = 100.0;
    let cfg = SensorConfig {
        rate_hz,
        full_scale_dps: 31.25,
        noise: truth,
        gauss_markov: vec![slow],
        ..SensorConfig::default()
    };
    let log = static_log(&cfg, 4 * 3600 * 100, 11);
    for axis in 0..3 {
        let (_, f) = gyrocal_noise::characterize(&log.rate_dps[axis], rate_hz, 0.683).unwrap();
        let msg = format!(
            "axis {axis}: K equivalent {k_equiv}: {:?} gm {:?}",
            f.terms, f.gauss_markov
        );
        assert!(
            rel(f.get(Term::RateRandomWalk).value, k_equiv) < 0.35,
            "{msg}"
        );
        for g in f.gauss_markov.iter().filter(|g| g.tau_c_s > 3000.0) {
            assert_eq!(g.counted_in, Some("rrw_deg_per_h_per_sqrt_h"), "{msg}");
        }
    }
}

/// A 10 Hz sensor of white noise `arw_deg_per_sqrt_h`, flicker `bi_deg_per_h` and one
/// Gauss–Markov hump (`sigma_dps`, `tau_c_s`), and the N of its −½ region beyond the hump,
/// `N² = N_w² + 2σ²T` (deg²/h).
fn humped(
    arw_deg_per_sqrt_h: f64,
    bi_deg_per_h: f64,
    sigma_dps: f64,
    tau_c_s: f64,
) -> (SensorConfig, f64) {
    let cfg = SensorConfig {
        rate_hz: 10.0,
        full_scale_dps: 250.0,
        noise: NoiseParams {
            arw_deg_per_sqrt_h,
            bias_instability_deg_per_h: bi_deg_per_h,
            ..NoiseParams::ZERO
        },
        gauss_markov: vec![gyrocal_sim::GaussMarkovParams { sigma_dps, tau_c_s }],
        ..SensorConfig::default()
    };
    let n = (arw_deg_per_sqrt_h.powi(2) + 2.0 * sigma_dps.powi(2) * tau_c_s * 3600.0).sqrt();
    (cfg, n)
}

/// White noise first, then a correlated hump whose white tail is the slope -1/2 region (a
/// phone gyro at 10 Hz): every axis reports N as the level of that region,
/// sqrt(N_w^2 + 2 sigma^2 T), the hump counted in N, not in B.
#[test]
fn a_hump_whose_tail_is_the_white_region_is_counted_in_n_on_every_axis() {
    let (cfg, n_true) = humped(1.0, 15.0, 0.0368, 1.3);
    let rate_hz = cfg.rate_hz;
    for seed in [5, 6] {
        let log = static_log(&cfg, 72_000, seed);
        for axis in 0..3 {
            let (_, f) = gyrocal_noise::characterize(&log.rate_dps[axis], rate_hz, 0.683).unwrap();
            let msg = format!(
                "seed {seed} axis {axis}: {:?} gm {:?}",
                f.terms, f.gauss_markov
            );
            assert!(
                rel(f.get(Term::AngleRandomWalk).value, n_true) < 0.08,
                "{msg}"
            );
            for g in f.gauss_markov.iter().filter(|g| g.tau_c_s < 5.0) {
                assert_eq!(g.counted_in, Some("arw_deg_per_sqrt_h"), "{msg}");
            }
        }
    }
}

/// A curve that rises from the first tau to a hump and only then falls with slope -1/2 (a
/// phone gyro's, say): the hump is the white noise's band limit, N is the level after it.
#[test]
fn a_hump_before_the_white_region_is_the_white_noise_band_limit() {
    let (cfg, n_true) = humped(0.05, 20.0, 0.02, 1.5);
    let (rate_hz, truth, hump) = (cfg.rate_hz, cfg.noise, cfg.gauss_markov[0]);
    let log = static_log(&cfg, 72_000, 4);
    for axis in 0..3 {
        let (rows, f) = gyrocal_noise::characterize(&log.rate_dps[axis], rate_hz, 0.683).unwrap();
        let msg = format!("axis {axis}: {:?} gm {:?}", f.terms, f.gauss_markov);
        assert!(rows[2].dev > rows[0].dev, "the curve rises first: {msg}");
        let g = &f.gauss_markov[0];
        assert!((g.tau_c_s / hump.tau_c_s - 1.0).abs() < 0.3, "{msg}");
        assert_eq!(g.counted_in, Some("arw_deg_per_sqrt_h"), "{msg}");
        assert!(
            rel(f.get(Term::AngleRandomWalk).value, n_true) < 0.05,
            "{msg}"
        );
        assert!(
            rel(
                f.get(Term::BiasInstability).value,
                truth.bias_instability_deg_per_h
            ) < 0.25,
            "{msg}"
        );
    }
}

/// 1 kHz through the strongest UI filter (3rd order at ODR/40): the filter shapes the
/// first 50 samples; the fit leaves them out or models them, and the terms hold.
#[test]
fn a_heavily_filtered_1khz_log_keeps_its_terms() {
    use gyrocal_sim::SignalPath;
    let truth = NoiseParams::default();
    let rate_hz = 1000.0;
    let cfg = SensorConfig {
        rate_hz,
        full_scale_dps: 31.25,
        noise: truth,
        signal_path: SignalPath {
            aaf_bandwidth_hz: 0.0,
            ui_filter_order: 3,
            ui_filter_divisor: 40.0,
        },
        ..SensorConfig::default()
    };
    let log = static_log(&cfg, 3600 * 1000, 3);
    for axis in 0..3 {
        let (rows, f) = gyrocal_noise::characterize(&log.rate_dps[axis], rate_hz, 0.683).unwrap();
        let msg = format!(
            "axis {axis}: {:?} gm {:?} range {:?}",
            f.terms, f.gauss_markov, f.fit_tau_range_s
        );
        let line = truth.arw_deg_per_sqrt_h / 60.0 / rows[0].tau_s.sqrt();
        assert!(rows[0].dev < 0.5 * line, "the filter is visible: {msg}");
        assert!(
            rel(f.get(Term::AngleRandomWalk).value, truth.arw_deg_per_sqrt_h) < 0.05,
            "{msg}"
        );
        assert!(
            rel(
                f.get(Term::BiasInstability).value,
                truth.bias_instability_deg_per_h
            ) < 0.25,
            "{msg}"
        );
        assert!(
            rel(
                f.get(Term::RateRandomWalk).value,
                truth.rrw_deg_per_h_per_sqrt_h
            ) < 0.30,
            "{msg}"
        );
        // no slope read-off inside the filter's roll-off
        assert!(
            f.slope.rrw_tau_s.is_none_or(|t| t >= f.fit_tau_range_s[0]),
            "{:?}",
            f.slope
        );
    }
}

/// Lost frames (NaN runs) leave N and B where the whole log puts them, and no τ that the
/// gaps leave without two independent pairs is reported.
#[test]
fn gaps_are_characterized_gap_tolerant() {
    let truth = NoiseParams::default();
    let cfg = SensorConfig {
        rate_hz: 50.0,
        full_scale_dps: 31.25,
        noise: truth,
        ..SensorConfig::default()
    };
    let log = static_log(&cfg, 2 * 3600 * 50, 8);
    let whole = &log.rate_dps[0];
    let mut gappy = whole.clone();
    for start in [40_000usize, 150_000, 151_000, 300_000] {
        gappy[start..start + 150]
            .iter_mut()
            .for_each(|v| *v = f64::NAN);
    }
    let (_, f0) = gyrocal_noise::characterize(whole, 50.0, 0.683).unwrap();
    let (rows, f1) = gyrocal_noise::characterize(&gappy, 50.0, 0.683).unwrap();
    assert_eq!(f1.missing_samples, 600);
    for t in [Term::AngleRandomWalk, Term::BiasInstability] {
        let (a, b) = (f0.get(t).value.unwrap(), f1.get(t).value.unwrap());
        assert!((b / a - 1.0).abs() < 0.1, "{t:?}: {a} vs {b}");
    }
    assert!(
        rel(
            f1.get(Term::AngleRandomWalk).value,
            truth.arw_deg_per_sqrt_h
        ) < 0.05
    );
    for r in &rows {
        assert!(r.n >= 2 * r.m && r.edf.is_some(), "{r:?}");
    }
    assert!(f1.notes.iter().any(|n| n.contains("gap-tolerant")));
}

/// Where fewer than 30 averages remain, a point weighs with the EDF of the fitted model's
/// noise type: the last fitted τ of a white-noise-and-flicker log, labelled flicker phase
/// noise (whose OADEV EDF counts nearly every overlapping term) and lying low as a chance
/// excursion at a few averages does, leaves the fit as it was.
#[test]
fn a_phase_noise_type_at_a_few_averages_does_not_hold_the_fit() {
    let noise = NoiseParams {
        quantization_deg: 0.0,
        arw_deg_per_sqrt_h: 0.1,
        bias_instability_deg_per_h: 1.0,
        rrw_deg_per_h_per_sqrt_h: 0.0,
        rate_ramp_deg_per_h2: 0.0,
    };
    let (rate_hz, samples) = (20.0, 2 * 3600 * 20);
    let cfg = SensorConfig {
        rate_hz,
        full_scale_dps: 31.25,
        noise,
        ..SensorConfig::default()
    };
    let log = static_log(&cfg, samples, 7);
    let phase = rate_to_phase(&log.rate_dps[0], rate_hz);
    let ms = averaging_factors(Stat::Oadev, &TauSpec::Octave, phase.len(), rate_hz);
    let rows = analyze(Stat::Oadev, &phase, rate_hz, &ms, 0.683);
    let clean = fit(&rows, rate_hz, samples).unwrap();
    let duration_s = samples as f64 / rate_hz;
    let k = rows
        .iter()
        .rposition(|r| r.tau_s <= duration_s / 5.0)
        .unwrap();
    assert!(
        samples / rows[k].m < 30,
        "τ {} has 30 averages",
        rows[k].tau_s
    );
    let mut odd = rows.clone();
    odd[k].dev *= 0.6;
    odd[k].noise = Some(gyrocal_stats::NoiseId {
        alpha: 1,
        alpha_float: 1.0,
        method: gyrocal_stats::NoiseIdMethod::B1,
    });
    odd[k].edf = gyrocal_stats::edf::edf(Stat::Oadev, 1, odd[k].m, samples + 1);
    assert!(odd[k].edf.unwrap() > 10.0 * rows[k].edf.unwrap());
    let f = fit(&odd, rate_hz, samples).unwrap();
    let msg = format!(
        "clean: chi2/dof {} {:?}; odd point: chi2/dof {} {:?}",
        clean.chi2_per_dof, clean.terms, f.chi2_per_dof, f.terms
    );
    assert!(f.chi2_per_dof < 3.0, "{msg}");
    // weighed as flicker phase noise, the point pulls the floor down: B 35 % low with
    // half the stated standard error
    let b = |f: &NoiseFit| f.get(Term::BiasInstability).value.unwrap();
    assert!((b(&f) / b(&clean) - 1.0).abs() < 0.1, "{msg}");
    assert!(
        rel(Some(b(&f)), noise.bias_instability_deg_per_h) < 0.25,
        "{msg}"
    );
    let n = |f: &NoiseFit| f.get(Term::AngleRandomWalk).value.unwrap();
    assert!((n(&f) / n(&clean) - 1.0).abs() < 0.02, "{msg}");
}
