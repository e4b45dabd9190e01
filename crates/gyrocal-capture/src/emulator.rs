//! `gyrocal emulate`: the board on a pseudo-terminal, speaking the wire protocol.

use crate::port::{open_pty, Port, ReadOutcome};
use gyrocal_board::{Board, BusError, GyroFs, GyroOdr, RawReading, Sensor, DEFAULT_CONFIG};
use gyrocal_proto::{Command, Config, Decoder, Message, MAX_FRAME};
use gyrocal_sim::{quantize_i16, NoiseGen, Rng, SensorConfig};
use iim42652::TEMP_LSB_PER_C_F64 as TEMP_LSB_PER_C;
use std::time::{Duration, Instant};

/// Firmware version the emulator reports (major << 8 | minor).
pub const EMULATOR_FIRMWARE: u16 = 0x0001;

/// The WHO_AM_I the emulated IIM-42652 answers.
pub const WHO_AM_I: u8 = 0x6F;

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

/// The counter pattern's true values at frame `k`: (gx, gy, gz deg/s, temp °C).
pub fn counter_values(k: u32) -> ([f64; 3], f64) {
    let gx = f64::from(k % 1000) * 0.01;
    ([gx, -gx, 0.5], 25.0 + f64::from(k % 100) * 0.01)
}

/// The emulated sensor: the counter pattern, or the simulated IIM-42652 (noise per axis, the
/// temperature model, the platform and the thermometer's noise), read by the board.
struct EmuSensor {
    sim: Option<SimSensor>,
    /// Reads since StartStream (the counter pattern's frame number).
    reads: u32,
    /// Full scale in force, deg/s.
    fs_dps: f64,
    /// Board time of the next read, s.
    now_s: f64,
}

struct SimSensor {
    gens: [NoiseGen; 3],
    thermal: [gyrocal_model::AxisCal; 3],
    true_rate_dps: [f64; 3],
    temp_c: f64,
    ramp_c_per_s: f64,
    rng: Rng,
}

impl Sensor for EmuSensor {
    fn configure(&mut self, fs: GyroFs, _odr: GyroOdr) -> Result<(), BusError> {
        self.fs_dps = f64::from(fs.dps());
        Ok(())
    }

    fn read(&mut self) -> Result<RawReading, BusError> {
        let (rates, temp) = match &mut self.sim {
            None => counter_values(self.reads),
            Some(sim) => {
                // the die temperature now; the reading carries the thermometer's noise
                let die_c = sim.temp_c + sim.ramp_c_per_s * self.now_s;
                let t = die_c + 0.05 * sim.rng.normal();
                let mut r = [0.0; 3];
                for (a, out) in r.iter_mut().enumerate() {
                    *out = sim.thermal[a].predict_measured(sim.true_rate_dps[a], die_c)
                        + sim.gens[a].next_dps();
                }
                (r, t)
            }
        };
        self.reads = self.reads.wrapping_add(1);
        // a saturated reading stops at ±32767: 0x8000 is the sensor's invalid marker
        let counts = |v: f64| quantize_i16(v).max(-32767);
        Ok(RawReading {
            gyro: rates.map(|v| counts(v * 32768.0 / self.fs_dps)),
            temp: quantize_i16((temp - 25.0) * TEMP_LSB_PER_C),
        })
    }
}

impl EmuSensor {
    /// The noise is made for the rate the samples come at: white noise per sample is
    /// N·√rate, so a generator built for another rate would give the wrong N.
    fn noise_for_rate(&mut self, rate_hz: f64) {
        if let Some(sim) = &mut self.sim {
            sim.gens = noise_gens(rate_hz, &mut sim.rng);
        }
    }
}

/// The simulated IIM-42652's noise per axis for samples at `rate_hz`, each axis its own
/// stream forked from `rng`.
fn noise_gens(rate_hz: f64, rng: &mut Rng) -> [NoiseGen; 3] {
    let noise = SensorConfig::default().noise;
    [0u64, 1, 2].map(|a| NoiseGen::new(&noise, rate_hz, 86_400.0, rng.fork(a)))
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
        stream_rate_hz: opts.rate_hz.max(1),
        ..DEFAULT_CONFIG
    };
    let mut board =
        Board::new(default_cfg, EMULATOR_FIRMWARE, WHO_AM_I, true, None).ok_or_else(|| {
            std::io::Error::other("the default configuration is out of the board's limits")
        })?;
    let mut sensor = EmuSensor {
        sim: match opts.pattern {
            Pattern::Counter => None,
            Pattern::Simulated => {
                let mut r = Rng::new(opts.seed);
                let cfg = SensorConfig::default();
                let gens = noise_gens(f64::from(default_cfg.stream_rate_hz), &mut r);
                let thermal = cfg.thermal.to_model().map_err(std::io::Error::other)?;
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
        reads: 0,
        fs_dps: f64::from(default_cfg.fs.dps()),
        now_s: 0.0,
    };
    let board_us = |at: Instant| at.saturating_duration_since(t0).as_micros() as u64;
    let mut decoder = Decoder::new();
    let mut buf = [0u8; 256];
    loop {
        let wait_us = board.next_due_us().saturating_sub(board_us(Instant::now()));
        let timeout = if board.streaming() {
            (wait_us / 1000).min(50) as i32
        } else {
            50
        };
        match port.read(&mut buf, timeout)? {
            ReadOutcome::Data(n) => {
                for &b in &buf[..n] {
                    if let Some(Ok(p)) = decoder.push(b) {
                        let cmd = Command::parse(&p);
                        let rate = board.config().stream_rate_hz;
                        sensor.now_s = t0.elapsed().as_secs_f64();
                        let reply =
                            board.handle(p.kind, cmd, &mut sensor, board_us(Instant::now()));
                        send(&mut port, &reply, &mut rng, 0.0);
                        if board.config().stream_rate_hz != rate {
                            sensor.noise_for_rate(f64::from(board.config().stream_rate_hz));
                        }
                        if cmd == Ok(Command::StartStream) {
                            sensor.reads = 0;
                        }
                    }
                }
            }
            ReadOutcome::Timeout => {}
            // no reader on the slave side yet (or it closed): keep serving
            ReadOutcome::Gone => std::thread::sleep(Duration::from_millis(20)),
        }
        // the slots due now, on the firmware's schedule; a few at a time, so commands
        // are still read while catching up
        for _ in 0..64 {
            let Some(tick) = board.due(board_us(Instant::now())) else {
                break;
            };
            // sampled at its slot's instant, as a sensor's ODR clock would
            sensor.now_s = tick.at_us as f64 * 1e-6;
            if let Some(s) = board.sample(&mut sensor, tick.at_us, tick.overrun()) {
                send(&mut port, &Message::Sample(s), &mut rng, opts.corrupt_rate);
            }
        }
    }
}
