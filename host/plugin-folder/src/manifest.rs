//! A plugin's manifest, `plugin.yaml` beside its component: who it is, which contract it was
//! built against, what a step must have ready for it, and the settings it takes.

use crate::error::ManifestError;
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// The worlds this host runs: the current contract (plugins/wit) first, then the earlier ones
/// the host adapts (plugins/wit-0.2.0). A manifest naming another is refused at install and
/// at the check, before its component is ever compiled.
pub const WORLDS: &[&str] = &[
    "cellhost:vision/vision-plugin@0.3.0",
    "cellhost:vision/vision-plugin@0.2.0",
];

/// What a servo step hands the plugin's `configure` as its model, by the step's object.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Needs {
    /// The object's trained model, `models/<object>.onnx`.
    Model,
    /// The object's demonstration frame, `demos/<object>/frame.png`.
    Demo,
    /// Nothing: configure gets no bytes.
    Nothing,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct Raw {
    name: String,
    version: String,
    world: String,
    needs: Needs,
    #[serde(default)]
    description: String,
    /// The settings a step's `config` may give, as a JSON Schema (written in YAML).
    #[serde(default)]
    config: Option<serde_yaml::Value>,
}

#[derive(Debug, Clone)]
pub struct Manifest {
    pub name: String,
    pub version: String,
    pub world: String,
    pub needs: Needs,
    pub description: String,
    /// The settings' JSON Schema; None: the plugin takes what its configure accepts.
    pub config: Option<serde_json::Value>,
    /// The file it was read from.
    pub path: PathBuf,
}

impl Manifest {
    pub fn read(path: &Path) -> Result<Manifest, ManifestError> {
        let text = std::fs::read_to_string(path).map_err(|e| ManifestError::Io {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        Self::parse(&text, path)
    }

    /// Parses and checks manifest text; `path` names it in errors.
    pub fn parse(text: &str, path: &Path) -> Result<Manifest, ManifestError> {
        let raw: Raw = serde_yaml::from_str(text).map_err(|e| ManifestError::Parse {
            path: path.to_path_buf(),
            line: e.location().map_or(0, |l| l.line()),
            column: e.location().map_or(0, |l| l.column()),
            message: e.to_string(),
        })?;
        let field = |field: &'static str, message: String, fix: String| ManifestError::Field {
            path: path.to_path_buf(),
            field,
            message,
            fix,
        };
        if !valid_name(&raw.name) {
            return Err(field(
                "name",
                format!("`{}` is not a plugin name", raw.name),
                "use 1-40 lowercase letters, digits and dashes, starting with a letter (`my-matcher`)".into(),
            ));
        }
        if !valid_version(&raw.version) {
            return Err(field(
                "version",
                format!("`{}` is not a version", raw.version),
                "write MAJOR.MINOR.PATCH, e.g. 0.1.0".into(),
            ));
        }
        if !WORLDS.contains(&raw.world.as_str()) {
            return Err(field(
                "world",
                format!("this host does not run `{}`", raw.world),
                format!(
                    "build the plugin against {} (plugins/wit) and name it here",
                    WORLDS.join(" or ")
                ),
            ));
        }
        let config = match raw.config {
            None => None,
            Some(yaml) => {
                let schema = serde_json::to_value(yaml)
                    .map_err(|e| field("config", e.to_string(), "write a JSON Schema in YAML".into()))?;
                if let Err(e) = jsonschema::meta::validate(&schema) {
                    return Err(field(
                        "config",
                        format!(
                            "not a JSON Schema: {e} (at {})",
                            pointer(&e.instance_path.to_string())
                        ),
                        "see https://json-schema.org; `type: object` with `properties` is the usual".into(),
                    ));
                }
                jsonschema::validator_for(&schema)
                    .map_err(|e| field("config", format!("not a usable JSON Schema: {e}"), "".into()))?;
                Some(schema)
            }
        };
        Ok(Manifest {
            name: raw.name,
            version: raw.version,
            world: raw.world,
            needs: raw.needs,
            description: raw.description,
            config,
            path: path.to_path_buf(),
        })
    }

    /// Checks a step's settings (YAML or JSON text; empty: the plugin's defaults) against the
    /// manifest's schema: every problem, each as `where: what`. Empty settings are the
    /// plugin's defaults, always accepted.
    pub fn check_config(&self, text: &str) -> Result<(), Vec<String>> {
        let Some(schema) = self.config.as_ref().filter(|_| !text.trim().is_empty()) else {
            return Ok(());
        };
        let instance: serde_json::Value = serde_yaml::from_str::<serde_yaml::Value>(text)
            .map_err(|e| e.to_string())
            .and_then(|y| serde_json::to_value(y).map_err(|e| e.to_string()))
            .map_err(|e| vec![format!("not YAML: {e}")])?;
        // Parse checked it: compiling it again here cannot fail.
        let Ok(validator) = jsonschema::validator_for(schema) else {
            return Ok(());
        };
        let problems: Vec<String> = validator
            .iter_errors(&instance)
            .map(|e| format!("{}: {e}", pointer(&e.instance_path.to_string())))
            .collect();
        match problems.is_empty() {
            true => Ok(()),
            false => Err(problems),
        }
    }

    /// The settings the schema names at its top level, for a hint.
    pub fn settings(&self) -> Vec<String> {
        self.config
            .as_ref()
            .and_then(|s| s.get("properties"))
            .and_then(|p| p.as_object())
            .map(|p| p.keys().cloned().collect())
            .unwrap_or_default()
    }
}

/// A JSON pointer as a reader says it: `/a/0` as `a.0`; the settings as a whole as `config`.
fn pointer(p: &str) -> String {
    match p.trim_start_matches('/') {
        "" => "config".into(),
        rest => rest.replace('/', "."),
    }
}

pub fn valid_name(name: &str) -> bool {
    let b = name.as_bytes();
    (1..=40).contains(&b.len())
        && b[0].is_ascii_lowercase()
        && !name.ends_with('-')
        && b.iter()
            .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || *c == b'-')
}

fn valid_version(v: &str) -> bool {
    let core = v.split_once('-').map_or(v, |(c, _)| c);
    let parts: Vec<&str> = core.split('.').collect();
    parts.len() == 3
        && parts
            .iter()
            .all(|p| !p.is_empty() && p.bytes().all(|c| c.is_ascii_digit()))
}
