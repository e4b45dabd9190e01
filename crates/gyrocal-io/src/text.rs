//! Plain text: one number per line (Stable32 / allantools data files).

use crate::{
    check_rate, count_missing, read_text_file, Dataset, InputError, ReadOptions, Remedy, Series,
};
use std::path::Path;

pub(crate) fn read_plain(path: &Path, opts: &ReadOptions) -> Result<Dataset, InputError> {
    if !opts.columns.is_empty() {
        return Err(InputError::file(
            path,
            "plain text has a single column of values; choosing a column applies to session CSV and .npy files",
        )
        .remedy(Remedy::Column));
    }
    let text = read_text_file(path)?;
    let ends_with_newline = text.ends_with('\n');
    let lines: Vec<&str> = text.lines().collect();
    let mut values = Vec::new();
    let mut warnings = Vec::new();
    for (i, raw) in lines.iter().enumerate() {
        let line = raw.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let field = line
            .split([' ', '\t', ','])
            .find(|s| !s.is_empty())
            .unwrap_or("");
        let is_last = i + 1 == lines.len();
        match field.parse::<f64>() {
            Ok(v) if v.is_nan() && !opts.allow_gaps => {
                return Err(InputError::cell(
                    path,
                    i + 1,
                    1,
                    None,
                    "NaN value (a missing sample: allowing gaps takes it as one)",
                )
                .remedy(Remedy::AllowGaps))
            }
            Ok(v) if v.is_infinite() => {
                return Err(InputError::cell(
                    path,
                    i + 1,
                    1,
                    None,
                    format!("infinite value '{field}'"),
                ))
            }
            Ok(v) => values.push(v),
            Err(_) if is_last && !ends_with_newline => {
                warnings.push(format!(
                    "{}:{}: skipped a partial last line '{}' (file cut short?)",
                    path.display(),
                    i + 1,
                    line
                ));
            }
            Err(_) => {
                return Err(InputError::cell(
                    path,
                    i + 1,
                    1,
                    None,
                    format!("'{field}' is not a number"),
                ))
            }
        }
    }
    if values.is_empty() {
        return Err(InputError::file(
            path,
            "contains no data (only comments or blank lines)",
        ));
    }
    let rate_hz = match opts.rate_hz {
        Some(r) => check_rate(path, r)?,
        None => {
            warnings.push(format!("{}: plain text has no time column and no sample rate was given; assuming 1 Hz (tau0 = 1 s)", path.display()));
            1.0
        }
    };
    let missing = count_missing(&values);
    Ok(Dataset {
        rate_hz,
        series: vec![Series {
            column: "value".to_string(),
            values: crate::to_dps(values, opts.rate_unit),
        }],
        temp_c: None,
        missing,
        rate_unit: opts.rate_unit,
        warnings,
    })
}
