//! `cell.yaml`: what a program needs to know about one robot cell.
//!
//! Both sides read it: the cell driver (here `panda-sim`) to know what to serve, and the host to
//! know where to connect, what the camera is and where it may move. docs/cell-yaml.md documents
//! every field; `cells/panda-blocks/cell.yaml` is the worked example.

mod check;
mod types;

pub use types::*;

use std::path::{Path, PathBuf};

/// Everything that can be wrong with a cell.yaml, each naming the file and where in it.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    #[error("{path}: cannot read: {source}")]
    Io { path: PathBuf, source: std::io::Error },
    /// Syntax, type and unknown-field errors, with serde_yaml's line and column.
    #[error("{path}:{line}:{column}: {message}")]
    Parse {
        path: PathBuf,
        line: usize,
        column: usize,
        message: String,
    },
    /// A value that parses but makes no sense; `field` is its path, e.g. `poses.home.xyz`.
    #[error("{path}: {field}: {message}")]
    Invalid {
        path: PathBuf,
        field: String,
        message: String,
    },
}

impl CellConfig {
    /// Reads and checks a cell.yaml. Relative paths inside it are resolved against its folder.
    pub fn load(path: impl AsRef<Path>) -> Result<Self, ConfigError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| ConfigError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let mut cell = Self::parse(&text, path)?;
        let dir = path.parent().unwrap_or(Path::new("."));
        if let Some(sim) = &mut cell.sim {
            sim.scene = dir.join(&sim.scene);
        }
        if let Some(plugins) = &mut cell.plugins.dir {
            *plugins = dir.join(&*plugins);
        }
        cell.source = path.to_path_buf();
        Ok(cell)
    }

    /// Parses and checks cell.yaml text; `path` only names the source in errors.
    pub fn parse(text: &str, path: &Path) -> Result<Self, ConfigError> {
        let cell: CellConfig = serde_yaml::from_str(text).map_err(|e| {
            let (line, column) = e.location().map_or((0, 0), |l| (l.line(), l.column()));
            ConfigError::Parse {
                path: path.to_path_buf(),
                line,
                column,
                message: e.to_string(),
            }
        })?;
        check::check(&cell).map_err(|(field, message)| ConfigError::Invalid {
            path: path.to_path_buf(),
            field,
            message,
        })?;
        Ok(cell)
    }

    /// The block with this id (`block03`) or human name (`blue_cylinder`).
    pub fn block(&self, id_or_name: &str) -> Option<&Block> {
        self.blocks
            .iter()
            .find(|b| b.id == id_or_name || b.name == id_or_name)
    }
}
