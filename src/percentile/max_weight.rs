//! The heaviest box a worker of a given strength can lift in a task.
//!
//! Two searches ([`MaxWeightMethod`]):
//! - [`MaxWeightMethod::Secant`] (the default): z*(W), the smallest z-score at which a box of
//!   weight W can be lifted, grows with W, and the heaviest box at z is where z*(W) = z. A
//!   regula-falsi root-find (Illinois) on z*(W) − z, each z*(W) a minimum-z solve (z a design
//!   variable, as in the direct percentile search) warm-started from the nearest weight solved,
//!   closes a bracket [W_lo, W_hi] with W_hi − W_lo ≤ the tolerance: at W_lo a motion is
//!   feasible at z (dynlift's own check), at W_hi the minimum-z solve found no motion below
//!   some z*(W_hi) > z. Then one effort solve at W_lo gives the effort-optimal motion there.
//! - [`MaxWeightMethod::Bisect`]: bisection on the box weight, each weight an effort solve at
//!   z (with the task's multi-start), warm-started from the heaviest feasible motion.
//!
//! Both searches are local, as every search on this non-convex problem is: the infeasible end
//! of the bracket is "no start tried found a motion", not a proof.
//!
//! Both stop on [`MaxWeightSettings::cancel`] (checked between probes and, through
//! [`super::cancel::cancellable`], inside every solve) with [`crate::Error::Cancelled`], never a
//! partial answer.

use super::cancel::{cancellable, Cancel};
use crate::error::Result;
use crate::lifting::formulation::Z_BOUNDS;
use crate::lifting::formulation::{Family, Goal};
use crate::lifting::predict::{
    checked_point, solve_problem_with, solve_with_starts_with, PredictOptions, Prediction, SolveFn,
    TaskProblems,
};
use crate::lifting::{LiftProblem, Task};
use crate::solver::{Solution, SolveStatus, SolverSettings};
use serde::Serialize;
use std::time::Instant;

/// How to search for the heaviest box.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MaxWeightMethod {
    /// Regula falsi (Illinois) on z*(W) − z with minimum-z solves, then one effort solve at
    /// the heaviest feasible weight (default).
    #[default]
    Secant,
    /// Bisection on the box weight with effort solves at z.
    Bisect,
}

impl MaxWeightMethod {
    /// Name used on the command line and in files.
    pub fn name(self) -> &'static str {
        match self {
            MaxWeightMethod::Secant => "secant",
            MaxWeightMethod::Bisect => "bisect",
        }
    }
}

/// Settings of a max-weight search ([`max_weight`]).
#[derive(Clone, Debug)]
pub struct MaxWeightSettings {
    /// The worker's z-score (within [`Z_BOUNDS`]).
    pub z: f64,
    /// Upper end of the search on the box weight, N (1 to
    /// [`crate::lifting::task::MAX_BOX_WEIGHT_N`]; default the latter).
    pub max_weight_n: f64,
    /// Width of the final bracket on the weight, N (0.01 to 100; default 0.5).
    pub tolerance_n: f64,
    /// Which search (default [`MaxWeightMethod::Secant`]).
    pub method: MaxWeightMethod,
    /// Options of each solve.
    pub predict: PredictOptions,
    /// Stops the search with [`crate::Error::Cancelled`] once cancelled from any thread
    /// (default: a fresh handle nobody else holds, so never).
    pub cancel: Cancel,
}

impl MaxWeightSettings {
    /// Defaults for a task at z-score `z` (its solver settings), checked.
    pub fn for_task(task: &Task, z: f64) -> Result<Self> {
        MaxWeightSettings {
            z,
            max_weight_n: crate::lifting::task::MAX_BOX_WEIGHT_N,
            tolerance_n: 0.5,
            method: MaxWeightMethod::default(),
            predict: PredictOptions::from_task(task)?,
            cancel: Cancel::new(),
        }
        .validated()
    }

    /// These settings with the weight range's upper end and the tolerance, checked.
    pub fn with_weights(mut self, max_weight_n: f64, tolerance_n: f64) -> Result<Self> {
        self.max_weight_n = max_weight_n;
        self.tolerance_n = tolerance_n;
        self.validated()
    }

    /// These settings with the search method.
    pub fn with_method(mut self, method: MaxWeightMethod) -> Self {
        self.method = method;
        self
    }

    /// These settings, stopped when `cancel` (or a clone of it) is cancelled.
    pub fn with_cancel(mut self, cancel: Cancel) -> Self {
        self.cancel = cancel;
        self
    }

    /// The settings if they are valid; otherwise an error naming the field and its range.
    pub fn validated(self) -> Result<Self> {
        use crate::error::check_range;
        let source = "max-weight search";
        check_range(source, "z", self.z, Z_BOUNDS.0, Z_BOUNDS.1, "")?;
        let top = crate::lifting::task::MAX_BOX_WEIGHT_N;
        check_range(source, "max_weight_n", self.max_weight_n, 1.0, top, "N")?;
        check_range(source, "tolerance_n", self.tolerance_n, 0.01, 100.0, "N")?;
        Ok(self)
    }
}

/// One box weight the search tried.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct WeightProbe {
    /// Box weight, N.
    pub weight_n: f64,
    /// Whether a motion feasible at the worker's z was found (dynlift's own check).
    pub feasible: bool,
    /// The secant search's minimum z at this weight (z*(W), a local minimum; clipped at the
    /// lower end of the z range); `None` for the bisection's probes, or when the minimum-z
    /// solve found no feasible motion at any z up to the upper end of the range.
    pub z_star: Option<f64>,
    /// Solver iterations of the solve whose point was kept at this weight.
    pub iterations: usize,
    /// Starts tried at this weight.
    pub starts: usize,
    /// Wall time of the solves at this weight, s.
    pub solve_time_s: f64,
    /// Whether z*(W) is the certified percentile search's (as `dynlift percentile` answers
    /// for the task at this weight): done at the task's own weight when the minimum-z solve
    /// put it above z, so that the answer never contradicts the task's own percentile.
    pub certified: bool,
}

/// The bracket the search ends with: the heaviest weight found feasible and the lightest found
/// infeasible above it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct WeightBracket {
    /// Heaviest box weight with a motion feasible at z (the answer), N.
    pub feasible_n: f64,
    /// Lightest box weight above it at which no start found a feasible motion at z, N;
    /// `None` when the top of the search range is feasible.
    pub infeasible_n: Option<f64>,
    /// At `infeasible_n`, the lowest z the minimum-z solve reached (above z); `None` for the
    /// bisection or when it found no feasible motion at any z.
    pub infeasible_z_star: Option<f64>,
}

/// The heaviest box (N) a worker of z-score `settings.z` can lift in the task, with the motion
/// at that weight, by the search `settings.method` between 0 and `settings.max_weight_n` to a
/// bracket of width `settings.tolerance_n`. The model and strength database are built once.
///
/// Once `settings.cancel` is cancelled (from any thread), returns [`crate::Error::Cancelled`]
/// within a solver iteration.
pub fn max_weight(task: &Task, settings: &MaxWeightSettings) -> Result<MaxWeightResult> {
    max_weight_using(task, settings, &crate::solver::solve)
}

/// [`max_weight`] with every solve run by `inner` (a backend, or a test double), observed for
/// the settings' cancel handle.
fn max_weight_using(
    task: &Task,
    settings: &MaxWeightSettings,
    inner: &SolveFn<'_>,
) -> Result<MaxWeightResult> {
    let settings = settings.clone().validated()?;
    settings.cancel.check()?;
    let start = Instant::now();
    let problems = TaskProblems::new(task)?;
    let watched = cancellable(&settings.cancel, inner);
    // Once cancelled, a solve the search still starts (the multi-start's next start, the dense
    // refinement) is not run at all.
    let solve = |nlp: &mut dyn crate::solver::Nlp, x0: &[f64], s: &SolverSettings| {
        if settings.cancel.is_cancelled() {
            stopped(x0, s)
        } else {
            watched(nlp, x0, s)
        }
    };
    let mut r = match settings.method {
        MaxWeightMethod::Secant => secant(task, &problems, &settings, &solve)?,
        MaxWeightMethod::Bisect => bisect(task, &problems, &settings, &solve)?,
    };
    settings.cancel.check()?;
    r.time_s = start.elapsed().as_secs_f64();
    Ok(r)
}

/// The "solution" of a solve not run because the search was cancelled: `x0`, failed.
fn stopped(x0: &[f64], s: &SolverSettings) -> Solution {
    Solution {
        status: SolveStatus::Failed("cancelled".into()),
        backend_status: "cancelled".into(),
        backend: s.backend,
        x: x0.to_vec(),
        objective: f64::NAN,
        constraint_multipliers: None,
        bound_multipliers: None,
        iterations: 0,
        evaluations: 0,
        solve_time_s: 0.0,
        max_constraint_violation: f64::NAN,
    }
}

/// Result of [`max_weight`].
#[derive(Clone, Debug, Serialize)]
pub struct MaxWeightResult {
    /// The z-score asked about.
    pub z: f64,
    /// The search used.
    pub method: MaxWeightMethod,
    /// Heaviest feasible box weight, N (`None`: not even an empty-handed lift is feasible).
    pub max_weight_n: Option<f64>,
    /// How the answer is bracketed (`None` when no weight is feasible).
    pub bracket: Option<WeightBracket>,
    /// One line on how the answer was found and how sure it is.
    pub certainty: String,
    /// When even the lift without a box is infeasible: the most violated constraint family.
    pub blocking_without_box: Option<(Family, f64)>,
    /// Whether `prediction` is the effort-optimal motion at the answer's weight (false: the
    /// effort solve there found no feasible motion, and the prediction is the secant search's
    /// minimum-z motion, checked feasible at z by dynlift).
    pub effort_optimal: bool,
    /// Every weight tried, in order.
    pub probes: Vec<WeightProbe>,
    /// Optimisations run.
    pub solves: usize,
    /// Wall time, s.
    pub time_s: f64,
    /// The motion at the heaviest feasible weight (or, with no feasible weight, the best
    /// attempt without a box).
    pub prediction: Option<Prediction>,
}

/// `task` with box weight `w`, N.
fn with_weight(task: &Task, w: f64) -> Task {
    let mut t = task.clone();
    t.box_.weight_n = w;
    t
}

/// z rounded to four places, for text: `0`, `1.2816`, not `1.2815515655446004` (the z of
/// `--percentile 90`).
fn z_text(z: f64) -> f64 {
    (z * 1e4).round() / 1e4
}

/// The certainty line of a bracket.
fn statement(method: MaxWeightMethod, z: f64, bracket: &WeightBracket, effort: bool) -> String {
    let motion = if effort {
        "its effort-optimal motion is feasible"
    } else {
        "a motion (the minimum-z one; the effort solve there found none) is feasible"
    };
    match (bracket.infeasible_n, bracket.infeasible_z_star) {
        (None, _) => format!(
            "{:.2} N, the top of the search range: {motion} at z = {} (dynlift's own check)",
            bracket.feasible_n,
            z_text(z)
        ),
        (Some(hi), Some(zs)) => format!(
            "bracketed by the {} search: at {:.2} N {motion} at z = {} (dynlift's own check); at {:.2} N the lowest z found is {} > {}. The search is local: a heavier box is not excluded, only not found.",
            method.name(),
            bracket.feasible_n,
            z_text(z),
            hi,
            z_text(zs),
            z_text(z)
        ),
        (Some(hi), None) => format!(
            "bracketed by the {} search: at {:.2} N {motion} at z = {} (dynlift's own check); at {:.2} N no start found a motion feasible at z. The search is local: a heavier box is not excluded, only not found.",
            method.name(),
            bracket.feasible_n,
            z_text(z),
            hi
        ),
    }
}

/// The result when not even the lift without a box is feasible; `zero` is the best attempt.
fn none_feasible(
    z: f64,
    method: MaxWeightMethod,
    zero: Prediction,
    probes: Vec<WeightProbe>,
    solves: usize,
) -> MaxWeightResult {
    let (blocking, violation) = zero.worst_violation();
    MaxWeightResult {
        z,
        method,
        max_weight_n: None,
        bracket: None,
        certainty: format!(
            "no motion feasible at z = {} was found even without a box ({} violated by {violation:.3e}); the search is local",
            z_text(z),
            blocking.name()
        ),
        blocking_without_box: Some((blocking, violation)),
        effort_optimal: false,
        probes,
        solves,
        time_s: 0.0,
        prediction: Some(zero),
    }
}

/// The heaviest box weight, N, within `[0, top]`, at which the motion `x` (a design point of
/// the minimum-z `problem`, z last) keeps every enforced strength limit at z-score `z`, or
/// `None` if no weight there does. For a fixed motion the joint torques are linear in the box
/// weight (the box is a point mass at the hands) and the strength limits linear in z, so each
/// strength row needs z ≥ a + b·W on the grid: three evaluations of the motion give every
/// line. Only the strength rows are considered (the ZMP and GRF rows also move with the
/// weight): a predictor for the next weight to try, never a verdict.
fn fixed_motion_root(problem: &LiftProblem, x: &[f64], z: f64, top: f64) -> Option<f64> {
    let zi = problem.z_index()?;
    let (w_a, z_a) = (problem.box_mass_kg * crate::GRAVITY_M_S2, x[zi]);
    let delta_n = 1.0;
    let at_a = problem.evaluate_points(x);
    let mut heavier = problem.clone();
    heavier.box_mass_kg += delta_n / crate::GRAVITY_M_S2;
    let at_b = heavier.evaluate_points(x);
    let mut x_c = x.to_vec();
    x_c[zi] += 1.0;
    let at_c = problem.evaluate_points(&x_c);
    let torque = |p: &crate::lifting::formulation::PointQuantities<f64>, k: usize| {
        let (lo, hi) = p.limits[k];
        lo + p.strength_ratio(k) * (hi - lo)
    };
    let (mut w_min, mut w_max) = (0.0_f64, top);
    for ((a, b), c) in at_a.iter().zip(&at_b).zip(&at_c) {
        for k in (0..6).filter(|&k| problem.strength_mask[k]) {
            let tau = torque(a, k);
            let dtau = (torque(b, k) - tau) / delta_n;
            let (lower, upper) = a.limits[k];
            let (d_lower, d_upper) = (c.limits[k].0 - lower, c.limits[k].1 - upper);
            // Each row as z ≥ line_a + line_b·(W − w_a).
            let mut rows = [None, None];
            if d_upper > 0.0 {
                rows[0] = Some((z_a + (tau - upper) / d_upper, dtau / d_upper));
            }
            if d_lower < 0.0 {
                rows[1] = Some((z_a + (lower - tau) / -d_lower, dtau / d_lower));
            }
            for (line_a, line_b) in rows.into_iter().flatten() {
                if line_b > 1e-12 {
                    w_max = w_max.min(w_a + (z - line_a) / line_b);
                } else if line_b < -1e-12 {
                    w_min = w_min.max(w_a + (z - line_a) / line_b);
                } else if line_a > z + 1e-9 {
                    return None;
                }
            }
        }
    }
    (w_min <= w_max && w_max.is_finite()).then_some(w_max)
}

/// The secant search's probes so far.
struct Probes<'a, 'p> {
    task: &'a Task,
    problems: &'a TaskProblems<'p>,
    options: &'a PredictOptions,
    /// Runs every solve (observed for `cancel`).
    solve: &'a SolveFn<'a>,
    cancel: &'a Cancel,
    z: f64,
    top: f64,
    solves: usize,
    probes: Vec<WeightProbe>,
    /// Each weight, its minimum-z prediction (z last in its `x`), and the fixed-motion root
    /// ([`fixed_motion_root`]) of its point if feasible.
    solved: Vec<(f64, Prediction, Option<f64>)>,
}

impl Probes<'_, '_> {
    /// z*(w) by a minimum-z solve, warm-started from the nearest weight solved feasibly so far
    /// (cold, with the multi-start, for the first). The weight is feasible at z when z*(w) ≤ z
    /// (a point feasible at z*(w) is feasible at any higher z: the strength limits only widen).
    /// Returns (feasible at z, f = z*(w) − z if a feasible point was found).
    fn probe(&mut self, w: f64) -> Result<(bool, Option<f64>)> {
        let t = with_weight(self.task, w);
        let mut problem = self.problems.problem_with(&t, Goal::MinZ)?;
        let warm = self
            .solved
            .iter()
            .filter(|s| s.1.is_feasible())
            .min_by(|a, b| (a.0 - w).abs().total_cmp(&(b.0 - w).abs()))
            .map(|s| s.1.x.clone());
        let t0 = Instant::now();
        self.cancel.check()?;
        let mut p =
            solve_with_starts_with(&mut problem, warm.as_deref(), 2.0, self.options, self.solve);
        self.cancel.check()?;
        self.solves += p.starts_tried;
        let mut starts = p.starts_tried;
        let above = |p: &Prediction| !p.is_feasible() || p.z > self.z;
        if warm.is_some() && above(&p) {
            // An infeasible verdict from a warm start may be the neighbour's motion family
            // running out while another exists (measured on random tasks: a chain of warm
            // starts ended at 347 N where cold effort solves were feasible up to 453 N): the
            // cold start too, keeping the lower z*.
            let mut fresh = self.problems.problem_with(&t, Goal::MinZ)?;
            let q = solve_with_starts_with(&mut fresh, None, 2.0, self.options, self.solve);
            self.cancel.check()?;
            self.solves += q.starts_tried;
            starts += q.starts_tried;
            if q.is_feasible() && (!p.is_feasible() || q.z < p.z) {
                (p, problem) = (q, fresh);
            }
        }
        let mut certified = false;
        if w == self.task.box_.weight_n && above(&p) {
            // The task's own weight: what `dynlift percentile` answers for this very task
            // decides it (its certified search, from more starts than the minimum-z solve's
            // one), so that max-weight never puts the task's own box above a z the
            // percentile search found it feasible at (measured before: 9 of 58 random tasks
            // at z = z* + 0.1, e.g. random-016: z* = −1.605 at 136 N, max-weight at −1.505
            // gave 104.9 N).
            let mut search = super::SearchSettings::for_task(&t, super::Method::Certified)?
                .with_cancel(self.cancel.clone());
            search.predict = self.options.clone();
            let r = super::find_percentile(&t, &search)?;
            self.cancel.check()?;
            self.solves += r.solves;
            starts += r.solves;
            let n = problem.n_spline_dofs() * problem.n_free_per_dof();
            // Its minimum-z motion at z*, else its effort-optimal motion (at its own z).
            let point = match (&r.z, &r.prediction) {
                (Some(z), _) if r.neighbour_x.len() == n => Some(
                    r.neighbour_x
                        .iter()
                        .copied()
                        .chain([*z])
                        .collect::<Vec<f64>>(),
                ),
                (Some(_), Some(e)) if e.x.len() >= n => {
                    Some(e.x[..n].iter().copied().chain([e.z]).collect())
                }
                _ => None,
            };
            if let Some(x) = point {
                let q = checked_point(&problem, x, self.options);
                if q.is_feasible() && (!p.is_feasible() || q.z < p.z) {
                    p = q;
                    certified = true;
                }
            }
        }
        let z_star = p.is_feasible().then_some(p.z);
        let root = z_star.and_then(|_| fixed_motion_root(&problem, &p.x, self.z, self.top));
        let solve_time_s = t0.elapsed().as_secs_f64();
        let feasible = z_star.is_some_and(|zs| zs <= self.z);
        self.probes.push(WeightProbe {
            weight_n: w,
            feasible,
            z_star,
            iterations: p.iterations,
            starts,
            solve_time_s,
            certified,
        });
        self.solved.push((w, p, root));
        Ok((feasible, z_star.map(|zs| zs - self.z)))
    }

    /// The fixed-motion root of the last probe at weight `w`, if any.
    fn root_at(&self, w: f64) -> Option<f64> {
        self.solved
            .iter()
            .rev()
            .find(|s| s.0 == w)
            .and_then(|s| s.2)
    }

    /// The minimum-z point found feasible at weight `w`, if any.
    fn point_at(&self, w: f64) -> Option<&Prediction> {
        self.solved
            .iter()
            .rev()
            .find(|s| s.0 == w && s.1.is_feasible())
            .map(|s| &s.1)
    }
}

/// The error of a search that ended without a motion at its feasible weight `w` (N); never
/// expected: a weight is feasible only with a point our check passed.
fn no_motion(w: f64) -> crate::Error {
    crate::Error::Numerical(format!(
        "max-weight search: no motion recorded at its feasible weight {w} N"
    ))
}

/// A probed weight and f = z*(W) − z there (`None`: no feasible motion at any z).
type Point = (f64, Option<f64>);

/// Regula falsi (Illinois) on f(W) = z*(W) − z; see the module documentation.
fn secant(
    task: &Task,
    problems: &TaskProblems<'_>,
    settings: &MaxWeightSettings,
    solve: &SolveFn<'_>,
) -> Result<MaxWeightResult> {
    let (z, tol, top) = (settings.z, settings.tolerance_n, settings.max_weight_n);
    let options = &settings.predict;
    let method = MaxWeightMethod::Secant;
    let mut st = Probes {
        task,
        problems,
        options,
        solve,
        cancel: &settings.cancel,
        z,
        top,
        solves: 0,
        probes: Vec::new(),
        solved: Vec::new(),
    };
    // The bracket: lo the heaviest weight found feasible, hi the lightest found infeasible;
    // `below` the feasible weight before lo (for extrapolating upwards). `g_lo`, `g_hi`: f at
    // lo and hi as the Illinois interpolation uses them (halved at an end that has stayed
    // while the other moved twice in a row); `run` > 0: hi moved `run` times in a row, < 0: lo.
    let (mut lo, mut hi, mut below): (Option<Point>, Option<Point>, Option<Point>) =
        (None, None, None);
    let (mut g_lo, mut g_hi, mut run) = (None, None, 0_i32);
    // The first weight: the task's own (a quarter of the range for a task without a box or
    // above the range).
    let own = task.box_.weight_n;
    let mut next = if own > 0.0 && own < top {
        own
    } else {
        0.25 * top
    };
    loop {
        let (feasible, f) = st.probe(next)?;
        if feasible {
            below = lo;
            lo = Some((next, f));
            g_lo = f;
            run = run.min(0) - 1;
            if run <= -2 {
                g_hi = g_hi.map(|g: f64| 0.5 * g);
            }
        } else {
            hi = Some((next, f));
            g_hi = f;
            run = run.max(0) + 1;
            if run >= 2 {
                g_lo = g_lo.map(|g: f64| 0.5 * g);
            }
        }
        next = match (lo, hi) {
            (Some(l), Some(h)) => {
                if h.0 - l.0 <= tol {
                    break;
                }
                let guess = match (g_lo, g_hi) {
                    (Some(a), Some(b)) if b > a => l.0 + (h.0 - l.0) * (-a) / (b - a),
                    _ => 0.5 * (l.0 + h.0),
                };
                // Aim just beyond the estimated root, on the side of the end that did not
                // move last, so that the bracket closes from both ends.
                let aim = if run < 0 {
                    guess + 0.35 * tol
                } else {
                    guess - 0.35 * tol
                };
                let margin = 0.05 * tol.min(h.0 - l.0);
                aim.clamp(l.0 + margin, h.0 - margin)
            }
            (None, Some(h)) => {
                // Below the lightest infeasible weight: where its motion would keep the
                // strength limits at z, else the empty-handed lift.
                match st.root_at(h.0).filter(|w| *w < h.0 - 0.5 * tol) {
                    Some(w) => w,
                    None if h.0 > 0.0 => 0.0,
                    None => {
                        // Not even the empty-handed lift, by the minimum-z solves: they miss
                        // what the effort solves may find, so the bisection decides.
                        let mut r = bisect(task, problems, settings, solve)?;
                        r.solves += st.solves;
                        st.probes.append(&mut r.probes);
                        r.probes = st.probes;
                        r.certainty = format!(
                            "the minimum-z solves found no feasible motion even without a box, so the bisection searched: {}",
                            r.certainty
                        );
                        return Ok(r);
                    }
                }
            }
            (Some(l), None) => {
                if l.0 >= top {
                    break;
                }
                // Above the heaviest feasible weight: the larger of its motion's fixed-motion
                // root and the secant through the two heaviest feasible weights, aimed a
                // little beyond.
                let predicted = st.root_at(l.0).unwrap_or(l.0);
                let extrapolated = match (below, l.1) {
                    (Some((wb, Some(fb))), Some(fl)) if l.0 > wb && fl > fb => {
                        l.0 - fl * (l.0 - wb) / (fl - fb)
                    }
                    _ => predicted,
                };
                (predicted.max(extrapolated) + 0.5 * tol).clamp(l.0 + tol, top)
            }
            (None, None) => break,
        };
    }
    // The answer's motion: the effort solve at z and the weight lo, warm-started from its
    // minimum-z point; that point itself (feasible at z*(lo) ≤ z, so at z) if the solve fails.
    let Some(lo) = lo else {
        return Err(no_motion(next));
    };
    let t = with_weight(task, lo.0);
    let mut problem = problems.problem_with(&t, Goal::Effort { z })?;
    let (prediction, effort_optimal) = match st.point_at(lo.0) {
        Some(min_z) => {
            let spline = min_z.x[..min_z.x.len() - 1].to_vec();
            st.solves += 1;
            settings.cancel.check()?;
            let p = solve_problem_with(&mut problem, &spline, options, solve);
            settings.cancel.check()?;
            if p.is_feasible() {
                (p, true)
            } else {
                (checked_point(&problem, spline, options), false)
            }
        }
        None => return Err(no_motion(lo.0)),
    };
    if !prediction.is_feasible() {
        // A point our check called feasible at z*(lo) ≤ z fails at z: do not claim a weight
        // without a feasible motion.
        return Ok(none_feasible(z, method, prediction, st.probes, st.solves));
    }
    let bracket = WeightBracket {
        feasible_n: lo.0,
        infeasible_n: hi.map(|h| h.0),
        infeasible_z_star: hi.and_then(|h| h.1).map(|f| f + z),
    };
    Ok(MaxWeightResult {
        z,
        method,
        max_weight_n: Some(lo.0),
        certainty: statement(method, z, &bracket, effort_optimal),
        bracket: Some(bracket),
        blocking_without_box: None,
        effort_optimal,
        probes: st.probes,
        solves: st.solves,
        time_s: 0.0,
        prediction: Some(prediction),
    })
}

/// Bisection on the box weight between 0 and `settings.max_weight_n` to `settings.tolerance_n`,
/// each weight an effort solve at z with the multi-start, then one warm-started from the
/// heaviest feasible motion so far.
fn bisect(
    task: &Task,
    problems: &TaskProblems<'_>,
    settings: &MaxWeightSettings,
    solve: &SolveFn<'_>,
) -> Result<MaxWeightResult> {
    let cancel = &settings.cancel;
    let (z, options) = (settings.z, &settings.predict);
    let method = MaxWeightMethod::Bisect;
    let mut solves = 0;
    let mut probes = Vec::new();
    let mut at = |w: f64, warm: Option<&[f64]>| -> Result<Prediction> {
        let t0 = Instant::now();
        let t = with_weight(task, w);
        let mut problem = problems.problem_with(&t, Goal::Effort { z })?;
        cancel.check()?;
        let mut p = solve_with_starts_with(&mut problem, None, z, options, solve);
        cancel.check()?;
        solves += p.starts_tried;
        let mut starts = p.starts_tried;
        if !p.is_feasible() {
            if let Some(w) = warm {
                solves += 1;
                starts += 1;
                let q = solve_problem_with(&mut problem, w, options, solve);
                cancel.check()?;
                if q.is_feasible() {
                    p = q;
                }
            }
        }
        probes.push(WeightProbe {
            weight_n: w,
            feasible: p.is_feasible(),
            z_star: None,
            iterations: p.iterations,
            starts,
            solve_time_s: t0.elapsed().as_secs_f64(),
            certified: false,
        });
        Ok(p)
    };
    let zero = at(0.0, None)?;
    if !zero.is_feasible() {
        return Ok(none_feasible(z, method, zero, probes, solves));
    }
    let (mut lo, mut hi) = (0.0, settings.max_weight_n);
    let mut best = zero;
    let top = at(hi, Some(&best.x))?;
    let mut infeasible_n = None;
    if top.is_feasible() {
        (lo, best) = (hi, top);
    } else {
        infeasible_n = Some(hi);
        while hi - lo > settings.tolerance_n {
            let mid = 0.5 * (lo + hi);
            let p = at(mid, Some(&best.x))?;
            if p.is_feasible() {
                lo = mid;
                best = p;
            } else {
                hi = mid;
                infeasible_n = Some(hi);
            }
        }
    }

    let bracket = WeightBracket {
        feasible_n: lo,
        infeasible_n,
        infeasible_z_star: None,
    };
    Ok(MaxWeightResult {
        z,
        method,
        max_weight_n: Some(lo),
        certainty: statement(method, z, &bracket, true),
        bracket: Some(bracket),
        blocking_without_box: None,
        effort_optimal: true,
        probes,
        solves,
        time_s: 0.0,
        prediction: Some(best),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::{AtomicUsize, Ordering};

    fn example_task() -> Task {
        Task::from_file(
            &std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/task.toml"),
        )
        .unwrap()
    }

    /// Cancelled from inside the third solve (after its first evaluation), each search stops
    /// there: `Err(Cancelled)`, and no further solve is started.
    #[test]
    fn a_search_cancelled_inside_a_solve_stops_there() {
        let task = example_task();
        for method in [MaxWeightMethod::Secant, MaxWeightMethod::Bisect] {
            let cancel = Cancel::new();
            let settings = MaxWeightSettings::for_task(&task, 0.0)
                .unwrap()
                .with_method(method)
                .with_cancel(cancel.clone());
            let started = AtomicUsize::new(0);
            let solve = |nlp: &mut dyn crate::solver::Nlp, x0: &[f64], s: &SolverSettings| {
                if started.fetch_add(1, Ordering::SeqCst) == 2 {
                    // Another thread's cancel, as the server's: this solve's evaluations are
                    // answered "undefined" from now on.
                    let c = cancel.clone();
                    std::thread::spawn(move || c.cancel()).join().unwrap();
                }
                crate::solver::solve(nlp, x0, s)
            };
            match max_weight_using(&task, &settings, &solve) {
                Err(crate::Error::Cancelled) => {}
                other => panic!("{method:?}: not cancelled: {other:?}"),
            }
            assert_eq!(started.load(Ordering::SeqCst), 3, "{method:?}");
            // The same search uncancelled runs more solves than that, so the cancel did stop it.
            let fresh = settings.clone().with_cancel(Cancel::new());
            let r = max_weight(&task, &fresh).unwrap();
            assert!(r.solves > 3, "{method:?}: {} solves", r.solves);
        }
    }
}
