//! Runtime selection of AVX2 (with FMA) code generation for the hot loops (std only, no
//! dependency).
//!
//! The kernels are plain Rust written so that they vectorize (fixed-width lane
//! accumulators over contiguous slices). [`avx2_dispatch!`] defines a function whose body
//! is compiled twice, with AVX2 and FMA enabled and for the baseline x86-64 (SSE2), and
//! runs the AVX2 copy when the CPU has both (every AVX2 CPU has FMA). Rust never contracts
//! `a * b + c` into a fused multiply-add nor reorders floating-point operations, so both
//! copies perform the same IEEE operations in the same order and give bit-identical
//! results; only the instruction width differs. A fused multiply-add is written out
//! (`f64::mul_add`, [`F4::mul_add`]): one instruction in the AVX2 copy, the same correctly
//! rounded value from the C library in the baseline. Helpers called from the body must be
//! `#[inline(always)]` to be compiled inside the AVX2 copy.
//!
//! [`simd_dispatch!`] does the same for kernels written with explicit 4-lane values
//! ([`F4`]): `Avx` (AVX intrinsics) in the AVX2 copy, `Sc` (four scalars) in the baseline,
//! each lane the same IEEE operation. Closures must not call `F4` operations (a closure is
//! compiled on its own, without AVX, and the intrinsics would become calls); use
//! `#[inline(always)]` functions.

#[cfg(target_arch = "x86_64")]
use std::sync::atomic::{AtomicBool, Ordering};

/// Set by tests to run the baseline copies and compare their bits with the AVX2 ones.
#[cfg(target_arch = "x86_64")]
static BASELINE_ONLY: AtomicBool = AtomicBool::new(false);

/// Whether the AVX2 copies may run: the CPU has AVX2 and FMA and the baseline is not
/// forced.
#[cfg(target_arch = "x86_64")]
#[inline]
pub(crate) fn use_avx2() -> bool {
    std::is_x86_feature_detected!("avx2")
        && std::is_x86_feature_detected!("fma")
        && !BASELINE_ONLY.load(Ordering::Relaxed)
}

/// Forces (or stops forcing) the baseline copies; for tests.
#[cfg(test)]
pub(crate) fn force_baseline(on: bool) {
    #[cfg(target_arch = "x86_64")]
    BASELINE_ONLY.store(on, Ordering::Relaxed);
    #[cfg(not(target_arch = "x86_64"))]
    let _ = on;
}

/// Defines a function whose body runs as AVX2 code where the CPU supports it: a
/// [`simd_dispatch!`] function whose body does not use the lane type.
macro_rules! avx2_dispatch {
    ($(#[$meta:meta])* $vis:vis fn $name:ident($($arg:ident: $ty:ty),* $(,)?) -> $ret:ty $body:block) => {
        $crate::simd::simd_dispatch! {
            $(#[$meta])*
            $vis fn $name<Lanes>($($arg: $ty),*) -> $ret $body
        }
    };
}
pub(crate) use avx2_dispatch;

/// Defines a function whose body is generic over a 4-lane vector type `V:`[`F4`]: it runs
/// with `V = `[`Avx`] (one `ymm` register per value) in an AVX2 copy where the CPU has
/// AVX2 and FMA, else with `V = `[`Sc`] (four scalars). For kernels whose loops LLVM would not
/// vectorize well on its own (several reductions over shared loads, shifted windows).
macro_rules! simd_dispatch {
    ($(#[$meta:meta])* $vis:vis fn $name:ident<$v:ident>($($arg:ident: $ty:ty),* $(,)?) -> $ret:ty $body:block) => {
        $(#[$meta])*
        $vis fn $name($($arg: $ty),*) -> $ret {
            #[inline(always)]
            fn imp<$v: $crate::simd::F4>($($arg: $ty),*) -> $ret $body
            #[cfg(target_arch = "x86_64")]
            {
                #[target_feature(enable = "avx2,fma")]
                fn avx2($($arg: $ty),*) -> $ret {
                    imp::<$crate::simd::Avx>($($arg),*)
                }
                if $crate::simd::use_avx2() {
                    // SAFETY: the CPU has just been checked for AVX2 and FMA.
                    #[allow(unsafe_code)]
                    return unsafe { avx2($($arg),*) };
                }
            }
            imp::<$crate::simd::Sc>($($arg),*)
        }
    };
}
pub(crate) use simd_dispatch;

/// Four `f64` lanes with lane-wise IEEE `+ − ×`. The two implementations perform the same
/// operation on every lane, so a kernel gives the same bits with either; only speed
/// differs.
pub(crate) trait F4:
    Copy + std::ops::Add<Output = Self> + std::ops::Sub<Output = Self> + std::ops::Mul<Output = Self>
{
    /// All four lanes `v`.
    fn splat(v: f64) -> Self;
    /// `s[0..4]` (panics if `s` is shorter).
    fn load(s: &[f64]) -> Self;
    /// Writes the lanes to `s[0..4]` (panics if `s` is shorter).
    fn store(self, s: &mut [f64]);
    /// The lanes.
    fn lanes(self) -> [f64; 4];
    /// `self·b + c` lane-wise with one rounding (IEEE fused multiply-add): one instruction
    /// where the CPU has FMA, `f64::mul_add` (the same value) elsewhere.
    fn mul_add(self, b: Self, c: Self) -> Self;
    /// `(l0 + l1) + (l2 + l3)`.
    #[inline(always)]
    fn sum(self) -> f64 {
        let a = self.lanes();
        (a[0] + a[1]) + (a[2] + a[3])
    }
}

/// [`F4`] as four scalars: any CPU.
#[derive(Clone, Copy)]
pub(crate) struct Sc([f64; 4]);

macro_rules! sc_op {
    ($tr:ident, $f:ident, $op:tt) => {
        impl std::ops::$tr for Sc {
            type Output = Sc;
            #[inline(always)]
            fn $f(self, o: Sc) -> Sc {
                let (a, b) = (self.0, o.0);
                Sc([a[0] $op b[0], a[1] $op b[1], a[2] $op b[2], a[3] $op b[3]])
            }
        }
    };
}
sc_op!(Add, add, +);
sc_op!(Sub, sub, -);
sc_op!(Mul, mul, *);

impl F4 for Sc {
    #[inline(always)]
    fn splat(v: f64) -> Sc {
        Sc([v; 4])
    }
    #[inline(always)]
    fn load(s: &[f64]) -> Sc {
        Sc([s[0], s[1], s[2], s[3]])
    }
    #[inline(always)]
    fn store(self, s: &mut [f64]) {
        s[..4].copy_from_slice(&self.0);
    }
    #[inline(always)]
    fn lanes(self) -> [f64; 4] {
        self.0
    }
    #[inline(always)]
    fn mul_add(self, b: Sc, c: Sc) -> Sc {
        let (a, b, c) = (self.0, b.0, c.0);
        Sc([
            a[0].mul_add(b[0], c[0]),
            a[1].mul_add(b[1], c[1]),
            a[2].mul_add(b[2], c[2]),
            a[3].mul_add(b[3], c[3]),
        ])
    }
}

#[cfg(target_arch = "x86_64")]
pub(crate) use avx::Avx;

#[cfg(target_arch = "x86_64")]
#[allow(unsafe_code)]
mod avx {
    use std::arch::x86_64::{
        __m256d, _mm256_add_pd, _mm256_fmadd_pd, _mm256_loadu_pd, _mm256_mul_pd, _mm256_set1_pd,
        _mm256_storeu_pd, _mm256_sub_pd,
    };

    /// [`F4`](super::F4) in one AVX register. Only the AVX2 copies made by
    /// [`simd_dispatch!`] use it, after the CPU was checked: every method is an AVX
    /// instruction.
    #[derive(Clone, Copy)]
    pub(crate) struct Avx(__m256d);

    macro_rules! avx_op {
        ($tr:ident, $f:ident, $intr:ident) => {
            impl std::ops::$tr for Avx {
                type Output = Avx;
                #[inline(always)]
                fn $f(self, o: Avx) -> Avx {
                    // SAFETY: reached only from AVX2 copies (see the type's docs).
                    unsafe { Avx($intr(self.0, o.0)) }
                }
            }
        };
    }
    avx_op!(Add, add, _mm256_add_pd);
    avx_op!(Sub, sub, _mm256_sub_pd);
    avx_op!(Mul, mul, _mm256_mul_pd);

    impl super::F4 for Avx {
        #[inline(always)]
        fn splat(v: f64) -> Avx {
            // SAFETY: as above.
            unsafe { Avx(_mm256_set1_pd(v)) }
        }
        #[inline(always)]
        fn load(s: &[f64]) -> Avx {
            let s = &s[..4];
            // SAFETY: as above; `s` has four elements.
            unsafe { Avx(_mm256_loadu_pd(s.as_ptr())) }
        }
        #[inline(always)]
        fn store(self, s: &mut [f64]) {
            let s = &mut s[..4];
            // SAFETY: as above; `s` has room for four elements.
            unsafe { _mm256_storeu_pd(s.as_mut_ptr(), self.0) }
        }
        #[inline(always)]
        fn lanes(self) -> [f64; 4] {
            let mut a = [0.0; 4];
            self.store(&mut a);
            a
        }
        #[inline(always)]
        fn mul_add(self, b: Avx, c: Avx) -> Avx {
            // SAFETY: as above (the AVX2 copies also enable FMA, checked with AVX2).
            unsafe { Avx(_mm256_fmadd_pd(self.0, b.0, c.0)) }
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::{mod_allan, noise_id::acf_noise_id, oadev_many, rate_to_phase, total, Mdev};

    /// The AVX2 and baseline copies of every dispatched kernel give the same bits (on a
    /// machine without AVX2 both runs take the baseline and the test is trivially true).
    #[test]
    fn avx2_and_baseline_copies_give_identical_bits() {
        let x: Vec<f64> = crate::test_walk(7, 50_001, 1e3)
            .into_iter()
            .enumerate()
            .map(|(i, w)| w + 1e-9 * (i as f64).powi(2))
            .collect();
        let ms = [1usize, 2, 3, 7, 64, 1000, 9000, 16_000];
        let run = || {
            let mut bits = Vec::new();
            for (d, _) in oadev_many(&x, 0.1, &ms) {
                bits.push(d.to_bits());
            }
            let shared = Mdev::for_many(&x);
            let mut fast_id = Mdev::new(&x);
            fast_id.many_ids = true;
            for (d, _) in fast_id.for_noise_id_many(0.1, &ms) {
                bits.push(d.to_bits());
            }
            // every τ of a short series: the sweeps over aligned copies
            let short = &x[..3001];
            let all: Vec<usize> = (1..1500).collect();
            for (d, _) in oadev_many(short, 0.1, &all) {
                bits.push(d.to_bits());
            }
            let mut short_id = Mdev::new(short);
            short_id.many_ids = true;
            for (d, _) in short_id.for_noise_id_many(0.1, &all[..999]) {
                bits.push(d.to_bits());
            }
            for v in rate_to_phase(&x, 10.0) {
                bits.push(v.to_bits());
            }
            for &m in &ms {
                bits.push(mod_allan(&x, 0.1, m).0.to_bits());
                bits.push(shared.at(0.1, m).0.to_bits());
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
