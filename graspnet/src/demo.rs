//! Demonstrations on disk: `demos/<object>/demo.yaml` + `frame.png`, as the teach skill writes
//! them (docs/graspnet.md). The host writes these types; graspnet reads them.

use crate::frame::Frame;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::path::{Path, PathBuf};

/// The frame size the method is defined for; other sizes are refused, not resized, so that a
/// model's pixel geometry always means the same thing.
pub const FRAME_WIDTH: u32 = 640;
pub const FRAME_HEIGHT: u32 = 480;
pub const DEMO_VERSION: u32 = 1;

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct CameraIntrinsics {
    pub width: u32,
    pub height: u32,
    pub fx: f64,
    pub fy: f64,
    pub cx: f64,
    pub cy: f64,
}

/// `demo.yaml`: one demonstration.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct DemoRecord {
    pub v: u32,
    /// The object's name (the folder name too): `red_cube`.
    pub object: String,
    /// The cell it was taught in.
    pub cell: String,
    /// When it was recorded (RFC 3339 UTC on a real cell).
    pub recorded_at: String,
    /// The wrist frame taken at the hover pose, relative to demo.yaml: `frame.png`.
    pub frame: String,
    pub camera: CameraIntrinsics,
    /// Tool pose where the operator closed the gripper, `[x, y, z, qw, qx, qy, qz]`.
    pub grasp_pose: [f64; 7],
    /// Tool pose where the frame was taken (straight above the grasp pose).
    pub hover_pose: [f64; 7],
    /// Opening of the gripper around the object at the grasp, m, when known.
    #[serde(default)]
    pub grasp_width: Option<f64>,
    /// Where the object lay, by the simulator's ground truth (a demonstration taught in a
    /// simulator by its scripted operator): `[x, y]` of its centre, m, and its turn, degrees.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub object_truth: Option<ObjectPlace>,
}

#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ObjectPlace {
    pub xy: [f64; 2],
    pub yaw_deg: f64,
}

#[derive(Debug, thiserror::Error)]
pub enum DemoError {
    #[error("{path}: {message}")]
    Bad { path: PathBuf, message: String },
}

fn bad(path: &Path, message: impl Into<String>) -> DemoError {
    DemoError::Bad {
        path: path.to_path_buf(),
        message: message.into(),
    }
}

/// A demonstration loaded into memory.
#[derive(Debug, Clone)]
pub struct Demo {
    pub dir: PathBuf,
    pub record: DemoRecord,
    pub frame: Frame,
}

impl Demo {
    /// Loads `dir/demo.yaml` and its frame; every problem names the file.
    pub fn load(dir: &Path) -> Result<Self, DemoError> {
        let yaml_path = dir.join("demo.yaml");
        let text =
            std::fs::read_to_string(&yaml_path).map_err(|e| bad(&yaml_path, format!("cannot read: {e}")))?;
        let record: DemoRecord = serde_yaml::from_str(&text).map_err(|e| {
            let at = e
                .location()
                .map(|l| format!("{}:{}: ", l.line(), l.column()))
                .unwrap_or_default();
            bad(&yaml_path, format!("{at}{e}"))
        })?;
        if record.v != DEMO_VERSION {
            return Err(bad(
                &yaml_path,
                format!("v: unknown version {}, this build reads {DEMO_VERSION}", record.v),
            ));
        }
        let frame_path = dir.join(&record.frame);
        if !frame_path.exists() {
            return Err(bad(&frame_path, "the demonstration has no frame (file missing)"));
        }
        let img =
            image::open(&frame_path).map_err(|e| bad(&frame_path, format!("not a readable image: {e}")))?;
        let rgb = img.to_rgb8();
        if rgb.dimensions() != (FRAME_WIDTH, FRAME_HEIGHT) {
            let (w, h) = rgb.dimensions();
            return Err(bad(
                &frame_path,
                format!(
                    "frame is {w}x{h}; GraspNet demonstrations are {FRAME_WIDTH}x{FRAME_HEIGHT} (not resized, so that pixel geometry stays fixed)"
                ),
            ));
        }
        Ok(Self {
            dir: dir.to_path_buf(),
            record,
            frame: Frame::from_rgb8(&rgb),
        })
    }

    pub fn name(&self) -> &str {
        &self.record.object
    }

    /// SHA-256 of the object name and the frame's pixels: what a model was trained from.
    pub fn fingerprint(&self) -> String {
        let mut h = Sha256::new();
        h.update(self.record.object.as_bytes());
        h.update([0]);
        for v in &self.frame.data {
            h.update(v.to_le_bytes());
        }
        hex(&h.finalize())
    }
}

pub fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// Every demonstration under `root` (one folder per object), sorted by object name.
pub fn load_all(root: &Path) -> Result<Vec<Demo>, DemoError> {
    let entries =
        std::fs::read_dir(root).map_err(|e| bad(root, format!("cannot list demonstrations: {e}")))?;
    let mut dirs: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.join("demo.yaml").exists())
        .collect();
    dirs.sort();
    if dirs.is_empty() {
        return Err(bad(root, "no demonstrations here (expected <object>/demo.yaml)"));
    }
    dirs.iter().map(|d| Demo::load(d)).collect()
}

/// Writes a demonstration folder, frame and demo.yaml staged together and demo.yaml renamed
/// last, so that a crash or a full disk never leaves a half-written demonstration.
pub fn save(dir: &Path, record: &DemoRecord, rgb: &image::RgbImage) -> anyhow::Result<()> {
    let mut png = Vec::new();
    rgb.write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)?;
    let yaml = serde_yaml::to_string(record)?;
    crate::atomic::write_all(&[
        (&dir.join(&record.frame), &png),
        (&dir.join("demo.yaml"), yaml.as_bytes()),
    ])
}
