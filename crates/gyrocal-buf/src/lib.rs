//! # gyrocal-buf — large `f64` buffers backed by transparent huge pages where the kernel
//! offers them, for the readers (gyrocal-io) and the statistics (gyrocal-stats).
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

/// The length only: a log's values are too many to print.
impl std::fmt::Debug for F64Buf {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("F64Buf").field("len", &self.len).finish()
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
