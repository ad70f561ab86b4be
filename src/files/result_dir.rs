//! Reading back a result directory written by `dynlift percentile --out`, `predict --out` or a
//! study's task directory (`summary.json`, `motion.csv`, `torques.csv`, `ground.csv`, the
//! figures' `.svg`), and a study's output directory (`results.json`), for reports and exports
//! made without solving again.

use crate::error::{Error, Result};
use crate::files::atomic::check_file_name;
use crate::files::motion_csv::{parse_motion_csv, MotionSamples};
use crate::lifting::Task;
use crate::percentile::study::StudyRow;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// A CSV file of numbers with a header line (`true`/`false` read as 1/0).
#[derive(Clone, Debug, PartialEq)]
pub struct CsvTable {
    /// Column labels.
    pub columns: Vec<String>,
    /// Rows, as many values as labels.
    pub rows: Vec<Vec<f64>>,
}

impl CsvTable {
    /// Parse CSV text; `source_name` names it in errors.
    pub fn parse(text: &str, source_name: &str) -> Result<CsvTable> {
        let mut lines = text.lines().filter(|l| !l.trim().is_empty());
        let columns: Vec<String> = lines
            .next()
            .ok_or_else(|| Error::input(source_name, "header", "the file is empty"))?
            .split(',')
            .map(|s| s.trim().to_string())
            .collect();
        let mut rows = Vec::new();
        for (i, line) in lines.enumerate() {
            let row: Vec<f64> = line
                .split(',')
                .map(|v| match v.trim() {
                    "true" => Ok(1.0),
                    "false" => Ok(0.0),
                    v => v.parse::<f64>().map_err(|_| {
                        Error::input(
                            source_name,
                            format!("line {}", i + 2),
                            format!("\"{v}\" is not a number"),
                        )
                    }),
                })
                .collect::<Result<_>>()?;
            if row.len() != columns.len() {
                return Err(Error::input(
                    source_name,
                    format!("line {}", i + 2),
                    format!("{} values for {} columns", row.len(), columns.len()),
                ));
            }
            rows.push(row);
        }
        Ok(CsvTable { columns, rows })
    }

    /// The values of column `name`, if present.
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let k = self.columns.iter().position(|c| c == name)?;
        Some(self.rows.iter().map(|r| r[k]).collect())
    }
}

/// Name of a result directory's summary file.
pub const SUMMARY_FILE: &str = "summary.json";

/// Name of a result directory's motion ([`crate::files::results::format_motion`]).
pub const MOTION_FILE: &str = "motion.csv";

/// Name of a result directory's joint torques and limits
/// ([`crate::files::results::format_torques`]).
pub const TORQUES_FILE: &str = "torques.csv";

/// Name of a result directory's ground reaction and ZMP
/// ([`crate::files::results::format_ground`]).
pub const GROUND_FILE: &str = "ground.csv";

/// A study's table of all tasks as JSON (one [`StudyRow`] per task), in its output directory.
pub const STUDY_RESULTS_JSON: &str = "results.json";

/// The same table as CSV ([`crate::files::results::format_study_csv`]).
pub const STUDY_RESULTS_CSV: &str = "results.csv";

/// A status written as `{"kind": "found", …}` (the other fields kept as written).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StatusKind {
    /// The status word ("feasible", "found", "infeasible_at_upper_bound", …).
    pub kind: String,
    /// The status's other fields (e.g. the blocking family), as written.
    #[serde(flatten)]
    pub details: serde_json::Map<String, serde_json::Value>,
}

/// A strength limit binding over a time span, as written.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LimitSpanRecord {
    /// Joint and direction, e.g. "hip extension".
    pub direction: String,
    /// Start, s.
    pub start_s: f64,
    /// End, s.
    pub end_s: f64,
    /// The span's other fields, as written.
    #[serde(flatten)]
    pub details: serde_json::Map<String, serde_json::Value>,
}

/// The prediction of a result directory: the fields a report reads, typed; every other field
/// of the prediction kept as written (so `summary.json` is the prediction's full record).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PredictionRecord {
    /// Strength z-score of the prediction.
    pub z: f64,
    /// Effort (objective), s.
    pub effort: f64,
    /// dynlift's verdict after its own check.
    pub status: StatusKind,
    /// The solver's own word.
    pub solver_status: String,
    /// Solver backend.
    pub backend: String,
    /// Iterations.
    pub iterations: usize,
    /// Solve time, s.
    pub solve_time_s: f64,
    /// Design variables.
    pub n_vars: usize,
    /// Constraints.
    pub n_cons: usize,
    /// Largest violation per constraint family (family name, violation in the row's unit).
    pub violations: Vec<(String, f64)>,
    /// Strength limits active in the motion.
    pub active_limits: Vec<LimitSpanRecord>,
    /// A strength surface was evaluated outside its valid range.
    pub strength_out_of_range: bool,
    /// The prediction's other fields, as written.
    #[serde(flatten)]
    pub details: serde_json::Map<String, serde_json::Value>,
}

/// One joint's own required z, as written.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct JointZRecord {
    /// Joint name.
    pub joint: String,
    /// Its required z (`None`: not found).
    pub z: Option<f64>,
    /// The record's other fields, as written.
    #[serde(flatten)]
    pub details: serde_json::Map<String, serde_json::Value>,
}

/// The question a prediction answered beside it (a percentile search, a max-weight search),
/// as written; absent fields are `None`/empty.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SearchRecord {
    /// The search method (only a percentile search has one).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub method: Option<String>,
    /// How the search ended.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub status: Option<StatusKind>,
    /// z* (percentile search) or the z asked about (max weight).
    #[serde(default)]
    pub z: Option<f64>,
    /// 100·Φ(z*), %.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub percentile: Option<f64>,
    /// 100·(1 − Φ(z*)), %.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub capable_percent: Option<f64>,
    /// Limits binding at z*.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub limiting: Vec<LimitSpanRecord>,
    /// Each joint's own required z.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub per_joint: Vec<JointZRecord>,
    /// Optimisations run.
    #[serde(default)]
    pub solves: Option<usize>,
    /// Wall time, s.
    #[serde(default)]
    pub time_s: Option<f64>,
    /// The record's other fields, as written.
    #[serde(flatten)]
    pub details: serde_json::Map<String, serde_json::Value>,
}

impl SearchRecord {
    /// Whether this is a percentile search's result.
    pub fn is_percentile_search(&self) -> bool {
        self.method.is_some()
    }
}

/// `summary.json`: the task, its prediction and the question answered, written and read back
/// by this one type.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// The task of the prediction.
    pub task: Task,
    /// The prediction.
    pub prediction: PredictionRecord,
    /// The search the prediction came from (`None` for `predict`).
    pub extra: Option<SearchRecord>,
}

impl Summary {
    /// The summary of a prediction of `task`, from any serialisable prediction and search
    /// result (`crate::lifting::Prediction`, `crate::percentile::PercentileResult`,
    /// `crate::percentile::MaxWeightResult`).
    pub fn new(
        task: &Task,
        prediction: &impl Serialize,
        extra: Option<&impl Serialize>,
    ) -> Result<Summary> {
        let bad = |e: serde_json::Error| Error::Numerical(format!("summary of {}: {e}", task.name));
        let prediction =
            serde_json::from_value(serde_json::to_value(prediction).map_err(bad)?).map_err(bad)?;
        let extra = match extra {
            Some(e) => {
                Some(serde_json::from_value(serde_json::to_value(e).map_err(bad)?).map_err(bad)?)
            }
            None => None,
        };
        Ok(Summary {
            task: task.clone(),
            prediction,
            extra,
        })
    }

    /// Read and check a `summary.json`.
    pub fn read(path: &Path) -> Result<Summary> {
        let name = path.display().to_string();
        let summary: Summary = serde_json::from_str(&read(path)?)
            .map_err(|e| Error::input(&name, "json", e.to_string()))?;
        check_file_name(&name, "task.name", &summary.task.name)?;
        summary.task.validate(&format!("{name}: task"))?;
        Ok(summary)
    }
}

/// Write a prediction's result files into `dir` (created by the caller): the sampled series
/// (`motion.csv`, `torques.csv`, `ground.csv`) and `summary.json`, each through the atomic
/// writer; returns their paths (the figures are drawn beside them by `crate::report`).
pub fn write_result_files(
    dir: &Path,
    summary: &Summary,
    series: &crate::lifting::predict::TimeSeries,
) -> Result<Vec<PathBuf>> {
    let mut files = crate::files::results::write_series(dir, series)?;
    let path = dir.join(SUMMARY_FILE);
    crate::files::atomic::write_json(&path, summary)?;
    files.push(path);
    Ok(files)
}

/// One prediction's result directory, read back.
#[derive(Clone, Debug)]
pub struct ResultDir {
    /// The directory.
    pub dir: PathBuf,
    /// `summary.json`.
    pub summary: Summary,
    /// The task of the prediction (from `summary.json`).
    pub task: Task,
    /// `motion.csv`.
    pub motion: MotionSamples,
    /// `torques.csv`.
    pub torques: CsvTable,
    /// `ground.csv`.
    pub ground: CsvTable,
    /// The figures present (`stick`, `angles`, `grf`, `torques`): file stem and SVG text.
    pub figures: Vec<(String, String)>,
}

/// Stems of a prediction's figures, in the order a report shows them.
pub const PREDICTION_FIGURES: [&str; 4] = ["stick", "angles", "torques", "grf"];

fn read(path: &Path) -> Result<String> {
    std::fs::read_to_string(path).map_err(|e| Error::read(path, e))
}

impl ResultDir {
    /// The result directory a prediction would be written as (`summary`, the sampled series,
    /// the figures' SVG), without writing it: the same text as the files, parsed back, so a
    /// report made from it equals one made from the written directory. `dir` only names it.
    pub fn in_memory(
        dir: &Path,
        summary: Summary,
        series: &crate::lifting::predict::TimeSeries,
        figures: Vec<(String, String)>,
    ) -> Result<ResultDir> {
        use crate::files::results::{format_ground, format_motion, format_torques};
        let name = |f: &str| dir.join(f).display().to_string();
        Ok(ResultDir {
            dir: dir.to_path_buf(),
            task: summary.task.clone(),
            summary,
            motion: parse_motion_csv(&format_motion(series), &name(MOTION_FILE))?,
            torques: CsvTable::parse(&format_torques(series), &name(TORQUES_FILE))?,
            ground: CsvTable::parse(&format_ground(series), &name(GROUND_FILE))?,
            figures: PREDICTION_FIGURES
                .iter()
                .filter_map(|s| figures.iter().find(|(stem, _)| stem == s).cloned())
                .collect(),
        })
    }
}

/// Check that a result directory's `table` (`torques.csv`, `ground.csv`, at `table_path`) has
/// the samples of its motion (`motion.csv`, at `motion_path`): as many rows and the same times
/// (within 1e-9 s; the files are written from one series). Files of different predictions (a
/// copy mixed up, a file a crash cut short) are an input error naming both files, so an export
/// or a report never pairs a motion with another one's torques.
fn check_same_samples(
    motion_path: &Path,
    motion_times_s: &[f64],
    table_path: &Path,
    table: &CsvTable,
) -> Result<()> {
    let name = table_path.display().to_string();
    let time_column = crate::files::results::columns::TIME;
    let times = table.column(time_column).ok_or_else(|| {
        Error::input(
            &name,
            "header",
            format!(
                "no {time_column} column; the header has: {}",
                table.columns.join(", ")
            ),
        )
    })?;
    let span = |t: &[f64]| match (t.first(), t.last()) {
        (Some(a), Some(b)) => format!("{a}–{b} s"),
        _ => "no samples".to_string(),
    };
    if times.len() != motion_times_s.len() {
        return Err(Error::input(
            &name,
            "rows",
            format!(
                "{} rows ({}) but {} has {} ({}): the files are not of one prediction (a copy \
                 mixed up, or a file cut short); write the result directory again",
                times.len(),
                span(&times),
                motion_path.display(),
                motion_times_s.len(),
                span(motion_times_s)
            ),
        ));
    }
    if let Some(i) = (0..times.len()).find(|&i| (times[i] - motion_times_s[i]).abs() > 1e-9) {
        return Err(Error::input(
            &name,
            format!("line {}, {time_column}", i + 2),
            format!(
                "{} s but {} has {} s at that row: the files are not of one prediction; write \
                 the result directory again",
                times[i],
                motion_path.display(),
                motion_times_s[i]
            ),
        ));
    }
    Ok(())
}

/// The largest distance, m, between a feasible prediction's hand at its first (last) sample
/// and the task's `hand_start` (`hand_end`) that a report or an export accepts
/// (`crate::api::check_result_dir_motion`): the hand rows hold within 1e-5 m at a feasible
/// point, so more is another task's motion.
pub const MOTION_HAND_TOLERANCE_M: f64 = 1e-3;

/// Check that a result directory's `motion.csv` (at `motion_path`) spans the lift's duration
/// of its `summary.json`'s task (at `summary_path`): a `summary.json` of another task beside
/// the motion (a copy mixed up) is an input error naming both files. (That its hands are the
/// task's needs the subject's model: `crate::api::check_result_dir_motion`.)
fn check_motion_of_task(
    summary_path: &Path,
    summary: &Summary,
    motion_path: &Path,
    motion: &MotionSamples,
) -> Result<()> {
    let name = summary_path.display().to_string();
    let task = &summary.task;
    let again = "the files are not of one prediction (a copy mixed up?); write the result \
                 directory again";
    let (Some(&t0), Some(&t1)) = (motion.time_s.first(), motion.time_s.last()) else {
        return Ok(());
    };
    let duration = task.lift.duration_s;
    if t0.abs() > 1e-9 || (t1 - duration).abs() > 1e-9 * duration.max(1.0) {
        return Err(Error::input(
            &name,
            "task.lift.duration_s",
            format!(
                "{duration} s but {} spans {t0}–{t1} s: {again}",
                motion_path.display()
            ),
        ));
    }
    Ok(())
}

/// Read a prediction's result directory (its `torques.csv` and `ground.csv` checked to hold
/// the samples of its `motion.csv`, and its motion checked to span its summary's task's
/// duration).
pub fn read_result_dir(dir: &Path) -> Result<ResultDir> {
    // Say what was given instead of the operating system's "Not a directory" on
    // `FILE/summary.json`, or "No such file" on a study's `summary.json`.
    let not_result_dir = |why: &str| {
        Error::input(
            dir.display().to_string(),
            "result directory",
            format!("{why}; give a result directory (from `percentile --out`, `predict --out` or a study's task directory, with {SUMMARY_FILE})"),
        )
    };
    if dir.is_file() {
        return Err(not_result_dir("is a file, not a directory"));
    }
    if is_study_dir(dir) && !dir.join(SUMMARY_FILE).exists() {
        return Err(not_result_dir(
            "is a study's output directory (it has results.json), not one task's result",
        ));
    }
    let summary = Summary::read(&dir.join(SUMMARY_FILE))?;
    let task = summary.task.clone();
    let mp = dir.join(MOTION_FILE);
    let motion = parse_motion_csv(&read(&mp)?, &mp.display().to_string())?;
    let table = |file: &str| {
        let p = dir.join(file);
        CsvTable::parse(&read(&p)?, &p.display().to_string())
    };
    let (torques, ground) = (table(TORQUES_FILE)?, table(GROUND_FILE)?);
    for (file, t) in [(TORQUES_FILE, &torques), (GROUND_FILE, &ground)] {
        check_same_samples(&mp, &motion.time_s, &dir.join(file), t)?;
    }
    check_motion_of_task(&dir.join(SUMMARY_FILE), &summary, &mp, &motion)?;
    let figures = PREDICTION_FIGURES
        .iter()
        .filter_map(|s| {
            std::fs::read_to_string(dir.join(format!("{s}.svg")))
                .ok()
                .map(|t| (s.to_string(), t))
        })
        .collect();
    Ok(ResultDir {
        dir: dir.to_path_buf(),
        summary,
        task,
        motion,
        torques,
        ground,
        figures,
    })
}

/// A study's output directory, read back.
#[derive(Clone, Debug)]
pub struct StudyDir {
    /// The directory.
    pub dir: PathBuf,
    /// `results.json`: one row per task.
    pub rows: Vec<StudyRow>,
    /// Study figures present (`study_z`, `study_sticks`): stem and SVG text.
    pub figures: Vec<(String, String)>,
    /// Each row's task directory, read back (`None` when the row has no prediction, e.g. a
    /// failed search, and its directory holds no result files).
    pub tasks: Vec<Option<ResultDir>>,
}

/// Whether `dir` is a study's output directory (it has `results.json`).
pub fn is_study_dir(dir: &Path) -> bool {
    dir.join(STUDY_RESULTS_JSON).is_file()
}

/// The files of a prediction's result directory that a study writes for a task with a motion
/// (`summary.json`, the three CSV files, the figures' SVG), and that a study removes when the
/// task has no motion any more.
pub fn result_file_names() -> Vec<String> {
    [SUMMARY_FILE, MOTION_FILE, TORQUES_FILE, GROUND_FILE]
        .iter()
        .map(|f| f.to_string())
        .chain(PREDICTION_FIGURES.iter().map(|s| format!("{s}.svg")))
        .collect()
}

/// Remove the result files ([`result_file_names`]) present in `dir`: a study's task whose
/// search now gives no motion must not keep an earlier run's motion beside its new row (a
/// report or the study figure would show it as this row's).
pub fn remove_result_files(dir: &Path) -> Result<()> {
    for name in result_file_names() {
        let p = dir.join(name);
        match std::fs::remove_file(&p) {
            Ok(()) => {}
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
            Err(e) => return Err(Error::io(&p, e)),
        }
    }
    Ok(())
}

/// The task directory of a study's row (`results.json` at `results`), read back and checked
/// to be that row's: `None` when the row has no answer and the directory holds no result
/// files (a failed search writes none). A directory that disagrees with its row is an input
/// error naming the file at fault, never a row silently shown without its motion or with
/// another one's: result files missing or unreadable, a `summary.json` of another task, or
/// one whose z* is not the row's (left by an earlier run).
fn read_study_task(results: &Path, dir: &Path, row: &StudyRow) -> Result<Option<ResultDir>> {
    let source = results.display().to_string();
    check_file_name(&source, "task", &row.task)?;
    let tdir = dir.join(&row.task);
    let again = "run `dynlift study` again into this directory to recompute it";
    let summary = tdir.join(SUMMARY_FILE);
    let any_file = result_file_names().iter().any(|f| tdir.join(f).exists());
    if !any_file {
        if row.status.has_answer() {
            return Err(Error::input(
                summary.display().to_string(),
                "file",
                format!(
                    "missing, but {source} gives task {} an answer ({}, z* = {}): its result \
                     files are gone; {again}",
                    row.task,
                    row.status,
                    row.z.map_or("none".to_string(), |z| format!("{z:.3}"))
                ),
            ));
        }
        return Ok(None);
    }
    let r = read_result_dir(&tdir)?;
    let name = summary.display().to_string();
    if r.task.name != row.task {
        return Err(Error::input(
            &name,
            "task.name",
            format!(
                "{:?} is another task's result: {source} has it as task {:?}; {again}",
                r.task.name, row.task
            ),
        ));
    }
    let z = r.summary.extra.as_ref().and_then(|e| e.z);
    if z != row.z {
        let show = |z: Option<f64>| z.map_or("none".to_string(), |z| format!("{z}"));
        return Err(Error::input(
            &name,
            "extra.z",
            format!(
                "z* = {} but {source} has z* = {} ({}) for task {}: the files are not of this \
                 row (left by an earlier run?); {again}",
                show(z),
                show(row.z),
                row.status,
                row.task
            ),
        ));
    }
    Ok(Some(r))
}

/// Read a study's output directory: its rows and figures, and each row's task directory
/// (checked to be that row's, see [`StudyDir::tasks`]).
pub fn read_study_dir(dir: &Path) -> Result<StudyDir> {
    let rp = dir.join(STUDY_RESULTS_JSON);
    let rows: Vec<StudyRow> = serde_json::from_str(&read(&rp)?)
        .map_err(|e| Error::input(rp.display().to_string(), "json", e.to_string()))?;
    let figures = ["study_z", "study_sticks"]
        .iter()
        .filter_map(|s| {
            std::fs::read_to_string(dir.join(format!("{s}.svg")))
                .ok()
                .map(|t| (s.to_string(), t))
        })
        .collect();
    let tasks = rows
        .iter()
        .map(|r| read_study_task(&rp, dir, r))
        .collect::<Result<_>>()?;
    Ok(StudyDir {
        dir: dir.to_path_buf(),
        rows,
        figures,
        tasks,
    })
}
