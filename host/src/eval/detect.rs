//! A vision plugin's first answer on held-out scenes: a fresh instance per scene, so each
//! answer is the whole-frame search over every rotation that starts a pick. Right means seen,
//! pointing within `POSITION_TOLERANCE_PX` of the aim, and turned within
//! `ROTATION_TOLERANCE_DEG` of the block (up to the block's symmetry, as the model's labels
//! are).

use anyhow::Context;
use graspnet::scene::Scene;
use graspnet::symmetry::Symmetry;
use plugin_runtime::{Frame, Limits, Loaded, Runtime};
use serde::Serialize;
use std::path::Path;

/// One cell of the plugin's 8 px map.
pub const POSITION_TOLERANCE_PX: f64 = 8.0;
/// Half the 10-degree rotation step, plus the +-3 degrees a positive may be turned.
pub const ROTATION_TOLERANCE_DEG: f64 = 8.0;

#[derive(Debug, Clone, Serialize)]
pub struct Detection {
    pub frame: String,
    pub seen: bool,
    pub score: f32,
    /// Where it pointed (frame pixels) and the rotation it chose, degrees.
    pub pointed: [f64; 2],
    pub yaw_deg: f32,
    /// From the aim (the nearest symmetric one), pixels.
    pub position_error_px: f64,
    /// From the block's turn (up to symmetry), degrees.
    pub rotation_error_deg: f64,
    pub right: bool,
}

pub fn run(
    runtime: &Runtime,
    plugin: &Loaded,
    limits: Limits,
    model: &[u8],
    symmetry: &Symmetry,
    dir: &Path,
    scenes: &[Scene],
) -> anyhow::Result<Vec<Detection>> {
    let mut out = Vec::new();
    for s in scenes {
        let path = dir.join(&s.frame);
        let img = image::open(&path)
            .with_context(|| format!("{}: cannot read", path.display()))?
            .to_rgb8();
        // The plugin's directions start at the image centre.
        let (cu, cv) = (
            (img.width() as f64 - 1.0) / 2.0,
            (img.height() as f64 - 1.0) / 2.0,
        );
        let frame = Frame {
            width: img.width(),
            height: img.height(),
            rgb: img.into_raw(),
            stamp_ns: 0,
        };
        let mut p = runtime.instantiate(plugin, limits, model, "")?;
        let a = p.step(&frame)?;
        let pointed = [cu + a.du as f64, cv + a.dv as f64];
        // The block as it lies, or turned by any angle at which it looks the same.
        let position_error_px = symmetry
            .angles
            .iter()
            .map(|k| {
                let aim = s.aim_turned(*k as f64);
                (pointed[0] - aim[0]).hypot(pointed[1] - aim[1])
            })
            .fold(f64::INFINITY, f64::min);
        let rotation_error_deg = symmetry.distance((a.yaw_deg as f64 - s.turned_deg) as f32) as f64;
        out.push(Detection {
            frame: s.frame.clone(),
            seen: a.seen,
            score: a.score,
            pointed,
            yaw_deg: a.yaw_deg,
            position_error_px,
            rotation_error_deg,
            right: a.seen
                && position_error_px <= POSITION_TOLERANCE_PX
                && rotation_error_deg <= ROTATION_TOLERANCE_DEG,
        });
    }
    Ok(out)
}
