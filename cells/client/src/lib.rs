//! A typed, blocking client of the cell protocol over zenoh.
//!
//! It is what a controller needs from a cell and nothing more: frames, state, twists, moves,
//! the gripper, and (for simulated cells) the `sim/` administration. The host (issue 5), the
//! `cellctl` tool and the simulator's tests all use it, so the protocol has one client.

mod client;
mod frame;

pub use client::{CameraWatch, Cell, CellError, StateRecorder, Tap, Tapped};
pub use frame::Frame;
