//! One motion prediction: build the problem, solve it, and check the answer ourselves. A result
//! is called feasible only after every constraint has been recomputed by our own code at the
//! returned point and found within [`FEASIBILITY_TOLERANCE`].

use super::formulation::{Family, Goal, LiftProblem, PointQuantities, STRENGTH_JOINTS};
use super::task::Task;
use crate::error::Result;
use crate::model::NDOF;
use crate::solver::{self, SolveStatus, SolverSettings};
use crate::strength::StrengthDb;
use serde::Serialize;

/// Largest constraint violation our check accepts, in each row's own unit (dimensionless
/// strength ratio, m, rad, N, m²).
pub const FEASIBILITY_TOLERANCE: f64 = 1e-5;
/// A strength ratio within this of 0 or 1 counts as an active limit.
pub const ACTIVE_LIMIT_TOLERANCE: f64 = 1e-3;

/// How a prediction ended, in dynlift's own words.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(rename_all = "snake_case", tag = "kind", content = "detail")]
pub enum PredictionStatus {
    /// The solver converged and our check found every constraint satisfied.
    Feasible,
    /// The solver claimed convergence but our check found a violated constraint.
    ConvergedButViolated,
    /// The solver found no feasible point (locally infeasible).
    Infeasible,
    /// The iteration or time cap was reached.
    Capped,
    /// The solver failed.
    Failed(String),
}

/// A tracked posture angle at its tolerance bound.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TrackedAngle {
    /// Joint name (e.g. "hip").
    pub joint: String,
    /// Which posture: "start" (t = 0), "mid" (t = T/2) or "end" (t = T).
    pub posture: String,
    /// The motion's angle there, deg (model sign).
    pub angle_deg: f64,
    /// The tracked target, deg (model sign).
    pub target_deg: f64,
}

/// A strength surface used outside its valid range.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RangeExcursion {
    /// Joint name.
    pub joint: String,
    /// Anatomical direction of the surface (e.g. "shoulder flexion").
    pub direction: String,
    /// "angle" (anatomical flexion angle, deg) or "velocity" (the surface's velocity, deg/s).
    pub variable: String,
    /// The farthest value reached, deg or deg/s.
    pub value: f64,
    /// The surface's valid range, deg or deg/s.
    pub range: [f64; 2],
    /// How far outside, deg or deg/s.
    pub distance: f64,
    /// Time of the farthest excursion, s.
    pub at_s: f64,
}

/// A tracked angle counts as active when within this of its band's edge, rad.
pub const TRACKING_ACTIVE_TOLERANCE_RAD: f64 = 1e-3;

impl Prediction {
    /// Plain-language lines on what decides this motion: tracked postures at their tolerance,
    /// strength used outside its measured range, and constraint violations between the grid
    /// points above [`DENSE_TOLERANCE`].
    pub fn explanations(&self) -> Vec<String> {
        let mut out = Vec::new();
        if !self.tracking_active.is_empty() {
            let names: Vec<String> = self
                .tracking_active
                .iter()
                .map(|t| format!("{} at {}", t.joint, t.posture))
                .collect();
            out.push(format!(
                "posture tracking is active: the measured postures, not only strength, decide this motion ({} at the edge of the tolerance band)",
                names.join(", ")
            ));
        }
        for e in &self.strength_range {
            let unit = if e.variable == "angle" { "°" } else { "°/s" };
            out.push(format!(
                "strength used outside its measured range: {} {} {:.1}{unit} at {:.2} s, {:.1}{unit} beyond the valid {:.1}…{:.1}{unit} (the surface is clamped there)",
                e.direction, e.variable, e.value, e.at_s, e.distance, e.range[0], e.range[1]
            ));
        }
        for d in &self.dense_rows {
            out.push(format!(
                "between the grid points, {} ({}) is violated by {:.2e} at {:.3} s (tolerance {DENSE_TOLERANCE:.0e}; the grid points themselves are checked to {FEASIBILITY_TOLERANCE:.0e})",
                d.row,
                d.family.name(),
                d.value,
                d.at_s
            ));
        }
        out
    }
}

/// Largest violation between the grid points (the dense check, at
/// [`PredictOptions::dense_factor`] samples per grid interval) that a feasible motion may
/// have, in each row's own unit. Above it, the solve adds constraint points there and solves
/// again ([`MAX_REFINEMENTS`] times at most); what remains is reported in the text output and
/// makes the motion infeasible.
pub const DENSE_TOLERANCE: f64 = 1e-3;
/// Dense samples whose violation exceeds this become constraint points when a solve refines.
pub const REFINE_THRESHOLD: f64 = 1e-4;
/// Rounds of refinement (added constraint points and a warm re-solve) at most per solve.
pub const MAX_REFINEMENTS: usize = 4;

/// One constraint row violated between the grid points (the dense check).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct DenseViolation {
    /// The constraint family.
    pub family: Family,
    /// The row, e.g. "hip strength" or "box clear of the knee".
    pub row: String,
    /// Its largest violation over the dense samples, in the row's own unit.
    pub value: f64,
    /// Time of the largest violation, s.
    pub at_s: f64,
}

/// What the dense check found: the largest violation per family, the rows above
/// [`DENSE_TOLERANCE`], and the sample times above [`REFINE_THRESHOLD`].
struct DenseCheck {
    families: Vec<(Family, f64)>,
    rows: Vec<DenseViolation>,
    worst: f64,
    refine_times: Vec<f64>,
}

/// A strength limit that binds over a span of the lift.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ActiveLimit {
    /// Joint name (e.g. "hip").
    pub joint: String,
    /// Anatomical direction of the binding torque (e.g. "hip extension").
    pub direction: String,
    /// Which limit: "upper" (model-positive torque) or "lower".
    pub limit: String,
    /// Start of the span, s.
    pub start_s: f64,
    /// End of the span, s.
    pub end_s: f64,
}

/// Options of one prediction.
#[derive(Clone, Debug, PartialEq)]
pub struct PredictOptions {
    /// Solver settings (iteration and time caps come from the task unless overridden).
    pub solver: SolverSettings,
    /// Samples per grid interval for the between-grid-point check and the outputs.
    pub dense_factor: usize,
    /// When the first start does not reach a feasible point, try further deterministic starts
    /// from predicted postures (squat, mixed, stoop start; upright end). Default on.
    pub multi_start: bool,
}

impl PredictOptions {
    /// The task's own settings.
    pub fn from_task(task: &Task) -> Result<Self> {
        let o = &task.optimisation;
        let backend = o.backend;
        Ok(PredictOptions {
            solver: SolverSettings {
                backend,
                max_iterations: o.max_iterations,
                max_time_s: o.max_time_s,
                ..SolverSettings::default()
            },
            dense_factor: 4,
            multi_start: true,
        })
    }
}

/// The outcome of one prediction.
#[derive(Clone, Debug, Serialize)]
pub struct Prediction {
    /// Our status.
    pub status: PredictionStatus,
    /// The backend's own word.
    pub solver_status: String,
    /// Backend name.
    pub backend: String,
    /// z-score of the strength limits.
    pub z: f64,
    /// Objective (normalised effort integral, s; or z for the minimum-z goal).
    pub objective: f64,
    /// Effort integral at the point, s.
    pub effort: f64,
    /// Solver iterations.
    pub iterations: usize,
    /// Full problem evaluations (with derivatives).
    pub evaluations: usize,
    /// Wall time of the solve, s.
    pub solve_time_s: f64,
    /// Design variables and constraint rows.
    pub n_vars: usize,
    /// Number of constraint rows.
    pub n_cons: usize,
    /// Largest violation per constraint family on the grid (our check).
    pub violations: Vec<(Family, f64)>,
    /// Largest violation per family between the grid points (dense samples of every per-point
    /// row but the paper formulation's foot contact, which holds within its tolerance on the
    /// grid as formulated). Above [`DENSE_TOLERANCE`] the motion is not feasible.
    pub dense_violations: Vec<(Family, f64)>,
    /// The rows violated between the grid points by more than [`DENSE_TOLERANCE`] (none in a
    /// feasible motion), each at its worst.
    pub dense_rows: Vec<DenseViolation>,
    /// Constraint points the solve added between the grid points to refine the dense
    /// violations away (0: none were needed).
    pub refined_points: usize,
    /// Strength limits binding over a span.
    pub active_limits: Vec<ActiveLimit>,
    /// Whether a strength surface was evaluated outside its valid range at a grid point.
    pub strength_out_of_range: bool,
    /// Tracked posture angles at the edge of their tolerance band (within
    /// [`TRACKING_ACTIVE_TOLERANCE_RAD`]): the measured postures, not only strength, shape the
    /// motion there.
    pub tracking_active: Vec<TrackedAngle>,
    /// Where a strength surface is evaluated outside its valid angle or velocity range over the
    /// dense samples (the surface is clamped there): per joint, direction and variable, the
    /// farthest excursion.
    pub strength_range: Vec<RangeExcursion>,
    /// The design point.
    pub x: Vec<f64>,
    /// Starting points tried (1 unless the first did not reach a feasible point).
    pub starts_tried: usize,
}

impl Prediction {
    /// True when our own check found the point feasible.
    pub fn is_feasible(&self) -> bool {
        self.status == PredictionStatus::Feasible
    }

    /// The family with the largest violation, and its value.
    pub fn worst_violation(&self) -> (Family, f64) {
        self.violations
            .iter()
            .copied()
            .fold(
                (Family::JointAngle, 0.0),
                |a, b| if b.1 > a.1 { b } else { a },
            )
    }
}

/// Solve `problem` from `x0` and check the result.
pub fn solve_problem(
    problem: &mut LiftProblem,
    x0: &[f64],
    options: &PredictOptions,
) -> Prediction {
    solve_problem_with(problem, x0, options, &solver::solve)
}

/// A function that solves an [`solver::Nlp`] (a backend, or a test double).
pub type SolveFn<'a> =
    dyn Fn(&mut dyn solver::Nlp, &[f64], &SolverSettings) -> solver::Solution + 'a;

/// [`solve_problem`] with a given solve function: whatever it claims, the verdict comes from
/// our own recomputation of every constraint at the point it returns.
pub fn solve_problem_with(
    problem: &mut LiftProblem,
    x0: &[f64],
    options: &PredictOptions,
    solve: &SolveFn<'_>,
) -> Prediction {
    let seed = warm_constraint_times(problem, x0, options);
    let mut sol = match problem.with_constraint_times(&seed) {
        Ok(mut seeded) if !seed.is_empty() => {
            let sol = solve(&mut seeded, x0, &options.solver);
            problem.evaluations += seeded.evaluations;
            sol
        }
        _ => solve(problem, x0, &options.solver),
    };
    let (refined_points, sample) = refine_dense(problem, x0.len(), seed, &mut sol, options, solve);
    let x = if sol.x.len() == x0.len() {
        sol.x.clone()
    } else {
        x0.to_vec()
    };
    let status = |worst: f64| match &sol.status {
        SolveStatus::Converged | SolveStatus::Acceptable if worst <= FEASIBILITY_TOLERANCE => {
            PredictionStatus::Feasible
        }
        SolveStatus::Converged | SolveStatus::Acceptable => PredictionStatus::ConvergedButViolated,
        SolveStatus::LocallyInfeasible => PredictionStatus::Infeasible,
        SolveStatus::MaxIterations | SolveStatus::MaxTime => PredictionStatus::Capped,
        SolveStatus::Failed(why) => PredictionStatus::Failed(why.clone()),
    };
    let mut p = assess_point(
        problem,
        x,
        options,
        &status,
        PredictionStatus::ConvergedButViolated,
        sample,
    );
    p.refined_points = refined_points;
    p.solver_status = sol.backend_status.clone();
    p.objective = sol.objective;
    p.iterations = sol.iterations;
    p.solve_time_s = sol.solve_time_s;
    p
}

/// While the solve converged to a point feasible on the grid whose dense check finds a
/// violation above [`DENSE_TOLERANCE`], add the dense samples violated by more than
/// [`REFINE_THRESHOLD`] as constraint points ([`LiftProblem::with_constraint_times`]) and solve
/// again from that point, at most [`MAX_REFINEMENTS`] times; `sol` becomes the last solve's
/// (iterations and time summed). Returns the number of constraint points added, and the last
/// check's sampling when it was made at the final `sol.x` (the assessment of that point then
/// reuses it).
fn refine_dense(
    problem: &mut LiftProblem,
    n: usize,
    mut extra: Vec<f64>,
    sol: &mut solver::Solution,
    options: &PredictOptions,
    solve: &SolveFn<'_>,
) -> (usize, Option<DenseSample>) {
    let times = dense_times(problem, options.dense_factor);
    let mut sample = None;
    for _ in 0..MAX_REFINEMENTS {
        let converged = matches!(sol.status, SolveStatus::Converged | SolveStatus::Acceptable);
        if !converged || sol.x.len() != n {
            break;
        }
        let violations = problem.violations(&sol.x);
        let grid_worst = violations.iter().map(|v| v.1).fold(0.0, f64::max);
        if grid_worst > FEASIBILITY_TOLERANCE {
            break;
        }
        let Ok(points) = problem.quantities_at(&sol.x, &times) else {
            break;
        };
        let check = dense_check(problem, &times, &points);
        // Valid until `sol` changes below.
        sample = Some(DenseSample {
            x: sol.x.clone(),
            violations,
            points,
        });
        if check.worst <= DENSE_TOLERANCE {
            break;
        }
        let before = extra.len();
        for t in check.refine_times {
            if !extra.iter().any(|e| (e - t).abs() < 1e-9) {
                extra.push(t);
            }
        }
        if extra.len() == before {
            break;
        }
        let Ok(mut refined) = problem.with_constraint_times(&extra) else {
            break;
        };
        // (A re-solve stopped by percentile's stall watch near feasibility used to be
        // continued once here, random-151; the watch no longer compares with the start's
        // near-zero violation, src/percentile/stall.rs, and random-151 converges to -1.458
        // without it.)
        let next = solve(&mut refined, &sol.x, &options.solver);
        problem.evaluations += refined.evaluations;
        let (iterations, time) = (sol.iterations, sol.solve_time_s);
        *sol = next;
        sample = None;
        sol.iterations += iterations;
        sol.solve_time_s += time;
    }
    (extra.len(), sample)
}

/// Our own check's recomputation at one design point: the grid violations
/// ([`LiftProblem::violations`]) and the dense sampling
/// (`quantities_at(x, dense_times(problem, options.dense_factor))`), kept so that the
/// assessment of the same point does not compute them again.
struct DenseSample {
    x: Vec<f64>,
    violations: Vec<(Family, f64)>,
    points: Vec<PointQuantities<f64>>,
}

/// The constraint points a warm start carries over: when `x0` is feasible on the grid, the
/// dense samples between the grid points where a row is within [`REFINE_THRESHOLD`] of its
/// bound (and not beyond it by more than [`FEASIBILITY_TOLERANCE`]). A start from a refined optimum then keeps the constraint points that
/// made it feasible between the grid points, and converges at once instead of leaving and
/// refining again. Empty for a start infeasible on the grid (e.g. a cold guess).
fn warm_constraint_times(problem: &LiftProblem, x0: &[f64], options: &PredictOptions) -> Vec<f64> {
    if x0.len() != solver::Nlp::n_vars(problem) {
        return Vec::new();
    }
    let grid_worst = problem
        .violations(x0)
        .iter()
        .map(|v| v.1)
        .fold(0.0, f64::max);
    if grid_worst > FEASIBILITY_TOLERANCE {
        return Vec::new();
    }
    let times = dense_times(problem, options.dense_factor);
    let Ok(points) = problem.quantities_at(x0, &times) else {
        return Vec::new();
    };
    let bounds = problem.point_row_bounds();
    let grid = problem.times_s();
    let mut rows = vec![0.0; bounds.len()];
    let mut out = Vec::new();
    for (p, t) in points.iter().zip(&times) {
        if grid.iter().any(|g| (g - t).abs() < 1e-9) {
            continue;
        }
        problem.point_rows(p, &mut rows);
        // Violations the check tolerates between the grid points (above the grid's own
        // tolerance) are left out: as constraint points they would move the optimum.
        let near = rows.iter().zip(&bounds).any(|(v, (fam, lo, hi))| {
            let slack = (v - lo).min(hi - v);
            *fam != Family::FootContact
                && (-FEASIBILITY_TOLERANCE..=REFINE_THRESHOLD).contains(&slack)
        });
        if near {
            out.push(*t);
        }
    }
    out
}

/// A point found without an effort solve (e.g. by the feasibility phase), checked by us: feasible
/// if every constraint holds within [`FEASIBILITY_TOLERANCE`], otherwise infeasible.
pub fn checked_point(problem: &LiftProblem, x: Vec<f64>, options: &PredictOptions) -> Prediction {
    let status = |worst: f64| {
        if worst <= FEASIBILITY_TOLERANCE {
            PredictionStatus::Feasible
        } else {
            PredictionStatus::Infeasible
        }
    };
    let mut p = assess_point(
        problem,
        x,
        options,
        &status,
        PredictionStatus::Infeasible,
        None,
    );
    p.solver_status = "not solved: a feasibility-phase point checked by dynlift".into();
    p
}

/// Everything our own check says about design point x; `status` maps the worst violation on
/// the grid to a verdict, and a feasible one becomes `dense_failure` when the dense check finds
/// a violation above [`DENSE_TOLERANCE`] between the grid points. `sample`: the same check's
/// recomputation if already made (used only when made at x, bit for bit).
fn assess_point(
    problem: &LiftProblem,
    x: Vec<f64>,
    options: &PredictOptions,
    status: &dyn Fn(f64) -> PredictionStatus,
    dense_failure: PredictionStatus,
    sample: Option<DenseSample>,
) -> Prediction {
    // One dense sampling serves both the between-grid check and the active-limit spans.
    let times = dense_times(problem, options.dense_factor);
    let same_x = |s: &DenseSample| {
        s.x.len() == x.len() && s.x.iter().zip(&x).all(|(a, b)| a.to_bits() == b.to_bits())
    };
    let (violations, dense_points) = match sample.filter(same_x) {
        Some(s) => (s.violations, s.points),
        None => (
            problem.violations(&x),
            problem.quantities_at(&x, &times).unwrap_or_default(),
        ),
    };
    let worst = violations.iter().map(|v| v.1).fold(0.0, f64::max);
    let dense = dense_check(problem, &times, &dense_points);
    let mut verdict = status(worst);
    if verdict == PredictionStatus::Feasible && dense.worst > DENSE_TOLERANCE {
        verdict = dense_failure;
    }
    let active_limits = active_limits_of(problem, &times, &dense_points);
    let points = problem.evaluate_points(&x);
    let effort = effort_integral(problem, &points);
    let strength_out_of_range = points.iter().any(|p| p.strength_out_of_range);
    let tracking_active = tracking_active_of(problem, &points);
    let strength_range = strength_range_of(problem, &times, &dense_points);
    Prediction {
        status: verdict,
        solver_status: String::new(),
        backend: options.solver.backend.as_str().to_string(),
        z: problem.z_at(&x),
        objective: effort,
        effort,
        iterations: 0,
        evaluations: problem.evaluations,
        solve_time_s: 0.0,
        n_vars: solver::Nlp::n_vars(problem),
        n_cons: solver::Nlp::n_cons(problem),
        violations,
        dense_violations: dense.families,
        dense_rows: dense.rows,
        refined_points: 0,
        active_limits,
        strength_out_of_range,
        tracking_active,
        strength_range,
        x,
        starts_tried: 1,
    }
}

/// Predict the effort-optimal motion of `task` at z-score `z`, from `warm` if given.
pub fn predict(
    task: &Task,
    z: f64,
    options: &PredictOptions,
    warm: Option<&[f64]>,
) -> Result<Prediction> {
    let mut problem = TaskProblems::new(task)?.problem(Goal::Effort { z })?;
    Ok(solve_with_starts(&mut problem, warm, z, options))
}

/// The subject's model and the strength database of one task, built (and the database file
/// read) once, shared by every problem a search builds for the task: each z probe, start and
/// goal (the model/data habit of DESIGN.md: the model is immutable, each problem is a
/// workspace).
#[derive(Clone, Debug)]
pub struct TaskProblems<'a> {
    task: &'a Task,
    model: crate::model::Model,
    strength: StrengthDb,
    /// The Jacobian structures of the problems built here (the process's, shared by them).
    structures: std::sync::Arc<super::nlp::SharedStructures>,
}

impl<'a> TaskProblems<'a> {
    /// Build the task's model and load its strength database (a built-in name or a file
    /// relative to the task file). Errors: an invalid subject or an unreadable database.
    pub fn new(task: &'a Task) -> Result<Self> {
        Ok(TaskProblems {
            task,
            model: crate::model::Model::new(&task.subject)?,
            strength: super::formulation::load_strength(task)?,
            structures: super::nlp::process_structures(),
        })
    }

    /// `problem` sharing this task's Jacobian structures.
    fn sharing(&self, mut problem: LiftProblem) -> LiftProblem {
        problem.structures = std::sync::Arc::clone(&self.structures);
        problem
    }

    /// The task these problems are built for.
    pub fn task(&self) -> &'a Task {
        self.task
    }

    /// A fresh problem of `goal` over the shared model and database.
    pub fn problem(&self, goal: Goal) -> Result<LiftProblem> {
        LiftProblem::new(self.task, self.model.clone(), self.strength.clone(), goal)
            .map(|p| self.sharing(p))
    }

    /// A problem of `goal` for `variant`, a variant of the task with the same subject and
    /// strength database (e.g. another box weight or duration), over the shared model and
    /// database. Errors: as [`LiftProblem::new`]; a variant with another subject or
    /// database is refused.
    pub fn problem_with(&self, variant: &Task, goal: Goal) -> Result<LiftProblem> {
        if variant.subject != self.task.subject
            || variant.strength.database != self.task.strength.database
        {
            return Err(crate::Error::input(
                format!("task {}", variant.name),
                "subject, strength.database",
                "a variant must keep the subject and the strength database of the task its model was built for",
            ));
        }
        LiftProblem::new(variant, self.model.clone(), self.strength.clone(), goal)
            .map(|p| self.sharing(p))
    }

    /// Number of spline variables of the task's problems (the design variables without z).
    pub fn spline_len(&self) -> Result<usize> {
        let p = self.problem(Goal::Effort { z: 0.0 })?;
        Ok(p.n_spline_dofs() * p.n_free_per_dof())
    }
}

/// Solve from `warm` (if given) or the generic initial guess; if that does not reach a point
/// our check calls feasible and `options.multi_start` is on, from starts whose start and end
/// postures come from the posture predictor (squat, mixed, stoop; upright end), in that fixed
/// order. Returns the first feasible result, or else the one with the smallest violation.
pub fn solve_with_starts(
    problem: &mut LiftProblem,
    warm: Option<&[f64]>,
    z0: f64,
    options: &PredictOptions,
) -> Prediction {
    solve_with_starts_with(problem, warm, z0, options, &solver::solve)
}

/// [`solve_with_starts`] with a given solve function (e.g. one that stops a stalled solve).
pub fn solve_with_starts_with(
    problem: &mut LiftProblem,
    warm: Option<&[f64]>,
    z0: f64,
    options: &PredictOptions,
    solve: &SolveFn<'_>,
) -> Prediction {
    let n = solver::Nlp::n_vars(problem);
    let first = match warm {
        Some(w) if w.len() == n => w.to_vec(),
        _ => problem.initial_guess(z0),
    };
    let mut best = solve_problem_with(problem, &first, options, solve);
    let mut tried = 1;
    if !best.is_feasible() && options.multi_start {
        for start in predicted_starts(problem, z0) {
            tried += 1;
            let p = solve_problem_with(problem, &start, options, solve);
            if p.is_feasible() || p.worst_violation().1 < best.worst_violation().1 {
                best = p;
            }
            if best.is_feasible() {
                break;
            }
        }
    }
    best.starts_tried = tried;
    best.evaluations = problem.evaluations;
    best
}

/// Initial design points from predicted start postures (squat, mixed, stoop) and the upright
/// end posture for the problem's hand targets and box; strategies the posture predictor
/// cannot satisfy are skipped.
fn predicted_starts(problem: &LiftProblem, z0: f64) -> Vec<Vec<f64>> {
    ["squat", "mixed", "stoop"]
        .into_iter()
        .filter_map(|name| named_start(problem, name, z0).ok())
        .collect()
}

/// The names of the deterministic starts [`named_start`] builds, in the order the certified
/// search tries them: the generic guess, then postures predicted with the squat, stoop and
/// mixed strategies, and a free one (see [`named_start`]).
pub const NAMED_STARTS: [&str; 5] = ["generic", "squat", "stoop", "mixed", "free"];

/// Deviation weight (rad⁻²) of the "free" predicted start posture: small, so the static effort
/// chooses the posture rather than a strategy's reference.
pub const FREE_POSTURE_DEVIATION_WEIGHT: f64 = 1e-3;

/// A named initial design point for `problem` (z at `z0` for the minimum-z goal):
/// - `generic`: [`LiftProblem::initial_guess`];
/// - `squat`, `stoop`, `mixed`: the start posture predicted with that strategy at the start
///   hand target (box held), the upright posture predicted at the end target;
/// - `free`: as the strategies, but the start posture minimises the static effort with only a
///   [`FREE_POSTURE_DEVIATION_WEIGHT`] pull towards the mixed reference.
///
/// Tracked postures take precedence where given. Errors: an unknown name, or a posture the
/// predictor could not satisfy.
pub fn named_start(problem: &LiftProblem, name: &str, z0: f64) -> Result<Vec<f64>> {
    if name == "generic" {
        return Ok(problem.initial_guess(z0));
    }
    let (start, end) = predicted_postures(problem, name)?;
    Ok(problem.initial_guess_from(start, end, z0))
}

/// The predicted start and end postures (the six posture joints' angles, rad) of the named
/// start `name` (`squat`, `stoop`, `mixed` or `free`; see [`named_start`]).
fn predicted_postures(problem: &LiftProblem, name: &str) -> Result<([f64; 6], [f64; 6])> {
    let end = predicted_end_posture(problem)?;
    Ok((predicted_start_posture(problem, name)?, end))
}

/// The posture predictor's options for `problem`'s box.
fn posture_options(problem: &LiftProblem) -> crate::posture::predict::PostureOptions {
    crate::posture::predict::PostureOptions {
        box_depth_m: 2.0 * problem.box_radius_m,
        ..Default::default()
    }
}

/// The upright posture (the six posture joints' angles, rad) predicted at the end hand target
/// with the box held: the end posture of every posture start of [`named_start`]. It does not
/// depend on the start's name or on z, so a search may predict it once.
pub fn predicted_end_posture(problem: &LiftProblem) -> Result<[f64; 6]> {
    use crate::posture::predict::{predict_posture_with, Strategy};
    let weight = problem.box_mass_kg * crate::GRAVITY_M_S2;
    let end = predict_posture_with(
        &problem.model,
        problem.hand_targets[1],
        Strategy::Upright,
        weight,
        &posture_options(problem),
    )?;
    Ok(end.q)
}

/// The start posture (the six posture joints' angles, rad) of the posture start `name`
/// (`squat`, `stoop`, `mixed` or `free`; see [`named_start`]) predicted at the start hand
/// target with the box held. It does not depend on z, so a search may predict it once.
pub fn predicted_start_posture(problem: &LiftProblem, name: &str) -> Result<[f64; 6]> {
    use crate::posture::predict::{predict_posture_with, Strategy};
    let weight = problem.box_mass_kg * crate::GRAVITY_M_S2;
    let mut options = posture_options(problem);
    let strategy = match name {
        "squat" => Strategy::Squat,
        "stoop" => Strategy::Stoop,
        "mixed" => Strategy::Mixed,
        "free" => {
            options.deviation_weights = [FREE_POSTURE_DEVIATION_WEIGHT; 6];
            Strategy::Mixed
        }
        other => {
            return Err(crate::Error::input(
                "start",
                "name",
                format!(
                    "unknown start {other:?}; known: {}",
                    NAMED_STARTS.join(", ")
                ),
            ))
        }
    };
    let start = predict_posture_with(
        &problem.model,
        problem.hand_targets[0],
        strategy,
        weight,
        &options,
    )?;
    Ok(start.q)
}

/// The arm joints that the certified search's `tucked` start
/// ([`crate::percentile::certified::TUCKED_START`]) holds at an edge of their valid strength range.
pub const TUCKED_JOINTS: [crate::model::Dof; 2] =
    [crate::model::Dof::Shoulder, crate::model::Dof::Elbow];

/// The model angles (rad) of [`TUCKED_JOINTS`] at the flexion edge of the valid angle range
/// of their strength surfaces (both directions' ranges intersected,
/// [`super::problem::valid_strength_ranges`]), with each joint's index among the six
/// posture joints ([`crate::model::Dof::DRIVEN`]).
pub fn arm_edges(problem: &LiftProblem) -> Result<Vec<(usize, f64)>> {
    use super::problem::{valid_strength_ranges, STRENGTH_JOINTS};
    let ranges = valid_strength_ranges(&problem.strength);
    let mut out = Vec::new();
    for dof in TUCKED_JOINTS {
        let k = STRENGTH_JOINTS
            .iter()
            .position(|(d, _)| *d == dof)
            .expect("the arm joints have strength surfaces");
        let j = crate::model::Dof::DRIVEN
            .iter()
            .position(|d| *d == dof)
            .expect("the arm joints are posture joints");
        let anatomy = problem
            .model
            .joint_anatomy(dof)
            .expect("the arm joints are body joints");
        let flexion_edge = ranges[k].0[1];
        if !flexion_edge.is_finite() {
            return Err(crate::Error::input(
                "strength",
                "angle_range_rad",
                format!("{} has no finite flexion edge", dof.name()),
            ));
        }
        // flexion = sign·(q − neutral) ⇒ q = neutral + flexion·sign (sign = ±1).
        out.push((j, anatomy.neutral_rad + flexion_edge * anatomy.flexion_sign));
    }
    Ok(out)
}

/// The `tucked` start's initial motion for `problem` (z at `z0` for the minimum-z goal): the
/// `free` start's predicted start and upright end postures with [`TUCKED_JOINTS`] at their
/// flexion edge ([`arm_edges`]) at start, middle and end (tracked postures take precedence),
/// in either formulation ([`LiftProblem::initial_guess_from`]).
pub fn tucked_start(problem: &LiftProblem, z0: f64) -> Result<Vec<f64>> {
    let (start, end) = predicted_postures(problem, "free")?;
    tucked_from_postures(problem, start, end, z0)
}

/// [`tucked_start`] from the `free` start's predicted start and end postures (rad, as
/// [`predicted_start_posture`] and [`predicted_end_posture`] give them), for a search that
/// predicts them once.
pub fn tucked_from_postures(
    problem: &LiftProblem,
    mut start: [f64; 6],
    mut end: [f64; 6],
    z0: f64,
) -> Result<Vec<f64>> {
    for (j, q) in arm_edges(problem)? {
        start[j] = q;
        end[j] = q;
    }
    Ok(problem.initial_guess_from(start, end, z0))
}

fn effort_integral(problem: &LiftProblem, points: &[PointQuantities<f64>]) -> f64 {
    let w = crate::motion::quadrature_weights(points.len(), problem.duration_s)
        .expect("grid validated with the task");
    points.iter().zip(&w).map(|(p, w)| w * p.effort).sum()
}

fn dense_times(problem: &LiftProblem, factor: usize) -> Vec<f64> {
    let n = (problem.n_points() - 1) * factor.max(1) + 1;
    (0..n)
        .map(|i| problem.duration_s * i as f64 / (n - 1) as f64)
        .collect()
}

/// Tracked angles at the edge of their band, from the grid points.
fn tracking_active_of(problem: &LiftProblem, points: &[PointQuantities<f64>]) -> Vec<TrackedAngle> {
    let last = points.len().saturating_sub(1);
    let mut out = Vec::new();
    for &(k, j, target) in problem.posture_rows() {
        let Some(p) = points.get(k) else { continue };
        let dof = super::task::POSTURE_JOINTS[j];
        let q = p.state.q[dof.index()];
        if (q - target).abs() >= problem.tolerance_rad - TRACKING_ACTIVE_TOLERANCE_RAD {
            out.push(TrackedAngle {
                joint: dof.name().to_string(),
                posture: if k == 0 {
                    "start"
                } else if k == last {
                    "end"
                } else {
                    "mid"
                }
                .to_string(),
                angle_deg: q.to_degrees(),
                target_deg: target.to_degrees(),
            });
        }
    }
    out
}

/// The farthest excursion outside each enforced strength surface's valid angle and velocity
/// range over dense samples `points` at `times`.
fn strength_range_of(
    problem: &LiftProblem,
    times: &[f64],
    points: &[PointQuantities<f64>],
) -> Vec<RangeExcursion> {
    let mut out: Vec<RangeExcursion> = Vec::new();
    for (k, (dof, joint)) in STRENGTH_JOINTS.iter().enumerate() {
        if !problem.strength_mask[k] {
            continue;
        }
        let anatomy = problem.model.joint_anatomy(*dof).expect("body joint");
        for positive in [true, false] {
            let entry = problem.strength.entry(*joint, positive);
            let direction = format!("{} {}", joint.name(), entry.direction.name());
            for variable in ["angle", "velocity"] {
                let range = if variable == "angle" {
                    entry.angle_range_rad
                } else {
                    entry.velocity_range_rad_s
                };
                let mut worst: Option<(f64, f64, f64)> = None; // (distance, value, t)
                for (p, t) in points.iter().zip(times) {
                    let i = dof.index();
                    let v = if variable == "angle" {
                        anatomy.flexion_angle(p.state.q[i])
                    } else {
                        entry.surface_velocity(anatomy.flexion_velocity(p.state.qd[i]))
                    };
                    let d = (range[0] - v).max(v - range[1]);
                    if d > 1e-9 && worst.is_none_or(|w| d > w.0) {
                        worst = Some((d, v, *t));
                    }
                }
                if let Some((d, v, t)) = worst {
                    out.push(RangeExcursion {
                        joint: joint.name().to_string(),
                        direction: direction.clone(),
                        variable: variable.to_string(),
                        value: v.to_degrees(),
                        range: range.map(f64::to_degrees),
                        distance: d.to_degrees(),
                        at_s: t,
                    });
                }
            }
        }
    }
    out
}

/// The dense check: every per-point row (but foot contact) at dense samples `points` at
/// `times`, against its bounds.
fn dense_check(
    problem: &LiftProblem,
    times: &[f64],
    points: &[PointQuantities<f64>],
) -> DenseCheck {
    let bounds = problem.point_row_bounds();
    let names = problem.point_row_names();
    let mut rows = vec![0.0; bounds.len()];
    // Per row: worst violation and its time.
    let mut worst_row = vec![(0.0f64, 0.0f64); bounds.len()];
    let mut refine_times = Vec::new();
    for (p, t) in points.iter().zip(times) {
        problem.point_rows(p, &mut rows);
        let mut refine = false;
        for (r, (v, (fam, lo, hi))) in rows.iter().zip(&bounds).enumerate() {
            if *fam == Family::FootContact {
                continue;
            }
            let viol = if v.is_nan() {
                f64::INFINITY
            } else {
                (lo - v).max(v - hi).max(0.0)
            };
            if viol > worst_row[r].0 {
                worst_row[r] = (viol, *t);
            }
            refine |= viol > REFINE_THRESHOLD;
        }
        if refine {
            refine_times.push(*t);
        }
    }
    let families = [
        Family::Strength,
        Family::JointAngle,
        Family::Zmp,
        Family::VerticalGrf,
        Family::Collision,
        Family::Floor,
        Family::StrengthRange,
    ]
    .into_iter()
    .map(|f| {
        let w = worst_row
            .iter()
            .zip(&bounds)
            .filter(|(_, b)| b.0 == f)
            .map(|(w, _)| w.0)
            .fold(0.0, f64::max);
        (f, w)
    })
    .collect();
    let worst = worst_row.iter().map(|w| w.0).fold(0.0, f64::max);
    let rows = worst_row
        .iter()
        .zip(&bounds)
        .zip(&names)
        .filter(|((w, _), _)| w.0 > DENSE_TOLERANCE)
        .map(|((w, b), name)| DenseViolation {
            family: b.0,
            row: name.clone(),
            value: w.0,
            at_s: w.1,
        })
        .collect();
    DenseCheck {
        families,
        rows,
        worst,
        refine_times,
    }
}

/// Spans over which a strength limit binds (ratio within [`ACTIVE_LIMIT_TOLERANCE`] of 0 or 1),
/// from dense samples.
pub fn active_limits(problem: &LiftProblem, x: &[f64], factor: usize) -> Vec<ActiveLimit> {
    let times = dense_times(problem, factor);
    match problem.quantities_at(x, &times) {
        Ok(points) => active_limits_of(problem, &times, &points),
        Err(_) => Vec::new(),
    }
}

/// [`active_limits`] from samples `points` at `times`.
fn active_limits_of(
    problem: &LiftProblem,
    times: &[f64],
    points: &[PointQuantities<f64>],
) -> Vec<ActiveLimit> {
    let mut out = Vec::new();
    for (k, (dof, _)) in STRENGTH_JOINTS.iter().enumerate() {
        if !problem.strength_mask[k] {
            continue;
        }
        let anatomy = problem.model.joint_anatomy(*dof).expect("body joint");
        for upper in [true, false] {
            let mut start: Option<f64> = None;
            for (i, p) in points.iter().enumerate() {
                let r = p.strength_ratio(k);
                let on = if upper {
                    r >= 1.0 - ACTIVE_LIMIT_TOLERANCE
                } else {
                    r <= ACTIVE_LIMIT_TOLERANCE
                };
                let t = times[i];
                match (on, start) {
                    (true, None) => start = Some(t),
                    (false, Some(s)) => {
                        out.push(limit(anatomy, upper, s, times[i - 1]));
                        start = None;
                    }
                    _ => {}
                }
            }
            if let Some(s) = start {
                out.push(limit(anatomy, upper, s, *times.last().expect("times")));
            }
        }
    }
    out.sort_by(|a, b| a.start_s.total_cmp(&b.start_s));
    out
}

fn limit(
    anatomy: &crate::model::JointAnatomy,
    upper: bool,
    start_s: f64,
    end_s: f64,
) -> ActiveLimit {
    ActiveLimit {
        joint: anatomy.dof.name().to_string(),
        direction: anatomy.direction_name(if upper { 1.0 } else { -1.0 }),
        limit: if upper { "upper" } else { "lower" }.to_string(),
        start_s,
        end_s,
    }
}

/// Sampled time series of a predicted motion for output files and figures.
#[derive(Clone, Debug, Serialize)]
pub struct TimeSeries {
    /// Times, s.
    pub t: Vec<f64>,
    /// Coordinates of all DOF per sample.
    pub q: Vec<[f64; NDOF]>,
    /// Velocities.
    pub qd: Vec<[f64; NDOF]>,
    /// Accelerations.
    pub qdd: Vec<[f64; NDOF]>,
    /// Torques (GRF applied), N·m; global entries are residuals.
    pub tau: Vec<[f64; NDOF]>,
    /// Dynamic strength limits (lower, upper) at the prediction's z of the six limited joints.
    pub dynamic_limits: Vec<[(f64, f64); 6]>,
    /// Static strength limits at the same z (constant surfaces), if a static database exists.
    pub static_limits: Option<Vec<[(f64, f64); 6]>>,
    /// GRF horizontal and vertical, N.
    pub grf: Vec<[f64; 2]>,
    /// ZMP forward position, m.
    pub zmp: Vec<f64>,
    /// Foot support region, heel and toe positions, m.
    pub fsr: (f64, f64),
    /// Hand (grip) position per sample, m.
    pub hand: Vec<[f64; 2]>,
}

/// Sample the predicted motion of `problem` at x on `n` evenly spaced times.
pub fn time_series(
    problem: &LiftProblem,
    x: &[f64],
    n: usize,
    static_db: Option<&StrengthDb>,
) -> Result<TimeSeries> {
    let n = n.max(2);
    let times: Vec<f64> = (0..n)
        .map(|i| problem.duration_s * i as f64 / (n - 1) as f64)
        .collect();
    let points = problem.quantities_at(x, &times)?;
    let z = problem.z_at(x);
    let static_limits = static_db.map(|db| {
        points
            .iter()
            .map(|p| {
                std::array::from_fn(|k| {
                    let (dof, joint) = STRENGTH_JOINTS[k];
                    let a = problem.model.joint_anatomy(dof).expect("body joint");
                    let i = dof.index();
                    let l = db.limits(
                        joint,
                        &problem.body,
                        a.flexion_angle(p.state.q[i]),
                        a.flexion_velocity(p.state.qd[i]),
                        z,
                    );
                    (l.lower, l.upper)
                })
            })
            .collect()
    });
    Ok(TimeSeries {
        t: times,
        q: points.iter().map(|p| p.state.q).collect(),
        qd: points.iter().map(|p| p.state.qd).collect(),
        qdd: points.iter().map(|p| p.state.qdd).collect(),
        tau: points.iter().map(|p| p.tau).collect(),
        dynamic_limits: points.iter().map(|p| p.limits).collect(),
        static_limits,
        grf: points.iter().map(|p| p.grf).collect(),
        zmp: points.iter().map(|p| p.zmp).collect(),
        fsr: (problem.sole_ground[0][0], problem.sole_ground[2][0]),
        hand: points.iter().map(|p| p.hand).collect(),
    })
}
