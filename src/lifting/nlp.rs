//! The lifting optimisation as an [`Nlp`]: bounds, the cached full evaluation with exact
//! derivatives, the cheap value-only path for line-search trial points, and the Jacobian's
//! sparsity structure.

use super::problem::{Goal, LiftProblem};
use crate::solver::{all_finite, Nlp, Request};
use std::sync::{Arc, Mutex};

impl Nlp for LiftProblem {
    fn n_vars(&self) -> usize {
        self.n_spline_dofs() * self.n_free_per_dof() + usize::from(self.z_index().is_some())
    }

    fn n_cons(&self) -> usize {
        self.n_cons
    }

    fn var_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        let (lo, hi) = self.variable_bounds();
        lower.copy_from_slice(&lo);
        upper.copy_from_slice(&hi);
    }

    fn con_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        self.for_each_row_bound(&self.point_row_bounds(), |i, _, lo, hi| {
            lower[i] = lo;
            upper[i] = hi;
        });
    }

    fn objective(&mut self, x: &[f64]) -> f64 {
        self.evaluate(x);
        self.cache.as_ref().map_or(f64::NAN, |c| c.objective)
    }

    fn gradient(&mut self, x: &[f64], grad: &mut [f64]) {
        self.evaluate(x);
        if let Some(c) = &self.cache {
            grad.copy_from_slice(&c.gradient);
        }
    }

    fn constraints(&mut self, x: &[f64], c: &mut [f64]) {
        self.evaluate(x);
        if let Some(e) = &self.cache {
            c.copy_from_slice(&e.cons);
        }
    }

    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        self.structure()
    }

    fn shared_jacobian_structure(&self) -> Arc<Vec<(usize, usize)>> {
        self.shared_structure()
    }

    /// Every gradient and Jacobian entry is written (the evaluation writes each one, see
    /// `LiftProblem::evaluate_to`), and a non-finite Jacobian entry makes the gradient NaN
    /// ([`Nlp::evaluate_all`] below).
    fn checks_own_derivatives(&self) -> bool {
        true
    }

    fn evaluate_all(&mut self, x: &[f64], request: Request<'_>) {
        if request.asks_nothing() {
            return;
        }
        // Trial points of a line search need values only: the f64 path is ~15x cheaper than
        // the dual-number evaluation. A cached full evaluation at x answers either way.
        let cached = self.cache.as_ref().is_some_and(|c| c.x == x);
        if request.gradient.is_none() && request.jacobian_values.is_none() && !cached {
            let f = match request.constraints {
                Some(out) => self.values_into(x, out),
                None => self.values(x).0,
            };
            if let Some(o) = request.objective {
                *o = f;
            }
            return;
        }
        let Request {
            objective,
            gradient,
            constraints,
            jacobian_values,
            ..
        } = request;
        // The Jacobian goes straight into the caller's buffer (no copy through the cache).
        let jacobian_finite = match jacobian_values {
            Some(j) => {
                self.jacobian_into(x, j);
                all_finite(j)
            }
            None => {
                self.evaluate(x);
                true
            }
        };
        let Some(e) = &self.cache else { return };
        if let Some(o) = objective {
            *o = e.objective;
        }
        if let Some(g) = gradient {
            g.copy_from_slice(&e.gradient);
            if !jacobian_finite {
                // `checks_own_derivatives`: a non-finite Jacobian shows in the gradient.
                g.fill(f64::NAN);
            }
        }
        if let Some(c) = constraints {
            c.copy_from_slice(&e.cons);
        }
    }

    fn jacobian_values(&mut self, x: &[f64], values: &mut [f64]) {
        self.jacobian_into(x, values);
    }

    /// The effort's Gauss–Newton matrix (effort goal only; the minimum-z objective is z plus
    /// a 10⁻⁴-weighted effort, whose curvature the BFGS matrix keeps).
    fn objective_hessian_approximation(&mut self, x: &[f64], hessian: &mut [f64]) -> bool {
        if !matches!(self.goal, Goal::Effort { .. }) {
            return false;
        }
        self.gauss_newton_into(x, hessian);
        true
    }
}

/// Most structures a [`SharedStructures`] keeps (the least recently used goes first): a
/// search's problems have a few shapes (minimum z, effort, the other formulation's), and the
/// tasks of a study mostly share them.
const MAX_SHARED_STRUCTURES: usize = 8;

/// Jacobian structures shared between problems, so that each solve of a search gets its
/// problem's structure without rebuilding the list of every entry (≈ 30 000 pairs, 0.5 MB on
/// the example task; in new memory each time, which the kernel must zero). Every
/// [`super::TaskProblems`] shares the process's ([`process_structures`]), a problem built alone
/// has its own, and clones share their original's; a problem with added constraint points has
/// its own too, as its shape is seldom seen twice. A structure is found by what it is built
/// from: the rows per point, the posture rows' grid points and each grid point's columns.
#[derive(Debug, Default)]
pub(crate) struct SharedStructures(Mutex<Vec<StructureEntry>>);

/// The structures shared by the problems of every [`super::TaskProblems`] of this process (at
/// most [`MAX_SHARED_STRUCTURES`], ≈ 0.5–1.3 MB each): the searches of a study or a server then
/// build each shape once.
pub(crate) fn process_structures() -> Arc<SharedStructures> {
    static SHARED: std::sync::OnceLock<Arc<SharedStructures>> = std::sync::OnceLock::new();
    Arc::clone(SHARED.get_or_init(Arc::default))
}

#[derive(Debug)]
struct StructureEntry {
    rows_per_point: usize,
    posture_points: Vec<usize>,
    columns: Vec<Vec<usize>>,
    structure: Arc<Vec<(usize, usize)>>,
}

impl StructureEntry {
    fn fits(&self, p: &LiftProblem) -> bool {
        let columns = p.layout.point_columns();
        self.rows_per_point == p.rows_per_point
            && self
                .posture_points
                .iter()
                .copied()
                .eq(p.posture_rows.iter().map(|&(k, _, _)| k))
            && self.columns.len() == columns.len()
            && self.columns.iter().zip(columns).all(|(a, b)| a[..] == *b)
    }
}

impl LiftProblem {
    /// The Jacobian structure from the shared cache, built and added on a miss.
    fn shared_structure(&self) -> Arc<Vec<(usize, usize)>> {
        if !self.layout_is_current() {
            // The goal changed since the layout was built: no key to look it up by.
            return Arc::new(self.structure());
        }
        let lock = || self.structures.0.lock().unwrap_or_else(|e| e.into_inner());
        // A hit moves to the end: the front is the least recently used.
        let hit = |entries: &mut Vec<StructureEntry>| {
            let i = entries.iter().position(|e| e.fits(self))?;
            let e = entries.remove(i);
            let s = Arc::clone(&e.structure);
            entries.push(e);
            Some(s)
        };
        if let Some(s) = hit(&mut lock()) {
            return s;
        }
        let structure = Arc::new(self.structure());
        let mut entries = lock();
        if let Some(s) = hit(&mut entries) {
            // Built meanwhile by another thread: share that one.
            return s;
        }
        if entries.len() >= MAX_SHARED_STRUCTURES {
            entries.remove(0);
        }
        entries.push(StructureEntry {
            rows_per_point: self.rows_per_point,
            posture_points: self.posture_rows.iter().map(|&(k, _, _)| k).collect(),
            columns: self.layout.point_columns().map(<[usize]>::to_vec).collect(),
            structure: Arc::clone(&structure),
        });
        structure
    }
}

#[cfg(test)]
mod tests {
    use crate::lifting::formulation::problem_for_task;
    use crate::lifting::{Goal, Task};
    use crate::solver::{Nlp, Request};

    fn bits(v: &[f64]) -> Vec<u64> {
        v.iter().map(|x| x.to_bits()).collect()
    }

    /// The Jacobian that `evaluate_all` writes straight into the caller's buffer equals, bit
    /// for bit, the one the single methods copy from the cache; after it, `jacobian_values` at
    /// the same x re-evaluates (the cache does not hold it) rather than answer stale values.
    #[test]
    fn the_jacobian_written_into_the_callers_buffer_equals_the_cached_one() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/task.toml");
        let task = Task::from_file(&path).expect("example task");
        let mut direct = problem_for_task(&task, Goal::MinZ).expect("problem");
        let mut cached = direct.clone();
        let x0 = direct.initial_guess(0.5);
        let mut x1 = x0.clone();
        x1[0] += 0.01;
        let (n, nnz) = (direct.n_vars(), direct.jacobian_structure().len());
        let (mut j_direct, mut g_direct) = (vec![f64::NAN; nnz], vec![f64::NAN; n]);
        direct.evaluate_all(
            &x0,
            Request::default()
                .gradient(&mut g_direct)
                .jacobian_values(&mut j_direct),
        );
        let (mut j_cached, mut g_cached) = (vec![f64::NAN; nnz], vec![f64::NAN; n]);
        cached.gradient(&x0, &mut g_cached);
        cached.jacobian_values(&x0, &mut j_cached);
        assert_eq!(cached.evaluations, 1, "the cache answers the second call");
        assert_eq!(bits(&j_direct), bits(&j_cached));
        assert_eq!(bits(&g_direct), bits(&g_cached));
        let mut again = vec![f64::NAN; nnz];
        direct.jacobian_values(&x0, &mut again);
        assert_eq!(direct.evaluations, 2, "the cache did not hold the Jacobian");
        assert_eq!(bits(&again), bits(&j_direct));
        // Another x, another Jacobian (so the comparisons above can fail).
        let mut j1 = vec![f64::NAN; nnz];
        direct.evaluate_all(&x1, Request::default().jacobian_values(&mut j1));
        assert_ne!(bits(&j1), bits(&j_direct));
        assert!(j1.iter().all(|v| v.is_finite()));
    }

    /// The effort's Gauss–Newton matrix assembled in the evaluation equals 2·JᵀJ of the
    /// residuals √w·τ/(τU − τL) (and √w·τ_MTP/range) differentiated by central differences of
    /// the value path, on both formulations; the minimum-z problem offers none.
    #[test]
    fn the_gauss_newton_matrix_matches_differences_of_the_residuals() {
        use crate::lifting::problem::{LiftProblem, MTP_NORMALISING_RANGE_NM, STRENGTH_JOINTS};
        use crate::lifting::task::Parameterisation;
        use crate::model::Dof;
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/task.toml");
        let mut task = Task::from_file(&path).expect("example task");
        for formulation in [Parameterisation::Reduced, Parameterisation::Paper] {
            task.optimisation.formulation = formulation;
            let mut p = problem_for_task(&task, Goal::Effort { z: 1.0 }).expect("problem");
            let n = p.n_vars();
            let mut x = p.initial_guess(1.0);
            for (j, v) in x.iter_mut().enumerate() {
                *v += 0.01 * ((j * 7 % 5) as f64 - 2.0);
            }
            let residuals = |p: &LiftProblem, x: &[f64]| -> Vec<f64> {
                let mut out = Vec::new();
                for (pq, w) in p.evaluate_points(x).iter().zip(&p.weights) {
                    let sw = w.sqrt();
                    for (k, (dof, _)) in STRENGTH_JOINTS.iter().enumerate() {
                        let (lo, hi) = pq.limits[k];
                        out.push(sw * pq.tau[dof.index()] / (hi - lo));
                    }
                    out.push(sw * pq.tau[Dof::Mtp.index()] / MTP_NORMALISING_RANGE_NM);
                }
                out
            };
            let rows = residuals(&p, &x).len();
            let mut jac = vec![0.0; rows * n];
            for j in 0..n {
                let h = 1e-6;
                let (mut xp, mut xm) = (x.clone(), x.clone());
                xp[j] += h;
                xm[j] -= h;
                let (rp, rm) = (residuals(&p, &xp), residuals(&p, &xm));
                for i in 0..rows {
                    jac[i * n + j] = (rp[i] - rm[i]) / (2.0 * h);
                }
            }
            let mut expected = vec![0.0; n * n];
            for row in jac.chunks(n) {
                for a in 0..n {
                    for b in 0..n {
                        expected[a * n + b] += 2.0 * row[a] * row[b];
                    }
                }
            }
            let mut gn = vec![f64::NAN; n * n];
            assert!(p.objective_hessian_approximation(&x, &mut gn));
            let scale = expected
                .iter()
                .fold(0.0_f64, |a: f64, v: &f64| a.max(v.abs()));
            assert!(scale > 0.0);
            for a in 0..n {
                for b in 0..n {
                    let (g, e) = (gn[a * n + b], expected[a * n + b]);
                    assert!(
                        (g - e).abs() <= 1e-6 * scale,
                        "{formulation:?} G[{a}][{b}] = {g}, differences {e} (scale {scale})"
                    );
                    assert_eq!(g.to_bits(), gn[b * n + a].to_bits(), "symmetric");
                }
            }
            // Held by the cache now: the next full evaluation elsewhere replaces it.
            let mut again = vec![f64::NAN; n * n];
            assert!(p.objective_hessian_approximation(&x, &mut again));
            assert_eq!(bits(&again), bits(&gn));
        }
        let mut min_z = problem_for_task(&task, Goal::MinZ).expect("problem");
        let x = min_z.initial_guess(0.5);
        let n = min_z.n_vars();
        assert!(!min_z.objective_hessian_approximation(&x, &mut vec![0.0; n * n]));
    }

    /// What `checks_own_derivatives` promises: every gradient and Jacobian entry is written
    /// (buffers pre-filled with NaN or with 12345 come out the same, bit for bit, and finite),
    /// and a point where the evaluation is not finite gives a NaN gradient.
    #[test]
    fn every_derivative_entry_is_written_and_a_nan_jacobian_shows_in_the_gradient() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/task.toml");
        let task = Task::from_file(&path).expect("example task");
        for goal in [Goal::MinZ, Goal::Effort { z: 1.0 }] {
            let mut a = problem_for_task(&task, goal).expect("problem");
            let mut b = a.clone();
            assert!(a.checks_own_derivatives());
            let x = a.initial_guess(0.5);
            let (n, nnz) = (a.n_vars(), a.shared_jacobian_structure().len());
            let mut outs = [f64::NAN, 12345.0].map(|fill| (vec![fill; n], vec![fill; nnz]));
            for ((g, j), p) in outs.iter_mut().zip([&mut a, &mut b]) {
                p.evaluate_all(&x, Request::default().gradient(g).jacobian_values(j));
            }
            assert_eq!(bits(&outs[0].0), bits(&outs[1].0));
            assert_eq!(bits(&outs[0].1), bits(&outs[1].1));
            assert!(outs[0].0.iter().chain(&outs[0].1).all(|v| v.is_finite()));
            let mut bad = x.clone();
            bad[0] = f64::NAN;
            let (mut g, mut j) = (vec![0.0; n], vec![0.0; nnz]);
            a.evaluate_all(
                &bad,
                Request::default().gradient(&mut g).jacobian_values(&mut j),
            );
            assert!(g.iter().all(|v| v.is_nan()), "{goal:?}");
        }
    }

    /// The problems of one task share one structure per shape, equal to the one built afresh;
    /// a problem of another shape (constraint points added) gets its own.
    #[test]
    fn problems_of_a_task_share_their_jacobian_structure() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/task.toml");
        let task = Task::from_file(&path).expect("example task");
        let problems = crate::lifting::predict::TaskProblems::new(&task).expect("problems");
        let shared = |goal| {
            problems
                .problem(goal)
                .expect("problem")
                .shared_jacobian_structure()
        };
        let (z1, z2, min_z) = (
            shared(Goal::Effort { z: 1.0 }),
            shared(Goal::Effort { z: -2.0 }),
            shared(Goal::MinZ),
        );
        assert!(std::sync::Arc::ptr_eq(&z1, &z2));
        assert!(!std::sync::Arc::ptr_eq(&z1, &min_z));
        for (s, goal) in [(&z1, Goal::Effort { z: 0.0 }), (&min_z, Goal::MinZ)] {
            let fresh = problem_for_task(&task, goal).expect("problem");
            assert_eq!(**s, fresh.jacobian_structure());
        }
        let p = problems.problem(Goal::MinZ).expect("problem");
        let refined = p.with_constraint_times(&[0.123]).expect("refined");
        let r = refined.shared_jacobian_structure();
        assert!(r.len() > min_z.len());
        assert_eq!(*r, refined.jacobian_structure());
        assert!(std::sync::Arc::ptr_eq(
            &r,
            &refined.clone().shared_jacobian_structure()
        ));
    }
}
