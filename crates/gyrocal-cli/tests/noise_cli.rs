//! `gyrocal noise` through the real binary: JSON contract, Kalibr file, bad input.

mod common;
use common::*;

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
    assert_eq!(v["stderr_method"], "parametric bootstrap, 12 replicates");
    let s = &v["series"][0];
    let (n, se) = (
        s["arw_deg_per_sqrt_h"].as_f64().unwrap(),
        s["arw_deg_per_sqrt_h_stderr"].as_f64().unwrap(),
    );
    assert!(se > 0.0 && se < 0.1 * n, "N {n} ± {se}");
    assert_bad(
        &gyrocal(&["noise", p(&log), "--bootstrap", "3"]),
        &["at least 10"],
    );
}
