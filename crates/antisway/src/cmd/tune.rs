//! `antisway tune` (not yet written: see the open issue that names it).

#[derive(clap::Args)]
pub struct Args {}

pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`antisway tune` is not implemented yet")
}
