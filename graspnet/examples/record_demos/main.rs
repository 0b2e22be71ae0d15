//! Records one demonstration per block from a running simulated cell, the way the teach skill
//! does with a scripted operator: go to the block's grasp pose (from the simulator's ground
//! truth), close on it, open, rise straight up to the hover height, take one wrist frame.
//! With `--scenes`, then also held-out scenes for the vision plugins' tests (scenes.rs).
//!
//!     cargo xtask fixtures        (starts panda-sim in lockstep and runs this)
//!     cargo run -p graspnet --example record_demos -- --connect tcp/127.0.0.1:7447 --out demos \
//!         [--scenes host/plugin-runtime/tests/fixtures/scenes]

mod scenes;

use anyhow::Context;
use cell_client::Cell;
use cell_client::Frame;
use cell_config::{CellConfig, ZenohMode};
use cell_protocol::{Endpoints, GripperAction, GripperDone, Pose};
use graspnet::demo::{CameraIntrinsics, DEMO_VERSION, DemoRecord, save};
use std::path::PathBuf;
use std::time::Duration;

const T: Duration = Duration::from_secs(30);

fn angle_gap(a: f64, b: f64) -> f64 {
    (a - b + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI
}

fn main() -> anyhow::Result<()> {
    let mut args = std::env::args().skip(1);
    let (mut connect, mut out, mut seed, mut scenes) = (None, PathBuf::from("demos"), None, None);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--connect" => connect = args.next(),
            "--out" => out = PathBuf::from(args.next().context("--out needs a folder")?),
            "--seed" => seed = Some(args.next().context("--seed needs a number")?.parse()?),
            "--scenes" => scenes = Some(PathBuf::from(args.next().context("--scenes needs a folder")?)),
            other => anyhow::bail!("unknown argument {other}"),
        }
    }
    let cell = CellConfig::load(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../cells/panda-blocks/cell.yaml"
    ))?;
    let endpoints = Endpoints {
        mode: ZenohMode::Peer,
        listen: vec![],
        connect: vec![connect.context("--connect tcp/HOST:PORT")?],
        multicast_scouting: false,
    };
    let c = Cell::connect(&cell, &endpoints)?;
    c.wait_alive(T)?;
    let k = &cell.camera;
    let camera = CameraIntrinsics {
        width: k.width,
        height: k.height,
        fx: k.fx,
        fy: k.fy,
        cx: k.cx,
        cy: k.cy,
    };
    for block in &cell.blocks {
        let (x, y, yaw, grasp, closed, frame) = teach(&c, &cell, block, seed)?;
        let record = DemoRecord {
            v: DEMO_VERSION,
            object: block.name.clone(),
            cell: cell.id.clone(),
            recorded_at: format!("simulated (cell time {:.3} s)", frame.meta.stamp_ns as f64 * 1e-9),
            frame: "frame.png".into(),
            camera: camera.clone(),
            grasp_pose: grasp.0,
            hover_pose: frame.meta.ee_pose.0,
            grasp_width: closed.holding.then_some(closed.width),
            object_truth: None,
        };
        save(&out.join(&block.name), &record, &frame.to_image())?;
        println!(
            "{}: taught at [{x:.3}, {y:.3}], yaw {:.1} deg, grasp width {:.1} mm",
            block.name,
            yaw.to_degrees(),
            closed.width * 1e3
        );
    }
    if let Some(dir) = scenes {
        for name in scenes::OBJECTS {
            let block = cell.blocks.iter().find(|b| b.name == name).context("block")?;
            // Taught again from the same reset: the block ends where the demonstration left
            // it (closing the fingers nudges it), which the scenes are measured from.
            let (.., frame) = teach(&c, &cell, block, seed)?;
            let demo = image::open(out.join(name).join("frame.png"))?.to_rgb8();
            anyhow::ensure!(
                demo == frame.to_image(),
                "teaching {name} again gave another frame than its demonstration"
            );
            scenes::record(&c, &cell, block, Pose(frame.meta.ee_pose.0), &dir.join(name))?;
        }
    }
    Ok(())
}

/// The scripted operator's demonstration of `block` from a fresh reset: where the block was,
/// the gripper's turn, the grasp pose, how the fingers closed, and the frame from the hover.
fn teach(
    c: &Cell,
    cell: &CellConfig,
    block: &cell_config::Block,
    seed: Option<u64>,
) -> anyhow::Result<(f64, f64, f64, Pose, GripperDone, Frame)> {
    let truth = c.sim_reset(seed, T)?;
    let obj = truth
        .objects
        .iter()
        .find(|o| o.id == block.id)
        .context("block in truth")?;
    let [x, y, _] = obj.pose.xyz();
    // A parallel gripper turned 180 degrees makes the same grasp: take the turn nearer the
    // gripper's current one (a straight-line move turns the short way, and joint 7 has
    // limits).
    let now = c.fresh_state(T)?.ee_pose.yaw();
    let want = (obj.yaw_deg + block.grasp_yaw_deg).to_radians();
    let yaw = [want, want + std::f64::consts::PI, want - std::f64::consts::PI]
        .into_iter()
        .min_by(|a, b| angle_gap(*a, now).abs().total_cmp(&angle_gap(*b, now).abs()))
        .expect("three candidates");
    let grasp = Pose::top_down(
        [x, y, cell.table.height + (obj.top_z / 2.0 - 0.005).max(0.006)],
        yaw,
    );
    let hover = Pose::top_down([x, y, cell.table.height + cell.hover_height], yaw);
    c.gripper(GripperAction::Open, None, None, T)?;
    c.move_to(hover, None, T)?;
    c.move_to(grasp, Some(0.1), T)?;
    let closed = c.gripper(GripperAction::Close, None, None, T)?;
    c.gripper(GripperAction::Open, None, None, T)?;
    let up = c.move_to(hover, Some(0.1), T)?;
    let frame = c.next_frame_after(up.stamp_ns, T)?;
    Ok((x, y, yaw, grasp, closed, frame))
}
