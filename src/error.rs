//! Errors. A user error (bad input, bad option) exits with code 1 and a one-line message that names
//! the file, the line/column where known, and what was expected. Anything else is a bug (exit code 2).

use std::path::{Path, PathBuf};

/// Where in a file a problem was found (1-based line and column; 0 = not applicable).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Location {
    pub file: PathBuf,
    pub line: usize,
    pub column: usize,
}

impl Location {
    /// A whole-file location.
    pub fn file(file: &Path) -> Self {
        Location {
            file: file.to_path_buf(),
            line: 0,
            column: 0,
        }
    }
    /// A line/column location (both 1-based).
    pub fn at(file: &Path, line: usize, column: usize) -> Self {
        Location {
            file: file.to_path_buf(),
            line,
            column,
        }
    }
}

impl std::fmt::Display for Location {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}", self.file.display())?;
        if self.line > 0 {
            write!(f, ":{}", self.line)?;
            if self.column > 0 {
                write!(f, ":{}", self.column)?;
            }
        }
        Ok(())
    }
}

#[derive(Debug, Clone, thiserror::Error)]
pub enum Error {
    /// Malformed or inconsistent input: the user can fix it.
    #[error("{location}: {message}")]
    Input { location: Location, message: String },
    /// A bad option or configuration value.
    #[error("{0}")]
    Usage(String),
    /// An I/O failure on a named file.
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        source: std::sync::Arc<std::io::Error>,
    },
    /// Well-formed input that a method cannot answer for, with the reason: an event not found or
    /// not discernible, a quality gate a trial fails, a case without a solution. The input is set
    /// aside with this reason; the others go on.
    #[error("{0}")]
    Rejected(String),
    /// An internal invariant failed: a bug in sts-lab.
    #[error("internal error: {0}")]
    Bug(String),
}

impl Error {
    /// A malformed-input error at a location.
    pub fn input(location: Location, message: impl Into<String>) -> Self {
        Error::Input {
            location,
            message: bounded(message.into()),
        }
    }
    /// A rejection with its reason.
    pub fn rejected(reason: impl Into<String>) -> Self {
        Error::Rejected(bounded(reason.into()))
    }
    /// An I/O error on a path.
    pub fn io(path: &Path, source: std::io::Error) -> Self {
        Error::Io {
            path: path.to_path_buf(),
            source: std::sync::Arc::new(source),
        }
    }
    /// Process exit code: 1 for user errors, 2 for bugs.
    pub fn exit_code(&self) -> i32 {
        match self {
            Error::Bug(_) => 2,
            _ => 1,
        }
    }
}

/// Two errors are equal when they are of the same kind and say the same.
impl PartialEq for Error {
    fn eq(&self, other: &Self) -> bool {
        std::mem::discriminant(self) == std::mem::discriminant(other) && self.to_string() == other.to_string()
    }
}

pub type Result<T> = std::result::Result<T, Error>;

/// The most characters of an input error's message or a rejection's reason: whatever a message
/// quotes from a file, it stays one readable line.
pub const MAX_MESSAGE_CHARS: usize = 600;

/// `message` cut to [`MAX_MESSAGE_CHARS`] characters, with how much was left out.
fn bounded(message: String) -> String {
    let n = message.chars().count();
    if n <= MAX_MESSAGE_CHARS {
        return message;
    }
    let head: String = message.chars().take(MAX_MESSAGE_CHARS).collect();
    format!("{head}… ({} more characters)", n - MAX_MESSAGE_CHARS)
}
