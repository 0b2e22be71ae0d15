//! One feature resolution for the demo's build and the suite's: every crate both builds
//! compile gets the same features in each, or the second build compiles it again with
//! everything above it. The test build's dev-dependencies turn on features in shared crates;
//! workspace-features/Cargo.toml turns the same ones on for the binaries too. This check says
//! what to add there when a dependency change makes the two differ.

use crate::util::output;
use std::collections::BTreeSet;
use std::process::Command;

/// Each crate with the features it is compiled with in the workspace's build of these
/// dependency kinds (`cargo tree`). A crate can be there twice: for the target and for build
/// scripts and proc macros, which the resolver gives features of their own.
fn features(edges: &str) -> anyhow::Result<BTreeSet<(String, String)>> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let text = output(Command::new(cargo).args([
        "tree",
        "--workspace",
        "--edges",
        edges,
        "--prefix",
        "none",
        "--format",
        "{p}|{f}",
    ]))?;
    Ok(text
        .lines()
        .filter_map(|line| {
            let (package, features) = line.split_once('|')?;
            // "(*)": shown before; "(proc-macro)" and the like follow the features.
            let features = features.split(" (").next().unwrap_or("").trim();
            Some((package.trim().to_string(), features.to_string()))
        })
        .collect())
}

/// Fails, naming each crate and its features in the suite's build, where the binaries alone
/// compile a crate of theirs with other features.
pub fn check() -> anyhow::Result<()> {
    let bins = features("normal,build")?;
    let suite = features("normal,build,dev")?;
    let shared: BTreeSet<&String> = bins.iter().map(|(p, _)| p).collect();
    let differ: Vec<String> = suite
        .iter()
        .filter(|entry| shared.contains(&entry.0) && !bins.contains(entry))
        .map(|(p, f)| format!("{p}: [{f}]"))
        .collect();
    anyhow::ensure!(
        differ.is_empty(),
        "the test build compiles these crates with other features than the binaries' build, \
         so each build would compile them (and what depends on them) again; add the missing \
         features to workspace-features/Cargo.toml:\n  {}",
        differ.join("\n  ")
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_binaries_and_the_suite_resolve_every_shared_crate_alike() {
        super::check().unwrap();
    }
}
