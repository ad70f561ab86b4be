//! Finding a strength database by the name a task gives: a built-in name, or a file path
//! relative to the task file's directory.

use super::{StrengthDb, BUILTIN_NAMES};
use crate::error::{Error, Result};
use std::path::{Path, PathBuf};

/// The strength database called `name`: a built-in database, or else a file at `name` relative
/// to `base_dir` (or the working directory when `base_dir` is `None`). `source` names the input
/// in errors (e.g. "task s05"); the field is `strength.database`.
pub fn load_database(name: &str, base_dir: Option<&Path>, source: &str) -> Result<StrengthDb> {
    if let Ok(db) = StrengthDb::builtin(name) {
        return Ok(db);
    }
    let path = match base_dir {
        Some(dir) => dir.join(name),
        None => PathBuf::from(name),
    };
    if !path.exists() {
        return Err(Error::input(
            source,
            "strength.database",
            format!(
                "{name:?} is neither a built-in database ({}) nor a file ({})",
                BUILTIN_NAMES.join(", "),
                path.display()
            ),
        ));
    }
    if path.is_dir() {
        return Err(Error::input(
            source,
            "strength.database",
            format!(
                "{} is a directory; expected a strength database TOML file (e.g. one written by \
                 `dynlift strength fit`) or a built-in name ({})",
                path.display(),
                BUILTIN_NAMES.join(", ")
            ),
        ));
    }
    StrengthDb::from_file(&path)
}
