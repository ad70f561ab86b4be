//! Errors of the library: each names the input, the field, what was wrong and what is allowed.

use std::path::PathBuf;

/// The library's error type. Bad input is always [`Error::Input`], which the CLI maps to exit
/// code 2; everything else is an internal or I/O failure (exit code 1).
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A value a user supplied is missing, malformed or out of its allowed range.
    #[error("{source_name}: {field}: {message}")]
    Input {
        /// Where the value came from: a file path, or e.g. "--stature" for a CLI flag.
        source_name: String,
        /// The field, column or line that is wrong (e.g. "subject.stature_m", "line 12, column q3").
        field: String,
        /// What is wrong and what would be right (e.g. "1.1 m is outside 1.2–2.3 m").
        message: String,
    },
    /// Reading or writing a file failed.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's error.
        #[source]
        source: std::io::Error,
    },
    /// A numerical procedure could not produce a result (not a bad input).
    #[error("{0}")]
    Numerical(String),
}

impl Error {
    /// A bad-input error naming its source, field and message.
    pub fn input(
        source_name: impl Into<String>,
        field: impl Into<String>,
        message: impl Into<String>,
    ) -> Self {
        Error::Input {
            source_name: source_name.into(),
            field: field.into(),
            message: message.into(),
        }
    }

    /// An I/O error on `path`.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io {
            path: path.into(),
            source,
        }
    }

    /// True for errors caused by what the user gave (CLI exit code 2).
    pub fn is_input(&self) -> bool {
        matches!(self, Error::Input { .. })
    }
}

/// Result with the library's [`Error`].
pub type Result<T> = std::result::Result<T, Error>;

/// Check that `value` is finite and within `[min, max]`; otherwise a bad-input error that states
/// the allowed range with `unit`.
pub fn check_range(
    source_name: &str,
    field: &str,
    value: f64,
    min: f64,
    max: f64,
    unit: &str,
) -> Result<f64> {
    if !value.is_finite() {
        return Err(Error::input(
            source_name,
            field,
            format!("{value} is not a finite number; allowed {min}–{max} {unit}"),
        ));
    }
    if value < min || value > max {
        return Err(Error::input(
            source_name,
            field,
            format!("{value} {unit} is outside the allowed range {min}–{max} {unit}"),
        ));
    }
    Ok(value)
}
