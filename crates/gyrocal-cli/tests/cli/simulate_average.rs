//! `gyrocal simulate` and `gyrocal average` through the real binary.

use crate::common::*;

#[test]
fn campaign_is_deterministic_and_complete() {
    let d = TempDir::new("camp");
    let a = d.0.join("a");
    let b = d.0.join("b");
    for dir in [&a, &b] {
        let o = gyrocal(&[
            "simulate",
            "campaign",
            "--out",
            p(dir),
            "--seed",
            "5",
            "--samples",
            "1000",
        ]);
        assert_eq!(o.code, 0, "{}", o.stderr);
    }
    let manifest = std::fs::read_to_string(a.join("campaign.toml")).unwrap();
    assert_eq!(manifest.matches("[[session]]").count(), 10);
    for f in [
        "static_m16c.csv",
        "static_10c.csv",
        "static_25c.csv",
        "static_40c.csv",
        "rot_x_13.6dps_25c.csv",
        "rot_z_13.6dps_40c.csv",
        "truth.json",
    ] {
        let fa = std::fs::read(a.join(f)).unwrap();
        assert_eq!(
            fa,
            std::fs::read(b.join(f)).unwrap(),
            "{f} differs between equal seeds"
        );
    }
    let rot = std::fs::read_to_string(a.join("rot_y_13.6dps_40c.csv")).unwrap();
    let rows: Vec<&str> = rot.lines().filter(|l| !l.starts_with('#')).collect();
    assert_eq!(rows[0], "seq,time_s,gx_dps,gy_dps,gz_dps,temp_c");
    assert_eq!(rows.len(), 1001);
    // 13.6 deg/s about y at ~40 °C reads (13.6 + B(40)) / S(40) with the lab procedure's y equations
    let gy: f64 = rows[1..]
        .iter()
        .map(|r| r.split(',').nth(3).unwrap().parse::<f64>().unwrap())
        .sum::<f64>()
        / 1000.0;
    let t: f64 = rows[1..]
        .iter()
        .map(|r| r.split(',').nth(5).unwrap().parse::<f64>().unwrap())
        .sum::<f64>()
        / 1000.0;
    let want = (13.6 + 0.0005596 * t - 0.03862) / (1.099 - 0.0029 * t);
    assert!((gy - want).abs() < 0.01, "{gy} vs {want}");
    assert!((t - 40.0).abs() < 1.0);
}

#[test]
fn session_with_flags_and_config_then_average() {
    let d = TempDir::new("sess");
    let cfg = d.file(
        "sim.toml",
        b"rate_hz = 50.0\n[noise]\narw_deg_per_sqrt_h = 0.5\n",
    );
    // the folders above an output that do not exist yet are made, as for every writer
    let out = d.0.join("new/folder/s.csv");
    let truth = d.0.join("t.json");
    let o = gyrocal(&[
        "simulate",
        "session",
        "--out",
        p(&out),
        "--config",
        p(&cfg),
        "--samples",
        "500",
        "--temp-c",
        "-10",
        "--temp-end-c",
        "5",
        "--warmup-tau-s",
        "3",
        "--rotate",
        "z",
        "--rate-dps",
        "-13.6",
        "--truth",
        p(&truth),
    ]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let t: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&truth).unwrap()).unwrap();
    assert_eq!(t["sensor"]["rate_hz"], 50.0);
    assert_eq!(t["true_rate_dps"][2], -13.6);
    let avg = d.0.join("averaged/avg.csv");
    let o = gyrocal(&["average", p(&out), "--window-s", "0.2", "--out", p(&avg)]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let text = std::fs::read_to_string(&avg).unwrap();
    let src = std::fs::read_to_string(&out).unwrap();
    let col = |s: &str, k: usize| -> Vec<f64> {
        s.lines()
            .filter(|l| !l.starts_with('#'))
            .skip(1)
            .map(|l| l.split(',').nth(k).unwrap().parse().unwrap())
            .collect()
    };
    let (raw, got) = (col(&src, 4), col(&text, 3));
    assert_eq!(got.len(), 500);
    // window 0.2 s at 50 Hz = 10 samples
    for k in [0usize, 5, 9, 10, 250, 499] {
        let lo = (k + 1).saturating_sub(10);
        let want: f64 = raw[lo..=k].iter().sum::<f64>() / (k + 1 - lo) as f64;
        assert!(
            (got[k] - want).abs() < 1e-9,
            "row {k}: {} vs {want}",
            got[k]
        );
    }
}

#[test]
fn bad_simulator_input() {
    let d = TempDir::new("simbad");
    let out = d.0.join("s.csv");
    let o = gyrocal(&[
        "simulate",
        "session",
        "--out",
        p(&out),
        "--full-scale-dps",
        "300",
    ]);
    assert_usage(&o, &["--full-scale-dps", "must be one of"]);
    let cfg = d.file("bad.toml", b"rate_hz = 10.0\n[noise]\narw = 0.5\n");
    let o = gyrocal(&["simulate", "session", "--out", p(&out), "--config", p(&cfg)]);
    assert_eq!(o.code, 1);
    assert!(
        o.stderr.contains("bad.toml") && o.stderr.contains("line 3"),
        "{}",
        o.stderr
    );
    let o = gyrocal(&[
        "simulate",
        "session",
        "--out",
        p(&out),
        "--arw-deg-per-sqrt-h=-1",
    ]);
    assert_eq!(o.code, 1);
    assert!(o.stderr.contains("arw_deg_per_sqrt_h"), "{}", o.stderr);
    let o = gyrocal(&[
        "simulate",
        "session",
        "--out",
        p(&out),
        "--rotate",
        "w",
        "--rate-dps",
        "1",
    ]);
    assert_usage(&o, &["--rotate", "x, y, z"]);
    let o = gyrocal(&[
        "simulate",
        "session",
        "--out",
        p(&out),
        "--rotate",
        "x",
        "--rate-dps",
        "400",
    ]);
    assert_eq!(o.code, 1);
    assert!(o.stderr.contains("full scale"), "{}", o.stderr);
    assert!(!o.stderr.contains("panicked"));
}

#[test]
fn bad_average_input() {
    let d = TempDir::new("avgbad");
    let f = d.file("s.csv", session(50).as_bytes());
    let out = d.0.join("o.csv");
    let o = gyrocal(&[
        "average",
        p(&f),
        "--window-samples",
        "100",
        "--out",
        p(&out),
    ]);
    assert_eq!(o.code, 1);
    assert!(o.stderr.contains("longer than the log"), "{}", o.stderr);
    let o = gyrocal(&["average", p(&f), "--window-samples", "0", "--out", p(&out)]);
    assert_usage(&o, &["--window-samples", "1..=65536"]);
    let o = gyrocal(&["average", p(&f), "--window-s=-1", "--out", p(&out)]);
    assert_usage(&o, &["--window-s", "positive"]);
    let o = gyrocal(&["average", p(&f), "--window-s", "-1", "--out", p(&out)]);
    assert_usage(&o, &["--window-s", "positive"]);
    let o = gyrocal(&["average", p(&f), "--out", p(&out)]);
    assert_eq!(o.code, 2, "no window is a usage error");
    let bad = d.file("b.csv", set_field(&session(50), 5, 2, "abc").as_bytes());
    let o = gyrocal(&[
        "average",
        p(&bad),
        "--window-samples",
        "4",
        "--out",
        p(&out),
    ]);
    assert_eq!(o.code, 1);
    assert!(o.stderr.contains("b.csv:5:3"), "{}", o.stderr);
}

#[test]
fn average_restarts_its_queue_after_rows_lost_from_a_capture() {
    let d = TempDir::new("avg-gap");
    let log = d.0.join("s.csv");
    let o = gyrocal(&[
        "simulate",
        "session",
        "--out",
        p(&log),
        "--samples",
        "400",
        "--rate-hz",
        "10",
        "--seed",
        "2",
    ]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let text = std::fs::read_to_string(&log).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let d0 = lines.iter().position(|l| l.starts_with("seq")).unwrap() + 1;
    // rows 100..103 lost
    let kept: Vec<&str> = lines
        .iter()
        .enumerate()
        .filter(|(i, _)| !(d0 + 100..d0 + 103).contains(i))
        .map(|(_, l)| *l)
        .collect();
    let gappy = d.file("gappy.csv", (kept.join("\n") + "\n").as_bytes());
    let avg = d.0.join("avg.csv");
    let o = gyrocal(&[
        "average",
        p(&gappy),
        "--window-samples",
        "5",
        "--out",
        p(&avg),
    ]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert!(
        o.stderr.contains("397 rows") && o.stderr.contains("1 time gap"),
        "{}",
        o.stderr
    );
    let out = std::fs::read_to_string(&avg).unwrap();
    let rows: Vec<&str> = out
        .lines()
        .filter(|l| !l.starts_with('#') && !l.starts_with("time_s"))
        .collect();
    assert_eq!(rows.len(), 397);
    // the first row after the gap is that sample alone: the queue restarted
    let after = rows[100];
    assert!(after.starts_with("10.3"), "{after}");
    let gx_in: f64 = kept[d0 + 100].split(',').nth(2).unwrap().parse().unwrap();
    let gx_out: f64 = after.split(',').nth(1).unwrap().parse().unwrap();
    assert!((gx_in - gx_out).abs() < 1e-12, "{gx_in} {gx_out}");
}

#[test]
fn flag_names_agree_between_simulate_and_capture() {
    let d = TempDir::new("aliases");
    let a = d.0.join("a.csv");
    let b = d.0.join("b.csv");
    let o = gyrocal(&[
        "simulate",
        "session",
        "--out",
        p(&a),
        "--duration",
        "5",
        "--fs-dps",
        "125",
        "--rate-hz",
        "10",
    ]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let o = gyrocal(&[
        "simulate",
        "session",
        "--out",
        p(&b),
        "--duration-s",
        "5",
        "--full-scale-dps",
        "125",
        "--rate-hz",
        "10",
    ]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
    let help = gyrocal(&["capture", "--help"]).stdout;
    assert!(
        help.contains("--duration-s") && help.contains("--full-scale-dps"),
        "{help}"
    );
}

#[test]
fn csv_comments_are_written_for_people_not_rust_debug() {
    let d = TempDir::new("comments");
    let f = d.0.join("r.csv");
    let o = gyrocal(&[
        "simulate",
        "session",
        "--out",
        p(&f),
        "--samples",
        "20",
        "--rotate",
        "y",
        "--rate-dps",
        "5",
    ]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let text = std::fs::read_to_string(&f).unwrap();
    let comments: Vec<&str> = text.lines().filter(|l| l.starts_with('#')).collect();
    assert!(
        comments
            .iter()
            .any(|c| c.contains("rotating 5 deg/s about y, settled at 25.00 degC")),
        "{comments:?}"
    );
    assert!(
        comments
            .iter()
            .all(|c| !c.contains('{') && !c.contains("Rotation")),
        "{comments:?}"
    );
}

#[test]
fn simulate_and_emulate_values_outside_the_sensor_and_board_are_usage_errors() {
    let d = TempDir::new("sim-usage");
    let out = d.0.join("s.csv");
    for (flag, value, named, accepts) in [
        (
            "--fs-dps",
            "17",
            "--full-scale-dps",
            "2000, 1000, 500, 250, 125, 62.5, 31.25, 15.625",
        ),
        ("--duration", "-3", "--duration-s", "positive"),
        ("--temp-c", "-55", "--temp-c", "-40..85"),
        ("--samples", "1", "--samples", "at least 2"),
        ("--rotate", "w", "--rotate", "x, y, z"),
    ] {
        let o = gyrocal(&["simulate", "session", "--out", p(&out), flag, value]);
        assert_usage(&o, &[named, accepts]);
    }
    assert!(!out.exists());
    assert_usage(
        &gyrocal(&["emulate", "--corrupt-rate", "2"]),
        &["--corrupt-rate", "0..1"],
    );
    assert_usage(
        &gyrocal(&["emulate", "--rate-hz", "5000"]),
        &["--rate-hz", "1..=1000"],
    );
}
