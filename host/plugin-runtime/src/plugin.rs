//! One plugin instance: its Store, its bindings, and calls bounded in time and memory.

use crate::check;
use crate::error::PluginError;
use crate::log::LogSink;
use crate::runtime::{Limits, Loaded, Pre, TICK};
use crate::state::State;
use crate::{Action, Frame, Heatmap, VisionPlugin, v0_2};
use std::time::Duration;
use wasmtime::{Engine, Store, Trap};

pub struct Plugin {
    name: String,
    store: Store<State>,
    bindings: Bindings,
    limits: Limits,
    spent: bool,
}

/// An instance's exports, of the world its component implements.
enum Bindings {
    Current(VisionPlugin),
    V0_2(v0_2::VisionPlugin),
}

impl Plugin {
    pub(crate) fn new(
        engine: &Engine,
        loaded: &Loaded,
        limits: Limits,
        (model, config): (&[u8], &str),
        log: Option<LogSink>,
    ) -> Result<Self, PluginError> {
        let state = State::new(&loaded.name, limits.memory_bytes, log);
        let mut store = Store::new(engine, state);
        store.limiter(|s| &mut s.limiter);
        store.set_epoch_deadline(ticks(limits.configure_budget));
        let instantiated = match &loaded.pre {
            Pre::Current(pre) => pre.instantiate(&mut store).map(Bindings::Current),
            Pre::V0_2(pre) => pre.instantiate(&mut store).map(Bindings::V0_2),
        };
        let bindings = match instantiated {
            Ok(b) => b,
            Err(e) => {
                return Err(classify(
                    &loaded.name,
                    "instantiate",
                    &store,
                    limits.configure_budget,
                    e,
                ));
            }
        };
        let mut plugin = Self {
            name: loaded.name.clone(),
            store,
            bindings,
            limits,
            spent: false,
        };
        let budget = limits.configure_budget;
        plugin.call("configure", budget, |b, s| match b {
            Bindings::Current(b) => b.call_configure(s, model, config),
            Bindings::V0_2(b) => b.call_configure(s, model, config),
        })?;
        Ok(plugin)
    }

    pub fn name(&self) -> &str {
        &self.name
    }

    /// One control tick. The action is checked (finite, in range) before it is returned.
    pub fn step(&mut self, frame: &Frame) -> Result<Action, PluginError> {
        let action = self.call("step", self.limits.call_budget, |b, s| match b {
            Bindings::Current(b) => b.call_step(s, frame),
            Bindings::V0_2(b) => Ok(b.call_step(s, &v0_2::frame(frame))?.map(v0_2::action)),
        })?;
        check::action(&action, frame).map_err(|message| self.garbage("step", message))?;
        Ok(action)
    }

    pub fn activation(&mut self, frame: &Frame) -> Result<Heatmap, PluginError> {
        let map = self.call("activation", self.limits.call_budget, |b, s| match b {
            Bindings::Current(b) => b.call_activation(s, frame),
            Bindings::V0_2(b) => Ok(b.call_activation(s, &v0_2::frame(frame))?.map(v0_2::heatmap)),
        })?;
        check::heatmap(&map).map_err(|message| self.garbage("activation", message))?;
        Ok(map)
    }

    fn garbage(&mut self, call: &'static str, message: String) -> PluginError {
        self.spent = true;
        PluginError::Garbage {
            plugin: self.name.clone(),
            call,
            message,
        }
    }

    fn call<R>(
        &mut self,
        call: &'static str,
        budget: Duration,
        f: impl FnOnce(&Bindings, &mut Store<State>) -> wasmtime::Result<Result<R, String>>,
    ) -> Result<R, PluginError> {
        if self.spent {
            return Err(PluginError::Spent {
                plugin: self.name.clone(),
            });
        }
        self.store.set_epoch_deadline(ticks(budget));
        match f(&self.bindings, &mut self.store) {
            Ok(Ok(r)) => Ok(r),
            // The plugin's own error: the instance is fine, the call failed.
            Ok(Err(message)) => Err(PluginError::Failed {
                plugin: self.name.clone(),
                call,
                message,
            }),
            Err(e) => {
                self.spent = true;
                Err(classify(&self.name, call, &self.store, budget, e))
            }
        }
    }
}

/// +1: the deadline is counted in whole ticks from the current one, which has partly passed.
fn ticks(budget: Duration) -> u64 {
    (budget.as_micros() / TICK.as_micros()).max(1) as u64 + 1
}

fn classify(
    plugin: &str,
    call: &'static str,
    store: &Store<State>,
    budget: Duration,
    e: wasmtime::Error,
) -> PluginError {
    let plugin = plugin.to_string();
    if e.downcast_ref::<Trap>() == Some(&Trap::Interrupt) {
        return PluginError::OverBudget { plugin, call, budget };
    }
    if store.data().limiter.denied {
        return PluginError::OutOfMemory {
            plugin,
            call,
            limit: store.data().limiter.limit,
        };
    }
    PluginError::Trap {
        plugin,
        call,
        message: format!("{e:#}"),
    }
}
