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

/// Records the points a watch takes for accepted iterates, the trials that asked for
/// derivatives and the `accepted` notices (requests asking for nothing); passes every request
/// on with `Request::answer`, as the watches do.
#[derive(Default)]
struct Iterates {
    accepted: Vec<Vec<u64>>,
    trials_with_derivatives: usize,
    notices: usize,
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
            self.notices += 1;
        }
        request.answer(nlp, x);
    }
}

/// Below [`Iterates`]: counts the requests asking for nothing that reach the problem.
#[derive(Default)]
struct EmptyRequests(usize);

impl Observer for EmptyRequests {
    fn evaluate(&mut self, nlp: &mut dyn Nlp, x: &[f64], request: Request<'_>) {
        if request.asks_nothing() {
            self.0 += 1;
        }
        request.answer(nlp, x);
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
            let mut below = Observed::new(&mut problem, EmptyRequests::default());
            let mut watched = Observed::new(&mut below, Iterates::default());
            let sol = solver::solve(&mut watched, &x0, &settings(on));
            let seen = watched.observer;
            (sol, seen, below.observer.0)
        };
        let (off, off_seen, off_empty) = run(false);
        let (on, on_seen, on_empty) = run(true);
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
        // Every speculative trial that was accepted is announced, and the notice stops at the
        // watch: it never reaches the problem.
        assert_eq!(off_seen.notices, 0, "{what}");
        assert!(on_seen.notices > 0, "{what}");
        assert_eq!((off_empty, on_empty), (0, 0), "{what}");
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
