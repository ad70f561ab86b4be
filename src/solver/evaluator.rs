//! The bridge from a backend's callbacks to [`Nlp::evaluate_all`]: values (f, c) and
//! derivatives (∇f, J) are each computed in one call and cached by point, so a backend that
//! asks for f and then c at the same x (Ipopt) costs one evaluation.

use super::{Nlp, Request};

/// Cached evaluations of one problem during one solve.
pub(crate) struct Evaluator<'a> {
    pub nlp: &'a mut dyn Nlp,
    values_at: Vec<f64>,
    values_valid: bool,
    objective: f64,
    constraints: Vec<f64>,
    derivatives_at: Vec<f64>,
    derivatives_valid: bool,
    gradient: Vec<f64>,
    jacobian: Vec<f64>,
    /// Calls of `evaluate_all`.
    pub evaluations: usize,
}

impl<'a> Evaluator<'a> {
    pub fn new(nlp: &'a mut dyn Nlp, n: usize, m: usize, nnz: usize) -> Self {
        Self {
            nlp,
            values_at: vec![f64::NAN; n],
            values_valid: false,
            objective: f64::NAN,
            constraints: vec![f64::NAN; m],
            derivatives_at: vec![f64::NAN; n],
            derivatives_valid: false,
            gradient: vec![f64::NAN; n],
            jacobian: vec![f64::NAN; nnz],
            evaluations: 0,
        }
    }

    /// f(x) and c(x); `None` if any is not finite (the problem is undefined at x).
    pub fn values(&mut self, x: &[f64]) -> Option<(f64, &[f64])> {
        if !(self.values_valid && self.values_at == x) {
            self.objective = f64::NAN;
            self.constraints.fill(f64::NAN);
            self.evaluations += 1;
            self.nlp.evaluate_all(
                x,
                Request::default()
                    .objective(&mut self.objective)
                    .constraints(&mut self.constraints),
            );
            self.values_at.copy_from_slice(x);
            self.values_valid = true;
        }
        let ok = self.objective.is_finite() && self.constraints.iter().all(|v| v.is_finite());
        ok.then_some((self.objective, &self.constraints[..]))
    }

    /// ∇f(x) and the Jacobian values; `None` if any is not finite.
    pub fn derivatives(&mut self, x: &[f64]) -> Option<(&[f64], &[f64])> {
        if !(self.derivatives_valid && self.derivatives_at == x) {
            self.gradient.fill(f64::NAN);
            self.jacobian.fill(f64::NAN);
            self.evaluations += 1;
            self.nlp.evaluate_all(
                x,
                Request::default()
                    .gradient(&mut self.gradient)
                    .jacobian_values(&mut self.jacobian),
            );
            self.derivatives_at.copy_from_slice(x);
            self.derivatives_valid = true;
        }
        let ok = self
            .gradient
            .iter()
            .chain(&self.jacobian)
            .all(|v| v.is_finite());
        ok.then_some((&self.gradient[..], &self.jacobian[..]))
    }
}
