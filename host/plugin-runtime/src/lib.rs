//! The host side of the vision-plugin contract (plugins/wit/vision.wit), and of its earlier
//! versions, adapted to it ([`v0_2`]).
//!
//! One [`Runtime`] (a wasmtime Engine with epoch interruption, and a ticker) compiles plugin
//! components, caching the compiled code on disk; each [`Plugin`] is one instance in its own
//! Store with its own [`Limits`]. Every call is bounded in time and memory, and every answer is
//! checked before the host acts on it: a plugin that traps, runs over budget, runs out of
//! memory, or returns garbage yields a [`PluginError`] naming it and the reason, never a
//! host crash. After such a failure the instance is spent; the host loads a fresh one.

mod cache;
mod check;
mod error;
mod inference;
mod log;
mod plugin;
mod runtime;
mod state;
mod swap;
pub mod v0_2;

pub use cache::prune as prune_compiled;
pub use error::PluginError;
pub use log::{LogSink, level_name};
pub use plugin::Plugin;
pub use runtime::{Limits, Loaded, Runtime, compile_into_cache};
pub use swap::{HotPlugin, Source, SwapEvent};

wasmtime::component::bindgen!({
    path: "../../plugins/wit",
    world: "vision-plugin",
    with: { "cellhost:vision/inference.model": native_graspnet::Model },
});

pub use cellhost::vision::types::RotationSearch;

/// The world of the current contract; a component of an earlier one's ([`WORLDS`]) is adapted.
pub const WORLD: &str = "cellhost:vision/vision-plugin@0.3.0";

/// Every world this host runs, the current one first.
pub const WORLDS: [&str; 2] = [WORLD, v0_2::WORLD];
