//! `cargo xtask eval --quick`, the smoke test of the whole evaluation: teach, train with the
//! train skill's defaults, the paper's protocol, held-out scenes and answers, episodes, and
//! the compact record from which the report's tables are recomputed.

use e2e::bin;
use std::process::Command;

#[test]
fn the_quick_evaluation_runs_end_to_end_and_its_record_recomputes_its_report() {
    let dir = tempfile::tempdir().unwrap();
    let run = dir.path().join("run");
    let done = Command::new(bin("xtask"))
        .args(["eval", "--quick", "--no-build", "--dir"])
        .arg(&run)
        .status()
        .unwrap();
    assert!(done.success(), "cargo xtask eval --quick failed: {done}");
    let record = run.join("records.jsonl");
    let lines: Vec<serde_json::Value> = std::fs::read_to_string(&record)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    let kind = |k: &str| lines.iter().filter(|l| l["kind"] == k).count();
    assert_eq!(kind("run"), 1, "{lines:?}");
    assert!(lines[0]["build"].as_str().is_some_and(|b| !b.is_empty()));
    // Two blocks: a training each (or its refusal: then no model and no answers), two
    // episodes each whatever the training did, a protocol run each.
    assert_eq!(kind("episode"), 4, "{lines:?}");
    assert_eq!(kind("paper"), 2, "{lines:?}");
    assert_eq!(
        kind("scene"),
        2 * kind("train"),
        "two answers per model: {lines:?}"
    );
    // The report from the record alone: the episodes' table.
    let out = dir.path().join("report");
    let report = Command::new(bin("cellhost"))
        .args(["eval", "report", "--records"])
        .arg(&record)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(report.status.success(), "{report:?}");
    let md = std::fs::read_to_string(out.join("summary.md")).unwrap();
    assert!(
        md.contains("**Grasp episodes**") && md.contains("| red_cube |"),
        "{md}"
    );
}
