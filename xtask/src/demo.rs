//! `cargo xtask demo`: the project's main job, as far as it goes today.
use std::path::Path;

pub fn run(_root: &Path, _out: &Path) -> anyhow::Result<()> {
    anyhow::bail!("demo: not written yet")
}
