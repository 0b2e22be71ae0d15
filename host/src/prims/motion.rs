//! Moves and the gripper: straight lines in the base frame, the tool pointing down.

use crate::ctx::{Ctx, T};
use crate::value::{Args, Value, record};
use cell_client::CellError;
use cell_protocol::{ErrorCode, GripperAction, Pose};
use std::f64::consts::FRAC_PI_2;

fn go(ctx: &Ctx, pose: Pose, speed: Option<f64>) -> anyhow::Result<()> {
    Ok(move_logged(ctx, pose, speed)?)
}

/// One move, its arrival in the report; the cell's own error kept for the caller to read.
fn move_logged(ctx: &Ctx, pose: Pose, speed: Option<f64>) -> Result<(), CellError> {
    let done = ctx.cell.move_to(pose, speed, T)?;
    ctx.report.log(format!(
        "  reached {} in {:.2} s",
        Value::Pose(done.pose),
        done.duration_s
    ));
    Ok(())
}

/// Goes to `pose`, or where the cell refuses it as out of reach before moving, turns half a
/// revolution where the tool is and goes to the same place at that turn (two parallel fingers
/// grasp the same either way round): at the near corner of the layout area a descent at yaw
/// -90 needs joint 7 past its range, at +90 not. Returns the pose it went to: `pose` itself,
/// or the one half a revolution round.
pub(super) fn go_either_way(ctx: &Ctx, pose: Pose, speed: Option<f64>) -> anyhow::Result<Pose> {
    let refused = match move_logged(ctx, pose, speed) {
        Ok(()) => return Ok(pose),
        Err(e) => match e.refusal() {
            Some(r) if r.code == ErrorCode::Unreachable => r.message.clone(),
            _ => return Err(e.into()),
        },
    };
    let yaw = super::wrist::half_turned(pose.yaw());
    ctx.report.log(format!(
        "  the cell cannot reach {} ({refused}): the gripper turns half a revolution, to {:.1} deg",
        Value::Pose(pose),
        yaw.to_degrees()
    ));
    let [x, y, z] = here(ctx)?.xyz();
    go(ctx, Pose::top_down([x, y, z], yaw), None)?;
    let turned = Pose::top_down(pose.xyz(), yaw);
    go(ctx, turned, speed)?;
    Ok(turned)
}

fn here(ctx: &Ctx) -> anyhow::Result<Pose> {
    Ok(ctx.state_now()?.ee_pose)
}

pub fn move_to(ctx: &mut Ctx, args: &Args) -> anyhow::Result<Option<Value>> {
    go(ctx, args.pose("pose"), args.opt_num("speed"))?;
    Ok(None)
}

pub fn move_by(ctx: &mut Ctx, args: &Args) -> anyhow::Result<Option<Value>> {
    let p = here(ctx)?;
    let [x, y, z] = p.xyz();
    let to = Pose::top_down(
        [x + args.num("dx"), y + args.num("dy"), z + args.num("dz")],
        p.yaw() + args.num("dyaw_deg").to_radians(),
    );
    go(ctx, to, args.opt_num("speed"))?;
    Ok(None)
}

/// Straight down (or up) to `height` above the table, keeping x and y, the last 5 cm slowly.
/// Two parallel fingers
/// grasp the same either way round, so a tool turned more than 90 degrees from the home turn
/// (a block taught at yaw 180, then turned further by the servo) first turns half a revolution
/// where it is: near the end of the wrist's range the arm cannot follow a straight descent.
pub fn descend(ctx: &mut Ctx, args: &Args) -> anyhow::Result<Option<Value>> {
    let p = here(ctx)?;
    let [x, y, z0] = p.xyz();
    let mut yaw = p.yaw();
    if yaw.abs() > FRAC_PI_2 {
        yaw = super::wrist::half_turned(yaw);
        ctx.report.log(format!(
            "  the gripper turns half a revolution first (to {:.1} deg), to keep the wrist in its range",
            yaw.to_degrees()
        ));
        go(ctx, Pose::top_down([x, y, z0], yaw), None)?;
    }
    let z = ctx.config.table.height + args.num("height");
    // Slow only where the fingers pass the object's top: the last SLOW_M, at 0.1 m/s. Above
    // it, free space at the cell's collaborative speed (the whole way slow took 6.3 s of the
    // operator's 30 s wait, docs/benchmarks.md).
    let near = z + SLOW_M;
    if z0 > near + 0.01 {
        yaw = go_either_way(ctx, Pose::top_down([x, y, near], yaw), None)?.yaw();
    }
    go_either_way(ctx, Pose::top_down([x, y, z], yaw), Some(0.1))?;
    Ok(None)
}

/// The stretch above the grasp height a descent goes slowly: above the tallest block's top
/// (40 mm, grasped at half its height) with 25 mm to spare.
const SLOW_M: f64 = 0.05;

pub fn lift(ctx: &mut Ctx, args: &Args) -> anyhow::Result<Option<Value>> {
    let p = here(ctx)?;
    let [x, y, z] = p.xyz();
    go(
        ctx,
        Pose::top_down([x, y, z + args.num("by")], p.yaw()),
        Some(0.1),
    )?;
    Ok(None)
}

pub fn gripper(ctx: &mut Ctx, args: &Args) -> anyhow::Result<Option<Value>> {
    let action = match args.str("action") {
        "open" => GripperAction::Open,
        _ => GripperAction::Close,
    };
    if action == GripperAction::Close && ctx.config.sim.is_some() {
        // Where everything was as the fingers began to close, for the evaluation (a closing
        // gripper squares a block up, so the truth after it says little about the aim).
        if let Ok(truth) = ctx.cell.sim_truth(T) {
            ctx.report.json("truth-at-close.json", &truth);
        }
    }
    let width = (action == GripperAction::Open)
        .then(|| args.opt_num("width"))
        .flatten();
    let done = ctx.cell.gripper(action, args.opt_num("force"), width, T)?;
    ctx.report.log(format!(
        "  gripper at {:.1} mm{}",
        done.width * 1e3,
        if done.holding { ", holding" } else { "" }
    ));
    Ok(Some(record([
        ("width", Value::Num(done.width)),
        ("holding", Value::Bool(done.holding)),
    ])))
}
