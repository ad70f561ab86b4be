//! Argument parsing and dispatch. Each subcommand lives in its own file and uses only the
//! library's public API.

use clap::{Parser, Subcommand};
use std::process::ExitCode;

#[macro_use]
mod output;
mod analyze;
mod common;
mod export;
mod model;
mod niosh;
mod percentile;
mod posture;
mod predict;
mod report;
mod serve;
mod strength;
mod study;

/// dynlift: dynamic-strength lifting analysis (Xiang et al. 2019).
#[derive(Parser, Debug)]
#[command(name = "dynlift", version, about, long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Print a subject's skeletal model (segments, DH table, limits, landmarks).
    Model(model::ModelArgs),
    /// Joint torques, GRF and ZMP of a given motion.
    InverseDynamics(model::InverseDynamicsArgs),
    /// Dynamic joint strength: show, plot, fit, z ↔ percentile.
    Strength(strength::StrengthArgs),
    /// Predict the effort-optimal lifting motion of a task at a given strength.
    Predict(predict::PredictArgs),
    /// The worker's strength percentile: the smallest z at which the lift is possible.
    Percentile(percentile::PercentileArgs),
    /// The heaviest box a worker of a given strength can lift in a task.
    MaxWeight(percentile::MaxWeightArgs),
    /// The share of the population strong enough for a task.
    Capable(percentile::CapableArgs),
    /// Run the percentile search on every task file of a directory (the bundled study by default).
    Study(study::StudyArgs),
    /// The measured lift's own answer from a motion-capture trial (and its force plates).
    Analyze(Box<analyze::AnalyzeArgs>),
    /// Postures: predict from hand positions, or import from motion-capture markers.
    Posture(posture::PostureArgs),
    /// The revised NIOSH lifting equation (RWL, lifting index, multipliers) of a task's lift.
    Niosh(niosh::NioshArgs),
    /// Export a result directory to other tools' formats (OpenSim .mot/.sto).
    Export(export::ExportArgs),
    /// A self-contained HTML report of a task, a result directory or a study.
    Report(report::ReportArgs),
    /// A local web app: the page and the JSON API (docs/API.md), on 127.0.0.1:8080.
    Serve(serve::ServeArgs),
}

/// Parse the command line, run the chosen subcommand and decide the exit code.
pub fn run() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            // Help and version go to standard output (exit 0), usage errors to standard error
            // (exit 2); a closed output is ignored.
            let _ = e.print();
            return ExitCode::from(u8::try_from(e.exit_code()).unwrap_or(2));
        }
    };
    output::exit_code(dispatch(cli))
}

fn dispatch(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Some(Command::Model(args)) => model::run_model(args),
        Some(Command::InverseDynamics(args)) => model::run_inverse_dynamics(args),
        Some(Command::Strength(args)) => strength::run(args),
        Some(Command::Predict(args)) => predict::run(args),
        Some(Command::Percentile(args)) => percentile::run(args),
        Some(Command::MaxWeight(args)) => percentile::run_max_weight(args),
        Some(Command::Capable(args)) => percentile::run_capable(args),
        Some(Command::Study(args)) => study::run(args),
        Some(Command::Analyze(args)) => analyze::run(*args),
        Some(Command::Posture(args)) => posture::run(args),
        Some(Command::Niosh(args)) => niosh::run(args),
        Some(Command::Export(args)) => export::run(args),
        Some(Command::Report(args)) => report::run(args),
        Some(Command::Serve(args)) => serve::run(args),
        // With no arguments: the bundled study, written into dynlift-out/.
        None => study::run(study::StudyArgs::default()),
    }
}
