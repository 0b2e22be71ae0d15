//! Lockstep clock: the same seed and the same commands give the same frames, byte for byte,
//! in one simulator process after a reset and in another process.

mod common;

use cell_client::Cell;
use cell_protocol::Twist;
use common::{Sim, T};
use std::hash::{DefaultHasher, Hash, Hasher};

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
        let mut h = DefaultHasher::new();
        frame.rgb.hash(&mut h);
        hashes.push(h.finish());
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
