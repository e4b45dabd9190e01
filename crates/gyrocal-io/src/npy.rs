//! NumPy `.npy` (format versions 1–3), memory-mapped.

use crate::{check_rate, count_missing, Dataset, InputError, ReadOptions, Remedy, Series};
use std::path::Path;

/// Element type of an array.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NpyDtype {
    /// float64
    F64,
    /// float32
    F32,
    /// int16 (raw sensor counts)
    I16,
    /// int32
    I32,
}

impl NpyDtype {
    fn size(self) -> usize {
        match self {
            NpyDtype::F64 => 8,
            NpyDtype::F32 | NpyDtype::I32 => 4,
            NpyDtype::I16 => 2,
        }
    }
}

/// A memory-mapped `.npy` array: its type, shape and the mapped data bytes.
pub struct NpyArray {
    map: memmap2::Mmap,
    offset: usize,
    /// Element type.
    pub dtype: NpyDtype,
    /// Big-endian data.
    pub big_endian: bool,
    /// Shape: one or two dimensions.
    pub shape: Vec<usize>,
    /// Fortran (column-major) order.
    pub fortran_order: bool,
}

fn header_value<'a>(header: &'a str, key: &str) -> Option<&'a str> {
    let k = header.find(&format!("'{key}'"))?;
    let rest = &header[k + key.len() + 2..];
    let colon = rest.find(':')?;
    Some(rest[colon + 1..].trim_start())
}

impl NpyArray {
    /// Maps and validates `path`, its pages read in up front (the data will be converted).
    pub fn open(path: &Path) -> Result<NpyArray, InputError> {
        let a = Self::open_unread(path)?;
        a.read_in();
        Ok(a)
    }

    /// Reads every page of the map in, in one system call instead of a fault per page
    /// (`MADV_POPULATE_READ`; elsewhere, or on an older kernel, the pages fault in as read).
    fn read_in(&self) {
        #[cfg(target_os = "linux")]
        let _ = self.map.advise(memmap2::Advice::PopulateRead);
    }

    /// Maps and validates `path`, reading no page of the data: enough to look at the header.
    fn open_unread(path: &Path) -> Result<NpyArray, InputError> {
        if path.is_dir() {
            return Err(InputError::file(
                path,
                "is a directory, expected a .npy file",
            ));
        }
        let file = std::fs::File::open(path)
            .map_err(|e| InputError::file(path, format!("cannot open: {e}")))?;
        // SAFETY: the map is read-only; gyrocal does not write the file while reading it. A
        // file truncated underneath us by another process is outside the data contract.
        #[allow(unsafe_code)]
        let map = unsafe { memmap2::Mmap::map(&file) }
            .map_err(|e| InputError::file(path, format!("cannot map: {e}")))?;
        let bad = |m: &str| InputError::file(path, format!("not a valid .npy file: {m}"));
        if map.len() < 10 || &map[..6] != b"\x93NUMPY" {
            return Err(bad("missing the \\x93NUMPY magic"));
        }
        let major = map[6];
        let (hlen, hstart): (usize, usize) = match major {
            1 => (u16::from_le_bytes([map[8], map[9]]) as usize, 10),
            2 | 3 => {
                if map.len() < 12 {
                    return Err(bad("truncated header"));
                }
                (
                    u32::from_le_bytes([map[8], map[9], map[10], map[11]]) as usize,
                    12,
                )
            }
            v => return Err(bad(&format!("unsupported format version {v}"))),
        };
        let end = hstart
            .checked_add(hlen)
            .filter(|&e| e <= map.len())
            .ok_or_else(|| bad("truncated header"))?;
        let header =
            std::str::from_utf8(&map[hstart..end]).map_err(|_| bad("header is not text"))?;
        let descr = header_value(header, "descr").ok_or_else(|| bad("header has no 'descr'"))?;
        let descr = descr.trim_start_matches(['\'', '"']);
        let descr: String = descr
            .chars()
            .take_while(|c| *c != '\'' && *c != '"')
            .collect();
        let (big_endian, code) = match descr.chars().next() {
            Some('<') | Some('|') | Some('=') => (false, &descr[1..]),
            Some('>') => (true, &descr[1..]),
            _ => (false, descr.as_str()),
        };
        let dtype = match code {
            "f8" => NpyDtype::F64,
            "f4" => NpyDtype::F32,
            "i2" => NpyDtype::I16,
            "i4" => NpyDtype::I32,
            other => {
                return Err(InputError::file(
                    path,
                    format!(
                    "unsupported .npy dtype '{other}' (supported: float64, float32, int16, int32)"
                ),
                ))
            }
        };
        let fortran_order =
            header_value(header, "fortran_order").is_some_and(|v| v.starts_with("True"));
        let shape_s = header_value(header, "shape").ok_or_else(|| bad("header has no 'shape'"))?;
        let open = shape_s.find('(').ok_or_else(|| bad("malformed shape"))?;
        let close = shape_s.find(')').ok_or_else(|| bad("malformed shape"))?;
        let shape: Vec<usize> = shape_s[open + 1..close]
            .split(',')
            .map(str::trim)
            .filter(|s| !s.is_empty())
            .map(|s| s.parse::<usize>().map_err(|_| bad("malformed shape")))
            .collect::<Result<_, _>>()?;
        if shape.is_empty() || shape.len() > 2 {
            return Err(InputError::file(
                path,
                format!("array has {} dimensions; expected 1-D or 2-D", shape.len()),
            ));
        }
        let count = shape
            .iter()
            .try_fold(1usize, |a, &b| a.checked_mul(b))
            .ok_or_else(|| bad("shape overflows"))?;
        let need = count
            .checked_mul(dtype.size())
            .and_then(|b| b.checked_add(end))
            .ok_or_else(|| bad("shape overflows"))?;
        if map.len() < need {
            return Err(InputError::file(
                path,
                format!(
                    "truncated: the header promises {count} {:?} values ({need} bytes) but the file has {} bytes",
                    dtype,
                    map.len()
                ),
            ));
        }
        Ok(NpyArray {
            map,
            offset: end,
            dtype,
            big_endian,
            shape,
            fortran_order,
        })
    }

    /// Number of rows (samples).
    pub fn rows(&self) -> usize {
        self.shape[0]
    }

    /// Number of columns (1 for a 1-D array).
    pub fn cols(&self) -> usize {
        self.shape.get(1).copied().unwrap_or(1)
    }

    /// The data as native `f64` values in place, when they are stored so: a 1-D
    /// little-endian float64 array on a little-endian machine (the usual `np.save`).
    pub fn f64_view(&self) -> Option<&[f64]> {
        if self.dtype != NpyDtype::F64
            || self.big_endian != cfg!(target_endian = "big")
            || self.shape.len() != 1
        {
            return None;
        }
        let bytes = &self.map[self.offset..self.offset + self.shape[0] * 8];
        // SAFETY: every bit pattern is a valid f64; align_to only views the aligned middle.
        #[allow(unsafe_code)]
        let (head, vals, _) = unsafe { bytes.align_to::<f64>() };
        (head.is_empty() && vals.len() == self.shape[0]).then_some(vals)
    }

    /// Column `col` as f64 values, with room for one more (the phase of `N` rates has
    /// `N + 1` points and can then be formed in place).
    pub fn column(&self, col: usize) -> Vec<f64> {
        let (r, c) = (self.rows(), self.cols());
        let mut out = gyrocal_buf::vec_with_capacity(r + 1);
        // element k of the column is flat index `first + k * stride`
        let (first, stride) = if self.fortran_order {
            (col * r, 1)
        } else {
            (col, c)
        };
        let s = self.dtype.size();
        let data = &self.map[self.offset + first * s..];
        macro_rules! convert {
            ($t:ty) => {{
                const W: usize = core::mem::size_of::<$t>();
                let get = |b: &[u8]| -> [u8; W] { b[..W].try_into().expect("element size") };
                let be = |b: &[u8]| <$t>::from_be_bytes(get(b)) as f64;
                let le = |b: &[u8]| <$t>::from_le_bytes(get(b)) as f64;
                match (stride == 1, self.big_endian) {
                    (true, false) => out.extend(data[..r * W].chunks_exact(W).map(le)),
                    (true, true) => out.extend(data[..r * W].chunks_exact(W).map(be)),
                    (false, false) => out.extend((0..r).map(|k| le(&data[k * stride * W..]))),
                    (false, true) => out.extend((0..r).map(|k| be(&data[k * stride * W..]))),
                }
            }};
        }
        match self.dtype {
            NpyDtype::F64 => convert!(f64),
            NpyDtype::F32 => convert!(f32),
            NpyDtype::I16 => convert!(i16),
            NpyDtype::I32 => convert!(i32),
        }
        out
    }
}

/// A 1-D native float64 `.npy` of rate samples mapped for reading in place (see
/// [`NpyArray::f64_view`]), when `opts` ask for nothing else: no `--column` but `0`, no
/// `--allow-gaps`, a valid `--rate`. `None` means: take the ordinary [`crate::read`] path,
/// which also reports every error (the caller must screen the values for NaN and Inf and
/// go that way if it finds one).
pub fn npy_rate_view(path: &Path, opts: &ReadOptions) -> Option<(NpyArray, f64)> {
    let rate = opts.rate_hz?;
    if crate::Format::of(path) != crate::Format::Npy
        || opts.allow_gaps
        || opts.rate_unit.is_some_and(|u| u != crate::RateUnit::Dps)
        || !(opts.columns.is_empty() || opts.columns == ["0"])
        || check_rate(path, rate).is_err()
    {
        return None;
    }
    // the header first: an array this path does not take is not read in twice
    let arr = NpyArray::open_unread(path).ok()?;
    if arr.rows() == 0 || arr.f64_view().is_none() {
        return None;
    }
    arr.read_in();
    Some((arr, rate))
}

pub(crate) fn read_npy_series(path: &Path, opts: &ReadOptions) -> Result<Dataset, InputError> {
    let rate_hz = match opts.rate_hz {
        Some(r) => check_rate(path, r)?,
        None => {
            return Err(InputError::file(
                path,
                ".npy files carry no time column: give the sample rate",
            )
            .remedy(Remedy::SampleRate))
        }
    };
    let arr = NpyArray::open(path)?;
    let col = match (arr.shape.len(), opts.columns.as_slice()) {
        (1, []) => 0,
        (1, [c]) if c == "0" => 0,
        (1, _) => {
            return Err(
                InputError::file(path, "a 1-D array has a single column: choose none")
                    .remedy(Remedy::Column),
            )
        }
        (_, []) => {
            return Err(InputError::file(
                path,
                format!(
                    "a 2-D array ({} columns): choose one by its 0-based index",
                    arr.cols()
                ),
            )
            .remedy(Remedy::Column))
        }
        (_, [c]) => {
            let k: usize = c.parse().map_err(|_| {
                InputError::file(
                    path,
                    format!("column '{c}' must be a 0-based column index for a .npy file"),
                )
                .remedy(Remedy::Column)
            })?;
            if k >= arr.cols() {
                return Err(InputError::file(
                    path,
                    format!(
                        "column {k} is out of range: the array has {} columns",
                        arr.cols()
                    ),
                )
                .remedy(Remedy::Column));
            }
            k
        }
        (_, _) => {
            return Err(InputError::file(
                path,
                "choose a single column (a 0-based index) of a .npy file",
            )
            .remedy(Remedy::Column))
        }
    };
    if arr.rows() == 0 {
        return Err(InputError::file(path, "the array is empty"));
    }
    let values = arr.column(col);
    // one vectorizable screen for any non-finite value; only a log that has one is searched
    let non_finite = |c: &[f64]| c.iter().fold(false, |b, v| b | !v.is_finite());
    let any_non_finite = values.chunks(4096).any(non_finite);
    let missing = if any_non_finite {
        count_missing(&values)
    } else {
        0
    };
    if missing > 0 && !opts.allow_gaps {
        let k = values.iter().position(|v| v.is_nan()).unwrap_or(0);
        return Err(InputError::file(
            path,
            format!("NaN at index {k} (a missing sample: allowing gaps takes it as one)"),
        )
        .remedy(Remedy::AllowGaps));
    }
    if any_non_finite {
        if let Some(k) = values.iter().position(|v| v.is_infinite()) {
            return Err(InputError::file(
                path,
                format!("infinite value at index {k}"),
            ));
        }
    }
    Ok(Dataset {
        rate_hz,
        series: vec![Series {
            column: format!("column {col}"),
            values: crate::to_dps(values, opts.rate_unit),
        }],
        temp_c: None,
        missing,
        rate_unit: opts.rate_unit,
        warnings: Vec::new(),
    })
}

/// Integer samples of a 1-D `.npy` (int16/int32), read in chunks with positioned reads: for
/// logs too large to hold as f64 (a 1e9-sample int16 file is 2 GB on disk, 8 GB as f64).
/// Nothing is mapped, so memory stays at the callers' buffers.
pub struct NpyCounts {
    file: std::fs::File,
    offset: u64,
    dtype: NpyDtype,
    big_endian: bool,
    len: usize,
}

/// What [`NpyCounts::open`] found: the counts, or why the array cannot be streamed.
pub enum Streamable {
    /// A 1-D int16/int32 array, ready to stream.
    Counts(NpyCounts),
    /// Another array, which the ordinary reader takes.
    Not(NotStreamable),
}

/// Why an array cannot be streamed as counts.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NotStreamable {
    /// Its data are not int16 or int32.
    Dtype(NpyDtype),
    /// It has more than one dimension.
    TwoDimensional,
}

impl std::fmt::Display for NotStreamable {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            NotStreamable::Dtype(d) => {
                write!(f, "{d:?} data (streaming needs int16 or int32 counts)")
            }
            NotStreamable::TwoDimensional => f.write_str("a 2-D array (streaming needs 1-D)"),
        }
    }
}

impl NpyCounts {
    /// Opens a 1-D integer `.npy`, or says why the array is not one.
    pub fn open(path: &Path) -> Result<Streamable, InputError> {
        // only the header is needed: no page of the data is read here
        let a = NpyArray::open_unread(path)?;
        if !matches!(a.dtype, NpyDtype::I16 | NpyDtype::I32) {
            return Ok(Streamable::Not(NotStreamable::Dtype(a.dtype)));
        }
        if a.shape.len() != 1 {
            return Ok(Streamable::Not(NotStreamable::TwoDimensional));
        }
        let file = std::fs::File::open(path)
            .map_err(|e| InputError::file(path, format!("cannot open: {e}")))?;
        Ok(Streamable::Counts(NpyCounts {
            file,
            offset: a.offset as u64,
            dtype: a.dtype,
            big_endian: a.big_endian,
            len: a.shape[0],
        }))
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether there is no sample.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Reads samples `start..` into `out`; returns how many (fewer only at the end).
    pub fn read(&self, start: usize, out: &mut [i64]) -> std::io::Result<usize> {
        let n = out.len().min(self.len.saturating_sub(start));
        let size = self.dtype.size();
        let mut bytes = vec![0u8; n * size];
        crate::platform::read_exact_at(
            &self.file,
            &mut bytes,
            self.offset + (start * size) as u64,
        )?;
        // one loop per layout: no per-sample branch on the type
        let o = out.iter_mut();
        match (self.dtype, self.big_endian) {
            (NpyDtype::I16, false) => o
                .zip(bytes.chunks_exact(2))
                .for_each(|(o, b)| *o = i64::from(i16::from_le_bytes([b[0], b[1]]))),
            (NpyDtype::I16, true) => o
                .zip(bytes.chunks_exact(2))
                .for_each(|(o, b)| *o = i64::from(i16::from_be_bytes([b[0], b[1]]))),
            (_, false) => o
                .zip(bytes.chunks_exact(4))
                .for_each(|(o, b)| *o = i64::from(i32::from_le_bytes([b[0], b[1], b[2], b[3]]))),
            (_, true) => o
                .zip(bytes.chunks_exact(4))
                .for_each(|(o, b)| *o = i64::from(i32::from_be_bytes([b[0], b[1], b[2], b[3]]))),
        }
        Ok(n)
    }
}
