//! The subject's model and the inverse dynamics of a measured motion.

use crate::dynamics::id_series::{inverse_dynamics_series, IdRecord};
use crate::error::{check_range, Result};
use crate::files::model_json::{model_report, ModelReport};
use crate::files::motion_csv::{parse_motion_csv, DerivativeSource};
use crate::lifting::task::MAX_BOX_WEIGHT_N;
use crate::model::{Dof, Model, SubjectSpec};
use serde::{Deserialize, Serialize};

/// The subject a model is built for.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ModelRequest {
    /// Stature, mass, sex and measured segment values.
    pub subject: SubjectSpec,
    /// Names the subject's source in errors (e.g. "command line (--stature, --mass)").
    #[serde(default)]
    pub source: String,
}

/// The model of a subject (checked first).
pub fn model(request: &ModelRequest) -> Result<ModelReport> {
    request.subject.validate(&request.source)?;
    Ok(model_report(&Model::new(&request.subject)?))
}

/// A measured motion to run inverse dynamics on.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct InverseDynamicsRequest {
    /// The subject.
    pub subject: SubjectSpec,
    /// Weight of the box at the hands, N (0–1000).
    pub box_weight_n: f64,
    /// The motion CSV's text (docs/MODEL.md).
    pub motion_csv: String,
    /// The motion's name in errors (its file).
    pub motion_source: String,
}

/// The `format` field of [`InverseDynamicsResponse`].
pub const INVERSE_DYNAMICS_FORMAT: &str = "dynlift-inverse-dynamics";

/// Joint torques, GRF and ZMP at every sample of a motion.
#[derive(Clone, Debug, Serialize)]
pub struct InverseDynamicsResponse {
    /// Always [`INVERSE_DYNAMICS_FORMAT`].
    pub format: &'static str,
    /// Format version (1).
    pub version: u32,
    /// The subject.
    pub subject: SubjectSpec,
    /// Box weight, N.
    pub box_weight_n: f64,
    /// Where the velocities came from.
    pub velocities: DerivativeSource,
    /// Where the accelerations came from.
    pub accelerations: DerivativeSource,
    /// The body joints, in the order of each record's torques.
    pub joints: [&'static str; 7],
    /// One record per sample.
    pub records: Vec<IdRecord>,
}

/// The subject (`--stature`, `--mass`) and the box weight (`--box-weight`, 0–1000 N) as given
/// on the command line, checked once for every question that takes them.
pub(crate) fn check_subject_and_box(subject: &SubjectSpec, box_weight_n: f64) -> Result<()> {
    subject.validate("command line (--stature, --mass)")?;
    check_range(
        "command line",
        "--box-weight",
        box_weight_n,
        0.0,
        MAX_BOX_WEIGHT_N,
        "N",
    )?;
    Ok(())
}

/// Inverse dynamics of a measured motion.
pub fn inverse_dynamics(request: &InverseDynamicsRequest) -> Result<InverseDynamicsResponse> {
    check_subject_and_box(&request.subject, request.box_weight_n)?;
    let model = Model::new(&request.subject)?;
    let motion = parse_motion_csv(&request.motion_csv, &request.motion_source)?;
    let records = inverse_dynamics_series(
        &model,
        &motion.time_s,
        &motion.states,
        request.box_weight_n / crate::GRAVITY_M_S2,
    );
    Ok(InverseDynamicsResponse {
        format: INVERSE_DYNAMICS_FORMAT,
        version: 1,
        subject: model.subject,
        box_weight_n: request.box_weight_n,
        velocities: motion.velocities,
        accelerations: motion.accelerations,
        joints: Dof::BODY.map(|d| d.name()),
        records,
    })
}
