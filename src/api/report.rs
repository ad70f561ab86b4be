//! The HTML report of a task (`dynlift report TASK.toml`, `/api/report`): the default
//! percentile search with each joint's own z, its motion sampled and drawn, and the percent
//! capable of the subject's age group; made in memory (nothing written) unless the caller
//! writes the result directory itself.

use crate::dynamics::body_series::{body_series, BodySeries};
use crate::error::{Error, Result};
use crate::files::motion_csv::MotionSamples;
use crate::files::result_dir::{
    write_result_files, ResultDir, StudyDir, Summary, MOTION_FILE, MOTION_HAND_TOLERANCE_M,
    SUMMARY_FILE,
};
use crate::lifting::formulation::problem_for_task;
use crate::lifting::predict::{time_series, TimeSeries};
use crate::lifting::{Goal, Prediction, Task};
use crate::model::Model;
use crate::niosh::task::task_niosh;
use crate::percentile::{find_percentile, Method, PercentileResult, SearchSettings};
use crate::report::figures::{figure_title, prediction_figures_svg, write_prediction_figures};
use crate::report::html::{prediction_html, study_html, PredictionReport, StudyReport};
use crate::strength::StrengthDb;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// A task to report on (`dynlift report TASK.toml`, `/api/report`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReportRequest {
    /// The task (checked).
    pub task: Task,
}

/// The search a task's report shows: `dynlift percentile`'s default, with each joint's own z
/// (so the report and `percentile` show one z).
pub fn report_search(task: &Task) -> Result<PercentileResult> {
    let mut settings = SearchSettings::for_task(task, Method::default())?;
    settings.per_joint = true;
    find_percentile(task, &settings)
}

/// The sampled series of a prediction (4 samples per grid interval, with the static-male
/// limits beside the dynamic ones) and its model: what a result directory holds and its
/// figures draw.
pub fn prediction_series(task: &Task, p: &Prediction) -> Result<(Model, TimeSeries)> {
    let problem = problem_for_task(task, Goal::Effort { z: p.z })?;
    let n = (problem.n_points() - 1) * 4 + 1;
    let static_db = StrengthDb::builtin("static-male").ok();
    let series = time_series(&problem, &p.x, n, static_db.as_ref())?;
    Ok((problem.model.clone(), series))
}

/// The body of `task`'s subject at each sample of a motion read back (a result directory's
/// `motion.csv`).
pub fn motion_body(task: &Task, motion: &MotionSamples) -> Result<BodySeries> {
    let model = Model::new(&task.subject)?;
    let q: Vec<_> = motion.states.iter().map(|s| s.q).collect();
    Ok(body_series(&model, &q))
}

/// The body drawn at each motion sample of a result directory.
pub fn result_dir_body(r: &ResultDir) -> Result<BodySeries> {
    motion_body(&r.task, &r.motion)
}

/// Write a prediction's result directory into `dir` (created by the caller): the sampled
/// series ([`prediction_series`]), `summary.json` (the task, the prediction and `extra`, the
/// question it answered: a percentile or max-weight search) and the figures; returns the files
/// written and the series. `dynlift predict/percentile/max-weight --out`, `report --out` and
/// every task of a study write through this one function.
pub fn write_prediction_dir(
    dir: &Path,
    task: &Task,
    p: &Prediction,
    extra: Option<&impl Serialize>,
) -> Result<(Vec<PathBuf>, TimeSeries)> {
    let (model, series) = prediction_series(task, p)?;
    let summary = Summary::new(task, p, extra)?;
    let mut files = write_result_files(dir, &summary, &series)?;
    files.extend(write_prediction_figures(
        dir,
        &series,
        &body_series(&model, &series.q),
        &p.active_limits,
        crate::report::HeldBox::of(&task.box_),
        &figure_title(&task.name, p.z, summary.extra.as_ref().and_then(|e| e.z)),
    )?);
    Ok((files, series))
}

/// The result directory of a search's motion, made in memory (nothing is written): the
/// summary, the series and the figures as SVG. `source` names the task in the report. An
/// error when the search gave no motion.
pub fn result_dir_in_memory(source: &Path, task: &Task, r: &PercentileResult) -> Result<ResultDir> {
    let Some(p) = &r.prediction else {
        return Err(Error::input(
            source.display().to_string(),
            "lift",
            format!(
                "the percentile search gave no motion to report (status: {})",
                serde_json::to_string(&r.status).unwrap_or_default()
            ),
        ));
    };
    let (model, series) = prediction_series(task, p)?;
    let figures = prediction_figures_svg(
        &series,
        &body_series(&model, &series.q),
        &p.active_limits,
        crate::report::HeldBox::of(&task.box_),
        &figure_title(&task.name, p.z, r.z),
    )?;
    ResultDir::in_memory(source, Summary::new(task, p, Some(r))?, &series, figures)
}

/// The HTML report of `task`'s result directory (read back or made in memory), with the
/// percent capable of women and men of the subject's age group, as `dynlift capable`.
pub fn report_html(task: &Task, result: &ResultDir) -> Result<String> {
    let mut report = prediction_report(result)?;
    report.capable = Some(crate::api::capable(&crate::api::CapableRequest {
        task: task.clone(),
        all: false,
        workforce: None,
        per_joint: true,
    })?);
    prediction_html(&report)
}

/// Check that a result directory's motion is its `summary.json`'s task's: for a feasible
/// prediction (whose hand rows hold), the hand at the first and last motion sample within
/// [`MOTION_HAND_TOLERANCE_M`] of the task's `hand_start` and `hand_end`. A `summary.json` of
/// another task beside the motion (a copy mixed up, the same sampling) is an input error naming
/// both files, so a report or an export never shows one task's motion under another's name,
/// subject and box. (`read_result_dir` checks the files' samples and the duration.)
pub fn check_result_dir_motion(r: &ResultDir) -> Result<()> {
    if r.summary.prediction.status.kind != "feasible" || r.motion.states.is_empty() {
        return Ok(());
    }
    let name = r.dir.join(SUMMARY_FILE).display().to_string();
    let motion_path = r.dir.join(MOTION_FILE);
    let model = Model::new(&r.task.subject)?;
    let (t, states) = (&r.motion.time_s, &r.motion.states);
    let last = states.len() - 1;
    let ends = [
        ("hand_start", r.task.lift.hand_start, &states[0], t[0]),
        ("hand_end", r.task.lift.hand_end, &states[last], t[last]),
    ];
    for (field, target, state, t) in ends {
        let hand = crate::dynamics::kinematics::body_points(&model, &state.q).hand;
        let off = (hand[0] - target.z_m).hypot(hand[1] - target.y_m);
        if off > MOTION_HAND_TOLERANCE_M {
            return Err(Error::input(
                &name,
                format!("task.lift.{field}"),
                format!(
                    "z {} m, y {} m, but the hand of {} is at z {:.4} m, y {:.4} m at {t} s \
                     ({off:.3} m away; a feasible prediction's hand is within \
                     {MOTION_HAND_TOLERANCE_M} m): the files are not of one prediction (a copy \
                     mixed up?); write the result directory again",
                    target.z_m,
                    target.y_m,
                    motion_path.display(),
                    hand[0],
                    hand[1]
                ),
            ));
        }
    }
    Ok(())
}

/// The report of a result directory read back (nothing solved): its figures, animation and
/// the NIOSH equation of its task beside the strength answer (its motion checked to be its
/// task's: [`check_result_dir_motion`]).
pub fn prediction_report(result: &ResultDir) -> Result<PredictionReport> {
    check_result_dir_motion(result)?;
    let mut report = PredictionReport::from_result_dir(result, &result_dir_body(result)?)?;
    report.niosh = task_niosh(&result.task).ok();
    Ok(report)
}

/// The HTML report of a study's output directory read back, with NIOSH beside each subject.
pub fn study_report_html(study: &StudyDir) -> Result<String> {
    for task in study.tasks.iter().flatten() {
        check_result_dir_motion(task)?;
    }
    let mut report = StudyReport::from_study_dir(study);
    for (subject, task) in report.subjects.iter_mut().zip(&study.tasks) {
        subject.niosh = task.as_ref().and_then(|t| task_niosh(&t.task).ok());
    }
    study_html(&report)
}

/// The HTML report of a task, made in memory: [`report_search`], [`result_dir_in_memory`],
/// [`report_html`].
pub fn task_report(request: &ReportRequest) -> Result<String> {
    let task = &request.task;
    let r = report_search(task)?;
    let result = result_dir_in_memory(Path::new(&format!("{}.toml", task.name)), task, &r)?;
    report_html(task, &result)
}
