//! The driver on embedded-hal-mock buses. The register map is typed in again here from the
//! datasheet (DS-000440, user bank 0), so a wrong constant in the driver fails a test.
use embedded_hal::delay::DelayNs;
use embedded_hal_mock::eh1::i2c::{Mock as I2cMock, Transaction as I2cT};
use embedded_hal_mock::eh1::spi::{Mock as SpiMock, Transaction as SpiT};
use iim42652::*;

const DEVICE_CONFIG: u8 = 0x11;
const TEMP_DATA1: u8 = 0x1D;
const FIFO_COUNTH: u8 = 0x2E;
const FIFO_DATA: u8 = 0x30;
const FIFO_CONFIG: u8 = 0x16;
const SIGNAL_PATH_RESET: u8 = 0x4B;
const PWR_MGMT0: u8 = 0x4E;
const GYRO_CONFIG0: u8 = 0x4F;
const FIFO_CONFIG1: u8 = 0x5F;
const WHO_AM_I: u8 = 0x75;
const REG_BANK_SEL: u8 = 0x76;
const ADDR: u8 = 0x68;

struct Delay(u64);
impl DelayNs for Delay {
    fn delay_ns(&mut self, ns: u32) {
        self.0 += u64::from(ns);
    }
}

fn init_transactions(who: u8) -> Vec<I2cT> {
    let mut t = vec![
        I2cT::write(ADDR, vec![DEVICE_CONFIG, 0x01]),
        I2cT::write_read(ADDR, vec![WHO_AM_I], vec![who]),
    ];
    if who == 0x6F {
        t.extend([
            I2cT::write(ADDR, vec![REG_BANK_SEL, 0x00]),
            // ±250 deg/s = FS_SEL 3, 100 Hz = ODR 0b1000
            I2cT::write(ADDR, vec![GYRO_CONFIG0, (3 << 5) | 0x08]),
            I2cT::write(ADDR, vec![PWR_MGMT0, 0b0000_1100]),
        ]);
    }
    t
}

#[test]
fn init_configures_and_reads_scaled_data() {
    let mut t = init_transactions(0x6F);
    // temp 0x0000 (25 °C), accel ignored, gyro x = +131 counts, y = −32768 (invalid), z = 16384
    let mut burst = vec![0x01, 0x4B]; // TEMP_DATA = 331 -> 25 + 331/132.48
    burst.extend([0u8; 6]);
    burst.extend([0x00, 0x83, 0x80, 0x00, 0x40, 0x00]);
    t.push(I2cT::write_read(ADDR, vec![TEMP_DATA1], burst));
    let mut i2c = I2cMock::new(&t);
    let mut imu = Iim42652::new_i2c(i2c.clone(), Address::Ad0Low);
    let mut delay = Delay(0);
    imu.init(&mut delay, GyroFs::Dps250, GyroOdr::Hz100)
        .unwrap();
    assert!(delay.0 >= 46_000_000, "reset 1 ms + gyro start-up 45 ms");
    let r = imu.read().unwrap();
    let lsb = 32768.0 / 250.0;
    assert_eq!(r.raw.gyro, [131, i16::MIN, 16384]);
    assert!((r.rate_dps[0].unwrap() - 131.0 / lsb).abs() < 1e-6);
    assert_eq!(
        r.rate_dps[1], None,
        "0x8000 is reported as invalid, not as data"
    );
    assert!((r.rate_dps[2].unwrap() - 125.0).abs() < 1e-4);
    assert!((r.temp_c - (25.0 + 331.0 / 132.48)).abs() < 1e-5);
    i2c.done();
}

#[test]
fn wrong_device_is_an_error() {
    // an ICM-42688 answers 0x47
    let t = init_transactions(0x47);
    let mut i2c = I2cMock::new(&t);
    let mut imu = Iim42652::new_i2c(i2c.clone(), Address::Ad0Low);
    assert_eq!(
        imu.init(&mut Delay(0), GyroFs::Dps250, GyroOdr::Hz100),
        Err(Error::WrongDevice(0x47))
    );
    i2c.done();
}

#[test]
fn bus_errors_pass_through() {
    let t = [I2cT::write_read(0x69, vec![WHO_AM_I], vec![0])
        .with_error(embedded_hal::i2c::ErrorKind::Other)];
    let mut i2c = I2cMock::new(&t);
    let mut imu = Iim42652::new_i2c(i2c.clone(), Address::Ad0High);
    assert!(matches!(imu.who_am_i(), Err(Error::Bus(_))));
    i2c.done();
}

#[test]
fn spi_sets_the_read_bit() {
    let t = [
        SpiT::transaction_start(),
        SpiT::write_vec(vec![WHO_AM_I | 0x80]),
        SpiT::read_vec(vec![0x6F]),
        SpiT::transaction_end(),
        SpiT::transaction_start(),
        SpiT::write_vec(vec![GYRO_CONFIG0, (7 << 5) | 0x0B]),
        SpiT::transaction_end(),
    ];
    let mut spi = SpiMock::new(&t);
    let mut imu = Iim42652::new_spi(spi.clone());
    assert_eq!(imu.who_am_i().unwrap(), 0x6F);
    imu.set_gyro_config(GyroFs::Dps15_625, GyroOdr::Hz12_5)
        .unwrap();
    assert_eq!(imu.full_scale().dps(), 15.625);
    spi.done();
}

#[test]
fn fifo_packets_are_read_and_parsed() {
    let pk = |gx: i16, gy: i16, gz: i16, temp: i8, ts: u16| {
        let mut p = vec![0x68u8]; // accel + gyro + timestamp fields (HEADER_TIMESTAMP 10)
        p.extend([0u8; 6]);
        for g in [gx, gy, gz] {
            p.extend(g.to_be_bytes());
        }
        p.push(temp as u8);
        p.extend(ts.to_be_bytes());
        p
    };
    let mut data = pk(100, -200, 300, 21, 1000);
    data.extend(pk(i16::MIN, 5, -5, -4, 1010));
    let t = [
        I2cT::write(ADDR, vec![FIFO_CONFIG1, 0x0F]),
        I2cT::write(ADDR, vec![SIGNAL_PATH_RESET, 0x02]),
        I2cT::write(ADDR, vec![FIFO_CONFIG, 0x40]),
        I2cT::write_read(ADDR, vec![FIFO_COUNTH], vec![0x00, 40]), // 2.5 packets
        I2cT::write_read(ADDR, vec![FIFO_DATA], data.clone()),
    ];
    let mut i2c = I2cMock::new(&t);
    let mut imu = Iim42652::new_i2c(i2c.clone(), Address::Ad0Low);
    imu.enable_fifo().unwrap();
    let mut buf = [0u8; 64];
    assert_eq!(imu.read_fifo(&mut buf).unwrap(), 2, "only whole packets");
    let p0 = parse_fifo_packet(buf[..16].try_into().unwrap()).unwrap();
    assert_eq!(p0.gyro, [Some(100), Some(-200), Some(300)]);
    assert_eq!(p0.timestamp, 1000);
    assert!((p0.temp_c() - (25.0 + 21.0 / 2.07)).abs() < 1e-5);
    let p1 = parse_fifo_packet(buf[16..32].try_into().unwrap()).unwrap();
    assert_eq!(p1.gyro[0], None, "invalid samples are flagged");
    let mut empty = [0u8; 16];
    empty[0] = 0x80;
    assert_eq!(parse_fifo_packet(&empty), Err(FifoError::Empty));
    assert_eq!(parse_fifo_packet(&[0x10; 16]), Err(FifoError::Header(0x10)));
    i2c.done();
}

#[test]
fn codes_and_scales() {
    for code in 0..8 {
        let fs = GyroFs::from_code(code).unwrap();
        assert_eq!(fs as u8, code);
        assert_eq!(
            fs.dps(),
            [2000.0, 1000.0, 500.0, 250.0, 125.0, 62.5, 31.25, 15.625][code as usize]
        );
    }
    assert!(GyroFs::from_code(8).is_none());
    assert_eq!(GyroOdr::from_code(0x08), Some(GyroOdr::Hz100));
    assert_eq!(GyroOdr::from_code(0x0F).unwrap().hz(), 500.0);
    assert!(GyroOdr::from_code(0x0C).is_none());
    assert_eq!(Address::Ad0High.addr(), 0x69);
}
