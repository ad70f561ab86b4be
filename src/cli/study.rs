//! `dynlift study`: the percentile of every task file in a directory, in parallel, with a
//! results table; the bundled 19-subject study of Xiang et al. (2019) by default. The study
//! itself (cache, lock, resume, parallel run, the files) is `dynlift::api::study_dir`.

use super::output::NoFeasibleAnswer;
use super::percentile::MethodArg;
use dynlift::api::{StudyDirRequest, StudyEvent};
use dynlift::percentile::study::{RowStatus, StudyRow};
use indicatif::{ProgressBar, ProgressStyle};
use std::fmt::Write as _;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// The bundled study, relative to the repository root.
pub const DEFAULT_STUDY: &str = "data/studies/xiang2019";
/// Default output directory.
pub const DEFAULT_OUT: &str = "dynlift-out";

/// Arguments of `dynlift study`.
#[derive(clap::Args, Debug, Default)]
pub struct StudyArgs {
    /// Directory of task files (*.toml); default: the bundled study data/studies/xiang2019.
    dir: Option<PathBuf>,
    /// Output directory.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Worker threads (0 = one per core; never more than the tasks).
    #[arg(long, default_value_t = 0)]
    jobs: usize,
    /// Stop at the first task that fails (default: run every task, report every failure at
    /// the end).
    #[arg(long)]
    fail_fast: bool,
    /// Search method.
    #[arg(long, value_enum, default_value_t = MethodArg::Certified)]
    method: MethodArg,
    /// Recompute results that are already present and up to date.
    #[arg(long)]
    force: bool,
    /// Print the results as JSON instead of a table.
    #[arg(long)]
    json: bool,
    /// Strength database for every task (built-in name, or a file relative to the working
    /// directory), replacing each task's own.
    #[arg(long)]
    db: Option<String>,
    /// Strength population for every task, replacing each task's database: female, male (each
    /// subject's own age group) or e.g. female-55-65, male-over-65. The bodies stay the tasks'.
    #[arg(long, conflicts_with = "db")]
    population: Option<String>,
}

fn default_study_dir() -> PathBuf {
    let here = PathBuf::from(DEFAULT_STUDY);
    if here.is_dir() {
        return here;
    }
    Path::new(env!("CARGO_MANIFEST_DIR")).join(DEFAULT_STUDY)
}

pub fn run(args: StudyArgs) -> anyhow::Result<()> {
    let request = StudyDirRequest {
        dir: args.dir.clone().unwrap_or_else(default_study_dir),
        out: args
            .out
            .clone()
            .unwrap_or_else(|| PathBuf::from(DEFAULT_OUT)),
        method: args.method.into(),
        jobs: args.jobs,
        fail_fast: args.fail_fast,
        force: args.force,
        // Relative to the working directory (as `percentile --db`): resolved, read and checked
        // by `study_dir` before any work, once.
        database: args.db.clone(),
        population: args.population.clone(),
    };
    // The study's files are recomputable and each cache entry lists its files' sizes, so they
    // are written without an fsync each (about 270 files; the fsyncs were most of the wall time).
    dynlift::files::atomic::set_fsync(false);
    let bar: Mutex<Option<ProgressBar>> = Mutex::new(None);
    let progress = |event: StudyEvent<'_>| match event {
        StudyEvent::Started { todo, warning, .. } => {
            if let Some(w) = warning {
                eprintln!("dynlift: warning: {w}");
            }
            if std::io::stderr().is_terminal() && todo > 0 {
                let b = ProgressBar::new(todo as u64);
                b.set_style(
                    ProgressStyle::with_template("{bar:30} {pos}/{len} tasks, {elapsed} {msg}")
                        .unwrap_or_else(|_| ProgressStyle::default_bar()),
                );
                if let Ok(mut slot) = bar.lock() {
                    *slot = Some(b);
                }
            }
        }
        StudyEvent::Finished { done, todo, row } => {
            let msg = match row.z {
                Some(z) => format!("{}: z = {z:.3}", row.task),
                None => format!("{}: {}", row.task, row.status),
            };
            match bar.lock().ok().as_ref().and_then(|b| b.as_ref()) {
                Some(b) => {
                    b.set_message(msg);
                    b.inc(1);
                }
                None => eprintln!("[{done}/{todo}] {msg}"),
            }
        }
    };
    let outcome = dynlift::api::study_dir(&request, &progress);
    if let Some(b) = bar.lock().ok().and_then(|mut b| b.take()) {
        b.finish_and_clear();
    }
    let outcome = outcome?;
    let rows = &outcome.rows;
    if args.json {
        outln!("{}", serde_json::to_string_pretty(rows)?);
    } else {
        outln!("strength against: {}", outcome.populations.join(", "));
        out!("{}", table(rows));
        let total_ms: f64 = rows.iter().map(|r| r.time_ms).sum();
        outln!(
            "{} tasks ({} reused from an earlier run), {:.0} ms of solving; results in {}",
            rows.len(),
            outcome.reused,
            total_ms,
            outcome.out.display()
        );
    }
    if outcome.is_complete() {
        return Ok(());
    }
    let msg = outcome.failure_message();
    let failures = &outcome.failures;
    if failures.iter().all(|f| f.infeasible) && outcome.skipped == 0 {
        return Err(NoFeasibleAnswer(msg).into());
    }
    if failures.iter().all(|f| f.input) {
        return Err(
            dynlift::Error::input(request.dir.display().to_string(), "task files", msg).into(),
        );
    }
    anyhow::bail!("{msg}")
}

fn fmt_opt(v: Option<f64>, digits: usize) -> String {
    v.map_or_else(|| "—".to_string(), |v| format!("{v:.digits$}"))
}

/// The results table for people.
fn table(rows: &[StudyRow]) -> String {
    let mut s = String::new();
    writeln!(
        s,
        "{:<8} {:>8} {:>6} {:>7} {:>7} {:>7} {:>7} {:>7} {:>7}  {:<24} {:>6} {:>8}",
        "task",
        "W (N)",
        "T (s)",
        "z0 (m)",
        "y0 (m)",
        "zT (m)",
        "yT (m)",
        "z*",
        "pct",
        "limiting",
        "solves",
        "ms"
    )
    .unwrap();
    for r in rows {
        // A task file that could not be read has no inputs: "—", not zeros.
        let input = |v: f64, digits: usize| {
            fmt_opt(
                dynlift::files::results::study_row_has_inputs(r).then_some(v),
                digits,
            )
        };
        writeln!(
            s,
            "{:<8} {:>8} {:>6} {:>7} {:>7} {:>7} {:>7} {:>7} {:>7}  {:<24} {:>6} {:>8.0}",
            r.task,
            input(r.box_weight_n, 2),
            input(r.duration_s, 2),
            input(r.hands_m[0], 3),
            input(r.hands_m[1], 3),
            input(r.hands_m[2], 3),
            input(r.hands_m[3], 3),
            fmt_opt(r.z, 3),
            fmt_opt(r.percentile, 1),
            if r.status == RowStatus::Found {
                r.limiting.clone()
            } else {
                format!("{} ({})", r.limiting, r.status)
            },
            r.solves,
            r.time_ms
        )
        .unwrap();
    }
    s
}
