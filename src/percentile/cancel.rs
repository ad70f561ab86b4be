//! Stopping a search that has been superseded (e.g. the web app's request for a task the user
//! has since changed).
//!
//! A [`Cancel`] is a shared flag (an `Arc<AtomicBool>`): clone it into the
//! [`super::SearchSettings`], keep a clone, and call [`Cancel::cancel`] from any thread. The
//! search checks it between solves, and inside each solve through [`CancelWatch`] (an
//! [`Observer`] of every evaluation): once the flag is set, every evaluation reports "undefined
//! here" (NaN, as the [`Nlp`] contract allows), so the backend's line search ends the solve
//! within one iteration. The search then
//! returns [`crate::Error::Cancelled`], never a partial answer.

use crate::error::{Error, Result};
use crate::lifting::predict::SolveFn;
use crate::solver::{Nlp, Observed, Observer, Request, Solution, SolverSettings};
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

    /// Whether `other` is a clone of this handle (the same flag).
    pub fn same_as(&self, other: &Cancel) -> bool {
        Arc::ptr_eq(&self.0, &other.0)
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

/// An [`Observer`] that answers every evaluation "undefined here" (NaN) once `cancel` is set,
/// so the backend stops at its last accepted iterate; before that the problem is unchanged.
/// Use it as [`Observed`]`::new(problem, CancelWatch::new(&cancel))`, or through
/// [`cancellable`].
pub struct CancelWatch<'a> {
    cancel: &'a Cancel,
}

impl<'a> CancelWatch<'a> {
    /// Watch for `cancel`.
    pub fn new(cancel: &'a Cancel) -> Self {
        CancelWatch { cancel }
    }
}

impl Observer for CancelWatch<'_> {
    fn evaluate(&mut self, nlp: &mut dyn Nlp, x: &[f64], request: Request<'_>) {
        if self.cancel.is_cancelled() {
            request.undefined();
        } else {
            request.answer(nlp, x);
        }
    }

    fn stop_requested(&self) -> bool {
        self.cancel.is_cancelled()
    }
}

/// `solve` with every problem it is given observed by a [`CancelWatch`] for `cancel`.
pub fn cancellable<'c>(
    cancel: &'c Cancel,
    solve: &'c SolveFn<'c>,
) -> impl Fn(&mut dyn Nlp, &[f64], &SolverSettings) -> Solution + 'c {
    move |nlp: &mut dyn Nlp, x0: &[f64], s: &SolverSettings| {
        let mut w = Observed::new(nlp, CancelWatch::new(cancel));
        solve(&mut w, x0, s)
    }
}
