//! `gyrocal capture`: records a session from the board, losing nothing it received.
//!
//! Rows are handed to the kernel (`write(2)`) as soon as the read that brought them is
//! decoded — at most one port read (≤ 100 ms) after they arrive — and the file is
//! `fsync`ed every second, so after SIGKILL every complete row is in the file and a reader
//! skips at most one partial last line. Frames failing the CRC are dropped and counted;
//! sequence gaps are counted. A vanished port (cable pulled, board reset) ends the capture
//! with an error naming it, every row kept; `reconnect` waits for it and continues.

use crate::port::{Port, ReadOutcome};
use gyrocal_proto::{
    flags, kind, temp_c_from_raw, Command, Config, Decoder, Message, Sample, MAX_FRAME,
};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

/// Capture options.
#[derive(Clone, Debug)]
pub struct CaptureOptions {
    /// Serial device or PTY.
    pub port: PathBuf,
    /// Output session CSV.
    pub out: PathBuf,
    /// Stop after this many samples.
    pub samples: Option<u64>,
    /// Stop after this many seconds (board time).
    pub duration_s: Option<f64>,
    /// Baud rate (ignored by PTYs).
    pub baud: u32,
    /// Board configuration to set.
    pub config: Config,
    /// Wait for a vanished port and continue the same file.
    pub reconnect: bool,
    /// Overwrite an existing output file.
    pub force: bool,
    /// Progress on stderr.
    pub progress: Progress,
    /// gyrocal version for the metadata.
    pub version: String,
}

/// What happened.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Summary {
    /// Samples received and written.
    pub written: u64,
    /// Frames rejected (CRC, framing).
    pub dropped: u64,
    /// Sequence gaps seen.
    pub gaps: u64,
    /// Samples missing in those gaps.
    pub missing: u64,
    /// Samples flagged invalid by the sensor (written as NaN on that axis).
    pub invalid: u64,
    /// Reconnections.
    pub reconnects: u32,
    /// Board seconds covered.
    pub duration_s: f64,
}

impl Summary {
    /// One line for stderr.
    pub fn line(&self) -> String {
        format!(
            "received {} samples ({:.1} s), dropped {} corrupt frames, {} sequence gaps ({} samples missing), {} invalid samples, {} reconnects",
            self.written, self.duration_s, self.dropped, self.gaps, self.missing, self.invalid, self.reconnects
        )
    }
}

/// A failed capture: what went wrong, and what was saved before.
#[derive(Debug)]
pub struct CaptureError {
    /// What went wrong (boxed: a link error carries the frame it met).
    pub failure: Box<CaptureFailure>,
    /// Rows kept.
    pub summary: Summary,
}

/// What ended a capture early.
#[derive(Debug)]
#[non_exhaustive]
pub enum CaptureFailure {
    /// The output file exists and overwriting was not asked for.
    Exists {
        /// The output file.
        out: PathBuf,
    },
    /// The link to the board failed: opening the port, a command, or reading it.
    Link {
        /// The port.
        port: String,
        /// How it failed.
        error: LinkError,
    },
    /// The output file could not be created or written.
    File {
        /// The output file.
        out: PathBuf,
        /// The system's reason.
        error: std::io::Error,
    },
    /// The port vanished or went silent and reconnecting was not asked for; every row
    /// received is in `out`.
    PortLost {
        /// The port.
        port: String,
        /// Whether it vanished (cable pulled, board reset) rather than went silent.
        vanished: bool,
        /// Samples written before.
        written: u64,
        /// The output file.
        out: PathBuf,
    },
}

impl std::fmt::Display for CaptureFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            CaptureFailure::Exists { out } => write!(
                f,
                "{}: exists; choose another name or allow overwriting",
                out.display()
            ),
            CaptureFailure::Link { port, error } => write!(f, "{port}: {error}"),
            CaptureFailure::File { out, error } => write!(f, "{}: {error}", out.display()),
            CaptureFailure::PortLost {
                port,
                vanished,
                written,
                out,
            } => write!(
                f,
                "{port}: the port {} after {written} samples; {} keeps every row received",
                if *vanished {
                    "vanished (cable pulled or board reset?)"
                } else {
                    "sent nothing for 3 s"
                },
                out.display()
            ),
        }
    }
}

impl std::fmt::Display for CaptureError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        self.failure.fmt(f)
    }
}

impl std::error::Error for CaptureError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match &*self.failure {
            CaptureFailure::Link { error, .. } => Some(error),
            CaptureFailure::File { error, .. } => Some(error),
            _ => None,
        }
    }
}

/// Why the link to the board failed (opening it, or a request on it).
#[derive(Debug)]
pub enum LinkError {
    /// The port would not open.
    Open(std::io::Error),
    /// Writing a command failed.
    Write(std::io::Error),
    /// Reading failed.
    Read(std::io::Error),
    /// The port closed (the cable was pulled, the board reset).
    Closed,
    /// No answer to a command after 3 tries of 1 s.
    NoAnswer(Command),
    /// An answer to Ping that is not a Pong.
    NotPong(Message),
    /// The board did not take the configuration.
    Refused {
        /// The configuration sent.
        config: String,
        /// The answer.
        answer: Message,
    },
}

impl std::fmt::Display for LinkError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            LinkError::Open(e) => write!(f, "cannot open: {e}"),
            LinkError::Write(e) => write!(f, "cannot write: {e}"),
            LinkError::Read(e) => write!(f, "cannot read: {e}"),
            LinkError::Closed => f.write_str("the port closed"),
            LinkError::NoAnswer(c) => write!(
                f,
                "no answer from the board to {c:?} (3 tries, 1 s each): is it powered, flashed with the gyrocal firmware, and is this its port?"
            ),
            LinkError::NotPong(m) => write!(f, "unexpected answer to Ping: {m:?}"),
            LinkError::Refused { config, answer } => {
                write!(f, "the board refused the configuration {config}: {answer:?}")
            }
        }
    }
}

impl std::error::Error for LinkError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            LinkError::Open(e) | LinkError::Write(e) | LinkError::Read(e) => Some(e),
            _ => None,
        }
    }
}

/// How a capture shows its progress on stderr.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Progress {
    /// Nothing.
    Off,
    /// One line rewritten twice a second (a terminal).
    Terminal,
    /// A line at this interval (a log file, a pipe).
    Log(Duration),
}

impl Progress {
    fn every(self) -> Option<Duration> {
        match self {
            Progress::Off => None,
            Progress::Terminal => Some(Duration::from_millis(500)),
            Progress::Log(d) => Some(d),
        }
    }
}

/// Ctrl-C and SIGTERM set a flag the capture loop checks (it then stops the board, syncs
/// and summarizes). Returns the flag. On Windows Ctrl-C ends the process; the file, synced
/// every second, keeps every complete row.
pub fn install_stop_signals() -> std::sync::Arc<AtomicBool> {
    let stop = std::sync::Arc::new(AtomicBool::new(false));
    #[cfg(unix)]
    for signal in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        // a failed registration leaves that signal's default: it ends the process, and the
        // file keeps every complete row
        let _ = signal_hook::flag::register(signal, stop.clone());
    }
    stop
}

/// UTC date-time of a Unix time, ISO 8601 (civil-from-days, Howard Hinnant).
pub fn utc_iso8601(unix_s: u64) -> String {
    let days = (unix_s / 86_400) as i64;
    let sod = unix_s % 86_400;
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!(
        "{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}Z",
        sod / 3600,
        sod / 60 % 60,
        sod % 60
    )
}

struct Link {
    port: Port,
    decoder: Decoder,
    pending: Vec<Sample>,
    dropped: u64,
    firmware: u16,
}

fn fail(failure: CaptureFailure, summary: &Summary) -> CaptureError {
    CaptureError {
        failure: Box::new(failure),
        summary: summary.clone(),
    }
}

impl Link {
    fn send(&mut self, c: &Command) -> std::io::Result<()> {
        let mut buf = [0u8; MAX_FRAME];
        let n = c.encode(&mut buf);
        self.port.write_all(&buf[..n])
    }

    /// Reads for up to `ms`; samples go to `pending`, other messages are returned.
    fn pump(&mut self, ms: i32) -> std::io::Result<(Vec<Message>, bool, bool)> {
        let mut buf = [0u8; 4096];
        let mut msgs = Vec::new();
        match self.port.read(&mut buf, ms)? {
            ReadOutcome::Data(n) => {
                for &b in &buf[..n] {
                    match self.decoder.push(b) {
                        Some(Ok(p)) => match Message::parse(&p) {
                            Ok(Message::Sample(s)) => self.pending.push(s),
                            Ok(m) => msgs.push(m),
                            Err(_) => self.dropped += 1,
                        },
                        Some(Err(_)) => self.dropped += 1,
                        None => {}
                    }
                }
                Ok((msgs, true, false))
            }
            ReadOutcome::Timeout => Ok((msgs, false, false)),
            ReadOutcome::Gone => Ok((msgs, false, true)),
        }
    }

    /// Sends `c` until `want` answers (3 tries, 1 s each).
    fn request(
        &mut self,
        c: Command,
        want: impl Fn(&Message) -> bool,
    ) -> Result<Message, LinkError> {
        for _ in 0..3 {
            self.send(&c).map_err(LinkError::Write)?;
            let t = Instant::now();
            while t.elapsed() < Duration::from_secs(1) {
                let (msgs, _, gone) = self.pump(100).map_err(LinkError::Read)?;
                if gone {
                    return Err(LinkError::Closed);
                }
                if let Some(m) = msgs
                    .into_iter()
                    .find(|m| want(m) || matches!(m, Message::Nak { .. }))
                {
                    return Ok(m);
                }
            }
        }
        Err(LinkError::NoAnswer(c))
    }

    fn open(path: &Path, opts: &CaptureOptions) -> Result<Link, LinkError> {
        let port = Port::open(path, opts.baud).map_err(LinkError::Open)?;
        let mut l = Link {
            port,
            decoder: Decoder::new(),
            pending: Vec::new(),
            dropped: 0,
            firmware: 0,
        };
        match l.request(Command::Ping, |m| matches!(m, Message::Pong { .. }))? {
            Message::Pong { firmware, .. } => l.firmware = firmware,
            m => return Err(LinkError::NotPong(m)),
        }
        match l.request(
            Command::Configure(opts.config),
            |m| matches!(m, Message::Ack { command } if *command == kind::CONFIGURE),
        )? {
            Message::Ack { .. } => {}
            m => {
                return Err(LinkError::Refused {
                    config: format!("{:?}", opts.config),
                    answer: m,
                })
            }
        }
        // samples arriving with the Ack are the stream's first: they stay in `pending`
        l.request(
            Command::StartStream,
            |m| matches!(m, Message::Ack { command } if *command == kind::START),
        )?;
        Ok(l)
    }
}

/// What a capture tells a watcher (the live view) while it records. It runs in the
/// capture's own loop, so it must be quick; the file is written the same with or without
/// one.
pub trait Observer {
    /// A row written to the file: its time (s), rates (deg/s, NaN where the sensor marked
    /// the sample invalid) and temperature (°C).
    fn sample(&mut self, time_s: f64, rate_dps: [f64; 3], temp_c: f64);
    /// About once a second, the capture so far; `true` ends the capture here, the file
    /// complete (as at `--samples` or `--duration`).
    fn tick(&mut self, summary: &Summary) -> bool;
}

/// Runs a capture until the sample count or duration is reached or `stop` is set.
pub fn capture(opts: &CaptureOptions, stop: &AtomicBool) -> Result<Summary, CaptureError> {
    capture_observed(opts, stop, None)
}

/// [`capture`] with an [`Observer`] told of every row and ticked once a second.
pub fn capture_observed(
    opts: &CaptureOptions,
    stop: &AtomicBool,
    mut observer: Option<&mut dyn Observer>,
) -> Result<Summary, CaptureError> {
    let mut sum = Summary::default();
    let port_name = opts.port.display().to_string();
    let link_failure = |error: LinkError| CaptureFailure::Link {
        port: opts.port.display().to_string(),
        error,
    };
    let file_failure = |error: std::io::Error| CaptureFailure::File {
        out: opts.out.clone(),
        error,
    };
    if opts.out.exists() && !opts.force {
        return Err(fail(
            CaptureFailure::Exists {
                out: opts.out.clone(),
            },
            &sum,
        ));
    }
    let mut link = Link::open(&opts.port, opts).map_err(|error| fail(link_failure(error), &sum))?;
    let mut file =
        gyrocal_io::create_file(&opts.out).map_err(|error| fail(file_failure(error), &sum))?;
    let now = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    let c = opts.config;
    let format = gyrocal_io::SessionFormat::contract(6);
    let header = format.header(&[
        format!("gyrocal {} capture", opts.version),
        format!("port {port_name} baud {}", opts.baud),
        format!(
            "board firmware {}.{} protocol {}",
            link.firmware >> 8,
            link.firmware & 0xFF,
            gyrocal_proto::PROTOCOL_VERSION
        ),
        format!(
            "config fs_sel {} (+/-{} deg/s) odr_sel 0x{:02X} stream_rate_hz {} window_samples {}",
            c.fs.code(),
            c.fs.dps(),
            c.odr.code(),
            c.stream_rate_hz,
            c.window_samples
        ),
        format!("start_utc {} (unix {now})", utc_iso8601(now)),
    ]);
    let io = |e: std::io::Error, s: &Summary| {
        let error = std::io::Error::new(e.kind(), format!("cannot write: {e}"));
        fail(file_failure(error), s)
    };
    file.write_all(header.as_bytes()).map_err(|e| io(e, &sum))?;
    file.sync_data().map_err(|e| io(e, &sum))?;

    let mut last_seq: Option<u32> = None;
    let mut t_base = 0.0f64; // time_s offset after a board restart
    let mut first_us: Option<u64> = None;
    let mut last_t = f64::NEG_INFINITY;
    let mut last_sync = Instant::now();
    let mut last_data = Instant::now();
    let mut last_progress = Instant::now();
    let mut observer_done = false;
    let mut last_temp = f64::NAN;
    let started = Instant::now();
    let period = 1.0 / f64::from(c.stream_rate_hz.max(1));
    let done = |s: &Summary| {
        opts.samples.is_some_and(|n| s.written >= n)
            || opts.duration_s.is_some_and(|d| s.duration_s >= d)
    };
    let mut rows = String::new();
    loop {
        if stop.load(Ordering::SeqCst) || done(&sum) || observer_done {
            let _ = link.send(&Command::Stop);
            break;
        }
        let (_, got, gone) = link
            .pump(100)
            .map_err(|e| fail(link_failure(LinkError::Read(e)), &sum))?;
        sum.dropped = link.dropped;
        for s in link.pending.drain(..) {
            if done(&sum) {
                break;
            }
            if let Some(prev) = last_seq {
                let expect = prev.wrapping_add(1);
                if s.seq != expect {
                    if s.seq > expect {
                        sum.gaps += 1;
                        sum.missing += u64::from(s.seq - expect);
                    } else {
                        // the board restarted its stream: keep time increasing
                        t_base = last_t + period;
                        first_us = None;
                    }
                }
            }
            last_seq = Some(s.seq);
            let f0 = *first_us.get_or_insert(s.board_time_us);
            let mut t = t_base + s.board_time_us.saturating_sub(f0) as f64 * 1e-6;
            if t <= last_t {
                t = last_t + 1e-6;
            }
            last_t = t;
            let invalid = s.flags & flags::INVALID != 0;
            sum.invalid += u64::from(invalid);
            let v = |a: usize| {
                if invalid && s.gyro_raw[a] == i16::MIN {
                    f64::NAN
                } else {
                    f64::from(s.rate_dps[a])
                }
            };
            let temp = f64::from(temp_c_from_raw(s.temp_raw));
            last_temp = temp;
            format.push_row(
                &mut rows,
                u64::from(s.seq),
                t,
                &[v(0), v(1), v(2)],
                Some(temp),
            );
            sum.written += 1;
            sum.duration_s = t;
            if let Some(o) = observer.as_mut() {
                o.sample(t, [v(0), v(1), v(2)], temp);
            }
        }
        if !rows.is_empty() {
            file.write_all(rows.as_bytes()).map_err(|e| io(e, &sum))?;
            rows.clear();
        }
        if last_sync.elapsed() >= Duration::from_secs(1) {
            file.sync_data().map_err(|e| io(e, &sum))?;
            last_sync = Instant::now();
            // the observer's second: what it shows is on disk
            if let Some(o) = observer.as_mut() {
                observer_done = o.tick(&sum);
            }
        }
        if got {
            last_data = Instant::now();
        }
        let silent = last_data.elapsed() > Duration::from_secs(3);
        if gone || silent || !opts.port.exists() {
            let _ = file.sync_data();
            let vanished = gone || !opts.port.exists();
            let why = if vanished {
                "vanished (cable pulled or board reset?)"
            } else {
                "sent nothing for 3 s"
            };
            if !opts.reconnect {
                return Err(fail(
                    CaptureFailure::PortLost {
                        port: port_name,
                        vanished,
                        written: sum.written,
                        out: opts.out.clone(),
                    },
                    &sum,
                ));
            }
            if opts.progress != Progress::Off {
                eprintln!("\ngyrocal: {port_name} {why}; waiting to reconnect (Ctrl-C to finish)");
            }
            loop {
                if stop.load(Ordering::SeqCst) {
                    break;
                }
                std::thread::sleep(Duration::from_millis(500));
                if let Ok(l) = Link::open(&opts.port, opts) {
                    link = l;
                    sum.reconnects += 1;
                    last_data = Instant::now();
                    break;
                }
            }
        }
        if let Some(every) = opts.progress.every() {
            if last_progress.elapsed() >= every {
                let secs = started.elapsed().as_secs_f64();
                let rate = sum.written as f64 / secs.max(1e-3);
                let total = opts.samples.map_or(String::new(), |n| format!("/{n}"));
                let line = format!(
                    "{}{total} samples  {rate:.1} Hz  {last_temp:.2} degC  dropped {}  gaps {}",
                    sum.written, sum.dropped, sum.gaps
                );
                if opts.progress == Progress::Terminal {
                    eprint!("\r{line}   ");
                } else {
                    eprintln!("gyrocal capture [{secs:7.1} s] {line}");
                }
                last_progress = Instant::now();
            }
        }
    }
    file.sync_data().map_err(|e| io(e, &sum))?;
    if opts.progress == Progress::Terminal {
        eprintln!();
    }
    Ok(sum)
}
