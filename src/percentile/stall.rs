//! Stopping a solve that has stalled on an infeasible point (issue #14 "stop infeasible trials
//! early on a certificate, not an iteration cap").
//!
//! The backend asks for derivatives only at accepted iterates, so a wrapper around the
//! problem sees each iterate's constraint violation and z: the progress of the feasibility
//! search. A solve has stalled when, for [`STALL_ITERATIONS`] accepted iterates, no iterate's
//! violation fell below [`STALL_RATIO`] of the least one before them and z did not fall by
//! [`STALL_Z_STEP`], while the violation is above [`STALL_MIN_VIOLATION`]: it is settling on
//! an infeasible point. Every later evaluation then reports "undefined here" (NaN, as the
//! [`Nlp`] contract allows), so the backend's line search ends the solve at the last accepted
//! iterate, which dynlift's own check then judges. A stalled solve is never called feasible:
//! the verdict still comes from the check.

use crate::solver::{self, Nlp, Observed, Observer, Request, Solution, SolverSettings};
use std::cell::Cell;

/// Accepted iterates without progress after which a certification start has stalled (see
/// [`StallWatch`]). Measured 2026-12-15 (certified search, tasks' z* compared with a window of 8):
/// 6 gives the same z* on the 19 study tasks and the first 60 random tasks of
/// tests/random_tasks.rs at ~7 % less time; 5 lost a lower motion on one random task
/// (random-052: −1.513 → −1.414).
pub const STALL_ITERATIONS: usize = 6;
/// Progress in feasibility: a violation below this share of the least one before.
pub const STALL_RATIO: f64 = 0.9;
/// Progress in z (minimum-z starts): z lower by more than this than before the window.
pub const STALL_Z_STEP: f64 = 1e-3;
/// Violations below this (in the rows' units) never count as a stall: the start may be
/// closing in on a feasible point.
pub const STALL_MIN_VIOLATION: f64 = 1e-4;

/// Watches a certification start's solve through the [`Nlp`] calls: the backend asks for
/// derivatives only at accepted iterates, so the constraint violation and z there are the
/// start's progress. The start has stalled when, for [`STALL_ITERATIONS`] accepted iterates,
/// no iterate's violation fell below [`STALL_RATIO`] of the least one before them and z did
/// not fall by [`STALL_Z_STEP`], while the violation is above [`STALL_MIN_VIOLATION`]: it is
/// settling on an infeasible point. Every later evaluation then reports "undefined here"
/// (NaN, as the [`Nlp`] contract allows), so the backend's line search ends the solve at the
/// last accepted iterate, which dynlift's own check then judges. Solve through
/// [`Observed`]`::new(problem, StallWatch::new(&problem, …))`.
pub struct StallWatch {
    lower: Vec<f64>,
    upper: Vec<f64>,
    values: Vec<f64>,
    /// Index of z among the design variables (minimum-z starts).
    z_index: Option<usize>,
    /// (violation, z) at each accepted iterate.
    history: Vec<(f64, f64)>,
    /// The accepted iterate (1-based) at which the start was declared stalled.
    pub stalled_at: Option<usize>,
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
            z_index,
            history: Vec::new(),
            stalled_at: None,
        }
    }

    fn observe(&mut self, nlp: &mut dyn Nlp, x: &[f64]) {
        nlp.constraints(x, &mut self.values);
        let v = self
            .values
            .iter()
            .zip(self.lower.iter().zip(&self.upper))
            .map(|(c, (l, u))| (l - c).max(c - u).max(0.0))
            .fold(0.0, f64::max);
        self.history.push((v, self.z_index.map_or(0.0, |i| x[i])));
        let k = self.history.len();
        if k <= STALL_ITERATIONS || v <= STALL_MIN_VIOLATION {
            return;
        }
        let (before, window) = self.history.split_at(k - STALL_ITERATIONS);
        let least_before = before.iter().map(|h| h.0).fold(f64::INFINITY, f64::min);
        let z_before = before.last().expect("k > window").1;
        let feasibility = window.iter().any(|h| h.0 < STALL_RATIO * least_before);
        let lower_z = window.iter().any(|h| h.1 < z_before - STALL_Z_STEP);
        if !feasibility && !lower_z {
            self.stalled_at = Some(k);
        }
    }
}

impl Observer for StallWatch {
    fn evaluate(&mut self, nlp: &mut dyn Nlp, x: &[f64], request: Request<'_>) {
        if self.stalled_at.is_some() {
            return request.undefined();
        }
        let derivatives = request.wants_derivatives();
        request.answer(nlp, x);
        if derivatives {
            self.observe(nlp, x);
        }
    }
}

/// A solve function (for [`crate::lifting::predict::solve_problem_with`]) that watches each
/// solve with a [`StallWatch`] and records in `stalled` the iterate at which the last solve
/// was stopped (`None`: it ended on its own).
pub fn watched<'c>(
    z_index: Option<usize>,
    stalled: &'c Cell<Option<usize>>,
) -> impl Fn(&mut dyn Nlp, &[f64], &SolverSettings) -> Solution + 'c {
    move |nlp: &mut dyn Nlp, x0: &[f64], s: &SolverSettings| {
        let watch = StallWatch::new(&*nlp, z_index);
        let mut w = Observed::new(nlp, watch);
        let sol = solver::solve(&mut w, x0, s);
        stalled.set(w.observer.stalled_at);
        sol
    }
}

/// The solver-status word of a stopped solve.
pub fn stopped_status(backend_status: &str) -> String {
    format!(
        "stopped by dynlift: no progress in violation or z over {STALL_ITERATIONS} iterates ({backend_status})"
    )
}
