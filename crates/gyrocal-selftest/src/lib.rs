//! # gyrocal-selftest — the MCU crates, checked the same way on the host and the target
//!
//! [`run`] exercises the no_std crates the firmware uses (moving-average filter, calibration
//! model, wire protocol, and the board's state machine answering a command script with a
//! scripted sensor, on the stream's schedule through a stall), checks each against a direct
//! computation, and writes a transcript of exact results (f64 bit patterns, frame bytes). The host prints it with
//! `cargo run -p gyrocal-selftest --example transcript`; `firmware/qemu-selftest` prints it
//! from a Cortex-M4 (`qemu-system-arm -machine mps2-an386`, semihosting). CI diffs the two:
//! equal transcripts mean the board computes exactly what the PC does.
#![no_std]
#![deny(missing_docs)]

use core::fmt::Write;
use gyrocal_board::{Board, BusError, RawReading, Sensor, DEFAULT_CONFIG, INVALID_SAMPLE};
use gyrocal_filter::MovingAverage;
use gyrocal_model::{AxisCal, Calibration, Extrapolation, Poly, RangeUse, RateTerm, TempRate};
use gyrocal_proto::{
    crc32, flags, kind, Command, Config, Decoder, GyroFs, GyroOdr, Message, Sample, MAX_FRAME,
};

/// Deterministic test data (SplitMix64): the self-test runs on the MCU, where the simulator's
/// generator (std) cannot.
struct Rng(u64);
impl Rng {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Checks that failed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Outcome {
    /// Checks run.
    pub checks: u32,
    /// Checks failed.
    pub failures: u32,
}

fn check(o: &mut Outcome, w: &mut impl Write, ok: bool, what: &str) {
    o.checks += 1;
    if !ok {
        o.failures += 1;
        let _ = writeln!(w, "FAIL {what}");
    }
}

/// Runs every check, writing the transcript to `w`.
pub fn run(w: &mut impl Write) -> Outcome {
    let mut o = Outcome::default();
    let _ = writeln!(w, "gyrocal selftest v1");

    // moving average: every window 1..=64 against a direct mean, on i16 counts and f32 rates
    let mut rng = Rng(42);
    let data_i: [i16; 300] = core::array::from_fn(|_| (rng.next_u64() >> 48) as u16 as i16);
    let data_f: [f32; 300] = core::array::from_fn(|_| (200.0 * (rng.unit() - 0.5)) as f32);
    let mut digest = 0u64;
    for window in 1..=64usize {
        let (Ok(mut fi), Ok(mut ff)) = (
            MovingAverage::<i16, 64>::new(window),
            MovingAverage::<f32, 64>::new(window),
        ) else {
            check(&mut o, w, false, "filter window");
            continue;
        };
        for k in 0..data_i.len() {
            let lo = (k + 1).saturating_sub(window);
            let n = (k + 1 - lo) as f64;
            let want_i = data_i[lo..=k].iter().map(|&v| f64::from(v)).sum::<f64>() / n;
            let want_f = data_f[lo..=k].iter().map(|&v| f64::from(v)).sum::<f64>() / n;
            let (gi, gf) = (fi.push(data_i[k]), ff.push(data_f[k]));
            if (gi - want_i).abs() > 1e-9 || (gf - want_f).abs() > 1e-9 * want_f.abs().max(1.0) {
                check(&mut o, w, false, "filter mean");
            }
            digest = digest.rotate_left(5) ^ gi.to_bits() ^ gf.to_bits().rotate_left(17);
        }
        o.checks += 1;
    }
    let _ = writeln!(w, "filter digest {digest:016x}");

    // calibration model: the lab procedure's equations, with a cubic, over a grid reaching
    // past the range and its linear margin
    let cal = Calibration {
        temp_range_c: [-16.25, 40.5],
        extrapolation: Extrapolation::Linear { margin_c: 8.0 },
        axes: [
            AxisCal {
                sensitivity: Poly::from_array([1.05, -0.0009231, 0.0, 0.0, 0.0, 0.0], 2),
                bias_dps: Poly::from_array([-0.1716, 0.01388, 0.0, 0.0, 0.0, 0.0], 2),
                cross: [0.0; 3],
            },
            AxisCal {
                sensitivity: Poly::from_array([1.099, -0.0029, 1.5e-6, 0.0, 0.0, 0.0], 3),
                bias_dps: Poly::from_array([-0.03862, 0.0005596, -2.25e-6, 3.0e-8, 0.0, 0.0], 4),
                cross: [0.004, 0.0, -0.0025],
            },
            AxisCal {
                sensitivity: Poly::from_array([1.093, 0.002056, 0.0, 0.0, 0.0, 0.0], 2),
                bias_dps: Poly::from_array([0.2535, 0.003362, 0.0, 0.0, 0.0, 0.0], 2),
                cross: [0.0; 3],
            },
        ],
        rate_term: Some(RateTerm {
            window_s: 60.0,
            bias_dps_per_c_per_min: [-0.17, 0.13, 0.0],
        }),
    };
    let mut digest = 0u64;
    let (mut extrapolated, mut held) = (0, 0);
    for ti in 0..=30 {
        let t = -30.0 + 3.0 * f64::from(ti);
        for mi in -5..=5 {
            let m = 2.72 * f64::from(mi);
            let r = cal.apply([m, -m, 0.5 * m], t);
            extrapolated += u32::from(r.range == RangeUse::Extrapolated);
            held += u32::from(r.range == RangeUse::Held);
            // x is linear in T: its tangent is itself, held beyond the margin
            let tc = t.clamp(-16.25 - 8.0, 40.5 + 8.0);
            let direct = (1.05 - 0.0009231 * tc) * m - (-0.1716 + 0.01388 * tc);
            check(
                &mut o,
                w,
                (r.rate_dps[0] - direct).abs() < 1e-12,
                "calibration x",
            );
            for v in r.rate_dps {
                digest = digest.rotate_left(7) ^ v.to_bits();
            }
        }
    }
    let _ = writeln!(
        w,
        "calibration digest {digest:016x} extrapolated {extrapolated} held {held}"
    );

    // the hysteresis term: the temperature's rate through a fast cooling and a slow warming
    // at 10 Hz, against the ramp's own rate once the filter has settled
    let mut rate = TempRate::new(60.0);
    let mut digest = 0u64;
    for k in 0..18_000u32 {
        let (t, ramp) = if k < 6000 {
            (20.0 - 0.001 * f64::from(k), -0.6)
        } else {
            (14.0 + 0.0001 * f64::from(k - 6000), 0.06)
        };
        let r = rate.update(t, 0.1);
        if k == 5999 || k == 17_999 {
            check(
                &mut o,
                w,
                (r - ramp).abs() < 1e-3,
                "temperature rate on a ramp",
            );
        }
        let out = cal.apply_with_rate([0.3, -0.3, 0.15], t, r);
        let steady = cal.apply([0.3, -0.3, 0.15], t);
        check(
            &mut o,
            w,
            (out.rate_dps[0] - (steady.rate_dps[0] + 0.17 * r)).abs() < 1e-12,
            "hysteresis term x",
        );
        digest = digest.rotate_left(7) ^ r.to_bits() ^ out.rate_dps[1].to_bits();
    }
    let _ = writeln!(w, "hysteresis digest {digest:016x}");

    // protocol: CRC check value, frames byte for byte, decoding, garbage
    check(
        &mut o,
        w,
        crc32(b"123456789") == 0xCBF4_3926,
        "crc32 check value",
    );
    let mut buf = [0u8; MAX_FRAME];
    let msgs = [
        Message::Pong {
            version: 1,
            firmware: 0x0100,
        },
        Message::Sample(Sample {
            seq: 7,
            board_time_us: 123_456_789,
            gyro_raw: [131, -32768, 16384],
            temp_raw: -1325,
            fs: GyroFs::Dps250,
            flags: flags::AVERAGED,
            rate_dps: [1.0, -13.6, 0.5],
        }),
    ];
    for m in &msgs {
        let n = m.encode(&mut buf);
        let _ = write!(w, "frame");
        for b in &buf[..n] {
            let _ = write!(w, " {b:02x}");
        }
        let _ = writeln!(w);
        let mut d = Decoder::new();
        let got = buf[..n].iter().filter_map(|&b| d.push(b)).next();
        let ok = matches!(got, Some(Ok(p)) if Message::parse(&p).ok() == Some(*m));
        check(&mut o, w, ok, "frame round trip");
    }
    let c = Command::Configure(Config {
        fs: GyroFs::Dps15_625,
        odr: GyroOdr::Hz100,
        stream_rate_hz: 100,
        window_samples: 100,
    });
    let n = c.encode(&mut buf);
    let mut d = Decoder::new();
    let got = buf[..n].iter().filter_map(|&b| d.push(b)).next();
    check(
        &mut o,
        w,
        matches!(got, Some(Ok(p)) if Command::parse(&p).ok() == Some(c)),
        "command round trip",
    );
    let mut d = Decoder::new();
    let mut rng = Rng(9);
    let mut accepted = 0u32;
    for _ in 0..20_000 {
        let b = if rng.next_u64().is_multiple_of(16) {
            0
        } else {
            (rng.next_u64() >> 56) as u8
        };
        if let Some(Ok(_)) = d.push(b) {
            accepted += 1;
        }
    }
    check(&mut o, w, accepted == 0, "garbage rejected");
    board_script(&mut o, w, cal);
    let _ = writeln!(w, "checks {} failures {}", o.checks, o.failures);
    o
}

/// A sensor whose readings follow the selftest's random numbers: every 13th reading has an
/// invalid x, every 29th read is a bus error.
struct ScriptedSensor {
    rng: Rng,
    reads: u32,
}

impl Sensor for ScriptedSensor {
    fn configure(&mut self, _fs: GyroFs, _odr: GyroOdr) -> Result<(), BusError> {
        Ok(())
    }
    fn read(&mut self) -> Result<RawReading, BusError> {
        self.reads += 1;
        if self.reads.is_multiple_of(29) {
            return Err(BusError);
        }
        let mut gyro: [i16; 3] = core::array::from_fn(|_| (self.rng.next_u64() >> 52) as i16);
        if self.reads.is_multiple_of(13) {
            gyro[0] = INVALID_SAMPLE;
        }
        Ok(RawReading {
            gyro,
            temp: (self.rng.next_u64() >> 54) as i16 - 512,
        })
    }
}

/// The board answering a command script (refused and accepted settings, a stream through a
/// stall, Status, Stop) with and without a calibration: every frame goes into a digest, and
/// the stream is checked against the schedule (a sequence gap exactly where OVERRUN is set)
/// and the averaging (raw counts × full scale / 32768, averaged over the valid window).
fn board_script(o: &mut Outcome, w: &mut impl Write, cal: Calibration) {
    for calibration in [None, Some(cal)] {
        let mut sensor = ScriptedSensor {
            rng: Rng(7),
            reads: 0,
        };
        let Some(mut board) = Board::new(DEFAULT_CONFIG, 0x0102, 0x6F, true, calibration) else {
            check(o, w, false, "board default configuration");
            continue;
        };
        let mut buf = [0u8; MAX_FRAME];
        let mut digest = 0u64;
        let mut frames = 0u32;
        let mut add = |m: &Message, digest: &mut u64| {
            let n = m.encode(&mut buf);
            for &b in &buf[..n] {
                *digest = digest.rotate_left(5) ^ u64::from(b);
            }
            frames += 1;
        };
        let script = [
            Command::Ping,
            Command::Configure(Config {
                stream_rate_hz: 0,
                ..DEFAULT_CONFIG
            }),
            Command::Configure(Config {
                fs: GyroFs::Dps62_5,
                odr: GyroOdr::Hz200,
                stream_rate_hz: 100,
                window_samples: 8,
            }),
            Command::StartStream,
        ];
        let mut now_us = 1_000u64;
        for c in script {
            let reply = board.handle(c.kind(), Ok(c), &mut sensor, now_us);
            add(&reply, &mut digest);
        }
        let mut window = [[0i16; 3]; 8];
        let (mut valid_x, mut last_seq, mut gaps, mut overruns) = (0usize, None, 0u32, 0u32);
        let mut averages_ok = true;
        for step in 0..400u64 {
            // mostly on time, jittered; one 400 ms stall
            now_us += if step == 200 {
                400_000
            } else {
                9_000 + step % 3 * 1_000
            };
            while let Some(tick) = board.due(now_us) {
                let Some(sample) = board.sample(&mut sensor, tick.at_us, tick.overrun()) else {
                    continue;
                };
                if let Some(prev) = last_seq {
                    let gap = sample.seq != prev + 1;
                    gaps += u32::from(gap);
                    overruns += u32::from(sample.flags & flags::OVERRUN != 0);
                    averages_ok &= gap == (sample.flags & flags::OVERRUN != 0);
                }
                last_seq = Some(sample.seq);
                if sample.gyro_raw[0] != INVALID_SAMPLE {
                    window[valid_x % 8] = sample.gyro_raw;
                    valid_x += 1;
                }
                // an invalid x repeats the average of the valid samples before it
                let n = valid_x.min(8);
                if calibration.is_none() && n > 0 {
                    let mean = window[..n].iter().map(|g| f64::from(g[0])).sum::<f64>() / n as f64;
                    let want = (mean * 62.5 / 32768.0) as f32;
                    averages_ok &= (sample.rate_dps[0] - want).abs() <= 1e-5 * want.abs().max(1.0);
                }
                add(&Message::Sample(sample), &mut digest);
            }
        }
        check(
            o,
            w,
            averages_ok,
            "board stream: averages and overrun flags",
        );
        check(
            o,
            w,
            gaps == 1 && overruns == 1,
            "board stream: one stall, one overrun",
        );
        for c in [Command::Status, Command::Stop, Command::ReadOnce] {
            let reply = board.handle(c.kind(), Ok(c), &mut sensor, now_us);
            add(&reply, &mut digest);
        }
        let refused = board.handle(
            kind::CONFIGURE,
            Err(gyrocal_proto::DecodeError::BadCode(9)),
            &mut sensor,
            now_us,
        );
        add(&refused, &mut digest);
        let _ = writeln!(
            w,
            "board {} frames {frames} digest {digest:016x}",
            if calibration.is_some() {
                "calibrated"
            } else {
                "raw"
            },
        );
    }
}

#[cfg(test)]
mod tests {
    extern crate std;
    use std::string::String;

    #[test]
    fn passes_on_the_host() {
        let mut s = String::new();
        let o = super::run(&mut s);
        assert_eq!(o.failures, 0, "{s}");
        assert!(s.contains("filter digest") && s.contains("frame 0"), "{s}");
    }
}
