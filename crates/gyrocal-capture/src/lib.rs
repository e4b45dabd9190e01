//! # gyrocal-capture — from the board's serial port to a session CSV
//!
//! [`capture()`] records sessions crash-safely over a serial port or PTY; [`emulator`] is a
//! board on a pseudo-terminal that speaks the same protocol ([`gyrocal_proto`]), so the
//! whole chain is testable without hardware.
#![deny(missing_docs)]

pub mod capture;
pub mod live;
// the emulator serves a pseudo-terminal: Linux and macOS
#[cfg(unix)]
pub mod emulator;
pub mod port;

pub use capture::{
    capture, capture_observed, install_stop_signals, CaptureError, CaptureFailure, CaptureOptions,
    LinkError, Observer, Progress, Summary,
};
#[cfg(unix)]
pub use emulator::{counter_values, EmulatorOptions, Pattern};
