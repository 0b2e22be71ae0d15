//! `cargo xtask demo`: the project's main job, as far as it goes today: start the simulated
//! cell, hover the gripper over a block, save the wrist frame and an overview render.

use crate::util::{cargo, sh};
use anyhow::Context;
use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Child, Command, Stdio};

/// A child process killed when dropped, so that a failing demo leaves no simulator behind.
pub struct Killed(pub Child);

impl Drop for Killed {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// Starts panda-sim on a free port; returns it and its endpoint once it is ready.
pub fn start_sim(root: &Path, clock: &str) -> anyhow::Result<(Killed, String)> {
    let port = std::net::TcpListener::bind("127.0.0.1:0")?.local_addr()?.port();
    let endpoint = format!("tcp/127.0.0.1:{port}");
    let mut child = Command::new(root.join("target/release/panda-sim"))
        .args(["--clock", clock, "--listen", &endpoint])
        .stdout(Stdio::piped())
        .spawn()
        .context("starting panda-sim")?;
    let stdout = child.stdout.take().expect("piped");
    let sim = Killed(child);
    let mut lines = BufReader::new(stdout).lines();
    loop {
        match lines.next() {
            Some(Ok(line)) if line.starts_with("panda-sim: ready") => break,
            Some(Ok(_)) => {}
            _ => anyhow::bail!("panda-sim exited before it was ready"),
        }
    }
    std::thread::spawn(move || lines.for_each(drop));
    Ok((sim, endpoint))
}

pub fn run_demo(root: &Path, out: &Path) -> anyhow::Result<()> {
    cargo(&[
        "build",
        "--release",
        "--quiet",
        "-p",
        "panda-sim",
        "-p",
        "cell-client",
    ])?;
    println!("demo: starting the simulated cell (panda-sim, MuJoCo, realtime clock)");
    let (_sim, endpoint) = start_sim(root, "realtime")?;
    println!("demo: cell up at {endpoint}; hovering the gripper over the red cube");
    sh(Command::new(root.join("target/release/cellctl"))
        .args(["--connect", &endpoint, "look-at", "red_cube", "--out"])
        .arg(root.join(out)))
}
