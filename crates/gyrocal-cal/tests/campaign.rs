//! Calibration on simulated campaigns with the lab procedure's equations as truth.
#![allow(clippy::needless_range_loop)]
use gyrocal_cal::{
    calibrate, errors, load_sessions, CalFile, FitOptions, Manifest, Method, Session,
};
use gyrocal_model::AxisCal;
use gyrocal_sim::{
    lab_campaign, write_campaign, Motion, Rng, SensorConfig, SessionSpec, TempProfile, Thermal,
};
use std::path::Path;

use gyrocal_testkit::TempDir as Dir;

fn campaign(dir: &Path, seed: u64, specs: Option<Vec<SessionSpec>>) -> (Manifest, Vec<Session>) {
    let cfg = SensorConfig::default();
    let specs = specs.unwrap_or_else(|| lab_campaign(1200, &mut Rng::new(seed)));
    write_campaign(dir, &cfg, &specs, seed, "test").unwrap();
    let m = Manifest::load(&dir.join("campaign.toml")).unwrap();
    let s = load_sessions(&m).unwrap();
    (m, s)
}

fn truth() -> [AxisCal; 3] {
    Thermal::default().to_model().unwrap()
}

/// An independent implementation of the lab procedure: raw (uncentred) sums, its own
/// grouping loop.
fn lab_reference(sessions: &[Session], axis: usize) -> ([f64; 2], [f64; 2]) {
    fn line(pts: &[(f64, f64)]) -> [f64; 2] {
        let n = pts.len() as f64;
        let (sx, sy, sxx, sxy) = pts.iter().fold((0.0, 0.0, 0.0, 0.0), |a, &(x, y)| {
            (a.0 + x, a.1 + y, a.2 + x * x, a.3 + x * y)
        });
        let slope = (n * sxy - sx * sy) / (n * sxx - sx * sx);
        [(sy - slope * sx) / n, slope]
    }
    let avg = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let mut idx: Vec<usize> = (0..sessions.len()).collect();
    idx.sort_by(|&a, &b| {
        avg(&sessions[a].temp_c)
            .partial_cmp(&avg(&sessions[b].temp_c))
            .unwrap()
    });
    let mut groups: Vec<Vec<usize>> = vec![];
    let mut first = f64::NAN;
    for i in idx {
        let t = avg(&sessions[i].temp_c);
        if groups.is_empty() || (t - first).abs() > 2.5 {
            groups.push(vec![]);
            first = t;
        }
        groups.last_mut().unwrap().push(i);
    }
    let is_static = |s: &Session| s.true_rate_dps() == [0.0; 3];
    let mut slope_pts = vec![];
    for g in &groups {
        let use_: Vec<&Session> = g
            .iter()
            .map(|&i| &sessions[i])
            .filter(|s| is_static(s) || s.true_rate_dps()[axis] != 0.0)
            .collect();
        if !(use_.iter().any(|s| is_static(s)) && use_.iter().any(|s| !is_static(s))) {
            continue;
        }
        let mut pts = vec![];
        let mut temps = vec![];
        for s in use_ {
            for k in 0..s.len() {
                pts.push((s.rate_dps[axis][k], s.true_rate_dps()[axis]));
                temps.push(s.temp_c[k]);
            }
        }
        slope_pts.push((avg(&temps), line(&pts)[1]));
    }
    let bias_pts: Vec<(f64, f64)> = sessions
        .iter()
        .filter(|s| is_static(s))
        .map(|s| (avg(&s.temp_c), avg(&s.rate_dps[axis])))
        .collect();
    (line(&slope_pts), line(&bias_pts))
}

#[test]
fn the_lab_procedures_method_matches_an_independent_implementation() {
    let d = Dir::new("lab");
    let (m, s) = campaign(&d.0, 21, None);
    let r = calibrate(
        &m,
        &s,
        &FitOptions {
            method: Method::LabProcedure,
            ..FitOptions::default()
        },
    )
    .unwrap();
    for (axis, name) in ["x", "y", "z"].iter().enumerate() {
        let (sens, bias) = lab_reference(&s, axis);
        let a = &r.file.axes[*name];
        for k in 0..2 {
            assert!(
                (a.sensitivity[k] - sens[k]).abs() <= 1e-9 * sens[k].abs().max(1.0),
                "{name} S{k}: {} vs {}",
                a.sensitivity[k],
                sens[k]
            );
            assert!(
                (a.bias_dps[k] - bias[k]).abs() <= 1e-9 * bias[k].abs().max(1.0),
                "{name} B{k}: {} vs {}",
                a.bias_dps[k],
                bias[k]
            );
        }
    }
    assert_eq!(r.file.method, Method::LabProcedure);
    assert!(r.file.cross_validation_dps.is_none());
}

#[test]
fn joint_recovers_truth_within_its_errors_and_calibrates_held_out_sessions() {
    let d = Dir::new("joint");
    let truth = truth();
    for seed in [3u64, 4] {
        let (m, s) = campaign(&d.0.join(seed.to_string()), seed, None);
        let r = calibrate(&m, &s, &FitOptions::default()).unwrap();
        for axis in 0..3 {
            let f = &r.axes[axis];
            let model = f.model();
            for t in [-15.0, 0.0, 10.0, 25.0, 40.0] {
                let ds = model.sensitivity.eval(t) - truth[axis].sensitivity.eval(t);
                let db = model.bias_dps.eval(t) - truth[axis].bias_dps.eval(t);
                let (ss, sb) = (f.sensitivity_se_at(t), f.bias_se_at(t));
                // as good as its stated uncertainty (an ideal least-squares fit is), and small
                assert!(
                    ds.abs() < 4.0 * ss + 1e-4,
                    "seed {seed} axis {axis} T {t}: dS {ds} se {ss}"
                );
                assert!(
                    db.abs() < 4.0 * sb + 2e-3,
                    "seed {seed} axis {axis} T {t}: dB {db} se {sb}"
                );
                assert!(
                    ds.abs() < 2e-3 && db.abs() < 0.01,
                    "seed {seed} axis {axis} T {t}: dS {ds} dB {db}"
                );
            }
        }
        // held-out sessions: other temperatures and rates, not used in the fit
        let held = vec![
            SessionSpec {
                file: "h_static_0c.csv".into(),
                samples: 1200,
                temp: TempProfile::Constant { temp_c: 0.0 },
                motion: Motion::Static,
                verify: false,
            },
            SessionSpec {
                file: "h_roty_5dps_32c.csv".into(),
                samples: 1200,
                temp: TempProfile::Constant { temp_c: 32.0 },
                motion: Motion::Rotation {
                    axis: 1,
                    rate_dps: 5.0,
                },
                verify: false,
            },
            SessionSpec {
                file: "h_rotz_m20dps_15c.csv".into(),
                samples: 1200,
                temp: TempProfile::Constant { temp_c: 15.0 },
                motion: Motion::Rotation {
                    axis: 2,
                    rate_dps: -20.0,
                },
                verify: false,
            },
            SessionSpec {
                file: "h_rotx_30dps_m5c.csv".into(),
                samples: 1200,
                temp: TempProfile::Constant { temp_c: -5.0 },
                motion: Motion::Rotation {
                    axis: 0,
                    rate_dps: 30.0,
                },
                verify: false,
            },
        ];
        let hd = d.0.join(format!("held{seed}"));
        let (_, hs) = campaign(&hd, seed + 100, Some(held));
        let model = r.file.model().unwrap();
        for h in &hs {
            for axis in 0..3 {
                let e = errors(h, axis, &model);
                let mean = e.iter().sum::<f64>() / e.len() as f64;
                let raw_mean =
                    h.rate_dps[axis].iter().sum::<f64>() / h.len() as f64 - h.true_rate_dps()[axis];
                let m_mean = h.rate_dps[axis].iter().sum::<f64>() / h.len() as f64;
                let se = r.axes[axis].prediction_se(m_mean, h.mean_temp_c());
                // within the calibration's own uncertainty plus the session's noise (white
                // 0.012 deg/s per sample, bias instability and random walk a few mdeg/s),
                // and far below the raw error
                let bound = 3.0 * (se * se + 0.003f64.powi(2)).sqrt();
                let msg = format!("seed {seed} {} axis {axis}: mean error {mean}, bound {bound} (se {se}), raw {raw_mean}", h.entry.file);
                assert!(mean.abs() < bound, "{msg}");
                assert!(
                    mean.abs() < 0.03 && mean.abs() < 0.05 * raw_mean.abs().max(0.2),
                    "{msg}"
                );
            }
        }
        // the joint fit beats the lab procedure's method on these sessions where 1/S matters (z)
        let cmp = r.file.comparison.as_ref().unwrap();
        assert!(cmp["z"].joint_rms_error_dps < cmp["z"].lab_rms_error_dps);
        let cv = r.file.cross_validation_dps.as_ref().unwrap();
        assert!(cv["x"].rms_dps.unwrap() < 0.05, "{:?}", cv["x"]);
    }
}

#[test]
fn cal_json_round_trips_and_corrupt_files_are_errors() {
    let d = Dir::new("json");
    let (m, s) = campaign(&d.0, 8, None);
    let r = calibrate(&m, &s, &FitOptions::default()).unwrap();
    let text = serde_json::to_string_pretty(&r.file).unwrap();
    let back = CalFile::parse(&text, "cal.json").unwrap();
    assert_eq!(back.model().unwrap(), r.file.model().unwrap());
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(v["format"], "gyrocal-calibration/1");
    for k in [
        "sensor",
        "method",
        "temp_range_c",
        "axes",
        "sessions",
        "cross_validation_dps",
    ] {
        assert!(v.get(k).is_some(), "{k}");
    }
    for k in [
        "sensitivity",
        "bias_dps",
        "sensitivity_stderr",
        "bias_stderr_dps",
    ] {
        assert!(v["axes"]["y"].get(k).is_some(), "{k}");
    }
    for (bad, needle) in [
        ("{", "not a gyrocal calibration file"),
        (&text.replace("gyrocal-calibration/1", "other/2"), "format"),
        (&text.replacen("\"sensitivity\": [", "\"sensitivity\": [1e999, ", 1), "not a gyrocal calibration file"),
        ("{\"format\":\"gyrocal-calibration/1\",\"sensor\":null,\"method\":\"joint\",\"temp_range_c\":[0,1],\"axes\":{}}", "missing field `x`"),
        (&text.replace("\"linear\"", "\"cubic\""), "unknown variant `cubic`"),
        (&text.replacen("\"z\": {", "\"w\": {", 1), "unknown field `w`, expected one of `x`, `y`, `z`"),
        (&text.replace("\"method\": \"joint\"", "\"method\": \"seed\""), "unknown variant `seed`, expected one of `lab`, `joint`, `bias-only`"),
        (&text.replace("\"model\": \"diagonal\"", "\"model\": \"full\""), "unknown variant `full`"),
        (&text.replace("\"extrapolation_margin_c\": 10.0", "\"extrapolation_margin_c\": -1.0"), "extrapolation_margin_c: must be"),
        (&text.replace("\"linear\"", "\"clamp\""), "goes with extrapolation \"linear\""),
        (&text.replace("\"extrapolation_margin_c\": 10.0,", ""), "needs extrapolation_margin_c"),
    ] {
        let e = CalFile::parse(bad, "cal.json").unwrap_err();
        assert!(e.to_string().contains(needle), "{e}");
        assert!(
            matches!(&e, gyrocal_cal::CalError::CalFile { what, .. } if what.starts_with("cal.json")),
            "{e:?}"
        );
    }
    // the new keys, and a file from before them: today's clamp
    assert_eq!(v["extrapolation"], "linear");
    assert_eq!(v["extrapolation_margin_c"], 10.0);
    let mut old = v.clone();
    let o = old.as_object_mut().unwrap();
    o.remove("extrapolation");
    o.remove("extrapolation_margin_c");
    let old = CalFile::parse(&old.to_string(), "old.json").unwrap();
    assert_eq!(
        old.model().unwrap().extrapolation,
        gyrocal_model::Extrapolation::Clamp
    );
}

#[test]
fn unusable_campaigns_say_what_to_measure() {
    let d = Dir::new("bad");
    let one_temp = vec![
        SessionSpec {
            file: "a.csv".into(),
            samples: 1000,
            temp: TempProfile::Constant { temp_c: 25.0 },
            motion: Motion::Static,
            verify: false,
        },
        SessionSpec {
            file: "b.csv".into(),
            samples: 1000,
            temp: TempProfile::Constant { temp_c: 25.5 },
            motion: Motion::Rotation {
                axis: 0,
                rate_dps: 13.6,
            },
            verify: false,
        },
    ];
    // one temperature: constants, with a warning that says what to record
    let mut one_temp = one_temp;
    for axis in [1, 2] {
        one_temp.push(SessionSpec {
            file: format!("rot{axis}.csv"),
            samples: 1000,
            temp: TempProfile::Constant { temp_c: 25.2 },
            motion: Motion::Rotation {
                axis,
                rate_dps: 13.6,
            },
            verify: false,
        });
    }
    let (m, s) = campaign(&d.0.join("1"), 1, Some(one_temp));
    let r = calibrate(&m, &s, &FitOptions::default()).unwrap();
    assert!(
        r.warnings
            .iter()
            .any(|w| w.contains("one temperature") && w.contains("record static sessions")),
        "{:?}",
        r.warnings
    );
    for a in r.file.axes.values() {
        assert_eq!((a.sensitivity.len(), a.bias_dps.len()), (1, 1));
    }
    let no_rot = vec![
        SessionSpec {
            file: "a.csv".into(),
            samples: 1000,
            temp: TempProfile::Constant { temp_c: 25.0 },
            motion: Motion::Static,
            verify: false,
        },
        SessionSpec {
            file: "b.csv".into(),
            samples: 1000,
            temp: TempProfile::Constant { temp_c: 40.0 },
            motion: Motion::Static,
            verify: false,
        },
        SessionSpec {
            file: "c.csv".into(),
            samples: 1000,
            temp: TempProfile::Constant { temp_c: 40.0 },
            motion: Motion::Rotation {
                axis: 0,
                rate_dps: 13.6,
            },
            verify: false,
        },
    ];
    let (m, s) = campaign(&d.0.join("2"), 1, Some(no_rot));
    let e = calibrate(&m, &s, &FitOptions::default()).unwrap_err();
    assert!(
        e.to_string().contains("no session rotates about y")
            && e.to_string().contains("record a rotation about y"),
        "{e}"
    );
    // the lab procedure's method needs rotations at two temperatures
    let (m, s) = campaign(
        &d.0.join("3"),
        2,
        Some(vec![
            SessionSpec {
                file: "a.csv".into(),
                samples: 1000,
                temp: TempProfile::Constant { temp_c: 10.0 },
                motion: Motion::Static,
                verify: false,
            },
            SessionSpec {
                file: "b.csv".into(),
                samples: 1000,
                temp: TempProfile::Constant { temp_c: 40.0 },
                motion: Motion::Static,
                verify: false,
            },
            SessionSpec {
                file: "c.csv".into(),
                samples: 1000,
                temp: TempProfile::Constant { temp_c: 40.0 },
                motion: Motion::Rotation {
                    axis: 0,
                    rate_dps: 13.6,
                },
                verify: false,
            },
            SessionSpec {
                file: "d.csv".into(),
                samples: 1000,
                temp: TempProfile::Constant { temp_c: 40.0 },
                motion: Motion::Rotation {
                    axis: 1,
                    rate_dps: 13.6,
                },
                verify: false,
            },
            SessionSpec {
                file: "e.csv".into(),
                samples: 1000,
                temp: TempProfile::Constant { temp_c: 40.0 },
                motion: Motion::Rotation {
                    axis: 2,
                    rate_dps: 13.6,
                },
                verify: false,
            },
        ]),
    );
    let e = calibrate(
        &m,
        &s,
        &FitOptions {
            method: Method::LabProcedure,
            ..FitOptions::default()
        },
    )
    .unwrap_err();
    assert!(
        e.to_string().contains("two or more temperatures")
            && e.to_string().contains("another temperature"),
        "{e}"
    );
    // the joint fit still works, with a constant S and a warning
    let r = calibrate(&m, &s, &FitOptions::default()).unwrap();
    assert!(r
        .warnings
        .iter()
        .any(|w| w.contains("one temperature only")));
    assert_eq!(r.file.axes["x"].sensitivity.len(), 1);
    let e = calibrate(
        &m,
        &s,
        &FitOptions {
            order_sens: Some(1),
            ..FitOptions::default()
        },
    )
    .unwrap_err();
    assert!(
        matches!(
            e,
            gyrocal_cal::CalError::Campaign(gyrocal_cal::Shortfall::OrderNeedsTemperatures {
                curve: gyrocal_cal::Curve::Sensitivity,
                order: 1,
                have: 1,
                ..
            })
        ),
        "{e:?}"
    );
    assert!(
        e.to_string()
            .contains("a sensitivity of order 1 needs rotations"),
        "{e}"
    );
}

#[test]
fn manifest_errors_name_the_place() {
    let p = Path::new("/lab/campaign.toml");
    let e = Manifest::parse(
        "sensor = \"a\"\n[[session]]\nfile = \"x.csv\"\ntrue_rate_dps = [0.0, 0.0\n",
        p,
    )
    .unwrap_err();
    assert!(
        e.to_string().contains("campaign.toml") && e.to_string().contains("line 4"),
        "{e}"
    );
    let e = Manifest::parse("[[session]]\nfile = \"x.csv\"\n", p).unwrap_err();
    assert!(
        e.to_string().contains("session 1 ('x.csv')") && e.to_string().contains("no true_rate_dps"),
        "{e}"
    );
    let e =
        Manifest::parse("[[session]]\nfile = \"x.csv\"\ntrue_rate_dps = [1.0]\n", p).unwrap_err();
    assert!(e.to_string().contains("three finite numbers"), "{e}");
    let e = Manifest::parse("sensor = \"a\"\n", p).unwrap_err();
    assert!(e.to_string().contains("no [[session]]"), "{e}");
    let e = Manifest::parse(
        "[[session]]\nfile = \"x.csv\"\ntrue_rate_dps = [0.0, 0.0, 0.0]\nrate = 3\n",
        p,
    )
    .unwrap_err();
    assert!(e.to_string().contains("unknown field"), "{e}");
    let m = Manifest::parse(
        "[[session]]\nfile = \"missing.csv\"\ntrue_rate_dps = [0.0, 0.0, 0.0]\n",
        p,
    )
    .unwrap();
    let e = load_sessions(&m).unwrap_err();
    assert!(
        e.to_string().contains("missing.csv") && e.to_string().contains("not found"),
        "{e}"
    );
}

/// The lab procedure's campaign from a sensor whose x senses 1 % of the rate about y and
/// whose z senses −0.8 % of x (misalignment).
fn misaligned_campaign(d: &Dir) -> (Manifest, Vec<Session>) {
    let mut cfg = SensorConfig::default();
    cfg.cross_axis[0][1] = 0.01;
    cfg.cross_axis[2][0] = -0.008;
    let specs = lab_campaign(1200, &mut Rng::new(5));
    write_campaign(&d.0, &cfg, &specs, 5, "test").unwrap();
    let m = Manifest::load(&d.0.join("campaign.toml")).unwrap();
    let s = load_sessions(&m).unwrap();
    (m, s)
}

#[test]
fn matrix_model_recovers_cross_axis_coupling() {
    use gyrocal_cal::Model;
    let d = Dir::new("matrix");
    let (m, s) = misaligned_campaign(&d);
    let diag = calibrate(&m, &s, &FitOptions::default()).unwrap();
    let mat = calibrate(
        &m,
        &s,
        &FitOptions {
            model: Model::Matrix,
            ..FitOptions::default()
        },
    )
    .unwrap();
    assert_eq!(mat.file.model, Model::Matrix);
    let truth = truth();
    // C_ij ≈ −E_ij·S_j(T) at the campaign's mean temperature
    let cxy = mat.file.axes["x"].cross_axis[1];
    let czx = mat.file.axes["z"].cross_axis[0];
    let want_xy = -0.01 * truth[1].sensitivity.eval(30.0);
    let want_zx = 0.008 * truth[0].sensitivity.eval(30.0);
    assert!((cxy / want_xy - 1.0).abs() < 0.1, "C_xy {cxy} vs {want_xy}");
    assert!((czx / want_zx - 1.0).abs() < 0.1, "C_zx {czx} vs {want_zx}");
    assert!(
        mat.file.axes["y"].cross_axis.iter().all(|c| c.abs() < 1e-3),
        "{:?}",
        mat.file.axes["y"].cross_axis
    );
    // rotations about y: the diagonal model leaves ~0.14 deg/s on x, the matrix model does not
    let rot_y = |r: &gyrocal_cal::CalResult| {
        r.file
            .sessions
            .iter()
            .filter(|x| x.true_rate_dps[1] != 0.0)
            .map(|x| x.after.mean_error_dps[0].abs())
            .fold(0.0, f64::max)
    };
    assert!(rot_y(&diag) > 0.1, "diagonal {}", rot_y(&diag));
    assert!(rot_y(&mat) < 0.01, "matrix {}", rot_y(&mat));
    // the lab procedure's method cannot do this, and a campaign without single-axis rotations is refused
    let e = calibrate(
        &m,
        &s,
        &FitOptions {
            model: Model::Matrix,
            method: Method::LabProcedure,
            ..FitOptions::default()
        },
    )
    .unwrap_err();
    assert_eq!(
        e,
        gyrocal_cal::CalError::Options(gyrocal_cal::OptionConflict::MatrixModelNeedsJoint)
    );
    assert!(
        !e.to_string().contains("--"),
        "a library message names no flag: {e}"
    );
    let only_static: Vec<Session> = s.iter().filter(|x| !x.rotates_about(2)).cloned().collect();
    let e = calibrate(
        &m,
        &only_static,
        &FitOptions {
            model: Model::Matrix,
            ..FitOptions::default()
        },
    )
    .unwrap_err();
    assert!(e.to_string().contains("z"), "{e}");
}

#[test]
fn a_cross_axis_term_is_fitted_only_where_a_rotation_about_the_other_axis_alone_shows_it() {
    use gyrocal_cal::{Model, Truth};
    let d = Dir::new("matrix-tilted");
    let (m, s) = misaligned_campaign(&d);
    // the turns about z become turns about x and z at once (as on a tilted table): the x
    // and z rotations at one temperature added sample by sample, the static session's
    // bias taken out once
    let mean_temp = |x: &Session| x.temp_c.iter().sum::<f64>() / x.len() as f64;
    let near = |a: &Session, b: &Session| (mean_temp(a) - mean_temp(b)).abs() < 2.5;
    let mut tilted: Vec<Session> = s.iter().filter(|x| !x.rotates_about(2)).cloned().collect();
    for z in s.iter().filter(|x| x.rotates_about_only(2)) {
        let x = s
            .iter()
            .find(|x| x.rotates_about_only(0) && near(x, z))
            .unwrap();
        let st = s.iter().find(|x| x.is_static() && near(x, z)).unwrap();
        let mut both = z.clone();
        for a in 0..3 {
            for k in 0..both.len() {
                both.rate_dps[a][k] += x.rate_dps[a][k] - st.rate_dps[a][k];
            }
        }
        both.truth = Truth::Rate([13.6, 0.0, 13.6]);
        tilted.push(both);
    }
    let r = calibrate(
        &m,
        &tilted,
        &FitOptions {
            model: Model::Matrix,
            ..FitOptions::default()
        },
    )
    .unwrap();
    assert!(
        r.warnings
            .iter()
            .any(|w| w.contains("no rotation about z alone")),
        "{:?}",
        r.warnings
    );
    let (x, y, z) = (&r.file.axes["x"], &r.file.axes["y"], &r.file.axes["z"]);
    // nothing shows how x and y respond to z: not fitted, no stderr
    assert_eq!((x.cross_axis[2], x.cross_axis_stderr[2]), (0.0, None));
    assert_eq!((y.cross_axis[2], y.cross_axis_stderr[2]), (0.0, None));
    // the rotations about x and y alone still give the other terms, with their stderr
    let truth = truth();
    let want_zx = 0.008 * truth[0].sensitivity.eval(30.0);
    let want_xy = -0.01 * truth[1].sensitivity.eval(30.0);
    assert!(
        (z.cross_axis[0] / want_zx - 1.0).abs() < 0.1,
        "{:?}",
        z.cross_axis
    );
    assert!(
        (x.cross_axis[1] / want_xy - 1.0).abs() < 0.1,
        "{:?}",
        x.cross_axis
    );
    for (a, j) in [(x, 1), (y, 0), (z, 0), (z, 1)] {
        let se = a.cross_axis_stderr[j].unwrap();
        assert!(se > 0.0 && se < 2e-3, "{se}");
    }
    // S of z comes from the tilted turns, with x's share taken out by C_zx
    let sz = z
        .sensitivity
        .iter()
        .rev()
        .fold(0.0, |acc, c| acc * 30.0 + c);
    assert!(
        (sz / truth[2].sensitivity.eval(30.0) - 1.0).abs() < 0.002,
        "{sz}"
    );
}

#[test]
fn verification_sessions_stay_out_of_the_fit_and_are_reported() {
    let d = Dir::new("verify");
    let plan = lab_campaign(1200, &mut Rng::new(6));
    let (m1, s1) = campaign(&d.0.join("a"), 6, Some(plan.clone()));
    let mut with = plan;
    with.extend(gyrocal_sim::verification_sessions(1200));
    let (m2, s2) = campaign(&d.0.join("b"), 6, Some(with));
    assert_eq!(m2.sessions.iter().filter(|e| e.verify).count(), 4);
    let r1 = calibrate(&m1, &s1, &FitOptions::default()).unwrap();
    let r2 = calibrate(&m2, &s2, &FitOptions::default()).unwrap();
    // the first ten sessions are the same data: the fit is the same to the bit
    assert_eq!(r1.file.axes, r2.file.axes);
    assert_eq!(r2.file.sessions.len(), 14);
    let v: Vec<_> = r2.file.sessions.iter().filter(|s| s.verify).collect();
    assert_eq!(v.len(), 4);
    for s in v {
        for a in 0..3 {
            assert!(
                s.after.mean_error_dps[a].abs() < 0.03,
                "{} axis {a}: {:?}",
                s.file,
                s.after
            );
        }
    }
}

#[test]
fn the_calibrated_rate_uncertainty_covers_held_out_sessions() {
    let d = Dir::new("sigma");
    let truth = truth();
    let (mut z_held, mut z_coef_only, mut z_bias) = (Vec::new(), Vec::new(), Vec::new());
    for seed in 1..=8u64 {
        let mut specs = lab_campaign(1200, &mut Rng::new(seed));
        specs.extend(gyrocal_sim::verification_sessions(1200));
        let (m, s) = campaign(&d.0.join(seed.to_string()), seed, Some(specs));
        let r = calibrate(&m, &s, &FitOptions::default()).unwrap();
        let model = r.file.model().unwrap();
        for (axis, name) in ["x", "y", "z"].iter().enumerate() {
            let a = &r.file.axes[*name];
            let coef = gyrocal_cal::AxisOut {
                bias_model_error_dps: None,
                ..a.clone()
            };
            // a new session's mean calibrated error against the stated 1σ
            for h in s.iter().filter(|x| x.entry.verify) {
                let m3 = [0, 1, 2].map(|k| gyrocal_cal::mean(&h.rate_dps[k]));
                let (p, _) = model.temp_point(h.mean_temp_c());
                let e = gyrocal_cal::mean(&errors(h, axis, &model));
                z_held.push(e / a.rate_sigma_dps(axis, m3, p).unwrap());
                z_coef_only.push(e / coef.rate_sigma_dps(axis, m3, p).unwrap());
            }
            // the coefficients' part alone against the true B(T)
            for t in [-10.0, 5.0, 20.0, 35.0] {
                let sb = coef
                    .uncertainty_at(gyrocal_model::TempPoint::at(t))
                    .unwrap();
                let b = model.axes[axis].bias_dps.eval(t) - truth[axis].bias_dps.eval(t);
                z_bias.push(b / sb.bias_dps);
            }
        }
    }
    let within =
        |z: &[f64], k: f64| z.iter().filter(|v| v.abs() < k).count() as f64 / z.len() as f64;
    eprintln!(
        "held-out sessions: {:.0} % within 1 sigma, {:.0} % within 2 ({} values; {:.0} % and {:.0} % with the coefficients' part alone); B(T) coefficients against the truth: {:.0} %, {:.0} %",
        100.0 * within(&z_held, 1.0),
        100.0 * within(&z_held, 2.0),
        z_held.len(),
        100.0 * within(&z_coef_only, 1.0),
        100.0 * within(&z_coef_only, 2.0),
        100.0 * within(&z_bias, 1.0),
        100.0 * within(&z_bias, 2.0)
    );
    // a new session's bias sits off B(T) by the session scatter: the stated 1σ covers it as
    // a 1σ should, where the coefficients' part alone would not
    assert!((0.55..0.85).contains(&within(&z_held, 1.0)), "{z_held:?}");
    assert!(within(&z_held, 2.0) >= 0.88, "{z_held:?}");
    assert!(within(&z_coef_only, 1.0) < within(&z_held, 1.0) - 0.1);
    assert!(within(&z_bias, 2.0) >= 0.8, "{z_bias:?}");
}

#[test]
fn a_manifest_written_from_its_schema_reads_back_the_same() {
    use gyrocal_cal::manifest::{Segment, Truth};
    use gyrocal_io::campaign::{CampaignKeys, ReadKeys, SegmentKeys, SessionKeys, TruthKeys};
    let keys = CampaignKeys {
        sensor: Some("IIM-42652 SN 7".into()),
        operator: Some("lab".into()),
        read: ReadKeys {
            rate_unit: Some("counts".into()),
            counts_per_dps: Some(16.4),
            rate_hz: Some(204.8),
            ..ReadKeys::default()
        },
        session: vec![
            SessionKeys {
                file: "static.csv".into(),
                truth: TruthKeys {
                    true_rate_dps: Some(vec![0.0, 0.0, 0.0]),
                    ..TruthKeys::default()
                },
                ref_temp_c: Some(24.5),
                verify: true,
                ..SessionKeys::default()
            },
            SessionKeys {
                file: "turns.csv".into(),
                segments: Some(vec![
                    SegmentKeys {
                        rows: vec![0, 100],
                        truth: TruthKeys {
                            true_rate_dps: Some(vec![0.0, 0.0, 0.0]),
                            ..TruthKeys::default()
                        },
                        label: None,
                    },
                    SegmentKeys {
                        rows: vec![150, 400],
                        truth: TruthKeys {
                            true_angle_deg: Some(vec![360.0, 0.0, 0.0]),
                            angle_uncertainty_deg: Some(1.0),
                            ..TruthKeys::default()
                        },
                        label: Some("x turn".into()),
                    },
                ]),
                read: ReadKeys {
                    columns: Some(vec!["a".into(), "b".into(), "c".into()]),
                    ..ReadKeys::default()
                },
                ..SessionKeys::default()
            },
        ],
        ..CampaignKeys::default()
    };
    let text = toml::to_string(&keys).unwrap();
    assert_eq!(
        toml::from_str::<CampaignKeys>(&text).unwrap(),
        keys,
        "{text}"
    );
    let m = Manifest::parse(&text, Path::new("lab/campaign.toml")).unwrap();
    assert_eq!(m.sensor.as_deref(), Some("IIM-42652 SN 7"));
    assert_eq!(m.metadata, vec![("operator".into(), "lab".into())]);
    let [a, b] = &m.sessions[..] else {
        panic!("{m:?}")
    };
    assert!(a.verify && a.ref_temp_c == Some(24.5));
    assert_eq!(
        a.read.rate_hz,
        Some(204.8),
        "the manifest's keys hold for each session"
    );
    assert_eq!(b.path, Path::new("lab/turns.csv"));
    assert_eq!(b.read.columns.as_ref().unwrap()[2], "c");
    assert_eq!(
        b.segments[1],
        Segment {
            rows: Some([150, 400]),
            truth: Truth::Angle {
                deg: [360.0, 0.0, 0.0],
                uncertainty_deg: 1.0
            },
            label: Some("x turn".into()),
        }
    );
}

/// A warm-up log whose die lags the thermometer by a 5-minute time constant: cooled
/// 25 -> 5 degC in 30 min, warmed back over 4 h, at 1 Hz. The bias read against the
/// reported temperature differs between cooling and warming (thermal lag); the fit then
/// tries B(T) + h*dT/dt, keeps it because it lowers the held-out error, and h is the lag's
/// -B'*tau (per degC/min). Without a lag the term is never tried.
#[test]
fn a_lagging_die_gets_a_hysteresis_term_that_the_held_out_error_chooses() {
    let d = Dir::new("hysteresis");
    let tau_s = 300.0;
    let write = |name: &str, lag: bool| {
        let mut rng = Rng::new(11);
        let mut csv = String::from("time_s,gx_dps,gy_dps,gz_dps,temp_c\n");
        let mut die = 25.0f64;
        for k in 0..(1800 + 14_400) {
            let t = if k < 1800 {
                25.0 - 20.0 * k as f64 / 1800.0
            } else {
                5.0 + 20.0 * (k - 1800) as f64 / 14_400.0
            };
            die += (t - die) / (tau_s + 1.0);
            let at = if lag { die } else { t };
            let b = [0.1 + 0.02 * at, -0.05 + 0.01 * at, 0.2];
            let g: Vec<String> = b
                .iter()
                .map(|v| format!("{:.6}", v + 0.01 * rng.normal()))
                .collect();
            csv.push_str(&format!(
                "{k},{},{:.3}\n",
                g.join(","),
                t + 0.01 * rng.normal()
            ));
        }
        let dir = d.0.join(name);
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("ramp.csv"), csv).unwrap();
        std::fs::write(
            dir.join("campaign.toml"),
            "[[session]]\nfile = \"ramp.csv\"\ntrue_rate_dps = [0.0, 0.0, 0.0]\n",
        )
        .unwrap();
        let m = Manifest::load(&dir.join("campaign.toml")).unwrap();
        let s = load_sessions(&m).unwrap();
        (calibrate(&m, &s, &FitOptions::default()).unwrap(), s)
    };
    let (r, sessions) = write("lag", true);
    let lag = r.file.thermal_lag.as_ref().expect("a ramp both ways");
    for (axis, slope) in [("x", 0.02), ("y", 0.01)] {
        let h = lag[axis]
            .hysteresis
            .as_ref()
            .expect("the lag flagged, the term tried");
        eprintln!("{axis}: {}", h.summary());
        assert!(h.adopted, "{h:?}");
        assert!(h.held_out_rms_dps[1] < 0.5 * h.held_out_rms_dps[0], "{h:?}");
        let want = -slope * tau_s / 60.0;
        let [coef, se] = h.bias_dps_per_c_per_min;
        assert!(
            (coef - want).abs() < 0.15 * want.abs(),
            "{axis}: h {coef} ± {se}, want {want}"
        );
        assert!(!lag[axis].significant, "what is left: {:?}", lag[axis]);
    }
    // z does not depend on temperature: nothing to lag
    assert!(lag["z"].hysteresis.is_none());
    // apply with the file's model gives the fit's own residuals: near zero after the term
    let mut applier = r.file.applier().unwrap();
    assert!(applier.needs_rate_hz());
    assert_eq!(
        applier.row([0.0; 3], Some(20.0)),
        Err(gyrocal_cal::ApplyError::NoSampleRate)
    );
    applier.set_rate_hz(1.0);
    let round =
        gyrocal_cal::CalFile::parse(&serde_json::to_string(&r.file).unwrap(), "cal.json").unwrap();
    assert_eq!(
        round.model().unwrap(),
        r.file.model().unwrap(),
        "cal.json keeps the term"
    );
    // a calibration file whose window is not one the fit tries (written elsewhere): its
    // term still applies in the session tables, Ṫ from the nearest window the reading has
    let rms_with = |rate_term: Option<gyrocal_model::RateTerm>| {
        let model = gyrocal_model::Calibration {
            rate_term,
            ..r.file.model().unwrap()
        };
        let rep = gyrocal_cal::session_reports(&sessions, &model, &Default::default());
        rep.iter()
            .map(|s| s.after.rms_error_dps[0])
            .fold(0.0, f64::max)
    };
    let term = r.file.model().unwrap().rate_term.unwrap();
    let off_grid = gyrocal_model::RateTerm {
        window_s: term.window_s * 1.1,
        ..term
    };
    let (on, off, none) = (
        rms_with(Some(term)),
        rms_with(Some(off_grid)),
        rms_with(None),
    );
    assert!(
        off < 0.6 * none && (off / on - 1.0).abs() < 0.3,
        "{on} {off} {none}"
    );
    // without a lag the term is not tried
    let (plain, _) = write("plain", false);
    let lag = plain.file.thermal_lag.as_ref().unwrap();
    assert!(
        lag.values()
            .all(|l| l.hysteresis.is_none() && !l.significant),
        "{lag:?}"
    );
    assert!(plain.file.temp_rate_window_s.is_none());
}
