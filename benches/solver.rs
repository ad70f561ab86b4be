//! The solver backends side by side, in one run:
//! - the lifting-shaped test problem (50 variables, 504 constraints, 4 005 Jacobian nonzeros)
//!   from the same start, per backend;
//! - one effort-optimal solve of the bundled example task at z = 1 from the cold start, per
//!   backend, with a fresh solver and with a reused [`Solver`] workspace;
//! - before the timed runs, a table of every study task's effort solve at z = 2.5 (comfortably
//!   feasible for all 19) per backend: iterations, status and the median of 5 wall times, with
//!   the median over the tasks (the issue #14 target is ≤ 3 ms), and the part of it spent
//!   outside the problem's `evaluate_all` (the solver's own work);
//! - one derivative check.

use criterion::{criterion_group, criterion_main, Criterion};
use dynlift::lifting::formulation::problem_for_task;
use dynlift::lifting::{Goal, PredictOptions, Task};
use dynlift::solver::test_problems::TrackingProblem;
use dynlift::solver::{
    check_derivatives, solve, Backend, Nlp, Observed, Observer, Request, Solver, SolverSettings,
};
use std::hint::black_box;
use std::path::Path;
use std::time::Instant;

/// The backends to compare (Ipopt only with the `ipopt` feature).
fn backends() -> Vec<Backend> {
    [Backend::Sqp, Backend::SqpCraft, Backend::Ipopt]
        .into_iter()
        .filter(|b| b.is_available())
        .collect()
}

fn task(path: &str) -> Task {
    Task::from_file(&Path::new(env!("CARGO_MANIFEST_DIR")).join(path)).expect("task file")
}

/// Times the problem's `evaluate_all` calls, so that a solve's time splits into the
/// problem's evaluations and the solver's own work.
struct Timed {
    seconds: f64,
}

impl Observer for Timed {
    fn evaluate(&mut self, nlp: &mut dyn Nlp, x: &[f64], request: Request<'_>) {
        let began = Instant::now();
        request.answer(nlp, x);
        self.seconds += began.elapsed().as_secs_f64();
    }
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Every study task's effort solve at z = 2.5, per backend: a table on stderr.
fn study_table() {
    let z = 2.5;
    let tasks: Vec<Task> = (1..=19)
        .map(|i| task(&format!("data/studies/xiang2019/s{i:02}.toml")))
        .collect();
    for backend in backends() {
        let mut per_task = Vec::new();
        let mut overheads = Vec::new();
        let mut line = String::new();
        for (i, t) in tasks.iter().enumerate() {
            let mut settings = PredictOptions::from_task(t).expect("options").solver;
            settings.backend = backend;
            let mut problem = problem_for_task(t, Goal::Effort { z }).expect("problem");
            let x0 = problem.initial_guess(z);
            let mut times = Vec::new();
            let mut own = Vec::new();
            let mut last = None;
            for _ in 0..5 {
                let mut timed = Observed::new(&mut problem, Timed { seconds: 0.0 });
                let began = Instant::now();
                let s = solve(&mut timed, &x0, &settings);
                let total = began.elapsed().as_secs_f64() * 1e3;
                times.push(total);
                own.push(total - timed.observer.seconds * 1e3);
                last = Some(s);
            }
            let s = last.expect("solved");
            let ms = median(&mut times);
            let overhead = median(&mut own);
            per_task.push(ms);
            overheads.push(overhead);
            line.push_str(&format!(
                "  s{:02}: {:>3} it {:>3} evaluations {:>7.2} ms, of which solver {:>6.2} ms; {:?} f = {:.6} viol {:.1e}\n",
                i + 1,
                s.iterations,
                s.evaluations,
                ms,
                overhead,
                s.status,
                s.objective,
                s.max_constraint_violation
            ));
        }
        eprintln!(
            "study effort solves at z = {z}, backend {}: median {:.2} ms per solve, of which the \
             solver's own work (outside evaluate_all) {:.2} ms\n{line}",
            backend.as_str(),
            median(&mut per_task),
            median(&mut overheads)
        );
    }
}

fn bench_backends(c: &mut Criterion) {
    study_table();
    let mut group = c.benchmark_group("tracking_50x504");
    group.sample_size(20);
    for backend in backends() {
        let settings = SolverSettings {
            backend,
            ..SolverSettings::default()
        };
        let mut p = TrackingProblem::new();
        let x0 = p.start();
        let s = solve(&mut p, &x0, &settings);
        eprintln!(
            "{}: status {:?} ({}), {} iterations, {} evaluations, f = {:.10}, violation {:.2e}",
            backend.as_str(),
            s.status,
            s.backend_status,
            s.iterations,
            s.evaluations,
            s.objective,
            s.max_constraint_violation
        );
        group.bench_function(backend.as_str(), |b| {
            b.iter(|| solve(&mut p, black_box(&x0), &settings))
        });
    }
    group.finish();

    let example = task("examples/task.toml");
    let mut group = c.benchmark_group("effort_solve_example_z1");
    group.sample_size(20);
    for backend in backends() {
        let mut settings = PredictOptions::from_task(&example).expect("options").solver;
        settings.backend = backend;
        let mut problem = problem_for_task(&example, Goal::Effort { z: 1.0 }).expect("problem");
        let x0 = problem.initial_guess(1.0);
        let s = solve(&mut problem, &x0, &settings);
        eprintln!(
            "example z = 1, {}: {:?}, {} iterations, {} evaluations, f = {:.8}",
            backend.as_str(),
            s.status,
            s.iterations,
            s.evaluations,
            s.objective
        );
        group.bench_function(backend.as_str(), |b| {
            b.iter(|| solve(&mut problem, black_box(&x0), &settings))
        });
        if backend == Backend::Sqp {
            let mut solver = Solver::new();
            group.bench_function("sqp_reused_workspace", |b| {
                b.iter(|| solver.solve(&mut problem, black_box(&x0), &settings))
            });
        }
    }
    group.finish();

    let mut p = TrackingProblem::new();
    let x0 = p.start();
    c.bench_function("check_derivatives_tracking", |b| {
        b.iter(|| check_derivatives(&mut p, black_box(&x0), 1e-6))
    });
}

criterion_group!(benches, bench_backends);
criterion_main!(benches);
