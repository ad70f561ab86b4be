//! One library function per question dynlift answers, with serialisable request and response
//! types: the command line, the planned web app (`serve`) and later Python bindings all call
//! these, so that they print the same JSON for the same question (the JSON schema is the
//! response type).
//!
//! | question | request | function | response |
//! |---|---|---|---|
//! | the subject's model | [`ModelRequest`] | [`model`] | [`crate::files::model_json::ModelReport`] |
//! | inverse dynamics of a measured motion | [`InverseDynamicsRequest`] | [`inverse_dynamics`] | [`InverseDynamicsResponse`] |
//! | the motion at a given strength | [`PredictRequest`] | [`predict`] | [`PredictResponse`] |
//! | the strength percentile a lift needs | [`PercentileRequest`] | [`percentile`] | [`crate::percentile::PercentileResult`] (printed as [`WithPopulation`]) |
//! | the share of the population that can | [`CapableRequest`] | [`capable`] | [`CapableResult`](crate::percentile::CapableResult) |
//! | the heaviest box at a given strength | [`MaxWeightRequest`] | [`max_weight`] | [`crate::percentile::MaxWeightResult`] (printed as [`WithPopulation`]) |
//! | a study of many tasks | [`StudyRequest`] | [`study`] | [`StudyResponse`] |
//! | a study of a directory of task files, written (`dynlift study`) | [`StudyDirRequest`] | [`study_dir`] | [`StudyDirResponse`] (printed as its `rows`) |
//! | a prediction's result directory, written | — | [`write_prediction_dir`] | the files |
//! | the revised NIOSH equation of a task | [`NioshRequest`] | [`niosh`] | [`NioshResponse`] |
//! | a posture from hand positions | [`PostureRequest`] | [`posture`] | [`crate::posture::predict::PosturePrediction`] |
//! | a strength database's surfaces | [`StrengthShowRequest`] | [`strength_show`] | [`StrengthShowResponse`] |
//! | z ↔ percentile | a number | [`strength_percentile`], [`strength_z`] | [`ZPercentile`] |
//! | a surface fitted to dynamometer rows | [`StrengthFitRequest`] | [`strength_fit`] | [`StrengthFitResponse`] |
//! | the HTML report of a task | [`ReportRequest`] | [`task_report`] | the HTML text |
//! | files written (report, export, plots) | — | — | [`FilesWritten`] |

pub mod capture;
mod lift;
mod model;
mod niosh;
mod posture;
mod report;
mod strength;
mod study;

pub use lift::{
    capable, capable_cancellable, max_weight, max_weight_cancellable, percentile,
    percentile_cancellable, predict, predict_cancellable, CapableRequest, MaxWeightRequest,
    PercentileRequest, PredictRequest, PredictResponse, WithPopulation,
};
pub use model::{
    inverse_dynamics, model, InverseDynamicsRequest, InverseDynamicsResponse, ModelRequest,
    INVERSE_DYNAMICS_FORMAT,
};
pub use niosh::{check_niosh_hands, niosh, NioshRequest, NioshResponse};
pub use posture::{posture, PostureRequest};
pub use report::{
    check_result_dir_motion, motion_body, prediction_report, prediction_series, report_html,
    report_search, result_dir_body, result_dir_in_memory, study_report_html, task_report,
    write_prediction_dir, ReportRequest,
};
pub use strength::{
    body_for, joint_named, load_database, resolve_database_for_tasks, strength_fit,
    strength_percentile, strength_show, strength_z, AtPoint, IsometricPeak, LimitsAt,
    StrengthFitRequest, StrengthFitResponse, StrengthShowRequest, StrengthShowResponse,
    ZPercentile,
};
pub use study::{
    study, study_dir, StudyDirRequest, StudyDirResponse, StudyEvent, StudyFailure, StudyRequest,
    StudyResponse,
};

/// How an error names a request's own options (a task's fields are named as in a task file
/// either way): by the CLI flags that fill them (`--frequency: frequency: …`), as the `api`
/// functions do for the command line, or by the request's JSON fields (`request:
/// frequency_lifts_per_min: …`), as `dynlift serve` answers (docs/API.md). Each request type
/// with options has `check_options`, which checks them named either way.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OptionNames {
    /// The CLI's flags (what the `api` functions' own checks say).
    Flags,
    /// The request's JSON fields, with the source `request`.
    RequestFields,
}

impl OptionNames {
    /// `(source, field)` of an error about an option: the CLI's `flag` and the short `name`
    /// its messages give the field, or `request` and the request's JSON `field`.
    pub fn of<'a>(self, flag: &'a str, name: &'a str, field: &'a str) -> (&'a str, &'a str) {
        match self {
            OptionNames::Flags => (flag, name),
            OptionNames::RequestFields => ("request", field),
        }
    }
}

/// The files a command wrote (`report`, `export opensim`, `strength plot`).
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct FilesWritten {
    /// Each file's path, as given or made from the output directory.
    pub files: Vec<String>,
}
