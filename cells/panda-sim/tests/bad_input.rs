//! Bad input gets a clear error and the simulator keeps running; nothing panics.

mod common;

use cell_client::Cell;
use cell_protocol::{ErrorCode, ErrorReply, Event, GripperAction, Placement, Pose, Twist, decode};
use common::{Sim, T, cell_path};
use std::process::Command;
use std::time::Duration;

fn refusal(c: &Cell, key: &str, payload: &str) -> ErrorReply {
    match c.query_raw(key, payload.as_bytes().to_vec(), T).unwrap() {
        Ok(ok) => panic!("{key} accepted {payload}: {}", String::from_utf8_lossy(&ok)),
        Err(bytes) => decode(&bytes).expect("error replies are ErrorReply JSON"),
    }
}

/// Waits for an event with this code (the cell reports refused twists on `events`).
fn event(c: &Cell, code: ErrorCode) -> Event {
    let deadline = std::time::Instant::now() + Duration::from_secs(10);
    while std::time::Instant::now() < deadline {
        if let Some(e) = c.events().into_iter().find(|e| e.code == code) {
            return e;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    panic!("no {code:?} event");
}

#[test]
fn malformed_and_absurd_commands_are_refused_and_the_cell_keeps_running() {
    let mut sim = Sim::start("realtime");
    let c = sim.client();
    let k = c.keys().clone();

    // Queries: each refusal names what is wrong.
    let cases: [(&str, &str, ErrorCode, &str); 11] = [
        (&k.cmd_move(), "{not json", ErrorCode::BadRequest, "JSON"),
        (
            &k.cmd_move(),
            r#"{"pose":[0.5,0,0.3,0,1,0,0]}"#,
            ErrorCode::BadRequest,
            "`v`",
        ),
        (
            &k.cmd_move(),
            r#"{"v":7,"pose":[0.5,0,0.3,0,1,0,0]}"#,
            ErrorCode::UnknownVersion,
            "version 7",
        ),
        (
            &k.cmd_move(),
            r#"{"v":1,"pose":[0.5,0,0.3,0,1,0,0],"sped":1}"#,
            ErrorCode::BadRequest,
            "sped",
        ),
        (
            &k.cmd_move(),
            r#"{"v":1,"pose":[0.5,0,0.3,0,2,0,0]}"#,
            ErrorCode::BadRequest,
            "norm",
        ),
        (
            &k.cmd_move(),
            r#"{"v":1,"pose":[1.5,0,0.3,0,1,0,0]}"#,
            ErrorCode::OutOfWorkspace,
            "workspace",
        ),
        (
            &k.cmd_move(),
            r#"{"v":1,"pose":[0.5,0,0.3,0,1,0,0],"speed":-1}"#,
            ErrorCode::BadRequest,
            "speed",
        ),
        (
            &k.cmd_move(),
            r#"{"v":1,"pose":[0.5,0,0.3,0,1,0,0],"speed":5}"#,
            ErrorCode::BadRequest,
            "above the cell's limit 0.25 m/s",
        ),
        (
            &k.cmd_move(),
            r#"{"v":"1","pose":[0.5,0,0.3,0,1,0,0]}"#,
            ErrorCode::BadRequest,
            "`v` is \"1\"; the protocol version is the number 1",
        ),
        (
            &k.cmd_gripper(),
            r#"{"v":1,"action":"close","force":500}"#,
            ErrorCode::BadRequest,
            "force",
        ),
        (
            &k.sim_objects(),
            r#"{"v":1,"objects":[{"name":"green_banana","xy":[0.5,0]}]}"#,
            ErrorCode::UnknownObject,
            "green_banana",
        ),
    ];
    for (key, payload, code, says) in cases {
        let e = refusal(&c, key, payload);
        println!("{payload:>60} -> {:?}: {}", e.code, e.message);
        assert_eq!(e.code, code, "{payload}: {}", e.message);
        assert!(
            e.message.contains(says),
            "{payload}: message {:?} should mention {says}",
            e.message
        );
    }
    let far = Pose::top_down([0.75, 0.5, 0.65], 0.0);
    let e = c.move_to(far, None, T).unwrap_err();
    assert_eq!(e.refusal().map(|r| r.code), Some(ErrorCode::Unreachable), "{e}");
    let e = c.sim_render("ceiling", None, None, T).unwrap_err();
    assert!(e.to_string().contains("overview"), "should list the cameras: {e}");

    // Twists are puts: a bad one stops the arm and is reported on `events`.
    c.twist(&Twist::new(0.05, 0.0, 0.0, 0.0)).unwrap();
    c.put_raw(
        &k.cmd_twist(),
        br#"{"v":1,"vx":NaN,"vy":0,"vz":0,"wz":0}"#.to_vec(),
    )
    .unwrap();
    println!("NaN twist: {}", event(&c, ErrorCode::BadRequest).message);
    c.put_raw(&k.cmd_twist(), br#"{"v":2,"vx":0,"vy":0,"vz":0,"wz":0}"#.to_vec())
        .unwrap();
    println!("v2 twist: {}", event(&c, ErrorCode::UnknownVersion).message);
    c.twist(&Twist::new(30.0, 0.0, 0.0, 0.0)).unwrap();
    let absurd = event(&c, ErrorCode::BadRequest);
    assert!(absurd.message.contains("beyond the limits"), "{}", absurd.message);
    c.twist(&Twist::new(0.0, 0.0, f64::INFINITY, 0.0)).unwrap();
    event(&c, ErrorCode::BadRequest);
    std::thread::sleep(Duration::from_millis(400));
    let s = c.fresh_state(T).unwrap();
    assert!(
        s.dq.iter().all(|v| v.abs() < 1e-3),
        "the arm should have stopped: {:?}",
        s.dq
    );

    // Still alive and still obeying.
    assert!(sim.is_running(), "the simulator died");
    let done = c.move_to(Pose::top_down([0.5, 0.0, 0.3], 0.0), None, T).unwrap();
    assert!((done.pose.xyz()[2] - 0.3).abs() < 0.002);
    let g = c.gripper(GripperAction::Open, None, None, T).unwrap();
    assert!(g.width > 0.075);
    let t = c.sim_place(
        vec![Placement {
            name: "red_cube".into(),
            xy: Some([0.5, 0.1]),
            yaw_deg: 0.0,
            parked: false,
        }],
        T,
    );
    assert!(t.is_ok());
}

#[test]
fn touching_the_table_stops_the_arm_until_recovered() {
    let sim = Sim::start("lockstep");
    let c = sim.client();
    c.sim_reset(None, T).unwrap();
    // The tool turned horizontal, low over the table: the hand sweeps into the tabletop.
    let sideways = nalgebra::UnitQuaternion::from_euler_angles(std::f64::consts::FRAC_PI_2, 0.0, 0.0);
    let iso = nalgebra::Isometry3::from_parts(nalgebra::Translation3::new(0.5, 0.0, 0.02), sideways);
    let e = c.move_to(Pose::from_isometry(&iso), Some(0.25), T).unwrap_err();
    println!("{e}");
    assert_eq!(e.refusal().map(|r| r.code), Some(ErrorCode::Contact), "{e}");
    let s = c.state_after(common::tick(&c), T).unwrap();
    assert_eq!(s.mode, cell_protocol::ArmMode::Fault);
    assert!(
        s.fault.as_deref().unwrap_or("").contains("table"),
        "{:?}",
        s.fault
    );
    let e = c
        .move_to(Pose::top_down([0.5, 0.0, 0.3], 0.0), None, T)
        .unwrap_err();
    assert_eq!(e.refusal().map(|r| r.code), Some(ErrorCode::Fault), "{e}");
    c.recover(T).unwrap();
    let done = c.move_to(Pose::top_down([0.5, 0.0, 0.3], 0.0), None, T).unwrap();
    assert!((done.pose.xyz()[2] - 0.3).abs() < 0.002);
}

/// panda-sim with a broken copy of cell.yaml: it must exit with the file, line and field.
fn start_with_cell(yaml: &str) -> String {
    let dir = std::env::temp_dir().join(format!("panda-sim-bad-cell-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(format!("cell-{}.yaml", yaml.len()));
    std::fs::write(&path, yaml).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_panda-sim"))
        .arg("--cell")
        .arg(&path)
        .arg("render")
        .arg("--out")
        .arg(dir.join("x.png"))
        .output()
        .unwrap();
    assert!(!out.status.success(), "a broken cell.yaml was accepted");
    let stderr = String::from_utf8_lossy(&out.stderr).to_string();
    assert!(
        stderr.contains(path.to_str().unwrap()),
        "the error should name the file: {stderr}"
    );
    stderr
}

#[test]
fn a_wrong_cell_yaml_is_reported_with_file_line_and_field() {
    let good = std::fs::read_to_string(cell_path()).unwrap();
    let typo = good.replace("hover_height:", "hover_heigth:");
    let err = start_with_cell(&typo);
    println!("{err}");
    assert!(
        err.contains("hover_heigth") && err.contains("hover_height"),
        "{err}"
    );
    let line = typo.lines().position(|l| l.starts_with("hover_heigth")).unwrap() + 1;
    assert!(
        err.contains(&format!(":{line}:")),
        "the error should give line {line}: {err}"
    );

    let high = good.replace("hover_height: 0.35", "hover_height: 3.5");
    let err = start_with_cell(&high);
    println!("{err}");
    assert!(
        err.contains("hover_height") && err.contains("outside workspace.z"),
        "{err}"
    );

    let scene = good.replace("scene: scene.xml", "scene: nowhere.xml");
    let err = start_with_cell(&scene);
    println!("{err}");
    assert!(err.contains("nowhere.xml"), "{err}");
}
