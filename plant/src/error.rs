//! Errors of the plant crate. Every error about a file names the file and, where there is one,
//! the 1-based line.

use std::fmt;
use std::path::{Path, PathBuf};

/// Where in which file something went wrong.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FileLocation {
    /// The file.
    pub path: PathBuf,
    /// 1-based line number, `None` when the problem is about the file as a whole.
    pub line: Option<usize>,
}

impl fmt::Display for FileLocation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.line {
            Some(l) => write!(f, "{}:{}", self.path.display(), l),
            None => write!(f, "{}", self.path.display()),
        }
    }
}

/// Any error the plant crate reports.
#[derive(Debug, Clone, PartialEq)]
pub enum PlantError {
    /// A file could not be read or written.
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's message.
        message: String,
    },
    /// A file's content is malformed, truncated or non-finite.
    Parse {
        /// File and line.
        at: FileLocation,
        /// What is wrong.
        message: String,
    },
    /// A value (in memory, not from a file) is out of range or inconsistent.
    Invalid(String),
}

impl PlantError {
    /// A parse error at `path`, line `line` (1-based).
    pub fn parse(path: &Path, line: Option<usize>, message: impl Into<String>) -> Self {
        PlantError::Parse {
            at: FileLocation { path: path.to_path_buf(), line },
            message: message.into(),
        }
    }

    /// An I/O error on `path`.
    pub fn io(path: &Path, e: &std::io::Error) -> Self {
        PlantError::Io { path: path.to_path_buf(), message: e.to_string() }
    }

    /// An invalid-value error.
    pub fn invalid(message: impl Into<String>) -> Self {
        PlantError::Invalid(message.into())
    }
}

impl fmt::Display for PlantError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PlantError::Io { path, message } => write!(f, "{}: {}", path.display(), message),
            PlantError::Parse { at, message } => write!(f, "{at}: {message}"),
            PlantError::Invalid(m) => write!(f, "invalid input: {m}"),
        }
    }
}

impl std::error::Error for PlantError {}

/// Result alias of the plant crate.
pub type Result<T> = std::result::Result<T, PlantError>;
