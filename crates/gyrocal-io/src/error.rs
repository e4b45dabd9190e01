use std::fmt;
use std::path::{Path, PathBuf};

/// Where in a file a problem is.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Location {
    /// 1-based line number.
    pub line: Option<usize>,
    /// 1-based column (field) number and, where known, its header name.
    pub column: Option<(usize, Option<String>)>,
}

/// The reader setting that resolves an input error. The message says what to do in the
/// reader's own words; each front end names the setting its way (the CLI by its flag, Python
/// by its keyword, the calibration by its manifest key).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum Remedy {
    /// Give the sample rate ([`crate::ReadOptions::rate_hz`]).
    SampleRate,
    /// Take NaN values and time gaps as missing samples ([`crate::ReadOptions::allow_gaps`]).
    AllowGaps,
    /// Choose (or do not choose) a column ([`crate::ReadOptions::columns`]).
    Column,
    /// Name the field delimiter ([`crate::ReadOptions::delimiter`]).
    Delimiter,
    /// Name the rate and time columns ([`crate::ReadOptions::columns`],
    /// [`crate::ReadOptions::time_column`]).
    ColumnNames,
}

/// An input error: what went wrong and where (file, line, column).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct InputError {
    /// The file at fault.
    pub path: PathBuf,
    /// Line and column, where one line is at fault.
    pub at: Location,
    /// What is wrong, in words a lab engineer can act on.
    pub message: String,
    /// The setting that resolves it, where one does.
    pub remedy: Option<Remedy>,
}

impl InputError {
    pub(crate) fn file(path: &Path, message: impl Into<String>) -> Self {
        InputError {
            path: path.to_path_buf(),
            at: Location::default(),
            message: message.into(),
            remedy: None,
        }
    }
    pub(crate) fn line(path: &Path, line: usize, message: impl Into<String>) -> Self {
        InputError {
            path: path.to_path_buf(),
            at: Location {
                line: Some(line),
                column: None,
            },
            message: message.into(),
            remedy: None,
        }
    }
    pub(crate) fn cell(
        path: &Path,
        line: usize,
        col: usize,
        name: Option<&str>,
        message: impl Into<String>,
    ) -> Self {
        InputError {
            path: path.to_path_buf(),
            at: Location {
                line: Some(line),
                column: Some((col, name.map(str::to_string))),
            },
            message: message.into(),
            remedy: None,
        }
    }
    /// The error, with the setting that resolves it.
    pub(crate) fn remedy(mut self, remedy: Remedy) -> Self {
        self.remedy = Some(remedy);
        self
    }
}

impl fmt::Display for InputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.path.display())?;
        if let Some(line) = self.at.line {
            write!(f, ":{line}")?;
            if let Some((col, _)) = &self.at.column {
                write!(f, ":{col}")?;
            }
        }
        write!(f, ": ")?;
        if let Some((_, Some(name))) = &self.at.column {
            write!(f, "column '{name}': ")?;
        }
        f.write_str(&self.message)
    }
}

impl std::error::Error for InputError {}
