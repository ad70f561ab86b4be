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
    /// Load schedule: the box is on the hands from this time (lift-off), s; `None` = from the
    /// start of the motion.
    #[serde(default)]
    pub box_on_s: Option<f64>,
    /// Load schedule: the box is on the hands until this time (placement), s; `None` = to the
    /// end of the motion.
    #[serde(default)]
    pub box_off_s: Option<f64>,
}

impl InverseDynamicsRequest {
    /// The box on the hands over the whole motion (no load schedule).
    pub fn new(
        subject: SubjectSpec,
        box_weight_n: f64,
        motion_csv: String,
        motion_source: String,
    ) -> Self {
        InverseDynamicsRequest {
            subject,
            box_weight_n,
            motion_csv,
            motion_source,
            box_on_s: None,
            box_off_s: None,
        }
    }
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
    /// The box is on the hands from this time, s (`None`: from the start).
    pub box_on_s: Option<f64>,
    /// The box is on the hands until this time, s (`None`: to the end).
    pub box_off_s: Option<f64>,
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
    let box_kg = request.box_weight_n / crate::GRAVITY_M_S2;
    let (first, last) = (
        motion.time_s.first().copied().unwrap_or(0.0),
        motion.time_s.last().copied().unwrap_or(0.0),
    );
    for (field, t) in [
        ("--box-on", request.box_on_s),
        ("--box-off", request.box_off_s),
    ] {
        if let Some(t) = t {
            check_range(
                "command line",
                field,
                t,
                first,
                last,
                "s (the motion's times)",
            )?;
        }
    }
    let on = request.box_on_s.unwrap_or(f64::NEG_INFINITY);
    let off = request.box_off_s.unwrap_or(f64::INFINITY);
    if on > off {
        return Err(crate::Error::input(
            "command line",
            "--box-on, --box-off",
            format!("the box goes on at {on} s, after it comes off at {off} s"),
        ));
    }
    let scheduled = request.box_on_s.is_some() || request.box_off_s.is_some();
    let mut records = inverse_dynamics_series(&model, &motion.time_s, &motion.states, box_kg);
    if scheduled && box_kg > 0.0 {
        // The box's load is on between lift-off and placement only.
        let unloaded = inverse_dynamics_series(&model, &motion.time_s, &motion.states, 0.0);
        for (r, u) in records.iter_mut().zip(unloaded) {
            if !(on..=off).contains(&r.time_s) {
                *r = u;
            }
        }
    }
    Ok(InverseDynamicsResponse {
        format: INVERSE_DYNAMICS_FORMAT,
        version: 1,
        subject: model.subject,
        box_weight_n: request.box_weight_n,
        box_on_s: request.box_on_s,
        box_off_s: request.box_off_s,
        velocities: motion.velocities,
        accelerations: motion.accelerations,
        joints: Dof::BODY.map(|d| d.name()),
        records,
    })
}
