//! The model card `models/<object>.yaml` beside `models/<object>.onnx`: how the model was made
//! and how good it is. The card is written last, so a card means a complete model.

use crate::atomic;
use crate::train::{CurvePoint, Mining};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ModelCard {
    pub v: u32,
    pub object: String,
    pub recipe: String,
    pub seed: u64,
    pub iterations: usize,
    pub batch: usize,
    pub wall_time_s: f64,
    /// 200 + 200 samples, multi scheme.
    pub validation_accuracy: f64,
    /// 5,000 + 5,000 samples, multi scheme (absent when not measured).
    pub test_accuracy: Option<f64>,
    /// Validation accuracy over training.
    pub curve: Vec<CurvePoint>,
    /// Orientations (degrees) at which the object looks as demonstrated.
    pub symmetry_deg: Vec<f32>,
    pub rotation_invariant: bool,
    /// Hard negatives mined while training (docs/graspnet.md): at which iterations, how many
    /// places of the target's frame the network answered wrongly, the highest score. Empty
    /// when training did not mine.
    #[serde(default)]
    pub hard_negatives: Vec<Mining>,
    /// Reptile: whether the meta-learned weights came from the cache.
    pub meta_cached: Option<bool>,
    /// SHA-256 of the target demonstration, then of each other one used (sorted).
    pub data_fingerprint: Vec<String>,
    /// Largest difference between tract's and burn's maps at export.
    pub export_check_max_diff: f32,
    pub onnx: String,
    pub graspnet_version: String,
}

pub const CARD_VERSION: u32 = 1;

pub fn paths(dir: &Path, object: &str) -> (PathBuf, PathBuf) {
    (
        dir.join(format!("{object}.onnx")),
        dir.join(format!("{object}.yaml")),
    )
}

/// Writes the model and its card: both reach the disk as temporary files before either is
/// renamed into place, the card last.
pub fn write(dir: &Path, card: &ModelCard, onnx: &[u8]) -> anyhow::Result<()> {
    let (onnx_path, card_path) = paths(dir, &card.object);
    let yaml = serde_yaml::to_string(card)?;
    atomic::write_all(&[(&onnx_path, onnx), (&card_path, yaml.as_bytes())])
}

pub fn read(path: &Path) -> anyhow::Result<ModelCard> {
    let text = std::fs::read_to_string(path).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
    serde_yaml::from_str(&text).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))
}
