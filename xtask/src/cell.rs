//! Running the simulated cell from xtask: build its tools, start panda-sim on a free port.

use crate::util::sh;
use anyhow::Context;
use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Child, Command, Stdio};

/// A child process killed when dropped, so that a failing command leaves no simulator behind.
pub struct Killed(pub Child);

impl Drop for Killed {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// Starts panda-sim (the workspace build) on a free port; returns it and its endpoint once it is ready.
pub fn start_sim(root: &Path, clock: &str) -> anyhow::Result<(Killed, String)> {
    start_sim_at(&root.join("target/debug/panda-sim"), clock, None, None)
}

/// Starts the panda-sim binary `exe` on a free port (as [`start_sim`]).
/// `cell`: its cell.yaml (default: the one panda-sim was built with); `lockstep_timeout_ms`:
/// how long a lockstep cell waits for a command (default: cell.yaml's).
pub fn start_sim_at(
    exe: &Path,
    clock: &str,
    cell: Option<&Path>,
    lockstep_timeout_ms: Option<u64>,
) -> anyhow::Result<(Killed, String)> {
    let port = std::net::TcpListener::bind("127.0.0.1:0")?.local_addr()?.port();
    let endpoint = format!("tcp/127.0.0.1:{port}");
    let mut cmd = Command::new(exe);
    cmd.args(["--clock", clock, "--listen", &endpoint]).args(
        cell.iter()
            .flat_map(|c| [std::ffi::OsStr::new("--cell"), c.as_os_str()]),
    );
    if let Some(ms) = lockstep_timeout_ms {
        cmd.args(["--lockstep-timeout-ms", &ms.to_string()]);
    }
    let sim = start_until(&mut cmd, "panda-sim: ready").context("starting panda-sim")?;
    Ok((sim, endpoint))
}

/// Starts `cmd` and waits for its stdout line starting with `ready` (the rest of its stdout is
/// read and dropped, so that it never blocks on a full pipe).
pub fn start_until(cmd: &mut Command, ready: &str) -> anyhow::Result<Killed> {
    let mut child = cmd.stdout(Stdio::piped()).spawn()?;
    let stdout = child.stdout.take().expect("piped");
    let started = Killed(child);
    let mut lines = BufReader::new(stdout).lines();
    loop {
        match lines.next() {
            Some(Ok(line)) if line.starts_with(ready) => break,
            Some(Ok(_)) => {}
            _ => anyhow::bail!("it exited before it said `{ready}`"),
        }
    }
    std::thread::spawn(move || lines.for_each(drop));
    Ok(started)
}

/// Teaches every block of the simulated cell once (lockstep, default layout) into the test
/// fixtures, and records the plugins' held-out scenes (the target moved and turned, other
/// blocks around), with graspnet's `record_demos` example.
pub fn record_fixtures(root: &Path) -> anyhow::Result<()> {
    crate::util::build_suite()?;
    let (_sim, endpoint) = start_sim(root, "lockstep")?;
    let demos = root.join("graspnet/tests/fixtures/demos");
    let scenes = root.join("host/plugin-runtime/tests/fixtures/scenes");
    sh(Command::new(root.join("target/debug/examples/record_demos"))
        .args(["--connect", &endpoint, "--out"])
        .arg(&demos)
        .arg("--scenes")
        .arg(&scenes))?;
    println!("fixtures: {} and {}", demos.display(), scenes.display());
    Ok(())
}
