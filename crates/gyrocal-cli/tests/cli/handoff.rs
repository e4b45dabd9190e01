//! The hand-off to the attitude filter through the real binary: `noise`'s dead reckoning,
//! `plan`, `export --noise` in its three formats, and their bad input.

use crate::common::*;

/// A 1 h simulated log at 50 Hz and its noise.json.
fn noise_json(d: &TempDir) -> std::path::PathBuf {
    let log = d.0.join("long.csv");
    simulated_log(&log, "3600", "50", &["--seed", "9"]);
    let json = d.0.join("noise.json");
    let o = gyrocal(&[
        "noise",
        p(&log),
        "--json",
        p(&json),
        "--bias-window-s",
        "20",
    ]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert!(o.stdout.contains("dead reckoning"), "{}", o.stdout);
    json
}

fn num(v: &serde_json::Value, path: &[&str]) -> f64 {
    let mut x = v;
    for k in path {
        x = if let Ok(i) = k.parse::<usize>() {
            &x[i]
        } else {
            &x[*k]
        };
    }
    x.as_f64()
        .unwrap_or_else(|| panic!("{path:?} is not a number: {x}"))
}

#[test]
fn dead_reckoning_plan_and_filter_exports() {
    let d = TempDir::new("handoff");
    let json = noise_json(&d);
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(v["format"], "gyrocal-noise");
    let s = &v["series"][0];
    let dr = &s["dead_reckoning"];
    assert_eq!(dr["bias_window_s"], 20.0);
    let n = dr["t_s"].as_array().unwrap().len();
    assert!(n >= 8 && dr["t_s"][0] == 1.0);
    for key in [
        "sigma_deg",
        "sigma_deg_ci",
        "sigma_deg_measured",
        "extrapolated",
    ] {
        assert_eq!(dr[key].as_array().unwrap().len(), n, "{key}");
    }
    // the filter formats: every value of the JSON in the C header
    let fj = d.0.join("filter.json");
    let o = gyrocal(&[
        "export",
        "--noise",
        p(&json),
        "--format",
        "filter-json",
        "--filter-rate-hz",
        "10",
        "--out",
        p(&fj),
    ]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let f: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&fj).unwrap()).unwrap();
    let ax = &f["axes"][0];
    let sv = num(ax, &["continuous", "sigma_v_rad_per_sqrt_s"]);
    let n_dps = num(s, &["arw_deg_per_sqrt_h"]) / 60.0;
    assert!((sv / n_dps.to_radians() - 1.0).abs() < 1e-12);
    let su = num(ax, &["continuous", "sigma_u_rad_per_s_per_sqrt_s"]);
    let dt = 0.1;
    assert!(
        (num(ax, &["discrete", "q_angle_rad2"]) - (sv * sv * dt + su * su * dt.powi(3) / 3.0))
            .abs()
            <= 1e-15 * sv * sv
    );
    // the overbound covers every upper bound of the fitted range, and the nominal terms
    assert!(num(ax, &["overbound", "min_cover_ratio"]) >= 1.0);
    assert!(num(ax, &["overbound", "k_sigma"]) >= 0.0);
    for key in ["sigma_v_rad_per_sqrt_s", "sigma_u_rad_per_s_per_sqrt_s"] {
        assert!(
            num(ax, &["overbound", "continuous", key]) >= num(ax, &["continuous", key]),
            "{key}"
        );
    }
    for (i, g) in ax["continuous"]["gauss_markov"]
        .as_array()
        .unwrap()
        .iter()
        .enumerate()
    {
        let over = &ax["overbound"]["continuous"]["gauss_markov"][i];
        assert_eq!(over["tau_c_s"], g["tau_c_s"]);
        assert!(over["sigma_rad_per_s"].as_f64() >= g["sigma_rad_per_s"].as_f64());
    }
    let fc = d.0.join("gyro_noise.h");
    let o = gyrocal(&[
        "export",
        "--noise",
        p(&json),
        "--format",
        "filter-c",
        "--filter-rate-hz",
        "10",
        "--board-window",
        "100",
        "--out",
        p(&fc),
    ]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let h = std::fs::read_to_string(&fc).unwrap();
    let c_value = |name: &str| -> f64 {
        let line = h
            .lines()
            .find(|l| l.contains(&format!(" {name} = ")))
            .unwrap_or_else(|| panic!("{name} missing"));
        line.split('=')
            .nth(1)
            .unwrap()
            .trim()
            .trim_end_matches(';')
            .parse()
            .unwrap()
    };
    // every value of every axis, nominal and overbound, in both files
    for (k, axis) in ["GX", "GY", "GZ"].iter().enumerate() {
        let a = &f["axes"][k];
        for (set, base) in [
            ("NOMINAL", a.clone()),
            ("OVERBOUND", a["overbound"].clone()),
        ] {
            let mut pairs: Vec<(String, f64)> = vec![];
            let c = &base["continuous"];
            let dd = &base["discrete"];
            for (name, v) in [
                ("SIGMA_V_RAD_PER_SQRT_S", &c["sigma_v_rad_per_sqrt_s"]),
                (
                    "SIGMA_U_RAD_PER_S_PER_SQRT_S",
                    &c["sigma_u_rad_per_s_per_sqrt_s"],
                ),
                ("Q_ANGLE_RAD2", &dd["q_angle_rad2"]),
                ("Q_ANGLE_BIAS_RAD2_PER_S", &dd["q_angle_bias_rad2_per_s"]),
                (
                    "Q_ANGLE_BIAS_MEKF_RAD2_PER_S",
                    &dd["q_angle_bias_mekf_rad2_per_s"],
                ),
                ("Q_BIAS_RAD2_PER_S2", &dd["q_bias_rad2_per_s2"]),
            ] {
                pairs.push((name.to_string(), v.as_f64().unwrap()));
            }
            let gm = c["gauss_markov"].as_array().unwrap();
            pairs.push(("GM_COUNT".into(), gm.len() as f64));
            for (i, g) in gm.iter().enumerate() {
                let gd = &dd["gauss_markov"][i];
                for (name, v) in [
                    ("SIGMA_RAD_PER_S", &g["sigma_rad_per_s"]),
                    ("TAU_C_S", &g["tau_c_s"]),
                    ("Q_RAD2_PER_S3", &g["q_rad2_per_s3"]),
                    ("PHI", &gd["phi"]),
                    ("Q_RAD2_PER_S2", &gd["q_rad2_per_s2"]),
                ] {
                    pairs.push((format!("GM{i}_{name}"), v.as_f64().unwrap()));
                }
            }
            for (name, want) in pairs {
                let cname = format!("GYRO_{axis}_{set}_{name}");
                let got = c_value(&cname);
                assert!(
                    got == want || (got / want - 1.0).abs() < 1e-12,
                    "{cname}: {got} vs {want}"
                );
            }
        }
    }
    {
        let src = d.0.join("t.c");
        std::fs::write(&src, "#include \"gyro_noise.h\"\nint main(void) { return GYRO_GX_NOMINAL_Q_ANGLE_RAD2 > 0.0 ? 0 : 1; }\n").unwrap();
        let exe = d.0.join("t");
        compile_c(&[&src], &[&d.0], &exe);
        assert_eq!(run_with_stdin(&exe, ""), "");
    }
    let fy = d.0.join("filter.yaml");
    let o = gyrocal(&[
        "export",
        "--noise",
        p(&json),
        "--format",
        "filter-yaml",
        "--out",
        p(&fy),
    ]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert!(std::fs::read_to_string(&fy)
        .unwrap()
        .contains("sigma_v_rad_per_sqrt_s: "));
    // plan from the file and from datasheet values
    let pj = d.0.join("plan.json");
    let o = gyrocal(&[
        "plan",
        "--noise",
        p(&json),
        "--target",
        "N=5%",
        "--duration-s",
        "3600",
        "--replicates",
        "0",
        "--json",
        p(&pj),
    ]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let pv: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&pj).unwrap()).unwrap();
    assert_eq!(pv["axes"].as_array().unwrap().len(), 3);
    assert_eq!(pv["axes"][0]["targets"][0]["term"], "N");
    assert!(num(&pv, &["axes", "0", "duration_s"]) > 0.0);
    assert!(num(&pv, &["axes", "0", "at_duration", "relative_stderr", "N"]) < 0.05);
    // no estimator beats the information bound: the fit's error and length are at or
    // above the bound's, and the noise file states the bound per term
    for axis in ["0", "1", "2"] {
        let at = |k: &str| num(&pv, &["axes", axis, "at_duration", k, "N"]);
        assert!(at("information_bound") <= at("relative_stderr"), "{pv}");
        let t = |k: &str| num(&pv, &["axes", axis, "targets", "0", k]);
        assert!(t("information_bound_duration_s") <= t("duration_s"), "{pv}");
    }
    let nv: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let s0 = &nv["series"][0];
    let bound_n = s0["information_bound_relative_stderr"]["N"]
        .as_f64()
        .unwrap();
    let rel_n = s0["arw_deg_per_sqrt_h_stderr"].as_f64().unwrap()
        / s0["arw_deg_per_sqrt_h"].as_f64().unwrap();
    assert!(
        bound_n > 0.0 && bound_n <= rel_n * (1.0 + 1e-12),
        "{bound_n} {rel_n}"
    );
    // a datasheet prior (N 0.228, B 5 at 10 Hz) with more arguments
    let datasheet = |more: &[&str]| {
        let mut args = vec!["plan", "--arw", "0.228", "--bias-instability", "5"];
        args.extend_from_slice(&["--rate-hz", "10", "--replicates", "0"]);
        args.extend_from_slice(more);
        gyrocal(&args)
    };
    let o = datasheet(&["--target", "B=30%", "--json", "-"]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let pv: serde_json::Value = serde_json::from_str(&o.stdout).unwrap();
    assert!(pv["axes"][0]["column"].is_null());
    let t = |k: &str| num(&pv, &["axes", "0", "targets", "0", k]);
    assert!(t("information_bound_duration_s") <= t("duration_s"), "{pv}");
    // the table names the bound's length
    let o = datasheet(&["--quantization", "0.01", "--duration-s", "3600"]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert!(o.stdout.contains("(information bound "), "{}", o.stdout);
}

#[test]
fn bad_input_is_refused_and_nothing_written() {
    let d = TempDir::new("handoff-bad");
    let json = noise_json(&d);
    let text = std::fs::read_to_string(&json).unwrap();
    let out = d.0.join("never.json");
    let other = d.0.join("v9.json");
    std::fs::write(
        &other,
        text.replace("\"format_version\": 1", "\"format_version\": 9"),
    )
    .unwrap();
    let nokeys = d.0.join("nokeys.json");
    std::fs::write(
        &nokeys,
        "{\"format\": \"gyrocal-noise\", \"format_version\": 1, \"rate_hz\": 50}",
    )
    .unwrap();
    let cases: Vec<(Vec<&str>, i32, &str)> = vec![
        (
            vec![
                "export",
                "--noise",
                p(&other),
                "--format",
                "filter-json",
                "--out",
                p(&out),
            ],
            1,
            "format version 9",
        ),
        (
            vec![
                "export",
                "--noise",
                p(&nokeys),
                "--format",
                "filter-json",
                "--out",
                p(&out),
            ],
            1,
            "missing field",
        ),
        (
            vec![
                "export",
                "--noise",
                p(&json),
                "--format",
                "filter-json",
                "--filter-rate-hz",
                "0",
                "--out",
                p(&out),
            ],
            2,
            "positive",
        ),
        (
            vec![
                "export",
                "--noise",
                p(&json),
                "--format",
                "filter-json",
                "--filter-rate-hz",
                "-5",
                "--out",
                p(&out),
            ],
            2,
            "positive",
        ),
        (
            vec![
                "export",
                "--noise",
                p(&json),
                "--format",
                "c",
                "--out",
                p(&out),
            ],
            1,
            "calibration",
        ),
        (
            vec![
                "plan",
                "--noise",
                p(&other),
                "--target",
                "B=20%",
                "--json",
                p(&out),
            ],
            1,
            "format version 9",
        ),
        (
            vec![
                "plan",
                "--arw",
                "0.2",
                "--rate-hz",
                "10",
                "--target",
                "K=20%",
                "--json",
                p(&out),
            ],
            1,
            "prior has no rate random walk",
        ),
        (
            vec![
                "plan",
                "--arw",
                "0.2",
                "--rate-hz",
                "0",
                "--target",
                "N=20%",
            ],
            2,
            "positive",
        ),
        (
            vec![
                "plan",
                "--arw",
                "0.2",
                "--rate-hz",
                "10",
                "--target",
                "X=20%",
            ],
            2,
            "unknown term",
        ),
        (
            vec!["plan", "--arw", "0.2", "--target", "N=20%"],
            1,
            "--rate-hz",
        ),
    ];
    for (args, code, msg) in cases {
        let o = gyrocal(&args);
        assert_eq!(o.code, code, "{args:?}: {}", o.stderr);
        assert!(o.stderr.contains(msg), "{args:?}: {}", o.stderr);
        assert!(!out.exists(), "{args:?} wrote a file");
    }
    // a bias window longer than the log
    let log = d.0.join("long.csv");
    let o = gyrocal(&[
        "noise",
        p(&log),
        "--bias-window-s",
        "7200",
        "--json",
        p(&out),
    ]);
    assert_eq!(o.code, 1, "{}", o.stderr);
    assert!(o.stderr.contains("longer than the log"), "{}", o.stderr);
    assert!(!out.exists());
}

#[test]
fn the_filters_initial_bias_comes_from_the_calibrations_uncertainty() {
    let d = TempDir::new("handoff-cal");
    let json = noise_json(&d);
    let camp = d.0.join("camp");
    let cal = fitted_campaign(&camp, "4", &[]);
    let export = |temp: &str, format: &str, out: &str| {
        let path = d.0.join(out);
        let o = gyrocal(&[
            "export",
            "--noise",
            p(&json),
            "--cal",
            p(&cal),
            "--temp-c",
            temp,
            "--format",
            format,
            "--out",
            p(&path),
        ]);
        assert_eq!(o.code, 0, "{}", o.stderr);
        std::fs::read_to_string(path).unwrap()
    };
    let v: serde_json::Value =
        serde_json::from_str(&export("20", "filter-json", "f.json")).unwrap();
    let c: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&cal).unwrap()).unwrap();
    for (i, name) in ["x", "y", "z"].iter().enumerate() {
        let b = &v["axes"][i]["initial_bias"];
        let sigma = num(b, &["sigma_dps"]);
        assert_eq!(num(b, &["temp_c"]), 20.0);
        assert!((num(b, &["sigma_rad_per_s"]) / sigma.to_radians() - 1.0).abs() < 1e-12);
        // at least the model error, and of the order of the bias's standard errors
        let model = num(&c["axes"][name], &["bias_model_error_dps"]);
        assert!(
            sigma >= model && sigma < model + 0.05,
            "{name}: {sigma} vs {model}"
        );
    }
    // farther from the data: a larger initial uncertainty
    let hot: serde_json::Value =
        serde_json::from_str(&export("70", "filter-json", "h.json")).unwrap();
    assert!(
        num(&hot["axes"][0]["initial_bias"], &["sigma_dps"])
            > num(&v["axes"][0]["initial_bias"], &["sigma_dps"])
    );
    let h = export("20", "filter-c", "f.h");
    assert!(h.contains("P0_BIAS_SIGMA_RAD_PER_S"), "{h}");
    // without --cal there is none, as before
    let o = gyrocal(&[
        "export",
        "--noise",
        p(&json),
        "--format",
        "filter-json",
        "--out",
        "-",
    ]);
    assert!(!o.stdout.contains("initial_bias"));
}

#[test]
fn dead_reckoning_with_the_calibrations_bias() {
    let d = TempDir::new("handoff-dr-cal");
    let log = d.0.join("long.csv");
    simulated_log(&log, "1800", "20", &["--seed", "5"]);
    let camp = d.0.join("camp");
    let cal = fitted_campaign(&camp, "6", &[]);
    let json = d.0.join("noise.json");
    let o = gyrocal(&[
        "noise",
        p(&log),
        "--json",
        p(&json),
        "--cal",
        p(&cal),
        "--temp-c",
        "20",
    ]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert!(o.stdout.contains("dead reckoning with"), "{}", o.stdout);
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let c: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&cal).unwrap()).unwrap();
    for k in 0..3 {
        let dr = &v["series"][k]["dead_reckoning"];
        let cb = &dr["calibrated"];
        let sb = num(cb, &["bias_sigma_dps"]);
        assert_eq!(num(cb, &["temp_c"]), 20.0);
        assert!(sb >= num(&c["axes"][["x", "y", "z"][k]], &["bias_model_error_dps"]));
        let t: Vec<f64> = dr["t_s"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        let s: Vec<f64> = cb["sigma_deg"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        assert_eq!(t.len(), s.len());
        for (&ti, &si) in t.iter().zip(&s) {
            // at least the bias error's own growth, and growing with t
            assert!(si >= sb * ti * (1.0 - 1e-12), "{ti}: {si} vs {}", sb * ti);
        }
        assert!(s.windows(2).all(|w| w[1] > w[0]));
    }
    // the lab procedure's method has no covariance: said
    let lab = d.0.join("lab.json");
    assert_eq!(
        gyrocal(&[
            "fit",
            p(&camp.join("campaign.toml")),
            "--out",
            p(&lab),
            "--method",
            "lab"
        ])
        .code,
        0
    );
    assert_bad(
        &gyrocal(&["noise", p(&log), "--cal", p(&lab)]),
        &["no covariance"],
    );
}
