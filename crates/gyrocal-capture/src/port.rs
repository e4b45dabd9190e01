//! A serial port as a raw byte pipe with read timeouts: termios through rustix on Linux and
//! macOS (which also serves the emulator's pseudo-terminal), the serialport crate on
//! Windows (COM ports).

/// What a read found.
#[derive(Debug, PartialEq, Eq)]
pub enum ReadOutcome {
    /// Bytes read.
    Data(usize),
    /// Nothing within the timeout.
    Timeout,
    /// The other end is gone (EOF, hang-up, I/O error): a pulled cable or a dead emulator.
    Gone,
}

#[cfg(unix)]
#[path = "port_unix.rs"]
mod imp;

#[cfg(windows)]
#[path = "port_windows.rs"]
mod imp;

pub use imp::Port;
#[cfg(unix)]
pub use imp::{make_raw, open_pty};
