//! `cargo xtask demo`: the project's main job, as far as it goes today: start the simulated
//! cell, hover the gripper over a block, save the wrist frame and an overview render.

use crate::cell::{build_tools, start_sim};
use crate::util::sh;
use std::path::Path;
use std::process::Command;

pub fn run_demo(root: &Path, out: &Path) -> anyhow::Result<()> {
    build_tools()?;
    println!("demo: starting the simulated cell (panda-sim, MuJoCo, realtime clock)");
    let (_sim, endpoint) = start_sim(root, "realtime")?;
    println!("demo: cell up at {endpoint}; hovering the gripper over the red cube");
    sh(Command::new(root.join("target/release/cellctl"))
        .args(["--connect", &endpoint, "look-at", "red_cube", "--out"])
        .arg(root.join(out)))
}
