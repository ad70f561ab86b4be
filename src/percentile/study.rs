//! A study: the percentile search on many tasks, in parallel, with one summary row per task.
//! Reading directories, caching and progress display belong to the caller (the CLI).

use super::{find_percentile, PercentileResult, SearchSettings, SearchStatus};
use crate::lifting::Task;
use rayon::prelude::*;
use serde::Serialize;

/// One task's line of the study table.
#[derive(Clone, Debug, Serialize, serde::Deserialize, PartialEq)]
pub struct StudyRow {
    /// Task name.
    pub task: String,
    /// Box weight, N.
    pub box_weight_n: f64,
    /// Lift duration, s.
    pub duration_s: f64,
    /// Hand start (z, y) and end (z, y), m.
    pub hands_m: [f64; 4],
    /// "found", "feasible_at_lower_bound", "infeasible_at_upper_bound", "failed" or "error".
    pub status: String,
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
            SearchStatus::Found => "found",
            SearchStatus::FeasibleAtLowerBound => "feasible_at_lower_bound",
            SearchStatus::InfeasibleAtUpperBound { .. } => "infeasible_at_upper_bound",
            SearchStatus::Failed { .. } => "failed",
        };
        let limiting = match &r.status {
            SearchStatus::InfeasibleAtUpperBound { blocking, .. } => blocking.name().to_string(),
            _ => longest_limit(r),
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
            status: status.to_string(),
            z: r.z,
            percentile: r.percentile,
            capable_percent: r.capable_percent,
            limiting,
            solves: r.solves,
            time_ms: r.time_s * 1e3,
            error: None,
        }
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
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .build()
        .map_err(|e| crate::Error::Numerical(format!("cannot start the worker threads: {e}")))?;
    let rows = pool.install(|| {
        tasks
            .par_iter()
            .enumerate()
            .map(|(index, task)| {
                let outcome = settings(task).and_then(|s| find_percentile(task, &s));
                let (row, result) = match outcome {
                    Ok(r) => (StudyRow::from_result(task, &r), Some(r)),
                    Err(e) => (
                        StudyRow {
                            task: task.name.clone(),
                            box_weight_n: task.box_.weight_n,
                            duration_s: task.lift.duration_s,
                            hands_m: [0.0; 4],
                            status: "error".into(),
                            z: None,
                            percentile: None,
                            capable_percent: None,
                            limiting: String::new(),
                            solves: 0,
                            time_ms: 0.0,
                            error: Some(e.to_string()),
                        },
                        None,
                    ),
                };
                done(index, &row, result.as_ref());
                (row, result)
            })
            .collect()
    });
    Ok(rows)
}
