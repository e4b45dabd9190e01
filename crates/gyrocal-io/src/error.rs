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

/// An input error: what went wrong and where (file, line, column).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct InputError {
    /// The file at fault.
    pub path: PathBuf,
    /// Line and column, where one line is at fault.
    pub at: Location,
    /// What is wrong, in words a lab engineer can act on.
    pub message: String,
}

impl InputError {
    pub(crate) fn file(path: &Path, message: impl Into<String>) -> Self {
        InputError {
            path: path.to_path_buf(),
            at: Location::default(),
            message: message.into(),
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
        }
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
