//! Large `f64` buffers backed by transparent huge pages where the kernel offers them.
//!
//! A 1e7-sample log is 80 MB per array; touched 4 KiB at a time it costs 20 000 page faults
//! (a fifth of `gyrocal allan`'s run time at that size). On Linux with transparent huge
//! pages in `madvise` mode, advising the fresh allocation makes those 40 faults of 2 MiB.
//! Elsewhere, or for small buffers, this is `Vec::with_capacity`.

/// Below this size the advice is not worth a system call.
const MIN_BYTES: usize = 4 << 20;

/// An empty `Vec<f64>` with room for `cap` values, its pages advised as huge pages.
pub fn vec_with_capacity(cap: usize) -> Vec<f64> {
    let v: Vec<f64> = Vec::with_capacity(cap);
    advise(&v, cap);
    v
}

/// `len` zeros whose pages are advised as huge pages and not yet touched (a large zeroed
/// allocation is fresh mapped memory), so the threads that fill it take its page faults.
pub fn zeroed(len: usize) -> Vec<f64> {
    let v = vec![0.0f64; len];
    advise(&v, len);
    v
}

fn advise(v: &[f64], cap: usize) {
    #[cfg(target_os = "linux")]
    if cap * std::mem::size_of::<f64>() >= MIN_BYTES {
        const HUGE: usize = 2 << 20;
        let start = v.as_ptr() as usize;
        let end = start + cap * std::mem::size_of::<f64>();
        let (lo, hi) = (start.next_multiple_of(HUGE), end / HUGE * HUGE);
        if hi > lo {
            // SAFETY: [lo, hi) lies inside the allocation just made and not yet touched;
            // MADV_HUGEPAGE only changes how the kernel backs it (an error is harmless).
            #[allow(unsafe_code)]
            unsafe {
                libc::madvise(lo as *mut libc::c_void, hi - lo, libc::MADV_HUGEPAGE);
            }
        }
    }
    #[cfg(not(target_os = "linux"))]
    let _ = (v, cap);
}
