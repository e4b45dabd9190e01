//! `gyrocal fit`, `apply` and `export` through the real binary.

use crate::common::*;
use std::path::Path;

fn campaign(d: &TempDir) -> std::path::PathBuf {
    let dir = d.0.join("camp");
    let o = gyrocal(&["simulate", "campaign", "--out", p(&dir), "--seed", "11"]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    dir
}

#[test]
fn fit_apply_export_and_the_c_header_agree_with_apply() {
    let d = TempDir::new("calflow");
    let dir = campaign(&d);
    let cal = d.0.join("cal.json");
    let o = gyrocal(&["fit", p(&dir.join("campaign.toml")), "--out", p(&cal)]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert!(
        o.stdout.contains("Sensitivity equation") && o.stdout.contains("Bias equation"),
        "{}",
        o.stdout
    );
    assert!(o.stdout.contains("X_sens = "), "{}", o.stdout);
    let lab = d.0.join("cal_lab.json");
    let o = gyrocal(&[
        "fit",
        p(&dir.join("campaign.toml")),
        "--out",
        p(&lab),
        "--method",
        "lab",
    ]);
    assert_eq!(o.code, 0, "{}", o.stderr);

    // apply keeps other columns and comments, replaces the rates
    let input = dir.join("rot_x_13.6dps_40c.csv");
    let out = d.0.join("cal.csv");
    let o = gyrocal(&["apply", "--cal", p(&cal), p(&input), "--out", p(&out)]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let src = std::fs::read_to_string(&input).unwrap();
    let dst = std::fs::read_to_string(&out).unwrap();
    assert_eq!(
        src.lines().filter(|l| l.starts_with('#')).count() + 1,
        dst.lines().filter(|l| l.starts_with('#')).count()
    );
    let rows = |s: &str| -> Vec<Vec<String>> {
        s.lines()
            .filter(|l| !l.starts_with('#'))
            .skip(1)
            .map(|l| l.split(',').map(String::from).collect())
            .collect()
    };
    let (a, b) = (rows(&src), rows(&dst));
    assert_eq!(a.len(), b.len());
    let gx: f64 = b.iter().map(|r| r[2].parse::<f64>().unwrap()).sum::<f64>() / b.len() as f64;
    assert!((gx - 13.6).abs() < 0.02, "calibrated mean {gx}");
    for (ra, rb) in a.iter().zip(&b) {
        assert_eq!(ra[0], rb[0]);
        assert_eq!(ra[1], rb[1]);
        assert_eq!(ra[5], rb[5]);
    }

    // the C header, compiled, gives the numbers apply wrote
    let h = d.0.join("gyro_cal.h");
    let o = gyrocal(&["export", "--cal", p(&cal), "--format", "c", "--out", p(&h)]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let main = d.file("main.c", b"#include <stdio.h>\n#include \"gyro_cal.h\"\nint main(void){float m[3],t,c[3];while(scanf(\"%f %f %f %f\",&m[0],&m[1],&m[2],&t)==4){gyro_cal_apply(m,t,c);printf(\"%.9g %.9g %.9g\\n\",c[0],c[1],c[2]);}return 0;}\n");
    let exe = d.0.join("calc");
    compile_c(&[&main], &[], &exe);
    let stdin: String = a
        .iter()
        .map(|r| format!("{} {} {} {}\n", r[2], r[3], r[4], r[5]))
        .collect();
    let c_out = run_with_stdin(&exe, &stdin);
    for (line, rb) in c_out.lines().zip(&b) {
        for (k, v) in line.split(' ').enumerate() {
            let c: f64 = v.parse().unwrap();
            let host: f64 = rb[2 + k].parse().unwrap();
            assert!(
                (c - host).abs() <= 2e-6 * (1.0 + host.abs()),
                "C {c} vs apply {host}"
            );
        }
    }
    for fmt in ["rust", "json"] {
        let o = gyrocal(&["export", "--cal", p(&cal), "--format", fmt, "--out", "-"]);
        assert_eq!(o.code, 0, "{}", o.stderr);
        assert!(o.stdout.contains(if fmt == "rust" {
            "pub const CALIBRATION"
        } else {
            "gyrocal-calibration/1"
        }));
    }
}

/// `gyrocal simulate session` at `temp_c` into `path`.
fn session_at(path: &Path, samples: &str, temp_c: &str) {
    let o = gyrocal(&[
        "simulate",
        "session",
        "--out",
        p(path),
        "--samples",
        samples,
        "--temp-c",
        temp_c,
    ]);
    assert_eq!(o.code, 0, "{}", o.stderr);
}

/// `gyrocal apply --cal cal csv --out csv.out`: its stderr.
fn apply_stderr(cal: &Path, csv: &Path) -> String {
    let o = gyrocal(&[
        "apply",
        "--cal",
        p(cal),
        p(csv),
        "--out",
        p(&csv.with_extension("out")),
    ]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    o.stderr
}

/// The `name` column of a CSV with comment lines, as numbers.
fn csv_column(path: &Path, name: &str) -> Vec<f64> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let k = head
        .iter()
        .position(|h| *h == name)
        .unwrap_or_else(|| panic!("{name} in {head:?}"));
    lines
        .map(|l| l.split(',').nth(k).unwrap().parse().unwrap())
        .collect()
}

#[test]
fn apply_stderr_writes_each_calibrated_rates_uncertainty() {
    let d = TempDir::new("stderr");
    let dir = campaign(&d);
    let cal = d.0.join("cal.json");
    assert_eq!(
        gyrocal(&["fit", p(&dir.join("campaign.toml")), "--out", p(&cal)]).code,
        0
    );
    let sigma = |temp: &str| {
        let csv = d.0.join(format!("s{temp}.csv"));
        session_at(&csv, "50", temp);
        let out = d.0.join(format!("s{temp}_cal.csv"));
        let o = gyrocal(&[
            "apply",
            "--cal",
            p(&cal),
            p(&csv),
            "--out",
            p(&out),
            "--stderr",
        ]);
        assert_eq!(o.code, 0, "{}", o.stderr);
        let text = std::fs::read_to_string(&out).unwrap();
        assert!(
            text.contains("gx_dps,gy_dps,gz_dps,temp_c,gx_dps_stderr,gy_dps_stderr,gz_dps_stderr"),
            "{text}"
        );
        assert_eq!(csv_column(&out, "gx_dps").len(), 50);
        csv_column(&out, "gy_dps_stderr")
    };
    let (mid, beyond) = (sigma("20"), sigma("48"));
    // a static sensor: the bias's uncertainty, mdeg/s, larger outside the calibrated range
    assert!(mid.iter().all(|&v| v > 1e-4 && v < 0.05), "{mid:?}");
    assert!(beyond[0] > 1.05 * mid[0], "{} vs {}", beyond[0], mid[0]);
    // the lab procedure's method has no covariance: said, not guessed
    let lab = d.0.join("lab.json");
    assert_eq!(
        gyrocal(&[
            "fit",
            p(&dir.join("campaign.toml")),
            "--out",
            p(&lab),
            "--method",
            "lab"
        ])
        .code,
        0
    );
    let o = gyrocal(&[
        "apply",
        "--cal",
        p(&lab),
        p(&d.0.join("s20.csv")),
        "--out",
        p(&d.0.join("x.csv")),
        "--stderr",
    ]);
    assert_bad(&o, &["--stderr needs the coefficients' covariance"]);
}

#[test]
fn temperatures_outside_the_range_are_extrapolated_or_held_and_counted() {
    let d = TempDir::new("clamp");
    let dir = campaign(&d);
    let toml = dir.join("campaign.toml");
    let cal = d.0.join("cal.json");
    assert_eq!(gyrocal(&["fit", p(&toml), "--out", p(&cal)]).code, 0);
    // 20 degC above the range: beyond the default margin, held
    let hot = d.0.join("hot.csv");
    session_at(&hot, "300", "60");
    let e = apply_stderr(&cal, &hot);
    assert!(
        e.contains("300 of 300 samples") && e.contains("(clamped)"),
        "{e}"
    );
    // a few degrees above: within the margin, extrapolated
    let warm = d.0.join("warm.csv");
    session_at(&warm, "200", "45");
    let e = apply_stderr(&cal, &warm);
    assert!(
        e.contains("200 of 200 samples") && e.contains("extrapolated along the tangent"),
        "{e}"
    );
    // --extrapolation clamp: held at the range's end, as the file says
    let clamp = d.0.join("clamp.json");
    let f = gyrocal(&[
        "fit",
        p(&toml),
        "--out",
        p(&clamp),
        "--extrapolation",
        "clamp",
    ]);
    assert_eq!(f.code, 0, "{}", f.stderr);
    assert!(f.stdout.contains("held (clamped)"), "{}", f.stdout);
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&clamp).unwrap()).unwrap();
    assert_eq!(v["extrapolation"], "clamp");
    assert!(v.get("extrapolation_margin_c").is_none());
    let e = apply_stderr(&clamp, &warm);
    assert!(
        e.contains("200 of 200 samples") && e.contains("were clamped to it"),
        "{e}"
    );
    let fit = |extra: &[&str]| {
        let mut args = vec!["fit", p(&toml), "--out", p(&clamp)];
        args.extend_from_slice(extra);
        gyrocal(&args)
    };
    assert_usage(&fit(&["--extrapolation", "cubic"]), &["linear", "clamp"]);
    assert_usage(&fit(&["--extrapolation-margin-c=-3"]), &["0 or more degC"]);
}

#[test]
fn bad_calibration_input() {
    let d = TempDir::new("calbad");
    let dir = campaign(&d);
    let out = d.0.join("cal.json");
    let bad = d.file(
        "bad.toml",
        b"sensor = \"x\"\n[[session]]\nfile = \"a.csv\"\ntrue_rate_dps = [0.0, 0.0,\n",
    );
    let o = gyrocal(&["fit", p(&bad), "--out", p(&out)]);
    assert_bad(&o, &["bad.toml", "line 4"]);
    let missing = d.file(
        "m.toml",
        b"[[session]]\nfile = \"nope.csv\"\ntrue_rate_dps = [0.0, 0.0, 0.0]\n",
    );
    assert_bad(
        &gyrocal(&["fit", p(&missing), "--out", p(&out)]),
        &["nope.csv", "not found"],
    );
    let no_truth = d.file("t.toml", b"[[session]]\nfile = \"camp/static_25c.csv\"\n");
    assert_bad(
        &gyrocal(&["fit", p(&no_truth), "--out", p(&out)]),
        &["static_25c.csv", "true_rate_dps"],
    );
    let one = d.file("one.toml", b"[[session]]\nfile = \"camp/static_25c.csv\"\ntrue_rate_dps = [0.0, 0.0, 0.0]\n[[session]]\nfile = \"camp/rot_x_13.6dps_25c.csv\"\ntrue_rate_dps = [13.6, 0.0, 0.0]\n");
    assert_bad(
        &gyrocal(&["fit", p(&one), "--out", p(&out)]),
        &[
            "no session rotates about y",
            "true_angle_deg",
            "--sensitivity-from",
        ],
    );
    let o = gyrocal(&[
        "fit",
        p(&dir.join("campaign.toml")),
        "--out",
        p(&out),
        "--method",
        "excel",
    ]);
    assert_eq!(o.code, 2);
    // the library's option conflicts and order shortfalls, in the command's flags
    let campaign_toml = dir.join("campaign.toml");
    let fit = |more: &[&str]| {
        let mut args = vec!["fit", p(&campaign_toml), "--out", p(&out)];
        args.extend_from_slice(more);
        gyrocal(&args)
    };
    assert_bad(
        &fit(&["--method", "lab", "--model", "matrix"]),
        &["--model matrix needs --method joint"],
    );
    assert_bad(
        &fit(&["--method", "lab", "--order-bias", "2"]),
        &["--order-bias and --order-sens apply to --method joint"],
    );
    assert_bad(
        &fit(&["--order-bias", "9"]),
        &["--order-bias 9 needs sessions at 10 or more temperatures"],
    );
    let corrupt = d.file(
        "c.json",
        b"{\"format\": \"gyrocal-calibration/1\", \"axes\": ",
    );
    let input = dir.join("static_10c.csv");
    assert_bad(
        &gyrocal(&[
            "apply",
            "--cal",
            p(&corrupt),
            p(&input),
            "--out",
            p(&d.0.join("o.csv")),
        ]),
        &["c.json", "not a gyrocal calibration file"],
    );
    assert_bad(
        &gyrocal(&[
            "export",
            "--cal",
            p(&corrupt),
            "--format",
            "c",
            "--out",
            "-",
        ]),
        &["c.json"],
    );
    assert_eq!(
        gyrocal(&["fit", p(&dir.join("campaign.toml")), "--out", p(&out)]).code,
        0
    );
    let no_temp = d.file(
        "nt.csv",
        b"time_s,gx_dps,gy_dps,gz_dps\n0,1,2,3\n0.1,1,2,3\n",
    );
    assert_bad(
        &gyrocal(&[
            "apply",
            "--cal",
            p(&out),
            p(&no_temp),
            "--out",
            p(&d.0.join("o.csv")),
        ]),
        &["nt.csv", "temp_c"],
    );
    let o = gyrocal(&["export", "--cal", p(&out), "--format", "pdf", "--out", "-"]);
    assert_eq!(o.code, 2);
}

#[test]
fn method_lab_is_the_lab_procedure_and_there_is_no_other_name() {
    let d = TempDir::new("method-lab");
    let camp = d.0.join("camp");
    let o = gyrocal(&["simulate", "campaign", "--out", p(&camp), "--seed", "3"]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let manifest = camp.join("campaign.toml");
    let (a, b) = (d.0.join("a.json"), d.0.join("b.json"));
    let o = gyrocal(&["fit", p(&manifest), "--method", "lab", "--out", p(&a)]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert!(
        o.stdout
            .contains("by the lab procedure (two-point slope per temperature)"),
        "{}",
        o.stdout
    );
    assert!(!o.stdout.contains("seed"), "{}", o.stdout);
    let json = std::fs::read_to_string(&a).unwrap();
    assert!(json.contains("\"method\": \"lab\""), "{json}");
    assert!(json.contains("\"lab_slopes\""), "{json}");
    assert!(
        !json.contains("\"seed") && !json.contains("seed_"),
        "{json}"
    );
    // a cal.json with a method gyrocal does not have is refused, with the methods it has
    let other = d.0.join("other.json");
    std::fs::write(
        &other,
        json.replace("\"method\": \"lab\"", "\"method\": \"seed\""),
    )
    .unwrap();
    let o = gyrocal(&[
        "export",
        "--cal",
        p(&other),
        "--format",
        "json",
        "--out",
        "-",
    ]);
    assert_eq!(o.code, 1, "{}", o.stderr);
    assert!(
        o.stderr.contains("unknown variant `seed`")
            && o.stderr.contains("`lab`, `joint`, `bias-only`")
            && o.stderr.contains("line 4"),
        "{}",
        o.stderr
    );
    assert!(o.stdout.is_empty(), "{}", o.stdout);
    let o = gyrocal(&["fit", p(&manifest), "--method", "seed", "--out", p(&b)]);
    assert_eq!(o.code, 2, "{}", o.stderr);
    assert!(o.stderr.contains("unknown method 'seed'"), "{}", o.stderr);
    assert!(!b.exists());
}

#[test]
fn fit_leaves_out_rows_lost_from_a_session() {
    let d = TempDir::new("fit-gaps");
    let camp = d.0.join("camp");
    let o = gyrocal(&["simulate", "campaign", "--out", p(&camp), "--seed", "4"]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let manifest = camp.join("campaign.toml");
    let full = d.0.join("full.json");
    let o = gyrocal(&["fit", p(&manifest), "--out", p(&full)]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    // drop 30 rows in the middle of one session's file
    let first = std::fs::read_dir(&camp)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "csv"))
        .min()
        .unwrap();
    let text = std::fs::read_to_string(&first).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let data0 = lines.iter().position(|l| l.starts_with("seq")).unwrap() + 1;
    let kept: Vec<&str> = lines
        .iter()
        .enumerate()
        .filter(|(i, _)| !(data0 + 500..data0 + 530).contains(i))
        .map(|(_, l)| *l)
        .collect();
    std::fs::write(&first, kept.join("\n") + "\n").unwrap();
    let gappy = d.0.join("gappy.json");
    let o = gyrocal(&["fit", p(&manifest), "--out", p(&gappy)]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert!(
        o.stderr
            .contains("30 samples missing in time gaps are left out of the fit")
            || o.stdout
                .contains("30 samples missing in time gaps are left out of the fit"),
        "{}\n{}",
        o.stdout,
        o.stderr
    );
    let coef = |f: &std::path::Path| -> f64 {
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(f).unwrap()).unwrap();
        v["axes"]["x"]["bias_dps"][0].as_f64().unwrap()
    };
    assert!(
        (coef(&full) - coef(&gappy)).abs() < 5e-3,
        "{} {}",
        coef(&full),
        coef(&gappy)
    );
}

#[test]
fn apply_calibrates_the_rows_a_capture_kept() {
    let d = TempDir::new("apply-gaps");
    let camp = d.0.join("camp");
    let o = gyrocal(&["simulate", "campaign", "--out", p(&camp), "--seed", "6"]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let cal = d.0.join("cal.json");
    let o = gyrocal(&["fit", p(&camp.join("campaign.toml")), "--out", p(&cal)]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let src = camp.join("static_25c.csv");
    let text = std::fs::read_to_string(&src).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let d0 = lines.iter().position(|l| l.starts_with("seq")).unwrap() + 1;
    let kept: Vec<&str> = lines
        .iter()
        .enumerate()
        .filter(|(i, _)| !(d0 + 300..d0 + 310).contains(i))
        .map(|(_, l)| *l)
        .collect();
    let gappy = d.file("gappy.csv", (kept.join("\n") + "\n").as_bytes());
    let (full_out, gap_out) = (d.0.join("full_cal.csv"), d.0.join("gap_cal.csv"));
    let o = gyrocal(&["apply", "--cal", p(&cal), p(&src), "--out", p(&full_out)]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let o = gyrocal(&["apply", "--cal", p(&cal), p(&gappy), "--out", p(&gap_out)]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let data = |f: &std::path::Path| -> Vec<String> {
        std::fs::read_to_string(f)
            .unwrap()
            .lines()
            .filter(|l| !l.starts_with('#') && !l.starts_with("seq"))
            .map(str::to_string)
            .collect()
    };
    let (a, b) = (data(&full_out), data(&gap_out));
    assert_eq!(b.len(), a.len() - 10);
    let expect: Vec<&String> = a
        .iter()
        .enumerate()
        .filter(|(i, _)| !(300..310).contains(i))
        .map(|(_, l)| l)
        .collect();
    assert_eq!(b.iter().collect::<Vec<_>>(), expect);
    // a bad row late in the file: the error names it, and the output it would have
    // replaced is left as it was (the file streams through a partial beside it)
    let mut bad_lines = kept.clone();
    let at = bad_lines.len() - 5;
    let broken = bad_lines[at].replacen(',', ",x", 2);
    bad_lines[at] = &broken;
    let bad = d.file("bad.csv", (bad_lines.join("\n") + "\n").as_bytes());
    let before = std::fs::read_to_string(&gap_out).unwrap();
    let o = gyrocal(&["apply", "--cal", p(&cal), p(&bad), "--out", p(&gap_out)]);
    assert_bad(&o, &[&format!("bad.csv:{}:", at + 1), "is not a number"]);
    assert_eq!(std::fs::read_to_string(&gap_out).unwrap(), before);
    assert!(!gap_out.with_extension("partial").exists());
}

#[test]
fn export_and_apply_create_missing_output_folders() {
    let d = TempDir::new("out-dirs");
    let camp = d.0.join("camp");
    let o = gyrocal(&["simulate", "campaign", "--out", p(&camp), "--seed", "5"]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let cal = d.0.join("cal.json");
    assert_eq!(
        gyrocal(&["fit", p(&camp.join("campaign.toml")), "--out", p(&cal)]).code,
        0
    );
    let header = d.0.join("Core/Inc/gyro_cal.h");
    let o = gyrocal(&[
        "export",
        "--cal",
        p(&cal),
        "--format",
        "c",
        "--out",
        p(&header),
    ]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert!(header.is_file());
    let out = d.0.join("calibrated/static.csv");
    let o = gyrocal(&[
        "apply",
        "--cal",
        p(&cal),
        p(&camp.join("static_25c.csv")),
        "--out",
        p(&out),
    ]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert!(out.is_file());
    // a folder that cannot be made is named
    let blocker = d.file("file", b"x");
    let o = gyrocal(&[
        "export",
        "--cal",
        p(&cal),
        "--format",
        "c",
        "--out",
        p(&blocker.join("x.h")),
    ]);
    assert_eq!(o.code, 1);
    assert!(
        o.stderr.contains("cannot create the folder"),
        "{}",
        o.stderr
    );
}

#[test]
fn bad_segments_units_and_temperatures_say_what_and_where() {
    let d = TempDir::new("segbad");
    let mut csv = String::from("time_s,gx,gy,gz,temp_c\n");
    for k in 0..100 {
        csv.push_str(&format!("{},0.1,0.2,0.3,25.0\n", k as f64 * 0.1));
    }
    d.file("a.csv", csv.as_bytes());
    d.file(
        "nt.csv",
        csv.replace(",temp_c", "").replace(",25.0", "").as_bytes(),
    );
    let mut gappy = String::from("time_s,gx,gy,gz,temp_c\n");
    for k in (0..100).filter(|k| *k != 50) {
        gappy.push_str(&format!("{},0.1,0.2,0.3,25.0\n", k as f64 * 0.1));
    }
    d.file("gap.csv", gappy.as_bytes());
    let out = d.0.join("cal.json");
    let cols = "columns = [\"gx\", \"gy\", \"gz\"]\n";
    for (name, toml, needles) in [
        (
            "overlap",
            format!("{cols}[[session]]\nfile = \"a.csv\"\nsegments = [{{ rows = [0, 50], true_rate_dps = [0.0, 0.0, 0.0] }}, {{ rows = [40, 90], true_angle_deg = [90.0, 0.0, 0.0] }}]\n"),
            vec!["session 1 ('a.csv')", "segment 2", "overlap segment 1"],
        ),
        (
            "past",
            format!("{cols}[[session]]\nfile = \"a.csv\"\nsegments = [{{ rows = [0, 500], true_rate_dps = [0.0, 0.0, 0.0] }}]\n"),
            vec!["segment 1", "run past the file's 100 data rows"],
        ),
        (
            "empty",
            format!("{cols}[[session]]\nfile = \"a.csv\"\nsegments = [{{ rows = [5, 5], true_rate_dps = [0.0, 0.0, 0.0] }}]\n"),
            vec!["segment 1", "start < end"],
        ),
        (
            "both",
            format!("{cols}[[session]]\nfile = \"a.csv\"\ntrue_rate_dps = [0.0, 0.0, 0.0]\ntrue_angle_deg = [360.0, 0.0, 0.0]\n"),
            vec!["session 1", "not both"],
        ),
        (
            "zero-angle",
            format!("{cols}[[session]]\nfile = \"a.csv\"\ntrue_angle_deg = [0.0, 0.0, 0.0]\n"),
            vec!["zero on every axis", "true_rate_dps"],
        ),
        (
            "counts",
            format!("{cols}rate_unit = \"counts\"\n[[session]]\nfile = \"a.csv\"\ntrue_rate_dps = [0.0, 0.0, 0.0]\n"),
            vec!["session 1", "counts_per_dps"],
        ),
        (
            "unit",
            format!("{cols}rate_unit = \"rpm\"\n[[session]]\nfile = \"a.csv\"\ntrue_rate_dps = [0.0, 0.0, 0.0]\n"),
            vec!["unknown rate_unit 'rpm'"],
        ),
        (
            "mixed",
            format!("{cols}[[session]]\nfile = \"a.csv\"\ntrue_rate_dps = [0.0, 0.0, 0.0]\n[[session]]\nfile = \"nt.csv\"\ntrue_angle_deg = [90.0, 0.0, 0.0]\n"),
            vec!["nt.csv has no temperature column"],
        ),
        (
            "turn-gap",
            format!("{cols}[[session]]\nfile = \"gap.csv\"\nsegments = [{{ rows = [10, 90], true_angle_deg = [90.0, 0.0, 0.0] }}]\n"),
            vec!["segment 1", "1 samples are missing inside rows [10, 90)"],
        ),
        (
            "columns",
            "[[session]]\nfile = \"a.csv\"\ntrue_rate_dps = [0.0, 0.0, 0.0]\n".to_string(),
            vec!["a.csv:1", "gx_dps"],
        ),
    ] {
        let m = d.file(&format!("{name}.toml"), toml.as_bytes());
        let o = gyrocal(&["fit", p(&m), "--out", p(&out)]);
        assert_bad(&o, &needles);
    }
    // the lab procedure's method needs temperatures
    let m = d.file(
        "lab.toml",
        format!("{cols}[[session]]\nfile = \"nt.csv\"\ntrue_rate_dps = [0.0, 0.0, 0.0]\n[[session]]\nfile = \"nt.csv\"\ntrue_angle_deg = [90.0, 90.0, 90.0]\nrate_hz = 10.0\n").as_bytes(),
    );
    let o = gyrocal(&["fit", p(&m), "--out", p(&out), "--method", "lab"]);
    assert_bad(&o, &["lab.toml", "needs each session's temperature"]);
}

/// A warm-up log whose die lags its thermometer (5 min): `fit` adds the thermal-hysteresis
/// term and says so, `apply` runs the temperature-rate filter over the rows at the rate of
/// the time column, and the C header carries the term.
#[test]
fn a_hysteresis_calibration_fits_applies_and_exports() {
    let d = TempDir::new("cal-hyst");
    let mut rng = Rng::new(5);
    let mut csv = String::from("time_s,gx_dps,gy_dps,gz_dps,temp_c\n");
    let mut die = 25.0f64;
    for k in 0..9000 {
        let t = if k < 1800 {
            25.0 - 20.0 * k as f64 / 1800.0
        } else {
            5.0 + 20.0 * (k - 1800) as f64 / 7200.0
        };
        die += (t - die) / 301.0;
        let gx = 0.1 + 0.02 * die + 0.01 * rng.normal();
        csv.push_str(&format!("{k},{gx:.6},0.0,0.0,{t:.3}\n"));
    }
    let log = d.file("ramp.csv", csv.as_bytes());
    let m = d.file(
        "campaign.toml",
        b"[[session]]\nfile = \"ramp.csv\"\ntrue_rate_dps = [0.0, 0.0, 0.0]\n",
    );
    let cal = d.0.join("cal.json");
    let o = gyrocal(&["fit", p(&m), "--out", p(&cal)]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert!(
        o.stderr.contains("x: a thermal-hysteresis term"),
        "{}",
        o.stderr
    );
    let c: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&cal).unwrap()).unwrap();
    assert!(c["temp_rate_window_s"].as_f64().is_some(), "{c}");
    assert!(c["axes"]["x"]["bias_dps_per_c_per_min"].as_f64().unwrap() < 0.0);
    let out = d.0.join("cal.csv");
    let o = gyrocal(&["apply", p(&log), "--cal", p(&cal), "--out", p(&out)]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let text = std::fs::read_to_string(&out).unwrap();
    let gx: Vec<f64> = text
        .lines()
        .filter(|l| !l.starts_with('#'))
        .skip(1)
        .map(|l| l.split(',').nth(1).unwrap().parse().unwrap())
        .collect();
    assert_eq!(gx.len(), 9000);
    // the calibrated bias stays near zero through the fast cooling (the filter settled)
    let worst = gx[600..]
        .chunks(300)
        .map(|c| (c.iter().sum::<f64>() / c.len() as f64).abs())
        .fold(0.0, f64::max);
    assert!(worst < 0.01, "worst 5-min mean {worst}");
    let h = d.0.join("gyro_cal.h");
    let o = gyrocal(&["export", "--cal", p(&cal), "--format", "c", "--out", p(&h)]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let header = std::fs::read_to_string(&h).unwrap();
    assert!(
        header.contains("gyro_cal_apply_with_rate")
            && !header.contains("GYRO_CAL_TEMP_RATE_WINDOW_S (0.00000000e0f)"),
        "{header}"
    );
}
