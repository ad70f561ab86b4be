//! q, q̇, q̈ of 10 DOF at 50 grid points from the precomputed grid basis (what every objective
//! and constraint evaluation of the lifting optimisation starts with).

use criterion::{criterion_group, criterion_main, Criterion};
use dynlift::motion::{uniform_grid, GridBasis, ZeroEndVelocity};
use num_dual::Dual64;
use std::hint::black_box;

fn bench_grid(c: &mut Criterion) {
    let (n_dof, n_ctrl, n_points, t_end) = (10, 5, 50, 1.5);
    let times = uniform_grid(n_points, t_end).unwrap();
    let grid = GridBasis::new(n_ctrl, t_end, &times).unwrap();
    let ctrl: Vec<f64> = (0..n_dof * n_ctrl)
        .map(|i| (i as f64 * 0.31).sin())
        .collect();
    let mut q = vec![0.0; n_dof * n_points];
    let mut qd = q.clone();
    let mut qdd = q.clone();
    c.bench_function("grid_eval_10dof_50pts", |b| {
        b.iter(|| {
            for k in 0..n_points {
                let r = k * n_dof..(k + 1) * n_dof;
                grid.eval_dofs(
                    k,
                    black_box(&ctrl),
                    &mut q[r.clone()],
                    &mut qd[r.clone()],
                    &mut qdd[r],
                );
            }
            black_box(&q);
        })
    });
    c.bench_function("grid_build_5ctrl_50pts", |b| {
        b.iter(|| GridBasis::new(n_ctrl, black_box(t_end), &times).unwrap())
    });
    // Zero-end-velocity map + evaluation with one dual direction (a gradient column's cost).
    let z = ZeroEndVelocity::new(n_ctrl).unwrap();
    let free: Vec<Dual64> = (0..n_dof * z.n_free())
        .map(|i| Dual64::new((i as f64 * 0.7).cos(), if i == 3 { 1.0 } else { 0.0 }))
        .collect();
    let mut full = vec![Dual64::from(0.0); n_dof * n_ctrl];
    let mut qd_ = vec![Dual64::from(0.0); n_dof * n_points];
    let mut qdd_ = qd_.clone();
    let mut q_ = qd_.clone();
    c.bench_function("zev_expand_and_eval_dual_10dof_50pts", |b| {
        b.iter(|| {
            z.expand_dofs(black_box(&free), &mut full);
            for k in 0..n_points {
                let r = k * n_dof..(k + 1) * n_dof;
                grid.eval_dofs(
                    k,
                    &full,
                    &mut q_[r.clone()],
                    &mut qd_[r.clone()],
                    &mut qdd_[r],
                );
            }
            black_box(&q_);
        })
    });
}

criterion_group!(benches, bench_grid);
criterion_main!(benches);
