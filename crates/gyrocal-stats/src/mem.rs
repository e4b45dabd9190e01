//! Large `f64` buffers backed by transparent huge pages where the kernel offers them.
//!
//! A 1e7-sample log is 80 MB per array; touched 4 KiB at a time it costs 20 000 page faults.
//! On Linux with transparent huge pages in `madvise` mode, advising the fresh allocation
//! makes those 40 faults of 2 MiB. The buffers are sized so that glibc maps them on a 2 MiB
//! boundary, and the first huge page is collapsed after the allocator's header touched it.
//! Elsewhere, or for small buffers, this is `Vec::with_capacity`. What it saves is measured
//! in `docs/performance.md`.

/// Below this size the advice is not worth a system call.
const MIN_BYTES: usize = 4 << 20;

/// A transparent huge page.
const HUGE: usize = 2 << 20;

/// An empty `Vec<f64>` with room for `cap` values, its pages advised as huge pages.
pub fn vec_with_capacity(cap: usize) -> Vec<f64> {
    let v: Vec<f64> = Vec::with_capacity(huge_capacity(cap));
    advise(&v);
    v
}

/// `len` zeros whose pages are advised as huge pages and not yet touched (a large zeroed
/// allocation is fresh mapped memory), so the threads that fill it take its page faults.
pub fn zeroed(len: usize) -> Vec<f64> {
    // the zeros past `len` are never touched (the truncation keeps the capacity)
    let mut v = vec![0.0f64; huge_capacity(len)];
    v.truncate(len);
    advise(&v);
    v
}

/// A run of `f64` held in a `Vec` from an offset: [`F64Buf::aligned_zeros`] starts it on a
/// 64-byte boundary, so that a kernel reading four values at a time from multiples of four
/// never crosses a cache line (an allocation is only 16-byte aligned, and then half of such
/// loads cross one and cost two). Dereferences to the values.
pub struct F64Buf {
    buf: Vec<f64>,
    off: usize,
    len: usize,
}

impl F64Buf {
    /// `len` zeros (as [`zeroed`]: fresh, untouched, huge pages) from a 64-byte boundary.
    pub fn aligned_zeros(len: usize) -> F64Buf {
        let buf = zeroed(len + 8);
        let pad = (buf.as_ptr() as usize).next_multiple_of(64) - buf.as_ptr() as usize;
        F64Buf {
            off: pad / std::mem::size_of::<f64>(),
            buf,
            len,
        }
    }
}

impl From<Vec<f64>> for F64Buf {
    /// The values of `v` where they are (not realigned).
    fn from(v: Vec<f64>) -> F64Buf {
        F64Buf {
            len: v.len(),
            off: 0,
            buf: v,
        }
    }
}

impl std::ops::Deref for F64Buf {
    type Target = [f64];
    fn deref(&self) -> &[f64] {
        &self.buf[self.off..self.off + self.len]
    }
}

impl std::ops::DerefMut for F64Buf {
    fn deref_mut(&mut self) -> &mut [f64] {
        &mut self.buf[self.off..self.off + self.len]
    }
}

/// The capacity to ask for `cap` values: large buffers are rounded up to a whole number
/// of huge pages less 32 bytes. glibc then maps exactly that many huge pages (its 16-byte
/// header and page rounding make up the rest), and Linux places a mapping whose length is
/// a multiple of 2 MiB on a 2 MiB boundary, so every page of the buffer can be huge
/// (otherwise the up to 2 MiB before the first boundary and after the last take 4 KiB
/// faults: about 1 ms for a 1e6-sample phase). Elsewhere it only wastes under 2 MiB.
fn huge_capacity(cap: usize) -> usize {
    let bytes = cap * std::mem::size_of::<f64>();
    if bytes < MIN_BYTES {
        return cap;
    }
    ((bytes + 32).div_ceil(HUGE) * HUGE - 32) / std::mem::size_of::<f64>()
}

/// Advises the pages of `v`'s whole capacity as huge pages.
fn advise(v: &Vec<f64>) {
    #[cfg(target_os = "linux")]
    if v.capacity() * std::mem::size_of::<f64>() >= MIN_BYTES {
        const PAGE: usize = 4096;
        let start = v.as_ptr() as usize;
        let end = start + v.capacity() * std::mem::size_of::<f64>();
        // from the first page of the allocation (shared with the allocator's header): a
        // 2 MiB-aligned mapping then starts on a huge page
        let lo = start / PAGE * PAGE;
        // SAFETY: [lo, end) lies in pages of the allocation just made; MADV_HUGEPAGE
        // only changes how the kernel backs them, never their contents (an error is
        // harmless).
        #[allow(unsafe_code)]
        unsafe {
            libc::madvise(lo as *mut libc::c_void, end - lo, libc::MADV_HUGEPAGE);
        }
        #[cfg(target_env = "gnu")]
        if lo.is_multiple_of(HUGE) {
            // The allocator wrote its header into the first page before the advice, so
            // that 2 MiB would fault in 4 KiB pages (512 faults); make it one huge page
            // now (Linux 6.1+; about 0.15 ms, the page copied; elsewhere it fails
            // harmlessly).
            // SAFETY: as above; MADV_COLLAPSE keeps the contents.
            #[allow(unsafe_code)]
            unsafe {
                libc::madvise(lo as *mut libc::c_void, HUGE, libc::MADV_COLLAPSE);
            }
        }
    }
    #[cfg(not(target_os = "linux"))]
    let _ = v;
}

/// A series kept in four copies, copy `r` holding `x[r..]` from a 64-byte boundary, so
/// that a run `x[p..]` read four values at a time from a `p` that is any whole number of
/// four values past a 4-aligned start is read with aligned loads. A 4-lane load at an
/// arbitrary 8-byte offset crosses a 64-byte cache line three times in eight and then
/// costs two loads, and the blocked sweeps at many τ are bound by loads (measured in
/// `docs/performance.md`). Four times the memory: for sweeps whose work is many times N.
pub(crate) struct Shifted {
    /// Copy `r` holds `x[r..]` (copy 0 is the whole series).
    copies: Vec<F64Buf>,
}

impl Shifted {
    /// The four copies of `x`, made in parallel.
    pub(crate) fn new(x: &[f64]) -> Shifted {
        let copies = crate::par::map(&[0usize, 1, 2, 3], |&r| {
            let from = r.min(x.len());
            let mut c = F64Buf::aligned_zeros(x.len() - from);
            c.copy_from_slice(&x[from..]);
            c
        });
        Shifted { copies }
    }
}

/// Where a kernel reads the runs `x[p..p + len]` of a series: the series itself, or its
/// [`Shifted`] copies (the same values, so the same bits, read with aligned loads).
#[derive(Clone, Copy)]
pub(crate) enum Runs<'a> {
    /// The series as it is.
    Plain(&'a [f64]),
    /// Four aligned copies of the series.
    Shifted(&'a Shifted),
}

impl<'a> Runs<'a> {
    /// The series' length.
    #[inline(always)]
    pub(crate) fn len(self) -> usize {
        match self {
            Runs::Plain(x) => x.len(),
            Runs::Shifted(s) => s.copies[0].len(),
        }
    }

    /// `x[p..p + len]` (panics past the end, as slicing does).
    #[inline(always)]
    pub(crate) fn run(self, p: usize, len: usize) -> &'a [f64] {
        match self {
            Runs::Plain(x) => &x[p..p + len],
            Runs::Shifted(s) => {
                let r = p % 4;
                &s.copies[r][p - r..p - r + len]
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn buffers_are_aligned_sized_and_zero() {
        for len in [0usize, 1, 5, 1000, 600_000, 1_000_001] {
            let mut b = F64Buf::aligned_zeros(len);
            assert_eq!(b.len(), len);
            assert_eq!(b.as_ptr() as usize % 64, 0, "len {len}");
            assert!(b.iter().all(|&v| v == 0.0));
            if len > 0 {
                b[len - 1] = 2.0;
                assert_eq!(b.last(), Some(&2.0));
            }
            let z = zeroed(len);
            assert_eq!(z.len(), len);
            assert!(z.capacity() >= len && vec_with_capacity(len).capacity() >= len);
        }
        let v = F64Buf::from(vec![1.0, 2.0, 3.0]);
        assert_eq!(&*v, &[1.0, 2.0, 3.0]);
    }
}
