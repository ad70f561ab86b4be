//! `dynlift strength …` (being written).

/// Arguments of `dynlift strength`.
#[derive(clap::Args, Debug)]
pub struct StrengthArgs {}

pub fn run(_args: StrengthArgs) -> anyhow::Result<()> {
    anyhow::bail!("`dynlift strength` is not implemented yet")
}
