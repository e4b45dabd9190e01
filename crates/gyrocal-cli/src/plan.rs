//! `gyrocal plan`: how long to record for a wanted precision of the noise terms.

use crate::write_text;
use anyhow::{bail, Context, Result};
use clap::Args;
use gyrocal_noise::plan::{at_duration, plan, Planned};
use gyrocal_noise::record::{parse_noise_file, FittedModel, GaussMarkovTerm, NoiseFileIn};
use gyrocal_noise::{Model, Term};
use serde::Serialize;
use std::fmt::Write as _;
use std::path::PathBuf;

const AFTER_HELP: &str = "\
Examples:
  # from a first short log's noise terms: how long for B within 20 % and K within 25 %
  gyrocal plan --noise noise.json --target B=20% --target K=25%
  # from the IIM-42652 datasheet (0.0038 deg/s/sqrt(Hz) = 0.228 deg/sqrt(h)) at 100 Hz
  gyrocal plan --arw 0.228 --bias-instability 5 --rrw 40 --rate-hz 100 --target B=20% --duration-s 14400

The answer is the shortest log whose fit (the one gyrocal noise runs: fit range, terms,
model selection) states the term within the target relative 1-sigma standard error: found
on the prior's expected Allan curve (Greenhall EDFs, the fit's sandwich covariance), then
checked on --replicates logs simulated from the prior and characterized as gyrocal noise
does, lengthened by half octaves until their spread is at or below the target and at
least half of them report the term (the share is printed: a term at the edge of what the
fit reports is missing from some logs). Units: --arw deg/sqrt(h),
--bias-instability deg/h, --rrw deg/h/sqrt(h), --gauss-markov sigma deg/s and tau s.";

/// The log length a target precision needs, from a noise file or datasheet values.
#[derive(Args, Debug)]
#[command(after_help = AFTER_HELP)]
pub struct PlanArgs {
    /// A `gyrocal noise --json` file: every series in it is a prior.
    #[arg(long, value_name = "noise.json", conflicts_with_all = ["quantization", "arw", "bias_instability", "rrw", "gauss_markov"])]
    pub noise: Option<PathBuf>,
    /// Angle quantization Q, deg (a datasheet's LSB/√12 in angle, or a measured Q).
    #[arg(long, value_name = "DEG", value_parser = crate::units::parse_non_negative)]
    pub quantization: Option<f64>,
    /// Datasheet angle random walk N, deg/√h.
    #[arg(long, value_name = "DEG_PER_SQRT_H", required_unless_present = "noise", value_parser = crate::units::parse_non_negative)]
    pub arw: Option<f64>,
    /// Datasheet bias instability B, deg/h.
    #[arg(long, value_name = "DEG_PER_H", value_parser = crate::units::parse_non_negative)]
    pub bias_instability: Option<f64>,
    /// Rate random walk K, deg/h/√h.
    #[arg(long, value_name = "DEG_PER_H_PER_SQRT_H", value_parser = crate::units::parse_non_negative)]
    pub rrw: Option<f64>,
    /// A Gauss–Markov term, σ in deg/s and correlation time in s (repeatable).
    #[arg(long, value_name = "SIGMA_DPS,TAU_S", value_parser = crate::units::parse_gauss_markov)]
    pub gauss_markov: Vec<(f64, f64)>,
    /// Sample rate of the planned log, Hz (default: the noise file's).
    #[arg(long, value_name = "F", allow_hyphen_values = true, value_parser = crate::units::parse_rate_hz)]
    pub rate_hz: Option<f64>,
    /// TERM=PCT: the relative 1σ standard error wanted for Q, N, B, K or R (repeatable).
    #[arg(long = "target", value_name = "TERM=PCT", value_parser = crate::units::parse_target)]
    pub targets: Vec<(Term, f64)>,
    /// Also give the expected relative standard error of every term for a log of D s.
    #[arg(long, value_name = "D", value_parser = crate::units::parse_positive_s)]
    pub duration_s: Option<f64>,
    /// Simulate N logs of each candidate length from the prior, characterize them as
    /// gyrocal noise does, and take the first length (half octaves from half the expected
    /// curve's) whose spread meets the target (minutes for logs of hours; 0: the expected
    /// curve's length alone, which can be short where fits often fail to report the term).
    #[arg(long, value_name = "N", default_value_t = 24)]
    pub replicates: usize,
    /// Write the plan as JSON ("-" for stdout).
    #[arg(long, value_name = "PATH")]
    pub json: Option<PathBuf>,
}

#[derive(Serialize, Debug)]
struct PlanOut {
    rate_hz: f64,
    method: &'static str,
    axes: Vec<AxisOut>,
}

#[derive(Serialize, Debug)]
struct AxisOut {
    column: Option<String>,
    targets: Vec<Planned>,
    duration_s: Option<f64>,
    at_duration: Option<AtDuration>,
}

#[derive(Serialize, Debug)]
struct AtDuration {
    duration_s: f64,
    relative_stderr: std::collections::BTreeMap<&'static str, Option<f64>>,
    /// The information bound per term (gyrocal_noise::bound): the smallest relative
    /// standard error any unbiased estimator could state from such a log.
    information_bound: std::collections::BTreeMap<&'static str, Option<f64>>,
}

const METHOD: &str = "the fit of gyrocal noise on the prior's expected octave Allan curve (Greenhall EDFs, sandwich covariance with correlated octaves); with replicates > 0, then the first of the lengths from half that length up in half octaves whose simulated logs, characterized as gyrocal noise does, spread the term (16-84 % half-range of the reported values over the true value) by at most the target with at least half of them reporting it";

/// A `gyrocal noise --json` file read and checked (format, version, keys); errors name it.
pub fn load_noise_file(path: &std::path::Path) -> Result<NoiseFileIn> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("{}: cannot read", path.display()))?;
    parse_noise_file(&text).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))
}

pub fn run(a: PlanArgs) -> Result<()> {
    if a.targets.is_empty() && a.duration_s.is_none() {
        bail!("nothing to plan: give --target TERM=PCT (e.g. --target B=20%) or --duration-s D");
    }
    let priors: Vec<(Option<String>, Model, f64)> = if let Some(p) = &a.noise {
        let file = load_noise_file(p)?;
        let rate = a.rate_hz.unwrap_or(file.rate_hz);
        file.series
            .into_iter()
            .map(|s| (Some(s.column), s.fitted_model.model(), rate))
            .collect()
    } else {
        let Some(rate) = a.rate_hz else {
            bail!("--rate-hz is needed with datasheet values (the noise file gives it otherwise)");
        };
        let fm = FittedModel {
            quantization_deg: a.quantization.unwrap_or(0.0),
            white_arw_deg_per_sqrt_h: a.arw.unwrap_or(0.0),
            flicker_bias_instability_deg_per_h: a.bias_instability.unwrap_or(0.0),
            rrw_deg_per_h_per_sqrt_h: a.rrw.unwrap_or(0.0),
            rate_ramp_deg_per_h2: 0.0,
            gauss_markov: a
                .gauss_markov
                .iter()
                .map(|&(sigma_dps, tau_c_s)| GaussMarkovTerm { sigma_dps, tau_c_s })
                .collect(),
        };
        vec![(None, fm.model(), rate)]
    };
    let mut axes = Vec::new();
    for (k, (column, model, rate)) in priors.iter().enumerate() {
        let name = column.as_deref().unwrap_or("datasheet prior");
        let mut targets = Vec::new();
        for &(term, target) in &a.targets {
            if a.replicates > 0 {
                eprintln!(
                    "gyrocal plan: {name}: {} within {} %: {} simulated logs per length tried",
                    term.name(),
                    target * 100.0,
                    a.replicates
                );
            }
            let p = plan(model, *rate, term, target, a.replicates, 0x91A4 + k as u64)
                .map_err(|e| anyhow::anyhow!("{name}: {e}"))?;
            targets.push(p);
        }
        let at = match a.duration_s {
            Some(d) => {
                let terms =
                    at_duration(model, *rate, d).map_err(|e| anyhow::anyhow!("{name}: {e}"))?;
                Some(AtDuration {
                    duration_s: d,
                    relative_stderr: terms
                        .iter()
                        .map(|a| (a.term.letter(), a.relative_stderr))
                        .collect(),
                    information_bound: terms
                        .iter()
                        .map(|a| (a.term.letter(), a.information_bound))
                        .collect(),
                })
            }
            None => None,
        };
        axes.push(AxisOut {
            column: column.clone(),
            duration_s: targets
                .iter()
                .map(|t| t.duration_s)
                .try_fold(None::<f64>, |m, d| {
                    d.map(|d| Some(m.map_or(d, |m| m.max(d))))
                })
                .flatten(),
            targets,
            at_duration: at,
        });
    }
    let out = PlanOut {
        rate_hz: priors.first().map_or(0.0, |p| p.2),
        method: METHOD,
        axes,
    };
    if let Some(p) = &a.json {
        write_text(p, &(serde_json::to_string_pretty(&out)? + "\n"))?;
    }
    if a.json.as_deref().is_none_or(|p| p.as_os_str() != "-") {
        print!("{}", table(&out));
    }
    Ok(())
}

/// A relative error as a percentage, with two significant digits below 1 %.
fn percent(v: f64) -> String {
    if v * 100.0 >= 1.0 {
        format!("{:.1} %", v * 100.0)
    } else {
        format!("{:.2e} %", v * 100.0)
    }
}

fn table(o: &PlanOut) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# log length for the targets at {} Hz", o.rate_hz);
    for a in &o.axes {
        let _ = writeln!(s, "## {}", a.column.as_deref().unwrap_or("datasheet prior"));
        if !a.targets.is_empty() {
            let _ = writeln!(
                s,
                "{:<24} {:>8} {:>16} {:>14} {:>20} {:>16}",
                "term", "target", "log length", "duration_s", "simulated spread", "bound's length"
            );
        }
        for t in &a.targets {
            let _ = writeln!(
                s,
                "{:<24} {:>7.1}% {:>16} {:>14} {:>20} {:>16}",
                t.term.name(),
                t.relative_stderr * 100.0,
                t.duration_s
                    .map_or("over a year".into(), gyrocal_noise::plan::human_duration),
                t.duration_s.map_or("-".into(), |d| format!("{d:.0}")),
                match (t.simulated_relative_stderr, t.simulated_reported_share) {
                    (Some(v), Some(sh)) => format!("{:.1}% ({:.0}% rep.)", v * 100.0, sh * 100.0),
                    _ => "-".into(),
                },
                t.information_bound_duration_s
                    .map_or("-".into(), gyrocal_noise::plan::human_duration),
            );
        }
        for t in &a.targets {
            if let Some(sh) = t.simulated_reported_share.filter(|&sh| sh < 0.8) {
                let _ = writeln!(
                    s,
                    "note: {:.0} % of the simulated logs of that length report {} (a term is reported when positive at two standard errors); a tighter target gives a log that reports it nearly always",
                    sh * 100.0,
                    t.term.name()
                );
            }
        }
        if let Some(d) = a.duration_s {
            let _ = writeln!(
                s,
                "record at least {} ({d:.0} s)",
                gyrocal_noise::plan::human_duration(d)
            );
        }
        if let Some(at) = &a.at_duration {
            let _ = writeln!(
                s,
                "expected relative standard errors for a log of {}:",
                gyrocal_noise::plan::human_duration(at.duration_s)
            );
            for (k, v) in &at.relative_stderr {
                let bound = at.information_bound.get(k).copied().flatten();
                let _ = writeln!(
                    s,
                    "  {k}: {}{}",
                    v.map_or("not identifiable".into(), percent),
                    bound.map_or(String::new(), |b| format!(
                        " (information bound {})",
                        percent(b)
                    ))
                );
            }
        }
    }
    s
}
