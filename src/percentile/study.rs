//! A study: the percentile search on many tasks, in parallel, with one summary row per task,
//! and the engine around it: reading a directory of task files (every broken file reported,
//! duplicate names refused), the cache key of a task's inputs, reusing a finished task's row
//! (resume), and the exclusive lock of an output directory. The study of a directory with its
//! result files (`dynlift study`) is `crate::api::study_dir`, built on these pieces.

use super::{find_percentile, Method, PercentileResult, SearchSettings, SearchStatus};
use crate::error::{Error, Result};
use crate::lifting::Task;
use crate::strength::percentile_from_z;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

/// How a study row ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RowStatus {
    /// z* found inside the search range.
    Found,
    /// Feasible already at the search's lower bound.
    FeasibleAtLowerBound,
    /// No percentile up to the search's upper bound makes the lift possible (a failed row).
    InfeasibleAtUpperBound,
    /// The search could not decide.
    Failed,
    /// The task could not be run or its results not written (see the row's `error`).
    Error,
}

impl RowStatus {
    /// The name written in `results.csv` and `results.json`.
    pub fn name(self) -> &'static str {
        match self {
            RowStatus::Found => "found",
            RowStatus::FeasibleAtLowerBound => "feasible_at_lower_bound",
            RowStatus::InfeasibleAtUpperBound => "infeasible_at_upper_bound",
            RowStatus::Failed => "failed",
            RowStatus::Error => "error",
        }
    }

    /// Whether the row has a strength percentile (found, or feasible at the lower bound).
    pub fn has_answer(self) -> bool {
        matches!(self, RowStatus::Found | RowStatus::FeasibleAtLowerBound)
    }
}

impl std::fmt::Display for RowStatus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// One task's line of the study table.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct StudyRow {
    /// Task name.
    pub task: String,
    /// Box weight, N.
    pub box_weight_n: f64,
    /// Lift duration, s.
    pub duration_s: f64,
    /// Hand start (z, y) and end (z, y), m.
    pub hands_m: [f64; 4],
    /// How the row ended.
    pub status: RowStatus,
    /// z*.
    pub z: Option<f64>,
    /// 100·Φ(z*), %.
    pub percentile: Option<f64>,
    /// 100·(1 − Φ(z*)), %.
    pub capable_percent: Option<f64>,
    /// The strength limit binding longest at z* (e.g. "hip extension"), or "none"; for an
    /// infeasible task, the blocking constraint family.
    pub limiting: String,
    /// Optimisations run.
    pub solves: usize,
    /// Wall time, ms.
    pub time_ms: f64,
    /// Error message when the task could not be run.
    pub error: Option<String>,
}

impl StudyRow {
    /// The row of a finished search.
    pub fn from_result(task: &Task, r: &PercentileResult) -> StudyRow {
        let status = match &r.status {
            SearchStatus::Found => RowStatus::Found,
            SearchStatus::FeasibleAtLowerBound => RowStatus::FeasibleAtLowerBound,
            SearchStatus::InfeasibleAtUpperBound { .. } => RowStatus::InfeasibleAtUpperBound,
            SearchStatus::Failed { .. } => RowStatus::Failed,
        };
        let limiting = match &r.status {
            SearchStatus::InfeasibleAtUpperBound { blocking, .. } => blocking.name().to_string(),
            _ => longest_limit(r),
        };
        let error = match &r.status {
            SearchStatus::Failed { reason } => Some(reason.clone()),
            SearchStatus::InfeasibleAtUpperBound { .. } => Some(
                "no strength percentile up to the search bound makes this lift possible".into(),
            ),
            _ => None,
        };
        StudyRow {
            task: task.name.clone(),
            box_weight_n: task.box_.weight_n,
            duration_s: task.lift.duration_s,
            hands_m: [
                task.lift.hand_start.z_m,
                task.lift.hand_start.y_m,
                task.lift.hand_end.z_m,
                task.lift.hand_end.y_m,
            ],
            status,
            z: r.z,
            percentile: r.percentile,
            capable_percent: r.capable_percent,
            limiting,
            solves: r.solves,
            time_ms: r.time_s * 1e3,
            error,
        }
    }

    /// The row of a task that could not be run: `name` is the task's (or its file's) name;
    /// without a task, its numbers are 0.
    pub fn error_row(name: &str, task: Option<&Task>, message: String) -> StudyRow {
        StudyRow {
            task: name.to_string(),
            box_weight_n: task.map_or(0.0, |t| t.box_.weight_n),
            duration_s: task.map_or(0.0, |t| t.lift.duration_s),
            hands_m: task.map_or([0.0; 4], |t| {
                [
                    t.lift.hand_start.z_m,
                    t.lift.hand_start.y_m,
                    t.lift.hand_end.z_m,
                    t.lift.hand_end.y_m,
                ]
            }),
            status: RowStatus::Error,
            z: None,
            percentile: None,
            capable_percent: None,
            limiting: String::new(),
            solves: 0,
            time_ms: 0.0,
            error: Some(message),
        }
    }

    /// Recompute the fields derived from z* exactly as a fresh search does (so a reused row
    /// equals a fresh one to the bit).
    pub fn recompute_derived(&mut self) {
        self.percentile = self.z.map(percentile_from_z);
        self.capable_percent = self.z.map(|z| 100.0 - percentile_from_z(z));
    }
}

/// The active limit with the longest total span at z*.
fn longest_limit(r: &PercentileResult) -> String {
    let mut totals: Vec<(String, f64)> = Vec::new();
    for a in &r.limiting {
        let d = a.end_s - a.start_s;
        match totals.iter_mut().find(|(n, _)| *n == a.direction) {
            Some(t) => t.1 += d,
            None => totals.push((a.direction.clone(), d)),
        }
    }
    totals
        .into_iter()
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .map_or_else(|| "none".to_string(), |t| t.0)
}

/// Run the percentile search on each task in parallel on `jobs` threads (0 = all cores),
/// calling `done(index, row, result)` as soon as each task finishes (from a worker thread, so a
/// caller can save it at once). Results keep the input order.
pub fn run_study<F>(
    tasks: &[Task],
    settings: &(dyn Fn(&Task) -> crate::Result<SearchSettings> + Sync),
    jobs: usize,
    done: F,
) -> crate::Result<Vec<(StudyRow, Option<PercentileResult>)>>
where
    F: Fn(usize, &StudyRow, Option<&PercentileResult>) + Sync,
{
    let rows = run_study_until(tasks, settings, jobs, None, |i, row, r| {
        done(i, row, r);
        false
    })?;
    Ok(rows.into_iter().flatten().collect())
}

/// A finished task of a study: its row, and the search's result when the task could be run.
pub type FinishedTask = (StudyRow, Option<PercentileResult>);

/// [`run_study`] that can stop early: `done` returns true to stop the study (e.g. at the first
/// failure); tasks not started by then are `None`. `stop` may be shared with the caller.
pub fn run_study_until<F>(
    tasks: &[Task],
    settings: &(dyn Fn(&Task) -> crate::Result<SearchSettings> + Sync),
    jobs: usize,
    stop: Option<&AtomicBool>,
    done: F,
) -> crate::Result<Vec<Option<FinishedTask>>>
where
    F: Fn(usize, &StudyRow, Option<&PercentileResult>) -> bool + Sync,
{
    let own_stop = AtomicBool::new(false);
    let stop = stop.unwrap_or(&own_stop);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .build()
        .map_err(|e| crate::Error::Numerical(format!("cannot start the worker threads: {e}")))?;
    // Each worker thread takes the next task not yet started (a shared counter), so no worker waits
    // while a task is left: rayon's split of the task list gave each thread a run of
    // consecutive tasks, and at the end one thread could have two tasks left while the other
    // had none (#14). The searches' own parallel starts still share the pool's threads.
    let next = AtomicUsize::new(0);
    let slots: Vec<std::sync::Mutex<Option<FinishedTask>>> =
        tasks.iter().map(|_| std::sync::Mutex::new(None)).collect();
    let run_one = |index: usize| {
        let task = &tasks[index];
        let outcome = settings(task).and_then(|s| find_percentile(task, &s));
        let (row, result) = match outcome {
            Ok(r) => (StudyRow::from_result(task, &r), Some(r)),
            Err(e) => (
                StudyRow::error_row(&task.name, Some(task), e.to_string()),
                None,
            ),
        };
        if done(index, &row, result.as_ref()) {
            stop.store(true, Ordering::SeqCst);
        }
        if let Ok(mut slot) = slots[index].lock() {
            *slot = Some((row, result));
        }
    };
    // One loop per pool thread (a broadcast, so a thread waiting inside a search's own
    // parallel starts cannot take up another worker's loop).
    pool.broadcast(|_| loop {
        if stop.load(Ordering::SeqCst) {
            break;
        }
        let index = next.fetch_add(1, Ordering::SeqCst);
        if index >= tasks.len() {
            break;
        }
        run_one(index);
    });
    let rows = slots
        .into_iter()
        .map(|s| s.into_inner().unwrap_or_else(|p| p.into_inner()))
        .collect();
    Ok(rows)
}

/// The number of worker threads for `tasks` tasks when `requested` were asked for (0 = one
/// per core): never more than the tasks; a warning when more than the cores.
pub fn worker_threads(requested: usize, tasks: usize) -> (usize, Option<String>) {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let wanted = if requested == 0 { cores } else { requested };
    let jobs = wanted.clamp(1, tasks.max(1));
    let warning = (requested > cores).then(|| {
        format!(
            "--jobs {requested} is more than the {cores} cores of this machine; the tasks will share them"
        )
    });
    (jobs, warning)
}

/// One task file of a study, read and checked.
#[derive(Clone, Debug)]
pub struct StudyTask {
    /// The file.
    pub file: PathBuf,
    /// The task.
    pub task: Task,
    /// The cache key of its inputs ([`cache_key`]).
    pub key: String,
}

/// A task file of a study that could not be read.
#[derive(Debug)]
pub struct BrokenTask {
    /// The file.
    pub file: PathBuf,
    /// The name its row gets (the file stem).
    pub name: String,
    /// Why.
    pub error: Error,
}

/// Every task file (`*.toml`) of a study directory, sorted by name, with `database` (if
/// given) replacing each task's strength database. A file that cannot be read or checked is
/// returned as [`BrokenTask`], so the study goes on without it; two files with the same task
/// name are refused, naming both.
pub fn read_study_tasks(
    dir: &Path,
    method: Method,
    database: Option<&str>,
) -> Result<(Vec<StudyTask>, Vec<BrokenTask>)> {
    let entries = std::fs::read_dir(dir).map_err(|e| Error::read(dir, e))?;
    let mut files: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    if files.is_empty() {
        return Err(Error::input(
            dir.display().to_string(),
            "*.toml",
            "no task files in this directory",
        ));
    }
    let mut tasks: Vec<StudyTask> = Vec::new();
    let mut broken = Vec::new();
    for file in files {
        let read = (|| -> Result<StudyTask> {
            let mut task = Task::from_file(&file)?;
            if let Some(db) = database {
                task.strength.database = db.to_string();
            }
            let text = std::fs::read(&file).map_err(|e| Error::read(&file, e))?;
            let key = cache_key(&text, method, &task.strength.database);
            Ok(StudyTask {
                file: file.clone(),
                task,
                key,
            })
        })();
        match read {
            Ok(t) => {
                if let Some(first) = tasks.iter().find(|o| o.task.name == t.task.name) {
                    return Err(Error::input(
                        t.file.display().to_string(),
                        "name",
                        format!(
                            "the task name {:?} is also the name of {}; each task of a study needs its own name (its result directory)",
                            t.task.name,
                            first.file.display()
                        ),
                    ));
                }
                tasks.push(t);
            }
            Err(error) => broken.push(BrokenTask {
                name: file
                    .file_stem()
                    .map_or_else(|| "task".into(), |s| s.to_string_lossy().into_owned()),
                file,
                error,
            }),
        }
    }
    Ok((tasks, broken))
}

include!("fnv1a.rs");

/// FNV-1a, 64 bit, of `parts`, each followed by a 0xff byte (so the parts' bounds count): the
/// cache key of a task's inputs.
fn fnv1a(parts: &[&[u8]]) -> u64 {
    parts
        .iter()
        .fold(FNV1A_OFFSET, |h, p| fnv1a_eat(fnv1a_eat(h, p), &[0xff]))
}

/// The cache key of a task: its file's bytes, dynlift's version and source hash (build.rs), the
/// search method and the strength database, hashed.
pub fn cache_key(task_file: &[u8], method: Method, database: &str) -> String {
    let key = fnv1a(&[
        task_file,
        env!("CARGO_PKG_VERSION").as_bytes(),
        env!("DYNLIFT_SOURCE_HASH").as_bytes(),
        method.name().as_bytes(),
        database.as_bytes(),
    ]);
    format!("{key:016x}")
}

/// The name of a task's cache entry in its result directory.
pub const CACHE_FILE: &str = "result.json";

/// A task's cache entry: the key of the inputs, the row they gave, and the files written
/// beside it.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct CachedRow {
    /// [`cache_key`] of the inputs.
    pub key: String,
    /// The row.
    pub row: StudyRow,
    /// The task's result files (names in its directory) and their sizes, bytes: the entry is
    /// reused only while every one is there at its size (a study writes without an fsync per
    /// file, so a power cut may truncate one: [`crate::files::atomic::set_fsync`]).
    #[serde(default)]
    pub files: Vec<CachedFile>,
}

/// One result file of a cached task.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct CachedFile {
    /// File name in the task's directory.
    pub name: String,
    /// Size, bytes.
    pub bytes: u64,
}

impl CachedFile {
    /// The entries of `files` (paths in `task_dir`) as they are on the disk now.
    pub fn list(task_dir: &Path, files: &[PathBuf]) -> Result<Vec<CachedFile>> {
        files
            .iter()
            .map(|f| {
                let bytes = std::fs::metadata(f).map_err(|e| Error::read(f, e))?.len();
                let name = f.strip_prefix(task_dir).unwrap_or(f);
                Ok(CachedFile {
                    name: name.to_string_lossy().into_owned(),
                    bytes,
                })
            })
            .collect()
    }

    /// Whether this file is in `task_dir` at its recorded size.
    fn present(&self, task_dir: &Path) -> bool {
        std::fs::metadata(task_dir.join(&self.name)).is_ok_and(|m| m.len() == self.bytes)
    }
}

/// The row cached in `task_dir` for inputs of key `key`, if there is one and every file it
/// lists is there at its size: its derived fields are recomputed, so it equals a fresh run's
/// row to the bit. An entry that lists no files (its search gave no motion) is not reused while
/// any of `result_files` is in `task_dir`: an earlier run's, left by a dynlift that did not
/// remove them, which the task's new run removes.
pub fn reuse_cached(task_dir: &Path, key: &str, result_files: &[String]) -> Option<StudyRow> {
    let text = std::fs::read_to_string(task_dir.join(CACHE_FILE)).ok()?;
    let cached: CachedRow = serde_json::from_str(&text).ok()?;
    let complete = cached.files.iter().all(|f| f.present(task_dir));
    let stale = cached.files.is_empty() && result_files.iter().any(|f| task_dir.join(f).exists());
    (complete && !stale && cached.key == key && cached.row.status != RowStatus::Error).then(|| {
        let mut row = cached.row;
        row.recompute_derived();
        row
    })
}

/// The name of the lock file in an output directory.
pub const LOCK_FILE: &str = ".dynlift.lock";

/// A process's start time (clock ticks after boot, field 22 of `/proc/PID/stat`), if it is
/// alive and the system has `/proc`.
pub fn process_start_time(pid: u32) -> Option<u64> {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    // The command name (field 2) is in parentheses and may hold spaces: count after it.
    let after = &stat[stat.rfind(')')? + 1..];
    after.split_whitespace().nth(19)?.parse().ok()
}

/// An exclusive claim on an output directory, so two dynlift processes never write the same
/// files. The lock file holds the owner's process id and start time; a lock whose process no
/// longer exists, or whose pid now belongs to another process (started at another time), is
/// taken over. Released when dropped.
#[derive(Debug)]
pub struct OutputLock {
    path: PathBuf,
}

impl OutputLock {
    /// Claim `dir` (which must exist).
    pub fn acquire(dir: &Path) -> Result<OutputLock> {
        let path = dir.join(LOCK_FILE);
        let me = std::process::id();
        let content = match process_start_time(me) {
            Some(t) => format!("{me} {t}"),
            None => format!("{me}"),
        };
        for _ in 0..2 {
            match std::fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(&path)
            {
                Ok(mut f) => {
                    use std::io::Write as _;
                    f.write_all(content.as_bytes())
                        .map_err(|e| Error::io(&path, e))?;
                    return Ok(OutputLock { path });
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                    let owner = std::fs::read_to_string(&path).unwrap_or_default();
                    if let Some(pid) = lock_owner_alive(&owner) {
                        return Err(Error::input(
                            dir.display().to_string(),
                            "--out",
                            format!("another dynlift process (pid {pid}) is writing to this directory; wait for it, or use another --out"),
                        ));
                    }
                    // Stale: its owner is gone.
                    let _ = std::fs::remove_file(&path);
                }
                Err(e) => return Err(Error::io(&path, e)),
            }
        }
        Err(Error::Numerical(format!("cannot lock {}", dir.display())))
    }
}

/// The pid of a lock's owner if that process is still the one that wrote it.
fn lock_owner_alive(content: &str) -> Option<u32> {
    let mut parts = content.split_whitespace();
    let pid: u32 = parts.next()?.parse().ok()?;
    let written_start: Option<u64> = parts.next().and_then(|s| s.parse().ok());
    match (written_start, process_start_time(pid)) {
        (Some(w), Some(now)) => (w == now).then_some(pid),
        (Some(_), None) => None,
        // An old lock without a start time: alive if the pid exists.
        (None, _) => Path::new(&format!("/proc/{pid}")).exists().then_some(pid),
    }
}

impl Drop for OutputLock {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.path);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn own_start_time_is_read_and_a_reused_pid_is_not_alive() {
        let me = std::process::id();
        let Some(t) = process_start_time(me) else {
            return; // no /proc on this system
        };
        assert_eq!(lock_owner_alive(&format!("{me} {t}")), Some(me));
        assert_eq!(lock_owner_alive(&format!("{me} {}", t + 1)), None);
        assert_eq!(lock_owner_alive("4000000000 1"), None);
    }

    #[test]
    fn fnv1a_matches_the_published_test_vectors() {
        // FNV-1a 64 of "" and "a" (the reference implementation's test suite).
        assert_eq!(fnv1a_eat(FNV1A_OFFSET, b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a_eat(FNV1A_OFFSET, b"a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(fnv1a(&[b"a"]), fnv1a_eat(FNV1A_OFFSET, b"a\xff"));
        assert_ne!(fnv1a(&[b"ab", b""]), fnv1a(&[b"a", b"b"]));
    }

    #[test]
    fn jobs_are_capped_at_the_task_count() {
        assert_eq!(worker_threads(100_000, 3).0, 3);
        assert!(worker_threads(100_000, 3).1.is_some());
        assert_eq!(worker_threads(1, 3), (1, None));
        assert!(worker_threads(0, 2).0 <= 2);
    }
}
