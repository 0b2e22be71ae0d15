//! The recorder: callers hand it what happened, a thread of its own encodes the pictures and
//! writes the file, so a servo step never waits for a PNG encoder or the disk.

use crate::Error;
use crate::topics::{self, Topic};
use foxglove::messages::{
    CircleAnnotation, Color, CompressedImage, FrameTransform, ImageAnnotations, Log, Point2,
    PointsAnnotation, Quaternion, RawImage, TextAnnotation, Timestamp, Vector3, points_annotation,
};
use foxglove::{
    Channel, ChannelBuilder, Context, Encode, McapWriteOptions, McapWriter, PartialMetadata, RawChannel,
    Schema,
};
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex, mpsc};
use std::thread::JoinHandle;
use std::time::{SystemTime, UNIX_EPOCH};

pub use foxglove::messages::log::Level;

/// Frames handed over and not yet written, at most: past this a new frame is dropped (and
/// counted) rather than queued, so a slow disk costs frames in the file, not servo steps.
const FRAMES_IN_FLIGHT: usize = 8;

/// A flush waits at most this long (the frames queued before it are encoded first).
const FLUSH_WAIT: std::time::Duration = std::time::Duration::from_secs(2);

/// How the recording went, for the run's log.
#[derive(Debug, Clone, Default, Serialize)]
pub struct Summary {
    pub path: PathBuf,
    /// The messages' encoded size (the file adds its index, a few per cent).
    pub bytes: u64,
    pub messages: u64,
    pub frames: u64,
    /// Frames dropped because the recorder was still writing earlier ones.
    pub frames_dropped_busy: u64,
    /// Messages dropped because the recording had reached its size cap.
    pub dropped_past_cap: u64,
}

enum Item {
    Log {
        t: u64,
        level: Level,
        text: String,
    },
    Json {
        t: u64,
        topic: Topic,
        bytes: Vec<u8>,
    },
    Frame {
        t: u64,
        width: u32,
        height: u32,
        rgb: Vec<u8>,
    },
    Map {
        t: u64,
        width: u32,
        height: u32,
        values: Vec<f32>,
    },
    Peak {
        t: u64,
        u: f64,
        v: f64,
        yaw_deg: f64,
    },
    Tool {
        t: u64,
        pose: [f64; 7],
    },
    /// Answered once the file holds everything before it.
    Flush(mpsc::SyncSender<()>),
}

pub struct Recorder {
    path: PathBuf,
    tx: Mutex<Option<mpsc::Sender<Item>>>,
    frames_in_flight: Arc<AtomicUsize>,
    frames_dropped: AtomicU64,
    worker: Mutex<Option<JoinHandle<Result<Summary, Error>>>>,
}

fn now_ns() -> u64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| d.as_nanos() as u64)
        .unwrap_or(0)
}

fn stamp(t: u64) -> Option<Timestamp> {
    Some(Timestamp::new(
        (t / 1_000_000_000) as u32,
        (t % 1_000_000_000) as u32,
    ))
}

impl Recorder {
    /// A new recording at `path` (which must not exist), capped at about `cap_bytes`.
    pub fn create(path: &Path, cap_bytes: u64) -> Result<Self, Error> {
        let worker = Worker::open(path, cap_bytes)?;
        let (tx, rx) = mpsc::channel();
        let in_flight = Arc::new(AtomicUsize::new(0));
        let counter = in_flight.clone();
        let handle = std::thread::Builder::new()
            .name("recorder".into())
            .spawn(move || worker.run(rx, counter))
            .map_err(|e| Error::Stopped(e.to_string()))?;
        Ok(Self {
            path: path.to_path_buf(),
            tx: Mutex::new(Some(tx)),
            frames_in_flight: in_flight,
            frames_dropped: AtomicU64::new(0),
            worker: Mutex::new(Some(handle)),
        })
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    fn send(&self, item: Item) {
        let tx = self.tx.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(tx) = tx.as_ref() {
            // A worker that died has said why in finish(); the run goes on without it.
            let _ = tx.send(item);
        }
    }

    /// A line of the run's log (foxglove.Log on `/log`).
    pub fn log(&self, level: Level, text: impl Into<String>) {
        self.send(Item::Log {
            t: now_ns(),
            level,
            text: text.into(),
        });
    }

    /// One JSON message on `topic`.
    pub fn json(&self, topic: Topic, value: &impl Serialize) {
        if let Ok(bytes) = serde_json::to_vec(value) {
            self.send(Item::Json {
                t: now_ns(),
                topic,
                bytes,
            });
        }
    }

    /// A JSON message already encoded (a command as it went to the cell). Not JSON: dropped.
    pub fn json_bytes(&self, topic: Topic, bytes: &[u8]) {
        if serde_json::from_slice::<serde::de::IgnoredAny>(bytes).is_ok() {
            self.send(Item::Json {
                t: now_ns(),
                topic,
                bytes: bytes.to_vec(),
            });
        }
    }

    /// A wrist frame as the plugin saw it (RGB8, row by row), written as PNG on
    /// `/wrist/image`. False when it was dropped because the recorder is behind.
    pub fn frame(&self, width: u32, height: u32, rgb: &[u8]) -> bool {
        if rgb.len() != (width as usize) * (height as usize) * 3 {
            return false;
        }
        if self.frames_in_flight.fetch_add(1, Ordering::SeqCst) >= FRAMES_IN_FLIGHT {
            self.frames_in_flight.fetch_sub(1, Ordering::SeqCst);
            self.frames_dropped.fetch_add(1, Ordering::Relaxed);
            return false;
        }
        self.send(Item::Frame {
            t: now_ns(),
            width,
            height,
            rgb: rgb.to_vec(),
        });
        true
    }

    /// The plugin's activation map (0..1 row by row), as a 32FC1 RawImage on `/plugin/heatmap`.
    pub fn map(&self, width: u32, height: u32, values: &[f32]) {
        if values.len() == (width as usize) * (height as usize) {
            self.send(Item::Map {
                t: now_ns(),
                width,
                height,
                values: values.to_vec(),
            });
        }
    }

    /// Where the plugin's answer points in the frame and the turn it asks for, drawn over
    /// the wrist image (foxglove.ImageAnnotations on `/plugin/peak`).
    pub fn peak(&self, u: f64, v: f64, yaw_deg: f64) {
        self.send(Item::Peak {
            t: now_ns(),
            u,
            v,
            yaw_deg,
        });
    }

    /// The tool's pose in the base frame (x y z qw qx qy qz), foxglove.FrameTransform on `/tf`.
    pub fn tool(&self, pose: [f64; 7]) {
        self.send(Item::Tool { t: now_ns(), pose });
    }

    /// Ends the file's current chunk and waits (up to `FLUSH_WAIT`) until it is written: what
    /// was recorded before survives the host being killed.
    pub fn flush(&self) {
        let (done, written) = mpsc::sync_channel(1);
        self.send(Item::Flush(done));
        let _ = written.recv_timeout(FLUSH_WAIT);
    }

    /// Writes what is queued and closes the file (index and summary); called once, later
    /// calls return the same figures without writing.
    pub fn finish(&self) -> Result<Summary, Error> {
        drop(self.tx.lock().unwrap_or_else(|e| e.into_inner()).take());
        let worker = self.worker.lock().unwrap_or_else(|e| e.into_inner()).take();
        let Some(worker) = worker else {
            return Err(Error::Stopped("finished already".into()));
        };
        let mut summary = worker
            .join()
            .map_err(|_| Error::Stopped("the recorder's thread panicked".into()))??;
        summary.frames_dropped_busy = self.frames_dropped.load(Ordering::Relaxed);
        Ok(summary)
    }
}

impl Drop for Recorder {
    fn drop(&mut self) {
        let _ = self.finish();
    }
}

struct Worker {
    path: PathBuf,
    // The context owns the channels' registrations; dropped with the worker.
    _context: Arc<Context>,
    handle: Option<foxglove::McapWriterHandle<std::io::BufWriter<std::fs::File>>>,
    frame: Channel<CompressedImage>,
    map: Channel<RawImage>,
    peak: Channel<ImageAnnotations>,
    log: Channel<Log>,
    tool: Channel<FrameTransform>,
    json: Vec<(Topic, Arc<RawChannel>)>,
    cap: u64,
    capped: bool,
    summary: Summary,
}

fn file_error(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::File {
        path: path.display().to_string(),
        what: e.to_string(),
    }
}

impl Worker {
    fn open(path: &Path, cap: u64) -> Result<Self, Error> {
        // A context of its own: two recordings in one process (tests, an HMI) never mix.
        let context = Context::new();
        let options = McapWriteOptions::new().compression(None).profile("cellhost");
        let handle = McapWriter::with_options(options)
            .context(&context)
            .create_new_buffered_file(path)
            .map_err(|e| file_error(path, e))?;
        let json = Topic::ALL
            .into_iter()
            .map(|topic| {
                let schema = serde_json::json!({"title": topic.schema_name(), "type": "object"});
                let raw = ChannelBuilder::new(topic.name())
                    .message_encoding("json")
                    .schema(Schema::new(
                        topic.schema_name(),
                        "jsonschema",
                        serde_json::to_vec(&schema).expect("a literal"),
                    ))
                    .context(&context)
                    .build_raw()
                    .map_err(|e| file_error(path, e))?;
                Ok((topic, raw))
            })
            .collect::<Result<Vec<_>, Error>>()?;
        let channel = |topic: &str| ChannelBuilder::new(topic).context(&context);
        Ok(Self {
            path: path.to_path_buf(),
            frame: channel(topics::FRAME).build(),
            map: channel(topics::MAP).build(),
            peak: channel(topics::PEAK).build(),
            log: channel(topics::LOG).build(),
            tool: channel(topics::TOOL).build(),
            _context: context,
            handle: Some(handle),
            json,
            cap,
            capped: false,
            summary: Summary {
                path: path.to_path_buf(),
                ..Default::default()
            },
        })
    }

    fn run(mut self, rx: mpsc::Receiver<Item>, frames_in_flight: Arc<AtomicUsize>) -> Result<Summary, Error> {
        for item in rx {
            if let Item::Frame { .. } = item {
                frames_in_flight.fetch_sub(1, Ordering::SeqCst);
            }
            self.write(item)?;
        }
        if let Some(h) = self.handle.take() {
            h.close().map_err(|e| file_error(&self.path, e))?;
        }
        Ok(self.summary)
    }

    /// Counts a message against the cap; false once the cap is reached (the caller drops it).
    fn admit(&mut self, bytes: usize, kept_past_cap: bool) -> bool {
        if self.summary.bytes + bytes as u64 > self.cap && !self.capped {
            self.capped = true;
            let text = format!(
                "the recording reached its cap of {} MB: frames, maps, states and commands are no longer recorded, the log, steps and answers are (up to a tenth more)",
                self.cap >> 20
            );
            self.log_line(now_ns(), Level::Warning, text);
        }
        // What is kept past the cap is small, but a run of thousands of picks adds it up: a
        // tenth over the cap, nothing more is recorded.
        let over = self.summary.bytes + bytes as u64 > self.cap + self.cap / 10;
        if (self.capped && !kept_past_cap) || over {
            self.summary.dropped_past_cap += 1;
            return false;
        }
        self.summary.bytes += bytes as u64;
        self.summary.messages += 1;
        true
    }

    /// The line that says the cap was reached: counted, never refused.
    fn log_line(&mut self, t: u64, level: Level, message: String) {
        self.summary.bytes += message.len() as u64 + 32;
        self.summary.messages += 1;
        self.write_log(t, level, message);
    }

    fn write_log(&mut self, t: u64, level: Level, message: String) {
        let msg = Log {
            timestamp: stamp(t),
            level: level as i32,
            message,
            name: "cellhost".into(),
            ..Default::default()
        };
        self.log.log_with_time(&msg, t);
    }

    fn write(&mut self, item: Item) -> Result<(), Error> {
        match item {
            Item::Log { t, level, text } => {
                if self.admit(text.len() + 32, true) {
                    self.write_log(t, level, text);
                }
            }
            Item::Json { t, topic, bytes } => {
                if self.admit(bytes.len(), topic.kept_past_cap()) {
                    let raw = &self
                        .json
                        .iter()
                        .find(|(k, _)| *k == topic)
                        .expect("every topic")
                        .1;
                    raw.log_with_meta(&bytes, PartialMetadata::with_log_time(t));
                }
            }
            Item::Frame {
                t,
                width,
                height,
                rgb,
            } => {
                let png = png(width, height, &rgb, image::ExtendedColorType::Rgb8)
                    .map_err(|e| file_error(&self.path, e))?;
                if self.admit(png.len(), false) {
                    self.summary.frames += 1;
                    self.frame.log_with_time(&compressed(t, png), t);
                }
            }
            Item::Map {
                t,
                width,
                height,
                values,
            } => {
                // The scores themselves (32-bit floats): Foxglove's image panel lays a colour
                // map of a chosen range over them; a grey PNG of a map peaking at 0.2 is black.
                let data: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
                let msg = RawImage {
                    timestamp: stamp(t),
                    frame_id: "plugin".into(),
                    width,
                    height,
                    encoding: "32FC1".into(),
                    step: width * 4,
                    data: data.into(),
                };
                if self.admit(msg.encoded_len().unwrap_or(0), false) {
                    self.map.log_with_time(&msg, t);
                }
            }
            Item::Peak { t, u, v, yaw_deg } => {
                let msg = peak_annotations(t, u, v, yaw_deg);
                if self.admit(msg.encoded_len().unwrap_or(256), false) {
                    self.peak.log_with_time(&msg, t);
                }
            }
            Item::Tool { t, pose } => {
                let [x, y, z, qw, qx, qy, qz] = pose;
                let msg = FrameTransform {
                    timestamp: stamp(t),
                    parent_frame_id: "base".into(),
                    child_frame_id: "tool".into(),
                    translation: Some(Vector3 { x, y, z }),
                    rotation: Some(Quaternion {
                        x: qx,
                        y: qy,
                        z: qz,
                        w: qw,
                    }),
                };
                if self.admit(msg.encoded_len().unwrap_or(96), false) {
                    self.tool.log_with_time(&msg, t);
                }
            }
            Item::Flush(done) => {
                if let Some(h) = &self.handle {
                    h.flush().map_err(|e| file_error(&self.path, e))?;
                }
                let _ = done.send(());
            }
        }
        Ok(())
    }
}

fn compressed(t: u64, png: Vec<u8>) -> CompressedImage {
    CompressedImage {
        timestamp: stamp(t),
        frame_id: "wrist".into(),
        data: png.into(),
        format: "png".into(),
    }
}

/// Lossless, so that a replay shows the plugin what it saw; fast, since it runs per frame.
fn png(
    width: u32,
    height: u32,
    pixels: &[u8],
    colour: image::ExtendedColorType,
) -> image::ImageResult<Vec<u8>> {
    use image::ImageEncoder;
    use image::codecs::png::{CompressionType, FilterType, PngEncoder};
    let mut out = Vec::new();
    PngEncoder::new_with_quality(&mut out, CompressionType::Fast, FilterType::Adaptive)
        .write_image(pixels, width, height, colour)?;
    Ok(out)
}

/// A ring on the plugin's peak, a stroke along the turn it asks for, and the turn in words.
fn peak_annotations(t: u64, u: f64, v: f64, yaw_deg: f64) -> ImageAnnotations {
    let yellow = Some(Color {
        r: 1.0,
        g: 0.85,
        b: 0.0,
        a: 1.0,
    });
    let at = |x: f64, y: f64| Point2 { x, y };
    let (s, c) = yaw_deg.to_radians().sin_cos();
    let arm = 40.0;
    ImageAnnotations {
        timestamp: stamp(t),
        circles: vec![CircleAnnotation {
            timestamp: stamp(t),
            position: Some(at(u, v)),
            diameter: 24.0,
            thickness: 3.0,
            outline_color: yellow,
            fill_color: Some(Color {
                r: 0.0,
                g: 0.0,
                b: 0.0,
                a: 0.0,
            }),
            ..Default::default()
        }],
        points: vec![PointsAnnotation {
            timestamp: stamp(t),
            r#type: points_annotation::Type::LineList as i32,
            points: vec![at(u - arm * c, v - arm * s), at(u + arm * c, v + arm * s)],
            outline_color: yellow,
            thickness: 2.0,
            ..Default::default()
        }],
        texts: vec![TextAnnotation {
            timestamp: stamp(t),
            position: Some(at(u + 16.0, v - 16.0)),
            text: format!("turn {yaw_deg:+.0} deg"),
            font_size: 14.0,
            text_color: yellow,
            background_color: Some(Color {
                r: 0.0,
                g: 0.0,
                b: 0.0,
                a: 0.6,
            }),
            ..Default::default()
        }],
        ..Default::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn gradient(w: u32, h: u32) -> Vec<u8> {
        (0..w * h * 3).map(|i| (i % 251) as u8).collect()
    }

    #[test]
    fn what_was_flushed_survives_a_host_killed_before_the_file_was_closed() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("run.mcap");
        let r = Recorder::create(&path, 64 << 20).unwrap();
        r.json(Topic::Session, &serde_json::json!({"servo": 1}));
        assert!(r.frame(64, 48, &gradient(64, 48)));
        r.json(Topic::Answer, &serde_json::json!({"step": 1}));
        r.log(Level::Info, "step one done");
        r.flush();
        // The file as a kill would leave it now: no summary, no footer.
        let copy = dir.path().join("killed.mcap");
        std::fs::copy(&path, &copy).unwrap();
        r.log(Level::Info, "after the kill");
        r.finish().unwrap();

        let killed = crate::read(&copy).unwrap();
        assert!(killed.cut_short.is_some(), "a file without its footer says so");
        let topics: Vec<&str> = killed.messages.iter().map(|m| m.topic.as_str()).collect();
        assert_eq!(
            topics,
            ["/plugin/session", "/wrist/image", "/plugin/answer", "/log"]
        );
        let servos = killed.servos();
        let frame = servos[0].steps[0].frame.as_ref().expect("the frame, lossless");
        assert_eq!(frame.as_raw(), &gradient(64, 48));

        let whole = crate::read(&path).unwrap();
        assert!(whole.cut_short.is_none());
        assert_eq!(whole.messages.len(), 5);
    }

    #[test]
    fn past_its_cap_a_recording_keeps_the_log_steps_and_answers_only() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("run.mcap");
        let r = Recorder::create(&path, 4096).unwrap();
        for step in 0..20 {
            // Noise does not compress: each frame is past the cap on its own.
            let noise: Vec<u8> = (0..32 * 32 * 3u32)
                .map(|i| (i.wrapping_mul(2654435761) >> 13) as u8 ^ step)
                .collect();
            r.frame(32, 32, &noise);
            r.json(Topic::Answer, &serde_json::json!({"step": step}));
            r.json(Topic::State, &serde_json::json!({"stamp_ns": step}));
            r.flush();
        }
        let s = r.finish().unwrap();
        assert!(s.dropped_past_cap >= 20, "{s:?}");
        let rec = crate::read(&path).unwrap();
        let on = |t: &str| rec.messages.iter().filter(|m| m.topic == t).count();
        assert_eq!(on("/plugin/answer"), 20);
        assert!(on("/wrist/image") < 2 && on("/cell/state") < 20);
        let warned = rec
            .messages
            .iter()
            .any(|m| m.topic == "/log" && String::from_utf8_lossy(&m.data).contains("reached its cap"));
        assert!(warned, "the recording says where it stopped recording frames");
    }

    #[test]
    fn what_is_kept_past_the_cap_stops_a_tenth_over_it() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("run.mcap");
        let cap = 64 << 10;
        let r = Recorder::create(&path, cap).unwrap();
        for step in 0..2000 {
            r.json(
                Topic::Answer,
                &serde_json::json!({"step": step, "pad": "x".repeat(100)}),
            );
            r.log(Level::Info, format!("step {step} done"));
        }
        let s = r.finish().unwrap();
        assert!(s.bytes <= cap + cap / 10 + 256, "{s:?}");
        assert!(s.dropped_past_cap > 1000, "{s:?}");
        let file = std::fs::metadata(&path).unwrap().len();
        assert!(file < 2 * cap, "{file} bytes on disk");
    }
}
