//! Helpers shared by the end-to-end tests of the `dynlift` binary.
#![allow(dead_code)] // each test file uses its own subset

use std::process::Command;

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
