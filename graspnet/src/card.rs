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
    /// Trained on views from off to one side too (crate::parallax; cards from before: none).
    #[serde(default)]
    pub parallax: bool,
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
    /// The check after training (crate::verify): every training tried, and whether the model
    /// written passed. Absent on cards written before there was a check, or without it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub check: Option<CheckRecord>,
    /// Largest difference between tract's and burn's maps at export.
    pub export_check_max_diff: f32,
    pub onnx: String,
    pub graspnet_version: String,
}

pub const CARD_VERSION: u32 = 1;

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct CheckRecord {
    /// The model written passed.
    pub passed: bool,
    /// Each training in turn, until one passed.
    pub attempts: Vec<Attempt>,
}

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Attempt {
    pub seed: u64,
    /// Trained on views from off to one side too (crate::parallax; cards from before: none).
    #[serde(default)]
    pub parallax: bool,
    pub passed: bool,
    /// Map cells above the servo's floor where the target is not, and the worst one's score.
    pub mistakes: usize,
    pub worst: f32,
    /// What the check found, in a sentence.
    pub summary: String,
}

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

/// A model file's short name: the first 12 hex digits of its SHA-256 (what an evaluation
/// groups one model's episodes by).
pub fn digest(onnx: &[u8]) -> String {
    use sha2::Digest as _;
    crate::demo::hex(&sha2::Sha256::digest(onnx))[..12].to_string()
}

pub fn read(path: &Path) -> anyhow::Result<ModelCard> {
    let text = std::fs::read_to_string(path).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
    serde_yaml::from_str(&text).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))
}
