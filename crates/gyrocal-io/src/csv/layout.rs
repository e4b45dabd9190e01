//! The header: which column is time, which are the rates and the temperature, their units and
//! the delimiter.

use super::*;

/// What a data line is read for: the header's names and the fields kept.
#[derive(Clone)]
pub(super) struct Layout {
    pub(super) names: Vec<String>,
    pub(super) header_line: usize,
    pub(super) delim: Delimiter,
    pub(super) decimal_comma: bool,
    pub(super) time: Option<usize>,
    pub(super) time_name: String,
    pub(super) time_scale: f64,
    /// The rate columns asked for: their names and field indices.
    pub(super) wanted: Vec<String>,
    pub(super) values: Vec<usize>,
    pub(super) temp: Option<usize>,
    pub(super) temp_name: String,
    pub(super) rate_unit: Option<RateUnit>,
    pub(super) allow_nan: bool,
}

impl Layout {
    /// The layout from the header line `line` (trimmed, line `line_no`), its delimiter
    /// given or detected from it.
    pub(super) fn from_header_line(
        path: &Path,
        opts: &ReadOptions,
        line: &str,
        line_no: usize,
    ) -> Result<Layout, InputError> {
        let delim = opts.delimiter.unwrap_or_else(|| Delimiter::detect(line));
        let fields: Vec<&str> = line.split(delim.char()).collect();
        Layout::from_header(path, opts, &fields, line_no, delim)
    }

    /// The layout from the header row `fields` (line `line_no`), or the error that the
    /// header lacks a column asked for.
    pub(super) fn from_header(
        path: &Path,
        opts: &ReadOptions,
        fields: &[&str],
        line_no: usize,
        delim: Delimiter,
    ) -> Result<Layout, InputError> {
        let names: Vec<String> = fields
            .iter()
            .map(|f| f.trim().trim_matches('"').to_string())
            .collect();
        let index = |name: &str| names.iter().position(|n| n == name);
        let mut wanted: Vec<String> = if opts.columns.is_empty() {
            DEFAULT_RATE_COLUMNS.iter().map(|s| s.to_string()).collect()
        } else {
            opts.columns.clone()
        };
        // rates in other units by their suffix: gx_rad_s, gx_mrad_s
        if opts.columns.is_empty() && index(&wanted[0]).is_none() {
            for suffix in ["_rad_s", "_mrad_s", "_deg_s"] {
                let alt: Vec<String> = ["gx", "gy", "gz"]
                    .iter()
                    .map(|a| format!("{a}{suffix}"))
                    .collect();
                if alt.iter().all(|c| index(c).is_some()) {
                    wanted = alt;
                    break;
                }
            }
        }
        let rate_unit = opts.rate_unit.or_else(|| RateUnit::from_suffix(&wanted[0]));
        // a time column in other units by its suffix: time_ms, time_us, time_ns
        let mut time_name: String = opts.time_column.clone().unwrap_or("time_s".into());
        if opts.time_column.is_none() && index(&time_name).is_none() {
            if let Some(t) = ["time_ms", "time_us", "time_ns"]
                .iter()
                .find(|t| index(t).is_some())
            {
                time_name = t.to_string();
            }
        }
        let time_unit = opts
            .time_unit
            .unwrap_or_else(|| TimeUnit::from_suffix(&time_name).unwrap_or(TimeUnit::S));
        let time = index(&time_name);
        let mut missing: Vec<String> = Vec::new();
        if time.is_none() && opts.rate_hz.is_none() {
            missing.push(time_name.clone());
        }
        let mut values = Vec::new();
        for w in &wanted {
            match index(w) {
                Some(k) => values.push(k),
                None => missing.push(w.clone()),
            }
        }
        if !missing.is_empty() {
            let (hint, remedy) = if names.len() == 1 {
                (
                    format!(
                        " (the header is one field when split at '{}': name the delimiter)",
                        delim.char().escape_default()
                    ),
                    Remedy::Delimiter,
                )
            } else if time.is_none() {
                (" (a file without timestamps is read as equally spaced samples when the sample rate is given; or name the rate and time columns)".to_string(), Remedy::ColumnNames)
            } else {
                (
                    " (name the rate and time columns)".to_string(),
                    Remedy::ColumnNames,
                )
            };
            return Err(InputError::line(
                path,
                line_no,
                format!(
                    "header lacks column(s) {}; it has: {}{hint}",
                    missing.join(", "),
                    names.join(", ")
                ),
            )
            .remedy(remedy));
        }
        let temp_name = opts.temp_column.clone().unwrap_or("temp_c".into());
        if opts.temp_column.is_some() && index(&temp_name).is_none() {
            return Err(InputError::line(
                path,
                line_no,
                format!(
                    "header lacks the temperature column {temp_name}; it has: {}",
                    names.join(", ")
                ),
            ));
        }
        let temp = index(&temp_name);
        Ok(Layout {
            header_line: line_no,
            delim,
            decimal_comma: opts.decimal_comma.unwrap_or(false),
            time,
            time_name,
            time_scale: time_unit.seconds(),
            wanted,
            values,
            temp,
            temp_name,
            rate_unit,
            allow_nan: opts.allow_gaps,
            names,
        })
    }

    /// The error for a data row of `n` fields where the header has another number.
    pub(super) fn field_count_error(&self, path: &Path, line_no: usize, n: usize) -> InputError {
        InputError::line(
            path,
            line_no,
            format!(
                "has {n} fields but the header (line {}) has {}",
                self.header_line,
                self.names.len()
            ),
        )
    }

    /// Field `k` of a row as numbers read it: with a decimal comma made a point when the
    /// file has them.
    pub(super) fn number_text<'f>(
        &self,
        fields: &[&'f str],
        k: usize,
    ) -> std::borrow::Cow<'f, str> {
        if self.decimal_comma {
            std::borrow::Cow::Owned(fields[k].replace(',', "."))
        } else {
            std::borrow::Cow::Borrowed(fields[k])
        }
    }

    /// Whether the first data row's `fields` show a decimal comma: in a file not split at
    /// commas, a time or rate field like `0,25`.
    pub(super) fn shows_decimal_comma(&self, fields: &[&str]) -> bool {
        self.delim != Delimiter::Comma
            && self.values.iter().chain(self.time.iter()).any(|&k| {
                fields.get(k).is_some_and(|f| {
                    let f = f.trim();
                    f.contains(',')
                        && !f.contains('.')
                        && f.replace(',', ".").parse::<f64>().is_ok()
                })
            })
    }
}
