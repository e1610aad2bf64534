//! `antisway calibrate` (not yet written: see the open issue that names it).

#[derive(clap::Args)]
pub struct Args {}

pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`antisway calibrate` is not implemented yet")
}
