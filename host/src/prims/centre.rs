//! The last pixels of an alignment from the object's outline rather than the network's map.
//! GraspNet's map of a block nearly as wide as its crop (the orange cross: 105 px of 128) can
//! peak on an arm instead of the middle, and the servo then calls a view 25-30 px beside the
//! grasp aligned (docs/evaluation.md). The segment under the camera against the
//! demonstration's says where the taught grasp point lies in the view
//! (graspnet::outline's `grasp_shift_px`); the tool moves over it, at the same height and
//! turn, and looks again. A block wider than the compared crop is cut off at its far side,
//! which pulls the measure short, so a few moves converge rather than one.
//!
//! The turn likewise: where the outline fits no turn near the wrist's (the servo turned to a
//! view the network wrongly preferred: the orange cross turned 45 degrees, an X, which one
//! training scored 0.6 unturned), it is fitted at every turn, and an outline that matches
//! there as well as `check_target` asks turns the wrist to it, on the way to the grasp point.

use super::confirm::{COLOUR_MAX, OUTLINE_MIN, demo, frame_now, likeness, likeness_any_turn};
use super::servo::image_to_table;
use crate::ctx::{Ctx, T};
use crate::value::{Args, Value, record};
use cell_protocol::Pose;

/// Within this of the grasp point (px) the view is centred: below what the servo calls
/// aligned (6 px), which is what the map's peak, not the grasp, was within.
const CENTRED_PX: f32 = 3.0;
/// Each move at least thirds the distance (graspnet's likeness test): from the 30 px of an
/// arm, two or three.
const MAX_MOVES: usize = 4;
/// A grasp point farther than this (px) is not where the servo aligned: that is
/// `check_target`'s to refuse, not this step's to chase.
const MAX_SHIFT_PX: f32 = 48.0;
/// The moves' speed, m/s: the approaches to a block go at this.
const SPEED: f64 = 0.1;

pub fn centre_on(ctx: &mut Ctx, args: &Args) -> anyhow::Result<Option<Value>> {
    let object = args.str("object");
    let demo = demo(ctx, object)?;
    let mut moves = 0;
    loop {
        let view = frame_now(ctx)?;
        let Some(l) = likeness(&demo, &view) else {
            ctx.report.log("  nothing but table at the centre: not moved");
            break;
        };
        let ee = ctx.state_now()?.ee_pose;
        if l.iou < OUTLINE_MIN
            && moves < MAX_MOVES
            && let Some(t) = likeness_any_turn(&demo, &view)
            && t.iou >= OUTLINE_MIN
            && t.colour_distance <= COLOUR_MAX
        {
            // The gripper grasps the same turned half a revolution: the shorter way round.
            let turn = (t.turn_deg + 90.0).rem_euclid(180.0) - 90.0;
            let [du, dv] = t.grasp_shift_px;
            let [x, y] = image_to_table(du as f64, dv as f64, &ee, &ctx.config);
            let yaw = ee.yaw() + (turn as f64).to_radians();
            ctx.cell
                .move_to(Pose::top_down([x, y, ee.xyz()[2]], yaw), Some(SPEED), T)?;
            moves += 1;
            ctx.report.log(format!(
                "  {object}'s outline fits {:.2} at the wrist's turn, {:.2} turned {turn:+.0} deg: turned there, its grasp point {:.1} px off",
                l.iou,
                t.iou,
                du.hypot(dv)
            ));
            continue;
        }
        let [du, dv] = l.grasp_shift_px;
        let off = du.hypot(dv);
        if off <= CENTRED_PX || moves == MAX_MOVES {
            ctx.report.log(format!(
                "  {object}'s grasp point {off:.1} px off the centre after {moves} moves"
            ));
            break;
        }
        if l.colour_distance > COLOUR_MAX || off > MAX_SHIFT_PX {
            ctx.report.log(format!(
                "  what lies at the centre ({:.3} from {object}'s colour, its grasp point {off:.1} px off) is not what to centre on: not moved",
                l.colour_distance
            ));
            break;
        }
        let [x, y] = image_to_table(du as f64, dv as f64, &ee, &ctx.config);
        let to = Pose::top_down([x, y, ee.xyz()[2]], ee.yaw());
        ctx.cell.move_to(to, Some(SPEED), T)?;
        moves += 1;
        ctx.report.log(format!(
            "  {object}'s grasp point was {off:.1} px off the centre (outline {:.2}): moved {:.1} mm",
            l.iou,
            1e3 * (x - ee.xyz()[0]).hypot(y - ee.xyz()[1])
        ));
    }
    Ok(Some(record([("moves", Value::Num(moves as f64))])))
}
