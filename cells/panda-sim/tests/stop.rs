//! The deadman's promise (docs/cell-protocol.md): every joint under 0.001 rad/s within 100 ms,
//! in the cell's time, of the "deadman" event, from the fastest twists the limits allow.

use cell_protocol::{ClockMode, Twist};
use panda_sim::sim::{Sim, SimEvent};

const STILL: f64 = 1e-3;

/// Cell-time seconds from the deadman event to the first step with every joint still.
fn stop_after_deadman(sim: &mut Sim, twist: Twist) -> f64 {
    let mut events = Vec::new();
    // Half a second of twist, renewed well inside the deadman time.
    let steps = (0.5 / sim.dt()).round() as usize;
    for i in 0..steps {
        if i % 10 == 0 {
            sim.twist(&twist).unwrap();
        }
        sim.step(&mut events);
    }
    events.clear();
    let moving = sim.state(ClockMode::Lockstep).dq.iter().any(|v| v.abs() > 0.1);
    assert!(moving, "{twist:?} did not move the arm: a test of nothing");
    let mut fired = None;
    for _ in 0..(0.5 / sim.dt()).round() as usize {
        sim.step(&mut events);
        if fired.is_none() && events.iter().any(|e| matches!(e, SimEvent::Arm(_))) {
            fired = Some(sim.time());
        }
        let still = sim.state(ClockMode::Lockstep).dq.iter().all(|v| v.abs() < STILL);
        if let (Some(t), true) = (fired, still) {
            return sim.time() - t;
        }
    }
    panic!("{twist:?}: no deadman event, or the arm still moving 0.5 s after the last twist");
}

#[test]
fn the_deadman_stops_every_joint_within_100ms_from_the_fastest_twists() {
    let cell =
        cell_config::CellConfig::load(concat!(env!("CARGO_MANIFEST_DIR"), "/../panda-blocks/cell.yaml"))
            .unwrap();
    let (v, w) = (cell.limits.linear_speed, cell.limits.angular_speed);
    let twists = [
        Twist::new(v, 0.0, 0.0, 0.0),
        Twist::new(0.0, -v, 0.0, 0.0),
        Twist::new(0.0, 0.0, -v / 2.0, 0.0),
        Twist::new(0.0, 0.0, 0.0, w),
        Twist::new(0.0, 0.0, 0.0, -0.28),
        Twist::new(v / 2.0, v / 2.0, 0.0, -w),
    ];
    let mut worst: f64 = 0.0;
    for twist in twists {
        let mut sim = Sim::new(&cell).unwrap();
        sim.reset(Some(3)).unwrap();
        let t = stop_after_deadman(&mut sim, twist);
        println!("{twist:?}: every joint still {:.1} ms after the deadman", t * 1e3);
        worst = worst.max(t);
    }
    assert!(worst <= 0.100, "the slowest stop took {:.1} ms", worst * 1e3);
}
