//! Deterministic random numbers: xoshiro256** seeded by SplitMix64, normals by the polar
//! method. Same seed, same numbers, on every platform (no dependency to drift under us).

/// xoshiro256** (Blackman & Vigna 2018).
#[derive(Clone, Debug)]
pub struct Rng {
    s: [u64; 4],
    spare_normal: Option<f64>,
}

/// One step of xoshiro256**: the next 64 bits of state `s`.
#[inline(always)]
fn xoshiro_next(s: &mut [u64; 4]) -> u64 {
    let result = s[1].wrapping_mul(5).rotate_left(7).wrapping_mul(9);
    let t = s[1] << 17;
    s[2] ^= s[0];
    s[3] ^= s[1];
    s[1] ^= s[2];
    s[0] ^= s[3];
    s[2] ^= t;
    s[3] = s[3].rotate_left(45);
    result
}

fn splitmix64(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

impl Rng {
    /// A generator from a 64-bit seed.
    pub fn new(seed: u64) -> Self {
        let mut st = seed;
        Self {
            s: [
                splitmix64(&mut st),
                splitmix64(&mut st),
                splitmix64(&mut st),
                splitmix64(&mut st),
            ],
            spare_normal: None,
        }
    }

    /// An independent stream for a named purpose (session k, axis j, …).
    pub fn fork(&mut self, stream: u64) -> Rng {
        Rng::new(self.next_u64() ^ stream.wrapping_mul(0xD1B5_4A32_D192_ED03))
    }

    /// Next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        xoshiro_next(&mut self.s)
    }

    /// Uniform in [0, 1).
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Standard normals by the ziggurat method (Marsaglia and Tsang 2000, 256 layers, as
    /// Doornik 2005 and rand_distr lay them out) into `out`: no logarithm but in the
    /// 0.03 % of draws that fall in the tail or a wedge, several times faster than
    /// [`Rng::normal`]. A different stream from [`Rng::normal`]'s, for long simulations
    /// where only the distribution matters (bootstrap replicates).
    pub fn fill_normal_ziggurat(&mut self, out: &mut [f64]) {
        let (x_tab, f_tab) = ziggurat_tables();
        // the state in locals (registers) through the loop, written back around the rare
        // edge draws: the same stream as drawing through `self`
        let mut st = self.s;
        for v in out.iter_mut() {
            let bits = xoshiro_next(&mut st);
            let i = (bits & 0xff) as usize;
            // 52 high bits as a uniform in (-1, 1)
            let u = 2.0 * (((bits >> 12) as f64 + 0.5) * (1.0 / (1u64 << 52) as f64)) - 1.0;
            let x = u * x_tab[i];
            *v = if x.abs() < x_tab[i + 1] {
                x
            } else {
                self.s = st;
                let e = self.ziggurat_edge(i, u, x, x_tab, f_tab);
                st = self.s;
                e
            };
        }
        self.s = st;
    }

    /// One ziggurat normal, [`Rng::fill_normal_ziggurat`]'s draw.
    pub fn normal_ziggurat(&mut self) -> f64 {
        let mut v = [0.0];
        self.fill_normal_ziggurat(&mut v);
        v[0]
    }

    /// A ziggurat draw `x = u·x_i` outside layer `i`'s rectangle: the tail beyond R
    /// (Marsaglia 1964) for the base layer, else the wedge test, and new draws while they
    /// are rejected.
    #[cold]
    fn ziggurat_edge(
        &mut self,
        mut i: usize,
        mut u: f64,
        mut x: f64,
        x_tab: &[f64; 257],
        f_tab: &[f64; 257],
    ) -> f64 {
        loop {
            if i == 0 {
                loop {
                    let a = (1.0 - self.uniform()).ln() / ZIGGURAT_R;
                    let b = (1.0 - self.uniform()).ln();
                    if -2.0 * b >= a * a {
                        return if u < 0.0 {
                            a - ZIGGURAT_R
                        } else {
                            ZIGGURAT_R - a
                        };
                    }
                }
            }
            if f_tab[i + 1] + (f_tab[i] - f_tab[i + 1]) * self.uniform() < (-0.5 * x * x).exp() {
                return x;
            }
            let bits = self.next_u64();
            i = (bits & 0xff) as usize;
            u = 2.0 * (((bits >> 12) as f64 + 0.5) * (1.0 / (1u64 << 52) as f64)) - 1.0;
            x = u * x_tab[i];
            if x.abs() < x_tab[i + 1] {
                return x;
            }
        }
    }

    /// Standard normal (Marsaglia's polar method).
    pub fn normal(&mut self) -> f64 {
        if let Some(z) = self.spare_normal.take() {
            return z;
        }
        loop {
            let u = 2.0 * self.uniform() - 1.0;
            let v = 2.0 * self.uniform() - 1.0;
            let s = u * u + v * v;
            if s > 0.0 && s < 1.0 {
                let f = (-2.0 * s.ln() / s).sqrt();
                self.spare_normal = Some(v * f);
                return u * f;
            }
        }
    }
}

/// Where the ziggurat's base layer ends (256 layers of equal area).
const ZIGGURAT_R: f64 = 3.654_152_885_361_009;
/// The area of each layer, under `exp(−x²/2)`.
const ZIGGURAT_V: f64 = 0.004_928_673_233_99;

/// The layers' right edges `x_i` (257, from the base's virtual width `V/f(R)` down to 0)
/// and `f(x_i) = exp(−x_i²/2)`: `x_1 = R`, `x_{i+1} = f⁻¹(f(x_i) + V/x_i)`.
fn ziggurat_tables() -> &'static ([f64; 257], [f64; 257]) {
    static TABLES: std::sync::OnceLock<([f64; 257], [f64; 257])> = std::sync::OnceLock::new();
    TABLES.get_or_init(|| {
        let f = |x: f64| (-0.5 * x * x).exp();
        let f_inv = |y: f64| (-2.0 * y.ln()).sqrt();
        let mut x = [0.0; 257];
        x[0] = ZIGGURAT_V / f(ZIGGURAT_R);
        x[1] = ZIGGURAT_R;
        for i in 2..256 {
            x[i] = f_inv(ZIGGURAT_V / x[i - 1] + f(x[i - 1]));
        }
        x[256] = 0.0;
        let mut fx = [0.0; 257];
        for i in 0..257 {
            fx[i] = f(x[i]);
        }
        (x, fx)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The ziggurat's draws have the normal's moments and tail frequencies.
    #[test]
    fn ziggurat_normal_moments_and_tails() {
        let mut r = Rng::new(7);
        let n = 2_000_000;
        let v: Vec<f64> = (0..n).map(|_| r.normal_ziggurat()).collect();
        let m = v.iter().sum::<f64>() / n as f64;
        let var = v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / n as f64;
        let kurt = v.iter().map(|x| (x - m).powi(4)).sum::<f64>() / n as f64 / (var * var);
        assert!(m.abs() < 3e-3, "mean {m}");
        assert!((var - 1.0).abs() < 4e-3, "variance {var}");
        assert!((kurt - 3.0).abs() < 0.03, "kurtosis {kurt}");
        // P(|z| > 2) = 0.0455, P(|z| > 3) = 0.0027, P(|z| > 3.654 (the tail)) = 2.58e-4
        for (z, p) in [(1.0, 0.3173), (2.0, 0.0455), (3.0, 0.0027), (3.7, 2.157e-4)] {
            let got = v.iter().filter(|x| x.abs() > z).count() as f64 / n as f64;
            let sd = (p * (1.0 - p) / n as f64).sqrt();
            assert!((got - p).abs() < 5.0 * sd, "P(|z| > {z}) = {got}, want {p}");
        }
    }

    #[test]
    fn normal_moments() {
        let mut r = Rng::new(1);
        let n = 200_000;
        let v: Vec<f64> = (0..n).map(|_| r.normal()).collect();
        let mean = v.iter().sum::<f64>() / n as f64;
        let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
        assert!(mean.abs() < 0.01, "{mean}");
        assert!((var - 1.0).abs() < 0.01, "{var}");
        let mut a = Rng::new(5);
        let mut b = Rng::new(5);
        assert_eq!(a.next_u64(), b.next_u64());
    }
}
