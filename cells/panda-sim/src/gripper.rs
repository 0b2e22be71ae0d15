//! The parallel gripper: a width servo whose force saturates at the requested grasp force, the
//! way the Franka Hand grasps (move until blocked, then squeeze with a set force).

use cell_config::GripperConfig;
use cell_protocol::{ErrorCode, ErrorReply, GripperAction, GripperRequest};

/// Width servo stiffness, N/m; the finger joints' damping in the MJCF damps it.
const KP: f64 = 3000.0;
/// Fingers count as stopped below this speed, m/s, for this long, s.
const STILL: (f64, f64) = (0.002, 0.1);
/// Closed to less than this, nothing is between the fingers.
const EMPTY_WIDTH: f64 = 0.002;
const TIMEOUT_S: f64 = 4.0;

#[derive(Debug, Clone, Copy)]
enum Goal {
    Open { width: f64 },
    Close { force: f64 },
}

pub struct Gripper {
    config: GripperConfig,
    goal: Goal,
    /// The width the servo aims at, ramped at the finger speed.
    target: f64,
    started: f64,
    still_since: Option<f64>,
    busy: bool,
    holding: bool,
}

/// A gripper action that finished.
#[derive(Debug, Clone, Copy)]
pub struct GripperOutcome {
    pub width: f64,
    pub holding: bool,
}

impl Gripper {
    pub fn new(config: GripperConfig) -> Self {
        let width = config.max_width;
        Self {
            config,
            goal: Goal::Open { width },
            target: width,
            started: 0.0,
            still_since: None,
            busy: false,
            holding: false,
        }
    }

    pub fn reset(&mut self, width: f64) {
        self.goal = Goal::Open {
            width: self.config.max_width,
        };
        self.target = width;
        self.busy = false;
        self.holding = false;
        self.still_since = None;
    }

    pub fn holding(&self) -> bool {
        self.holding
    }

    pub fn busy(&self) -> bool {
        self.busy
    }

    pub fn start(&mut self, req: &GripperRequest, width: f64, now: f64) -> Result<(), ErrorReply> {
        let bad = |m: String| Err(ErrorReply::new(ErrorCode::BadRequest, m));
        self.goal = match req.action {
            GripperAction::Open => {
                let w = req.width.unwrap_or(self.config.max_width);
                if !(w.is_finite() && (0.0..=self.config.max_width).contains(&w)) {
                    return bad(format!("width {w} must be in [0, {}] m", self.config.max_width));
                }
                Goal::Open { width: w }
            }
            GripperAction::Close => {
                let f = req.force.unwrap_or(self.config.default_force);
                if !(f.is_finite() && f > 0.0 && f <= self.config.max_force) {
                    return bad(format!("force {f} must be in (0, {}] N", self.config.max_force));
                }
                Goal::Close { force: f }
            }
        };
        self.target = width;
        self.started = now;
        self.still_since = None;
        self.busy = true;
        self.holding = false;
        Ok(())
    }

    /// One control step: the finger force (positive opens), and the outcome when the action ends.
    pub fn step(&mut self, now: f64, dt: f64, width: f64, speed: f64) -> (f64, Option<GripperOutcome>) {
        let (goal_width, force_limit) = match self.goal {
            Goal::Open { width } => (width, self.config.max_force),
            Goal::Close { force } => (0.0, force),
        };
        let step = self.config.speed * dt;
        self.target += (goal_width - self.target).clamp(-step, step);
        let force = (KP * (self.target - width)).clamp(-force_limit, force_limit);

        if let Goal::Close { .. } = self.goal {
            // Holding: still squeezing something, not closed on nothing.
            if !self.busy {
                self.holding = self.holding && width > EMPTY_WIDTH;
            }
        }
        if !self.busy {
            return (force, None);
        }
        self.still_since = if speed.abs() < STILL.0 {
            self.still_since.or(Some(now))
        } else {
            None
        };
        let still = self.still_since.is_some_and(|t| now - t >= STILL.1);
        let done = match self.goal {
            Goal::Open { width: w } => (width - w).abs() < 0.001 && still,
            // Closed when the target has run past the fingers and they stopped: blocked.
            Goal::Close { .. } => (self.target < width - 0.002 || width < EMPTY_WIDTH) && still,
        };
        if done || now - self.started > TIMEOUT_S {
            self.busy = false;
            self.holding = matches!(self.goal, Goal::Close { .. }) && width > EMPTY_WIDTH;
            return (
                force,
                Some(GripperOutcome {
                    width,
                    holding: self.holding,
                }),
            );
        }
        (force, None)
    }
}
