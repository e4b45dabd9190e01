//! # gyrocal-board — the OBC simulator's logic, on the board and on the host
//!
//! The state machine the lab procedure's on-board computer runs: it answers the PC's commands
//! ([`gyrocal_proto::Command`]), checks every setting against the limits the wire protocol
//! shares with capture ([`gyrocal_proto::MAX_STREAM_RATE_HZ`],
//! [`gyrocal_proto::MAX_WINDOW_SAMPLES`]), reads the sensor, averages (the circular queue of
//! [`gyrocal_filter`]), optionally calibrates ([`gyrocal_model`]) and builds the sample frames.
//! The firmware (`firmware/nucleo-l476rg`) drives it with the IIM-42652 driver and a UART;
//! `gyrocal emulate` with a simulated sensor and a pseudo-terminal. Both therefore answer a
//! command script with the same frames; only the clock and the sensor differ.
//!
//! **The stream's schedule** ([`Schedule`]): samples are due on the grid `start + k·period`
//! and stamped with their slot's time. A board that falls behind serves the slots it missed
//! back to back while it is at most [`MAX_LATENESS_US`] late; slots older than that are
//! skipped, their sequence numbers with them (so the PC counts them missing), and the next
//! sample carries [`gyrocal_proto::flags::OVERRUN`]. The firmware and the emulator both
//! stream through it.
//!
//! **Invalid samples.** The IIM-42652 reports 0x8000 on an axis without valid data (after a
//! configuration change, or a sensor fault). Such a sample is not pushed into the average: the
//! frame carries the raw reading, the flag [`gyrocal_proto::flags::INVALID`], and for that
//! axis the average of the valid samples before it (NaN when there are none), so one bad
//! sample does not spoil the next `window − 1` averages.
#![no_std]
#![deny(missing_docs)]

use core::ops::RangeInclusive;
use gyrocal_filter::MovingAverage;
use gyrocal_model::{Calibration, TempRate};
use gyrocal_proto::{
    flags, kind, nak, Command, Config, DecodeError, Message, Sample, StatusReport,
    MAX_STREAM_RATE_HZ, MAX_WINDOW_SAMPLES, PROTOCOL_VERSION,
};
pub use iim42652::{GyroFs, GyroOdr, RawReading, INVALID_SAMPLE};

/// The sensor did not answer on its bus (I2C NACK, a timeout).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BusError;

impl core::fmt::Display for BusError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str("the sensor did not answer on its bus")
    }
}

/// What the board needs from its gyro.
pub trait Sensor {
    /// Sets full scale and output data rate (codes of GYRO_CONFIG0); `Err` on a bus error.
    fn configure(&mut self, fs: GyroFs, odr: GyroOdr) -> Result<(), BusError>;
    /// One reading (gyro and temperature counts); `Err` on a bus error.
    fn read(&mut self) -> Result<RawReading, BusError>;
}

impl<IF: iim42652::Interface> Sensor for iim42652::Iim42652<IF> {
    fn configure(&mut self, fs: GyroFs, odr: GyroOdr) -> Result<(), BusError> {
        self.set_gyro_config(fs, odr).map_err(|_| BusError)
    }
    fn read(&mut self) -> Result<RawReading, BusError> {
        self.read_raw().map_err(|_| BusError)
    }
}

/// The board's state: configuration, stream, counters, the averaging queue.
pub struct Board {
    cfg: Config,
    streaming: bool,
    seq: u32,
    sent: u32,
    bus_errors: u32,
    pending_bus_error: bool,
    sensor_ok: bool,
    who_am_i: u8,
    firmware: u16,
    calibration: Option<Calibration>,
    /// The temperature's rate for a calibration with a hysteresis term, and the time of
    /// the reading before, µs (unused by the filter's first reading).
    temp_rate: Option<(TempRate, u64)>,
    filter: [MovingAverage<i16, MAX_WINDOW_SAMPLES>; 3],
    schedule: Schedule,
}

/// The configuration at power-up: ±250 deg/s, 100 Hz ODR, 10 Hz stream, no averaging (the
/// lab procedure's 10 Hz).
pub const DEFAULT_CONFIG: Config = Config {
    fs: GyroFs::Dps250,
    odr: GyroOdr::Hz100,
    stream_rate_hz: 10,
    window_samples: 1,
};

fn queue(window: u16) -> Option<[MovingAverage<i16, MAX_WINDOW_SAMPLES>; 3]> {
    let f = MovingAverage::new(usize::from(window)).ok()?;
    Some([f.clone(), f.clone(), f])
}

impl Board {
    /// A board reporting `firmware` (major << 8 | minor) and `who_am_i`, with `cfg` applied
    /// (`sensor_ok`: whether the sensor answered its initialization), calibrating samples
    /// with `calibration` if given. `None` if `cfg` is out of the limits ([`valid`]).
    pub fn new(
        cfg: Config,
        firmware: u16,
        who_am_i: u8,
        sensor_ok: bool,
        calibration: Option<Calibration>,
    ) -> Option<Board> {
        let filter = queue(cfg.window_samples).filter(|_| valid(&cfg))?;
        Some(Board {
            cfg,
            streaming: false,
            seq: 0,
            sent: 0,
            bus_errors: 0,
            pending_bus_error: false,
            sensor_ok,
            who_am_i,
            firmware,
            temp_rate: calibration
                .and_then(|c| c.rate_term)
                .map(|r| (TempRate::new(r.window_s), 0)),
            calibration,
            filter,
            schedule: Schedule::starting_at(0),
        })
    }

    /// The configuration in force.
    pub fn config(&self) -> Config {
        self.cfg
    }

    /// Whether samples should be streamed now (StartStream given, the sensor answering).
    pub fn streaming(&self) -> bool {
        self.streaming && self.sensor_ok
    }

    /// Time between streamed samples, µs.
    pub fn period_us(&self) -> u64 {
        1_000_000 / u64::from(self.cfg.stream_rate_hz.max(1))
    }

    /// The slot of the stream due at `now_us` (board clock, µs), if streaming: sample it with
    /// [`Board::sample`] at the tick's time. Skipped slots take their sequence numbers with
    /// them ([`Schedule`]).
    pub fn due(&mut self, now_us: u64) -> Option<Tick> {
        if !self.streaming() {
            return None;
        }
        let tick = self.schedule.poll(now_us, self.period_us())?;
        self.seq = self.seq.wrapping_add(tick.skipped);
        Some(tick)
    }

    /// When the next slot of the stream is due, µs (board clock).
    pub fn next_due_us(&self) -> u64 {
        self.schedule.next_us()
    }

    /// The answer to one decoded command packet (a packet that is no command gets a Nak
    /// `UNKNOWN`, a Configure with a code the sensor does not have a Nak `BAD_PARAMETER`).
    /// `now_us` stamps a ReadOnce sample and starts the stream's [`Schedule`].
    pub fn handle(
        &mut self,
        packet_kind: u8,
        cmd: Result<Command, DecodeError>,
        sensor: &mut impl Sensor,
        now_us: u64,
    ) -> Message {
        let cmd = match cmd {
            Ok(c) => c,
            Err(DecodeError::BadCode(_)) => {
                return Message::Nak {
                    command: packet_kind,
                    code: nak::BAD_PARAMETER,
                }
            }
            Err(_) => {
                return Message::Nak {
                    command: packet_kind,
                    code: nak::UNKNOWN,
                }
            }
        };
        match cmd {
            Command::Ping => Message::Pong {
                version: PROTOCOL_VERSION,
                firmware: self.firmware,
            },
            Command::Configure(c) => {
                let Some(f) = queue(c.window_samples).filter(|_| valid(&c)) else {
                    return Message::Nak {
                        command: kind::CONFIGURE,
                        code: nak::BAD_PARAMETER,
                    };
                };
                if sensor.configure(c.fs, c.odr).is_err() {
                    self.bus_errors = self.bus_errors.wrapping_add(1);
                    return Message::Nak {
                        command: kind::CONFIGURE,
                        code: nak::NO_SENSOR,
                    };
                }
                self.cfg = c;
                self.filter = f;
                self.sensor_ok = true;
                Message::Ack {
                    command: kind::CONFIGURE,
                }
            }
            Command::StartStream => {
                self.streaming = true;
                self.seq = 0;
                self.schedule = Schedule::starting_at(now_us);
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
            Command::ReadOnce => match self.sample(sensor, now_us, false) {
                Some(s) => Message::Sample(s),
                None => Message::Nak {
                    command: kind::READ_ONCE,
                    code: nak::NO_SENSOR,
                },
            },
            Command::Status => Message::Status(StatusReport {
                streaming: self.streaming,
                config: self.cfg,
                who_am_i: self.who_am_i,
                samples_sent: self.sent,
                bus_errors: self.bus_errors,
            }),
        }
    }

    /// Reads, averages and (if configured) calibrates one sample stamped `t_us`; `overrun`:
    /// the board fell behind its schedule before it. `None` on a bus error (counted, and
    /// flagged on the next sample).
    pub fn sample(&mut self, sensor: &mut impl Sensor, t_us: u64, overrun: bool) -> Option<Sample> {
        let Ok(raw) = sensor.read() else {
            self.bus_errors = self.bus_errors.wrapping_add(1);
            self.pending_bus_error = true;
            return None;
        };
        let fs = f64::from(self.cfg.fs.dps());
        let mut invalid = false;
        let mut mean = [f64::NAN; 3];
        for (a, m) in mean.iter_mut().enumerate() {
            let f = &mut self.filter[a];
            *m = if raw.gyro[a] == INVALID_SAMPLE {
                invalid = true;
                f.mean().unwrap_or(f64::NAN)
            } else {
                f.push(raw.gyro[a])
            };
        }
        let mut rate = mean.map(|m| m * fs / 32768.0);
        let mut fl = 0;
        if self.cfg.window_samples > 1 {
            fl |= flags::AVERAGED;
        }
        if let Some(cal) = &self.calibration {
            let temp_c = f64::from(gyrocal_proto::temp_c_from_raw(raw.temp));
            // the hysteresis term's temperature rate, over every reading in order
            let temp_rate = match &mut self.temp_rate {
                Some((f, last_us)) => {
                    let dt_s = t_us.saturating_sub(*last_us) as f64 * 1e-6;
                    *last_us = t_us;
                    f.update(temp_c, dt_s)
                }
                None => 0.0,
            };
            rate = cal.apply_with_rate(rate, temp_c, temp_rate).rate_dps;
            fl |= flags::CALIBRATED;
        }
        if invalid {
            fl |= flags::INVALID;
        }
        if core::mem::take(&mut self.pending_bus_error) {
            fl |= flags::BUS_ERROR;
        }
        if overrun {
            fl |= flags::OVERRUN;
        }
        let s = Sample {
            seq: self.seq,
            board_time_us: t_us,
            gyro_raw: raw.gyro,
            temp_raw: raw.temp,
            fs: self.cfg.fs,
            flags: fl,
            rate_dps: rate.map(|r| r as f32),
        };
        self.seq = self.seq.wrapping_add(1);
        self.sent = self.sent.wrapping_add(1);
        Some(s)
    }
}

/// The stream rates a board accepts in `Configure`, Hz: 1 ..= [`MAX_STREAM_RATE_HZ`].
pub const STREAM_RATES_HZ: RangeInclusive<u16> = 1..=MAX_STREAM_RATE_HZ;

/// The averaging windows a board accepts in `Configure`, samples: 1 ..= [`MAX_WINDOW_SAMPLES`].
pub const WINDOWS_SAMPLES: RangeInclusive<u16> = 1..=MAX_WINDOW_SAMPLES as u16;

/// Whether a configuration is within what the board accepts: a stream rate in
/// [`STREAM_RATES_HZ`] and a window in [`WINDOWS_SAMPLES`] (full scale and ODR are the
/// sensor's own by their types).
pub fn valid(c: &Config) -> bool {
    STREAM_RATES_HZ.contains(&c.stream_rate_hz) && WINDOWS_SAMPLES.contains(&c.window_samples)
}

/// How late a slot of the stream may be served, µs: a quarter second, longer than a host's
/// scheduling hiccup and shorter than the lab procedure's shortest averaging window (1 s).
pub const MAX_LATENESS_US: u64 = 250_000;

/// A slot of the stream that is due: its time and how many slots before it were skipped.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Tick {
    /// The slot's time on the board's clock, µs: what the sample is stamped with.
    pub at_us: u64,
    /// How many slots were skipped before this one (the board fell more than
    /// [`MAX_LATENESS_US`] behind).
    pub skipped: u32,
}

impl Tick {
    /// Whether slots were skipped before this one: the sample's OVERRUN flag.
    pub fn overrun(&self) -> bool {
        self.skipped > 0
    }
}

/// The stream's clock: slots `start + k·period`, served late up to [`MAX_LATENESS_US`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Schedule {
    next_us: u64,
}

impl Schedule {
    /// A schedule whose first slot is at `now_us`.
    pub const fn starting_at(now_us: u64) -> Schedule {
        Schedule { next_us: now_us }
    }

    /// The time of the next slot, µs.
    pub fn next_us(&self) -> u64 {
        self.next_us
    }

    /// The slot due at `now_us`, if any, for slots `period_us` apart. A slot more than
    /// [`MAX_LATENESS_US`] old is skipped: the tick is then the oldest slot within it.
    pub fn poll(&mut self, now_us: u64, period_us: u64) -> Option<Tick> {
        if now_us < self.next_us {
            return None;
        }
        let period_us = period_us.max(1);
        let mut skipped = 0u64;
        let late = now_us - self.next_us;
        if late > MAX_LATENESS_US {
            skipped = (late - MAX_LATENESS_US).div_ceil(period_us);
            self.next_us += skipped * period_us;
        }
        let at_us = self.next_us;
        self.next_us += period_us;
        Some(Tick {
            at_us,
            skipped: u32::try_from(skipped).unwrap_or(u32::MAX),
        })
    }
}
