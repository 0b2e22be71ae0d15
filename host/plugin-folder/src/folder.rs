//! The controller's plugin folder: one folder per installed plugin, named as it is,
//! holding its manifest and its component:
//!
//! ```text
//! <plugins>/vision-grasp/plugin.yaml
//! <plugins>/vision-grasp/vision-grasp.wasm
//! <plugins>/.compiled/<key>.cwasm
//! ```
//!
//! `.compiled` holds the components compiled for this host (the plugin runtime's cache,
//! shared by every workspace): install compiles there, so that no operator's first pick
//! waits for the compiler.
//!
//! A new version replaces the component by a rename, never by writing into it: a servo
//! step running that plugin watches the file and takes the new one over between two ticks,
//! and must never read half a file.

use crate::error::FolderError;
use crate::manifest::Manifest;
use std::path::{Path, PathBuf};

pub const MANIFEST: &str = "plugin.yaml";

#[derive(Debug, Clone)]
pub struct Folder {
    pub dir: PathBuf,
}

/// A plugin as installed.
#[derive(Debug, Clone)]
pub struct Installed {
    pub manifest: Manifest,
    /// Its own folder, `<plugins>/<name>`.
    pub dir: PathBuf,
}

impl Installed {
    pub fn name(&self) -> &str {
        &self.manifest.name
    }

    /// Its component: named as the plugin, so that the runtime's log lines carry its name.
    pub fn wasm(&self) -> PathBuf {
        self.dir.join(format!("{}.wasm", self.manifest.name))
    }
}

/// What `install` did.
#[derive(Debug)]
pub struct Install {
    pub installed: Installed,
    /// The version it replaced, if one was installed.
    pub replaced: Option<String>,
}

impl Folder {
    pub fn new(dir: impl Into<PathBuf>) -> Self {
        Self { dir: dir.into() }
    }

    /// Where the installed plugins' compiled code is kept (no plugin: it has no manifest).
    pub fn compiled_dir(&self) -> PathBuf {
        self.dir.join(".compiled")
    }

    /// The names of what is installed, sorted (a folder without a manifest is no plugin).
    pub fn names(&self) -> Vec<String> {
        let Ok(entries) = std::fs::read_dir(&self.dir) else {
            return vec![];
        };
        let mut names: Vec<String> = entries
            .flatten()
            .filter(|e| e.path().join(MANIFEST).is_file())
            .filter_map(|e| e.file_name().to_str().map(str::to_string))
            .collect();
        names.sort();
        names
    }

    /// Every installed plugin, or why its manifest is unusable.
    pub fn list(&self) -> Vec<Result<Installed, FolderError>> {
        self.names().iter().map(|n| self.find(n)).collect()
    }

    pub fn find(&self, name: &str) -> Result<Installed, FolderError> {
        let dir = self.dir.join(name);
        let path = dir.join(MANIFEST);
        if !crate::manifest::valid_name(name) || !path.is_file() {
            return Err(self.not_installed(name));
        }
        let manifest = Manifest::read(&path)?;
        if manifest.name != name {
            return Err(FolderError::Misplaced {
                manifest: path,
                folder: name.to_string(),
                found: manifest.name,
            });
        }
        let installed = Installed { manifest, dir };
        let wasm = installed.wasm();
        if !wasm.is_file() {
            return Err(FolderError::Io {
                path: wasm,
                message: format!("missing: reinstall `{name}` (cellhost plugin install)"),
            });
        }
        Ok(installed)
    }

    /// Installs (or upgrades) the plugin of `manifest` with the component `wasm`. Checked
    /// first, the manifest and that `wasm` is a component; whether the component implements
    /// the manifest's world is the runtime's to say (cellhost checks it before this).
    pub fn install(&self, manifest: &Path, wasm: &Path) -> Result<Install, FolderError> {
        let m = Manifest::read(manifest)?;
        let bytes = std::fs::read(wasm).map_err(|e| FolderError::io(wasm, e))?;
        // A component's preamble: the magic, then version 0x0d and layer 1 (a core module's
        // layer is 0).
        if !bytes.starts_with(b"\0asm") || bytes.get(6..8) != Some(&[1, 0]) {
            return Err(FolderError::NotWasm {
                path: wasm.to_path_buf(),
                fix: match bytes.starts_with(b"\0asm") {
                    true => "it is a core module: build for wasm32-wasip2 (cargo build --target wasm32-wasip2), which makes components".into(),
                    false => String::new(),
                },
            });
        }
        let replaced = self.find(&m.name).ok().map(|i| i.manifest.version);
        let dir = self.dir.join(&m.name);
        std::fs::create_dir_all(&dir).map_err(|e| FolderError::io(&dir, e))?;
        let text = std::fs::read(manifest).map_err(|e| FolderError::io(manifest, e))?;
        replace(&dir.join(MANIFEST), &text)?;
        let installed = Installed {
            manifest: Manifest {
                path: dir.join(MANIFEST),
                ..m
            },
            dir,
        };
        replace(&installed.wasm(), &bytes)?;
        Ok(Install { installed, replaced })
    }

    /// Removes an installed plugin, broken or not (that is how a broken one is mended):
    /// the version removed, None where its manifest was unreadable. A running servo step
    /// keeps the instance it has.
    pub fn remove(&self, name: &str) -> Result<Option<String>, FolderError> {
        let dir = self.dir.join(name);
        if !crate::manifest::valid_name(name) || !dir.join(MANIFEST).is_file() {
            return Err(self.not_installed(name));
        }
        let version = Manifest::read(&dir.join(MANIFEST)).ok().map(|m| m.version);
        std::fs::remove_dir_all(&dir).map_err(|e| FolderError::io(&dir, e))?;
        Ok(version)
    }

    fn not_installed(&self, name: &str) -> FolderError {
        FolderError::NotInstalled {
            name: name.to_string(),
            dir: self.dir.clone(),
            installed: self.names(),
        }
    }
}

/// Writes `bytes` to `path` whole or not at all: a sibling file, then a rename.
fn replace(path: &Path, bytes: &[u8]) -> Result<(), FolderError> {
    let name = path.file_name().map(|n| n.to_string_lossy()).unwrap_or_default();
    let part = path.with_file_name(format!(".{name}.part"));
    std::fs::write(&part, bytes).map_err(|e| {
        let _ = std::fs::remove_file(&part);
        FolderError::io(&part, e)
    })?;
    std::fs::rename(&part, path).map_err(|e| FolderError::io(path, e))
}
