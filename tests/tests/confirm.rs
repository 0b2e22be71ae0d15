//! A pick that would take the wrong block stops and says so: before the descent when what
//! lies under the camera is not shaped or coloured like the taught object (its look-alike
//! lies there), and after the grasp when what the fingers hold is not as wide as the taught
//! object or not of its colour (the in-palm camera sees nothing but the held block's face).
//! A servo that stopped beside the block (on an arm of the cross), or turned to the wrong view
//! of it, is centred and turned onto its grasp from its outline before that check.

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
    let s = e2e::state_now(&c);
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

#[test]
fn a_servo_aligned_on_an_arm_of_the_cross_or_at_the_wrong_turn_is_centred_on_its_grasp() {
    let sim = Sim::start("lockstep");
    let c = sim.client();
    let ws = Workspace::new();
    ws.teach(&sim, "orange_cross");
    let cross = taught(&ws, "orange_cross");
    c.sim_place(vec![at("orange_cross", cross)], T).unwrap();
    // Where the servo stopped in the evaluation's failures: over an arm, 16 mm (28 px) out
    // along it and a little to its side.
    let beside = "  - {call: load_demo, with: {object: orange_cross}, bind: demo}\n  - {call: move_to, with: {pose: \"${demo.hover_pose}\"}}\n  - {call: move_by, with: {dx: 0.016, dy: 0.004, dz: 0, dyaw_deg: 0}}\n";
    let check = ws.program(
        "check",
        &format!("{beside}  - {{call: check_target, with: {{object: orange_cross}}}}\n"),
    );
    let refused = run(cellhost_run(&check, &sim, &[]));
    assert_eq!(refused.status.code(), Some(3), "{}", refused.log);
    assert!(
        refused.log.contains("the servo aligned beside it"),
        "{}",
        refused.log
    );

    // The steps `before` leave, then the pick's centring and its check.
    let centre_and_check = |name: &str, before: &str| {
        let program = ws.program(
            name,
            &format!(
                "{before}  - {{call: centre_on, with: {{object: orange_cross}}}}\n  - {{call: check_target, with: {{object: orange_cross}}}}\n"
            ),
        );
        run(cellhost_run(&program, &sim, &[]))
    };
    let centred = centre_and_check("centre", beside);
    assert!(centred.status.success(), "{}", centred.log);
    assert!(centred.log.contains("moved"), "{}", centred.log);
    // Over the taught grasp, by the cell's own state, at the height it looked from.
    let demo = Demo::load(&ws.path().join("demos/orange_cross")).unwrap();
    let [gx, gy] = [demo.record.grasp_pose[0], demo.record.grasp_pose[1]];
    let [x, y, z] = e2e::state_now(&c).ee_pose.xyz();
    let off_mm = 1e3 * (x - gx).hypot(y - gy);
    assert!(off_mm <= 2.0, "the tool is {off_mm:.1} mm from the taught grasp");
    assert!(z > 0.3, "it looked from the hover height: z {z:.3}");

    // The cross turned 40 degrees where it was taught, the wrist as taught: what a servo that
    // aligned on the wrong view leaves (a cross turned about 45 degrees is an X).
    let turned = graspnet::demo::ObjectPlace {
        yaw_deg: cross.yaw_deg + 40.0,
        ..cross
    };
    c.sim_place(vec![at("orange_cross", turned)], T).unwrap();
    let hover = "  - {call: load_demo, with: {object: orange_cross}, bind: demo}\n  - {call: move_to, with: {pose: \"${demo.hover_pose}\"}}\n";
    let check = ws.program(
        "turned-check",
        &format!("{hover}  - {{call: check_target, with: {{object: orange_cross}}}}\n"),
    );
    let refused = run(cellhost_run(&check, &sim, &[]));
    assert_eq!(refused.status.code(), Some(3), "{}", refused.log);
    assert!(refused.log.contains("is not orange_cross"), "{}", refused.log);
    let centred = centre_and_check("turned-centre", hover);
    assert!(centred.status.success(), "{}", centred.log);
    assert!(centred.log.contains("turned there"), "{}", centred.log);
    // The wrist turned with the cross, give or take the cross's quarter-turn symmetry.
    let hover_yaw = cell_protocol::Pose(demo.record.hover_pose).yaw();
    let turn = (e2e::state_now(&c).ee_pose.yaw() - hover_yaw).to_degrees();
    let off = (turn - 40.0 + 45.0).rem_euclid(90.0) - 45.0;
    assert!(
        off.abs() <= 3.0,
        "the wrist turned {turn:.1} deg for a cross turned 40"
    );
}
