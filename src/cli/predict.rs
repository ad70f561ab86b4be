//! `dynlift predict`: the effort-optimal lifting motion of a task at a given strength.

use super::common::{
    describe_prediction, load_task, write_prediction, JsonAndOverrides, StrengthLevel,
};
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
    let p = dynlift::api::predict(&dynlift::api::PredictRequest {
        task: task.clone(),
        z,
    })?;
    if let Some(dir) = &args.out {
        write_prediction(dir, &task, &p, None::<&()>)?;
    }
    if args.common.json {
        // The prediction with the population its strength is against, as percentile's JSON.
        let mut v = serde_json::to_value(&p)?;
        v["population"] = serde_json::to_value(task.population_used())?;
        outln!("{}", serde_json::to_string_pretty(&v)?);
    } else {
        if !p.is_feasible() {
            // Say plainly when the asked z is simply below what this lift needs.
            let options = dynlift::lifting::PredictOptions::from_task(&task)?;
            if let Some(b) = dynlift::percentile::required_z(&task, z, &options)? {
                outln!("{}", b.statement());
            }
        }
        outln!("strength against: {}", task.population_used().label);
        for line in p.explanations() {
            outln!("{line}");
        }
        out!("{}", describe_prediction(&p));
        if let Some(dir) = &args.out {
            outln!("files written to {}", dir.display());
        }
    }
    if !p.is_feasible() {
        // A solve that did not reach a feasible point is a result, not an error, but scripts
        // must be able to tell: exit code 3.
        return Err(NoFeasibleAnswer(format!(
            "the motion at z = {z:.3} did not reach a feasible point (exit code 3)"
        ))
        .into());
    }
    Ok(())
}
