//! A recording read back: its messages in the order they were written, and the servo phases
//! in it (each a session and its steps: the frame the plugin saw and what it answered).

use crate::Error;
use crate::topics::{self, Topic};
use foxglove::Decode;
use foxglove::messages::CompressedImage;
use std::path::Path;

pub struct Message {
    pub log_time_ns: u64,
    pub topic: String,
    pub data: Vec<u8>,
}

impl Message {
    /// The message as JSON (the JSON topics); None on the protobuf ones.
    pub fn json(&self) -> Option<serde_json::Value> {
        Topic::of_name(&self.topic)?;
        serde_json::from_slice(&self.data).ok()
    }
}

pub struct Recording {
    pub messages: Vec<Message>,
    /// Why reading stopped before the file's end: a file cut short (the host was killed) is
    /// read as far as it goes.
    pub cut_short: Option<String>,
}

/// One step of a servo phase, as recorded.
pub struct Step {
    /// The plugin's answer (`/plugin/answer`).
    pub answer: serde_json::Value,
    /// The frame it answered, when it was recorded (past the size cap, or dropped while the
    /// recorder was behind, it is not).
    pub frame: Option<image::RgbImage>,
}

pub struct Servo {
    /// `/plugin/session`: the plugin, object, model and settings.
    pub session: serde_json::Value,
    pub steps: Vec<Step>,
}

pub fn read(path: &Path) -> Result<Recording, Error> {
    let bytes = std::fs::read(path).map_err(|e| Error::File {
        path: path.display().to_string(),
        what: e.to_string(),
    })?;
    let stream = mcap::MessageStream::new(&bytes).map_err(|e| Error::NotMcap {
        path: path.display().to_string(),
        what: e.to_string(),
    })?;
    let mut messages = vec![];
    let mut cut_short = None;
    for m in stream {
        match m {
            Ok(m) => messages.push(Message {
                log_time_ns: m.log_time,
                topic: m.channel.topic.clone(),
                data: m.data.into_owned(),
            }),
            Err(e) => {
                cut_short = Some(e.to_string());
                break;
            }
        }
    }
    Ok(Recording { messages, cut_short })
}

impl Recording {
    /// The servo phases: each session message opens one; each answer is paired with the
    /// frame recorded since the answer before it.
    pub fn servos(&self) -> Vec<Servo> {
        let mut out: Vec<Servo> = vec![];
        let mut frame: Option<&[u8]> = None;
        for m in &self.messages {
            match m.topic.as_str() {
                t if t == Topic::Session.name() => {
                    if let Some(session) = m.json() {
                        out.push(Servo {
                            session,
                            steps: vec![],
                        });
                    }
                    frame = None;
                }
                topics::FRAME => frame = Some(&m.data),
                t if t == Topic::Answer.name() => {
                    let (Some(servo), Some(answer)) = (out.last_mut(), m.json()) else {
                        continue;
                    };
                    servo.steps.push(Step {
                        answer,
                        frame: frame.take().and_then(decode_frame),
                    });
                }
                _ => {}
            }
        }
        out
    }
}

fn decode_frame(data: &[u8]) -> Option<image::RgbImage> {
    let msg = CompressedImage::decode(data).ok()?;
    image::load_from_memory_with_format(&msg.data, image::ImageFormat::Png)
        .ok()
        .map(|i| i.to_rgb8())
}
