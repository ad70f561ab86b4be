//! The `dynlift` command: a thin shell that parses arguments, calls the library and prints.

mod cli;

use std::process::ExitCode;

fn main() -> ExitCode {
    match cli::run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) => {
            eprintln!("dynlift: error: {err:#}");
            // Bad input (a file, field or flag out of range) exits 2; other failures exit 1.
            let input = err.chain().any(
                |cause| matches!(cause.downcast_ref::<dynlift::Error>(), Some(e) if e.is_input()),
            );
            ExitCode::from(if input { 2 } else { 1 })
        }
    }
}
