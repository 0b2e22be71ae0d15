//! The harness of the end-to-end tests: panda-sim and cellhost as real processes (the
//! binaries `cargo xtask test` builds), talking zenoh on free 127.0.0.1 ports, and programs
//! written into a temporary workspace.

pub mod soak;

use cell_client::Cell;
use cell_config::{CellConfig, ZenohMode};
use cell_protocol::{ClockRequest, Endpoints, ObjectTruth, State};
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::{Arc, Mutex, mpsc};
use std::time::Duration;

pub const T: Duration = Duration::from_secs(30);

pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

pub fn cell_path() -> PathBuf {
    root().join("cells/panda-blocks/cell.yaml")
}

pub fn cell() -> CellConfig {
    CellConfig::load(cell_path()).expect("the panda-blocks cell.yaml loads")
}

/// A binary of the workspace, built next to this test (target/debug/) or this binary.
pub fn bin(name: &str) -> PathBuf {
    let exe = std::env::current_exe().expect("the test's path");
    let mut dir = exe.parent().expect("target/debug/...");
    if dir.ends_with("deps") {
        dir = dir.parent().expect("target/debug/deps/..");
    }
    let path = dir.join(name);
    assert!(
        path.exists(),
        "{} is missing: build the binaries first (`cargo xtask test` does)",
        path.display()
    );
    path
}

/// A free TCP port on 127.0.0.1 (the OS's choice; bound a moment later by the caller).
pub fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .expect("a free port")
        .port()
}

/// Starts `cmd` with stdout piped, waits for the line starting with `ready`, and returns the
/// child and everything it writes to stderr (kept, and echoed to the test's stderr).
fn start_until_ready(mut cmd: Command, ready: &'static str) -> (Child, Arc<Mutex<String>>) {
    let mut child = cmd
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap_or_else(|e| panic!("{cmd:?} does not start: {e}"));
    let out = child.stdout.take().expect("piped");
    let err = child.stderr.take().expect("piped");
    let log = Arc::new(Mutex::new(String::new()));
    let kept = log.clone();
    std::thread::spawn(move || {
        for line in BufReader::new(err).lines().map_while(Result::ok) {
            eprintln!("{line}");
            let mut log = kept.lock().unwrap_or_else(|e| e.into_inner());
            log.push_str(&line);
            log.push('\n');
        }
    });
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        for line in BufReader::new(out).lines().map_while(Result::ok) {
            if line.starts_with(ready) {
                let _ = tx.send(());
            }
        }
    });
    rx.recv_timeout(Duration::from_secs(60))
        .unwrap_or_else(|_| panic!("{cmd:?} did not say `{ready}`"));
    (child, log)
}

/// A running panda-sim on a free port; killed when dropped.
pub struct Sim {
    child: Child,
    pub endpoint: String,
    pub port: u16,
    pub cell: CellConfig,
    log: Arc<Mutex<String>>,
}

impl Sim {
    pub fn start(clock: &str) -> Self {
        Self::start_at(clock, free_port(), &[])
    }

    /// A panda-sim listening on `port` (a restart takes the port of the one before), with
    /// more arguments (`--mode client --connect <router>`: through a router).
    pub fn start_at(clock: &str, port: u16, extra: &[&str]) -> Self {
        let endpoint = format!("tcp/127.0.0.1:{port}");
        let mut cmd = Command::new(bin("panda-sim"));
        cmd.arg("--cell")
            .arg(cell_path())
            .args(["--clock", clock, "--listen", &endpoint])
            // A loaded test machine must not make lockstep time out and skip a command.
            .args(["--lockstep-timeout-ms", "20000"])
            .args(extra);
        let (child, log) = start_until_ready(cmd, "panda-sim: ready");
        Self {
            child,
            endpoint,
            port,
            cell: cell(),
            log,
        }
    }

    pub fn pid(&self) -> u32 {
        self.child.id()
    }

    /// Everything the simulator logged so far (its events among them).
    pub fn log(&self) -> String {
        self.log.lock().unwrap_or_else(|e| e.into_inner()).clone()
    }

    pub fn client(&self) -> Cell {
        let endpoints = Endpoints {
            mode: ZenohMode::Peer,
            listen: vec![],
            connect: vec![self.endpoint.clone()],
            multicast_scouting: false,
        };
        let c = Cell::connect(&self.cell, &endpoints).expect("zenoh session opens");
        c.wait_alive(T).expect("the cell is alive");
        c
    }

    /// Kills the simulator at once (SIGKILL), as a crash would.
    pub fn kill(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }

    /// Where the simulator says `object` is now.
    pub fn truth(&self, c: &Cell, object: &str) -> ObjectTruth {
        let id = &self.cell.block(object).expect("a block of the cell").id;
        c.sim_truth(T)
            .expect("sim/truth answers")
            .objects
            .into_iter()
            .find(|o| o.id == *id)
            .expect("the block is in the truth")
    }
}

impl Drop for Sim {
    fn drop(&mut self) {
        self.kill();
    }
}

/// `cellhost serve` against `sim` on a free port, its programs in `programs`, its runs in
/// `workspace`; killed when dropped.
pub struct Serve {
    child: Child,
    pub url: String,
    log: Arc<Mutex<String>>,
}

impl Serve {
    pub fn start(sim: &Sim, programs: &Path, workspace: &Path) -> Self {
        Self::start_with(sim, programs, workspace, "127.0.0.1", &[])
    }

    /// Listening on `host` (the URL is loopback's all the same), with `extra` arguments.
    pub fn start_with(sim: &Sim, programs: &Path, workspace: &Path, host: &str, extra: &[&str]) -> Self {
        let port = free_port();
        let url = format!("http://127.0.0.1:{port}/");
        let mut cmd = Command::new(bin("cellhost"));
        cmd.arg("serve")
            .args(["--connect", &sim.endpoint])
            .arg("--programs")
            .arg(programs)
            .arg("--workspace")
            .arg(workspace)
            .args(["--listen", &format!("{host}:{port}")])
            .args(extra);
        let (child, log) = start_until_ready(cmd, "serving");
        Self { child, url, log }
    }

    pub fn log(&self) -> String {
        self.log.lock().unwrap_or_else(|e| e.into_inner()).clone()
    }
}

impl Drop for Serve {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// A zenoh router as its own process (`cellctl router`) on a port; killed when dropped.
pub struct Router {
    child: Child,
    pub endpoint: String,
}

impl Router {
    pub fn start_at(port: u16) -> Self {
        let endpoint = format!("tcp/127.0.0.1:{port}");
        let mut cmd = Command::new(bin("cellctl"));
        cmd.args(["router", "--listen", &endpoint]);
        let (child, _) = start_until_ready(cmd, "cellctl router: ready");
        Self { child, endpoint }
    }

    /// Kills the router at once (SIGKILL), as a crash or a power cut would.
    pub fn kill(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

impl Drop for Router {
    fn drop(&mut self) {
        self.kill();
    }
}

/// A temporary workspace (demos/, models/, reports/) and the programs written into it.
pub struct Workspace {
    pub dir: tempfile::TempDir,
}

impl Default for Workspace {
    fn default() -> Self {
        Self::new()
    }
}

impl Workspace {
    pub fn new() -> Self {
        Self {
            dir: tempfile::tempdir().expect("a temporary folder"),
        }
    }

    pub fn path(&self) -> &Path {
        self.dir.path()
    }

    /// Writes `programs/<name>.yaml` on the panda-blocks cell with these steps (YAML list).
    pub fn program(&self, name: &str, steps: &str) -> PathBuf {
        let dir = self.path().join("programs");
        std::fs::create_dir_all(&dir).expect("programs/");
        let path = dir.join(format!("{name}.yaml"));
        let text = format!(
            "program: {name}\ncell: {}\nworkspace: ..\nsteps:\n{steps}",
            cell_path().display()
        );
        std::fs::write(&path, text).expect("the program is written");
        path
    }

    /// Teaches `object` by the simulator's operator (a one-step program), or fails the test.
    pub fn teach(&self, sim: &Sim, object: &str) {
        let steps = format!("  - {{call: teach, with: {{object: {object}, by: sim_operator}}}}\n");
        let done = run(cellhost_run(
            &self.program(&format!("teach-{object}"), &steps),
            sim,
            &[],
        ));
        assert!(done.status.success(), "teaching {object} failed:\n{}", done.log);
    }

    /// `cellhost eval scenes` for a taught `object`: `count` held-out scenes in
    /// `scenes/<object>`, or fails the test.
    pub fn record_scenes(&self, sim: &Sim, object: &str, count: usize) -> PathBuf {
        let recorded = run({
            let mut c = Command::new(bin("cellhost"));
            c.args([
                "eval",
                "scenes",
                "--object",
                object,
                "--count",
                &count.to_string(),
            ])
            .arg("--workspace")
            .arg(self.path())
            .args(["--connect", &sim.endpoint]);
            c
        });
        assert!(recorded.status.success(), "{}", recorded.log);
        self.path().join("scenes").join(object)
    }

    /// `cellhost eval detect` of `model` on the scenes of `object`, answers into `json`.
    pub fn detect(&self, object: &str, model: &Path, json: &Path) -> std::process::Output {
        Command::new(bin("cellhost"))
            .args(["eval", "detect"])
            .arg(self.path().join("scenes").join(object))
            .arg("--model")
            .arg(model)
            .arg("--demo")
            .arg(self.path().join("demos").join(object))
            .arg("--plugin")
            .arg(root().join("target/wasm32-wasip2/release/vision_grasp.wasm"))
            .arg("--json")
            .arg(json)
            .output()
            .expect("cellhost eval detect runs")
    }

    /// The newest report folder: the one written last. Not the last by name: runs within
    /// one second share the time in their names, and then the program's name decides.
    pub fn last_report(&self) -> PathBuf {
        let mut dirs: Vec<(std::time::SystemTime, PathBuf)> = std::fs::read_dir(self.path().join("reports"))
            .expect("reports/")
            .map(|e| {
                let p = e.expect("entry").path();
                let written = std::fs::metadata(&p)
                    .and_then(|m| m.modified())
                    .expect("its time");
                (written, p)
            })
            .collect();
        dirs.sort();
        dirs.pop().expect("a report folder").1
    }
}

/// `cellhost plugin install` of `manifest` and the built component `wasm` (a file of
/// target/wasm32-wasip2/release) into the plugin folder `folder`.
pub fn install_plugin(folder: &Path, manifest: &str, wasm: &str) {
    let out = Command::new(bin("cellhost"))
        .args(["plugin", "install"])
        .arg(root().join(manifest))
        .arg("--wasm")
        .arg(root().join("target/wasm32-wasip2/release").join(wasm))
        .arg("--plugins")
        .arg(folder)
        .output()
        .expect("cellhost plugin install runs");
    assert!(
        out.status.success(),
        "installing {manifest}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// The simulator's state now, without moving the arm: a clock query first, a command for
/// which a lockstep simulator advances one frame and publishes its states. A bare wait for a
/// state there lasts its lockstep timeout (20 s here: [`Sim::start_at`]); a realtime one
/// answers the query and goes on.
pub fn state_now(c: &Cell) -> State {
    c.skip_states();
    c.sim_clock(ClockRequest::query(), T)
        .expect("the simulator's clock answers");
    c.state(T).expect("the cell's state")
}

/// `cellhost run <program> --connect <sim>` with more arguments.
pub fn cellhost_run(program: &Path, sim: &Sim, extra: &[&str]) -> Command {
    let mut c = Command::new(bin("cellhost"));
    c.arg("run")
        .arg(program)
        .args(["--connect", &sim.endpoint])
        .args(extra);
    c
}

pub struct Finished {
    pub status: ExitStatus,
    /// Everything it wrote to stderr (the log).
    pub log: String,
}

/// Runs the command to its end, calling `on_line` with each stderr line as it comes.
pub fn watch(mut cmd: Command, mut on_line: impl FnMut(&str)) -> Finished {
    let mut child = cmd
        .stdout(Stdio::inherit())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the command starts");
    let err = child.stderr.take().expect("piped");
    let mut log = String::new();
    for line in BufReader::new(err).lines().map_while(Result::ok) {
        eprintln!("{line}");
        on_line(&line);
        log.push_str(&line);
        log.push('\n');
    }
    Finished {
        status: child.wait().expect("it ends"),
        log,
    }
}

pub fn run(cmd: Command) -> Finished {
    watch(cmd, |_| {})
}
