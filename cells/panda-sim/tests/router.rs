//! Host and cell on different machines talk through a zenoh router: both run as clients.

mod common;

use cell_config::ZenohMode;
use cell_protocol::{Endpoints, Pose, zenoh_config};
use common::{Sim, T, connect, endpoint, free_port};
use zenoh::Wait;

#[test]
fn cell_and_controller_meet_through_a_router() {
    let port = free_port();
    let router = zenoh::open(
        zenoh_config(&Endpoints {
            mode: ZenohMode::Router,
            listen: vec![endpoint(port)],
            connect: vec![],
            multicast_scouting: false,
        })
        .unwrap(),
    )
    .wait()
    .unwrap();
    let sim = Sim::start_with(
        "lockstep",
        &["--mode", "client", "--connect", &endpoint(port)],
        port,
    );
    let c = connect(&sim.cell, ZenohMode::Client, &endpoint(port));
    let (_, frame) = common::Lockstep::new(&c);
    assert_eq!((frame.meta.width, frame.meta.height), (640, 480));
    let done = c.move_to(Pose::top_down([0.5, 0.05, 0.3], 0.3), None, T).unwrap();
    let [x, y, z] = done.pose.xyz();
    assert!((x - 0.5).abs() < 0.002 && (y - 0.05).abs() < 0.002 && (z - 0.3).abs() < 0.002);
    drop(router);
}
