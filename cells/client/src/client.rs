//! The client: one zenoh session, subscriptions to frames, state and events, and one method
//! per command. Every call that waits takes a timeout.

use crate::Frame;
use cell_config::CellConfig;
use cell_protocol::*;
use serde::Serialize;
use serde::de::DeserializeOwned;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use zenoh::Wait;
use zenoh::handlers::{FifoChannel, FifoChannelHandler, RingChannel, RingChannelHandler};
use zenoh::pubsub::{Publisher, Subscriber};
use zenoh::qos::CongestionControl;
use zenoh::sample::{Sample, SampleKind};

/// Waits are cut into slices this long, so that a vanished cell or an interrupt is noticed
/// within one slice rather than at the end of a long timeout.
const SLICE: Duration = Duration::from_millis(10);
/// Every this many slices a wait checks that the session still has a link (100 ms).
const LINK_EVERY: u32 = 10;
/// How many unread events a client keeps (the oldest go first).
const EVENTS_KEPT: usize = 256;
/// States kept in order (0.64 s of the cell's 100 Hz): the newest is what `state` gives, and
/// `state_after` takes the first after a time from them in order. With only the newest kept,
/// which of a lockstep frame's states a reader got depended on when its thread ran.
const STATES_KEPT: usize = 64;

#[derive(Debug, thiserror::Error)]
pub enum CellError {
    #[error("zenoh: {0}")]
    Zenoh(String),
    #[error("no answer on {key} within {timeout:?} (is the cell running and reachable?)")]
    Timeout { key: String, timeout: Duration },
    #[error("the cell refused: {0}")]
    Refused(ErrorReply),
    #[error("the cell sent something this client cannot read: {0}")]
    Protocol(String),
    #[error(
        "the cell vanished (its liveliness token {key} is gone: the cell stopped, or the link to it broke)"
    )]
    Lost { key: String },
    #[error("interrupted")]
    Interrupted,
}

impl CellError {
    /// The cell's own error, when it answered with one.
    pub fn refusal(&self) -> Option<&ErrorReply> {
        match self {
            CellError::Refused(e) => Some(e),
            _ => None,
        }
    }
}

fn zerr(e: impl std::fmt::Display) -> CellError {
    CellError::Zenoh(e.to_string())
}

type Frames = Subscriber<RingChannelHandler<Sample>>;

/// What the client sent or received, shown to a [`Tap`] (a run's recording).
pub enum Tapped<'a> {
    /// A command: a twist put, or a query's request.
    Sent { key: &'a str, payload: &'a [u8] },
    /// A robot state as the cell published it.
    State(&'a [u8]),
}

/// Called on the caller's thread for what is sent and on zenoh's for states: it must be quick.
pub type Tap = Arc<dyn Fn(Tapped<'_>) + Send + Sync>;

/// The camera subscription, there only while someone watches: a simulated cell renders only
/// the frames someone receives (docs/cell-protocol.md), so between looks a lockstep cell
/// runs its motions at the speed of physics.
#[derive(Default)]
struct Camera {
    frames: Option<Arc<Frames>>,
    watchers: usize,
}

/// Keeps the camera subscribed while it lives (`Cell::watch_camera`).
pub struct CameraWatch {
    camera: Arc<Mutex<Camera>>,
}

impl Drop for CameraWatch {
    fn drop(&mut self) {
        let mut c = self.camera.lock().unwrap_or_else(|e| e.into_inner());
        c.watchers -= 1;
        if c.watchers == 0 {
            c.frames = None;
        }
    }
}

pub struct Cell {
    session: zenoh::Session,
    keys: Keys,
    camera_key: String,
    camera: Arc<Mutex<Camera>>,
    states: Subscriber<RingChannelHandler<Sample>>,
    events: Subscriber<RingChannelHandler<Sample>>,
    twist: Publisher<'static>,
    /// Set when the cell's liveliness token goes away (the process died, the link broke).
    lost: Arc<AtomicBool>,
    /// Set once the token was seen: only a cell that was there can vanish.
    seen: Arc<AtomicBool>,
    _alive: Subscriber<()>,
    /// Set by the owner (Ctrl-C): every wait returns `Interrupted`.
    interrupt: Arc<AtomicBool>,
    tap: Option<(Tap, Subscriber<()>)>,
}

impl Cell {
    /// Opens a session to the cell described by `cell`, at `endpoints`.
    pub fn connect(cell: &CellConfig, endpoints: &Endpoints) -> Result<Self, CellError> {
        let config = zenoh_config(endpoints).map_err(zerr)?;
        let session = zenoh::open(config).wait().map_err(zerr)?;
        let keys = Keys::new(&cell.id);
        let states = session
            .declare_subscriber(keys.state())
            .with(RingChannel::new(STATES_KEPT))
            .wait()
            .map_err(zerr)?;
        // The latest events, older ones dropped: a client that does not read them for a while
        // (an evaluation between its episodes) must not block its whole session. zenoh's
        // default FIFO of 256 did, once a long evaluation had seen 256 events: the cell then
        // closed its transport and every later query timed out.
        let events = session
            .declare_subscriber(keys.events())
            .with(RingChannel::new(EVENTS_KEPT))
            .wait()
            .map_err(zerr)?;
        // A command must not vanish under congestion (a lockstep cell would wait for it).
        let twist = session
            .declare_publisher(keys.cmd_twist())
            .congestion_control(CongestionControl::Block)
            .express(true)
            .wait()
            .map_err(zerr)?;
        let lost = Arc::new(AtomicBool::new(false));
        let seen = Arc::new(AtomicBool::new(false));
        let (flag, was_seen) = (lost.clone(), seen.clone());
        let _alive = session
            .liveliness()
            .declare_subscriber(keys.health())
            // The token as it is now, then its changes. Lost stays lost: a cell that comes
            // back has restarted, its arm and scene are not the ones the program was using.
            .history(true)
            .callback(move |s| match s.kind() {
                SampleKind::Put => was_seen.store(true, Ordering::SeqCst),
                SampleKind::Delete => flag.store(true, Ordering::SeqCst),
            })
            .wait()
            .map_err(zerr)?;
        Ok(Self {
            session,
            camera_key: keys.camera(&cell.camera.name),
            keys,
            camera: Arc::default(),
            states,
            events,
            twist,
            lost,
            seen,
            _alive,
            interrupt: Arc::new(AtomicBool::new(false)),
            tap: None,
        })
    }

    /// Shows `tap` every command this client sends and every state the cell publishes (a
    /// subscriber of its own: the states the client waits on are not taken from it).
    pub fn tap(&mut self, tap: Tap) -> Result<(), CellError> {
        let on_state = tap.clone();
        let states = self
            .session
            .declare_subscriber(self.keys.state())
            .callback(move |s| on_state(Tapped::State(&s.payload().to_bytes())))
            .wait()
            .map_err(zerr)?;
        self.tap = Some((tap, states));
        Ok(())
    }

    fn tapped(&self, key: &str, payload: &[u8]) {
        if let Some((tap, _)) = &self.tap {
            tap(Tapped::Sent { key, payload });
        }
    }

    /// Every wait of this client ends with [`CellError::Interrupted`] once `flag` is set.
    pub fn interrupt_on(&mut self, flag: Arc<AtomicBool>) {
        self.interrupt = flag;
    }

    /// Whether the cell's liveliness token went away after it was seen.
    pub fn is_lost(&self) -> bool {
        self.lost.load(Ordering::SeqCst)
    }

    /// Err when the cell vanished or the owner interrupted.
    pub fn check(&self) -> Result<(), CellError> {
        if self.interrupt.load(Ordering::SeqCst) {
            return Err(CellError::Interrupted);
        }
        if self.is_lost() {
            return Err(CellError::Lost {
                key: self.keys.health(),
            });
        }
        Ok(())
    }

    /// `recv` in slices until `timeout`, checking for a lost cell or an interrupt between them.
    fn sliced<T>(
        &self,
        key: impl Fn() -> String,
        timeout: Duration,
        mut recv: impl FnMut(Duration) -> Result<Option<T>, CellError>,
    ) -> Result<T, CellError> {
        let deadline = Instant::now() + timeout;
        let mut slices = 0u32;
        loop {
            self.check()?;
            let left = deadline.saturating_duration_since(Instant::now());
            if let Some(t) = recv(left.min(SLICE))? {
                return Ok(t);
            }
            // A client whose router died hears no token go (zenoh 1.x keeps the router's
            // tokens): a session with no link left has lost the cell too.
            slices += 1;
            let look = left.is_zero() || slices.is_multiple_of(LINK_EVERY);
            if look && self.seen.load(Ordering::SeqCst) && !self.linked() {
                return Err(CellError::Lost {
                    key: self.keys.health(),
                });
            }
            if left.is_zero() {
                return Err(CellError::Timeout { key: key(), timeout });
            }
        }
    }

    pub fn keys(&self) -> &Keys {
        &self.keys
    }

    /// Whether the session is linked to anyone (a router, or peers: the cell among them).
    fn linked(&self) -> bool {
        let info = self.session.info();
        info.routers_zid().wait().next().is_some() || info.peers_zid().wait().next().is_some()
    }

    /// Whether the cell's liveliness token is present now.
    pub fn is_alive(&self, timeout: Duration) -> bool {
        self.session
            .liveliness()
            .get(self.keys.health())
            .timeout(timeout)
            .wait()
            .ok()
            .and_then(|r| r.recv().ok())
            .is_some_and(|reply| reply.result().is_ok())
    }

    /// Waits until the cell is alive (its liveliness token is seen).
    pub fn wait_alive(&self, timeout: Duration) -> Result<(), CellError> {
        let deadline = Instant::now() + timeout;
        while Instant::now() < deadline {
            if self.is_alive(Duration::from_millis(500)) {
                return Ok(());
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        Err(CellError::Timeout {
            key: self.keys.health(),
            timeout,
        })
    }

    /// Subscribes to the camera until the returned guard drops. A loop that takes frame after
    /// frame holds one; a single `next_frame` without one subscribes for that call.
    pub fn watch_camera(&self) -> Result<CameraWatch, CellError> {
        let mut c = self.camera.lock().unwrap_or_else(|e| e.into_inner());
        if c.frames.is_none() {
            // Only the newest frames matter to a controller; a slow one must not see stale ones.
            let frames = self
                .session
                .declare_subscriber(self.camera_key.clone())
                .with(RingChannel::new(1))
                .wait()
                .map_err(zerr)?;
            c.frames = Some(Arc::new(frames));
        }
        c.watchers += 1;
        Ok(CameraWatch {
            camera: self.camera.clone(),
        })
    }

    fn frames(&self) -> Option<Arc<Frames>> {
        self.camera
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .frames
            .clone()
    }

    /// The next frame to arrive (or the newest one not yet taken while the camera was
    /// watched). Subscribing anew, a lockstep cell waiting for a command sends the frame of
    /// now; a moving or realtime one its next.
    pub fn next_frame(&self, timeout: Duration) -> Result<Frame, CellError> {
        let _watch = self.watch_camera()?;
        let frames = self.frames().expect("watched above");
        let sample = self.sliced(
            || self.camera_key.clone(),
            timeout,
            |t| frames.recv_timeout(t).map_err(zerr),
        )?;
        let meta: FrameMeta = sample
            .attachment()
            .ok_or_else(|| CellError::Protocol("frame without attachment".into()))
            .and_then(|a| decode(&a.to_bytes()).map_err(|e| CellError::Protocol(e.to_string())))?;
        let rgb = sample.payload().to_bytes().into_owned();
        if rgb.len() != meta.width as usize * meta.height as usize * 3 || meta.encoding != "rgb8" {
            return Err(CellError::Protocol(format!(
                "frame of {} bytes does not match {}x{} {}",
                rgb.len(),
                meta.width,
                meta.height,
                meta.encoding
            )));
        }
        Ok(Frame { meta, rgb })
    }

    /// The first frame taken after the cell's time `stamp_ns` (older ones are skipped). A
    /// lockstep controller pairs each command with the frame that follows it this way.
    pub fn next_frame_after(&self, stamp_ns: u64, timeout: Duration) -> Result<Frame, CellError> {
        let deadline = Instant::now() + timeout;
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            let f = self.next_frame(left)?;
            if f.meta.stamp_ns > stamp_ns {
                return Ok(f);
            }
        }
    }

    /// The first frame after the cell's time `stamp_ns`, where a move ended. The frame of now
    /// first (a new watcher's, or the newest received); where that is the move's last, a zero
    /// twist (it holds a still arm still): a lockstep cell waits for a command before its next
    /// frame, which without one came only at its lockstep timeout. Commanding only then keeps
    /// the frames a lockstep cell gives the same as before for the same commands.
    pub fn frame_after_move(&self, stamp_ns: u64, timeout: Duration) -> Result<Frame, CellError> {
        let _watch = self.watch_camera()?;
        let now = self.next_frame(timeout)?;
        if now.meta.stamp_ns > stamp_ns {
            return Ok(now);
        }
        self.twist(&Twist::zero())?;
        self.next_frame_after(stamp_ns, timeout)
    }

    /// Drops frames already received, so that the next one is taken after this call.
    pub fn skip_frames(&self) {
        if let Some(frames) = self.frames() {
            while let Ok(Some(_)) = frames.try_recv() {}
        }
    }

    /// The newest robot state (waits for one if none arrived yet).
    pub fn state(&self, timeout: Duration) -> Result<State, CellError> {
        let mut sample = self.next_state_sample(timeout)?;
        while let Ok(Some(newer)) = self.states.try_recv() {
            sample = newer;
        }
        decode_state(&sample)
    }

    /// The oldest state kept, or the next to come.
    fn next_state_sample(&self, timeout: Duration) -> Result<Sample, CellError> {
        self.sliced(
            || self.keys.state(),
            timeout,
            |t| self.states.recv_timeout(t).map_err(zerr),
        )
    }

    /// The first state with a stamp after the cell's time `stamp_ns`, of those kept and to come,
    /// in order (as [`Cell::next_frame_after`] for frames).
    pub fn state_after(&self, stamp_ns: u64, timeout: Duration) -> Result<State, CellError> {
        let deadline = Instant::now() + timeout;
        loop {
            let sample = self.next_state_sample(deadline.saturating_duration_since(Instant::now()))?;
            let s = decode_state(&sample)?;
            if s.stamp_ns > stamp_ns {
                return Ok(s);
            }
        }
    }

    /// A state published after this call (for a cell whose clock runs on its own).
    pub fn fresh_state(&self, timeout: Duration) -> Result<State, CellError> {
        self.skip_states();
        self.state(timeout)
    }

    /// Drops states already received, so that the next one is taken after this call. Before
    /// a lockstep command whose states are wanted: after it, they may be here already.
    pub fn skip_states(&self) {
        while let Ok(Some(_)) = self.states.try_recv() {}
    }

    /// Starts recording every state message (100 Hz) until the recorder is dropped; drain it
    /// at least once a minute. A full channel blocks this client's whole session (zenoh's
    /// default holds 256 samples, 2.5 s of states), so the channel holds a minute of them.
    pub fn record_states(&self) -> Result<StateRecorder, CellError> {
        let sub = self
            .session
            .declare_subscriber(self.keys.state())
            .with(FifoChannel::new(6000))
            .wait()
            .map_err(zerr)?;
        Ok(StateRecorder { sub })
    }

    /// Events the cell reported since the last call.
    pub fn events(&self) -> Vec<Event> {
        let mut out = Vec::new();
        while let Ok(Some(s)) = self.events.try_recv() {
            if let Ok(e) = decode(&s.payload().to_bytes()) {
                out.push(e);
            }
        }
        out
    }

    pub fn twist(&self, t: &Twist) -> Result<(), CellError> {
        let bytes = encode(t);
        if self.tap.is_some() {
            self.tapped(&self.keys.cmd_twist(), &bytes);
        }
        self.twist.put(bytes).wait().map_err(zerr)
    }

    /// Puts raw bytes on a key (for tests of what the cell does with garbage).
    pub fn put_raw(&self, key: &str, bytes: Vec<u8>) -> Result<(), CellError> {
        self.session.put(key, bytes).wait().map_err(zerr)
    }

    /// One query, the first reply: Ok(payload) or Err(error payload).
    pub fn query_raw(
        &self,
        key: &str,
        bytes: Vec<u8>,
        timeout: Duration,
    ) -> Result<Result<Vec<u8>, Vec<u8>>, CellError> {
        self.tapped(key, &bytes);
        let replies = self
            .session
            .get(key)
            .payload(bytes)
            .timeout(timeout)
            .wait()
            .map_err(zerr)?;
        // The query's own timeout closes the channel; until then, poll in slices.
        let reply = self.sliced(
            || key.to_string(),
            timeout + SLICE,
            |t| match replies.recv_timeout(t) {
                Ok(r) => Ok(r),
                Err(_) => Err(CellError::Timeout {
                    key: key.to_string(),
                    timeout,
                }),
            },
        )?;
        Ok(match reply.into_result() {
            Ok(sample) => Ok(sample.payload().to_bytes().into_owned()),
            Err(err) => Err(err.payload().to_bytes().into_owned()),
        })
    }

    fn call<Q: Serialize, R: DeserializeOwned>(
        &self,
        key: &str,
        req: &Q,
        timeout: Duration,
    ) -> Result<R, CellError> {
        match self.query_raw(key, encode(req), timeout)? {
            Ok(bytes) => decode(&bytes).map_err(|e| CellError::Protocol(e.to_string())),
            Err(bytes) => Err(error_reply(key, timeout, &bytes)),
        }
    }

    /// Moves the tool to `pose` in a straight line; returns when it got there.
    pub fn move_to(&self, pose: Pose, speed: Option<f64>, timeout: Duration) -> Result<MoveDone, CellError> {
        self.call(
            &self.keys.cmd_move(),
            &MoveRequest {
                v: VERSION,
                pose,
                speed,
            },
            timeout,
        )
    }

    pub fn gripper(
        &self,
        action: GripperAction,
        force: Option<f64>,
        width: Option<f64>,
        timeout: Duration,
    ) -> Result<GripperDone, CellError> {
        self.call(
            &self.keys.cmd_gripper(),
            &GripperRequest {
                v: VERSION,
                action,
                force,
                width,
            },
            timeout,
        )
    }

    pub fn recover(&self, timeout: Duration) -> Result<(), CellError> {
        let _: Ack = self.call(&self.keys.cmd_recover(), &RecoverRequest { v: VERSION }, timeout)?;
        Ok(())
    }

    // ---- simulator administration ----

    pub fn sim_reset(&self, seed: Option<u64>, timeout: Duration) -> Result<Truth, CellError> {
        self.call(
            &self.keys.sim_reset(),
            &ResetRequest { v: VERSION, seed },
            timeout,
        )
    }

    pub fn sim_place(&self, objects: Vec<Placement>, timeout: Duration) -> Result<Truth, CellError> {
        self.call(
            &self.keys.sim_objects(),
            &SetObjectsRequest { v: VERSION, objects },
            timeout,
        )
    }

    pub fn sim_truth(&self, timeout: Duration) -> Result<Truth, CellError> {
        self.call(&self.keys.sim_truth(), &TruthRequest { v: VERSION }, timeout)
    }

    pub fn sim_clock(&self, req: ClockRequest, timeout: Duration) -> Result<ClockState, CellError> {
        self.call(&self.keys.sim_clock(), &req, timeout)
    }

    /// A PNG of a named scene camera.
    pub fn sim_render(
        &self,
        camera: &str,
        width: Option<u32>,
        height: Option<u32>,
        timeout: Duration,
    ) -> Result<Vec<u8>, CellError> {
        let req = RenderRequest {
            v: VERSION,
            camera: camera.into(),
            width,
            height,
        };
        match self.query_raw(&self.keys.sim_render(), encode(&req), timeout)? {
            Ok(png) => Ok(png),
            Err(bytes) => Err(decode::<ErrorReply>(&bytes)
                .map(CellError::Refused)
                .unwrap_or_else(|e| CellError::Protocol(e.to_string()))),
        }
    }
}

/// Every state message since it was created, in order.
pub struct StateRecorder {
    sub: Subscriber<FifoChannelHandler<Sample>>,
}

impl StateRecorder {
    pub fn drain(&self) -> Vec<State> {
        let mut out = Vec::new();
        while let Ok(Some(s)) = self.sub.try_recv() {
            if let Ok(state) = decode(&s.payload().to_bytes()) {
                out.push(state);
            }
        }
        out
    }
}

/// What an error reply means: the cell's refusal (JSON), or zenoh's own word that no reply came
/// in time (the plain text `Timeout`: a queryable is given at most zenoh's routing timeout,
/// 10 s by default, whatever the query asked for).
fn error_reply(key: &str, timeout: Duration, bytes: &[u8]) -> CellError {
    match decode::<ErrorReply>(bytes) {
        Ok(e) => CellError::Refused(e),
        Err(_)
            if String::from_utf8_lossy(bytes)
                .trim()
                .eq_ignore_ascii_case("timeout") =>
        {
            CellError::Timeout {
                key: key.to_string(),
                timeout,
            }
        }
        Err(e) => CellError::Protocol(format!("unreadable error reply: {e}")),
    }
}

fn decode_state(sample: &Sample) -> Result<State, CellError> {
    decode(&sample.payload().to_bytes()).map_err(|e| CellError::Protocol(e.to_string()))
}

#[cfg(test)]
mod error_reply_tests {
    use super::*;

    #[test]
    fn zenoh_s_timeout_reply_is_a_timeout_and_garbage_is_a_protocol_error() {
        let t = Duration::from_secs(30);
        assert!(matches!(
            error_reply("k", t, b"Timeout"),
            CellError::Timeout { .. }
        ));
        assert!(matches!(
            error_reply("k", t, b"\xff junk"),
            CellError::Protocol(_)
        ));
        let refused = encode(&ErrorReply::new(cell_protocol::ErrorCode::BadRequest, "no"));
        assert!(matches!(error_reply("k", t, &refused), CellError::Refused(_)));
    }
}
