//! [`Observed`]: a problem seen through an [`Observer`] that wraps each evaluation, so that a
//! caller can time, watch or stop a solve without writing out the [`Nlp`] forwarding again.

use super::{Nlp, Request};

/// What an [`Observed`] problem does with each evaluation. The backends call
/// [`Nlp::evaluate_all`] only, so this sees every evaluation of a solve.
pub trait Observer {
    /// Answer `request` at `x`: usually `request.answer(nlp, x)` with the observer's work
    /// around it; it may also answer otherwise, e.g. [`Request::undefined`], as long as a
    /// problem that [checks its own derivatives](Nlp::checks_own_derivatives) still does.
    fn evaluate(&mut self, nlp: &mut dyn Nlp, x: &[f64], request: Request<'_>);
}

/// `inner` with every evaluation passed through `observer`; sizes, bounds and the Jacobian
/// structure are `inner`'s.
pub struct Observed<'a, O> {
    inner: &'a mut dyn Nlp,
    /// The observer (read its findings here after the solve).
    pub observer: O,
}

impl<'a, O: Observer> Observed<'a, O> {
    /// `inner` observed by `observer`.
    pub fn new(inner: &'a mut dyn Nlp, observer: O) -> Self {
        Self { inner, observer }
    }
}

impl<O: Observer> Nlp for Observed<'_, O> {
    fn n_vars(&self) -> usize {
        self.inner.n_vars()
    }
    fn n_cons(&self) -> usize {
        self.inner.n_cons()
    }
    fn var_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        self.inner.var_bounds(lower, upper)
    }
    fn con_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        self.inner.con_bounds(lower, upper)
    }
    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        self.inner.jacobian_structure()
    }
    fn shared_jacobian_structure(&self) -> std::sync::Arc<Vec<(usize, usize)>> {
        self.inner.shared_jacobian_structure()
    }
    fn checks_own_derivatives(&self) -> bool {
        // Observers answer through the problem or with NaN everywhere (`Request::undefined`),
        // which keeps the property.
        self.inner.checks_own_derivatives()
    }
    fn evaluate_all(&mut self, x: &[f64], request: Request<'_>) {
        self.observer.evaluate(&mut *self.inner, x, request);
    }
    fn objective_hessian_approximation(&mut self, x: &[f64], hessian: &mut [f64]) -> bool {
        self.inner.objective_hessian_approximation(x, hessian)
    }
}
