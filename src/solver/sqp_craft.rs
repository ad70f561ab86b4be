//! Backend A: sqp-craft 0.17 native SQP (dense damped BFGS, L1 merit, elastic mode) with the
//! sqp-craft-activeset Goldfarb–Idnani QP.

use sqp_craft::{
    Bounds, CancellationToken, Control, CsrPattern, Error as SqpError, NlpProblem, Options,
    ProblemSpec, Progress, Result as SqpResult, SqpSolver, Status,
};
use sqp_craft_activeset::ActiveSetQp;
use sqp_craft_solver::{NativeSqp, SqpOptions};

use super::evaluator::Evaluator;
use super::{BackendResult, Nlp, ProblemData, SolveStatus, SolverSettings, WarmStart};

/// Elastic-weight increases after which a stall at an infeasible point counts as local
/// infeasibility (see [`map_status`]).
const INFEASIBLE_AFTER_INCREASES: u64 = 3;

/// Our status for sqp-craft's. One refinement: in elastic mode, sqp-craft raises the elastic
/// weight ×10 each time it finds a stationary point of f + γ·violation with rows still
/// violated, and reports `locally_infeasible` after the sixth raise; at weights ≳ 10⁹ the
/// absolute stationarity test can drown in rounding, and it reports `stalled` / `no_descent`
/// / `line_search_failure` at the same point instead. After at least
/// [`INFEASIBLE_AFTER_INCREASES`] raises with the returned point still violating a row by more
/// than the constraint tolerance, we report that as [`SolveStatus::LocallyInfeasible`] (the
/// backend's own word stays in `backend_status`).
pub(crate) fn map_status(
    status: Status,
    message: &str,
    elastic_weight_increases: u64,
    infeasible_point: bool,
) -> SolveStatus {
    match status {
        Status::Stalled | Status::NoDescent | Status::LineSearchFailure
            if elastic_weight_increases >= INFEASIBLE_AFTER_INCREASES && infeasible_point =>
        {
            SolveStatus::LocallyInfeasible
        }
        Status::Converged => SolveStatus::Converged,
        Status::LocallyInfeasible | Status::LinearInfeasible => SolveStatus::LocallyInfeasible,
        Status::IterationLimit | Status::EvaluationLimit => SolveStatus::MaxIterations,
        Status::TimeLimit => SolveStatus::MaxTime,
        other => SolveStatus::Failed(format!("sqp-craft {}: {message}", other.as_str())),
    }
}

/// The Jacobian structure in sqp-craft's CSR form, and where each of our entries goes.
struct Csr {
    pattern: CsrPattern,
    /// `slot[k]`: CSR position of our structure entry k (duplicates share a slot).
    slot: Vec<usize>,
}

impl Csr {
    fn new(m: usize, n: usize, structure: &[(usize, usize)]) -> Self {
        let mut order: Vec<usize> = (0..structure.len()).collect();
        order.sort_by_key(|&k| structure[k]);
        let mut indptr = vec![0usize; m + 1];
        let mut indices = Vec::with_capacity(structure.len());
        let mut slot = vec![0usize; structure.len()];
        let mut last: Option<(usize, usize)> = None;
        for &k in &order {
            let (r, c) = structure[k];
            if last != Some((r, c)) {
                indices.push(c);
                indptr[r + 1] += 1;
                last = Some((r, c));
            }
            slot[k] = indices.len() - 1;
        }
        for r in 0..m {
            indptr[r + 1] += indptr[r];
        }
        Self {
            pattern: CsrPattern {
                rows: m,
                cols: n,
                indptr,
                indices,
            },
            slot,
        }
    }
}

struct Adapter<'a, 'b> {
    eval: Evaluator<'a>,
    slot: &'b [usize],
}

impl NlpProblem for Adapter<'_, '_> {
    fn functions(&mut self, x: &[f64], constraints: &mut [f64]) -> SqpResult<f64> {
        match self.eval.values(x) {
            Some((f, c)) => {
                constraints.copy_from_slice(c);
                Ok(f)
            }
            None => Err(SqpError::UndefinedPoint(
                "objective or constraints not finite".into(),
            )),
        }
    }

    fn derivatives(
        &mut self,
        x: &[f64],
        gradient: &mut [f64],
        jacobian: &mut [f64],
    ) -> SqpResult<()> {
        match self.eval.derivatives(x) {
            Some((g, j)) => {
                gradient.copy_from_slice(g);
                jacobian.fill(0.0);
                for (&s, &v) in self.slot.iter().zip(j) {
                    jacobian[s] += v;
                }
                Ok(())
            }
            None => Err(SqpError::UndefinedPoint(
                "gradient or Jacobian not finite".into(),
            )),
        }
    }
}

pub(crate) fn solve(
    nlp: &mut dyn Nlp,
    problem: &ProblemData,
    _warm: &WarmStart,
    settings: &SolverSettings,
) -> Result<BackendResult, String> {
    let csr = Csr::new(problem.m, problem.n, &problem.structure);
    let spec = ProblemSpec::new(
        Bounds::new(problem.x_lower.clone(), problem.x_upper.clone()),
        Bounds::new(problem.c_lower.clone(), problem.c_upper.clone()),
        csr.pattern.clone(),
    )
    .map_err(|e| format!("sqp-craft rejected the problem: {e}"))?;
    let max_iterations = settings.max_iterations as u64;
    let sqp_settings = SqpOptions {
        max_iterations,
        max_callback_calls: max_iterations.saturating_mul(50).max(2000),
        time_limit_seconds: settings
            .max_time_s
            .is_finite()
            .then_some(settings.max_time_s),
        stationarity_tolerance: settings.tolerance,
        complementarity_tolerance: settings.tolerance,
        elastic_mode: settings.sqp_elastic_mode,
        elastic_weight: settings.sqp_elastic_weight,
        qp_max_iterations: 5000,
        initial_hessian_scale: settings.sqp_initial_hessian_scale,
        ..SqpOptions::default()
    };
    let options = Options {
        feasibility_tolerance: settings.constraint_tolerance,
        threads: 1,
    };
    let mut solver = NativeSqp::<ActiveSetQp> {
        qp: ActiveSetQp::default(),
        settings: sqp_settings,
    };
    let nnz = problem.structure.len();
    let mut adapter = Adapter {
        eval: Evaluator::new(nlp, problem.n, problem.m, nnz),
        slot: &csr.slot,
    };
    let mut print = |p: &Progress| -> SqpResult<Control> {
        eprintln!(
            "sqp {:4}  f = {:.10e}  violation = {:.3e}",
            p.iteration, p.objective, p.primal_violation
        );
        Ok(Control::Continue)
    };
    let observer: Option<&mut dyn sqp_craft::Observer> = if settings.verbose {
        Some(&mut print)
    } else {
        None
    };
    let result = solver
        .solve(
            &spec,
            &mut adapter,
            &problem.x0,
            &options,
            &CancellationToken::default(),
            observer,
        )
        .map_err(|e| format!("sqp-craft: {e}"))?;
    let multipliers = result.multipliers.as_ref();
    let infeasible_point = result
        .evaluation
        .as_ref()
        .is_some_and(|e| e.primal_violation > settings.constraint_tolerance);
    Ok(BackendResult {
        status: map_status(
            result.status,
            &result.message,
            result.report.elastic_weight_increases,
            infeasible_point,
        ),
        backend_status: result.status.as_str().to_string(),
        x: result
            .candidate
            .clone()
            .unwrap_or_else(|| problem.x0.clone()),
        // sqp-craft: ∇f = Jᵀλ + z; ours: ∇f + Jᵀλ + ν = 0.
        constraint_multipliers: multipliers.map(|mu| mu.constraints.iter().map(|v| -v).collect()),
        bound_multipliers: multipliers.map(|mu| mu.variables.iter().map(|v| -v).collect()),
        iterations: result.iterations as usize,
        evaluations: adapter.eval.evaluations,
    })
}
