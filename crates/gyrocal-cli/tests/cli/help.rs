//! Every example in the subcommands' `--help` runs as pasted, on the demo's files. Capture and emulate need a serial port and are left out;
//! the capture tests drive them.

use crate::common::*;

/// The example commands of `gyrocal <cmd> --help`: lines starting with `gyrocal`, joined
/// over trailing backslashes.
fn examples(cmd: &str) -> Vec<Vec<String>> {
    let o = gyrocal(&[cmd, "--help"]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let mut out = Vec::new();
    let mut pending = String::new();
    for line in o.stdout.lines() {
        let t = line.trim();
        if pending.is_empty() && !t.starts_with("gyrocal ") {
            continue;
        }
        pending.push_str(t.trim_end_matches('\\'));
        pending.push(' ');
        if !t.ends_with('\\') {
            let words: Vec<String> = pending
                .split_whitespace()
                .skip(1)
                .map(str::to_string)
                .collect();
            out.push(words);
            pending.clear();
        }
    }
    assert!(!out.is_empty(), "no examples in `gyrocal {cmd} --help`");
    out
}

fn write_npy(path: &std::path::Path, values: &[f64]) {
    std::fs::write(path, npy_f64(values)).unwrap();
}

#[test]
fn help_examples_run_as_pasted() {
    let d = TempDir::new("help");
    let w = &d.0;
    let o = gyrocal(&[
        "demo",
        "--out",
        p(&w.join("demo")),
        "--no-png",
        "--static-hours",
        "0.5",
    ]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    // the files the examples name
    for e in std::fs::read_dir(w.join("demo/campaign")).unwrap() {
        let e = e.unwrap().path();
        std::fs::copy(&e, w.join(e.file_name().unwrap())).unwrap();
    }
    for name in ["static_long.csv", "static_4h.csv"] {
        std::fs::copy(w.join("demo/static_long.csv"), w.join(name)).unwrap();
    }
    let refdata =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../refdata/phasedat/PHASE.DAT");
    std::fs::copy(refdata, w.join("PHASE.DAT")).unwrap();
    let noise: Vec<f64> = (0..50_000u64)
        .map(|i| ((i * 7919 % 1000) as f64 / 1000.0 - 0.5) * 0.05)
        .collect();
    write_npy(&w.join("long.npy"), &noise);
    write_npy(&w.join("gx.npy"), &noise);
    let mut curve = String::from("tau,gx,gy,gz\n");
    for k in 0..12 {
        let tau = 0.1 * 2f64.powi(k);
        let dev = (0.5f64.powi(2) / 3600.0 / tau + 1e-6).sqrt() * 3600.0;
        curve.push_str(&format!("{tau},{dev},{},{}\n", dev * 1.1, dev * 0.9));
    }
    std::fs::write(w.join("allan.csv"), curve).unwrap();
    std::fs::write(w.join("req.toml"), "max_arw_deg_per_sqrt_h = 1.0\n").unwrap();
    let mut raw = String::from("gyr_x,gyr_y,gyr_z,temp_c\n");
    for k in 0..200 {
        raw.push_str(&format!("{},{},{},25.0\n", k % 3, 220, -(k % 5)));
    }
    std::fs::write(w.join("raw.csv"), raw).unwrap();
    // fit first: apply, export and report read its cal.json
    for cmd in [
        "allan", "noise", "average", "simulate", "fit", "apply", "export", "report",
    ] {
        for args in examples(cmd) {
            let refs: Vec<&str> = args.iter().map(String::as_str).collect();
            let o = std::process::Command::new(env!("CARGO_BIN_EXE_gyrocal"))
                .args(&refs)
                .current_dir(w)
                .output()
                .unwrap();
            assert!(
                o.status.success(),
                "`gyrocal {}` failed: {}",
                args.join(" "),
                String::from_utf8_lossy(&o.stderr)
            );
        }
    }
}
