//! OBC simulator for the gyroscope tests (the lab procedure's set-up): the PC sends
//! commands over the ST-LINK virtual COM port (USART2, PA2/PA3, 115200 8N1); the board reads
//! the IIM-42652 on I2C1 (PB8 = SCL, PB9 = SDA, 400 kHz, 4.7 kΩ pull-ups) and streams
//! samples in the gyrocal wire protocol, through the same averaging filter and calibration
//! code the host uses.
#![no_std]
#![no_main]

mod cal;

use cortex_m_rt::entry;
use embassy_stm32::i2c::{self, I2c};
use embassy_stm32::time::Hertz;
use embassy_stm32::usart::{self, Uart};
use embassy_time::{Delay, Instant};
use embedded_hal_nb::serial::Read as _;
use gyrocal_board::{Board, DEFAULT_CONFIG};
use gyrocal_proto::{Command, Decoder, Message, MAX_FRAME};
use iim42652::{Address, GyroFs, GyroOdr, Iim42652};
use panic_rtt_target as _;
use rtt_target::{rprintln, rtt_init_print};

/// Firmware version reported in Pong (major << 8 | minor).
const FIRMWARE: u16 = 0x0101;

#[entry]
fn main() -> ! {
    rtt_init_print!();
    let p = embassy_stm32::init(Default::default());
    let mut uc = usart::Config::default();
    uc.baudrate = 115_200;
    let Ok(mut uart) = Uart::new_blocking(p.USART2, p.PA3, p.PA2, uc) else {
        halt("USART2 (PA2/PA3) would not start at 115200 8N1")
    };
    let mut ic = i2c::Config::default();
    ic.frequency = Hertz::khz(400);
    let i2c = I2c::new_blocking(p.I2C1, p.PB8, p.PB9, ic);
    let mut imu = Iim42652::new_i2c(i2c, Address::Ad0Low);
    let mut delay = Delay;

    let sensor_ok = imu.init(&mut delay, GyroFs::Dps250, GyroOdr::Hz100).is_ok();
    let who_am_i = imu.who_am_i().unwrap_or(0);
    // commands, limits, averaging and invalid samples: the state machine the host emulator
    // runs too (gyrocal-board)
    let calibration = cfg!(feature = "calibrate").then_some(cal::CALIBRATION);
    let Some(mut board) = Board::new(DEFAULT_CONFIG, FIRMWARE, who_am_i, sensor_ok, calibration)
    else {
        halt("the default configuration is outside the board's limits")
    };
    rprintln!(
        "gyrocal firmware {:#06x}: IIM-42652 {} (WHO_AM_I {:#04x})",
        FIRMWARE,
        if sensor_ok { "ready" } else { "not answering" },
        who_am_i
    );
    let mut decoder = Decoder::new();
    let mut frame = [0u8; MAX_FRAME];

    loop {
        // commands from the PC
        while let Ok(b) = uart.read() {
            let Some(Ok(packet)) = decoder.push(b) else {
                continue;
            };
            let cmd = Command::parse(&packet);
            let reply = board.handle(packet.kind, cmd, &mut imu, Instant::now().as_micros());
            send(&mut uart, &mut frame, &reply);
        }
        // the stream, on the board's schedule (late slots served, stale ones skipped and
        // flagged OVERRUN: gyrocal_board::Schedule)
        if let Some(tick) = board.due(Instant::now().as_micros()) {
            if let Some(s) = board.sample(&mut imu, tick.at_us, tick.overrun()) {
                send(&mut uart, &mut frame, &Message::Sample(s));
            }
        }
    }
}

fn send(
    uart: &mut Uart<'_, embassy_stm32::mode::Blocking>,
    buf: &mut [u8; MAX_FRAME],
    m: &Message,
) {
    let n = m.encode(buf);
    let _ = uart.blocking_write(&buf[..n]);
}

/// Stops with `why` on RTT (a debugger attached through the ST-LINK reads it).
fn halt(why: &str) -> ! {
    rprintln!("gyrocal firmware halted: {}", why);
    loop {
        cortex_m::asm::wfi();
    }
}
