//! Helpers shared by the end-to-end tests of the `dynlift` binary.
#![allow(dead_code)] // each test file uses its own subset

pub mod browser;
pub mod effort;

use std::path::PathBuf;
use std::process::Command;

/// The repository's root (the crate's manifest directory).
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The path of a file in `tests/fixtures/cli`, as a command-line argument.
pub fn fixture(name: &str) -> String {
    root()
        .join("tests/fixtures/cli")
        .join(name)
        .display()
        .to_string()
}

/// The path of the bundled example task, as a command-line argument.
pub fn example() -> String {
    root().join("examples/task.toml").display().to_string()
}

/// Run the `dynlift` binary with `args`: (exit code, stdout, stderr).
pub fn dynlift(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_dynlift"))
        .args(args)
        .output()
        .expect("run dynlift");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}
