//! `cargo xtask bench <which>`.
use std::path::Path;

#[derive(Clone, Copy, clap::ValueEnum)]
pub enum Which {
    Sim,
}

pub fn run(_root: &Path, _which: Which) -> anyhow::Result<()> {
    anyhow::bail!("bench: not written yet")
}
