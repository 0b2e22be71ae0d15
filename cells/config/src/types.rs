//! The cell.yaml schema. Units: metres, seconds, radians unless a field name says otherwise
//! (`_deg`, `_mm`, `_ms`, `_hz`). Frames: the robot base frame, z up, table top at `table.height`.

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::PathBuf;

/// The schema version this crate reads.
pub const CELL_YAML_VERSION: u32 = 1;

#[derive(Debug, Clone, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CellConfig {
    /// Schema version; must be 1.
    pub v: u32,
    /// Cell id: the zenoh key prefix is `cell/<id>/`. Lowercase letters, digits, `-` and `_`.
    pub id: String,
    #[serde(default)]
    pub description: String,
    pub zenoh: ZenohConfig,
    pub camera: CameraConfig,
    pub table: TableConfig,
    /// Height of the tool centre point above the table top when a frame is taken (teach, pick).
    pub hover_height: f64,
    /// Box the tool centre point must stay in (base frame).
    pub workspace: Workspace,
    pub limits: Limits,
    pub gripper: GripperConfig,
    /// Named poses of the tool centre point (`home`, bins, ...), pointing straight down.
    pub poses: BTreeMap<String, NamedPose>,
    /// The objects of the cell, in id order.
    pub blocks: Vec<Block>,
    /// Limits every vision plugin runs under (defaults when absent).
    #[serde(default)]
    pub plugins: PluginLimits,
    /// Present only for a simulated cell.
    #[serde(default)]
    pub sim: Option<SimConfig>,
    /// The file this was loaded from (not part of the YAML).
    #[serde(skip)]
    pub source: PathBuf,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum ZenohMode {
    Peer,
    Client,
    Router,
}

#[derive(Debug, Clone, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ZenohConfig {
    /// `peer` (direct), `client` (through a router) or `router`.
    pub mode: ZenohMode,
    /// Endpoints the cell listens on, e.g. `tcp/127.0.0.1:7447`.
    #[serde(default)]
    pub listen: Vec<String>,
    /// Endpoints to connect to (a router, or the cell from the host's side).
    #[serde(default)]
    pub connect: Vec<String>,
    /// Multicast scouting finds peers on the LAN; off for determinism and tests.
    #[serde(default)]
    pub multicast_scouting: bool,
}

#[derive(Debug, Clone, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CameraConfig {
    /// Name of the camera (the MJCF camera for a simulated cell).
    pub name: String,
    pub width: u32,
    pub height: u32,
    /// Pinhole intrinsics in pixels; pixel (0, 0) is the centre of the top-left pixel.
    pub fx: f64,
    pub fy: f64,
    pub cx: f64,
    pub cy: f64,
    pub rate_hz: f64,
}

#[derive(Debug, Clone, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TableConfig {
    /// Height of the table top in the base frame.
    pub height: f64,
}

#[derive(Debug, Clone, Copy, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Workspace {
    pub x: [f64; 2],
    pub y: [f64; 2],
    pub z: [f64; 2],
}

impl Workspace {
    pub fn contains(&self, p: [f64; 3]) -> bool {
        [self.x, self.y, self.z]
            .iter()
            .zip(p)
            .all(|(r, v)| v >= r[0] && v <= r[1])
    }

    /// The nearest point inside the box.
    pub fn clamp(&self, p: [f64; 3]) -> [f64; 3] {
        let r = [self.x, self.y, self.z];
        std::array::from_fn(|i| p[i].clamp(r[i][0], r[i][1]))
    }
}

#[derive(Debug, Clone, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Limits {
    /// Tool speed limit, m/s (twists are clamped to it, moves may not exceed it).
    pub linear_speed: f64,
    /// Yaw rate limit, rad/s.
    pub angular_speed: f64,
    /// Tool acceleration limit, m/s^2 (also the deceleration of a stop).
    pub linear_accel: f64,
    /// Yaw acceleration limit, rad/s^2.
    pub angular_accel: f64,
    /// Deceleration of a stop (deadman, a refused twist), m/s^2; the yaw rate stops at 4x this
    /// in rad/s^2.
    pub stop_accel: f64,
    /// The arm stops when no twist arrived for this long while moving by twist.
    pub deadman_ms: u64,
}

/// The sandbox of a vision plugin (docs/plugins.md).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct PluginLimits {
    /// The controller's plugin folder (`cellhost plugin install` puts plugins there),
    /// relative to this file; absent: the host build's own, `target/plugins`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub dir: Option<PathBuf>,
    /// Cap on a plugin instance's linear memory, MiB.
    pub memory_mb: u32,
    /// Longest one `step` (or `activation`) may run before it is cut off, ms.
    pub step_budget_ms: u64,
    /// Longest instantiation plus `configure` may run, ms (a model is parsed then).
    pub configure_budget_ms: u64,
}

impl Default for PluginLimits {
    fn default() -> Self {
        Self {
            dir: None,
            memory_mb: 256,
            step_budget_ms: 100,
            configure_budget_ms: 10_000,
        }
    }
}

#[derive(Debug, Clone, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct GripperConfig {
    /// Opening between the fingers when fully open, m.
    pub max_width: f64,
    /// Largest grasp force a request may ask for, N.
    pub max_force: f64,
    /// Grasp force when a request names none, N.
    pub default_force: f64,
    /// Finger speed, m/s (opening width per second).
    pub speed: f64,
}

#[derive(Debug, Clone, Copy, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct NamedPose {
    /// Tool centre point position, base frame.
    pub xyz: [f64; 3],
    /// Rotation of the gripper about the vertical, degrees (0: fingers close along base y).
    #[serde(default)]
    pub yaw_deg: f64,
}

#[derive(Debug, Clone, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Block {
    /// Stable id, also the body name in the scene: `block01` .. `block10`.
    pub id: String,
    /// Human name used in programs: `red_cube`.
    pub name: String,
    pub shape: String,
    pub color: String,
    /// Bounding box of the block lying as placed: x, y, z in millimetres.
    pub size_mm: [f64; 3],
    /// Id of a block that looks like this one (same colour, other shape or size).
    #[serde(default)]
    pub lookalike: Option<String>,
    /// The turn of the gripper about the vertical, relative to the block, that a demonstrator
    /// would choose to grasp it (degrees; at 0 the fingers close along the block's y axis).
    #[serde(default)]
    pub grasp_yaw_deg: f64,
}

#[derive(Debug, Clone, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SimConfig {
    /// The MJCF scene, relative to cell.yaml.
    pub scene: PathBuf,
    /// Lockstep clock: how long the simulator waits for the controller after a frame, ms.
    pub lockstep_timeout_ms: u64,
    /// Area of the table where a seeded reset scatters the blocks (x and y ranges).
    pub layout_area: LayoutArea,
}

#[derive(Debug, Clone, Copy, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct LayoutArea {
    pub x: [f64; 2],
    pub y: [f64; 2],
}
