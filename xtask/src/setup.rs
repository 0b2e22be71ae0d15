//! `cargo xtask setup`: idempotent installation of what the build and the tests need.
//!
//! - libmujoco.so from the `mujoco` wheel on PyPI, at the version mujoco-rs wraps, in .deps/mujoco/lib
//! - the wasm32-wasip2 rustup target (plugins)
//! - a Python venv in .venv with the interop tools of xtask/requirements.txt
//! - the vision plugins, built as wasm components (target/wasm32-wasip2/release/*.wasm), and
//!   the shipped ones installed in the host build's plugin folder (target/plugins)
//! - Debian's chromium and chromedriver: the operator's page is tested in a real browser

use crate::util::{apt_install, have, locked_version, output, sh};
use anyhow::{Context, bail};
use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;

pub fn run(root: &Path) -> anyhow::Result<()> {
    mujoco(root)?;
    rust_target(TARGET)?;
    venv(root)?;
    browser()?;
    plugins()?;
    install_shipped(root)
}

/// The plugins a controller ships with, by crate folder (plugins/<it>/plugin.yaml names the
/// plugin as its folder is named).
pub const SHIPPED: [&str; 2] = ["vision-grasp", "template-match"];

/// Installs the shipped plugins into target/plugins as `cellhost plugin install` lays a
/// plugin folder out (host/plugin-folder): `<name>/plugin.yaml` beside `<name>/<name>.wasm`,
/// each replaced by a rename so that a running servo never reads half a file. A plain copy:
/// xtask builds before cellhost does, and the suite checks these manifests and components.
/// A component replaced takes the folder's compiled code with it (`.compiled`, keyed by the
/// components' bytes: the first run compiles the new one there, once for every workspace).
fn install_shipped(root: &Path) -> anyhow::Result<()> {
    let folder = root.join("target/plugins");
    println!("setup: installing the shipped plugins in {}", folder.display());
    let mut replaced = false;
    for name in SHIPPED {
        let dir = folder.join(name);
        fs::create_dir_all(&dir)?;
        let wasm = root
            .join("target")
            .join(TARGET)
            .join("release")
            .join(format!("{}.wasm", name.replace('-', "_")));
        let files = [
            (
                root.join("plugins").join(name).join("plugin.yaml"),
                dir.join("plugin.yaml"),
            ),
            (wasm, dir.join(format!("{name}.wasm"))),
        ];
        for (from, to) in files {
            let same =
                fs::read(&to).ok() == Some(fs::read(&from).with_context(|| format!("{}", from.display()))?);
            if same {
                continue;
            }
            let part = dir.join(".installing");
            fs::copy(&from, &part).with_context(|| format!("{}: cannot install", from.display()))?;
            fs::rename(&part, &to)?;
            replaced = true;
        }
    }
    if replaced {
        let _ = fs::remove_dir_all(folder.join(".compiled"));
    }
    Ok(())
}

/// The plugin crates: the shipped plugins and the misbehaving ones the sandbox tests load.
pub const PLUGINS: [&str; 4] = ["vision-grasp", "template-match", "misbehave", "wrong-world"];

/// Builds every plugin as a component (cargo makes this a no-op when nothing changed), without
/// debug info: the host loads them, nobody debugs them there, and tract's line tables alone
/// made vision-grasp 92 MB.
fn plugins() -> anyhow::Result<()> {
    println!(
        "setup: building the vision plugins for {TARGET} (release; tract inside vision-grasp: \
         3-6 minutes the first time on 2 cores, seconds after)"
    );
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let mut cmd = Command::new(cargo);
    cmd.args(["build", "--release", "--target", TARGET])
        .env("CARGO_PROFILE_RELEASE_DEBUG", "false")
        .env("CARGO_PROFILE_RELEASE_STRIP", "debuginfo");
    for p in PLUGINS {
        cmd.args(["-p", p]);
    }
    sh(&mut cmd)
}

/// Headless Chromium and its WebDriver for the page's tests (tests/tests/hmi.rs), from Debian.
fn browser() -> anyhow::Result<()> {
    if have("chromium") && have("chromedriver") {
        println!("setup: chromium and chromedriver present");
        return Ok(());
    }
    println!("setup: installing Debian's chromium and chromium-driver (apt-get; about 30 s)");
    apt_install(&["chromium", "chromium-driver"]).context("could not install chromium and chromedriver")
}

fn python() -> String {
    std::env::var("CELLHOST_PYTHON").unwrap_or_else(|_| "python3".into())
}

/// The MuJoCo version is the `+mj-X.Y.Z` suffix of mujoco-rs's version, so the two never drift.
pub fn mujoco_version(root: &Path) -> anyhow::Result<String> {
    let v = locked_version(root, "mujoco-rs")?;
    match v.split_once("+mj-") {
        Some((_, mj)) => Ok(mj.to_string()),
        None => bail!("mujoco-rs version {v} has no +mj-X.Y.Z suffix"),
    }
}

fn mujoco(root: &Path) -> anyhow::Result<()> {
    let version = mujoco_version(root)?;
    let dir = root.join(".deps/mujoco");
    let lib = dir.join("lib");
    let stamp = dir.join("VERSION");
    if fs::read_to_string(&stamp).ok().as_deref() == Some(version.as_str())
        && lib.join("libmujoco.so").exists()
    {
        println!("setup: MuJoCo {version} present in {}", lib.display());
        return Ok(());
    }
    println!("setup: fetching the mujoco=={version} wheel from PyPI (26 MB, under a minute)");
    let wheels = root.join(".deps/wheels");
    sh(Command::new(python())
        .args([
            "-m",
            "pip",
            "download",
            "--quiet",
            "--no-deps",
            "--only-binary=:all:",
        ])
        .arg(format!("mujoco=={version}"))
        .arg("--dest")
        .arg(&wheels))
    .context("pip could not fetch the mujoco wheel (is PyPI reachable?)")?;
    let prefix = format!("mujoco-{version}-");
    let wheel = fs::read_dir(&wheels)?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .find(|p| {
            p.file_name()
                .and_then(|n| n.to_str())
                .is_some_and(|n| n.starts_with(&prefix) && n.ends_with(".whl"))
        })
        .with_context(|| format!("no {prefix}*.whl in {}", wheels.display()))?;

    // A wheel is a zip; Python's zipfile reads it without any tool the machine may lack.
    let _ = fs::remove_dir_all(&lib);
    fs::create_dir_all(&lib)?;
    let so = format!("libmujoco.so.{version}");
    let script = format!(
        "import sys, zipfile\nz = zipfile.ZipFile(sys.argv[1])\n\
         open(sys.argv[2], 'wb').write(z.read('mujoco/{so}'))\n"
    );
    sh(Command::new(python())
        .args(["-c", &script])
        .arg(&wheel)
        .arg(lib.join(&so)))?;
    std::os::unix::fs::symlink(&so, lib.join("libmujoco.so"))?;
    fs::write(&stamp, &version)?;
    println!("setup: MuJoCo {version} unpacked into {}", lib.display());
    Ok(())
}

const TARGET: &str = "wasm32-wasip2";

/// A rustup target, added where it is missing.
pub fn rust_target(target: &str) -> anyhow::Result<()> {
    let installed = output(Command::new("rustup").args(["target", "list", "--installed"]))
        .with_context(|| format!("rustup is needed to add the {target} target"))?;
    if installed.lines().any(|l| l.trim() == target) {
        println!("setup: rustup target {target} present");
        return Ok(());
    }
    println!("setup: adding the rustup target {target} (its standard library, a minute)");
    sh(Command::new("rustup").args(["target", "add", target]))
}

fn venv(root: &Path) -> anyhow::Result<()> {
    let requirements = fs::read_to_string(root.join("xtask/requirements.txt"))?;
    let zenoh = locked_version(root, "zenoh")?;
    if !requirements.contains(&format!("eclipse-zenoh=={zenoh}\n")) {
        bail!("xtask/requirements.txt must pin eclipse-zenoh=={zenoh}, the zenoh crate's version");
    }
    python_env(root, ".venv", "xtask/requirements.txt").map(drop)
}

/// A venv at `dir` (relative to the root) holding `requirements`; rebuilt only when that file
/// changed since the last install. Returns the venv's python.
pub fn python_env(root: &Path, dir: &str, requirements: &str) -> anyhow::Result<PathBuf> {
    let wanted =
        fs::read_to_string(root.join(requirements)).with_context(|| format!("reading {requirements}"))?;
    let venv = root.join(dir);
    let venv_python = venv.join("bin/python");
    let stamp = venv.join("cellhost-requirements.txt");
    if fs::read_to_string(&stamp).ok().as_deref() == Some(wanted.as_str()) {
        println!("setup: Python venv {dir} up to date");
        return Ok(venv_python);
    }
    println!(
        "setup: creating the Python venv {dir} from {requirements} (pip; a minute or two, \
         more for large packages)"
    );
    if !venv_python.exists() {
        sh(Command::new(python()).args(["-m", "venv"]).arg(&venv))?;
    }
    sh(Command::new(&venv_python)
        .args([
            "-m",
            "pip",
            "install",
            "--quiet",
            "--disable-pip-version-check",
            "-r",
        ])
        .arg(root.join(requirements)))?;
    fs::write(&stamp, wanted)?;
    Ok(venv_python)
}
