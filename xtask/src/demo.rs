//! `cargo xtask demo`: the product end to end. Start the simulated cell (lockstep by default:
//! deterministic; `--clock realtime` as a robot runs), run
//! cells/panda-blocks/programs/demo.yaml with cellhost: teach all ten
//! blocks, train GraspNet for the red cube, shuffle the table, pick the cube, drop it in a
//! bin; then a picture of the cell and a short summary.

use crate::cell::start_sim;
use crate::util::{build_bins, last_report, sh};
use anyhow::Context;
use std::path::Path;
use std::process::Command;

pub fn run_demo(root: &Path, clock: &str) -> anyhow::Result<()> {
    build_bins()?;
    println!("demo: starting the simulated cell (panda-sim, MuJoCo, {clock} clock)");
    let (_sim, endpoint) = start_sim(root, clock)?;
    let program = root.join("cells/panda-blocks/programs/demo.yaml");
    println!("demo: cellhost run {}", program.display());
    let status = Command::new(root.join("target/debug/cellhost"))
        .arg("run")
        .arg(&program)
        .args(["--connect", &endpoint])
        .status()
        .context("starting cellhost")?;
    let report = last_report(&root.join("runs/demo/reports"))?;
    let overview = report.join("overview.png");
    sh(Command::new(root.join("target/debug/cellctl"))
        .args(["--connect", &endpoint, "render", "--camera", "overview", "--out"])
        .arg(&overview))?;
    let outcome = std::fs::read_to_string(report.join("outcome.json")).unwrap_or_default();
    println!("\ndemo: {}", if status.success() { "done" } else { "FAILED" });
    println!("  report:    {}", report.display());
    println!("  log:       {}", report.join("log.txt").display());
    println!("  overlays:  {}", report.join("overlays").display());
    println!("  the cell:  {}", overview.display());
    println!(
        "  recording: {} (Foxglove or Rerun open it; `cellhost replay` shows it to a plugin again)",
        report.join("run.mcap").display()
    );
    println!(
        "  outcome:   {}",
        outcome.split_whitespace().collect::<Vec<_>>().join(" ")
    );
    anyhow::ensure!(status.success(), "the demo program failed (see the log)");
    Ok(())
}
