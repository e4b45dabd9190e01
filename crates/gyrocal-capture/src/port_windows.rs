//! The serial port on Windows (COM ports) through the serialport crate.

use super::ReadOutcome;
use std::io::{self, Read, Write};
use std::path::Path;
use std::time::Duration;

/// An open port.
pub struct Port {
    inner: Box<dyn serialport::SerialPort>,
}

impl Port {
    /// Opens `path` (`COM3`, `\\.\COM12`) at `baud`, 8N1, raw.
    pub fn open(path: &Path, baud: u32) -> io::Result<Port> {
        let inner = serialport::new(path.to_string_lossy(), baud)
            .timeout(Duration::from_millis(50))
            .open()
            .map_err(io::Error::other)?;
        let _ = inner.clear(serialport::ClearBuffer::Input);
        Ok(Port { inner })
    }

    /// Reads what arrives within `timeout_ms`.
    pub fn read(&mut self, buf: &mut [u8], timeout_ms: i32) -> io::Result<ReadOutcome> {
        let _ = self
            .inner
            .set_timeout(Duration::from_millis(timeout_ms.max(0) as u64));
        match self.inner.read(buf) {
            Ok(0) => Ok(ReadOutcome::Timeout),
            Ok(n) => Ok(ReadOutcome::Data(n)),
            Err(e) if e.kind() == io::ErrorKind::TimedOut => Ok(ReadOutcome::Timeout),
            Err(e)
                if matches!(
                    e.kind(),
                    io::ErrorKind::BrokenPipe
                        | io::ErrorKind::NotFound
                        | io::ErrorKind::PermissionDenied
                        | io::ErrorKind::UnexpectedEof
                ) =>
            {
                Ok(ReadOutcome::Gone)
            }
            Err(e) => Err(e),
        }
    }

    /// Writes all of `data`.
    pub fn write_all(&mut self, data: &[u8]) -> io::Result<()> {
        self.inner.write_all(data)?;
        self.inner.flush()
    }

    /// Writes what fits; returns bytes written (0 when nobody listens).
    pub fn try_write(&mut self, data: &[u8]) -> usize {
        self.inner.write(data).unwrap_or(0)
    }
}
