//! `dynlift predict`: the effort-optimal lifting motion of a task at a given strength.

use super::common::{describe_prediction, load_task, JsonAndOverrides, StrengthLevel};
use super::output::NoFeasibleAnswer;
use std::path::PathBuf;

/// Arguments of `dynlift predict`.
#[derive(clap::Args, Debug)]
pub struct PredictArgs {
    /// Task file (TOML, docs/TASK_FORMAT.md).
    task: PathBuf,
    #[command(flatten)]
    strength: StrengthLevel,
    /// Write motion.csv, torques.csv, ground.csv, summary.json and figures here.
    #[arg(long)]
    out: Option<PathBuf>,
    #[command(flatten)]
    common: JsonAndOverrides,
}

pub fn run(args: PredictArgs) -> anyhow::Result<()> {
    let task = load_task(&args.task, &args.common.overrides)?;
    let z = args.strength.z()?;
    let r = dynlift::api::predict(&dynlift::api::PredictRequest {
        task: task.clone(),
        z,
    })?;
    let p = &r.prediction;
    if let Some(dir) = &args.out {
        dynlift::api::write_prediction_dir(dir, &task, p, None::<&()>)?;
    }
    let infeasible = r.infeasible_statement();
    if args.common.json {
        outln!("{}", serde_json::to_string_pretty(&r)?);
    } else {
        if let Some(line) = &infeasible {
            // Say plainly when the asked z is simply below what this lift needs.
            outln!("{line}");
        }
        outln!("strength against: {}", r.population.label);
        for line in p.explanations() {
            outln!("{line}");
        }
        out!("{}", describe_prediction(p));
        if let Some(dir) = &args.out {
            outln!("files written to {}", dir.display());
        }
    }
    if let Some(line) = infeasible {
        // A solve that did not reach a feasible point is a result, not an error, but scripts
        // must be able to tell: exit code 3.
        return Err(NoFeasibleAnswer(format!("{line} (exit code 3)")).into());
    }
    Ok(())
}
