//! Basis rows precomputed on a fixed time grid: q, q̇, q̈ at grid point k are dot products of
//! the control points with row k, which is also their (constant) Jacobian.

use std::ops::Range;

use super::bspline::{dot3, BSplineBasis};
use super::SOURCE;
use crate::{Error, Real, Result};

/// A B-spline basis evaluated once at every time of a grid. Row k holds the p + 1 active basis
/// values and their 1st/2nd time derivatives at `times[k]`; evaluation never allocates.
#[derive(Debug, Clone, PartialEq)]
pub struct GridBasis {
    basis: BSplineBasis,
    times_s: Vec<f64>,
    first: Vec<usize>,
    values: Vec<f64>,
    d1: Vec<f64>,
    d2: Vec<f64>,
}

/// One grid row: the active control-point range and the basis values (1), first (1/s) and
/// second (1/s²) time derivatives for those control points, in order.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GridRow<'a> {
    /// Index of the first active control point; entry j belongs to control point `first + j`.
    pub first: usize,
    /// Basis values N_i(t_k), i in [`range`](Self::range).
    pub values: &'a [f64],
    /// dN_i/dt at t_k, 1/s.
    pub d1: &'a [f64],
    /// d²N_i/dt² at t_k, 1/s².
    pub d2: &'a [f64],
}

impl GridRow<'_> {
    /// The active control-point indices of this row (p + 1 of them).
    pub fn range(&self) -> Range<usize> {
        self.first..self.first + self.values.len()
    }
}

impl GridBasis {
    /// The cubic clamped basis with `n_ctrl ≥ 4` control points over [0, `duration_s`],
    /// evaluated at `times` (s, each within [0, T]).
    pub fn new(n_ctrl: usize, duration_s: f64, times: &[f64]) -> Result<Self> {
        Self::with_basis(BSplineBasis::cubic(n_ctrl, duration_s)?, times)
    }

    /// Any basis (e.g. another degree) evaluated at `times` (s, each finite and within [0, T]).
    pub fn with_basis(basis: BSplineBasis, times: &[f64]) -> Result<Self> {
        let t_end = basis.duration_s();
        let slack = 1e-12 * t_end;
        for (k, &t) in times.iter().enumerate() {
            if !(t.is_finite() && t >= -slack && t <= t_end + slack) {
                return Err(Error::input(
                    SOURCE,
                    format!("grid time {k}"),
                    format!("{t} s is outside the trajectory's range 0–{t_end} s"),
                ));
            }
        }
        let m = basis.degree() + 1;
        let n = times.len();
        let mut grid = Self {
            first: Vec::with_capacity(n),
            values: vec![0.0; n * m],
            d1: vec![0.0; n * m],
            d2: vec![0.0; n * m],
            times_s: times.to_vec(),
            basis,
        };
        for (k, &t) in times.iter().enumerate() {
            let rows = k * m..(k + 1) * m;
            let first = grid.basis.eval_local(
                t,
                &mut grid.values[rows.clone()],
                &mut grid.d1[rows.clone()],
                &mut grid.d2[rows],
            );
            grid.first.push(first);
        }
        Ok(grid)
    }

    /// The underlying basis.
    pub fn basis(&self) -> &BSplineBasis {
        &self.basis
    }

    /// Number of control points per DOF.
    pub fn n_ctrl(&self) -> usize {
        self.basis.n_ctrl()
    }

    /// Number of grid points.
    pub fn n_points(&self) -> usize {
        self.times_s.len()
    }

    /// The grid times, s.
    pub fn times_s(&self) -> &[f64] {
        &self.times_s
    }

    /// Row k (0 ≤ k < n_points).
    ///
    /// # Panics
    /// If `k` is out of range (a programming error).
    pub fn row(&self, k: usize) -> GridRow<'_> {
        let m = self.basis.degree() + 1;
        let rows = k * m..(k + 1) * m;
        GridRow {
            first: self.first[k],
            values: &self.values[rows.clone()],
            d1: &self.d1[rows.clone()],
            d2: &self.d2[rows],
        }
    }

    /// (q, q̇, q̈) of one DOF at grid point k from its `n_ctrl` control points (any [`Real`]
    /// scalar: dual control points carry derivatives through).
    ///
    /// # Panics
    /// If `k` is out of range or `ctrl` is shorter than n_ctrl.
    #[inline]
    pub fn eval<T: Real>(&self, k: usize, ctrl: &[T]) -> (T, T, T) {
        assert!(
            ctrl.len() >= self.n_ctrl(),
            "eval: need n_ctrl control points"
        );
        let row = self.row(k);
        dot3(&ctrl[row.range()], row.values, row.d1, row.d2)
    }

    /// (q, q̇, q̈) of every DOF at grid point k. `ctrl` is DOF-major: the control points of DOF
    /// d are `ctrl[d * n_ctrl..(d + 1) * n_ctrl]`; the number of DOF is `q.len()`.
    ///
    /// # Panics
    /// If the slice lengths disagree (`ctrl.len() != q.len() * n_ctrl`, or `qd`/`qdd` shorter
    /// than `q`).
    pub fn eval_dofs<T: Real>(
        &self,
        k: usize,
        ctrl: &[T],
        q: &mut [T],
        qd: &mut [T],
        qdd: &mut [T],
    ) {
        let n = self.n_ctrl();
        let n_dof = q.len();
        assert!(
            ctrl.len() == n_dof * n && qd.len() >= n_dof && qdd.len() >= n_dof,
            "eval_dofs: need ctrl.len() == q.len() * n_ctrl"
        );
        let row = self.row(k);
        let range = row.range();
        for d in 0..n_dof {
            let c = &ctrl[d * n..(d + 1) * n];
            let (a, b, e) = dot3(&c[range.clone()], row.values, row.d1, row.d2);
            q[d] = a;
            qd[d] = b;
            qdd[d] = e;
        }
    }
}
