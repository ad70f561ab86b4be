//! Pieces shared by the task-based commands: loading a task with command-line overrides and
//! printing a prediction (its result files are written by `dynlift::api::write_prediction_dir`).

use dynlift::lifting::task::{check_z, z_of_percentile};
use dynlift::lifting::{Parameterisation, Prediction, Task};
use std::fmt::Write as _;
use std::path::Path;

/// `--json` and the optimisation overrides, as the task commands take them.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct JsonAndOverrides {
    /// Print the result as one JSON object.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub overrides: OptimisationOverrides,
}

/// Overrides of a task's optimisation settings.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct OptimisationOverrides {
    /// Formulation: reduced (feet fixed exactly) or paper (all 10 DOF as splines).
    #[arg(long, value_parser = ["reduced", "paper"])]
    pub formulation: Option<String>,
    /// Solver backend: sqp (default), sqp-craft (the sqp-craft crate, for comparison) or ipopt
    /// (needs a build with --features ipopt).
    #[arg(long, value_parser = ["sqp", "sqp-craft", "ipopt"])]
    pub backend: Option<String>,
    /// B-spline control points per DOF (4–20).
    #[arg(long)]
    pub control_points: Option<usize>,
    /// Time grid points (odd, 5–401).
    #[arg(long)]
    pub grid_points: Option<usize>,
    /// Wall-time cap of each solve, s.
    #[arg(long)]
    pub max_time: Option<f64>,
    /// Strength database: a built-in name (`dynlift strength show --db NAME`; default-male,
    /// static-male, female-18-25, male-paper-sources, … listed in data/strength/README.md) or a
    /// TOML file.
    #[arg(long)]
    pub db: Option<String>,
}

/// The worker's strength, as a z-score or a percentile (exactly one).
#[derive(clap::Args, Debug, Clone)]
#[group(required = true, multiple = false)]
pub struct StrengthLevel {
    /// Strength z-score of the worker (−3 to 5).
    #[arg(long, allow_negative_numbers = true)]
    z: Option<f64>,
    /// Strength percentile of the worker, % (0.135–99.99997: z from −3 to 5).
    #[arg(long)]
    percentile: Option<f64>,
}

impl StrengthLevel {
    /// The z-score, checked (a percentile is mapped into the same z range).
    pub fn z(&self) -> anyhow::Result<f64> {
        Ok(match (self.z, self.percentile) {
            (Some(z), _) => check_z("--z", "z", z)?,
            (None, Some(p)) => z_of_percentile("--percentile", "percentile", p)?,
            (None, None) => anyhow::bail!("give --z or --percentile"),
        })
    }
}

/// Load a task file and apply overrides (re-checked as if they were in the file).
pub fn load_task(path: &Path, o: &OptimisationOverrides) -> anyhow::Result<Task> {
    let mut task = Task::from_file(path)?;
    let opt = &mut task.optimisation;
    if let Some(f) = &o.formulation {
        opt.formulation = if f == "paper" {
            Parameterisation::Paper
        } else {
            Parameterisation::Reduced
        };
    }
    if let Some(b) = &o.backend {
        opt.backend = dynlift::solver::Backend::from_name(b)
            .ok_or_else(|| anyhow::anyhow!("--backend {b:?}: allowed: sqp, sqp-craft, ipopt"))?;
    }
    if let Some(n) = o.control_points {
        opt.control_points = n;
    }
    if let Some(n) = o.grid_points {
        opt.grid_points = n;
    }
    if let Some(t) = o.max_time {
        opt.max_time_s = t;
    }
    if let Some(db) = &o.db {
        // A database named on the command line is relative to the working directory.
        task.strength.database = dynlift::api::resolve_database_for_tasks(db, "--db")?;
    }
    let source = format!("{} (with command-line overrides)", path.display());
    task.validate(&source)?;
    task.check_runnable(&source)?;
    Ok(task)
}

/// One-paragraph human summary of a prediction.
pub fn describe_prediction(p: &Prediction) -> String {
    let mut s = String::new();
    let status = match &p.status {
        dynlift::lifting::PredictionStatus::Feasible => {
            "feasible (every constraint checked by dynlift)".to_string()
        }
        dynlift::lifting::PredictionStatus::ConvergedButViolated => {
            let (f, v) = p.worst_violation();
            format!(
                "NOT feasible: the solver reported convergence but {} is violated by {v:.3e}",
                f.name()
            )
        }
        dynlift::lifting::PredictionStatus::Infeasible => {
            let (f, v) = p.worst_violation();
            format!(
                "infeasible (solver: {}); largest violation: {} {v:.3e}",
                p.solver_status,
                f.name()
            )
        }
        dynlift::lifting::PredictionStatus::Capped => {
            format!("stopped at the iteration/time cap ({})", p.solver_status)
        }
        dynlift::lifting::PredictionStatus::Failed(why) => format!("solver failed: {why}"),
    };
    writeln!(s, "status: {status}").unwrap();
    writeln!(
        s,
        "z = {:.3}; effort = {:.5} s; {} iterations, {:.1} ms ({}); {} variables, {} constraints",
        p.z,
        p.effort,
        p.iterations,
        p.solve_time_s * 1e3,
        p.backend,
        p.n_vars,
        p.n_cons
    )
    .unwrap();
    let viol: Vec<String> = p
        .violations
        .iter()
        .map(|(f, v)| format!("{} {v:.1e}", f.name()))
        .collect();
    writeln!(
        s,
        "max violation per constraint family: {}",
        viol.join(", ")
    )
    .unwrap();
    if p.active_limits.is_empty() {
        writeln!(s, "no strength limit is active").unwrap();
    } else {
        for a in &p.active_limits {
            writeln!(
                s,
                "active limit: {} ({} limit) from {:.2} s to {:.2} s",
                a.direction, a.limit, a.start_s, a.end_s
            )
            .unwrap();
        }
    }
    if p.strength_out_of_range {
        writeln!(
            s,
            "note: a strength surface was evaluated outside its valid range (clamped)"
        )
        .unwrap();
    }
    s
}

/// Whether `a` and `b` name the same existing file (after links and `..`).
pub fn same_file(a: &Path, b: &Path) -> bool {
    match (std::fs::canonicalize(a), std::fs::canonicalize(b)) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    }
}
