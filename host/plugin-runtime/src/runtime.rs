//! The Engine, its epoch ticker, the Linker, and loading components.

use crate::error::PluginError;
use crate::log::LogSink;
use crate::plugin::Plugin;
use crate::state::State;
use crate::{VisionPlugin, VisionPluginPre, cache, v0_2};
use std::collections::HashMap;
use std::ffi::OsString;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;
use wasmtime::component::{Component, HasSelf, Linker};
use wasmtime::{Config, Engine};

/// The epoch advances every TICK: the resolution of the per-call time budget.
pub const TICK: Duration = Duration::from_millis(1);

/// Per-plugin limits (cell.yaml's `plugins` section).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// Cap on the plugin's linear memory.
    pub memory_bytes: usize,
    /// Longest a `step` or `activation` may run.
    pub call_budget: Duration,
    /// Longest instantiation plus `configure` may run (a model is parsed and optimised then).
    pub configure_budget: Duration,
}

impl Default for Limits {
    fn default() -> Self {
        Self {
            memory_bytes: 256 << 20,
            call_budget: Duration::from_millis(100),
            configure_budget: Duration::from_secs(10),
        }
    }
}

pub struct Runtime {
    engine: Engine,
    /// The current world's imports, and 0.2.0's: a world's bare `log` import has one name
    /// in every version, so each version has a linker of its own.
    linker: Linker<State>,
    linker_v0_2: Linker<State>,
    cache_dir: Option<PathBuf>,
    /// The plugin folder's compiled code (`with_shared_cache`): looked in first, and written
    /// in preference to `cache_dir` where it can be.
    shared_dir: Option<PathBuf>,
    /// A program that compiles into the disk cache (`compile_elsewhere`).
    compiler: Option<(PathBuf, Vec<OsString>)>,
    /// The newest component of each path, by its key: a servo starts its plugin every pick,
    /// and reading and loading ~60 MB of compiled code each time made the host's memory climb.
    memo: Mutex<HashMap<PathBuf, (String, Component)>>,
    log: Option<LogSink>,
    stop: Arc<AtomicBool>,
}

/// A compiled component whose world has been checked: ready to instantiate, any number of times.
#[derive(Clone)]
pub struct Loaded {
    pub name: String,
    pub path: PathBuf,
    /// The world it implements (one of crate::WORLDS).
    pub world: &'static str,
    pub(crate) pre: Pre,
    /// Whether the compiled code was already there (the disk cache, or an earlier load of the
    /// same bytes by this runtime), not compiled for this load.
    pub from_cache: bool,
}

/// Instantiation, ready, of a component of one world or another.
#[derive(Clone)]
pub(crate) enum Pre {
    Current(VisionPluginPre<State>),
    V0_2(v0_2::VisionPluginPre<State>),
}

impl Runtime {
    /// `cache_dir`: where compiled components are kept between runs (None: only in memory, a
    /// component compiled once per runtime).
    pub fn new(cache_dir: Option<PathBuf>) -> anyhow::Result<Self> {
        let mut config = Config::new();
        config.epoch_interruption(true).wasm_component_model(true);
        let engine = Engine::new(&config)?;
        let mut linker = Linker::new(&engine);
        wasmtime_wasi::p2::add_to_linker_sync(&mut linker)?;
        VisionPlugin::add_to_linker::<_, HasSelf<State>>(&mut linker, |s| s)?;
        let mut linker_v0_2 = Linker::new(&engine);
        wasmtime_wasi::p2::add_to_linker_sync(&mut linker_v0_2)?;
        v0_2::VisionPlugin::add_to_linker::<_, HasSelf<State>>(&mut linker_v0_2, |s| s)?;
        let stop = Arc::new(AtomicBool::new(false));
        let (ticker, flag) = (engine.clone(), stop.clone());
        std::thread::Builder::new()
            .name("plugin-epoch".into())
            .spawn(move || {
                // Ticks follow the wall clock, not the count of wake-ups: on a loaded machine
                // the thread wakes late and catches up, so a budget stays a wall-clock time.
                let start = std::time::Instant::now();
                let mut ticks = 0u128;
                while !flag.load(Ordering::Relaxed) {
                    std::thread::sleep(TICK);
                    let due = start.elapsed().as_micros() / TICK.as_micros();
                    while ticks < due {
                        ticker.increment_epoch();
                        ticks += 1;
                    }
                }
            })?;
        Ok(Self {
            engine,
            linker,
            linker_v0_2,
            cache_dir,
            shared_dir: None,
            compiler: None,
            memo: Mutex::default(),
            log: None,
            stop,
        })
    }

    /// A cache shared by every workspace of the controller (the plugin folder's, which
    /// `cellhost plugin install` fills): read before `cache_dir`, and where a cold component
    /// is compiled to when the folder can be written, so that one compile serves every
    /// workspace (a new workspace's first pick would otherwise wait for the compiler: 18 s for
    /// vision-grasp on two cores). Where it cannot be written, `cache_dir` is used as before.
    pub fn with_shared_cache(mut self, dir: PathBuf) -> Self {
        self.shared_dir = Some(dir);
        self
    }

    /// The name of `bytes`'s compiled code in a cache (what `cache::read` looks for).
    pub fn key(&self, bytes: &[u8]) -> String {
        cache::key(&self.engine, bytes)
    }

    /// Where the `log` lines of the plugins this runtime instantiates go (besides tracing).
    pub fn log_to(mut self, sink: LogSink) -> Self {
        self.log = Some(sink);
        self
    }

    /// Components missing from the disk cache are compiled by running `program args..
    /// --cache <cache_dir> <component>` (a program that calls [`compile_into_cache`]), then
    /// read from the cache. Why: compiling a plugin takes the compiler hundreds of MB that its
    /// allocator then keeps; in a child they go back to the system when it exits, and a
    /// long-lived control process stays at the size of a warm start. Where the program fails,
    /// the component is compiled here, as without it.
    pub fn compile_elsewhere(mut self, program: PathBuf, args: Vec<OsString>) -> Self {
        self.compiler = Some((program, args));
        self
    }

    /// Compiles (or takes from the cache) a component and checks that it implements the
    /// vision-plugin world with imports the host provides.
    pub fn load(&self, path: &Path) -> Result<Loaded, PluginError> {
        let shown = path.display().to_string();
        let bytes = std::fs::read(path).map_err(|source| PluginError::Read {
            path: shown.clone(),
            source,
        })?;
        let (component, from_cache) = self.compile(path, &bytes).map_err(|e| PluginError::Compile {
            path: shown.clone(),
            message: format!("{e:#}"),
        })?;
        // The current world, else an earlier one; neither: the current one's reason.
        let current = self
            .linker
            .instantiate_pre(&component)
            .and_then(VisionPluginPre::new);
        let (pre, world) = match current {
            Ok(pre) => (Pre::Current(pre), crate::WORLD),
            Err(e) => match self
                .linker_v0_2
                .instantiate_pre(&component)
                .and_then(v0_2::VisionPluginPre::new)
            {
                Ok(pre) => (Pre::V0_2(pre), v0_2::WORLD),
                Err(_) => {
                    return Err(PluginError::WrongWorld {
                        path: shown,
                        message: format!("{e:#}"),
                    });
                }
            },
        };
        let name = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| shown.clone());
        Ok(Loaded {
            name,
            path: path.to_path_buf(),
            world,
            pre,
            from_cache,
        })
    }

    fn compile(&self, path: &Path, bytes: &[u8]) -> anyhow::Result<(Component, bool)> {
        let key = cache::key(&self.engine, bytes);
        let known = (self.memo.lock().unwrap_or_else(|e| e.into_inner()))
            .get(path)
            .filter(|(k, _)| *k == key)
            .map(|(_, c)| c.clone());
        if let Some(c) = known {
            return Ok((c, true));
        }
        let dirs = [&self.shared_dir, &self.cache_dir];
        let cached = dirs
            .iter()
            .filter_map(|d| d.as_deref())
            .find_map(|d| cache::read(&self.engine, d, &key));
        let (component, from_cache) = match cached {
            Some(c) => (c, true),
            None => match dirs
                .iter()
                .filter_map(|d| d.as_deref())
                .find(|d| cache::writable(d))
            {
                None => (Component::from_binary(&self.engine, bytes)?, false),
                Some(dir) => match self.compiled_elsewhere(path, dir, &key) {
                    Some(c) => (c, false),
                    None => (cache::compile(&self.engine, dir, &key, bytes)?, false),
                },
            },
        };
        self.memo
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .insert(path.to_path_buf(), (key, component.clone()));
        Ok((component, from_cache))
    }

    fn compiled_elsewhere(&self, path: &Path, dir: &Path, key: &str) -> Option<Component> {
        let (program, args) = self.compiler.as_ref()?;
        // Its errors are the in-process compile's too, which reports them: not shown twice.
        let done = Command::new(program)
            .args(args)
            .arg("--cache")
            .arg(dir)
            .arg(path)
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .status()
            .is_ok_and(|s| s.success());
        done.then(|| cache::read(&self.engine, dir, key)).flatten()
    }

    /// A fresh instance in its own Store, instantiated and configured within
    /// `limits.configure_budget`.
    pub fn instantiate(
        &self,
        loaded: &Loaded,
        limits: Limits,
        model: &[u8],
        config: &str,
    ) -> Result<Plugin, PluginError> {
        Plugin::new(&self.engine, loaded, limits, (model, config), self.log.clone())
    }
}

/// Compiles the component at `wasm` into `cache_dir`, as a [`Runtime`] of the same wasmtime
/// configuration will look for it: the child's side of [`Runtime::compile_elsewhere`].
pub fn compile_into_cache(cache_dir: &Path, wasm: &Path) -> Result<(), PluginError> {
    Runtime::new(Some(cache_dir.to_path_buf()))
        .map_err(|e| PluginError::Compile {
            path: wasm.display().to_string(),
            message: format!("{e:#}"),
        })?
        .load(wasm)
        .map(|_| ())
}

impl Drop for Runtime {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
    }
}
