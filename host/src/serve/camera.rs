//! The pages' view of the cell, from the server's own cell client: the wrist camera as PNG at
//! half its size (at most [`FPS`] a second, only while a page is open: a simulator renders
//! only for a subscriber) and the robot's state every [`STATE_EVERY`].

use super::Hub;
use axum::body::Bytes;
use serde_json::json;
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};
use tokio::sync::broadcast;

pub const FPS: f64 = 15.0;
const STATE_EVERY: Duration = Duration::from_millis(100);

pub(crate) struct Feeds {
    /// A frame as `encoded` makes it.
    pub frames: broadcast::Sender<Bytes>,
    /// The cell's state as the page shows it (JSON).
    pub states: broadcast::Sender<Arc<String>>,
    /// Open pages.
    pub viewers: AtomicUsize,
}

impl Feeds {
    pub fn new() -> Self {
        // A page that is slow to take frames misses some; it never holds one back.
        Self {
            frames: broadcast::channel(2).0,
            states: broadcast::channel(4).0,
            viewers: AtomicUsize::new(0),
        }
    }
}

pub(crate) fn start(hub: Arc<Hub>) {
    let h = hub.clone();
    std::thread::spawn(move || frames(&h));
    std::thread::spawn(move || states(&hub));
}

fn frames(hub: &Hub) {
    let period = Duration::from_secs_f64(1.0 / FPS);
    loop {
        if hub.camera.viewers.load(Ordering::SeqCst) == 0 {
            std::thread::sleep(Duration::from_millis(100));
            continue;
        }
        let Ok(_watch) = hub.cell.watch_camera() else {
            std::thread::sleep(Duration::from_secs(1));
            continue;
        };
        while hub.camera.viewers.load(Ordering::SeqCst) > 0 {
            // A frame as it arrives, then a pause: a servo step starts on the same arrival, and
            // on a controller whose cores the step's inference fills, an encode beside it
            // lengthens the step (docs/benchmarks.md, live-view).
            hub.cell.skip_frames();
            let Ok(frame) = hub.cell.next_frame(Duration::from_millis(500)) else {
                continue;
            };
            let taken = Instant::now();
            std::thread::sleep(ENCODE_AFTER);
            if let Ok(png) = encoded(&frame) {
                let _ = hub.camera.frames.send(Bytes::from(png));
            }
            std::thread::sleep(period.saturating_sub(taken.elapsed() + ENCODE_AFTER));
        }
    }
}

/// How long after a frame's arrival the page's copy is made.
const ENCODE_AFTER: Duration = Duration::from_millis(12);

/// The page's copy of a frame: its cell time (8 bytes, little-endian ns), the camera's width
/// and height (2 bytes each: the servo's answers are in its pixels), then a PNG at half the
/// size (a quarter of the encoding: 0.5 ms here, fast compression).
fn encoded(frame: &cell_client::Frame) -> image::ImageResult<Vec<u8>> {
    use image::ImageEncoder;
    use image::codecs::png::{CompressionType, FilterType, PngEncoder};
    let (w, h) = (frame.meta.width, frame.meta.height);
    let half = image::imageops::thumbnail(&frame.to_image(), (w / 2).max(1), (h / 2).max(1));
    let mut out = frame.meta.stamp_ns.to_le_bytes().to_vec();
    out.extend((w as u16).to_le_bytes());
    out.extend((h as u16).to_le_bytes());
    PngEncoder::new_with_quality(&mut out, CompressionType::Fast, FilterType::Sub).write_image(
        half.as_raw(),
        half.width(),
        half.height(),
        image::ExtendedColorType::Rgb8,
    )?;
    Ok(out)
}

fn states(hub: &Hub) {
    loop {
        std::thread::sleep(STATE_EVERY);
        if hub.camera.states.receiver_count() == 0 {
            continue;
        }
        let shown = match hub.cell.state(Duration::from_millis(500)) {
            Ok(s) => {
                let [x, y, z] = s.ee_pose.xyz();
                let speed = s.dq.iter().map(|v| v * v).sum::<f64>().sqrt();
                json!({
                    "type": "state",
                    "stamp_ns": s.stamp_ns,
                    "xyz": [x, y, z],
                    "yaw_deg": s.ee_pose.yaw().to_degrees(),
                    "gripper_mm": s.gripper_width.max(0.0) * 1e3,
                    "holding": s.holding,
                    "mode": s.mode,
                    "fault": s.fault,
                    "clock": s.clock,
                    "joint_speed": speed,
                })
            }
            Err(e) => json!({"type": "state", "error": e.to_string()}),
        };
        let _ = hub.camera.states.send(Arc::new(shown.to_string()));
    }
}
