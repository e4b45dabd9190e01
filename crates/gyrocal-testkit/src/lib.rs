//! Test support shared by gyrocal's test suites, so that each is written once: a
//! temporary folder ([`TempDir`]), the seeded random numbers ([`Rng`], the simulator's
//! xoshiro256**), a `.npy` writer ([`npy`], [`npy_f64`]) and the C harness that compiles an
//! exported header strictly and runs it ([`compile_c`], [`run_with_stdin`]). A
//! dev-dependency only; it panics with the reason where a test would.

use std::path::{Path, PathBuf};

pub use gyrocal_sim::Rng;

/// A temporary folder, removed with everything in it when dropped; `.0` is its path.
pub struct TempDir(pub PathBuf);

impl TempDir {
    /// A new, empty folder whose name starts with `gyrocal-{tag}-`.
    pub fn new(tag: &str) -> TempDir {
        let t = tempfile::Builder::new()
            .prefix(&format!("gyrocal-{tag}-"))
            .tempdir()
            .expect("cannot create a temporary folder");
        TempDir(t.keep())
    }

    /// The folder (the same as `.0`).
    pub fn path(&self) -> &Path {
        &self.0
    }

    /// Writes `content` to the file `name` in the folder; its path.
    pub fn file(&self, name: &str, content: &[u8]) -> PathBuf {
        let p = self.0.join(name);
        std::fs::write(&p, content).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
        p
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        // best effort, as tempfile's own: a test's files are not worth a panic in drop
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// A `.npy` file (format 1.0, C order) of `data`, already in the dtype `descr` (e.g.
/// `"<i2"`, `"<f8"`) with the shape `shape` as numpy writes it (e.g. `"(100,)"`, `"(50, 3)"`).
pub fn npy(descr: &str, shape: &str, data: &[u8]) -> Vec<u8> {
    let mut header = format!("{{'descr': '{descr}', 'fortran_order': False, 'shape': {shape}, }}");
    while (10 + header.len() + 1) % 64 != 0 {
        header.push(' ');
    }
    header.push('\n');
    let mut v = b"\x93NUMPY\x01\x00".to_vec();
    v.extend((header.len() as u16).to_le_bytes());
    v.extend(header.as_bytes());
    v.extend(data);
    v
}

/// A one-dimensional float64 `.npy` of `values`.
pub fn npy_f64(values: &[f64]) -> Vec<u8> {
    let data: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
    npy("<f8", &format!("({},)", values.len()), &data)
}

/// Compiles the C `sources` into the program `exe` as strict C99 with every warning an
/// error (`-std=c99 -Wall -Wextra -Werror -pedantic -O2`), headers found in `include`;
/// panics with gcc's message if it fails.
pub fn compile_c(sources: &[&Path], include: &[&Path], exe: &Path) {
    let mut cmd = std::process::Command::new("gcc");
    cmd.args([
        "-std=c99",
        "-Wall",
        "-Wextra",
        "-Werror",
        "-pedantic",
        "-O2",
    ]);
    for dir in include {
        cmd.arg("-I").arg(dir);
    }
    let out = cmd
        .args(sources)
        .arg("-o")
        .arg(exe)
        .output()
        .expect("gcc is needed for this test (Debian: build-essential)");
    assert!(
        out.status.success(),
        "gcc: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Runs `exe` with `stdin` as its input; its standard output (it must exit 0).
pub fn run_with_stdin(exe: &Path, stdin: &str) -> String {
    use std::io::Write;
    let mut child = std::process::Command::new(exe)
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .spawn()
        .unwrap_or_else(|e| panic!("{}: {e}", exe.display()));
    let mut input = child.stdin.take().expect("piped stdin");
    input
        .write_all(stdin.as_bytes())
        .expect("write the program's input");
    drop(input);
    let out = child.wait_with_output().expect("the program's output");
    assert!(
        out.status.success(),
        "{} failed: {:?}",
        exe.display(),
        out.status
    );
    String::from_utf8(out.stdout).expect("UTF-8 output")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn npy_header_is_padded_to_64_bytes() {
        let b = npy_f64(&[1.0, 2.0]);
        assert_eq!(&b[..6], b"\x93NUMPY");
        let hlen = u16::from_le_bytes([b[8], b[9]]) as usize;
        assert_eq!((10 + hlen) % 64, 0);
        assert_eq!(b.len(), 10 + hlen + 16);
        assert_eq!(
            f64::from_le_bytes(b[10 + hlen..18 + hlen].try_into().unwrap()),
            1.0
        );
    }

    #[test]
    fn temp_dir_is_removed_on_drop() {
        let d = TempDir::new("kit");
        let f = d.file("a.txt", b"x");
        assert!(f.is_file());
        let p = d.path().to_path_buf();
        drop(d);
        assert!(!p.exists());
    }
}
