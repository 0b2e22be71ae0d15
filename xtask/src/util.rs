//! Small helpers for running commands and reading the workspace.

use anyhow::{Context, bail};
use std::path::{Path, PathBuf};
use std::process::Command;

pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("xtask lives one level below the workspace root")
        .to_path_buf()
}

/// Runs a command, inheriting stdio; fails with the command line when it fails.
pub fn sh(cmd: &mut Command) -> anyhow::Result<()> {
    let shown = format!("{cmd:?}");
    let status = cmd.status().with_context(|| format!("could not start {shown}"))?;
    if !status.success() {
        bail!("{shown} failed with {status}");
    }
    Ok(())
}

/// Runs a command and returns its stdout.
pub fn output(cmd: &mut Command) -> anyhow::Result<String> {
    let shown = format!("{cmd:?}");
    let out = cmd.output().with_context(|| format!("could not start {shown}"))?;
    if !out.status.success() {
        bail!(
            "{shown} failed with {}:\n{}",
            out.status,
            String::from_utf8_lossy(&out.stderr)
        );
    }
    Ok(String::from_utf8(out.stdout)?)
}

pub fn cargo(args: &[&str]) -> anyhow::Result<()> {
    cargo_with(args, &[])
}

/// The workspace's binaries (dev profile, dependencies optimised): what the demo, the
/// benches and the tools run. Its features are the suite's (crate::features), so after one of
/// the two builds the other compiles only what it adds: cargo's own progress, no `--quiet`,
/// so that a cold build of many minutes does not look like a hang.
pub fn build_bins() -> anyhow::Result<()> {
    println!(
        "build: the workspace's binaries (dev profile, dependencies optimised; about 25 minutes \
         the first time on 2 cores, seconds after)"
    );
    cargo(&["build", "--workspace", "--bins"])
}

/// The suite's build: the binaries, the tests and the examples. The integration tests start
/// the binaries as real processes, so both come from this one build.
pub fn build_suite() -> anyhow::Result<()> {
    println!(
        "build: the binaries, tests and examples (about 25 minutes the first time on 2 cores, \
         a few minutes after the demo's build, seconds after)"
    );
    cargo(&["build", "--workspace", "--bins", "--tests", "--examples"])
}

/// [`cargo`] with environment variables set.
pub fn cargo_with(args: &[&str], env: &[(&str, &str)]) -> anyhow::Result<()> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    sh(Command::new(cargo).args(args).envs(env.iter().copied()))
}

/// The version of a package as Cargo.lock pins it, e.g. `7.0.0+mj-3.17.0` for `mujoco-rs`.
pub fn locked_version(root: &Path, package: &str) -> anyhow::Result<String> {
    let lock = std::fs::read_to_string(root.join("Cargo.lock")).context("reading Cargo.lock")?;
    let mut lines = lock.lines();
    while let Some(line) = lines.next() {
        if line == format!("name = \"{package}\"")
            && let Some(v) = lines.next().and_then(|l| l.strip_prefix("version = \""))
        {
            return Ok(v.trim_end_matches('"').to_string());
        }
    }
    bail!("{package} is not in Cargo.lock")
}

/// The newest report folder of a workspace's reports/ (their names begin with the UTC time).
pub fn last_report(dir: &Path) -> anyhow::Result<PathBuf> {
    let mut all: Vec<PathBuf> = std::fs::read_dir(dir)
        .with_context(|| format!("no reports in {}", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .collect();
    all.sort();
    all.pop().context("no report folder")
}

/// The machine, for a measurement's record: CPUs, model and the widest vector instructions,
/// and the kernels' path where `GRASPNET_KERNELS` forces one (it trains other models from the
/// same seeds: a record must say which ran).
pub fn machine() -> String {
    let cpus = std::thread::available_parallelism().map_or(0, |n| n.get());
    let info = std::fs::read_to_string("/proc/cpuinfo").unwrap_or_default();
    let model = info
        .lines()
        .find_map(|l| {
            l.strip_prefix("model name")
                .map(|m| m.trim_start_matches([' ', '\t', ':']).to_string())
        })
        .unwrap_or_else(|| "an unknown CPU".into());
    let flags: Vec<&str> = info
        .lines()
        .find_map(|l| l.strip_prefix("flags").or_else(|| l.strip_prefix("Features")))
        .map(|f| f.split_whitespace().collect())
        .unwrap_or_default();
    let isa = ["avx512f", "avx2", "asimd"]
        .into_iter()
        .find(|f| flags.contains(f))
        .map_or("no vector extensions listed".to_string(), |f| match f {
            "avx512f" => "AVX-512".into(),
            "avx2" => "AVX2, no AVX-512".into(),
            _ => "NEON".into(),
        });
    let forced = match std::env::var("GRASPNET_KERNELS") {
        Ok(path) => format!("; the kernels' {path} path, forced by GRASPNET_KERNELS"),
        Err(_) => String::new(),
    };
    format!("{cpus} CPUs ({model}, {isa}{forced})")
}

/// `text` with the lines between `<!-- {tag} {name} -->` and the next `<!-- /{tag} -->`
/// replaced by `section`.
pub fn replace_section(text: &str, tag: &str, name: &str, section: &str) -> anyhow::Result<String> {
    let open = format!("<!-- {tag} {name} -->\n");
    let close = format!("<!-- /{tag} -->");
    let start = text
        .find(&open)
        .with_context(|| format!("no `{}` marker", open.trim()))?
        + open.len();
    let end = start
        + text[start..]
            .find(&close)
            .with_context(|| format!("`{}` is not closed", open.trim()))?;
    Ok(format!("{}{section}{}", &text[..start], &text[end..]))
}

/// Whether `tool --version` runs.
pub fn have(tool: &str) -> bool {
    Command::new(tool)
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success())
}

/// Installs Debian packages with apt-get (as root, or through sudo).
pub fn apt_install(packages: &[&str]) -> anyhow::Result<()> {
    let root = output(Command::new("id").arg("-u")).is_ok_and(|u| u.trim() == "0");
    let mut apt = Command::new(if root { "apt-get" } else { "sudo" });
    if !root {
        apt.arg("apt-get");
    }
    sh(apt.args(["install", "-y"]).args(packages))
}
