//! The lifting problem (SPEC §5): the task a user gives, the optimisation formulation (objective,
//! constraints, exact Jacobians) and the independent feasibility check.

pub mod feet_fixed;
pub mod formulation;
pub mod predict;
pub mod task;

pub use formulation::{Family, Goal, LiftProblem};
pub use predict::{predict, PredictOptions, Prediction, PredictionStatus};
pub use task::{Formulation, HandPosition, Posture, Task};
