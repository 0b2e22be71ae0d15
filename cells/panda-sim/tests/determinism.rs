//! Lockstep clock: the same seed and the same commands give the same frames, byte for byte,
//! in one simulator process after a reset and in another process.

mod common;

use cell_client::Cell;
use cell_protocol::{ClockRequest, Pose, Twist};
use common::{Sim, T};
use std::hash::{DefaultHasher, Hash, Hasher};
use std::time::Duration;

fn hash(rgb: &[u8]) -> u64 {
    let mut h = DefaultHasher::new();
    rgb.hash(&mut h);
    h.finish()
}

/// Resets with `seed`, then drives the arm frame by frame; returns a hash of every frame.
fn run(c: &Cell, seed: u64) -> Vec<u64> {
    let reset = c.sim_reset(Some(seed), T).unwrap();
    let mut frame = c.next_frame_after(reset.stamp_ns, T).unwrap();
    let mut hashes = Vec::new();
    for i in 0..45 {
        let t = i as f64 / 30.0;
        c.twist(&Twist::new(
            0.06 * (3.0 * t).cos(),
            0.06 * (3.0 * t).sin(),
            -0.02,
            0.4,
        ))
        .unwrap();
        let stamp = frame.meta.stamp_ns;
        frame = c.next_frame_after(stamp, T).unwrap();
        hashes.push(hash(&frame.rgb));
    }
    hashes
}

#[test]
fn same_seed_and_commands_give_identical_frames() {
    let a = Sim::start("lockstep");
    let ca = a.client();
    let first = run(&ca, 7);
    let again = run(&ca, 7);
    let other_seed = run(&ca, 8);
    drop(ca);
    drop(a);
    let b = Sim::start("lockstep");
    let in_b = run(&b.client(), 7);

    let distinct = first.iter().collect::<std::collections::HashSet<_>>().len();
    assert!(
        distinct > 40,
        "the frames should change as the arm moves ({distinct} distinct)"
    );
    assert_eq!(first, again, "a reset with the same seed replays differently");
    assert_eq!(first, in_b, "another simulator process replays differently");
    assert_ne!(first[0], other_seed[0], "another seed should give another layout");
}

/// The teach skill's way: the camera off for the moves, on again for the frame. Between the
/// move's end and the next command the arm is idle, and however long the controller takes
/// there (wall time: a loaded machine, a model loading) the cell must not run on, or the same
/// commands give another frame. (It ran free there until 2026-12-25: two teachings of a block
/// gave frames up to 1 s of cell time apart.)
#[test]
fn with_the_camera_off_an_idle_lockstep_cell_still_waits_for_the_controller() {
    let sim = Sim::start("lockstep");
    let c = sim.client();
    let take = |pause: Duration| {
        let reset = c.sim_reset(Some(3), T).unwrap();
        c.sim_clock(ClockRequest::camera(false), T).unwrap();
        let done = c.move_to(Pose::top_down([0.5, 0.05, 0.3], 0.3), None, T).unwrap();
        std::thread::sleep(pause);
        c.sim_clock(ClockRequest::camera(true), T).unwrap();
        let f = c.frame_after_move(done.stamp_ns, T).unwrap();
        // (in microseconds: the stamps are the float cell time in ns, rounded)
        ((f.meta.stamp_ns - reset.stamp_ns + 500) / 1000, hash(&f.rgb))
    };
    let quick = take(Duration::ZERO);
    let slow = take(Duration::from_millis(600));
    assert_eq!(
        quick, slow,
        "(cell time since the reset, frame hash) after a quick and a slow controller"
    );
}

/// One command a frame, however soon after one another they come: two twists sent back to
/// back advance the cell two frames, not one or two by how soon the second arrived.
#[test]
fn a_lockstep_cell_applies_one_command_a_frame() {
    let sim = Sim::start("lockstep");
    let c = sim.client();
    let period = (1e9 / sim.cell.camera.rate_hz).round() as i64;
    for round in 0..20 {
        let before = common::tick(&c) as i64;
        c.twist(&Twist::new(0.01, 0.0, 0.0, 0.0)).unwrap();
        c.twist(&Twist::zero()).unwrap();
        let after = common::tick(&c) as i64;
        // The first clock query's frame, then one for each twist.
        let frames = ((after - before) as f64 / period as f64).round();
        assert_eq!(frames, 3.0, "round {round}: {} ns of cell time", after - before);
    }
}
