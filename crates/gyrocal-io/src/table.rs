//! Session CSV as text, for tools that rewrite some columns and keep the rest (`gyrocal
//! apply`): comments, header and every other column pass through unchanged.

use crate::{read_text_file, Delimiter, InputError};
use std::path::Path;

/// One line of a session CSV.
#[derive(Clone, Debug, PartialEq)]
pub enum RawLine {
    /// A comment or blank line, verbatim.
    Other(String),
    /// The header row, split into names.
    Header(Vec<String>),
    /// A data row, split into fields.
    Data(Vec<String>),
}

/// A session CSV's lines.
#[derive(Clone, Debug, PartialEq)]
pub struct RawTable {
    /// Lines in order (CR of CRLF removed).
    pub lines: Vec<RawLine>,
    /// Column names of the header.
    pub columns: Vec<String>,
    /// The field separator (detected from the header).
    pub delimiter: Delimiter,
}

impl RawTable {
    /// Index of column `name`.
    pub fn column(&self, name: &str) -> Option<usize> {
        self.columns.iter().position(|c| c == name)
    }

    /// Data rows.
    pub fn data_rows(&self) -> usize {
        self.lines
            .iter()
            .filter(|l| matches!(l, RawLine::Data(_)))
            .count()
    }

    /// Drops the last data row (a partial line the reader skipped).
    pub fn drop_last_data_row(&mut self) {
        if let Some(i) = self
            .lines
            .iter()
            .rposition(|l| matches!(l, RawLine::Data(_)))
        {
            self.lines.remove(i);
        }
    }
}

/// Splits a session CSV into lines; validation of values is [`crate::read`]'s job.
pub fn read_raw(path: &Path) -> Result<RawTable, InputError> {
    let text = read_text_file(path)?;
    let mut lines = Vec::new();
    let mut columns: Option<Vec<String>> = None;
    let mut delimiter = Delimiter::Comma;
    for raw in text.lines() {
        let l = raw.strip_suffix('\r').unwrap_or(raw);
        let t = l.trim();
        if t.is_empty() || t.starts_with('#') {
            lines.push(RawLine::Other(l.to_string()));
        } else if columns.is_none() {
            delimiter = Delimiter::detect(t);
            let names: Vec<String> = t
                .split(delimiter.char())
                .map(|f| f.trim().trim_matches('"').to_string())
                .collect();
            columns = Some(names.clone());
            lines.push(RawLine::Header(names));
        } else {
            lines.push(RawLine::Data(
                t.split(delimiter.char())
                    .map(|f| f.trim().to_string())
                    .collect(),
            ));
        }
    }
    let Some(columns) = columns else {
        return Err(InputError::file(path, "has no header row"));
    };
    Ok(RawTable {
        lines,
        columns,
        delimiter,
    })
}
