//! Errors and their exit codes (DESIGN.md: 2 bad input or usage, 3 internal).

use std::fmt;

/// A problem in a user's file: which file, where (when the TOML parser knows), which
/// field and what is wrong. Displayed on one line.
#[derive(Debug, Clone, PartialEq)]
pub struct InputError {
    pub file: String,
    pub location: Option<(usize, usize)>,
    pub path: String,
    pub message: String,
}

impl fmt::Display for InputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file)?;
        if let Some((line, col)) = self.location {
            write!(f, ":{line}:{col}")?;
        }
        if !self.path.is_empty() {
            write!(f, ": {}", self.path)?;
        }
        // Parser messages may span lines; the contract is one line per error.
        let msg = self
            .message
            .split_whitespace()
            .collect::<Vec<_>>()
            .join(" ");
        write!(f, ": {msg}")
    }
}

#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error("{0}")]
    Input(InputError),
    #[error("{0}")]
    Usage(String),
    #[error("internal error: {0}")]
    Internal(String),
}

impl Error {
    pub fn input(file: &str, path: impl Into<String>, message: impl Into<String>) -> Self {
        Error::Input(InputError {
            file: file.to_string(),
            location: None,
            path: path.into(),
            message: message.into(),
        })
    }
    pub fn exit_code(&self) -> i32 {
        match self {
            Error::Input(_) | Error::Usage(_) => 2,
            Error::Internal(_) => 3,
        }
    }
}

impl From<InputError> for Error {
    fn from(e: InputError) -> Self {
        Error::Input(e)
    }
}

pub type Result<T> = std::result::Result<T, Error>;

/// Checks that every number is finite, naming the field of the first one that is not.
pub fn finite(file: &str, path: &str, values: &[f64]) -> Result<()> {
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(i) if values.len() == 1 => Err(Error::input(
            file,
            path,
            format!("must be a finite number, got {}", values[i]),
        )),
        Some(i) => Err(Error::input(
            file,
            format!("{path}[{i}]"),
            format!("must be a finite number, got {}", values[i]),
        )),
    }
}

/// "a, b, c" for error messages that list the valid names.
pub fn names<'a>(it: impl IntoIterator<Item = &'a str>) -> String {
    it.into_iter().collect::<Vec<_>>().join(", ")
}
