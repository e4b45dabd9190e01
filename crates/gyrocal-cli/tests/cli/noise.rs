//! `gyrocal noise` through the real binary: JSON contract, Kalibr file, bad input.

use crate::common::*;

#[test]
fn json_kalibr_and_plot_from_a_simulated_log() {
    let d = TempDir::new("noise");
    let log = d.0.join("long.csv");
    let o = gyrocal(&[
        "simulate",
        "session",
        "--out",
        p(&log),
        "--duration-s",
        "3600",
        "--rate-hz",
        "50",
        "--seed",
        "4",
    ]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let (json, yaml, svg) = (d.0.join("n.json"), d.0.join("imu.yaml"), d.0.join("n.svg"));
    let o = gyrocal(&[
        "noise",
        p(&log),
        "--json",
        p(&json),
        "--kalibr",
        p(&yaml),
        "--plot",
        p(&svg),
    ]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert!(
        o.stdout.contains("angle random walk N")
            && o.stdout.contains("recommended averaging window"),
        "{}",
        o.stdout
    );
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let s = &v["series"];
    assert_eq!(s.as_array().unwrap().len(), 3);
    for key in [
        "column",
        "quantization_deg",
        "quantization_deg_stderr",
        "arw_deg_per_sqrt_h",
        "arw_deg_per_sqrt_h_stderr",
        "bias_instability_deg_per_h",
        "bias_instability_deg_per_h_stderr",
        "bias_instability_tau_s",
        "rrw_deg_per_h_per_sqrt_h",
        "rrw_deg_per_h_per_sqrt_h_stderr",
        "rate_ramp_deg_per_h2",
        "rate_ramp_deg_per_h2_stderr",
        "recommended_window_s",
        "recommended_window_samples",
        "fit_residual",
    ] {
        assert!(s[0].get(key).is_some(), "missing key {key}");
    }
    let n = s[1]["arw_deg_per_sqrt_h"].as_f64().unwrap();
    assert!((n / 0.228 - 1.0).abs() < 0.05, "N {n}");
    let w = s[2]["recommended_window_s"].as_f64().unwrap();
    assert_eq!(
        s[2]["recommended_window_samples"].as_u64().unwrap(),
        (w * 50.0).round() as u64
    );
    let y = std::fs::read_to_string(&yaml).unwrap();
    let nd: f64 = y
        .lines()
        .find_map(|l| l.strip_prefix("gyroscope_noise_density: "))
        .unwrap()
        .parse()
        .unwrap();
    // worst axis N in rad/s/sqrt(Hz) = deg/sqrt(h) / 60 * pi/180
    let worst = (0..3)
        .map(|i| s[i]["arw_deg_per_sqrt_h"].as_f64().unwrap())
        .fold(0.0, f64::max);
    assert!((nd - worst / 60.0 * std::f64::consts::PI / 180.0).abs() < 1e-9 * nd.max(1.0));
    assert!(y.contains("update_rate: 50"));
    assert!(std::fs::read_to_string(&svg).unwrap().starts_with("<svg"));
}

#[test]
fn bad_noise_input() {
    let d = TempDir::new("noisebad");
    let short = d.file("short.csv", session(10).as_bytes());
    let o = gyrocal(&["noise", p(&short)]);
    assert_eq!(o.code, 1);
    assert!(
        o.stderr.contains("short.csv") && o.stderr.contains("too few"),
        "{}",
        o.stderr
    );
    let missing = d.0.join("nope.csv");
    let o = gyrocal(&["noise", p(&missing)]);
    assert_eq!(o.code, 1);
    assert!(o.stderr.contains("nope.csv"), "{}", o.stderr);
    let nan = d.file("nan.csv", set_field(&session(200), 40, 3, "NaN").as_bytes());
    let o = gyrocal(&["noise", p(&nan)]);
    assert_eq!(o.code, 1);
    assert!(o.stderr.contains("nan.csv:40:4"), "{}", o.stderr);
    // a NaN value is refused unless asked for; then it is one missing sample
    let o = gyrocal(&["noise", p(&nan), "--column", "gy_dps", "--allow-gaps"]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert!(
        o.stderr.contains("1 of 200 samples missing"),
        "{}",
        o.stderr
    );
    let f = d.file("ok.csv", session(200).as_bytes());
    let o = gyrocal(&["noise", p(&f), "--plot", p(&d.0.join("x.pdf"))]);
    assert_bad(&o, &["x.pdf", ".svg or .png"]);
}

#[test]
fn bootstrap_standard_errors() {
    let d = TempDir::new("noiseboot");
    let log = d.0.join("l.csv");
    assert_eq!(
        gyrocal(&[
            "simulate",
            "session",
            "--out",
            p(&log),
            "--duration-s",
            "1800",
            "--rate-hz",
            "20",
            "--seed",
            "2"
        ])
        .code,
        0
    );
    let json = d.0.join("n.json");
    let o = gyrocal(&[
        "noise",
        p(&log),
        "--column",
        "gx_dps",
        "--bootstrap",
        "12",
        "--json",
        p(&json),
    ]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(
        v["stderr_method"],
        "parametric bootstrap, 12 replicates; never below the information bound"
    );
    let s = &v["series"][0];
    let (n, se) = (
        s["arw_deg_per_sqrt_h"].as_f64().unwrap(),
        s["arw_deg_per_sqrt_h_stderr"].as_f64().unwrap(),
    );
    assert!(se > 0.0 && se < 0.1 * n, "N {n} ± {se}");
    // the replicates' spread agrees with the fit's own covariance (12 replicates give the
    // spread to about 20 %)
    let plain = d.0.join("plain.json");
    let o = gyrocal(&["noise", p(&log), "--column", "gx_dps", "--json", p(&plain)]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&plain).unwrap()).unwrap();
    let se_fit = v["series"][0]["arw_deg_per_sqrt_h_stderr"]
        .as_f64()
        .unwrap();
    assert!(
        (0.4..2.5).contains(&(se / se_fit)),
        "bootstrap {se} vs covariance {se_fit}"
    );
    assert_bad(
        &gyrocal(&["noise", p(&log), "--bootstrap", "3"]),
        &["at least 10"],
    );
}

/// One axis at a time (automatic for files over 2 GB) gives the same results as all at
/// once.
#[test]
fn one_axis_at_a_time_gives_the_same_fits() {
    let d = TempDir::new("noise-axis");
    let log = d.0.join("l.csv");
    let o = gyrocal(&[
        "simulate",
        "session",
        "--out",
        p(&log),
        "--duration-s",
        "600",
        "--rate-hz",
        "50",
    ]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let (all, one) = (d.0.join("all.json"), d.0.join("one.json"));
    let o = gyrocal(&["noise", p(&log), "--json", p(&all)]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let o = gyrocal(&["noise", p(&log), "--one-axis-at-a-time", "--json", p(&one)]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert!(o.stderr.contains("one axis at a time"), "{}", o.stderr);
    assert_eq!(
        std::fs::read_to_string(&all).unwrap(),
        std::fs::read_to_string(&one).unwrap()
    );
}

#[test]
fn json_has_the_fit_range_the_fitted_curve_and_gauss_markov_terms() {
    let d = TempDir::new("noise-gm");
    let log = d.0.join("real.csv");
    let o = gyrocal(&[
        "simulate",
        "session",
        "--out",
        p(&log),
        "--duration-s",
        "3600",
        "--rate-hz",
        "100",
        "--full-scale-dps",
        "31.25",
        "--signal-path",
        "low-noise",
        "--gauss-markov",
        "0.004,2",
        "--seed",
        "3",
    ]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let json = d.0.join("n.json");
    let o = gyrocal(&["noise", p(&log), "--column", "gx_dps", "--json", p(&json)]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert!(o.stdout.contains("Gauss-Markov"), "{}", o.stdout);
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let s = &v["series"][0];
    let range = s["fit_tau_range_s"].as_array().unwrap();
    let (lo, hi) = (range[0].as_f64().unwrap(), range[1].as_f64().unwrap());
    assert!(lo < hi, "{range:?}");
    let taus = s["allan"]["tau_s"].as_array().unwrap();
    let fit = s["allan"]["fit_dps"].as_array().unwrap();
    assert_eq!(taus.len(), fit.len());
    for (t, f) in taus.iter().zip(fit) {
        assert_eq!(f.is_null(), t.as_f64().unwrap() < lo, "{t} {f}");
    }
    let gm = s["gauss_markov"].as_array().unwrap();
    let hump = gm
        .iter()
        .find(|g| (g["tau_c_s"].as_f64().unwrap() / 2.0 - 1.0).abs() < 0.4)
        .unwrap_or_else(|| panic!("no term near 2 s: {gm:?}"));
    for k in [
        "sigma_dps",
        "sigma_dps_stderr",
        "tau_c_s_stderr",
        "counted_in",
    ] {
        assert!(hump.get(k).is_some(), "{k} missing: {hump}");
    }
    assert!(s["recommended_window_measured_dps"].as_f64().unwrap() > 0.0);
    assert!(s["fit_rms_log_residual"].as_f64().unwrap() < 0.2);
}

#[test]
fn a_curve_from_another_tool_is_fitted_in_its_units() {
    let d = TempDir::new("noise-curve");
    // white noise of N = 0.5 deg/sqrt(h) and a floor of B = 10 deg/h, as deg/h
    let n = 0.5 / 60.0;
    let b = 10.0 / 3600.0;
    let mut plain = String::from("# tau  adev (deg/h)\n");
    let mut header = String::from("tau_s,adev_deg_h,ci_low,ci_high\n");
    for k in 0..14 {
        let tau = 0.1 * 2f64.powi(k);
        let adev = (n * n / tau + 0.4413 * b * b).sqrt() * 3600.0;
        plain.push_str(&format!("{tau} {adev}\n"));
        header.push_str(&format!("{tau},{adev},{},{}\n", adev * 0.97, adev * 1.03));
    }
    for (name, text) in [("plain.txt", plain), ("head.csv", header)] {
        let f = d.file(name, text.as_bytes());
        let json = d.0.join(format!("{name}.json"));
        let o = gyrocal(&[
            "noise",
            "--curve",
            p(&f),
            "--units",
            "deg/h",
            "--json",
            p(&json),
        ]);
        assert_eq!(o.code, 0, "{name}: {}", o.stderr);
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
        let s = &v["series"][0];
        let got_n = s["arw_deg_per_sqrt_h"].as_f64().unwrap();
        let got_b = s["bias_instability_deg_per_h"].as_f64().unwrap();
        assert!((got_n / 0.5 - 1.0).abs() < 0.02, "{name}: N {got_n}");
        assert!((got_b / 10.0 - 1.0).abs() < 0.05, "{name}: B {got_b}");
        // the floor constraint, and what the weights are where the curve has no intervals
        let floor = s["allan"]["fit_dps"]
            .as_array()
            .unwrap()
            .iter()
            .filter_map(|v| v.as_f64())
            .fold(f64::INFINITY, f64::min);
        assert!(
            0.664 * got_b / 3600.0 <= floor * (1.0 + 1e-9),
            "{name}: B {got_b}"
        );
        let says_weights = s["fit_notes"]
            .as_array()
            .unwrap()
            .iter()
            .any(|n| n.as_str().unwrap().contains("no intervals or EDF"));
        assert_eq!(
            says_weights,
            name == "plain.txt",
            "{name}: {}",
            s["fit_notes"]
        );
    }
    // a multi-axis table, one column each, and variances instead of deviations
    let mut multi = String::from("tau,gx,gy\n");
    let mut avar = String::new();
    for k in 0..14 {
        let tau = 0.1 * 2f64.powi(k);
        let dev = (n * n / tau + 0.4413 * b * b).sqrt();
        multi.push_str(&format!("{tau},{dev},{}\n", 2.0 * dev));
        avar.push_str(&format!("{tau} {}\n", dev * dev));
    }
    let f = d.file("multi.csv", multi.as_bytes());
    let json = d.0.join("multi.json");
    let o = gyrocal(&[
        "noise",
        "--curve",
        p(&f),
        "--column",
        "gx",
        "--column",
        "gy",
        "--json",
        p(&json),
    ]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let (nx, ny) = (
        v["series"][0]["arw_deg_per_sqrt_h"].as_f64().unwrap(),
        v["series"][1]["arw_deg_per_sqrt_h"].as_f64().unwrap(),
    );
    assert_eq!(v["series"][1]["column"], "gy");
    assert!(
        (nx / 0.5 - 1.0).abs() < 0.02 && (ny / 1.0 - 1.0).abs() < 0.02,
        "{nx} {ny}"
    );
    let f = d.file("avar.txt", avar.as_bytes());
    let o = gyrocal(&[
        "noise",
        "--curve",
        p(&f),
        "--curve-avar",
        "--json",
        p(&json),
    ]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let got = v["series"][0]["arw_deg_per_sqrt_h"].as_f64().unwrap();
    assert!((got / 0.5 - 1.0).abs() < 0.02, "{got}");
    let o = gyrocal(&[
        "noise",
        "--curve",
        p(&d.0.join("multi.csv")),
        "--column",
        "gz",
    ]);
    assert_eq!(o.code, 1);
    assert!(
        o.stderr.contains("multi.csv:1") && o.stderr.contains("no column 'gz'"),
        "{}",
        o.stderr
    );
    // bad curves: where and what
    let bad = d.file("bad.csv", b"tau_s,adev\n1,0.1\n0.5,0.2\n2,0.05\n");
    let o = gyrocal(&["noise", "--curve", p(&bad)]);
    assert_eq!(o.code, 1);
    assert!(
        o.stderr.contains("bad.csv:3:1") && o.stderr.contains("does not increase"),
        "{}",
        o.stderr
    );
    let nohead = d.file("nohead.csv", b"period,value\n1,0.1\n");
    let o = gyrocal(&["noise", "--curve", p(&nohead)]);
    assert_eq!(o.code, 1);
    assert!(
        o.stderr.contains("nohead.csv:1") && o.stderr.contains("tau"),
        "{}",
        o.stderr
    );
    let o = gyrocal(&["noise", "--curve", p(&bad), "--units", "furlongs"]);
    assert_eq!(o.code, 2, "{}", o.stderr);
}

#[test]
fn a_drifting_log_warns_in_noise_and_allan() {
    let d = TempDir::new("noise-warm");
    let warm = d.0.join("warm.csv");
    let settled = d.0.join("settled.csv");
    for (f, end) in [(&warm, "25"), (&settled, "20")] {
        let o = gyrocal(&[
            "simulate",
            "session",
            "--out",
            p(f),
            "--duration-s",
            "1200",
            "--rate-hz",
            "20",
            "--temp-c",
            "20",
            "--temp-end-c",
            end,
            "--seed",
            "5",
        ]);
        assert_eq!(o.code, 0, "{}", o.stderr);
    }
    for cmd in ["noise", "allan"] {
        let json = d.0.join(format!("{cmd}.json"));
        let o = gyrocal(&[cmd, p(&warm), "--column", "gx_dps", "--json", p(&json)]);
        assert_eq!(o.code, 0, "{}", o.stderr);
        assert!(
            o.stderr.contains("temp_c drifts by +4.5"),
            "{cmd}: {}",
            o.stderr
        );
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
        let drift = v["temperature"]["drift_c"].as_f64().unwrap();
        assert!((drift - 4.5).abs() < 0.1, "{cmd}: {drift}");
        assert!(v["temperature"]["warning"].is_string());
        let o = gyrocal(&[cmd, p(&settled), "--column", "gx_dps", "--json", p(&json)]);
        assert_eq!(o.code, 0, "{}", o.stderr);
        assert!(!o.stderr.contains("drifts"), "{cmd}: {}", o.stderr);
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
        assert!(v["temperature"]["warning"].is_null(), "{cmd}: {v}");
    }
}

#[test]
fn a_capture_with_lost_frames_is_characterized_gap_tolerant() {
    let d = TempDir::new("noise-gaps");
    let full = d.0.join("full.csv");
    let o = gyrocal(&[
        "simulate",
        "session",
        "--out",
        p(&full),
        "--duration-s",
        "3600",
        "--rate-hz",
        "50",
        "--seed",
        "9",
    ]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    // drop a 2 s block and a 0.4 s block of rows, as lost frames would
    let text = std::fs::read_to_string(&full).unwrap();
    let (head, data): (Vec<&str>, Vec<&str>) = text
        .lines()
        .partition(|l| l.starts_with('#') || l.starts_with("seq"));
    let kept: Vec<&str> = data
        .iter()
        .enumerate()
        .filter(|(i, _)| !(50_000..50_100).contains(i) && !(120_000..120_020).contains(i))
        .map(|(_, l)| *l)
        .collect();
    let gappy = d.file(
        "gappy.csv",
        (head.join("\n") + "\n" + &kept.join("\n") + "\n").as_bytes(),
    );
    let n_of = |f: &std::path::Path| -> (f64, serde_json::Value) {
        let json = d.0.join("n.json");
        let o = gyrocal(&["noise", p(f), "--column", "gx_dps", "--json", p(&json)]);
        assert_eq!(o.code, 0, "{}", o.stderr);
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
        (v["series"][0]["arw_deg_per_sqrt_h"].as_f64().unwrap(), v)
    };
    let (n_full, _) = n_of(&full);
    let o = gyrocal(&["noise", p(&gappy), "--column", "gx_dps"]);
    assert!(
        o.stderr.contains("120 of 180000 samples missing"),
        "{}",
        o.stderr
    );
    let (n_gap, v) = n_of(&gappy);
    assert_eq!(v["series"][0]["missing_samples"].as_u64(), Some(120));
    assert!((n_gap / n_full - 1.0).abs() < 0.02, "{n_gap} vs {n_full}");
    assert!(v["series"][0]["bias_instability_deg_per_h"]
        .as_f64()
        .is_some());
}
