//! A page's WebSocket. To the page: JSON events (`type`: the run's live events, `state`,
//! `control`, `status`, `refused`) and binary frames (8 bytes of cell time, then a PNG).
//! From the page: JSON commands (`cmd`): take / release control, run, stop, teach, train,
//! pick, and the pendant's jog / confirm / abort. Everything but Stop needs control.

use super::Hub;
use crate::live::Jog;
use axum::body::Bytes;
use axum::extract::ws::{Message, WebSocket};
use serde::Deserialize;
use serde_json::json;
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Duration;
use tokio::sync::broadcast;
use tokio::sync::broadcast::error::RecvError;

static PAGES: AtomicU64 = AtomicU64::new(1);

#[derive(Deserialize)]
#[serde(tag = "cmd", rename_all = "snake_case")]
enum Command {
    Take,
    Release,
    Stop,
    Run { program: String },
    Teach { object: String },
    Train { object: String, recipe: String },
    Pick { object: String },
    Jog { twist: [f64; 4] },
    Confirm,
    Abort,
}

/// An open page: counted as a viewer while it takes frames, and its control given back when
/// it closes.
struct Page {
    hub: Arc<Hub>,
    id: u64,
    viewer: bool,
}

impl Drop for Page {
    fn drop(&mut self) {
        if self.viewer {
            self.hub.camera.viewers.fetch_sub(1, Ordering::SeqCst);
        }
        self.hub.control.release(self.id);
    }
}

/// The next frame for a page that takes them; never, for one that does not.
async fn next_frame(frames: &mut Option<broadcast::Receiver<Bytes>>) -> Result<Bytes, RecvError> {
    match frames {
        Some(f) => f.recv().await,
        None => std::future::pending().await,
    }
}

fn text(v: serde_json::Value) -> Message {
    Message::Text(v.to_string().into())
}

pub(crate) async fn run(mut ws: WebSocket, hub: Arc<Hub>, label: String, viewer: bool) {
    let id = PAGES.fetch_add(1, Ordering::SeqCst);
    if viewer {
        hub.camera.viewers.fetch_add(1, Ordering::SeqCst);
    }
    let page = Page {
        hub: hub.clone(),
        id,
        viewer,
    };
    let mut events = hub.live.subscribe();
    let mut frames = viewer.then(|| hub.camera.frames.subscribe());
    let mut states = hub.camera.states.subscribe();
    let mut control = hub.control.watch();
    control.mark_changed();
    let mut tick = tokio::time::interval(Duration::from_millis(500));
    let hello = json!({"type": "hello", "page": id, "label": label, "cell": hub.config.id,
        "objects": hub.config.blocks.iter().map(|b| b.name.clone()).collect::<Vec<_>>()});
    if ws.send(text(hello)).await.is_err() {
        return;
    }
    loop {
        let out = tokio::select! {
            m = ws.recv() => match m {
                Some(Ok(Message::Text(t))) => match command(&page, &label, &t).await {
                    Ok(()) => None,
                    Err(why) => Some(text(json!({"type": "refused", "why": why}))),
                },
                Some(Ok(Message::Close(_))) | None | Some(Err(_)) => break,
                Some(Ok(_)) => None,
            },
            e = events.recv() => match e {
                Ok(e) => Some(text(serde_json::to_value(&*e).unwrap_or_default())),
                Err(RecvError::Lagged(_)) => None,
                Err(RecvError::Closed) => break,
            },
            f = next_frame(&mut frames) => match f {
                Ok(f) => Some(Message::Binary(f)),
                Err(RecvError::Lagged(_)) => None,
                Err(RecvError::Closed) => break,
            },
            s = states.recv() => match s {
                Ok(s) => Some(Message::Text(s.as_str().into())),
                Err(RecvError::Lagged(_)) => None,
                Err(RecvError::Closed) => break,
            },
            Ok(()) = control.changed() => {
                let holder = control.borrow_and_update().clone();
                Some(text(json!({
                    "type": "control",
                    "holder": holder.as_ref().map(|h| h.label.clone()),
                    "you": holder.is_some_and(|h| h.page == id),
                })))
            },
            _ = tick.tick() => {
                if hub.shutdown.load(Ordering::SeqCst) {
                    break;
                }
                Some(text(json!({"type": "status", "running": hub.runs.running()})))
            },
        };
        if let Some(m) = out
            && ws.send(m).await.is_err()
        {
            break;
        }
    }
}

async fn command(page: &Page, label: &str, text: &str) -> Result<(), String> {
    let cmd: Command = serde_json::from_str(text).map_err(|e| format!("not a command: {e}"))?;
    let hub = &page.hub;
    if let Command::Stop = cmd {
        let h = hub.clone();
        return tokio::task::spawn_blocking(move || h.runs.stop(&h))
            .await
            .map(drop)
            .map_err(|e| e.to_string());
    }
    if let Command::Take = cmd {
        return hub
            .control
            .take(page.id, label)
            .map_err(|h| format!("{} has control; this page watches until it is released", h.label));
    }
    if !hub.control.holds(page.id) {
        return Err("take control first (one page drives the cell at a time)".into());
    }
    let object = |o: &str| match hub.config.block(o) {
        Some(b) => Ok(b.name.clone()),
        None => Err(format!("the cell has no block {o:?}")),
    };
    let jog = |j: Jog| match hub.live.jog(j) {
        true => Ok(()),
        false => Err("no teach step is waiting for the pendant".to_string()),
    };
    match cmd {
        Command::Take | Command::Stop => Ok(()),
        Command::Release => {
            hub.control.release(page.id);
            Ok(())
        }
        Command::Run { program } => {
            let path = super::files::program_path(hub, &program)
                .ok_or_else(|| format!("no program {program:?} in the programs folder"))?;
            tokio::task::block_in_place(|| hub.runs.start(hub, path))
        }
        Command::Teach { object: o } => {
            let o = object(&o)?;
            let steps = format!("  - {{call: teach, with: {{object: {o}, by: pendant}}}}\n");
            tokio::task::block_in_place(|| hub.runs.start_steps(hub, &format!("teach-{o}"), &steps))
        }
        Command::Train { object: o, recipe } => {
            let o = object(&o)?;
            if !["single", "multi", "reptile"].contains(&recipe.as_str()) {
                return Err(format!("no recipe {recipe:?} (single, multi, reptile)"));
            }
            let steps = format!("  - {{call: train, with: {{object: {o}, recipe: {recipe}}}}}\n");
            tokio::task::block_in_place(|| hub.runs.start_steps(hub, &format!("train-{o}"), &steps))
        }
        Command::Pick { object: o } => {
            let o = object(&o)?;
            let steps = format!("  - {{call: pick, with: {{object: {o}}}}}\n");
            tokio::task::block_in_place(|| hub.runs.start_steps(hub, &format!("pick-{o}"), &steps))
        }
        Command::Jog { twist } => jog(Jog::Move(twist)),
        Command::Confirm => jog(Jog::Confirm),
        Command::Abort => jog(Jog::Abort),
    }
}
