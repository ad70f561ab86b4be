//! Our SQP's first line-search trial asks for its derivatives with its values
//! (`SolverSettings::sqp_trial_derivatives`, `Request::trial`): the iterates, the watches'
//! view of them and every answer must be those of the two-call way, bit for bit; only the
//! number of evaluations may change.

use dynlift::lifting::formulation::problem_for_task;
use dynlift::lifting::{Goal, Task};
use dynlift::percentile::{find_percentile, Method, SearchSettings};
use dynlift::solver::{self, Nlp, Observed, Observer, Request, Solution, SolverSettings};
use std::path::Path;

fn study_task(name: &str) -> Task {
    Task::from_file(
        &Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("data/studies/xiang2019")
            .join(name),
    )
    .expect("study task")
}

fn settings(trial_derivatives: bool) -> SolverSettings {
    SolverSettings {
        sqp_trial_derivatives: trial_derivatives,
        ..SolverSettings::default()
    }
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// Every output of two solves equal bit for bit, the evaluations and the time aside.
fn assert_same_solve(a: &Solution, b: &Solution, what: &str) {
    assert_eq!(a.status, b.status, "{what}");
    assert_eq!(a.backend_status, b.backend_status, "{what}");
    assert_eq!(a.iterations, b.iterations, "{what}");
    assert_eq!(bits(&a.x), bits(&b.x), "{what}");
    assert_eq!(a.objective.to_bits(), b.objective.to_bits(), "{what}");
    let opt = |v: &Option<Vec<f64>>| v.as_deref().map(bits);
    assert_eq!(
        opt(&a.constraint_multipliers),
        opt(&b.constraint_multipliers),
        "{what}"
    );
    assert_eq!(
        opt(&a.bound_multipliers),
        opt(&b.bound_multipliers),
        "{what}"
    );
}

/// Records the points a watch takes for accepted iterates, and whether an empty request (the
/// `accepted` notice) ever reached the problem.
#[derive(Default)]
struct Iterates {
    accepted: Vec<Vec<u64>>,
    trials_with_derivatives: usize,
    empty_requests_passed_on: usize,
}

impl Observer for Iterates {
    fn evaluate(&mut self, nlp: &mut dyn Nlp, x: &[f64], request: Request<'_>) {
        if request.at_accepted_iterate() {
            self.accepted.push(bits(x));
        }
        if request.trial {
            assert!(request.wants_derivatives() && request.constraints.is_some());
            self.trials_with_derivatives += 1;
        }
        if request.asks_nothing() {
            // `Request::answer` does not pass it on; count if it did.
            let mut probe = Counting {
                inner: nlp,
                calls: 0,
            };
            request.answer(&mut probe, x);
            self.empty_requests_passed_on += probe.calls;
        } else {
            request.answer(nlp, x);
        }
    }
}

/// Counts the evaluations that reach `inner`.
struct Counting<'a> {
    inner: &'a mut dyn Nlp,
    calls: usize,
}

impl Nlp for Counting<'_> {
    fn n_vars(&self) -> usize {
        self.inner.n_vars()
    }
    fn n_cons(&self) -> usize {
        self.inner.n_cons()
    }
    fn var_bounds(&self, l: &mut [f64], u: &mut [f64]) {
        self.inner.var_bounds(l, u)
    }
    fn con_bounds(&self, l: &mut [f64], u: &mut [f64]) {
        self.inner.con_bounds(l, u)
    }
    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        self.inner.jacobian_structure()
    }
    fn evaluate_all(&mut self, x: &[f64], request: Request<'_>) {
        self.calls += 1;
        self.inner.evaluate_all(x, request)
    }
}

#[test]
fn effort_and_minimum_z_solves_take_the_same_iterates_in_fewer_evaluations() {
    for (file, goal, z0) in [
        ("s05.toml", Goal::Effort { z: 1.0 }, 1.0),
        ("s12.toml", Goal::Effort { z: 0.9 }, 0.9),
        ("s05.toml", Goal::MinZ, 2.0),
    ] {
        let task = study_task(file);
        let what = format!("{file} {goal:?}");
        let run = |on: bool| {
            let mut problem = problem_for_task(&task, goal).expect("problem");
            let x0 = problem.initial_guess(z0);
            let mut watched = Observed::new(&mut problem, Iterates::default());
            let sol = solver::solve(&mut watched, &x0, &settings(on));
            (sol, watched.observer)
        };
        let (off, off_seen) = run(false);
        let (on, on_seen) = run(true);
        assert!(off.status.is_converged(), "{what}: {:?}", off.status);
        assert_same_solve(&on, &off, &what);
        // The watch sees the same accepted iterates, in the same order.
        assert_eq!(
            on_seen.accepted.len(),
            off_seen.accepted.len(),
            "{what}: accepted iterates seen"
        );
        assert!(on_seen.accepted == off_seen.accepted, "{what}");
        assert_eq!(off_seen.trials_with_derivatives, 0, "{what}");
        assert!(on_seen.trials_with_derivatives > 0, "{what}");
        assert_eq!(on_seen.empty_requests_passed_on, 0, "{what}");
        // Most first trials are accepted there: one call instead of two each.
        assert!(
            on.evaluations < off.evaluations,
            "{what}: {} evaluations against {}",
            on.evaluations,
            off.evaluations
        );
    }
}

/// The certified search watches its starts (stall, join) and each joint's own solve (settle)
/// through the accepted iterates: with the setting on or off, the same answer and the same
/// evidence, start by start.
#[test]
fn the_certified_search_and_each_joints_own_z_are_the_same_either_way() {
    let task = study_task("s03.toml");
    let run = |on: bool| {
        let mut s = SearchSettings::for_task(&task, Method::Certified)
            .expect("settings")
            .with_per_joint(true);
        s.predict.solver.sqp_trial_derivatives = on;
        find_percentile(&task, &s).expect("search")
    };
    let (off, on) = (run(false), run(true));
    assert_eq!(
        on.z.map(f64::to_bits),
        off.z.map(f64::to_bits),
        "z* {:?} against {:?}",
        on.z,
        off.z
    );
    assert_eq!(on.solves, off.solves);
    assert_eq!(on.evidence.len(), off.evidence.len());
    for (a, b) in on.evidence.iter().zip(&off.evidence) {
        assert_eq!(a.start, b.start);
        assert_eq!(a.outcome, b.outcome, "start {}", a.start);
        assert_eq!(a.iterations, b.iterations, "start {}", a.start);
        assert_eq!(a.solver_status, b.solver_status, "start {}", a.start);
    }
    let (pa, pb) = (
        on.prediction.expect("motion"),
        off.prediction.expect("motion"),
    );
    assert_eq!(bits(&pa.x), bits(&pb.x));
    assert_eq!(pa.iterations, pb.iterations);
    assert_eq!(on.per_joint, off.per_joint);
}
