//! `dynlift model` and `dynlift inverse-dynamics` (being written).

/// Arguments of `dynlift model`.
#[derive(clap::Args, Debug)]
pub struct ModelArgs {}

/// Arguments of `dynlift inverse-dynamics`.
#[derive(clap::Args, Debug)]
pub struct InverseDynamicsArgs {}

pub fn run_model(_args: ModelArgs) -> anyhow::Result<()> {
    anyhow::bail!("`dynlift model` is not implemented yet")
}

pub fn run_inverse_dynamics(_args: InverseDynamicsArgs) -> anyhow::Result<()> {
    anyhow::bail!("`dynlift inverse-dynamics` is not implemented yet")
}
