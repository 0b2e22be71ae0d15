//! One feature resolution for the demo's build and the suite's: every crate both builds
//! compile gets the same features in each, or the second build compiles it again with
//! everything above it. The test build's dev-dependencies turn on features in shared crates;
//! workspace-features/Cargo.toml turns the same ones on for the binaries too. This check says
//! what to add there when a dependency change makes the two differ. A second check keeps the
//! crates that Cargo.toml compiles at opt-level 0 (proc-macros and build scripts' helpers)
//! out of every binary.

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

/// The crates Cargo.toml builds at opt-level 0 in the dev profile: the lines
/// `<name> = { opt-level = 0 }` of its `[profile.dev.package]` table.
fn unoptimised(manifest: &str) -> Vec<String> {
    let mut names = vec![];
    let mut inside = false;
    for line in manifest.lines().map(str::trim) {
        if line.starts_with('[') {
            inside = line == "[profile.dev.package]";
        } else if inside
            && let Some((name, settings)) = line.split_once('=')
            && settings.replace(' ', "") == "{opt-level=0}"
        {
            names.push(name.trim().trim_matches('"').to_string());
        }
    }
    names
}

/// Fails where a crate that Cargo.toml builds at opt-level 0 is compiled into a binary or a
/// test (reachable by normal or dev edges, not only as a proc-macro or a build script's
/// dependency): there it would run unoptimised.
pub fn check_unoptimised(root: &std::path::Path) -> anyhow::Result<()> {
    let names = unoptimised(&std::fs::read_to_string(root.join("Cargo.toml"))?);
    let linked: BTreeSet<String> = features("normal,dev,no-proc-macro")?
        .into_iter()
        .filter_map(|(p, _)| p.split(' ').next().map(str::to_string))
        .collect();
    let wrong: Vec<&String> = names.iter().filter(|n| linked.contains(*n)).collect();
    anyhow::ensure!(
        wrong.is_empty(),
        "Cargo.toml builds these crates at opt-level 0 as compile-time-only, but a binary or a \
         test links them: remove their lines from [profile.dev.package]: {wrong:?}"
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_binaries_and_the_suite_resolve_every_shared_crate_alike() {
        super::check().unwrap();
    }

    #[test]
    fn the_crates_built_unoptimised_run_only_at_compile_time() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
        super::check_unoptimised(&root).unwrap();
    }

    #[test]
    fn the_unoptimised_list_is_read_from_its_sections() {
        let manifest = "[profile.dev.package.\"*\"]\nopt-level = 0\n\n[profile.dev.package]\n\
                        syn = { opt-level = 0 }\n\"serde_derive\" = {opt-level=0}\nnalgebra = { opt-level = 1 }\n\n\
                        [profile.dev.package.graspnet]\nopt-level = 0\n";
        assert_eq!(super::unoptimised(manifest), ["syn", "serde_derive"]);
    }
}
