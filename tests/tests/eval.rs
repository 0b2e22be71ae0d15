//! `cellhost eval`: held-out scenes carry the simulator's ground truth, and the detection score
//! and the grasp-success episodes are computed from it, so that a model that knows nothing
//! scores nothing.

use e2e::{Sim, Workspace, bin};
use std::process::Command;
use std::time::{Duration, Instant};

#[test]
fn scenes_and_episodes_are_judged_by_the_truth_and_an_untrained_model_scores_nothing() {
    let sim = Sim::start("lockstep");
    let ws = Workspace::new();
    // This simulator waits up to 20 s on each frame for a command: the teaching's frame and
    // the scenes' are asked for with one, so none of them lasts such a wait (until
    // 2026-12-25 the pentagon's demonstration frame did: its rise to the hover pose ends
    // where the next frame is not yet due).
    let stalled = |what: &str, took: Duration| {
        assert!(
            took < Duration::from_secs(15),
            "{what} waited out the lockstep timeout: {took:?}"
        )
    };
    let t = Instant::now();
    ws.teach(&sim, "teal_pentagon");
    stalled("teaching", t.elapsed());
    ws.teach(&sim, "red_cube");
    let t = Instant::now();
    let dir = ws.record_scenes(&sim, "red_cube", 4);
    stalled("four scenes", t.elapsed());
    let scenes = graspnet::scene::load(&dir).unwrap();
    assert_eq!(scenes.len(), 4);
    let twin = sim.cell.block("red_cube").unwrap().lookalike.clone().unwrap();
    for s in &scenes {
        assert!(s.moved_m[0].hypot(s.moved_m[1]) <= 0.08 + 1e-9, "{s:?}");
        assert!(s.turned_on_table_deg.abs() <= 45.0, "{s:?}");
        assert!(s.others.contains(&twin), "no look-alike beside it: {s:?}");
        // The truth is where the block is in the picture: red under its pixel.
        let img = image::open(dir.join(&s.frame)).unwrap().to_rgb8();
        let p = img.get_pixel(s.block_pixel[0] as u32, s.block_pixel[1] as u32);
        assert!(
            p[0] > 150 && p[1] < 80 && p[2] < 80,
            "{}: {p:?} at the block",
            s.frame
        );
    }

    // Random weights: pointing within 8 px of the aim and at the right turn is not chance.
    let model = ws.path().join("untrained.onnx");
    let exported = Command::new(bin("graspnet"))
        .args(["export", "--object", "red_cube", "--seed", "3", "--out"])
        .arg(&model)
        .output()
        .unwrap();
    assert!(exported.status.success(), "{exported:?}");
    let json = ws.path().join("detect.jsonl");
    let detect = ws.detect("red_cube", &model, &json);
    let out = String::from_utf8_lossy(&detect.stdout);
    assert_eq!(detect.status.code(), Some(2), "not all right, exit 2:\n{out}");
    assert!(out.contains("0/4 right"), "{out}");
    let lines: Vec<serde_json::Value> = std::fs::read_to_string(&json)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 4);
    assert!(lines.iter().all(|l| l["right"] == false));

    // Episodes with that model: nothing held, each failure with its reason, a summary, and an
    // interrupted evaluation resumed (a second call with one more seed runs only that one).
    std::fs::create_dir_all(ws.path().join("models")).unwrap();
    std::fs::copy(&model, ws.path().join("models/red_cube.onnx")).unwrap();
    let episodes = |n: &str| {
        let mut c = Command::new(bin("cellhost"));
        c.args(["eval", "episodes", "--objects", "red_cube", "--episodes", n])
            .arg("--workspace")
            .arg(ws.path())
            .args(["--connect", &sim.endpoint]);
        c.output().unwrap()
    };
    let first = episodes("1");
    assert_eq!(first.status.code(), Some(2), "{first:?}");
    let second = episodes("2");
    assert_eq!(second.status.code(), Some(2), "{second:?}");
    let out = ws.path().join("eval/vision-grasp");
    let lines: Vec<serde_json::Value> = std::fs::read_to_string(out.join("episodes.jsonl"))
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    let seeds: Vec<u64> = lines.iter().map(|l| l["seed"].as_u64().unwrap()).collect();
    assert_eq!(seeds, [0, 1], "resumed, not run again: {lines:?}");
    for l in &lines {
        assert_eq!(l["success"], false, "{l}");
        assert!(l["reason"].as_str().is_some_and(|r| !r.is_empty()), "{l}");
        // What was evaluated: the cell's clock; no recipe for a model without a card.
        assert_eq!(l["clock"], "lockstep", "{l}");
        assert!(l["recipe"].is_null(), "{l}");
    }
    let summary = std::fs::read_to_string(out.join("summary.md")).unwrap();
    assert!(
        summary.contains("| red_cube | vision-grasp, lockstep | 2 | 0 | 0%"),
        "{summary}"
    );
    // And the cube lies on the table, not in the fingers.
    let truth = sim.truth(&sim.client(), "red_cube");
    assert!(!truth.grasped, "{truth:?}");
}
