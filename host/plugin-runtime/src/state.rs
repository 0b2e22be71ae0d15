//! What a plugin's Store holds: an empty WASI context (no preopened folders, no environment,
//! no arguments, no network, no inherited stdio), the memory limiter, and the plugin's name and
//! sink for its log lines.

use crate::cellhost::vision::types::Level;
use crate::log::{LogSink, Rate, printable};
use wasmtime::ResourceLimiter;
use wasmtime::component::ResourceTable;
use wasmtime_wasi::{WasiCtx, WasiCtxView, WasiView};

pub struct State {
    pub name: String,
    pub wasi: WasiCtx,
    pub table: ResourceTable,
    pub limiter: MemoryCap,
    /// Native models the plugin holds (crate::inference).
    pub models: usize,
    log: Option<LogSink>,
    rate: Rate,
}

impl State {
    pub fn new(name: &str, memory_bytes: usize, log: Option<LogSink>) -> Self {
        Self {
            name: name.to_string(),
            // Nothing allowed: the builder starts with no preopens, env or args; sockets are
            // refused explicitly.
            wasi: wasmtime_wasi::WasiCtxBuilder::new()
                .allow_tcp(false)
                .allow_udp(false)
                .allow_ip_name_lookup(false)
                .build(),
            table: ResourceTable::new(),
            limiter: MemoryCap {
                limit: memory_bytes,
                denied: false,
            },
            models: 0,
            log,
            rate: Rate::default(),
        }
    }
}

impl WasiView for State {
    fn ctx(&mut self) -> WasiCtxView<'_> {
        WasiCtxView {
            ctx: &mut self.wasi,
            table: &mut self.table,
        }
    }
}

/// Caps linear memory and remembers a refusal, so that the trap that follows (a Rust guest
/// aborts when allocation fails) is reported as what it is.
pub struct MemoryCap {
    pub limit: usize,
    pub denied: bool,
}

impl ResourceLimiter for MemoryCap {
    fn memory_growing(
        &mut self,
        _current: usize,
        desired: usize,
        _maximum: Option<usize>,
    ) -> wasmtime::Result<bool> {
        let ok = desired <= self.limit;
        self.denied |= !ok;
        Ok(ok)
    }

    fn table_growing(
        &mut self,
        _current: usize,
        desired: usize,
        _maximum: Option<usize>,
    ) -> wasmtime::Result<bool> {
        Ok(desired <= 100_000)
    }
}

/// The `log` import: a plugin's lines go to the runtime's sink (the run's log and report) and
/// to tracing, under the plugin's name, as crate::log lets them through.
impl crate::VisionPluginImports for State {
    fn log(&mut self, level: Level, message: String) {
        let Some(message) = self.rate.admit(printable(&message)) else {
            return;
        };
        match level {
            Level::Debug => tracing::debug!(plugin = %self.name, "{message}"),
            Level::Info => tracing::info!(plugin = %self.name, "{message}"),
            Level::Warn => tracing::warn!(plugin = %self.name, "{message}"),
        }
        if let Some(sink) = &self.log {
            sink(&self.name, level, &message);
        }
    }
}

/// The `types` interface declares no functions; bindgen still asks for its (empty) host side.
impl crate::cellhost::vision::types::Host for State {}
