//! Argument parsing and dispatch. Each subcommand lives in its own file and uses only the
//! library's public API.

use clap::{Parser, Subcommand};

mod model;
mod posture;
mod strength;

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
    /// Postures: predict from hand positions, or import from motion-capture markers.
    Posture(posture::PostureArgs),
}

/// Parse the command line and run the chosen subcommand.
pub fn run() -> anyhow::Result<()> {
    let cli = Cli::parse();
    match cli.command {
        Some(Command::Model(args)) => model::run_model(args),
        Some(Command::InverseDynamics(args)) => model::run_inverse_dynamics(args),
        Some(Command::Strength(args)) => strength::run(args),
        Some(Command::Posture(args)) => posture::run(args),
        None => {
            // The default job (the bundled study) is wired in once the percentile search exists.
            Cli::parse_from(["dynlift", "--help"]);
            Ok(())
        }
    }
}
