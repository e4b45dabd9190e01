//! Runtime selection of AVX2 code generation for the hot loops (std only, no dependency).
//!
//! The kernels are plain Rust written so that they vectorize (fixed-width lane
//! accumulators over contiguous slices). [`fast`] runs a kernel compiled with AVX2 enabled
//! when the CPU has it, else compiled for the baseline x86-64 (SSE2). Rust never contracts
//! `a * b + c` into a fused multiply-add nor reorders floating-point operations, so both
//! builds perform the same IEEE operations in the same order and give bit-identical
//! results; only the instruction width differs.

/// Runs `f` with AVX2 code generation where the CPU supports it. `f` and the kernels it
/// calls must be `#[inline(always)]` (or closures) to be compiled inside the AVX2 region.
#[inline(always)]
pub(crate) fn fast<R>(f: impl FnOnce() -> R) -> R {
    #[cfg(target_arch = "x86_64")]
    {
        #[target_feature(enable = "avx2")]
        fn avx2<R>(f: impl FnOnce() -> R) -> R {
            f()
        }
        if std::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has just been checked for AVX2.
            #[allow(unsafe_code)]
            return unsafe { avx2(f) };
        }
    }
    f()
}
