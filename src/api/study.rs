//! A study: the percentile search on many tasks, in parallel. [`study`] answers it in memory
//! (`/api/study`); [`study_dir`] runs it as `dynlift study` does, on a directory of task files
//! into an output directory: the output lock, the removal of a killed run's temporaries, the
//! reuse of every task whose inputs and files are unchanged (resume), each task's result files
//! and cache entry written as soon as it finishes, then the study's table and figures.

use super::report::write_prediction_dir;
use crate::dynamics::body_series::body_series;
use crate::error::{Error, Result};
use crate::files::atomic::{remove_stale_temporaries, write_atomic, write_json};
use crate::files::motion_csv::read_motion_csv;
use crate::files::result_dir::{
    remove_result_files, result_file_names, MOTION_FILE, STUDY_RESULTS_CSV, STUDY_RESULTS_JSON,
};
use crate::files::results::format_study_csv;
use crate::files::OutputDir;
use crate::lifting::Task;
use crate::model::{Model, NDOF};
use crate::percentile::study::{
    cache_key, read_study_tasks, reuse_cached, run_study, run_study_until, worker_threads,
    BrokenTask, CachedFile, CachedRow, OutputLock, RowStatus, StudyRow, StudyTask, CACHE_FILE,
};
use crate::percentile::{Method, PercentileResult, SearchSettings};
use crate::report::figures::STICK_FRAMES;
use crate::report::{stick_frames, write_study_figure, BodyPointsFrame, StudyFigureRow};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

/// The percentile search on many tasks (without files: [`study_dir`] adds the cache, the
/// lock and the result directories around the same engine).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StudyRequest {
    /// The tasks (checked; names unique).
    pub tasks: Vec<Task>,
    /// Search method (default: the library's, certified).
    #[serde(default)]
    pub method: Method,
    /// Worker threads (0 = one per core).
    #[serde(default)]
    pub jobs: usize,
}

/// One row per task, in the request's order (`dynlift study --json`).
pub type StudyResponse = Vec<StudyRow>;

/// The percentile of every task of a study, in parallel.
pub fn study(request: &StudyRequest) -> Result<StudyResponse> {
    let method = request.method;
    let settings = |t: &Task| SearchSettings::for_task(t, method);
    let (jobs, _) = worker_threads(request.jobs, request.tasks.len());
    Ok(run_study(&request.tasks, &settings, jobs, |_, _, _| {})?
        .into_iter()
        .map(|(row, _)| row)
        .collect())
}

/// A study of a directory of task files, written into an output directory (`dynlift study`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StudyDirRequest {
    /// Directory of task files (`*.toml`).
    pub dir: PathBuf,
    /// Output directory (created if missing): `results.json`, `results.csv`, the study
    /// figures and one result directory per task.
    pub out: PathBuf,
    /// Search method.
    #[serde(default)]
    pub method: Method,
    /// Worker threads (0 = one per core; never more than the tasks).
    #[serde(default)]
    pub jobs: usize,
    /// Stop at the first task that fails (or at a broken task file, before any solve).
    #[serde(default)]
    pub fail_fast: bool,
    /// Recompute results that are present and up to date.
    #[serde(default)]
    pub force: bool,
    /// Strength database for every task (built-in name, or a file relative to the working
    /// directory: [`super::resolve_database_for_tasks`]), replacing each task's own; read and
    /// checked once, before any work (errors name it as `--db`, the CLI's flag).
    #[serde(default)]
    pub database: Option<String>,
    /// Strength population for every task (`female`, `male`: each subject's own age group,
    /// or e.g. `female-55-65`), replacing each task's database; the bodies stay the tasks'.
    #[serde(default)]
    pub population: Option<String>,
}

/// What a running [`study_dir`] tells its caller (for a progress bar).
#[derive(Debug)]
pub enum StudyEvent<'a> {
    /// The solves are about to start: `todo` tasks to run (the others are reused), on `jobs`
    /// threads; `warning` when more threads than cores were asked for.
    Started {
        /// Tasks to solve.
        todo: usize,
        /// Worker threads.
        jobs: usize,
        /// E.g. "--jobs 64 is more than the 2 cores of this machine …".
        warning: Option<String>,
    },
    /// A task has finished and its files are written: the `done`-th of `todo`.
    Finished {
        /// Tasks finished so far.
        done: usize,
        /// Tasks to solve.
        todo: usize,
        /// Its row.
        row: &'a StudyRow,
    },
}

/// A task of a study that failed: a broken task file, a search without an answer, or results
/// that could not be written.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StudyFailure {
    /// The task's name (a broken file's stem).
    pub task: String,
    /// Why.
    pub message: String,
    /// A bad input (a task file that cannot be read or checked).
    pub input: bool,
    /// No percentile up to the search's upper bound makes the lift possible.
    pub infeasible: bool,
}

/// The outcome of [`study_dir`]: the rows written into `results.json`, and what failed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StudyDirResponse {
    /// The output directory.
    pub out: PathBuf,
    /// One row per task file, in file-name order (the broken ones among them).
    pub rows: Vec<StudyRow>,
    /// Rows reused from an earlier run.
    pub reused: usize,
    /// Tasks not run (stopped by `fail_fast`).
    pub skipped: usize,
    /// Each task that failed.
    pub failures: Vec<StudyFailure>,
    /// The strength populations the tasks were computed against (labels, consecutive
    /// repeats removed).
    pub populations: Vec<String>,
}

impl StudyDirResponse {
    /// Every task has an answer and every task was run.
    pub fn is_complete(&self) -> bool {
        self.failures.is_empty() && self.skipped == 0
    }

    /// The failures, one line each after a heading (e.g. "2 of 19 tasks failed:").
    pub fn failure_message(&self) -> String {
        let mut msg = format!(
            "{} of {} tasks failed:",
            self.failures.len(),
            self.rows.len() + self.skipped
        );
        for f in &self.failures {
            msg.push_str(&format!("\n  {}: {}", f.task, f.message));
        }
        if self.skipped > 0 {
            msg.push_str(&format!("\n  {} tasks not run (--fail-fast)", self.skipped));
        }
        msg
    }
}

/// The tasks of a study directory with `--population` applied: each task's database becomes
/// the population's (of the subject's own age group for `female`/`male`), and its cache key
/// follows.
fn apply_population(study: &mut [StudyTask], population: &str, method: Method) -> Result<()> {
    for t in study {
        let own = t.task.subject_population(&t.file.display().to_string())?;
        let p = crate::strength::Population::parse(population, own.age, "--population")?;
        t.task.strength.database = p.database_name();
        let text = std::fs::read(&t.file).map_err(|e| Error::read(&t.file, e))?;
        t.key = cache_key(&text, method, &t.task.strength.database);
    }
    Ok(())
}

/// Move into `broken` every task whose strength database cannot be loaded (a name neither
/// built in nor a file relative to its task file, or a bad database file): a broken task file,
/// reported as the bad input it is before any solve (`dynlift percentile` refuses it with exit
/// code 2), not an error row after the other tasks were solved (exit code 1).
fn set_aside_tasks_without_database(study: &mut Vec<StudyTask>, broken: &mut Vec<BrokenTask>) {
    // Each distinct database (name and the directory it is relative to) is loaded once: the
    // tasks of a study usually share one.
    let mut loadable: Vec<(String, Option<std::path::PathBuf>)> = Vec::new();
    let mut kept = Vec::with_capacity(study.len());
    for t in study.drain(..) {
        let key = (t.task.strength.database.clone(), t.task.base_dir.clone());
        if loadable.contains(&key) {
            kept.push(t);
            continue;
        }
        let source = t.file.display().to_string();
        match crate::strength::load_database(&key.0, key.1.as_deref(), &source) {
            Err(error) if error.is_input() => broken.push(BrokenTask {
                file: t.file,
                name: t.task.name,
                error,
            }),
            _ => {
                loadable.push(key);
                kept.push(t);
            }
        }
    }
    *study = kept;
}

/// Write a finished task's result files (when its search gave a motion; otherwise an earlier
/// run's are removed, so that no report or study figure shows them as this row's) and then its
/// cache entry (unless the row is an error), so a killed run keeps every finished task. Returns the
/// study figure's snapshots of the motion written (the ones [`motion_frames`] would read back
/// from its `motion.csv`), or `None` without a motion.
fn save_task(
    study: &StudyTask,
    task_dir: &Path,
    row: &StudyRow,
    result: Option<&PercentileResult>,
) -> Result<Option<Vec<BodyPointsFrame>>> {
    let mut files = Vec::new();
    let mut frames = None;
    if let Some(p) = result.and_then(|r| r.prediction.as_ref()) {
        let (written, series) = write_prediction_dir(task_dir, &study.task, p, result)?;
        files = written;
        // motion.csv holds series.t and series.q in shortest round-trip decimals, so these are
        // the values read back from it, to the bit.
        frames = Some(study_frames(&study.task, &series.t, &series.q)?);
    } else {
        remove_result_files(task_dir)?;
    }
    if row.status != RowStatus::Error {
        let cached = CachedRow {
            key: study.key.clone(),
            row: row.clone(),
            files: CachedFile::list(task_dir, &files)?,
        };
        write_json(&task_dir.join(CACHE_FILE), &cached)?;
    }
    Ok(frames)
}

/// The files a study writes into its output directory beside one directory per task, and the
/// `report.html` that `dynlift report OUT` adds: a task of one of these names would have its
/// result directory where the study's own file goes.
pub const STUDY_OWN_FILES: [&str; 7] = [
    STUDY_RESULTS_JSON,
    STUDY_RESULTS_CSV,
    "study_z.svg",
    "study_z.png",
    "study_sticks.svg",
    "study_sticks.png",
    "report.html",
];

/// Refuse, before any solve, a task whose name is one of [`STUDY_OWN_FILES`] (compared
/// without case, for case-insensitive file systems): its results would be solved and then
/// the study would fail writing its own file over the task's directory. The error names the
/// task file and its `name`.
fn check_names_clear_of_study_files(study: &[StudyTask]) -> Result<()> {
    for t in study {
        if let Some(own) = STUDY_OWN_FILES
            .iter()
            .find(|f| f.eq_ignore_ascii_case(&t.task.name))
        {
            return Err(Error::input(
                t.file.display().to_string(),
                "name",
                format!(
                    "{:?} is the name of a file the study writes itself ({own}); each task's \
                     name becomes its result directory in the output directory: rename the \
                     task (not one of {})",
                    t.task.name,
                    STUDY_OWN_FILES.join(", ")
                ),
            ));
        }
    }
    Ok(())
}

/// Run a study of a directory of task files into an output directory, as `dynlift study`:
/// every task file read and checked before any solve (a broken one is reported and skipped,
/// or, with `fail_fast`, the error), the output directory locked against a second process,
/// the temporaries of a killed run removed, every task whose inputs and files are unchanged
/// reused (unless `force`), the others solved in parallel, each written as soon as it
/// finishes; then `results.json`, `results.csv` and the study figures (drawn from each task's
/// written motion, so reused tasks are drawn too). `progress` hears of the start and of each
/// finished task (from the worker threads).
pub fn study_dir(
    request: &StudyDirRequest,
    progress: &(dyn Fn(StudyEvent<'_>) + Sync),
) -> Result<StudyDirResponse> {
    let method = request.method;
    let database = request
        .database
        .as_deref()
        .map(|db| super::resolve_database_for_tasks(db, "--db"))
        .transpose()?;
    let (mut study, mut broken) = read_study_tasks(&request.dir, method, database.as_deref())?;
    check_names_clear_of_study_files(&study)?;
    if let Some(p) = &request.population {
        apply_population(&mut study, p, method)?;
    }
    // With `database` every task has that one, read and checked just above.
    if database.is_none() {
        set_aside_tasks_without_database(&mut study, &mut broken);
    }
    if request.fail_fast && !broken.is_empty() {
        return Err(broken.swap_remove(0).error);
    }
    let out = OutputDir::create(&request.out)?;
    let _lock = OutputLock::acquire(out.path())?;
    let task_dirs: Vec<PathBuf> = study
        .iter()
        .map(|t| out.join(&t.task.name))
        .collect::<Result<_>>()?;
    remove_stale_temporaries(
        std::iter::once(out.path()).chain(task_dirs.iter().map(PathBuf::as_path)),
    );
    // Reuse results that are present and up to date.
    let mut rows: Vec<Option<StudyRow>> = if request.force {
        vec![None; study.len()]
    } else {
        let result_files = result_file_names();
        study
            .iter()
            .zip(&task_dirs)
            .map(|(t, d)| reuse_cached(d, &t.key, &result_files))
            .collect()
    };
    let todo: Vec<usize> = (0..study.len()).filter(|i| rows[*i].is_none()).collect();
    let todo_tasks: Vec<Task> = todo.iter().map(|&i| study[i].task.clone()).collect();
    let reused = study.len() - todo.len();
    let (jobs, warning) = worker_threads(request.jobs, todo.len());
    progress(StudyEvent::Started {
        todo: todo.len(),
        jobs,
        warning,
    });
    let finished = AtomicUsize::new(0);
    let save_errors = Mutex::new(Vec::<(usize, String)>::new());
    // Each saved task's study-figure snapshots, so the study figures need not read its motion
    // back (reused tasks are read from their motion.csv).
    let saved_frames: Vec<Mutex<Option<Vec<BodyPointsFrame>>>> =
        todo.iter().map(|_| Mutex::new(None)).collect();
    let settings = |t: &Task| SearchSettings::for_task(t, method);
    let results = run_study_until(&todo_tasks, &settings, jobs, None, |j, row, result| {
        let i = todo[j];
        let saved = save_task(&study[i], &task_dirs[i], row, result);
        let failed = saved.is_err() || !row.status.has_answer();
        match saved {
            Err(e) => {
                if let Ok(mut v) = save_errors.lock() {
                    v.push((j, format!("cannot write its results: {e}")));
                }
            }
            Ok(frames) => {
                if let Ok(mut slot) = saved_frames[j].lock() {
                    *slot = frames;
                }
            }
        }
        let done = finished.fetch_add(1, Ordering::SeqCst) + 1;
        progress(StudyEvent::Finished {
            done,
            todo: todo.len(),
            row,
        });
        failed && request.fail_fast
    })?;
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
    let mut failures: Vec<StudyFailure> = broken
        .iter()
        .map(|b| StudyFailure {
            task: b.name.clone(),
            message: b.error.to_string(),
            input: b.error.is_input(),
            infeasible: false,
        })
        .collect();
    for r in &rows {
        if !r.status.has_answer() && !broken.iter().any(|b| b.name == r.task) {
            failures.push(StudyFailure {
                task: r.task.clone(),
                message: r.error.clone().unwrap_or_else(|| r.status.to_string()),
                input: false,
                infeasible: r.status == RowStatus::InfeasibleAtUpperBound,
            });
        }
    }
    write_json(&out.path().join(STUDY_RESULTS_JSON), &rows)?;
    let mut frames_of: Vec<Option<Vec<BodyPointsFrame>>> = vec![None; study.len()];
    for (j, f) in saved_frames.into_iter().enumerate() {
        frames_of[todo[j]] = f.into_inner().unwrap_or_default();
    }
    let figure_tasks: Vec<FigureTask<'_>> = study
        .iter()
        .zip(&task_dirs)
        .zip(frames_of)
        .filter_map(|((t, d), frames)| {
            rows.iter()
                .find(|r| r.task == t.task.name)
                .map(|r| (&t.task, r, d.as_path(), frames))
        })
        .collect();
    write_study_figures(out.path(), figure_tasks)?;
    write_atomic(
        &out.path().join(STUDY_RESULTS_CSV),
        format_study_csv(&rows).as_bytes(),
    )?;
    let mut populations: Vec<String> = study
        .iter()
        .map(|t| t.task.population_used().label)
        .collect();
    populations.dedup();
    Ok(StudyDirResponse {
        out: out.path().to_path_buf(),
        rows,
        reused,
        skipped,
        failures,
        populations,
    })
}

/// A task of the study figures: its task, row and directory, and its snapshots when it was
/// saved by this run (`None`: read them from its `motion.csv`).
type FigureTask<'a> = (
    &'a Task,
    &'a StudyRow,
    &'a Path,
    Option<Vec<BodyPointsFrame>>,
);

/// The study figure's snapshots of a task's motion, sampled at `t` (s) with coordinates `q`
/// (none for fewer than two samples).
fn study_frames(task: &Task, t: &[f64], q: &[[f64; NDOF]]) -> Result<Vec<BodyPointsFrame>> {
    if t.len() < 2 {
        return Ok(Vec::new());
    }
    let body = body_series(&Model::new(&task.subject)?, q);
    Ok(stick_frames(
        t,
        &body,
        crate::report::HeldBox::of(&task.box_),
        STICK_FRAMES,
    ))
}

/// The study figure's snapshots of the motion in a task's directory (none when it has no
/// readable motion of two samples or more).
fn motion_frames(task: &Task, tdir: &Path) -> Result<Vec<BodyPointsFrame>> {
    match read_motion_csv(&tdir.join(MOTION_FILE)) {
        Ok(m) => {
            let q: Vec<[f64; NDOF]> = m.states.iter().map(|s| s.q).collect();
            study_frames(task, &m.time_s, &q)
        }
        Err(_) => Ok(Vec::new()),
    }
}

/// The study figures (z per subject; every subject's stick diagram), drawn from each task's
/// motion: the snapshots kept when this run saved it, else read back from its written motion
/// (so reused results are drawn too; those are read in parallel).
fn write_study_figures(out: &Path, tasks: Vec<FigureTask<'_>>) -> Result<()> {
    use rayon::prelude::*;
    let fig_rows = tasks
        .into_par_iter()
        .map(|(task, row, tdir, frames)| -> Result<StudyFigureRow> {
            let stick_frames = match frames {
                Some(f) => f,
                None => motion_frames(task, tdir)?,
            };
            Ok(StudyFigureRow {
                label: task.name.clone(),
                z: row.z,
                stick_frames,
            })
        })
        .collect::<Result<Vec<_>>>()?;
    write_study_figure(out, &fig_rows)?;
    Ok(())
}
