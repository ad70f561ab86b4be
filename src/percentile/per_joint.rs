//! Each joint's own required z: ending each minimum-z solve of the relaxation once z has
//! settled on a feasible iterate (issue #14, "a cheaper stopping rule for the relaxation").
//!
//! The relaxation's objective is z + [`MIN_Z_EFFORT_WEIGHT`](crate::lifting::formulation::MIN_Z_EFFORT_WEIGHT)
//! · effort. With five joints unlimited the effort of the lowest-z motions is large (hundreds
//! of times the task's own), so after z has reached its value the solve spends many more
//! iterates trading a little z against effort along a flat valley (measured on
//! `examples/task.toml`: the knee's solve has z within 2e-4 of its end at iterate 27 of 51).
//! Only z is reported, so the watch ends the solve there: once [`SETTLE_ITERATIONS`] + 1
//! consecutive accepted iterates have z within [`SETTLE_Z_RANGE`] of each other and the last
//! one meets every row within [`SETTLE_VIOLATION`].
//! An iterate at z's lower bound that meets every row within [`SETTLE_VIOLATION`] ends the
//! solve at once: no lower z exists (the joint does not limit the lift at any z allowed).
//!
//! A dense refinement's re-solve (from the point the solve before returned, with more rows)
//! continues that solve: our SQP starts from its final quasi-Newton matrix, and the watch from
//! its history of z (see [`settling`]).
//!
//! Such a solve is reported as converged at that iterate (its backend word says it was
//! stopped), so that the dense refinement runs on it as on a converged solve; the verdict
//! still comes from dynlift's own check of the point (every row on the grid and between the
//! grid points), never from the watch.

use super::stall::evaluate_keeping_rows;
use std::cell::RefCell;

use crate::solver::{
    self, Nlp, Observed, Observer, Request, Solution, SolveStatus, SolverSettings, WarmStart,
};

/// Accepted iterates over which z must stay within [`SETTLE_Z_RANGE`] (the window holds this
/// many iterates after the first). Chosen 2026-12-15 on the 19 study tasks and random-000 …
/// random-039 (BENCHMARKS.md, "Each joint's own z, seventh session"): 3 with a range of 1e-4
/// moved one own z by 0.002, 2 by 0.005; 4 with 2e-4 moved none by more than 0.0007.
pub const SETTLE_ITERATIONS: usize = 4;
/// Largest spread of z over the window for the solve to count as settled (z-score units).
pub const SETTLE_Z_RANGE: f64 = 2e-4;
/// Largest violation of any row of the solved problem (rows' units) at the iterate the solve
/// stops at: the SQP's own constraint tolerance, ten times below dynlift's
/// [`FEASIBILITY_TOLERANCE`](crate::lifting::predict::FEASIBILITY_TOLERANCE).
pub const SETTLE_VIOLATION: f64 = 1e-6;

/// Watches a minimum-z solve through its [`Nlp`] calls (the backend marks its accepted iterates,
/// [`Request::at_accepted_iterate`]) and stops it once z has settled (see the
/// module doc): every later evaluation away from the stop point reports "undefined here" (NaN,
/// as the [`Nlp`] contract allows), so the backend's line search ends the solve at that
/// iterate; an evaluation at the stop point itself (the backend's own final check) is answered.
/// It says so ([`Observer::stop_requested`]), so our SQP ends there at once, without the step
/// QP and the undefined trials.
struct SettleWatch {
    lower: Vec<f64>,
    upper: Vec<f64>,
    values: Vec<f64>,
    /// The point `values` were computed at (empty: none).
    values_at: Vec<f64>,
    z_index: usize,
    /// (violation, z) at each accepted iterate.
    history: Vec<(f64, f64)>,
    /// The accepted iterate (1-based) the solve was stopped at.
    stopped_at: Option<usize>,
    stop_x: Vec<f64>,
    /// A re-solve's start point, the previous solve's end whose z is already the last entry
    /// of the carried `history`: not recorded again, and never stopped at.
    skip: Option<Vec<f64>>,
    /// Entries of `history` from the solve before, less one (its end point, this solve's
    /// start): `history.len() - carried` counts this solve's accepted iterates.
    carried: usize,
    /// z's lower bound: an iterate there that meets every row ends the solve at once.
    z_floor: f64,
    /// Whether the solve was stopped at `z_floor` (else z settled).
    at_floor: bool,
}

impl SettleWatch {
    fn new(problem: &dyn Nlp, z_index: usize) -> Self {
        let m = problem.n_cons();
        let (mut lower, mut upper) = (vec![0.0; m], vec![0.0; m]);
        problem.con_bounds(&mut lower, &mut upper);
        let n = problem.n_vars();
        let (mut x_lower, mut x_upper) = (vec![0.0; n], vec![0.0; n]);
        problem.var_bounds(&mut x_lower, &mut x_upper);
        SettleWatch {
            z_floor: x_lower[z_index],
            at_floor: false,
            lower,
            upper,
            values: vec![0.0; m],
            values_at: Vec::new(),
            z_index,
            history: Vec::new(),
            stopped_at: None,
            stop_x: Vec::new(),
            skip: None,
            carried: 0,
        }
    }

    /// Record the accepted iterate `x`; stop there if z has settled.
    fn observe(&mut self, nlp: &mut dyn Nlp, x: &[f64]) {
        if self.skip.take().is_some_and(|start| start == x) {
            return;
        }
        if self.values_at.as_slice() != x {
            nlp.constraints(x, &mut self.values);
        }
        let v = self
            .values
            .iter()
            .zip(self.lower.iter().zip(&self.upper))
            .map(|(c, (l, u))| {
                if c.is_nan() {
                    f64::INFINITY
                } else {
                    (l - c).max(c - u).max(0.0)
                }
            })
            .fold(0.0, f64::max);
        let z = x[self.z_index];
        self.history.push((v, z));
        let k = self.history.len();
        if v > SETTLE_VIOLATION {
            return;
        }
        // At the bound no iterate can have a lower z: the joint does not limit the lift at any
        // z the problem allows (the dense check still judges the point).
        let at_floor = z <= self.z_floor;
        let settled = at_floor
            || k > SETTLE_ITERATIONS && {
                let (lo, hi) = self.history[k - 1 - SETTLE_ITERATIONS..]
                    .iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), h| {
                        (lo.min(h.1), hi.max(h.1))
                    });
                hi - lo < SETTLE_Z_RANGE
            };
        if settled {
            self.stopped_at = Some(k - self.carried);
            self.stop_x = x.to_vec();
            self.at_floor = at_floor;
        }
    }
}

impl Observer for SettleWatch {
    fn evaluate(&mut self, nlp: &mut dyn Nlp, x: &[f64], request: Request<'_>) {
        if self.stopped_at.is_some() {
            if x == self.stop_x.as_slice() {
                return request.answer(nlp, x);
            }
            return request.undefined();
        }
        if evaluate_keeping_rows(nlp, x, request, &mut self.values, &mut self.values_at) {
            self.observe(nlp, x);
        }
    }

    fn stop_requested(&self) -> bool {
        self.stopped_at.is_some()
    }
}

/// What a minimum-z solve leaves for the next solve from its end point (see [`settling`]).
#[derive(Default)]
struct Carry {
    /// The point the last solve returned.
    x: Vec<f64>,
    /// Our SQP's final quasi-Newton matrix there (n × n; empty if none).
    hessian: Vec<f64>,
    /// Its watch's (violation, z) at each accepted iterate, the last one at `x`.
    history: Vec<(f64, f64)>,
}

/// A solve function (for [`crate::lifting::predict::solve_with_starts_with`]) for a
/// minimum-z problem whose z is design variable `z_index`: each solve (the first and each
/// dense refinement's re-solve) is watched and ended once z has settled (module doc); such a
/// solve comes back as [`SolveStatus::Converged`] at that iterate, its backend word saying it
/// was stopped.
///
/// A solve from exactly the point the previous one returned (the dense refinement's re-solve:
/// the same variables, more rows) continues that solve: our SQP starts from its final
/// quasi-Newton matrix instead of a fresh one ([`WarmStart::hessian`]), and the watch from its
/// history of z (the start is not recorded twice, and never stopped at), so the window of
/// [`SETTLE_ITERATIONS`] + 1 iterates may span the two solves; the last iterate must still meet
/// every row of the re-solved problem. Measured 2026-12-16 (BENCHMARKS.md, "Each joint's own
/// z, eleventh session"): the re-solves' iterations −12 % on the 19 study tasks and −34 % on
/// random-000 … random-039, no own z moved by more than 0.00063.
pub(super) fn settling(
    z_index: usize,
) -> impl Fn(&mut dyn Nlp, &[f64], &SolverSettings) -> Solution {
    let carry = RefCell::new(Carry::default());
    move |nlp: &mut dyn Nlp, x0: &[f64], s: &SolverSettings| {
        let mut carry = carry.borrow_mut();
        let continuing = !carry.x.is_empty() && carry.x.as_slice() == x0;
        let mut watch = SettleWatch::new(&*nlp, z_index);
        if continuing && carry.history.last().map(|h| h.1) == Some(x0[z_index]) {
            watch.history = std::mem::take(&mut carry.history);
            watch.carried = watch.history.len() - 1;
            watch.skip = Some(x0.to_vec());
        }
        let warm = WarmStart {
            x: x0.to_vec(),
            hessian: (continuing && !carry.hessian.is_empty()).then(|| carry.hessian.clone()),
            ..WarmStart::default()
        };
        let mut w = Observed::new(nlp, watch);
        let mut sol = solver::solve_warm_keeping_hessian(&mut w, &warm, s, &mut carry.hessian);
        carry.x.clone_from(&sol.x);
        carry.history = std::mem::take(&mut w.observer.history);
        if let Some(k) = w.observer.stopped_at {
            if sol.x == w.observer.stop_x {
                sol.status = SolveStatus::Converged;
                sol.backend_status = if w.observer.at_floor {
                    format!(
                        "stopped by dynlift at iterate {k}: z at its lower bound, every row within {SETTLE_VIOLATION} ({})",
                        sol.backend_status
                    )
                } else {
                    format!(
                        "stopped by dynlift at iterate {k}: z settled (within {SETTLE_Z_RANGE} over {} iterates, every row within {SETTLE_VIOLATION}) ({})",
                        SETTLE_ITERATIONS + 1,
                        sol.backend_status
                    )
                };
            }
        }
        sol
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::percentile::stall::tests::Toy;

    /// The iterate (1-based) a watch stops at over accepted iterates (violation, z).
    fn stops_at(iterates: &[(f64, f64)]) -> Option<usize> {
        let mut nlp = Toy;
        let mut w = SettleWatch::new(&nlp, 1);
        for &(v, z) in iterates {
            w.observe(&mut nlp, &[v, z]);
            if w.stopped_at.is_some() {
                break;
            }
        }
        w.stopped_at
    }

    #[test]
    fn a_solve_stops_once_z_has_settled_on_a_feasible_iterate() {
        let iterates = [
            (0.0, 0.7),
            (0.1, -2.0),
            (1e-3, -2.3),
            (0.0, -2.35),
            (0.0, -2.3501),
            (0.0, -2.3501),
            (1e-9, -2.3501),
            (0.0, -2.3501),
        ];
        // Iterates 3..=7 still hold -2.3: not settled.
        assert_eq!(stops_at(&iterates[..7]), None);
        // Iterates 4..=8 within 1e-4, the last feasible: stopped there.
        assert_eq!(stops_at(&iterates), Some(8));
    }

    /// z at its lower bound (the toy's −10) on a feasible iterate: no iterate can be lower,
    /// so the solve ends there at once, without the window of settled iterates; at the bound
    /// but violating a row, or just above it, it does not.
    #[test]
    fn a_feasible_iterate_at_z_s_lower_bound_ends_the_solve_at_once() {
        assert_eq!(stops_at(&[(0.0, 0.7), (0.0, -5.0), (0.0, -10.0)]), Some(3));
        assert_eq!(stops_at(&[(0.0, 0.7), (1e-3, -10.0), (1e-3, -10.0)]), None);
        assert_eq!(stops_at(&[(0.0, 0.7), (0.0, -9.999), (0.0, -5.0)]), None);
    }

    #[test]
    fn a_re_solve_continues_the_watch_of_the_solve_before() {
        // The solve before ended at z = -2.3501 after four iterates there; the re-solve starts
        // at that point (infeasible on its new rows), its iterate 1.
        let before = [
            (0.0, -2.0),
            (0.0, -2.3501),
            (0.0, -2.3501),
            (0.0, -2.3501),
            (0.0, -2.3501),
        ];
        let mut nlp = Toy;
        let mut w = SettleWatch::new(&nlp, 1);
        w.history = before.to_vec();
        w.carried = before.len() - 1;
        w.skip = Some(vec![0.5, -2.3501]);
        // The start is not recorded again, nor stopped at although z is settled.
        w.observe(&mut nlp, &[0.5, -2.3501]);
        assert_eq!((w.history.len(), w.stopped_at), (5, None));
        // A feasible next iterate with z within the range of the three before the start and
        // the start: stopped there, at this solve's iterate 2.
        w.observe(&mut nlp, &[0.0, -2.35015]);
        assert_eq!(w.stopped_at, Some(2));
        // Without the history, the same iterate is only the watch's second: not settled.
        let mut fresh = SettleWatch::new(&nlp, 1);
        fresh.observe(&mut nlp, &[0.5, -2.3501]);
        fresh.observe(&mut nlp, &[0.0, -2.35015]);
        assert_eq!(fresh.stopped_at, None);
    }

    #[test]
    fn a_rising_or_infeasible_z_never_counts_as_settled() {
        // z rising by 1e-3 per feasible iterate (the knee of s08 rose from -2.944 to -2.941
        // before falling to -2.949): not settled.
        let rising: Vec<(f64, f64)> = (0..10).map(|i| (0.0, -2.95 + 1e-3 * i as f64)).collect();
        assert_eq!(stops_at(&rising), None);
        // z constant, but the last iterate violates a row by 1e-5: not stopped there.
        let mut flat: Vec<(f64, f64)> = vec![(0.0, -1.0); 5];
        flat[4].0 = 1e-5;
        assert_eq!(stops_at(&flat), None);
        flat[4].0 = 0.0;
        assert_eq!(stops_at(&flat), Some(5));
        assert_eq!(stops_at(&[(1e-5, -1.0); 8]), None);
    }
}
