//! Gradient and Jacobian of an [`Nlp`] against central finite differences.

use super::{Nlp, Request};

/// Outcome of [`check_derivatives`]. Errors are "mixed": relative for large derivatives and
/// absolute for small ones, `|analytic − fd| / max(1, |fd|)`.
#[derive(Debug, Clone, PartialEq)]
pub struct DerivativeCheck {
    /// Largest |∂f/∂x_j − fd| over j.
    pub max_gradient_abs_error: f64,
    /// Largest mixed error of the gradient.
    pub max_gradient_rel_error: f64,
    /// Variable j with the largest mixed gradient error.
    pub worst_gradient_index: Option<usize>,
    /// Largest |J_ij − fd| over all (i, j), entries outside the structure counting as 0.
    pub max_jacobian_abs_error: f64,
    /// Largest mixed error of the Jacobian.
    pub max_jacobian_rel_error: f64,
    /// (row, col) with the largest mixed Jacobian error.
    pub worst_jacobian_entry: Option<(usize, usize)>,
    /// Entries whose finite difference is clearly nonzero (> 1e-6 · (1 + |c_i|)) but which are
    /// missing from [`Nlp::jacobian_structure`].
    pub entries_outside_structure: Vec<(usize, usize)>,
    /// Largest difference between [`Nlp::evaluate_all`] and the single methods at x (f, ∇f, c,
    /// J), which must agree exactly up to rounding.
    pub max_evaluate_all_mismatch: f64,
}

impl DerivativeCheck {
    /// True when gradient and Jacobian mixed errors are within `tol`, no entry is missing from
    /// the structure and `evaluate_all` agrees with the single methods (to 1e-12 mixed).
    pub fn passes(&self, tol: f64) -> bool {
        self.max_gradient_rel_error <= tol
            && self.max_jacobian_rel_error <= tol
            && self.entries_outside_structure.is_empty()
            && self.max_evaluate_all_mismatch <= 1e-12
    }
}

/// Compare the gradient and Jacobian at `x` with central differences of step
/// `step · max(1, |x_j|)` per variable (e.g. `step = 1e-6`; the truncation error is
/// O(step²), the rounding error O(ε/step)). Points x ± h may lie outside the variable bounds.
/// Costs 2n value evaluations. Uses [`Nlp::evaluate_all`], the path the backends use.
pub fn check_derivatives(nlp: &mut dyn Nlp, x: &[f64], step: f64) -> DerivativeCheck {
    let (n, m) = (nlp.n_vars(), nlp.n_cons());
    assert_eq!(x.len(), n, "check_derivatives: x has the wrong length");
    let structure = nlp.jacobian_structure();
    let mut f0 = f64::NAN;
    let mut grad = vec![f64::NAN; n];
    let mut c0 = vec![f64::NAN; m];
    let mut jac_values = vec![f64::NAN; structure.len()];
    nlp.evaluate_all(
        x,
        Request::default().objective(&mut f0).constraints(&mut c0),
    );
    nlp.evaluate_all(
        x,
        Request::default()
            .gradient(&mut grad)
            .jacobian_values(&mut jac_values),
    );

    // evaluate_all against the single methods.
    let mut mismatch = 0.0_f64;
    let mut diff = |a: f64, b: f64| {
        let d = (a - b).abs() / a.abs().max(b.abs()).max(1.0);
        mismatch = if d.is_nan() {
            f64::INFINITY
        } else {
            mismatch.max(d)
        };
    };
    diff(f0, nlp.objective(x));
    let mut tmp = vec![f64::NAN; n];
    nlp.gradient(x, &mut tmp);
    grad.iter().zip(&tmp).for_each(|(&a, &b)| diff(a, b));
    let mut tmp = vec![f64::NAN; m];
    nlp.constraints(x, &mut tmp);
    c0.iter().zip(&tmp).for_each(|(&a, &b)| diff(a, b));
    let mut tmp = vec![f64::NAN; structure.len()];
    nlp.jacobian_values(x, &mut tmp);
    jac_values.iter().zip(&tmp).for_each(|(&a, &b)| diff(a, b));

    // Dense analytic Jacobian, column-major (duplicates summed).
    let mut dense = vec![0.0; m * n];
    let mut in_structure = vec![false; m * n];
    for (&(r, c), &v) in structure.iter().zip(&jac_values) {
        dense[c * m + r] += v;
        in_structure[c * m + r] = true;
    }

    let mixed = |a: f64, fd: f64| {
        let e = (a - fd).abs() / fd.abs().max(1.0);
        if e.is_nan() {
            f64::INFINITY
        } else {
            e
        }
    };
    let mut out = DerivativeCheck {
        max_gradient_abs_error: 0.0,
        max_gradient_rel_error: 0.0,
        worst_gradient_index: None,
        max_jacobian_abs_error: 0.0,
        max_jacobian_rel_error: 0.0,
        worst_jacobian_entry: None,
        entries_outside_structure: Vec::new(),
        max_evaluate_all_mismatch: mismatch,
    };
    let mut xp = x.to_vec();
    let (mut cp, mut cm) = (vec![f64::NAN; m], vec![f64::NAN; m]);
    for j in 0..n {
        let h = step * x[j].abs().max(1.0);
        let (mut fp, mut fm) = (f64::NAN, f64::NAN);
        xp[j] = x[j] + h;
        nlp.evaluate_all(
            &xp,
            Request::default().objective(&mut fp).constraints(&mut cp),
        );
        xp[j] = x[j] - h;
        nlp.evaluate_all(
            &xp,
            Request::default().objective(&mut fm).constraints(&mut cm),
        );
        xp[j] = x[j];
        let width = 2.0 * h;
        let fd = (fp - fm) / width;
        let abs = (grad[j] - fd).abs();
        out.max_gradient_abs_error = out.max_gradient_abs_error.max(abs);
        let rel = mixed(grad[j], fd);
        if rel > out.max_gradient_rel_error || out.worst_gradient_index.is_none() {
            out.max_gradient_rel_error = rel;
            out.worst_gradient_index = Some(j);
        }
        for i in 0..m {
            let fd = (cp[i] - cm[i]) / width;
            let a = dense[j * m + i];
            out.max_jacobian_abs_error = out.max_jacobian_abs_error.max((a - fd).abs());
            let rel = mixed(a, fd);
            if rel > out.max_jacobian_rel_error || out.worst_jacobian_entry.is_none() {
                out.max_jacobian_rel_error = rel;
                out.worst_jacobian_entry = Some((i, j));
            }
            let clearly_nonzero = fd.is_nan() || fd.abs() > 1e-6 * (1.0 + c0[i].abs());
            if !in_structure[j * m + i] && clearly_nonzero {
                out.entries_outside_structure.push((i, j));
            }
        }
    }
    out
}
