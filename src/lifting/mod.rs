//! The lifting problem (SPEC §5): the task a user gives, the optimisation formulation (objective,
//! constraints, exact Jacobians) and the independent feasibility check.

pub mod feet_fixed;
pub mod task;

pub use task::{Formulation, HandPosition, Posture, Task};
