//! The motion-prediction optimisation of SPEC §5 as an [`crate::solver::Nlp`], under its old
//! path: B-spline control points of the spline-driven DOF (and, for the minimum-z search, z
//! itself) as design variables; the normalised dynamic effort as objective; joint-angle,
//! strength, ZMP, ground-contact, collision, floor, hand-position and posture-tracking
//! constraints on a time grid.
//!
//! The code lives in four files, one concern each; this module re-exports them so that
//! `dynlift::lifting::formulation::*` paths keep working:
//! - [`super::problem`]: [`LiftProblem`] (fixed data, design variables, bounds, starts),
//!   [`Goal`], [`Family`], the constants and [`problem_for_task`];
//! - [`super::rows`]: [`PointQuantities`] and the constraint rows and bounds in values;
//! - [`super::derivatives`]: the exact Jacobian;
//! - [`super::nlp`]: the `Nlp` implementation.

pub use super::problem::{
    load_strength, problem_for_task, valid_strength_ranges, Family, Goal, LiftProblem,
    BOX_LEG_CIRCLES, COLLISION_ROWS, FLOOR_ROWS, FLOOR_ROW_NAMES, FOOT_CONTACT_ROWS,
    MIN_VERTICAL_GRF_N, MIN_Z_EFFORT_WEIGHT, MTP_NORMALISING_RANGE_NM, STRENGTH_JOINTS,
    STRENGTH_RANGE_ROWS, Z_BOUNDS,
};
pub use super::rows::PointQuantities;
/// Moved to [`crate::posture::reach`]; re-exported for old paths.
pub use crate::posture::reach::reach_hand;
