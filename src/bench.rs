//! `uavsim bench`: filled in below.
use clap::Args;
#[derive(Args, Clone)]
pub struct BenchArgs {}
pub fn run(_args: &BenchArgs) -> anyhow::Result<()> {
    Ok(())
}
