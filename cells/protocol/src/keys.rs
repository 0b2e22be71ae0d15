//! The key space of one cell: everything lives under `cell/<cell-id>/`.

#[derive(Debug, Clone)]
pub struct Keys {
    prefix: String,
}

impl Keys {
    pub fn new(cell_id: &str) -> Self {
        Self {
            prefix: format!("cell/{cell_id}"),
        }
    }

    fn key(&self, suffix: &str) -> String {
        format!("{}/{suffix}", self.prefix)
    }

    /// Camera frames: put, raw RGB8, attachment [`crate::FrameMeta`].
    pub fn camera(&self, name: &str) -> String {
        self.key(&format!("camera/{name}"))
    }
    /// Robot state: put, [`crate::State`], 100 Hz.
    pub fn state(&self) -> String {
        self.key("state")
    }
    /// Warnings and faults the cell reports on its own (a twist it rejected, a table contact).
    pub fn events(&self) -> String {
        self.key("events")
    }
    /// Tool velocity: put, [`crate::Twist`]; the arm stops when they stop coming.
    pub fn cmd_twist(&self) -> String {
        self.key("cmd/twist")
    }
    /// Straight-line move: query [`crate::MoveRequest`], reply [`crate::MoveDone`] when reached.
    pub fn cmd_move(&self) -> String {
        self.key("cmd/move")
    }
    /// Gripper: query [`crate::GripperRequest`], reply [`crate::GripperDone`].
    pub fn cmd_gripper(&self) -> String {
        self.key("cmd/gripper")
    }
    /// Clears a fault (e.g. after a table contact): query [`crate::RecoverRequest`].
    pub fn cmd_recover(&self) -> String {
        self.key("cmd/recover")
    }
    /// Liveliness token, present while the cell is alive.
    pub fn health(&self) -> String {
        self.key("health")
    }
    /// Simulator-only administration; a real cell does not serve these.
    pub fn sim_reset(&self) -> String {
        self.key("sim/reset")
    }
    pub fn sim_objects(&self) -> String {
        self.key("sim/objects")
    }
    pub fn sim_truth(&self) -> String {
        self.key("sim/truth")
    }
    pub fn sim_clock(&self) -> String {
        self.key("sim/clock")
    }
    pub fn sim_render(&self) -> String {
        self.key("sim/render")
    }
}
