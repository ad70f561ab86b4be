//! The lifting-shaped problem (50 variables, 504 constraints, 4 005 Jacobian nonzeros) solved
//! from the same start by each available backend, plus one derivative check.

use criterion::{criterion_group, criterion_main, Criterion};
use dynlift::solver::test_problems::TrackingProblem;
use dynlift::solver::{check_derivatives, solve, Backend, SolverSettings};
use std::hint::black_box;

fn bench_backends(c: &mut Criterion) {
    let mut group = c.benchmark_group("tracking_50x504");
    group.sample_size(20);
    for backend in [Backend::Sqp, Backend::Ipopt] {
        if !backend.is_available() {
            continue;
        }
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
    let mut p = TrackingProblem::new();
    let x0 = p.start();
    c.bench_function("check_derivatives_tracking", |b| {
        b.iter(|| check_derivatives(&mut p, black_box(&x0), 1e-6))
    });
}

criterion_group!(benches, bench_backends);
criterion_main!(benches);
