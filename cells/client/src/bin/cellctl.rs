//! `cellctl`: talk to a cell from a terminal, over the cell protocol.
//!
//!     cellctl status                          the robot's state
//!     cellctl frame --out wrist.png           save the next wrist frame
//!     cellctl move 0.5 0.1 0.3 --yaw-deg 30   move the tool (straight down)
//!     cellctl gripper close --force 20
//!     cellctl look-at red_cube --out runs/demo   (simulator) hover over a block, save pictures
//!     cellctl router --listen tcp/0.0.0.0:7447   run a zenoh router for host and cell

use anyhow::{Context, bail};
use cell_client::Cell;
use cell_config::{CellConfig, ZenohMode};
use cell_protocol::{Endpoints, GripperAction, Pose};
use clap::{Parser, Subcommand, ValueEnum};
use std::path::PathBuf;
use std::time::Duration;
use zenoh::Wait;

const DEFAULT_CELL: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../panda-blocks/cell.yaml");
const T: Duration = Duration::from_secs(10);

#[derive(Parser)]
#[command(
    name = "cellctl",
    version,
    about = "Talk to a robot cell over the zenoh cell protocol"
)]
struct Cli {
    #[arg(long, global = true, default_value = DEFAULT_CELL)]
    cell: PathBuf,
    /// Where the cell is (default: cell.yaml's listen endpoints).
    #[arg(long, global = true)]
    connect: Vec<String>,
    /// Reach the cell through a router (client mode) instead of directly (peer mode).
    #[arg(long, global = true)]
    via_router: bool,
    #[command(subcommand)]
    command: Command,
}

#[derive(Clone, Copy, ValueEnum)]
enum Grip {
    Open,
    Close,
}

#[derive(Subcommand)]
enum Command {
    /// Print the robot's state.
    Status,
    /// Save the next wrist-camera frame as a PNG.
    Frame {
        #[arg(long)]
        out: PathBuf,
    },
    /// Move the tool, pointing straight down, to x y z (m, base frame).
    #[command(allow_negative_numbers = true)]
    Move {
        x: f64,
        y: f64,
        z: f64,
        #[arg(long, default_value_t = 0.0)]
        yaw_deg: f64,
        #[arg(long)]
        speed: Option<f64>,
    },
    /// Move to a named pose of cell.yaml.
    Pose { name: String },
    Gripper {
        action: Grip,
        #[arg(long)]
        force: Option<f64>,
        #[arg(long)]
        width: Option<f64>,
    },
    /// Clear a fault.
    Recover,
    /// (simulator) Ground truth: object poses and where they appear in the wrist image.
    Truth,
    /// (simulator) Reset: arm home, blocks in the default layout or scattered by --seed.
    Reset {
        #[arg(long)]
        seed: Option<u64>,
    },
    /// (simulator) Render a scene camera (overview, top, wrist) to a PNG.
    Render {
        #[arg(long, default_value = "overview")]
        camera: String,
        #[arg(long)]
        out: PathBuf,
    },
    /// (simulator) Hover over a block at the hover height and save the wrist frame and an
    /// overview render.
    LookAt {
        block: String,
        #[arg(long, default_value = "runs/demo")]
        out: PathBuf,
    },
    /// Act as a minimal controller for a while (a zero twist per frame) and report the frame
    /// rate and simulated time per wall second; with a lockstep cell this is its top speed.
    Pace {
        #[arg(long, default_value_t = 10.0)]
        seconds: f64,
    },
    /// Run a zenoh router that host and cell connect to as clients.
    Router {
        #[arg(long)]
        listen: Vec<String>,
    },
}

fn main() -> anyhow::Result<()> {
    tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env().unwrap_or_else(|_| "warn,zenoh=off".into()),
        )
        .with_writer(std::io::stderr)
        .init();
    let cli = Cli::parse();
    let cell = CellConfig::load(&cli.cell)?;
    if let Command::Router { listen } = &cli.command {
        return router(listen);
    }
    let endpoints = Endpoints {
        mode: if cli.via_router {
            ZenohMode::Client
        } else {
            ZenohMode::Peer
        },
        listen: vec![],
        connect: if cli.connect.is_empty() {
            cell.zenoh.listen.clone()
        } else {
            cli.connect.clone()
        },
        multicast_scouting: cell.zenoh.multicast_scouting,
    };
    let c = Cell::connect(&cell, &endpoints)?;
    c.wait_alive(T)
        .with_context(|| format!("no cell {} at {:?}", cell.id, endpoints.connect))?;
    match cli.command {
        Command::Status => println!("{}", serde_json::to_string_pretty(&c.state(T)?)?),
        Command::Frame { out } => {
            c.next_frame(T)?.save_png(&out)?;
            println!("{}", out.display());
        }
        Command::Move {
            x,
            y,
            z,
            yaw_deg,
            speed,
        } => {
            let done = c.move_to(
                Pose::top_down([x, y, z], yaw_deg.to_radians()),
                speed,
                Duration::from_secs(60),
            )?;
            println!("{}", serde_json::to_string(&done)?);
        }
        Command::Pose { name } => {
            let Some(p) = cell.poses.get(&name) else {
                bail!(
                    "cell.yaml has no pose {name:?}; poses: {:?}",
                    cell.poses.keys().collect::<Vec<_>>()
                );
            };
            let done = c.move_to(
                Pose::top_down(p.xyz, p.yaw_deg.to_radians()),
                None,
                Duration::from_secs(60),
            )?;
            println!("{}", serde_json::to_string(&done)?);
        }
        Command::Gripper { action, force, width } => {
            let action = match action {
                Grip::Open => GripperAction::Open,
                Grip::Close => GripperAction::Close,
            };
            println!("{}", serde_json::to_string(&c.gripper(action, force, width, T)?)?);
        }
        Command::Recover => c.recover(T)?,
        Command::Truth => println!("{}", serde_json::to_string_pretty(&c.sim_truth(T)?)?),
        Command::Reset { seed } => {
            c.sim_reset(seed, T)?;
        }
        Command::Render { camera, out } => {
            std::fs::write(&out, c.sim_render(&camera, Some(1280), Some(960), T)?)?;
            println!("{}", out.display());
        }
        Command::LookAt { block, out } => look_at(&c, &cell, &block, &out)?,
        Command::Pace { seconds } => pace(&c, seconds)?,
        Command::Router { .. } => unreachable!(),
    }
    Ok(())
}

/// The demo's job: find the block by ground truth, hover over it, take pictures.
fn look_at(c: &Cell, cell: &CellConfig, block: &str, out: &std::path::Path) -> anyhow::Result<()> {
    let truth = c.sim_truth(T)?;
    let Some(obj) = truth.objects.iter().find(|o| o.name == block || o.id == block) else {
        let names: Vec<&str> = truth.objects.iter().map(|o| o.name.as_str()).collect();
        bail!("no block {block:?}; blocks: {}", names.join(", "));
    };
    let [x, y, _] = obj.pose.xyz();
    let z = cell.table.height + cell.hover_height;
    c.gripper(GripperAction::Open, None, None, T)?;
    let done = c.move_to(
        Pose::top_down([x, y, z], obj.yaw_deg.to_radians()),
        None,
        Duration::from_secs(60),
    )?;
    std::fs::create_dir_all(out)?;
    c.skip_frames();
    let _ = c.next_frame(T)?;
    let frame = c.next_frame(T)?;
    let wrist = out.join("wrist.png");
    frame.save_png(&wrist)?;
    let overview = out.join("overview.png");
    std::fs::write(&overview, c.sim_render("overview", Some(1280), Some(960), T)?)?;
    let seen = c.sim_truth(T)?;
    let px = seen
        .objects
        .iter()
        .find(|o| o.id == obj.id)
        .map(|o| o.image.pixel)
        .unwrap_or_default();
    println!(
        "hovering over {} ({}) at [{x:.3}, {y:.3}, {z:.3}] after {:.2} s",
        obj.name, obj.id, done.duration_s
    );
    println!(
        "its top centre is at pixel [{:.1}, {:.1}] of the {}x{} wrist frame",
        px[0], px[1], frame.meta.width, frame.meta.height
    );
    println!("wrist frame:     {}", wrist.display());
    println!("overview render: {}", overview.display());
    Ok(())
}

fn pace(c: &Cell, seconds: f64) -> anyhow::Result<()> {
    // Subscribed throughout: a frame-by-frame rate, not one subscription a frame.
    let _camera = c.watch_camera()?;
    let first = c.next_frame(T)?;
    let start = std::time::Instant::now();
    let mut last = first.meta.clone();
    let mut frames = 0u64;
    while start.elapsed().as_secs_f64() < seconds {
        c.twist(&cell_protocol::Twist::zero())?;
        last = c.next_frame_after(last.stamp_ns, T)?.meta;
        frames += 1;
    }
    let wall = start.elapsed().as_secs_f64();
    let sim = (last.stamp_ns - first.meta.stamp_ns) as f64 * 1e-9;
    println!(
        "{frames} frames in {wall:.1} s wall: {:.1} frames/s, {:.2} s simulated per wall second",
        frames as f64 / wall,
        sim / wall
    );
    Ok(())
}

fn router(listen: &[String]) -> anyhow::Result<()> {
    let endpoints = Endpoints {
        mode: ZenohMode::Router,
        listen: listen.to_vec(),
        connect: vec![],
        multicast_scouting: false,
    };
    let config = cell_protocol::zenoh_config(&endpoints).map_err(|e| anyhow::anyhow!("{e}"))?;
    let _session = zenoh::open(config).wait().map_err(|e| anyhow::anyhow!("{e}"))?;
    println!("cellctl router: ready on {listen:?}");
    loop {
        std::thread::park();
    }
}
