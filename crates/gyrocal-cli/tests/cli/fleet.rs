//! `gyrocal fleet` through the real binary: planted outliers found (and nothing else),
//! requirements judged per unit, raw logs characterized, and bad units named while the
//! others are summarized.

use crate::common::*;
use std::path::{Path, PathBuf};

/// Six units: 1 h logs at 20 Hz and their noise.json, calibrations from simulated
/// campaigns; unit u4 has twice the others' white noise, unit u5's x bias slope has the
/// wrong sign.
fn fleet(d: &TempDir) -> Vec<PathBuf> {
    let neg = d.0.join("neg.toml");
    std::fs::write(
        &neg,
        "[thermal.x]\nsensitivity = [1.05, -0.0009231]\nbias_dps = [-0.1716, -0.01388]\n[thermal.y]\nsensitivity = [1.099, -0.0029]\nbias_dps = [-0.03862, 0.0005596]\n[thermal.z]\nsensitivity = [1.093, 0.002056]\nbias_dps = [0.2535, 0.003362]\n",
    )
    .unwrap();
    (1..=6)
        .map(|i| {
            let u = d.0.join(format!("u{i}"));
            std::fs::create_dir_all(&u).unwrap();
            let seed = i.to_string();
            let arw = if i == 4 { "0.456" } else { "0.228" };
            let log = u.join("log.csv");
            simulated_log(
                &log,
                "3600",
                "20",
                &["--seed", &seed, "--arw-deg-per-sqrt-h", arw],
            );
            let o = gyrocal(&["noise", p(&log), "--json", p(&u.join("noise.json"))]);
            assert_eq!(o.code, 0, "{}", o.stderr);
            let cseed = (i + 10).to_string();
            let more: &[&str] = if i == 5 { &["--config", p(&neg)] } else { &[] };
            let cal = fitted_campaign(&u.join("camp"), &cseed, more);
            std::fs::rename(cal, u.join("cal.json")).unwrap();
            u
        })
        .collect()
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

#[test]
fn planted_outliers_and_only_they_are_flagged_and_requirements_judged() {
    let d = TempDir::new("fleet");
    let units = fleet(&d);
    let out = d.0.join("out");
    let spec = d.0.join("req.toml");
    std::fs::write(&spec, "max_arw_deg_per_sqrt_h = 0.3\n").unwrap();
    let mut args = vec!["fleet"];
    args.extend(units.iter().map(|u| p(u)));
    args.extend(["--out", p(&out), "--spec", p(&spec)]);
    let o = gyrocal(&args);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let v = json(&out.join("fleet.json"));
    assert_eq!(v["format"], "gyrocal-fleet");
    assert_eq!(v["units"].as_array().unwrap().len(), 6);
    let mut flagged: Vec<(String, String, String)> = v["outliers"]
        .as_array()
        .unwrap()
        .iter()
        .map(|o| {
            (
                o["unit"].as_str().unwrap().to_string(),
                o["axis"].as_str().unwrap().to_string(),
                o["metric"].as_str().unwrap().to_string(),
            )
        })
        .collect();
    flagged.sort();
    let want: Vec<(String, String, String)> = [
        ("u4", "x", "arw_deg_per_sqrt_h"),
        ("u4", "y", "arw_deg_per_sqrt_h"),
        ("u4", "z", "arw_deg_per_sqrt_h"),
        ("u5", "x", "bias_at_ref_dps"),
        ("u5", "x", "bias_slope_dps_per_c"),
    ]
    .iter()
    .map(|(a, b, c)| (a.to_string(), b.to_string(), c.to_string()))
    .collect();
    assert_eq!(flagged, want, "{}", o.stdout);
    // the table: a row per unit and axis, the metrics in the header, the outlier column
    let csv = std::fs::read_to_string(out.join("fleet.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 1 + 18);
    assert!(
        lines[0].starts_with("unit,axis,column,arw_deg_per_sqrt_h,"),
        "{}",
        lines[0]
    );
    assert!(lines
        .iter()
        .any(|l| l.starts_with("u5,x,") && l.ends_with("bias_at_ref_dps bias_slope_dps_per_c")));
    // pass/fail: the noisy unit fails N, every other unit passes it
    for vd in v["verdicts"].as_array().unwrap() {
        if vd["requirement"].as_str().unwrap().starts_with("N ") {
            assert_eq!(vd["pass"], vd["unit"] != "u4", "{vd}");
        }
    }
    assert!(o.stdout.contains("u4: FAIL"), "{}", o.stdout);
    let html = std::fs::read_to_string(out.join("fleet.html")).unwrap();
    assert!(
        html.contains("<svg")
            && html.contains("u5")
            && html.contains("Allan deviation of every unit")
    );
    // the same units from raw logs give the same white noise as their noise.json
    let logs_out = d.0.join("logs");
    let mut args = vec!["fleet", "--out", p(&logs_out), "--logs"];
    let logs: Vec<PathBuf> = units.iter().map(|u| u.join("log.csv")).collect();
    args.extend(logs.iter().map(|l| p(l)));
    let o = gyrocal(&args);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let lv = json(&d.0.join("logs").join("fleet.json"));
    let arw = |v: &serde_json::Value, k: usize| {
        v["rows"][k]["values"]["arw_deg_per_sqrt_h"]
            .as_f64()
            .unwrap()
    };
    for k in 0..18 {
        assert_eq!(arw(&lv, k), arw(&v, k), "row {k}");
    }
}

#[test]
fn bad_units_are_named_and_the_others_summarized() {
    let d = TempDir::new("fleet-bad");
    let units = fleet(&d);
    // a folder without noise.json, a noise.json of another version
    let empty = d.0.join("u7");
    std::fs::create_dir_all(&empty).unwrap();
    let old = d.0.join("u8");
    std::fs::create_dir_all(&old).unwrap();
    let text = std::fs::read_to_string(units[0].join("noise.json")).unwrap();
    std::fs::write(
        old.join("noise.json"),
        text.replace("\"format_version\": 1", "\"format_version\": 99"),
    )
    .unwrap();
    let mut args = vec!["fleet"];
    args.extend(units.iter().map(|u| p(u)));
    args.extend([p(&empty), p(&old)]);
    let o = gyrocal(&args);
    assert_bad(
        &o,
        &[
            "unit 'u7'",
            "has no noise.json",
            "unit 'u8'",
            "format version",
            "2 of 8 units could not be read",
        ],
    );
    assert!(o.stdout.contains("# fleet of 6 units"), "{}", o.stdout);
    // two units with one name in a manifest; a log that cannot be read
    let m = d.0.join("fleet.toml");
    std::fs::write(
        &m,
        "[[unit]]\nname = \"a\"\nnoise = \"u1/noise.json\"\ncal = \"u1/cal.json\"\n[[unit]]\nname = \"a\"\nnoise = \"u2/noise.json\"\n[[unit]]\nname = \"b\"\nnoise = \"u3/noise.json\"\n",
    )
    .unwrap();
    let bad = d.0.join("broken.csv");
    std::fs::write(&bad, "time_s,gx_dps,gy_dps,gz_dps\n0,1,1,1\n0.1,abc,1,1\n").unwrap();
    let o = gyrocal(&["fleet", "--manifest", p(&m), "--logs", p(&bad)]);
    assert_bad(
        &o,
        &[
            "unit 'a'",
            "another unit already has this name",
            "unit 'broken'",
            "broken.csv:3",
        ],
    );
    assert!(o.stdout.contains("# fleet of 2 units"), "{}", o.stdout);
    // nothing readable, a manifest that is not one, no units at all
    assert_bad(
        &gyrocal(&["fleet", p(&empty)]),
        &["none of the 1 units could be read"],
    );
    std::fs::write(&m, "[[unit]]\nname = \"a\"\n").unwrap();
    assert_bad(
        &gyrocal(&["fleet", "--manifest", p(&m)]),
        &["not a fleet manifest", "noise"],
    );
    assert_bad(&gyrocal(&["fleet"]), &["no units"]);
}
