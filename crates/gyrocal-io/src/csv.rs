//! Session CSV: `time_s`, rate columns in deg/s, `temp_c` in °C, any order, extra columns
//! ignored.

use crate::{
    check_rate, read_text_file, Dataset, Delimiter, InputError, RateUnit, ReadOptions, Series,
    TimeUnit, DEFAULT_RATE_COLUMNS, GAP_FACTOR,
};
use std::path::Path;

struct Header {
    names: Vec<String>,
    line_no: usize,
}

impl Header {
    fn index(&self, name: &str) -> Option<usize> {
        self.names.iter().position(|n| n == name)
    }
}

/// A parsed data row: line number and the requested fields.
struct Row {
    line_no: usize,
    /// NaN when the file has no time column.
    time_s: f64,
    values: Vec<f64>,
    temp_c: Option<f64>,
}

fn parse_field(
    path: &Path,
    line_no: usize,
    col: usize,
    name: &str,
    s: &str,
    allow_nan: bool,
) -> Result<f64, InputError> {
    let t = s.trim();
    if t.is_empty() {
        return Err(InputError::cell(
            path,
            line_no,
            col + 1,
            Some(name),
            "empty value",
        ));
    }
    match t.parse::<f64>() {
        Ok(v) if v.is_nan() => {
            if allow_nan {
                Ok(v)
            } else {
                Err(InputError::cell(
                    path,
                    line_no,
                    col + 1,
                    Some(name),
                    "NaN value (a missing sample: `gyrocal allan` and `gyrocal noise` take it as one with --allow-gaps)",
                ))
            }
        }
        Ok(v) if v.is_infinite() => Err(InputError::cell(
            path,
            line_no,
            col + 1,
            Some(name),
            format!("infinite value '{t}'"),
        )),
        Ok(v) => Ok(v),
        Err(_) => Err(InputError::cell(
            path,
            line_no,
            col + 1,
            Some(name),
            format!("'{t}' is not a number"),
        )),
    }
}

pub(crate) fn read_session(path: &Path, opts: &ReadOptions) -> Result<Dataset, InputError> {
    let text = read_text_file(path)?;
    if text.trim().is_empty() {
        return Err(InputError::file(
            path,
            "is empty: expected a header row (time_s,gx_dps,gy_dps,gz_dps,temp_c) and data rows",
        ));
    }
    let ends_with_newline = text.ends_with('\n');
    let lines: Vec<&str> = text
        .split('\n')
        .map(|l| l.strip_suffix('\r').unwrap_or(l))
        .collect();
    // the element after a final '\n' is an empty string, not a line
    let n_lines = if ends_with_newline {
        lines.len() - 1
    } else {
        lines.len()
    };

    let mut header: Option<Header> = None;
    let mut wanted: Vec<String> = if opts.columns.is_empty() {
        DEFAULT_RATE_COLUMNS.iter().map(|s| s.to_string()).collect()
    } else {
        opts.columns.clone()
    };
    let mut time_name: String = opts.time_column.clone().unwrap_or("time_s".into());
    let temp_name = opts.temp_column.as_deref().unwrap_or("temp_c");
    let mut delim = opts.delimiter.unwrap_or(Delimiter::Comma);
    let mut decimal_comma = opts.decimal_comma.unwrap_or(false);
    let mut decimal_checked = opts.decimal_comma.is_some();
    let mut rate_unit = opts.rate_unit;
    let mut time_unit = opts.time_unit.unwrap_or(TimeUnit::S);
    let mut idx_time: Option<usize> = None;
    let mut idx_vals: Vec<usize> = Vec::new();
    let mut idx_temp: Option<usize> = None;
    let mut rows: Vec<Row> = Vec::new();
    let mut warnings = Vec::new();

    for (i, raw) in lines.iter().take(n_lines).enumerate() {
        let line_no = i + 1;
        let line = raw.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        if header.is_none() && opts.delimiter.is_none() {
            delim = Delimiter::detect(line);
        }
        let fields: Vec<&str> = line.split(delim.char()).collect();
        let Some(h) = &header else {
            let names: Vec<String> = fields
                .iter()
                .map(|f| f.trim().trim_matches('"').to_string())
                .collect();
            let h = Header { names, line_no };
            let mut missing: Vec<String> = Vec::new();
            // rates in other units by their suffix: gx_rad_s, gx_mrad_s
            if opts.columns.is_empty() && h.index(&wanted[0]).is_none() {
                for suffix in ["_rad_s", "_mrad_s", "_deg_s"] {
                    let alt: Vec<String> = ["gx", "gy", "gz"]
                        .iter()
                        .map(|a| format!("{a}{suffix}"))
                        .collect();
                    if alt.iter().all(|c| h.index(c).is_some()) {
                        wanted = alt;
                        break;
                    }
                }
            }
            if rate_unit.is_none() {
                rate_unit = RateUnit::from_suffix(&wanted[0]);
            }
            // a time column in other units by its suffix: time_ms, time_us, time_ns
            if opts.time_column.is_none() && h.index(&time_name).is_none() {
                if let Some(t) = ["time_ms", "time_us", "time_ns"]
                    .iter()
                    .find(|t| h.index(t).is_some())
                {
                    time_name = t.to_string();
                }
            }
            if opts.time_unit.is_none() {
                time_unit = TimeUnit::from_suffix(&time_name).unwrap_or(TimeUnit::S);
            }
            idx_time = h.index(&time_name);
            if idx_time.is_none() && opts.rate_hz.is_none() {
                missing.push(time_name.clone());
            }
            for w in &wanted {
                match h.index(w) {
                    Some(k) => idx_vals.push(k),
                    None => missing.push(w.clone()),
                }
            }
            if !missing.is_empty() {
                let hint = if h.names.len() == 1 {
                    format!(
                        " (the header is one field when split at '{}': give --delimiter)",
                        delim.char().escape_default()
                    )
                } else if idx_time.is_none() {
                    " (a file without timestamps is read as equally spaced samples when the sample rate is given; other names: --time-column and --gyro-columns, or time_column and columns in a campaign manifest)".to_string()
                } else {
                    " (other names: --gyro-columns and --time-column, or columns and time_column in a campaign manifest)".to_string()
                };
                return Err(InputError::line(
                    path,
                    line_no,
                    format!(
                        "header lacks column(s) {}; it has: {}{hint}",
                        missing.join(", "),
                        h.names.join(", ")
                    ),
                ));
            }
            if opts.temp_column.is_some() && h.index(temp_name).is_none() {
                return Err(InputError::line(
                    path,
                    line_no,
                    format!(
                        "header lacks the temperature column {temp_name}; it has: {}",
                        h.names.join(", ")
                    ),
                ));
            }
            idx_temp = h.index(temp_name);
            header = Some(h);
            continue;
        };
        if !decimal_checked {
            // a decimal comma shows in the first data row of a file not split at commas
            decimal_comma = delim != Delimiter::Comma
                && idx_vals.iter().chain(idx_time.iter()).any(|&k| {
                    fields.get(k).is_some_and(|f| {
                        let f = f.trim();
                        f.contains(',')
                            && !f.contains('.')
                            && f.replace(',', ".").parse::<f64>().is_ok()
                    })
                });
            decimal_checked = true;
        }
        let owned: Vec<String>;
        let fields: Vec<&str> = if decimal_comma {
            owned = fields.iter().map(|f| f.replace(',', ".")).collect();
            owned.iter().map(String::as_str).collect()
        } else {
            fields
        };
        let is_last = line_no == n_lines;
        let partial_ok = is_last && !ends_with_newline;
        if fields.len() != h.names.len() {
            if partial_ok {
                warnings.push(format!(
                    "{}:{line_no}: skipped a partial last line (file cut short?)",
                    path.display()
                ));
                continue;
            }
            return Err(InputError::line(
                path,
                line_no,
                format!(
                    "has {} fields but the header (line {}) has {}",
                    fields.len(),
                    h.line_no,
                    h.names.len()
                ),
            ));
        }
        let parsed = (|| -> Result<Row, InputError> {
            let time_s = match idx_time {
                Some(k) => {
                    parse_field(path, line_no, k, &time_name, fields[k], false)?
                        * time_unit.seconds()
                }
                None => f64::NAN,
            };
            let mut values = Vec::with_capacity(idx_vals.len());
            for &k in &idx_vals {
                values.push(parse_field(
                    path,
                    line_no,
                    k,
                    &h.names[k],
                    fields[k],
                    opts.allow_gaps,
                )?);
            }
            let temp_c = match idx_temp {
                Some(k) => Some(parse_field(path, line_no, k, temp_name, fields[k], true)?),
                None => None,
            };
            Ok(Row {
                line_no,
                time_s,
                values,
                temp_c,
            })
        })();
        match parsed {
            Ok(r) => rows.push(r),
            Err(_) if partial_ok => {
                warnings.push(format!(
                    "{}:{line_no}: skipped a partial last line (file cut short?)",
                    path.display()
                ));
            }
            Err(e) => return Err(e),
        }
    }
    let Some(h) = header else {
        return Err(InputError::file(
            path,
            "contains only comments: expected a header row and data rows",
        ));
    };
    if rows.is_empty() {
        return Err(InputError::line(
            path,
            h.line_no,
            "has a header but no data rows",
        ));
    }
    // time must increase strictly
    for w in rows.windows(2).filter(|_| idx_time.is_some()) {
        let dt = w[1].time_s - w[0].time_s;
        if dt <= 0.0 {
            let what = if dt == 0.0 {
                format!(
                    "{time_name} {} repeats the previous row (line {})",
                    w[1].time_s, w[0].line_no
                )
            } else {
                format!(
                    "{time_name} goes backwards: {} after {} (line {})",
                    w[1].time_s, w[0].time_s, w[0].line_no
                )
            };
            return Err(InputError::cell(
                path,
                w[1].line_no,
                idx_time.unwrap_or(0) + 1,
                Some(&time_name),
                what,
            ));
        }
    }
    let (rate_hz, rate_source) = match opts.rate_hz {
        Some(r) => (check_rate(path, r)?, "--rate"),
        None => {
            if rows.len() < 2 {
                return Err(InputError::file(
                    path,
                    "has a single data row: cannot infer the sample rate (give --rate)",
                ));
            }
            let mut dts: Vec<f64> = rows.windows(2).map(|w| w[1].time_s - w[0].time_s).collect();
            dts.sort_by(f64::total_cmp);
            let median = dts[dts.len() / 2];
            (
                check_rate(path, snap_rate(1.0 / median))?,
                "median time_s spacing",
            )
        }
    };
    let tau0 = 1.0 / rate_hz;
    // gaps: fill with NaN when allowed
    let n_series = wanted.len();
    let mut series: Vec<Vec<f64>> = vec![Vec::with_capacity(rows.len()); n_series];
    let mut temps: Vec<f64> = Vec::with_capacity(rows.len());
    let mut gap_samples = 0usize;
    for (k, r) in rows.iter().enumerate() {
        if k > 0 && idx_time.is_some() {
            let dt = r.time_s - rows[k - 1].time_s;
            if dt > GAP_FACTOR * tau0 {
                let lost = ((dt / tau0).round() as usize).saturating_sub(1);
                if !(opts.allow_gaps || opts.allow_time_gaps) {
                    return Err(InputError::cell(
                        path,
                        r.line_no,
                        idx_time.unwrap_or(0) + 1,
                        Some(&time_name),
                        format!(
                            "gap of {dt} s after time_s {} (line {}): about {lost} samples missing at {rate_hz} Hz (use --allow-gaps for a gap-tolerant estimate)",
                            rows[k - 1].time_s,
                            rows[k - 1].line_no
                        ),
                    ));
                }
                gap_samples += lost;
                for s in series.iter_mut() {
                    s.extend(std::iter::repeat_n(f64::NAN, lost));
                }
                temps.extend(std::iter::repeat_n(f64::NAN, lost));
            }
        }
        for (s, v) in series.iter_mut().zip(&r.values) {
            s.push(*v);
        }
        temps.push(r.temp_c.unwrap_or(f64::NAN));
    }
    let missing = series.first().map_or(0, |s| crate::count_missing(s));
    if gap_samples > 0 {
        warnings.push(format!(
            "{}: {gap_samples} samples missing in time gaps, filled as missing",
            path.display()
        ));
    }
    if opts.rate_hz.is_none() && !(1.0..=100_000.0).contains(&rate_hz) {
        warnings.push(format!(
            "{}: {time_name} spacing gives {rate_hz} Hz, outside 1 Hz .. 100 kHz: if {time_name} is not in seconds, give --time-unit ms, us or ns (or --rate)",
            path.display()
        ));
    }
    if decimal_comma && opts.decimal_comma.is_none() {
        warnings.push(format!(
            "{}: read with '{}' between fields and a decimal comma (detected; --delimiter and --decimal-comma set them)",
            path.display(),
            delim.char().escape_default()
        ));
    }
    Ok(Dataset {
        rate_hz,
        rate_source,
        series: wanted
            .into_iter()
            .zip(series)
            .map(|(column, values)| Series {
                column,
                values: crate::to_dps(values, rate_unit),
            })
            .collect(),
        temp_c: idx_temp.map(|_| temps),
        missing,
        rate_unit,
        warnings,
    })
}

/// The inverse of a spacing read from decimal text carries float noise (10 Hz comes out as
/// 10.000000000000568); keep 9 significant digits, far beyond any lab clock's accuracy.
fn snap_rate(rate_hz: f64) -> f64 {
    if !(rate_hz.is_finite() && rate_hz > 0.0) {
        return rate_hz;
    }
    let e = rate_hz.log10().floor() as i32;
    let scale = 10f64.powi(8 - e);
    (rate_hz * scale).round() / scale
}
