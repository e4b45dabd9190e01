//! `gyrocal emulate` and `gyrocal capture`.

use anyhow::{bail, Result};
use clap::{Args, ValueEnum};
#[cfg(unix)]
use gyrocal_capture::emulator::{self, EmulatorOptions, Pattern};
use gyrocal_capture::{install_stop_signals, CaptureOptions};
use gyrocal_proto::Config;
use std::io::IsTerminal;
use std::path::PathBuf;

#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum PatternArg {
    /// gx = (k mod 1000)*0.01, gy = -gx, gz = 0.5 deg/s, temp = 25 + (k mod 100)*0.01 degC.
    Counter,
    /// The simulated IIM-42652 (at rest at 25 degC unless --rotate, --temp-c).
    Sim,
}

/// A board emulator on a pseudo-terminal (prints the PTY path first, serves until killed).
#[derive(Args, Debug)]
#[command(
    after_help = "Examples:\n  gyrocal emulate --pattern counter --rate-hz 100 > port.txt &\n  gyrocal capture --port $(head -1 port.txt) --out test.csv --samples 1000\n  # 2 % of frames damaged on the wire\n  gyrocal emulate --corrupt-rate 0.02 --seed 4\n  # the lab procedure's sessions: 13.6 deg/s about x at 40 degC; a freezer warm-up\n  gyrocal emulate --rotate x --rate-dps 13.6 --temp-c 40\n  gyrocal emulate --temp-c -16 --temp-ramp-c-per-min 0.5\n\nThe first stdout line is the PTY path. Speaks the board's wire protocol (COBS frames with\nCRC-32): Ping, Configure, StartStream, Stop, ReadOnce, Status."
)]
pub struct EmulateArgs {
    /// Values the emulated sensor reports.
    #[arg(long, value_enum, default_value = "sim")]
    pub pattern: PatternArg,
    /// Default stream rate, Hz (capture's Configure sets it).
    #[arg(long, default_value_t = 10, allow_hyphen_values = true, value_parser = crate::units::parse_stream_rate_hz)]
    pub rate_hz: u16,
    /// Fraction of frames corrupted on the wire (0..1).
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true, value_parser = crate::units::parse_fraction)]
    pub corrupt_rate: f64,
    /// Random seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Turn about this axis (x, y or z) at --rate-dps: a rotation session on the rate table.
    #[arg(long, value_name = "AXIS", value_parser = ["x", "y", "z"], requires = "rate_dps")]
    pub rotate: Option<String>,
    /// The platform's rate with --rotate, deg/s (the lab procedure: 13.6).
    #[arg(
        long,
        value_name = "DPS",
        requires = "rotate",
        allow_hyphen_values = true
    )]
    pub rate_dps: Option<f64>,
    /// The sensor's temperature, degC (the simulated IIM-42652's bias and sensitivity follow
    /// it).
    #[arg(
        long,
        value_name = "DEGC",
        default_value_t = 25.0,
        allow_hyphen_values = true,
        value_parser = crate::units::parse_operating_temp_c
    )]
    pub temp_c: f64,
    /// A temperature ramp from --temp-c, degC per minute (a warm-up or a cool-down).
    #[arg(
        long,
        value_name = "DEGC_PER_MIN",
        default_value_t = 0.0,
        allow_hyphen_values = true
    )]
    pub temp_ramp_c_per_min: f64,
}

pub fn run_emulate(a: EmulateArgs) -> Result<()> {
    let moved = a.rotate.is_some() || a.temp_c != 25.0 || a.temp_ramp_c_per_min != 0.0;
    if moved && matches!(a.pattern, PatternArg::Counter) {
        bail!("--rotate, --temp-c and --temp-ramp-c-per-min go with --pattern sim (the counter pattern is fixed)");
    }
    for (what, v) in [
        ("--rate-dps", a.rate_dps.unwrap_or(0.0)),
        ("--temp-c", a.temp_c),
        ("--temp-ramp-c-per-min", a.temp_ramp_c_per_min),
    ] {
        if !v.is_finite() {
            bail!("{what} must be a finite number, got {v}");
        }
    }
    serve(a)
}

/// Serves the board on a pseudo-terminal.
#[cfg(unix)]
fn serve(a: EmulateArgs) -> Result<()> {
    let opts = EmulatorOptions {
        pattern: match a.pattern {
            PatternArg::Counter => Pattern::Counter,
            PatternArg::Sim => Pattern::Simulated,
        },
        rate_hz: a.rate_hz,
        corrupt_rate: a.corrupt_rate,
        seed: a.seed,
        rotation: a.rotate.as_deref().map(|axis| {
            (
                ["x", "y", "z"].iter().position(|n| *n == axis).unwrap_or(0),
                a.rate_dps.unwrap_or(0.0),
            )
        }),
        temp_c: a.temp_c,
        temp_ramp_c_per_min: a.temp_ramp_c_per_min,
    };
    emulator::run(&opts, |path| {
        use std::io::Write;
        let mut out = std::io::stdout();
        let _ = writeln!(out, "{path}");
        let _ = out.flush();
        eprintln!("gyrocal: emulating the board on {path} (Ctrl-C or kill to stop)");
    })?;
    Ok(())
}

/// The emulator needs a pseudo-terminal.
#[cfg(not(unix))]
fn serve(_: EmulateArgs) -> Result<()> {
    bail!("gyrocal emulate serves a pseudo-terminal, which Windows does not have: run it on Linux or macOS (or WSL); capture, and every other command, work here")
}

/// Record a session from the board over its serial port (crash-safe session CSV).
#[derive(Args, Debug)]
#[command(
    after_help = "Examples:\n  gyrocal capture --port /dev/ttyACM0 --out static_25c.csv --duration 600 --rate-hz 10\n  gyrocal capture --port /dev/ttyACM0 --out long.csv --duration 14400 --rate-hz 100 --reconnect\n\nRows seq,time_s,gx_dps,gy_dps,gz_dps,temp_c with # metadata; every received row is written at\nonce and the file synced each second, so a crash or pulled cable loses nothing received.\nCorrupt frames are dropped and counted; sequence gaps reported. Ctrl-C finishes cleanly.\n\n  gyrocal capture --port /dev/ttyACM0 --out long.csv --rate-hz 100 --live --target B=20% --stop-when-met\nshows the running Allan deviation, N and B as the log grows, and ends the capture when B is\nknown within 20 %."
)]
pub struct CaptureArgs {
    /// Serial port (e.g. /dev/ttyACM0) or PTY.
    #[arg(long, value_name = "PATH")]
    pub port: PathBuf,
    /// Output session CSV.
    #[arg(long, value_name = "FILE.csv")]
    pub out: PathBuf,
    /// Stop after N samples.
    #[arg(long, conflicts_with = "duration")]
    pub samples: Option<u64>,
    /// Stop after S seconds.
    #[arg(long, value_name = "S", visible_alias = "duration-s", allow_hyphen_values = true, value_parser = crate::units::parse_positive_s)]
    pub duration: Option<f64>,
    /// Baud rate.
    #[arg(long, default_value_t = 115_200)]
    pub baud: u32,
    /// Stream rate, Hz.
    #[arg(long, default_value_t = 10, allow_hyphen_values = true, value_parser = crate::units::parse_stream_rate_hz)]
    pub rate_hz: u16,
    /// Gyro full scale, +/- deg/s (2000, 1000, 500, 250, 125, 62.5, 31.25, 15.625).
    #[arg(long, default_value = "250", visible_alias = "full-scale-dps", allow_hyphen_values = true, value_parser = crate::units::parse_full_scale_dps)]
    pub fs_dps: iim42652::GyroFs,
    /// Averaging window on the board, samples (1 = raw samples).
    #[arg(long, default_value_t = 1, allow_hyphen_values = true, value_parser = crate::units::parse_board_window)]
    pub window: u16,
    /// Wait for a vanished port and continue the same file.
    #[arg(long)]
    pub reconnect: bool,
    /// Overwrite the output file if it exists.
    #[arg(long)]
    pub force: bool,
    /// Seconds between progress lines when stderr is not a terminal (a logged capture);
    /// on a terminal one line is updated twice a second.
    #[arg(long, value_name = "S", default_value_t = 10.0, value_parser = crate::units::parse_seconds)]
    pub progress_s: f64,
    /// A live view while recording (a terminal panel redrawn each second; plain lines
    /// every --progress-s when stderr is not a terminal): time, samples and frames lost,
    /// temperature and drift, the running OADEV at octave tau per axis, N and B fitted to
    /// it, and with --target the time left. The file is the same as without it.
    #[arg(long)]
    pub live: bool,
    /// With --live, a precision to reach, e.g. B=20% (the planner says when it will be).
    #[arg(long = "target", value_name = "TERM=PCT", requires = "live", value_parser = crate::units::parse_target)]
    pub target: Option<(gyrocal_noise::Term, f64)>,
    /// End the capture when --target is met on every axis (the file complete).
    #[arg(long, requires = "target")]
    pub stop_when_met: bool,
}

pub fn run_capture(a: CaptureArgs) -> Result<()> {
    let opts = CaptureOptions {
        port: a.port.clone(),
        out: a.out.clone(),
        samples: a.samples,
        duration_s: a.duration,
        baud: a.baud,
        config: Config {
            fs: a.fs_dps,
            odr: iim42652::GyroOdr::at_least(f32::from(a.rate_hz)),
            stream_rate_hz: a.rate_hz,
            window_samples: a.window,
        },
        reconnect: a.reconnect,
        force: a.force,
        progress: if a.live {
            gyrocal_capture::Progress::Off
        } else if std::io::stderr().is_terminal() {
            gyrocal_capture::Progress::Terminal
        } else {
            gyrocal_capture::Progress::Log(std::time::Duration::from_secs_f64(a.progress_s))
        },
        version: env!("CARGO_PKG_VERSION").to_string(),
    };
    let stop = install_stop_signals();
    let mut view = a.live.then(|| {
        crate::live::LiveView::new(
            f64::from(a.rate_hz),
            a.target
                .map(|(term, relative)| gyrocal_capture::live::Target { term, relative }),
            a.stop_when_met,
            std::time::Duration::from_secs_f64(a.progress_s),
            format!(
                "gyrocal capture --live  {} -> {}",
                a.port.display(),
                a.out.display()
            ),
        )
    });
    let result = gyrocal_capture::capture_observed(
        &opts,
        &stop,
        view.as_mut()
            .map(|v| v as &mut dyn gyrocal_capture::Observer),
    );
    if let Some(v) = view {
        v.finish();
    }
    match result {
        Ok(s) => {
            eprintln!("gyrocal: {}: {}", a.out.display(), s.line());
            Ok(())
        }
        Err(e) => {
            if e.summary.written > 0 || e.summary.dropped > 0 {
                eprintln!("gyrocal: {}: {}", a.out.display(), e.summary.line());
            }
            match *e.failure {
                gyrocal_capture::CaptureFailure::Exists { out } => Err(anyhow::anyhow!(
                    "{}: exists; choose another name or pass --force to overwrite",
                    out.display()
                )),
                f => Err(anyhow::anyhow!(f.to_string())),
            }
        }
    }
}
