//! The wrist's range. Two parallel fingers grasp the same either way round, so a tool that
//! would turn far past the home turn turns half a revolution instead. A block taught at yaw
//! +-90 (the purple L, whose grasp is across it) and then turned 35 degrees further asks the
//! servo for a turn of 125 degrees, and joint 7 stops at about 118. After the half turn the
//! servo shows the plugin every frame turned half a revolution, so that it sees the scene as
//! it did before; its offsets are negated back into the camera's image.

use std::f64::consts::PI;

/// How far from the home turn (yaw 0) the servo turns the tool before it turns half a
/// revolution: a little past the +-90 at which blocks are taught, so that a block taught there
/// and not turned further does not set it off.
pub const REACH_RAD: f64 = 95.0 * PI / 180.0;

/// The same grasp half a revolution round, nearer the home turn.
pub fn half_turned(yaw: f64) -> f64 {
    yaw - PI.copysign(yaw)
}

/// True when the tool is past the reach and the plugin asks it to turn further away.
pub fn needs_half_turn(tool_yaw: f64, turn_deg: f32) -> bool {
    tool_yaw.abs() > REACH_RAD && tool_yaw * turn_deg as f64 > 0.0
}

/// An RGB8 image turned half a revolution about its centre: the pixels in reverse order.
pub fn turned_frame(rgb: &[u8]) -> Vec<u8> {
    rgb.chunks_exact(3).rev().flatten().copied().collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_a_turn_further_past_the_reach_sets_it_off() {
        let deg = |d: f64| d.to_radians();
        assert!(
            !needs_half_turn(deg(-90.0), -10.0),
            "taught at -90, not past the reach"
        );
        assert!(needs_half_turn(deg(-100.0), -10.0));
        assert!(!needs_half_turn(deg(-100.0), 10.0), "turning back towards home");
        assert!(needs_half_turn(deg(120.0), 5.0));
        assert!(!needs_half_turn(deg(30.0), 40.0));
    }

    #[test]
    fn half_a_revolution_goes_towards_home() {
        let h = half_turned((-100.0f64).to_radians()).to_degrees();
        assert!((h - 80.0).abs() < 1e-9, "{h}");
        let h = half_turned(100.0f64.to_radians()).to_degrees();
        assert!((h + 80.0).abs() < 1e-9, "{h}");
    }

    #[test]
    fn a_turned_frame_is_the_image_upside_down_and_mirrored() {
        // 3 x 2 pixels, each pixel's bytes (i, i, i).
        let rgb: Vec<u8> = (0..6u8).flat_map(|i| [i, i, i]).collect();
        let t = turned_frame(&rgb);
        let px: Vec<u8> = t.chunks_exact(3).map(|p| p[0]).collect();
        assert_eq!(px, [5, 4, 3, 2, 1, 0]);
        assert_eq!(turned_frame(&t), rgb);
    }
}
