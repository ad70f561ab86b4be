//! The two solver backends on the bundled study tasks: Ipopt (interior point) agrees with the
//! default SQP on every effort solve of a prediction. Needs `--features ipopt` (Debian
//! coinor-libipopt-dev).
#![cfg(feature = "ipopt")]

use dynlift::lifting::predict::{solve_problem_with, TaskProblems};
use dynlift::lifting::task::StrengthRange;
use dynlift::lifting::{predict, Goal, PredictOptions, Task};
use dynlift::percentile::{find_percentile, Method, SearchSettings};
use dynlift::solver::{self, Backend, Nlp, Request, Solution, SolverSettings, WarmStart};
use std::cell::RefCell;
use std::path::Path;

/// Both backends agree on the optimum to this relative tolerance (Ipopt relaxes the bounds
/// by 1e-8 and ends ~5e-8 below; the tolerances are 1e-6).
const SAME: f64 = 1e-6;

/// The KKT residuals of `s` with its own multipliers: stationarity ‖∇f + Jᵀλ + ν‖∞,
/// complementarity max |λ_i|·|c_i − bound_i|, and a multiplier of the wrong sign.
fn kkt(nlp: &mut dyn Nlp, s: &Solution) -> (f64, f64, f64) {
    let (n, m) = (nlp.n_vars(), nlp.n_cons());
    let (mut g, mut c) = (vec![0.0; n], vec![0.0; m]);
    let structure = nlp.jacobian_structure();
    let mut jv = vec![0.0; structure.len()];
    nlp.evaluate_all(
        &s.x,
        Request::default()
            .gradient(&mut g)
            .constraints(&mut c)
            .jacobian_values(&mut jv),
    );
    let (mut cl, mut cu) = (vec![0.0; m], vec![0.0; m]);
    nlp.con_bounds(&mut cl, &mut cu);
    let lambda = s.constraint_multipliers.as_ref().expect("multipliers");
    let nu = s.bound_multipliers.as_ref().expect("bound multipliers");
    for (&(r, col), &v) in structure.iter().zip(&jv) {
        g[col] += v * lambda[r];
    }
    let stationarity = g
        .iter()
        .zip(nu)
        .map(|(a, b)| (a + b).abs())
        .fold(0.0, f64::max);
    let (mut comp, mut sign) = (0.0_f64, 0.0_f64);
    for i in 0..m {
        let l = lambda[i];
        if l > 0.0 {
            comp = comp.max(l * (cu[i] - c[i]).abs());
            if cu[i].is_infinite() {
                sign = sign.max(l);
            }
        } else if l < 0.0 {
            comp = comp.max(-l * (c[i] - cl[i]).abs());
            if cl[i].is_infinite() {
                sign = sign.max(-l);
            }
        }
    }
    (stationarity, comp, sign)
}

/// Since the box's leg and foot rows (#12) Ipopt started at the SQP optimum of a prediction
/// went lower on two tasks (s13 "enforce" 0.38 %, s15 0.07 %). Measured 2026-12-15 on the
/// exact sub-problems: there the SQP points are strict local minima (13 and 14 active rows of
/// full rank, every multiplier nonzero, reduced Hessian of the Lagrangian positive definite,
/// smallest eigenvalue 0.068 and 0.0084), Ipopt warm-started with our multipliers accepts them
/// at iteration 0, and Ipopt started from the point alone leaves through its barrier (μ₀ = 0.1)
/// for a neighbouring local minimum where the box passes the knee one grid point earlier (and
/// our SQP started there stays there). The old comparison also gave Ipopt a different problem:
/// a prediction warm-started from the SQP point adds the dense points near their bounds.
///
/// So the rule here is per sub-problem of the prediction (the base solve and each refinement,
/// the same NLP for both backends):
/// - the SQP converges, with KKT residuals ≤ 1e-6 for the multipliers it returns;
/// - Ipopt warm-started with the SQP's point and multipliers ends within [`SAME`] of it
///   (an SQP that stops short of a KKT point fails this);
/// - Ipopt from the SQP point alone ends within [`SAME`] of it, or at another optimum that
///   our SQP started there also reaches within [`SAME`] (two local minima, each backend
///   recognising the other's), and the SQP point is no worse than 1 % above it.
#[test]
fn sqp_and_ipopt_reach_the_same_optimum_on_the_bundled_tasks() {
    let mut moves = Vec::new();
    let mut solves = 0;
    for range in [StrengthRange::Clamp, StrengthRange::Enforce] {
        same_optimum(range, &mut moves, &mut solves);
    }
    eprintln!(
        "Ipopt from the SQP point alone left for another local minimum in {} of {solves} solves: {moves:?}",
        moves.len()
    );
    assert!(
        moves.len() * 10 <= solves,
        "Ipopt found other local minima in {} of {solves} solves: {moves:?}",
        moves.len()
    );
}

fn same_optimum(range: StrengthRange, moves: &mut Vec<String>, solves: &mut usize) {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/studies/xiang2019");
    let (mut same_cold, mut n) = (0, 0);
    for i in 1..=19 {
        let mut task = Task::from_file(&dir.join(format!("s{i:02}.toml"))).unwrap();
        task.optimisation.strength_range = range;
        // A comfortably feasible strength: 0.3 above the task's z*.
        let r = find_percentile(
            &task,
            &SearchSettings::for_task(&task, Method::Direct).unwrap(),
        )
        .unwrap();
        let z = r.z.unwrap() + 0.3;
        let mut options = PredictOptions::from_task(&task).unwrap();
        let problems = TaskProblems::new(&task).unwrap();
        let mut problem = problems.problem(Goal::Effort { z }).unwrap();
        let x0 = problem.initial_guess(z);
        let found = RefCell::new(Vec::new());
        let moved = RefCell::new(Vec::new());
        let compare = |nlp: &mut dyn Nlp, x0: &[f64], s: &SolverSettings| {
            let name = format!("s{i:02} {range:?} solve {}", found.borrow().len());
            let sqp = solver::solve(nlp, x0, s);
            assert!(
                sqp.status.is_converged(),
                "{name}: SQP {}",
                sqp.backend_status
            );
            let (stationarity, comp, sign) = kkt(nlp, &sqp);
            assert!(
                stationarity <= 1e-6 && comp <= 1e-6 && sign == 0.0,
                "{name}: KKT residuals {stationarity:.2e} {comp:.2e} {sign:.2e}"
            );
            let ipopt = SolverSettings {
                backend: Backend::Ipopt,
                ..s.clone()
            };
            let warm = solver::solve_warm(nlp, &WarmStart::from_solution(&sqp), &ipopt);
            let rel = |a: &Solution| (a.objective - sqp.objective) / sqp.objective;
            assert!(
                warm.status.is_converged() && rel(&warm).abs() <= SAME,
                "{name}: Ipopt from the SQP's point and multipliers {} {:+.2e}",
                warm.backend_status,
                rel(&warm)
            );
            let at = solver::solve(nlp, &sqp.x, &ipopt);
            assert!(
                at.status.is_converged(),
                "{name}: Ipopt {}",
                at.backend_status
            );
            if rel(&at).abs() > SAME {
                let back = solver::solve(nlp, &at.x, s);
                let again = (back.objective - at.objective) / at.objective;
                assert!(
                    back.status.is_converged() && again.abs() <= SAME && rel(&at) > -1e-2,
                    "{name}: Ipopt from the SQP point {:+.2e}; the SQP from Ipopt's point {} {again:+.2e}",
                    rel(&at),
                    back.backend_status
                );
                moved
                    .borrow_mut()
                    .push(format!("{name}: {:+.2e}", rel(&at)));
            }
            found.borrow_mut().push(sqp.objective);
            sqp
        };
        let p = solve_problem_with(&mut problem, &x0, &options, &compare);
        assert!(p.is_feasible(), "s{i:02}: SQP {:?}", p.status);
        *solves += found.borrow().len();
        moves.extend(moved.into_inner());
        // From the same cold start both usually find the same local optimum.
        options.solver.backend = Backend::Ipopt;
        let cold = predict(&task, z, &options, None).unwrap();
        n += 1;
        if cold.is_feasible() && (cold.effort - p.effort).abs() / p.effort < 1e-3 {
            same_cold += 1;
        } else {
            eprintln!(
                "s{i:02} ({range:?}): cold Ipopt {:?} effort {} vs SQP {}",
                cold.status, cold.effort, p.effort
            );
        }
    }
    eprintln!("{range:?}: same local optimum from the cold start: {same_cold} of {n}");
    assert!(
        same_cold * 10 >= n * 7,
        "only {same_cold} of {n} cold starts agree"
    );
}
