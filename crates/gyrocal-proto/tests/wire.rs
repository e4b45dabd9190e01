//! Round trips, and the decoder against garbage, cut frames and bit flips (a seeded fuzz
//! loop: no panic on any byte sequence, resynchronization at the next delimiter).
use gyrocal_proto::*;

use gyrocal_testkit::Rng;

trait Bytes {
    fn byte(&mut self) -> u8;
}
impl Bytes for Rng {
    fn byte(&mut self) -> u8 {
        (self.next_u64() >> 24) as u8
    }
}

fn sample(k: u32) -> Message {
    Message::Sample(Sample {
        seq: k,
        board_time_us: 10_000 * u64::from(k) + 12345678901,
        gyro_raw: [k as i16, -(k as i16), i16::MIN],
        temp_raw: -1234,
        fs: GyroFs::Dps250,
        flags: flags::AVERAGED,
        rate_dps: [0.01 * k as f32, -13.6, f32::MIN_POSITIVE],
    })
}

fn messages() -> Vec<Message> {
    vec![
        Message::Pong {
            version: PROTOCOL_VERSION,
            firmware: 0x0102,
        },
        sample(0),
        sample(0xFFFF_FFFF),
        Message::Status(StatusReport {
            streaming: true,
            config: Config {
                fs: GyroFs::Dps15_625,
                odr: GyroOdr::Hz100,
                stream_rate_hz: 100,
                window_samples: 100,
            },
            who_am_i: 0x6F,
            samples_sent: 42,
            bus_errors: 0,
        }),
        Message::Ack {
            command: kind::START,
        },
        Message::Nak {
            command: kind::CONFIGURE,
            code: nak::BAD_PARAMETER,
        },
    ]
}

fn decode_all(bytes: &[u8]) -> Vec<Result<Packet, DecodeError>> {
    let mut d = Decoder::new();
    bytes.iter().filter_map(|&b| d.push(b)).collect()
}

#[test]
fn crc_check_value() {
    assert_eq!(crc32(b"123456789"), 0xCBF4_3926);
}

#[test]
fn every_message_and_command_round_trips() {
    let mut buf = [0u8; MAX_FRAME];
    for m in messages() {
        let n = m.encode(&mut buf);
        assert!(n <= MAX_FRAME);
        assert_eq!(buf[n - 1], 0);
        assert!(!buf[..n - 1].contains(&0), "COBS leaves no zero inside");
        let got = decode_all(&buf[..n]);
        assert_eq!(got.len(), 1);
        assert_eq!(Message::parse(got[0].as_ref().unwrap()).unwrap(), m);
    }
    let cmds = [
        Command::Ping,
        Command::Configure(Config {
            fs: GyroFs::Dps250,
            odr: GyroOdr::Hz1000,
            stream_rate_hz: 1000,
            window_samples: 1,
        }),
        Command::StartStream,
        Command::Stop,
        Command::ReadOnce,
        Command::Status,
    ];
    for c in cmds {
        let n = c.encode(&mut buf);
        let got = decode_all(&buf[..n]);
        assert_eq!(Command::parse(got[0].as_ref().unwrap()).unwrap(), c);
        // a command is not a message
        assert!(Message::parse(got[0].as_ref().unwrap()).is_err());
    }
}

#[test]
fn cobs_round_trips_with_long_zero_free_runs() {
    let mut rng = Rng::new(3);
    for len in [0usize, 1, 253, 254, 255, 300, 508] {
        let src: Vec<u8> = (0..len)
            .map(|i| if i % 97 == 5 { 0 } else { rng.byte() | 1 })
            .collect();
        let mut enc = vec![0u8; len + len / 254 + 2];
        let n = cobs_encode(&src, &mut enc);
        assert!(!enc[..n].contains(&0));
        let mut dec = vec![0u8; len + 2];
        let m = cobs_decode(&enc[..n], &mut dec).unwrap();
        assert_eq!(&dec[..m], &src[..]);
    }
}

#[test]
fn random_bytes_never_panic_and_never_decode_to_a_sample() {
    let mut rng = Rng::new(0x9E37_79B9_7F4A_7C15);
    let mut d = Decoder::new();
    let mut frames = 0;
    let mut ok = 0;
    for _ in 0..2_000_000 {
        // zeros more often than 1/256 so short frames are common
        let b = if rng.next_u64().is_multiple_of(16) {
            0
        } else {
            rng.byte()
        };
        if let Some(r) = d.push(b) {
            frames += 1;
            if let Ok(p) = r {
                ok += 1;
                let _ = Message::parse(&p);
                let _ = Command::parse(&p);
            }
        }
    }
    assert!(frames > 10_000);
    // a random frame passes CRC-32 with probability 2^-32
    assert_eq!(ok, 0);
}

#[test]
fn resynchronizes_after_garbage_and_cut_frames() {
    let mut rng = Rng::new(11);
    let mut buf = [0u8; MAX_FRAME];
    let mut stream = Vec::new();
    let mut sent = Vec::new();
    for k in 0..2000u32 {
        match rng.next_u64() % 5 {
            0 => stream.extend((0..rng.next_u64() % 80).map(|_| rng.byte())), // garbage
            1 => {
                // a frame cut short (cable glitch), then the next frame
                let n = sample(k).encode(&mut buf);
                let cut = (rng.next_u64() as usize) % (n - 1);
                stream.extend_from_slice(&buf[..cut]);
                stream.push(0);
            }
            _ => {}
        }
        let n = sample(k).encode(&mut buf);
        stream.extend_from_slice(&buf[..n]);
        sent.push(k);
    }
    let got: Vec<u32> = decode_all(&stream)
        .into_iter()
        .filter_map(|r| r.ok())
        .filter_map(|p| match Message::parse(&p) {
            Ok(Message::Sample(s)) => Some(s.seq),
            _ => None,
        })
        .collect();
    // garbage glued to the front of a frame can cost that frame, never more, never a wrong one
    assert!(
        got.len() >= sent.len() * 3 / 4,
        "{} of {}",
        got.len(),
        sent.len()
    );
    assert!(got.windows(2).all(|w| w[0] < w[1]));
    assert!(got.iter().all(|s| sent.contains(s)));
    // a stream of clean frames decodes completely
    let mut clean = Vec::new();
    for k in 0..100 {
        let n = sample(k).encode(&mut buf);
        clean.extend_from_slice(&buf[..n]);
    }
    assert_eq!(decode_all(&clean).iter().filter(|r| r.is_ok()).count(), 100);
}

#[test]
fn bit_flips_are_caught() {
    let mut rng = Rng::new(5);
    let mut buf = [0u8; MAX_FRAME];
    let mut caught = 0;
    for k in 0..20_000u32 {
        let n = sample(k).encode(&mut buf);
        let mut f = buf[..n].to_vec();
        let flips = 1 + rng.next_u64() % 3;
        for _ in 0..flips {
            let i = (rng.next_u64() as usize) % (n - 1);
            f[i] ^= 1 << (rng.next_u64() % 8);
        }
        for r in decode_all(&f) {
            match r {
                Ok(p) => assert_eq!(
                    Message::parse(&p).unwrap(),
                    sample(k),
                    "a corrupted frame decoded to something else"
                ),
                Err(_) => caught += 1,
            }
        }
    }
    assert!(caught > 19_000);
}

#[test]
fn overlong_frames_are_rejected_and_the_next_one_decodes() {
    let mut d = Decoder::new();
    for _ in 0..500 {
        assert!(d.push(0x55).is_none());
    }
    assert_eq!(d.push(0), Some(Err(DecodeError::TooLong)));
    let mut buf = [0u8; MAX_FRAME];
    let n = Message::Ack { command: 1 }.encode(&mut buf);
    let r: Vec<_> = buf[..n].iter().filter_map(|&b| d.push(b)).collect();
    assert!(r[0].is_ok());
}

/// A Configure packet whose full-scale and ODR bytes are `fs_code` and `odr_code`, framed as
/// a PC would send it.
fn configure_packet(fs_code: u8, odr_code: u8) -> Result<Packet, DecodeError> {
    let mut pkt = vec![
        PROTOCOL_VERSION,
        kind::CONFIGURE,
        fs_code,
        odr_code,
        100,
        0,
        1,
        0,
    ];
    pkt.extend_from_slice(&crc32(&pkt).to_le_bytes());
    let mut framed = [0u8; MAX_FRAME];
    let n = cobs_encode(&pkt, &mut framed);
    let got = decode_all(&[&framed[..n], &[0]].concat());
    got[0]
}

#[test]
fn a_code_the_sensor_does_not_have_is_refused_with_the_byte() {
    let ok = configure_packet(3, 0x08).unwrap();
    assert_eq!(
        Command::parse(&ok),
        Ok(Command::Configure(Config {
            fs: GyroFs::Dps250,
            odr: GyroOdr::Hz100,
            stream_rate_hz: 100,
            window_samples: 1,
        }))
    );
    let bad_fs = configure_packet(9, 0x08).unwrap();
    assert_eq!(Command::parse(&bad_fs), Err(DecodeError::BadCode(9)));
    let bad_odr = configure_packet(3, 0x0C).unwrap();
    assert_eq!(Command::parse(&bad_odr), Err(DecodeError::BadCode(0x0C)));
}

#[test]
fn temperature_scale() {
    assert_eq!(temp_c_from_raw(0), 25.0);
    assert!((temp_c_from_raw(1325) - 35.0016).abs() < 1e-3);
}
