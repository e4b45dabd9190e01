//! Helpers shared by the CLI tests: temp dirs, running the binary, test sessions.

use std::path::{Path, PathBuf};
use std::process::Command;

pub use gyrocal_testkit::{compile_c, npy, npy_f64, run_with_stdin, Rng, TempDir};

pub struct Out {
    pub code: i32,
    pub stdout: String,
    pub stderr: String,
}

pub fn gyrocal(args: &[&str]) -> Out {
    let o = Command::new(env!("CARGO_BIN_EXE_gyrocal"))
        .args(args)
        .output()
        .unwrap();
    Out {
        code: o.status.code().unwrap_or(-1),
        stdout: String::from_utf8_lossy(&o.stdout).into(),
        stderr: String::from_utf8_lossy(&o.stderr).into(),
    }
}

/// `gyrocal simulate session --out path --duration-s D --rate-hz R` and `more`; asserts it
/// ran.
pub fn simulated_log(path: &Path, duration_s: &str, rate_hz: &str, more: &[&str]) {
    let mut args = vec![
        "simulate",
        "session",
        "--out",
        p(path),
        "--duration-s",
        duration_s,
        "--rate-hz",
        rate_hz,
    ];
    args.extend_from_slice(more);
    let o = gyrocal(&args);
    assert_eq!(o.code, 0, "{args:?}: {}", o.stderr);
}

/// The lab procedure's campaign simulated into `dir` (seed and more `simulate campaign`
/// arguments) and fitted: the path of its cal.json.
pub fn fitted_campaign(dir: &Path, seed: &str, more: &[&str]) -> PathBuf {
    let mut args = vec!["simulate", "campaign", "--out", p(dir), "--seed", seed];
    args.extend_from_slice(more);
    let o = gyrocal(&args);
    assert_eq!(o.code, 0, "{args:?}: {}", o.stderr);
    let cal = dir.join("cal.json");
    let o = gyrocal(&["fit", p(&dir.join("campaign.toml")), "--out", p(&cal)]);
    assert_eq!(o.code, 0, "fit: {}", o.stderr);
    cal
}

pub fn p(path: &Path) -> &str {
    path.to_str().unwrap()
}

/// A clean session CSV: n rows at 10 Hz with a deterministic pseudo-random rate.
pub fn session(n: usize) -> String {
    let mut s = String::from("# gyrocal test session\nseq,time_s,gx_dps,gy_dps,gz_dps,temp_c\n");
    let mut rng = Rng::new(12345);
    let mut r = || rng.uniform() - 0.5;
    for i in 0..n {
        s.push_str(&format!(
            "{i},{:.1},{:.6},{:.6},{:.6},25.0\n",
            i as f64 * 0.1,
            0.01 + 0.01 * r(),
            -0.02 + 0.01 * r(),
            0.01 * r()
        ));
    }
    s
}

/// `csv` with field `field` (0-based) of line `line` (1-based) replaced by `value`.
pub fn set_field(csv: &str, line: usize, field: usize, value: &str) -> String {
    let mut lines: Vec<String> = csv.lines().map(String::from).collect();
    let mut f: Vec<String> = lines[line - 1].split(',').map(String::from).collect();
    f[field] = value.to_string();
    lines[line - 1] = f.join(",");
    lines.join("\n") + "\n"
}

/// A usage error: exit 2, no panic, and the message holds every needle (the flag and what
/// it accepts).
pub fn assert_usage(out: &Out, needles: &[&str]) {
    assert_exit(out, 2, needles);
}

pub fn assert_bad(out: &Out, needles: &[&str]) {
    assert_exit(out, 1, needles);
}

/// Exit status `code`, no panic, and every needle in stderr.
fn assert_exit(out: &Out, code: i32, needles: &[&str]) {
    assert_eq!(
        out.code, code,
        "expected exit {code}, got {}: {}",
        out.code, out.stderr
    );
    assert!(!out.stderr.contains("panicked"), "panic: {}", out.stderr);
    for n in needles {
        assert!(out.stderr.contains(n), "stderr lacks '{n}': {}", out.stderr);
    }
}
