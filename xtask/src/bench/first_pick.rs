//! `cargo xtask bench first-pick`: the operator's wait for a new block. A realtime cell that is
//! set up (every other block taught; whatever the train skill's default recipe caches, such as
//! Reptile's meta-learned weights, made once, untimed) runs, for each of five layouts of the
//! report split, a program that teaches the red cube anew, trains it with the train skill's
//! defaults, shuffles the table (the cube moved up to 8 cm and turned up to 45 degrees, its
//! look-alike and two more blocks around it) and picks it. The figure is the time from the
//! operator's confirm (the end of `guide`) to the fingers closed on the block, from each run's
//! timings.json, and whether the simulator's truth has the red cube itself held and lifted.

use crate::cell::start_sim_at;
use crate::util::{last_report, output, sh};
use anyhow::Context;
use serde_json::Value;
use std::path::Path;
use std::process::Command;

/// The goal of issue 22, seconds on 2 CPU cores.
const GOAL_S: f64 = 15.0;
const OBJECT: &str = "red_cube";
/// Layout seeds of the report split (host/src/eval/split.rs; the cube is block 0, so these are
/// its `sim_shuffle` seeds as they are).
const LAYOUTS: [u64; 5] = [500, 501, 502, 503, 504];

pub fn run(root: &Path) -> anyhow::Result<()> {
    // The test suite's build (one feature resolution: a `-p` build or a release one would
    // compile a second tree); its dependencies are optimised as in release.
    crate::util::build_suite()?;
    let bin = |n: &str| root.join("target/debug").join(n);
    let ws = root.join("runs/bench-first-pick");
    let (_sim, endpoint) = start_sim_at(&bin("panda-sim"), "realtime", None, None)?;
    let programs = root.join("cells/panda-blocks/programs");
    let cellhost = |program: &Path| {
        let mut c = Command::new(bin("cellhost"));
        c.arg("run")
            .arg(program)
            .arg("--workspace")
            .arg(&ws)
            .args(["--connect", &endpoint]);
        c
    };
    if !ws.join("demos").exists() {
        println!("first-pick: setting the cell up (once, not timed): teach every block");
        sh(&mut cellhost(&programs.join("teach-all.yaml")))?;
    }
    // Not timed: whatever the default recipe caches over the other blocks (Reptile's weights
    // are keyed by their demonstrations, the options and graspnet's version: a cache from an
    // older graspnet is not used).
    println!("first-pick: training the cube once with the defaults (not timed)");
    let warm = write_program(
        &ws,
        "first-pick-warm",
        &format!("  - {{call: train, with: {{object: {OBJECT}}}}}\n"),
    )?;
    sh(&mut cellhost(&warm))?;
    // This machine's speed as the runs see it: the same training step before and after them
    // (machines of this kind have run it 1.8x slower from one hour to the next).
    let before = step_ms(&bin("graspnet"))?;
    let mut rows = Vec::new();
    for layout in LAYOUTS {
        // The table as it was taught (the last pick left the cube in the gripper).
        sh(Command::new(bin("cellctl")).args(["--connect", &endpoint, "reset"]))?;
        // As on a new workspace: nothing compiled in it (the plugin folder's compiled code,
        // which `cellhost plugin install` or the first run on the controller wrote, serves it).
        let _ = std::fs::remove_dir_all(ws.join("cache/plugins"));
        let program = write_program(
            &ws,
            &format!("first-pick-{layout}"),
            &format!(
                "  - {{call: teach, with: {{object: {OBJECT}, by: sim_operator}}}}\n  - {{call: train, with: {{object: {OBJECT}}}}}\n  - {{call: sim_shuffle, with: {{object: {OBJECT}, offset_m: 0.08, turn_deg: 45, others: 3, seed: {layout}}}}}\n  - {{call: pick, with: {{object: {OBJECT}}}}}\n"
            ),
        )?;
        let ok = cellhost(&program).status()?.success();
        let report = last_report(&ws.join("reports"))?;
        let steps = timings(&report)?;
        let end = |name: &str| steps.iter().rfind(|s| s.0 == name).map(|s| s.1 + s.2);
        let span = |name: &str| steps.iter().filter(|s| s.0 == name).map(|s| s.2).sum::<f64>();
        let wait = match (end("teach > guide"), end("pick > gripper")) {
            (Some(confirm), Some(held)) => held - confirm,
            _ => f64::NAN,
        };
        let held = holds_the_cube(&bin("cellctl"), &endpoint)?;
        rows.push((
            layout,
            span("train > train_model"),
            span("pick > servo"),
            wait,
            ok && held,
        ));
        if layout == LAYOUTS[0] {
            servo_loop(&report)?;
        }
    }
    let after = step_ms(&bin("graspnet"))?;
    println!(
        "\nteach-to-first-pick, realtime cell, {OBJECT} (the train skill's defaults), layouts of the report split:"
    );
    println!(
        "| layout | train s | servo s | the rest, s | confirm to fingers closed, s | the red cube held |"
    );
    println!("|---|---|---|---|---|---|");
    for (layout, train, servo, wait, held) in &rows {
        println!(
            "| {layout} | {train:.1} | {servo:.1} | {:.1} | {wait:.1} | {} |",
            wait - train,
            if *held { "yes" } else { "NO" }
        );
    }
    println!("training step (graspnet bench, 64 crops): {before:.1} ms before the runs, {after:.1} ms after");
    let mut waits: Vec<f64> = rows.iter().map(|r| r.3).filter(|w| w.is_finite()).collect();
    waits.sort_by(f64::total_cmp);
    let median = waits.get(waits.len() / 2).copied().unwrap_or(f64::NAN);
    let held = rows.iter().filter(|r| r.4).count();
    println!(
        "**median confirm to held: {median:.1} s** (goal <= {GOAL_S:.0} s: {:.2}x); the red cube held in {held} of {}",
        median / GOAL_S,
        rows.len()
    );
    Ok(())
}

pub(super) fn write_program(ws: &Path, name: &str, steps: &str) -> anyhow::Result<std::path::PathBuf> {
    let dir = ws.join("programs");
    std::fs::create_dir_all(&dir)?;
    let path = dir.join(format!("{name}.yaml"));
    let cell = crate::util::workspace_root().join("cells/panda-blocks/cell.yaml");
    std::fs::write(
        &path,
        format!(
            "program: {name}\ncell: {}\nworkspace: {}\nsteps:\n{steps}",
            cell.display(),
            std::path::absolute(ws)?.display()
        ),
    )?;
    Ok(path)
}

/// The simulator's truth: the red cube between the fingers and its bottom 5 cm up.
fn holds_the_cube(cellctl: &Path, endpoint: &str) -> anyhow::Result<bool> {
    let truth: Value = serde_json::from_str(&output(Command::new(cellctl).args([
        "--connect",
        endpoint,
        "truth",
    ]))?)?;
    let cube = truth["objects"]
        .as_array()
        .and_then(|o| o.iter().find(|o| o["name"] == OBJECT))
        .context("no red cube in the truth")?;
    let top = cube["top_z"].as_f64().unwrap_or(0.0);
    Ok(cube["grasped"].as_bool().unwrap_or(false) && top - 0.04 >= 0.05)
}

/// The servo phase of the pick, in the realtime clock: its loop rate and the frames it used.
fn servo_loop(report: &Path) -> anyhow::Result<()> {
    let s = servo_summary(report)?;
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

/// The first servo phase's summary (servo-*.json) in a report.
pub(super) fn servo_summary(report: &Path) -> anyhow::Result<Value> {
    let file = std::fs::read_dir(report)
        .with_context(|| format!("{}", report.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .find(|p| {
            p.file_name()
                .is_some_and(|n| n.to_string_lossy().starts_with("servo-"))
        })
        .with_context(|| format!("no servo summary in {}", report.display()))?;
    Ok(serde_json::from_str(&std::fs::read_to_string(&file)?)?)
}

/// The median of 64 training steps of 64 crops (`graspnet bench`), ms.
fn step_ms(graspnet: &Path) -> anyhow::Result<f64> {
    let out = output(Command::new(graspnet).args(["bench", "--steps", "64", "--warmup", "8"]))?;
    let v: Value = serde_json::from_str(out.trim().lines().last().unwrap_or(""))
        .context("graspnet bench printed no JSON")?;
    v["median_ms"].as_f64().context("no median_ms")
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
