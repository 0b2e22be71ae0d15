//! Sessions between host and cell: on different machines through a zenoh router (both run as
//! clients), and a controller that reads no events for a long while.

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

/// A controller that does not read the cell's events for a long while (an evaluation between
/// its episodes) keeps its session: it holds the latest events, and its queries are answered.
#[test]
fn a_client_that_reads_no_events_keeps_its_session() {
    use cell_protocol::{ErrorCode, Event, Level, VERSION, encode};
    use std::sync::mpsc;
    use std::time::Duration;

    let sim = Sim::start("lockstep");
    let c = sim.client();
    // Events as the cell publishes them (reliable, blocking under congestion), a thousand of
    // them, from a session of the test's own, into the cell's event key.
    let key = c.keys().events();
    let to = endpoint(sim.port);
    let (done, published) = mpsc::channel();
    std::thread::spawn(move || {
        let session = zenoh::open(
            zenoh_config(&Endpoints {
                mode: ZenohMode::Peer,
                listen: vec![],
                connect: vec![to],
                multicast_scouting: false,
            })
            .unwrap(),
        )
        .wait()
        .unwrap();
        let publisher = session
            .declare_publisher(key)
            .congestion_control(zenoh::qos::CongestionControl::Block)
            .wait()
            .unwrap();
        std::thread::sleep(Duration::from_millis(500));
        for i in 0..1000u64 {
            let e = Event {
                v: VERSION,
                stamp_ns: i,
                level: Level::Warn,
                code: ErrorCode::Timeout,
                message: format!("event {i}"),
            };
            publisher.put(encode(&e)).wait().unwrap();
        }
        done.send(()).unwrap();
        std::thread::sleep(Duration::from_secs(2));
    });
    published
        .recv_timeout(Duration::from_secs(20))
        .expect("the events went out: the client's session did not block them");
    std::thread::sleep(Duration::from_millis(500));
    c.sim_truth(T).expect("the cell still answers the client");
    let events = c.events();
    assert!(
        !events.is_empty() && events.len() <= 256,
        "{} events kept",
        events.len()
    );
    assert_eq!(events.last().unwrap().message, "event 999", "the latest are kept");
}
