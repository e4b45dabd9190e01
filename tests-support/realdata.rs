//! Reading the real recordings of `../shared/realdata` in tests: where they are, and the
//! members of a `.npz` (a zip of `.npy` files). Included by the tests that use them
//! (`#[path]`), so each crate's tests need only flate2.
#![allow(dead_code)]

use std::io::Read;
use std::path::PathBuf;

/// `file` in the real recordings (`../shared/realdata` beside the repository, or
/// `$GYROCAL_REALDATA`); `None`, with a note, where they are not on this machine.
pub fn realdata(file: &str) -> Option<PathBuf> {
    let dir = std::env::var_os("GYROCAL_REALDATA")
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/realdata")
        });
    let path = dir.join(file);
    if path.exists() {
        Some(path)
    } else {
        eprintln!(
            "skipped: no real recording {} (set GYROCAL_REALDATA)",
            path.display()
        );
        None
    }
}

fn u16le(b: &[u8], at: usize) -> usize {
    u16::from_le_bytes([b[at], b[at + 1]]) as usize
}
fn u32le(b: &[u8], at: usize) -> usize {
    u32::from_le_bytes([b[at], b[at + 1], b[at + 2], b[at + 3]]) as usize
}

/// One member of a .npz (a zip of .npy files, stored or deflated), found through the
/// central directory.
pub fn npz_member(zip: &[u8], name: &str) -> Vec<u8> {
    let eocd = (0..zip.len() - 21)
        .rev()
        .find(|&i| u32le(zip, i) == 0x0605_4b50)
        .expect("zip end record");
    let (count, mut at) = (u16le(zip, eocd + 10), u32le(zip, eocd + 16));
    for _ in 0..count {
        assert_eq!(u32le(zip, at), 0x0201_4b50, "zip central directory");
        let method = u16le(zip, at + 10);
        let csize = u32le(zip, at + 20);
        let (nlen, xlen, clen) = (
            u16le(zip, at + 28),
            u16le(zip, at + 30),
            u16le(zip, at + 32),
        );
        let local = u32le(zip, at + 42);
        let this = std::str::from_utf8(&zip[at + 46..at + 46 + nlen]).unwrap();
        if this == name {
            let data = local + 30 + u16le(zip, local + 26) + u16le(zip, local + 28);
            let raw = &zip[data..data + csize];
            return match method {
                0 => raw.to_vec(),
                8 => {
                    let mut out = Vec::new();
                    flate2::read::DeflateDecoder::new(raw)
                        .read_to_end(&mut out)
                        .unwrap();
                    out
                }
                m => panic!("zip method {m}"),
            };
        }
        at += 46 + nlen + xlen + clen;
    }
    panic!("{name} not in the archive")
}

/// The payload of a little-endian .npy and its header text.
pub fn npy(bytes: &[u8]) -> (String, &[u8]) {
    assert_eq!(&bytes[..6], b"\x93NUMPY");
    let (hlen, start) = if bytes[6] == 1 {
        (u16le(bytes, 8), 10)
    } else {
        (u32le(bytes, 8), 12)
    };
    let header = String::from_utf8_lossy(&bytes[start..start + hlen]).into_owned();
    (header, &bytes[start + hlen..])
}

/// A 1-D little-endian float64 member of a .npz.
pub fn npz_f64(zip: &[u8], name: &str) -> Vec<f64> {
    let m = npz_member(zip, name);
    let (h, d) = npy(&m);
    assert!(h.contains("'<f8'"), "{name}: {h}");
    d.chunks_exact(8)
        .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
        .collect()
}

/// The imucal session's row ranges per `part`, in file order.
pub fn imucal_parts(csv: &std::path::Path) -> Vec<(String, [usize; 2])> {
    let text = std::fs::read_to_string(csv).unwrap();
    let mut parts: Vec<(String, [usize; 2])> = Vec::new();
    for (row, line) in text.lines().skip(1).enumerate() {
        let part = line.split(',').next().unwrap().to_string();
        match parts.last_mut() {
            Some((p, r)) if *p == part => r[1] = row + 1,
            _ => parts.push((part, [row, row + 1])),
        }
    }
    parts
}

/// The three rate series of ADIS16405 run `run` (1 or 2), deg/s (counts · lsb_dps), and
/// their rate in Hz; `None` where the recordings are not on this machine.
pub fn adis16405(run: u32) -> Option<([Vec<f64>; 3], f64)> {
    let zip = std::fs::read(realdata(&format!("adis16405_run{run}.npz"))?).unwrap();
    let scalar = |name: &str| {
        let m = npz_member(&zip, name);
        let (h, d) = npy(&m);
        assert!(h.contains("'<f8'"), "{h}");
        f64::from_le_bytes(d[..8].try_into().unwrap())
    };
    let (lsb, rate) = (scalar("lsb_dps.npy"), scalar("rate_hz.npy"));
    let m = npz_member(&zip, "gyro_counts.npy");
    let (h, d) = npy(&m);
    assert!(h.contains("'<i2'") && h.contains(", 3)"), "{h}");
    let fortran = h.contains("'fortran_order': True");
    let counts: Vec<i16> = d
        .chunks_exact(2)
        .map(|c| i16::from_le_bytes([c[0], c[1]]))
        .collect();
    let n = counts.len() / 3;
    let axis = |a: usize| -> Vec<f64> {
        let at = |i: usize| if fortran { a * n + i } else { 3 * i + a };
        (0..n).map(|i| counts[at(i)] as f64 * lsb).collect()
    };
    Some(([axis(0), axis(1), axis(2)], rate))
}
