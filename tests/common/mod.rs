//! Helpers shared by the end-to-end tests of the `dynlift` binary.
#![allow(dead_code)] // each test file uses its own subset

pub mod browser;
pub mod effort;

use std::path::PathBuf;
use std::process::{Command, Output};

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

/// The `dynlift` binary, as a command to add arguments to.
pub fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_dynlift"))
}

/// Run the `dynlift` binary with `args`.
pub fn run(args: &[&str]) -> Output {
    bin().args(args).output().expect("run dynlift")
}

/// A command's standard error as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A command's standard output as text.
pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// An empty scratch directory `dynlift-{file}-{name}-PID` in the system's temporary directory
/// (`file` keeps the test files that run at once apart).
pub fn scratch(file: &str, name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("dynlift-{file}-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}
