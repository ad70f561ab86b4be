//! Backend [`Backend::Sqp`](super::Backend::Sqp): our own dense SQP, sized for the lifting
//! problems (tens of variables, hundreds of constraint rows).
//!
//! - Damped BFGS (Powell): B starts at `sqp_initial_hessian_scale`·I, or at a caller's
//!   [`WarmStart::hessian`] (e.g. the final B of a solve of the same variables); when
//!   sᵀy < 0.2·sᵀBs, y is blended with Bs until the curvature is 0.2·sᵀBs. A failed update
//!   resets B to the scaled identity (at most [`MAX_HESSIAN_RESETS`] times).
//! - Structured quasi-Newton (`sqp_gauss_newton`, default on) when the problem gives an
//!   objective-Hessian approximation G ([`Nlp::objective_hessian_approximation`], the
//!   effort's Gauss–Newton matrix): B = G(x) + A, A₀ = [`STRUCTURED_DIAGONAL`]·I. At each
//!   accepted step B is first rebuilt as G(x⁺) + A, then given the damped BFGS update with the
//!   usual secant pair, and A = B⁺ − G(x⁺) carries the rest (the constraints' curvature). An
//!   indefinite G(x⁺) + A, a failed update or a non-descent step restarts A (not counted
//!   against the BFGS resets); after [`MAX_HESSIAN_RESETS`] such restarts the solve goes on
//!   with plain BFGS. On the study's effort solves this takes a third fewer iterations.
//! - Step QP: [`DenseQp`], Goldfarb–Idnani on the Cholesky factor of B, warm-started with the
//!   previous step's active rows, with row screening. The variable bounds are hard rows; in
//!   elastic mode (default) every constraint row is ℓ1-elastic with weight γ, so the QP is
//!   always feasible. γ starts at `sqp_elastic_weight`·max(1, ‖∇f(x₀)‖∞) (10³ by default) and
//!   rises ×10 (at most [`MAX_ELASTIC_INCREASES`] times) whenever x is stationary for
//!   f + γ·violation with rows still violated; after the last rise that ends the solve as
//!   locally infeasible.
//! - ℓ1 merit f + Σ μ_i·violation_i with μ_i ≥ 1.1·|λ_i| (Powell's smoothing, μ_i = γ on the rows
//!   the elastic QP leaves violated), Armijo backtracking (factor ½, at most 25 halvings); a
//!   point where f or c is not finite halves the step. Where the last line search accepted its
//!   first trial, the next first trial asks for the derivatives with its values in one call
//!   (`sqp_trial_derivatives`, [`Request::trial`](super::Request::trial)); accepted, the
//!   point needs no second evaluation (the iterates are the same bit for bit).
//! - Convergence (at x_k, with the step QP's multipliers): largest bound violation ≤
//!   `constraint_tolerance`, ‖∇f + Jᵀλ + ν‖∞ ≤ `tolerance`, complementarity
//!   max |λ_i|·|c_i − bound| ≤ `tolerance`.
//!
//! The problem's structure and bounds are validated once (in [`super::ProblemData`]); inside
//! the iterations nothing is validated or allocated. The same semantics as the sqp-craft
//! backend (status words, multiplier signs, caps); see `docs/SOLVERS.md`.

use std::time::Instant;

use super::dense_qp::{row_values, DenseQp, QpData, QpOutcome};
use super::evaluator::{all_finite, EvaluationBuffers, Evaluator};
use super::{BackendResult, Nlp, ProblemData, SolveStatus, SolverSettings, WarmStart};

/// Powell's penalty margin: μ_i ≥ 1.1·|λ_i|.
const PENALTY_MARGIN: f64 = 1.1;
/// Armijo's sufficient-decrease fraction.
const ARMIJO: f64 = 1e-4;
/// Step halvings per line search.
const MAX_BACKTRACKS: usize = 25;
/// Active-set changes allowed per step QP, per row and variable: the cap is
/// `QP_CHANGES_PER_ROW · (rows + n)`. Counted 2026-12-16 over every step QP of `dynlift
/// percentile` on the 19 study and 200 random tasks (165 283 QPs that ended optimal): median 8
/// changes, 99.99th percentile 1 211, the most 2 785 (random-049, 1 895 rows: 1.47 per row), so
/// 3 per row leaves twice the most ever needed. The cap was 50 per row (85 800 changes at
/// 1 697 rows): one QP of random-106's `free` certification start wandered that far in 2.7–3.4 s
/// and ended at the cap all the same (`qp_failure`, where the SQP stops at its current point
/// whatever the cap), the certified search's worst task; the cycle test catches the other 17
/// QPs that ended at the cap, after 71–265 changes.
const QP_CHANGES_PER_ROW: usize = 3;
/// Hessian resets allowed (failed updates, non-descent retries, indefinite B).
pub(crate) const MAX_HESSIAN_RESETS: usize = 3;
/// Elastic-weight rises before an infeasible stationary point ends the solve.
pub(crate) const MAX_ELASTIC_INCREASES: usize = 6;
/// Structured mode: A starts (and restarts) at this times the identity in B = G + A. On the
/// study's effort solves at z = 2.5, 0.1 reached the plain-BFGS optima on all 19 tasks in
/// 35 % fewer iterations; 0.01–0.03 took fewer still but ended in a worse local optimum on
/// two tasks (BENCHMARKS.md).
const STRUCTURED_DIAGONAL: f64 = 0.1;
/// Consecutive steps taken with a non-positive predicted decrease at rounding level.
const MAX_NOISE_STEPS: usize = 3;

/// How our SQP ended (its own word is [`Stop::as_str`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Stop {
    Converged,
    LocallyInfeasible,
    LinearInfeasible,
    IterationLimit,
    EvaluationLimit,
    TimeLimit,
    Stalled,
    NoDescent,
    LineSearchFailure,
    NumericalFailure,
    QpFailure,
    UndefinedStart,
}

impl Stop {
    fn as_str(self) -> &'static str {
        match self {
            Stop::Converged => "converged",
            Stop::LocallyInfeasible => "locally_infeasible",
            Stop::LinearInfeasible => "linear_infeasible",
            Stop::IterationLimit => "iteration_limit",
            Stop::EvaluationLimit => "evaluation_limit",
            Stop::TimeLimit => "time_limit",
            Stop::Stalled => "stalled",
            Stop::NoDescent => "no_descent",
            Stop::LineSearchFailure => "line_search_failure",
            Stop::NumericalFailure => "numerical_failure",
            Stop::QpFailure => "qp_failure",
            Stop::UndefinedStart => "undefined_start",
        }
    }

    /// Our status. As for sqp-craft: a stall after at least three elastic-weight rises at a
    /// point that still violates a row counts as local infeasibility.
    fn status(self, elastic_increases: usize, infeasible_point: bool) -> SolveStatus {
        match self {
            Stop::Stalled | Stop::NoDescent | Stop::LineSearchFailure
                if elastic_increases >= 3 && infeasible_point =>
            {
                SolveStatus::LocallyInfeasible
            }
            Stop::Converged => SolveStatus::Converged,
            Stop::LocallyInfeasible | Stop::LinearInfeasible => SolveStatus::LocallyInfeasible,
            Stop::IterationLimit | Stop::EvaluationLimit => SolveStatus::MaxIterations,
            Stop::TimeLimit => SolveStatus::MaxTime,
            other => SolveStatus::Failed(format!("sqp {}", other.as_str())),
        }
    }
}

/// How many Jacobian structures a [`Workspace`] keeps prepared. A thread's solves alternate
/// among a few structures (the certified search's starts and posture predictions, a refined
/// problem's extra rows): on the study (`percentile --no-per-joint`, `RAYON_NUM_THREADS=1`,
/// i.e. the main thread and one worker) one slot built an index 167 times in 523 solves, four
/// slots 130 times. A slot holds the structure's runs (24 bytes each; the lifting problems'
/// Jacobians are dense and row-major, one run), the entry-by-entry index only for a structure
/// with duplicate entries (8 bytes an entry), and keeps the structure itself alive.
pub(crate) const PREPARED_STRUCTURES: usize = 4;

/// What [`Workspace::prepare`] builds from a Jacobian structure, kept while the structure is
/// among the workspace's [`PREPARED_STRUCTURES`] most recently used.
#[derive(Debug, Clone)]
struct PreparedStructure {
    /// The structure (shared with the problem: no copy).
    structure: std::sync::Arc<Vec<(usize, usize)>>,
    /// The number of variables n the dense index is for (row length of the dense Jacobian).
    n: usize,
    /// Which build this is ([`Workspace::structure_builds`] when it was built).
    id: u64,
    /// Structure entry k → index row·n + col in the dense Jacobian; built only when
    /// `distinct_entries` is false (empty otherwise: the runs say it all).
    dense_index: Vec<usize>,
    /// True if no two structure entries share a dense position: each Jacobian store then
    /// writes its entries without clearing the rest (which stays 0).
    distinct_entries: bool,
    /// Runs of consecutive structure entries that land on consecutive dense positions:
    /// (first entry, its dense index, length). Only used when `distinct_entries`.
    runs: Vec<(usize, usize, usize)>,
}

impl PreparedStructure {
    /// Build the index of `structure` (entries inside the m × n matrix, as
    /// [`ProblemData`] checked) into `self`'s buffers, with `seen` as scratch.
    fn build(
        &mut self,
        structure: &std::sync::Arc<Vec<(usize, usize)>>,
        m: usize,
        n: usize,
        id: u64,
        seen: &mut Vec<u64>,
    ) {
        self.structure = structure.clone();
        self.n = n;
        self.id = id;
        // One pass: the runs, and whether the dense positions strictly increase (then they
        // are distinct).
        self.runs.clear();
        self.dense_index.clear();
        let mut increasing = true;
        let mut current: Option<(usize, usize, usize)> = None;
        for (k, &(r, c)) in structure.iter().enumerate() {
            let d = r * n + c;
            match &mut current {
                // Inside a run the positions increase by 1.
                Some((_, start, len)) if *start + *len == d => *len += 1,
                Some(run) => {
                    increasing &= d >= run.1 + run.2;
                    self.runs.push(*run);
                    *run = (k, d, 1);
                }
                None => current = Some((k, d, 1)),
            }
        }
        self.runs.extend(current);
        // Otherwise one bit per dense position.
        self.distinct_entries = increasing || {
            seen.clear();
            seen.resize((m * n).div_ceil(64), 0);
            structure.iter().all(|&(r, c)| {
                let d = r * n + c;
                let (word, bit) = (d / 64, 1u64 << (d % 64));
                let new = seen[word] & bit == 0;
                seen[word] |= bit;
                new
            })
        };
        // Only the summing store (duplicate entries) reads the index entry by entry.
        if !self.distinct_entries {
            self.dense_index
                .extend(structure.iter().map(|&(r, c)| r * n + c));
        }
    }
}

/// Everything one solve needs, kept between solves so that a search running many solves of
/// same-sized problems allocates nothing after the first.
#[derive(Debug, Default, Clone)]
pub(crate) struct Workspace {
    /// The Jacobian structures prepared for, most recently used first (the current solve's at
    /// 0); at most [`PREPARED_STRUCTURES`].
    prepared: Vec<PreparedStructure>,
    /// Index builds so far (each new [`PreparedStructure`] takes the next number as its id).
    structure_builds: u64,
    /// Scratch for the duplicate test: one bit per dense Jacobian position.
    seen: Vec<u64>,
    /// QP rows: m constraint rows then n variable-bound rows.
    normals: Vec<f64>,
    /// The prepared structure's id and the m that `normals` is laid out for: its first m rows
    /// are 0 outside that structure's positions and its bound rows are the identity, so a
    /// solve of the same structure and size needs no clearing (each Jacobian store writes
    /// every structure position before anything reads `normals`).
    normals_for: Option<(u64, usize)>,
    values: Vec<f64>,
    lower: Vec<f64>,
    upper: Vec<f64>,
    soft: Vec<bool>,
    hessian: Vec<f64>,
    /// The problem's objective-Hessian approximation G at x (structured mode).
    gn: Vec<f64>,
    /// The rest A of B = G + A (structured mode).
    aug: Vec<f64>,
    bs: Vec<f64>,
    rvec: Vec<f64>,
    s: Vec<f64>,
    y: Vec<f64>,
    x: Vec<f64>,
    trial: Vec<f64>,
    f: f64,
    c: Vec<f64>,
    g: Vec<f64>,
    /// ∇L at x for the current multipliers.
    grad_l: Vec<f64>,
    linear: Vec<f64>,
    penalties: Vec<f64>,
    /// Multipliers in our convention (λ rows, then ν).
    lambda: Vec<f64>,
    /// The QP's multipliers while `lambda` holds least-squares ones on trial.
    qp_lambda: Vec<f64>,
    /// Least-squares forces on the QP's working set (rows).
    forces: Vec<f64>,
    elastic: Vec<bool>,
    qp: DenseQp,
    /// The evaluation cache's buffers, kept between solves.
    evaluations: EvaluationBuffers,
    /// True once the last solve formed B (`hessian` then holds its final B, n × n).
    hessian_formed: bool,
}

fn norm_inf(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |a, b| a.max(b.abs()))
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Σ μ_i · violation_i of `values` against the bounds, summed in row order from +0.0.
///
/// Eight rows at a time: their terms are formed together and added (in order) only when one of
/// them is not ±0. Skipping is exact: the sum starts at +0.0, a sum that starts at +0.0 is
/// never −0.0 (round to nearest gives −0.0 only for −0.0 + −0.0), and s + ±0 = s for any other
/// s; a NaN term is not ±0, so it is added. Most rows are inside their bounds, so most chunks
/// add nothing and the serial chain of additions shrinks to the violated rows.
fn weighted_violation(values: &[f64], lower: &[f64], upper: &[f64], weights: &[f64]) -> f64 {
    #[inline(always)]
    fn term(c: f64, l: f64, u: f64, w: f64) -> f64 {
        w * (l - c).max(c - u).max(0.0)
    }
    let count = values.len();
    let (lower, upper, weights) = (&lower[..count], &upper[..count], &weights[..count]);
    let mut sum = 0.0;
    let blocks = values
        .chunks_exact(8)
        .zip(lower.chunks_exact(8))
        .zip(upper.chunks_exact(8).zip(weights.chunks_exact(8)));
    for ((c, l), (u, w)) in blocks {
        let mut t = [0.0; 8];
        let mut any = false;
        for j in 0..8 {
            t[j] = term(c[j], l[j], u[j], w[j]);
            any |= t[j] != 0.0;
        }
        if any {
            for x in t {
                sum += x;
            }
        }
    }
    for i in count / 8 * 8..count {
        sum += term(values[i], lower[i], upper[i], weights[i]);
    }
    sum
}

impl Workspace {
    fn prepare(&mut self, p: &ProblemData) {
        let (n, m) = (p.n, p.m);
        let rows = m + n;
        let id = self.prepare_structure(p);
        if self.normals_for != Some((id, m)) || self.normals.len() != rows * n {
            self.normals.clear();
            self.normals.resize(rows * n, 0.0);
            for j in 0..n {
                self.normals[(m + j) * n + j] = 1.0;
            }
            self.normals_for = Some((id, m));
        }
        self.values.clear();
        self.values.resize(rows, 0.0);
        self.lower.clear();
        self.lower.extend_from_slice(&p.c_lower);
        self.lower.extend_from_slice(&p.x_lower);
        self.upper.clear();
        self.upper.extend_from_slice(&p.c_upper);
        self.upper.extend_from_slice(&p.x_upper);
        self.soft.clear();
        self.soft.resize(m, true);
        self.soft.resize(rows, false);
        for v in [
            &mut self.hessian,
            &mut self.bs,
            &mut self.rvec,
            &mut self.s,
            &mut self.y,
            &mut self.x,
            &mut self.trial,
            &mut self.g,
            &mut self.grad_l,
            &mut self.c,
            &mut self.linear,
            &mut self.penalties,
            &mut self.lambda,
        ] {
            v.clear();
        }
        self.hessian.resize(n * n, 0.0);
        for v in [&mut self.gn, &mut self.aug] {
            v.clear();
            v.resize(n * n, 0.0);
        }
        for v in [
            &mut self.bs,
            &mut self.rvec,
            &mut self.s,
            &mut self.y,
            &mut self.x,
            &mut self.trial,
            &mut self.g,
            &mut self.grad_l,
        ] {
            v.resize(n, 0.0);
        }
        for v in [&mut self.c, &mut self.linear, &mut self.penalties] {
            v.resize(m, 0.0);
        }
        self.lambda.resize(rows, 0.0);
        self.qp_lambda.clear();
        self.qp_lambda.resize(rows, 0.0);
        self.forces.clear();
        self.forces.resize(rows, 0.0);
        self.elastic.clear();
        self.elastic.resize(m, false);
    }

    /// Make `p`'s structure the current prepared one (`prepared[0]`): found among the
    /// prepared ones by pointer or, failing that, by content (then it takes `p`'s `Arc`, the
    /// one later solves will bring), else built, in the least recently used slot's buffers
    /// once all [`PREPARED_STRUCTURES`] are taken. Returns its id.
    fn prepare_structure(&mut self, p: &ProblemData) -> u64 {
        let n = p.n;
        let found = self
            .prepared
            .iter()
            .position(|e| e.n == n && std::sync::Arc::ptr_eq(&e.structure, &p.structure))
            .or_else(|| {
                self.prepared
                    .iter()
                    .position(|e| e.n == n && e.structure[..] == p.structure[..])
            });
        match found {
            Some(k) => {
                self.prepared[..=k].rotate_right(1);
                let current = &mut self.prepared[0];
                if !std::sync::Arc::ptr_eq(&current.structure, &p.structure) {
                    current.structure = p.structure.clone();
                }
            }
            None => {
                self.structure_builds += 1;
                let mut entry = if self.prepared.len() >= PREPARED_STRUCTURES {
                    self.prepared.pop().expect("PREPARED_STRUCTURES > 0")
                } else {
                    PreparedStructure {
                        structure: p.structure.clone(),
                        n,
                        id: 0,
                        dense_index: Vec::new(),
                        distinct_entries: false,
                        runs: Vec::new(),
                    }
                };
                entry.build(&p.structure, p.m, n, self.structure_builds, &mut self.seen);
                self.prepared.insert(0, entry);
            }
        }
        self.prepared[0].id
    }

    /// Index builds by [`Self::prepare`] so far (a structure found prepared is not built again).
    #[cfg(test)]
    pub(crate) fn structure_builds(&self) -> u64 {
        self.structure_builds
    }

    /// The step QP (in the workspace) and its data borrowed from the workspace, with the
    /// least-squares forces' buffer.
    fn qp_parts(
        &mut self,
        weight: Option<f64>,
        max_iterations: usize,
    ) -> (&mut DenseQp, QpData<'_>, &mut [f64]) {
        let Workspace {
            qp,
            hessian,
            g,
            normals,
            values,
            lower,
            upper,
            soft,
            forces,
            ..
        } = self;
        let data = QpData {
            hessian,
            gradient: g,
            normals,
            values,
            lower,
            upper,
            soft,
            weight,
            max_iterations,
            deadline: None,
            stop: None,
        };
        (qp, data, forces)
    }

    /// Forget the last solve's B ([`Self::final_hessian`] is `None` until a solve forms one).
    pub(crate) fn forget_hessian(&mut self) {
        self.hessian_formed = false;
    }

    /// The last solve's final B (dense n × n, row-major), if it formed one.
    pub(crate) fn final_hessian(&self) -> Option<&[f64]> {
        self.hessian_formed.then_some(&self.hessian[..])
    }

    /// B₀ from a warm start's matrix (`warm`, n × n): B = warm, and in structured mode
    /// A = B − G(x₀). False (nothing set) unless it has n² finite entries.
    fn warm_hessian(&mut self, n: usize, warm: Option<&[f64]>, structured: bool) -> bool {
        let Some(b) = warm.filter(|b| b.len() == n * n && all_finite(b)) else {
            return false;
        };
        self.hessian.copy_from_slice(b);
        if structured {
            for (a, (b, g)) in self.aug.iter_mut().zip(b.iter().zip(&self.gn)) {
                *a = b - g;
            }
        }
        true
    }

    fn reset_hessian(&mut self, n: usize, scale: f64) {
        self.hessian.fill(0.0);
        for j in 0..n {
            self.hessian[j * n + j] = scale;
        }
    }

    /// Structured reset: A = σ·I, B = G + A.
    fn reset_structured(&mut self, n: usize, sigma: f64) {
        self.aug.fill(0.0);
        for j in 0..n {
            self.aug[j * n + j] = sigma;
        }
        self.structured_hessian();
    }

    /// B = G + A (structured mode).
    fn structured_hessian(&mut self) {
        for (b, (g, a)) in self.hessian.iter_mut().zip(self.gn.iter().zip(&self.aug)) {
            *b = g + a;
        }
    }

    /// Write the Jacobian values into the first m normal rows.
    fn store_jacobian(&mut self, n: usize, m: usize, values: &[f64]) {
        let Workspace {
            prepared, normals, ..
        } = self;
        let current = &prepared[0];
        if current.distinct_entries {
            // The positions outside the structure are 0 since `prepare` (which cleared them
            // or found them left so by a solve of this structure); 0 + v as below, one
            // contiguous run at a time.
            for &(k, d, len) in &current.runs {
                for (o, &v) in normals[d..d + len].iter_mut().zip(&values[k..k + len]) {
                    *o = 0.0 + v;
                }
            }
            return;
        }
        normals[..m * n].fill(0.0);
        for (&k, &v) in current.dense_index.iter().zip(values) {
            normals[k] += v;
        }
    }

    /// ∇f + Jᵀλ (λ = our constraint multipliers) into `out`. The rows with λ ≠ 0 (few: the
    /// active ones) in row order, found eight at a time ([`nonzero_rows`]).
    fn lagrangian_gradient(&self, n: usize, m: usize, out: &mut [f64]) {
        out.copy_from_slice(&self.g);
        nonzero_rows(&self.lambda[..m], |i| {
            let l = self.lambda[i];
            for (o, a) in out.iter_mut().zip(&self.normals[i * n..(i + 1) * n]) {
                *o += l * a;
            }
        });
    }

    /// Our multipliers from QP forces `w` (λ = −w: Bp + g = Σ w_i a_i ⇔ ∇f + Jᵀλ + ν = −Bp)
    /// into `lambda`.
    fn set_multipliers(lambda: &mut [f64], w: &[f64]) {
        for (l, &w) in lambda.iter_mut().zip(w) {
            *l = if w == 0.0 { 0.0 } else { -w };
        }
    }

    /// Stationarity ‖∇f + Jᵀλ + ν‖∞ with the current multipliers (ν = λ[m..]).
    fn stationarity(&mut self, n: usize, m: usize) -> f64 {
        let mut grad_l = std::mem::take(&mut self.grad_l);
        self.lagrangian_gradient(n, m, &mut grad_l);
        for (gl, nu) in grad_l.iter_mut().zip(&self.lambda[m..]) {
            *gl += nu;
        }
        let stationarity = norm_inf(&grad_l);
        self.grad_l = grad_l;
        stationarity
    }

    /// Powell-damped BFGS update of B with s, y; false if it failed.
    fn bfgs_update(&mut self, n: usize) -> bool {
        if self.s.iter().all(|v| v.abs() < 1e-14) {
            return true;
        }
        for i in 0..n {
            self.bs[i] = dot(&self.hessian[i * n..(i + 1) * n], &self.s);
        }
        let sbs = dot(&self.s, &self.bs);
        let sy = dot(&self.s, &self.y);
        if !(sbs.is_finite() && sy.is_finite() && sbs > 0.0) {
            return false;
        }
        let theta = if sy >= 0.2 * sbs {
            1.0
        } else {
            0.8 * sbs / (sbs - sy)
        };
        for i in 0..n {
            self.rvec[i] = theta * self.y[i] + (1.0 - theta) * self.bs[i];
        }
        let sr = dot(&self.s, &self.rvec);
        if !(sr.is_finite() && sr > 0.0) {
            return false;
        }
        for i in 0..n {
            for j in 0..=i {
                let v = self.hessian[i * n + j] + self.rvec[i] * self.rvec[j] / sr
                    - self.bs[i] * self.bs[j] / sbs;
                if !v.is_finite() {
                    return false;
                }
                self.hessian[i * n + j] = v;
                self.hessian[j * n + i] = v;
            }
        }
        true
    }
}

/// Clock and evaluation budget.
struct Budget {
    /// When the time budget ends (`None`: no budget, or one too long to reach): the one clock
    /// both the SQP loop and its step QPs look at.
    deadline: Option<Instant>,
    max_evaluations: usize,
}

impl Budget {
    /// A budget of `max_time_s` (≥ 0 or infinite, as the settings are checked) from now.
    fn new(max_time_s: f64, max_evaluations: usize) -> Budget {
        let deadline = std::time::Duration::try_from_secs_f64(max_time_s)
            .ok()
            .and_then(|d| Instant::now().checked_add(d));
        Budget {
            deadline,
            max_evaluations,
        }
    }

    fn stop(&self, evaluations: usize) -> Option<Stop> {
        if self.deadline.is_some_and(|d| Instant::now() >= d) {
            Some(Stop::TimeLimit)
        } else if evaluations >= self.max_evaluations {
            Some(Stop::EvaluationLimit)
        } else {
            None
        }
    }
}

/// Run our SQP on `nlp` (already validated in `problem`) with workspace `ws`.
pub(crate) fn solve(
    ws: &mut Workspace,
    nlp: &mut dyn Nlp,
    problem: &ProblemData,
    warm: &WarmStart,
    settings: &SolverSettings,
) -> Result<BackendResult, String> {
    let (n, m) = (problem.n, problem.m);
    let rows = m + n;
    ws.hessian_formed = false;
    ws.prepare(problem);
    let budget = Budget::new(
        settings.max_time_s,
        settings.max_iterations.saturating_mul(50).max(2000),
    );
    let ftol = settings.constraint_tolerance;
    let tol = settings.tolerance;
    // Both checked finite and > 0 in `ProblemData::new`.
    let scale0 = settings.sqp_initial_hessian_scale;
    let gamma0 = settings.sqp_elastic_weight;
    let nnz = problem.structure.len();
    // Structured quasi-Newton B = G + A while the problem gives G (see the module docs).
    let mut gn_on = false;
    let mut eval = Evaluator::reusing(nlp, n, m, nnz, std::mem::take(&mut ws.evaluations));
    ws.x.copy_from_slice(&problem.x0);
    // Warm rows from the caller's multipliers: rows they say are active.
    match (&warm.constraint_multipliers, &warm.bound_multipliers) {
        (Some(l), Some(nu)) if l.len() == m && nu.len() == n => ws.qp.set_warm_rows(
            l.iter()
                .chain(nu)
                .enumerate()
                .filter(|(_, v)| **v != 0.0)
                .map(|(i, _)| i),
        ),
        _ => ws.qp.set_warm_rows(std::iter::empty()),
    }

    let mut iterations = 0;
    let mut elastic_increases = 0;
    let mut resets = 0;
    let mut gn_resets = 0;
    let mut have_multipliers = false;
    let stop = 'run: {
        if let Some(s) = budget.stop(eval.evaluations) {
            break 'run s;
        }
        match eval.values(&ws.x) {
            Some((f, c)) => {
                ws.f = f;
                ws.c.copy_from_slice(c);
            }
            None => break 'run Stop::UndefinedStart,
        }
        if let Some(s) = budget.stop(eval.evaluations) {
            break 'run s;
        }
        match eval.derivatives(&ws.x) {
            Some((g, j)) => {
                ws.g.copy_from_slice(g);
                ws.store_jacobian(n, m, j);
            }
            None => break 'run Stop::UndefinedStart,
        }
        if settings.sqp_gauss_newton {
            gn_on =
                eval.nlp.objective_hessian_approximation(&ws.x, &mut ws.gn) && all_finite(&ws.gn);
        }
        let mut gamma = settings
            .sqp_elastic_mode
            .then(|| gamma0 * norm_inf(&ws.g).max(1.0));
        // A structured reset (A = σ·I) does not count against the BFGS resets; after
        // MAX_HESSIAN_RESETS of them the solve goes on with plain BFGS.
        macro_rules! reset {
            ($why:expr) => {{
                if settings.verbose {
                    eprintln!("sqp {iterations:4}  Hessian reset: {}", $why);
                }
                if gn_on && gn_resets < MAX_HESSIAN_RESETS {
                    gn_resets += 1;
                    ws.reset_structured(n, STRUCTURED_DIAGONAL);
                    true
                } else if resets < MAX_HESSIAN_RESETS {
                    gn_on = false;
                    resets += 1;
                    ws.reset_hessian(n, scale0);
                    true
                } else {
                    false
                }
            }};
        }
        // B₀: the warm start's matrix if given (e.g. a dense refinement's re-solve from the
        // solve before), else the usual reset.
        if !ws.warm_hessian(n, warm.hessian.as_deref(), gn_on) {
            if gn_on {
                ws.reset_structured(n, STRUCTURED_DIAGONAL);
            } else {
                ws.reset_hessian(n, scale0);
            }
        }
        ws.hessian_formed = true;
        let mut have_penalties = false;
        let mut elastic_phase = false;
        let mut retry_descent = false;
        let mut noise_steps = 0;
        // Whether the last line search accepted its first trial (see the line search); the
        // first one asks for derivatives with its values too.
        let mut first_trial_accepted = settings.sqp_trial_derivatives;
        loop {
            if let Some(s) = budget.stop(eval.evaluations) {
                break 'run s;
            }
            if iterations >= settings.max_iterations {
                break 'run Stop::IterationLimit;
            }
            // A watch has ended the solve (every later evaluation is undefined): end it here,
            // as the line search would after its last halving, without the QP and trials.
            if eval.nlp.stop_requested() {
                break 'run Stop::LineSearchFailure;
            }
            // 1. Step QP at x.
            ws.values[..m].copy_from_slice(&ws.c);
            ws.values[m..].copy_from_slice(&ws.x);
            let (qp, mut data, _) = ws.qp_parts(gamma, QP_CHANGES_PER_ROW * (rows + n));
            // The QP looks at the clock and the cancel flag too: one step QP of a very large
            // problem can take minutes, longer than any time limit.
            let stop = || eval.nlp.stop_requested();
            data.deadline = budget.deadline;
            data.stop = Some(&stop);
            let outcome = qp.solve(&data);
            match outcome {
                QpOutcome::Optimal => {}
                QpOutcome::Infeasible => break 'run Stop::LinearInfeasible,
                QpOutcome::IterationLimit => break 'run Stop::QpFailure,
                QpOutcome::TimeLimit => break 'run Stop::TimeLimit,
                // As the check at the top of the iteration ends a stopped solve.
                QpOutcome::Stopped => break 'run Stop::LineSearchFailure,
                QpOutcome::NotPositiveDefinite => {
                    if !reset!("QP: B not positive definite") {
                        break 'run Stop::NumericalFailure;
                    }
                    retry_descent = false;
                    continue;
                }
            }
            // The QP meets the bounds to its row tolerance: put overshoots on the bound.
            let mut snapped = false;
            for j in 0..n {
                let t = ws.x[j] + ws.qp.p[j];
                if t > problem.x_upper[j] {
                    ws.qp.p[j] = problem.x_upper[j] - ws.x[j];
                    snapped = true;
                } else if t < problem.x_lower[j] {
                    ws.qp.p[j] = problem.x_lower[j] - ws.x[j];
                    snapped = true;
                }
            }
            Workspace::set_multipliers(&mut ws.lambda, &ws.qp.w);
            have_multipliers = true;
            // 2. Convergence test at x.
            let violation = super::bound_violation(&ws.c, &problem.c_lower, &problem.c_upper).max(
                super::bound_violation(&ws.x, &problem.x_lower, &problem.x_upper),
            );
            let stationarity = ws.stationarity(n, m);
            let comp = complementarity(ws, m, None, ftol);
            if settings.verbose {
                eprintln!(
                    "sqp {iterations:4}  f = {:.10e}  violation = {violation:.3e}  \
                     stationarity = {stationarity:.3e}  complementarity = {comp:.3e}  \
                     |p| = {:.3e}  qp changes {}",
                    ws.f,
                    norm_inf(&ws.qp.p),
                    ws.qp.iterations
                );
            }
            if violation <= ftol && stationarity <= tol && comp <= tol {
                break 'run Stop::Converged;
            }
            // The QP's multipliers carry the step's term Bp: after a gradient jump (a kink
            // of a C⁰ row or objective at the iterate) B can be so poor that Bp stays above
            // the tolerance while p is at rounding level. Least-squares multipliers on the
            // QP's working set see a stationary point as one; the test is the same.
            if violation <= ftol {
                let (qp, data, forces) = ws.qp_parts(gamma, 0);
                if qp.least_squares_forces(&data, forces) {
                    std::mem::swap(&mut ws.lambda, &mut ws.qp_lambda);
                    Workspace::set_multipliers(&mut ws.lambda, &ws.forces);
                    let stationarity_ls = ws.stationarity(n, m);
                    let comp_ls = complementarity(ws, m, None, ftol);
                    if settings.verbose {
                        eprintln!(
                            "         least-squares multipliers: stationarity = \
                             {stationarity_ls:.3e}  complementarity = {comp_ls:.3e}"
                        );
                    }
                    if stationarity_ls <= tol && comp_ls <= tol {
                        break 'run Stop::Converged;
                    }
                    std::mem::swap(&mut ws.lambda, &mut ws.qp_lambda);
                }
            }
            // Linearised rows and the rows the elastic QP leaves violated: the QP's exact pass
            // evaluated at p (values c, the same bits) every row it could not rule out, unless
            // p was snapped above; the others hold values inside their bounds, so they enter
            // the elastic test and the linearised penalty as the exact values would (as 0).
            let p = &ws.qp.p;
            let mut any_elastic = false;
            if snapped {
                row_values(&ws.normals, n, &ws.c, p, &mut ws.linear);
            } else {
                ws.linear.copy_from_slice(&ws.qp.values_at_solution()[..m]);
            }
            for i in 0..m {
                let lin = ws.linear[i];
                let e = gamma.is_some() && (ws.lower[i] - lin > ftol || lin - ws.upper[i] > ftol);
                ws.elastic[i] = e;
                any_elastic |= e;
            }
            let p_norm = norm_inf(p);
            let tiny = p_norm <= 1e-14 * (1.0 + norm_inf(&ws.x));
            if let Some(weight) = gamma.filter(|_| any_elastic && violation > ftol) {
                // Stationary for f + γ·violation with rows still violated: raise γ, or stop.
                let scale = 1.0 + weight;
                let comp = complementarity(ws, m, Some(weight), ftol);
                if tiny || (stationarity <= tol && comp <= tol * scale) {
                    if elastic_increases < MAX_ELASTIC_INCREASES {
                        gamma = Some(10.0 * weight);
                        elastic_increases += 1;
                        retry_descent = false;
                        continue;
                    }
                    break 'run Stop::LocallyInfeasible;
                }
            }
            // 3. Merit line search.
            if elastic_phase && !any_elastic {
                have_penalties = false;
            }
            elastic_phase = any_elastic;
            for i in 0..m {
                let target = PENALTY_MARGIN * ws.lambda[i].abs();
                let mu = &mut ws.penalties[i];
                *mu = if have_penalties {
                    target.max(0.5 * (*mu + target))
                } else {
                    target
                };
                if ws.elastic[i] {
                    *mu = gamma.unwrap_or(*mu);
                }
            }
            have_penalties = true;
            let penalty =
                weighted_violation(&ws.c, &problem.c_lower, &problem.c_upper, &ws.penalties);
            let linear_penalty = weighted_violation(
                &ws.linear,
                &problem.c_lower,
                &problem.c_upper,
                &ws.penalties,
            );
            let merit = ws.f + penalty;
            let predicted = -dot(&ws.g, &ws.qp.p) + (penalty - linear_penalty);
            if !(merit.is_finite() && predicted.is_finite()) {
                break 'run Stop::NumericalFailure;
            }
            if tiny {
                break 'run Stop::Stalled;
            }
            let mut noise = None;
            if predicted <= 0.0 {
                if !retry_descent && reset!("no predicted descent") {
                    retry_descent = true;
                    continue;
                }
                let level = 1e3 * f64::EPSILON * (ws.f.abs() + penalty.abs() + 1.0);
                if -predicted <= level && noise_steps < MAX_NOISE_STEPS {
                    noise = Some(level);
                } else if -predicted <= level {
                    break 'run Stop::Stalled;
                } else {
                    break 'run Stop::NoDescent;
                }
            }
            // x + p is in the box (snapped above), so is every x + αp, α ∈ [0, 1].
            let mut alpha = 1.0_f64;
            let backtracks = if noise.is_some() { 0 } else { MAX_BACKTRACKS };
            let mut accepted = false;
            for trial in 0..=backtracks {
                if let Some(s) = budget.stop(eval.evaluations) {
                    break 'run s;
                }
                for j in 0..n {
                    let t = ws.x[j] + alpha * ws.qp.p[j];
                    ws.trial[j] = t.clamp(problem.x_lower[j], problem.x_upper[j]);
                }
                // The first trial with its derivatives in the same call where the last
                // iteration's first trial was accepted (see `Evaluator::values_with_derivatives`:
                // the same iterates, one evaluation less per such iteration).
                let values = if trial == 0 && first_trial_accepted {
                    eval.values_with_derivatives(&ws.trial)
                } else {
                    eval.values(&ws.trial)
                };
                let Some((f, c)) = values else {
                    alpha *= 0.5;
                    continue;
                };
                let trial_merit =
                    f + weighted_violation(c, &problem.c_lower, &problem.c_upper, &ws.penalties);
                let threshold = match noise {
                    Some(level) => merit + level,
                    None => merit - ARMIJO * alpha * predicted,
                };
                if trial_merit.is_nan() || trial_merit > threshold {
                    alpha *= 0.5;
                    continue;
                }
                ws.linear.copy_from_slice(c); // the trial's c, kept below
                if let Some(s) = budget.stop(eval.evaluations) {
                    break 'run s;
                }
                let Some((g, jv)) = eval.derivatives(&ws.trial) else {
                    alpha *= 0.5;
                    continue;
                };
                // 4. Accept: y = ∇L(x⁺, λ) − ∇L(x, λ) with this step's multipliers.
                for j in 0..n {
                    ws.s[j] = ws.trial[j] - ws.x[j];
                }
                let mut grad_old = std::mem::take(&mut ws.grad_l);
                ws.lagrangian_gradient(n, m, &mut grad_old);
                ws.g.copy_from_slice(g);
                ws.store_jacobian(n, m, jv);
                let mut y = std::mem::take(&mut ws.y);
                ws.lagrangian_gradient(n, m, &mut y);
                for (yj, o) in y.iter_mut().zip(&grad_old) {
                    *yj -= o;
                }
                ws.y = y;
                ws.grad_l = grad_old;
                ws.f = f;
                ws.c.copy_from_slice(&ws.linear);
                std::mem::swap(&mut ws.x, &mut ws.trial);
                accepted = true;
                first_trial_accepted = settings.sqp_trial_derivatives && trial == 0;
                break;
            }
            if !accepted {
                break 'run if noise.is_some() {
                    Stop::Stalled
                } else {
                    Stop::LineSearchFailure
                };
            }
            noise_steps = if noise.is_some() { noise_steps + 1 } else { 0 };
            iterations += 1;
            if gn_on {
                // B = G(x⁺) + A, updated by damped BFGS with the secant pair; A = B⁺ − G(x⁺)
                // keeps the rest (the constraints' curvature) for the next iterate.
                gn_on = eval.nlp.objective_hessian_approximation(&ws.x, &mut ws.gn)
                    && all_finite(&ws.gn);
                if gn_on {
                    ws.structured_hessian();
                } else {
                    ws.reset_hessian(n, scale0);
                }
            }
            let updated = ws.bfgs_update(n);
            if updated && gn_on {
                for (a, (b, g)) in ws.aug.iter_mut().zip(ws.hessian.iter().zip(&ws.gn)) {
                    *a = b - g;
                }
            }
            if !updated && !reset!("update failed") {
                break 'run Stop::NumericalFailure;
            }
            retry_descent = false;
        }
    };
    let infeasible_point = nan_or_above(
        super::bound_violation(&ws.c, &problem.c_lower, &problem.c_upper),
        settings.constraint_tolerance,
    );
    let status = match stop {
        Stop::UndefinedStart => SolveStatus::Failed(
            "sqp: the objective, constraints or derivatives are not finite at the start point"
                .into(),
        ),
        s => s.status(elastic_increases, infeasible_point),
    };
    if settings.verbose {
        eprintln!(
            "sqp: {} after {iterations} iterations, {} evaluations, f = {:.10e}",
            stop.as_str(),
            eval.evaluations,
            ws.f
        );
    }
    let evaluations = eval.evaluations;
    ws.evaluations = eval.into_buffers();
    Ok(BackendResult {
        status,
        backend_status: stop.as_str().to_string(),
        x: ws.x.clone(),
        constraint_multipliers: have_multipliers.then(|| ws.lambda[..m].to_vec()),
        bound_multipliers: have_multipliers.then(|| ws.lambda[m..].to_vec()),
        iterations,
        evaluations,
    })
}

/// True if `v` is NaN or above `t`.
fn nan_or_above(v: f64, t: f64) -> bool {
    v.is_nan() || v > t
}

/// Complementarity max |λ_i|·|v_i − bound_i| at x (rows and variables). With an elastic weight:
/// against the relaxed bounds (a row violated by more than `ftol` has its bound moved to its
/// value), plus the elastic products (violation)·|γ − |λ_i||.
fn complementarity(ws: &Workspace, m: usize, weight: Option<f64>, ftol: f64) -> f64 {
    let mut worst = 0.0_f64;
    let rows = ws.lambda.len();
    let row = |i: usize| {
        // A row without a multiplier adds nothing unless it is an elastic row (most rows).
        if ws.lambda[i] == 0.0 && (weight.is_none() || i >= m) {
            return;
        }
        let v = if i < m { ws.c[i] } else { ws.x[i - m] };
        let (mut l, mut u) = (ws.lower[i], ws.upper[i]);
        // Force w = −λ: w > 0 at a lower bound.
        let w = -ws.lambda[i];
        if let Some(g) = weight.filter(|_| i < m) {
            if l - v > ftol {
                worst = worst.max((l - v) * (g - w).abs());
                l = v;
            } else if v - u > ftol {
                worst = worst.max((v - u) * (g + w).abs());
                u = v;
            }
        }
        if w > 0.0 && l.is_finite() {
            worst = worst.max(w * (v - l).abs());
        } else if w < 0.0 && u.is_finite() {
            worst = worst.max(-w * (u - v).abs());
        } else if w != 0.0 {
            worst = f64::INFINITY;
        }
    };
    // Without the elastic weight only rows with a multiplier count: those, in row order,
    // found eight at a time.
    match weight {
        None => nonzero_rows(&ws.lambda, row),
        Some(_) => (0..rows).for_each(row),
    }
    worst
}

/// `f(i)` for every i with `v[i] ≠ 0` (NaN included), in ascending order; a block of eight
/// that is all ±0 is passed over with one test (most multipliers are 0: the inactive rows).
#[inline(always)]
fn nonzero_rows(v: &[f64], mut f: impl FnMut(usize)) {
    let mut blocks = v.chunks_exact(8);
    for (b, block) in (&mut blocks).enumerate() {
        let mut any = false;
        for &x in block {
            any |= x != 0.0;
        }
        if any {
            for (j, &x) in block.iter().enumerate() {
                if x != 0.0 {
                    f(8 * b + j);
                }
            }
        }
    }
    let whole = v.len() / 8 * 8;
    for (j, &x) in blocks.remainder().iter().enumerate() {
        if x != 0.0 {
            f(whole + j);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solver::{Request, Solution, Solver};
    use std::sync::Arc;

    /// Three variables near a target, under rows Σ_k a_k·x_{c_k} + 0.1·x_{c_k}² ≤ 1 over the
    /// base entries k = (row, c_k) of the variant: in order, unsorted, with a duplicate pair,
    /// more rows. The Jacobian structure (shared like the lifting problems') lists `entries`,
    /// each a base entry and the share of its derivative it carries: each base entry once by
    /// default, or reordered, or split into duplicate pairs (halves, so the sums are exact).
    struct Shaped {
        base: Vec<(usize, usize)>,
        entries: Vec<(usize, f64)>,
        structure: Arc<Vec<(usize, usize)>>,
        m: usize,
    }
    impl Shaped {
        fn new(variant: usize) -> Self {
            let base = match variant {
                0 => vec![(0, 0), (0, 1), (1, 1), (1, 2)],
                1 => vec![(1, 2), (0, 0), (1, 0), (0, 2)],
                2 => vec![(0, 0), (0, 1), (0, 0), (1, 2)],
                3 => vec![(0, 1), (1, 0), (1, 1), (2, 2), (2, 0)],
                _ => vec![(0, 2), (1, 1), (2, 0), (2, 1), (3, 0), (3, 2)],
            };
            let entries = (0..base.len()).map(|k| (k, 1.0)).collect();
            Self::with_entries(base, entries)
        }
        fn with_entries(base: Vec<(usize, usize)>, entries: Vec<(usize, f64)>) -> Self {
            let structure = Arc::new(entries.iter().map(|&(k, _)| base[k]).collect());
            let m = base.iter().map(|&(r, _)| r + 1).max().unwrap_or(0);
            Self {
                base,
                entries,
                structure,
                m,
            }
        }
    }
    impl Nlp for Shaped {
        fn n_vars(&self) -> usize {
            3
        }
        fn n_cons(&self) -> usize {
            self.m
        }
        fn var_bounds(&self, l: &mut [f64], u: &mut [f64]) {
            l.fill(-2.0);
            u.fill(2.0);
        }
        fn con_bounds(&self, l: &mut [f64], u: &mut [f64]) {
            l.fill(f64::NEG_INFINITY);
            u.fill(1.0);
        }
        fn jacobian_structure(&self) -> Vec<(usize, usize)> {
            self.structure.to_vec()
        }
        fn shared_jacobian_structure(&self) -> Arc<Vec<(usize, usize)>> {
            self.structure.clone()
        }
        fn evaluate_all(&mut self, x: &[f64], r: Request<'_>) {
            let target = [1.5, 1.2, -0.7];
            let a = |k: usize| 1.0 + 0.5 * k as f64;
            if let Some(f) = r.objective {
                *f = x.iter().zip(target).map(|(v, t)| (v - t) * (v - t)).sum();
            }
            if let Some(g) = r.gradient {
                for j in 0..3 {
                    g[j] = 2.0 * (x[j] - target[j]);
                }
            }
            if let Some(c) = r.constraints {
                c.fill(0.0);
                for (k, &(row, col)) in self.base.iter().enumerate() {
                    c[row] += a(k) * x[col] + 0.1 * x[col] * x[col];
                }
            }
            if let Some(j) = r.jacobian_values {
                for (out, &(k, share)) in j.iter_mut().zip(&self.entries) {
                    *out = share * (a(k) + 0.2 * x[self.base[k].1]);
                }
            }
        }
    }

    /// Every output bit for bit (the time aside).
    fn assert_same(got: &Solution, want: &Solution, what: &str) {
        let bits = |v: &Option<Vec<f64>>| {
            v.as_ref()
                .map(|v| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>())
        };
        assert_eq!(got.status, want.status, "{what}");
        assert_eq!(got.backend_status, want.backend_status, "{what}");
        assert_eq!(
            bits(&Some(got.x.clone())),
            bits(&Some(want.x.clone())),
            "{what}"
        );
        assert_eq!(got.objective.to_bits(), want.objective.to_bits(), "{what}");
        assert_eq!(
            bits(&got.constraint_multipliers),
            bits(&want.constraint_multipliers),
            "{what}"
        );
        assert_eq!(
            bits(&got.bound_multipliers),
            bits(&want.bound_multipliers),
            "{what}"
        );
        assert_eq!(
            (got.iterations, got.evaluations),
            (want.iterations, want.evaluations),
            "{what}"
        );
        assert_eq!(
            got.max_constraint_violation.to_bits(),
            want.max_constraint_violation.to_bits(),
            "{what}"
        );
    }

    /// A workspace alternating structures builds each one's index once while they fit in its
    /// [`PREPARED_STRUCTURES`] slots (a copy of one in a new `Arc` is found by content), and
    /// rebuilds once they do not; every solve's answer is that of a fresh workspace, whether
    /// the structure was found prepared (and `normals` not cleared) or built.
    #[test]
    fn alternating_structures_are_built_once_and_solve_as_in_a_fresh_workspace() {
        let settings = SolverSettings::default();
        let mut kept = Solver::new();
        let solve = |kept: &mut Solver, p: &mut Shaped, x0: &[f64], what: &str| {
            let got = kept.solve(p, x0, &settings);
            let want = Solver::new().solve(p, x0, &settings);
            assert!(got.status.is_converged(), "{what}: {:?}", got.status);
            assert_same(&got, &want, what);
        };
        let mut a = Shaped::new(0);
        let mut b = Shaped::new(2);
        let x0s = [[0.0, 0.0, 0.0], [1.0, -1.0, 0.5], [-0.3, 0.8, 1.9]];
        for (round, x0) in x0s.iter().enumerate() {
            solve(&mut kept, &mut a, x0, &format!("a, round {round}"));
            solve(&mut kept, &mut a, x0, &format!("a again, round {round}"));
            solve(&mut kept, &mut b, x0, &format!("b, round {round}"));
        }
        // A copy of a's structure in its own Arc: found by content, not built.
        let mut a_copy = Shaped::new(0);
        solve(&mut kept, &mut a_copy, &x0s[1], "a's copy");
        assert_eq!(kept.sqp.structure_builds(), 2);
        // One more structure than the slots, round robin: each solve finds its structure
        // evicted, so every solve builds.
        let mut all: Vec<Shaped> = (0..=PREPARED_STRUCTURES).map(Shaped::new).collect();
        let before = kept.sqp.structure_builds();
        for round in 0..2 {
            for (v, p) in all.iter_mut().enumerate() {
                solve(
                    &mut kept,
                    p,
                    &x0s[(v + round) % 3],
                    &format!("variant {v}, round {round}"),
                );
            }
        }
        let built = kept.sqp.structure_builds() - before;
        // a and b were prepared already: variants 0 and 2 are found once, in the first round.
        assert_eq!(built as usize, 2 * (PREPARED_STRUCTURES + 1) - 2);
    }

    #[test]
    fn weighted_violation_has_the_bits_of_the_serial_sum() {
        // 29 rows (three chunks of eight and a remainder of five): rows inside their bounds
        // (terms +0), on a bound with −0.0 values, violated ones, a zero weight on a violated
        // row, an infinite weight on a row inside (∞·0 = NaN), and a chunk with nothing to add.
        let serial = |c: &[f64], l: &[f64], u: &[f64], w: &[f64]| {
            let mut sum = 0.0;
            for i in 0..c.len() {
                let v = (l[i] - c[i]).max(c[i] - u[i]).max(0.0);
                sum += w[i] * v;
            }
            sum
        };
        let count = 29;
        let lower: Vec<f64> = (0..count)
            .map(|i| {
                if i % 5 == 0 {
                    0.0
                } else {
                    -1.0 - 0.1 * i as f64
                }
            })
            .collect();
        let upper: Vec<f64> = (0..count)
            .map(|i| {
                if i % 7 == 3 {
                    f64::INFINITY
                } else {
                    1.0 + 0.01 * i as f64
                }
            })
            .collect();
        let base: Vec<f64> = (0..count)
            .map(|i| match i {
                0 | 10 => -0.0,
                2 => 1.7e-3 + upper[2],
                19 => lower[19] - 3.1e5,
                22 => upper[22] + 1e-300,
                27 => lower[27] - 0.25,
                _ => 0.3 * ((i * 7 % 11) as f64 / 11.0 - 0.5),
            })
            .collect();
        let weights: Vec<f64> = (0..count).map(|i| 1.1 * (i as f64 + 0.5)).collect();
        let mut zero_weight = weights.clone();
        zero_weight[19] = 0.0;
        let mut infinite = weights.clone();
        infinite[12] = f64::INFINITY;
        for w in [&weights, &zero_weight, &infinite] {
            for rows in [count, 16, 8, 5, 0] {
                let (c, l, u, w) = (&base[..rows], &lower[..rows], &upper[..rows], &w[..rows]);
                let want = serial(c, l, u, w);
                let got = weighted_violation(c, l, u, w);
                assert_eq!(
                    got.to_bits(),
                    want.to_bits(),
                    "{rows} rows: {got} vs {want}"
                );
            }
        }
        assert!(weighted_violation(&base, &lower, &upper, &infinite).is_nan());
        assert!(weighted_violation(&base, &lower, &upper, &weights) > 0.0);
        // The second chunk (rows 8–15) adds nothing: a sum over it alone is +0.0.
        let z = weighted_violation(&base[8..16], &lower[8..16], &upper[8..16], &weights[8..16]);
        assert_eq!(z.to_bits(), 0.0_f64.to_bits());
    }

    /// The dense Jacobian a structure gives does not depend on its order or on duplicate
    /// entries (summed): a reordered structure (positions not increasing: the bit test of
    /// distinct positions) and one of duplicate pairs (the summing store) solve as the base
    /// one, bit for bit, in fresh workspaces and in one that alternates them.
    #[test]
    fn reordered_and_duplicated_structures_solve_as_the_base_one() {
        let settings = SolverSettings::default();
        let base = Shaped::new(3).base;
        let count = base.len();
        let mut problems = [
            Shaped::new(3),
            Shaped::with_entries(base.clone(), (0..count).rev().map(|k| (k, 1.0)).collect()),
            Shaped::with_entries(
                base.clone(),
                (0..count).flat_map(|k| [(k, 0.5), (k, 0.5)]).collect(),
            ),
        ];
        let x0 = [0.4, -0.9, 1.1];
        let want = Solver::new().solve(&mut problems[0], &x0, &settings);
        assert!(want.status.is_converged(), "{:?}", want.status);
        let mut kept = Solver::new();
        for round in 0..2 {
            for (v, p) in problems.iter_mut().enumerate() {
                let what = format!("variant {v}, round {round}");
                assert_same(&Solver::new().solve(p, &x0, &settings), &want, &what);
                assert_same(&kept.solve(p, &x0, &settings), &want, &what);
            }
        }
        assert_eq!(kept.sqp.structure_builds(), 3);
    }
}
