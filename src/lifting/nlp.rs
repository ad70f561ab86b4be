//! The lifting optimisation as an [`Nlp`]: bounds, the cached full evaluation with exact
//! derivatives, the cheap value-only path for line-search trial points, and the Jacobian's
//! sparsity structure.

use super::problem::LiftProblem;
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
}
