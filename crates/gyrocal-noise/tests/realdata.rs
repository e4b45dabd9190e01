//! `characterize` on real gyroscopes: the ADIS16405 static runs in `../shared/realdata`
//! (read its README; the files are not in the repository, their licence is not ours).
//! The checks: N and B reported on every axis, B near the measured
//! floor, N near the slope −½ read-off, the fitted curve near the measured one over a range
//! that spans [2 s, T/10], run 1's fit predicting run 2, the window leaving the floor, and
//! the spread of B between the runs within the stated standard errors.

#[path = "../../../tests-support/realdata.rs"]
mod support;

use gyrocal_noise::{characterize, NoiseFit, Term};
use gyrocal_stats::Row;
use support::adis16405 as adis;

struct Run {
    rows: Vec<Row>,
    fit: NoiseFit,
    duration_s: f64,
}

fn runs(run: u32) -> Option<Vec<Run>> {
    let (series, rate) = adis(run)?;
    Some(
        series
            .iter()
            .map(|y| {
                let (rows, fit) = characterize(y, rate, 0.683).unwrap();
                Run {
                    rows,
                    fit,
                    duration_s: y.len() as f64 / rate,
                }
            })
            .collect(),
    )
}

/// RMS of ln(measured/fitted) deviation over rows with τ in [lo, hi].
fn rms_log(rows: &[Row], fit: &NoiseFit, lo: f64, hi: f64) -> f64 {
    let e: Vec<f64> = rows
        .iter()
        .filter(|r| r.tau_s >= lo && r.tau_s <= hi)
        .map(|r| (r.dev / fit.avar(r.tau_s).sqrt()).ln())
        .collect();
    (e.iter().map(|v| v * v).sum::<f64>() / e.len() as f64).sqrt()
}

#[test]
fn adis16405_runs_give_n_and_b_on_every_axis_and_hold_between_runs() {
    let (Some(r1), Some(r2)) = (runs(1), runs(2)) else {
        return;
    };
    for (run, set) in [(1, &r1), (2, &r2)] {
        for (axis, r) in set.iter().enumerate() {
            let f = &r.fit;
            let msg = format!(
                "run {run} axis {axis}: {:?} gm {:?} range {:?} notes {:?}",
                f.terms, f.gauss_markov, f.fit_tau_range_s, f.notes
            );
            let t10 = r.duration_s / 10.0;
            let n = f.get(Term::AngleRandomWalk).value.expect(&msg);
            let b = f.get(Term::BiasInstability).value.expect(&msg);
            // B against the measured floor over tau <= T/10
            let floor = r
                .rows
                .iter()
                .filter(|row| row.tau_s <= t10)
                .map(|row| row.dev)
                .fold(f64::INFINITY, f64::min);
            let ratio = 0.664 * b / 3600.0 / floor;
            assert!((0.5..=1.1).contains(&ratio), "B/floor {ratio}: {msg}");
            // N against sigma*sqrt(tau) where the local slope is nearest -1/2
            let k = (1..r.rows.len() - 1)
                .min_by(|&i, &j| {
                    let s = |i: usize| {
                        let (a, c) = (&r.rows[i - 1], &r.rows[i + 1]);
                        ((c.dev / a.dev).ln() / (c.tau_s / a.tau_s).ln() + 0.5).abs()
                    };
                    s(i).total_cmp(&s(j))
                })
                .unwrap();
            let read = r.rows[k].dev * r.rows[k].tau_s.sqrt() * 60.0;
            assert!(
                (0.8..=1.1).contains(&(n / read)),
                "N {n} vs read-off {read}: {msg}"
            );
            // the fit range spans [2 s, T/10] and the curve follows the measured one there
            let [lo, hi] = f.fit_tau_range_s;
            assert!(lo <= 2.0 && hi >= t10, "range {lo}..{hi}: {msg}");
            let rms = rms_log(&r.rows, f, lo, hi);
            assert!(rms <= 0.10, "rms {rms}: {msg}");
            // JSON's fitted curve has one value per row, none below the range
            assert_eq!(f.fitted_dps.len(), r.rows.len());
            for (row, v) in r.rows.iter().zip(&f.fitted_dps) {
                assert_eq!(v.is_some(), row.tau_s >= lo, "{msg}");
            }
            // the window leaves the floor, and its stated residual is what was measured
            let w = &f.window;
            let measured = w.measured_dps.expect(&msg);
            assert!(
                measured <= 1.15 * floor,
                "window {w:?} floor {floor}: {msg}"
            );
            let (cl, ch) = (
                w.measured_ci_low_dps.unwrap(),
                w.measured_ci_high_dps.unwrap(),
            );
            assert!(
                (cl..=ch).contains(&w.residual_dps),
                "window residual outside the measured interval {w:?}: {msg}"
            );
            // the information bound of the fitted model on this log: finite, and no stated
            // standard error below it
            let bound = f.information_bound;
            for t in [Term::AngleRandomWalk, Term::BiasInstability] {
                let e = f.get(t);
                assert!(e.stderr.unwrap() > 0.0 && e.stderr < e.value, "{e:?}");
                let b = bound[t.index()].expect(&msg);
                let rel = e.stderr.unwrap() / e.value.unwrap();
                eprintln!(
                    "run {run} axis {axis} {}: stated {rel:.4}, bound {b:.4}",
                    t.letter()
                );
                assert!(b > 0.0 && b <= rel * (1.0 + 1e-12), "bound {b}: {msg}");
            }
        }
    }
    for axis in 0..3 {
        let (a, b) = (&r1[axis], &r2[axis]);
        let rms = rms_log(&b.rows, &a.fit, 2.0, b.duration_s / 10.0);
        assert!(
            rms <= 0.20,
            "axis {axis}: run 1's fit misses run 2 by {rms}"
        );
        let (ba, bb) = (
            a.fit.get(Term::BiasInstability),
            b.fit.get(Term::BiasInstability),
        );
        let diff = (ba.value.unwrap() - bb.value.unwrap()).abs();
        let se = ba.stderr.unwrap().hypot(bb.stderr.unwrap());
        assert!(
            diff <= 3.0 * se,
            "axis {axis}: B {:?} vs {:?} differ by {:.1} standard errors",
            ba,
            bb,
            diff / se
        );
    }
}

/// The dead-reckoning figure of the fitted model against the log's own (every window: the
/// mean of the bias window, then the integral of the next t less that mean), up to a
/// twentieth of the log, on both ADIS16405 runs and the warming CATS tag; and the
/// attitude filter's overbound on the same fits.
#[test]
fn dead_reckoning_of_the_model_matches_real_logs() {
    let mut logs: Vec<(String, Vec<f64>, f64)> = Vec::new();
    for run in [1, 2] {
        if let Some((series, rate)) = adis(run) {
            for (k, y) in series.into_iter().enumerate() {
                logs.push((format!("ADIS16405 run {run} axis {k}"), y, rate));
            }
        }
    }
    if let Some(path) = support::realdata("cats_tag_period1_1hz.npz") {
        let zip = std::fs::read(path).unwrap();
        for axis in ["gx", "gy", "gz"] {
            let y: Vec<f64> = support::npz_f64(&zip, &format!("{axis}_mrad_s.npy"))
                .iter()
                .map(|v| (v * 1e-3).to_degrees())
                .collect();
            logs.push((format!("CATS {axis}"), y, 1.0));
        }
    }
    for (name, y, rate) in logs {
        let dur = y.len() as f64 / rate;
        let (rows, f) = characterize(&y, rate, 0.683).unwrap();
        // the filter's overbound covers the measured upper bounds of the fitted range
        let rec = gyrocal_noise::record::SeriesIn::of(&name, y.len(), rate, &rows, &f);
        let p = gyrocal_noise::filter::axis_params(&rec, 10.0, None).unwrap();
        assert!(
            p.overbound.min_cover_ratio.unwrap() >= 1.0,
            "{name}: {:?}",
            p.overbound
        );
        assert!(
            p.overbound.continuous.sigma_v_rad_per_sqrt_s >= p.continuous.sigma_v_rad_per_sqrt_s
        );
        let dr = f.dead_reckoning.as_ref().unwrap();
        let mut worst = 0.0f64;
        for (k, &t) in dr.t_s.iter().enumerate() {
            if t > dur / 20.0 {
                break;
            }
            let m = dr.sigma_deg_measured[k].unwrap();
            worst = worst.max((dr.sigma_deg[k] / m - 1.0).abs());
        }
        assert!(
            worst < 0.2,
            "{name}: model against the log's own dead reckoning off by {worst} (bias window {} s)",
            dr.bias_window_s
        );
    }
}
