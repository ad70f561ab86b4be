//! Stopping a solve that has stalled on an infeasible point (issue #14 "stop infeasible trials
//! early on a certificate, not an iteration cap"), and keeping the feasible points it passed.
//!
//! The backend tells the problem its accepted iterates (derivatives asked outside a line-search
//! trial, or our SQP's notice after a trial that asked for them:
//! [`Request::at_accepted_iterate`](crate::solver::Request::at_accepted_iterate)), so a wrapper
//! around the problem sees each iterate's constraint violation, z and step: the progress of the
//! feasibility search. A solve has stalled when it is settling on an infeasible point: for
//! [`STALL_ITERATIONS`] accepted iterates no iterate's violation fell below [`STALL_RATIO`] of
//! the least one before them, z did not fall by [`STALL_Z_STEP`], and no step moved a design
//! variable by more than [`STALL_STEP`]; or, moving or not, nothing improved for
//! [`STALL_LONG_ITERATIONS`] iterates. Violations at or below [`STALL_MIN_VIOLATION`] never
//! count, neither as a stall nor as the least violation a window is compared with (a start
//! that left a nearly feasible point to lower z is judged on its progress since). A start
//! also stops where it reaches the point an earlier start of its round stalled at
//! ([`JoinTarget`], "joined"). Every later evaluation then reports "undefined here" (NaN, as
//! the [`Nlp`] contract allows), so the backend's line search ends the solve at the last
//! accepted iterate, which dynlift's own check then judges; the watch also says so
//! ([`crate::solver::Observer::stop_requested`]), and our SQP ends
//! the solve there at once, without the step QP and the 26 undefined trials (same point,
//! status `line_search_failure`; measured in BENCHMARKS.md, "Iterations and solves, tenth
//! session"). A stalled solve is never called feasible: the verdict still comes from the
//! check.
//!
//! The watch also keeps the lowest-z accepted iterate that meets every row of the problem
//! within [`FEASIBILITY_TOLERANCE`] ([`StallWatch::feasible_iterate`]): a minimum-z solve can pass
//! a feasible point and leave it again while it lowers z, and a capped or stopped solve would
//! otherwise lose it. The caller judges that point with dynlift's own check (the dense check
//! included) before using it.

use crate::lifting::predict::FEASIBILITY_TOLERANCE;
use crate::solver::{self, Nlp, Observed, Observer, Request, Solution, SolverSettings};
use std::cell::{Cell, RefCell};

/// Accepted iterates without progress, and without a large step, after which a certification
/// start has stalled (see [`StallWatch`]). Chosen 2026-12-15 from the iterate histories of
/// every certification start (squat, stoop, mixed, free, neighbour, effort) solved to the end
/// at z_lo on the 19 study tasks and the first 140 random tasks of tests/random_tasks.rs
/// (BENCHMARKS.md): with the step test, 4 loses no lower z that 6 found, at about the same
/// iterations; without it, 6 stopped random-040's `stoop` start at iterate 17 of a plateau it
/// leaves at iterate 27, for z = −1.70 (the miss of the previous session).
pub const STALL_ITERATIONS: usize = 4;
/// Accepted iterates without progress in violation or z after which a start has stalled even
/// while its steps are large (it wanders without getting closer; same measurement: the longest
/// plateau left for a lower feasible z was 16 iterates).
pub const STALL_LONG_ITERATIONS: usize = 20;
/// Progress in feasibility: a violation below this share of the least one before.
pub const STALL_RATIO: f64 = 0.9;
/// Progress in z (minimum-z starts): z lower by more than this than before the window.
pub const STALL_Z_STEP: f64 = 1e-3;
/// A start whose step (largest change of a design variable other than z, in the variable's
/// unit: rad for the joints' control points, m for the paper formulation's translations)
/// exceeded this within the last [`STALL_ITERATIONS`] iterates is still moving, not settled:
/// it is not stopped (before [`STALL_LONG_ITERATIONS`]). Settled starts step by 1e-3 or less.
pub const STALL_STEP: f64 = 0.05;
/// Violations below this (in the rows' units) never count as a stall: the start may be
/// closing in on a feasible point.
pub const STALL_MIN_VIOLATION: f64 = 1e-4;
/// A start has joined an earlier start's stall point when an accepted iterate comes within this
/// of it in every design variable (z included), in the variable's unit (rad for the joints'
/// control points): the same point, to the size of a settled start's last steps (1e-3 or
/// less, see [`STALL_STEP`]). See [`JoinTarget`].
pub const JOIN_TOLERANCE: f64 = 1e-3;

/// The point where an earlier start of the same round stalled infeasible (design variables in
/// the watched problem's layout, z included for a minimum-z start), and that start's name. A
/// watched start whose accepted iterate reaches it (within [`JOIN_TOLERANCE`] in every
/// variable) while its own violation is above [`STALL_MIN_VIOLATION`] stops there, as
/// "joined": from there the earlier start went on and settled without reaching feasibility.
/// The point is fixed before the start begins, so the outcome does not depend on the order
/// in which threads run.
#[derive(Clone, Debug)]
pub struct JoinTarget {
    /// The earlier start's name.
    pub start: String,
    /// Its stall point.
    pub x: Vec<f64>,
}

/// Watches a certification start's solve through the [`Nlp`] calls: the backend marks its
/// accepted iterates ([`Request::at_accepted_iterate`]), so the constraint violation, z and step there are
/// the start's progress (see the module doc for when it has stalled). Every evaluation after
/// the stall reports "undefined here" (NaN, as the [`Nlp`] contract allows), so the backend's
/// line search ends the solve at the last accepted iterate, which dynlift's own check then
/// judges. The constraint values of an accepted iterate are those the backend asked for at the
/// same point (its line search's), not computed again. Solve through
/// [`Observed`]`::new(problem, StallWatch::new(&problem, …))`.
pub struct StallWatch {
    lower: Vec<f64>,
    upper: Vec<f64>,
    values: Vec<f64>,
    /// The point `values` were computed at (empty: none).
    values_at: Vec<f64>,
    /// Index of z among the design variables (minimum-z starts).
    z_index: Option<usize>,
    /// The previous accepted iterate.
    last: Vec<f64>,
    /// (violation, z, step) at each accepted iterate.
    history: Vec<(f64, f64, f64)>,
    /// The accepted iterate (1-based) at which the start was declared stalled (or joined).
    pub stalled_at: Option<usize>,
    /// An earlier start's stall point this start stops at when it reaches it.
    pub join: Option<JoinTarget>,
    /// The accepted iterate (1-based) at which the start reached [`StallWatch::join`].
    pub joined_at: Option<usize>,
    /// The lowest-z accepted iterate (for an effort solve, the last one) whose every row holds
    /// within [`FEASIBILITY_TOLERANCE`]: its z and design variables.
    pub feasible_iterate: Option<(f64, Vec<f64>)>,
}

impl StallWatch {
    /// A watch for solves of `problem`; `z_index` is z's place among the design variables
    /// (minimum-z goal).
    pub fn new(problem: &dyn Nlp, z_index: Option<usize>) -> Self {
        let m = problem.n_cons();
        let (mut lower, mut upper) = (vec![0.0; m], vec![0.0; m]);
        problem.con_bounds(&mut lower, &mut upper);
        StallWatch {
            lower,
            upper,
            values: vec![0.0; m],
            values_at: Vec::new(),
            z_index,
            last: Vec::new(),
            history: Vec::new(),
            stalled_at: None,
            join: None,
            joined_at: None,
            feasible_iterate: None,
        }
    }

    fn observe(&mut self, nlp: &mut dyn Nlp, x: &[f64]) {
        if self.values_at.as_slice() != x {
            nlp.constraints(x, &mut self.values);
        }
        // The largest violation (a NaN row counts 0).
        let v = crate::solver::largest_excess(&self.values, &self.lower, &self.upper).0;
        let z = self.z_index.map_or(0.0, |i| x[i]);
        let step = if self.last.len() == x.len() {
            x.iter()
                .zip(&self.last)
                .enumerate()
                .filter(|(i, _)| Some(*i) != self.z_index)
                .map(|(_, (a, b))| (a - b).abs())
                .fold(0.0, f64::max)
        } else {
            0.0
        };
        self.last.clear();
        self.last.extend_from_slice(x);
        self.history.push((v, z, step));
        if v <= FEASIBILITY_TOLERANCE
            && (self.z_index.is_none() || self.feasible_iterate.as_ref().is_none_or(|f| z < f.0))
        {
            self.feasible_iterate = Some((z, x.to_vec()));
        }
        let k = self.history.len();
        if v <= STALL_MIN_VIOLATION {
            return;
        }
        if let Some(j) = self.join.as_ref().filter(|j| j.x.len() == x.len()) {
            let near = x
                .iter()
                .zip(&j.x)
                .all(|(a, b)| (a - b).abs() <= JOIN_TOLERANCE);
            if near {
                self.joined_at = Some(k);
                self.stalled_at = Some(k);
                return;
            }
        }
        let no_progress = |w: usize| {
            if k <= w {
                return false;
            }
            let (before, window) = self.history.split_at(k - w);
            // Never against a violation already within the stall threshold: a start that sat
            // on a (nearly) feasible point and left it to lower z (a dense refinement's
            // re-solve starts at a grid-feasible optimum) compares with the least violation
            // since it left; none before the window means it is still progressing.
            let least_before = before
                .iter()
                .map(|h| h.0)
                .filter(|v| *v > STALL_MIN_VIOLATION)
                .fold(f64::INFINITY, f64::min);
            let z_before = before.last().expect("k > window").1;
            let feasibility = window.iter().any(|h| h.0 < STALL_RATIO * least_before);
            let lower_z = window.iter().any(|h| h.1 < z_before - STALL_Z_STEP);
            !feasibility && !lower_z
        };
        let moving = self.history[k.saturating_sub(STALL_ITERATIONS)..]
            .iter()
            .any(|h| h.2 > STALL_STEP);
        if (no_progress(STALL_ITERATIONS) && !moving) || no_progress(STALL_LONG_ITERATIONS) {
            self.stalled_at = Some(k);
        }
    }
}

/// Answer `request` at `x` from `nlp`, keeping a copy of its constraint values in `values`
/// (when it asks for all of them) and the point they belong to in `values_at`: a watch's
/// evaluation. Returns whether the backend is at an accepted iterate there
/// ([`Request::at_accepted_iterate`]: an iterate to observe).
pub(super) fn evaluate_keeping_rows(
    nlp: &mut dyn Nlp,
    x: &[f64],
    request: Request<'_>,
    values: &mut [f64],
    values_at: &mut Vec<f64>,
) -> bool {
    let accepted = request.at_accepted_iterate();
    let mut constraints = request.constraints;
    Request {
        constraints: constraints.as_deref_mut(),
        ..request
    }
    .answer(nlp, x);
    if let Some(c) = constraints.filter(|c| c.len() == values.len()) {
        values.copy_from_slice(c);
        values_at.clear();
        values_at.extend_from_slice(x);
    }
    accepted
}

impl Observer for StallWatch {
    fn evaluate(&mut self, nlp: &mut dyn Nlp, x: &[f64], request: Request<'_>) {
        if self.stalled_at.is_some() {
            return request.undefined();
        }
        if evaluate_keeping_rows(nlp, x, request, &mut self.values, &mut self.values_at) {
            self.observe(nlp, x);
        }
    }

    fn stop_requested(&self) -> bool {
        self.stalled_at.is_some()
    }
}

/// What [`watched`] solves report: the iterate at which the last solve was stopped (`None`:
/// it ended on its own), and the lowest-z feasible accepted iterate of all its solves (see
/// [`StallWatch::feasible_iterate`]).
#[derive(Default)]
pub struct WatchLog {
    /// The accepted iterate the last solve was stopped at.
    pub stalled: Cell<Option<usize>>,
    /// The accepted iterate at which the last solve reached its [`JoinTarget`] (and stopped).
    pub joined: Cell<Option<usize>>,
    /// z and design variables of the lowest-z accepted iterate (over every solve) that met
    /// every row within [`FEASIBILITY_TOLERANCE`]; for effort solves the last such iterate.
    pub feasible_iterate: RefCell<Option<(f64, Vec<f64>)>>,
}

/// A solve function (for [`crate::lifting::predict::solve_problem_with`]) that watches each
/// solve with a [`StallWatch`] and records in `log` where it stopped and the best feasible
/// iterate it passed.
pub fn watched<'c>(
    z_index: Option<usize>,
    log: &'c WatchLog,
) -> impl Fn(&mut dyn Nlp, &[f64], &SolverSettings) -> Solution + 'c {
    watched_joining(z_index, None, log)
}

/// [`watched`], each solve also stopping where it reaches `join` (see [`JoinTarget`]); `log`
/// then records the iterate ([`WatchLog::joined`]).
pub fn watched_joining<'c>(
    z_index: Option<usize>,
    join: Option<JoinTarget>,
    log: &'c WatchLog,
) -> impl Fn(&mut dyn Nlp, &[f64], &SolverSettings) -> Solution + 'c {
    move |nlp: &mut dyn Nlp, x0: &[f64], s: &SolverSettings| {
        let mut watch = StallWatch::new(&*nlp, z_index);
        watch.join = join.clone();
        let mut w = Observed::new(nlp, watch);
        let sol = solver::solve(&mut w, x0, s);
        log.stalled.set(w.observer.stalled_at);
        log.joined.set(w.observer.joined_at);
        if let Some((z, x)) = w.observer.feasible_iterate {
            let mut best = log.feasible_iterate.borrow_mut();
            if z_index.is_none() || best.as_ref().is_none_or(|b| z < b.0) {
                *best = Some((z, x));
            }
        }
        sol
    }
}

/// The solver-status word of a solve stopped where it joined `start`'s stall point.
pub fn joined_status(start: &str, backend_status: &str) -> String {
    format!(
        "stopped by dynlift: reached the point where `{start}` stalled infeasible (within {JOIN_TOLERANCE} in every variable) ({backend_status})"
    )
}

/// The solver-status word of a stopped solve.
pub fn stopped_status(backend_status: &str) -> String {
    format!(
        "stopped by dynlift: no progress in violation or z over {STALL_ITERATIONS} iterates without a step above {STALL_STEP}, or over {STALL_LONG_ITERATIONS} ({backend_status})"
    )
}

#[cfg(test)]
pub(super) mod tests {
    use super::*;

    /// One row, c = x[0] ≤ 0 (its violation is x[0]); x[1] is z (also per_joint's tests').
    pub(crate) struct Toy;
    impl Nlp for Toy {
        fn n_vars(&self) -> usize {
            2
        }
        fn n_cons(&self) -> usize {
            1
        }
        fn var_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
            lower.fill(-10.0);
            upper.fill(10.0);
        }
        fn con_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
            lower[0] = f64::NEG_INFINITY;
            upper[0] = 0.0;
        }
        fn objective(&mut self, x: &[f64]) -> f64 {
            x[1]
        }
        fn gradient(&mut self, _: &[f64], g: &mut [f64]) {
            g.copy_from_slice(&[0.0, 1.0]);
        }
        fn constraints(&mut self, x: &[f64], c: &mut [f64]) {
            c[0] = x[0];
        }
        fn jacobian_structure(&self) -> Vec<(usize, usize)> {
            vec![(0, 0)]
        }
        fn jacobian_values(&mut self, _: &[f64], v: &mut [f64]) {
            v[0] = 1.0;
        }
    }

    /// The watch after accepted iterates with violations `v` at a fixed z (steps ≤ 1e-4).
    fn watch_after(v: &[f64], join: Option<JoinTarget>) -> StallWatch {
        let mut nlp = Toy;
        let mut w = StallWatch::new(&nlp, Some(1));
        w.join = join;
        for &v in v {
            w.observe(&mut nlp, &[v, 0.5]);
            if w.stalled_at.is_some() {
                break;
            }
        }
        w
    }

    #[test]
    fn a_start_that_left_a_feasible_point_is_not_stopped_against_its_near_zero_violation() {
        // A re-solve from a grid-feasible optimum (violation 1e-12) that trades violation for
        // z and then closes in again: compared with 1e-12, no later iterate would count as
        // progress and the window would stop it at 1.1e-4 (random-151).
        let w = watch_after(
            &[1e-12, 1.14e-4, 1.12e-4, 1.1e-4, 1.08e-4, 1.0e-4, 5e-5],
            None,
        );
        assert_eq!(w.stalled_at, None);
        // Settled above the threshold after leaving: stopped once a window has nothing to
        // show against the least violation since it left.
        let w = watch_after(&[1e-12, 2e-3, 2e-3, 2e-3, 2e-3, 2e-3, 2e-3, 2e-3], None);
        assert_eq!(w.stalled_at, Some(6));
    }

    #[test]
    fn a_start_stops_where_it_reaches_an_earlier_starts_stall_point_while_infeasible() {
        let target = |x0: f64| {
            Some(JoinTarget {
                start: "effort".into(),
                x: vec![x0, 0.5],
            })
        };
        // Far from the point (2e-3 in the first variable): not joined.
        let w = watch_after(&[0.4, 0.2, 0.1], target(0.402));
        assert_eq!(w.joined_at, None);
        // Within JOIN_TOLERANCE of it, violation 0.1: joined at that iterate.
        let w = watch_after(&[0.4, 0.2, 0.1005], target(0.1));
        assert_eq!(w.joined_at, Some(3));
        assert_eq!(w.stalled_at, Some(3));
        // A point within the stall threshold is never joined (it may be closing in).
        let w = watch_after(&[0.4, 0.2, 5e-5], target(5e-5));
        assert_eq!(w.joined_at, None);
    }
}
