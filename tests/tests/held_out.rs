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

    // Same seeds, same data, same iterations: only the mining differs. Three seeds, because
    // one seed's model can do well or badly on these scenes either way (docs/evaluation.md,
    // "The training seed"): the build that made the step by hand moved seed 0's plain model
    // from 7 to 13 of 16.
    let (mut plain, mut hard) = (0, 0);
    for seed in ["0", "1", "2"] {
        let p = right_answers(
            &ws,
            &train(
                ws.path(),
                &format!("plain-{seed}"),
                &["--seed", seed, "--no-hard-negatives"],
            ),
        );
        let h = right_answers(&ws, &train(ws.path(), &format!("hard-{seed}"), &["--seed", seed]));
        eprintln!(
            "seed {seed}: held-out first answers right: {h}/{SCENES} hard negatives, {p}/{SCENES} without"
        );
        (plain, hard) = (plain + p, hard + h);
    }
    let of = 3 * SCENES;
    eprintln!("held-out first answers right: {hard}/{of} hard negatives, {plain}/{of} without");
    // Measured on this cell: 35 of 48 against 23 (seed by seed 15/13, 16/7, 4/3).
    assert!(
        hard >= of / 2 && hard >= plain + 6,
        "held-out first answers right: {hard}/{of} with hard negatives, {plain}/{of} without"
    );
}
