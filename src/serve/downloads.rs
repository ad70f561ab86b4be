//! The page's downloads: the task as a TOML file (`dynlift … TASK.toml` reads it back) and
//! the HTML report `dynlift report TASK.toml` writes, made in memory.

use crate::error::{Error, Result};
use crate::files::result_dir::{ResultDir, Summary};
use crate::lifting::formulation::problem_for_task;
use crate::lifting::predict::time_series;
use crate::lifting::{Goal, Task};
use crate::percentile::{find_percentile, Method, SearchSettings};
use crate::report::figures::prediction_figures_svg;
use crate::report::html::{prediction_html, PredictionReport};
use crate::strength::StrengthDb;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// A task to download as a file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TaskFileRequest {
    /// The task (checked).
    pub task: Task,
}

/// A task to report on (`dynlift report TASK.toml`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReportRequest {
    /// The task (checked).
    pub task: Task,
}

/// The task as TOML text, checked to read back as the same task.
pub fn task_toml(task: &Task) -> Result<String> {
    let text = toml::to_string(task)
        .map_err(|e| Error::Numerical(format!("writing the task as TOML: {e}")))?;
    let back = Task::from_toml_str(&text, "task TOML")?;
    if &back != task {
        return Err(Error::Numerical(
            "the task's TOML does not read back as the same task".to_string(),
        ));
    }
    Ok(format!(
        "# dynlift task, written by `dynlift serve`; run e.g. `dynlift percentile {}.toml`\n{text}",
        task.name
    ))
}

/// The HTML report of a task, as `dynlift report TASK.toml` writes it: the default percentile
/// search with each joint's own z, its motion's figures, and the percent capable of women and
/// men of the subject's age group.
pub fn task_report(task: &Task) -> Result<String> {
    let mut settings = SearchSettings::for_task(task, Method::default())?;
    settings.per_joint = true;
    let r = find_percentile(task, &settings)?;
    let Some(p) = &r.prediction else {
        return Err(Error::input(
            "task",
            "lift",
            format!(
                "the percentile search gave no motion to report (status: {})",
                serde_json::to_string(&r.status).unwrap_or_default()
            ),
        ));
    };
    let problem = problem_for_task(task, Goal::Effort { z: p.z })?;
    let n = (problem.n_points() - 1) * 4 + 1;
    let static_db = StrengthDb::builtin("static-male").ok();
    let series = time_series(&problem, &p.x, n, static_db.as_ref())?;
    let title = crate::report::figures::figure_title(&task.name, p.z, r.z);
    let body = crate::dynamics::body_series::body_series(&problem.model, &series.q);
    let figures =
        prediction_figures_svg(&series, &body, &p.active_limits, task.box_.depth_m, &title)?;
    let name = format!("{}.toml", task.name);
    let result = ResultDir::in_memory(
        Path::new(&name),
        Summary::new(task, p, Some(&r))?,
        &series,
        figures,
    )?;
    let mut report = PredictionReport::from_result_dir(&result, &body)?;
    report.capable = Some(crate::api::capable(&crate::api::CapableRequest {
        task: task.clone(),
        all: false,
        workforce: None,
        per_joint: true,
    })?);
    prediction_html(&report)
}
