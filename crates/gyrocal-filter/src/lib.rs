//! # gyrocal-filter — the moving-average "circular queue" (the lab procedure, §3.1)
//!
//! `Ŷ = (1/N) Σ_{n=1}^{N} X(n)` over the last `N` samples, as a fixed-capacity ring buffer:
//! O(1) per sample, no heap, `no_std`, the same code on the STM32 and on the host.
//!
//! * **Raw sensor counts** (`i16`, `i32`) are summed in an `i64`: exact forever (2^63 is
//!   over 2^47 full-scale `i16` samples in one window, far past any capacity).
//! * **Floats** (`f32`, `f64`) are summed in `f64` with Neumaier compensation, and the sum
//!   is recomputed exactly from the buffer each time the write index wraps, so rounding
//!   error cannot accumulate beyond one window's worth of updates, however long the run.
//! * **While the queue fills** the output is the mean of the samples seen so far (the
//!   first output equals the first sample), never a value diluted by zeros.
//!
//! ```
//! use gyrocal_filter::MovingAverage;
//! let mut f: MovingAverage<f32, 128> = MovingAverage::new(100).unwrap(); // 10 s at 10 Hz
//! assert_eq!(f.push(1.0), 1.0);
//! assert_eq!(f.push(3.0), 2.0);
//! ```
#![no_std]
#![deny(missing_docs)]

/// A sample type the filter can average, with its accumulator.
pub trait Sample: Copy + Default + core::fmt::Debug {
    /// Running sum of samples in the window.
    type Acc: Copy + Default + core::fmt::Debug;
    /// `acc += x`.
    fn add(acc: &mut Self::Acc, x: Self);
    /// `acc -= x`.
    fn sub(acc: &mut Self::Acc, x: Self);
    /// The exact sum of `buf`, to replace a running sum (bounds its rounding error).
    fn resum(buf: &[Self]) -> Self::Acc;
    /// `acc / count` as `f64`.
    fn mean(acc: &Self::Acc, count: usize) -> f64;
    /// Whether the running sum should be recomputed from the buffer on wrap.
    const RESUM_ON_WRAP: bool;
}

macro_rules! int_sample {
    ($t:ty) => {
        impl Sample for $t {
            type Acc = i64;
            fn add(acc: &mut i64, x: $t) {
                *acc += i64::from(x);
            }
            fn sub(acc: &mut i64, x: $t) {
                *acc -= i64::from(x);
            }
            fn resum(buf: &[$t]) -> i64 {
                buf.iter().map(|&v| i64::from(v)).sum()
            }
            fn mean(acc: &i64, count: usize) -> f64 {
                *acc as f64 / count as f64
            }
            const RESUM_ON_WRAP: bool = false;
        }
    };
}
int_sample!(i16);
int_sample!(i32);

/// Neumaier-compensated `f64` sum: `sum + comp` is the running total.
#[derive(Clone, Copy, Debug, Default)]
pub struct CompensatedSum {
    sum: f64,
    comp: f64,
}

impl CompensatedSum {
    /// Adds `x` (Neumaier's variant of Kahan summation).
    pub fn add(&mut self, x: f64) {
        let t = self.sum + x;
        if self.sum.abs() >= x.abs() {
            self.comp += (self.sum - t) + x;
        } else {
            self.comp += (x - t) + self.sum;
        }
        self.sum = t;
    }

    /// The compensated total.
    pub fn value(&self) -> f64 {
        self.sum + self.comp
    }
}

macro_rules! float_sample {
    ($t:ty) => {
        impl Sample for $t {
            type Acc = CompensatedSum;
            fn add(acc: &mut CompensatedSum, x: $t) {
                acc.add(f64::from(x));
            }
            fn sub(acc: &mut CompensatedSum, x: $t) {
                acc.add(-f64::from(x));
            }
            fn resum(buf: &[$t]) -> CompensatedSum {
                let mut s = CompensatedSum::default();
                for &v in buf {
                    s.add(f64::from(v));
                }
                s
            }
            fn mean(acc: &CompensatedSum, count: usize) -> f64 {
                acc.value() / count as f64
            }
            const RESUM_ON_WRAP: bool = true;
        }
    };
}
float_sample!(f32);
float_sample!(f64);

/// A window length the filter cannot hold.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct WindowError {
    /// The window asked for, in samples.
    pub window: usize,
    /// The filter's capacity, in samples.
    pub capacity: usize,
}

impl core::fmt::Display for WindowError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(
            f,
            "averaging window of {} samples is outside 1..={}",
            self.window, self.capacity
        )
    }
}

/// Moving average of the last `window` samples (`1 <= window <= CAP`).
#[derive(Clone, Debug)]
pub struct MovingAverage<T: Sample, const CAP: usize> {
    buf: [T; CAP],
    window: usize,
    /// Next slot to write, in `0..window`.
    head: usize,
    /// Samples in the window, `<= window`.
    count: usize,
    acc: T::Acc,
}

impl<T: Sample, const CAP: usize> MovingAverage<T, CAP> {
    /// A filter averaging the last `window` samples.
    pub fn new(window: usize) -> Result<Self, WindowError> {
        if window == 0 || window > CAP {
            return Err(WindowError {
                window,
                capacity: CAP,
            });
        }
        Ok(Self {
            buf: [T::default(); CAP],
            window,
            head: 0,
            count: 0,
            acc: T::Acc::default(),
        })
    }

    /// The window length in samples.
    pub fn window(&self) -> usize {
        self.window
    }

    /// Samples currently averaged (`window` once full).
    pub fn len(&self) -> usize {
        self.count
    }

    /// Whether no sample has been pushed since creation or [`reset`](Self::reset).
    pub fn is_empty(&self) -> bool {
        self.count == 0
    }

    /// Whether the window is full.
    pub fn is_full(&self) -> bool {
        self.count == self.window
    }

    /// Forgets all samples.
    pub fn reset(&mut self) {
        self.head = 0;
        self.count = 0;
        self.acc = T::Acc::default();
    }

    /// Changes the window length; forgets all samples.
    pub fn set_window(&mut self, window: usize) -> Result<(), WindowError> {
        *self = Self::new(window)?;
        Ok(())
    }

    /// Adds a sample and returns the mean of the last `min(len, window)` samples.
    pub fn push(&mut self, x: T) -> f64 {
        if self.count == self.window {
            T::sub(&mut self.acc, self.buf[self.head]);
        } else {
            self.count += 1;
        }
        self.buf[self.head] = x;
        T::add(&mut self.acc, x);
        self.head += 1;
        if self.head == self.window {
            self.head = 0;
            if T::RESUM_ON_WRAP {
                self.acc = T::resum(&self.buf[..self.window]);
            }
        }
        T::mean(&self.acc, self.count)
    }

    /// The current mean, `None` before the first sample.
    pub fn mean(&self) -> Option<f64> {
        (self.count > 0).then(|| T::mean(&self.acc, self.count))
    }
}

/// Three axes filtered together (gx, gy, gz), as the firmware streams them.
#[derive(Clone, Debug)]
pub struct MovingAverage3<T: Sample, const CAP: usize> {
    axes: [MovingAverage<T, CAP>; 3],
}

impl<T: Sample, const CAP: usize> MovingAverage3<T, CAP> {
    /// Three filters of `window` samples.
    pub fn new(window: usize) -> Result<Self, WindowError> {
        let f = MovingAverage::new(window)?;
        Ok(Self {
            axes: [f.clone(), f.clone(), f],
        })
    }

    /// Pushes one sample per axis, returns the three means.
    pub fn push(&mut self, x: [T; 3]) -> [f64; 3] {
        [
            self.axes[0].push(x[0]),
            self.axes[1].push(x[1]),
            self.axes[2].push(x[2]),
        ]
    }

    /// The window length in samples.
    pub fn window(&self) -> usize {
        self.axes[0].window()
    }
}
