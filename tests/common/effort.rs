//! Effort solves from the named starts, shared by the agreement tests (tests/certified.rs,
//! tests/random_tasks.rs).

use dynlift::lifting::predict::{named_start, solve_problem, TaskProblems, NAMED_STARTS};
use dynlift::lifting::{Goal, PredictOptions, Task};

/// Effort solves at `z` of `task` from each named start ([`NAMED_STARTS`]) with the task's
/// options, capped at `cap` iterations (`None`: the task's own cap): (start, effort) of each
/// that our check calls feasible.
pub fn effort_from_named_starts(task: &Task, z: f64, cap: Option<usize>) -> Vec<(String, f64)> {
    let problems = TaskProblems::new(task).unwrap();
    let mut options = PredictOptions::from_task(task).unwrap();
    if let Some(cap) = cap {
        options.solver.max_iterations = options.solver.max_iterations.min(cap);
    }
    let mut out = Vec::new();
    for name in NAMED_STARTS {
        let mut problem = problems.problem(Goal::Effort { z }).unwrap();
        let Ok(x0) = named_start(&problem, name, z) else {
            continue;
        };
        let p = solve_problem(&mut problem, &x0, &options);
        if p.is_feasible() {
            out.push((name.to_string(), p.effort));
        }
    }
    out
}
