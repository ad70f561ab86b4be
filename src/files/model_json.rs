//! The model exchange format: everything another tool needs to rebuild the subject's model, as
//! one JSON object (fields and units in docs/MODEL.md). SI units; `_deg` fields are degrees;
//! an unbounded joint limit is `null`.

use crate::model::{FootGeometry, SubjectSpec, NDOF};
use serde::Serialize;

/// Format name written in every model file.
pub const MODEL_FORMAT: &str = "dynlift-model";
/// Version of the model format.
pub const MODEL_FORMAT_VERSION: u32 = 1;

/// One segment's geometry and mass properties.
#[derive(Clone, Debug, Serialize)]
pub struct SegmentEntry {
    /// `spine`, `upper_arm`, …
    pub name: &'static str,
    /// The joint that drives it (at its proximal end).
    pub joint: &'static str,
    /// Proximal → distal joint, m.
    pub length_m: f64,
    /// Mass (both sides for arms and legs), kg.
    pub mass_kg: f64,
    /// COM from the proximal joint along the segment, m.
    pub com_along_m: f64,
    /// COM offset normal to the segment (model-positive side), m.
    pub com_perp_m: f64,
    /// COM in the DH frame (origin at the distal joint, x along the segment), m.
    pub com_dh_frame_m: [f64; 2],
    /// Moment of inertia about the COM, sagittal-plane rotation, kg·m².
    pub inertia_com_kg_m2: f64,
    /// 4×4 pseudo-inertia ∫ r rᵀ dm about the DH frame origin (kg·m², kg·m, kg).
    pub pseudo_inertia: [[f64; 4]; 4],
}

/// One DH row with its numbers.
#[derive(Clone, Debug, Serialize)]
pub struct DhEntry {
    /// DOF name.
    pub dof: &'static str,
    /// `prismatic` or `revolute`.
    pub joint_type: &'static str,
    /// θ offset, rad (the joint variable adds to it for revolute joints).
    pub theta_rad: f64,
    /// d offset, m (the joint variable adds to it for prismatic joints).
    pub d_m: f64,
    /// a, m.
    pub a_m: f64,
    /// α, rad.
    pub alpha_rad: f64,
    /// DOF whose frame this row starts from (`world` for the first).
    pub parent_frame: &'static str,
}

/// One DOF: limits and what the sign means.
#[derive(Clone, Debug, Serialize)]
pub struct JointEntry {
    /// DOF name.
    pub dof: &'static str,
    /// `m` or `rad`.
    pub unit: &'static str,
    /// Lower limit in the model sign (null: unbounded), m or rad.
    pub lower: Option<f64>,
    /// Upper limit (null: unbounded), m or rad.
    pub upper: Option<f64>,
    /// Lower limit in degrees (revolute, bounded), deg.
    pub lower_deg: Option<f64>,
    /// Upper limit in degrees, deg.
    pub upper_deg: Option<f64>,
    /// What a positive coordinate / generalised force means.
    pub positive: &'static str,
    /// What a negative one means.
    pub negative: &'static str,
    /// Anatomical flexion angle = flexion_sign · (q − neutral_rad) (body joints only).
    pub flexion_sign: Option<f64>,
    /// Model angle of the anatomical neutral, rad (body joints only).
    pub neutral_rad: Option<f64>,
}

/// A point fixed on a segment, with its position in the standing posture.
#[derive(Clone, Debug, Serialize)]
pub struct LandmarkEntry {
    /// Name.
    pub name: &'static str,
    /// Segment it is fixed to.
    pub segment: &'static str,
    /// Along the segment from its proximal joint, m.
    pub along_m: f64,
    /// Normal to the segment (model-positive side), m.
    pub perp_m: f64,
    /// Collision radius (circles only), m.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub radius_m: Option<f64>,
    /// World position `[z, y]` in the standing posture (ankles at z = 0), m.
    pub standing_m: [f64; 2],
}

/// The whole model as exchanged.
#[derive(Clone, Debug, Serialize)]
pub struct ModelReport {
    /// Always [`MODEL_FORMAT`].
    pub format: &'static str,
    /// Always [`MODEL_FORMAT_VERSION`].
    pub version: u32,
    /// The subject the model was built from.
    pub subject: SubjectSpec,
    /// Standing hip-joint height (DH "leg length"), m.
    pub hip_height_m: f64,
    /// Sum of segment masses, kg.
    pub total_mass_kg: f64,
    /// DOF names in state-vector order.
    pub dof_order: [&'static str; NDOF],
    /// Coordinates of quiet standing (feet flat), m / rad.
    pub standing_posture: [f64; NDOF],
    /// Whole-body COM in the standing posture, `[z, y]`, m.
    pub standing_com_m: [f64; 2],
    /// Segments.
    pub segments: Vec<SegmentEntry>,
    /// DH table.
    pub dh: Vec<DhEntry>,
    /// Limits and signs of all 10 DOF.
    pub joints: Vec<JointEntry>,
    /// Foot and sole geometry.
    pub foot: FootGeometry,
    /// Hand (grip), heel, MTP, toe and ankle.
    pub landmarks: Vec<LandmarkEntry>,
    /// Collision circles.
    pub collision_circles: Vec<LandmarkEntry>,
}
