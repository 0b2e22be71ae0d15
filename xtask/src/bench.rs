//! `cargo xtask bench <which>`: benchmarks that print ratios against references measured in
//! the same run. docs/benchmarks.md records the figures and the machine.

use crate::cell::start_sim;
use crate::util::sh;
use std::path::Path;
use std::process::Command;

mod first_pick;
mod live_view;
mod perception;
pub mod report;
mod train;

#[derive(Clone, Copy, PartialEq, clap::ValueEnum)]
pub enum Which {
    /// The simulated cell: physics, rendering, lockstep over zenoh.
    Sim,
    /// GraspNet training (burn) against PyTorch CPU on the same network, batch and optimiser.
    Train,
    /// One vision-plugin step in wasmtime against ONNX Runtime on the nine-plane batch.
    Perception,
    /// The operator's wait: a new block taught, trained with the train skill's defaults and
    /// picked, on five layouts, in a realtime cell.
    FirstPick,
    /// The operator's page's cost to the servo: picks with and without a browser showing it.
    LiveView,
}

pub fn run(root: &Path, which: Which, seconds: f64) -> anyhow::Result<()> {
    match which {
        Which::Sim => sim(root, seconds),
        Which::Train => train::run(root),
        Which::Perception => perception::run(root),
        Which::FirstPick => first_pick::run(root),
        Which::LiveView => live_view::run(root),
    }
}

fn sim(root: &Path, seconds: f64) -> anyhow::Result<()> {
    crate::util::build_bins()?;
    let secs = seconds.to_string();
    // In-process: physics alone, physics + rendering, and what each rendering feature costs.
    sh(Command::new(root.join("target/debug/panda-sim")).args(["bench", "--seconds", &secs]))?;
    // Over zenoh, as a controller sees it: a lockstep cell driven as fast as it goes.
    let (_sim, endpoint) = start_sim(root, "lockstep")?;
    println!("\nlockstep over zenoh (a controller answering every frame with a zero twist):");
    sh(Command::new(root.join("target/debug/cellctl")).args([
        "--connect",
        &endpoint,
        "pace",
        "--seconds",
        &secs,
    ]))
}
