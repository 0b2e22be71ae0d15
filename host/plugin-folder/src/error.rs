//! What can go wrong, each naming the file, the field and the fix.

use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum ManifestError {
    #[error("{}: cannot read: {message}", path.display())]
    Io { path: PathBuf, message: String },
    #[error("{}:{line}:{column}: {message}", path.display())]
    Parse {
        path: PathBuf,
        line: usize,
        column: usize,
        message: String,
    },
    #[error("{}: `{field}`: {message}{}", path.display(), hint(fix))]
    Field {
        path: PathBuf,
        field: &'static str,
        message: String,
        fix: String,
    },
}

fn hint(fix: &str) -> String {
    match fix.is_empty() {
        true => String::new(),
        false => format!("; {fix}"),
    }
}

#[derive(Debug, thiserror::Error)]
pub enum FolderError {
    #[error(
        "no plugin `{name}` is installed in {}{}",
        dir.display(),
        match installed.is_empty() {
            true => " (it holds none)".to_string(),
            false => format!(" (installed: {})", installed.join(", ")),
        }
    )]
    NotInstalled {
        name: String,
        dir: PathBuf,
        installed: Vec<String>,
    },
    #[error(transparent)]
    Manifest(#[from] ManifestError),
    #[error("{}: the installed plugin is `{found}`, not `{folder}`: its folder must have its name", manifest.display())]
    Misplaced {
        manifest: PathBuf,
        folder: String,
        found: String,
    },
    #[error("{}: {message}", path.display())]
    Io { path: PathBuf, message: String },
    #[error("{}: not a WebAssembly component{}", path.display(), hint(fix))]
    NotWasm { path: PathBuf, fix: String },
}

impl FolderError {
    pub(crate) fn io(path: &std::path::Path, e: std::io::Error) -> Self {
        FolderError::Io {
            path: path.to_path_buf(),
            message: e.to_string(),
        }
    }
}
