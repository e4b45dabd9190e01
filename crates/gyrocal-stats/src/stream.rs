//! Overlapping Allan deviation of integer counts streamed from storage, for logs too large
//! to hold as f64 phase (a 1e9-sample int16 log: 2 GB of counts, 8 GB of phase).
//!
//! With rate counts `y`, the phase second difference is a difference of window sums,
//! `x[i+2m] − 2x[i+m] + x[i] = τ0·(W2_i − W1_i)`, `W1_i = Σ_{j=i}^{i+m−1} y_j`,
//! `W2_i = Σ_{j=i+m}^{i+2m−1} y_j` (the mean cancels), updated in O(1) per term from three
//! cursors at `i`, `i+m`, `i+2m` — exact in i64, so OADEV (SP 1065 eq. 11) is
//! `σ(τ) = sqrt(Σ (W2−W1)² / (2n)) / m` in counts, the same as the in-memory estimator.
//! Noise identification uses the phase decimated by `m` (lag-1 ACF, B1 below 30 points) as
//! the in-memory path, with two differences stated here: beyond [`DECIMATED_CAP`] points
//! the ACF uses the first ones (its standard error, below 3e-4, is far inside the decision
//! margins), and B1's white/flicker-phase split by R(n) is not made (it needs MDEV). A B1
//! type the curve's slope contradicts is overruled as in memory.

use crate::dev::DevPoint;
use crate::noise_id::{acf_noise_id, b1_noise_id, slope_check, NoiseId};
use crate::{par, with_interval, Row, Stat};

/// Most decimated phase points kept per τ for noise identification.
pub const DECIMATED_CAP: usize = 10_000_000;

/// Samples per read.
const CHUNK: usize = 1 << 16;

/// Integer rate samples readable by position.
pub trait CountSource: Sync {
    /// Number of samples.
    fn len(&self) -> usize;
    /// Whether there is no sample.
    fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Reads samples `start..` into `out`, returning how many were read.
    fn read(&self, start: usize, out: &mut [i64]) -> std::io::Result<usize>;
}

struct Cursor<'a> {
    src: &'a dyn CountSource,
    buf: Vec<i64>,
    pos: usize,
    next_start: usize,
    len: usize,
}

impl<'a> Cursor<'a> {
    fn new(src: &'a dyn CountSource, start: usize) -> Self {
        Cursor {
            src,
            buf: Vec::new(),
            pos: 0,
            next_start: start,
            len: 0,
        }
    }

    #[inline]
    fn next(&mut self) -> std::io::Result<i64> {
        self.ensure()?;
        let v = self.buf[self.pos];
        self.pos += 1;
        Ok(v)
    }

    /// Samples buffered and not yet taken.
    fn avail(&self) -> usize {
        self.len - self.pos
    }

    /// Refills when empty.
    #[inline]
    fn ensure(&mut self) -> std::io::Result<()> {
        if self.pos == self.len {
            self.refill()?;
        }
        Ok(())
    }

    /// The next `l ≤ avail()` samples.
    fn take(&mut self, l: usize) -> &[i64] {
        let s = &self.buf[self.pos..self.pos + l];
        self.pos += l;
        s
    }

    #[cold]
    #[inline(never)]
    fn refill(&mut self) -> std::io::Result<()> {
        self.buf.resize(CHUNK, 0);
        self.len = self.src.read(self.next_start, &mut self.buf)?;
        if self.len == 0 {
            return Err(std::io::Error::new(
                std::io::ErrorKind::UnexpectedEof,
                "read past the end of the samples",
            ));
        }
        self.next_start += self.len;
        self.pos = 0;
        Ok(())
    }
}

/// Exact sum of all samples.
fn total(src: &dyn CountSource) -> std::io::Result<i64> {
    let mut c = Cursor::new(src, 0);
    let mut s = 0i64;
    for _ in 0..src.len() {
        s += c.next()?;
    }
    Ok(s)
}

/// One τ: the deviation and the decimated phase for noise identification.
fn one(
    src: &dyn CountSource,
    m: usize,
    tau0: f64,
    mean: f64,
) -> std::io::Result<(DevPoint, Vec<f64>)> {
    let n = src.len();
    let terms = (n + 1).saturating_sub(2 * m);
    let (mut w1, mut w2) = (0i64, 0i64);
    if terms > 0 {
        let mut c = Cursor::new(src, 0);
        for j in 0..2 * m {
            let v = c.next()?;
            if j < m {
                w1 += v;
            } else {
                w2 += v;
            }
        }
    }
    let cap = DECIMATED_CAP.min(n / m + 1);
    let mut dec = Vec::with_capacity(cap);
    let (mut ca, mut cb, mut cc) = (
        Cursor::new(src, 0),
        Cursor::new(src, m),
        Cursor::new(src, 2 * m),
    );
    let mut prefix = 0i64; // S_i = Σ_{j<i} y_j
    let mut sum = 0.0f64;
    let mut to_dec = 0usize; // countdown to the next multiple of m (no division per sample)
    let mut i = 0usize;
    while i < terms {
        let advances = terms - 1 - i;
        if advances == 0 {
            // the last term: record it, no advance
            if to_dec == 0 && dec.len() < cap {
                dec.push(tau0 * (prefix as f64 - i as f64 * mean));
            }
            let v = (w2 - w1) as f64;
            sum += v * v;
            break;
        }
        let l = advances.min(ca.avail()).min(cb.avail()).min(cc.avail());
        if l == 0 {
            ca.ensure()?;
            cb.ensure()?;
            cc.ensure()?;
            continue;
        }
        let (sa, sb, sc) = (ca.take(l), cb.take(l), cc.take(l));
        let mut block = 0.0f64;
        for k in 0..l {
            if to_dec == 0 {
                if dec.len() < cap {
                    dec.push(tau0 * (prefix as f64 - (i + k) as f64 * mean));
                }
                to_dec = m;
            }
            to_dec -= 1;
            let v = (w2 - w1) as f64;
            block += v * v;
            w1 += sb[k] - sa[k];
            w2 += sc[k] - sb[k];
            prefix += sa[k];
        }
        sum += block;
        i += l;
    }
    // the rest of the decimated phase, up to x_N: `ca` has read y_0 … y_{terms−2}
    let mut i = 0;
    if terms > 0 {
        prefix += ca.next()?;
        i = terms;
    }
    while i <= n && dec.len() < cap {
        if i % m == 0 {
            dec.push(tau0 * (prefix as f64 - i as f64 * mean));
        }
        if i < n {
            prefix += ca.next()?;
        }
        i += 1;
    }
    let dev = if terms > 0 {
        (sum / (2.0 * terms as f64)).sqrt() / m as f64
    } else {
        f64::NAN
    };
    Ok((
        DevPoint {
            m,
            tau_s: m as f64 * tau0,
            dev,
            n: terms,
        },
        dec,
    ))
}

/// OADEV of streamed counts at factors `ms`, with noise identification and intervals at
/// `ci_level`; deviations in counts (scale them by the count's unit).
pub fn oadev_counts(
    src: &dyn CountSource,
    rate_hz: f64,
    ms: &[usize],
    ci_level: f64,
) -> std::io::Result<Vec<Row>> {
    let tau0 = 1.0 / rate_hz;
    let n = src.len();
    let mean = if n > 0 {
        total(src)? as f64 / n as f64
    } else {
        0.0
    };
    // each τ's point and noise type, and whether B1 gave the type
    type Found = (DevPoint, Option<NoiseId>, bool);
    let results = par::map(ms, |&m| -> std::io::Result<Option<Found>> {
        let (p, dec) = one(src, m, tau0, mean)?;
        if p.n < 2 || !p.dev.is_finite() {
            return Ok(None);
        }
        let acf = acf_noise_id(&dec, 1, 2);
        let by_b1 = acf.is_none();
        let noise = acf.or_else(|| b1_noise_id(&dec, tau0 * m as f64, 1));
        Ok(Some((p, noise, by_b1)))
    });
    let mut found = Vec::new();
    for r in results {
        if let Some(f) = r? {
            found.push(f);
        }
    }
    // a B1 type the measured curve contradicts is overruled, as in the in-memory path
    let taus: Vec<f64> = found.iter().map(|(p, ..)| p.tau_s).collect();
    let devs: Vec<f64> = found.iter().map(|(p, ..)| p.dev).collect();
    Ok(found
        .iter()
        .enumerate()
        .map(|(k, (p, noise, by_b1))| {
            let noise = match noise {
                Some(id) if *by_b1 => Some(slope_check(Stat::Oadev, &taus, &devs, k, *id)),
                other => *other,
            };
            with_interval(Stat::Oadev, p, noise, n + 1, ci_level)
        })
        .collect())
}
