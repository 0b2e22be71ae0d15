//! Every message of the protocol. Units: metres, seconds, radians, newtons; `stamp_ns` is the
//! cell's clock (simulated time for a simulator, monotonic from the cell's start).

use crate::{Pose, VERSION};
use serde::{Deserialize, Serialize};

/// Attachment of every camera frame; the payload is `height * width * 3` bytes, row-major RGB8.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FrameMeta {
    pub v: u32,
    /// Frame counter, +1 per frame, never reset.
    pub seq: u64,
    pub stamp_ns: u64,
    pub width: u32,
    pub height: u32,
    /// Always `rgb8` in this version.
    pub encoding: String,
    /// Tool centre point pose when the frame was taken.
    pub ee_pose: Pose,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ArmMode {
    /// Holding still.
    Idle,
    /// Following a stream of twists.
    Twist,
    /// Executing a `cmd/move`.
    Move,
    /// Stopped by a fault; `cmd/recover` clears it.
    Fault,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ClockMode {
    /// Simulated time follows the wall clock.
    Realtime,
    /// After each frame the simulator waits for the controller's next command.
    Lockstep,
}

/// Robot state, published at 100 Hz.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct State {
    pub v: u32,
    pub stamp_ns: u64,
    /// Joint positions, rad, joint1..joint7.
    pub q: [f64; 7],
    /// Joint velocities, rad/s.
    pub dq: [f64; 7],
    /// Tool centre point pose.
    pub ee_pose: Pose,
    /// Opening between the fingers, m.
    pub gripper_width: f64,
    /// The gripper closed on something and is holding it.
    pub holding: bool,
    pub mode: ArmMode,
    /// Why the arm is in `fault`.
    pub fault: Option<String>,
    pub clock: ClockMode,
}

/// Tool velocity in the base frame: linear m/s and the yaw rate rad/s about the vertical.
/// Stream at the control rate; the cell stops the arm when none came for `deadman_ms`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Twist {
    pub v: u32,
    pub vx: f64,
    pub vy: f64,
    pub vz: f64,
    pub wz: f64,
}

impl Twist {
    pub fn new(vx: f64, vy: f64, vz: f64, wz: f64) -> Self {
        Self {
            v: VERSION,
            vx,
            vy,
            vz,
            wz,
        }
    }

    pub fn zero() -> Self {
        Self::new(0.0, 0.0, 0.0, 0.0)
    }

    pub fn is_finite(&self) -> bool {
        [self.vx, self.vy, self.vz, self.wz].iter().all(|v| v.is_finite())
    }
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MoveRequest {
    pub v: u32,
    /// Target tool pose. The path is a straight line (position) and a slerp (orientation).
    pub pose: Pose,
    /// Tool speed along the line, m/s; the cell's limit when absent.
    #[serde(default)]
    pub speed: Option<f64>,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MoveDone {
    pub v: u32,
    /// The cell's time when the target was reached.
    pub stamp_ns: u64,
    /// The pose reached.
    pub pose: Pose,
    pub duration_s: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum GripperAction {
    /// Open to `width` (fully when absent).
    Open,
    /// Close with `force` until the fingers stop: on an object or on each other.
    Close,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GripperRequest {
    pub v: u32,
    pub action: GripperAction,
    /// Grasp force per finger, N (close); the cell's default when absent.
    #[serde(default)]
    pub force: Option<f64>,
    /// Opening to move to, m (open).
    #[serde(default)]
    pub width: Option<f64>,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GripperDone {
    pub v: u32,
    pub stamp_ns: u64,
    pub width: f64,
    /// The fingers stopped on something before closing.
    pub holding: bool,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RecoverRequest {
    pub v: u32,
}

/// Plain acknowledgement.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Ack {
    pub v: u32,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ErrorCode {
    /// Not JSON, missing or wrong fields, NaN, absurd values.
    BadRequest,
    UnknownVersion,
    /// A target outside cell.yaml's workspace.
    OutOfWorkspace,
    /// No joint configuration reaches the target.
    Unreachable,
    /// The motion ran into a joint limit on the way.
    JointLimit,
    Timeout,
    /// A newer command took over.
    Preempted,
    /// The arm is in fault; `cmd/recover` first.
    Fault,
    /// The arm touched the table or another obstacle and stopped.
    Contact,
    UnknownObject,
    Internal,
}

/// The reply to a query that failed, sent with zenoh's `reply_err`.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ErrorReply {
    pub v: u32,
    pub code: ErrorCode,
    pub message: String,
}

impl ErrorReply {
    pub fn new(code: ErrorCode, message: impl Into<String>) -> Self {
        Self {
            v: VERSION,
            code,
            message: message.into(),
        }
    }
}

impl std::fmt::Display for ErrorReply {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{:?}: {}", self.code, self.message)
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Level {
    Info,
    Warn,
    Error,
}

/// Something the cell reports on its own, on `events`.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Event {
    pub v: u32,
    pub stamp_ns: u64,
    pub level: Level,
    pub code: ErrorCode,
    pub message: String,
}

// ---- simulator administration (sim/...) ----

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ResetRequest {
    pub v: u32,
    /// None: the scene's default layout. Some(seed): blocks scattered at random, reproducibly.
    #[serde(default)]
    pub seed: Option<u64>,
}

/// Where to put one block. It is dropped onto the table at (x, y) turned `yaw_deg`, or parked
/// off the table (out of every camera's view of the table).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Placement {
    /// Block id or name.
    pub name: String,
    #[serde(default)]
    pub xy: Option<[f64; 2]>,
    #[serde(default)]
    pub yaw_deg: f64,
    #[serde(default)]
    pub parked: bool,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SetObjectsRequest {
    pub v: u32,
    pub objects: Vec<Placement>,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TruthRequest {
    pub v: u32,
}

/// Where an object's top centre appears in the wrist image.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ImageTruth {
    /// Pixel coordinates [u (right), v (down)], pixel (0, 0) = centre of the top-left pixel.
    pub pixel: [f64; 2],
    /// Distance along the optical axis, m.
    pub depth: f64,
    /// Turn of the object's x axis in the image, degrees, counter-clockwise as seen.
    pub yaw_deg: f64,
    /// The point lies inside the image.
    pub in_view: bool,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectTruth {
    pub id: String,
    pub name: String,
    /// Pose of the block's body (the middle of its height), base frame.
    pub pose: Pose,
    /// Height of the block's top above the table, m.
    pub top_z: f64,
    /// Rotation about the vertical, degrees.
    pub yaw_deg: f64,
    pub parked: bool,
    /// Between the fingers and lifted off the table.
    pub grasped: bool,
    pub image: ImageTruth,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Truth {
    pub v: u32,
    pub stamp_ns: u64,
    pub tcp_pose: Pose,
    /// The wrist camera: position and orientation (looking along its -z, MuJoCo convention).
    pub camera_pose: Pose,
    pub objects: Vec<ObjectTruth>,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ClockRequest {
    pub v: u32,
    #[serde(default)]
    pub mode: Option<ClockMode>,
    #[serde(default)]
    pub lockstep_timeout_ms: Option<u64>,
    /// Render and publish wrist frames (off: physics alone, for fast scripted set-ups).
    #[serde(default)]
    pub camera: Option<bool>,
}

impl ClockRequest {
    /// Changes nothing; returns the clock (in lockstep it still counts as a command).
    pub fn query() -> Self {
        Self {
            v: VERSION,
            mode: None,
            lockstep_timeout_ms: None,
            camera: None,
        }
    }

    /// Turns frame rendering and publishing on or off.
    pub fn camera(on: bool) -> Self {
        Self {
            camera: Some(on),
            ..Self::query()
        }
    }
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ClockState {
    pub v: u32,
    pub mode: ClockMode,
    pub lockstep_timeout_ms: u64,
    pub camera: bool,
    pub sim_time_ns: u64,
}

/// Render a named scene camera; the reply payload is a PNG.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RenderRequest {
    pub v: u32,
    /// `overview`, `top` or `wrist`.
    pub camera: String,
    #[serde(default)]
    pub width: Option<u32>,
    #[serde(default)]
    pub height: Option<u32>,
}
