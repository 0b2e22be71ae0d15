//! The training seed no longer decides: on held-out scenes (the cross moved and turned, other
//! blocks around it, rendered by the simulator with ground truth) every seed's model of the
//! orange cross finds it (its first answer on the cross; how many within 8 px of the aim
//! rather than on an arm differs with the kernels' instruction set), where the training before the other frames' negatives and the
//! check after training (its hard negatives mined on the cross's own frame only) answered,
//! for some seeds, on the table's grain and other blocks' shadows (docs/graspnet.md, "The
//! other frames' table, and the check after training").

use e2e::{Sim, Workspace, bin, root};
use std::path::Path;
use std::process::Command;

const SCENES: usize = 16;

/// A first answer this far from the cross's aim is not on the cross (60 mm across: its arms
/// reach about 55 px from the centre in these frames): the model answered on something else.
const OFF_THE_CROSS_PX: f64 = 70.0;

/// How a model's first answers went on the `SCENES` scenes.
struct Answers {
    /// Within 8 px of the aim, at the right turn.
    right: usize,
    /// Seen, and on the cross (within `OFF_THE_CROSS_PX` of its aim): where the pick's
    /// `centre_on` moves onto the grasp point from the cross's outline.
    on: usize,
    /// Seen (a score the servo acts on) but pointing off the cross: the failure that makes a
    /// pick close on nothing. A "not seen" answer (under the servo's floor) moves nothing
    /// and is only a wrong answer.
    off: Vec<String>,
}

fn answers(ws: &Workspace, model: &Path) -> Answers {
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
    let off = lines
        .iter()
        .filter(|l| l["seen"] == true && l["position_error_px"].as_f64().unwrap() > OFF_THE_CROSS_PX)
        .map(|l| {
            format!(
                "{} ({:.0} px, score {:.2})",
                l["frame"], l["position_error_px"], l["score"]
            )
        })
        .collect();
    Answers {
        right: lines.iter().filter(|l| l["right"] == true).count(),
        on: lines
            .iter()
            .filter(|l| l["seen"] == true && l["position_error_px"].as_f64().unwrap() <= OFF_THE_CROSS_PX)
            .count(),
        off,
    }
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
fn hard_negatives_find_the_cross_in_held_out_scenes_whatever_the_training_seed() {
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

    // One training per seed (no retry: this measures the training, not the check's second
    // chance). The recipe from before the other frames' negatives (`--own-frame-only`) is not
    // trained here: the suite asserts today's (its figures by seed are in docs/graspnet.md).
    let now: Vec<Answers> = ["0", "1", "2"]
        .iter()
        .map(|seed| {
            let model = train(
                ws.path(),
                &format!("now-{seed}"),
                &["--seed", seed, "--attempts", "0"],
            );
            let n = answers(&ws, &model);
            eprintln!(
                "seed {seed}: first answers right {}/{SCENES} (on the cross {}, off it: {:?})",
                n.right, n.on, n.off
            );
            n
        })
        .collect();
    let right: Vec<usize> = now.iter().map(|a| a.right).collect();
    // Measured on this cell (2026-12-21, 2 cores), right by seed: 16, 16, 16 when this test
    // ran alone, 16, 16, 13 inside the whole suite (the same each time; why the two differ is
    // open); the recipe before: 16, 13, 13 and 15, 16, 11. Today's misses are near the cross
    // or not seen (score under 0.5: no descent); before, seed 2 answered 0.92-0.96 on the
    // table 130 px away, the outside run's failure.
    for (seed, n) in now.iter().enumerate() {
        assert!(
            n.off.is_empty(),
            "seed {seed}: first answers off the cross: {:?} (right by seed {right:?})",
            n.off
        );
    }
    // On the cross, not right: on this AVX-512 machine (2026-12-24, the kernels' avx512
    // path) seeds 1 and 2 answered right 12 and 5 of 16, their misses on an arm 30-37 px from
    // the aim at the right turn (seed 2: 2 not seen), where the AVX2 path's models answered
    // right in most scenes: the same recipe, other rounding, other models. The pick recovers
    // an answer on an arm (`centre_on`, tests/tests/confirm.rs); one off the cross it cannot.
    let on: Vec<usize> = now.iter().map(|n| n.on).collect();
    assert!(
        on.iter().all(|&n| n >= SCENES / 2),
        "every seed's model must see the cross in most scenes: on it in {on:?} of {SCENES} (right {right:?})"
    );
}
