//! The calibration commands on real recordings from `../shared/realdata` (read its README),
//! as a user runs them: the CATS tag's temperature ramp (bias-only, report with the ramp and
//! the thermal-lag check) and the imucal session (raw counts, no time or temperature
//! column, known-angle turns; fit, apply, export).

#[path = "../../../../tests-support/realdata.rs"]
mod support;

use crate::common::*;
use support::{imucal_parts, npz_f64, realdata};

#[test]
fn cats_ramp_bias_only_fit_and_report() {
    let Some(npz) = realdata("cats_tag_period1_1hz.npz") else {
        return;
    };
    let zip = std::fs::read(npz).unwrap();
    let cols: Vec<Vec<f64>> = ["t_s", "gx_mrad_s", "gy_mrad_s", "gz_mrad_s", "temp_c"]
        .iter()
        .map(|n| npz_f64(&zip, &format!("{n}.npy")))
        .collect();
    let d = TempDir::new("cats");
    let mut csv = String::from("time_s,gx_mrad_s,gy_mrad_s,gz_mrad_s,temp_c\n");
    for i in 0..cols[0].len() {
        let row: Vec<String> = cols.iter().map(|c| c[i].to_string()).collect();
        csv.push_str(&row.join(","));
        csv.push('\n');
    }
    d.file("cats.csv", csv.as_bytes());
    let manifest = d.file(
        "cats.toml",
        b"sensor = \"CATS tag\"\nrate_unit = \"mrad/s\"\ncolumns = [\"gx_mrad_s\", \"gy_mrad_s\", \"gz_mrad_s\"]\n[[session]]\nfile = \"cats.csv\"\ntrue_rate_dps = [0.0, 0.0, 0.0]\n",
    );
    let cal = d.0.join("cal.json");
    let o = gyrocal(&["fit", p(&manifest), "--out", p(&cal)]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert!(o.stderr.contains("bias-only calibration"), "{}", o.stderr);
    assert!(o.stdout.contains("thermal lag (ramp bins)"), "{}", o.stdout);
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&cal).unwrap()).unwrap();
    assert_eq!(json["method"], "bias-only");
    assert!(json["sensitivity_source"].is_string());
    assert_eq!(json["thermal_lag"]["y"]["compared"], "warming - cooling");
    let out = d.0.join("report");
    let o = gyrocal(&[
        "report",
        p(&manifest),
        "--cal",
        p(&cal),
        "--out",
        p(&out),
        "--no-png",
    ]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    for needle in [
        "Bias-only calibration",
        "ramp bins, warming",
        "ramp bins, cooling",
        "Thermal lag.",
        "warming - cooling",
    ] {
        assert!(html.contains(needle), "report lacks '{needle}'");
    }
    assert!(out.join("figures/bias_vs_temperature_y.svg").is_file());
    assert!(out.join("tables/thermal_lag.csv").is_file());
}

#[test]
fn imucal_counts_turns_fit_apply_and_export() {
    let Some(dir) = realdata("imucal_ferraris") else {
        return;
    };
    let csv = dir.join("annotated_session.csv");
    let parts = imucal_parts(&csv);
    let mut segs = String::new();
    for (part, [a, b]) in &parts {
        let truth = match part.as_str() {
            "x_rot" => "true_angle_deg = [360.0, 0.0, 0.0], angle_uncertainty_deg = 1.0",
            "y_rot" => "true_angle_deg = [0.0, 360.0, 0.0], angle_uncertainty_deg = 1.0",
            "z_rot" => "true_angle_deg = [0.0, 0.0, 360.0], angle_uncertainty_deg = 1.0",
            _ => "true_rate_dps = [0.0, 0.0, 0.0]",
        };
        segs.push_str(&format!("  {{ rows = [{a}, {b}], {truth} }},\n"));
    }
    let d = TempDir::new("imucal");
    let manifest = d.file(
        "m.toml",
        format!(
            "[[session]]\nfile = \"{}\"\nrate_unit = \"counts\"\ncounts_per_dps = 16.4\ncolumns = [\"gyr_x\", \"gyr_y\", \"gyr_z\"]\nrate_hz = 204.8\nsegments = [\n{segs}]\n",
            csv.display()
        )
        .as_bytes(),
    );
    let cal = d.0.join("cal.json");
    let o = gyrocal(&["fit", p(&manifest), "--out", p(&cal)]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert!(
        o.stdout.contains("turn x/y/z: true +360.00/"),
        "{}",
        o.stdout
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&cal).unwrap()).unwrap();
    assert!(json["temp_range_c"].is_null());
    let k_x = 16.4 / json["axes"]["x"]["sensitivity"][0].as_f64().unwrap();
    assert!((k_x / 16.678 - 1.0).abs() < 0.005, "{k_x}");
    // the hand turn's angle uncertainty sets the sensitivity's: 1 deg in 360
    let se = json["axes"]["x"]["sensitivity_stderr"][0].as_f64().unwrap();
    assert!((0.002..0.004).contains(&se), "{se}");
    // apply on the raw file: no time, no temperature; x_rot integrates to 360 deg
    let out = d.0.join("calibrated.csv");
    let apply = |more: &[&str]| {
        let mut args = vec!["apply", "--cal", p(&cal), p(&csv), "--out", p(&out)];
        args.extend_from_slice(more);
        gyrocal(&args)
    };
    let o = apply(&[
        "--columns",
        "gyr_x,gyr_y,gyr_z",
        "--rate-unit",
        "counts",
        "--counts-per-dps",
        "16.4",
        "--rate",
        "204.8",
    ]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let cal_text = std::fs::read_to_string(&out).unwrap();
    let [a, b] = parts.iter().find(|p| p.0 == "x_rot").unwrap().1;
    let rows: Vec<&str> = cal_text
        .lines()
        .filter(|l| !l.starts_with('#'))
        .skip(1)
        .collect();
    let angle: f64 = rows[a..b]
        .iter()
        .map(|l| l.split(',').nth(5).unwrap().parse::<f64>().unwrap())
        .sum::<f64>()
        / 204.8;
    assert!((angle - 360.0).abs() < 0.5, "{angle}");
    let o = gyrocal(&["export", "--cal", p(&cal), "--format", "c", "--out", "-"]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert!(o.stdout.contains("temp_c is not used"), "{}", o.stdout);
    assert_bad(
        &apply(&["--columns", "gyr_x,gyr_y", "--rate", "204.8"]),
        &["--gyro-columns", "three names"],
    );
    assert_bad(
        &apply(&["--columns", "gyr_x,gyr_y,gyr_z", "--rate-unit", "counts"]),
        &["--rate-unit", "counts_per_dps"],
    );
}
