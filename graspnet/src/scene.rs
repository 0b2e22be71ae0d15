//! Held-out scenes (`scenes.yaml` + PNG frames): the target moved and turned away from where it
//! was taught, other blocks around it, rendered by the simulator from the demonstration's
//! hover pose, with ground truth. Written by `cargo xtask fixtures`
//! (graspnet/examples/record_demos/scenes.rs); read by the vision plugins' tests.

use serde::{Deserialize, Serialize};
use std::path::Path;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// The frame's file, beside scenes.yaml.
    pub frame: String,
    /// Where a plugin should point, pixels: the demonstration's image centre carried along
    /// with the block (the servo brings the camera back to where it was relative to the block,
    /// so the grasp taught from there applies).
    pub aim: [f64; 2],
    /// The block's top centre in the image, pixels.
    pub block_pixel: [f64; 2],
    /// How the block appears turned against the demonstration frame, degrees,
    /// counter-clockwise as seen.
    pub turned_deg: f64,
    /// The block's offset from its taught position on the table, m, and its extra turn.
    pub moved_m: [f64; 2],
    pub turned_on_table_deg: f64,
    /// The other blocks in view (ids).
    pub others: Vec<String>,
}

/// The scenes of one object folder.
pub fn load(dir: &Path) -> anyhow::Result<Vec<Scene>> {
    let path = dir.join("scenes.yaml");
    let text = std::fs::read_to_string(&path)
        .map_err(|e| anyhow::anyhow!("{}: cannot read: {e}", path.display()))?;
    serde_yaml::from_str(&text).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))
}
