//! The lifting problem (SPEC §5): the task a user gives, the optimisation formulation (objective,
//! constraints, exact Jacobians) and the independent feasibility check.
//!
//! The formulation is split by concern: [`problem`] (fixed data, variables, bounds, starts),
//! [`rows`] (per-point quantities and constraint rows), [`derivatives`] (exact Jacobian) and
//! [`nlp`] (the solver interface); [`formulation`] re-exports them under the old path.
//! [`reference`](mod@reference) keeps the first, all-dual derivative path the fast one is tested against.

pub mod crossover;
pub mod derivatives;
pub mod formulation;
pub mod nlp;
pub mod predict;
pub mod problem;
pub mod reference;
pub mod rows;
pub mod task;

pub use formulation::{Family, Goal, LiftProblem};
pub use predict::{predict, PredictOptions, Prediction, PredictionStatus};
pub use task::{HandPosition, Parameterisation, Posture, Task};

/// The old name of [`Parameterisation`], kept so that existing code still builds.
#[deprecated(note = "renamed to `Parameterisation` (it clashed with the `formulation` module)")]
pub type Formulation = Parameterisation;
