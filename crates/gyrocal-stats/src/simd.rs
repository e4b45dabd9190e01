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

use std::sync::atomic::{AtomicBool, Ordering};

/// Set by tests to run the baseline copies and compare their bits with the AVX2 ones.
static BASELINE_ONLY: AtomicBool = AtomicBool::new(false);

/// Whether the AVX2 copies may run: the CPU has AVX2 and the baseline is not forced.
#[cfg(target_arch = "x86_64")]
#[inline]
pub(crate) fn use_avx2() -> bool {
    std::is_x86_feature_detected!("avx2") && !BASELINE_ONLY.load(Ordering::Relaxed)
}

/// Forces (or stops forcing) the baseline copies; for tests.
#[cfg(test)]
pub(crate) fn force_baseline(on: bool) {
    BASELINE_ONLY.store(on, Ordering::Relaxed);
}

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
                if $crate::simd::use_avx2() {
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

#[cfg(test)]
mod tests {
    use crate::{mod_allan, noise_id::acf_noise_id, oadev_many, total};

    /// The AVX2 and baseline copies of every dispatched kernel give the same bits (on a
    /// machine without AVX2 both runs take the baseline and the test is trivially true).
    #[test]
    fn avx2_and_baseline_copies_give_identical_bits() {
        let mut u = crate::test_uniform(7);
        let mut acc = 0.0;
        let x: Vec<f64> = (0..50_001)
            .map(|i| {
                acc += u();
                1e3 + acc + 1e-9 * (i as f64).powi(2)
            })
            .collect();
        let ms = [1usize, 2, 3, 7, 64, 1000, 9000, 16_000];
        let run = || {
            let mut bits = Vec::new();
            for (d, _) in oadev_many(&x, 0.1, &ms) {
                bits.push(d.to_bits());
            }
            for &m in &ms {
                bits.push(mod_allan(&x, 0.1, m).0.to_bits());
                bits.push(total(&x, 0.1, m).0.to_bits());
                if let Some(n) = acf_noise_id(&x, m, 3) {
                    bits.push(n.alpha_float.to_bits());
                }
            }
            bits
        };
        let fast = run();
        super::force_baseline(true);
        let baseline = run();
        super::force_baseline(false);
        assert_eq!(fast, baseline);
    }
}
