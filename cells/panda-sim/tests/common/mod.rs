//! Starting panda-sim as a real process on a free 127.0.0.1 port, and connecting to it.
#![allow(dead_code)]

use cell_client::Cell;
use cell_config::{CellConfig, ZenohMode};
use cell_protocol::{ClockRequest, Endpoints, Placement};
use std::io::{BufRead, BufReader};
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::Duration;

pub const T: Duration = Duration::from_secs(20);

pub fn cell_path() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../panda-blocks/cell.yaml")
}

pub fn cell() -> CellConfig {
    CellConfig::load(cell_path()).expect("the panda-blocks cell.yaml loads")
}

pub fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

pub fn endpoint(port: u16) -> String {
    format!("tcp/127.0.0.1:{port}")
}

/// A running panda-sim; killed when dropped.
pub struct Sim {
    child: Child,
    pub port: u16,
    pub cell: CellConfig,
}

impl Sim {
    pub fn start(clock: &str) -> Self {
        let port = free_port();
        Self::start_with(clock, &["--listen", &endpoint(port)], port)
    }

    /// Starts panda-sim with these networking arguments; `port` is where peers reach it.
    pub fn start_with(clock: &str, net: &[&str], port: u16) -> Self {
        let mut child = Command::new(env!("CARGO_BIN_EXE_panda-sim"))
            .arg("--cell")
            .arg(cell_path())
            .args(["--clock", clock])
            // A loaded test machine must not make lockstep time out and skip a command.
            .args(["--lockstep-timeout-ms", "20000"])
            .args(net)
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .expect("panda-sim starts");
        wait_for_line(&mut child, "panda-sim: ready");
        Self {
            child,
            port,
            cell: cell(),
        }
    }

    /// A peer-to-peer client, connected and seeing the cell alive.
    pub fn client(&self) -> Cell {
        connect(&self.cell, ZenohMode::Peer, &endpoint(self.port))
    }

    pub fn is_running(&mut self) -> bool {
        self.child.try_wait().unwrap().is_none()
    }
}

impl Drop for Sim {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

pub fn connect(cell: &CellConfig, mode: ZenohMode, to: &str) -> Cell {
    let endpoints = Endpoints {
        mode,
        listen: vec![],
        connect: vec![to.to_string()],
        multicast_scouting: false,
    };
    let c = Cell::connect(cell, &endpoints).expect("zenoh session opens");
    c.wait_alive(T).expect("the cell's liveliness token appears");
    c
}

/// Reads the child's stdout until a line starts with `prefix`, then keeps draining it.
pub fn wait_for_line(child: &mut Child, prefix: &str) {
    let out = child.stdout.take().expect("piped stdout");
    let (tx, rx) = mpsc::channel();
    let wanted = prefix.to_string();
    std::thread::spawn(move || {
        for line in BufReader::new(out).lines().map_while(Result::ok) {
            if line.starts_with(&wanted) {
                let _ = tx.send(());
            }
        }
    });
    rx.recv_timeout(Duration::from_secs(60))
        .unwrap_or_else(|_| panic!("no {prefix:?} line from the child"));
}

/// In lockstep, any command advances the simulation one frame; this one changes nothing.
/// Returns the cell's time when it was taken: what follows is stamped later.
pub fn tick(c: &Cell) -> u64 {
    c.sim_clock(ClockRequest::query(), T).unwrap().sim_time_ns
}

/// Every block but `keep` parked off the table.
pub fn park_all_but(cell: &CellConfig, keep: &str) -> Vec<Placement> {
    cell.blocks
        .iter()
        .filter(|b| b.name != keep && b.id != keep)
        .map(|b| Placement {
            name: b.id.clone(),
            xy: None,
            yaw_deg: 0.0,
            parked: true,
        })
        .collect()
}

/// Drives a lockstep cell one frame at a time: each call sends one command and returns the
/// frame that follows it (paired by the cell's clock, so an older frame is never mistaken for it).
pub struct Lockstep<'a> {
    c: &'a Cell,
    last: u64,
}

impl<'a> Lockstep<'a> {
    /// Starts at the frame after the current one.
    pub fn new(c: &'a Cell) -> (Self, cell_client::Frame) {
        let f = c.next_frame_after(tick(c), T).unwrap();
        (
            Self {
                c,
                last: f.meta.stamp_ns,
            },
            f,
        )
    }

    pub fn twist(&mut self, t: cell_protocol::Twist) -> cell_client::Frame {
        self.c.twist(&t).unwrap();
        self.next()
    }

    /// A frame without a twist (a no-op command), e.g. to let the deadman act.
    pub fn idle(&mut self) -> cell_client::Frame {
        tick(self.c);
        self.next()
    }

    fn next(&mut self) -> cell_client::Frame {
        let f = self.c.next_frame_after(self.last, T).unwrap();
        self.last = f.meta.stamp_ns;
        f
    }
}
