//! Where a servo leaves the arm, a pick still goes: every corner and edge of the layout area at
//! the hover height, at the turns a grasp is taught at (within 90 degrees of home), reached by
//! twists from a demonstration's hover pose turned 30 degrees away, takes a move of a few
//! millimetres (`centre_on`'s) and the descent to the grasp height below it, at that turn or
//! half a revolution round.

mod common;

use cell_protocol::{ClockMode, MoveRequest, Pose, Twist};
use panda_sim::sim::{Sim, SimEvent};

/// Twists the tool to `(x, y)` at its height and to `yaw`, as a servo does (a speed
/// proportional to the error, renewed every 10 steps), then lets it stop.
fn twist_to(sim: &mut Sim, x: f64, y: f64, yaw: f64) -> Pose {
    let mut events = Vec::new();
    for i in 0..(10.0 / sim.dt()) as usize {
        let p = sim.state(ClockMode::Lockstep).ee_pose;
        let [px, py, _] = p.xyz();
        let dyaw =
            (yaw - p.yaw() + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI;
        if (x - px).hypot(y - py) < 5e-4 && dyaw.abs() < 2e-3 {
            break;
        }
        if i % 10 == 0 {
            let k = 3.0;
            let v = [k * (x - px), k * (y - py)];
            let s = (0.15 / v[0].hypot(v[1])).min(1.0);
            sim.twist(&Twist::new(v[0] * s, v[1] * s, 0.0, (k * dyaw).clamp(-0.5, 0.5)))
                .unwrap();
        }
        sim.step(&mut events);
    }
    sim.twist(&Twist::new(0.0, 0.0, 0.0, 0.0)).unwrap();
    for _ in 0..(0.3 / sim.dt()) as usize {
        sim.step(&mut events);
    }
    sim.state(ClockMode::Lockstep).ee_pose
}

fn move_to(sim: &mut Sim, pose: Pose) -> Result<(), String> {
    sim.start_move(&MoveRequest {
        v: 1,
        pose,
        speed: None,
    })
    .map_err(|e| e.message)?;
    let mut events = Vec::new();
    for _ in 0..(8.0 / sim.dt()) as usize {
        sim.step(&mut events);
        for e in events.drain(..) {
            if let SimEvent::Arm(panda_sim::arm::ArmEvent::MoveFailed(e)) = e {
                return Err(e.message);
            }
        }
        if !sim.arm_busy() {
            return Ok(());
        }
    }
    Err("the move did not finish in 8 s".into())
}

/// Straight down to the grasp height at the tool's turn or, where the cell refuses that
/// before moving, half a revolution round (two parallel fingers grasp the same; the host's
/// descent does this, host/src/prims/motion.rs).
fn descend(sim: &mut Sim) -> Result<(), String> {
    let here = sim.state(ClockMode::Lockstep).ee_pose;
    let [x, y, z] = here.xyz();
    let down = |yaw: f64| Pose::top_down([x, y, 0.015], yaw);
    let before = sim.steps();
    move_to(sim, down(here.yaw())).or_else(|refused| {
        if sim.steps() != before {
            return Err(refused);
        }
        let yaw = here.yaw() - std::f64::consts::PI.copysign(here.yaw());
        move_to(sim, Pose::top_down([x, y, z], yaw))
            .and_then(|()| move_to(sim, down(yaw)))
            .map_err(|e| format!("{refused}; half a revolution round: {e}"))
    })
}

#[test]
fn every_servo_end_over_the_layout_area_takes_a_small_move_and_a_descent() {
    let cell = common::cell();
    let area = cell.sim.as_ref().unwrap().layout_area;
    let hover = cell.hover_height;
    let mut failures = Vec::new();
    let mut tried = 0;
    for yaw_deg in [-90.0f64, -45.0, 0.0, 45.0, 90.0] {
        for x in [area.x[0], area.x[1]] {
            for y in [area.y[0], 0.0, area.y[1]] {
                for turn in [-30.0f64, 30.0] {
                    let mut sim = Sim::new(&cell).unwrap();
                    sim.reset(None).unwrap();
                    let demo_yaw = yaw_deg - turn;
                    let demo = Pose::top_down([0.5, 0.0, hover], demo_yaw.to_radians());
                    move_to(&mut sim, demo).unwrap();
                    let yaw = yaw_deg.to_radians();
                    let at = twist_to(&mut sim, x, y, yaw);
                    tried += 1;
                    let [px, py, pz] = at.xyz();
                    let off = (yaw - at.yaw()).sin().abs().to_degrees();
                    if (px - x).hypot(py - y) > 0.002 || off > 1.0 {
                        failures.push(format!(
                            "the twists from yaw {demo_yaw} stopped at ({px:.3}, {py:.3}) yaw {:.1}",
                            at.yaw().to_degrees()
                        ));
                        continue;
                    }
                    let step = Pose::top_down([px + 0.005, py - 0.005, pz], at.yaw());
                    let q = sim.state(ClockMode::Lockstep).q;
                    if let Err(e) = move_to(&mut sim, step).and_then(|()| descend(&mut sim)) {
                        failures.push(format!(
                            "demo yaw {demo_yaw}, at ({px:.3}, {py:.3}) yaw {:.1}, q {q:.3?}: {e}",
                            at.yaw().to_degrees()
                        ));
                    }
                }
            }
        }
    }
    for f in &failures {
        println!("{f}");
    }
    assert!(
        failures.is_empty(),
        "{} of {tried} servo ends failed",
        failures.len()
    );
}
