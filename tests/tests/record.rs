//! A run's MCAP recording (docs/recordings.md): a pick records the frames its plugin saw,
//! the plugin's answers, maps and peaks, the commands, the robot's state and the log; Foxglove's
//! own reader decodes every message with the schemas the file carries; `cellhost replay`
//! shows the frames to the plugin again and finds every answer the same, and finds where
//! other settings answer differently.

use e2e::{Sim, Workspace, bin, cellhost_run, root, run};
use std::process::Command;

const PICK: &str = "  - {call: sim_shuffle, with: {object: green_triangle, offset_m: 0.05, turn_deg: 30, others: 2, seed: 11}}\n  - {call: pick, with: {object: green_triangle, plugin: template-match, timeout_s: 120}}\n";

fn replay(recording: &std::path::Path, extra: &[&str]) -> (Option<i32>, String) {
    let out = Command::new(bin("cellhost"))
        .arg("replay")
        .arg(recording)
        .args(extra)
        .output()
        .expect("cellhost replay runs");
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    (out.status.code(), text)
}

#[test]
fn a_pick_is_recorded_for_foxglove_and_replayed_with_the_same_answers() {
    let sim = Sim::start("lockstep");
    let ws = Workspace::new();
    ws.teach(&sim, "green_triangle");
    let done = run(cellhost_run(&ws.program("pick", PICK), &sim, &[]));
    assert!(done.status.success(), "the pick failed:\n{}", done.log);
    let report = ws.last_report();
    let mcap = report.join("run.mcap");
    assert!(mcap.exists(), "no run.mcap in {}", report.display());
    assert!(done.log.contains("recording: "), "{}", done.log);

    // What the servo phase did, by its own record, and what the recording holds of it.
    let servo: serde_json::Value = serde_json::from_slice(
        &std::fs::read(report.join("servo-green_triangle-1.json")).expect("the servo's record"),
    )
    .unwrap();
    let steps = servo["steps"].as_u64().unwrap() as usize;
    let rec = recording::read(&mcap).unwrap();
    assert!(rec.cut_short.is_none(), "{:?}", rec.cut_short);
    let servos = rec.servos();
    assert_eq!(servos.len(), 1);
    assert_eq!(servos[0].session["plugin"], "template-match");
    assert_eq!(servos[0].steps.len(), steps);
    for (i, s) in servos[0].steps.iter().enumerate() {
        let f = s
            .frame
            .as_ref()
            .unwrap_or_else(|| panic!("step {} has no frame", i + 1));
        assert_eq!((f.width(), f.height()), (640, 480));
    }
    let last = &servos[0].steps[steps - 1].answer["answer"];
    assert_eq!(last["aligned"], true, "{last}");

    // Foxglove's reader, with the file's own schemas.
    let python = root().join(".venv/bin/python");
    let out = Command::new(&python)
        .arg(root().join("tests/python/read_recording.py"))
        .arg(&mcap)
        .output()
        .expect("the venv's python (cargo xtask setup)");
    assert!(
        out.status.success(),
        "Foxglove's reader failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let seen: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let count = |t: &str| seen["topics"][t].as_u64().unwrap_or(0) as usize;
    assert_eq!(count("/wrist/image"), steps, "{seen}");
    assert_eq!(count("/plugin/answer"), steps, "{seen}");
    for t in [
        "/plugin/session",
        "/plugin/heatmap",
        "/plugin/peak",
        "/cell/command",
        "/cell/state",
        "/tf",
        "/log",
        "/program/step",
    ] {
        assert!(count(t) > 0, "nothing on {t}: {seen}");
    }
    for (t, schema) in [
        ("/wrist/image", "foxglove.CompressedImage"),
        ("/plugin/heatmap", "foxglove.RawImage"),
        ("/plugin/peak", "foxglove.ImageAnnotations"),
        ("/tf", "foxglove.FrameTransform"),
        ("/log", "foxglove.Log"),
    ] {
        assert_eq!(seen["schemas"][t][0], schema, "{seen}");
        assert_eq!(seen["schemas"][t][1], "protobuf", "{seen}");
    }
    assert_eq!(seen["frame_sizes"], serde_json::json!([[640, 480]]), "{seen}");
    assert_eq!(
        seen["indexed"], true,
        "a finished recording has its index: {seen}"
    );
    // The tool went down to the block and back up: the states span the descent.
    let z = &seen["tool_z"];
    assert!(z[1].as_f64().unwrap() - z[0].as_f64().unwrap() > 0.1, "{seen}");

    // The same plugin on the same frames: the same answers, step by step.
    let (code, text) = replay(&mcap, &[]);
    assert_eq!(code, Some(0), "{text}");
    assert!(
        text.contains(&format!("{steps} steps compared, 0 differ")),
        "{text}"
    );
    // Other settings (centred means within 60 px): the plugin says aligned where it did not.
    let (code, text) = replay(&mcap, &["--config", r#"{"tolerance_px": 60}"#]);
    assert_eq!(code, Some(2), "{text}");
    assert!(text.contains("aligned false -> true"), "{text}");
}

#[test]
fn no_record_makes_no_recording_and_a_bad_recording_path_moves_nothing() {
    let sim = Sim::start("lockstep");
    let ws = Workspace::new();
    let home = ws.program("home", "  - {call: move_to, with: {pose: home}}\n");
    let done = run(cellhost_run(&home, &sim, &["--no-record"]));
    assert!(done.status.success(), "{}", done.log);
    assert!(!ws.last_report().join("run.mcap").exists());

    let c = sim.client();
    let before = e2e::state_now(&c).ee_pose;
    let away = ws.program(
        "away",
        "  - {call: move_to, with: {pose: {xyz: [0.45, 0.1, 0.35], yaw_deg: 0}}}\n",
    );
    let nowhere = ws.path().join("no-such-folder/run.mcap");
    let refused = run(cellhost_run(
        &away,
        &sim,
        &["--record", nowhere.to_str().unwrap()],
    ));
    assert!(!refused.status.success());
    assert!(
        refused.log.contains("no-such-folder") && refused.log.contains("nothing was sent to the cell"),
        "{}",
        refused.log
    );
    let after = e2e::state_now(&c).ee_pose;
    let moved = before
        .xyz()
        .iter()
        .zip(after.xyz())
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(moved < 1e-3, "the arm moved {moved} m");
}
