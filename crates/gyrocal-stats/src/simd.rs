//! Runtime selection of AVX2 code generation for the hot loops (std only, no dependency).
//!
//! The kernels are plain Rust written so that they vectorize (fixed-width lane
//! accumulators over contiguous slices). [`avx2_dispatch!`] defines a function whose body
//! is compiled twice, with AVX2 enabled and for the baseline x86-64 (SSE2), and runs the
//! AVX2 copy when the CPU has it. Rust never contracts `a * b + c` into a fused
//! multiply-add nor reorders floating-point operations, so both copies perform the same
//! IEEE operations in the same order and give bit-identical results; only the instruction
//! width differs. Helpers called from the body must be `#[inline(always)]` to be compiled
//! inside the AVX2 copy.

/// Defines a function whose body runs as AVX2 code where the CPU supports it.
macro_rules! avx2_dispatch {
    ($(#[$meta:meta])* $vis:vis fn $name:ident($($arg:ident: $ty:ty),* $(,)?) -> $ret:ty $body:block) => {
        $(#[$meta])*
        $vis fn $name($($arg: $ty),*) -> $ret {
            #[inline(always)]
            fn imp($($arg: $ty),*) -> $ret $body
            #[cfg(target_arch = "x86_64")]
            {
                #[target_feature(enable = "avx2")]
                fn avx2($($arg: $ty),*) -> $ret {
                    imp($($arg),*)
                }
                if std::is_x86_feature_detected!("avx2") {
                    // SAFETY: the CPU has just been checked for AVX2.
                    #[allow(unsafe_code)]
                    return unsafe { avx2($($arg),*) };
                }
            }
            imp($($arg),*)
        }
    };
}
pub(crate) use avx2_dispatch;
