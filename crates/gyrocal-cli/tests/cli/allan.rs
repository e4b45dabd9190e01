//! `gyrocal allan` through the real binary: good runs, and one test per kind of bad input
//! (exit 1 with a message naming file, line and column; usage errors exit 2).

use crate::common::*;

#[test]
fn clean_session_gives_three_axes_with_intervals() {
    let d = TempDir::new("clean");
    let f = d.file("s.csv", session(1000).as_bytes());
    let json = d.0.join("o.json");
    let csv = d.0.join("o.csv");
    let svg = d.0.join("o.svg");
    let out = gyrocal(&[
        "allan",
        p(&f),
        "--json",
        p(&json),
        "--csv",
        p(&csv),
        "--plot",
        p(&svg),
    ]);
    assert_eq!(out.code, 0, "{}", out.stderr);
    assert!(out.stdout.contains("oadev of gx_dps (deg/s)"));
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(v["stat"], "oadev");
    assert_eq!(v["rate_hz"], 10.0);
    assert_eq!(v["ci_level"], 0.683);
    let series = v["series"].as_array().unwrap();
    assert_eq!(series.len(), 3);
    for (s, col) in series.iter().zip(["gx_dps", "gy_dps", "gz_dps"]) {
        assert_eq!(s["column"], col);
        for key in ["tau_s", "dev", "n", "alpha", "edf", "ci_low", "ci_high"] {
            assert!(s[key].is_array(), "{key}");
        }
        assert_eq!(s["tau_s"][0], 0.1);
        assert_eq!(s["n"][0], 999);
        let (lo, d0, hi) = (
            s["ci_low"][0].as_f64().unwrap(),
            s["dev"][0].as_f64().unwrap(),
            s["ci_high"][0].as_f64().unwrap(),
        );
        assert!(lo < d0 && d0 < hi);
        // uniform white rate noise is white FM (alpha 0)
        assert_eq!(s["alpha"][0], 0);
    }
    let csv_text = std::fs::read_to_string(&csv).unwrap();
    assert!(csv_text.starts_with("column,tau_s,m,dev_dps,ci_low_dps,ci_high_dps,n,alpha,edf\n"));
    let svg_text = std::fs::read_to_string(&svg).unwrap();
    assert!(svg_text.contains("(deg/s)") && svg_text.contains("τ (s)"));
}

#[test]
fn bom_crlf_and_column_order_are_accepted() {
    let d = TempDir::new("bom");
    let body = session(300).replace('\n', "\r\n");
    let mut bytes = b"\xEF\xBB\xBF".to_vec();
    bytes.extend(body.as_bytes());
    let f = d.file("s.csv", &bytes);
    let a = gyrocal(&["allan", p(&f), "--column", "gz_dps", "--json", "-"]);
    assert_eq!(a.code, 0, "{}", a.stderr);
    // reorder columns: same numbers
    let reordered: String = session(300)
        .lines()
        .map(|l| {
            if l.starts_with('#') {
                return format!("{l}\n");
            }
            let f: Vec<&str> = l.split(',').collect();
            format!("{},{},{},{},{},{}\n", f[4], f[5], f[0], f[3], f[1], f[2])
        })
        .collect();
    let g = d.file("r.csv", reordered.as_bytes());
    let b = gyrocal(&["allan", p(&g), "--column", "gz_dps", "--json", "-"]);
    assert_eq!(b.code, 0, "{}", b.stderr);
    assert_eq!(a.stdout.replace(p(&f), "X"), b.stdout.replace(p(&g), "X"));
}

#[test]
fn partial_last_line_is_skipped_with_a_warning() {
    let d = TempDir::new("partial");
    let mut s = session(200);
    s.push_str("200,20.0,0.01");
    let f = d.file("s.csv", s.as_bytes());
    let out = gyrocal(&["allan", p(&f)]);
    assert_eq!(out.code, 0, "{}", out.stderr);
    assert!(out.stderr.contains("partial last line"), "{}", out.stderr);
    assert!(out.stderr.contains(":203"), "{}", out.stderr);
}

#[test]
fn empty_file() {
    let d = TempDir::new("empty");
    let f = d.file("s.csv", b"");
    assert_bad(&gyrocal(&["allan", p(&f)]), &["s.csv", "is empty"]);
}

#[test]
fn header_only() {
    let d = TempDir::new("header");
    let f = d.file("s.csv", b"time_s,gx_dps,gy_dps,gz_dps,temp_c\n");
    assert_bad(&gyrocal(&["allan", p(&f)]), &["s.csv:1", "no data rows"]);
}

#[test]
fn missing_column() {
    let d = TempDir::new("missingcol");
    let f = d.file(
        "s.csv",
        b"time_s,gx_dps,gy_dps,temp_c\n0,1,2,3\n0.1,1,2,3\n",
    );
    assert_bad(
        &gyrocal(&["allan", p(&f)]),
        &[
            "s.csv:1",
            "gz_dps",
            "it has: time_s, gx_dps, gy_dps, temp_c",
        ],
    );
}

#[test]
fn non_numeric_value() {
    let d = TempDir::new("nonnum");
    // line 6 = comment, header, rows 0..3
    let s = set_field(&session(50), 6, 2, "abc");
    let f = d.file("s.csv", s.as_bytes());
    assert_bad(
        &gyrocal(&["allan", p(&f)]),
        &["s.csv:6:3", "column 'gx_dps'", "not a number"],
    );
}

#[test]
fn nan_value_is_an_error_by_default_and_a_gap_with_allow_gaps() {
    let d = TempDir::new("nan");
    let f = d.file("s.csv", set_field(&session(400), 11, 2, "NaN").as_bytes());
    assert_bad(
        &gyrocal(&["allan", p(&f)]),
        &["s.csv:11:3", "NaN", "--allow-gaps"],
    );
    let ok = gyrocal(&["allan", p(&f), "--allow-gaps", "--json", "-"]);
    assert_eq!(ok.code, 0, "{}", ok.stderr);
    assert!(
        ok.stderr.contains("1 of 400 samples missing"),
        "{}",
        ok.stderr
    );
    let v: serde_json::Value = serde_json::from_str(&ok.stdout).unwrap();
    assert_eq!(v["series"][0]["missing_samples"], 1);
    // tau0: 400 rate samples give 399 adjacent pairs, 2 of them touch the NaN
    assert_eq!(v["series"][0]["n"][0], 397);
}

#[test]
fn infinite_value() {
    let d = TempDir::new("inf");
    let s = set_field(&session(50), 6, 2, "inf");
    let f = d.file("s.csv", s.as_bytes());
    assert_bad(&gyrocal(&["allan", p(&f)]), &["s.csv:6:3", "infinite"]);
}

#[test]
fn time_going_backwards() {
    let d = TempDir::new("back");
    let s = session(50).replacen("\n4,0.4,", "\n4,0.25,", 1);
    let f = d.file("s.csv", s.as_bytes());
    assert_bad(
        &gyrocal(&["allan", p(&f)]),
        &["s.csv:7:2", "column 'time_s'", "goes backwards"],
    );
}

#[test]
fn time_repeating() {
    let d = TempDir::new("repeat");
    let s = session(50).replacen("\n4,0.4,", "\n4,0.3,", 1);
    let f = d.file("s.csv", s.as_bytes());
    assert_bad(&gyrocal(&["allan", p(&f)]), &["s.csv:7:2", "repeats"]);
}

#[test]
fn ragged_row() {
    let d = TempDir::new("ragged");
    let s = session(50).replacen("\n4,0.4,", "\n4,0.4,1,", 1);
    let f = d.file("s.csv", s.as_bytes());
    assert_bad(
        &gyrocal(&["allan", p(&f)]),
        &["s.csv:7", "7 fields", "has 6"],
    );
}

#[test]
fn time_gap() {
    let d = TempDir::new("gap");
    let s: String = session(300)
        .lines()
        .filter(|l| !(l.starts_with("100,") || l.starts_with("101,")))
        .map(|l| format!("{l}\n"))
        .collect();
    let f = d.file("s.csv", s.as_bytes());
    assert_bad(
        &gyrocal(&["allan", p(&f)]),
        &["s.csv:103:2", "gap of", "2 samples missing", "--allow-gaps"],
    );
    let ok = gyrocal(&["allan", p(&f), "--allow-gaps", "--stat", "adev"]);
    assert_eq!(ok.code, 0, "{}", ok.stderr);
    assert!(
        ok.stderr.contains("2 samples missing in time gaps"),
        "{}",
        ok.stderr
    );
}

#[test]
fn too_short_for_the_asked_tau() {
    let d = TempDir::new("short");
    let f = d.file("s.csv", session(100).as_bytes());
    assert_bad(
        &gyrocal(&["allan", p(&f), "--taus", "1,6"]),
        &["s.csv", "too short for tau 6 s", "100 samples", "m = 60"],
    );
    assert_bad(
        &gyrocal(&["allan", p(&f), "--taus", "0.01"]),
        &["shorter than the sample interval"],
    );
    let g = d.file("t.csv", session(1).as_bytes());
    assert_bad(
        &gyrocal(&["allan", p(&g), "--rate", "10"]),
        &["t.csv", "1 sample"],
    );
}

#[test]
fn plain_text_and_phase_data() {
    let out = gyrocal(&[
        "allan",
        concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../refdata/phasedat/PHASE.DAT"
        ),
        "--phase",
        "--rate",
        "1",
        "--json",
        "-",
    ]);
    assert_eq!(out.code, 0, "{}", out.stderr);
    let v: serde_json::Value = serde_json::from_str(&out.stdout).unwrap();
    // Stable32: OADEV at tau 1 s = 2.9223e-01 with 999 terms
    let d0 = v["series"][0]["dev"][0].as_f64().unwrap();
    assert!((d0 - 2.9223e-1).abs() < 2e-5);
    assert_eq!(v["series"][0]["n"][0], 999);
    assert_eq!(v["data_type"], "phase");
}

#[test]
fn npy_int16_float32_and_2d() {
    let d = TempDir::new("npy");
    let vals: Vec<i16> = (0..500).map(|i| ((i * 7919) % 201 - 100) as i16).collect();
    let bytes: Vec<u8> = vals.iter().flat_map(|v| v.to_le_bytes()).collect();
    let f = d.file("a.npy", &npy("<i2", "(500,)", &bytes));
    let a = gyrocal(&["allan", p(&f), "--rate", "100", "--json", "-"]);
    assert_eq!(a.code, 0, "{}", a.stderr);
    let f32s: Vec<u8> = vals
        .iter()
        .flat_map(|v| (*v as f32).to_le_bytes())
        .collect();
    let g = d.file("b.npy", &npy("<f4", "(500,)", &f32s));
    let b = gyrocal(&["allan", p(&g), "--rate", "100", "--json", "-"]);
    assert_eq!(a.stdout.replace(p(&f), "X"), b.stdout.replace(p(&g), "X"));
    // 2-D: column 1 holds the same values
    let two: Vec<u8> = vals
        .iter()
        .flat_map(|v| [0f64.to_le_bytes(), (*v as f64).to_le_bytes()].concat())
        .collect();
    let h = d.file("c.npy", &npy("<f8", "(500, 2)", &two));
    let c = gyrocal(&[
        "allan",
        p(&h),
        "--rate",
        "100",
        "--column",
        "1",
        "--json",
        "-",
    ]);
    assert_eq!(c.code, 0, "{}", c.stderr);
    let (va, vc): (serde_json::Value, serde_json::Value) = (
        serde_json::from_str(&a.stdout).unwrap(),
        serde_json::from_str(&c.stdout).unwrap(),
    );
    assert_eq!(va["series"][0]["dev"], vc["series"][0]["dev"]);
    assert_bad(
        &gyrocal(&["allan", p(&h), "--rate", "100"]),
        &["2-D array", "--column"],
    );
}

/// A 1-D little-endian float64 `.npy` is read in place (the phase formed from the mapped
/// file); it must give what the copying reader gives for the same values, and still report
/// a NaN where it is.
#[test]
fn mapped_float64_npy_equals_the_copying_reader() {
    let d = TempDir::new("npymap");
    let vals: Vec<f64> = (0..3000)
        .map(|i| ((i * 7919) % 201) as f64 * 0.01 + 3.0)
        .collect();
    let le: Vec<u8> = vals.iter().flat_map(|v| v.to_le_bytes()).collect();
    let be: Vec<u8> = vals.iter().flat_map(|v| v.to_be_bytes()).collect();
    let f = d.file("le.npy", &npy("<f8", "(3000,)", &le));
    let g = d.file("be.npy", &npy(">f8", "(3000,)", &be)); // not native: copied
    let args = |q: &str| ["allan", q, "--rate", "10", "--json", "-"].map(str::to_string);
    let run = |q: &str| {
        let a = args(q);
        gyrocal(&a.iter().map(String::as_str).collect::<Vec<_>>())
    };
    let (a, b) = (run(p(&f)), run(p(&g)));
    assert_eq!(a.code, 0, "{}", a.stderr);
    assert_eq!(a.stdout.replace(p(&f), "X"), b.stdout.replace(p(&g), "X"));
    let mut bad = vals.clone();
    bad[1234] = f64::NAN;
    let nan: Vec<u8> = bad.iter().flat_map(|v| v.to_le_bytes()).collect();
    let h = d.file("nan.npy", &npy("<f8", "(3000,)", &nan));
    assert_bad(&run(p(&h)), &["nan.npy", "NaN at index 1234"]);
    bad[1234] = f64::INFINITY;
    let inf: Vec<u8> = bad.iter().flat_map(|v| v.to_le_bytes()).collect();
    let k = d.file("inf.npy", &npy("<f8", "(3000,)", &inf));
    assert_bad(&run(p(&k)), &["inf.npy", "infinite value at index 1234"]);
}

#[test]
fn npy_truncated_or_wrong_dtype() {
    let d = TempDir::new("npybad");
    let f = d.file("t.npy", &npy("<f8", "(100,)", &[0u8; 80]));
    assert_bad(
        &gyrocal(&["allan", p(&f), "--rate", "1"]),
        &["t.npy", "truncated"],
    );
    let g = d.file("c.npy", &npy("<c16", "(10,)", &[0u8; 160]));
    assert_bad(
        &gyrocal(&["allan", p(&g), "--rate", "1"]),
        &["c.npy", "unsupported .npy dtype 'c16'"],
    );
    let h = d.file("x.npy", b"not numpy at all");
    assert_bad(
        &gyrocal(&["allan", p(&h), "--rate", "1"]),
        &["x.npy", "magic"],
    );
    let k = d.file("r.npy", &npy("<f8", "(10,)", &[0u8; 80]));
    assert_bad(&gyrocal(&["allan", p(&k)]), &["r.npy", "--rate"]);
}

#[test]
fn directory_and_missing_path() {
    let d = TempDir::new("dir");
    assert_bad(&gyrocal(&["allan", p(&d.0)]), &["is a directory"]);
    let missing = d.0.join("nope.csv");
    assert_bad(
        &gyrocal(&["allan", p(&missing)]),
        &["nope.csv", "cannot read"],
    );
}

#[test]
fn non_positive_rate_and_malformed_taus() {
    let d = TempDir::new("rate");
    let f = d.file("s.csv", session(100).as_bytes());
    // bad values are usage errors (exit 2), named by the parser
    for (v, msg) in [
        ("0", "must be a positive number of Hz"),
        ("-5", "must be a positive number of Hz"),
        ("ten", "'ten' is not a number of Hz"),
    ] {
        let o = gyrocal(&["allan", p(&f), "--rate", v]);
        assert_eq!(o.code, 2, "--rate {v}: {}", o.stderr);
        assert!(
            o.stderr.contains("--rate") && o.stderr.contains(msg),
            "{}",
            o.stderr
        );
    }
    for v in ["2", "0", "-0.5", "x"] {
        let o = gyrocal(&["allan", p(&f), "--ci", v]);
        assert_eq!(o.code, 2, "--ci {v}: {}", o.stderr);
        assert!(
            o.stderr.contains("confidence level between 0 and 1"),
            "{}",
            o.stderr
        );
    }
    let o = gyrocal(&["noise", p(&f), "--rate", "-5"]);
    assert_eq!(o.code, 2, "{}", o.stderr);
    assert_usage(
        &gyrocal(&["allan", p(&f), "--taus", "1,x"]),
        &["--taus", "'x' is not a number", "octave, decade, all"],
    );
    assert_usage(
        &gyrocal(&["allan", p(&f), "--taus", "1,-2"]),
        &["--taus", "positive"],
    );
    assert_usage(
        &gyrocal(&["allan", p(&f), "--rate-unit", "rpm"]),
        &["--rate-unit", "dps, deg/s, rad/s, mrad/s, counts"],
    );
}

#[test]
fn usage_errors_exit_2() {
    assert_eq!(gyrocal(&["allan"]).code, 2);
    assert_eq!(gyrocal(&["allan", "x.csv", "--stat", "foo"]).code, 2);
    assert_eq!(gyrocal(&["frobnicate"]).code, 2);
    let h = gyrocal(&["allan", "--help"]);
    assert_eq!(h.code, 0);
    assert!(h.stdout.contains("Examples:"));
}

#[test]
fn every_statistic_runs_on_a_session() {
    let d = TempDir::new("allstats");
    let f = d.file("s.csv", session(600).as_bytes());
    for stat in [
        "adev", "oadev", "mdev", "tdev", "hdev", "ohdev", "totdev", "mtotdev", "ttotdev",
        "htotdev", "theo1", "mtie", "tierms",
    ] {
        let out = gyrocal(&[
            "allan",
            p(&f),
            "--stat",
            stat,
            "--column",
            "gx_dps",
            "--json",
            "-",
        ]);
        assert_eq!(out.code, 0, "{stat}: {}", out.stderr);
        let v: serde_json::Value = serde_json::from_str(&out.stdout).unwrap();
        assert!(
            !v["series"][0]["dev"].as_array().unwrap().is_empty(),
            "{stat}"
        );
        let unit = v["series"][0]["unit"].as_str().unwrap();
        let time_domain = matches!(stat, "tdev" | "ttotdev" | "mtie" | "tierms");
        assert_eq!(unit, if time_domain { "deg" } else { "deg/s" }, "{stat}");
    }
}

#[test]
fn streamed_int16_npy_equals_the_in_memory_result() {
    let d = TempDir::new("stream");
    let mut rng = Rng::new(7);
    let data: Vec<u8> = (0..200_000)
        .flat_map(|_| (((rng.next_u64() >> 40) as i64 % 2000) as i16 - 1000).to_le_bytes())
        .collect();
    let f = d.file("c.npy", &npy("<i2", "(200000,)", &data));
    let (j1, j2) = (d.0.join("a.json"), d.0.join("b.json"));
    let a = gyrocal(&["allan", p(&f), "--rate", "1000", "--json", p(&j1)]);
    assert_eq!(a.code, 0, "{}", a.stderr);
    let b = gyrocal(&[
        "allan",
        p(&f),
        "--rate",
        "1000",
        "--json",
        p(&j2),
        "--stream",
    ]);
    assert_eq!(b.code, 0, "{}", b.stderr);
    assert!(b.stderr.contains("streamed from disk"), "{}", b.stderr);
    let va: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&j1).unwrap()).unwrap();
    let vb: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&j2).unwrap()).unwrap();
    let (sa, sb) = (&va["series"][0], &vb["series"][0]);
    assert_eq!(sa["m"], sb["m"]);
    assert_eq!(sa["n"], sb["n"]);
    assert_eq!(sa["alpha"], sb["alpha"]);
    for (x, y) in sa["dev"]
        .as_array()
        .unwrap()
        .iter()
        .zip(sb["dev"].as_array().unwrap())
    {
        let (x, y) = (x.as_f64().unwrap(), y.as_f64().unwrap());
        assert!((x / y - 1.0).abs() < 1e-11, "{x} vs {y}");
    }
    // what cannot be streamed says so
    assert_bad(
        &gyrocal(&[
            "allan",
            p(&f),
            "--rate",
            "1000",
            "--stat",
            "mdev",
            "--stream",
        ]),
        &["oadev only"],
    );
    let fl = d.file("f.npy", &npy("<f8", "(2,)", &[0u8; 16]));
    assert_bad(
        &gyrocal(&["allan", p(&fl), "--rate", "1", "--stream"]),
        &["cannot stream", "int16"],
    );
}

#[test]
fn allan_with_gaps_and_noise_give_the_same_curve_on_a_gapped_log() {
    let d = TempDir::new("gap-rule");
    let log = d.0.join("g.csv");
    simulated_log(&log, "600", "50", &["--seed", "8"]);
    // a capture that lost frames: 3 stretches of rows gone
    let text = std::fs::read_to_string(&log).unwrap();
    let kept: Vec<&str> = text
        .lines()
        .enumerate()
        .filter(|(i, _)| {
            !((5000..5040).contains(i) || (12000..12300).contains(i) || (20000..20007).contains(i))
        })
        .map(|(_, l)| l)
        .collect();
    std::fs::write(&log, kept.join("\n") + "\n").unwrap();
    let a = gyrocal(&[
        "allan",
        p(&log),
        "--allow-gaps",
        "--column",
        "gx_dps",
        "--json",
        "-",
    ]);
    assert_eq!(a.code, 0, "{}", a.stderr);
    let n = gyrocal(&["noise", p(&log), "--column", "gx_dps", "--json", "-"]);
    assert_eq!(n.code, 0, "{}", n.stderr);
    let av: serde_json::Value = serde_json::from_str(&a.stdout).unwrap();
    let nv: serde_json::Value = serde_json::from_str(&n.stdout).unwrap();
    let (sa, sn) = (&av["series"][0], &nv["series"][0]["allan"]);
    assert_eq!(nv["series"][0]["missing_samples"], 347);
    let f = |v: &serde_json::Value| -> Vec<Option<f64>> {
        v.as_array().unwrap().iter().map(|x| x.as_f64()).collect()
    };
    assert_eq!(f(&sa["tau_s"]), f(&sn["tau_s"]));
    assert_eq!(f(&sa["dev"]), f(&sn["oadev_dps"]));
    assert_eq!(f(&sa["ci_low"]), f(&sn["ci_low_dps"]));
    assert_eq!(f(&sa["ci_high"]), f(&sn["ci_high_dps"]));
    assert!(
        f(&sa["ci_high"]).iter().all(Option::is_some),
        "intervals at every tau"
    );
}
