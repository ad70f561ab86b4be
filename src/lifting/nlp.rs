//! The lifting optimisation as an [`Nlp`]: bounds, the cached full evaluation with exact
//! derivatives, the cheap value-only path for line-search trial points, and the Jacobian's
//! sparsity structure.

use super::problem::{Goal, LiftProblem};
use crate::solver::{Nlp, Request};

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
        for (i, (_, lo, hi)) in self.row_bounds().into_iter().enumerate() {
            lower[i] = lo;
            upper[i] = hi;
        }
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

    fn evaluate_all(&mut self, x: &[f64], request: Request<'_>) {
        // Trial points of a line search need values only: the f64 path is ~15x cheaper than
        // the dual-number evaluation. A cached full evaluation at x answers either way.
        let cached = self.cache.as_ref().is_some_and(|c| c.x == x);
        if request.gradient.is_none() && request.jacobian_values.is_none() && !cached {
            let (f, c) = self.values(x);
            if let Some(o) = request.objective {
                *o = f;
            }
            if let Some(out) = request.constraints {
                out.copy_from_slice(&c);
            }
            return;
        }
        let Request {
            objective,
            gradient,
            constraints,
            jacobian_values,
        } = request;
        // The Jacobian goes straight into the caller's buffer (no copy through the cache).
        match jacobian_values {
            Some(j) => self.jacobian_into(x, j),
            None => self.evaluate(x),
        }
        let Some(e) = &self.cache else { return };
        if let Some(o) = objective {
            *o = e.objective;
        }
        if let Some(g) = gradient {
            g.copy_from_slice(&e.gradient);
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
}
