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
    /// Reading an input file failed (missing, a directory, not UTF-8, unreadable): a bad
    /// input, exit code 2. The message is the operating system's, given once.
    #[error("{path}: {error}")]
    Read {
        /// The file.
        path: PathBuf,
        /// The operating system's error (not a `source`, so it is printed once).
        error: std::io::Error,
    },
    /// Writing an output file failed (a full disk, no permission): exit code 1.
    #[error("{path}: {error}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's error (not a `source`, so it is printed once).
        error: std::io::Error,
    },
    /// A numerical procedure could not produce a result (not a bad input).
    #[error("{0}")]
    Numerical(String),
    /// The computation was stopped through its cancellation handle
    /// ([`crate::percentile::Cancel`]) before it finished: no result, not a failure.
    #[error(
        "cancelled: the search was stopped through its cancellation handle before it finished"
    )]
    Cancelled,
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

    /// A failure writing `path`.
    pub fn io(path: impl Into<PathBuf>, error: std::io::Error) -> Self {
        Error::Io {
            path: path.into(),
            error,
        }
    }

    /// A failure reading the input file `path`; invalid UTF-8 is said in words.
    pub fn read(path: impl Into<PathBuf>, error: std::io::Error) -> Self {
        let error = if error.kind() == std::io::ErrorKind::InvalidData {
            std::io::Error::new(
                std::io::ErrorKind::InvalidData,
                "not a UTF-8 text file (is it the right file?)",
            )
        } else {
            error
        };
        Error::Read {
            path: path.into(),
            error,
        }
    }

    /// True for errors caused by what the user gave (CLI exit code 2).
    pub fn is_input(&self) -> bool {
        matches!(self, Error::Input { .. } | Error::Read { .. })
    }
}

/// Read an input text file; every failure is an [`Error::Read`] naming it.
pub fn read_text(path: &std::path::Path) -> Result<String> {
    std::fs::read_to_string(path).map_err(|e| Error::read(path, e))
}

/// Read an input text file of at most `max_bytes`; a larger one is refused (`what` says what
/// the file is, e.g. "motion CSV"). A regular file is measured before it is read; anything
/// else (a device such as /dev/zero, a pipe) is read only up to one byte past the limit, so
/// no input can make the reader take memory without end.
pub fn read_text_limited(path: &std::path::Path, max_bytes: u64, what: &str) -> Result<String> {
    use std::io::Read;
    let too_large = |size: String| {
        Error::input(
            path.display().to_string(),
            "size",
            format!(
                "{size} is larger than the {what} limit of {} MB",
                max_bytes as f64 / 1e6
            ),
        )
    };
    let meta = std::fs::metadata(path).map_err(|e| Error::read(path, e))?;
    if meta.is_file() && meta.len() > max_bytes {
        return Err(too_large(format!("{} bytes", meta.len())));
    }
    let file = std::fs::File::open(path).map_err(|e| Error::read(path, e))?;
    let mut bytes = Vec::new();
    file.take(max_bytes.saturating_add(1))
        .read_to_end(&mut bytes)
        .map_err(|e| Error::read(path, e))?;
    if bytes.len() as u64 > max_bytes {
        return Err(too_large(format!("more than {max_bytes} bytes")));
    }
    String::from_utf8(bytes)
        .map_err(|_| Error::read(path, std::io::Error::from(std::io::ErrorKind::InvalidData)))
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
    let shown = number(value);
    // A unitless quantity (a z-score, a step) gets no stray spaces: "6 is outside … -3–5".
    let unit = if unit.is_empty() {
        String::new()
    } else {
        format!(" {unit}")
    };
    if !value.is_finite() {
        return Err(Error::input(
            source_name,
            field,
            format!("{shown} is not a finite number; allowed {min}–{max}{unit}"),
        ));
    }
    if value < min || value > max {
        return Err(Error::input(
            source_name,
            field,
            format!("{shown}{unit} is outside the allowed range {min}–{max}{unit}"),
        ));
    }
    Ok(value)
}

/// A number as a message shows it: plain, or in exponent form when tiny or huge (`1e-300`,
/// not three hundred zeros).
pub fn number(value: f64) -> String {
    let a = value.abs();
    if value.is_finite() && a != 0.0 && !(1e-4..1e9).contains(&a) {
        format!("{value:e}")
    } else {
        format!("{value}")
    }
}

/// Check that `name` (from a task, a database, a file name in a result) can be used as one
/// path component: not empty, no `/` or `\`, not `.` or `..`, no leading `.` (hidden files
/// are dynlift's own), no control characters. `source` and `field` name where it came from.
pub fn check_file_name(source: &str, field: &str, name: &str) -> Result<()> {
    let bad = |why: &str| {
        Err(Error::input(
            source,
            field,
            format!("{name:?} {why}; a name becomes a directory or file name inside the output directory: use letters, digits, '-', '_' and '.'"),
        ))
    };
    if name.is_empty() {
        return bad("is empty");
    }
    if name.contains('/') || name.contains('\\') {
        return bad("contains a path separator");
    }
    if name == "." || name == ".." || name.starts_with('.') {
        return bad("starts with '.'");
    }
    if name.chars().any(|c| c.is_control()) {
        return bad("contains a control character");
    }
    if name.len() > 200 {
        return bad("is longer than 200 bytes");
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_unitless_range_error_has_no_stray_spaces() {
        let e = check_range("--z", "z", 6.0, -3.0, 5.0, "").unwrap_err();
        assert_eq!(e.to_string(), "--z: z: 6 is outside the allowed range -3–5");
        let e = check_range("--z", "z", f64::NAN, -3.0, 5.0, "").unwrap_err();
        assert_eq!(
            e.to_string(),
            "--z: z: NaN is not a finite number; allowed -3–5"
        );
        let e = check_range("f", "box.weight_n", -1.0, 0.0, 1000.0, "N").unwrap_err();
        assert_eq!(
            e.to_string(),
            "f: box.weight_n: -1 N is outside the allowed range 0–1000 N"
        );
    }
}
