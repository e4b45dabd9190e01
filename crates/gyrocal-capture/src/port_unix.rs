//! The serial port and pseudo-terminal on Linux and macOS: termios raw mode, poll with
//! timeout, through rustix's safe calls.

use super::ReadOutcome;
use rustix::event::{poll, PollFd, PollFlags, Timespec};
use rustix::fs::{Mode, OFlags};
use rustix::io::Errno;
use rustix::termios::{ControlModes, OptionalActions, QueueSelector, SpecialCodeIndex};
use std::io;
use std::os::fd::{AsFd, OwnedFd};
use std::path::Path;

/// An open port.
pub struct Port {
    fd: OwnedFd,
}

/// Puts a terminal in raw mode (no echo, no line editing, 8N1, reads return at once) at
/// `baud` (any rate the driver takes).
pub fn make_raw(fd: impl AsFd, baud: Option<u32>) -> io::Result<()> {
    let mut t = rustix::termios::tcgetattr(&fd)?;
    t.make_raw();
    t.control_modes |= ControlModes::CLOCAL | ControlModes::CREAD;
    t.special_codes[SpecialCodeIndex::VMIN] = 0;
    t.special_codes[SpecialCodeIndex::VTIME] = 0;
    if let Some(b) = baud {
        t.set_speed(b).map_err(|_| {
            io::Error::new(
                io::ErrorKind::InvalidInput,
                format!("unsupported baud rate {b}"),
            )
        })?;
    }
    rustix::termios::tcsetattr(&fd, OptionalActions::Now, &t)?;
    Ok(())
}

impl Port {
    /// Opens a serial device or PTY slave in raw mode (`baud` ignored by PTYs).
    pub fn open(path: &Path, baud: u32) -> io::Result<Port> {
        let fd = rustix::fs::open(
            path,
            OFlags::RDWR | OFlags::NOCTTY | OFlags::NONBLOCK | OFlags::CLOEXEC,
            Mode::empty(),
        )?;
        // a PTY ignores the speed; a real port needs it
        if make_raw(&fd, Some(baud)).is_err() {
            make_raw(&fd, None)?;
        }
        // drop whatever the board sent before we listened
        let _ = rustix::termios::tcflush(&fd, QueueSelector::IFlush);
        Ok(Port { fd })
    }

    /// From an fd already set up (the emulator's PTY master).
    pub fn from_fd(fd: OwnedFd) -> Port {
        Port { fd }
    }

    /// Reads what is there, waiting up to `timeout_ms`.
    pub fn read(&mut self, buf: &mut [u8], timeout_ms: i32) -> io::Result<ReadOutcome> {
        let timeout = Timespec {
            tv_sec: i64::from(timeout_ms.max(0) / 1000),
            tv_nsec: i64::from(timeout_ms.max(0) % 1000) * 1_000_000,
        };
        let mut fds = [PollFd::new(&self.fd, PollFlags::IN)];
        match poll(&mut fds, Some(&timeout)) {
            Ok(0) | Err(Errno::INTR) => return Ok(ReadOutcome::Timeout),
            Ok(_) => {}
            Err(e) => return Err(e.into()),
        }
        let got = fds[0].revents();
        if !got.contains(PollFlags::IN)
            && got.intersects(PollFlags::HUP | PollFlags::ERR | PollFlags::NVAL)
        {
            return Ok(ReadOutcome::Gone);
        }
        match rustix::io::read(&self.fd, &mut *buf) {
            Ok(0) => Ok(ReadOutcome::Gone),
            Ok(n) => Ok(ReadOutcome::Data(n)),
            Err(Errno::AGAIN | Errno::INTR) => Ok(ReadOutcome::Timeout),
            Err(Errno::IO | Errno::NXIO | Errno::NODEV) => Ok(ReadOutcome::Gone),
            Err(e) => Err(e.into()),
        }
    }

    /// Writes all of `data` (waiting while the port is busy, up to 1 s).
    pub fn write_all(&mut self, data: &[u8]) -> io::Result<()> {
        let mut off = 0;
        let start = std::time::Instant::now();
        while off < data.len() {
            match rustix::io::write(&self.fd, &data[off..]) {
                Ok(n) if n > 0 => off += n,
                Ok(_) | Err(Errno::AGAIN | Errno::INTR) if start.elapsed().as_secs() < 1 => {
                    std::thread::sleep(std::time::Duration::from_millis(1));
                }
                Ok(_) => return Err(io::ErrorKind::WriteZero.into()),
                Err(e) => return Err(e.into()),
            }
        }
        Ok(())
    }

    /// Non-blocking write of as much as fits; returns bytes written (0 when full or nobody
    /// listens).
    pub fn try_write(&mut self, data: &[u8]) -> usize {
        rustix::io::write(&self.fd, data).unwrap_or(0)
    }
}

/// A new pseudo-terminal: (master, slave kept open, slave path).
pub fn open_pty() -> io::Result<(OwnedFd, OwnedFd, String)> {
    use rustix::pty::OpenptFlags;
    let master = rustix::pty::openpt(OpenptFlags::RDWR | OpenptFlags::NOCTTY)?;
    rustix::pty::grantpt(&master)?;
    rustix::pty::unlockpt(&master)?;
    let name = rustix::pty::ptsname(&master, Vec::new())?;
    let path = name.to_string_lossy().into_owned();
    let slave = rustix::fs::open(
        name.as_c_str(),
        OFlags::RDWR | OFlags::NOCTTY | OFlags::CLOEXEC,
        Mode::empty(),
    )?;
    make_raw(&slave, None)?;
    make_raw(&master, None)?;
    let flags = rustix::fs::fcntl_getfl(&master)?;
    rustix::fs::fcntl_setfl(&master, flags | OFlags::NONBLOCK)?;
    Ok((master, slave, path))
}
