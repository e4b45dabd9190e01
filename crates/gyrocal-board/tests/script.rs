//! The board state machine on the host: a command script with out-of-range settings,
//! invalid samples and bus errors gives the frames the firmware and the emulator send (both
//! run this code; only their clock, UART and sensor differ).

use gyrocal_board::{
    Board, BusError, GyroFs, GyroOdr, RawReading, Schedule, Sensor, Tick, DEFAULT_CONFIG,
    INVALID_SAMPLE, MAX_LATENESS_US,
};
use gyrocal_proto::{flags, kind, nak, Command, Config, DecodeError, Message};

/// A sensor that plays back readings; `None` is a bus error.
struct Script {
    readings: Vec<Option<[i16; 3]>>,
    configured: Vec<(GyroFs, GyroOdr)>,
}

impl Sensor for Script {
    fn configure(&mut self, fs: GyroFs, odr: GyroOdr) -> Result<(), BusError> {
        self.configured.push((fs, odr));
        Ok(())
    }
    fn read(&mut self) -> Result<RawReading, BusError> {
        match self.readings.remove(0) {
            Some(gyro) => Ok(RawReading { gyro, temp: 0 }),
            None => Err(BusError),
        }
    }
}

fn cmd(board: &mut Board, s: &mut Script, c: Command) -> Message {
    board.handle(0, Ok(c), s, 0)
}

fn configure(stream_rate_hz: u16, window_samples: u16) -> Command {
    Command::Configure(Config {
        fs: GyroFs::Dps250,
        odr: GyroOdr::Hz100,
        stream_rate_hz,
        window_samples,
    })
}

#[test]
fn a_command_script_gives_the_board_s_frames() {
    let mut s = Script {
        readings: vec![
            Some([100, 100, 100]),
            Some([100, 100, 100]),
            Some([100, 100, 100]),
            Some([100, 100, 100]),
            Some([INVALID_SAMPLE, 100, 100]),
            Some([200, 100, 100]),
            None,
            Some([100, 100, 100]),
        ],
        configured: Vec::new(),
    };
    let mut b = Board::new(DEFAULT_CONFIG, 0x0101, 0x6F, true, None).unwrap();
    assert_eq!(
        cmd(&mut b, &mut s, Command::Ping),
        Message::Pong {
            version: gyrocal_proto::PROTOCOL_VERSION,
            firmware: 0x0101
        }
    );
    // out of the limits both sides share: refused, nothing changes
    let bad = Message::Nak {
        command: kind::CONFIGURE,
        code: nak::BAD_PARAMETER,
    };
    for c in [
        configure(gyrocal_proto::MAX_STREAM_RATE_HZ + 1, 1),
        configure(0, 1),
        configure(100, gyrocal_proto::MAX_WINDOW_SAMPLES as u16 + 1),
        configure(100, 0),
    ] {
        assert_eq!(cmd(&mut b, &mut s, c), bad, "{c:?}");
    }
    // a full-scale or ODR code the sensor does not have (gyrocal_proto refuses it in parsing)
    for code in [9, 0x0C] {
        assert_eq!(
            b.handle(kind::CONFIGURE, Err(DecodeError::BadCode(code)), &mut s, 0),
            bad
        );
    }
    assert!(s.configured.is_empty());
    assert_eq!(b.config(), DEFAULT_CONFIG);
    // a 4-sample average at 100 Hz
    assert_eq!(
        cmd(&mut b, &mut s, configure(100, 4)),
        Message::Ack {
            command: kind::CONFIGURE
        }
    );
    assert_eq!(b.period_us(), 10_000);
    assert!(!b.streaming());
    cmd(&mut b, &mut s, Command::StartStream);
    assert!(b.streaming());
    let lsb = 250.0 / 32768.0;
    let mut frames = Vec::new();
    for k in 0..8 {
        frames.push(b.sample(&mut s, 1000 * k, false));
    }
    let f = |k: usize| frames[k].unwrap();
    for k in 0..4 {
        assert_eq!(f(k).seq, k as u32);
        assert!((f64::from(f(k).rate_dps[0]) - 100.0 * lsb).abs() < 1e-6);
        assert_eq!(f(k).flags, flags::AVERAGED);
    }
    // the invalid x sample is flagged and kept out of the average: x repeats the average
    // of the valid samples, y and z go on
    let inv = f(4);
    assert_eq!(inv.flags, flags::AVERAGED | flags::INVALID);
    assert_eq!(inv.gyro_raw[0], INVALID_SAMPLE);
    assert!((f64::from(inv.rate_dps[0]) - 100.0 * lsb).abs() < 1e-6);
    // the next valid sample averages (100, 100, 100, 200): the invalid one is not in it
    assert!(
        (f64::from(f(5).rate_dps[0]) - 125.0 * lsb).abs() < 1e-6,
        "{:?}",
        f(5)
    );
    assert_eq!(f(5).flags, flags::AVERAGED);
    // a bus error gives no frame, the next frame says so, Status counts it
    assert!(frames[6].is_none());
    assert_eq!(f(7).flags, flags::AVERAGED | flags::BUS_ERROR);
    assert_eq!(f(7).seq, 6);
    match cmd(&mut b, &mut s, Command::Status) {
        Message::Status(st) => {
            assert!(st.streaming);
            assert_eq!((st.samples_sent, st.bus_errors, st.who_am_i), (7, 1, 0x6F));
            assert_eq!(st.config.window_samples, 4);
        }
        m => panic!("{m:?}"),
    }
    cmd(&mut b, &mut s, Command::Stop);
    assert!(!b.streaming());
    // a packet that is no command
    assert_eq!(
        b.handle(0x7E, Err(DecodeError::UnknownKind(0x7E)), &mut s, 0),
        Message::Nak {
            command: 0x7E,
            code: nak::UNKNOWN
        }
    );
}

#[test]
fn an_invalid_first_sample_has_no_average_to_repeat() {
    let mut s = Script {
        readings: vec![Some([INVALID_SAMPLE, 5, 5]), Some([10, 5, 5])],
        configured: Vec::new(),
    };
    let mut b = Board::new(DEFAULT_CONFIG, 1, 0x6F, true, None).unwrap();
    let first = b.sample(&mut s, 0, false).unwrap();
    assert!(first.rate_dps[0].is_nan() && first.flags & flags::INVALID != 0);
    let second = b.sample(&mut s, 100, true).unwrap();
    assert!((f64::from(second.rate_dps[0]) - 10.0 * 250.0 / 32768.0).abs() < 1e-6);
    assert_eq!(second.flags, flags::OVERRUN);
    assert!(Board::new(
        Config {
            window_samples: 0,
            ..DEFAULT_CONFIG
        },
        1,
        0x6F,
        true,
        None
    )
    .is_none());
}

#[test]
fn the_schedule_serves_late_slots_then_skips_and_flags_them() {
    let period = 10_000;
    let mut sch = Schedule::starting_at(1_000);
    assert_eq!(sch.poll(999, period), None);
    let on_time = |at_us| Tick { at_us, skipped: 0 };
    assert_eq!(sch.poll(1_000, period), Some(on_time(1_000)));
    assert_eq!(sch.poll(5_000, period), None);
    // 25 ms late: the missed slots come back to back, each with its own time
    assert_eq!(sch.poll(36_000, period), Some(on_time(11_000)));
    assert_eq!(sch.poll(36_000, period), Some(on_time(21_000)));
    assert_eq!(sch.poll(36_000, period), Some(on_time(31_000)));
    assert_eq!(sch.poll(36_000, period), None);
    // more than MAX_LATENESS_US behind: the slots older than that are skipped, flagged
    let now = 41_000 + MAX_LATENESS_US + 35_000;
    let t = sch.poll(now, period).unwrap();
    assert_eq!((t.overrun(), t.skipped), (true, 4));
    assert_eq!(t.at_us, 81_000);
    assert!(now - t.at_us <= MAX_LATENESS_US);
    assert_eq!(sch.poll(now, period), Some(on_time(91_000)));
}

#[test]
fn a_board_that_falls_behind_counts_the_skipped_slots_in_its_sequence() {
    let mut s = Script {
        readings: vec![Some([1, 2, 3]); 4],
        configured: Vec::new(),
    };
    let mut b = Board::new(DEFAULT_CONFIG, 1, 0x6F, true, None).unwrap();
    assert_eq!(b.due(0), None, "not streaming");
    b.handle(kind::START, Ok(Command::StartStream), &mut s, 500);
    let period = b.period_us();
    let t0 = b.due(500).unwrap();
    let first = b.sample(&mut s, t0.at_us, t0.overrun()).unwrap();
    assert_eq!((first.seq, first.board_time_us, first.flags), (0, 500, 0));
    assert_eq!(b.next_due_us(), 500 + period);
    // a one-second stall at 10 Hz: the slots over a quarter second old are skipped, the
    // sample after says so
    let t = b.due(500 + period + 1_000_000).unwrap();
    let late = b.sample(&mut s, t.at_us, t.overrun()).unwrap();
    assert_eq!(late.flags, flags::OVERRUN);
    assert_eq!(late.seq, 1 + t.skipped);
    assert_eq!(late.board_time_us, 500 + u64::from(1 + t.skipped) * period);
    let t = b.due(500 + period + 1_000_000).unwrap();
    let next = b.sample(&mut s, t.at_us, t.overrun()).unwrap();
    assert_eq!((next.seq, next.flags), (late.seq + 1, 0));
}
