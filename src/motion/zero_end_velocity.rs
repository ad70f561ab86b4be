//! Reduced parameterisation with q̇(0) = q̇(T) = 0 built in: P₀ = P₁ and P_{n−2} = P_{n−1}.

use super::SOURCE;
use crate::{Error, Real, Result};

/// Maps n_ctrl − 2 free numbers per DOF to n_ctrl control points with P₀ = P₁ (so q̇(0) = 0)
/// and P_{n−2} = P_{n−1} (so q̇(T) = 0), for a clamped spline of any degree. With 5 control
/// points the free numbers are (start, interior, end) = (q(0), P₂, q(T)).
///
/// The map is linear with a 0/1 matrix: control point i copies free number
/// [`free_index`](Self::free_index)(i). [`fold`](Self::fold) applies its transpose, which turns
/// a gradient (or a basis row) over control points into one over free numbers.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ZeroEndVelocity {
    n_ctrl: usize,
}

impl ZeroEndVelocity {
    /// The map for `n_ctrl ≥ 4` control points per DOF.
    pub fn new(n_ctrl: usize) -> Result<Self> {
        if n_ctrl < 4 {
            return Err(Error::input(
                SOURCE,
                "number of control points",
                format!("{n_ctrl} is too few for zero end velocities; need at least 4"),
            ));
        }
        Ok(Self { n_ctrl })
    }

    /// Control points per DOF.
    pub fn n_ctrl(&self) -> usize {
        self.n_ctrl
    }

    /// Free numbers per DOF (n_ctrl − 2).
    pub fn n_free(&self) -> usize {
        self.n_ctrl - 2
    }

    /// The free number control point `ctrl_index` copies: 0 for P₀ and P₁, i − 1 for the
    /// interior, n_free − 1 for the last two.
    pub fn free_index(&self, ctrl_index: usize) -> usize {
        ctrl_index.saturating_sub(1).min(self.n_free() - 1)
    }

    /// Full control points of one DOF from its free numbers.
    ///
    /// # Panics
    /// If `free.len() != n_free` or `ctrl.len() != n_ctrl`.
    pub fn expand<T: Copy>(&self, free: &[T], ctrl: &mut [T]) {
        assert!(free.len() == self.n_free() && ctrl.len() == self.n_ctrl);
        for (i, c) in ctrl.iter_mut().enumerate() {
            *c = free[self.free_index(i)];
        }
    }

    /// Free numbers of one DOF read from full control points (P₁ and P_{n−2} are taken as
    /// they are; the caller is responsible for P₀ = P₁ and P_{n−2} = P_{n−1}).
    ///
    /// # Panics
    /// If `free.len() != n_free` or `ctrl.len() != n_ctrl`.
    pub fn reduce<T: Copy>(&self, ctrl: &[T], free: &mut [T]) {
        assert!(free.len() == self.n_free() && ctrl.len() == self.n_ctrl);
        free.copy_from_slice(&ctrl[1..self.n_ctrl - 1]);
    }

    /// The transpose of [`expand`](Self::expand): `free[j] = Σ ctrl[i]` over the control
    /// points i that copy free number j. Use it for gradients and basis rows.
    ///
    /// # Panics
    /// If `free.len() != n_free` or `ctrl.len() != n_ctrl`.
    pub fn fold<T: Real>(&self, ctrl: &[T], free: &mut [T]) {
        assert!(free.len() == self.n_free() && ctrl.len() == self.n_ctrl);
        free.fill(T::from(0.0));
        for (i, &c) in ctrl.iter().enumerate() {
            free[self.free_index(i)] += c;
        }
    }

    /// [`expand`](Self::expand) for several DOF stored DOF-major (`free.len() = n_dof · n_free`,
    /// `ctrl.len() = n_dof · n_ctrl`).
    ///
    /// # Panics
    /// If the lengths do not describe the same number of DOF.
    pub fn expand_dofs<T: Copy>(&self, free: &[T], ctrl: &mut [T]) {
        let (nf, nc) = (self.n_free(), self.n_ctrl);
        assert!(free.len().is_multiple_of(nf) && ctrl.len() == free.len() / nf * nc);
        for (f, c) in free.chunks_exact(nf).zip(ctrl.chunks_exact_mut(nc)) {
            self.expand(f, c);
        }
    }
}
