//! `cellhost plugin new|check|install|list|remove`: a plugin to start from, and the
//! controller's plugin folder (plugin_folder).
//! The folder is `--plugins`, else the cell's (`plugins.dir` in the cell.yaml given with
//! `--cell`), else the host build's (`target/plugins`, where `cargo xtask setup` installs the
//! shipped plugins).

use anyhow::Context;
use plugin_folder::{Folder, Needs};
use std::path::{Path, PathBuf};

#[derive(clap::Subcommand)]
pub enum PluginCommand {
    /// Write a working plugin to start from: Cargo.toml, plugin.yaml, the WIT contract and a
    /// src/lib.rs that finds the taught object by its colour (docs/plugins.md).
    New {
        /// The plugin's name: lowercase letters, digits and dashes.
        name: String,
        /// Where (default: a folder of its name here); must not exist or be empty.
        #[arg(long)]
        dir: Option<PathBuf>,
    },
    /// Check a plugin as install would, without installing it: its manifest, and that its
    /// component implements the world the manifest names.
    Check {
        manifest: PathBuf,
        #[arg(long)]
        wasm: PathBuf,
    },
    /// Install a plugin, or a new version of one (a servo step running it takes the new one
    /// over between two ticks): its manifest is checked, and that its component implements
    /// the world the manifest names.
    Install {
        /// The plugin's manifest, plugin.yaml (docs/plugins.md).
        manifest: PathBuf,
        /// Its component: cargo builds it as target/wasm32-wasip2/release/<crate>.wasm.
        #[arg(long)]
        wasm: PathBuf,
        #[command(flatten)]
        at: At,
    },
    /// The installed plugins: name, version, what a step needs for it, its settings.
    List {
        #[command(flatten)]
        at: At,
    },
    /// Remove an installed plugin (a servo step running it keeps its instance).
    Remove {
        name: String,
        #[command(flatten)]
        at: At,
    },
}

/// Which plugin folder.
#[derive(clap::Args)]
pub struct At {
    /// The plugin folder (default: the cell's `plugins.dir`, else the host build's).
    #[arg(long)]
    plugins: Option<PathBuf>,
    /// The cell whose `plugins.dir` it is.
    #[arg(long)]
    cell: Option<PathBuf>,
}

impl At {
    fn folder(&self, default: &Path) -> anyhow::Result<Folder> {
        if let Some(p) = &self.plugins {
            return Ok(Folder::new(p));
        }
        let from_cell = match &self.cell {
            Some(c) => cell_config::CellConfig::load(c)?.plugins.dir,
            None => None,
        };
        Ok(Folder::new(from_cell.unwrap_or_else(|| default.to_path_buf())))
    }
}

pub fn needs(n: Needs) -> &'static str {
    match n {
        Needs::Model => "a model per object (models/<object>.onnx)",
        Needs::Demo => "a demonstration per object (demos/<object>/frame.png)",
        Needs::Nothing => "nothing",
    }
}

/// The manifest, checked, once the component is known to implement its world. `compiled`:
/// where to keep the compiled component (install: the folder's, so that no workspace's first
/// pick compiles it).
fn checked(manifest: &Path, wasm: &Path, compiled: Option<&Path>) -> anyhow::Result<plugin_folder::Manifest> {
    let m = plugin_folder::Manifest::read(manifest)?;
    anyhow::ensure!(
        wasm.is_file(),
        "{}: no such file (build the plugin first: cargo build --release --target wasm32-wasip2)",
        wasm.display()
    );
    eprintln!(
        "checking that {} implements {} (compiling it for this host, once for every workspace: seconds, up to half a minute on 2 cores)",
        wasm.display(),
        m.world
    );
    let mut runtime = plugin_runtime::Runtime::new(None)?;
    if let Some(dir) = compiled {
        runtime = runtime.with_shared_cache(dir.to_path_buf());
    }
    let loaded = runtime
        .load(wasm)
        .with_context(|| format!("{} {} cannot run here", m.name, m.version))?;
    anyhow::ensure!(
        loaded.world == m.world,
        "{}: `world`: it says {} but {} implements {}; write that world there",
        manifest.display(),
        m.world,
        wasm.display(),
        loaded.world
    );
    Ok(m)
}

/// Drops the compiled code of versions no longer installed.
fn prune(folder: &Folder) -> anyhow::Result<()> {
    let runtime = plugin_runtime::Runtime::new(None)?;
    let keep: Vec<String> = folder
        .list()
        .into_iter()
        .flatten()
        .filter_map(|i| std::fs::read(i.wasm()).ok())
        .map(|bytes| runtime.key(&bytes))
        .collect();
    plugin_runtime::prune_compiled(&folder.compiled_dir(), &keep);
    Ok(())
}

/// Runs the command; `default` is the host build's plugin folder.
pub fn run(command: PluginCommand, default: &Path) -> anyhow::Result<()> {
    match command {
        PluginCommand::New { name, dir } => {
            let dir = dir.unwrap_or_else(|| PathBuf::from(&name));
            crate::plugin_new::write(&name, &dir)?;
            println!(
                "{name}: written to {}. Build it, check it and install it:",
                dir.display()
            );
            println!("  cd {}", dir.display());
            println!("  cargo build --release --target wasm32-wasip2");
            let wasm = format!("target/wasm32-wasip2/release/{}.wasm", name.replace('-', "_"));
            println!("  cellhost plugin check plugin.yaml --wasm {wasm}");
            println!("  cellhost plugin install plugin.yaml --wasm {wasm}");
        }
        PluginCommand::Check { manifest, wasm } => {
            let m =
                checked(&manifest, &wasm, None).with_context(|| "it would not be installed".to_string())?;
            println!(
                "{} {}: ok ({}; needs {})",
                m.name,
                m.version,
                m.world,
                needs(m.needs)
            );
        }
        PluginCommand::Install { manifest, wasm, at } => {
            let folder = at.folder(default)?;
            let compiled = folder.compiled_dir();
            checked(&manifest, &wasm, Some(&compiled)).with_context(|| "it is not installed".to_string())?;
            let done = folder.install(&manifest, &wasm)?;
            prune(&folder)?;
            let i = &done.installed;
            match done.replaced {
                Some(old) => println!(
                    "{} {} installed in {} (was {old})",
                    i.name(),
                    i.manifest.version,
                    folder.dir.display()
                ),
                None => println!(
                    "{} {} installed in {}",
                    i.name(),
                    i.manifest.version,
                    folder.dir.display()
                ),
            }
        }
        PluginCommand::List { at } => {
            let folder = at.folder(default)?;
            let all = folder.list();
            if all.is_empty() {
                println!("no plugins are installed in {}", folder.dir.display());
            }
            for p in all {
                match p {
                    Ok(i) => {
                        let m = &i.manifest;
                        println!("{} {}: {}", m.name, m.version, m.description);
                        println!("    world {}; needs {}", m.world, needs(m.needs));
                        let settings = m.settings();
                        if !settings.is_empty() {
                            println!("    settings: {}", settings.join(", "));
                        }
                    }
                    Err(e) => println!("(broken) {e}"),
                }
            }
        }
        PluginCommand::Remove { name, at } => {
            let folder = at.folder(default)?;
            let version = folder.remove(&name)?;
            prune(&folder)?;
            println!(
                "{name} {} removed from {}",
                version.as_deref().unwrap_or("(unreadable manifest)"),
                folder.dir.display()
            );
        }
    }
    Ok(())
}
