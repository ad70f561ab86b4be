//! The solver backends side by side, in one run:
//! - the lifting-shaped test problem (50 variables, 504 constraints, 4 005 Jacobian nonzeros)
//!   from the same start, per backend;
//! - one effort-optimal solve of the bundled example task at z = 1 from the cold start, per
//!   backend, with a fresh solver and with a reused [`Solver`] workspace;
//! - before the timed runs, a table of every study task's effort solve at z = 2.5 (comfortably
//!   feasible for all 19) per backend: iterations, status and the median of 5 wall times, with
//!   the median over the tasks (the issue #14 target is ≤ 3 ms), and the part of it spent
//!   outside the problem's `evaluate_all` (the solver's own work); our SQP with and without
//!   `sqp_gauss_newton` (the structured quasi-Newton matrix);
//! - one derivative check.

use criterion::{criterion_group, criterion_main, Criterion};
use dynlift::lifting::formulation::problem_for_task;
use dynlift::lifting::task::StrengthRange;
use dynlift::lifting::{Goal, PredictOptions, Task};
#[path = "../tests/solver_problems/mod.rs"]
mod solver_problems;
use dynlift::solver::{
    check_derivatives, solve, Backend, Nlp, Observed, Observer, Request, Solver, SolverSettings,
};
use solver_problems::TrackingProblem;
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

/// Times the problem's `evaluate_all` calls (wall clock and this thread's CPU time), so that
/// a solve's time splits into the problem's evaluations and the solver's own work.
struct Timed {
    seconds: f64,
    cpu_seconds: f64,
}

impl Observer for Timed {
    fn evaluate(&mut self, nlp: &mut dyn Nlp, x: &[f64], request: Request<'_>) {
        let (began, cpu) = (Instant::now(), thread_cpu_s());
        request.answer(nlp, x);
        self.seconds += began.elapsed().as_secs_f64();
        self.cpu_seconds += thread_cpu_s() - cpu;
    }
}

#[repr(C)]
struct Timespec {
    tv_sec: i64,
    tv_nsec: i64,
}

extern "C" {
    fn clock_gettime(clock: i32, tp: *mut Timespec) -> i32;
}

/// This thread's CPU time, s (Linux `CLOCK_THREAD_CPUTIME_ID`): unlike the wall clock it does
/// not count the time other processes hold the core, so it stays comparable on a loaded
/// machine.
fn thread_cpu_s() -> f64 {
    const CLOCK_THREAD_CPUTIME_ID: i32 = 3;
    let mut t = Timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: clock_gettime writes one Timespec (two 64-bit fields on 64-bit Linux) into `t`.
    let rc = unsafe { clock_gettime(CLOCK_THREAD_CPUTIME_ID, &mut t) };
    assert_eq!(rc, 0, "clock_gettime(CLOCK_THREAD_CPUTIME_ID) failed");
    t.tv_sec as f64 + 1e-9 * t.tv_nsec as f64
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
    // Each backend on the tasks as they are (strength_range = "enforce", the default), then our
    // SQP with the strength-range rows left out ("clamp"): fewer rows, as before the default
    // changed.
    // Our SQP also without the structured (Gauss–Newton) quasi-Newton matrix: plain BFGS, as
    // before #14's hessian round.
    let configurations = backends()
        .into_iter()
        .map(|b| (b, StrengthRange::Enforce, true))
        .chain([
            (Backend::Sqp, StrengthRange::Enforce, false),
            (Backend::Sqp, StrengthRange::Clamp, true),
        ]);
    for (backend, range, gauss_newton) in configurations {
        let mut per_task = Vec::new();
        let mut iterations = Vec::new();
        let mut rows = 0;
        let mut overheads = Vec::new();
        let (mut cpu_per_task, mut cpu_overheads) = (Vec::new(), Vec::new());
        let mut line = String::new();
        for (i, t) in tasks.iter().enumerate() {
            let mut t = t.clone();
            t.optimisation.strength_range = range;
            let t = &t;
            let mut settings = PredictOptions::from_task(t).expect("options").solver;
            settings.backend = backend;
            settings.sqp_gauss_newton = gauss_newton;
            let mut problem = problem_for_task(t, Goal::Effort { z }).expect("problem");
            rows = rows.max(problem.n_cons());
            let x0 = problem.initial_guess(z);
            let mut times = Vec::new();
            let mut own = Vec::new();
            let (mut cpu, mut cpu_own) = (Vec::new(), Vec::new());
            let mut last = None;
            for _ in 0..5 {
                let timer = Timed {
                    seconds: 0.0,
                    cpu_seconds: 0.0,
                };
                let mut timed = Observed::new(&mut problem, timer);
                let (began, cpu0) = (Instant::now(), thread_cpu_s());
                let s = solve(&mut timed, &x0, &settings);
                let total = began.elapsed().as_secs_f64() * 1e3;
                let cpu_total = (thread_cpu_s() - cpu0) * 1e3;
                times.push(total);
                own.push(total - timed.observer.seconds * 1e3);
                cpu.push(cpu_total);
                cpu_own.push(cpu_total - timed.observer.cpu_seconds * 1e3);
                last = Some(s);
            }
            let s = last.expect("solved");
            iterations.push(s.iterations as f64);
            let ms = median(&mut times);
            let overhead = median(&mut own);
            per_task.push(ms);
            overheads.push(overhead);
            let (cpu_ms, cpu_overhead) = (median(&mut cpu), median(&mut cpu_own));
            cpu_per_task.push(cpu_ms);
            cpu_overheads.push(cpu_overhead);
            line.push_str(&format!(
                "  s{:02}: {:>3} it {:>3} evaluations {:>7.2} ms, of which solver {:>6.2} ms; CPU {:>6.2} / {:>5.2} ms; {:?} f = {:.6} viol {:.1e}\n",
                i + 1,
                s.iterations,
                s.evaluations,
                ms,
                overhead,
                cpu_ms,
                cpu_overhead,
                s.status,
                s.objective,
                s.max_constraint_violation
            ));
        }
        eprintln!(
            "study effort solves at z = {z}, backend {}, strength_range {range:?}, sqp_gauss_newton \
             {gauss_newton} (up to {rows} rows): median {:.2} ms per solve, {} iterations; of \
             which the \
             solver's own work (outside evaluate_all) {:.2} ms; thread CPU time {:.2} ms, of \
             which the solver's own {:.2} ms\n{line}",
            backend.as_str(),
            median(&mut per_task),
            median(&mut iterations),
            median(&mut overheads),
            median(&mut cpu_per_task),
            median(&mut cpu_overheads)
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
            let plain = SolverSettings {
                sqp_gauss_newton: false,
                ..settings.clone()
            };
            let s = solve(&mut problem, &x0, &plain);
            eprintln!(
                "example z = 1, sqp plain BFGS: {:?}, {} iterations, {} evaluations, f = {:.8}",
                s.status, s.iterations, s.evaluations, s.objective
            );
            group.bench_function("sqp_plain_bfgs", |b| {
                b.iter(|| solver.solve(&mut problem, black_box(&x0), &plain))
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
