//! gyrocal-stats against allantools 2024.6 on seeded data of five noise types, every
//! statistic: τ and n exact, deviations to 1e-9; interval bounds (Greenhall EDF with
//! allantools' noise type) where allantools can identify the noise, and the noise types.
//!
//! Runs when `GYROCAL_PYTHON` names a Python with allantools (scripts/test.sh and .ci/run
//! set it); without it the test says it was skipped. In CI a failing oracle fails the test.

use gyrocal_stats::{analyze, averaging_factors, deviations, rate_to_phase, Stat, TauSpec};
use serde_json::Value;
use std::process::Command;

fn oracle() -> Option<Value> {
    let py = match std::env::var("GYROCAL_PYTHON") {
        Ok(p) if !p.is_empty() => p,
        _ => {
            eprintln!(
                "allantools oracle skipped: GYROCAL_PYTHON is not set (scripts/test.sh sets it)"
            );
            return None;
        }
    };
    let script = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/oracle/allantools_oracle.py"
    );
    let dir = gyrocal_testkit::TempDir::new("allantools-oracle");
    let path = dir.0.join("oracle.json");
    let out = Command::new(&py)
        .arg(script)
        .arg(&path)
        .output()
        .expect("run the allantools oracle");
    assert!(
        out.status.success(),
        "oracle failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(&path).expect("oracle output");
    Some(serde_json::from_str(&text).expect("oracle JSON"))
}

fn f64s(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

/// The power-law exponent α the oracle script generated each data set with.
fn true_alpha(name: &str) -> i32 {
    match name {
        "white_pm" => 2,
        "flicker_pm" => 1,
        "white_fm" => 0,
        "flicker_fm" => -1,
        "rw_fm" => -2,
        _ => panic!("unknown data set {name}"),
    }
}

#[test]
fn every_statistic_matches_allantools() {
    let Some(o) = oracle() else { return };
    let rate = o["rate_hz"].as_f64().unwrap();
    let mut compared = 0;
    let mut ci_compared = 0;
    let (mut types_compared, mut types_differ) = (0, 0);
    for (name, ds) in o["datasets"].as_object().unwrap() {
        let data = f64s(&ds["data"]);
        let phase = if ds["data_type"] == "phase" {
            data.clone()
        } else {
            rate_to_phase(&data, rate)
        };
        for (st_name, res) in ds["stats"].as_object().unwrap() {
            let stat: Stat = st_name.parse().unwrap();
            let ms = averaging_factors(stat, &TauSpec::Octave, phase.len(), rate);
            let pts = deviations(stat, &phase, rate, &ms);
            let (taus, devs) = (f64s(&res["tau_s"]), f64s(&res["dev"]));
            let ns: Vec<usize> = res["n"]
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_u64().unwrap() as usize)
                .collect();
            assert_eq!(
                pts.len(),
                taus.len(),
                "{name} {stat}: number of taus {:?} vs {:?}",
                pts.iter().map(|p| p.m).collect::<Vec<_>>(),
                taus
            );
            for (k, p) in pts.iter().enumerate() {
                let ctx = format!("{name} {stat} m={}", p.m);
                // allantools reports Theo1 at m*tau0; gyrocal (as Stable32) at 0.75*m*tau0
                let tau_at = if stat == Stat::Theo1 {
                    p.tau_s / 0.75
                } else {
                    p.tau_s
                };
                assert!(
                    (tau_at - taus[k]).abs() < 1e-9 * taus[k],
                    "{ctx}: tau {tau_at} vs {}",
                    taus[k]
                );
                assert_eq!(p.n, ns[k], "{ctx}: n");
                let rel = ((p.dev - devs[k]) / devs[k]).abs();
                assert!(
                    rel < 1e-9,
                    "{ctx}: dev {:e} vs {:e} (rel {rel:e})",
                    p.dev,
                    devs[k]
                );
                compared += 1;
            }
            if res.get("ci_low").is_some() {
                let rows = analyze(stat, &phase, rate, &ms, 0.683);
                for (k, r) in rows.iter().enumerate() {
                    let (Some(a), Some(lo), Some(hi)) = (
                        res["alpha"][k].as_i64(),
                        res["ci_low"][k].as_f64(),
                        res["ci_high"][k].as_f64(),
                    ) else {
                        continue;
                    };
                    let ctx = format!("{name} {stat} m={}", r.m);
                    let nid = r.noise.unwrap_or_else(|| {
                        panic!("{ctx}: gyrocal identified no noise, allantools alpha {a}")
                    });
                    types_compared += 1;
                    if i64::from(nid.alpha) != a {
                        // allantools removes a quadratic before the lag-1 ACF, gyrocal (as
                        // Stable32) does not: where they differ, gyrocal's type must be
                        // the generated one, or nearer to it than allantools'
                        let truth = i64::from(true_alpha(name));
                        assert!(
                            (i64::from(nid.alpha) - truth).abs() < (a - truth).abs(),
                            "{ctx}: gyrocal {} allantools {a}, generated {truth}",
                            nid.alpha
                        );
                        eprintln!(
                            "{ctx}: gyrocal {}, allantools {a}, generated {truth}",
                            nid.alpha
                        );
                        types_differ += 1;
                    }
                    // the interval with allantools' type: its EDF and chi-square bounds
                    // allantools' default level is erf(1/sqrt 2) = 0.6826895; gyrocal's 0.683
                    let r2 = gyrocal_stats::with_interval(
                        stat,
                        &gyrocal_stats::DevPoint {
                            m: r.m,
                            tau_s: r.tau_s,
                            dev: r.dev,
                            n: r.n,
                        },
                        Some(gyrocal_stats::NoiseId {
                            alpha: a as i32,
                            alpha_float: a as f64,
                            method: nid.method,
                        }),
                        phase.len(),
                        0.682_689_492_137_085_9,
                    );
                    let (glo, ghi) = (r2.ci_low.unwrap(), r2.ci_high.unwrap());
                    assert!(
                        ((glo - lo) / lo).abs() < 1e-6,
                        "{ctx}: ci_low {glo:e} vs {lo:e}"
                    );
                    assert!(
                        ((ghi - hi) / hi).abs() < 1e-6,
                        "{ctx}: ci_high {ghi:e} vs {hi:e}"
                    );
                    ci_compared += 1;
                }
            }
        }
    }
    eprintln!("compared {compared} deviations and {ci_compared} intervals with allantools; noise types differ at {types_differ} of {types_compared} τ");
    assert!(compared > 300 && ci_compared > 100);
    assert!(
        types_differ * 10 <= types_compared,
        "{types_differ} of {types_compared}"
    );
}
