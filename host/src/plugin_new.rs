//! `cellhost plugin new`: a plugin that builds outside this repository and picks: the
//! templates in host/templates/plugin, the contract as this host runs it.

use anyhow::{Context, bail};
use std::path::Path;

const CARGO_TOML: &str = include_str!("../templates/plugin/Cargo.toml");
const MANIFEST: &str = include_str!("../templates/plugin/plugin.yaml");
const LIB_RS: &str = include_str!("../templates/plugin/lib.rs");
const WIT: &str = include_str!("../../plugins/wit/vision.wit");

/// Writes the plugin `name` into `dir` (which must not exist, or be empty).
pub fn write(name: &str, dir: &Path) -> anyhow::Result<()> {
    if !plugin_folder::valid_name(name) {
        bail!(
            "`{name}` is not a plugin name: use 1-40 lowercase letters, digits and dashes, starting with a letter"
        );
    }
    if std::fs::read_dir(dir).is_ok_and(|mut d| d.next().is_some()) {
        bail!("{} is not empty: give a new folder with --dir", dir.display());
    }
    let fill = |t: &str| {
        t.replace("{{name}}", name)
            .replace("{{world}}", plugin_folder::WORLDS[0])
    };
    let files = [
        ("Cargo.toml", fill(CARGO_TOML)),
        ("plugin.yaml", fill(MANIFEST)),
        ("src/lib.rs", fill(LIB_RS)),
        ("wit/vision.wit", WIT.to_string()),
    ];
    for (file, text) in files {
        let path = dir.join(file);
        if let Some(parent) = path.parent() {
            std::fs::create_dir_all(parent)
                .with_context(|| format!("{}: cannot create", parent.display()))?;
        }
        std::fs::write(&path, text).with_context(|| format!("{}: cannot write", path.display()))?;
    }
    Ok(())
}
