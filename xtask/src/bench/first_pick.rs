//! `cargo xtask bench first-pick`: the operator's wait for a new block. A realtime cell that is
//! set up (every other block taught, Reptile's initial weights meta-learned over them and
//! cached) runs cells/panda-blocks/programs/first-pick.yaml: teach the red cube, train it,
//! shuffle, pick. The figure is the time from the operator's confirm (the end of `guide`) to
//! the fingers closed on the cube, read from the run's timings.json.

use crate::cell::{build_tools, start_sim};
use crate::util::{cargo, last_report, sh};
use anyhow::Context;
use serde_json::Value;
use std::path::Path;
use std::process::Command;

/// The goal of issue 6, seconds on 2 CPU cores.
const GOAL_S: f64 = 30.0;
const OBJECT: &str = "red_cube";

pub fn run(root: &Path) -> anyhow::Result<()> {
    build_tools()?;
    cargo(&["build", "--quiet", "-p", "cellhost"])?;
    let ws = root.join("runs/bench-first-pick");
    let (_sim, endpoint) = start_sim(root, "realtime")?;
    let programs = root.join("cells/panda-blocks/programs");
    let cellhost = |program: &str| {
        let mut c = Command::new(root.join("target/debug/cellhost"));
        c.arg("run")
            .arg(programs.join(program))
            .arg("--workspace")
            .arg(&ws)
            .args(["--connect", &endpoint]);
        c
    };
    if !ws.join("demos").exists() {
        println!("first-pick: setting the cell up (once, not timed): teach every block");
        sh(&mut cellhost("teach-all.yaml"))?;
    }
    // Not timed: meta-learns over the other nine unless their weights are cached (the key is
    // their demonstrations, the options and graspnet's version: a cache from an older
    // graspnet is not used, and was once meta-trained inside the timed run), and trains the
    // cube once.
    println!("first-pick: Reptile's initial weights for the cell (not timed)");
    sh(&mut cellhost("train-one.yaml"))?;
    // As on a new workspace: the plugin is compiled during this run (cellhost starts that when
    // the program starts, beside the teaching and training), not found compiled.
    let _ = std::fs::remove_dir_all(ws.join("cache/plugins"));
    sh(&mut cellhost("first-pick.yaml"))?;
    let report = last_report(&ws.join("reports"))?;
    let steps = timings(&report)?;
    let end = |name: &str| {
        steps
            .iter()
            .rfind(|s| s.0 == name)
            .map(|s| s.1 + s.2)
            .with_context(|| format!("no `{name}` in timings.json"))
    };
    let span = |name: &str| steps.iter().filter(|s| s.0 == name).map(|s| s.2).sum::<f64>();
    let confirm = end("teach > guide")?;
    let held = end("pick > gripper")?;
    println!("\nteach-to-first-pick, realtime cell, {OBJECT} (Reptile from cached weights):");
    println!("| part | s |");
    println!("|---|---|");
    for (what, s) in [
        (
            "record the demonstration (rise, capture)",
            span("teach > record_demo"),
        ),
        ("train (reptile fine-tune, export)", span("train > train_model")),
        ("pick: to the hover pose", span("pick > move_to")),
        ("pick: servo", span("pick > servo")),
        ("pick: descend", span("pick > descend")),
        ("pick: open and close the gripper", span("pick > gripper")),
    ] {
        println!("| {what} | {s:.1} |");
    }
    let wait = held - confirm;
    println!("| **confirm to held** | **{wait:.1}** |");
    println!("goal <= {GOAL_S:.0} s: {:.2}x the goal", wait / GOAL_S);
    servo_loop(&report)
}

/// The servo phase of the pick, in the realtime clock: its loop rate and the frames it used.
fn servo_loop(report: &Path) -> anyhow::Result<()> {
    let file = std::fs::read_dir(report)?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .find(|p| {
            p.file_name()
                .is_some_and(|n| n.to_string_lossy().starts_with("servo-"))
        })
        .context("no servo summary in the report")?;
    let s: Value = serde_json::from_str(&std::fs::read_to_string(&file)?)?;
    let n = |k: &str| s[k].as_f64().unwrap_or(f64::NAN);
    println!(
        "\nservo loop (realtime, 30 Hz camera): {} steps at {:.1} Hz; step median {:.1} ms, first (whole-frame search) {:.0} ms; {} camera frames unused, {} of them after steps shorter than half a frame",
        n("steps"),
        n("loop_rate_hz"),
        n("step_ms_median"),
        n("first_step_ms"),
        n("frames_skipped"),
        n("frames_skipped_by_fast_steps")
    );
    Ok(())
}

/// (step, start, duration) of every primitive of a run.
fn timings(report: &Path) -> anyhow::Result<Vec<(String, f64, f64)>> {
    let path = report.join("timings.json");
    let all: Vec<Value> = serde_json::from_str(&std::fs::read_to_string(&path)?)
        .with_context(|| format!("{}", path.display()))?;
    Ok(all
        .iter()
        .map(|s| {
            let n = |k: &str| s[k].as_f64().unwrap_or(0.0);
            (
                s["step"].as_str().unwrap_or("").to_string(),
                n("start_s"),
                n("duration_s"),
            )
        })
        .collect())
}
