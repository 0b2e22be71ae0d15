//! The operator's page (`cellhost serve`) in a real browser: headless Chromium, driven by
//! tests/python/hmi_page.py, against the simulated cell. This side watches the cell's own
//! state and measures how long the arm took to come to rest after Stop was clicked.

use e2e::{Serve, Sim, Workspace, root};
use std::process::Command;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, SystemTime, UNIX_EPOCH};

/// Joint speeds below this (rad/s, the norm over the seven) count as at rest.
const REST: f64 = 0.01;

/// One browser and one simulator at a time: two of each on two cores made Stop's measured
/// time the machine's load, not the page's.
static ONE_AT_A_TIME: Mutex<()> = Mutex::new(());

/// Runs tests/python/hmi_page.py against `serve` with `args` (screenshots into
/// target/hmi-screenshots/) and asserts it ends with `ok`; its stdout.
fn page_script(serve: &Serve, args: &[&str], ok: &str) -> String {
    let shots = root().join("target/hmi-screenshots");
    std::fs::create_dir_all(&shots).unwrap();
    let out = Command::new(root().join(".venv/bin/python"))
        .arg(root().join("tests/python/hmi_page.py"))
        .args(["--url", &serve.url])
        .args(args)
        .arg("--shots")
        .arg(&shots)
        .output()
        .expect("the venv's python (cargo xtask setup)");
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    println!("{stdout}");
    assert!(
        out.status.success() && stdout.contains(ok),
        "the page's script failed:\n{stdout}\n{}\n--- cellhost serve:\n{}",
        String::from_utf8_lossy(&out.stderr),
        serve.log()
    );
    stdout
}

fn now_s() -> f64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .unwrap()
        .as_secs_f64()
}

#[test]
fn the_page_shows_the_cell_runs_a_program_and_stops_it_and_a_second_page_only_watches() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let sim = Sim::start("realtime");
    let ws = Workspace::new();
    ws.program(
        "good",
        "  - {call: move_to, with: {pose: home}}\n  - {call: move_by, with: {dx: 0.1, speed: 0.02}}\n",
    );
    ws.program("bad", "  - {call: pick, with: {object: red_cube, lift_m: 50}}\n");
    let serve = Serve::start(&sim, &ws.path().join("programs"), ws.path());

    // The cell's states as they arrive: the wall clock the page's script uses, the joint speed.
    let states: Arc<Mutex<Vec<(f64, f64)>>> = Default::default();
    let done = Arc::new(AtomicBool::new(false));
    let watcher = {
        let (states, done, c) = (states.clone(), done.clone(), sim.client());
        std::thread::spawn(move || {
            let mut last = 0;
            while !done.load(Ordering::SeqCst) {
                if let Ok(s) = c.state_after(last, Duration::from_millis(500)) {
                    last = s.stamp_ns;
                    let speed = s.dq.iter().map(|v| v * v).sum::<f64>().sqrt();
                    states.lock().unwrap().push((now_s(), speed));
                }
            }
        })
    };

    let stdout = page_script(&serve, &[], "page ok");
    done.store(true, Ordering::SeqCst);
    watcher.join().unwrap();

    // Stop: the arm at rest within 200 ms of the click, by the cell's own state.
    let clicked: f64 = stdout
        .lines()
        .find_map(|l| l.strip_prefix("stop-clicked "))
        .and_then(|t| t.trim().parse().ok())
        .expect("the script says when it clicked Stop");
    // When the states arrived: an upper bound of when the arm stopped (a realtime simulator
    // on a busy machine falls behind the wall clock and publishes in bursts, so its own time
    // cannot be mapped onto the page's clock).
    let taken = states.lock().unwrap();
    let moving_before = taken
        .iter()
        .rev()
        .find(|(t, _)| *t < clicked)
        .is_some_and(|(_, v)| *v > REST);
    assert!(moving_before, "the arm was not moving when Stop was clicked");
    let rest = taken
        .iter()
        .position(|(t, v)| *t > clicked && *v < REST)
        .expect("the arm came to rest");
    let took = taken[rest].0 - clicked;
    let profile: Vec<String> = taken
        .iter()
        .filter(|(t, _)| *t > clicked - 0.05 && *t < clicked + 0.3)
        .map(|(t, v)| format!("{:+.0} ms {v:.3}", (t - clicked) * 1e3))
        .collect();
    println!(
        "joint speed around the click, as the states arrived (rad/s): {}",
        profile.join(", ")
    );
    println!("stop: at rest {:.0} ms after the click", took * 1e3);
    assert!(
        taken[rest..]
            .iter()
            .take_while(|(t, _)| *t < clicked + 1.0)
            .all(|(_, v)| *v < REST),
        "the arm moved again after Stop"
    );
    assert!(took < 0.2, "the arm came to rest {:.0} ms after Stop", took * 1e3);
}

/// The teach wizard from the page alone: the script jogs the gripper onto the red cube with
/// the keyboard (reading the tool's pose off the page, as an operator reads the screen),
/// confirms, sees the captured frame, trains with the progress bar, and picks. This side says
/// where the cube lies and checks that the cell holds it at the end.
#[test]
fn a_block_is_taught_trained_and_picked_from_the_page_alone() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let sim = Sim::start("realtime");
    let ws = Workspace::new();
    let c = sim.client();
    let cube = sim.truth(&c, "red_cube");
    let [x, y, _] = cube.pose.xyz();
    // The grasp an operator would choose: over the middle, halfway down, turned as the cube is
    // (of its turns a half revolution apart, the one nearer the home turn, 0).
    let yaw = [cube.yaw_deg, cube.yaw_deg + 180.0, cube.yaw_deg - 180.0]
        .into_iter()
        .min_by(|a, b| a.abs().total_cmp(&b.abs()))
        .unwrap();
    let z = (cube.top_z / 2.0 - 0.005).max(0.006);
    ws.program("idle", "  - {call: move_to, with: {pose: home}}\n");
    let serve = Serve::start(&sim, &ws.path().join("programs"), ws.path());
    let grasp = [x * 1e3, y * 1e3, z * 1e3, yaw].map(|v| format!("{v:.2}"));
    let mut args = vec!["--object", "red_cube", "--grasp"];
    args.extend(grasp.iter().map(String::as_str));
    page_script(&serve, &args, "wizard ok");
    assert!(
        ws.path().join("demos/red_cube").is_dir(),
        "no demonstration was written"
    );
    assert!(
        ws.path().join("models/red_cube.onnx").is_file(),
        "no model was written"
    );
    let s = c.fresh_state(e2e::T).unwrap();
    let lifted = sim.truth(&c, "red_cube");
    assert!(
        s.holding && lifted.top_z > cube.top_z + 0.05,
        "the cell does not hold the cube up: {s:?}, cube top at {:.3} m",
        lifted.top_z
    );
}

/// One HTTP GET on 127.0.0.1 (no client crate for two requests): the status code and body.
fn get(url: &str) -> (u16, String) {
    use std::io::{Read, Write};
    let rest = url.trim_start_matches("http://");
    let (host, path) = rest
        .split_once('/')
        .map_or((rest, "/".to_string()), |(h, p)| (h, format!("/{p}")));
    let mut s = std::net::TcpStream::connect(host).unwrap();
    write!(
        s,
        "GET {path} HTTP/1.1\r\nHost: {host}\r\nConnection: close\r\n\r\n"
    )
    .unwrap();
    let mut text = String::new();
    s.read_to_string(&mut text).unwrap();
    let code = text.split(' ').nth(1).and_then(|c| c.parse().ok()).unwrap_or(0);
    (code, text)
}

/// Off loopback the page needs a token: without one the server does not start; with one,
/// every request without it is refused.
#[test]
fn listening_beyond_loopback_needs_a_token_and_every_request_carries_it() {
    let out = Command::new(e2e::bin("cellhost"))
        .args(["serve", "--listen", "0.0.0.0:0"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && err.contains("--token"), "{err}");

    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let sim = Sim::start("lockstep");
    let ws = Workspace::new();
    ws.program("idle", "  - {call: move_to, with: {pose: home}}\n");
    let token = "a-secret-of-24-characters";
    let serve = Serve::start_with(
        &sim,
        &ws.path().join("programs"),
        ws.path(),
        "0.0.0.0",
        &["--token", token],
    );
    let wrong = format!("?token={token}x");
    for path in ["", "api/programs", "ws", "files/x/log.txt", wrong.as_str()] {
        let (code, _) = get(&format!("{}{path}", serve.url));
        assert_eq!(code, 401, "{path} without the token");
    }
    let (code, page) = get(&format!("{}?token={token}", serve.url));
    assert!(code == 200 && page.contains("<title>cellhost</title>"), "{page}");
    let (code, programs) = get(&format!("{}api/programs?token={token}", serve.url));
    assert!(code == 200 && programs.contains("idle.yaml"), "{programs}");
}
