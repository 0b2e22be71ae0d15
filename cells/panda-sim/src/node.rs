//! The simulator as a zenoh node: serves the cell protocol around a [`Sim`], with a realtime
//! or a lockstep clock.
//!
//! One thread owns MuJoCo and the GL contexts. zenoh's callbacks only forward what arrives to
//! an inbox channel; the loop handles it between physics steps (realtime) or at frame
//! boundaries (lockstep, so that identical commands give identical frames).

use crate::arm::ArmEvent;
use crate::pacer::Pacer;
use crate::sim::{Sim, SimEvent};
use anyhow::Context;
use cell_config::CellConfig;
use cell_protocol::*;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError};
use std::time::{Duration, Instant};
use zenoh::Wait;
use zenoh::qos::CongestionControl;
use zenoh::query::Query;

pub struct NodeOptions {
    pub endpoints: Endpoints,
    pub clock: ClockMode,
    pub lockstep_timeout: Duration,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    Move,
    Gripper,
    Recover,
    Reset,
    Objects,
    Truth,
    Clock,
    Render,
}

impl Kind {
    /// Whether it counts as the controller's next command for the lockstep clock. Looking
    /// (truth, render) does not: an observer must not advance a lockstep simulation.
    fn is_command(self) -> bool {
        !matches!(self, Kind::Truth | Kind::Render)
    }
}

enum Inbox {
    Twist(Vec<u8>),
    Query(Kind, Query),
    /// Whether anyone subscribes to the camera changed.
    Watched,
}

impl Inbox {
    fn is_command(&self) -> bool {
        match self {
            Inbox::Twist(_) => true,
            Inbox::Query(kind, _) => kind.is_command(),
            Inbox::Watched => false,
        }
    }
}

/// Lockstep: held messages past this many mean a controller that commands faster than the
/// frames come; they are then all applied at once, as before the rule of one a frame.
const HELD_MAX: usize = 64;

/// How a lockstep wait for the controller's command ended.
#[derive(PartialEq)]
enum Woke {
    Command,
    /// Someone began to watch the camera: they get the frame of now, and the wait goes on.
    Watched,
    Timeout,
}

struct Node {
    sim: Sim,
    session: zenoh::Session,
    keys: Keys,
    inbox: Receiver<Inbox>,
    /// For the camera's matching listener (Inbox::Watched).
    to_inbox: mpsc::Sender<Inbox>,
    /// Whether any subscriber matches the camera's key: frames nobody receives are not
    /// rendered (on llvmpipe a render is most of a lockstep frame's cost).
    watched: Arc<AtomicBool>,
    clock: ClockMode,
    lockstep_timeout: Duration,
    camera: bool,
    pending_move: Option<Query>,
    pending_gripper: Option<Query>,
    /// Lockstep: what came after the frame's command, in order, for the frames after it. One
    /// command a frame, whenever each arrives: two sent back to back (a clock query, then a
    /// setting) advanced one frame or two by how soon the second came.
    held: std::collections::VecDeque<Inbox>,
    steps_per_frame: u64,
    steps_per_state: u64,
    /// Realtime only.
    pacer: Pacer,
}

pub fn run(cell: CellConfig, opts: NodeOptions, shutdown: Arc<AtomicBool>) -> anyhow::Result<()> {
    let sim = Sim::new(&cell)?;
    let dt = sim.dt();
    let frame_period = 1.0 / cell.camera.rate_hz;
    let steps_per_frame = (frame_period / dt).round() as u64;
    anyhow::ensure!(
        ((steps_per_frame as f64 * dt) - frame_period).abs() < 1e-9,
        "the camera period {frame_period} s is not a whole number of physics steps of {dt} s"
    );
    let keys = Keys::new(&cell.id);
    let config = zenoh_config(&opts.endpoints).map_err(|e| anyhow::anyhow!("zenoh configuration: {e}"))?;
    let session = zenoh::open(config).wait().map_err(|e| {
        anyhow::anyhow!(
            "cannot open the zenoh session on {:?}: {e}",
            opts.endpoints.listen
        )
    })?;
    let (tx, inbox) = mpsc::channel();

    let twist_tx = tx.clone();
    let _twist = session
        .declare_subscriber(keys.cmd_twist())
        .callback(move |s| {
            let _ = twist_tx.send(Inbox::Twist(s.payload().to_bytes().into_owned()));
        })
        .wait()
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    let mut queryables = Vec::new();
    for (key, kind) in [
        (keys.cmd_move(), Kind::Move),
        (keys.cmd_gripper(), Kind::Gripper),
        (keys.cmd_recover(), Kind::Recover),
        (keys.sim_reset(), Kind::Reset),
        (keys.sim_objects(), Kind::Objects),
        (keys.sim_truth(), Kind::Truth),
        (keys.sim_clock(), Kind::Clock),
        (keys.sim_render(), Kind::Render),
    ] {
        let tx = tx.clone();
        queryables.push(
            session
                .declare_queryable(key)
                .callback(move |q| {
                    let _ = tx.send(Inbox::Query(kind, q));
                })
                .wait()
                .map_err(|e| anyhow::anyhow!("{e}"))?,
        );
    }
    let _token = session
        .liveliness()
        .declare_token(keys.health())
        .wait()
        .map_err(|e| anyhow::anyhow!("{e}"))?;

    let mut node = Node {
        sim,
        session,
        keys,
        inbox,
        to_inbox: tx,
        watched: Arc::new(AtomicBool::new(false)),
        clock: opts.clock,
        lockstep_timeout: opts.lockstep_timeout,
        camera: true,
        pending_move: None,
        pending_gripper: None,
        held: Default::default(),
        steps_per_frame,
        steps_per_state: (0.01 / dt).round().max(1.0) as u64,
        pacer: Pacer::new(0.0),
    };
    node.pacer.restart(node.sim.time());
    // Tests and scripts wait for this line before they connect.
    println!(
        "panda-sim: ready, cell {} on {:?}, clock {:?}",
        cell.id, opts.endpoints.listen, opts.clock
    );
    node.run(&shutdown)
}

impl Node {
    fn run(&mut self, shutdown: &AtomicBool) -> anyhow::Result<()> {
        // Realtime: a late frame is worth nothing, drop it under congestion. Lockstep: the
        // controller waits for every frame, so a dropped one would stall both sides.
        let publisher = |key: String, cc| {
            self.session
                .declare_publisher(key)
                .congestion_control(cc)
                .express(true)
                .wait()
                .map_err(|e| anyhow::anyhow!("{e}"))
        };
        let camera_key = self.keys.camera(&self.sim.scene.cell.camera.name);
        let frames_rt = publisher(camera_key.clone(), CongestionControl::Drop)?;
        let frames_ls = publisher(camera_key, CongestionControl::Block)?;
        let (watched, wake) = (self.watched.clone(), self.to_inbox.clone());
        frames_ls
            .matching_listener()
            .callback(move |m| {
                watched.store(m.matching(), Ordering::SeqCst);
                let _ = wake.send(Inbox::Watched);
            })
            .background()
            .wait()
            .map_err(|e| anyhow::anyhow!("{e}"))?;
        let now = frames_ls
            .matching_status()
            .wait()
            .map_err(|e| anyhow::anyhow!("{e}"))?;
        self.watched.fetch_or(now.matching(), Ordering::SeqCst);
        // States likewise: a lockstep controller reads the states of the frame its command
        // advanced, and one dropped beside a frame left it waiting for the cell's timeout
        // (cells/panda-sim/tests/motion.rs stalled 20 s so, on a loaded machine).
        let states_rt = publisher(self.keys.state(), CongestionControl::Drop)?;
        let states_ls = publisher(self.keys.state(), CongestionControl::Block)?;
        let mut events = Vec::new();
        while !shutdown.load(Ordering::Relaxed) {
            let frames = match self.clock {
                ClockMode::Realtime => &frames_rt,
                ClockMode::Lockstep => &frames_ls,
            };
            self.publish_frame(frames)?;
            // With the camera off too: a lockstep cell that ran free while idle would advance
            // by however long the controller took to send its next command, wall time, and
            // two teachings of one block gave different frames.
            let lockstep = self.clock == ClockMode::Lockstep;
            let mut commanded = false;
            if lockstep && !self.sim.arm_busy() && !self.sim.gripper_busy() {
                loop {
                    match self.wait_for_command() {
                        Woke::Watched => self.publish_frame(&frames_ls)?,
                        Woke::Command => break commanded = true,
                        Woke::Timeout => break,
                    }
                }
            }
            self.drain(match (lockstep, commanded) {
                (false, _) => usize::MAX,
                (true, true) => 0,
                (true, false) => 1,
            });
            for _ in 0..self.steps_per_frame {
                self.sim.step(&mut events);
                for e in events.drain(..) {
                    self.on_event(e);
                }
                if self.sim.steps().is_multiple_of(self.steps_per_state) {
                    let s = encode(&self.sim.state(self.clock));
                    let state = match self.clock {
                        ClockMode::Realtime => &states_rt,
                        ClockMode::Lockstep => &states_ls,
                    };
                    state.put(s).wait().map_err(|e| anyhow::anyhow!("{e}"))?;
                }
                if self.clock == ClockMode::Realtime {
                    self.pacer.pace(self.sim.time());
                    self.drain(usize::MAX);
                }
            }
        }
        tracing::info!(overruns = self.pacer.overruns, "panda-sim: shutting down");
        Ok(())
    }

    /// The wrist frame of now, if the camera is on and anyone receives it.
    fn publish_frame(&mut self, frames: &zenoh::pubsub::Publisher<'_>) -> anyhow::Result<()> {
        if !self.camera || !self.watched.load(Ordering::SeqCst) {
            return Ok(());
        }
        match self.sim.wrist_frame() {
            Ok((rgb, meta)) => frames
                .put(rgb)
                .attachment(encode(&meta))
                .wait()
                .map_err(|e| anyhow::anyhow!("{e}")),
            Err(e) => {
                self.event(
                    Level::Error,
                    ErrorCode::Internal,
                    format!("wrist render failed: {e:#}"),
                );
                Ok(())
            }
        }
    }

    /// Lockstep: answer what comes until the controller's next command or the timeout; a
    /// new watcher of the camera interrupts the wait (its first frame is due now).
    fn wait_for_command(&mut self) -> Woke {
        while let Some(msg) = self.held.pop_front() {
            if self.handle(msg) {
                return Woke::Command;
            }
        }
        let deadline = Instant::now() + self.lockstep_timeout;
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            match self.inbox.recv_timeout(left) {
                Ok(Inbox::Watched) if self.watched.load(Ordering::SeqCst) => return Woke::Watched,
                Ok(msg) => {
                    if self.handle(msg) {
                        return Woke::Command;
                    }
                }
                Err(RecvTimeoutError::Timeout | RecvTimeoutError::Disconnected) => {
                    // A controller that waits for a frame without commanding (docs/cell-protocol.md)
                    // shows here: every such frame costs the whole timeout.
                    tracing::debug!("lockstep: no command within {:?}", self.lockstep_timeout);
                    return Woke::Timeout;
                }
            }
        }
    }

    /// Handles what came, at most `commands` commands of it: in lockstep one a frame (none
    /// more once the wait took the frame's), the rest and what follows it held, in order, for
    /// the frames after; in realtime all.
    fn drain(&mut self, mut commands: usize) {
        let mut came = std::mem::take(&mut self.held);
        came.extend(self.inbox.try_iter());
        for msg in came {
            if !self.held.is_empty() || (commands == 0 && msg.is_command()) {
                self.held.push_back(msg);
                continue;
            }
            commands = commands.saturating_sub(msg.is_command().into());
            self.handle(msg);
        }
        if self.held.len() > HELD_MAX {
            tracing::warn!(
                held = self.held.len(),
                "lockstep: the controller sends commands faster than frames come; all applied now"
            );
            while let Some(msg) = self.held.pop_front() {
                self.handle(msg);
            }
        }
    }

    fn event(&self, level: Level, code: ErrorCode, message: String) {
        match level {
            Level::Error => tracing::error!(?code, "{message}"),
            Level::Warn => tracing::warn!(?code, "{message}"),
            Level::Info => tracing::info!(?code, "{message}"),
        }
        let e = Event {
            v: VERSION,
            stamp_ns: self.sim.stamp_ns(),
            level,
            code,
            message,
        };
        let _ = self
            .session
            .put(self.keys.events(), encode(&e))
            .congestion_control(CongestionControl::Block)
            .wait();
    }

    fn on_event(&mut self, e: SimEvent) {
        match e {
            SimEvent::Arm(ArmEvent::MoveDone { pose, duration_s }) => {
                if let Some(q) = self.pending_move.take() {
                    reply(
                        &q,
                        &MoveDone {
                            v: VERSION,
                            stamp_ns: self.sim.stamp_ns(),
                            pose,
                            duration_s,
                        },
                    );
                }
            }
            SimEvent::Arm(ArmEvent::MoveFailed(err)) => {
                self.event(Level::Warn, err.code, format!("move failed: {}", err.message));
                if let Some(q) = self.pending_move.take() {
                    reply_err(&q, &err);
                }
            }
            SimEvent::Arm(ArmEvent::Notice(code, message)) => self.event(Level::Warn, code, message),
            SimEvent::Gripper(out) => {
                if let Some(q) = self.pending_gripper.take() {
                    reply(
                        &q,
                        &GripperDone {
                            v: VERSION,
                            stamp_ns: self.sim.stamp_ns(),
                            width: out.width,
                            holding: out.holding,
                        },
                    );
                }
            }
            SimEvent::Contact(reason) => {
                let err = ErrorReply::new(ErrorCode::Contact, format!("{reason}; the arm stopped"));
                self.event(Level::Error, ErrorCode::Contact, err.message.clone());
                if let Some(q) = self.pending_move.take() {
                    reply_err(&q, &err);
                }
            }
        }
    }

    fn preempt(slot: &mut Option<Query>, by: &str) {
        if let Some(q) = slot.take() {
            reply_err(
                &q,
                &ErrorReply::new(ErrorCode::Preempted, format!("preempted by {by}")),
            );
        }
    }

    /// Handles one message; returns whether it was a command (for the lockstep clock).
    fn handle(&mut self, msg: Inbox) -> bool {
        match msg {
            Inbox::Twist(bytes) => {
                Self::preempt(&mut self.pending_move, "a twist");
                let result = decode::<Twist>(&bytes)
                    .map_err(|e| ErrorReply::new(code_of(&e), format!("twist refused, arm stopping: {e}")))
                    .and_then(|t| self.sim.twist(&t));
                if let Err(e) = result {
                    self.sim.stop();
                    self.event(Level::Warn, e.code, e.message);
                }
                true
            }
            Inbox::Query(kind, q) => {
                let bytes = q.payload().map(|p| p.to_bytes().into_owned()).unwrap_or_default();
                if let Err(e) = self.query(kind, &q, &bytes) {
                    reply_err(&q, &e);
                }
                kind.is_command()
            }
            // Between frames the next frame is rendered for a new watcher anyway.
            Inbox::Watched => false,
        }
    }

    fn query(&mut self, kind: Kind, q: &Query, bytes: &[u8]) -> Result<(), ErrorReply> {
        fn parse<T: serde::de::DeserializeOwned>(bytes: &[u8]) -> Result<T, ErrorReply> {
            decode(bytes).map_err(|e| ErrorReply::new(code_of(&e), e.to_string()))
        }
        match kind {
            Kind::Move => {
                let req: MoveRequest = parse(bytes)?;
                self.sim.start_move(&req)?;
                Self::preempt(&mut self.pending_move, "a newer move");
                self.pending_move = Some(q.clone());
            }
            Kind::Gripper => {
                let req: GripperRequest = parse(bytes)?;
                self.sim.start_gripper(&req)?;
                Self::preempt(&mut self.pending_gripper, "a newer gripper command");
                self.pending_gripper = Some(q.clone());
            }
            Kind::Recover => {
                let _: RecoverRequest = parse(bytes)?;
                self.sim.recover();
                reply(q, &Ack { v: VERSION });
            }
            Kind::Reset => {
                let req: ResetRequest = parse(bytes)?;
                Self::preempt(&mut self.pending_move, "a reset");
                Self::preempt(&mut self.pending_gripper, "a reset");
                self.sim.reset(req.seed)?;
                reply(q, &self.sim.truth());
            }
            Kind::Objects => {
                let req: SetObjectsRequest = parse(bytes)?;
                self.sim.set_objects(&req.objects)?;
                reply(q, &self.sim.truth());
            }
            Kind::Truth => {
                let _: TruthRequest = parse(bytes)?;
                reply(q, &self.sim.truth());
            }
            Kind::Clock => {
                let req: ClockRequest = parse(bytes)?;
                if let Some(mode) = req.mode {
                    self.clock = mode;
                }
                if let Some(ms) = req.lockstep_timeout_ms {
                    if ms == 0 || ms > 60_000 {
                        return Err(ErrorReply::new(
                            ErrorCode::BadRequest,
                            "lockstep_timeout_ms must be in 1..=60000",
                        ));
                    }
                    self.lockstep_timeout = Duration::from_millis(ms);
                }
                if let Some(on) = req.camera {
                    self.camera = on;
                }
                self.pacer.restart(self.sim.time());
                reply(
                    q,
                    &ClockState {
                        v: VERSION,
                        mode: self.clock,
                        lockstep_timeout_ms: self.lockstep_timeout.as_millis() as u64,
                        camera: self.camera,
                        sim_time_ns: self.sim.stamp_ns(),
                    },
                );
            }
            Kind::Render => {
                let req: RenderRequest = parse(bytes)?;
                let k = &self.sim.scene.cell.camera;
                let (w, h) = (req.width.unwrap_or(k.width), req.height.unwrap_or(k.height));
                let png = self.sim.render_png(&req.camera, w, h)?;
                q.reply(q.key_expr().clone(), png)
                    .encoding(zenoh::bytes::Encoding::IMAGE_PNG)
                    .wait()
                    .map_err(|e| ErrorReply::new(ErrorCode::Internal, e.to_string()))?;
            }
        }
        Ok(())
    }
}

fn code_of(e: &ProtocolError) -> ErrorCode {
    match e {
        ProtocolError::UnknownVersion(_) => ErrorCode::UnknownVersion,
        _ => ErrorCode::BadRequest,
    }
}

fn reply<T: serde::Serialize>(q: &Query, message: &T) {
    if let Err(e) = q.reply(q.key_expr().clone(), encode(message)).wait() {
        tracing::warn!("reply to {} failed: {e}", q.key_expr());
    }
}

fn reply_err(q: &Query, err: &ErrorReply) {
    if let Err(e) = q.reply_err(encode(err)).wait() {
        tracing::warn!("error reply to {} failed: {e}", q.key_expr());
    }
}

pub fn check_mujoco_version() -> anyhow::Result<()> {
    let linked = unsafe { mujoco_rs::mujoco_c::mj_version() } as u32;
    let expected = mujoco_rs::mujoco_c::mjVERSION_HEADER;
    if linked != expected {
        anyhow::bail!(
            "the MuJoCo library found at run time is version {linked}, this build needs {expected}: \
             run `cargo xtask setup` and rebuild"
        );
    }
    Ok(())
}

/// The cell's scene must load, or nothing else is worth starting.
pub fn load_cell(path: &std::path::Path) -> anyhow::Result<CellConfig> {
    CellConfig::load(path).with_context(|| format!("loading the cell {}", path.display()))
}
