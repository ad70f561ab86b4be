//! `dynlift study`: the percentile of every task file in a directory, in parallel, with a
//! results table; the bundled 19-subject study of Xiang et al. (2019) by default.

use super::common::write_prediction;
use super::output::NoFeasibleAnswer;
use super::percentile::MethodArg;
use dynlift::files::atomic::{write_atomic, write_json};
use dynlift::files::result_dir::{STUDY_RESULTS_CSV, STUDY_RESULTS_JSON};
use dynlift::files::results::format_study_csv;
use dynlift::files::OutputDir;
use dynlift::lifting::Task;
use dynlift::percentile::study::{
    read_study_tasks, remove_stale_temporaries, reuse_cached, run_study_until, worker_threads,
    CachedFile, CachedRow, OutputLock, RowStatus, StudyRow, CACHE_FILE,
};
use dynlift::percentile::SearchSettings;
use dynlift::report::figures::STICK_FRAMES;
use dynlift::report::{stick_frames, write_study_figure, StudyFigureRow};
use indicatif::{ProgressBar, ProgressStyle};
use std::fmt::Write as _;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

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
    /// Strength database for every task (built-in name or file), replacing each task's own.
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

/// A task that failed: its name and why (`input` for a bad task file).
struct Failure {
    task: String,
    message: String,
    input: bool,
}

pub fn run(args: StudyArgs) -> anyhow::Result<()> {
    let dir = args.dir.clone().unwrap_or_else(default_study_dir);
    let out_path = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from(DEFAULT_OUT));
    let method: dynlift::percentile::Method = args.method.into();
    // Read and check every task before any solve; a broken file is reported and skipped.
    let (mut study, broken) = read_study_tasks(&dir, method, args.db.as_deref())?;
    if let Some(p) = &args.population {
        for t in &mut study {
            let own = t.task.subject_population(&t.file.display().to_string())?;
            let population = dynlift::strength::Population::parse(p, own.age, "--population")?;
            t.task.strength.database = population.database_name();
            let text = std::fs::read(&t.file).map_err(|e| dynlift::Error::read(&t.file, e))?;
            t.key = dynlift::percentile::study::cache_key(&text, method, &t.task.strength.database);
        }
    }
    let mut failures: Vec<Failure> = broken
        .iter()
        .map(|b| Failure {
            task: b.name.clone(),
            message: b.error.to_string(),
            input: b.error.is_input(),
        })
        .collect();
    if args.fail_fast && !broken.is_empty() {
        let mut broken = broken;
        return Err(broken.swap_remove(0).error.into());
    }
    let out = OutputDir::create(&out_path)?;
    // The study's files are recomputable and each cache entry lists its files' sizes, so they
    // are written without an fsync each (about 270 files; the fsyncs were most of the wall time).
    dynlift::files::atomic::set_fsync(false);
    let _lock = OutputLock::acquire(out.path())?;
    let task_dirs: Vec<PathBuf> = study
        .iter()
        .map(|t| out.join(&t.task.name))
        .collect::<dynlift::Result<_>>()?;
    remove_stale_temporaries(
        std::iter::once(out.path()).chain(task_dirs.iter().map(PathBuf::as_path)),
    );
    let tasks: Vec<Task> = study.iter().map(|t| t.task.clone()).collect();
    // Reuse results that are present and up to date.
    let mut rows: Vec<Option<StudyRow>> = vec![None; tasks.len()];
    if !args.force {
        for (i, t) in study.iter().enumerate() {
            rows[i] = reuse_cached(&task_dirs[i], &t.key);
        }
    }
    let todo: Vec<usize> = (0..tasks.len()).filter(|i| rows[*i].is_none()).collect();
    let todo_tasks: Vec<Task> = todo.iter().map(|&i| tasks[i].clone()).collect();
    let reused = tasks.len() - todo.len();
    let (jobs, warning) = worker_threads(args.jobs, todo.len());
    if let Some(w) = warning {
        eprintln!("dynlift: warning: {w}");
    }
    let bar = if std::io::stderr().is_terminal() && !todo.is_empty() {
        let b = ProgressBar::new(todo.len() as u64);
        b.set_style(
            ProgressStyle::with_template("{bar:30} {pos}/{len} tasks, {elapsed} {msg}")
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        Some(b)
    } else {
        None
    };
    let count = AtomicUsize::new(0);
    let n_todo = todo.len();
    let settings = |t: &Task| SearchSettings::for_task(t, method);
    // Each task's files are written as soon as it finishes, its cache entry last: a run that
    // is killed keeps every finished task and recomputes only the rest next time.
    let save = |j: usize,
                row: &StudyRow,
                result: Option<&dynlift::percentile::PercentileResult>|
     -> anyhow::Result<()> {
        let i = todo[j];
        let task = &tasks[i];
        let tdir = &task_dirs[i];
        let mut files = Vec::new();
        if let Some(p) = result.and_then(|r| r.prediction.as_ref()) {
            files = write_prediction(tdir, task, p, result)?.0;
        }
        if row.status != RowStatus::Error {
            let cached = CachedRow {
                key: study[i].key.clone(),
                row: row.clone(),
                files: CachedFile::list(tdir, &files)?,
            };
            write_json(&tdir.join(CACHE_FILE), &cached)?;
        }
        Ok(())
    };
    let save_errors = std::sync::Mutex::new(Vec::<(usize, String)>::new());
    let results = run_study_until(&todo_tasks, &settings, jobs, None, |j, row, result| {
        let saved = save(j, row, result);
        let failed = saved.is_err() || !row.status.has_answer();
        if let Err(e) = saved {
            if let Ok(mut v) = save_errors.lock() {
                v.push((j, format!("cannot write its results: {e:#}")));
            }
        }
        let k = count.fetch_add(1, Ordering::SeqCst) + 1;
        let msg = match row.z {
            Some(z) => format!("{}: z = {z:.3}", row.task),
            None => format!("{}: {}", row.task, row.status),
        };
        match &bar {
            Some(b) => {
                b.set_message(msg);
                b.inc(1);
            }
            None => eprintln!("[{k}/{n_todo}] {msg}"),
        }
        failed && args.fail_fast
    })?;
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    let save_errors = save_errors.into_inner().unwrap_or_default();
    for (j, result) in results.into_iter().enumerate() {
        if let Some((mut row, _)) = result {
            if let Some((_, e)) = save_errors.iter().find(|(k, _)| *k == j) {
                row.status = RowStatus::Error;
                row.error = Some(e.clone());
            }
            rows[todo[j]] = Some(row);
        }
    }
    let skipped = rows.iter().filter(|r| r.is_none()).count();
    // Rows in the order of the task files, the broken ones among them.
    let mut by_file: Vec<(&Path, StudyRow)> = study
        .iter()
        .zip(rows)
        .filter_map(|(t, r)| r.map(|r| (t.file.as_path(), r)))
        .chain(broken.iter().map(|b| {
            (
                b.file.as_path(),
                StudyRow::error_row(&b.name, None, b.error.to_string()),
            )
        }))
        .collect();
    by_file.sort_by(|a, b| a.0.cmp(b.0));
    let rows: Vec<StudyRow> = by_file.into_iter().map(|(_, r)| r).collect();
    for r in &rows {
        if !r.status.has_answer() && !broken.iter().any(|b| b.name == r.task) {
            failures.push(Failure {
                task: r.task.clone(),
                message: r.error.clone().unwrap_or_else(|| r.status.to_string()),
                input: false,
            });
        }
    }
    write_json(&out.path().join(STUDY_RESULTS_JSON), &rows)?;
    let figure_tasks: Vec<(&Task, &StudyRow, &Path)> = study
        .iter()
        .zip(&task_dirs)
        .filter_map(|(t, d)| {
            rows.iter()
                .find(|r| r.task == t.task.name)
                .map(|r| (&t.task, r, d.as_path()))
        })
        .collect();
    write_study_figures(out.path(), &figure_tasks)?;
    write_atomic(
        &out.path().join(STUDY_RESULTS_CSV),
        format_study_csv(&rows).as_bytes(),
    )?;
    if args.json {
        outln!("{}", serde_json::to_string_pretty(&rows)?);
    } else {
        let mut used: Vec<String> = study
            .iter()
            .map(|t| t.task.population_used().label)
            .collect();
        used.dedup();
        outln!("strength against: {}", used.join(", "));
        out!("{}", table(&rows));
        let total_ms: f64 = rows.iter().map(|r| r.time_ms).sum();
        outln!(
            "{} tasks ({} reused from an earlier run), {:.0} ms of solving; results in {}",
            rows.len(),
            reused,
            total_ms,
            out.path().display()
        );
    }
    if failures.is_empty() && skipped == 0 {
        return Ok(());
    }
    let mut msg = format!(
        "{} of {} tasks failed:",
        failures.len(),
        rows.len() + skipped
    );
    for f in &failures {
        msg.push_str(&format!("\n  {}: {}", f.task, f.message));
    }
    if skipped > 0 {
        msg.push_str(&format!("\n  {skipped} tasks not run (--fail-fast)"));
    }
    let all_infeasible = failures.iter().all(|f| {
        rows.iter()
            .any(|r| r.task == f.task && r.status == RowStatus::InfeasibleAtUpperBound)
    });
    if all_infeasible && skipped == 0 {
        return Err(NoFeasibleAnswer(msg).into());
    }
    if failures.iter().all(|f| f.input) {
        return Err(dynlift::Error::input(dir.display().to_string(), "task files", msg).into());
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
        writeln!(
            s,
            "{:<8} {:>8.2} {:>6.2} {:>7.3} {:>7.3} {:>7.3} {:>7.3} {:>7} {:>7}  {:<24} {:>6} {:>8.0}",
            r.task,
            r.box_weight_n,
            r.duration_s,
            r.hands_m[0],
            r.hands_m[1],
            r.hands_m[2],
            r.hands_m[3],
            fmt_opt(r.z, 3),
            fmt_opt(r.percentile, 1),
            if r.status == RowStatus::Found { r.limiting.clone() } else { format!("{} ({})", r.limiting, r.status) },
            r.solves,
            r.time_ms
        )
        .unwrap();
    }
    s
}

/// The study figures (z per subject; every subject's stick diagram), drawn from each task's
/// written motion so that reused results are drawn too (the motions are read in parallel).
fn write_study_figures(out: &Path, tasks: &[(&Task, &StudyRow, &Path)]) -> anyhow::Result<()> {
    use rayon::prelude::*;
    let fig_rows = tasks
        .par_iter()
        .map(|(task, row, tdir)| -> anyhow::Result<StudyFigureRow> {
            let motion = dynlift::files::motion_csv::read_motion_csv(&tdir.join("motion.csv")).ok();
            let mut frames = Vec::new();
            if let Some(m) = motion.filter(|m| m.time_s.len() >= 2) {
                let model = dynlift::model::Model::new(&task.subject)?;
                let q: Vec<_> = m.states.iter().map(|s| s.q).collect();
                let body = dynlift::dynamics::body_series::body_series(&model, &q);
                frames = stick_frames(
                    &m.time_s,
                    &body,
                    dynlift::report::HeldBox::of(&task.box_),
                    STICK_FRAMES,
                );
            }
            Ok(StudyFigureRow {
                label: task.name.clone(),
                z: row.z,
                stick_frames: frames,
            })
        })
        .collect::<anyhow::Result<Vec<_>>>()?;
    write_study_figure(out, &fig_rows)?;
    Ok(())
}
