//! Our SQP started from a given quasi-Newton matrix ([`WarmStart::hessian`]), the final matrix
//! of a solve handed back by [`solve_warm_keeping_hessian`]: the re-solve of a dense
//! refinement (the same variables, more rows) as each joint's own z runs it.

use dynlift::solver::{
    solve_warm, solve_warm_keeping_hessian, Backend, Nlp, SolveStatus, SolverSettings, WarmStart,
};

const N: usize = 6;

/// Chained Rosenbrock Σ 100(x_{i+1} − x_i²)² + (1 − x_i)² in the ball Σx² ≤ 2 (row 0) and, if
/// `cut`, below the plane x₀ + x₁ ≤ 1 (row 1): the ball's optimum violates the plane, as a
/// refinement's new row does at the solve before's end point.
struct ChainedRosenbrock {
    cut: bool,
}

impl Nlp for ChainedRosenbrock {
    fn n_vars(&self) -> usize {
        N
    }
    fn n_cons(&self) -> usize {
        1 + usize::from(self.cut)
    }
    fn var_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        lower.fill(-2.0);
        upper.fill(2.0);
    }
    fn con_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        lower.fill(f64::NEG_INFINITY);
        upper[0] = 2.0;
        if self.cut {
            upper[1] = 1.0;
        }
    }
    fn objective(&mut self, x: &[f64]) -> f64 {
        (0..N - 1)
            .map(|i| 100.0 * (x[i + 1] - x[i] * x[i]).powi(2) + (1.0 - x[i]).powi(2))
            .sum()
    }
    fn gradient(&mut self, x: &[f64], g: &mut [f64]) {
        g.fill(0.0);
        for i in 0..N - 1 {
            let r = x[i + 1] - x[i] * x[i];
            g[i] += -400.0 * x[i] * r - 2.0 * (1.0 - x[i]);
            g[i + 1] += 200.0 * r;
        }
    }
    fn constraints(&mut self, x: &[f64], c: &mut [f64]) {
        c[0] = x.iter().map(|v| v * v).sum();
        if self.cut {
            c[1] = x[0] + x[1];
        }
    }
    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        let mut s: Vec<_> = (0..N).map(|j| (0, j)).collect();
        if self.cut {
            s.extend([(1, 0), (1, 1)]);
        }
        s
    }
    fn jacobian_values(&mut self, x: &[f64], v: &mut [f64]) {
        for j in 0..N {
            v[j] = 2.0 * x[j];
        }
        if self.cut {
            v[N] = 1.0;
            v[N + 1] = 1.0;
        }
    }
}

fn settings() -> SolverSettings {
    SolverSettings {
        backend: Backend::Sqp,
        ..SolverSettings::default()
    }
}

/// True if the dense n × n row-major `b` is symmetric and has a Cholesky factor.
fn symmetric_positive_definite(b: &[f64], n: usize) -> bool {
    let symmetric = (0..n).all(|i| {
        (0..n).all(|j| (b[i * n + j] - b[j * n + i]).abs() <= 1e-12 * (1.0 + b[i * n + j].abs()))
    });
    let mut l = vec![0.0; n * n];
    for j in 0..n {
        let d = b[j * n + j] - (0..j).map(|k| l[j * n + k] * l[j * n + k]).sum::<f64>();
        if d.is_nan() || d <= 0.0 {
            return false;
        }
        l[j * n + j] = d.sqrt();
        for i in j + 1..n {
            let s = b[i * n + j] - (0..j).map(|k| l[i * n + k] * l[j * n + k]).sum::<f64>();
            l[i * n + j] = s / l[j * n + j];
        }
    }
    symmetric
}

#[test]
fn a_re_solve_from_the_final_matrix_takes_no_more_iterations_and_ends_at_the_same_point() {
    let s = settings();
    let start = WarmStart {
        x: vec![-1.2, 1.0, -1.2, 1.0, -1.2, 1.0],
        ..WarmStart::default()
    };
    let mut b = Vec::new();
    let first =
        solve_warm_keeping_hessian(&mut ChainedRosenbrock { cut: false }, &start, &s, &mut b);
    assert_eq!(
        first.status,
        SolveStatus::Converged,
        "{}",
        first.backend_status
    );
    assert!(
        first.x[0] + first.x[1] > 1.01,
        "the cut must be violated: {:?}",
        first.x
    );
    // The matrix handed back: n × n, symmetric positive definite, and not the start's 0.3·I.
    assert_eq!(b.len(), N * N);
    assert!(symmetric_positive_definite(&b, N));
    assert!((0..N).any(|j| (b[j * N + j] - s.sqp_initial_hessian_scale).abs() > 1e-3));

    let cold = WarmStart {
        x: first.x.clone(),
        ..WarmStart::default()
    };
    let warm = WarmStart {
        hessian: Some(b.clone()),
        ..cold.clone()
    };
    let fresh = solve_warm(&mut ChainedRosenbrock { cut: true }, &cold, &s);
    let carried = solve_warm(&mut ChainedRosenbrock { cut: true }, &warm, &s);
    for r in [&fresh, &carried] {
        assert_eq!(r.status, SolveStatus::Converged, "{}", r.backend_status);
        assert!(r.max_constraint_violation <= 1e-6);
    }
    let gap = fresh
        .x
        .iter()
        .zip(&carried.x)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(gap < 1e-5, "{:?} against {:?}", fresh.x, carried.x);
    assert!(
        carried.iterations <= fresh.iterations,
        "carried B: {} iterations, fresh: {}",
        carried.iterations,
        fresh.iterations
    );
    // The matrix is used: the path differs from the fresh start's.
    assert_ne!(carried.iterations, fresh.iterations);

    // A matrix of the wrong size or not finite is ignored: the fresh start's path exactly.
    for bad in [vec![1.0; N * N - 1], vec![f64::NAN; N * N]] {
        let r = solve_warm(
            &mut ChainedRosenbrock { cut: true },
            &WarmStart {
                hessian: Some(bad),
                ..cold.clone()
            },
            &s,
        );
        assert_eq!((r.iterations, &r.x), (fresh.iterations, &fresh.x));
    }
}

#[test]
fn no_matrix_is_handed_back_by_the_other_backends_or_an_undefined_start() {
    let mut b = vec![1.0];
    let start = WarmStart {
        x: vec![0.5; N],
        ..WarmStart::default()
    };
    let craft = SolverSettings {
        backend: Backend::SqpCraft,
        ..SolverSettings::default()
    };
    solve_warm_keeping_hessian(
        &mut ChainedRosenbrock { cut: false },
        &start,
        &craft,
        &mut b,
    );
    assert!(b.is_empty());
    // After a solve that formed B on this thread's workspace, a start rejected before our SQP
    // runs hands back none (not the last solve's).
    solve_warm_keeping_hessian(
        &mut ChainedRosenbrock { cut: false },
        &start,
        &settings(),
        &mut b,
    );
    assert_eq!(b.len(), N * N);
    let nan = WarmStart {
        x: vec![f64::NAN; N],
        ..WarmStart::default()
    };
    let r = solve_warm_keeping_hessian(
        &mut ChainedRosenbrock { cut: false },
        &nan,
        &settings(),
        &mut b,
    );
    assert!(matches!(r.status, SolveStatus::Failed(_)));
    assert!(b.is_empty());
}
