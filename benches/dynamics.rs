//! Per-time-point cost of the inverse dynamics: NE values (target ≤ 1 µs), NE values + full
//! 30-column Jacobian by the hand-derived tangents (target ≤ 2 µs, issue #14; `_workspace`:
//! into a kept workspace, as the solve uses it; `_dual`: by the generic code on dual numbers,
//! the check and the previous fast path), and the recursive Lagrangian reference. `*_cpu`: the
//! same in thread CPU time, for a loaded machine.

use criterion::{criterion_group, criterion_main, Criterion};
use dynlift::dynamics::derivatives::{
    inverse_dynamics_jacobian, inverse_dynamics_jacobian_dual, inverse_dynamics_jacobian_in,
    IdTangents,
};
use dynlift::dynamics::recursive_lagrangian::inverse_dynamics_rl;
use dynlift::dynamics::{inverse_dynamics, JointState};
use dynlift::model::{Model, SubjectSpec, NDOF};
use std::hint::black_box;

#[path = "support/cpu_time.rs"]
mod cpu_time;
use cpu_time::cpu_time_of;

fn state(model: &Model) -> JointState<f64> {
    let mut s = JointState::at_rest(model.standing_posture());
    for i in 0..NDOF {
        s.q[i] += 0.1 * (i as f64 - 4.0);
        s.qd[i] = 0.3 * (i as f64).sin();
        s.qdd[i] = 1.5 * (i as f64).cos();
    }
    s
}

fn bench(c: &mut Criterion) {
    let model = Model::new(&SubjectSpec::male(1.808, 82.17)).unwrap();
    let s = state(&model);
    c.bench_function("ne_values", |b| {
        b.iter(|| inverse_dynamics(black_box(&model), black_box(&s), black_box(10.0)))
    });
    c.bench_function("ne_values_and_jacobian", |b| {
        b.iter(|| inverse_dynamics_jacobian(black_box(&model), black_box(&s), black_box(10.0)))
    });
    // The same two in this thread's CPU time (`*_cpu`): on a loaded machine the wall-clock
    // figures above include waiting for a core; these do not.
    c.bench_function("ne_values_cpu", |b| {
        b.iter_custom(|n| {
            cpu_time_of(n, || {
                inverse_dynamics(black_box(&model), black_box(&s), 10.0)
            })
        })
    });
    c.bench_function("ne_values_and_jacobian_cpu", |b| {
        b.iter_custom(|n| {
            cpu_time_of(n, || {
                inverse_dynamics_jacobian(black_box(&model), black_box(&s), black_box(10.0))
            })
        })
    });
    let mut ws = Box::new(IdTangents::new());
    ws.seed_identity();
    c.bench_function("ne_values_and_jacobian_workspace_cpu", |b| {
        b.iter_custom(|n| {
            cpu_time_of(n, || {
                inverse_dynamics_jacobian_in(black_box(&model), black_box(&s), 10.0, &mut ws).tau[3]
                    + ws.tau[3][4]
            })
        })
    });
    c.bench_function("ne_values_and_jacobian_dual_cpu", |b| {
        b.iter_custom(|n| {
            cpu_time_of(n, || {
                inverse_dynamics_jacobian_dual(black_box(&model), black_box(&s), black_box(10.0))
            })
        })
    });
    c.bench_function("rl_values", |b| {
        b.iter(|| inverse_dynamics_rl(black_box(&model), black_box(&s), black_box(10.0)))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
