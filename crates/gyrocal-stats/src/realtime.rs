//! Deviations updated one phase sample at a time (Dobrogowski & Kasznia, "Real-time
//! assessment of Allan deviation and time deviation", IFCS 2007; allantools 2024.6
//! `realtime`): each new sample adds one term to every averaging factor's sum, so the
//! current OADEV, OHDEV or TDEV is known after every sample.

/// Which deviation a [`Realtime`] keeps.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RealtimeKind {
    /// Overlapping Allan deviation, Dobrogowski 2007 eq. 9.
    Oadev,
    /// Overlapping Hadamard deviation.
    Ohdev,
    /// Time deviation, Dobrogowski 2007 eq. 12.
    Tdev,
}

/// A running deviation at a list of averaging factors (`τ = af·τ0`), optionally adding
/// factors `{1, 1.78, 3.16, 5.62} × 10^k` (4 per decade by default) as the series grows.
#[derive(Clone, Debug)]
pub struct Realtime {
    kind: RealtimeKind,
    tau0_s: f64,
    x: Vec<f64>,
    afs: Vec<usize>,
    /// Per factor: the running sum (OADEV, OHDEV: of squares; TDEV: of third differences).
    s: Vec<f64>,
    /// TDEV: the sum of squares of `s`.
    so: Vec<f64>,
    dev: Vec<f64>,
    auto: Option<AutoFactors>,
}

#[derive(Clone, Debug)]
struct AutoFactors {
    per_decade: Vec<f64>,
    idx: usize,
    decade: i32,
}

impl Realtime {
    /// A running `kind` deviation at factors `afs`; `auto_per_decade` starts from factor 1
    /// alone and adds `n` factors per decade once enough samples exist for them.
    pub fn new(
        kind: RealtimeKind,
        afs: &[usize],
        tau0_s: f64,
        auto_per_decade: Option<usize>,
    ) -> Self {
        let (afs, auto) = match auto_per_decade {
            Some(n) => {
                let n = n.max(1);
                let per_decade = (0..n).map(|k| 10f64.powf(k as f64 / n as f64)).collect();
                (
                    vec![1],
                    Some(AutoFactors {
                        per_decade,
                        idx: 0,
                        decade: 0,
                    }),
                )
            }
            None => (afs.iter().map(|&a| a.max(1)).collect(), None),
        };
        let k = afs.len();
        Realtime {
            kind,
            tau0_s,
            x: Vec::new(),
            afs,
            s: vec![0.0; k],
            so: vec![0.0; k],
            dev: vec![0.0; k],
            auto,
        }
    }

    /// The averaging factors.
    pub fn factors(&self) -> &[usize] {
        &self.afs
    }

    /// The deviations at [`Realtime::factors`] (0 until a factor has its first term).
    pub fn devs(&self) -> &[f64] {
        &self.dev
    }

    /// The phase samples so far.
    pub fn phase(&self) -> &[f64] {
        &self.x
    }

    /// Adds a rate sample: the phase advances by `y` (in rate units × τ0 = 1 sample).
    pub fn add_frequency(&mut self, y: f64) {
        if self.x.is_empty() {
            self.add_phase(0.0);
        }
        let last = self.x[self.x.len() - 1];
        self.add_phase(last + y);
    }

    /// Adds a phase sample and updates every factor.
    pub fn add_phase(&mut self, x_new: f64) {
        self.x.push(x_new);
        let len = self.x.len();
        for k in 0..self.afs.len() {
            let af = self.afs[k];
            match self.kind {
                RealtimeKind::Oadev if len > 2 * af => {
                    let i = len - 1;
                    let v = self.x[i] - 2.0 * self.x[i - af] + self.x[i - 2 * af];
                    self.s[k] += v * v;
                    let t = af as f64 * self.tau0_s;
                    self.dev[k] = (self.s[k] / (2.0 * t * t * (len - 2 * af) as f64)).sqrt();
                }
                RealtimeKind::Ohdev if len > 3 * af => {
                    let i = len - 1;
                    let v = self.x[i] - 3.0 * self.x[i - af] + 3.0 * self.x[i - 2 * af]
                        - self.x[i - 3 * af];
                    self.s[k] += v * v;
                    let t = af as f64 * self.tau0_s;
                    self.dev[k] = (self.s[k] / (6.0 * t * t * (len - 3 * af) as f64)).sqrt();
                }
                RealtimeKind::Tdev if len > 3 * af => {
                    let i = len - 1;
                    self.s[k] += -self.x[i - 3 * af] + 3.0 * self.x[i - 2 * af]
                        - 3.0 * self.x[i - af]
                        + self.x[i];
                    self.so[k] += self.s[k] * self.s[k];
                    self.tdev_update(k);
                }
                RealtimeKind::Tdev if len > 2 * af => {
                    let j = len - 1;
                    self.s[k] += self.x[j] - 2.0 * self.x[j - af] + self.x[j - 2 * af];
                    if len == 3 * af {
                        self.so[k] = self.s[k] * self.s[k];
                        self.tdev_update(k);
                    }
                }
                _ => {}
            }
        }
        self.grow();
    }

    /// TDEV² = So / (6 (N − 3af + 1) af²) (Dobrogowski 2007 eq. 12), N samples so far.
    fn tdev_update(&mut self, k: usize) {
        let af = self.afs[k] as f64;
        let n = self.x.len() as f64;
        self.dev[k] = (self.so[k] / (6.0 * (n - 3.0 * af + 1.0) * af * af)).sqrt();
    }

    fn grow(&mut self) {
        let Some(auto) = self.auto.as_mut() else {
            return;
        };
        let (mut idx, mut decade) = (auto.idx + 1, auto.decade);
        if idx == auto.per_decade.len() {
            idx = 0;
            decade += 1;
        }
        let next = (10f64.powi(decade) * auto.per_decade[idx]).round_ties_even() as usize;
        if self.x.len() > 2 * next {
            auto.idx = idx;
            auto.decade = decade;
            self.afs.push(next);
            self.s.push(0.0);
            self.so.push(0.0);
            self.dev.push(0.0);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{dev, mod_allan};

    #[test]
    fn the_running_values_are_the_batch_values() {
        let x = crate::test_walk(3, 400, 0.0);
        let afs = [1, 2, 5, 13];
        let mut oa = Realtime::new(RealtimeKind::Oadev, &afs, 0.5, None);
        let mut oh = Realtime::new(RealtimeKind::Ohdev, &afs, 0.5, None);
        let mut td = Realtime::new(RealtimeKind::Tdev, &afs, 0.5, None);
        for &v in &x {
            oa.add_phase(v);
            oh.add_phase(v);
            td.add_phase(v);
        }
        for (k, &m) in afs.iter().enumerate() {
            let a = dev::allan(&x, 0.5, m, 1).0;
            let h = dev::hadamard(&x, 0.5, m, 1).0;
            let t = mod_allan(&x, 0.5, m).0 * m as f64 * 0.5 / 3f64.sqrt();
            assert!((oa.devs()[k] / a - 1.0).abs() < 1e-10, "oadev m={m}");
            assert!((oh.devs()[k] / h - 1.0).abs() < 1e-10, "ohdev m={m}");
            assert!(
                (td.devs()[k] / t - 1.0).abs() < 1e-10,
                "tdev m={m}: {} vs {t}",
                td.devs()[k]
            );
        }
    }
}
