//! Every block can be grasped from above and lifted 10 cm without slipping.

mod common;

use cell_protocol::{ClockRequest, GripperAction, Placement, Pose};
use common::{Sim, T, park_all_but, tick};

#[test]
fn each_block_is_held_while_lifted_10cm() {
    let sim = Sim::start("lockstep");
    let c = sim.client();
    // Physics alone: nothing here needs the camera (no renders).
    c.sim_clock(ClockRequest::camera(false), T).unwrap();
    let table = sim.cell.table.height;
    let hover = table + sim.cell.hover_height;
    let mut failures = Vec::new();
    for block in &sim.cell.blocks {
        c.sim_reset(None, T).unwrap();
        let mut place = park_all_but(&sim.cell, &block.id);
        place.push(Placement {
            name: block.id.clone(),
            xy: Some([0.5, 0.05]),
            yaw_deg: 0.0,
            parked: false,
        });
        let truth = c.sim_place(place, T).unwrap();
        let before = truth.objects.iter().find(|o| o.id == block.id).unwrap().clone();
        let [x, y, _] = before.pose.xyz();
        let yaw = block.grasp_yaw_deg.to_radians();
        let grasp_z = (before.top_z / 2.0 - 0.005).max(0.006) + table;

        c.gripper(GripperAction::Open, None, None, T).unwrap();
        c.move_to(Pose::top_down([x, y, hover], yaw), None, T).unwrap();
        c.move_to(Pose::top_down([x, y, grasp_z], yaw), Some(0.1), T)
            .unwrap();
        let grip = c.gripper(GripperAction::Close, Some(20.0), None, T).unwrap();
        let up = c
            .move_to(Pose::top_down([x, y, grasp_z + 0.10], yaw), Some(0.1), T)
            .unwrap();
        // Hold it up there for a second of the cell's time: a clock query is a command, for
        // which the lockstep cell advances a frame (camera or not).
        let state = loop {
            tick(&c);
            let s = c.state(T).unwrap();
            if s.stamp_ns >= up.stamp_ns + 1_000_000_000 {
                break s;
            }
        };
        let after = c
            .sim_truth(T)
            .unwrap()
            .objects
            .into_iter()
            .find(|o| o.id == block.id)
            .unwrap();
        let rise = after.pose.xyz()[2] - before.pose.xyz()[2];
        println!(
            "{:>22}: closed to {:.1} mm, holding {}, lifted {:.1} mm, grasped (truth) {}",
            block.name,
            grip.width * 1e3,
            state.holding,
            rise * 1e3,
            after.grasped
        );
        if !(grip.holding && state.holding && after.grasped && (rise - 0.10).abs() < 0.01) {
            failures.push(block.name.clone());
        }
    }
    assert!(failures.is_empty(), "not held while lifting: {failures:?}");
}

#[test]
fn closing_on_nothing_reports_not_holding() {
    let sim = Sim::start("lockstep");
    let c = sim.client();
    c.sim_clock(ClockRequest::camera(false), T).unwrap();
    c.sim_reset(None, T).unwrap();
    let grip = c.gripper(GripperAction::Close, None, None, T).unwrap();
    assert!(!grip.holding && grip.width < 0.002, "{grip:?}");
    let open = c.gripper(GripperAction::Open, None, Some(0.05), T).unwrap();
    assert!((open.width - 0.05).abs() < 0.002, "{open:?}");
}
