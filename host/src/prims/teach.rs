//! Teaching: guiding the gripper to an object, recording the demonstration, reading it back.

use super::motion::go_either_way;
use crate::ctx::{Ctx, T};
use crate::value::{Args, Value, record};
use anyhow::Context;
use cell_protocol::{ClockRequest, GripperAction, Pose};
use graspnet::demo::{CameraIntrinsics, DEMO_VERSION, Demo, DemoRecord, ObjectPlace};
use std::f64::consts::PI;
use std::time::SystemTime;

fn angle_gap(a: f64, b: f64) -> f64 {
    (a - b + PI).rem_euclid(2.0 * PI) - PI
}

pub fn guide(ctx: &mut Ctx, args: &Args) -> anyhow::Result<Option<Value>> {
    let object = args.str("object");
    let grasp = match args.str("by") {
        "sim_operator" => sim_operator(ctx, object)?,
        _ => crate::pendant::guide(ctx, object)?,
    };
    Ok(Some(record([("grasp_pose", Value::Pose(grasp))])))
}

/// The simulator's scripted operator: from ground truth, over the block turned as a person
/// would grasp it (the block's `grasp_yaw_deg`), then down to the grasp height.
fn sim_operator(ctx: &mut Ctx, object: &str) -> anyhow::Result<Pose> {
    ctx.require_sim("the scripted operator (by: sim_operator)")?;
    let block = ctx.config.block(object).context("no such block")?.clone();
    let truth = ctx.cell.sim_truth(T)?;
    let obj = truth
        .objects
        .iter()
        .find(|o| o.id == block.id)
        .with_context(|| format!("the simulator reports no {}", block.id))?;
    anyhow::ensure!(!obj.parked, "{object} is parked off the table");
    let [x, y, _] = obj.pose.xyz();
    // A parallel gripper turned half a turn makes the same grasp: take the turn nearer home's,
    // where the wrist has room both ways for the servo's turns. (Nearer the tool's current
    // turn, as before, taught half the blocks at yaw 180 after one another, and the servo then
    // ran joint 7 into its limit turning towards a block turned further: the half cylinder,
    // centred, held at a 10-degree turn for 20 s.)
    let home = ctx
        .config
        .poses
        .get("home")
        .map_or(0.0, |h| h.yaw_deg.to_radians());
    let want = (obj.yaw_deg + block.grasp_yaw_deg).to_radians();
    let yaw = [want, want + PI, want - PI]
        .into_iter()
        .min_by(|a, b| angle_gap(*a, home).abs().total_cmp(&angle_gap(*b, home).abs()))
        .expect("three candidates");
    let table = ctx.config.table.height;
    let grasp = Pose::top_down([x, y, table + (obj.top_z / 2.0 - 0.005).max(0.006)], yaw);
    let hover = Pose::top_down([x, y, table + ctx.config.hover_height], yaw);
    // Nothing needs the camera on the way: no frames rendered for the moves.
    ctx.cell.sim_clock(ClockRequest::camera(false), T)?;
    // (Half a revolution round where the cell cannot reach it at that turn: motion.rs.)
    let moved = go_either_way(ctx, hover, None).and_then(|over| {
        let turned = if over == hover {
            grasp
        } else {
            Pose::top_down(grasp.xyz(), over.yaw())
        };
        go_either_way(ctx, turned, Some(0.1))
    });
    ctx.cell.sim_clock(ClockRequest::camera(true), T)?;
    let grasp = moved?;
    ctx.report.log(format!(
        "  the operator guided the gripper to {}",
        Value::Pose(grasp)
    ));
    Ok(grasp)
}

/// At the grasp pose: close (to learn the grasp width), open, rise straight up to the hover
/// height, take one frame, write demos/<object>/.
pub fn record_demo(ctx: &mut Ctx, args: &Args) -> anyhow::Result<Option<Value>> {
    let object = args.str("object");
    let grasp = args.pose("grasp_pose");
    let closed = ctx.cell.gripper(GripperAction::Close, None, None, T)?;
    let grasp_width = closed.holding.then_some(closed.width);
    // Only as wide as the pick opens (half the travel of a full opening): the pick's own
    // opening then has nothing left to do, and neither waits for the other.
    ctx.cell.gripper(
        GripperAction::Open,
        None,
        Some(open_width(grasp_width, ctx.config.gripper.max_width)),
        T,
    )?;
    let [x, y, _] = grasp.xyz();
    let hover = Pose::top_down(
        [x, y, ctx.config.table.height + ctx.config.hover_height],
        grasp.yaw(),
    );
    // Up in free space, away from the block: at the cell's collaborative speed (a third of the
    // time of the slow approach's 0.1 m/s; the frame is taken once the arm is still).
    let up = ctx.cell.move_to(hover, None, T)?;
    let frame = ctx.cell.frame_after_move(up.stamp_ns, T)?;
    let k = &ctx.config.camera;
    let record = DemoRecord {
        v: DEMO_VERSION,
        object: object.to_string(),
        cell: ctx.config.id.clone(),
        recorded_at: format!(
            "{} (cell time {:.3} s)",
            humantime::format_rfc3339_seconds(SystemTime::now()),
            frame.meta.stamp_ns as f64 * 1e-9
        ),
        frame: "frame.png".into(),
        camera: CameraIntrinsics {
            width: k.width,
            height: k.height,
            fx: k.fx,
            fy: k.fy,
            cx: k.cx,
            cy: k.cy,
        },
        grasp_pose: grasp.0,
        hover_pose: frame.meta.ee_pose.0,
        grasp_width,
        object_truth: object_truth(ctx, object),
    };
    let dir = ctx.demo_dir(object);
    graspnet::demo::save(&dir, &record, &frame.to_image())?;
    ctx.report
        .save_frame(&format!("demo-{object}"), &frame.to_image())?;
    if let Some(l) = ctx.report.live() {
        l.send(crate::live::Event::Taught {
            object: object.into(),
            frame: format!("frames/demo-{object}.png"),
        });
    }
    load_demo_at(ctx, object)
}

/// In a simulator, where the object lies now (after the fingers closed and opened on it).
fn object_truth(ctx: &Ctx, object: &str) -> Option<ObjectPlace> {
    ctx.config.sim.as_ref()?;
    let id = &ctx.config.block(object)?.id;
    let truth = ctx.cell.sim_truth(T).ok()?;
    let o = truth.objects.iter().find(|o| o.id == *id)?;
    let [x, y, _] = o.pose.xyz();
    Some(ObjectPlace {
        xy: [x, y],
        yaw_deg: o.yaw_deg,
    })
}

pub fn load_demo(ctx: &mut Ctx, args: &Args) -> anyhow::Result<Option<Value>> {
    load_demo_at(ctx, args.str("object"))
}

fn load_demo_at(ctx: &Ctx, object: &str) -> anyhow::Result<Option<Value>> {
    let dir = ctx.demo_dir(object);
    let demo = Demo::load(&dir).with_context(|| format!("{object} has not been taught"))?;
    let grasp = Pose(demo.record.grasp_pose);
    Ok(Some(record([
        ("dir", Value::Str(dir.display().to_string())),
        ("hover_pose", Value::Pose(Pose(demo.record.hover_pose))),
        ("grasp_pose", Value::Pose(grasp)),
        (
            "grasp_height",
            Value::Num(grasp.xyz()[2] - ctx.config.table.height),
        ),
        (
            "open_width",
            // A demonstration from before widths were recorded: fully open, as then.
            Value::Num(open_width(demo.record.grasp_width, ctx.config.gripper.max_width)),
        ),
    ])))
}

/// How much wider than the taught grasp the fingers open before a pick: 10 mm a side, room
/// for the servo's few millimetres and degrees. Fully open (80 mm), a finger reached 17 mm
/// past a 47 mm block on each side and came down on a block beside it.
const PRE_GRASP_MARGIN_M: f64 = 0.02;

/// How wide the fingers open before a pick of a block taught `grasp_width` wide (None: a
/// demonstration from before widths were recorded, or nothing between the fingers: fully).
fn open_width(grasp_width: Option<f64>, max_width: f64) -> f64 {
    grasp_width
        .map_or(f64::INFINITY, |w| w + PRE_GRASP_MARGIN_M)
        .min(max_width)
}
