//! What a run shows while it runs, for the operator's page (`cellhost serve`): the log, the
//! steps, the plugin's answers and maps, training progress, and the page's pendant.
//!
//! Sending never waits: each page's socket has a bounded queue (tokio's broadcast) and a page
//! that falls behind loses the oldest events, never a control tick of the run.

use serde::Serialize;
use std::sync::mpsc;
use std::sync::{Arc, Mutex};
use tokio::sync::broadcast;

/// Events a page receives, as JSON with a `type` field.
#[derive(Debug, Clone, Serialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum Event {
    /// A run began (its report folder's name).
    RunStarted { program: String, report: String },
    /// A line of the run's log, as written to log.txt.
    Log { line: String },
    /// A step finished.
    Step { step: String, duration_s: f64, ok: bool },
    /// A servo step's answer, in frame pixels (`u`, `v`: where the peak is; `yaw_deg`: the
    /// turn the plugin chose), with the stamp of the frame it answered.
    Answer {
        servo: usize,
        step: usize,
        stamp_ns: u64,
        seen: bool,
        aligned: bool,
        u: f64,
        v: f64,
        yaw_deg: f64,
        score: f64,
    },
    /// The plugin's activation map (row-major scores 0-1) of a frame: of one view of a servo
    /// phase (`view`: its first, the aligned one), made as the phase ends, or of a step's frame
    /// while a page watches (`live`), with the frame's stamp.
    Map {
        servo: usize,
        step: usize,
        view: String,
        stamp_ns: u64,
        width: u32,
        height: u32,
        /// Cell (i, j) is centred on frame pixel (offset + stride * j, offset + stride * i).
        stride: f32,
        offset: f32,
        values: Vec<f32>,
    },
    /// Training: an iteration done, or a validation.
    Train {
        iteration: usize,
        of: usize,
        loss: Option<f32>,
        accuracy: Option<f64>,
    },
    /// A teach step waits for the operator to jog onto `object` and confirm (or stopped waiting).
    Guide { object: String, waiting: bool },
    /// A demonstration was recorded: its frame, relative to the workspace.
    Taught { object: String, frame: String },
    /// The run ended.
    RunEnded {
        ok: bool,
        error: Option<String>,
        report: String,
    },
}

/// What the page's pendant sends a teach step that waits for it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Jog {
    /// Move at this twist (m/s, rad/s) until the next jog or the hold time runs out.
    Move([f64; 4]),
    Confirm,
    Abort,
}

pub struct Live {
    events: broadcast::Sender<Arc<Event>>,
    /// Set while a teach step waits for the page's pendant.
    pendant: Mutex<Option<mpsc::Sender<Jog>>>,
}

impl Default for Live {
    fn default() -> Self {
        Self::new()
    }
}

impl Live {
    pub fn new() -> Self {
        // A page that falls this many events behind loses the oldest (a servo phase is ~100).
        let (events, _) = broadcast::channel(1024);
        Self {
            events,
            pendant: Mutex::new(None),
        }
    }

    pub fn send(&self, e: Event) {
        // No page listening is not an error.
        let _ = self.events.send(Arc::new(e));
    }

    /// Whether a page is connected (extra work for it only then).
    pub fn watched(&self) -> bool {
        self.events.receiver_count() > 0
    }

    pub fn subscribe(&self) -> broadcast::Receiver<Arc<Event>> {
        self.events.subscribe()
    }

    /// The page's pendant, for a teach step: jogs arrive on the receiver until it drops.
    pub fn take_pendant(&self) -> mpsc::Receiver<Jog> {
        let (tx, rx) = mpsc::channel();
        *self.pendant.lock().unwrap_or_else(|e| e.into_inner()) = Some(tx);
        rx
    }

    /// Hands a jog to the waiting teach step; false when none waits.
    pub fn jog(&self, j: Jog) -> bool {
        let mut p = self.pendant.lock().unwrap_or_else(|e| e.into_inner());
        match p.as_ref().map(|tx| tx.send(j)) {
            Some(Ok(())) => true,
            Some(Err(_)) => {
                *p = None;
                false
            }
            None => false,
        }
    }
}
