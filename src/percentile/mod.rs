//! The subject-specific strength percentile (SPEC §6) and the questions asked next: the
//! heaviest box at a given strength (max weight), the share of the population able to do a
//! task (percent capable), and which joint limits the lift.
//!
//! Three searches for z*, the smallest z-score at which the lift is feasible:
//! - [`Method::Direct`]: z as a design variable; minimise z subject to every constraint, then
//!   the effort-optimal motion at z*;
//! - [`Method::Bisect`]: bisection on feasibility of the effort-optimal problem;
//! - [`Method::Enumerate`]: the paper's rule, raising z by a fixed step from the lower bound
//!   until a solve converges to a point our check calls feasible;
//! - [`Method::Certified`] (the default): the direct search, then a bracket certified from a
//!   named, diverse set of starts, z* moving down whenever a start finds a lower feasible
//!   motion (see [`certified`]).

use crate::error::{Error, Result};
use crate::lifting::formulation::{Family, Goal, Z_BOUNDS};
use crate::lifting::predict::{
    checked_point, solve_problem_with, solve_with_starts_with, ActiveLimit, PredictOptions,
    Prediction, PredictionStatus, TaskProblems,
};
use crate::lifting::Task;
use crate::strength::{percentile_from_z, StrengthJoint};
use serde::Serialize;
use std::sync::Arc;
use std::time::Instant;

/// Rounds of the direct search's probe below its minimum (see `Search::direct`).
pub const DIRECT_REFINEMENTS: usize = 3;
/// How far below the direct minimum the probe looks.
pub const DIRECT_PROBE_STEP: f64 = 0.005;

/// Iteration cap of the effort solve exactly at z* (see `Search::effort_at`).
pub const EFFORT_AT_Z_STAR_ITERATIONS: usize = 15;

/// The z above z* at which the direct search (and bisection's callers) solve the effort
/// problem at z*, in turn until one is feasible: z* itself (capped at
/// [`EFFORT_AT_Z_STAR_ITERATIONS`]), z* + 0.002, z* + 0.01. The certified search starts at
/// z* + 0.002 ([`certified::EFFORT_ABOVE_Z_STAR`]).
pub const EFFORT_AT_STEPS: [f64; 3] = [0.0, 0.002, 0.01];

pub mod cancel;
pub mod certified;
mod per_joint;
pub mod stall;

pub use cancel::Cancel;
pub use certified::{Bracket, Certificate, StartEvidence, StartOutcome};

/// How to search for z*.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Method {
    /// The direct search, then a bracket [z* − tol, z*] certified from named starts (default).
    #[default]
    Certified,
    /// Minimise z with z as a design variable.
    Direct,
    /// Bisection on feasibility.
    Bisect,
    /// Raise z by a fixed step until feasible (the paper's rule).
    Enumerate,
}

impl Method {
    /// Name used on the command line and in files.
    pub fn name(self) -> &'static str {
        match self {
            Method::Certified => "certified",
            Method::Direct => "direct",
            Method::Bisect => "bisect",
            Method::Enumerate => "enumerate",
        }
    }
}

/// Settings of a percentile search.
#[derive(Clone, Debug)]
pub struct SearchSettings {
    /// Which search.
    pub method: Method,
    /// Lowest z searched (default −3: strength stays positive for CV ≤ 0.33).
    pub z_low: f64,
    /// Highest z searched (default 5).
    pub z_high: f64,
    /// Step of the enumeration (default 0.01).
    pub step: f64,
    /// Bisection tolerance on z (default 0.005).
    pub tolerance: f64,
    /// Options of each solve.
    pub predict: PredictOptions,
    /// Also compute each joint's own required z (six more solves).
    pub per_joint: bool,
    /// Stops the search when set from elsewhere (checked between solves and inside each
    /// solve): the search then returns [`Error::Cancelled`]. Default: a fresh handle nobody
    /// else holds, so never.
    pub cancel: Cancel,
    /// The certified search also runs Ipopt starts and Ipopt effort solves at z*
    /// ([`certified::IPOPT_STARTS`]); only where Ipopt is built in (cargo feature `ipopt`),
    /// no effect elsewhere. Default off: measured 2026-12-15 on the 19 study tasks (one core,
    /// load ≈ 10) they cost 7–40 s per task against the default's 0.1–0.3 s (300× the direct
    /// search) and moved no z* (BENCHMARKS.md); the agreement tests turn them on.
    pub ipopt_starts: bool,
    /// The certified search also draws a start from the other formulation
    /// ([`certified::OTHER_FORMULATION_START`]). Default off (one more solve of the slower
    /// paper formulation per round); `dynlift percentile --thorough` turns it on.
    pub other_formulation_start: bool,
    /// Iteration cap of each certification solve before it is judged or continued (default
    /// [`certified::CERTIFY_MAX_ITERATIONS`]; a start at this cap that is still progressing is
    /// continued up to the task's own cap in all).
    pub certify_max_iterations: usize,
    /// The direct search's minimum already found for this task under these settings (a
    /// [`Method::Direct`] search's [`PercentileResult::direct_minimum`]): the certified search
    /// starts from it instead of running its first step again, with the same answer. Ignored
    /// where [`DirectMinimum::is_for`] says it was found for another task or other settings,
    /// and by the other methods. Default none.
    pub direct_minimum: Option<Arc<DirectMinimum>>,
}

impl SearchSettings {
    /// Defaults for a task (its solver settings), with the given method: z from −3 to 5,
    /// enumeration step 0.01, bisection tolerance 0.005, no per-joint solves.
    pub fn for_task(task: &Task, method: Method) -> Result<Self> {
        Ok(SearchSettings {
            method,
            z_low: Z_BOUNDS.0,
            z_high: Z_BOUNDS.1,
            step: 0.01,
            tolerance: 0.005,
            predict: PredictOptions::from_task(task)?,
            per_joint: false,
            cancel: Cancel::new(),
            ipopt_starts: false,
            other_formulation_start: false,
            certify_max_iterations: certified::CERTIFY_MAX_ITERATIONS,
            direct_minimum: None,
        })
    }

    /// These settings, the certified search starting from `direct`, the direct search's
    /// minimum found before (see [`SearchSettings::direct_minimum`]).
    pub fn with_direct_minimum(mut self, direct: Arc<DirectMinimum>) -> Self {
        self.direct_minimum = Some(direct);
        self
    }

    /// These settings with the z range `[z_low, z_high]`, checked.
    pub fn with_z_range(mut self, z_low: f64, z_high: f64) -> Result<Self> {
        self.z_low = z_low;
        self.z_high = z_high;
        self.validated()
    }

    /// These settings with the enumeration step, checked.
    pub fn with_step(mut self, step: f64) -> Result<Self> {
        self.step = step;
        self.validated()
    }

    /// These settings, each joint's own required z asked for or not.
    pub fn with_per_joint(mut self, per_joint: bool) -> Self {
        self.per_joint = per_joint;
        self
    }

    /// These settings, stopped when `cancel` (or a clone of it) is cancelled.
    pub fn with_cancel(mut self, cancel: Cancel) -> Self {
        self.cancel = cancel;
        self
    }

    /// The settings if they are valid: `Z_BOUNDS.0 ≤ z_low < z_high ≤ Z_BOUNDS.1`, step in
    /// (0, 1], tolerance in (0, 1]; otherwise an error naming the field and its range.
    pub fn validated(self) -> Result<Self> {
        let source = "percentile search";
        let (lo, hi) = Z_BOUNDS;
        let in_z = |v: f64| (lo..=hi).contains(&v);
        if !in_z(self.z_low) || !in_z(self.z_high) || self.z_low >= self.z_high {
            return Err(Error::input(
                source,
                "z range",
                format!(
                    "z_low {} must be below z_high {}, both within {lo}…{hi}",
                    self.z_low, self.z_high
                ),
            ));
        }
        crate::error::check_range(source, "step", self.step, 1e-4, 1.0, "")?;
        crate::error::check_range(source, "tolerance", self.tolerance, 1e-4, 1.0, "")?;
        Ok(self)
    }
}

/// The outcome of a percentile search.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum SearchStatus {
    /// z* found inside the search range.
    Found,
    /// Feasible already at the lower bound: z* ≤ z_low.
    FeasibleAtLowerBound,
    /// Not feasible at the upper bound: no strength percentile up to z_high makes the lift
    /// possible; `blocking` is the constraint family violated most there.
    InfeasibleAtUpperBound {
        /// The most violated constraint family at z_high.
        blocking: Family,
        /// Its violation, in the row's unit.
        violation: f64,
    },
    /// The search could not decide: every solve failed numerically, or every solve at the
    /// upper bound stopped at its iteration or time cap without converging (then nothing shows
    /// the lift impossible; `reason` says which cap to raise).
    Failed {
        /// Why.
        reason: String,
    },
}

/// A joint's own required z: the smallest z at which the lift is feasible when only this
/// joint's strength limit is enforced (the others unlimited).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct JointRequirement {
    /// Joint name.
    pub joint: String,
    /// Required z, or `None` if the search did not find one.
    pub z: Option<f64>,
    /// Whether `z` is the lower bound of z ([`crate::lifting::formulation::Z_BOUNDS`]): the
    /// lift is feasible there with this joint's limit enforced, so the joint does not limit it
    /// at any z the search covers (its requirement is "at most" that z).
    pub at_lower_bound: bool,
}

/// Result of a percentile search.
#[derive(Clone, Debug, Serialize)]
pub struct PercentileResult {
    /// Task name.
    pub task: String,
    /// Method used.
    pub method: Method,
    /// Outcome.
    pub status: SearchStatus,
    /// z* (for `FeasibleAtLowerBound`, the lower bound).
    pub z: Option<f64>,
    /// 100·Φ(z*), %.
    pub percentile: Option<f64>,
    /// Share of the population strong enough, 100·(1 − Φ(z*)), %.
    pub capable_percent: Option<f64>,
    /// Number of optimisations run.
    pub solves: usize,
    /// Wall time, s.
    pub time_s: f64,
    /// The effort-optimal motion at z* (checked feasible by us), if found.
    pub prediction: Option<Prediction>,
    /// Strength limits binding at z*.
    pub limiting: Vec<ActiveLimit>,
    /// Each joint's own required z (when asked for).
    pub per_joint: Vec<JointRequirement>,
    /// The certified search's bracket [z_lo, z_hi] (z_hi = z*), if it made one.
    pub bracket: Option<Bracket>,
    /// The certified search's starts and how each ended (empty for the other methods).
    pub evidence: Vec<StartEvidence>,
    /// One line on how sure the answer is.
    pub certainty: String,
    /// Spline variables of the best motion the certified search's last round started its
    /// `neighbour` and `effort` starts from (see [`certified::rerun_start`]); not serialised.
    #[serde(skip)]
    pub neighbour_x: Vec<f64>,
    /// A [`Method::Direct`] search's minimum, before its effort solve at z*: what a certified
    /// search of the same task and settings starts from
    /// ([`SearchSettings::with_direct_minimum`]) instead of searching again; none for the
    /// other methods. Not serialised.
    #[serde(skip)]
    pub direct_minimum: Option<Arc<DirectMinimum>>,
}

/// The direct search's minimum of a task: the first step of the certified search, and all of
/// [`Method::Direct`] but its effort solve at z*. Kept so that a certified search of the same
/// inputs starts from it instead of searching again, with the same answer: `dynlift serve`'s
/// page answers each change with the direct search first (a typed change at once, a box held
/// in a drag per position) and then certifies the same inputs.
#[derive(Clone, Debug)]
pub struct DirectMinimum {
    /// The task it was found for.
    task: Task,
    /// The solve options it was found with.
    predict: PredictOptions,
    /// The z range searched (bisection's range where the direct formulation found nothing).
    z_range: (f64, f64),
    /// Bisection's tolerance (the fallback's).
    tolerance: f64,
    /// Its outcome: status, z and the minimum-z motion.
    outcome: Outcome,
    /// Its last probe below the minimum that found nothing (see `Search::failed_probe`).
    failed_probe: Option<(f64, Prediction, Option<usize>)>,
    /// The optimisations it ran.
    solves: usize,
}

impl DirectMinimum {
    /// Whether it was found for `task` under `settings`: the same task, solve options, z range
    /// and bisection tolerance (everything the direct search depends on).
    pub fn is_for(&self, task: &Task, settings: &SearchSettings) -> bool {
        self.task == *task
            && self.predict == settings.predict
            && self.z_range == (settings.z_low, settings.z_high)
            && self.tolerance == settings.tolerance
    }

    /// The z it found (`None` where it found no feasible motion).
    pub fn z(&self) -> Option<f64> {
        self.outcome.1
    }
}

/// Find the strength percentile of a task.
pub fn find_percentile(task: &Task, settings: &SearchSettings) -> Result<PercentileResult> {
    let settings = &settings.clone().validated()?;
    settings.cancel.check()?;
    let start = Instant::now();
    let mut search = Search::new(task, settings)?;
    let mut certificate = None;
    let mut neighbour_x = Vec::new();
    let mut direct_minimum = None;
    let (status, z, prediction) = match settings.method {
        Method::Certified => {
            let (outcome, cert, x) = search.certified()?;
            certificate = Some(cert);
            neighbour_x = x;
            outcome
        }
        Method::Direct => {
            let (outcome, minimum) = search.direct()?;
            direct_minimum = Some(Arc::new(minimum));
            outcome
        }
        Method::Bisect => search.bisect()?,
        Method::Enumerate => search.enumerate()?,
    };
    let certainty = match &certificate {
        Some(c) if c.bracket.is_some() => c.statement(),
        _ => uncertified_statement(settings.method, &status),
    };
    let (bracket, evidence) = certificate
        .map(|c| (c.bracket, c.evidence))
        .unwrap_or_default();
    let per_joint = if settings.per_joint && z.is_some() {
        let from = prediction
            .as_ref()
            .filter(|p| p.is_feasible())
            .map(|p| (p.x[..search.spline_len].to_vec(), p.z));
        search.per_joint(from)?
    } else {
        Vec::new()
    };
    // A search stopped part-way may have ended its last solves early: no answer from it.
    settings.cancel.check()?;
    let limiting = prediction
        .as_ref()
        .map(|p| p.active_limits.clone())
        .unwrap_or_default();
    Ok(PercentileResult {
        task: task.name.clone(),
        method: settings.method,
        status,
        percentile: z.map(percentile_from_z),
        capable_percent: z.map(|z| 100.0 - percentile_from_z(z)),
        z,
        solves: search.solves,
        time_s: start.elapsed().as_secs_f64(),
        prediction,
        limiting,
        per_joint,
        bracket,
        evidence,
        certainty,
        neighbour_x,
        direct_minimum,
    })
}

/// Each joint's own required z added to a finished search's `result` (one made with
/// `settings.per_joint` off): the six solves [`find_percentile`] runs when asked, from the same
/// motion at z*, so the same answers (test: `adding_each_joints_own_z_later_gives_what_one_search_gives`).
/// `solves` and `time_s` (s) grow by theirs. For a server that shows the answer first and each
/// joint's own z after, without running the search twice. Nothing is added without a z*.
pub fn add_per_joint(
    task: &Task,
    settings: &SearchSettings,
    result: &mut PercentileResult,
) -> Result<()> {
    let settings = &settings.clone().validated()?;
    settings.cancel.check()?;
    if result.z.is_none() {
        return Ok(());
    }
    let start = Instant::now();
    let mut search = Search::new(task, settings)?;
    let from = result
        .prediction
        .as_ref()
        .filter(|p| p.is_feasible())
        .map(|p| (p.x[..search.spline_len].to_vec(), p.z));
    let per_joint = search.per_joint(from)?;
    settings.cancel.check()?;
    result.per_joint = per_joint;
    result.solves += search.solves;
    result.time_s += start.elapsed().as_secs_f64();
    Ok(())
}

/// The certainty line of a result without a bracket.
fn uncertified_statement(method: Method, status: &SearchStatus) -> String {
    match status {
        SearchStatus::Found => format!(
            "not certified: the {} search is local and tried no other starts below its answer (the certified default does)",
            method.name()
        ),
        SearchStatus::FeasibleAtLowerBound => {
            "feasible at the search's lower bound: z* is at or below it".into()
        }
        SearchStatus::InfeasibleAtUpperBound { .. } => {
            "no feasible motion was found up to the search's upper bound (the search is local)"
                .into()
        }
        SearchStatus::Failed { .. } => "the search failed: no answer to be sure of".into(),
    }
}

struct Search<'a> {
    /// The task's model and strength database, built once for every problem of the search.
    problems: TaskProblems<'a>,
    /// Spline variables of the task's problems (design variables without z).
    spline_len: usize,
    settings: &'a SearchSettings,
    solves: usize,
    /// The last warm-started feasibility probe that found nothing: its z and its end point
    /// (the direct search's probe below its minimum; the certified search reuses it as the
    /// `neighbour` start's evidence), and the iterate it was stopped at if it stalled.
    failed_probe: Option<(f64, Prediction, Option<usize>)>,
}

impl<'a> Search<'a> {
    /// A search of `task` under `settings` (already validated): its problems built once, no
    /// solve run yet.
    fn new(task: &'a Task, settings: &'a SearchSettings) -> Result<Search<'a>> {
        let problems = TaskProblems::new(task)?;
        Ok(Search {
            spline_len: problems.spline_len()?,
            problems,
            settings,
            solves: 0,
            failed_probe: None,
        })
    }
}

type Outcome = (SearchStatus, Option<f64>, Option<Prediction>);

/// The outcome "infeasible up to the bound", with what blocks the lift at the bound's solve `p`.
fn blocked(p: &Prediction) -> Outcome {
    let (blocking, violation) = p.worst_violation();
    (
        SearchStatus::InfeasibleAtUpperBound {
            blocking,
            violation,
        },
        None,
        None,
    )
}

impl Search<'_> {
    /// `Err(Error::Cancelled)` once the settings' cancellation handle is set.
    fn check_cancel(&self) -> Result<()> {
        self.settings.cancel.check()
    }

    /// Effort-optimal solve at z, warm-started from `warm` (spline variables) if given, with
    /// the task's multi-start fallback.
    fn solve_at(&mut self, z: f64, warm: Option<&[f64]>, multi_start: bool) -> Result<Prediction> {
        let mut problem = self.problems.problem(Goal::Effort { z })?;
        let mut options = self.settings.predict.clone();
        options.multi_start &= multi_start;
        self.check_cancel()?;
        let solve = cancel::cancellable(&self.settings.cancel, &crate::solver::solve);
        let p = solve_with_starts_with(&mut problem, warm, z, &options, &solve);
        self.solves += p.starts_tried;
        self.check_cancel()?;
        Ok(p)
    }

    /// Feasibility at z: a cold effort solve; then one warm-started from `warm`; then a
    /// feasibility phase (the minimum-z problem with z fixed, whose objective is almost only
    /// the constraint violation) followed by the effort solve from its point. A thin feasible
    /// set just above z* is found by the feasibility phase where effort solves can miss it.
    ///
    /// With the motion, whether nothing was decided at z: no motion is feasible and every
    /// solve that found none stopped at its iteration or time cap (none converged to an
    /// infeasible point), so "infeasible at z" would be the cap's verdict, not the solver's.
    fn feasible_at(&mut self, z: f64, warm: Option<&[f64]>) -> Result<(Prediction, bool)> {
        let capped = |p: &Prediction| p.status == PredictionStatus::Capped;
        // Single starts for the effort solves; the multi-start goes into the feasibility phase.
        let p = self.solve_at(z, None, false)?;
        if p.is_feasible() {
            return Ok((p, false));
        }
        let mut undecided = capped(&p);
        if let Some(w) = warm {
            let q = self.solve_at(z, Some(w), false)?;
            if q.is_feasible() {
                return Ok((q, false));
            }
            undecided &= capped(&q);
        }
        let (found, phase_capped) = self.feasible_point_at(z, None)?;
        let Some(spline_x) = found else {
            return Ok((p, undecided && phase_capped));
        };
        let q = self.solve_at(z, Some(&spline_x), false)?;
        if q.is_feasible() {
            return Ok((q, false));
        }
        // The feasibility point itself, as a motion at z (checked by us).
        let problem = self.problems.problem(Goal::Effort { z })?;
        let f = checked_point(&problem, spline_x, &self.settings.predict);
        Ok((f, false))
    }

    /// The outcome "not decided at the upper bound": nothing feasible at z_high, but every
    /// solve there stopped at its cap ([`Search::feasible_at`]), so the search says it failed
    /// rather than that no percentile makes the lift possible.
    fn capped_at_bound(&self, z: f64) -> Outcome {
        let solver = &self.settings.predict.solver;
        let time = if solver.max_time_s.is_finite() {
            format!(", max_time_s = {}", solver.max_time_s)
        } else {
            String::new()
        };
        (
            SearchStatus::Failed {
                reason: format!(
                    "no motion was found feasible at the search's upper bound z = {z:.3}, but every solve there stopped at its iteration or time cap (optimisation.max_iterations = {}{time}) without converging, so this does not show the lift is impossible: raise the cap",
                    solver.max_iterations
                ),
            },
            None,
            None,
        )
    }

    /// The feasibility phase: the minimum-z problem with z fixed at `z` (objective almost only
    /// the violation), with the multi-start; the spline variables of a point our check calls
    /// feasible, if found, and whether its solve stopped at its iteration or time cap.
    fn feasible_point_at(
        &mut self,
        z: f64,
        warm: Option<&[f64]>,
    ) -> Result<(Option<Vec<f64>>, bool)> {
        let mut phase1 = self.problems.problem(Goal::MinZ)?;
        phase1.z_bounds = (z, z);
        // From a warm point (the direct search's probe) one start; cold, the multi-start.
        let mut options = self.settings.predict.clone();
        options.multi_start &= warm.is_none();
        if warm.is_some() {
            // The probe is one start of the certification's evidence: capped as they are (a
            // slow creep towards feasibility was measured on s16 to run to the task's cap of
            // 150 iterations, 0.9 s, and end infeasible).
            options.solver.max_iterations = options
                .solver
                .max_iterations
                .min(certified::CERTIFY_MAX_ITERATIONS);
        }
        let warm: Option<Vec<f64>> = warm.map(|w| w.iter().copied().chain([z]).collect());
        let from_warm = warm.is_some();
        // The warm probe (the certified search's first `neighbour` evidence) stops when it has
        // stalled on an infeasible point (see [`stall`]); the cold feasibility phase of
        // bisection and enumeration runs as before.
        let log = stall::WatchLog::default();
        let watch = stall::watched(phase1.z_index(), &log);
        let plain = crate::solver::solve;
        let solve: &crate::lifting::predict::SolveFn<'_> = if from_warm { &watch } else { &plain };
        self.check_cancel()?;
        let solve = cancel::cancellable(&self.settings.cancel, solve);
        let mut f = solve_with_starts_with(&mut phase1, warm.as_deref(), z, &options, &solve);
        self.solves += f.starts_tried;
        self.check_cancel()?;
        if f.is_feasible() {
            return Ok((Some(f.x[..f.x.len() - 1].to_vec()), false));
        }
        // A watched probe that passed a feasible iterate (z is fixed here) and left it: that
        // point, if our check agrees.
        if let Some((_, x)) = log.feasible_iterate.take() {
            let q = checked_point(&phase1, x, &self.settings.predict);
            if q.is_feasible() {
                return Ok((Some(q.x[..q.x.len() - 1].to_vec()), false));
            }
        }
        let capped = f.status == PredictionStatus::Capped;
        if from_warm {
            if log.stalled.get().is_some() {
                f.solver_status = stall::stopped_status(&f.solver_status);
            }
            self.failed_probe = Some((z, f, log.stalled.get()));
        }
        Ok((None, capped))
    }

    /// Minimise z, then the effort-optimal motion at z*; with the minimum, kept for a certified
    /// search of the same inputs.
    fn direct(&mut self) -> Result<(Outcome, DirectMinimum)> {
        let minimum = self.direct_minimum()?;
        let (status, z, min) = minimum.outcome.clone();
        let outcome = match (&status, z, min) {
            (SearchStatus::Found | SearchStatus::FeasibleAtLowerBound, Some(z), Some(min))
                if min.x.len() > self.spline_len =>
            {
                let at = self.effort_at(z, &min.x)?;
                (status, Some(z), at)
            }
            (_, _, min) => (status, z, min),
        };
        Ok((outcome, minimum))
    }

    /// [`Search::direct_min`] as a [`DirectMinimum`] (the solves it ran, its failed probe).
    fn direct_minimum(&mut self) -> Result<DirectMinimum> {
        let solves = self.solves;
        let outcome = self.direct_min()?;
        Ok(DirectMinimum {
            task: self.problems.task().clone(),
            predict: self.settings.predict.clone(),
            z_range: (self.settings.z_low, self.settings.z_high),
            tolerance: self.settings.tolerance,
            outcome,
            failed_probe: self.failed_probe.clone(),
            solves: self.solves - solves,
        })
    }

    /// The certified search's first step taken from `given`, the direct search's minimum found
    /// before for these inputs: its outcome, its solves counted again, its failed probe kept.
    fn given_direct_min(&mut self, given: &DirectMinimum) -> Outcome {
        self.solves += given.solves;
        self.failed_probe = given.failed_probe.clone();
        given.outcome.clone()
    }

    /// Minimise z within [z_low, z_high]: the minimum-z point (z last in its x), or
    /// bisection's outcome (an effort-optimal motion) when the direct formulation found no
    /// feasible point.
    fn direct_min(&mut self) -> Result<Outcome> {
        let mut problem = self.problems.problem(Goal::MinZ)?;
        // z within the search's range: above z_high nothing counts (the default range is the
        // problem's own, Z_BOUNDS).
        problem.z_bounds = (self.settings.z_low, self.settings.z_high);
        // One deterministic start on the feasible side (z0 = 2). A second start at z0 = 0 was
        // measured on the 19 study tasks: it lowered z* on one task by 0.0015 and cost 10 ms
        // per task; the probe below the minimum catches larger gaps.
        self.check_cancel()?;
        let solve = cancel::cancellable(&self.settings.cancel, &crate::solver::solve);
        let first = solve_with_starts_with(&mut problem, None, 2.0, &self.settings.predict, &solve);
        self.solves += first.starts_tried;
        self.check_cancel()?;
        let Some(mut min) = Some(first).filter(|p| p.is_feasible()) else {
            // The direct formulation found no feasible point: decide by bisection.
            return self.bisect();
        };
        // The minimum is local. Probe just below it with a feasibility solve warm-started from
        // it; a feasible point there restarts the minimisation from it (at most a few rounds).
        for _ in 0..DIRECT_REFINEMENTS {
            let probe = min.z - DIRECT_PROBE_STEP;
            if probe < self.settings.z_low {
                break;
            }
            let (Some(x), _) = self.feasible_point_at(probe, Some(&min.x[..min.x.len() - 1]))?
            else {
                break;
            };
            let mut x = x;
            x.push(probe);
            let p = solve_with_starts_with(
                &mut problem,
                Some(&x),
                probe,
                &self.settings.predict,
                &solve,
            );
            self.solves += p.starts_tried;
            self.check_cancel()?;
            if p.is_feasible() && p.z < min.z {
                min = p;
            } else {
                break;
            }
        }
        let z = min.z.max(self.settings.z_low);
        if min.z <= self.settings.z_low + 1e-9 {
            return Ok((SearchStatus::FeasibleAtLowerBound, Some(z), Some(min)));
        }
        Ok((SearchStatus::Found, Some(z), Some(min)))
    }

    /// The effort-optimal motion at z*, warm-started from the minimum-z point. At z* the
    /// feasible set shrinks towards a point and the effort solve is ill-posed (measured: it
    /// stalls or runs to the iteration cap), so it is given at most
    /// [`EFFORT_AT_Z_STAR_ITERATIONS`] iterations, and then tried at z* + 0.002 and
    /// z* + 0.01; the prediction says which z it is for.
    fn effort_at(&mut self, z: f64, min_z_x: &[f64]) -> Result<Option<Prediction>> {
        self.effort_above(z, min_z_x, &EFFORT_AT_STEPS)
    }

    /// [`Search::effort_at`] at z + each of `steps` in turn (the first feasible wins; a step
    /// of 0 is capped at [`EFFORT_AT_Z_STAR_ITERATIONS`]).
    fn effort_above(
        &mut self,
        z: f64,
        min_z_x: &[f64],
        steps: &[f64],
    ) -> Result<Option<Prediction>> {
        let (p, solves) = effort_above_in(&self.problems, self.settings, z, min_z_x, steps)?;
        self.solves += solves;
        Ok(p)
    }

    fn bisect(&mut self) -> Result<Outcome> {
        let (lo, hi) = (self.settings.z_low, self.settings.z_high);
        let (top, undecided) = self.feasible_at(hi, None)?;
        if undecided {
            return Ok(self.capped_at_bound(hi));
        }
        if !top.is_feasible() {
            return Ok(blocked(&top));
        }
        let (bottom, _) = self.feasible_at(lo, Some(&top.x))?;
        if bottom.is_feasible() {
            return Ok((SearchStatus::FeasibleAtLowerBound, Some(lo), Some(bottom)));
        }
        let (mut lo, mut hi, mut best) = (lo, hi, top);
        while hi - lo > self.settings.tolerance {
            let mid = 0.5 * (lo + hi);
            let (p, _) = self.feasible_at(mid, Some(&best.x))?;
            if p.is_feasible() {
                hi = mid;
                best = p;
            } else {
                lo = mid;
            }
        }
        Ok((SearchStatus::Found, Some(hi), Some(best)))
    }

    fn enumerate(&mut self) -> Result<Outcome> {
        let step = self.settings.step;
        if step.is_nan() || step <= 0.0 {
            return Err(Error::input(
                "percentile search",
                "step",
                format!("{step} must be positive"),
            ));
        }
        let (lo, hi) = (self.settings.z_low, self.settings.z_high);
        let n = ((hi - lo) / step).ceil() as usize;
        // Each step: a cold solve, then one warm-started from the previous step's point (the
        // least-violation point found just below), which finds a small feasible set just above
        // z* that a cold start can miss.
        let mut previous: Option<Prediction> = None;
        let mut undecided = false;
        for i in 0..=n {
            let z = (lo + step * i as f64).min(hi);
            let (p, capped) = self.feasible_at(z, previous.as_ref().map(|p| p.x.as_slice()))?;
            undecided = capped;
            if p.is_feasible() {
                let status = if i == 0 {
                    SearchStatus::FeasibleAtLowerBound
                } else {
                    SearchStatus::Found
                };
                return Ok((status, Some(z), Some(p)));
            }
            previous = Some(p);
        }
        // The last step was z_high itself: what blocks the lift there.
        if undecided {
            return Ok(self.capped_at_bound(hi));
        }
        Ok(previous.as_ref().map_or_else(
            || {
                (
                    SearchStatus::Failed {
                        reason: "no step was searched".into(),
                    },
                    None,
                    None,
                )
            },
            blocked,
        ))
    }

    /// Each joint's own required z: minimum z with only that joint's limit enforced. Warm-started
    /// from `from` (the motion at z* and its z; feasible with every limit enforced, so with one)
    /// when given: each joint's own z is then at most z*, as a relaxation's must be. The six
    /// solves are independent and run in parallel (rayon; each the same solve whatever the
    /// thread count, so the same answers).
    ///
    /// Each solve (and each of its dense refinement's re-solves) ends once z has settled on a
    /// feasible iterate ([`per_joint`]); the answer is still only a z whose point dynlift's own
    /// check calls feasible. Measured 2026-12-15 on the 19 study tasks and random-000 …
    /// random-039 (BENCHMARKS.md, "Each joint's own z, seventh session"): a third fewer
    /// iterations, no own z moved by more than 0.0007.
    ///
    /// Measured 2026-12-15 on the 19 study tasks (BENCHMARKS.md, "The certified search, fourth
    /// session"): warm-starting each at the lowest z at which the z* motion itself meets that
    /// joint's limit (instead of at z*) changed no answer and saved no iterations (4.6 s
    /// against 4.4 s in all): the solve's first step already lowers z that far.
    fn per_joint(&mut self, from: Option<(Vec<f64>, f64)>) -> Result<Vec<JointRequirement>> {
        use rayon::prelude::*;
        let warm: Option<Vec<f64>> = from.map(|(x, z)| x.into_iter().chain([z]).collect());
        self.check_cancel()?;
        let (problems, settings) = (&self.problems, self.settings);
        let solved: Vec<(JointRequirement, usize)> = StrengthJoint::ALL
            .par_iter()
            .enumerate()
            .map(|(k, joint)| {
                let mut problem = problems.problem(Goal::MinZ)?;
                problem.strength_mask = [false; 6];
                problem.strength_mask[k] = true;
                settings.cancel.check()?;
                let z_index = problem.z_index().expect("the minimum-z goal has z");
                let settling = per_joint::settling(z_index);
                let solve = cancel::cancellable(&settings.cancel, &settling);
                let p = solve_with_starts_with(
                    &mut problem,
                    warm.as_deref(),
                    0.0,
                    &settings.predict,
                    &solve,
                );
                settings.cancel.check()?;
                let z = p.is_feasible().then_some(p.z);
                let requirement = JointRequirement {
                    joint: joint.name().to_string(),
                    z,
                    at_lower_bound: z.is_some_and(|z| z <= problem.z_bounds.0 + 1e-9),
                };
                Ok((requirement, p.starts_tried))
            })
            .collect::<Result<_>>()?;
        self.solves += solved.iter().map(|s| s.1).sum::<usize>();
        Ok(solved.into_iter().map(|s| s.0).collect())
    }
}

/// The asked z compared with the lift's required z* (for `predict` at a z where no feasible
/// motion was found).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RequiredZ {
    /// The z asked about.
    pub asked_z: f64,
    /// The certified search's z*.
    pub z_star: f64,
    /// Its bracket, if certified.
    pub bracket: Option<Bracket>,
}

impl RequiredZ {
    /// One line: "z = 0.5 is below this lift's required z* = 0.695", or that the asked z is at
    /// or above z* (so the failed solve is a local miss, not a lack of strength).
    pub fn statement(&self) -> String {
        if self.asked_z < self.z_star {
            format!(
                "z = {} is below this lift's required z* = {:.3} ({:.1}th percentile): not strong enough for this lift",
                self.asked_z,
                self.z_star,
                percentile_from_z(self.z_star)
            )
        } else {
            format!(
                "z = {} is at or above this lift's required z* = {:.3}: a feasible motion exists (the percentile search found one), this solve missed it",
                self.asked_z, self.z_star
            )
        }
    }
}

/// The certified z* of `task` to compare with an asked `z` (no per-joint solves); `None` when
/// the search finds no z*.
pub fn required_z(task: &Task, z: f64, options: &PredictOptions) -> Result<Option<RequiredZ>> {
    required_z_cancellable(task, z, options, &Cancel::new())
}

/// [`required_z`], stopped with `Err(Error::Cancelled)` once `cancel` (or a clone) is
/// cancelled from another thread (checked between solves and inside each); never a partial
/// answer. For a server whose request has been superseded.
pub fn required_z_cancellable(
    task: &Task,
    z: f64,
    options: &PredictOptions,
    cancel: &Cancel,
) -> Result<Option<RequiredZ>> {
    let mut settings =
        SearchSettings::for_task(task, Method::Certified)?.with_cancel(cancel.clone());
    settings.predict = options.clone();
    let r = find_percentile(task, &settings)?;
    Ok(r.z.map(|z_star| RequiredZ {
        asked_z: z,
        z_star,
        bracket: r.bracket,
    }))
}

pub mod max_weight;
pub use max_weight::{
    max_weight, MaxWeightMethod, MaxWeightResult, MaxWeightSettings, WeightBracket, WeightProbe,
};

pub mod capable;
pub mod study;

pub use capable::{percent_capable, CapableResult, PopulationShare, Workforce};

/// [`Search::effort_above`] on `problems` with `settings`, without a search: the motion (the
/// first feasible one, else the last tried) and the solves run. Free of the search's state, so
/// the certified search can run it beside a certification round.
fn effort_above_in(
    problems: &TaskProblems,
    settings: &SearchSettings,
    z: f64,
    min_z_x: &[f64],
    steps: &[f64],
) -> Result<(Option<Prediction>, usize)> {
    let warm = &min_z_x[..min_z_x.len() - 1];
    let mut last = None;
    let mut solves = 0;
    for &dz in steps {
        let mut predict = settings.predict.clone();
        if dz == 0.0 {
            predict.solver.max_iterations = predict
                .solver
                .max_iterations
                .min(EFFORT_AT_Z_STAR_ITERATIONS);
        }
        let mut problem = problems.problem(Goal::Effort { z: z + dz })?;
        solves += 1;
        settings.cancel.check()?;
        let solve = cancel::cancellable(&settings.cancel, &crate::solver::solve);
        let p = solve_problem_with(&mut problem, warm, &predict, &solve);
        settings.cancel.check()?;
        if p.is_feasible() {
            return Ok((Some(p), solves));
        }
        last = Some(p);
    }
    Ok((last, solves))
}

#[cfg(test)]
mod direct_minimum_tests {
    use super::*;

    fn s03() -> Task {
        let file = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("data/studies/xiang2019/s03.toml");
        Task::from_file(&file).unwrap()
    }

    /// The certified search takes a given minimum as it is (here one whose solve count was
    /// changed, so that using it shows), and only where it was found for the same inputs.
    #[test]
    fn the_certified_search_takes_a_given_minimum_only_for_the_same_inputs() {
        let task = s03();
        let settings = SearchSettings::for_task(&task, Method::Certified).unwrap();
        let alone = find_percentile(&task, &settings).unwrap();
        let mut direct = settings.clone();
        direct.method = Method::Direct;
        let mut minimum = (*find_percentile(&task, &direct)
            .unwrap()
            .direct_minimum
            .unwrap())
        .clone();
        minimum.solves += 1000;
        let minimum = Arc::new(minimum);
        let from = find_percentile(
            &task,
            &settings.clone().with_direct_minimum(minimum.clone()),
        );
        assert_eq!(from.unwrap().solves, alone.solves + 1000, "taken");
        // Another z range, other solve options, another task: not taken.
        let lower = settings.clone().with_z_range(-2.5, 5.0).unwrap();
        let mut fewer = settings.clone();
        fewer.predict.solver.max_iterations -= 1;
        let mut heavier = task.clone();
        heavier.box_.weight_n += 1.0;
        assert!(minimum.is_for(&task, &settings));
        assert!(!minimum.is_for(&task, &lower));
        assert!(!minimum.is_for(&task, &fewer));
        assert!(!minimum.is_for(&heavier, &settings));
        let r = find_percentile(&task, &lower.with_direct_minimum(minimum)).unwrap();
        assert!(r.solves < 1000, "not taken for another z range");
    }
}
