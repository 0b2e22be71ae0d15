//! What hard negatives buy: on held-out scenes (the cross moved and turned, other blocks
//! around it, rendered by the simulator with ground truth) the model trained with them finds
//! the orange cross where the paper's labels alone answer on its arms, its shadows and the
//! table (docs/graspnet.md, "Hard negatives").

use e2e::{Sim, Workspace, bin, cellhost_run, root, run};
use std::path::Path;
use std::process::Command;

const SCENES: usize = 16;

/// First answers right (within 8 px of the aim, at the right turn) out of `SCENES`.
fn right_answers(ws: &Path, model: &Path) -> usize {
    let json = model.with_extension("detect.jsonl");
    let detect = Command::new(bin("cellhost"))
        .args(["eval", "detect"])
        .arg(ws.join("scenes/orange_cross"))
        .arg("--model")
        .arg(model)
        .arg("--demo")
        .arg(ws.join("demos/orange_cross"))
        .arg("--plugin")
        .arg(root().join("target/wasm32-wasip2/release/vision_grasp.wasm"))
        .arg("--json")
        .arg(&json)
        .output()
        .unwrap();
    // Exit 2 says "not all right"; anything else is a failure of the harness itself.
    assert!(matches!(detect.status.code(), Some(0 | 2)), "{detect:?}");
    let lines: Vec<serde_json::Value> = std::fs::read_to_string(&json)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), SCENES, "one answer per scene");
    lines.iter().filter(|l| l["right"] == true).count()
}

fn train(ws: &Path, name: &str, extra: &[&str]) -> std::path::PathBuf {
    let out = ws.join(name);
    let trained = Command::new(bin("graspnet"))
        .args([
            "train",
            "--object",
            "orange_cross",
            "--recipe",
            "multi",
            "--no-test",
        ])
        .arg("--demos")
        .arg(ws.join("demos"))
        .arg("--out")
        .arg(&out)
        .args(extra)
        .output()
        .unwrap();
    assert!(trained.status.success(), "{name}: {trained:?}");
    out.join("orange_cross.onnx")
}

#[test]
fn hard_negatives_find_the_cross_in_held_out_scenes_where_the_papers_labels_miss_it() {
    // The cross taught here, by the simulator's operator (the scenes need its ground truth);
    // the nine other blocks are the fixture demonstrations, for the multi recipe's negatives.
    let sim = Sim::start("lockstep");
    let ws = Workspace::new();
    let fixtures = root().join("graspnet/tests/fixtures/demos");
    for entry in std::fs::read_dir(&fixtures).unwrap() {
        let from = entry.unwrap().path();
        let name = from.file_name().unwrap().to_owned();
        if name == "orange_cross" {
            continue;
        }
        let to = ws.path().join("demos").join(&name);
        std::fs::create_dir_all(&to).unwrap();
        for f in ["demo.yaml", "frame.png"] {
            std::fs::copy(from.join(f), to.join(f)).unwrap();
        }
    }
    let teach = ws.program(
        "teach-cross",
        "  - {call: teach, with: {object: orange_cross, by: sim_operator}}\n",
    );
    let done = run(cellhost_run(&teach, &sim, &[]));
    assert!(done.status.success(), "teaching failed:\n{}", done.log);
    let recorded = run({
        let mut c = Command::new(bin("cellhost"));
        c.args(["eval", "scenes", "--object", "orange_cross"])
            .args(["--count", &SCENES.to_string()])
            .arg("--workspace")
            .arg(ws.path())
            .args(["--connect", &sim.endpoint]);
        c
    });
    assert!(recorded.status.success(), "{}", recorded.log);
    drop(sim);

    // Same seed (0), same data, same iterations: only the mining differs.
    let plain = right_answers(ws.path(), &train(ws.path(), "plain", &["--no-hard-negatives"]));
    let hard = right_answers(ws.path(), &train(ws.path(), "hard", &[]));
    eprintln!("held-out first answers right: {hard}/{SCENES} hard negatives, {plain}/{SCENES} without");
    // Measured on this cell: 15 of 16 against 7 (40 scenes: 38 against 17).
    assert!(
        hard >= 13 && hard >= plain + 4,
        "held-out first answers right: {hard}/{SCENES} with hard negatives, {plain}/{SCENES} without"
    );
}
