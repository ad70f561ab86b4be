//! The bridge from a backend's callbacks to [`Nlp::evaluate_all`]: values (f, c) and
//! derivatives (∇f, J) are each computed in one call and cached by point, so a backend that
//! asks for f and then c at the same x (Ipopt) costs one evaluation.

use super::{Nlp, Request};

/// The cache's buffers, which a caller may keep between solves ([`Evaluator::reusing`],
/// [`Evaluator::into_buffers`]) so that a solve allocates nothing for them.
#[derive(Debug, Default, Clone)]
pub(crate) struct EvaluationBuffers {
    values_at: Vec<f64>,
    constraints: Vec<f64>,
    derivatives_at: Vec<f64>,
    gradient: Vec<f64>,
    jacobian: Vec<f64>,
}

/// Cached evaluations of one problem during one solve.
pub(crate) struct Evaluator<'a> {
    pub nlp: &'a mut dyn Nlp,
    values_valid: bool,
    objective: f64,
    derivatives_valid: bool,
    /// The cached derivatives came with a trial's values ([`Evaluator::values_with_derivatives`])
    /// and the problem has not been told that the point was accepted.
    derivatives_untold: bool,
    /// [`Nlp::checks_own_derivatives`]: no NaN pre-fill and no Jacobian scan.
    checks_own_derivatives: bool,
    buffers: EvaluationBuffers,
    /// Calls of `evaluate_all`.
    pub evaluations: usize,
}

impl<'a> Evaluator<'a> {
    pub fn new(nlp: &'a mut dyn Nlp, n: usize, m: usize, nnz: usize) -> Self {
        Self::reusing(nlp, n, m, nnz, EvaluationBuffers::default())
    }

    /// An empty cache for a problem of n variables, m rows and nnz Jacobian entries, in
    /// `buffers` (resized; their contents are not used).
    pub fn reusing(
        nlp: &'a mut dyn Nlp,
        n: usize,
        m: usize,
        nnz: usize,
        mut buffers: EvaluationBuffers,
    ) -> Self {
        for (v, len) in [
            (&mut buffers.values_at, n),
            (&mut buffers.constraints, m),
            (&mut buffers.derivatives_at, n),
            (&mut buffers.gradient, n),
            (&mut buffers.jacobian, nnz),
        ] {
            v.clear();
            v.resize(len, f64::NAN);
        }
        Self {
            checks_own_derivatives: nlp.checks_own_derivatives(),
            nlp,
            values_valid: false,
            objective: f64::NAN,
            derivatives_valid: false,
            derivatives_untold: false,
            buffers,
            evaluations: 0,
        }
    }

    /// The buffers back, for the next [`Evaluator::reusing`].
    pub fn into_buffers(self) -> EvaluationBuffers {
        self.buffers
    }

    /// f(x) and c(x); `None` if any is not finite (the problem is undefined at x).
    pub fn values(&mut self, x: &[f64]) -> Option<(f64, &[f64])> {
        let b = &mut self.buffers;
        if !(self.values_valid && b.values_at == x) {
            self.objective = f64::NAN;
            b.constraints.fill(f64::NAN);
            self.evaluations += 1;
            self.nlp.evaluate_all(
                x,
                Request::default()
                    .objective(&mut self.objective)
                    .constraints(&mut b.constraints),
            );
            b.values_at.copy_from_slice(x);
            self.values_valid = true;
        }
        let ok = self.objective.is_finite() && all_finite(&b.constraints);
        ok.then_some((self.objective, &b.constraints[..]))
    }

    /// [`Evaluator::values`] at a line search's trial point, asking for ∇f and J in the same
    /// call ([`Request::trial`]): on the lifting problems one such call costs what the
    /// derivatives alone cost (their values are a by-product, bit for bit the values-only
    /// ones), so an accepted trial then needs no second evaluation. [`Evaluator::derivatives`]
    /// at that point answers from the cache and tells the problem it was accepted
    /// ([`Request::accepted`]), so a watch sees the same accepted iterates as without it.
    pub fn values_with_derivatives(&mut self, x: &[f64]) -> Option<(f64, &[f64])> {
        let b = &mut self.buffers;
        let cached = (self.values_valid && b.values_at == x)
            || (self.derivatives_valid && b.derivatives_at == x);
        if !cached {
            self.objective = f64::NAN;
            b.constraints.fill(f64::NAN);
            if !self.checks_own_derivatives {
                b.gradient.fill(f64::NAN);
                b.jacobian.fill(f64::NAN);
            }
            self.evaluations += 1;
            self.nlp.evaluate_all(
                x,
                Request {
                    trial: true,
                    ..Request::default()
                        .objective(&mut self.objective)
                        .constraints(&mut b.constraints)
                        .gradient(&mut b.gradient)
                        .jacobian_values(&mut b.jacobian)
                },
            );
            b.values_at.copy_from_slice(x);
            b.derivatives_at.copy_from_slice(x);
            self.values_valid = true;
            self.derivatives_valid = true;
            self.derivatives_untold = true;
        }
        self.values(x)
    }

    /// ∇f(x) and the Jacobian values; `None` if any is not finite.
    pub fn derivatives(&mut self, x: &[f64]) -> Option<(&[f64], &[f64])> {
        let b = &mut self.buffers;
        // Told whatever the cached derivatives hold (a NaN too): without the trial request the
        // problem would have seen this derivative request, and a watch would have taken the
        // point for an accepted iterate.
        if self.derivatives_untold && self.derivatives_valid && b.derivatives_at == x {
            self.derivatives_untold = false;
            self.nlp.evaluate_all(
                x,
                Request {
                    accepted: true,
                    ..Request::default()
                },
            );
        }
        if !(self.derivatives_valid && b.derivatives_at == x) {
            self.derivatives_untold = false;
            if !self.checks_own_derivatives {
                // Entries the problem failed to write read as undefined.
                b.gradient.fill(f64::NAN);
                b.jacobian.fill(f64::NAN);
            }
            self.evaluations += 1;
            self.nlp.evaluate_all(
                x,
                Request::default()
                    .gradient(&mut b.gradient)
                    .jacobian_values(&mut b.jacobian),
            );
            b.derivatives_at.copy_from_slice(x);
            self.derivatives_valid = true;
        }
        // A problem that checks its own derivatives makes the gradient NaN for a non-finite
        // Jacobian entry.
        let ok =
            all_finite(&b.gradient) && (self.checks_own_derivatives || all_finite(&b.jacobian));
        ok.then_some((&b.gradient[..], &b.jacobian[..]))
    }
}

/// True if every entry is finite (a NaN or ±∞ in `v` gives false): 0·x is ±0 for a finite x
/// and NaN otherwise, summed in eight lanes (no branch per entry, so the loop vectorises).
pub(crate) fn all_finite(v: &[f64]) -> bool {
    let mut lanes = [0.0_f64; 8];
    let mut chunks = v.chunks_exact(8);
    for c in &mut chunks {
        for (l, &x) in lanes.iter_mut().zip(c) {
            // 0·x: 0 for a finite x, NaN for ±∞ or NaN.
            *l += 0.0 * x;
        }
    }
    chunks.remainder().iter().all(|x| x.is_finite()) && lanes.iter().all(|&l| l == 0.0)
}

#[cfg(test)]
mod tests {
    use super::{all_finite, Evaluator};
    use crate::solver::{Nlp, Request};

    /// One variable, one row; asked for derivatives it writes a finite gradient and, in its
    /// Jacobian, NaN (`nan_jacobian`) or nothing at all.
    struct Toy {
        checks: bool,
        nan_jacobian: bool,
    }
    impl Nlp for Toy {
        fn n_vars(&self) -> usize {
            1
        }
        fn n_cons(&self) -> usize {
            1
        }
        fn var_bounds(&self, l: &mut [f64], u: &mut [f64]) {
            (l[0], u[0]) = (-1.0, 1.0);
        }
        fn con_bounds(&self, l: &mut [f64], u: &mut [f64]) {
            (l[0], u[0]) = (-1.0, 1.0);
        }
        fn jacobian_structure(&self) -> Vec<(usize, usize)> {
            vec![(0, 0)]
        }
        fn checks_own_derivatives(&self) -> bool {
            self.checks
        }
        fn evaluate_all(&mut self, x: &[f64], r: Request<'_>) {
            if let Some(g) = r.gradient {
                g[0] = 2.0 * x[0];
            }
            if let (Some(j), true) = (r.jacobian_values, self.nan_jacobian) {
                j[0] = f64::NAN;
            }
        }
    }

    /// Without the flag the cache pre-fills with NaN and scans the Jacobian: an entry left
    /// unwritten or written NaN makes the point undefined. With it, the cache trusts the
    /// problem's gradient (so the problem must do as the flag says).
    #[test]
    fn the_jacobian_is_scanned_unless_the_problem_checks_its_own() {
        for nan_jacobian in [true, false] {
            let mut p = Toy {
                checks: false,
                nan_jacobian,
            };
            let mut e = Evaluator::new(&mut p, 1, 1, 1);
            assert!(
                e.derivatives(&[0.5]).is_none(),
                "nan_jacobian {nan_jacobian}"
            );
            let mut p = Toy {
                checks: true,
                nan_jacobian,
            };
            let mut e = Evaluator::new(&mut p, 1, 1, 1);
            let (g, _) = e.derivatives(&[0.5]).expect("trusted");
            assert_eq!(g, [1.0]);
        }
    }

    #[test]
    fn all_finite_finds_any_non_finite_entry() {
        let mut v: Vec<f64> = (0..37).map(|i| i as f64 * 1e300 - 3.0).collect();
        assert!(all_finite(&v));
        assert!(all_finite(&[]));
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            for i in [0, 7, 8, 31, 32, 36] {
                let keep = v[i];
                v[i] = bad;
                assert!(!all_finite(&v), "{bad} at {i}");
                v[i] = keep;
            }
        }
    }
}
