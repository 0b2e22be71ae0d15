//! What the host does when things go wrong: the camera stops, a plugin fails, Ctrl-C, a program
//! is invalid (the cell, the router or the host dying: faults.rs). Real processes, judged by
//! what the cell saw and by the host's exit and log.

use cell_protocol::{ArmMode, ClockRequest};
use e2e::{Sim, Workspace, cellhost_run, root, run, watch};
use std::path::PathBuf;
use std::time::{Duration, Instant};

/// Teaches the green triangle and writes a program that shuffles the table and picks it with
/// the classical plugin, which needs no training: these tests are about the cell, not the model.
fn taught_pick(sim: &Sim, ws: &Workspace) -> PathBuf {
    ws.teach(sim, "green_triangle");
    ws.program(
        "pick",
        "  - {call: sim_shuffle, with: {object: green_triangle, seed: 3}}\n  - {call: pick, with: {object: green_triangle, plugin: template-match, timeout_s: 120}}\n",
    )
}

#[test]
fn a_camera_that_stops_mid_servo_stops_the_arm_with_a_stale_error() {
    let sim = Sim::start("realtime");
    let c = sim.client();
    let ws = Workspace::new();
    let pick = taught_pick(&sim, &ws);
    let mut stopped = None;
    let done = watch(cellhost_run(&pick, &sim, &[]), |line| {
        if stopped.is_none() && line.contains("ready in") {
            // The loop runs a little, then the camera stops publishing; the cell lives on.
            std::thread::sleep(Duration::from_millis(800));
            c.sim_clock(ClockRequest::camera(false), e2e::T).unwrap();
            stopped = Some(Instant::now());
        }
    });
    let gone = stopped.expect("the servo phase started").elapsed();
    eprintln!("the host ended {gone:?} after the camera stopped");
    assert_eq!(done.status.code(), Some(3), "{}", done.log);
    assert!(
        done.log.contains("the frame stream is stale") && done.log.contains("the arm was stopped"),
        "no clear error:\n{}",
        done.log
    );
    assert!(gone < Duration::from_secs(2), "the host took {gone:?} to stop");
    // Stopped from servo speed, the arm comes to rest within a second of the cell's time.
    // The cell's clock, not the wall's: a loaded machine runs the realtime sim slower than
    // the wall. (In CI the joints still turned at 0.016 rad/s after that second: the IK's
    // posture pull kept them creeping with the tool still. An idle arm no longer pulls.)
    let s = c.state(e2e::T).unwrap();
    assert_eq!(s.mode, ArmMode::Idle, "the arm is not stopped: {s:?}");
    let deadline_ns = s.stamp_ns + 1_000_000_000;
    let wall_cap = Instant::now() + Duration::from_secs(10);
    loop {
        let s = c.fresh_state(e2e::T).unwrap();
        if s.dq.iter().all(|v| v.abs() < 0.01) {
            break;
        }
        assert!(
            s.stamp_ns < deadline_ns && Instant::now() < wall_cap,
            "the arm still moves a second after the stop: {s:?}"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// A workspace where every block but the pink star is taught and trained (empty files: an
/// invalid program must fail before anything reads them).
fn corpus_workspace(ws: &Workspace) {
    for b in e2e::cell().blocks.iter().filter(|b| b.name != "pink_star") {
        let demo = ws.path().join("demos").join(&b.name);
        std::fs::create_dir_all(&demo).unwrap();
        std::fs::write(demo.join("demo.yaml"), "").unwrap();
        std::fs::create_dir_all(ws.path().join("models")).unwrap();
        std::fs::write(ws.path().join(format!("models/{}.onnx", b.name)), "").unwrap();
    }
}

#[test]
fn an_invalid_program_is_refused_with_its_errors_and_nothing_moves() {
    let sim = Sim::start("realtime");
    let c = sim.client();
    let ws = Workspace::new();
    corpus_workspace(&ws);
    let before = c.fresh_state(e2e::T).unwrap();
    let moved = |p: &cell_protocol::Pose| {
        let (a, b) = (p.xyz(), before.ee_pose.xyz());
        (0..3).map(|i| (a[i] - b[i]).abs()).fold(0.0, f64::max)
    };
    let dir = root().join("host/skill-lang/tests/invalid");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "yaml"))
        .collect();
    files.sort();
    assert!(files.len() >= 10);
    let skills = root().join("skills").display().to_string();
    let workspace = ws.path().display().to_string();
    for f in &files {
        let text = std::fs::read_to_string(f).unwrap();
        let cmd = cellhost_run(f, &sim, &["--skills", &skills, "--workspace", &workspace]);
        let done = run(cmd);
        assert_eq!(done.status.code(), Some(1), "{}:\n{}", f.display(), done.log);
        for e in text.lines().filter_map(|l| l.strip_prefix("# expect: ")) {
            // The position may be in a skill the program uses: match position and message
            // (an expectation without a position matches the message anywhere).
            let at = match e.starts_with(|c: char| c.is_ascii_digit()) {
                true => format!(":{e}"),
                false => e.to_string(),
            };
            assert!(
                done.log.contains(&at),
                "{}: no `{at}` in\n{}",
                f.display(),
                done.log
            );
        }
        assert!(done.log.contains("nothing was sent to the cell"), "{}", done.log);
        // The cell runs on its own clock; had anything been commanded, it would show.
        let s = c.fresh_state(e2e::T).unwrap();
        assert_eq!(
            s.mode,
            ArmMode::Idle,
            "{}: the arm was commanded: {s:?}",
            f.display()
        );
        assert!(moved(&s.ee_pose) < 1e-4, "{}: the arm moved: {s:?}", f.display());
        assert!(s.stamp_ns > before.stamp_ns, "the cell's clock stood still");
    }
    // A valid program whose plugin is not installed: refused too, not failed at the servo
    // with the arm out at its pre-grasp pose.
    let pick = ws.program(
        "pick-uninstalled",
        "  - {call: pick, with: {object: red_cube, plugin: template-match}}\n",
    );
    let empty = ws.path().join("no-plugins");
    std::fs::create_dir_all(&empty).unwrap();
    let empty = empty.display().to_string();
    let args = [
        "--skills",
        &skills,
        "--workspace",
        &workspace,
        "--plugins",
        &empty,
    ];
    let done = run(cellhost_run(&pick, &sim, &args));
    assert_eq!(done.status.code(), Some(1), "{}", done.log);
    assert!(
        done.log.contains("pick-uninstalled.yaml:")
            && done.log.contains("the plugin `template-match` is not installed")
            && done.log.contains("nothing was sent to the cell"),
        "{}",
        done.log
    );
    let s = c.fresh_state(e2e::T).unwrap();
    assert!(
        s.mode == ArmMode::Idle && moved(&s.ee_pose) < 1e-4,
        "the arm moved: {s:?}"
    );
    assert!(
        !ws.path().join("reports").exists(),
        "an invalid program started a run"
    );
}

#[test]
fn ctrl_c_stops_the_arm_and_ends_the_run_with_a_report() {
    let sim = Sim::start("realtime");
    let c = sim.client();
    let ws = Workspace::new();
    let program = ws.program(
        "long",
        "  - {call: move_to, with: {pose: home}}\n  - {call: move_by, with: {dx: 0.1, speed: 0.01}}\n",
    );
    let mut cmd = cellhost_run(&program, &sim, &[]);
    cmd.stderr(std::process::Stdio::piped());
    let mut child = cmd.spawn().unwrap();
    let err = child.stderr.take().unwrap();
    let mut log = String::new();
    let mut sent = None;
    use std::io::BufRead;
    for line in std::io::BufReader::new(err).lines().map_while(Result::ok) {
        eprintln!("{line}");
        if sent.is_none() && line.contains("move_by") {
            // A slow move is under way: the operator presses Ctrl-C.
            std::thread::sleep(Duration::from_millis(500));
            let ok = std::process::Command::new("kill")
                .args(["-INT", &child.id().to_string()])
                .status()
                .unwrap();
            assert!(ok.success());
            sent = Some(Instant::now());
        }
        log.push_str(&line);
        log.push('\n');
    }
    let status = child.wait().unwrap();
    let took = sent.expect("the move started").elapsed();
    assert_eq!(status.code(), Some(130), "{log}");
    assert!(log.contains("interrupted (Ctrl-C)"), "{log}");
    assert!(took < Duration::from_secs(2), "Ctrl-C took {took:?}");
    // The move was cut short and the arm holds still where it stopped.
    std::thread::sleep(Duration::from_millis(300));
    let a = c.fresh_state(e2e::T).unwrap();
    std::thread::sleep(Duration::from_millis(300));
    let b = c.fresh_state(e2e::T).unwrap();
    let home = sim.cell.poses["home"].xyz;
    let gone = a.ee_pose.xyz()[0] - home[0];
    assert!(gone < 0.05, "the move went on to {gone:.3} m of its 0.1 m");
    let drift = (b.ee_pose.xyz()[0] - a.ee_pose.xyz()[0]).abs();
    assert!(
        drift < 1e-3,
        "the arm still moves after Ctrl-C ({drift} m in 0.3 s)"
    );
    let outcome = std::fs::read_to_string(ws.last_report().join("outcome.json")).unwrap();
    assert!(outcome.contains("interrupted"), "{outcome}");
}

#[test]
fn a_plugin_that_fails_mid_servo_stops_the_arm_and_fails_the_step() {
    let sim = Sim::start("lockstep");
    let ws = Workspace::new();
    ws.teach(&sim, "teal_pentagon");
    // A plugin that misbehaves on request, installed under its own name.
    let plugins = ws.path().join("plugins");
    e2e::install_plugin(
        &plugins,
        "plugins/testing/misbehave/plugin.yaml",
        "misbehave.wasm",
    );
    let plugins = plugins.display().to_string();
    // A servo step with the plugin misbehaving as `mode` asks (`more`: further settings of the
    // step): the step fails. Its log.
    let failed_servo = |mode: &str, more: &str| {
        let program = ws.program(
            &format!("servo-{mode}"),
            &format!("  - {{call: servo, with: {{object: teal_pentagon, plugin: misbehave, config: {mode}{more}}}}}\n"),
        );
        let done = run(cellhost_run(&program, &sim, &["--plugins", &plugins]));
        assert_eq!(done.status.code(), Some(3), "{mode}:\n{}", done.log);
        done.log
    };
    for (mode, reason) in [
        ("trap", "trapped"),
        ("nan", "invalid answer"),
        ("bomb", "memory limit"),
    ] {
        let log = failed_servo(mode, "");
        assert!(
            log.contains("the plugin failed, arm stopped")
                && log.contains("misbehave")
                && log.to_lowercase().contains(reason),
            "{mode}: the log does not name the plugin and `{reason}`:\n{log}"
        );
        let s = e2e::state_now(&sim.client());
        assert_eq!(s.mode, ArmMode::Idle, "{mode}: the arm is not stopped: {s:?}");
    }

    // A plugin that never sees the target: the servo looks from four look-outs 5 cm around
    // where it started, then fails the step, the arm still at the last look-out.
    let before = e2e::state_now(&sim.client()).ee_pose.xyz();
    let log = failed_servo("read", "");
    assert_eq!(log.matches("not seen yet: looking from").count(), 4, "{log}");
    assert!(
        log.contains("not seen from where the servo started nor from the 4 look-outs 5 cm around it"),
        "{log}"
    );
    let s = e2e::state_now(&sim.client());
    assert_eq!(s.mode, ArmMode::Idle, "the arm is not stopped: {s:?}");
    let after = s.ee_pose.xyz();
    let moved = [after[0] - before[0], after[1] - before[1], after[2] - before[2]];
    assert!(
        moved[0].abs() < 0.003 && (moved[1] + 0.05).abs() < 0.003 && moved[2].abs() < 0.003,
        "the last look-out is 5 cm in -y of the start: moved {moved:?}"
    );

    // A plugin that always asks for a further turn the same way: past 95 degrees from home
    // the wrist turns half a revolution instead of running joint 7 into its limit, and the
    // step fails at its timeout with the tool inside the wrist's range.
    let log = failed_servo("turn", ", timeout_s: 10");
    assert!(
        log.contains("the wrist turns half a revolution") && log.contains("not aligned within 10 s"),
        "{log}"
    );
    let yaw = e2e::state_now(&sim.client()).ee_pose.yaw().to_degrees();
    assert!(
        yaw.abs() < 96.0,
        "the tool is past the wrist's reach: yaw {yaw:.1}"
    );
}

/// At the near left corner of the layout area, a descent at yaw -90 needs joint 7 past its
/// range (the cell refuses it before moving); the same grasp half a revolution round, at +90,
/// it reaches. The descent goes that way round and says so.
#[test]
fn a_descent_out_of_reach_at_one_turn_goes_half_a_revolution_round() {
    let sim = Sim::start("lockstep");
    let ws = Workspace::new();
    let program = ws.program(
        "corner",
        "  - {call: move_to, with: {pose: {xyz: [0.333, 0.246, 0.35], yaw_deg: -90}}}\n  - {call: descend, with: {height: 0.015}}\n",
    );
    let r = run(cellhost_run(&program, &sim, &[]));
    assert!(r.status.success(), "{}", r.log);
    assert!(
        r.log.contains("the cell cannot reach")
            && r.log.contains("the gripper turns half a revolution, to 90.0 deg"),
        "{}",
        r.log
    );
    let p = e2e::state_now(&sim.client()).ee_pose;
    let [x, y, z] = p.xyz();
    assert!(
        (x - 0.333).hypot(y - 0.246) < 0.002 && (z - 0.015).abs() < 0.002,
        "the tool is at ({x:.3}, {y:.3}, {z:.3})"
    );
    assert!(
        (p.yaw().to_degrees() - 90.0).abs() < 1.0,
        "yaw {:.1}",
        p.yaw().to_degrees()
    );
}
