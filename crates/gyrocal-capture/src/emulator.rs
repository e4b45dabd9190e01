//! `gyrocal emulate`: the board on a pseudo-terminal, speaking the wire protocol.

use crate::port::{open_pty, Port, ReadOutcome};
use gyrocal_filter::MovingAverage3;
use gyrocal_proto::{
    flags, full_scale_dps, kind, nak, Command, Config, Decoder, Message, Sample, StatusReport,
    MAX_FRAME, PROTOCOL_VERSION,
};
use gyrocal_sim::{quantize_i16, NoiseGen, Rng, SensorConfig, TEMP_LSB_PER_C};
use std::time::{Duration, Instant};

/// Firmware version the emulator reports (major << 8 | minor).
pub const EMULATOR_FIRMWARE: u16 = 0x0001;

/// Largest averaging window the board accepts, samples.
pub const MAX_WINDOW: usize = gyrocal_proto::MAX_WINDOW_SAMPLES;

/// What the emulated sensor reports.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Pattern {
    /// Frame k: gx = (k mod 1000)·0.01 deg/s, gy = −gx, gz = 0.5 deg/s,
    /// temp = 25 + (k mod 100)·0.01 °C, quantized as the sensor would.
    Counter,
    /// The simulator's IIM-42652 with its temperature model, at rest or turning (see
    /// [`EmulatorOptions::rotation`], [`EmulatorOptions::temp_c`]).
    Simulated,
}

/// Emulator options.
#[derive(Clone, Debug)]
pub struct EmulatorOptions {
    /// Values.
    pub pattern: Pattern,
    /// Default stream rate, Hz (a Configure command changes it).
    pub rate_hz: u16,
    /// Fraction of frames corrupted on the wire.
    pub corrupt_rate: f64,
    /// Random seed (noise and corruption).
    pub seed: u64,
    /// A constant rotation: axis (0 x, 1 y, 2 z) and rate, deg/s (simulated pattern).
    pub rotation: Option<(usize, f64)>,
    /// Die temperature when the board starts, °C (simulated pattern).
    pub temp_c: f64,
    /// Temperature change, °C per minute from the start (a ramp; 0: constant).
    pub temp_ramp_c_per_min: f64,
}

impl Default for EmulatorOptions {
    fn default() -> Self {
        EmulatorOptions {
            pattern: Pattern::Simulated,
            rate_hz: 10,
            corrupt_rate: 0.0,
            seed: 1,
            rotation: None,
            temp_c: 25.0,
            temp_ramp_c_per_min: 0.0,
        }
    }
}

/// The simulated sensor: noise per axis, the temperature model, the platform and the
/// thermometer's noise.
struct SimSensor {
    gens: [NoiseGen; 3],
    thermal: [gyrocal_model::AxisCal; 3],
    true_rate_dps: [f64; 3],
    temp_c: f64,
    ramp_c_per_s: f64,
    rng: Rng,
}

/// The counter pattern's true values at frame `k`: (gx, gy, gz deg/s, temp °C).
pub fn counter_values(k: u32) -> ([f64; 3], f64) {
    let gx = f64::from(k % 1000) * 0.01;
    ([gx, -gx, 0.5], 25.0 + f64::from(k % 100) * 0.01)
}

struct Board {
    cfg: Config,
    streaming: bool,
    seq: u32,
    sent: u32,
    filter: MovingAverage3<i16, MAX_WINDOW>,
    sim: Option<SimSensor>,
}

impl Board {
    /// The sample taken at `at` (the sensor's sampling instant, on the board clock `t0`).
    fn sample(&mut self, at: Instant, t0: Instant) -> Sample {
        let fs = f64::from(full_scale_dps(self.cfg.fs_sel).unwrap_or(250.0));
        let (rates, temp) = match &mut self.sim {
            None => counter_values(self.seq),
            Some(sim) => {
                // the die temperature now; the reading carries the thermometer's noise
                let die_c =
                    sim.temp_c + sim.ramp_c_per_s * at.saturating_duration_since(t0).as_secs_f64();
                let t = die_c + 0.05 * sim.rng.normal();
                let mut r = [0.0; 3];
                for (a, out) in r.iter_mut().enumerate() {
                    *out = sim.thermal[a].predict_measured(sim.true_rate_dps[a], die_c)
                        + sim.gens[a].next_dps();
                }
                (r, t)
            }
        };
        let raw = rates.map(|v| quantize_i16(v * 32768.0 / fs));
        let temp_raw = quantize_i16((temp - 25.0) * TEMP_LSB_PER_C);
        let mean = self.filter.push(raw);
        let averaged = self.filter.window() > 1;
        let s = Sample {
            seq: self.seq,
            board_time_us: at.saturating_duration_since(t0).as_micros() as u64,
            gyro_raw: raw,
            temp_raw,
            fs_sel: self.cfg.fs_sel,
            flags: if averaged { flags::AVERAGED } else { 0 },
            rate_dps: mean.map(|m| (m * fs / 32768.0) as f32),
        };
        self.seq = self.seq.wrapping_add(1);
        self.sent = self.sent.wrapping_add(1);
        s
    }

    fn handle(&mut self, c: Command, t0: Instant) -> Message {
        match c {
            Command::Ping => Message::Pong {
                version: PROTOCOL_VERSION,
                firmware: EMULATOR_FIRMWARE,
            },
            Command::Configure(cfg) => {
                let ok = full_scale_dps(cfg.fs_sel).is_some()
                    && matches!(cfg.odr_sel, 0x01..=0x0B | 0x0F)
                    && (1..=gyrocal_proto::MAX_STREAM_RATE_HZ).contains(&cfg.stream_rate_hz)
                    && (1..=MAX_WINDOW as u16).contains(&cfg.window_samples);
                match (ok, MovingAverage3::new(usize::from(cfg.window_samples))) {
                    (true, Ok(f)) => {
                        self.cfg = cfg;
                        self.filter = f;
                        // the noise is made for the rate the samples now come at: white
                        // noise per sample is N·√rate, so a generator built for another
                        // rate would give the wrong N
                        if let Some(sim) = &mut self.sim {
                            let noise = SensorConfig::default().noise;
                            let rate = f64::from(cfg.stream_rate_hz);
                            let rng = &mut sim.rng;
                            sim.gens = [0u64, 1, 2]
                                .map(|a| NoiseGen::new(&noise, rate, 86_400.0, rng.fork(a)));
                        }
                        Message::Ack {
                            command: kind::CONFIGURE,
                        }
                    }
                    _ => Message::Nak {
                        command: kind::CONFIGURE,
                        code: nak::BAD_PARAMETER,
                    },
                }
            }
            Command::StartStream => {
                self.streaming = true;
                self.seq = 0;
                Message::Ack {
                    command: kind::START,
                }
            }
            Command::Stop => {
                self.streaming = false;
                Message::Ack {
                    command: kind::STOP,
                }
            }
            Command::ReadOnce => Message::Sample(self.sample(Instant::now(), t0)),
            Command::Status => Message::Status(StatusReport {
                streaming: self.streaming,
                config: self.cfg,
                who_am_i: 0x6F,
                samples_sent: self.sent,
                bus_errors: 0,
            }),
        }
    }
}

fn send(port: &mut Port, m: &Message, rng: &mut Rng, corrupt_rate: f64) {
    let mut buf = [0u8; MAX_FRAME];
    let n = m.encode(&mut buf);
    if corrupt_rate > 0.0 && rng.uniform() < corrupt_rate {
        let i = (rng.next_u64() % (n as u64 - 1)) as usize;
        buf[i] ^= 1 << (rng.next_u64() % 8);
    }
    // like a UART: if nobody reads, bytes are lost, the board does not stall
    let _ = port.try_write(&buf[..n]);
}

/// Opens a PTY, calls `ready` with its path, and serves until the process is killed.
pub fn run(opts: &EmulatorOptions, ready: impl FnOnce(&str)) -> std::io::Result<()> {
    let (master, _slave_kept_open, path) = open_pty()?;
    let mut port = Port::from_fd(master);
    ready(&path);
    let t0 = Instant::now();
    let mut rng = Rng::new(opts.seed ^ 0x5EED);
    let default_cfg = Config {
        fs_sel: 3,
        odr_sel: 0x08,
        stream_rate_hz: opts.rate_hz.max(1),
        window_samples: 1,
    };
    let mut board = Board {
        cfg: default_cfg,
        streaming: false,
        seq: 0,
        sent: 0,
        filter: MovingAverage3::new(1).map_err(|e| std::io::Error::other(e.to_string()))?,
        sim: match opts.pattern {
            Pattern::Counter => None,
            Pattern::Simulated => {
                let mut r = Rng::new(opts.seed);
                let sensor = SensorConfig::default();
                let rate = f64::from(default_cfg.stream_rate_hz);
                let gens =
                    [0u64, 1, 2].map(|a| NoiseGen::new(&sensor.noise, rate, 86_400.0, r.fork(a)));
                let thermal = sensor.thermal.to_model().map_err(std::io::Error::other)?;
                let mut true_rate_dps = [0.0; 3];
                if let Some((axis, rate_dps)) = opts.rotation {
                    true_rate_dps[axis.min(2)] = rate_dps;
                }
                Some(SimSensor {
                    gens,
                    thermal,
                    true_rate_dps,
                    temp_c: opts.temp_c,
                    ramp_c_per_s: opts.temp_ramp_c_per_min / 60.0,
                    rng: r,
                })
            }
        },
    };
    let mut decoder = Decoder::new();
    let mut buf = [0u8; 256];
    let mut next = Instant::now();
    loop {
        let period = Duration::from_secs_f64(1.0 / f64::from(board.cfg.stream_rate_hz.max(1)));
        let wait = next.saturating_duration_since(Instant::now());
        let timeout = if board.streaming {
            wait.as_millis().min(50) as i32
        } else {
            50
        };
        match port.read(&mut buf, timeout)? {
            ReadOutcome::Data(n) => {
                for &b in &buf[..n] {
                    if let Some(Ok(p)) = decoder.push(b) {
                        if let Ok(c) = Command::parse(&p) {
                            let reply = board.handle(c, t0);
                            send(&mut port, &reply, &mut rng, 0.0);
                            if c == Command::StartStream {
                                next = Instant::now();
                            }
                        }
                    }
                }
            }
            ReadOutcome::Timeout => {}
            // no reader on the slave side yet (or it closed): keep serving
            ReadOutcome::Gone => std::thread::sleep(Duration::from_millis(20)),
        }
        if board.streaming {
            let mut burst = 0;
            while Instant::now() >= next && burst < 64 {
                // stamped at its scheduled instant, as a sensor's ODR clock would
                let s = board.sample(next, t0);
                send(&mut port, &Message::Sample(s), &mut rng, opts.corrupt_rate);
                next += period;
                burst += 1;
            }
            if Instant::now() > next + Duration::from_secs(1) {
                next = Instant::now(); // fell far behind (suspended): do not burst forever
            }
        }
    }
}
