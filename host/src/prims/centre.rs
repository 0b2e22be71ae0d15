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
use graspnet::symmetry::{DEFAULT_THRESHOLD, Symmetry};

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
    // The angles at which the object looks as taught, if a turn is needed.
    let mut symmetry = None;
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
            let symmetry = symmetry.get_or_insert_with(|| Symmetry::detect(&demo.frame, DEFAULT_THRESHOLD).0);
            let turn = shortest_turn(t.turn_deg, symmetry);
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

/// The smallest turn of the wrist that shows the object as a turn of `turn_deg` does: the
/// gripper grasps the same turned half a revolution, and the object looks the same at its
/// symmetric angles. (The pink star looks alike every 72 degrees, and the best of its five
/// near-equal fits once turned the wrist 88 degrees from -22, past joint 7's range: the cell
/// refused the move, 3 of 102 development picks of one model.)
fn shortest_turn(turn_deg: f32, symmetry: &Symmetry) -> f32 {
    if symmetry.invariant {
        return 0.0;
    }
    symmetry
        .angles
        .iter()
        .map(|s| (turn_deg + s + 90.0).rem_euclid(180.0) - 90.0)
        .min_by(|a, b| a.abs().total_cmp(&b.abs()))
        .unwrap_or(turn_deg)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn symmetric_at(angles: &[f32]) -> Symmetry {
        Symmetry {
            angles: angles.to_vec(),
            ..Symmetry::none()
        }
    }

    #[test]
    fn a_turn_is_the_shortest_of_those_that_show_the_object_alike() {
        // No symmetry: the gripper's half revolution only.
        assert_eq!(shortest_turn(100.0, &Symmetry::none()), -80.0);
        assert_eq!(shortest_turn(-30.0, &Symmetry::none()), -30.0);
        // A five-pointed star: 88 degrees is 16 from the next point.
        let star = symmetric_at(&[0.0, 72.0, 144.0, -72.0, -144.0]);
        assert!((shortest_turn(88.0, &star) - 16.0).abs() < 1e-4);
        assert!((shortest_turn(-60.0, &star) - 12.0).abs() < 1e-4);
        // Round: no turn.
        let round = Symmetry {
            invariant: true,
            ..Symmetry::none()
        };
        assert_eq!(shortest_turn(37.0, &round), 0.0);
    }
}
