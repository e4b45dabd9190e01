//! The statistics' memory layouts: shifted copies for aligned loads, and the huge-page
//! buffers of [`gyrocal_buf`] (re-exported here).

pub use gyrocal_buf::{vec_with_capacity, zeroed, F64Buf};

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
