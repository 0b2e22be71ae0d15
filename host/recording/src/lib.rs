//! A run's recording as an MCAP file that Foxglove and Rerun open: the frames the vision
//! plugin saw, its activation maps and answers, the commands sent to the cell, the robot's
//! state and the program's log and step events. Images and poses use Foxglove's well-known
//! schemas (protobuf); what has no well-known schema (answers, commands, steps) is JSON with
//! a JSON Schema. The same file read back is what `cellhost replay` feeds a plugin.

mod reader;
mod topics;
mod writer;

pub use reader::{Message, Recording, Servo, Step, read};
pub use topics::Topic;
pub use writer::{Level, Recorder, Summary};

#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error("{path}: {what}")]
    File { path: String, what: String },
    #[error("{path}: not an MCAP recording ({what})")]
    NotMcap { path: String, what: String },
    #[error("the recorder stopped: {0}")]
    Stopped(String),
}
