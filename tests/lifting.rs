//! The motion-prediction optimisation: exact derivatives, our own feasibility verdict, the
//! physics at the optimum against the independent recursive Lagrangian, and bad tasks.

use dynlift::dynamics::recursive_lagrangian::inverse_dynamics_rl;
use dynlift::lifting::formulation::problem_for_task;
use dynlift::lifting::predict::{solve_problem_with, PredictionStatus};
use dynlift::lifting::{predict, Goal, Parameterisation, PredictOptions, Task};
use dynlift::solver::{
    check_derivatives, Backend, Nlp, Request, Solution, SolveStatus, SolverSettings,
};
use std::path::Path;

fn example() -> Task {
    Task::from_file(&Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/task.toml")).unwrap()
}

#[test]
fn jacobians_match_finite_differences_for_both_formulations_and_goals() {
    for formulation in [Parameterisation::Reduced, Parameterisation::Paper] {
        for goal in [Goal::Effort { z: 0.7 }, Goal::MinZ] {
            let mut task = example();
            task.optimisation.formulation = formulation;
            let mut p = problem_for_task(&task, goal).unwrap();
            // An interior point (no strength surface at the edge of its range, where it is
            // clamped and not differentiable).
            let mut x = p.initial_guess(0.7);
            for (i, v) in x.iter_mut().enumerate() {
                *v += 0.03 * ((i as f64) * 1.7).sin();
            }
            let c = check_derivatives(&mut p, &x, 1e-6);
            assert!(c.entries_outside_structure.is_empty(), "{c:?}");
            assert!(
                c.max_gradient_rel_error < 1e-5,
                "{formulation:?} {goal:?}: {c:?}"
            );
            assert!(
                c.max_jacobian_rel_error < 1e-5,
                "{formulation:?} {goal:?}: {c:?}"
            );
        }
    }
}

/// In each joint's own required z only that joint's limit is enforced (`strength_mask`); the
/// other joints' strengths are evaluated at the fixed `UNLIMITED_STRENGTH_Z`, so neither their
/// rows nor their terms of the effort (the minimum-z objective's regulariser) change with the
/// solve's z: before, their ranges shrank as z fell and held every non-limiting joint's own z
/// at about −2.95 instead of the bound −3. The enforced joint's row still moves with z, and
/// the derivatives still match finite differences in both formulations.
#[test]
fn an_unlimited_joints_strength_does_not_move_with_z_in_a_joints_own_problem() {
    for formulation in [Parameterisation::Reduced, Parameterisation::Paper] {
        let mut task = example();
        task.optimisation.formulation = formulation;
        let mut p = problem_for_task(&task, Goal::MinZ).unwrap();
        let knee = 4;
        p.strength_mask = [false; 6];
        p.strength_mask[knee] = true;
        let zi = p.z_index().unwrap();
        let mut x = p.initial_guess(0.7);
        for (i, v) in x.iter_mut().enumerate() {
            *v += 0.03 * ((i as f64) * 1.7).sin();
        }
        let names = p.point_row_names();
        let row = |name: &str| names.iter().position(|n| n == name).unwrap();
        let (spine, knee_row) = (row("spine strength"), row("knee strength"));
        let m = p.n_cons();
        let mut at = |z: f64| {
            let mut y = x.clone();
            y[zi] = z;
            let mut c = vec![0.0; m];
            p.constraints(&y, &mut c);
            (c, p.objective(&y))
        };
        let (c0, f0) = at(0.7);
        let (c1, f1) = at(-2.9);
        for k in 0..p.n_points() {
            let o = k * names.len();
            assert_eq!(c0[o + spine], c1[o + spine], "{formulation:?} point {k}");
            assert_ne!(
                c0[o + knee_row],
                c1[o + knee_row],
                "{formulation:?} point {k}"
            );
        }
        // The objective z + 10⁻⁴·effort: only the knee's term of the effort moves with z, and
        // it grows as the knee weakens, so by more than the change of z alone.
        assert!(f1 - f0 > -3.6, "{formulation:?}: {f0} → {f1}");
        let c = check_derivatives(&mut p, &x, 1e-6);
        assert!(c.entries_outside_structure.is_empty(), "{c:?}");
        assert!(c.max_gradient_rel_error < 1e-5, "{formulation:?}: {c:?}");
        assert!(c.max_jacobian_rel_error < 1e-5, "{formulation:?}: {c:?}");
    }
}

#[test]
fn a_solver_that_claims_convergence_at_a_violating_point_is_not_believed() {
    let task = example();
    let mut problem = problem_for_task(&task, Goal::Effort { z: 1.0 }).unwrap();
    let x0 = problem.initial_guess(1.0);
    // Perturb the start so the hand targets are missed, then "solve" by returning it.
    let bad: Vec<f64> = x0.iter().map(|v| v + 0.2).collect();
    let liar = |_nlp: &mut dyn Nlp, x: &[f64], _s: &SolverSettings| Solution {
        status: SolveStatus::Converged,
        backend_status: "converged (a lie)".into(),
        backend: Backend::Sqp,
        x: x.to_vec(),
        objective: 0.0,
        constraint_multipliers: None,
        bound_multipliers: None,
        iterations: 1,
        evaluations: 1,
        solve_time_s: 0.0,
        max_constraint_violation: 0.0,
    };
    let options = PredictOptions::from_task(&task).unwrap();
    let p = solve_problem_with(&mut problem, &bad, &options, &liar);
    assert_eq!(p.status, PredictionStatus::ConvergedButViolated);
    assert!(!p.is_feasible());
    assert!(p.worst_violation().1 > 1e-3);
    // A liar returning NaN is caught too.
    let nan = |nlp: &mut dyn Nlp, x: &[f64], s: &SolverSettings| Solution {
        x: vec![f64::NAN; x.len()],
        ..liar(nlp, x, s)
    };
    let p = solve_problem_with(&mut problem, &x0, &options, &nan);
    assert!(!p.is_feasible());
}

#[test]
fn the_optimum_is_feasible_and_its_torques_agree_with_the_recursive_lagrangian() {
    let task = example();
    let options = PredictOptions::from_task(&task).unwrap();
    let p = predict(&task, 1.0, &options, None).unwrap();
    assert_eq!(p.status, PredictionStatus::Feasible, "{p:?}");
    for (family, v) in &p.violations {
        assert!(*v <= 1e-5, "{family:?} violated by {v}");
    }
    let problem = problem_for_task(&task, Goal::Effort { z: 1.0 }).unwrap();
    let points = problem.evaluate_points(&p.x);
    let box_kg = task.box_mass_kg();
    for q in &points {
        let rl = inverse_dynamics_rl(&problem.model, &q.state, box_kg);
        for i in 0..10 {
            let scale = 1.0 + q.tau[i].abs();
            assert!(
                (rl.tau[i] - q.tau[i]).abs() <= 1e-8 * scale,
                "DOF {i}: {} vs {}",
                rl.tau[i],
                q.tau[i]
            );
        }
        // Balanced: the global DOF need no actuator.
        for i in 0..3 {
            assert!(q.tau[i].abs() < 1e-8, "residual {i}: {}", q.tau[i]);
        }
        // Hip and spine carry equal and opposite torques (spine, hip and β share a point).
        assert!((q.tau[3] + q.tau[6]).abs() < 1e-8);
    }
    // Hands on their targets, velocities zero at both ends.
    let first = &points[0];
    let last = points.last().unwrap();
    assert!((first.hand[0] - task.lift.hand_start.z_m).abs() < 1e-6);
    assert!((first.hand[1] - task.lift.hand_start.y_m).abs() < 1e-6);
    assert!((last.hand[0] - task.lift.hand_end.z_m).abs() < 1e-6);
    assert!((last.hand[1] - task.lift.hand_end.y_m).abs() < 1e-6);
    for v in first.state.qd.iter().chain(&last.state.qd) {
        assert!(v.abs() < 1e-9);
    }
}

#[test]
fn a_warm_start_from_the_optimum_converges_at_once() {
    let task = example();
    let options = PredictOptions::from_task(&task).unwrap();
    let p = predict(&task, 1.0, &options, None).unwrap();
    let q = predict(&task, 1.0, &options, Some(&p.x)).unwrap();
    assert!(q.is_feasible());
    assert!(
        q.iterations <= 3,
        "{} iterations (refined {} then {}, first {} its)",
        q.iterations,
        p.refined_points,
        q.refined_points,
        p.iterations
    );
    assert!((q.effort - p.effort).abs() < 1e-6 * p.effort);
}

#[test]
fn bad_tasks_are_refused_before_any_solve_naming_the_field() {
    let text =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/task.toml"))
            .unwrap();
    let cases = [
        ("duration_s = 1.44", "duration_s = 0.0", "lift.duration_s"),
        ("weight_n = 233.73", "weight_n = -5.0", "box.weight_n"),
        ("weight_n = 233.73", "weight_n = 5000.0", "box.weight_n"),
        (
            "hand_end = { z_m = 0.417, y_m = 1.088 }",
            "hand_end = { z_m = 1.4, y_m = 2.4 }",
            "lift.hand_end",
        ),
        ("stature_m = 1.808", "stature_m = 3.0", "stature_m"),
        (
            "knee_deg = 113.67",
            "knee_deg = 200.0",
            "postures.start.knee_deg",
        ),
        ("[strength]", "[strength]\nspeed = 3", "toml"),
    ];
    for (from, to, field) in cases {
        assert!(text.contains(from), "fixture changed: {from}");
        let bad = text.replacen(from, to, 1);
        let err = Task::from_toml_str(&bad, "bad.toml").unwrap_err();
        assert!(err.is_input(), "{err}");
        let msg = err.to_string();
        assert!(
            msg.contains("bad.toml") && msg.contains(field),
            "{field}: {msg}"
        );
    }
}

/// The solve's fast derivative path agrees with the reference path (every output through dual
/// numbers over every direction of the generic code) and its values agree with the plain-f64
/// path's, to rounding, for both formulations, both
/// goals, with and without the strength-range rows and at a point where surfaces are clamped.
#[test]
fn the_fast_jacobian_agrees_with_the_reference_path() {
    use dynlift::lifting::task::StrengthRange;
    for formulation in [Parameterisation::Reduced, Parameterisation::Paper] {
        for goal in [Goal::Effort { z: 0.7 }, Goal::MinZ] {
            for range in [StrengthRange::Clamp, StrengthRange::Enforce] {
                for wild in [false, true] {
                    let mut task = example();
                    task.optimisation.formulation = formulation;
                    task.optimisation.strength_range = range;
                    let mut p = problem_for_task(&task, goal).unwrap();
                    let mut x = p.initial_guess(0.7);
                    let amplitude = if wild { 0.6 } else { 0.03 };
                    for (i, v) in x.iter_mut().enumerate() {
                        *v += amplitude * ((i as f64) * 1.7).sin();
                    }
                    let reference = p.reference_evaluation(&x);
                    let (n, m) = (p.n_vars(), p.n_cons());
                    let nnz = p.jacobian_structure().len();
                    let (mut f, mut g, mut c, mut j) =
                        (0.0, vec![0.0; n], vec![0.0; m], vec![0.0; nnz]);
                    p.evaluate_all(
                        &x,
                        Request::default()
                            .objective(&mut f)
                            .gradient(&mut g)
                            .constraints(&mut c)
                            .jacobian_values(&mut j),
                    );
                    let what = format!("{formulation:?} {goal:?} {range:?} wild={wild}");
                    let close = |a: &[f64], b: &[f64], name: &str| {
                        assert_eq!(a.len(), b.len(), "{what}: {name} length");
                        let scale = b.iter().fold(1.0_f64, |s, v| s.max(v.abs()));
                        for (i, (x, y)) in a.iter().zip(b).enumerate() {
                            assert!(
                                (x - y).abs() <= 1e-9 * y.abs() + 1e-13 * scale,
                                "{what}: {name}[{i}] {x} vs {y}"
                            );
                        }
                    };
                    // Values: those of the plain-f64 path behind the feasibility verdict and
                    // of the reference, to rounding (dual numbers divide by a reciprocal).
                    let (f_plain, c_plain) = p.values(&x);
                    close(&c, &c_plain, "constraints vs f64 path");
                    close(&[f], &[f_plain], "objective vs f64 path");
                    close(&c, &reference.constraints, "constraints");
                    close(&[f], &[reference.objective], "objective");
                    close(&g, &reference.gradient, "gradient");
                    close(&j, &reference.jacobian, "jacobian");
                    // A moved entry would still be caught: some entries are nonzero.
                    assert!(j.iter().filter(|v| **v != 0.0).count() > nnz / 4, "{what}");
                }
            }
        }
    }
}
