//! Cartesian twists move the tool as commanded, and the deadman stops it.

mod common;

use cell_protocol::{Pose, Twist};
use common::{Lockstep, Sim, T};

fn dist(a: &Pose, b: &Pose) -> [f64; 3] {
    let (a, b) = (a.xyz(), b.xyz());
    [b[0] - a[0], b[1] - a[1], b[2] - a[2]]
}

#[test]
fn a_5cm_per_s_twist_for_1s_moves_5cm_with_orientation_held() {
    let sim = Sim::start("lockstep");
    let c = sim.client();
    c.sim_reset(Some(3), T).unwrap();
    let (mut ls, _) = Lockstep::new(&c);
    for (vx, vy, vz) in [(0.05, 0.0, 0.0), (0.0, -0.05, 0.0), (0.0, 0.0, -0.05)] {
        let start = ls.idle().meta;
        // One second of frames with the twist, then a stop and time to come to rest.
        for _ in 0..sim.cell.camera.rate_hz as usize {
            ls.twist(Twist::new(vx, vy, vz, 0.0));
        }
        ls.twist(Twist::zero());
        for _ in 0..10 {
            ls.idle();
        }
        let end = ls.idle().meta;
        let d = dist(&start.ee_pose, &end.ee_pose);
        let along = d[0] * vx / 0.05 + d[1] * vy / 0.05 + d[2] * vz / 0.05;
        let across = (d.iter().map(|v| v * v).sum::<f64>() - along * along)
            .max(0.0)
            .sqrt();
        let turn = start
            .ee_pose
            .isometry()
            .rotation
            .angle_to(&end.ee_pose.isometry().rotation);
        println!(
            "twist ({vx}, {vy}, {vz}): moved {:.2} mm along, {:.2} mm across, turned {:.3} deg",
            along * 1e3,
            across * 1e3,
            turn.to_degrees()
        );
        assert!(
            (along - 0.05).abs() <= 0.005,
            "moved {:.2} mm instead of 50 mm",
            along * 1e3
        );
        assert!(across <= 0.002, "drifted {:.2} mm sideways", across * 1e3);
        assert!(
            turn < 0.005,
            "orientation changed by {:.3} deg",
            turn.to_degrees()
        );
    }
}

#[test]
fn yaw_rate_turns_the_tool_about_the_vertical() {
    let sim = Sim::start("lockstep");
    let c = sim.client();
    c.sim_reset(None, T).unwrap();
    let (mut ls, first) = Lockstep::new(&c);
    let start = first.meta.ee_pose;
    for _ in 0..30 {
        ls.twist(Twist::new(0.0, 0.0, 0.0, 0.5));
    }
    ls.twist(Twist::zero());
    for _ in 0..10 {
        ls.idle();
    }
    let end = ls.idle().meta.ee_pose;
    let turned = (end.yaw() - start.yaw()).to_degrees();
    let moved = dist(&start, &end).iter().map(|v| v * v).sum::<f64>().sqrt();
    println!(
        "turned {turned:.2} deg, moved {:.2} mm, tilt {:.3} deg",
        moved * 1e3,
        end.tilt().to_degrees()
    );
    assert!(
        (turned - 0.5f64.to_degrees()).abs() < 2.0,
        "turned {turned:.2} deg instead of 28.6"
    );
    assert!(moved < 0.002 && end.tilt() < 0.005);
}

#[test]
fn deadman_stops_the_arm_within_150ms_of_the_last_twist() {
    let sim = Sim::start("lockstep");
    let c = sim.client();
    c.sim_reset(None, T).unwrap();
    let states = c.record_states().unwrap();
    let (mut ls, mut frame) = Lockstep::new(&c);
    let mut last_twist_ns = 0;
    for _ in 0..15 {
        last_twist_ns = frame.meta.stamp_ns;
        frame = ls.twist(Twist::new(0.05, 0.0, 0.0, 0.0));
    }
    // No more twists: only no-op commands, so that lockstep keeps advancing.
    for _ in 0..15 {
        ls.idle();
    }
    std::thread::sleep(std::time::Duration::from_millis(300));
    let log = states.drain();
    let after: Vec<_> = log.iter().filter(|s| s.stamp_ns > last_twist_ns).collect();
    assert!(after.len() > 20, "too few state messages: {}", after.len());
    let speed = |a: &cell_protocol::State, b: &cell_protocol::State| {
        let d = dist(&a.ee_pose, &b.ee_pose);
        (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt() / ((b.stamp_ns - a.stamp_ns) as f64 * 1e-9)
    };
    let speeds: Vec<(u64, f64)> = after
        .windows(2)
        .map(|w| (w[0].stamp_ns, speed(w[0], w[1])))
        .collect();
    let first_still = (0..speeds.len())
        .find(|&i| speeds[i..].iter().all(|&(_, v)| v < 0.002))
        .expect("the arm stopped");
    let still_at = speeds[first_still].0;
    let stop_ms = (still_at - last_twist_ns) as f64 * 1e-6;
    let moving_at_80ms = speeds
        .iter()
        .find(|(t, _)| *t >= last_twist_ns + 80_000_000)
        .unwrap()
        .1;
    println!(
        "stopped {stop_ms:.0} ms after the last twist (speed at 80 ms: {:.1} mm/s)",
        moving_at_80ms * 1e3
    );
    assert!(
        stop_ms <= 150.0,
        "still moving {stop_ms:.0} ms after the last twist"
    );
    assert!(moving_at_80ms > 0.045, "the arm stopped before the deadman time");
}

#[test]
fn a_half_turn_that_fits_the_wrist_one_way_round_is_made_that_way() {
    // A parallel gripper taught at yaw 180 is picked from a home at yaw 0: one of the two ways
    // round takes the last joint past its limit, the other does not.
    let sim = Sim::start("lockstep");
    let c = sim.client();
    let z = sim.cell.table.height + sim.cell.hover_height;
    for yaw in [180.0f64, -180.0, 175.0, -175.0] {
        c.sim_reset(Some(1), T).unwrap();
        let target = Pose::top_down([0.42, 0.0, z], yaw.to_radians());
        let done = c
            .move_to(target, None, T)
            .unwrap_or_else(|e| panic!("yaw {yaw}: {e}"));
        let off = done
            .pose
            .isometry()
            .rotation
            .angle_to(&target.isometry().rotation)
            .to_degrees();
        let moved = dist(&done.pose, &target)
            .iter()
            .map(|v| v.abs())
            .fold(0.0, f64::max);
        println!("yaw {yaw}: reached within {off:.2} deg and {:.1} mm", moved * 1e3);
        assert!(off < 1.0, "yaw {yaw}: ended {off:.2} deg from the target");
        assert!(moved < 0.002, "yaw {yaw}: ended {moved} m from the target");
    }
}

#[test]
fn a_realtime_cell_that_lagged_keeps_to_the_wall_clock_again() {
    let sim = Sim::start("realtime");
    let c = sim.client();
    // A large render answered inside the loop holds the physics back well past the lag the
    // clock catches up on.
    let t0 = std::time::Instant::now();
    c.sim_render("overview", Some(1280), Some(960), T).unwrap();
    println!("render held the loop {:?}", t0.elapsed());
    let a = c.fresh_state(T).unwrap();
    let wall = std::time::Instant::now();
    std::thread::sleep(std::time::Duration::from_secs(3));
    let b = c.fresh_state(T).unwrap();
    let (sim_s, wall_s) = (
        (b.stamp_ns - a.stamp_ns) as f64 * 1e-9,
        wall.elapsed().as_secs_f64(),
    );
    println!("{sim_s:.3} s of cell time in {wall_s:.3} s");
    // At most the 0.1 s it may catch up, plus slack for the two states' delivery on a busy
    // machine (a free-running cell gains over a second here); it may be slower, never faster.
    assert!(
        sim_s < wall_s + 0.25,
        "the cell ran ahead: {sim_s} s in {wall_s} s"
    );
    assert!(
        sim_s > wall_s * 0.2,
        "the cell barely ran: {sim_s} s in {wall_s} s"
    );
}

#[test]
fn a_stopped_arm_holds_its_joints_still() {
    // Seven joints can move the elbow with the tool held still: at rest they must not, or a
    // stopped arm keeps creeping (it was 0.016 rad/s a second after a servo's stop).
    let sim = Sim::start("lockstep");
    let c = sim.client();
    c.sim_reset(None, T).unwrap();
    let (mut ls, _) = Lockstep::new(&c);
    let rate = sim.cell.camera.rate_hz as usize;
    // Away from the rest posture: across, down and turned, as a pick's servo leaves the arm.
    for _ in 0..rate {
        ls.twist(Twist::new(0.1, -0.1, -0.1, -0.5));
    }
    ls.twist(Twist::zero());
    for _ in 0..rate / 3 {
        ls.idle();
    }
    // States come every 10 ms of the cell's time; a frame comes after the last before it.
    let joints = |f: cell_client::Frame| c.state_after(f.meta.stamp_ns - 10_000_000, T).unwrap();
    let a = joints(ls.idle());
    for _ in 0..rate {
        ls.idle();
    }
    let b = joints(ls.idle());
    let drift = (0..7).map(|i| (b.q[i] - a.q[i]).abs()).fold(0.0, f64::max);
    println!("joints moved up to {drift:.5} rad in the second after the stop");
    assert_eq!(a.mode, cell_protocol::ArmMode::Idle, "{a:?}");
    assert!(
        drift < 1e-3,
        "a stopped arm's joints moved {drift:.4} rad in a second"
    );
}
