//! Faults between host and cell, with real processes: the cell restarted mid-program, the
//! router between them killed and restarted, the host killed outright mid-servo. Each is
//! judged by what the cell saw (its state and events), the host's exit and log, the files left
//! in the workspace, and whether the next run works with nothing restarted but what failed.

use cell_config::ZenohMode;
use cell_protocol::{ArmMode, Endpoints, State};
use e2e::{Router, Sim, T, Workspace, bin, free_port, run, watch};
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// The cell's deadman (cell.yaml `limits.deadman_ms`).
const DEADMAN: Duration = Duration::from_millis(100);
/// What the host may take to notice a lost cell, on a loaded 2-core machine: ten deadman
/// times. Measured figures are printed; the docs give them.
const NOTICE: Duration = Duration::from_secs(1);

const PICK: &str = "  - {call: sim_shuffle, with: {object: green_triangle, seed: 3}}\n  - {call: pick, with: {object: green_triangle, plugin: template-match, timeout_s: 120}}\n";

/// `cellhost run <program>` reaching the cell as `reach` says (`--connect ...`).
fn cellhost(program: &Path, reach: &[&str]) -> Command {
    let mut c = Command::new(bin("cellhost"));
    c.arg("run").arg(program).args(reach);
    c
}

fn direct(sim: &Sim) -> Vec<String> {
    vec!["--connect".into(), sim.endpoint.clone()]
}

fn via(router: &Router) -> Vec<String> {
    vec!["--via-router".into(), "--connect".into(), router.endpoint.clone()]
}

fn args(v: &[String]) -> Vec<&str> {
    v.iter().map(String::as_str).collect()
}

/// Teaches the green triangle (the classical plugin picks it untrained: these tests are
/// about the link, not the model) and writes the pick program.
fn taught_pick(ws: &Workspace, reach: &[&str]) -> PathBuf {
    let teach = ws.program(
        "teach",
        "  - {call: teach, with: {object: green_triangle, by: sim_operator}}\n",
    );
    let done = run(cellhost(&teach, reach));
    assert!(done.status.success(), "teaching failed:\n{}", done.log);
    ws.program("pick", PICK)
}

/// The run ended with the clear error of a lost cell, its report saying so.
fn assert_lost(done: &e2e::Finished, ws: &Workspace) {
    assert_eq!(done.status.code(), Some(3), "{}", done.log);
    assert!(
        done.log.contains("the cell vanished") && done.log.contains("the arm was stopped"),
        "no clear error:\n{}",
        done.log
    );
    let outcome = std::fs::read_to_string(ws.last_report().join("outcome.json")).unwrap();
    assert!(
        outcome.contains("\"finished\": true") && outcome.contains("vanished"),
        "{outcome}"
    );
}

/// The same pick runs to its end: recovery needed nothing restarted by hand.
fn assert_picks(program: &Path, reach: &[&str]) {
    let done = run(cellhost(program, reach));
    assert!(
        done.status.success(),
        "the run after the fault failed:\n{}",
        done.log
    );
}

/// A client of the cell through the router (waits until the cell is there).
fn client_of(router: &Router, sim: &Sim) -> cell_client::Cell {
    let endpoints = Endpoints {
        mode: ZenohMode::Client,
        listen: vec![],
        connect: vec![router.endpoint.clone()],
        multicast_scouting: false,
    };
    let c = cell_client::Cell::connect(&sim.cell, &endpoints).expect("a session to the router");
    c.wait_alive(T).expect("the cell is reachable through the router");
    c
}

/// Waits until the servo moves the arm (the fault comes while the cell follows twists).
fn wait_twisting(c: &cell_client::Cell) {
    let deadline = Instant::now() + Duration::from_secs(60);
    loop {
        let s = c.fresh_state(T).expect("the cell's state");
        if s.mode == ArmMode::Twist && !still(&s) {
            // A few control ticks into the motion.
            std::thread::sleep(Duration::from_millis(100));
            return;
        }
        assert!(Instant::now() < deadline, "the servo never moved the arm: {s:?}");
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// At rest: every joint still (rad/s).
fn still(s: &State) -> bool {
    s.dq.iter().all(|v| v.abs() < 1e-3)
}

#[test]
fn a_cell_restarted_mid_program_stops_the_run_and_the_next_run_works() {
    let port = free_port();
    let mut sim = Some(Sim::start_at("lockstep", port, &[]));
    let ws = Workspace::new();
    let reach = direct(sim.as_ref().unwrap());
    let pick = taught_pick(&ws, &args(&reach));
    let (mut killed, mut noticed, mut restart) = (None, None, None);
    let done = watch(cellhost(&pick, &args(&reach)), |line| {
        if killed.is_none() && line.contains("ready in") {
            // The servo runs a little; the cell crashes and its supervisor starts it again.
            std::thread::sleep(Duration::from_millis(500));
            if let Some(mut s) = sim.take() {
                s.kill();
            }
            killed = Some(Instant::now());
            restart = Some(std::thread::spawn(move || Sim::start_at("lockstep", port, &[])));
        }
        if noticed.is_none() && line.contains("the cell vanished") {
            noticed = killed.map(|k| k.elapsed());
        }
    });
    let noticed = noticed.expect("the host said the cell vanished");
    eprintln!("the host noticed the lost cell {noticed:?} after it died");
    assert_lost(&done, &ws);
    assert!(noticed < NOTICE, "the host took {noticed:?} to notice");
    let sim = restart
        .expect("the servo started")
        .join()
        .expect("the cell restarts");
    assert_picks(&pick, &args(&direct(&sim)));
}

#[test]
fn a_router_killed_mid_servo_stops_the_arm_and_the_run_and_both_recover_when_it_is_back() {
    let router_port = free_port();
    let mut router = Router::start_at(router_port);
    let at = router.endpoint.clone();
    // Both sides are clients of the router, as on two machines (docs/cell-protocol.md).
    let sim = Sim::start_at("realtime", free_port(), &["--mode", "client", "--connect", &at]);
    let ws = Workspace::new();
    let reach = via(&router);
    let pick = taught_pick(&ws, &args(&reach));
    let observer = client_of(&router, &sim);
    let (mut killed, mut noticed) = (None, None);
    let done = watch(cellhost(&pick, &args(&reach)), |line| {
        if killed.is_none() && line.contains("ready in") {
            wait_twisting(&observer);
            router.kill();
            killed = Some(Instant::now());
        }
        if noticed.is_none() && line.contains("the cell vanished") {
            noticed = killed.map(|k| k.elapsed());
        }
    });
    let noticed = noticed.expect("the host said the cell vanished");
    eprintln!("the host noticed the lost router {noticed:?} after it died");
    assert_lost(&done, &ws);
    assert!(noticed < NOTICE, "the host took {noticed:?} to notice");
    // The cell, cut off from its controller mid-servo, stopped the arm on its own.
    let deadline = Instant::now() + Duration::from_secs(5);
    while !sim.log().contains("deadman") && Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(50));
    }
    assert!(
        sim.log().contains("deadman: no twist for 100 ms, arm stopping"),
        "the cell's deadman did not stop the arm:\n{}",
        sim.log()
    );

    // The router is back: the cell reconnects by itself; the arm is at rest; a new run works.
    let router = Router::start_at(router_port);
    let c = client_of(&router, &sim);
    let s = c.fresh_state(T).unwrap();
    assert!(
        s.mode == ArmMode::Idle && still(&s),
        "the arm is not at rest: {s:?}"
    );
    assert_picks(&pick, &args(&via(&router)));
}

#[test]
fn a_host_killed_mid_servo_leaves_the_arm_at_rest_and_no_file_half_written() {
    let sim = Sim::start("realtime");
    let c = sim.client();
    let ws = Workspace::new();
    let reach = direct(&sim);
    let pick = taught_pick(&ws, &args(&reach));
    let states = c.record_states().unwrap();
    let _ = c.events();

    let mut host = cellhost(&pick, &args(&reach))
        .stderr(Stdio::piped())
        .spawn()
        .expect("cellhost starts");
    let err = host.stderr.take().unwrap();
    for line in BufReader::new(err).lines().map_while(Result::ok) {
        eprintln!("{line}");
        if line.contains("ready in") {
            break;
        }
    }
    wait_twisting(&c);
    host.kill().expect("SIGKILL");
    let killed = Instant::now();
    host.wait().unwrap();

    // The cell's own deadman stopped the arm: the notice, then rest, in the cell's time.
    let deadline = killed + Duration::from_secs(5);
    let notice = loop {
        if let Some(e) = c.events().into_iter().find(|e| e.message.contains("deadman")) {
            break e;
        }
        assert!(
            Instant::now() < deadline,
            "no deadman notice from the cell:\n{}",
            sim.log()
        );
        std::thread::sleep(Duration::from_millis(20));
    };
    eprintln!("deadman notice {:?} after the kill", killed.elapsed());
    std::thread::sleep(Duration::from_millis(500));
    let seen = states.drain();
    let moving_before = seen
        .iter()
        .filter(|s| s.stamp_ns < notice.stamp_ns)
        .any(|s| !still(s));
    assert!(
        moving_before,
        "the arm was not moving when the host died: a test of nothing"
    );
    let rest = seen
        .iter()
        .find(|s| s.stamp_ns >= notice.stamp_ns && still(s))
        .expect("the arm came to rest after the notice");
    let stopping = Duration::from_nanos(rest.stamp_ns - notice.stamp_ns);
    eprintln!("at rest {stopping:?} (cell time) after the deadman fired");
    assert!(
        stopping <= DEADMAN,
        "the arm took {stopping:?} of cell time to stop after the deadman fired"
    );
    let last = seen.last().unwrap();
    assert!(still(last) && last.mode == ArmMode::Idle, "{last:?}");

    // Nothing in the workspace is half written: whole files, no temporary ones, and the
    // report says it did not finish.
    let report = ws.last_report();
    let outcome: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(report.join("outcome.json")).unwrap()).unwrap();
    assert_eq!(outcome["finished"], false, "{outcome}");
    assert!(
        outcome["error"].as_str().unwrap().contains("unfinished"),
        "{outcome}"
    );
    let log = std::fs::read_to_string(report.join("log.txt")).unwrap();
    assert!(log.ends_with('\n') && log.contains("ready in"), "{log}");
    for file in files(ws.path()) {
        let name = file.file_name().unwrap().to_string_lossy().to_string();
        assert!(!name.contains(".tmp"), "left half written: {}", file.display());
        match file.extension().and_then(|e| e.to_str()) {
            Some("png") => {
                image::open(&file).unwrap_or_else(|e| panic!("{}: {e}", file.display()));
            }
            Some("json") => {
                let text = std::fs::read_to_string(&file).unwrap();
                serde_json::from_str::<serde_json::Value>(&text)
                    .unwrap_or_else(|e| panic!("{}: {e}", file.display()));
            }
            _ => {}
        }
    }
    graspnet::demo::Demo::load(&ws.path().join("demos/green_triangle")).expect("the demonstration loads");

    // The cell needed nothing: the next run moves the arm.
    assert_picks(&pick, &args(&reach));
}

/// Every file under `dir`.
fn files(dir: &Path) -> Vec<PathBuf> {
    let mut out = vec![];
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            out.extend(files(&path));
        } else {
            out.push(path);
        }
    }
    out
}

/// Runs `cellhost run <program>` with the workspace `src` copied onto a filesystem of its own
/// (tmpfs in a private mount namespace, `unshare`) that has `leave` bytes free; returns the
/// run and the workspace as it was left (copied out into `out`).
fn run_on_full_disk(src: &Path, program: &str, sim: &Sim, leave: u64, out: &Path) -> e2e::Finished {
    let ws = out.join("mount");
    std::fs::create_dir_all(&ws).unwrap();
    let script = r#"set -e
mount -t tmpfs -o size=16m tmpfs "$WS"
cp -a "$SRC/." "$WS/"
avail=$(df --output=avail -B1 "$WS" | tail -1)
head -c $((avail - LEAVE)) /dev/zero > "$WS/filler" || true
set +e
"$CELLHOST" run "$WS/programs/$PROGRAM.yaml" --workspace "$WS" --connect "$AT"
rc=$?
rm -f "$WS/filler"
mkdir -p "$OUT/left" && cp -a "$WS/." "$OUT/left/"
exit $rc"#
        .replace("LEAVE", &leave.to_string());
    let mut c = Command::new("unshare");
    c.args(["--user", "--map-root-user", "--mount", "sh", "-c", &script])
        .env("WS", &ws)
        .env("SRC", src)
        .env("OUT", out)
        .env("PROGRAM", program)
        .env("CELLHOST", bin("cellhost"))
        .env("AT", &sim.endpoint);
    run(c)
}

#[test]
fn a_full_disk_fails_the_write_with_a_clear_error_and_keeps_the_previous_files() {
    let sim = Sim::start("lockstep");
    let ws = Workspace::new();
    let reach = direct(&sim);
    taught_pick(&ws, &args(&reach));
    let demo = ws.path().join("demos/green_triangle");
    let before: Vec<(PathBuf, Vec<u8>)> = files(&demo)
        .into_iter()
        .map(|f| {
            (
                f.strip_prefix(ws.path()).unwrap().to_path_buf(),
                std::fs::read(&f).unwrap(),
            )
        })
        .collect();

    // Teaching again with 64 KB left: the new demonstration does not fit.
    let out = tempfile::tempdir().unwrap();
    let done = run_on_full_disk(ws.path(), "teach", &sim, 64 << 10, out.path());
    assert_eq!(done.status.code(), Some(3), "{}", done.log);
    assert!(
        done.log.contains("demos/green_triangle") && done.log.contains("No space left on device"),
        "the error does not name the file and the cause:\n{}",
        done.log
    );
    let left = out.path().join("left");
    for (file, bytes) in &before {
        assert!(
            std::fs::read(left.join(file)).unwrap() == *bytes,
            "{} changed",
            file.display()
        );
    }
    for file in files(&left) {
        let name = file.file_name().unwrap().to_string_lossy().to_string();
        assert!(!name.contains(".tmp"), "left half written: {}", file.display());
    }

    // No room even for the report: refused before anything moves.
    let c = sim.client();
    let at = e2e::state_now(&c);
    let out = tempfile::tempdir().unwrap();
    let done = run_on_full_disk(ws.path(), "pick", &sim, 0, out.path());
    assert_eq!(done.status.code(), Some(3), "{}", done.log);
    assert!(
        done.log
            .contains("report folder cannot be written; nothing was sent to the cell")
            && done.log.contains("No space left on device"),
        "{}",
        done.log
    );
    let (a, b) = (at.ee_pose.xyz(), e2e::state_now(&c).ee_pose.xyz());
    let moved = ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt();
    assert!(moved < 1e-4, "the arm moved {moved} m");
}

/// A host killed outright while its child compiles a plugin leaves no compiler running on
/// the controller's cores (the child notices its parent is gone and exits).
#[test]
fn a_killed_host_leaves_no_plugin_compiler_behind() {
    let cache = tempfile::tempdir().unwrap();
    let wasm = e2e::root().join("target/plugins/vision-grasp/vision-grasp.wasm");
    // A stand-in for the host: a shell that starts the compiler, says its pid, and waits.
    let mut host = Command::new("sh")
        .arg("-c")
        .arg(r#""$0" compile-plugin --cache "$1" "$2" & echo $!; wait"#)
        .arg(bin("cellhost"))
        .arg(cache.path())
        .arg(&wasm)
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let mut line = String::new();
    BufReader::new(host.stdout.take().unwrap())
        .read_line(&mut line)
        .unwrap();
    let child = PathBuf::from(format!("/proc/{}", line.trim()));
    std::thread::sleep(Duration::from_millis(500));
    assert!(child.exists(), "the compiler ended at once");
    host.kill().unwrap();
    host.wait().unwrap();
    let killed = Instant::now();
    // A zombie (reaped by init soon after) counts as gone.
    let alive = || {
        std::fs::read_to_string(child.join("stat"))
            .is_ok_and(|s| !s.split(") ").nth(1).unwrap_or("").starts_with('Z'))
    };
    while alive() {
        assert!(
            killed.elapsed() < Duration::from_secs(3),
            "the compiler outlived its host by 3 s"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}
