//! The `Nlp` backends on problems with known answers, their status mapping, caps, warm start,
//! failure containment and the derivative checker.

mod solver_problems;

use dynlift::solver::{
    check_derivatives, solve, solve_warm, Backend, Nlp, Observed, Observer, Request, SolveStatus,
    SolverSettings, WarmStart,
};
use solver_problems::{
    CircleLinear, DiskRosenbrock, Hs071, Infeasible, TrackingProblem, WeightedNorm,
};

/// Every backend this build can run.
fn backends() -> Vec<Backend> {
    let mut b = vec![Backend::Sqp, Backend::SqpCraft];
    if cfg!(feature = "ipopt") {
        b.push(Backend::Ipopt);
    }
    b
}

fn settings(backend: Backend) -> SolverSettings {
    SolverSettings {
        backend,
        ..SolverSettings::default()
    }
}

/// ‖∇f + Jᵀλ + ν‖∞ at the solution with its multipliers (our sign convention).
fn stationarity(nlp: &mut dyn Nlp, s: &dynlift::solver::Solution) -> f64 {
    let n = nlp.n_vars();
    let mut g = vec![0.0; n];
    nlp.gradient(&s.x, &mut g);
    let structure = nlp.jacobian_structure();
    let mut jv = vec![0.0; structure.len()];
    nlp.jacobian_values(&s.x, &mut jv);
    let lambda = s.constraint_multipliers.as_ref().expect("multipliers");
    let nu = s.bound_multipliers.as_ref().expect("bound multipliers");
    for (&(r, c), &v) in structure.iter().zip(&jv) {
        g[c] += v * lambda[r];
    }
    g.iter()
        .zip(nu)
        .map(|(a, b)| (a + b).abs())
        .fold(0.0, f64::max)
}

#[test]
fn hs071_reaches_the_known_optimum() {
    for b in backends() {
        let s = solve(&mut Hs071, &Hs071::START, &settings(b));
        assert_eq!(
            s.status,
            SolveStatus::Converged,
            "{b:?}: {}",
            s.backend_status
        );
        assert!(
            (s.objective - Hs071::OPTIMUM).abs() < 1e-6,
            "{b:?}: {}",
            s.objective
        );
        for (a, e) in s.x.iter().zip(Hs071::X_STAR) {
            assert!((a - e).abs() < 1e-5, "{b:?}: {:?}", s.x);
        }
        assert!(s.max_constraint_violation < 1e-6);
        assert!(stationarity(&mut Hs071, &s) < 1e-5, "{b:?}");
        assert!(s.iterations > 0 && s.evaluations >= s.iterations);
    }
}

#[test]
fn bounded_rosenbrock_in_the_unit_disk() {
    for b in backends() {
        let s = solve(&mut DiskRosenbrock, &DiskRosenbrock::START, &settings(b));
        assert_eq!(
            s.status,
            SolveStatus::Converged,
            "{b:?}: {}",
            s.backend_status
        );
        for (a, e) in s.x.iter().zip(DiskRosenbrock::X_STAR) {
            assert!((a - e).abs() < 1e-5, "{b:?}: {:?}", s.x);
        }
        // Active constraint: x² + y² = 1, with a positive multiplier (upper bound).
        assert!((s.x[0].powi(2) + s.x[1].powi(2) - 1.0).abs() < 1e-6);
        assert!(s.constraint_multipliers.as_ref().unwrap()[0] > 0.0);
        assert!(stationarity(&mut DiskRosenbrock, &s) < 1e-5, "{b:?}");
    }
}

#[test]
fn equality_constrained_problems_hit_the_analytic_kkt_point() {
    for b in backends() {
        let s = solve(&mut CircleLinear, &CircleLinear::START, &settings(b));
        assert_eq!(
            s.status,
            SolveStatus::Converged,
            "{b:?}: {}",
            s.backend_status
        );
        for (a, e) in s.x.iter().zip(CircleLinear::X_STAR) {
            assert!((a - e).abs() < 1e-6, "{b:?}: {:?}", s.x);
        }
        let lambda = s.constraint_multipliers.as_ref().unwrap()[0];
        assert!(
            (lambda - CircleLinear::LAMBDA).abs() < 1e-6,
            "{b:?}: λ = {lambda}"
        );

        let s = solve(&mut WeightedNorm, &[0.0; 3], &settings(b));
        assert_eq!(
            s.status,
            SolveStatus::Converged,
            "{b:?}: {}",
            s.backend_status
        );
        for (a, e) in s.x.iter().zip(WeightedNorm::X_STAR) {
            assert!((a - e).abs() < 1e-6, "{b:?}: {:?}", s.x);
        }
        assert!((s.objective - 6.0 / 11.0).abs() < 1e-7);
        let lambda = s.constraint_multipliers.as_ref().unwrap()[0];
        assert!(
            (lambda - WeightedNorm::LAMBDA).abs() < 1e-6,
            "{b:?}: λ = {lambda}"
        );
    }
}

#[test]
fn an_infeasible_problem_is_reported_locally_infeasible() {
    for b in backends() {
        let s = solve(&mut Infeasible, &Infeasible::START, &settings(b));
        eprintln!("{b:?}: {s:?}");
        assert_eq!(
            s.status,
            SolveStatus::LocallyInfeasible,
            "{b:?}: {}",
            s.backend_status
        );
        // Our own check agrees: the returned point violates a row by a clear margin
        // (the least violation is (3 − √2)/... > 0.1 in some row).
        assert!(
            s.max_constraint_violation > 0.1,
            "{b:?}: {}",
            s.max_constraint_violation
        );
    }
}

#[test]
fn lifting_shaped_problem_is_solved_feasibly() {
    let mut p = TrackingProblem::new();
    assert_eq!(p.n_vars(), 50);
    assert_eq!(p.n_cons(), 504);
    let x0 = p.start();
    let mut objectives = Vec::new();
    for b in backends() {
        let s = solve(&mut p, &x0, &settings(b));
        assert_eq!(
            s.status,
            SolveStatus::Converged,
            "{b:?}: {}",
            s.backend_status
        );
        assert!(s.max_constraint_violation < 1e-6, "{b:?}");
        // Some inequalities are active (the references leave the feasible region).
        let mut c = vec![0.0; p.n_cons()];
        p.constraints(&s.x, &mut c);
        let active = c[..500].iter().filter(|&&v| v > 0.6 - 1e-6).count();
        assert!(active > 0, "{b:?}: no active inequality");
        assert!(stationarity(&mut p, &s) < 1e-4, "{b:?}");
        objectives.push(s.objective);
    }
    for f in &objectives {
        assert!(
            (f - objectives[0]).abs() <= 1e-5 * objectives[0].abs(),
            "{objectives:?}"
        );
    }
}

#[test]
fn iteration_and_time_caps_are_reported_as_such() {
    for b in backends() {
        let s = solve(
            &mut DiskRosenbrock,
            &DiskRosenbrock::START,
            &SolverSettings {
                max_iterations: 2,
                ..settings(b)
            },
        );
        assert_eq!(
            s.status,
            SolveStatus::MaxIterations,
            "{b:?}: {}",
            s.backend_status
        );
        assert!(s.iterations <= 2);
        let mut p = TrackingProblem::new();
        let x0 = p.start();
        let s = solve(
            &mut p,
            &x0,
            &SolverSettings {
                max_time_s: 1e-3,
                ..settings(b)
            },
        );
        assert_eq!(
            s.status,
            SolveStatus::MaxTime,
            "{b:?}: {}",
            s.backend_status
        );
        assert_eq!(s.x.len(), 50);
    }
}

#[test]
fn warm_start_from_the_optimum_takes_very_few_iterations() {
    for b in backends() {
        let mut p = TrackingProblem::new();
        let x0 = p.start();
        let cold = solve(&mut p, &x0, &settings(b));
        assert_eq!(cold.status, SolveStatus::Converged);
        let warm = solve_warm(&mut p, &WarmStart::from_solution(&cold), &settings(b));
        eprintln!(
            "{b:?}: cold {} iterations, warm {}",
            cold.iterations, warm.iterations
        );
        assert_eq!(
            warm.status,
            SolveStatus::Converged,
            "{b:?}: {}",
            warm.backend_status
        );
        assert!(
            warm.iterations <= 5 && warm.iterations * 3 < cold.iterations.max(3),
            "{b:?}: warm {} vs cold {} iterations",
            warm.iterations,
            cold.iterations
        );
        assert!((warm.objective - cold.objective).abs() <= 1e-6 * cold.objective.abs());
    }
}

/// A correct problem with one Jacobian entry deliberately wrong.
struct WrongEntry(Hs071);

impl Nlp for WrongEntry {
    fn n_vars(&self) -> usize {
        self.0.n_vars()
    }
    fn n_cons(&self) -> usize {
        self.0.n_cons()
    }
    fn var_bounds(&self, l: &mut [f64], u: &mut [f64]) {
        self.0.var_bounds(l, u)
    }
    fn con_bounds(&self, l: &mut [f64], u: &mut [f64]) {
        self.0.con_bounds(l, u)
    }
    fn objective(&mut self, x: &[f64]) -> f64 {
        self.0.objective(x)
    }
    fn gradient(&mut self, x: &[f64], g: &mut [f64]) {
        self.0.gradient(x, g)
    }
    fn constraints(&mut self, x: &[f64], c: &mut [f64]) {
        self.0.constraints(x, c)
    }
    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        self.0.jacobian_structure()
    }
    fn jacobian_values(&mut self, x: &[f64], v: &mut [f64]) {
        self.0.jacobian_values(x, v);
        v[6] *= 1.01; // ∂c₁/∂x₂ off by 1 %
    }
}

/// The tracking problem with one structure entry left out.
struct MissingEntry(TrackingProblem);

impl MissingEntry {
    /// Grid point 20, DOF 0, its second active control point: nonzero at every x.
    const DROPPED: usize = 20 * 10 * 8 + 1;
}

impl Nlp for MissingEntry {
    fn n_vars(&self) -> usize {
        self.0.n_vars()
    }
    fn n_cons(&self) -> usize {
        self.0.n_cons()
    }
    fn var_bounds(&self, l: &mut [f64], u: &mut [f64]) {
        self.0.var_bounds(l, u)
    }
    fn con_bounds(&self, l: &mut [f64], u: &mut [f64]) {
        self.0.con_bounds(l, u)
    }
    fn objective(&mut self, x: &[f64]) -> f64 {
        self.0.objective(x)
    }
    fn gradient(&mut self, x: &[f64], g: &mut [f64]) {
        self.0.gradient(x, g)
    }
    fn constraints(&mut self, x: &[f64], c: &mut [f64]) {
        self.0.constraints(x, c)
    }
    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        let mut s = self.0.jacobian_structure();
        s.remove(Self::DROPPED);
        s
    }
    fn jacobian_values(&mut self, x: &[f64], v: &mut [f64]) {
        let mut full = vec![0.0; v.len() + 1];
        self.0.jacobian_values(x, &mut full);
        full.remove(Self::DROPPED);
        v.copy_from_slice(&full);
    }
}

#[test]
fn derivative_check_passes_correct_problems_and_flags_wrong_ones() {
    let x = [1.3, 4.1, 3.7, 1.9];
    let good = check_derivatives(&mut Hs071, &x, 1e-6);
    assert!(good.passes(1e-6), "{good:?}");
    let bad = check_derivatives(&mut WrongEntry(Hs071), &x, 1e-6);
    assert!(!bad.passes(1e-6));
    assert_eq!(bad.worst_jacobian_entry, Some((1, 2)));
    assert!(bad.max_jacobian_rel_error > 1e-2);
    assert!(bad.max_gradient_rel_error < 1e-6);

    let mut p = TrackingProblem::new();
    let x: Vec<f64> = (0..50).map(|i| 0.4 * (i as f64 * 0.7).sin()).collect();
    let good = check_derivatives(&mut p, &x, 1e-6);
    assert!(good.passes(1e-6), "{good:?}");
    let missing = check_derivatives(&mut MissingEntry(TrackingProblem::new()), &x, 1e-6);
    assert!(!missing.passes(1e-6));
    assert_eq!(missing.entries_outside_structure.len(), 1, "{missing:?}");
    for prob in [
        &mut DiskRosenbrock as &mut dyn Nlp,
        &mut CircleLinear,
        &mut WeightedNorm,
        &mut Infeasible,
    ] {
        let x = vec![0.3; prob.n_vars()];
        let r = check_derivatives(prob, &x, 1e-6);
        assert!(r.passes(1e-6), "{r:?}");
    }
}

/// A problem whose objective panics once x[0] > 2.
struct Panicky;

impl Nlp for Panicky {
    fn n_vars(&self) -> usize {
        1
    }
    fn n_cons(&self) -> usize {
        0
    }
    fn var_bounds(&self, l: &mut [f64], u: &mut [f64]) {
        l[0] = -10.0;
        u[0] = 10.0;
    }
    fn con_bounds(&self, _: &mut [f64], _: &mut [f64]) {}
    fn objective(&mut self, x: &[f64]) -> f64 {
        assert!(x[0] <= 2.0, "deliberate panic in the objective");
        (x[0] - 5.0).powi(2)
    }
    fn gradient(&mut self, x: &[f64], g: &mut [f64]) {
        g[0] = 2.0 * (x[0] - 5.0);
    }
    fn constraints(&mut self, _: &[f64], _: &mut [f64]) {}
    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        Vec::new()
    }
    fn jacobian_values(&mut self, _: &[f64], _: &mut [f64]) {}
}

#[test]
fn panics_and_bad_problems_become_failed_never_a_panic() {
    for b in backends() {
        let s = solve(&mut Panicky, &[0.0], &settings(b));
        match &s.status {
            SolveStatus::Failed(why) => assert!(why.contains("deliberate panic"), "{b:?}: {why}"),
            other => panic!("{b:?}: {other:?}"),
        }
        // Wrong start length.
        let s = solve(&mut Hs071, &[1.0, 2.0], &settings(b));
        assert!(matches!(s.status, SolveStatus::Failed(_)), "{b:?}");
    }
    // An SQP setting out of its range, for both SQP backends (which both read it).
    for b in [Backend::Sqp, Backend::SqpCraft] {
        for (name, bad) in [
            ("sqp_elastic_weight", 0.0),
            ("sqp_elastic_weight", f64::NAN),
            ("sqp_initial_hessian_scale", -1.0),
            ("sqp_initial_hessian_scale", f64::INFINITY),
        ] {
            let mut st = settings(b);
            match name {
                "sqp_elastic_weight" => st.sqp_elastic_weight = bad,
                _ => st.sqp_initial_hessian_scale = bad,
            }
            let s = solve(&mut Hs071, &Hs071::START, &st);
            match &s.status {
                SolveStatus::Failed(why) => assert!(
                    why.contains(name) && why.contains("finite and > 0"),
                    "{b:?} {name} = {bad}: {why}"
                ),
                other => panic!("{b:?} {name} = {bad}: {other:?}"),
            }
        }
    }
    // A backend not compiled in.
    if !Backend::Ipopt.is_available() {
        let s = solve(&mut Hs071, &Hs071::START, &settings(Backend::Ipopt));
        assert!(matches!(s.status, SolveStatus::Failed(ref w) if w.contains("ipopt")));
    }
}

#[test]
fn start_points_outside_the_bounds_are_clipped() {
    for b in backends() {
        let s = solve(&mut Hs071, &[0.0, 9.0, 9.0, 0.0], &settings(b));
        assert_eq!(
            s.status,
            SolveStatus::Converged,
            "{b:?}: {}",
            s.backend_status
        );
        assert!((s.objective - Hs071::OPTIMUM).abs() < 1e-6);
    }
}

#[cfg(feature = "ipopt")]
mod ipopt_only {
    use super::*;
    use dynlift::solver::OptionValue;

    #[test]
    fn ipopt_reports_its_own_status_words() {
        let s = solve(&mut Hs071, &Hs071::START, &settings(Backend::Ipopt));
        assert_eq!(s.backend_status, "Solve_Succeeded");
        let s = solve(
            &mut Infeasible,
            &Infeasible::START,
            &settings(Backend::Ipopt),
        );
        assert_eq!(s.backend_status, "Infeasible_Problem_Detected");
        let s = solve(
            &mut Hs071,
            &Hs071::START,
            &SolverSettings {
                max_iterations: 1,
                ..settings(Backend::Ipopt)
            },
        );
        assert_eq!(s.backend_status, "Maximum_Iterations_Exceeded");
    }

    #[test]
    fn a_rejected_option_is_failed_not_a_crash() {
        let s = solve(
            &mut Hs071,
            &Hs071::START,
            &SolverSettings {
                ipopt_options: vec![("no_such_option".into(), OptionValue::Int(3))],
                ..settings(Backend::Ipopt)
            },
        );
        assert!(matches!(s.status, SolveStatus::Failed(ref w) if w.contains("no_such_option")));
        // Extra options are applied: a user-set iteration cap overrides ours.
        let s = solve(
            &mut Hs071,
            &Hs071::START,
            &SolverSettings {
                ipopt_options: vec![("max_iter".into(), OptionValue::Int(2))],
                ..settings(Backend::Ipopt)
            },
        );
        assert_eq!(s.status, SolveStatus::MaxIterations);
    }

    #[test]
    fn concurrent_solves_from_several_threads_are_safe() {
        let handles: Vec<_> = (0..4)
            .map(|_| {
                std::thread::spawn(|| {
                    let mut p = TrackingProblem::new();
                    let x0 = p.start();
                    solve(&mut p, &x0, &settings(Backend::Ipopt))
                })
            })
            .collect();
        for h in handles {
            let s = h.join().unwrap();
            assert_eq!(s.status, SolveStatus::Converged);
        }
    }
}

/// Counts evaluations (requests asking for something) and accepted iterates
/// ([`Request::at_accepted_iterate`]: derivatives asked outside a trial, or our SQP's notice
/// after a trial that asked for them); after `limit` accepted iterates answers "undefined here".
struct Counting {
    values: usize,
    derivatives: usize,
    accepted: usize,
    limit: usize,
}

impl Observer for Counting {
    fn evaluate(&mut self, nlp: &mut dyn Nlp, x: &[f64], request: Request<'_>) {
        if self.accepted >= self.limit {
            return request.undefined();
        }
        if request.at_accepted_iterate() {
            self.accepted += 1;
        }
        if request.wants_derivatives() {
            self.derivatives += 1;
        } else if !request.asks_nothing() {
            self.values += 1;
        }
        request.answer(nlp, x);
    }
}

#[test]
fn an_observed_problem_sees_every_evaluation_and_can_stop_the_solve() {
    for backend in [Backend::Sqp, Backend::SqpCraft] {
        let mut p = Hs071;
        let x0 = [1.0, 5.0, 5.0, 1.0];
        let plain = solve(&mut p, &x0, &settings(backend));
        let counting = Counting {
            values: 0,
            derivatives: 0,
            accepted: 0,
            limit: usize::MAX,
        };
        let mut watched = Observed::new(&mut p, counting);
        let s = solve(&mut watched, &x0, &settings(backend));
        assert_eq!(
            s.x, plain.x,
            "{backend}: observing must not change the solve"
        );
        // The backend's evaluations, plus our own check of the returned point (values only).
        let seen = watched.observer.values + watched.observer.derivatives;
        assert_eq!(seen, s.evaluations + 1, "{backend}");
        assert!(watched.observer.accepted >= s.iterations, "{backend}");
        // Undefined after three accepted points: the solve ends there, never as converged.
        let stopping = Counting {
            values: 0,
            derivatives: 0,
            accepted: 0,
            limit: 3,
        };
        let mut stopped = Observed::new(&mut p, stopping);
        let s = solve(&mut stopped, &x0, &settings(backend));
        assert!(!s.status.is_converged(), "{backend}: {:?}", s.status);
        assert!(s.iterations <= 3, "{backend}: {} iterations", s.iterations);
    }
}

#[test]
fn single_methods_default_to_evaluate_all() {
    // TrackingProblem implements evaluate_all only.
    let mut p = TrackingProblem::new();
    let x = p.start();
    let (n, m, nnz) = (p.n_vars(), p.n_cons(), p.jacobian_structure().len());
    let (mut f, mut g, mut c, mut j) = (0.0, vec![0.0; n], vec![0.0; m], vec![0.0; nnz]);
    p.evaluate_all(
        &x,
        Request::default()
            .objective(&mut f)
            .gradient(&mut g)
            .constraints(&mut c)
            .jacobian_values(&mut j),
    );
    let (mut g1, mut c1, mut j1) = (vec![f64::NAN; n], vec![f64::NAN; m], vec![f64::NAN; nnz]);
    assert_eq!(p.objective(&x), f);
    p.gradient(&x, &mut g1);
    p.constraints(&x, &mut c1);
    p.jacobian_values(&x, &mut j1);
    assert_eq!((g1, c1, j1), (g, c, j));
    assert!(f > 0.0);
}

/// Rosenbrock in the disk with the Gauss–Newton matrix of its residuals (1 − x, 10·(y − x²))
/// offered to the solver.
struct GaussNewtonRosenbrock;

impl Nlp for GaussNewtonRosenbrock {
    fn n_vars(&self) -> usize {
        DiskRosenbrock.n_vars()
    }
    fn n_cons(&self) -> usize {
        DiskRosenbrock.n_cons()
    }
    fn var_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        DiskRosenbrock.var_bounds(lower, upper)
    }
    fn con_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        DiskRosenbrock.con_bounds(lower, upper)
    }
    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        DiskRosenbrock.jacobian_structure()
    }
    fn evaluate_all(&mut self, x: &[f64], request: Request<'_>) {
        request.answer(&mut DiskRosenbrock, x)
    }
    fn objective_hessian_approximation(&mut self, x: &[f64], h: &mut [f64]) -> bool {
        // J = [[−1, 0], [−20x, 10]]; G = 2·JᵀJ.
        let j = [[-1.0, 0.0], [-20.0 * x[0], 10.0]];
        for a in 0..2 {
            for b in 0..2 {
                h[a * 2 + b] = 2.0 * (j[0][a] * j[0][b] + j[1][a] * j[1][b]);
            }
        }
        true
    }
}

/// Our SQP uses an offered objective-Hessian approximation (structured quasi-Newton) only when
/// `sqp_gauss_newton` is on: it then reaches the same optimum in fewer iterations; with it off
/// the result is the plain problem's, bit for bit; a problem that offers none is solved the
/// same either way; an observed problem forwards the approximation.
#[test]
fn the_structured_quasi_newton_matrix_is_used_when_offered_and_asked_for() {
    let on = settings(Backend::Sqp);
    let off = SolverSettings {
        sqp_gauss_newton: false,
        ..settings(Backend::Sqp)
    };
    let plain = solve(&mut DiskRosenbrock, &DiskRosenbrock::START, &on);
    let plain_off = solve(&mut DiskRosenbrock, &DiskRosenbrock::START, &off);
    let gn = solve(&mut GaussNewtonRosenbrock, &DiskRosenbrock::START, &on);
    let gn_off = solve(&mut GaussNewtonRosenbrock, &DiskRosenbrock::START, &off);
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&plain.x), bits(&plain_off.x));
    assert_eq!(plain.iterations, plain_off.iterations);
    assert_eq!(bits(&gn_off.x), bits(&plain.x));
    assert_eq!(gn_off.iterations, plain.iterations);
    assert_eq!(gn.status, SolveStatus::Converged, "{}", gn.backend_status);
    for (a, e) in gn.x.iter().zip(DiskRosenbrock::X_STAR) {
        assert!((a - e).abs() < 1e-5, "{:?}", gn.x);
    }
    assert!(stationarity(&mut DiskRosenbrock, &gn) < 1e-5);
    // (Here, with G far from ∇²f away from the optimum, it takes more iterations than BFGS:
    // 24 against 11 when written.)
    assert_ne!(gn.iterations, plain.iterations, "the matrix was used");
    // The tracking problem's objective is quadratic: G = ∇²f, and only the constraints'
    // curvature is left to learn (13 BFGS iterations, 8 structured when written).
    let mut tracking = TrackingProblem::new();
    let x0 = tracking.start();
    let bfgs = solve(&mut tracking, &x0, &on);
    let mut exact = ExactObjectiveHessian(TrackingProblem::new());
    let structured = solve(&mut exact, &x0, &on);
    eprintln!(
        "disk Rosenbrock: {} iterations with BFGS, {} structured; tracking problem: {} with \
         BFGS, {} structured",
        plain.iterations, gn.iterations, bfgs.iterations, structured.iterations
    );
    assert!(
        structured.is_feasible_optimum(1e-6),
        "{}",
        structured.backend_status
    );
    assert!(bfgs.is_feasible_optimum(1e-6));
    assert!(
        (structured.objective - bfgs.objective).abs() <= 1e-7 * bfgs.objective.abs().max(1.0),
        "structured f = {}, BFGS f = {}",
        structured.objective,
        bfgs.objective
    );
    assert!(
        structured.iterations + 3 <= bfgs.iterations,
        "structured {} iterations, BFGS {}",
        structured.iterations,
        bfgs.iterations
    );
    // Through an Observed wrapper: the same path.
    struct Pass;
    impl Observer for Pass {
        fn evaluate(&mut self, nlp: &mut dyn Nlp, x: &[f64], request: Request<'_>) {
            request.answer(nlp, x)
        }
    }
    let mut inner = GaussNewtonRosenbrock;
    let mut observed = Observed::new(&mut inner, Pass);
    let seen = solve(&mut observed, &DiskRosenbrock::START, &on);
    assert_eq!(bits(&seen.x), bits(&gn.x));
    assert_eq!(seen.iterations, gn.iterations);
}

/// A problem with its objective's Hessian, by central differences of the gradient (exact up to
/// rounding for a quadratic objective), offered as the approximation G.
struct ExactObjectiveHessian<P>(P);

impl<P: Nlp> Nlp for ExactObjectiveHessian<P> {
    fn n_vars(&self) -> usize {
        self.0.n_vars()
    }
    fn n_cons(&self) -> usize {
        self.0.n_cons()
    }
    fn var_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        self.0.var_bounds(lower, upper)
    }
    fn con_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        self.0.con_bounds(lower, upper)
    }
    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        self.0.jacobian_structure()
    }
    fn evaluate_all(&mut self, x: &[f64], request: Request<'_>) {
        self.0.evaluate_all(x, request)
    }
    fn objective_hessian_approximation(&mut self, x: &[f64], h: &mut [f64]) -> bool {
        let n = x.len();
        let (mut gp, mut gm) = (vec![0.0; n], vec![0.0; n]);
        let mut xs = x.to_vec();
        let step = 1e-4;
        for j in 0..n {
            xs[j] = x[j] + step;
            self.0.gradient(&xs, &mut gp);
            xs[j] = x[j] - step;
            self.0.gradient(&xs, &mut gm);
            xs[j] = x[j];
            for i in 0..n {
                h[i * n + j] = (gp[i] - gm[i]) / (2.0 * step);
            }
        }
        for i in 0..n {
            for j in 0..i {
                let v = 0.5 * (h[i * n + j] + h[j * n + i]);
                h[i * n + j] = v;
                h[j * n + i] = v;
            }
        }
        true
    }
}
