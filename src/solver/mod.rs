//! Our nonlinear-programming interface ([`Nlp`]) and the backends behind it.
//!
//! The lifting formulation implements [`Nlp`] once; [`solve`] runs it with the backend chosen in
//! [`SolverSettings`]:
//! - [`Backend::Sqp`] (default): our own dense SQP (damped BFGS, ℓ1-merit line search, elastic
//!   mode) with a dense Goldfarb–Idnani QP that warm-starts its active set and screens rows far
//!   from active; no per-iteration validation or allocation. A [`Solver`] keeps its workspace
//!   across solves.
//! - [`Backend::SqpCraft`]: the pure-Rust SQP of `sqp-craft-solver` 0.17 (dense damped BFGS,
//!   L1-merit line search, elastic mode) with the `sqp-craft-activeset` Goldfarb–Idnani QP, the
//!   default before; kept for comparison.
//! - [`Backend::Ipopt`]: the system Ipopt (Debian `coinor-libipopt-dev`, 3.11) through a small
//!   hand-written C FFI, with a limited-memory Hessian; needs cargo feature `ipopt`.
//!
//! The problem is
//!
//! ```text
//! minimise f(x)  subject to  c_L ≤ c(x) ≤ c_U,  x_L ≤ x ≤ x_U
//! ```
//!
//! with a fixed sparse Jacobian structure. Whatever the backend says, [`Solution`] also carries
//! the largest bound violation at the returned point computed here by evaluating the problem
//! again, so "feasible" never rests on a solver's status word alone (SPEC §6).
//!
//! Multiplier sign convention (both backends, Ipopt's): the Lagrangian is
//! L = f + λᵀc + νᵀx, so at a KKT point ∇f + Jᵀλ + ν = 0; λ_i ≥ 0 when row i sits at its upper
//! bound, ≤ 0 at its lower bound (free sign for equalities); likewise ν for variable bounds.
//!
//! The solver knows nothing about lifting. See `docs/SOLVERS.md`.

mod dense_qp;
mod dense_sqp;
mod derivative_check;
mod evaluator;
#[cfg(feature = "ipopt")]
mod ipopt;
mod observed;
mod sqp_craft;

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::Arc;
use std::time::Instant;

pub use derivative_check::{check_derivatives, DerivativeCheck};
pub(crate) use evaluator::all_finite;
pub use observed::{Observed, Observer};

/// A smooth nonlinear program with a sparse constraint Jacobian.
///
/// All callbacks are infallible; a point where the problem is undefined is signalled by
/// writing a non-finite value (NaN), which the backends treat as "undefined here" (a line
/// search then shortens its step). Output slices always have exactly the required length and
/// arbitrary prior content: write every entry.
///
/// The evaluations come in two forms, each with a default in terms of the other: the single
/// methods ([`objective`](Self::objective), [`gradient`](Self::gradient),
/// [`constraints`](Self::constraints), [`jacobian_values`](Self::jacobian_values)) and
/// [`evaluate_all`](Self::evaluate_all). Implement the four single methods, or
/// `evaluate_all` alone (a problem that computes everything in one pass), or both; a problem
/// that implements neither recurses without end.
pub trait Nlp {
    /// Number of variables n (≥ 1).
    fn n_vars(&self) -> usize;
    /// Number of constraint rows m (≥ 0).
    fn n_cons(&self) -> usize;
    /// Variable bounds x_L, x_U (length n); ±`f64::INFINITY` for none.
    fn var_bounds(&self, lower: &mut [f64], upper: &mut [f64]);
    /// Constraint bounds c_L, c_U (length m); ±`f64::INFINITY` for none, `lower == upper` for an
    /// equality.
    fn con_bounds(&self, lower: &mut [f64], upper: &mut [f64]);
    /// Objective f(x). Default: through [`evaluate_all`](Self::evaluate_all).
    fn objective(&mut self, x: &[f64]) -> f64 {
        let mut f = f64::NAN;
        self.evaluate_all(x, Request::default().objective(&mut f));
        f
    }
    /// Objective gradient ∇f(x) (length n). Default: through
    /// [`evaluate_all`](Self::evaluate_all).
    fn gradient(&mut self, x: &[f64], grad: &mut [f64]) {
        self.evaluate_all(x, Request::default().gradient(grad));
    }
    /// Constraint values c(x) (length m). Default: through
    /// [`evaluate_all`](Self::evaluate_all).
    fn constraints(&mut self, x: &[f64], c: &mut [f64]) {
        self.evaluate_all(x, Request::default().constraints(c));
    }
    /// Sparse Jacobian structure as (row, col) pairs, fixed for the problem's lifetime. It must
    /// hold every entry that can be nonzero anywhere; order is free; duplicate pairs are summed.
    fn jacobian_structure(&self) -> Vec<(usize, usize)>;
    /// [`jacobian_structure`](Self::jacobian_structure), shared: the backends call this once
    /// per solve, so a problem that keeps its structure (or shares one between problems of the
    /// same shape) hands out the same allocation instead of building a fresh list of every
    /// entry for each solve. Must equal `jacobian_structure()`. Default: that, in a new `Arc`.
    fn shared_jacobian_structure(&self) -> Arc<Vec<(usize, usize)>> {
        Arc::new(self.jacobian_structure())
    }
    /// True if this problem, asked for the gradient and the Jacobian values together, writes
    /// every entry of both and, when any Jacobian entry is not finite, makes the gradient not
    /// finite too (NaN in every entry). The backends' evaluation cache then neither fills the
    /// two buffers with NaN before the call nor scans the Jacobian after it (both ≈ 0.25 MB of
    /// memory traffic per evaluation on the lifting problems): it checks the gradient only.
    /// Default false.
    fn checks_own_derivatives(&self) -> bool {
        false
    }
    /// Jacobian values ∂c_row/∂x_col in the order of [`jacobian_structure`](Self::jacobian_structure).
    /// Default: through [`evaluate_all`](Self::evaluate_all).
    fn jacobian_values(&mut self, x: &[f64], values: &mut [f64]) {
        self.evaluate_all(x, Request::default().jacobian_values(values));
    }

    /// Optional: a positive semidefinite approximation G(x) of the objective's Hessian ∇²f(x)
    /// into `hessian` (dense n × n, row-major, symmetric), e.g. the Gauss–Newton matrix
    /// 2·J_rᵀ·W·J_r of an objective f = Σ w_k·r_k(x)². Returns false (the default: nothing
    /// written) when the problem has none; our SQP then keeps its plain BFGS matrix (see
    /// [`SolverSettings::sqp_gauss_newton`]). Called at accepted iterates only, after
    /// [`evaluate_all`](Self::evaluate_all) asked for the derivatives at the same `x`.
    fn objective_hessian_approximation(&mut self, x: &[f64], hessian: &mut [f64]) -> bool {
        let _ = (x, hessian);
        false
    }

    /// True once this problem will answer every further evaluation "undefined here" (NaN):
    /// e.g. an [`Observed`] problem whose watch has ended the solve. Our SQP then ends at its
    /// current iterate at once, as its line search would after halving the step to nothing
    /// (status `line_search_failure`), without the step QP and the trials. Default false.
    fn stop_requested(&self) -> bool {
        false
    }

    /// Several quantities at the same `x` in one call; each `Some` output must be written.
    /// Backends always call this (never the single methods), asking for exactly what they
    /// need: values (f and c together) at trial points, derivatives (∇f and J together) at
    /// accepted points. Our SQP may also ask for all four at a line search's first trial
    /// ([`Request::trial`]) and then sends an [`Request::accepted`] notice (asking for
    /// nothing: answer it with nothing) when it accepts that point. The default calls the
    /// single methods; override it to share work (e.g. compute the dynamics once per x).
    fn evaluate_all(&mut self, x: &[f64], request: Request<'_>) {
        if let Some(f) = request.objective {
            *f = self.objective(x);
        }
        if let Some(g) = request.gradient {
            self.gradient(x, g);
        }
        if let Some(c) = request.constraints {
            self.constraints(x, c);
        }
        if let Some(j) = request.jacobian_values {
            self.jacobian_values(x, j);
        }
    }
}

/// The outputs one [`Nlp::evaluate_all`] call asks for; each `Some` must be written.
#[derive(Default)]
pub struct Request<'o> {
    /// f(x).
    pub objective: Option<&'o mut f64>,
    /// ∇f(x) (length n).
    pub gradient: Option<&'o mut [f64]>,
    /// c(x) (length m).
    pub constraints: Option<&'o mut [f64]>,
    /// The Jacobian values (structure order).
    pub jacobian_values: Option<&'o mut [f64]>,
    /// The derivatives are asked at a line search's trial point together with its values,
    /// before the backend knows whether it accepts the point (our SQP at a first trial, where
    /// one call costs what the derivatives alone cost): not an accepted iterate until an
    /// [`accepted`](Self::accepted) notice for the same point follows.
    pub trial: bool,
    /// A notice, asking for nothing: the backend has accepted `x`, whose derivatives it asked
    /// for with a [`trial`](Self::trial) request.
    pub accepted: bool,
}

impl Request<'_> {
    /// True if the gradient or the Jacobian is asked for.
    pub fn wants_derivatives(&self) -> bool {
        self.gradient.is_some() || self.jacobian_values.is_some()
    }

    /// True where the backend is at an accepted iterate: derivatives asked outside a
    /// [`trial`](Self::trial), or an [`accepted`](Self::accepted) notice. What a watch of a
    /// solve's progress observes.
    pub fn at_accepted_iterate(&self) -> bool {
        (self.wants_derivatives() && !self.trial) || self.accepted
    }

    /// True if no output is asked for (an [`accepted`](Self::accepted) notice).
    pub fn asks_nothing(&self) -> bool {
        self.objective.is_none()
            && self.constraints.is_none()
            && self.gradient.is_none()
            && self.jacobian_values.is_none()
    }

    /// Answer from `nlp` at `x` (a request that asks for nothing is not passed on).
    pub fn answer(self, nlp: &mut dyn Nlp, x: &[f64]) {
        if !self.asks_nothing() {
            nlp.evaluate_all(x, self);
        }
    }

    /// Answer "undefined here": NaN in every requested output (a backend's line search then
    /// shortens its step, see [`Nlp`]).
    pub fn undefined(self) {
        if let Some(f) = self.objective {
            *f = f64::NAN;
        }
        for out in [self.gradient, self.constraints, self.jacobian_values]
            .into_iter()
            .flatten()
        {
            out.fill(f64::NAN);
        }
    }
}

impl<'o> Request<'o> {
    /// Ask for f(x) too.
    pub fn objective(mut self, f: &'o mut f64) -> Self {
        self.objective = Some(f);
        self
    }
    /// Ask for ∇f(x) too (length n).
    pub fn gradient(mut self, g: &'o mut [f64]) -> Self {
        self.gradient = Some(g);
        self
    }
    /// Ask for c(x) too (length m).
    pub fn constraints(mut self, c: &'o mut [f64]) -> Self {
        self.constraints = Some(c);
        self
    }
    /// Ask for the Jacobian values too (structure order).
    pub fn jacobian_values(mut self, j: &'o mut [f64]) -> Self {
        self.jacobian_values = Some(j);
        self
    }
}

/// Which optimiser runs the problem; in a task file `optimisation.backend = "sqp" | "sqp-craft" |
/// "ipopt"`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Backend {
    /// Our pure-Rust dense SQP (damped BFGS, Goldfarb–Idnani QP, elastic mode). Default.
    #[default]
    Sqp,
    /// The sqp-craft 0.17 SQP (damped BFGS, active-set QP, elastic mode), the default before
    /// ours; kept so that the two can be compared.
    SqpCraft,
    /// Ipopt (interior point, limited-memory Hessian) via the system library; only with cargo
    /// feature `ipopt` (otherwise [`solve`] returns [`SolveStatus::Failed`]).
    Ipopt,
}

impl Backend {
    /// Stable lowercase name ("sqp", "sqp-craft", "ipopt").
    pub fn as_str(self) -> &'static str {
        match self {
            Backend::Sqp => "sqp",
            Backend::SqpCraft => "sqp-craft",
            Backend::Ipopt => "ipopt",
        }
    }

    /// The backend of a name given by [`as_str`](Self::as_str), if any.
    pub fn from_name(name: &str) -> Option<Self> {
        [Backend::Sqp, Backend::SqpCraft, Backend::Ipopt]
            .into_iter()
            .find(|b| b.as_str() == name)
    }

    /// Whether this build can run the backend (Ipopt needs the `ipopt` feature).
    pub fn is_available(self) -> bool {
        match self {
            Backend::Sqp | Backend::SqpCraft => true,
            Backend::Ipopt => cfg!(feature = "ipopt"),
        }
    }
}

impl std::fmt::Display for Backend {
    /// The name a task file uses ([`Backend::as_str`]).
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// A backend-specific option value (see [`SolverSettings::ipopt_options`]).
#[derive(Debug, Clone, PartialEq)]
pub enum OptionValue {
    /// An integer option.
    Int(i32),
    /// A real option.
    Num(f64),
    /// A string option.
    Str(String),
}

/// Settings of one solve. Defaults (see [`Default`]): SQP backend, 500 iterations, no time
/// limit, optimality tolerance 1e-6, constraint tolerance 1e-6, silent, elastic mode on.
#[derive(Debug, Clone, PartialEq)]
pub struct SolverSettings {
    /// The optimiser.
    pub backend: Backend,
    /// Largest number of major iterations (SQP steps / Ipopt iterations). Default 500.
    pub max_iterations: usize,
    /// Wall-clock budget for the solve, s; `f64::INFINITY` for none (default).
    pub max_time_s: f64,
    /// Optimality tolerance. SQP: absolute stationarity ‖∇f + Jᵀλ + ν‖∞ and complementarity;
    /// Ipopt: its (scaled) overall NLP error `tol`. Default 1e-6.
    pub tolerance: f64,
    /// Largest absolute bound violation of any constraint row or variable accepted at
    /// convergence, in the rows' units. SQP: `feasibility_tolerance`; Ipopt: `constr_viol_tol`.
    /// Default 1e-6.
    pub constraint_tolerance: f64,
    /// Let the backend print its iteration log (Ipopt print level 5, SQP progress lines on
    /// stderr). Default false.
    pub verbose: bool,
    /// SQP only: solve every step QP in ℓ1-elastic mode, so an inconsistent linearisation
    /// never stops the solve and an infeasible problem ends as `LocallyInfeasible`. Default true.
    pub sqp_elastic_mode: bool,
    /// SQP only: the initial BFGS Hessian is this times the identity. Default 0.3: on the
    /// lifting problems 1.0 took ≈ 30 % more iterations to the same optimum (measured on the
    /// example task at z = −0.5…2; 0.01–0.1 were faster still but fell into a worse local
    /// optimum at one z).
    pub sqp_initial_hessian_scale: f64,
    /// SQP only (ours and sqp-craft's), in elastic mode: the ℓ1 weight γ of the step QPs'
    /// elastic rows starts at this times max(1, ‖∇f(x₀)‖∞) and rises ×10 at an infeasible
    /// stationary point. Default 10³. The certification starts' step QPs, at infeasible z, are
    /// LP-like (γ dominates B) and their active-set walk shortens with γ: measured 2026-12-17
    /// on the study and the 200 random tasks (BENCHMARKS.md, "The elastic weight
    /// and a coarse grid first, sixteenth session"), 10³ instead of 10⁴ took 11 % less CPU in all and moved 3 of 219 z*.
    pub sqp_elastic_weight: f64,
    /// SQP only: when the problem offers an objective-Hessian approximation G
    /// ([`Nlp::objective_hessian_approximation`], e.g. the Gauss–Newton matrix of a
    /// sum-of-squares objective), use the structured quasi-Newton matrix B = G(x) + A, with A
    /// a damped-BFGS estimate of the rest (the constraints' curvature), instead of plain
    /// BFGS. Problems without one are solved as before. Default true.
    pub sqp_gauss_newton: bool,
    /// Our SQP only: where the last line search accepted its first trial, ask for the next
    /// first trial's derivatives with its values in one evaluation ([`Request::trial`]), which
    /// on the lifting problems costs what the derivatives alone cost; accepted, the point needs
    /// no second evaluation. The iterates are the same bit for bit either way; only the
    /// evaluation count and the time change. Default true.
    pub sqp_trial_derivatives: bool,
    /// Ipopt only: extra options passed verbatim after ours (e.g. `("mu_strategy",
    /// Str("adaptive"))`). An option Ipopt rejects makes the solve `Failed`. Default none.
    pub ipopt_options: Vec<(String, OptionValue)>,
}

impl Default for SolverSettings {
    fn default() -> Self {
        Self {
            backend: Backend::Sqp,
            max_iterations: 500,
            max_time_s: f64::INFINITY,
            tolerance: 1e-6,
            constraint_tolerance: 1e-6,
            verbose: false,
            sqp_elastic_mode: true,
            sqp_initial_hessian_scale: 0.3,
            sqp_elastic_weight: 1e3,
            sqp_gauss_newton: true,
            sqp_trial_derivatives: true,
            ipopt_options: Vec::new(),
        }
    }
}

/// How a solve ended, in our words (the backend's own word is [`Solution::backend_status`]).
#[derive(Debug, Clone, PartialEq)]
pub enum SolveStatus {
    /// The backend reports a first-order KKT point within the tolerances.
    Converged,
    /// Ipopt only: stopped at its looser "acceptable" tolerances (`Solved_To_Acceptable_Level`
    /// or `Feasible_Point_Found`). Check [`Solution::max_constraint_violation`].
    Acceptable,
    /// The backend stopped at a point that minimises the constraint violation locally without
    /// reaching feasibility (SQP elastic `locally_infeasible` or `linear_infeasible`; Ipopt
    /// `Infeasible_Problem_Detected`). Not a proof of global infeasibility.
    LocallyInfeasible,
    /// The iteration (or callback) budget ran out.
    MaxIterations,
    /// The time budget ran out.
    MaxTime,
    /// Anything else: the backend failed, was unavailable, rejected the problem, or a callback
    /// panicked. The string says why.
    Failed(String),
}

impl SolveStatus {
    /// True for [`SolveStatus::Converged`] only.
    pub fn is_converged(&self) -> bool {
        matches!(self, SolveStatus::Converged)
    }
}

/// Result of [`solve`].
#[derive(Debug, Clone, PartialEq)]
pub struct Solution {
    /// Our status.
    pub status: SolveStatus,
    /// The backend's own status word (e.g. "converged", "Solve_Succeeded").
    pub backend_status: String,
    /// Which backend ran.
    pub backend: Backend,
    /// The returned point (x0, clipped into the bounds, if the backend produced none).
    pub x: Vec<f64>,
    /// f(x), evaluated by us at `x`.
    pub objective: f64,
    /// Constraint multipliers λ (length m, sign convention in the module docs), if the backend
    /// gave them.
    pub constraint_multipliers: Option<Vec<f64>>,
    /// Variable-bound multipliers ν (length n, same convention), if the backend gave them.
    pub bound_multipliers: Option<Vec<f64>>,
    /// Major iterations taken.
    pub iterations: usize,
    /// Number of [`Nlp::evaluate_all`] calls made for the backend (values or derivatives).
    pub evaluations: usize,
    /// Wall-clock time of the whole call, s.
    pub solve_time_s: f64,
    /// Largest absolute bound violation of any constraint row or variable at `x`, computed by
    /// us by evaluating the problem at `x` (in the rows' units; NaN if c(x) is not finite).
    pub max_constraint_violation: f64,
}

impl Solution {
    /// True if the status is `Converged` and our own violation check at `x` is within `tol`.
    pub fn is_feasible_optimum(&self, tol: f64) -> bool {
        self.status.is_converged() && self.max_constraint_violation <= tol
    }
}

/// A start point with optional multipliers from an earlier solve (same convention as
/// [`Solution`]). Our SQP takes the multipliers' active rows as its first QP's warm rows and,
/// when `hessian` is given, starts its quasi-Newton matrix there (else afresh); Ipopt uses the
/// multipliers, when both are given, for a warm-started interior point.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct WarmStart {
    /// Start point (length n).
    pub x: Vec<f64>,
    /// Constraint multipliers λ (length m).
    pub constraint_multipliers: Option<Vec<f64>>,
    /// Variable-bound multipliers ν (length n).
    pub bound_multipliers: Option<Vec<f64>>,
    /// Our SQP's quasi-Newton matrix B to start from (dense n × n, row-major, symmetric
    /// positive definite; units of the Lagrangian's Hessian), e.g. the final B of an earlier
    /// solve of the same variables handed back by [`solve_warm_keeping_hessian`] (a dense
    /// refinement's re-solve: the same variables and more rows). Used by [`Backend::Sqp`] only,
    /// and only when it has n² finite entries; otherwise, and at every reset, B starts at
    /// `sqp_initial_hessian_scale`·I. This changes the path of the solve, hence possibly its
    /// end point within the tolerances.
    pub hessian: Option<Vec<f64>>,
}

impl WarmStart {
    /// A warm start from a previous solution: its point and multipliers.
    pub fn from_solution(solution: &Solution) -> Self {
        Self {
            x: solution.x.clone(),
            constraint_multipliers: solution.constraint_multipliers.clone(),
            bound_multipliers: solution.bound_multipliers.clone(),
            hessian: None,
        }
    }
}

/// Solve `nlp` from `x0` with `settings`. Never panics: a bad problem, an unavailable backend or
/// a panicking callback gives [`SolveStatus::Failed`]. `x0` is clipped into the variable bounds.
/// Same as [`Solver::solve`] on a fresh [`Solver`]; the workspace buffers are this thread's,
/// kept between calls (nothing but buffers carries over, so the result is the same), so a
/// search that calls `solve` many times on same-sized problems allocates no workspace after the
/// first.
pub fn solve(nlp: &mut dyn Nlp, x0: &[f64], settings: &SolverSettings) -> Solution {
    let warm = WarmStart {
        x: x0.to_vec(),
        ..WarmStart::default()
    };
    solve_warm(nlp, &warm, settings)
}

/// [`solve`] from a [`WarmStart`] (point and, for Ipopt and our SQP, multipliers).
pub fn solve_warm(nlp: &mut dyn Nlp, warm: &WarmStart, settings: &SolverSettings) -> Solution {
    with_thread_workspace(|workspace| solve_with(workspace, nlp, warm, settings))
}

/// `f` with this thread's workspace, taken out for it (a solve nested in a callback finds an
/// empty one) and put back.
fn with_thread_workspace<T>(f: impl FnOnce(&mut dense_sqp::Workspace) -> T) -> T {
    let mut workspace = THREAD_WORKSPACE.with(|w| w.take());
    let out = f(&mut workspace);
    THREAD_WORKSPACE.with(|w| w.replace(workspace));
    out
}

/// [`solve_warm`], also handing back our SQP's final quasi-Newton matrix B in `hessian`
/// (dense n × n, row-major; the matrix its next step would have used, after the update at the
/// last accepted iterate), to start a later solve of the same variables from
/// ([`WarmStart::hessian`]). `hessian` is left empty when [`Backend::Sqp`] did not run or ended
/// before forming B (e.g. an undefined start point).
pub fn solve_warm_keeping_hessian(
    nlp: &mut dyn Nlp,
    warm: &WarmStart,
    settings: &SolverSettings,
    hessian: &mut Vec<f64>,
) -> Solution {
    with_thread_workspace(|workspace| {
        // Forgotten first: only a run of our SQP in this solve forms it again.
        workspace.forget_hessian();
        let solution = solve_with(workspace, nlp, warm, settings);
        hessian.clear();
        if let Some(b) = workspace.final_hessian() {
            hessian.extend_from_slice(b);
        }
        solution
    })
}

thread_local! {
    /// The workspace of [`solve`] and [`solve_warm`] on this thread.
    static THREAD_WORKSPACE: std::cell::RefCell<dense_sqp::Workspace> =
        std::cell::RefCell::new(dense_sqp::Workspace::default());
}

/// A solver that keeps its workspaces (QP factors, dense Jacobian, BFGS matrix buffers)
/// between solves, so that many solves of same-sized problems (a percentile search) allocate
/// nothing after the first. Results are identical to [`solve`]: nothing but buffers carries
/// over (no iterate, Hessian or active set unless given in a [`WarmStart`]).
#[derive(Debug, Default, Clone)]
pub struct Solver {
    sqp: dense_sqp::Workspace,
}

impl Solver {
    /// A solver with empty workspaces.
    pub fn new() -> Self {
        Self::default()
    }

    /// [`solve`] with this solver's workspaces.
    pub fn solve(&mut self, nlp: &mut dyn Nlp, x0: &[f64], settings: &SolverSettings) -> Solution {
        let warm = WarmStart {
            x: x0.to_vec(),
            ..WarmStart::default()
        };
        self.solve_warm(nlp, &warm, settings)
    }

    /// [`solve_warm`] with this solver's workspaces. Our SQP takes the point and, when both
    /// multiplier vectors are given, tries the rows they mark active first in its first QP
    /// (this changes the work, not the answer of that QP).
    pub fn solve_warm(
        &mut self,
        nlp: &mut dyn Nlp,
        warm: &WarmStart,
        settings: &SolverSettings,
    ) -> Solution {
        solve_with(&mut self.sqp, nlp, warm, settings)
    }
}

fn solve_with(
    workspace: &mut dense_sqp::Workspace,
    nlp: &mut dyn Nlp,
    warm: &WarmStart,
    settings: &SolverSettings,
) -> Solution {
    let began = Instant::now();
    let fail = |x: Vec<f64>, reason: String| BackendResult {
        status: SolveStatus::Failed(reason.clone()),
        backend_status: reason,
        x,
        constraint_multipliers: None,
        bound_multipliers: None,
        iterations: 0,
        evaluations: 0,
    };
    let outcome = catch_unwind(AssertUnwindSafe(|| -> Result<BackendResult, String> {
        let problem = ProblemData::new(&*nlp, &warm.x, settings)?;
        let result = match settings.backend {
            Backend::Sqp => dense_sqp::solve(workspace, nlp, &problem, warm, settings),
            Backend::SqpCraft => sqp_craft::solve(nlp, &problem, warm, settings),
            #[cfg(feature = "ipopt")]
            Backend::Ipopt => ipopt::solve(nlp, &problem, warm, settings),
            #[cfg(not(feature = "ipopt"))]
            Backend::Ipopt => Err("the Ipopt backend needs cargo feature \"ipopt\"".to_string()),
        };
        Ok(result.unwrap_or_else(|reason| fail(problem.x0.clone(), reason)))
    }));
    let result = match outcome {
        Ok(Ok(r)) => r,
        Ok(Err(reason)) => fail(warm.x.clone(), reason),
        Err(panic) => fail(warm.x.clone(), format!("panic: {}", panic_message(&*panic))),
    };
    finish(nlp, result, settings.backend, began)
}

/// What a backend returns before we check the point ourselves.
pub(crate) struct BackendResult {
    pub status: SolveStatus,
    pub backend_status: String,
    pub x: Vec<f64>,
    pub constraint_multipliers: Option<Vec<f64>>,
    pub bound_multipliers: Option<Vec<f64>>,
    pub iterations: usize,
    pub evaluations: usize,
}

/// The validated static data of a problem: sizes, bounds, Jacobian structure, start point.
pub(crate) struct ProblemData {
    pub n: usize,
    pub m: usize,
    pub x_lower: Vec<f64>,
    pub x_upper: Vec<f64>,
    pub c_lower: Vec<f64>,
    pub c_upper: Vec<f64>,
    /// The Jacobian structure ([`Nlp::shared_jacobian_structure`]).
    pub structure: Arc<Vec<(usize, usize)>>,
    /// The start point clipped into the bounds.
    pub x0: Vec<f64>,
}

impl ProblemData {
    fn new(nlp: &dyn Nlp, x0: &[f64], settings: &SolverSettings) -> Result<Self, String> {
        let (n, m) = (nlp.n_vars(), nlp.n_cons());
        if n == 0 {
            return Err("the problem has no variables".into());
        }
        if x0.len() != n {
            return Err(format!(
                "start point has {} entries, the problem {n}",
                x0.len()
            ));
        }
        if let Some(i) = x0.iter().position(|v| !v.is_finite()) {
            return Err(format!("start point entry {i} is {}", x0[i]));
        }
        // The SQP backends' own settings (ours and sqp-craft's read both), checked alike.
        let sqp = matches!(settings.backend, Backend::Sqp | Backend::SqpCraft);
        let sqp_settings = [
            (
                "sqp_initial_hessian_scale",
                settings.sqp_initial_hessian_scale,
            ),
            ("sqp_elastic_weight", settings.sqp_elastic_weight),
        ];
        for (name, v) in [
            ("tolerance", settings.tolerance),
            ("constraint_tolerance", settings.constraint_tolerance),
        ]
        .into_iter()
        .chain(sqp_settings.into_iter().filter(|_| sqp))
        {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!("{name} must be finite and > 0, got {v}"));
            }
        }
        if settings.max_time_s.is_nan() || settings.max_time_s < 0.0 {
            return Err(format!(
                "max_time_s must be ≥ 0 (or infinite), got {}",
                settings.max_time_s
            ));
        }
        let (mut x_lower, mut x_upper) = (vec![0.0; n], vec![0.0; n]);
        nlp.var_bounds(&mut x_lower, &mut x_upper);
        let (mut c_lower, mut c_upper) = (vec![0.0; m], vec![0.0; m]);
        nlp.con_bounds(&mut c_lower, &mut c_upper);
        check_bounds(&x_lower, &x_upper, "variable")?;
        check_bounds(&c_lower, &c_upper, "constraint")?;
        let structure = nlp.shared_jacobian_structure();
        check_structure(&structure, m, n)?;
        let x0 = x0
            .iter()
            .zip(x_lower.iter().zip(&x_upper))
            .map(|(&v, (&l, &u))| v.clamp(l, u))
            .collect();
        Ok(Self {
            n,
            m,
            x_lower,
            x_upper,
            c_lower,
            c_upper,
            structure,
            x0,
        })
    }
}

/// How many shared Jacobian structures a thread remembers as checked ([`check_structure`]):
/// as many as the SQP workspace keeps prepared, for the same alternation of structures.
const CHECKED_STRUCTURES: usize = dense_sqp::PREPARED_STRUCTURES;

thread_local! {
    /// The shared Jacobian structures this thread last found inside their m × n matrix, with
    /// m and n, most recently used first. While a `Weak` lives, the allocation is neither
    /// freed nor changed (`Arc::get_mut` refuses, `Arc::make_mut` moves the data elsewhere),
    /// so a live one at the same address is the same structure.
    static CHECKED: std::cell::RefCell<[CheckedStructure; CHECKED_STRUCTURES]> =
        const { std::cell::RefCell::new([const { (std::sync::Weak::new(), 0, 0) }; CHECKED_STRUCTURES]) };
}

/// A checked structure, its m and n.
type CheckedStructure = (std::sync::Weak<Vec<(usize, usize)>>, usize, usize);

/// Every entry of `structure` inside the m × n matrix. A structure the problem keeps and
/// shares ([`Nlp::shared_jacobian_structure`]: ≈ 30 000 entries on the lifting problems) is
/// checked on its first solve on a thread, and again only once [`CHECKED_STRUCTURES`] others
/// have been checked since its last solve there.
fn check_structure(structure: &Arc<Vec<(usize, usize)>>, m: usize, n: usize) -> Result<(), String> {
    let checked = CHECKED.with(|c| {
        let mut c = c.borrow_mut();
        let found = c.iter().position(|(known, km, kn)| {
            (*km, *kn) == (m, n)
                && known.strong_count() > 0
                && std::ptr::eq(known.as_ptr(), Arc::as_ptr(structure))
        });
        if let Some(k) = found {
            c[..=k].rotate_right(1);
        }
        found.is_some()
    });
    if checked {
        return Ok(());
    }
    if let Some(&(r, c)) = structure.iter().find(|&&(r, c)| r >= m || c >= n) {
        return Err(format!(
            "Jacobian structure entry ({r}, {c}) is outside the {m} × {n} matrix"
        ));
    }
    // Only a structure held elsewhere too (the problem's) can come back.
    if Arc::strong_count(structure) > 1 {
        CHECKED.with(|c| {
            let mut c = c.borrow_mut();
            c.rotate_right(1);
            c[0] = (Arc::downgrade(structure), m, n);
        });
    }
    Ok(())
}

fn check_bounds(lower: &[f64], upper: &[f64], what: &str) -> Result<(), String> {
    for (i, (&l, &u)) in lower.iter().zip(upper).enumerate() {
        let ok = !l.is_nan() && !u.is_nan() && l <= u && l < f64::INFINITY && u > f64::NEG_INFINITY;
        if !ok {
            return Err(format!(
                "{what} bound {i}: lower {l}, upper {u}; need lower ≤ upper, no NaN"
            ));
        }
    }
    Ok(())
}

/// Largest violation of `lower ≤ v ≤ upper` (0 when all hold; NaN if a value is not finite).
pub(crate) fn bound_violation(v: &[f64], lower: &[f64], upper: &[f64]) -> f64 {
    match largest_excess(v, lower, upper) {
        (worst, true) => worst,
        (_, false) => f64::NAN,
    }
}

/// The largest of +0.0 and every `lower_i − v_i` and `v_i − upper_i` that is not NaN (a NaN
/// value adds nothing), and whether every value is finite.
///
/// Eight lanes, each keeping the largest term it has seen (a term replaces it only when
/// strictly larger), then the lanes in order: a maximum does not depend on the order, so the
/// result has the bits of one running maximum from +0.0 (`worst = worst.max(l − x).max(x − u)`;
/// a zero result is +0.0, as no lane takes a −0.0). The running maximum was a chain of two
/// dependent `max` per row, the SQP's largest own cost after the step QP on the lifting
/// problems (≈ 2.6 % of the certified search; BENCHMARKS.md, "The SQP's own row passes,
/// eighteenth session").
pub(crate) fn largest_excess(v: &[f64], lower: &[f64], upper: &[f64]) -> (f64, bool) {
    #[inline(always)]
    fn keep(worst: f64, d: f64) -> f64 {
        if d > worst {
            d
        } else {
            worst
        }
    }
    let count = v.len().min(lower.len()).min(upper.len());
    let (v, lower, upper) = (&v[..count], &lower[..count], &upper[..count]);
    let mut lanes = [0.0_f64; 8];
    let mut finite = true;
    let blocks = v
        .chunks_exact(8)
        .zip(lower.chunks_exact(8))
        .zip(upper.chunks_exact(8));
    for ((x, l), u) in blocks {
        for j in 0..8 {
            finite &= x[j].is_finite();
            lanes[j] = keep(keep(lanes[j], l[j] - x[j]), x[j] - u[j]);
        }
    }
    let mut worst = 0.0_f64;
    for i in count / 8 * 8..count {
        finite &= v[i].is_finite();
        worst = keep(keep(worst, lower[i] - v[i]), v[i] - upper[i]);
    }
    (lanes.into_iter().fold(worst, keep), finite)
}

/// Evaluate f and c at the backend's point ourselves and assemble the [`Solution`].
fn finish(nlp: &mut dyn Nlp, r: BackendResult, backend: Backend, began: Instant) -> Solution {
    let check = catch_unwind(AssertUnwindSafe(|| {
        let (n, m) = (nlp.n_vars(), nlp.n_cons());
        if r.x.len() != n {
            return (f64::NAN, f64::NAN);
        }
        let (mut xl, mut xu) = (vec![0.0; n], vec![0.0; n]);
        nlp.var_bounds(&mut xl, &mut xu);
        let (mut cl, mut cu) = (vec![0.0; m], vec![0.0; m]);
        nlp.con_bounds(&mut cl, &mut cu);
        let mut f = f64::NAN;
        let mut c = vec![f64::NAN; m];
        nlp.evaluate_all(
            &r.x,
            Request::default().objective(&mut f).constraints(&mut c),
        );
        let viol = bound_violation(&r.x, &xl, &xu).max(bound_violation(&c, &cl, &cu));
        // f64::max ignores NaN; keep a NaN from c visible.
        let viol = if c.iter().all(|v| v.is_finite()) {
            viol
        } else {
            f64::NAN
        };
        (f, viol)
    }));
    let (objective, max_constraint_violation, status) = match check {
        Ok((f, v)) => (f, v, r.status),
        Err(panic) => (
            f64::NAN,
            f64::NAN,
            SolveStatus::Failed(format!(
                "panic while evaluating the returned point: {}",
                panic_message(&*panic)
            )),
        ),
    };
    Solution {
        status,
        backend_status: r.backend_status,
        backend,
        x: r.x,
        objective,
        constraint_multipliers: r.constraint_multipliers,
        bound_multipliers: r.bound_multipliers,
        iterations: r.iterations,
        evaluations: r.evaluations,
        solve_time_s: began.elapsed().as_secs_f64(),
        max_constraint_violation,
    }
}

/// The message of a caught panic payload.
pub(crate) fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "unknown panic payload".to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::{bound_violation, largest_excess};

    /// The one running maximum [`bound_violation`] replaced.
    fn sequential(v: &[f64], lower: &[f64], upper: &[f64]) -> f64 {
        let mut worst = 0.0_f64;
        for ((&x, &l), &u) in v.iter().zip(lower).zip(upper) {
            if !x.is_finite() {
                return f64::NAN;
            }
            worst = worst.max(l - x).max(x - u);
        }
        worst
    }

    /// The stall watch's violation measure [`largest_excess`] replaced (its NaN rows count 0).
    fn stall_measure(v: &[f64], lower: &[f64], upper: &[f64]) -> f64 {
        v.iter()
            .zip(lower.iter().zip(upper))
            .map(|(c, (l, u))| (l - c).max(c - u).max(0.0))
            .fold(0.0, f64::max)
    }

    #[test]
    fn the_lanes_give_the_running_maximum_bit_for_bit() {
        let mut state = 0x9e37_79b9_7f4a_7c15_u64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        // Values on and off their bounds, signed zeros, infinite bounds, equal bounds.
        let pick = |r: u64| -> f64 {
            match r % 9 {
                0 => 0.0,
                1 => -0.0,
                2 => f64::INFINITY,
                3 => f64::NEG_INFINITY,
                4 => 1.0,
                _ => (r >> 11) as f64 / (1u64 << 53) as f64 * 4.0 - 2.0,
            }
        };
        for len in [0, 1, 7, 8, 9, 16, 23, 100, 1_701] {
            for _ in 0..50 {
                let (mut v, mut lower, mut upper) = (vec![], vec![], vec![]);
                for _ in 0..len {
                    let (a, b) = (pick(next()), pick(next()));
                    let (l, u) = match (a.min(b), a.max(b)) {
                        (l, _) if l == f64::INFINITY => (0.0, l),
                        (_, u) if u == f64::NEG_INFINITY => (u, 0.0),
                        lu => lu,
                    };
                    let x = match next() % 5 {
                        0 => l,
                        1 => u,
                        _ => pick(next()) * 0.5,
                    };
                    let x = if x.is_finite() { x } else { -0.0 };
                    v.push(x);
                    lower.push(l);
                    upper.push(u);
                }
                let (want, got) = (
                    sequential(&v, &lower, &upper),
                    bound_violation(&v, &lower, &upper),
                );
                assert_eq!(want.to_bits(), got.to_bits(), "{v:?} {lower:?} {upper:?}");
                // The stall watch's measure: NaN values add nothing.
                let mut w = v.clone();
                let plain = stall_measure(&w, &lower, &upper);
                assert_eq!(
                    plain.to_bits(),
                    largest_excess(&w, &lower, &upper).0.to_bits()
                );
                if len > 0 {
                    w[(next() % len as u64) as usize] = f64::NAN;
                    let with_nan = stall_measure(&w, &lower, &upper);
                    assert_eq!(
                        with_nan.to_bits(),
                        largest_excess(&w, &lower, &upper).0.to_bits()
                    );
                }
                if len > 0 {
                    let k = (next() % len as u64) as usize;
                    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                        let mut w = v.clone();
                        w[k] = bad;
                        assert!(bound_violation(&w, &lower, &upper).is_nan());
                        assert!(sequential(&w, &lower, &upper).is_nan());
                    }
                }
            }
        }
    }
}
