//! Small reference problems with known answers, used by the solver tests and benchmarks and as
//! worked examples of implementing [`Nlp`].

// Each test crate that includes this uses some of the problems only.
#![allow(dead_code)]

use dynlift::motion::{quadrature_weights, uniform_grid, GridBasis};
use dynlift::solver::{Nlp, Request};

/// Hock–Schittkowski problem 71: minimise x₀x₃(x₀+x₁+x₂) + x₂ subject to x₀x₁x₂x₃ ≥ 25,
/// Σx² = 40, 1 ≤ x ≤ 5. Optimum f* = 17.0140173 at x* ≈ (1, 4.7430, 3.8211, 1.3794) from the
/// standard start (1, 5, 5, 1).
#[derive(Debug, Clone, Default)]
pub struct Hs071;

impl Hs071 {
    /// The known optimal objective.
    pub const OPTIMUM: f64 = 17.014_017_3;
    /// The known optimal point (4 decimals).
    pub const X_STAR: [f64; 4] = [1.0, 4.742_999_6, 3.821_149_9, 1.379_408_3];
    /// The standard start point.
    pub const START: [f64; 4] = [1.0, 5.0, 5.0, 1.0];
}

impl Nlp for Hs071 {
    fn n_vars(&self) -> usize {
        4
    }
    fn n_cons(&self) -> usize {
        2
    }
    fn var_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        lower.fill(1.0);
        upper.fill(5.0);
    }
    fn con_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        lower.copy_from_slice(&[25.0, 40.0]);
        upper.copy_from_slice(&[f64::INFINITY, 40.0]);
    }
    fn objective(&mut self, x: &[f64]) -> f64 {
        x[0] * x[3] * (x[0] + x[1] + x[2]) + x[2]
    }
    fn gradient(&mut self, x: &[f64], g: &mut [f64]) {
        g[0] = x[3] * (2.0 * x[0] + x[1] + x[2]);
        g[1] = x[0] * x[3];
        g[2] = x[0] * x[3] + 1.0;
        g[3] = x[0] * (x[0] + x[1] + x[2]);
    }
    fn constraints(&mut self, x: &[f64], c: &mut [f64]) {
        c[0] = x[0] * x[1] * x[2] * x[3];
        c[1] = x.iter().map(|v| v * v).sum();
    }
    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        (0..2).flat_map(|r| (0..4).map(move |c| (r, c))).collect()
    }
    fn jacobian_values(&mut self, x: &[f64], v: &mut [f64]) {
        v[0] = x[1] * x[2] * x[3];
        v[1] = x[0] * x[2] * x[3];
        v[2] = x[0] * x[1] * x[3];
        v[3] = x[0] * x[1] * x[2];
        for j in 0..4 {
            v[4 + j] = 2.0 * x[j];
        }
    }
}

/// Rosenbrock's function (1 − x)² + 100(y − x²)² on the box [−1.5, 1.5] × [−0.5, 2.5] inside
/// the unit disk x² + y² ≤ 1. The constraint is active at the optimum.
#[derive(Debug, Clone, Default)]
pub struct DiskRosenbrock;

impl DiskRosenbrock {
    /// The classical start point (outside the disk).
    pub const START: [f64; 2] = [-1.2, 1.0];
    /// The optimum (published to 4 decimals: (0.7864, 0.6177), f = 0.04567).
    pub const X_STAR: [f64; 2] = [0.786_415_1, 0.617_698_3];
}

impl Nlp for DiskRosenbrock {
    fn n_vars(&self) -> usize {
        2
    }
    fn n_cons(&self) -> usize {
        1
    }
    fn var_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        lower.copy_from_slice(&[-1.5, -0.5]);
        upper.copy_from_slice(&[1.5, 2.5]);
    }
    fn con_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        lower[0] = f64::NEG_INFINITY;
        upper[0] = 1.0;
    }
    fn objective(&mut self, x: &[f64]) -> f64 {
        (1.0 - x[0]).powi(2) + 100.0 * (x[1] - x[0] * x[0]).powi(2)
    }
    fn gradient(&mut self, x: &[f64], g: &mut [f64]) {
        let r = x[1] - x[0] * x[0];
        g[0] = -2.0 * (1.0 - x[0]) - 400.0 * x[0] * r;
        g[1] = 200.0 * r;
    }
    fn constraints(&mut self, x: &[f64], c: &mut [f64]) {
        c[0] = x[0] * x[0] + x[1] * x[1];
    }
    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        vec![(0, 0), (0, 1)]
    }
    fn jacobian_values(&mut self, x: &[f64], v: &mut [f64]) {
        v[0] = 2.0 * x[0];
        v[1] = 2.0 * x[1];
    }
}

/// Minimise x + y on the circle x² + y² = 2 (an equality). The KKT point is x = y = −1 with
/// f = −2 and multiplier λ = 1/2 (∇f + λ∇c = 0).
#[derive(Debug, Clone, Default)]
pub struct CircleLinear;

impl CircleLinear {
    /// Start point.
    pub const START: [f64; 2] = [-0.5, -1.5];
    /// The KKT point.
    pub const X_STAR: [f64; 2] = [-1.0, -1.0];
    /// Its multiplier in our convention.
    pub const LAMBDA: f64 = 0.5;
}

impl Nlp for CircleLinear {
    fn n_vars(&self) -> usize {
        2
    }
    fn n_cons(&self) -> usize {
        1
    }
    fn var_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        lower.fill(f64::NEG_INFINITY);
        upper.fill(f64::INFINITY);
    }
    fn con_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        lower[0] = 2.0;
        upper[0] = 2.0;
    }
    fn objective(&mut self, x: &[f64]) -> f64 {
        x[0] + x[1]
    }
    fn gradient(&mut self, _x: &[f64], g: &mut [f64]) {
        g.fill(1.0);
    }
    fn constraints(&mut self, x: &[f64], c: &mut [f64]) {
        c[0] = x[0] * x[0] + x[1] * x[1];
    }
    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        vec![(0, 0), (0, 1)]
    }
    fn jacobian_values(&mut self, x: &[f64], v: &mut [f64]) {
        v[0] = 2.0 * x[0];
        v[1] = 2.0 * x[1];
    }
}

/// Minimise x² + 2y² + 3z² subject to x + y + z = 1: KKT point (6, 3, 2)/11, λ = −12/11,
/// f = 6/11.
#[derive(Debug, Clone, Default)]
pub struct WeightedNorm;

impl WeightedNorm {
    /// The KKT point.
    pub const X_STAR: [f64; 3] = [6.0 / 11.0, 3.0 / 11.0, 2.0 / 11.0];
    /// Its multiplier in our convention.
    pub const LAMBDA: f64 = -12.0 / 11.0;
}

impl Nlp for WeightedNorm {
    fn n_vars(&self) -> usize {
        3
    }
    fn n_cons(&self) -> usize {
        1
    }
    fn var_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        lower.fill(-10.0);
        upper.fill(10.0);
    }
    fn con_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        lower[0] = 1.0;
        upper[0] = 1.0;
    }
    fn objective(&mut self, x: &[f64]) -> f64 {
        x[0] * x[0] + 2.0 * x[1] * x[1] + 3.0 * x[2] * x[2]
    }
    fn gradient(&mut self, x: &[f64], g: &mut [f64]) {
        g[0] = 2.0 * x[0];
        g[1] = 4.0 * x[1];
        g[2] = 6.0 * x[2];
    }
    fn constraints(&mut self, x: &[f64], c: &mut [f64]) {
        c[0] = x[0] + x[1] + x[2];
    }
    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        vec![(0, 2), (0, 0), (0, 1)] // deliberately unsorted
    }
    fn jacobian_values(&mut self, _x: &[f64], v: &mut [f64]) {
        v.fill(1.0);
    }
}

/// Clearly infeasible: minimise x² + y² with x² + y² ≤ 1 and x + y ≥ 3 on [−5, 5]² (on the
/// unit disk x + y ≤ √2).
#[derive(Debug, Clone, Default)]
pub struct Infeasible;

impl Infeasible {
    /// Start point.
    pub const START: [f64; 2] = [2.0, 2.0];
}

impl Nlp for Infeasible {
    fn n_vars(&self) -> usize {
        2
    }
    fn n_cons(&self) -> usize {
        2
    }
    fn var_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        lower.fill(-5.0);
        upper.fill(5.0);
    }
    fn con_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        lower.copy_from_slice(&[f64::NEG_INFINITY, 3.0]);
        upper.copy_from_slice(&[1.0, f64::INFINITY]);
    }
    fn objective(&mut self, x: &[f64]) -> f64 {
        x[0] * x[0] + x[1] * x[1]
    }
    fn gradient(&mut self, x: &[f64], g: &mut [f64]) {
        g[0] = 2.0 * x[0];
        g[1] = 2.0 * x[1];
    }
    fn constraints(&mut self, x: &[f64], c: &mut [f64]) {
        c[0] = x[0] * x[0] + x[1] * x[1];
        c[1] = x[0] + x[1];
    }
    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        vec![(0, 0), (0, 1), (1, 0), (1, 1)]
    }
    fn jacobian_values(&mut self, x: &[f64], v: &mut [f64]) {
        v.copy_from_slice(&[2.0 * x[0], 2.0 * x[1], 1.0, 1.0]);
    }
}

/// A problem of the lifting formulation's shape: 10 DOF × 5 cubic B-spline control points
/// (50 variables, bounds ±2) on a 50-point grid over [0, 1] s. The objective is the Simpson
/// integral of Σ_d (q_d − r_d)² + ρ q̈_d² for smooth references r_d(t) that leave the feasible
/// region; the constraints are 500 sparse inequalities q_d(t_k) + 0.3 sin q_{d+1}(t_k) ≤ 0.6
/// (8 nonzeros each, active over parts of the motion), 3 linear equalities q_d(0) = r_d(0)
/// (d = 0, 1, 2) and one nonlinear equality q₀(T) + 0.2 q₁(T)³ = 0.3.
///
/// It overrides [`Nlp::evaluate_all`] to evaluate q, q̈ once per call, as the lifting problem
/// shares its dynamics.
#[derive(Debug, Clone)]
pub struct TrackingProblem {
    grid: GridBasis,
    weights: Vec<f64>,
    reference: Vec<f64>,
    /// Scratch: q and q̈ per (k, d), k-major.
    q: Vec<f64>,
    qdd: Vec<f64>,
}

impl TrackingProblem {
    /// Number of DOF.
    pub const N_DOF: usize = 10;
    /// Control points per DOF.
    pub const N_CTRL: usize = 5;
    /// Grid points.
    pub const N_POINTS: usize = 50;
    const RHO: f64 = 1e-3;
    const UPPER: f64 = 0.6;
    const COUPLING: f64 = 0.3;
    const N_LINEAR_EQ: usize = 3;

    /// The problem with its fixed data.
    pub fn new() -> Self {
        let t_end = 1.0;
        let times = uniform_grid(Self::N_POINTS, t_end).expect("valid grid");
        let grid = GridBasis::new(Self::N_CTRL, t_end, &times).expect("valid basis");
        let weights = quadrature_weights(Self::N_POINTS, t_end).expect("valid grid");
        let mut reference = vec![0.0; Self::N_POINTS * Self::N_DOF];
        for (k, &t) in times.iter().enumerate() {
            for d in 0..Self::N_DOF {
                let a = 0.8 + 0.05 * d as f64;
                let w = std::f64::consts::PI * (1 + d % 3) as f64;
                reference[k * Self::N_DOF + d] = a * (w * t).sin() + 0.1 * d as f64 - 0.3;
            }
        }
        Self {
            grid,
            weights,
            reference,
            q: vec![0.0; Self::N_POINTS * Self::N_DOF],
            qdd: vec![0.0; Self::N_POINTS * Self::N_DOF],
        }
    }

    /// A start point: every control point 0.1.
    pub fn start(&self) -> Vec<f64> {
        vec![0.1; Self::N_DOF * Self::N_CTRL]
    }

    fn n_ineq(&self) -> usize {
        Self::N_POINTS * Self::N_DOF
    }

    fn fill_q(&mut self, x: &[f64]) {
        let n = Self::N_CTRL;
        for k in 0..Self::N_POINTS {
            for d in 0..Self::N_DOF {
                let (q, _, qdd) = self.grid.eval(k, &x[d * n..(d + 1) * n]);
                self.q[k * Self::N_DOF + d] = q;
                self.qdd[k * Self::N_DOF + d] = qdd;
            }
        }
    }

    fn end_values(&self, x: &[f64]) -> (f64, f64) {
        let n = Self::N_CTRL;
        // Clamped: q_d(T) is the last control point.
        (x[n - 1], x[2 * n - 1])
    }
}

impl Default for TrackingProblem {
    fn default() -> Self {
        Self::new()
    }
}

impl Nlp for TrackingProblem {
    fn n_vars(&self) -> usize {
        Self::N_DOF * Self::N_CTRL
    }
    fn n_cons(&self) -> usize {
        self.n_ineq() + Self::N_LINEAR_EQ + 1
    }
    fn var_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        lower.fill(-2.0);
        upper.fill(2.0);
    }
    fn con_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        let ni = self.n_ineq();
        lower[..ni].fill(f64::NEG_INFINITY);
        upper[..ni].fill(Self::UPPER);
        for d in 0..Self::N_LINEAR_EQ {
            let r0 = self.reference[d];
            lower[ni + d] = r0;
            upper[ni + d] = r0;
        }
        lower[ni + Self::N_LINEAR_EQ] = 0.3;
        upper[ni + Self::N_LINEAR_EQ] = 0.3;
    }
    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        let n = Self::N_CTRL;
        let mut s = Vec::new();
        for k in 0..Self::N_POINTS {
            let range = self.grid.row(k).range();
            for d in 0..Self::N_DOF {
                let row = k * Self::N_DOF + d;
                let e = (d + 1) % Self::N_DOF;
                s.extend(range.clone().map(|i| (row, d * n + i)));
                s.extend(range.clone().map(|i| (row, e * n + i)));
            }
        }
        let ni = self.n_ineq();
        for d in 0..Self::N_LINEAR_EQ {
            s.push((ni + d, d * n));
        }
        s.push((ni + Self::N_LINEAR_EQ, n - 1));
        s.push((ni + Self::N_LINEAR_EQ, 2 * n - 1));
        s
    }
    // The single methods (objective, …) are the trait's defaults through this.
    fn evaluate_all(&mut self, x: &[f64], request: Request<'_>) {
        self.fill_q(x);
        let (nd, n) = (Self::N_DOF, Self::N_CTRL);
        if let Some(f) = request.objective {
            let mut sum = 0.0;
            for k in 0..Self::N_POINTS {
                let mut s = 0.0;
                for d in 0..nd {
                    let i = k * nd + d;
                    s += (self.q[i] - self.reference[i]).powi(2) + Self::RHO * self.qdd[i].powi(2);
                }
                sum += self.weights[k] * s;
            }
            *f = sum;
        }
        if let Some(g) = request.gradient {
            g.fill(0.0);
            for k in 0..Self::N_POINTS {
                let row = self.grid.row(k);
                for d in 0..nd {
                    let i = k * nd + d;
                    let a = 2.0 * self.weights[k] * (self.q[i] - self.reference[i]);
                    let b = 2.0 * self.weights[k] * Self::RHO * self.qdd[i];
                    for (j, c) in row.range().enumerate() {
                        g[d * n + c] += a * row.values[j] + b * row.d2[j];
                    }
                }
            }
        }
        let ni = self.n_ineq();
        if let Some(c) = request.constraints {
            for k in 0..Self::N_POINTS {
                for d in 0..nd {
                    let e = (d + 1) % nd;
                    c[k * nd + d] = self.q[k * nd + d] + Self::COUPLING * self.q[k * nd + e].sin();
                }
            }
            for d in 0..Self::N_LINEAR_EQ {
                c[ni + d] = x[d * n];
            }
            let (q0, q1) = self.end_values(x);
            c[ni + Self::N_LINEAR_EQ] = q0 + 0.2 * q1.powi(3);
        }
        if let Some(v) = request.jacobian_values {
            let mut p = 0;
            for k in 0..Self::N_POINTS {
                let row = self.grid.row(k);
                for d in 0..nd {
                    let e = (d + 1) % nd;
                    let slope = Self::COUPLING * self.q[k * nd + e].cos();
                    for &b in row.values {
                        v[p] = b;
                        p += 1;
                    }
                    for &b in row.values {
                        v[p] = slope * b;
                        p += 1;
                    }
                }
            }
            for _ in 0..Self::N_LINEAR_EQ {
                v[p] = 1.0;
                p += 1;
            }
            let (_, q1) = self.end_values(x);
            v[p] = 1.0;
            v[p + 1] = 0.6 * q1 * q1;
        }
    }
}
