//! The Engine, its epoch ticker, the Linker, and loading components.

use crate::error::PluginError;
use crate::plugin::Plugin;
use crate::state::State;
use crate::{VisionPlugin, VisionPluginPre, cache};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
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
    linker: Linker<State>,
    cache_dir: Option<PathBuf>,
    stop: Arc<AtomicBool>,
}

/// A compiled component whose world has been checked: ready to instantiate, any number of times.
#[derive(Clone)]
pub struct Loaded {
    pub name: String,
    pub path: PathBuf,
    pub(crate) pre: VisionPluginPre<State>,
    /// Whether the compiled code came from the disk cache.
    pub from_cache: bool,
}

impl Runtime {
    /// `cache_dir`: where compiled components are kept between runs (None: compile every time).
    pub fn new(cache_dir: Option<PathBuf>) -> anyhow::Result<Self> {
        let mut config = Config::new();
        config.epoch_interruption(true).wasm_component_model(true);
        let engine = Engine::new(&config)?;
        let mut linker = Linker::new(&engine);
        wasmtime_wasi::p2::add_to_linker_sync(&mut linker)?;
        VisionPlugin::add_to_linker::<_, HasSelf<State>>(&mut linker, |s| s)?;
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
            cache_dir,
            stop,
        })
    }

    /// Compiles (or takes from the cache) a component and checks that it implements the
    /// vision-plugin world with imports the host provides.
    pub fn load(&self, path: &Path) -> Result<Loaded, PluginError> {
        let shown = path.display().to_string();
        let bytes = std::fs::read(path).map_err(|source| PluginError::Read {
            path: shown.clone(),
            source,
        })?;
        let (component, from_cache) = self.compile(&bytes).map_err(|e| PluginError::Compile {
            path: shown.clone(),
            message: format!("{e:#}"),
        })?;
        let wrong = |e: wasmtime::Error| PluginError::WrongWorld {
            path: shown.clone(),
            message: format!("{e:#}"),
        };
        let pre = self.linker.instantiate_pre(&component).map_err(wrong)?;
        let pre = VisionPluginPre::new(pre).map_err(wrong)?;
        let name = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| shown.clone());
        Ok(Loaded {
            name,
            path: path.to_path_buf(),
            pre,
            from_cache,
        })
    }

    fn compile(&self, bytes: &[u8]) -> anyhow::Result<(Component, bool)> {
        match &self.cache_dir {
            Some(dir) => cache::compile(&self.engine, dir, bytes),
            None => Ok((Component::from_binary(&self.engine, bytes)?, false)),
        }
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
        Plugin::new(&self.engine, loaded, limits, model, config)
    }
}

impl Drop for Runtime {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
    }
}
