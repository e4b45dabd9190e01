//! What the live view of a capture shows, computed as the samples arrive: the running
//! overlapping Allan deviation per axis, the noise terms fitted to it, the temperature and
//! its drift, and how long until a target precision is met.
//!
//! The samples are averaged in blocks of `b = max(1, round(rate/10))` (τ₀ = b/rate, about
//! 0.1 s), and each block mean feeds a running OADEV at octave factors (Dobrogowski &
//! Kasznia 2007, [`gyrocal_stats::realtime`]): O(1) per block and factor, and memory of 8
//! bytes per block per axis (7 MB for 24 h). About once a second the octave points with at
//! least as many terms as their factor are fitted as `gyrocal noise` fits a curve
//! ([`gyrocal_noise::fit`]); with a target, the planner says from that fit what relative
//! standard error `gyrocal noise` on the file would state for the log as long as it is now
//! ([`at_duration`]: the target is met when it is at or below the target on every axis) and
//! how long the log must be ([`duration_for`]). Both run on a worker thread, so the
//! capture's loop only adds a block and copies the points. `gyrocal noise` on the file is the full
//! analysis: the live figures are its preview at τ ≥ τ₀.

use gyrocal_noise::plan::{at_duration, duration_for, human_duration};
use gyrocal_noise::{NoiseFit, Term};
use gyrocal_stats::realtime::{Realtime, RealtimeKind};
use gyrocal_stats::Row;
use std::collections::VecDeque;
use std::sync::mpsc;

/// A precision to reach: `term` within `relative` 1σ standard error (0.2 for 20 %).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Target {
    /// The term.
    pub term: Term,
    /// Relative 1σ standard error.
    pub relative: f64,
}

/// One axis's live figures.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct AxisLive {
    /// Octave τ (s) and OADEV (deg/s) so far.
    pub oadev: Vec<(f64, f64)>,
    /// N and its standard error, deg/√h (once fitted).
    pub arw_deg_per_sqrt_h: Option<(f64, Option<f64>)>,
    /// B and its standard error, deg/h (once the curve shows a floor).
    pub bias_instability_deg_per_h: Option<(f64, Option<f64>)>,
    /// The target term's relative standard error that `gyrocal noise` on the file would
    /// state now (the planner's expectation for a log this long, from the live fit).
    pub target_relative: Option<f64>,
    /// The log length the target needs on this axis, s (`None`: not known yet, or no
    /// length up to the planner's longest does it).
    pub target_duration_s: Option<f64>,
}

/// Where the target stands.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TargetState {
    /// Not enough data to say yet.
    Unknown,
    /// Needs about this much more, s (the longest axis).
    Left(f64),
    /// No length the planner tries reaches it.
    Unreachable,
    /// Met on every axis, at this elapsed time (s).
    Met(f64),
}

/// Everything the view shows at one moment.
#[derive(Clone, Debug, PartialEq)]
pub struct Snapshot {
    /// Seconds of data (the last sample's time).
    pub elapsed_s: f64,
    /// Samples received.
    pub samples: u64,
    /// The capture's rate, Hz (from the samples' times).
    pub rate_hz: f64,
    /// Last temperature, °C.
    pub temp_c: f64,
    /// Temperature drift over the last minute, °C/min.
    pub temp_drift_c_per_min: Option<f64>,
    /// x, y, z.
    pub axes: Vec<AxisLive>,
    /// The target and where it stands.
    pub target: Option<(Target, TargetState)>,
}

/// Octave factors, up to 2³⁰ blocks.
fn octaves() -> Vec<usize> {
    (0..31).map(|k| 1usize << k).collect()
}

struct FitJob {
    rows: [Vec<Row>; 3],
    blocks: usize,
    elapsed_s: f64,
}

struct FitDone {
    fits: [Option<NoiseFit>; 3],
    /// Per axis: the target term's expected relative standard error of `gyrocal noise` on
    /// the file as long as it is now, and the length that meets the target.
    plans: [(Option<f64>, Option<f64>); 3],
}

/// The live statistics of one capture.
pub struct Live {
    rate_hz: f64,
    block: usize,
    acc: [f64; 3],
    acc_n: [usize; 3],
    in_block: usize,
    last_mean: [f64; 3],
    rt: [Realtime; 3],
    /// Block mean temperatures of the last minute: (time s, °C).
    temps: VecDeque<(f64, f64)>,
    temp_acc: (f64, usize),
    samples: u64,
    t_first: Option<f64>,
    t_last: f64,
    temp_c: f64,
    target: Option<Target>,
    job: Option<mpsc::Receiver<FitDone>>,
    done: Option<FitDone>,
    met_at: Option<f64>,
}

impl Live {
    /// Live statistics of a stream at `rate_hz` (the configured rate), with an optional
    /// target.
    pub fn new(rate_hz: f64, target: Option<Target>) -> Live {
        let block = (rate_hz / 10.0).round().max(1.0) as usize;
        let tau0 = block as f64 / rate_hz;
        let rt = || Realtime::new(RealtimeKind::Oadev, &octaves(), tau0, None);
        Live {
            rate_hz,
            block,
            acc: [0.0; 3],
            acc_n: [0; 3],
            in_block: 0,
            last_mean: [0.0; 3],
            rt: [rt(), rt(), rt()],
            temps: VecDeque::new(),
            temp_acc: (0.0, 0),
            samples: 0,
            t_first: None,
            t_last: 0.0,
            temp_c: f64::NAN,
            target,
            job: None,
            done: None,
            met_at: None,
        }
    }

    /// The block length (samples) and τ₀ of the running deviation, s.
    pub fn block(&self) -> (usize, f64) {
        (self.block, self.block as f64 / self.rate_hz)
    }

    /// One sample (a NaN rate, a sample the sensor marked invalid, is left out of its
    /// block's mean; a block with none takes the previous block's).
    pub fn sample(&mut self, time_s: f64, rate_dps: [f64; 3], temp_c: f64) {
        self.samples += 1;
        self.t_first.get_or_insert(time_s);
        self.t_last = time_s;
        if temp_c.is_finite() {
            self.temp_c = temp_c;
            self.temp_acc.0 += temp_c;
            self.temp_acc.1 += 1;
        }
        for ((acc, n), r) in self.acc.iter_mut().zip(&mut self.acc_n).zip(rate_dps) {
            if r.is_finite() {
                *acc += r;
                *n += 1;
            }
        }
        self.in_block += 1;
        if self.in_block == self.block {
            for a in 0..3 {
                let m = if self.acc_n[a] > 0 {
                    self.acc[a] / self.acc_n[a] as f64
                } else {
                    self.last_mean[a]
                };
                self.last_mean[a] = m;
                // the phase (deg) advances by the block's mean rate times τ₀
                self.rt[a].add_frequency(m * self.block as f64 / self.rate_hz);
            }
            self.acc = [0.0; 3];
            self.acc_n = [0; 3];
            self.in_block = 0;
            if self.temp_acc.1 > 0 {
                self.temps
                    .push_back((time_s, self.temp_acc.0 / self.temp_acc.1 as f64));
                self.temp_acc = (0.0, 0);
                while self.temps.front().is_some_and(|&(t, _)| time_s - t > 60.0) {
                    self.temps.pop_front();
                }
            }
        }
    }

    /// The octave rows of axis `a` with at least as many terms as their factor.
    fn rows(&self, a: usize) -> Vec<Row> {
        let rt = &self.rt[a];
        let len = rt.phase().len();
        rt.factors()
            .iter()
            .zip(rt.devs())
            .filter(|(&m, &d)| d > 0.0 && len > 2 * m && len - 2 * m >= m)
            .map(|(&m, &d)| Row {
                m,
                tau_s: m as f64 * self.block as f64 / self.rate_hz,
                dev: d,
                n: len - 2 * m,
                noise: None,
                edf: None,
                ci_low: None,
                ci_high: None,
            })
            .collect()
    }

    /// Starts a fit of the points so far on a worker thread if none is running, and takes
    /// the result of one that has finished. Called about once a second.
    pub fn refresh(&mut self) {
        if let Some(rx) = &self.job {
            match rx.try_recv() {
                Ok(d) => {
                    self.done = Some(d);
                    self.job = None;
                }
                Err(mpsc::TryRecvError::Empty) => return,
                Err(mpsc::TryRecvError::Disconnected) => self.job = None,
            }
        }
        let rows = [self.rows(0), self.rows(1), self.rows(2)];
        if rows.iter().all(|r| r.len() < 3) {
            return;
        }
        let job = FitJob {
            rows,
            blocks: self.rt[0].phase().len(),
            elapsed_s: self.elapsed_s(),
        };
        let (tx, rx) = mpsc::channel();
        let live_rate = self.rate_hz / self.block as f64;
        let capture_rate = self.rate_hz;
        let target = self.target;
        std::thread::spawn(move || {
            let fits = job
                .rows
                .map(|r| gyrocal_noise::fit(&r, live_rate, job.blocks).ok());
            let plans = [0, 1, 2].map(|a| {
                let (Some(f), Some(t)) = (fits[a].as_ref(), target) else {
                    return (None, None);
                };
                let now = at_duration(&f.model, capture_rate, job.elapsed_s.max(1.0))
                    .ok()
                    .and_then(|v| v.into_iter().find(|a| a.term == t.term))
                    .and_then(|a| a.relative_stderr);
                let need = duration_for(&f.model, capture_rate, t.term, t.relative)
                    .ok()
                    .flatten();
                (now, need)
            });
            let _ = tx.send(FitDone { fits, plans });
        });
        self.job = Some(rx);
    }

    fn elapsed_s(&self) -> f64 {
        self.t_first.map_or(0.0, |t0| self.t_last - t0)
    }

    /// What the view shows now.
    pub fn snapshot(&mut self) -> Snapshot {
        let elapsed_s = self.elapsed_s();
        // least-squares slope of the last minute's block temperatures, once 30 s are in
        let drift = match (self.temps.front(), self.temps.back()) {
            (Some(&(t0, _)), Some(&(t1, _))) if t1 - t0 >= 30.0 => {
                let n = self.temps.len() as f64;
                let (mt, mc) = self
                    .temps
                    .iter()
                    .fold((0.0, 0.0), |(a, b), &(t, c)| (a + t / n, b + c / n));
                let (sxy, sxx) = self.temps.iter().fold((0.0, 0.0), |(a, b), &(t, c)| {
                    (a + (t - mt) * (c - mc), b + (t - mt) * (t - mt))
                });
                (sxx > 0.0).then(|| sxy / sxx * 60.0)
            }
            _ => None,
        };
        let mut axes: Vec<AxisLive> = (0..3)
            .map(|a| AxisLive {
                oadev: self.rows(a).iter().map(|r| (r.tau_s, r.dev)).collect(),
                ..AxisLive::default()
            })
            .collect();
        if let Some(d) = &self.done {
            for (a, ax) in axes.iter_mut().enumerate() {
                let Some(f) = &d.fits[a] else {
                    continue;
                };
                let est = |t: Term| {
                    let e = f.get(t);
                    e.value.map(|v| (v, e.stderr))
                };
                ax.arw_deg_per_sqrt_h = est(Term::AngleRandomWalk);
                ax.bias_instability_deg_per_h = est(Term::BiasInstability);
                if self.target.is_some() {
                    (ax.target_relative, ax.target_duration_s) = d.plans[a];
                }
            }
        }
        let target = self.target.map(|t| {
            let met = axes
                .iter()
                .all(|a| a.target_relative.is_some_and(|r| r <= t.relative));
            if met && self.met_at.is_none() {
                self.met_at = Some(elapsed_s);
            }
            let state = if let Some(at) = self.met_at {
                TargetState::Met(at)
            } else if self.done.is_none() {
                TargetState::Unknown
            } else if axes.iter().any(|a| a.target_duration_s.is_none()) {
                if axes.iter().all(|a| a.target_relative.is_none()) {
                    TargetState::Unknown
                } else {
                    TargetState::Unreachable
                }
            } else {
                let need = axes
                    .iter()
                    .filter_map(|a| a.target_duration_s)
                    .fold(0.0, f64::max);
                TargetState::Left((need - elapsed_s).max(0.0))
            };
            (t, state)
        });
        Snapshot {
            elapsed_s,
            samples: self.samples,
            rate_hz: self.rate_hz,
            temp_c: self.temp_c,
            temp_drift_c_per_min: drift,
            axes,
            target,
        }
    }
}

/// `0.2295 ± 0.0031`, or the value alone without a standard error.
pub fn fmt_estimate(e: Option<(f64, Option<f64>)>) -> String {
    match e {
        Some((v, Some(se))) => format!("{v:.4} ± {se:.4}"),
        Some((v, None)) => format!("{v:.4}"),
        None => "-".into(),
    }
}

impl Snapshot {
    /// The target in words: `B within 20 %: about 2 h 10 min more`, `… met at 1 h 03 min`.
    pub fn target_text(&self) -> Option<String> {
        let (t, state) = self.target?;
        let head = format!("{} within {:.0} %", t.term.letter(), t.relative * 100.0);
        let worst = self
            .axes
            .iter()
            .filter_map(|a| a.target_relative)
            .fold(f64::NAN, f64::max);
        let now = if worst.is_finite() {
            format!(" (now {:.0} %)", worst * 100.0)
        } else {
            String::new()
        };
        Some(match state {
            TargetState::Unknown => format!("{head}: not known yet{now}"),
            TargetState::Left(s) => format!("{head} in about {}{now}", human_duration(s)),
            TargetState::Unreachable => {
                format!("{head}: no log length the planner tries reaches it{now}")
            }
            TargetState::Met(at) => format!("{head}: met at {}{now}", human_duration(at)),
        })
    }

    /// Whether the target is met.
    pub fn target_met(&self) -> bool {
        matches!(self.target, Some((_, TargetState::Met(_))))
    }

    /// The snapshot as plain lines (a log, a pipe): the counts, then per axis N, B and
    /// the OADEV at the octave τ.
    pub fn lines(&self) -> Vec<String> {
        let mut out = vec![format!(
            "{:.1} s of data, {} samples, {:.2} degC{}",
            self.elapsed_s,
            self.samples,
            self.temp_c,
            self.temp_drift_c_per_min
                .map_or(String::new(), |d| format!(" ({d:+.3} degC/min)"))
        )];
        for (name, a) in ["x", "y", "z"].iter().zip(&self.axes) {
            out.push(format!(
                "{name}: N {} deg/sqrt(h)  B {} deg/h  OADEV {}",
                fmt_estimate(a.arw_deg_per_sqrt_h),
                fmt_estimate(a.bias_instability_deg_per_h),
                a.oadev
                    .iter()
                    .map(|(t, d)| format!("{t:.3}s:{d:.3e}"))
                    .collect::<Vec<_>>()
                    .join(" ")
            ));
        }
        if let Some(t) = self.target_text() {
            out.push(t);
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// White noise of known N: the running OADEV at octave τ follows σ(τ) = N/√τ, and the
    /// fit on the worker thread gives N.
    #[test]
    fn white_noise_gives_its_n_live() {
        let rate: f64 = 100.0;
        let sigma: f64 = 0.05; // deg/s per sample
        let n_true = sigma / rate.sqrt() * 60.0; // deg/√h
        let mut live = Live::new(rate, None);
        assert_eq!(live.block(), (10, 0.1));
        let mut rng = gyrocal_sim::Rng::new(0x1234_5678_9abc_def0);
        let mut normal = || rng.normal();
        for k in 0..60_000 {
            let r = [sigma * normal(), sigma * normal(), sigma * normal()];
            live.sample(k as f64 / rate, r, 25.0);
        }
        live.refresh();
        let mut snap = live.snapshot();
        for _ in 0..200 {
            if snap.axes[0].arw_deg_per_sqrt_h.is_some() {
                break;
            }
            std::thread::sleep(std::time::Duration::from_millis(20));
            live.refresh();
            snap = live.snapshot();
        }
        for a in &snap.axes {
            let tau1 = a.oadev.iter().find(|p| (p.0 - 1.6).abs() < 1e-9).unwrap();
            let want = sigma / (rate * tau1.0).sqrt();
            assert!((tau1.1 / want - 1.0).abs() < 0.1, "{tau1:?} vs {want}");
            let (n, se) = a.arw_deg_per_sqrt_h.unwrap();
            assert!((n / n_true - 1.0).abs() < 0.05, "N {n} vs {n_true}");
            assert!(se.is_some_and(|s| s > 0.0 && s < 0.05 * n));
        }
        assert_eq!(snap.samples, 60_000);
        assert!(snap.lines()[1].starts_with("x: N 0."));
    }
}
