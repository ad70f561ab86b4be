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

    /// True once this observer answers every further evaluation with
    /// [`Request::undefined`] (see [`Nlp::stop_requested`]), so the backend may end the solve
    /// at its current iterate at once. It must not answer an evaluation at a point other than
    /// that iterate after saying so. Default false.
    fn stop_requested(&self) -> bool {
        false
    }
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
    fn stop_requested(&self) -> bool {
        self.observer.stop_requested() || self.inner.stop_requested()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solver::{self, SolverSettings};

    /// f = (x₀ − 1)⁴ + (x₁ − 2)⁴ with one loose row x₀ + x₁ ≤ 100: quasi-Newton needs many
    /// iterates, so a watch can stop it midway.
    struct Quartic;
    impl Nlp for Quartic {
        fn n_vars(&self) -> usize {
            2
        }
        fn n_cons(&self) -> usize {
            1
        }
        fn var_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
            lower.fill(-10.0);
            upper.fill(10.0);
        }
        fn con_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
            lower[0] = f64::NEG_INFINITY;
            upper[0] = 100.0;
        }
        fn objective(&mut self, x: &[f64]) -> f64 {
            (x[0] - 1.0).powi(4) + (x[1] - 2.0).powi(4)
        }
        fn gradient(&mut self, x: &[f64], g: &mut [f64]) {
            g[0] = 4.0 * (x[0] - 1.0).powi(3);
            g[1] = 4.0 * (x[1] - 2.0).powi(3);
        }
        fn constraints(&mut self, x: &[f64], c: &mut [f64]) {
            c[0] = x[0] + x[1];
        }
        fn jacobian_structure(&self) -> Vec<(usize, usize)> {
            vec![(0, 0), (0, 1)]
        }
        fn jacobian_values(&mut self, _: &[f64], v: &mut [f64]) {
            v.fill(1.0);
        }
    }

    /// Stops a solve at its `stop_after`-th point with derivatives (the start, then each
    /// accepted iterate): every later evaluation is undefined. Says so through
    /// [`Observer::stop_requested`] when `tells`.
    struct StopAfter {
        stop_after: usize,
        tells: bool,
        derivative_points: usize,
        stop_x: Vec<f64>,
        calls_after_stop: usize,
    }
    impl StopAfter {
        fn new(stop_after: usize, tells: bool) -> Self {
            StopAfter {
                stop_after,
                tells,
                derivative_points: 0,
                stop_x: Vec::new(),
                calls_after_stop: 0,
            }
        }
    }
    impl Observer for StopAfter {
        fn evaluate(&mut self, nlp: &mut dyn Nlp, x: &[f64], request: Request<'_>) {
            if !self.stop_x.is_empty() {
                self.calls_after_stop += 1;
                return request.undefined();
            }
            let derivatives = request.at_accepted_iterate();
            request.answer(nlp, x);
            if derivatives {
                self.derivative_points += 1;
                if self.derivative_points == self.stop_after {
                    self.stop_x = x.to_vec();
                }
            }
        }
        fn stop_requested(&self) -> bool {
            self.tells && !self.stop_x.is_empty()
        }
    }

    #[test]
    fn a_watch_that_says_it_stopped_ends_the_solve_at_once_with_the_same_outcome() {
        let settings = SolverSettings::default();
        let run = |tells: bool| {
            let mut nlp = Quartic;
            let mut w = Observed::new(&mut nlp, StopAfter::new(4, tells));
            let sol = solver::solve(&mut w, &[-3.0, 5.0], &settings);
            (sol, w.observer)
        };
        let (silent, silent_watch) = run(false);
        let (told, told_watch) = run(true);
        // The same end: the stop iterate (the start and three accepted iterates), the same
        // status word and iterations as when the line search ran into the undefined trials.
        assert_eq!(silent_watch.stop_x, told_watch.stop_x);
        assert_eq!(silent.x, silent_watch.stop_x);
        assert_eq!(told.x, told_watch.stop_x);
        assert_eq!(told.backend_status, "line_search_failure");
        assert_eq!(told.backend_status, silent.backend_status);
        assert_eq!(told.status, silent.status);
        assert_eq!((told.iterations, silent.iterations), (3, 3));
        // Without the word the line search tries 26 undefined steps; with it none (the one
        // call left is `solver::solve`'s own check of the returned point).
        assert!(silent_watch.calls_after_stop >= 26);
        assert_eq!(told_watch.calls_after_stop, 1);
    }
}
