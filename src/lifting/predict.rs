//! One motion prediction: build the problem, solve it, and check the answer ourselves. A result
//! is called feasible only after every constraint has been recomputed by our own code at the
//! returned point and found within [`FEASIBILITY_TOLERANCE`].

use super::formulation::{Family, Goal, LiftProblem, PointQuantities, STRENGTH_JOINTS};
use super::task::Task;
use crate::error::Result;
use crate::model::NDOF;
use crate::solver::{self, Backend, SolveStatus, SolverSettings};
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
        for (f, v) in &self.dense_violations {
            if *v > DENSE_TOLERANCE {
                out.push(format!(
                    "between the grid points {} is violated by up to {v:.2e} (tolerance {DENSE_TOLERANCE:.0e}; the grid points themselves are checked to {FEASIBILITY_TOLERANCE:.0e})",
                    f.name()
                ));
            }
        }
        out
    }
}

/// Violations between grid points (the dense check) above this are reported in the text
/// output, in each row's unit.
pub const DENSE_TOLERANCE: f64 = 1e-3;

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
#[derive(Clone, Debug)]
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
        let backend = match o.backend.as_str() {
            "ipopt" => Backend::Ipopt,
            _ => Backend::Sqp,
        };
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
    /// Largest strength/ZMP/angle/collision/floor violation between grid points (dense samples;
    /// reported, not part of the feasibility verdict, which is on the grid as formulated).
    pub dense_violations: Vec<(Family, f64)>,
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
    let sol = solve(problem, x0, &options.solver);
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
    let mut p = assess_point(problem, x, options, &status);
    p.solver_status = sol.backend_status.clone();
    p.objective = sol.objective;
    p.iterations = sol.iterations;
    p.solve_time_s = sol.solve_time_s;
    p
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
    let mut p = assess_point(problem, x, options, &status);
    p.solver_status = "not solved: a feasibility-phase point checked by dynlift".into();
    p
}

/// Everything our own check says about design point x; `status` maps the worst violation to
/// a verdict.
fn assess_point(
    problem: &LiftProblem,
    x: Vec<f64>,
    options: &PredictOptions,
    status: &dyn Fn(f64) -> PredictionStatus,
) -> Prediction {
    let violations = problem.violations(&x);
    let worst = violations.iter().map(|v| v.1).fold(0.0, f64::max);
    // One dense sampling serves both the between-grid check and the active-limit spans.
    let times = dense_times(problem, options.dense_factor);
    let dense_points = problem.quantities_at(&x, &times).unwrap_or_default();
    let dense = dense_check(problem, &dense_points);
    let active_limits = active_limits_of(problem, &times, &dense_points);
    let points = problem.evaluate_points(&x);
    let effort = effort_integral(problem, &points);
    let strength_out_of_range = points.iter().any(|p| p.strength_out_of_range);
    let tracking_active = tracking_active_of(problem, &points);
    let strength_range = strength_range_of(problem, &times, &dense_points);
    Prediction {
        status: status(worst),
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
        dense_violations: dense,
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
}

impl<'a> TaskProblems<'a> {
    /// Build the task's model and load its strength database (a built-in name or a file
    /// relative to the task file). Errors: an invalid subject or an unreadable database.
    pub fn new(task: &'a Task) -> Result<Self> {
        Ok(TaskProblems {
            task,
            model: crate::model::Model::new(&task.subject)?,
            strength: super::formulation::load_strength(task)?,
        })
    }

    /// The task these problems are built for.
    pub fn task(&self) -> &'a Task {
        self.task
    }

    /// A fresh problem of `goal` over the shared model and database.
    pub fn problem(&self, goal: Goal) -> Result<LiftProblem> {
        LiftProblem::new(self.task, self.model.clone(), self.strength.clone(), goal)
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
    use crate::posture::predict::{predict_posture_with, PostureOptions, Strategy};
    if name == "generic" {
        return Ok(problem.initial_guess(z0));
    }
    let weight = problem.box_mass_kg * crate::GRAVITY_M_S2;
    let mut options = PostureOptions {
        box_depth_m: 2.0 * problem.box_radius_m,
        ..PostureOptions::default()
    };
    let end = predict_posture_with(
        &problem.model,
        problem.hand_targets[1],
        Strategy::Upright,
        weight,
        &options,
    )?;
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
    Ok(problem.initial_guess_from(start.q, end.q, z0))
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

/// Largest violation of the per-point families over dense samples `points`.
fn dense_check(problem: &LiftProblem, points: &[PointQuantities<f64>]) -> Vec<(Family, f64)> {
    let mut worst = [0.0f64; 6];
    let fsr = (problem.sole_ground[0][0], problem.sole_ground[2][0]);
    for p in points {
        for (k, (dof, _)) in STRENGTH_JOINTS.iter().enumerate() {
            let r = p.strength_ratio(k);
            if problem.strength_mask[k] {
                worst[0] = worst[0].max((-r).max(r - 1.0).max(0.0));
            }
            let (ql, qh) = problem.model.joint_limits[dof.index()];
            let q = p.state.q[dof.index()];
            worst[1] = worst[1].max((ql - q).max(q - qh).max(0.0));
        }
        worst[2] = worst[2].max((fsr.0 - p.zmp).max(p.zmp - fsr.1).max(0.0));
        worst[3] = worst[3].max((-p.grf[1]).max(0.0));
        for c in p.collision {
            worst[4] = worst[4].max((-c).max(0.0));
        }
        for f in p.floor {
            worst[5] = worst[5].max((-f).max(0.0));
        }
    }
    vec![
        (Family::Strength, worst[0]),
        (Family::JointAngle, worst[1]),
        (Family::Zmp, worst[2]),
        (Family::VerticalGrf, worst[3]),
        (Family::Collision, worst[4]),
        (Family::Floor, worst[5]),
    ]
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
