//! The reference derivative path: every output of a grid point differentiated by dual numbers
//! over all its (q, q̇, q̈, z) directions through the generic per-point code
//! ([`LiftProblem::point_quantities`]), in three passes. It is the first, simple implementation
//! the fast path of [`super::derivatives`] is checked against (tests/lifting.rs) and timed
//! against (benches/lifting.rs); nothing in the solve uses it.

use super::problem::{Goal, LiftProblem, MIN_Z_EFFORT_WEIGHT};
use super::task::Parameterisation;
use crate::Real;
use num_dual::DualSVec64;

/// Objective, gradient, constraint values and Jacobian values (in the order of
/// [`crate::solver::Nlp::jacobian_structure`]) at one design point.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FullEvaluation {
    /// The objective.
    pub objective: f64,
    /// Its gradient over the design variables.
    pub gradient: Vec<f64>,
    /// Every constraint row.
    pub constraints: Vec<f64>,
    /// The Jacobian's nonzero values.
    pub jacobian: Vec<f64>,
}

impl LiftProblem {
    /// Objective, constraints and their exact derivatives at `x` by the reference path (dual
    /// numbers over every direction of the generic code; several times slower than the solve's
    /// own evaluation, which must agree with it to rounding).
    pub fn reference_evaluation(&self, x: &[f64]) -> FullEvaluation {
        match self.formulation {
            Parameterisation::Reduced => self.evaluate_with_derivatives::<7>(x),
            Parameterisation::Paper => self.evaluate_with_derivatives::<11>(x),
        }
    }

    /// Local columns of grid point k: (first free number, free numbers per DOF, columns).
    fn local_columns(&self, k: usize) -> (usize, usize, Vec<usize>) {
        let row = self.grid.row(k);
        let r = row.range();
        let f_lo = self.zev.free_index(r.start);
        let f_hi = self.zev.free_index(r.end - 1);
        let count = f_hi - f_lo + 1;
        let nf = self.n_free_per_dof();
        let mut cols = Vec::with_capacity(self.n_spline_dofs() * count + 1);
        for d in 0..self.n_spline_dofs() {
            for f in f_lo..=f_hi {
                cols.push(d * nf + f);
            }
        }
        if let Some(zi) = self.z_index() {
            cols.push(zi);
        }
        (f_lo, count, cols)
    }

    /// Outputs of one grid point in a fixed order: the per-point rows, then the effort, then
    /// the hand z and y.
    fn point_outputs<T: Real>(&self, q: &[T], qd: &[T], qdd: &[T], z: T, out: &mut Vec<T>) {
        let p = self.point_quantities(q, qd, qdd, z);
        out.clear();
        out.resize(self.rows_per_point, T::from(0.0));
        self.point_rows(&p, out);
        out.push(p.effort);
        out.push(p.hand[0]);
        out.push(p.hand[1]);
    }

    /// Evaluation with exact derivatives. Each grid point is evaluated in three passes of dual
    /// numbers with M = (spline DOF) + 1 directions, seeded in q (and z), q̇ and q̈ in turn:
    /// narrow duals stay in registers, which measured ≈ 3× faster than one pass 3·nd + 1 wide.
    fn evaluate_with_derivatives<const M: usize>(&self, x: &[f64]) -> FullEvaluation {
        type D<const M: usize> = DualSVec64<M>;
        let nd = self.n_spline_dofs();
        debug_assert_eq!(M, nd + 1);
        let nder = 3 * nd + 1;
        let ctrl = self.control_points(x);
        let z = self.z_at(x);
        let n = x.len();
        let mut gradient = vec![0.0; n];
        let mut cons = Vec::with_capacity(self.n_cons);
        let mut jac = Vec::new();
        let mut effort_integral = 0.0;
        let (mut q, mut qd, mut qdd) = (vec![0.0; nd], vec![0.0; nd], vec![0.0; nd]);
        let n_out = self.rows_per_point + 3;
        // values[o] and grads[o * nder ..] of output o at the current point.
        let mut values = vec![0.0; n_out];
        let mut grads = vec![0.0; n_out * nder];
        let mut outs: Vec<D<M>> = Vec::with_capacity(n_out);
        let mut hand_rows: Vec<(usize, f64, Vec<f64>)> = Vec::with_capacity(4);
        let mut posture_vals: Vec<Option<(f64, Vec<f64>)>> = vec![None; self.posture_rows.len()];
        let mut per_point_cols: Vec<(usize, usize, Vec<usize>)> =
            Vec::with_capacity(self.n_points());
        let mut buf = Vec::new();
        let has_z = self.z_index().is_some();
        for k in 0..self.n_points() {
            self.spline_values(k, &ctrl, &mut q, &mut qd, &mut qdd);
            grads.iter_mut().for_each(|g| *g = 0.0);
            for pass in 0..3 {
                let lift = |v: &[f64], seeded: bool| -> Vec<D<M>> {
                    (0..nd)
                        .map(|j| {
                            let d = D::<M>::from(v[j]);
                            if seeded {
                                d.derivative(j)
                            } else {
                                d
                            }
                        })
                        .collect()
                };
                let dq = lift(&q, pass == 0);
                let dqd = lift(&qd, pass == 1);
                let dqdd = lift(&qdd, pass == 2);
                let dz = if has_z && pass == 0 {
                    D::<M>::from(z).derivative(nd)
                } else {
                    D::<M>::from(z)
                };
                self.point_outputs(&dq, &dqd, &dqdd, dz, &mut outs);
                for (o, v) in outs.iter().enumerate() {
                    values[o] = v.re;
                    if let Some(eps) = v.eps.0.as_ref() {
                        let g = &mut grads[o * nder..(o + 1) * nder];
                        for j in 0..nd {
                            g[pass * nd + j] = eps[j];
                        }
                        if pass == 0 {
                            g[3 * nd] = eps[nd];
                        }
                    }
                }
            }
            let cols = self.local_columns(k);
            let rpp = self.rows_per_point;
            // Objective (effort is output rpp).
            let w = self.weights[k];
            effort_integral += w * values[rpp];
            self.reference_chain(k, &cols, &grads[rpp * nder..(rpp + 1) * nder], &mut buf);
            for (c, g) in cols.2.iter().zip(&buf) {
                gradient[*c] += w * g;
            }
            for r in 0..rpp {
                cons.push(values[r]);
                self.reference_chain(k, &cols, &grads[r * nder..(r + 1) * nder], &mut buf);
                jac.extend_from_slice(&buf);
            }
            if k == 0 || k == self.n_points() - 1 {
                for o in [rpp + 1, rpp + 2] {
                    hand_rows.push((k, values[o], grads[o * nder..(o + 1) * nder].to_vec()));
                }
            }
            for (p, &(pk, j, _)) in self.posture_rows.iter().enumerate() {
                if pk == k {
                    let d = self.posture_spline_dof(j);
                    let mut g = vec![0.0; nder];
                    g[d] = 1.0;
                    posture_vals[p] = Some((q[d], g));
                }
            }
            per_point_cols.push(cols);
        }
        for (k, v, g) in &hand_rows {
            cons.push(*v);
            self.reference_chain(*k, &per_point_cols[*k], g, &mut buf);
            jac.extend_from_slice(&buf);
        }
        for (p, &(k, _, _)) in self.posture_rows.iter().enumerate() {
            let (v, g) = posture_vals[p]
                .as_ref()
                .expect("posture rows are set at their points");
            cons.push(*v);
            self.reference_chain(k, &per_point_cols[k], g, &mut buf);
            jac.extend_from_slice(&buf);
        }
        let objective = self.objective_of(effort_integral, z);
        if let Goal::MinZ = self.goal {
            for g in gradient.iter_mut() {
                *g *= MIN_Z_EFFORT_WEIGHT;
            }
            gradient[self.z_index().expect("min-z")] += 1.0;
        }
        FullEvaluation {
            objective,
            gradient,
            constraints: cons,
            jacobian: jac,
        }
    }

    /// Chain the derivatives of a per-point value w.r.t. (q, q̇, q̈) of the spline DOF and z
    /// (`grad`, length 3·nd + 1) through the basis row of grid point k to its local columns.
    fn reference_chain(
        &self,
        k: usize,
        cols: &(usize, usize, Vec<usize>),
        grad: &[f64],
        out: &mut Vec<f64>,
    ) {
        let (f_lo, count, ref c) = *cols;
        out.clear();
        out.resize(c.len(), 0.0);
        let nd = self.n_spline_dofs();
        let row = self.grid.row(k);
        for d in 0..nd {
            let (gq, gqd, gqdd) = (grad[d], grad[nd + d], grad[2 * nd + d]);
            if gq == 0.0 && gqd == 0.0 && gqdd == 0.0 {
                continue;
            }
            for (a, i) in row.range().enumerate() {
                let f = self.zev.free_index(i);
                out[d * count + (f - f_lo)] +=
                    gq * row.values[a] + gqd * row.d1[a] + gqdd * row.d2[a];
            }
        }
        if self.z_index().is_some() {
            out[nd * count] = grad[3 * nd];
        }
    }
}
