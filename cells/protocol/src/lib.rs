//! The cell protocol, shared by every cell driver and every controller.
//!
//! docs/cell-protocol.md is the specification (keys, payloads, units, frames) for clients in
//! other languages; this crate is its Rust form. Small messages are JSON with a version field
//! `v`; camera frames are raw RGB8 bytes with a JSON attachment ([`FrameMeta`]).

mod decode;
mod keys;
mod messages;
mod pose;
mod session;

pub use decode::{ProtocolError, decode, encode};
pub use keys::Keys;
pub use messages::*;
pub use pose::Pose;
pub use session::{Endpoints, zenoh_config};

/// The protocol version every message carries in `v`.
pub const VERSION: u32 = 1;
