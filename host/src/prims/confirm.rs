//! Is it the taught object? Before the descent, what lies under the camera must have the
//! object's outline and colour as its demonstration shows them (graspnet::outline): a servo
//! that aligned on a look-alike stops there, before anything is grasped. After the grasp the
//! in-palm camera sees only the held object's face, a few centimetres off: its colour, and
//! the fingers' width against the demonstration's, must match.

use crate::ctx::{Ctx, T};
use crate::value::{Args, Value, record};
use anyhow::Context;
use graspnet::demo::Demo;
use graspnet::frame::Frame;
use graspnet::outline::Likeness;

/// Outlines that overlap less than this (intersection over union) are other shapes. On the
/// fixture demonstrations (`cargo run --example outline_pairs`): each block against its own
/// frame turned 7 degrees and shifted 5 px, 0.94-0.99; against the closest other block at the
/// best turn, 0.58-0.91: the red cuboid against the red cube 0.68, the blue pair 0.90-0.91
/// (a cylinder inscribed in a hexagon), which this does not tell apart.
pub const OUTLINE_MIN: f32 = 0.8;
/// Chromaticity distances above this are other colours: on the fixtures, each block against
/// itself at most 0.004, against any block of another colour at least 0.235 (the teal
/// pentagon against the blue hexagon); the two red and the two blue blocks 0.001-0.007.
pub const COLOUR_MAX: f32 = 0.05;
/// The segment under the camera may lie this far from where the demonstration's lies (px):
/// the servo calls a view aligned within 6 px, and a segment's edge pixels come and go.
pub const OFFSET_MAX_PX: f32 = 12.0;
/// The fingers may close this much wider or narrower than they did on the demonstration.
pub const WIDTH_TOL_M: f64 = 0.004;
/// How far the aligned view may still be turned from the demonstration, degrees (the servo
/// calls a view aligned within a rotation step of 10 degrees), and the half turn the wrist
/// may have made (super::wrist).
const SLACK_DEG: f32 = 12.0;

pub(super) fn frame_now(ctx: &Ctx) -> anyhow::Result<Frame> {
    Ok(Frame::from_rgb8(&ctx.frame_now(T)?.to_image()))
}

pub(super) fn demo(ctx: &Ctx, object: &str) -> anyhow::Result<Demo> {
    Demo::load(&ctx.demo_dir(object)).with_context(|| format!("{object} has not been taught"))
}

/// The segment at the view's centre against the demonstration's, at the turn of the two
/// that grasp the same where it fits best.
pub(super) fn likeness(demo: &Demo, view: &Frame) -> Option<Likeness> {
    [0.0, 180.0]
        .into_iter()
        .filter_map(|turn| graspnet::outline::compare(&demo.frame, view, view.centre(), turn, SLACK_DEG))
        .max_by(|a, b| a.iou.total_cmp(&b.iou))
}

/// The same at any turn of the view: where the servo turned the wrist to a view the network
/// wrongly preferred (a cross turned 45 degrees is an X, which one training's map scored 0.6
/// unturned), the outline still says how the object lies.
///
/// Every sixth degree round, then the best of them to the nearest two.
pub(super) fn likeness_any_turn(demo: &Demo, view: &Frame) -> Option<Likeness> {
    let at =
        |turn: f32, slack: f32| graspnet::outline::compare(&demo.frame, view, view.centre(), turn, slack);
    let coarse = (-30..30)
        .filter_map(|k| at(k as f32 * ANY_TURN_STEP_DEG, 0.0))
        .max_by(|a, b| a.iou.total_cmp(&b.iou))?;
    at(coarse.turn_deg, ANY_TURN_STEP_DEG)
}

/// The coarse turns' spacing: one of them lies within 3 degrees of any turn, and the fine
/// pass looks 6 degrees either side of the best.
const ANY_TURN_STEP_DEG: f32 = 6.0;

pub fn check_target(ctx: &mut Ctx, args: &Args) -> anyhow::Result<Option<Value>> {
    let object = args.str("object");
    let demo = demo(ctx, object)?;
    let view = frame_now(ctx)?;
    let best = likeness(&demo, &view);
    let path = ctx
        .report
        .save_frame(&format!("check-{object}"), &view.to_rgb8())?;
    let Some(l) = best else {
        anyhow::bail!(
            "nothing but table under the camera where the servo aligned on {object} (frame: {}); nothing was grasped",
            path.display()
        );
    };
    ctx.report.log(format!(
        "  under the camera: outline {:.2} like {object}'s (at least {OUTLINE_MIN}), {:.1} px from where it was taught (at most {OFFSET_MAX_PX}), colour {:.3} from it (at most {COLOUR_MAX})",
        l.iou, l.offset_px, l.colour_distance
    ));
    anyhow::ensure!(
        l.iou >= OUTLINE_MIN && l.colour_distance <= COLOUR_MAX,
        "what lies under the camera is not {object}: its outline matches {:.2} (at least {OUTLINE_MIN} needed) and its colour is {:.3} off (at most {COLOUR_MAX}); the servo aligned on something else (a look-alike?), nothing was grasped (frame: {})",
        l.iou,
        l.colour_distance,
        path.display()
    );
    anyhow::ensure!(
        l.offset_px <= OFFSET_MAX_PX,
        "{object} lies {:.1} px from where the grasp was taught (at most {OFFSET_MAX_PX}): the servo aligned beside it (on a part of it?), nothing was grasped (frame: {})",
        l.offset_px,
        path.display()
    );
    Ok(Some(record([
        ("outline", Value::Num(l.iou as f64)),
        ("offset_px", Value::Num(l.offset_px as f64)),
        ("colour_distance", Value::Num(l.colour_distance as f64)),
    ])))
}

pub fn check_holding(ctx: &mut Ctx, args: &Args) -> anyhow::Result<Option<Value>> {
    let s = ctx.state_now()?;
    anyhow::ensure!(
        s.holding,
        "not holding anything (the fingers are {:.1} mm apart)",
        s.gripper_width * 1e3
    );
    let Some(object) = args.opt_str("object") else {
        return Ok(Some(record([("width", Value::Num(s.gripper_width))])));
    };
    let demo = demo(ctx, object)?;
    if let Some(taught) = demo.record.grasp_width {
        anyhow::ensure!(
            (s.gripper_width - taught).abs() <= WIDTH_TOL_M,
            "holding something {:.1} mm wide where {object} was {:.1} mm (at most {:.0} mm apart): not {object}",
            s.gripper_width * 1e3,
            taught * 1e3,
            WIDTH_TOL_M * 1e3
        );
    }
    let view = frame_now(ctx)?;
    let held = graspnet::outline::centre_colour(&view);
    let taught = graspnet::likeness::object_chroma(&demo.frame);
    let off = (held[0] - taught[0]).hypot(held[1] - taught[1]);
    ctx.report.log(format!(
        "  holding {:.1} mm wide; what fills the camera is {off:.3} from {object}'s colour (at most {COLOUR_MAX})",
        s.gripper_width * 1e3
    ));
    if off > COLOUR_MAX {
        let name = format!("held-{object}");
        let path = ctx
            .report
            .save_frame(&name, &view.to_rgb8())
            .unwrap_or_else(|_| ctx.report.frame_path(&name));
        anyhow::bail!(
            "holding something of another colour than {object} ({off:.3} off, at most {COLOUR_MAX}; frame: {})",
            path.display()
        );
    }
    Ok(Some(record([
        ("width", Value::Num(s.gripper_width)),
        ("colour_distance", Value::Num(off as f64)),
    ])))
}
