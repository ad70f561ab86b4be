//! The subject's model and the inverse dynamics of a measured motion.

use crate::dynamics::id_series::{inverse_dynamics_series, IdRecord};
use crate::dynamics::kinematics::{body_points, center_of_mass};
use crate::error::{check_range, Result};
use crate::files::model_json::{
    DhEntry, JointEntry, LandmarkEntry, ModelReport, SegmentEntry, MODEL_FORMAT,
    MODEL_FORMAT_VERSION,
};
use crate::files::motion_csv::{parse_motion_csv, DerivativeSource};
use crate::lifting::task::MAX_BOX_WEIGHT_N;
use crate::model::{Dof, Model, SegmentId, SubjectSpec};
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

fn finite(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

/// The exchange description of a model (docs/MODEL.md): its segments, joints, landmarks and
/// the standing posture's body points and centre of mass, computed here for `files` to write.
pub fn model_report(model: &Model) -> ModelReport {
    let stand = model.standing_posture();
    let pts = body_points(model, &stand);
    let motion = crate::dynamics::body_motion(model, &crate::dynamics::JointState::at_rest(stand));
    let segments = SegmentId::ALL
        .into_iter()
        .map(|id| {
            let s = model.segment(id);
            let c = s.com_in_dh_frame();
            SegmentEntry {
                name: id.name(),
                joint: id.joint().name(),
                length_m: s.length_m,
                mass_kg: s.mass_kg,
                com_along_m: s.com_along_m,
                com_perp_m: s.com_perp_m,
                com_dh_frame_m: [c[0], c[1]],
                inertia_com_kg_m2: s.inertia_com_kg_m2,
                pseudo_inertia: s.pseudo_inertia(),
            }
        })
        .collect();
    let dh = model
        .dh
        .iter()
        .map(|r| DhEntry {
            dof: r.dof.name(),
            joint_type: if r.prismatic { "prismatic" } else { "revolute" },
            theta_rad: r.theta_rad,
            d_m: r.d_m,
            a_m: r.a_m,
            alpha_rad: r.alpha_rad,
            parent_frame: r.parent.map_or("world", |p| Dof::ALL[p].name()),
        })
        .collect();
    let joints = Dof::ALL
        .into_iter()
        .map(|d| {
            let (lo, hi) = model.joint_limits[d.index()];
            let an = model.joint_anatomy(d);
            let (positive, negative) = match (d, an) {
                (_, Some(a)) => (a.positive, a.negative),
                (Dof::Z, _) => ("forward", "backward"),
                (Dof::Y, _) => ("up", "down"),
                _ => ("pelvis tilts forward", "pelvis tilts backward"),
            };
            let deg = |x: f64| finite(x).filter(|_| !d.is_prismatic()).map(f64::to_degrees);
            JointEntry {
                dof: d.name(),
                unit: d.unit(),
                lower: finite(lo),
                upper: finite(hi),
                lower_deg: deg(lo),
                upper_deg: deg(hi),
                positive,
                negative,
                flexion_sign: an.map(|a| a.flexion_sign),
                neutral_rad: an.map(|a| a.neutral_rad),
            }
        })
        .collect();
    let end = |name, id: SegmentId, at: [f64; 2]| LandmarkEntry {
        name,
        segment: id.name(),
        along_m: model.segment(id).length_m,
        perp_m: 0.0,
        radius_m: None,
        standing_m: at,
    };
    let heel = &model.heel;
    let landmarks = vec![
        end("hand", SegmentId::Forearm, pts.hand),
        end("ankle", SegmentId::Shank, pts.ankle),
        LandmarkEntry {
            name: heel.name,
            segment: heel.segment.name(),
            along_m: heel.along_m,
            perp_m: heel.perp_m,
            radius_m: None,
            standing_m: pts.heel,
        },
        end("mtp", SegmentId::HindFoot, pts.mtp),
        end("toe", SegmentId::ForeFoot, pts.toe),
    ];
    let collision_circles = model
        .collision_circles
        .iter()
        .map(|c| LandmarkEntry {
            name: c.centre.name,
            segment: c.centre.segment.name(),
            along_m: c.centre.along_m,
            perp_m: c.centre.perp_m,
            radius_m: Some(c.radius_m),
            standing_m: motion.landmark(&c.centre).p,
        })
        .collect();
    ModelReport {
        format: MODEL_FORMAT,
        version: MODEL_FORMAT_VERSION,
        subject: model.subject,
        hip_height_m: model.hip_height_m,
        total_mass_kg: model.total_mass_kg(),
        dof_order: Dof::ALL.map(Dof::name),
        standing_posture: stand,
        standing_com_m: center_of_mass(model, &stand),
        segments,
        dh,
        joints,
        foot: model.foot,
        landmarks,
        collision_circles,
    }
}
