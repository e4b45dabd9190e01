//! A measured Allan deviation curve as other tools write it: a table of τ and deviation,
//! optionally with interval bounds or EDF (Stable32, allantools, MATLAB `allanvar`,
//! imu_utils, allan_variance_ros exports).

use crate::{InputError, Remedy};
use std::path::Path;

/// One point of a curve, deviation in the file's unit.
#[derive(Clone, Debug, PartialEq)]
pub struct CurvePoint {
    /// Averaging time, s.
    pub tau_s: f64,
    /// Allan deviation.
    pub dev: f64,
    /// Lower interval bound, same unit.
    pub ci_low: Option<f64>,
    /// Upper interval bound, same unit.
    pub ci_high: Option<f64>,
    /// Equivalent degrees of freedom.
    pub edf: Option<f64>,
}

/// Column names recognised in a header (case-insensitive, units after `_` or in brackets
/// ignored): τ, deviation, interval bounds, EDF.
const TAU: [&str; 4] = ["tau", "tau_s", "t", "taus"];
const DEV: [&str; 8] = [
    "adev",
    "oadev",
    "dev",
    "sigma",
    "allan_deviation",
    "deviation",
    "ad",
    "avar_sqrt",
];
const LOW: [&str; 5] = ["ci_low", "lo", "low", "min_sigma", "minsigma"];
const HIGH: [&str; 5] = ["ci_high", "hi", "high", "max_sigma", "maxsigma"];
const EDF: [&str; 2] = ["edf", "dof"];

fn key(name: &str) -> String {
    let n = name.trim().trim_matches('"').to_ascii_lowercase();
    let n = n.split(['(', '[']).next().unwrap_or("").trim().to_string();
    for unit in ["_dps", "_deg_h", "_deg_per_h", "_rad_s", "_s"] {
        if let Some(stem) = n.strip_suffix(unit) {
            if !stem.is_empty() && stem != "tau" {
                return stem.to_string();
            }
        }
    }
    n
}

/// Reads a curve. Fields are separated by commas, semicolons, tabs or spaces; `#` and `%`
/// start comments. A first line that is not numeric is a header naming the columns
/// (tau/tau_s, adev/oadev/dev/sigma, ci_low/ci_high or min_sigma/max_sigma, edf); without
/// one, the columns are `tau, dev`, `tau, dev, edf` or `tau, dev, ci_low, ci_high`.
/// `column` picks the deviation column of a multi-axis table instead (a header name, or a
/// 1-based field number): its values only, without intervals.
pub fn read_curve(path: &Path, column: Option<&str>) -> Result<Vec<CurvePoint>, InputError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| InputError::file(path, format!("cannot read: {e}")))?;
    let mut cols: Option<[Option<usize>; 5]> = None;
    let mut out: Vec<CurvePoint> = Vec::new();
    for (i, raw) in text.lines().enumerate() {
        let line_no = i + 1;
        let line = raw
            .split(['#', '%'])
            .next()
            .unwrap_or("")
            .trim()
            .trim_start_matches('\u{feff}');
        if line.is_empty() {
            continue;
        }
        let fields: Vec<&str> = line
            .split([',', ';', '\t', ' '])
            .map(str::trim)
            .filter(|f| !f.is_empty())
            .collect();
        let numeric = fields.iter().all(|f| f.parse::<f64>().is_ok());
        if !numeric && cols.is_none() && out.is_empty() {
            let find =
                |names: &[&str]| fields.iter().position(|f| names.contains(&key(f).as_str()));
            if let Some(c) = column {
                let tau = find(&TAU).ok_or_else(|| {
                    InputError::line(
                        path,
                        line_no,
                        format!(
                            "header names no tau column ({}); it has: {}",
                            TAU.join("/"),
                            fields.join(", ")
                        ),
                    )
                })?;
                let dev = fields
                    .iter()
                    .position(|f| f.trim_matches('"').eq_ignore_ascii_case(c) || key(f) == key(c))
                    .or_else(|| {
                        c.parse::<usize>()
                            .ok()
                            .filter(|&k| k >= 1 && k <= fields.len())
                            .map(|k| k - 1)
                    })
                    .ok_or_else(|| {
                        InputError::line(
                            path,
                            line_no,
                            format!(
                                "no column '{c}' in the header; it has: {}",
                                fields.join(", ")
                            ),
                        )
                    })?;
                cols = Some([Some(tau), Some(dev), None, None, None]);
                continue;
            }
            let (tau, dev) = (find(&TAU), find(&DEV));
            let (Some(tau), Some(dev)) = (tau, dev) else {
                return Err(InputError::line(
                    path,
                    line_no,
                    format!(
                        "header names no tau column ({}) and deviation column ({}); it has: {}",
                        TAU.join("/"),
                        DEV[..4].join("/"),
                        fields.join(", ")
                    ),
                ));
            };
            cols = Some([Some(tau), Some(dev), find(&LOW), find(&HIGH), find(&EDF)]);
            continue;
        }
        if cols.is_none() {
            if let Some(c) = column {
                let k = c
                    .parse::<usize>()
                    .ok()
                    .filter(|&k| k >= 2)
                    .ok_or_else(|| {
                        InputError::line(path, line_no, format!("column '{c}': a table without a header takes a field number from 2 (field 1 is tau)")).remedy(Remedy::Column)
                    })?;
                cols = Some([Some(0), Some(k - 1), None, None, None]);
            }
        }
        let c = *cols.get_or_insert(match fields.len() {
            2 => [Some(0), Some(1), None, None, None],
            3 => [Some(0), Some(1), None, None, Some(2)],
            _ => [Some(0), Some(1), Some(2), Some(3), None],
        });
        let get = |k: usize| -> Result<Option<f64>, InputError> {
            let Some(j) = c[k] else { return Ok(None) };
            let f = fields.get(j).ok_or_else(|| {
                InputError::line(
                    path,
                    line_no,
                    format!("expected at least {} fields, got {}", j + 1, fields.len()),
                )
            })?;
            let v: f64 = f.parse().map_err(|_| {
                InputError::cell(path, line_no, j + 1, None, format!("'{f}' is not a number"))
            })?;
            if !(v.is_finite() && v > 0.0) {
                return Err(InputError::cell(
                    path,
                    line_no,
                    j + 1,
                    None,
                    format!("{v} must be a positive finite number"),
                ));
            }
            Ok(Some(v))
        };
        let p = CurvePoint {
            tau_s: get(0)?.unwrap_or(f64::NAN),
            dev: get(1)?.unwrap_or(f64::NAN),
            ci_low: get(2)?,
            ci_high: get(3)?,
            edf: get(4)?,
        };
        if let Some(prev) = out.last() {
            if p.tau_s <= prev.tau_s {
                return Err(InputError::cell(
                    path,
                    line_no,
                    c[0].unwrap_or(0) + 1,
                    None,
                    format!(
                        "tau {} s does not increase (previous row {} s)",
                        p.tau_s, prev.tau_s
                    ),
                ));
            }
        }
        if let (Some(lo), Some(hi)) = (p.ci_low, p.ci_high) {
            if !(lo <= p.dev && p.dev <= hi) {
                return Err(InputError::line(
                    path,
                    line_no,
                    format!(
                        "the interval [{lo}, {hi}] does not contain the deviation {}",
                        p.dev
                    ),
                ));
            }
        }
        out.push(p);
    }
    if out.len() < 3 {
        return Err(InputError::file(
            path,
            format!(
                "a curve needs at least 3 points of tau and deviation, found {}",
                out.len()
            ),
        ));
    }
    Ok(out)
}
