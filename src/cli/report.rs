//! `dynlift report TASK|RESULT_DIR|STUDY_DIR [--out FILE]`: one self-contained HTML report.
//! A task file is solved first (percentile search, direct, with each joint's own required z);
//! a result directory is read back without solving; a study's output directory (it has
//! `results.json`) gives the study report.

use super::common::same_file;
use super::common::{load_task, OptimisationOverrides};
use super::output::NoFeasibleAnswer;
use dynlift::api;
use dynlift::files::result_dir::{
    is_study_dir, read_result_dir, read_study_dir, result_file_names, STUDY_RESULTS_JSON,
};
use dynlift::files::results::write_atomic;
use dynlift::report::html::prediction_html;
use std::path::{Path, PathBuf};

/// Arguments of `dynlift report`.
#[derive(clap::Args, Debug)]
pub struct ReportArgs {
    /// A task file (solved first), a result directory (`percentile --out`, a study task
    /// directory) or a study's output directory.
    input: PathBuf,
    /// The HTML file to write (default: DIR/report.html for a directory, NAME-report.html in
    /// the working directory for a task).
    #[arg(long)]
    out: Option<PathBuf>,
    /// For a task: also write the result files (CSV, summary.json, figures) into this
    /// directory (default: none are written; the report is made in memory).
    #[arg(long)]
    results: Option<PathBuf>,
    /// Print the file written as JSON.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    overrides: OptimisationOverrides,
}

pub fn run(args: ReportArgs) -> anyhow::Result<()> {
    let input = &args.input;
    // Before any search: the report must not replace what it is made from.
    if let Some(out) = &args.out {
        refuse_an_input_as_out(out, input)?;
    }
    let (html, default_out) = if input.is_dir() {
        let out = input.join("report.html");
        if is_study_dir(input) {
            let s = read_study_dir(input)?;
            (api::study_report_html(&s)?, out)
        } else {
            (dir_report(input)?, out)
        }
    } else {
        report_task(&args)?
    };
    let out = match &args.out {
        Some(out) => out.clone(),
        None => {
            refuse_an_input_as_out(&default_out, input)?;
            default_out
        }
    };
    write_atomic(&out, html.as_bytes())?;
    if args.json {
        let files = dynlift::api::FilesWritten {
            files: vec![out.display().to_string()],
        };
        outln!("{}", serde_json::to_string_pretty(&files)?);
    } else {
        outln!("{}", out.display());
    }
    Ok(())
}

/// An input error when `out` is one of the files the report of `input` reads.
fn refuse_an_input_as_out(out: &Path, input: &Path) -> anyhow::Result<()> {
    match files_read(input).iter().find(|f| same_file(out, f)) {
        Some(read) => {
            let what = if read.as_path() == out {
                String::new()
            } else {
                format!(" ({})", read.display())
            };
            Err(dynlift::Error::input(
                "--out",
                "out",
                format!(
                    "{} is a file the report reads{what}: writing the report there would \
                     replace it; give another --out",
                    out.display()
                ),
            )
            .into())
        }
        None => Ok(()),
    }
}

/// The files `dynlift report INPUT` reads, which its report must not replace: the task file,
/// or a result directory's result files, or a study's tables and its task directories' files.
fn files_read(input: &Path) -> Vec<PathBuf> {
    if !input.is_dir() {
        return vec![input.to_path_buf()];
    }
    let in_dir =
        |d: &Path| -> Vec<PathBuf> { result_file_names().iter().map(|f| d.join(f)).collect() };
    let mut files = in_dir(input);
    if is_study_dir(input) {
        files.push(input.join(STUDY_RESULTS_JSON));
        if let Ok(entries) = std::fs::read_dir(input) {
            for e in entries.flatten() {
                if e.path().is_dir() {
                    files.extend(in_dir(&e.path()));
                }
            }
        }
    }
    files
}

fn dir_report(dir: &Path) -> anyhow::Result<String> {
    let r = read_result_dir(dir)?;
    Ok(prediction_html(&api::prediction_report(&r)?)?)
}

fn report_task(args: &ReportArgs) -> anyhow::Result<(String, PathBuf)> {
    let task = load_task(&args.input, &args.overrides)?;
    let r = api::report_search(&task)?;
    let Some(p) = &r.prediction else {
        // No feasible motion is an answer, not a failure: exit code 3, as for `percentile`.
        return Err(NoFeasibleAnswer(format!(
            "{}: no report written: the percentile search gave no motion to report ({}) (exit code 3)",
            args.input.display(),
            super::percentile::describe(&r).trim_end()
        ))
        .into());
    };
    let result = match &args.results {
        // Kept on request: written, and the report made from the files.
        Some(dir) => {
            dynlift::api::write_prediction_dir(dir, &task, p, Some(&r))?;
            read_result_dir(dir)?
        }
        // Otherwise the same directory in memory: nothing is written but the report.
        None => api::result_dir_in_memory(&args.input, &task, &r)?,
    };
    let html = api::report_html(&task, &result)?;
    Ok((html, PathBuf::from(format!("{}-report.html", task.name))))
}
