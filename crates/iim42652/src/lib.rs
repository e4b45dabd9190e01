//! # iim42652 — driver for the TDK InvenSense IIM-42652
//!
//! `no_std`, no heap, no panics; embedded-hal 1.0 (`I2c` or `SpiDevice`, `DelayNs`).
//! Register numbers and fields from the IIM-42652 datasheet (DS-000440), user bank 0.
//!
//! ```ignore
//! let mut imu = Iim42652::new_i2c(i2c, Address::Ad0Low);
//! imu.init(&mut delay, GyroFs::Dps250, GyroOdr::Hz100)?;   // checks WHO_AM_I = 0x6F
//! let r = imu.read()?;                                      // rate_dps, temp_c
//! ```
#![no_std]
#![deny(missing_docs)]

use embedded_hal::delay::DelayNs;
use embedded_hal::i2c::I2c;
use embedded_hal::spi::{Operation, SpiDevice};

/// Register addresses (user bank 0).
pub mod reg {
    /// DEVICE_CONFIG: bit 0 SOFT_RESET_CONFIG.
    pub const DEVICE_CONFIG: u8 = 0x11;
    /// TEMP_DATA1 (high byte); TEMP_DATA0 follows.
    pub const TEMP_DATA1: u8 = 0x1D;
    /// GYRO_DATA_X1 (high byte); X0, Y1, Y0, Z1, Z0 follow.
    pub const GYRO_DATA_X1: u8 = 0x25;
    /// INT_STATUS.
    pub const INT_STATUS: u8 = 0x2D;
    /// FIFO_COUNTH; FIFO_COUNTL follows (bytes, big endian by default).
    pub const FIFO_COUNTH: u8 = 0x2E;
    /// FIFO_DATA.
    pub const FIFO_DATA: u8 = 0x30;
    /// FIFO_CONFIG: bits 7:6 FIFO_MODE.
    pub const FIFO_CONFIG: u8 = 0x16;
    /// SIGNAL_PATH_RESET: bit 1 FIFO_FLUSH.
    pub const SIGNAL_PATH_RESET: u8 = 0x4B;
    /// PWR_MGMT0: bits 3:2 GYRO_MODE, bit 5 TEMP_DIS.
    pub const PWR_MGMT0: u8 = 0x4E;
    /// GYRO_CONFIG0: bits 7:5 GYRO_FS_SEL, bits 3:0 GYRO_ODR.
    pub const GYRO_CONFIG0: u8 = 0x4F;
    /// FIFO_CONFIG1: bit 0 ACCEL_EN, 1 GYRO_EN, 2 TEMP_EN, 3 TMST_FSYNC_EN.
    pub const FIFO_CONFIG1: u8 = 0x5F;
    /// WHO_AM_I: 0x6F.
    pub const WHO_AM_I: u8 = 0x75;
    /// REG_BANK_SEL.
    pub const REG_BANK_SEL: u8 = 0x76;
}

/// WHO_AM_I of an IIM-42652.
pub const WHO_AM_I_VALUE: u8 = 0x6F;

/// Temperature sensitivity of TEMP_DATA, LSB/°C: `T = TEMP_DATA/132.48 + 25`.
pub const TEMP_LSB_PER_C: f32 = 132.48;

/// [`TEMP_LSB_PER_C`] for host code in `f64` (the same decimal, not the `f32` widened).
pub const TEMP_LSB_PER_C_F64: f64 = 132.48;

/// °C from a raw TEMP_DATA reading: `raw / 132.48 + 25`.
pub fn temp_c_from_raw(raw: i16) -> f32 {
    f32::from(raw) / TEMP_LSB_PER_C + 25.0
}

/// The full scales of GYRO_FS_SEL 0..=7, ±deg/s (0 = ±2000 … 7 = ±15.625).
pub const GYRO_FULL_SCALES_DPS: [f64; 8] =
    [2000.0, 1000.0, 500.0, 250.0, 125.0, 62.5, 31.25, 15.625];

/// The operating temperature range, °C (datasheet).
pub const OPERATING_RANGE_C: [f64; 2] = [-40.0, 85.0];

/// Temperature sensitivity of the FIFO's 8-bit temperature, LSB/°C: `T = FIFO_TEMP/2.07 + 25`.
pub const FIFO_TEMP_LSB_PER_C: f32 = 2.07;

/// The value a data register holds when a sample is invalid.
pub const INVALID_SAMPLE: i16 = i16::MIN;

/// I2C address selected by the AP_AD0 pin.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Address {
    /// AP_AD0 low: 0x68.
    Ad0Low,
    /// AP_AD0 high: 0x69.
    Ad0High,
}

impl Address {
    /// The 7-bit address.
    pub fn addr(self) -> u8 {
        match self {
            Address::Ad0Low => 0x68,
            Address::Ad0High => 0x69,
        }
    }
}

/// Gyro full scale (GYRO_FS_SEL).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum GyroFs {
    /// ±2000 deg/s.
    Dps2000 = 0,
    /// ±1000 deg/s.
    Dps1000 = 1,
    /// ±500 deg/s.
    Dps500 = 2,
    /// ±250 deg/s.
    Dps250 = 3,
    /// ±125 deg/s.
    Dps125 = 4,
    /// ±62.5 deg/s.
    Dps62_5 = 5,
    /// ±31.25 deg/s.
    Dps31_25 = 6,
    /// ±15.625 deg/s.
    Dps15_625 = 7,
}

impl GyroFs {
    /// From the 3-bit code.
    pub fn from_code(code: u8) -> Option<GyroFs> {
        use GyroFs::*;
        [
            Dps2000, Dps1000, Dps500, Dps250, Dps125, Dps62_5, Dps31_25, Dps15_625,
        ]
        .get(usize::from(code))
        .copied()
    }

    /// Every full scale, in GYRO_FS_SEL order.
    pub const ALL: [GyroFs; 8] = [
        GyroFs::Dps2000,
        GyroFs::Dps1000,
        GyroFs::Dps500,
        GyroFs::Dps250,
        GyroFs::Dps125,
        GyroFs::Dps62_5,
        GyroFs::Dps31_25,
        GyroFs::Dps15_625,
    ];

    /// The full scale of ±`dps` deg/s, if it is one of [`GYRO_FULL_SCALES_DPS`].
    pub fn from_dps(dps: f64) -> Option<GyroFs> {
        GYRO_FULL_SCALES_DPS
            .iter()
            .position(|&f| f == dps)
            .map(|k| GyroFs::ALL[k])
    }

    /// The 3-bit code.
    pub fn code(self) -> u8 {
        self as u8
    }

    /// Full scale, ±deg/s.
    pub fn dps(self) -> f32 {
        GYRO_FULL_SCALES_DPS[self as usize] as f32
    }

    /// deg/s from raw counts: `raw · FS / 32768`.
    pub fn rate_dps(self, raw: i16) -> f32 {
        f32::from(raw) * self.dps() / 32768.0
    }

    /// Sensitivity, LSB per deg/s: `32768 / FS`.
    pub fn lsb_per_dps(self) -> f32 {
        32768.0 / self.dps()
    }
}

/// Gyro output data rate (GYRO_ODR).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum GyroOdr {
    /// 32 kHz.
    Hz32000 = 0x01,
    /// 16 kHz.
    Hz16000 = 0x02,
    /// 8 kHz.
    Hz8000 = 0x03,
    /// 4 kHz.
    Hz4000 = 0x04,
    /// 2 kHz.
    Hz2000 = 0x05,
    /// 1 kHz (reset default).
    Hz1000 = 0x06,
    /// 200 Hz.
    Hz200 = 0x07,
    /// 100 Hz.
    Hz100 = 0x08,
    /// 50 Hz.
    Hz50 = 0x09,
    /// 25 Hz.
    Hz25 = 0x0A,
    /// 12.5 Hz.
    Hz12_5 = 0x0B,
    /// 500 Hz.
    Hz500 = 0x0F,
}

impl GyroOdr {
    /// Every rate, fastest first.
    pub const ALL: [GyroOdr; 12] = [
        GyroOdr::Hz32000,
        GyroOdr::Hz16000,
        GyroOdr::Hz8000,
        GyroOdr::Hz4000,
        GyroOdr::Hz2000,
        GyroOdr::Hz1000,
        GyroOdr::Hz500,
        GyroOdr::Hz200,
        GyroOdr::Hz100,
        GyroOdr::Hz50,
        GyroOdr::Hz25,
        GyroOdr::Hz12_5,
    ];

    /// From the 4-bit code.
    pub fn from_code(code: u8) -> Option<GyroOdr> {
        GyroOdr::ALL.into_iter().find(|o| *o as u8 == code)
    }

    /// The 4-bit code.
    pub fn code(self) -> u8 {
        self as u8
    }

    /// The slowest rate at or above `hz` (the sensor samples at least as fast as a stream
    /// it feeds), or the fastest.
    pub fn at_least(hz: f32) -> GyroOdr {
        GyroOdr::ALL
            .into_iter()
            .rev()
            .find(|o| o.hz() >= hz)
            .unwrap_or(GyroOdr::Hz32000)
    }

    /// Rate, Hz.
    pub fn hz(self) -> f32 {
        match self {
            GyroOdr::Hz32000 => 32000.0,
            GyroOdr::Hz16000 => 16000.0,
            GyroOdr::Hz8000 => 8000.0,
            GyroOdr::Hz4000 => 4000.0,
            GyroOdr::Hz2000 => 2000.0,
            GyroOdr::Hz1000 => 1000.0,
            GyroOdr::Hz200 => 200.0,
            GyroOdr::Hz100 => 100.0,
            GyroOdr::Hz50 => 50.0,
            GyroOdr::Hz25 => 25.0,
            GyroOdr::Hz12_5 => 12.5,
            GyroOdr::Hz500 => 500.0,
        }
    }
}

/// Driver errors.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Error<E> {
    /// The bus failed.
    Bus(E),
    /// WHO_AM_I was not 0x6F: not an IIM-42652 (or not answering properly).
    WrongDevice(u8),
    /// A FIFO read buffer smaller than one packet, or a count the FIFO cannot hold.
    BadFifo,
}

/// Register access over I2C or SPI.
pub trait Interface {
    /// The bus error.
    type Error;
    /// Reads `buf.len()` registers from `start` (auto-increment).
    fn read(&mut self, start: u8, buf: &mut [u8]) -> Result<(), Self::Error>;
    /// Writes one register.
    fn write(&mut self, reg: u8, value: u8) -> Result<(), Self::Error>;
}

/// I2C access.
pub struct I2cInterface<I> {
    i2c: I,
    addr: u8,
}

impl<I: I2c> Interface for I2cInterface<I> {
    type Error = I::Error;
    fn read(&mut self, start: u8, buf: &mut [u8]) -> Result<(), I::Error> {
        self.i2c.write_read(self.addr, &[start], buf)
    }
    fn write(&mut self, reg: u8, value: u8) -> Result<(), I::Error> {
        self.i2c.write(self.addr, &[reg, value])
    }
}

/// SPI access (mode 0 or 3): bit 7 of the first byte set for a read.
pub struct SpiInterface<S> {
    spi: S,
}

impl<S: SpiDevice> Interface for SpiInterface<S> {
    type Error = S::Error;
    fn read(&mut self, start: u8, buf: &mut [u8]) -> Result<(), S::Error> {
        self.spi
            .transaction(&mut [Operation::Write(&[start | 0x80]), Operation::Read(buf)])
    }
    fn write(&mut self, reg: u8, value: u8) -> Result<(), S::Error> {
        self.spi.write(&[reg & 0x7F, value])
    }
}

/// One reading, raw counts.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RawReading {
    /// GYRO_DATA x, y, z.
    pub gyro: [i16; 3],
    /// TEMP_DATA.
    pub temp: i16,
}

/// One reading, scaled; an axis holding the invalid marker 0x8000 is `None`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reading {
    /// Rate, deg/s, x y z.
    pub rate_dps: [Option<f32>; 3],
    /// Temperature, °C.
    pub temp_c: f32,
    /// The raw counts behind it.
    pub raw: RawReading,
}

/// A parsed 16-byte FIFO packet (header, accel, gyro, temperature, timestamp).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FifoPacket {
    /// Raw gyro counts; `None` where the sensor marked the sample invalid (0x8000).
    pub gyro: [Option<i16>; 3],
    /// 8-bit FIFO temperature.
    pub temp_raw: i8,
    /// Timestamp field.
    pub timestamp: u16,
}

impl FifoPacket {
    /// °C of the FIFO temperature: `raw / 2.07 + 25`.
    pub fn temp_c(&self) -> f32 {
        f32::from(self.temp_raw) / FIFO_TEMP_LSB_PER_C + 25.0
    }
}

/// Why a FIFO packet was not data.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FifoError {
    /// Header bit 7: the FIFO is empty.
    Empty,
    /// The header does not announce a 16-byte packet with gyro data.
    Header(u8),
}

/// FIFO packet length with accel, gyro, temperature and timestamp (packet structure 3).
pub const FIFO_PACKET_LEN: usize = 16;

/// Parses one 16-byte FIFO packet (data big endian, as after reset).
pub fn parse_fifo_packet(p: &[u8; FIFO_PACKET_LEN]) -> Result<FifoPacket, FifoError> {
    let h = p[0];
    if h & 0x80 != 0 {
        return Err(FifoError::Empty);
    }
    // HEADER_ACCEL (bit 6) and HEADER_GYRO (bit 5) both set, HEADER_20 (bit 4) clear
    if h & 0x70 != 0x60 {
        return Err(FifoError::Header(h));
    }
    let word = |i: usize| i16::from_be_bytes([p[i], p[i + 1]]);
    let valid = |v: i16| (v != INVALID_SAMPLE).then_some(v);
    Ok(FifoPacket {
        gyro: [valid(word(7)), valid(word(9)), valid(word(11))],
        temp_raw: p[13] as i8,
        timestamp: u16::from_be_bytes([p[14], p[15]]),
    })
}

/// The driver.
pub struct Iim42652<IF> {
    iface: IF,
    fs: GyroFs,
    odr: GyroOdr,
}

impl<I: I2c> Iim42652<I2cInterface<I>> {
    /// A driver on I2C at the address set by AP_AD0.
    pub fn new_i2c(i2c: I, address: Address) -> Self {
        Self::new(I2cInterface {
            i2c,
            addr: address.addr(),
        })
    }

    /// Gives the bus back.
    pub fn release_i2c(self) -> I {
        self.iface.i2c
    }
}

impl<S: SpiDevice> Iim42652<SpiInterface<S>> {
    /// A driver on SPI.
    pub fn new_spi(spi: S) -> Self {
        Self::new(SpiInterface { spi })
    }

    /// Gives the bus back.
    pub fn release_spi(self) -> S {
        self.iface.spi
    }
}

impl<IF: Interface> Iim42652<IF> {
    /// A driver on any [`Interface`]; the sensor's reset configuration (±2000 deg/s, 1 kHz).
    pub fn new(iface: IF) -> Self {
        Self {
            iface,
            fs: GyroFs::Dps2000,
            odr: GyroOdr::Hz1000,
        }
    }

    fn rd(&mut self, reg: u8, buf: &mut [u8]) -> Result<(), Error<IF::Error>> {
        self.iface.read(reg, buf).map_err(Error::Bus)
    }

    fn wr(&mut self, reg: u8, v: u8) -> Result<(), Error<IF::Error>> {
        self.iface.write(reg, v).map_err(Error::Bus)
    }

    /// WHO_AM_I.
    pub fn who_am_i(&mut self) -> Result<u8, Error<IF::Error>> {
        let mut b = [0u8];
        self.rd(reg::WHO_AM_I, &mut b)?;
        Ok(b[0])
    }

    /// Soft reset (DEVICE_CONFIG bit 0), then the 1 ms the datasheet asks before access.
    pub fn soft_reset(&mut self, delay: &mut impl DelayNs) -> Result<(), Error<IF::Error>> {
        self.wr(reg::DEVICE_CONFIG, 0x01)?;
        delay.delay_ms(1);
        self.fs = GyroFs::Dps2000;
        self.odr = GyroOdr::Hz1000;
        Ok(())
    }

    /// Reset, check WHO_AM_I, select bank 0, set full scale and ODR, gyro in low-noise mode
    /// with the temperature sensor on, and wait the 45 ms gyro start-up.
    pub fn init(
        &mut self,
        delay: &mut impl DelayNs,
        fs: GyroFs,
        odr: GyroOdr,
    ) -> Result<(), Error<IF::Error>> {
        self.soft_reset(delay)?;
        let id = self.who_am_i()?;
        if id != WHO_AM_I_VALUE {
            return Err(Error::WrongDevice(id));
        }
        self.wr(reg::REG_BANK_SEL, 0)?;
        self.set_gyro_config(fs, odr)?;
        // GYRO_MODE = 11 (low noise), ACCEL off, TEMP_DIS = 0
        self.wr(reg::PWR_MGMT0, 0x0C)?;
        delay.delay_ms(45);
        Ok(())
    }

    /// Writes GYRO_CONFIG0 = FS_SEL << 5 | ODR.
    pub fn set_gyro_config(&mut self, fs: GyroFs, odr: GyroOdr) -> Result<(), Error<IF::Error>> {
        self.wr(reg::GYRO_CONFIG0, ((fs as u8) << 5) | odr as u8)?;
        self.fs = fs;
        self.odr = odr;
        Ok(())
    }

    /// Current full scale.
    pub fn full_scale(&self) -> GyroFs {
        self.fs
    }

    /// Current ODR.
    pub fn odr(&self) -> GyroOdr {
        self.odr
    }

    /// Raw temperature and gyro counts: one burst read of TEMP_DATA1 … GYRO_DATA_Z0
    /// (0x1D–0x2A, accel in between skipped), big endian.
    pub fn read_raw(&mut self) -> Result<RawReading, Error<IF::Error>> {
        let mut b = [0u8; 14];
        self.rd(reg::TEMP_DATA1, &mut b)?;
        let w = |i: usize| i16::from_be_bytes([b[i], b[i + 1]]);
        Ok(RawReading {
            temp: w(0),
            gyro: [w(8), w(10), w(12)],
        })
    }

    /// Scaled reading: `rate_dps = raw / (32768/FS)`, `temp_c = raw / 132.48 + 25`; invalid
    /// axes (0x8000) are `None`.
    pub fn read(&mut self) -> Result<Reading, Error<IF::Error>> {
        let raw = self.read_raw()?;
        let k = self.fs.lsb_per_dps();
        let s = |v: i16| (v != INVALID_SAMPLE).then(|| f32::from(v) / k);
        Ok(Reading {
            rate_dps: [s(raw.gyro[0]), s(raw.gyro[1]), s(raw.gyro[2])],
            temp_c: temp_c_from_raw(raw.temp),
            raw,
        })
    }

    /// FIFO in stream mode with accel, gyro, temperature and timestamp (16-byte packets),
    /// after a flush.
    pub fn enable_fifo(&mut self) -> Result<(), Error<IF::Error>> {
        self.wr(reg::FIFO_CONFIG1, 0x0F)?;
        self.wr(reg::SIGNAL_PATH_RESET, 0x02)?;
        self.wr(reg::FIFO_CONFIG, 0x40)
    }

    /// Bytes in the FIFO.
    pub fn fifo_count(&mut self) -> Result<u16, Error<IF::Error>> {
        let mut b = [0u8; 2];
        self.rd(reg::FIFO_COUNTH, &mut b)?;
        Ok(u16::from_be_bytes(b))
    }

    /// Reads whole packets into `buf` (a multiple of 16 bytes is used); returns how many.
    /// Parse each with [`parse_fifo_packet`].
    pub fn read_fifo(&mut self, buf: &mut [u8]) -> Result<usize, Error<IF::Error>> {
        if buf.len() < FIFO_PACKET_LEN {
            return Err(Error::BadFifo);
        }
        let count = usize::from(self.fifo_count()?);
        if count > 2080 {
            return Err(Error::BadFifo);
        }
        let packets = (count / FIFO_PACKET_LEN).min(buf.len() / FIFO_PACKET_LEN);
        if packets > 0 {
            self.rd(reg::FIFO_DATA, &mut buf[..packets * FIFO_PACKET_LEN])?;
        }
        Ok(packets)
    }
}

#[cfg(test)]
mod facts {
    use super::*;

    #[test]
    fn full_scales_and_rates_from_their_one_table() {
        for (k, fs) in GyroFs::ALL.iter().enumerate() {
            assert_eq!(fs.code() as usize, k);
            assert_eq!(GyroFs::from_code(fs.code()), Some(*fs));
            assert_eq!(GyroFs::from_dps(GYRO_FULL_SCALES_DPS[k]), Some(*fs));
            assert_eq!(f64::from(fs.dps()), GYRO_FULL_SCALES_DPS[k]);
            assert_eq!(fs.dps(), 2000.0 / (1u32 << k) as f32);
        }
        assert_eq!(GyroFs::from_dps(300.0), None);
        assert_eq!(GyroFs::Dps250.rate_dps(16384), 125.0);
        // the slowest output rate at or above a stream rate
        for (hz, odr) in [
            (1.0, GyroOdr::Hz12_5),
            (12.0, GyroOdr::Hz12_5),
            (13.0, GyroOdr::Hz25),
            (100.0, GyroOdr::Hz100),
            (101.0, GyroOdr::Hz200),
            (300.0, GyroOdr::Hz500),
            (1000.0, GyroOdr::Hz1000),
            (5000.0, GyroOdr::Hz8000),
            (1e6, GyroOdr::Hz32000),
        ] {
            assert_eq!(GyroOdr::at_least(hz), odr, "{hz}");
        }
        for o in GyroOdr::ALL {
            assert_eq!(GyroOdr::from_code(o.code()), Some(o));
        }
        assert_eq!(temp_c_from_raw(0), 25.0);
        assert_eq!(f64::from(TEMP_LSB_PER_C), TEMP_LSB_PER_C_F64 as f32 as f64);
    }
}
