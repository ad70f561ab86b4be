//! Inverse dynamics of a sampled motion, one record per time step (its CSV form is
//! `crate::files::id_report`), and the one rule for "the ZMP lies inside the foot support
//! region".

use super::kinematics::body_points;
use super::{inverse_dynamics, FootPart, JointState};
use crate::model::{Dof, Model};
use serde::Serialize;

/// The one rule for "the ZMP lies inside the foot support region": the feet are loaded
/// (vertical GRF > 0, N) and the ZMP (m) is within [heel, toe] (m) up to 1e-9 m of round-off.
pub fn zmp_inside_fsr(zmp_m: f64, fsr_m: (f64, f64), grf_vertical_n: f64) -> bool {
    grf_vertical_n > 0.0 && zmp_m >= fsr_m.0 - 1e-9 && zmp_m <= fsr_m.1 + 1e-9
}

/// Inverse dynamics at one time step.
#[derive(Clone, Debug, Serialize)]
pub struct IdRecord {
    /// Time, s.
    pub time_s: f64,
    /// Torques of q1…q7 (spine, shoulder, elbow, hip, knee, ankle, mtp), model sign, both sides
    /// combined, N·m, with the GRF applied.
    pub joint_torques_n_m: [f64; 7],
    /// Anatomical direction of each torque, e.g. "hip extension".
    pub joint_torque_directions: [String; 7],
    /// Residual generalised forces of z (N), y (N), β (N·m) after the GRF is applied (≈ 0).
    pub residuals: [f64; 3],
    /// Ground reaction on the body: horizontal (forward) and vertical, N.
    pub grf_n: [f64; 2],
    /// Zero-moment point, forward position in the world frame, m.
    pub zmp_z_m: f64,
    /// The foot support region heel → toe on the ground, forward positions, m.
    pub fsr_z_m: [f64; 2],
    /// True if the feet are loaded and the ZMP lies within the FSR.
    pub zmp_inside_fsr: bool,
    /// Foot part the GRF acts on.
    pub grf_on: FootPart,
    /// True if the vertical GRF is ≤ 0 (the feet would leave the ground; infeasible).
    pub lifts_off: bool,
}

/// Inverse dynamics at every sample of a motion (times `time_s`, s, and the joint states at
/// them) with a box of `box_mass_kg` at the grip.
pub fn inverse_dynamics_series(
    model: &Model,
    time_s: &[f64],
    states: &[JointState<f64>],
    box_mass_kg: f64,
) -> Vec<IdRecord> {
    time_s
        .iter()
        .zip(states)
        .map(|(&t, s)| {
            let id = inverse_dynamics(model, s, box_mass_kg);
            let pts = body_points(model, &s.q);
            let fsr = [pts.heel[0], pts.toe[0]];
            let zmp = id.grf.zmp_z_m;
            let torques: [f64; 7] = Dof::BODY.map(|d| id.tau[d.index()]);
            IdRecord {
                time_s: t,
                joint_torques_n_m: torques,
                joint_torque_directions: std::array::from_fn(|k| {
                    model.anatomy[k].direction_name(torques[k])
                }),
                residuals: [id.tau[0], id.tau[1], id.tau[2]],
                grf_n: id.grf.force_n,
                zmp_z_m: zmp,
                fsr_z_m: fsr,
                zmp_inside_fsr: zmp_inside_fsr(zmp, (fsr[0], fsr[1]), id.grf.force_n[1]),
                grf_on: id.grf.part,
                lifts_off: id.grf.lifts_off,
            }
        })
        .collect()
}
