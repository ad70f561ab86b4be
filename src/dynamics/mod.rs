//! Kinematics and inverse dynamics of the model with the box load and the ground reaction
//! (SPEC §3), generic over the scalar type so that exact derivatives come from the same code.
//!
//! - [`kinematics`]: planar forward kinematics of points, velocities and accelerations.
//! - [`newton_euler`]: the fast planar recursive Newton–Euler inverse dynamics.
//! - [`ground`]: GRF and ZMP, applied to the foot so the global DOF are balanced.

pub mod body_series;
pub mod chain_tangents;
pub mod derivatives;
pub mod dual;
pub mod energy;
pub mod feet_fixed;
pub mod ground;
pub mod id_series;
pub mod kinematics;
pub mod newton_euler;
pub mod recursive_lagrangian;

pub use ground::{FootPart, GroundReaction};
pub use kinematics::{body_motion, body_points, BodyMotion, BodyPoints, JointState, SegmentPose};

use crate::model::{Model, NDOF};
use crate::Real;

/// Result of inverse dynamics at one time point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InverseDynamics<T> {
    /// Generalised forces with the GRF applied (global entries ≈ 0: the residuals), N / N·m.
    pub tau: [T; NDOF],
    /// Generalised forces with nothing touching the ground, N / N·m.
    pub tau_free: [T; NDOF],
    /// Ground reaction and ZMP.
    pub grf: GroundReaction<T>,
}

/// Joint torques, GRF and ZMP of a state with a box of `box_mass_kg` at the hands.
pub fn inverse_dynamics<T: Real>(
    model: &Model,
    state: &JointState<T>,
    box_mass_kg: T,
) -> InverseDynamics<T> {
    inverse_dynamics_of_motion(model, &body_motion(model, state), box_mass_kg)
}

/// [`inverse_dynamics`] from an already computed [`body_motion`] (saves the kinematics pass
/// when the caller needs the motion too).
pub fn inverse_dynamics_of_motion<T: Real>(
    model: &Model,
    motion: &BodyMotion<T>,
    box_mass_kg: T,
) -> InverseDynamics<T> {
    let tau_free = newton_euler::generalized_forces(model, motion, box_mass_kg);
    let (tau, grf) = ground::balance(model, motion, &tau_free);
    InverseDynamics { tau, tau_free, grf }
}
