//! Hot swap: a plugin slot that the control loop calls every tick while a watcher rebuilds the
//! plugin in the background whenever its component or model file changes. A rebuilt instance
//! (compiled, instantiated and configured on another thread) takes over at the start of the
//! next tick, so a running servo loop misses no tick; a rebuild that fails leaves the running
//! instance in place and is reported. Before it takes over, a rebuilt instance steps once on
//! the newest frame the loop has seen: its first step is a whole-frame search (hundreds of ms)
//! that would otherwise fall on a control tick, and after it the instance tracks; an instance
//! that fails that step does not take over.

use crate::error::PluginError;
use crate::plugin::Plugin;
use crate::runtime::{Limits, Runtime};
use crate::{Action, Frame};
use notify::{RecursiveMode, Watcher};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, RecvTimeoutError, Sender, channel};
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// What a plugin is made from: the component, the file handed to configure as its model
/// (None: no bytes, for a plugin that needs none), settings.
#[derive(Debug, Clone)]
pub struct Source {
    pub wasm: PathBuf,
    pub model: Option<PathBuf>,
    pub config: String,
}

/// What happened to a rebuild, as `HotPlugin::poll` reports it.
#[derive(Debug)]
pub enum SwapEvent {
    /// A new instance took over; `version` counts the instances so far (the first is 1).
    Swapped { version: u64 },
    /// A changed file did not give a working plugin; the running one goes on.
    Refused(PluginError),
}

pub struct HotPlugin {
    current: Plugin,
    version: u64,
    ready: Receiver<Result<Plugin, PluginError>>,
    /// The newest frame a tick saw while a rebuild ran, for the rebuilt instance's first step.
    latest: Arc<Newest>,
    _watcher: notify::RecommendedWatcher,
}

/// Writes that come in a burst (an editor saving, a copy) settle for this long before a rebuild.
const SETTLE: Duration = Duration::from_millis(100);

fn build(runtime: &Runtime, source: &Source, limits: Limits) -> Result<Plugin, PluginError> {
    let loaded = runtime.load(&source.wasm)?;
    let model = match &source.model {
        None => vec![],
        Some(m) => std::fs::read(m).map_err(|e| PluginError::Read {
            path: m.display().to_string(),
            source: e,
        })?,
    };
    runtime.instantiate(&loaded, limits, &model, &source.config)
}

impl HotPlugin {
    /// Builds the first instance (errors are returned as they are) and starts watching.
    pub fn start(runtime: Arc<Runtime>, source: Source, limits: Limits) -> Result<Self, PluginError> {
        let current = build(&runtime, &source, limits)?;
        let (changed_tx, changed) = channel();
        let watched: Vec<PathBuf> = [Some(&source.wasm), source.model.as_ref()]
            .into_iter()
            .flatten()
            .cloned()
            .collect();
        // Folders, not files: a file replaced by a rename is a new file the old watch misses.
        let dirs: std::collections::BTreeSet<PathBuf> = watched
            .iter()
            .filter_map(|p| p.parent())
            .map(Path::to_path_buf)
            .collect();
        let mut watcher = notify::recommended_watcher(move |event: notify::Result<notify::Event>| {
            // Writes, creations, renames and removals; not reads (a rebuild reads the files).
            if let Ok(event) = event
                && !event.kind.is_access()
                && event
                    .paths
                    .iter()
                    .any(|p| watched.iter().any(|w| same_file(p, w)))
            {
                let _ = changed_tx.send(());
            }
        })
        .map_err(|e| watch_error(&source.wasm, e))?;
        for dir in &dirs {
            watcher
                .watch(dir, RecursiveMode::NonRecursive)
                .map_err(|e| watch_error(dir, e))?;
        }
        let (ready_tx, ready) = channel();
        let latest = Arc::new(Newest::default());
        let seen = latest.clone();
        std::thread::Builder::new()
            .name("plugin-rebuild".into())
            .spawn(move || rebuild_loop(&runtime, &source, limits, &changed, &seen, &ready_tx))
            .map_err(|e| PluginError::Read {
                path: "plugin-rebuild thread".into(),
                source: e,
            })?;
        Ok(Self {
            current,
            version: 1,
            ready,
            latest,
            _watcher: watcher,
        })
    }

    /// Takes over a rebuilt instance if one is ready; never waits.
    pub fn poll(&mut self) -> Option<SwapEvent> {
        match self.ready.try_recv().ok()? {
            Ok(plugin) => {
                self.current = plugin;
                self.version += 1;
                Some(SwapEvent::Swapped {
                    version: self.version,
                })
            }
            Err(e) => Some(SwapEvent::Refused(e)),
        }
    }

    /// One control tick on the current instance (see `poll` for swaps).
    pub fn step(&mut self, frame: &Frame) -> Result<Action, PluginError> {
        // Only while a rebuild runs: the copy is ~1 MB, and most ticks have no next version.
        if self.latest.wanted.load(Ordering::Relaxed)
            && let Ok(mut latest) = self.latest.frame.lock()
        {
            *latest = Some(frame.clone());
        }
        self.current.step(frame)
    }

    pub fn plugin(&mut self) -> &mut Plugin {
        &mut self.current
    }

    pub fn version(&self) -> u64 {
        self.version
    }
}

/// The frame hand-over between the control loop and the rebuild thread.
#[derive(Default)]
struct Newest {
    /// Set while a rebuild runs: only then do ticks keep a copy of their frame.
    wanted: AtomicBool,
    frame: Mutex<Option<Frame>>,
}

fn rebuild_loop(
    runtime: &Runtime,
    source: &Source,
    limits: Limits,
    changed: &Receiver<()>,
    latest: &Newest,
    ready: &Sender<Result<Plugin, PluginError>>,
) {
    while changed.recv().is_ok() {
        latest.wanted.store(true, Ordering::Relaxed);
        // Let the burst settle: every event until SETTLE passes quietly is the same change.
        loop {
            match changed.recv_timeout(SETTLE) {
                Ok(()) => continue,
                Err(RecvTimeoutError::Timeout) => break,
                Err(RecvTimeoutError::Disconnected) => return,
            }
        }
        let built = build(runtime, source, limits);
        latest.wanted.store(false, Ordering::Relaxed);
        let frame = latest.frame.lock().ok().and_then(|mut f| f.take());
        let built = built.and_then(|mut plugin| {
            if let Some(frame) = frame {
                plugin.step(&frame)?;
            }
            Ok(plugin)
        });
        if ready.send(built).is_err() {
            return;
        }
    }
}

fn same_file(event: &Path, watched: &Path) -> bool {
    event == watched
        || (event.file_name() == watched.file_name()
            && event.parent().and_then(|p| p.canonicalize().ok())
                == watched.parent().and_then(|p| p.canonicalize().ok()))
}

fn watch_error(path: &Path, e: notify::Error) -> PluginError {
    PluginError::Read {
        path: path.display().to_string(),
        source: std::io::Error::other(e),
    }
}
