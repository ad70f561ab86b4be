//! Stopping a search that has been superseded (e.g. the web app's request for a task the user
//! has since changed).
//!
//! A [`Cancel`] is a shared flag (an `Arc<AtomicBool>`): clone it into the
//! [`super::SearchSettings`], keep a clone, and call [`Cancel::cancel`] from any thread. The
//! search checks it between solves, and inside each solve through [`CancelWatch`]: once the
//! flag is set, every evaluation reports "undefined here" (NaN, as the [`Nlp`] contract
//! allows), so the backend's line search ends the solve within one iteration. The search then
//! returns [`crate::Error::Cancelled`], never a partial answer.

use crate::error::{Error, Result};
use crate::lifting::predict::SolveFn;
use crate::solver::{Nlp, Solution, SolverSettings};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// A cancellation handle shared between a running search and whoever may stop it. The default
/// handle is never cancelled unless [`Cancel::cancel`] is called on it or a clone.
#[derive(Clone, Debug, Default)]
pub struct Cancel(Arc<AtomicBool>);

impl Cancel {
    /// A fresh handle, not cancelled.
    pub fn new() -> Self {
        Self::default()
    }

    /// Ask every search holding a clone of this handle to stop. Idempotent.
    pub fn cancel(&self) {
        self.0.store(true, Ordering::SeqCst);
    }

    /// True once [`Cancel::cancel`] was called on this handle or a clone.
    pub fn is_cancelled(&self) -> bool {
        self.0.load(Ordering::SeqCst)
    }

    /// `Err(Error::Cancelled)` once cancelled, `Ok(())` before.
    pub fn check(&self) -> Result<()> {
        if self.is_cancelled() {
            Err(Error::Cancelled)
        } else {
            Ok(())
        }
    }
}

/// An [`Nlp`] that reports every evaluation as undefined (NaN) once `cancel` is set, so the
/// backend stops at its last accepted iterate; before that it is `inner` unchanged.
pub struct CancelWatch<'a> {
    inner: &'a mut dyn Nlp,
    cancel: &'a Cancel,
}

impl<'a> CancelWatch<'a> {
    /// Watch `inner` for `cancel`.
    pub fn new(inner: &'a mut dyn Nlp, cancel: &'a Cancel) -> Self {
        CancelWatch { inner, cancel }
    }
}

impl Nlp for CancelWatch<'_> {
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
    fn objective(&mut self, x: &[f64]) -> f64 {
        let mut f = 0.0;
        self.evaluate_all(x, Some(&mut f), None, None, None);
        f
    }
    fn gradient(&mut self, x: &[f64], grad: &mut [f64]) {
        self.evaluate_all(x, None, Some(grad), None, None);
    }
    fn constraints(&mut self, x: &[f64], c: &mut [f64]) {
        self.evaluate_all(x, None, None, Some(c), None);
    }
    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        self.inner.jacobian_structure()
    }
    fn jacobian_values(&mut self, x: &[f64], values: &mut [f64]) {
        self.evaluate_all(x, None, None, None, Some(values));
    }
    fn evaluate_all(
        &mut self,
        x: &[f64],
        objective: Option<&mut f64>,
        gradient: Option<&mut [f64]>,
        constraints: Option<&mut [f64]>,
        jacobian_values: Option<&mut [f64]>,
    ) {
        if self.cancel.is_cancelled() {
            for out in [gradient, constraints, jacobian_values]
                .into_iter()
                .flatten()
            {
                out.fill(f64::NAN);
            }
            if let Some(f) = objective {
                *f = f64::NAN;
            }
            return;
        }
        self.inner
            .evaluate_all(x, objective, gradient, constraints, jacobian_values);
    }
}

/// `solve` with every problem it is given wrapped in a [`CancelWatch`] for `cancel`.
pub fn cancellable<'c>(
    cancel: &'c Cancel,
    solve: &'c SolveFn<'c>,
) -> impl Fn(&mut dyn Nlp, &[f64], &SolverSettings) -> Solution + 'c {
    move |nlp: &mut dyn Nlp, x0: &[f64], s: &SolverSettings| {
        let mut w = CancelWatch::new(nlp, cancel);
        solve(&mut w, x0, s)
    }
}
