//! What of the cell's traffic goes into a run's recording (`recording`): every command as
//! sent, and the robot's state at most [`STATE_EVERY`] apart in the cell's time (a realtime
//! cell publishes 100 a second; an hour of them would be most of a file's cap).

use cell_client::{Tap, Tapped};
use cell_protocol::State;
use recording::{Recorder, Topic};
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};

const STATE_EVERY_NS: u64 = 50_000_000;

/// The default cap of a run's recording, MB: a pick's servo phase records 60-90 frames of
/// 0.3-0.5 MB each, so a few dozen picks.
pub const CAP_MB: u64 = 512;

/// The tap that feeds `recorder` from a cell client.
pub fn tap(recorder: Arc<Recorder>) -> Tap {
    let last = AtomicU64::new(u64::MAX);
    Arc::new(move |t: Tapped<'_>| match t {
        Tapped::Sent { key, payload } => {
            let request: serde_json::Value =
                serde_json::from_slice(payload).unwrap_or(serde_json::Value::Null);
            recorder.json(
                Topic::Command,
                &serde_json::json!({"key": key, "request": request}),
            );
        }
        Tapped::State(bytes) => {
            let Ok(state) = cell_protocol::decode::<State>(bytes) else {
                return;
            };
            let before = last.load(Ordering::Relaxed);
            // The first, one STATE_EVERY after the last, or the clock went back (a reset).
            let due =
                before == u64::MAX || state.stamp_ns < before || state.stamp_ns - before >= STATE_EVERY_NS;
            if due {
                last.store(state.stamp_ns, Ordering::Relaxed);
                recorder.json_bytes(Topic::State, bytes);
                recorder.tool(state.ee_pose.0);
            }
        }
    })
}
