//! Joint-angle trajectories as clamped B-splines over [0, T].
//!
//! The motion-prediction optimisation (SPEC §5) parameterises every DOF's angle profile q(t)
//! by the control points of a clamped, open-uniform B-spline (cubic, 5 control points by
//! default). q, q̇ and q̈ at any time are linear in the control points, so on a fixed time grid
//! the basis rows are computed once ([`GridBasis`]) and every evaluation is a short dot product.
//!
//! Facts the formulation relies on (all tested in `tests/motion.rs`):
//! - clamped ⇒ q(0) = P₀ and q(T) = P_last;
//! - q̇(0) = 0 ⇔ P₁ = P₀ and q̇(T) = 0 ⇔ P_{n−2} = P_{n−1}, which [`ZeroEndVelocity`] builds in;
//! - the basis is a partition of unity and reproduces every polynomial of degree ≤ p exactly.
//!
//! Nothing here knows about files, the model or the solver.

mod bspline;
mod grid;
mod quadrature;
pub mod sampled_spline;
mod zero_end_velocity;

pub use bspline::{BSpline, BSplineBasis, MAX_DEGREE};
pub use grid::{GridBasis, GridRow};
pub use quadrature::{quadrature_weights, uniform_grid};
pub use zero_end_velocity::ZeroEndVelocity;

/// Where motion-module input errors say they come from.
const SOURCE: &str = "motion";
