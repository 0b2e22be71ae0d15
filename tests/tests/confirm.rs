//! A pick that would take the wrong block stops and says so: before the descent when what
//! lies under the camera is not shaped or coloured like the taught object (its look-alike
//! lies there), and after the grasp when what the fingers hold is not as wide as the taught
//! object or not of its colour (the in-palm camera sees nothing but the held block's face).

use cell_protocol::Placement;
use e2e::{Sim, T, Workspace, cellhost_run, run};
use graspnet::demo::Demo;

fn taught(ws: &Workspace, object: &str) -> graspnet::demo::ObjectPlace {
    Demo::load(&ws.path().join("demos").join(object))
        .unwrap()
        .record
        .object_truth
        .expect("taught by the simulator's operator")
}

fn at(name: &str, place: graspnet::demo::ObjectPlace) -> Placement {
    Placement {
        name: name.into(),
        xy: Some(place.xy),
        yaw_deg: place.yaw_deg,
        parked: false,
    }
}

fn parked(name: &str) -> Placement {
    Placement {
        name: name.into(),
        xy: None,
        yaw_deg: 0.0,
        parked: true,
    }
}

#[test]
fn the_look_alike_under_the_camera_stops_the_pick_before_the_descent() {
    let sim = Sim::start("lockstep");
    let c = sim.client();
    let ws = Workspace::new();
    ws.teach(&sim, "red_cube");
    let cube = taught(&ws, "red_cube");
    let look = ws.program(
        "look",
        "  - {call: load_demo, with: {object: red_cube}, bind: demo}\n  - {call: move_to, with: {pose: \"${demo.hover_pose}\"}}\n  - {call: check_target, with: {object: red_cube}}\n",
    );

    // The cube where it was taught: what lies under the camera is the cube.
    c.sim_place(vec![at("red_cube", cube)], T).unwrap();
    let seen = run(cellhost_run(&look, &sim, &[]));
    assert!(seen.status.success(), "the cube itself refused:\n{}", seen.log);

    // The red cuboid there instead, as a servo aligned on the look-alike would see it.
    c.sim_place(vec![parked("red_cube"), at("red_cuboid", cube)], T)
        .unwrap();
    let refused = run(cellhost_run(&look, &sim, &[]));
    assert_eq!(refused.status.code(), Some(3), "{}", refused.log);
    assert!(
        refused.log.contains("is not red_cube") && refused.log.contains("nothing was grasped"),
        "the error says what and why:\n{}",
        refused.log
    );
    // It stopped at the hover height, with the fingers open.
    let s = c.fresh_state(T).unwrap();
    assert!(s.ee_pose.xyz()[2] > 0.3, "the tool went down: {:?}", s.ee_pose);
    assert!(!s.holding);
    // The frame it judged is in the report.
    assert!(ws.last_report().join("frames/check-red_cube.png").exists());
}

#[test]
fn holding_a_block_of_another_width_or_colour_fails_the_pick() {
    let sim = Sim::start("lockstep");
    let c = sim.client();
    let ws = Workspace::new();
    ws.teach(&sim, "pink_star");
    let star = taught(&ws, "pink_star");
    // The grasp of a pick without the servo and the check before the descent: the block
    // under the fingers is whatever the test put there.
    let grasp = ws.program(
        "grasp",
        "  - {call: load_demo, with: {object: pink_star}, bind: demo}\n  - {call: gripper, with: {action: open}}\n  - {call: move_to, with: {pose: \"${demo.hover_pose}\"}}\n  - {call: descend, with: {height: \"${demo.grasp_height}\"}}\n  - {call: gripper, with: {action: close}}\n  - {call: lift, with: {by: 0.1}}\n  - {call: check_holding, with: {object: pink_star}}\n",
    );
    let reset = |placements: Vec<Placement>| {
        let _ = c.gripper(cell_protocol::GripperAction::Open, None, None, T);
        c.sim_place(placements, T).unwrap();
    };

    reset(vec![at("pink_star", star)]);
    let held = run(cellhost_run(&grasp, &sim, &[]));
    assert!(held.status.success(), "the star itself refused:\n{}", held.log);

    // The teal pentagon is as wide (50 mm against the star's 51) but teal.
    reset(vec![parked("pink_star"), at("teal_pentagon", star)]);
    let teal = run(cellhost_run(&grasp, &sim, &[]));
    assert_eq!(teal.status.code(), Some(3), "{}", teal.log);
    assert!(teal.log.contains("another colour than pink_star"), "{}", teal.log);

    // The yellow half cylinder is 29 mm across.
    reset(vec![parked("teal_pentagon"), at("yellow_half_cylinder", star)]);
    let narrow = run(cellhost_run(&grasp, &sim, &[]));
    assert_eq!(narrow.status.code(), Some(3), "{}", narrow.log);
    assert!(
        narrow.log.contains("mm wide where pink_star was"),
        "{}",
        narrow.log
    );
}
