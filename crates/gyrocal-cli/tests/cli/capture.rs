//! End to end through a real pseudo-terminal: `gyrocal emulate` as the board, `gyrocal
//! capture` as the PC. A clean capture equals the pattern; corrupted frames never reach the
//! file; SIGKILL leaves a valid file; a killed emulator ends the capture with an error
//! naming the port, rows kept; Ctrl-C finishes cleanly.

use crate::common::*;
use std::io::{BufRead, BufReader};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

struct Emulator {
    child: Child,
    port: String,
}

impl Emulator {
    fn start(args: &[&str]) -> Emulator {
        let mut child = Command::new(env!("CARGO_BIN_EXE_gyrocal"))
            .arg("emulate")
            .args(args)
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        let mut line = String::new();
        BufReader::new(child.stdout.take().unwrap())
            .read_line(&mut line)
            .unwrap();
        let port = line.trim().to_string();
        assert!(
            port.starts_with("/dev/"),
            "first line is the PTY path, got '{port}'"
        );
        Emulator { child, port }
    }
}

/// `gyrocal capture --port PORT --out OUT` with more arguments.
fn capture(port: &str, out: &std::path::Path, more: &[&str]) -> Out {
    let mut args = vec!["capture", "--port", port, "--out", p(out)];
    args.extend_from_slice(more);
    gyrocal(&args)
}

impl Drop for Emulator {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn lsb(fs: f64) -> f64 {
    fs / 32768.0
}

/// Data rows of a capture file, skipping a partial last line as the readers do.
fn rows(path: &std::path::Path) -> Vec<Vec<f64>> {
    let text = std::fs::read_to_string(path).unwrap();
    let complete = if text.ends_with('\n') {
        &text[..]
    } else {
        &text[..text.rfind('\n').map_or(0, |i| i + 1)]
    };
    complete
        .lines()
        .filter(|l| !l.starts_with('#') && !l.starts_with("seq"))
        .map(|l| l.split(',').map(|v| v.parse::<f64>().unwrap()).collect())
        .collect()
}

/// Every row carries the counter pattern of its sequence number, within one LSB.
fn assert_pattern(rows: &[Vec<f64>], fs: f64) {
    for r in rows {
        let k = r[0] as u32;
        let gx = f64::from(k % 1000) * 0.01;
        let t = 25.0 + f64::from(k % 100) * 0.01;
        assert!((r[2] - gx).abs() <= lsb(fs), "seq {k}: gx {} vs {gx}", r[2]);
        assert!((r[3] + gx).abs() <= lsb(fs), "seq {k}: gy {}", r[3]);
        assert!((r[4] - 0.5).abs() <= lsb(fs), "seq {k}: gz {}", r[4]);
        assert!(
            (r[5] - t).abs() <= 1.0 / 132.48 + 1e-4,
            "seq {k}: temp {} vs {t}",
            r[5]
        );
    }
    assert!(
        rows.windows(2).all(|w| w[1][1] > w[0][1]),
        "time_s increases"
    );
}

#[test]
fn clean_capture_equals_the_pattern_and_reads_as_a_session() {
    let emu = Emulator::start(&["--pattern", "counter"]);
    let d = TempDir::new("cap-clean");
    let out = d.0.join("s.csv");
    let o = capture(
        &emu.port,
        &out,
        &[
            "--samples",
            "1200",
            "--rate-hz",
            "400",
            "--fs-dps",
            "15.625",
        ],
    );
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert!(
        o.stderr.contains("received 1200 samples") && o.stderr.contains("dropped 0"),
        "{}",
        o.stderr
    );
    let r = rows(&out);
    assert_eq!(r.len(), 1200);
    assert_eq!(r[0][0], 0.0, "the first sample of the stream is kept");
    assert!(r.windows(2).all(|w| w[1][0] == w[0][0] + 1.0), "no gaps");
    assert_pattern(&r, 15.625);
    let text = std::fs::read_to_string(&out).unwrap();
    for m in ["# gyrocal", "# port ", "start_utc", "stream_rate_hz 400"] {
        assert!(text.contains(m), "metadata {m} missing");
    }
    // the file is a valid session for the rest of gyrocal
    let a = gyrocal(&["allan", p(&out), "--taus", "0.01,0.1"]);
    assert_eq!(a.code, 0, "{}", a.stderr);
    // refusing to overwrite
    let o = capture(&emu.port, &out, &["--samples", "10"]);
    assert_bad(&o, &["exists", "--force"]);
}

#[test]
fn corrupted_frames_never_reach_the_file_and_are_counted() {
    let emu = Emulator::start(&[
        "--pattern",
        "counter",
        "--corrupt-rate",
        "0.02",
        "--seed",
        "4",
    ]);
    let d = TempDir::new("cap-corrupt");
    let out = d.0.join("s.csv");
    let o = capture(
        &emu.port,
        &out,
        &[
            "--samples",
            "3000",
            "--rate-hz",
            "1000",
            "--fs-dps",
            "15.625",
        ],
    );
    assert_eq!(o.code, 0, "{}", o.stderr);
    let r = rows(&out);
    assert_eq!(r.len(), 3000);
    assert_pattern(&r, 15.625);
    // about 2 % of frames dropped and reported as dropped frames and sequence gaps
    let num = |key: &str| -> u64 {
        let i = o
            .stderr
            .find(key)
            .unwrap_or_else(|| panic!("{key} in {}", o.stderr));
        o.stderr[..i]
            .trim_end()
            .rsplit(' ')
            .next()
            .unwrap()
            .parse()
            .unwrap()
    };
    let dropped = num(" corrupt frames");
    let missing = r.last().unwrap()[0] as u64 + 1 - 3000;
    assert!(
        (20..=150).contains(&dropped),
        "dropped {dropped}: {}",
        o.stderr
    );
    assert!(
        missing >= dropped / 2 && missing <= dropped * 2,
        "missing {missing} vs dropped {dropped}"
    );
    assert!(
        o.stderr.contains(&format!("({missing} samples missing)")),
        "{}",
        o.stderr
    );
}

#[test]
fn sigkill_leaves_every_complete_row_valid() {
    let emu = Emulator::start(&["--pattern", "counter"]);
    let d = TempDir::new("cap-kill");
    let out = d.0.join("s.csv");
    let mut cap = Command::new(env!("CARGO_BIN_EXE_gyrocal"))
        .args([
            "capture",
            "--port",
            &emu.port,
            "--out",
            p(&out),
            "--samples",
            "1000000",
            "--rate-hz",
            "1000",
            "--fs-dps",
            "15.625",
        ])
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(1500));
    cap.kill().unwrap(); // SIGKILL
    cap.wait().unwrap();
    let r = rows(&out);
    assert!(r.len() > 500, "only {} rows after 1.5 s at 1 kHz", r.len());
    assert_pattern(&r, 15.625);
    // the readers accept the file (a partial last line is skipped with a warning)
    let a = gyrocal(&["allan", p(&out), "--taus", "0.01"]);
    assert_eq!(a.code, 0, "{}", a.stderr);
}

#[test]
fn a_vanished_port_ends_the_capture_with_every_row_kept() {
    let mut emu = Emulator::start(&["--pattern", "counter"]);
    let d = TempDir::new("cap-vanish");
    let out = d.0.join("s.csv");
    let cap = Command::new(env!("CARGO_BIN_EXE_gyrocal"))
        .args([
            "capture",
            "--port",
            &emu.port,
            "--out",
            p(&out),
            "--samples",
            "1000000",
            "--rate-hz",
            "200",
        ])
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(1000));
    emu.child.kill().unwrap(); // the board goes away mid-capture
    let t = Instant::now();
    let o = cap.wait_with_output().unwrap();
    assert!(
        t.elapsed() < Duration::from_secs(5),
        "took {:?} to notice",
        t.elapsed()
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains(&emu.port) && err.contains("vanished") && err.contains("keeps every row"),
        "{err}"
    );
    let r = rows(&out);
    assert!(r.len() > 100);
    assert_pattern(&r, 250.0);
}

#[test]
fn ctrl_c_finishes_cleanly() {
    let emu = Emulator::start(&["--pattern", "counter"]);
    let d = TempDir::new("cap-int");
    let out = d.0.join("s.csv");
    let cap = Command::new(env!("CARGO_BIN_EXE_gyrocal"))
        .args([
            "capture",
            "--port",
            &emu.port,
            "--out",
            p(&out),
            "--duration",
            "1000",
            "--rate-hz",
            "100",
        ])
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(800));
    unsafe_sigint(cap.id());
    let o = cap.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "{err}");
    assert!(err.contains("received"), "{err}");
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(text.ends_with('\n'), "clean finish: no partial line");
    assert!(rows(&out).len() > 20);
}

#[test]
fn no_board_and_bad_options() {
    let d = TempDir::new("cap-bad");
    let out = d.0.join("s.csv");
    assert_bad(
        &capture("/dev/does-not-exist", &out, &["--samples", "5"]),
        &["/dev/does-not-exist", "cannot open"],
    );
    // the board's and the sensor's limits are usage errors naming what they accept
    for (flag, value, accepts) in [
        (
            "--fs-dps",
            "300",
            "2000, 1000, 500, 250, 125, 62.5, 31.25, 15.625",
        ),
        ("--window", "0", "1..=512"),
        ("--window", "513", "1..=512"),
        ("--rate-hz", "0", "1..=1000"),
        ("--duration", "-5", "positive"),
    ] {
        assert_usage(
            &capture("/dev/null", &out, &[flag, value]),
            &[flag, accepts],
        );
    }
    assert!(!out.exists());
    // a PTY with nobody behind it answers nothing
    let emu_less = {
        let e = Emulator::start(&["--pattern", "counter"]);
        e.port.clone()
    };
    let o = capture(&emu_less, &out, &["--samples", "5"]);
    assert_eq!(o.code, 1, "{}", o.stderr);
    assert!(!o.stderr.contains("panicked"));
}

fn unsafe_sigint(pid: u32) {
    let s = Command::new("kill")
        .args(["-INT", &pid.to_string()])
        .status()
        .unwrap();
    assert!(s.success());
}

#[test]
fn reconnect_continues_the_same_file() {
    let d = TempDir::new("cap-reconnect");
    let link = d.0.join("port");
    let mut first = Emulator::start(&["--pattern", "counter"]);
    std::os::unix::fs::symlink(&first.port, &link).unwrap();
    let out = d.0.join("s.csv");
    let cap = Command::new(env!("CARGO_BIN_EXE_gyrocal"))
        .args([
            "capture",
            "--port",
            p(&link),
            "--out",
            p(&out),
            "--samples",
            "600",
            "--rate-hz",
            "200",
            "--reconnect",
        ])
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(1000));
    first.child.kill().unwrap(); // cable pulled
    std::thread::sleep(Duration::from_millis(500));
    let second = Emulator::start(&["--pattern", "counter"]); // plugged back in
    std::fs::remove_file(&link).unwrap();
    std::os::unix::fs::symlink(&second.port, &link).unwrap();
    let o = cap.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "{err}");
    assert!(err.contains("1 reconnects"), "{err}");
    let r = rows(&out);
    assert_eq!(r.len(), 600);
    assert_pattern(&r, 250.0);
}

/// A capture that lost frames goes through noise, average, apply and report: lost frames
/// are missing samples, counted, never an error.
#[test]
fn a_capture_with_lost_frames_goes_through_the_whole_chain() {
    let emu = Emulator::start(&["--corrupt-rate", "0.02", "--seed", "7"]);
    let d = TempDir::new("cap-chain");
    let log = d.0.join("static.csv");
    let o = capture(&emu.port, &log, &["--samples", "6000", "--rate-hz", "1000"]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert!(o.stderr.contains("samples missing"), "{}", o.stderr);
    let json = d.0.join("noise.json");
    let o = gyrocal(&["noise", p(&log), "--json", p(&json)]);
    assert_eq!(o.code, 0, "noise: {}", o.stderr);
    assert!(
        o.stderr
            .contains("samples missing (lost frames or time gaps)"),
        "{}",
        o.stderr
    );
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert!(v["series"][0]["missing_samples"].as_u64().unwrap() > 0);
    // the emulated IIM-42652's noise is made for the rate capture commanded
    for axis in 0..3 {
        let n = v["series"][axis]["arw_deg_per_sqrt_h"].as_f64().unwrap();
        assert!(
            (n / 0.228 - 1.0).abs() < 0.1,
            "axis {axis}: N {n} for 0.228"
        );
    }
    let o = gyrocal(&[
        "average",
        p(&log),
        "--window-samples",
        "100",
        "--out",
        p(&d.0.join("avg.csv")),
    ]);
    assert_eq!(o.code, 0, "average: {}", o.stderr);
    assert!(o.stderr.contains("time gap"), "{}", o.stderr);
    let camp = d.0.join("camp");
    let o = gyrocal(&["simulate", "campaign", "--out", p(&camp), "--seed", "2"]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let cal = d.0.join("cal.json");
    let o = gyrocal(&["fit", p(&camp.join("campaign.toml")), "--out", p(&cal)]);
    assert_eq!(o.code, 0, "fit: {}", o.stderr);
    let o = gyrocal(&[
        "apply",
        "--cal",
        p(&cal),
        p(&log),
        "--out",
        p(&d.0.join("cal.csv")),
    ]);
    assert_eq!(o.code, 0, "apply: {}", o.stderr);
    let o = gyrocal(&[
        "report",
        p(&camp.join("campaign.toml")),
        "--static",
        p(&log),
        "--out",
        p(&d.0.join("report")),
        "--no-png",
    ]);
    assert_eq!(o.code, 0, "report: {}", o.stderr);
}

/// The lab guide end to end with the emulator in place of the board: the lab procedure's
/// sessions (static at four temperatures, 13.6 deg/s about each axis at 25 and 40 degC)
/// captured over the wire, a manifest, the fit and the report. The emulated IIM-42652
/// follows the lab procedure's equations, so the fit must give them back.
#[test]
fn the_lab_guide_with_the_emulator_end_to_end() {
    let d = TempDir::new("cap-lab");
    let mut plan: Vec<(String, Vec<String>, [f64; 3])> = Vec::new();
    for t in [-16.0, 10.0, 25.0, 40.0] {
        plan.push((
            format!("static_{t}c.csv"),
            vec!["--temp-c".into(), format!("{t}")],
            [0.0; 3],
        ));
    }
    for t in [25.0, 40.0] {
        for (axis, name) in ["x", "y", "z"].iter().enumerate() {
            let mut truth = [0.0; 3];
            truth[axis] = 13.6;
            plan.push((
                format!("rot_{name}_{t}c.csv"),
                vec![
                    "--temp-c".into(),
                    format!("{t}"),
                    "--rotate".into(),
                    name.to_string(),
                    "--rate-dps".into(),
                    "13.6".into(),
                ],
                truth,
            ));
        }
    }
    std::thread::scope(|s| {
        for (file, args, _) in &plan {
            let out = d.0.join(file);
            s.spawn(move || {
                let refs: Vec<&str> = args.iter().map(String::as_str).collect();
                let emu = Emulator::start(&refs);
                let o = capture(&emu.port, &out, &["--samples", "1200", "--rate-hz", "400"]);
                assert_eq!(o.code, 0, "{file}: {}", o.stderr);
            });
        }
    });
    let mut manifest = String::from("sensor = \"emulated IIM-42652\"\n");
    for (file, _, truth) in &plan {
        manifest.push_str(&format!(
            "[[session]]\nfile = \"{file}\"\ntrue_rate_dps = [{:?}, {:?}, {:?}]\n",
            truth[0], truth[1], truth[2]
        ));
    }
    let m = d.file("campaign.toml", manifest.as_bytes());
    let cal = d.0.join("cal.json");
    // the lab procedure's own steps run on it; the joint fit recovers the truth (the lab
    // procedure's Bias(T) is B/S, off by B·(1 − 1/S))
    let o = gyrocal(&[
        "fit",
        p(&m),
        "--out",
        p(&d.0.join("lab.json")),
        "--method",
        "lab",
    ]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let o = gyrocal(&["fit", p(&m), "--out", p(&cal)]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let c: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&cal).unwrap()).unwrap();
    let truth = gyrocal_sim::Thermal::default().to_model().unwrap();
    for (axis, name) in ["x", "y", "z"].iter().enumerate() {
        let coef = |key: &str| -> Vec<f64> {
            c["axes"][name][key]
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_f64().unwrap())
                .collect()
        };
        let (s, b) = (coef("sensitivity"), coef("bias_dps"));
        for t in [-10.0, 25.0, 40.0] {
            let eval = |c: &[f64]| c.iter().rev().fold(0.0, |acc, k| acc * t + k);
            let ds = eval(&s) - truth[axis].sensitivity.eval(t);
            let db = eval(&b) - truth[axis].bias_dps.eval(t);
            assert!(ds.abs() < 0.002, "{name} at {t} degC: S off by {ds}");
            assert!(db.abs() < 0.02, "{name} at {t} degC: B off by {db} deg/s");
        }
    }
    let o = gyrocal(&[
        "report",
        p(&m),
        "--cal",
        p(&cal),
        "--out",
        p(&d.0.join("report")),
        "--no-png",
    ]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert!(d.0.join("report/report.html").is_file());
}

#[test]
fn emulator_motion_and_temperature_options_are_checked() {
    let o = gyrocal(&["emulate", "--pattern", "counter", "--temp-c", "40"]);
    assert_bad(&o, &["--pattern sim"]);
    let o = gyrocal(&["emulate", "--temp-c", "120"]);
    assert_usage(&o, &["--temp-c", "-40..85"]);
    assert_eq!(
        gyrocal(&["emulate", "--rotate", "w", "--rate-dps", "1"]).code,
        2
    );
    assert_eq!(gyrocal(&["emulate", "--rotate", "x"]).code, 2);
}

#[test]
fn a_logged_capture_prints_progress_lines() {
    let d = TempDir::new("cap-progress");
    let emu = Emulator::start(&["--rate-hz", "100"]);
    let out = d.0.join("p.csv");
    let o = capture(
        &emu.port,
        &out,
        &[
            "--samples",
            "250",
            "--rate-hz",
            "100",
            "--progress-s",
            "0.5",
        ],
    );
    assert_eq!(o.code, 0, "{}", o.stderr);
    let lines = o
        .stderr
        .lines()
        .filter(|l| l.starts_with("gyrocal capture [") && l.contains("samples"))
        .count();
    assert!(lines >= 2, "{}", o.stderr);
    assert_eq!(capture(&emu.port, &out, &["--progress-s", "0"]).code, 2);
}

/// The capture file without the lines that name the port and the start time.
fn data_and_config(path: &std::path::Path) -> String {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .filter(|l| !l.starts_with("# port ") && !l.contains("start_utc"))
        .collect::<Vec<_>>()
        .join("\n")
}

#[test]
fn a_live_capture_writes_the_same_file() {
    let d = TempDir::new("cap-live-same");
    let (a, b) = (d.0.join("plain.csv"), d.0.join("live.csv"));
    // at the board's fastest stream: the view costs no frame
    let args = [
        "--samples",
        "3000",
        "--rate-hz",
        "1000",
        "--progress-s",
        "0.5",
    ];
    let e1 = Emulator::start(&["--pattern", "counter"]);
    let o = capture(&e1.port, &a, &args);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let e2 = Emulator::start(&["--pattern", "counter"]);
    let mut live = args.to_vec();
    live.extend(["--live", "--target", "N=10%"]);
    let o = capture(&e2.port, &b, &live);
    assert_eq!(o.code, 0, "{}", o.stderr);
    // stderr is a pipe here: the view prints plain lines, ending with the last panel
    assert!(
        o.stderr.contains("gyrocal capture: x: N ") && o.stderr.contains("N within 10 %"),
        "{}",
        o.stderr
    );
    assert!(
        o.stderr
            .contains("dropped 0 corrupt frames, 0 sequence gaps"),
        "{}",
        o.stderr
    );
    assert_eq!(rows(&b).len(), 3000);
    assert_eq!(data_and_config(&a), data_and_config(&b));
    // flags that need --live or --target
    assert_eq!(capture(&e2.port, &b, &["--target", "B=20%"]).code, 2);
    assert_eq!(
        capture(&e2.port, &b, &["--live", "--stop-when-met"]).code,
        2
    );
    assert_eq!(
        capture(&e2.port, &b, &["--live", "--target", "B=200%"]).code,
        2
    );
}

/// The N of axis x and its standard error on a panel line `x      0.2313 ± 0.0051 …`, or
/// on a final plain line `gyrocal capture: x: N 0.2313 ± 0.0051 deg/sqrt(h) …`.
fn n_on(text: &str, prefix: &str) -> Option<(f64, f64)> {
    let rest = text
        .lines()
        .find_map(|l| l.trim_start().strip_prefix(prefix))?;
    let w: Vec<&str> = rest.split_whitespace().collect();
    match w.as_slice() {
        [v, "±", se, ..] => Some((v.parse().ok()?, se.parse().ok()?)),
        _ => None,
    }
}

#[test]
fn the_live_panel_in_a_real_terminal_agrees_with_noise_afterwards() {
    if Command::new("tmux").arg("-V").output().is_err() {
        assert!(
            std::env::var_os("GYROCAL_REQUIRE_TMUX").is_none(),
            "GYROCAL_REQUIRE_TMUX is set but tmux is not installed"
        );
        eprintln!("skipped: no tmux");
        return;
    }
    let d = TempDir::new("cap-live-tmux");
    let out = d.0.join("live.csv");
    let emu = Emulator::start(&["--rate-hz", "100", "--seed", "3"]);
    let session = format!("gyrocal-live-{}", std::process::id());
    let cmd = format!(
        "{} capture --port {} --out {} --rate-hz 100 --duration 30 --live --target N=3%; sleep 60",
        env!("CARGO_BIN_EXE_gyrocal"),
        emu.port,
        out.display()
    );
    let tmux = |args: &[&str]| {
        let o = Command::new("tmux").args(args).output().unwrap();
        String::from_utf8_lossy(&o.stdout).into_owned()
    };
    tmux(&[
        "new-session",
        "-d",
        "-s",
        &session,
        "-x",
        "150",
        "-y",
        "45",
        &cmd,
    ]);
    struct Kill(String);
    impl Drop for Kill {
        fn drop(&mut self) {
            let _ = Command::new("tmux")
                .args(["kill-session", "-t", &self.0])
                .output();
        }
    }
    let _kill = Kill(session.clone());
    // the panel while recording
    let t0 = Instant::now();
    let mut screen = String::new();
    while t0.elapsed() < Duration::from_secs(25) {
        std::thread::sleep(Duration::from_millis(500));
        screen = tmux(&["capture-pane", "-p", "-t", &session]);
        if n_on(&screen, "x ").is_some() && screen.contains("within 3 %") {
            break;
        }
    }
    assert!(
        screen.contains("noise terms") && screen.contains("overlapping Allan deviation"),
        "{screen}"
    );
    assert!(
        screen.contains("samples ") && screen.contains("temperature "),
        "{screen}"
    );
    let (n_mid, se_mid) =
        n_on(&screen, "x ").unwrap_or_else(|| panic!("no N for x on the panel:\n{screen}"));
    // the last panel, printed when the capture ends
    let mut last = String::new();
    while t0.elapsed() < Duration::from_secs(50) {
        std::thread::sleep(Duration::from_millis(500));
        last = tmux(&["capture-pane", "-p", "-t", &session, "-S", "-100"]);
        if last.contains("received ") {
            break;
        }
    }
    let (n_end, se_end) =
        n_on(&last, "gyrocal capture: x: N ").unwrap_or_else(|| panic!("no final panel:\n{last}"));
    // gyrocal noise on the same file
    let o = gyrocal(&["noise", p(&out), "--json", "-"]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let v: serde_json::Value = serde_json::from_str(&o.stdout).unwrap();
    let n_file = v["series"][0]["arw_deg_per_sqrt_h"].as_f64().unwrap();
    let se_file = v["series"][0]["arw_deg_per_sqrt_h_stderr"]
        .as_f64()
        .unwrap();
    eprintln!(
        "N on x: panel {n_mid} ± {se_mid} (mid-capture), {n_end} ± {se_end} (last), noise {n_file} ± {se_file}"
    );
    // the live fit (τ from 0.1 s) and the file's (from 0.01 s) agree within their errors
    let agree = |n: f64, se: f64| (n - n_file).abs() < 3.0 * (se * se + se_file * se_file).sqrt();
    assert!(
        agree(n_end, se_end),
        "{n_end} ± {se_end} vs {n_file} ± {se_file}"
    );
    assert!(
        agree(n_mid, se_mid),
        "{n_mid} ± {se_mid} vs {n_file} ± {se_file}"
    );
}
