//! The body over a motion as figures and animations draw it: joint and landmark points,
//! collision circles and anatomical angles at every sample, computed once from the model so
//! that `report` draws them without building or reading a [`Model`].

use super::kinematics::{body_motion, body_points, BodyPoints, JointState};
use crate::model::{Dof, Model, NDOF};
use crate::GRAVITY_M_S2;

/// A collision circle of the body at one instant: centre `[z, y]`, m, and radius, m.
pub type CollisionCircle = ([f64; 2], f64);

/// The body at every sample of a motion (one entry per state given to [`body_series`]).
#[derive(Clone, Debug, PartialEq)]
pub struct BodySeries {
    /// Joint and landmark positions, `[z, y]`, m.
    pub points: Vec<BodyPoints>,
    /// The body's collision circles (the model's, not the box's), centre `[z, y]`, m, and
    /// radius, m.
    pub circles: Vec<Vec<CollisionCircle>>,
    /// Each DOF's angle from the anatomical neutral posture (`q − neutral`; the ankle from the
    /// flat foot), in the model's sign, deg, indexed by [`Dof::index`]; NaN for the global DOF.
    pub angles_deg: Vec<[f64; NDOF]>,
    /// Each DOF's legend label, the joint and the anatomical name of its model-positive
    /// direction, e.g. "hip (+ extension)" (the bare name where the model has no anatomy).
    pub labels: [String; NDOF],
    /// The subject's body weight, N.
    pub body_weight_n: f64,
}

/// The body drawn at each of the joint positions `q` (rad; m for the pelvis translations).
pub fn body_series(model: &Model, q: &[[f64; NDOF]]) -> BodySeries {
    let neutral: [Option<f64>; NDOF] =
        Dof::ALL.map(|d| model.joint_anatomy(d).map(|a| a.neutral_rad));
    BodySeries {
        points: q.iter().map(|q| body_points(model, q)).collect(),
        circles: q
            .iter()
            .map(|q| {
                let m = body_motion(model, &JointState::at_rest(*q));
                model
                    .collision_circles
                    .iter()
                    .map(|c| (m.landmark(&c.centre).p, c.radius_m))
                    .collect()
            })
            .collect(),
        angles_deg: q
            .iter()
            .map(|q| {
                Dof::ALL.map(|d| {
                    neutral[d.index()].map_or(f64::NAN, |n| (q[d.index()] - n).to_degrees())
                })
            })
            .collect(),
        labels: Dof::ALL.map(|d| match model.joint_anatomy(d) {
            Some(a) => format!("{} (+ {})", d.name(), a.positive),
            None => d.name().to_string(),
        }),
        body_weight_n: model.total_mass_kg() * GRAVITY_M_S2,
    }
}
