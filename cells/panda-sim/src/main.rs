//! `panda-sim`: run the simulated cell, or render a picture of it.

use anyhow::Context;
use cell_config::ZenohMode;
use cell_protocol::{ClockMode, Endpoints};
use clap::{Parser, Subcommand, ValueEnum};
use panda_sim::node::{self, NodeOptions};
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

const DEFAULT_CELL: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../panda-blocks/cell.yaml");

#[derive(Parser)]
#[command(
    name = "panda-sim",
    version,
    about = "The simulated Panda cell, served over zenoh"
)]
struct Cli {
    /// The cell to simulate.
    #[arg(long, global = true, default_value = DEFAULT_CELL)]
    cell: PathBuf,
    #[command(subcommand)]
    command: Option<Command>,
    #[command(flatten)]
    serve: Serve,
}

#[derive(clap::Args)]
struct Serve {
    /// realtime: simulated time follows the wall clock; lockstep: wait for the controller.
    #[arg(long, value_enum, default_value = "realtime")]
    clock: Clock,
    /// zenoh mode; default from cell.yaml.
    #[arg(long, value_enum)]
    mode: Option<Mode>,
    /// Endpoints to listen on (replace cell.yaml's), e.g. tcp/127.0.0.1:7447.
    #[arg(long)]
    listen: Vec<String>,
    /// Endpoints to connect to (replace cell.yaml's), e.g. a router.
    #[arg(long)]
    connect: Vec<String>,
    /// Lockstep: how long to wait for the controller after each frame (default: cell.yaml's).
    #[arg(long)]
    lockstep_timeout_ms: Option<u64>,
}

#[derive(Clone, Copy, ValueEnum)]
enum Clock {
    Realtime,
    Lockstep,
}

#[derive(Clone, Copy, ValueEnum)]
enum Mode {
    Peer,
    Client,
}

#[derive(Subcommand)]
enum Command {
    /// Render one camera of the scene to a PNG, without zenoh (for looking at the cell).
    Render {
        #[arg(long, default_value = "overview")]
        camera: String,
        #[arg(long)]
        out: PathBuf,
        #[arg(long, default_value_t = 1280)]
        width: u32,
        #[arg(long, default_value_t = 960)]
        height: u32,
        /// Scatter the blocks with this seed (default: the scene's layout).
        #[arg(long)]
        seed: Option<u64>,
    },
    /// Measure physics and rendering speed.
    Bench {
        /// Simulated seconds per measurement.
        #[arg(long, default_value_t = 10.0)]
        seconds: f64,
    },
}

fn main() -> anyhow::Result<()> {
    tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env()
                .unwrap_or_else(|_| "info,zenoh=warn".into()),
        )
        .with_writer(std::io::stderr)
        .init();
    node::check_mujoco_version()?;
    let cli = Cli::parse();
    let cell = node::load_cell(&cli.cell)?;
    match cli.command {
        Some(Command::Render {
            camera,
            out,
            width,
            height,
            seed,
        }) => {
            let mut sim = panda_sim::sim::Sim::new(&cell)?;
            sim.reset(seed).map_err(|e| anyhow::anyhow!("{e}"))?;
            let png = sim
                .render_png(&camera, width, height)
                .map_err(|e| anyhow::anyhow!("{e}"))?;
            std::fs::write(&out, png).with_context(|| format!("writing {}", out.display()))?;
            println!("{}", out.display());
            Ok(())
        }
        Some(Command::Bench { seconds }) => panda_sim::bench::run(&cell, seconds),
        None => {
            let s = cli.serve;
            let mut endpoints = Endpoints::from(&cell.zenoh);
            if let Some(m) = s.mode {
                endpoints.mode = match m {
                    Mode::Peer => ZenohMode::Peer,
                    Mode::Client => ZenohMode::Client,
                };
            }
            if !s.listen.is_empty() {
                endpoints.listen = s.listen;
            }
            if !s.connect.is_empty() {
                endpoints.connect = s.connect;
            }
            let clock = match s.clock {
                Clock::Realtime => ClockMode::Realtime,
                Clock::Lockstep => ClockMode::Lockstep,
            };
            let timeout = s
                .lockstep_timeout_ms
                .unwrap_or_else(|| cell.sim.as_ref().map_or(100, |s| s.lockstep_timeout_ms));
            let shutdown = Arc::new(AtomicBool::new(false));
            let flag = shutdown.clone();
            ctrlc::set_handler(move || flag.store(true, Ordering::Relaxed))
                .context("installing the Ctrl-C handler")?;
            node::run(
                cell,
                NodeOptions {
                    endpoints,
                    clock,
                    lockstep_timeout: Duration::from_millis(timeout),
                },
                shutdown,
            )
        }
    }
}
