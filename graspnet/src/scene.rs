//! Held-out scenes (`scenes.yaml` + PNG frames): the target moved and turned away from where it
//! was taught, other blocks around it, rendered by the simulator from the demonstration's
//! hover pose, with ground truth. Written by `cargo xtask fixtures`
//! (graspnet/examples/record_demos/scenes.rs); read by the vision plugins' tests.

use serde::{Deserialize, Serialize};
use std::path::Path;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// The scene's seed (its split: docs/evaluation.md) and the `sim_shuffle` seed of its
    /// layout; absent in scenes recorded before they were kept.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub layout_seed: Option<u64>,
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

/// Where a plugin should point when the block lies at `block_pixel` turned `turned_deg` (as
/// seen, counter-clockwise) against the demonstration, whose image centre was `demo_offset`
/// from the block: that offset turned with the block. The plugins' convention
/// (docs/plugins.md): R(a) (dx, dy) = (c dx + s dy, -s dx + c dy), v down.
pub fn aim(block_pixel: [f64; 2], demo_offset: [f64; 2], turned_deg: f64) -> [f64; 2] {
    let (s, c) = turned_deg.to_radians().sin_cos();
    let [dx, dy] = demo_offset;
    [block_pixel[0] + c * dx + s * dy, block_pixel[1] - s * dx + c * dy]
}

impl Scene {
    /// The aim had the block been turned `extra_deg` more: for a symmetric block every
    /// symmetric turn is as good an answer as the one the simulator used.
    pub fn aim_turned(&self, extra_deg: f64) -> [f64; 2] {
        let d = [
            self.aim[0] - self.block_pixel[0],
            self.aim[1] - self.block_pixel[1],
        ];
        aim(self.block_pixel, d, extra_deg)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_aim_turns_with_the_block() {
        // The demonstration's centre 10 px right of the block; the block turned a quarter
        // counter-clockwise as seen (v down): the aim is 10 px above it.
        let a = aim([100.0, 100.0], [10.0, 0.0], 90.0);
        assert!((a[0] - 100.0).abs() < 1e-9 && (a[1] - 90.0).abs() < 1e-9, "{a:?}");
    }
}
