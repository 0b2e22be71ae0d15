//! Sessions between host and cell: on different machines through a zenoh router (both run as
//! clients), and a controller that reads no events for a long while.

mod common;

use cell_config::ZenohMode;
use cell_protocol::{Endpoints, Pose, zenoh_config};
use common::{Sim, T, connect, endpoint, free_port};
use zenoh::Wait;

/// One test at a time: each takes free ports and binds them a moment later, and two tests
/// in parallel once drew the same one.
static PORTS: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// A zenoh session of the test's own, no scouting.
fn session(mode: ZenohMode, listen: Vec<String>, connect: Vec<String>) -> zenoh::Session {
    let endpoints = Endpoints {
        mode,
        listen,
        connect,
        multicast_scouting: false,
    };
    zenoh::open(zenoh_config(&endpoints).unwrap()).wait().unwrap()
}

#[test]
fn cell_and_controller_meet_through_a_router() {
    let _one = PORTS.lock().unwrap_or_else(|e| e.into_inner());
    let port = free_port();
    let router = session(ZenohMode::Router, vec![endpoint(port)], vec![]);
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
    use cell_client::Cell;
    use cell_protocol::{ErrorCode, Event, Level, VERSION, encode};
    use std::time::Duration;

    let _one = PORTS.lock().unwrap_or_else(|e| e.into_inner());
    let sim = Sim::start("lockstep");
    // Events as the cell publishes them (reliable, blocking under congestion), a thousand of
    // them into the cell's event key, from a session of the test's own that the controller
    // also connects to (peers do not route for each other).
    let port = free_port();
    let injector = session(ZenohMode::Peer, vec![endpoint(port)], vec![]);
    let endpoints = Endpoints {
        mode: ZenohMode::Peer,
        listen: vec![],
        connect: vec![endpoint(sim.port), endpoint(port)],
        multicast_scouting: false,
    };
    let c = Cell::connect(&sim.cell, &endpoints).expect("zenoh session opens");
    c.wait_alive(T).expect("the cell's liveliness token appears");
    let publisher = injector
        .declare_publisher(c.keys().events())
        .congestion_control(zenoh::qos::CongestionControl::Block)
        .wait()
        .unwrap();
    std::thread::sleep(Duration::from_millis(500));
    let (done, published) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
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
    drop(injector);
}
