//! Clamped open-uniform B-spline basis over [0, T] with exact first and second time
//! derivatives (Piegl & Tiller, The NURBS Book, algorithms A2.1 and A2.3).

use std::ops::Range;

use super::SOURCE;
use crate::{Error, Real, Result};

/// Highest supported spline degree; the evaluation scratch lives on the stack, sized by it.
pub const MAX_DEGREE: usize = 7;
const MAX_ORDER: usize = MAX_DEGREE + 1;

/// The basis functions N_{i,p}(t), i = 0..n_ctrl, of a clamped open-uniform B-spline of
/// degree p over [0, T]: knots are p+1 zeros, n_ctrl − p − 1 equally spaced interior knots and
/// p+1 copies of T. Immutable once built; evaluation never allocates.
#[derive(Debug, Clone, PartialEq)]
pub struct BSplineBasis {
    degree: usize,
    n_ctrl: usize,
    duration_s: f64,
    knots: Vec<f64>,
}

impl BSplineBasis {
    /// The cubic basis (degree 3, the paper's choice) with `n_ctrl ≥ 4` control points over
    /// [0, `duration_s`], `duration_s` > 0 in s.
    pub fn cubic(n_ctrl: usize, duration_s: f64) -> Result<Self> {
        Self::new(3, n_ctrl, duration_s)
    }

    /// A basis of `degree` (2..=[`MAX_DEGREE`]) with `n_ctrl ≥ degree + 1` control points over
    /// [0, `duration_s`] (s, finite and > 0). Degree ≥ 2 so that q̈ is not identically zero.
    pub fn new(degree: usize, n_ctrl: usize, duration_s: f64) -> Result<Self> {
        if !(2..=MAX_DEGREE).contains(&degree) {
            return Err(Error::input(
                SOURCE,
                "spline degree",
                format!("{degree} is not allowed; allowed 2–{MAX_DEGREE}"),
            ));
        }
        if n_ctrl < degree + 1 {
            return Err(Error::input(
                SOURCE,
                "number of control points",
                format!(
                    "{n_ctrl} is too few for degree {degree}; need at least {}",
                    degree + 1
                ),
            ));
        }
        if !(duration_s.is_finite() && duration_s > 0.0) {
            return Err(Error::input(
                SOURCE,
                "duration_s",
                format!("{duration_s} s is not allowed; the duration must be finite and > 0 s"),
            ));
        }
        let n_spans = n_ctrl - degree;
        let mut knots = Vec::with_capacity(n_ctrl + degree + 1);
        knots.extend(std::iter::repeat_n(0.0, degree + 1));
        knots.extend((1..n_spans).map(|j| duration_s * j as f64 / n_spans as f64));
        knots.extend(std::iter::repeat_n(duration_s, degree + 1));
        Ok(Self {
            degree,
            n_ctrl,
            duration_s,
            knots,
        })
    }

    /// Spline degree p (3 = cubic).
    pub fn degree(&self) -> usize {
        self.degree
    }

    /// Number of control points (= number of basis functions).
    pub fn n_ctrl(&self) -> usize {
        self.n_ctrl
    }

    /// Duration T of the trajectory, s.
    pub fn duration_s(&self) -> f64 {
        self.duration_s
    }

    /// The full knot vector (n_ctrl + p + 1 entries, s).
    pub fn knots(&self) -> &[f64] {
        &self.knots
    }

    /// Index i (p ≤ i ≤ n_ctrl − 1) of the knot span [u_i, u_{i+1}) that holds `t_s`;
    /// t = T belongs to the last span. `t_s` is clamped to [0, T] first.
    pub fn span(&self, t_s: f64) -> usize {
        let t = self.clamp_time(t_s);
        let (lo, hi) = (self.degree, self.n_ctrl - 1);
        // Largest i in [lo, hi] with knots[i] <= t (knots[lo] = 0 <= t always).
        let mut a = lo;
        let mut b = hi;
        while a < b {
            let mid = (a + b).div_ceil(2);
            if self.knots[mid] <= t {
                a = mid;
            } else {
                b = mid - 1;
            }
        }
        a
    }

    /// The control-point indices whose basis functions may be nonzero at `t_s`
    /// (p + 1 consecutive indices).
    pub fn active_range(&self, t_s: f64) -> Range<usize> {
        let span = self.span(t_s);
        span - self.degree..span + 1
    }

    /// Basis values and their 1st and 2nd time derivatives (1/s, 1/s²) of the p + 1 active
    /// functions at `t_s` (clamped to [0, T]), written to the first p + 1 entries of the three
    /// slices (each at least p + 1 long). Returns the first active control-point index: entry j
    /// belongs to control point `first + j`.
    ///
    /// # Panics
    /// If a slice is shorter than p + 1 (a programming error, not user input).
    pub fn eval_local(
        &self,
        t_s: f64,
        values: &mut [f64],
        d1: &mut [f64],
        d2: &mut [f64],
    ) -> usize {
        let p = self.degree;
        assert!(
            values.len() > p && d1.len() > p && d2.len() > p,
            "eval_local: slices must hold degree + 1 = {} entries",
            p + 1
        );
        let t = self.clamp_time(t_s);
        let span = self.span(t);
        let u = &self.knots;

        // A2.3: ndu holds basis functions (upper triangle) and knot differences (lower).
        let mut ndu = [[0.0_f64; MAX_ORDER]; MAX_ORDER];
        let mut left = [0.0_f64; MAX_ORDER];
        let mut right = [0.0_f64; MAX_ORDER];
        ndu[0][0] = 1.0;
        for j in 1..=p {
            left[j] = t - u[span + 1 - j];
            right[j] = u[span + j] - t;
            let mut saved = 0.0;
            for r in 0..j {
                ndu[j][r] = right[r + 1] + left[j - r];
                let temp = ndu[r][j - 1] / ndu[j][r];
                ndu[r][j] = saved + right[r + 1] * temp;
                saved = left[j - r] * temp;
            }
            ndu[j][j] = saved;
        }
        for j in 0..=p {
            values[j] = ndu[j][p];
        }

        // Derivatives of order 1 and 2 (p >= 2, so both are covered by the general loop).
        const N_DERIV: usize = 2;
        let mut ders = [[0.0_f64; MAX_ORDER]; N_DERIV + 1];
        let mut a = [[0.0_f64; MAX_ORDER]; 2];
        for r in 0..=p {
            let (mut s1, mut s2) = (0usize, 1usize);
            a[0][0] = 1.0;
            for k in 1..=N_DERIV {
                let mut d = 0.0;
                let rk = r as isize - k as isize;
                let pk = p - k;
                if rk >= 0 {
                    let rk = rk as usize;
                    a[s2][0] = a[s1][0] / ndu[pk + 1][rk];
                    d = a[s2][0] * ndu[rk][pk];
                }
                let j1: usize = if rk >= -1 { 1 } else { (-rk) as usize };
                let j2: usize = if r as isize - 1 <= pk as isize {
                    k - 1
                } else {
                    p - r
                };
                for j in j1..=j2 {
                    let idx = (rk + j as isize) as usize;
                    a[s2][j] = (a[s1][j] - a[s1][j - 1]) / ndu[pk + 1][idx];
                    d += a[s2][j] * ndu[idx][pk];
                }
                if r <= pk {
                    a[s2][k] = -a[s1][k - 1] / ndu[pk + 1][r];
                    d += a[s2][k] * ndu[r][pk];
                }
                ders[k][r] = d;
                std::mem::swap(&mut s1, &mut s2);
            }
        }
        let p_f = p as f64;
        for j in 0..=p {
            d1[j] = ders[1][j] * p_f;
            d2[j] = ders[2][j] * p_f * (p_f - 1.0);
        }
        span - p
    }

    /// Like [`eval_local`](Self::eval_local) but into full-length slices (each at least
    /// n_ctrl long): entries outside the returned active range are set to zero.
    ///
    /// # Panics
    /// If a slice is shorter than n_ctrl (a programming error).
    pub fn eval(
        &self,
        t_s: f64,
        values: &mut [f64],
        d1: &mut [f64],
        d2: &mut [f64],
    ) -> Range<usize> {
        let n = self.n_ctrl;
        assert!(
            values.len() >= n && d1.len() >= n && d2.len() >= n,
            "eval: slices must hold n_ctrl = {n} entries"
        );
        let mut v = [0.0; MAX_ORDER];
        let mut g1 = [0.0; MAX_ORDER];
        let mut g2 = [0.0; MAX_ORDER];
        let first = self.eval_local(t_s, &mut v, &mut g1, &mut g2);
        values[..n].fill(0.0);
        d1[..n].fill(0.0);
        d2[..n].fill(0.0);
        let m = self.degree + 1;
        values[first..first + m].copy_from_slice(&v[..m]);
        d1[first..first + m].copy_from_slice(&g1[..m]);
        d2[first..first + m].copy_from_slice(&g2[..m]);
        first..first + m
    }

    fn clamp_time(&self, t_s: f64) -> f64 {
        t_s.clamp(0.0, self.duration_s)
    }
}

/// One trajectory q(t): a basis and its control points (rad or m, the DOF's unit). A
/// convenience for evaluating single profiles; optimisation code uses [`super::GridBasis`].
#[derive(Debug, Clone, PartialEq)]
pub struct BSpline {
    basis: BSplineBasis,
    ctrl: Vec<f64>,
}

impl BSpline {
    /// A trajectory from a basis and `ctrl.len() == basis.n_ctrl()` control points.
    pub fn new(basis: BSplineBasis, ctrl: Vec<f64>) -> Result<Self> {
        if ctrl.len() != basis.n_ctrl() {
            return Err(Error::input(
                SOURCE,
                "control points",
                format!(
                    "{} given; the basis needs exactly {}",
                    ctrl.len(),
                    basis.n_ctrl()
                ),
            ));
        }
        Ok(Self { basis, ctrl })
    }

    /// The basis.
    pub fn basis(&self) -> &BSplineBasis {
        &self.basis
    }

    /// The control points.
    pub fn ctrl(&self) -> &[f64] {
        &self.ctrl
    }

    /// (q, q̇, q̈) at `t_s` (clamped to [0, T]); units: the DOF's unit, per s, per s².
    pub fn eval(&self, t_s: f64) -> (f64, f64, f64) {
        eval_with(&self.basis, t_s, &self.ctrl)
    }
}

/// (q, q̇, q̈) at `t_s` for control points of any [`Real`] scalar (dual numbers give derivatives
/// with respect to the control points).
pub(crate) fn eval_with<T: Real>(basis: &BSplineBasis, t_s: f64, ctrl: &[T]) -> (T, T, T) {
    let mut v = [0.0; MAX_ORDER];
    let mut g1 = [0.0; MAX_ORDER];
    let mut g2 = [0.0; MAX_ORDER];
    let first = basis.eval_local(t_s, &mut v, &mut g1, &mut g2);
    dot3(&ctrl[first..first + basis.degree() + 1], &v, &g1, &g2)
}

/// Σ c_j (v_j, g1_j, g2_j) over the length of `c`.
#[inline]
pub(crate) fn dot3<T: Real>(c: &[T], v: &[f64], g1: &[f64], g2: &[f64]) -> (T, T, T) {
    let zero = T::from(0.0);
    let (mut q, mut qd, mut qdd) = (zero, zero, zero);
    for (j, &cj) in c.iter().enumerate() {
        q += cj * v[j];
        qd += cj * g1[j];
        qdd += cj * g2[j];
    }
    (q, qd, qdd)
}
