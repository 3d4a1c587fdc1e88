//! Errors that point at the model file: `models/unicycle.toml:12:9: unknown symbol 'q'`.

use std::fmt;
use std::path::{Path, PathBuf};

/// Everything that can go wrong while loading or deriving a model.
#[derive(Debug)]
pub enum Error {
    /// A problem in a model file, at a 1-based line and column.
    Model {
        file: PathBuf,
        line: usize,
        column: usize,
        message: String,
    },
    /// Reading or writing a file failed.
    Io { path: PathBuf, message: String },
    /// The derivation itself failed (a coefficient overflowed, a CAS worker died, ...).
    Derivation(String),
    /// A consistency check failed (declared vs derived quantities, or two methods).
    Mismatch(String),
}

impl Error {
    /// An error at byte `offset` of `text`, the contents of `file`.
    pub fn at(file: &Path, text: &str, offset: usize, message: impl Into<String>) -> Error {
        let (line, column) = line_col(text, offset);
        Error::Model {
            file: file.to_path_buf(),
            line,
            column,
            message: message.into(),
        }
    }

    pub fn io(path: &Path, err: impl fmt::Display) -> Error {
        Error::Io {
            path: path.to_path_buf(),
            message: err.to_string(),
        }
    }
}

/// 1-based line and column (in characters) of a byte offset.
pub fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let mut offset = offset.min(text.len());
    while !text.is_char_boundary(offset) {
        offset -= 1;
    }
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let start = before.rfind('\n').map_or(0, |i| i + 1);
    (line, before[start..].chars().count() + 1)
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::Model {
                file,
                line,
                column,
                message,
            } => write!(f, "{}:{line}:{column}: {message}", file.display()),
            Error::Io { path, message } => write!(f, "{}: {message}", path.display()),
            Error::Derivation(m) => write!(f, "derivation failed: {m}"),
            Error::Mismatch(m) => write!(f, "check failed: {m}"),
        }
    }
}

impl std::error::Error for Error {}

#[cfg(test)]
mod tests {
    #[test]
    fn line_and_column() {
        assert_eq!(super::line_col("ab\ncd", 4), (2, 2));
        assert_eq!(super::line_col("ab", 0), (1, 1));
        assert_eq!(super::line_col("é\nx", 99), (2, 2));
    }
}
