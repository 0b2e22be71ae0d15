//! What hard negatives buy: on held-out scenes (the cross moved and turned, other blocks
//! around it, rendered by the simulator with ground truth) the model trained with them finds
//! the orange cross where the paper's labels alone answer on its arms, its shadows and the
//! table (docs/graspnet.md, "Hard negatives").

use e2e::{Sim, Workspace, bin, root};
use std::path::Path;
use std::process::Command;

const SCENES: usize = 16;

/// First answers right (within 8 px of the aim, at the right turn) out of `SCENES`.
fn right_answers(ws: &Workspace, model: &Path) -> usize {
    let json = model.with_extension("detect.jsonl");
    let detect = ws.detect("orange_cross", model, &json);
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
    ws.teach(&sim, "orange_cross");
    ws.record_scenes(&sim, "orange_cross", SCENES);
    drop(sim);

    // Same seed (0), same data, same iterations: only the mining differs.
    let plain = right_answers(&ws, &train(ws.path(), "plain", &["--no-hard-negatives"]));
    let hard = right_answers(&ws, &train(ws.path(), "hard", &[]));
    eprintln!("held-out first answers right: {hard}/{SCENES} hard negatives, {plain}/{SCENES} without");
    // Measured on this cell: 15 of 16 against 7 (40 scenes: 38 against 17).
    assert!(
        hard >= 13 && hard >= plain + 4,
        "held-out first answers right: {hard}/{SCENES} with hard negatives, {plain}/{SCENES} without"
    );
}
