//! A client in another language: the Python eclipse-zenoh package (from the setup venv)
//! receives a frame, decodes it, sends twists and sees the robot state change, then checks
//! each behaviour docs/cell-protocol.md promises (deadman, refusals, render defaults).

mod common;

use common::{Sim, endpoint};
use std::path::PathBuf;
use std::process::Command;

#[test]
fn python_zenoh_client_reads_frames_and_drives_the_arm() {
    let python = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../.venv/bin/python");
    assert!(
        python.exists(),
        "{} missing: run `cargo xtask setup`",
        python.display()
    );
    let sim = Sim::start("realtime");
    let out = Command::new(&python)
        .arg(PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/python/interop.py"))
        .args(["--connect", &endpoint(sim.port), "--cell", &sim.cell.id])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    println!("{stdout}{}", String::from_utf8_lossy(&out.stderr));
    assert!(out.status.success(), "the Python client failed");
    let report: serde_json::Value = serde_json::from_str(stdout.lines().last().unwrap()).unwrap();
    assert_eq!(report["frame"], serde_json::json!([640, 480]));
    assert_eq!(report["objects"], 10);
    assert!(report["moved_x_m"].as_f64().unwrap() > 0.02);
    // What the protocol document says of each refusal, as a client in another language sees it.
    let refusal = |name: &str, code: &str, says: &str| {
        let r = &report["refusals"][name];
        assert_eq!(r["code"], code, "{name}: {r}");
        let message = r["message"].as_str().unwrap_or_default();
        assert!(message.contains(says), "{name}: {message}");
    };
    refusal(
        "v_as_text",
        "bad_request",
        "`v` is \"1\"; the protocol version is the number 1",
    );
    refusal(
        "speed_over_the_limit",
        "bad_request",
        "above the cell's limit 0.25 m/s",
    );
    refusal("force_over_the_limit", "bad_request", "force 500");
    refusal("render_zero_width", "bad_request", "");
    // The deadman, in the cell's time: its event, then the arm at rest within the 100 ms the
    // document gives.
    assert_eq!(report["deadman"]["code"], "timeout", "{}", report["deadman"]);
    let stopping = report["stopping_ms"].as_f64().expect("the arm came to rest");
    assert!(stopping <= 100.0, "at rest {stopping} ms after the deadman fired");
    assert_eq!(report["mode"], "idle");
    for (name, code) in [
        ("unknown_field", "bad_request"),
        ("missing_field", "bad_request"),
        ("other_version", "unknown_version"),
        ("ten_times_the_limit", "bad_request"),
        ("not_json", "bad_request"),
    ] {
        let e = &report["twist_refusals"][name];
        assert_eq!(e["code"], code, "{name}: {e}");
        assert!(
            e["message"].as_str().unwrap().contains("arm stopping"),
            "{name}: {e}"
        );
    }
    assert_eq!(
        report["render_size"],
        serde_json::json!([640, 480]),
        "sim/render's default size"
    );
    let width = report["closed_width_m"].as_f64().unwrap();
    assert!((0.0..0.002).contains(&width), "closed on nothing: {width} m");
}
