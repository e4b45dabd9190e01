//! # gyrocal-proto — the wire between the PC and the board
//!
//! Shared by the STM32 firmware and the host (`gyrocal capture`, `gyrocal emulate`), so the
//! two cannot disagree. `no_std`, no heap, no panics on any input.
//!
//! **Packet** (before framing): `version u8 | kind u8 | payload | crc32 u32 LE`, where the
//! CRC is CRC-32/ISO-HDLC (zlib's `crc32`) over version, kind and payload.
//! **Framing**: the packet is COBS-encoded (no zero bytes inside) and followed by one `0x00`
//! delimiter, so a receiver that joins mid-stream or sees garbage resynchronizes at the
//! next zero. All integers are little endian.
//!
//! PC → board: [`Command`]. Board → PC: [`Message`] (a [`Sample`] per gyro reading).
#![no_std]
#![deny(missing_docs)]

/// Protocol version carried by every packet.
pub const PROTOCOL_VERSION: u8 = 1;

/// Largest payload of any packet, bytes.
pub const MAX_PAYLOAD: usize = 48;

/// Largest packet before framing: version, kind, payload, CRC.
pub const MAX_PACKET: usize = 2 + MAX_PAYLOAD + 4;

/// Largest frame on the wire: COBS adds one byte per 254 plus one, then the delimiter.
pub const MAX_FRAME: usize = MAX_PACKET + MAX_PACKET / 254 + 2;

/// Highest stream rate a board accepts in `Configure`, Hz (the firmware, and the emulator
/// that stands in for it).
pub const MAX_STREAM_RATE_HZ: u16 = 1000;

/// Largest averaging window a board accepts in `Configure`, samples (a 1 kB ring of i16
/// per axis on the MCU).
pub const MAX_WINDOW_SAMPLES: usize = 512;

pub use iim42652::{temp_c_from_raw, GyroFs, GyroOdr, TEMP_LSB_PER_C};

/// CRC-32/ISO-HDLC (reflected, polynomial 0xEDB88320, init and xorout 0xFFFFFFFF).
pub fn crc32(data: &[u8]) -> u32 {
    let mut crc = 0xFFFF_FFFFu32;
    for &b in data {
        crc ^= u32::from(b);
        for _ in 0..8 {
            let mask = (crc & 1).wrapping_neg();
            crc = (crc >> 1) ^ (0xEDB8_8320 & mask);
        }
    }
    !crc
}

/// Configuration the PC asks for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Config {
    /// Gyro full scale; on the wire its GYRO_FS_SEL code, 0 (±2000 deg/s) … 7 (±15.625 deg/s).
    pub fs: GyroFs,
    /// Gyro output data rate; on the wire its GYRO_ODR code of GYRO_CONFIG0 (e.g. 0x06 =
    /// 1 kHz, 0x08 = 100 Hz, 0x0A = 25 Hz).
    pub odr: GyroOdr,
    /// Output rate of the stream, Hz (the board polls the sensor at this rate).
    pub stream_rate_hz: u16,
    /// Moving-average window on the board, samples (1 = no averaging).
    pub window_samples: u16,
}

/// A command, PC → board.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Command {
    /// Are you there? Answered by [`Message::Pong`].
    Ping,
    /// Set full scale, ODR, stream rate and averaging; answered by Ack or Nak.
    Configure(Config),
    /// Start streaming [`Sample`]s.
    StartStream,
    /// Stop streaming.
    Stop,
    /// Send one sample.
    ReadOnce,
    /// Answered by [`Message::Status`].
    Status,
}

/// Sample flags.
pub mod flags {
    /// `rate_dps` is the board's moving average, not the raw sample.
    pub const AVERAGED: u8 = 1 << 0;
    /// `rate_dps` has the board's calibration applied.
    pub const CALIBRATED: u8 = 1 << 1;
    /// The sensor reported an invalid sample (0x8000) on some axis; that axis is not data.
    pub const INVALID: u8 = 1 << 2;
    /// An I2C error occurred since the last sample.
    pub const BUS_ERROR: u8 = 1 << 3;
    /// The board dropped samples (its queue overflowed) before this one.
    pub const OVERRUN: u8 = 1 << 4;
}

/// One gyro reading, board → PC.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    /// Sequence number, +1 per sample since StartStream (gaps mean lost frames).
    pub seq: u32,
    /// Board time, µs since boot.
    pub board_time_us: u64,
    /// Raw gyro counts x, y, z.
    pub gyro_raw: [i16; 3],
    /// Raw TEMP_DATA.
    pub temp_raw: i16,
    /// Full scale the counts were taken at (its GYRO_FS_SEL code on the wire).
    pub fs: GyroFs,
    /// [`flags`].
    pub flags: u8,
    /// Rate in deg/s: the raw counts scaled, or averaged/calibrated per the flags.
    pub rate_dps: [f32; 3],
}

/// Board state, board → PC.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct StatusReport {
    /// Streaming now.
    pub streaming: bool,
    /// Current configuration.
    pub config: Config,
    /// WHO_AM_I read at start-up (0x6F for an IIM-42652).
    pub who_am_i: u8,
    /// Samples sent since boot.
    pub samples_sent: u32,
    /// I2C errors since boot.
    pub bus_errors: u32,
}

/// A message, board → PC.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Message {
    /// Answer to Ping.
    Pong {
        /// Protocol version of the board.
        version: u8,
        /// Firmware version (major << 8 | minor).
        firmware: u16,
    },
    /// A gyro reading.
    Sample(Sample),
    /// Answer to Status.
    Status(StatusReport),
    /// The command with this kind code was done.
    Ack {
        /// Kind code of the command.
        command: u8,
    },
    /// The command was refused.
    Nak {
        /// Kind code of the command.
        command: u8,
        /// Reason ([`nak`]).
        code: u8,
    },
}

/// Nak reasons.
pub mod nak {
    /// A parameter is out of range.
    pub const BAD_PARAMETER: u8 = 1;
    /// The sensor did not answer or is not an IIM-42652.
    pub const NO_SENSOR: u8 = 2;
    /// Unknown command.
    pub const UNKNOWN: u8 = 3;
}

/// Kind codes.
pub mod kind {
    /// Command::Ping.
    pub const PING: u8 = 0x01;
    /// Command::Configure.
    pub const CONFIGURE: u8 = 0x02;
    /// Command::StartStream.
    pub const START: u8 = 0x03;
    /// Command::Stop.
    pub const STOP: u8 = 0x04;
    /// Command::ReadOnce.
    pub const READ_ONCE: u8 = 0x05;
    /// Command::Status.
    pub const STATUS: u8 = 0x06;
    /// Message::Pong.
    pub const PONG: u8 = 0x81;
    /// Message::Sample.
    pub const SAMPLE: u8 = 0x82;
    /// Message::Status.
    pub const STATUS_REPORT: u8 = 0x83;
    /// Message::Ack.
    pub const ACK: u8 = 0x84;
    /// Message::Nak.
    pub const NAK: u8 = 0x85;
}

/// Why a frame was rejected.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DecodeError {
    /// Longer than [`MAX_FRAME`] before a delimiter.
    TooLong,
    /// Not valid COBS.
    Cobs,
    /// Shorter than version + kind + CRC.
    TooShort,
    /// CRC mismatch.
    Crc,
    /// Another protocol version.
    Version(u8),
    /// Unknown kind code.
    UnknownKind(u8),
    /// Payload length wrong for the kind.
    Length,
    /// A full-scale or ODR code the IIM-42652 does not have (the byte as sent).
    BadCode(u8),
}

/// A checked packet: kind and payload.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Packet {
    /// Kind code.
    pub kind: u8,
    len: usize,
    payload: [u8; MAX_PAYLOAD],
}

impl Packet {
    /// The payload bytes.
    pub fn payload(&self) -> &[u8] {
        &self.payload[..self.len]
    }
}

/// Little-endian writer into a fixed buffer.
struct W {
    buf: [u8; MAX_PAYLOAD],
    len: usize,
}

impl W {
    fn new() -> Self {
        Self {
            buf: [0; MAX_PAYLOAD],
            len: 0,
        }
    }
    fn put(&mut self, bytes: &[u8]) {
        let end = (self.len + bytes.len()).min(MAX_PAYLOAD);
        let n = end - self.len;
        self.buf[self.len..end].copy_from_slice(&bytes[..n]);
        self.len = end;
    }
}

/// Little-endian reader; every read checks the length.
struct R<'a> {
    b: &'a [u8],
    pos: usize,
}

impl<'a> R<'a> {
    fn take<const N: usize>(&mut self) -> Result<[u8; N], DecodeError> {
        let s = self
            .b
            .get(self.pos..self.pos + N)
            .ok_or(DecodeError::Length)?;
        self.pos += N;
        let mut a = [0u8; N];
        a.copy_from_slice(s);
        Ok(a)
    }
    fn u8(&mut self) -> Result<u8, DecodeError> {
        Ok(self.take::<1>()?[0])
    }
    fn u16(&mut self) -> Result<u16, DecodeError> {
        Ok(u16::from_le_bytes(self.take()?))
    }
    fn i16(&mut self) -> Result<i16, DecodeError> {
        Ok(i16::from_le_bytes(self.take()?))
    }
    fn u32(&mut self) -> Result<u32, DecodeError> {
        Ok(u32::from_le_bytes(self.take()?))
    }
    fn u64(&mut self) -> Result<u64, DecodeError> {
        Ok(u64::from_le_bytes(self.take()?))
    }
    fn fs(&mut self) -> Result<GyroFs, DecodeError> {
        let c = self.u8()?;
        GyroFs::from_code(c).ok_or(DecodeError::BadCode(c))
    }
    fn f32(&mut self) -> Result<f32, DecodeError> {
        Ok(f32::from_le_bytes(self.take()?))
    }
    fn end(&self) -> Result<(), DecodeError> {
        if self.pos == self.b.len() {
            Ok(())
        } else {
            Err(DecodeError::Length)
        }
    }
}

fn put_config(w: &mut W, c: &Config) {
    w.put(&[c.fs.code(), c.odr.code()]);
    w.put(&c.stream_rate_hz.to_le_bytes());
    w.put(&c.window_samples.to_le_bytes());
}

fn get_config(r: &mut R) -> Result<Config, DecodeError> {
    Ok(Config {
        fs: r.fs()?,
        odr: r
            .u8()
            .and_then(|c| GyroOdr::from_code(c).ok_or(DecodeError::BadCode(c)))?,
        stream_rate_hz: r.u16()?,
        window_samples: r.u16()?,
    })
}

impl Command {
    /// Kind code.
    pub fn kind(&self) -> u8 {
        match self {
            Command::Ping => kind::PING,
            Command::Configure(_) => kind::CONFIGURE,
            Command::StartStream => kind::START,
            Command::Stop => kind::STOP,
            Command::ReadOnce => kind::READ_ONCE,
            Command::Status => kind::STATUS,
        }
    }

    /// Frames the command into `out`; returns the frame length.
    pub fn encode(&self, out: &mut [u8; MAX_FRAME]) -> usize {
        let mut w = W::new();
        if let Command::Configure(c) = self {
            put_config(&mut w, c);
        }
        frame(self.kind(), &w.buf[..w.len], out)
    }

    /// Parses a checked packet.
    pub fn parse(p: &Packet) -> Result<Command, DecodeError> {
        let mut r = R {
            b: p.payload(),
            pos: 0,
        };
        let c = match p.kind {
            kind::PING => Command::Ping,
            kind::CONFIGURE => Command::Configure(get_config(&mut r)?),
            kind::START => Command::StartStream,
            kind::STOP => Command::Stop,
            kind::READ_ONCE => Command::ReadOnce,
            kind::STATUS => Command::Status,
            k => return Err(DecodeError::UnknownKind(k)),
        };
        r.end()?;
        Ok(c)
    }
}

impl Message {
    /// Kind code.
    pub fn kind(&self) -> u8 {
        match self {
            Message::Pong { .. } => kind::PONG,
            Message::Sample(_) => kind::SAMPLE,
            Message::Status(_) => kind::STATUS_REPORT,
            Message::Ack { .. } => kind::ACK,
            Message::Nak { .. } => kind::NAK,
        }
    }

    /// Frames the message into `out`; returns the frame length.
    pub fn encode(&self, out: &mut [u8; MAX_FRAME]) -> usize {
        let mut w = W::new();
        match self {
            Message::Pong { version, firmware } => {
                w.put(&[*version]);
                w.put(&firmware.to_le_bytes());
            }
            Message::Sample(s) => {
                w.put(&s.seq.to_le_bytes());
                w.put(&s.board_time_us.to_le_bytes());
                for g in s.gyro_raw {
                    w.put(&g.to_le_bytes());
                }
                w.put(&s.temp_raw.to_le_bytes());
                w.put(&[s.fs.code(), s.flags]);
                for r in s.rate_dps {
                    w.put(&r.to_le_bytes());
                }
            }
            Message::Status(s) => {
                w.put(&[u8::from(s.streaming)]);
                put_config(&mut w, &s.config);
                w.put(&[s.who_am_i]);
                w.put(&s.samples_sent.to_le_bytes());
                w.put(&s.bus_errors.to_le_bytes());
            }
            Message::Ack { command } => w.put(&[*command]),
            Message::Nak { command, code } => w.put(&[*command, *code]),
        }
        frame(self.kind(), &w.buf[..w.len], out)
    }

    /// Parses a checked packet.
    pub fn parse(p: &Packet) -> Result<Message, DecodeError> {
        let mut r = R {
            b: p.payload(),
            pos: 0,
        };
        let m = match p.kind {
            kind::PONG => Message::Pong {
                version: r.u8()?,
                firmware: r.u16()?,
            },
            kind::SAMPLE => Message::Sample(Sample {
                seq: r.u32()?,
                board_time_us: r.u64()?,
                gyro_raw: [r.i16()?, r.i16()?, r.i16()?],
                temp_raw: r.i16()?,
                fs: r.fs()?,
                flags: r.u8()?,
                rate_dps: [r.f32()?, r.f32()?, r.f32()?],
            }),
            kind::STATUS_REPORT => Message::Status(StatusReport {
                streaming: r.u8()? != 0,
                config: get_config(&mut r)?,
                who_am_i: r.u8()?,
                samples_sent: r.u32()?,
                bus_errors: r.u32()?,
            }),
            kind::ACK => Message::Ack { command: r.u8()? },
            kind::NAK => Message::Nak {
                command: r.u8()?,
                code: r.u8()?,
            },
            k => return Err(DecodeError::UnknownKind(k)),
        };
        r.end()?;
        Ok(m)
    }
}

/// Builds `version | kind | payload | crc`, COBS-encodes it into `out` with a trailing
/// zero; returns the frame length. Payloads are at most [`MAX_PAYLOAD`] by construction.
fn frame(kind: u8, payload: &[u8], out: &mut [u8; MAX_FRAME]) -> usize {
    let mut pkt = [0u8; MAX_PACKET];
    let n = payload.len().min(MAX_PAYLOAD);
    pkt[0] = PROTOCOL_VERSION;
    pkt[1] = kind;
    pkt[2..2 + n].copy_from_slice(&payload[..n]);
    let crc = crc32(&pkt[..2 + n]);
    pkt[2 + n..6 + n].copy_from_slice(&crc.to_le_bytes());
    let len = cobs_encode(&pkt[..6 + n], &mut out[..MAX_FRAME - 1]);
    out[len] = 0;
    len + 1
}

/// COBS encode `src` into `dst` (which must hold `src.len() + src.len()/254 + 1`); returns
/// the encoded length.
pub fn cobs_encode(src: &[u8], dst: &mut [u8]) -> usize {
    let mut code_pos = 0;
    let mut code = 1u8;
    let mut o = 1;
    for &b in src {
        if o >= dst.len() {
            break;
        }
        if b == 0 {
            dst[code_pos] = code;
            code_pos = o;
            o += 1;
            code = 1;
        } else {
            dst[o] = b;
            o += 1;
            code += 1;
            if code == 0xFF {
                dst[code_pos] = code;
                code_pos = o;
                o += 1;
                code = 1;
            }
        }
    }
    if code_pos < dst.len() {
        dst[code_pos] = code;
    }
    o.min(dst.len())
}

/// COBS decode `src` (no delimiter) into `dst`; `None` if `src` is not valid COBS or `dst`
/// is too small.
pub fn cobs_decode(src: &[u8], dst: &mut [u8]) -> Option<usize> {
    let mut i = 0;
    let mut o = 0;
    while i < src.len() {
        let code = src[i];
        if code == 0 {
            return None;
        }
        i += 1;
        for _ in 1..code {
            let b = *src.get(i)?;
            if b == 0 {
                return None;
            }
            *dst.get_mut(o)? = b;
            o += 1;
            i += 1;
        }
        if code != 0xFF && i < src.len() {
            *dst.get_mut(o)? = 0;
            o += 1;
        }
    }
    Some(o)
}

/// Checks and unpacks a decoded packet.
fn unpack(pkt: &[u8]) -> Result<Packet, DecodeError> {
    if pkt.len() < 6 {
        return Err(DecodeError::TooShort);
    }
    let (body, crc) = pkt.split_at(pkt.len() - 4);
    let want = u32::from_le_bytes([crc[0], crc[1], crc[2], crc[3]]);
    if crc32(body) != want {
        return Err(DecodeError::Crc);
    }
    if body[0] != PROTOCOL_VERSION {
        return Err(DecodeError::Version(body[0]));
    }
    let payload = &body[2..];
    if payload.len() > MAX_PAYLOAD {
        return Err(DecodeError::Length);
    }
    let mut p = Packet {
        kind: body[1],
        len: payload.len(),
        payload: [0; MAX_PAYLOAD],
    };
    p.payload[..payload.len()].copy_from_slice(payload);
    Ok(p)
}

/// Streaming frame decoder: feed bytes as they arrive; at each `0x00` delimiter it yields
/// the packet or why it was rejected. Garbage and cut frames cost at most the bytes up to
/// the next delimiter. Never panics, never allocates.
#[derive(Clone, Debug)]
pub struct Decoder {
    buf: [u8; MAX_FRAME],
    len: usize,
    overflow: bool,
}

impl Default for Decoder {
    fn default() -> Self {
        Self::new()
    }
}

impl Decoder {
    /// An empty decoder.
    pub const fn new() -> Self {
        Self {
            buf: [0; MAX_FRAME],
            len: 0,
            overflow: false,
        }
    }

    /// Feeds one byte; `Some` at the end of a frame.
    pub fn push(&mut self, byte: u8) -> Option<Result<Packet, DecodeError>> {
        if byte != 0 {
            if self.len < self.buf.len() {
                self.buf[self.len] = byte;
                self.len += 1;
            } else {
                self.overflow = true;
            }
            return None;
        }
        let (len, overflow) = (self.len, self.overflow);
        self.len = 0;
        self.overflow = false;
        if overflow {
            return Some(Err(DecodeError::TooLong));
        }
        if len == 0 {
            return None; // idle delimiters
        }
        let mut pkt = [0u8; MAX_FRAME];
        let Some(n) = cobs_decode(&self.buf[..len], &mut pkt) else {
            return Some(Err(DecodeError::Cobs));
        };
        Some(unpack(&pkt[..n]))
    }
}
