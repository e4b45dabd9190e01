//! The serial port and pseudo-terminal on Linux and macOS: termios raw mode, poll with
//! timeout.
//!
//! Unsafe code: the libc calls (open, termios, poll, read, write, openpty, fcntl) on file
//! descriptors this module owns, each with its SAFETY note.
#![allow(unsafe_code)]

use super::ReadOutcome;
use std::ffi::CString;
use std::io;
use std::os::fd::{AsRawFd, FromRawFd, OwnedFd, RawFd};
use std::path::Path;

/// An open port.
pub struct Port {
    fd: OwnedFd,
}

fn baud_const(baud: u32) -> Option<libc::speed_t> {
    Some(match baud {
        9600 => libc::B9600,
        19200 => libc::B19200,
        38400 => libc::B38400,
        57600 => libc::B57600,
        115200 => libc::B115200,
        230400 => libc::B230400,
        #[cfg(target_os = "linux")]
        460800 => libc::B460800,
        #[cfg(target_os = "linux")]
        921600 => libc::B921600,
        #[cfg(target_os = "linux")]
        1000000 => libc::B1000000,
        #[cfg(target_os = "linux")]
        2000000 => libc::B2000000,
        _ => return None,
    })
}

/// Puts a terminal fd in raw mode (no echo, no line editing, 8N1) at `baud`.
pub fn make_raw(fd: RawFd, baud: Option<u32>) -> io::Result<()> {
    // SAFETY: termios is plain data; tcgetattr fills it for a valid fd.
    let mut t: libc::termios = unsafe { std::mem::zeroed() };
    if unsafe { libc::tcgetattr(fd, &mut t) } != 0 {
        return Err(io::Error::last_os_error());
    }
    unsafe { libc::cfmakeraw(&mut t) };
    t.c_cflag |= libc::CLOCAL | libc::CREAD;
    t.c_cc[libc::VMIN] = 0;
    t.c_cc[libc::VTIME] = 0;
    if let Some(b) = baud {
        let speed = baud_const(b).ok_or_else(|| {
            io::Error::new(
                io::ErrorKind::InvalidInput,
                format!("unsupported baud rate {b}"),
            )
        })?;
        unsafe {
            libc::cfsetispeed(&mut t, speed);
            libc::cfsetospeed(&mut t, speed);
        }
    }
    if unsafe { libc::tcsetattr(fd, libc::TCSANOW, &t) } != 0 {
        return Err(io::Error::last_os_error());
    }
    Ok(())
}

impl Port {
    /// Opens a serial device or PTY slave in raw mode (`baud` ignored by PTYs).
    pub fn open(path: &Path, baud: u32) -> io::Result<Port> {
        let c = CString::new(path.as_os_str().as_encoded_bytes())
            .map_err(|_| io::Error::new(io::ErrorKind::InvalidInput, "path contains a NUL byte"))?;
        // SAFETY: a valid C string; the fd is owned below.
        let fd = unsafe {
            libc::open(
                c.as_ptr(),
                libc::O_RDWR | libc::O_NOCTTY | libc::O_NONBLOCK | libc::O_CLOEXEC,
            )
        };
        if fd < 0 {
            return Err(io::Error::last_os_error());
        }
        let fd = unsafe { OwnedFd::from_raw_fd(fd) };
        // a PTY ignores the speed; a real port needs it
        if make_raw(fd.as_raw_fd(), Some(baud)).is_err() {
            make_raw(fd.as_raw_fd(), None)?;
        }
        // drop whatever the board sent before we listened
        unsafe { libc::tcflush(fd.as_raw_fd(), libc::TCIFLUSH) };
        Ok(Port { fd })
    }

    /// From an fd already set up (the emulator's PTY master).
    pub fn from_fd(fd: OwnedFd) -> Port {
        Port { fd }
    }

    /// Reads what is there, waiting up to `timeout_ms`.
    pub fn read(&mut self, buf: &mut [u8], timeout_ms: i32) -> io::Result<ReadOutcome> {
        let mut p = libc::pollfd {
            fd: self.fd.as_raw_fd(),
            events: libc::POLLIN,
            revents: 0,
        };
        // SAFETY: one valid pollfd.
        let r = unsafe { libc::poll(&mut p, 1, timeout_ms) };
        if r < 0 {
            let e = io::Error::last_os_error();
            return if e.kind() == io::ErrorKind::Interrupted {
                Ok(ReadOutcome::Timeout)
            } else {
                Err(e)
            };
        }
        if r == 0 {
            return Ok(ReadOutcome::Timeout);
        }
        if p.revents & libc::POLLIN == 0
            && p.revents & (libc::POLLHUP | libc::POLLERR | libc::POLLNVAL) != 0
        {
            return Ok(ReadOutcome::Gone);
        }
        // SAFETY: buf is valid for buf.len() bytes.
        let n = unsafe { libc::read(self.fd.as_raw_fd(), buf.as_mut_ptr().cast(), buf.len()) };
        if n > 0 {
            return Ok(ReadOutcome::Data(n as usize));
        }
        if n == 0 {
            return Ok(ReadOutcome::Gone);
        }
        let e = io::Error::last_os_error();
        match e.raw_os_error() {
            Some(libc::EAGAIN) | Some(libc::EINTR) => Ok(ReadOutcome::Timeout),
            Some(libc::EIO) | Some(libc::ENXIO) | Some(libc::ENODEV) => Ok(ReadOutcome::Gone),
            _ => Err(e),
        }
    }

    /// Writes all of `data` (waiting while the port is busy, up to 1 s).
    pub fn write_all(&mut self, data: &[u8]) -> io::Result<()> {
        let mut off = 0;
        let start = std::time::Instant::now();
        while off < data.len() {
            // SAFETY: valid slice.
            let n = unsafe {
                libc::write(
                    self.fd.as_raw_fd(),
                    data[off..].as_ptr().cast(),
                    data.len() - off,
                )
            };
            if n > 0 {
                off += n as usize;
                continue;
            }
            let e = io::Error::last_os_error();
            match e.raw_os_error() {
                Some(libc::EAGAIN) | Some(libc::EINTR) if start.elapsed().as_secs() < 1 => {
                    std::thread::sleep(std::time::Duration::from_millis(1));
                }
                _ => return Err(e),
            }
        }
        Ok(())
    }

    /// Non-blocking write of as much as fits; returns bytes written (0 when full or nobody
    /// listens).
    pub fn try_write(&mut self, data: &[u8]) -> usize {
        // SAFETY: valid slice.
        let n = unsafe { libc::write(self.fd.as_raw_fd(), data.as_ptr().cast(), data.len()) };
        if n > 0 {
            n as usize
        } else {
            0
        }
    }
}

/// A new pseudo-terminal: (master, slave fd kept open, slave path).
pub fn open_pty() -> io::Result<(OwnedFd, OwnedFd, String)> {
    let mut master: libc::c_int = -1;
    let mut slave: libc::c_int = -1;
    let mut name = [0 as libc::c_char; 128];
    // SAFETY: out-pointers valid; name buffer large enough for /dev/pts/N.
    let r = unsafe {
        libc::openpty(
            &mut master,
            &mut slave,
            name.as_mut_ptr(),
            std::ptr::null_mut(),
            std::ptr::null_mut(),
        )
    };
    if r != 0 {
        return Err(io::Error::last_os_error());
    }
    let master = unsafe { OwnedFd::from_raw_fd(master) };
    let slave = unsafe { OwnedFd::from_raw_fd(slave) };
    make_raw(slave.as_raw_fd(), None)?;
    make_raw(master.as_raw_fd(), None)?;
    // SAFETY: set O_NONBLOCK on our own fd.
    unsafe {
        let fl = libc::fcntl(master.as_raw_fd(), libc::F_GETFL);
        libc::fcntl(master.as_raw_fd(), libc::F_SETFL, fl | libc::O_NONBLOCK);
    }
    let path = unsafe { std::ffi::CStr::from_ptr(name.as_ptr()) }
        .to_string_lossy()
        .into_owned();
    Ok((master, slave, path))
}
