//! A model written onto a full disk: a clear error, and the previous model and card intact.
//! The disk is real: a small tmpfs in a private mount namespace (`unshare`), on which this
//! test runs itself again as a child process.

use graspnet::card::{self, ModelCard};
use std::path::Path;
use std::process::Command;

const INSIDE: &str = "GRASPNET_FULL_DISK";

fn card(object: &str, seed: u64) -> ModelCard {
    ModelCard {
        v: card::CARD_VERSION,
        object: object.into(),
        recipe: "multi".into(),
        seed,
        parallax: true,
        iterations: 1000,
        batch: 64,
        wall_time_s: 1.0,
        validation_accuracy: 0.9,
        test_accuracy: None,
        curve: vec![],
        symmetry_deg: vec![0.0],
        rotation_invariant: false,
        hard_negatives: vec![],
        meta_cached: None,
        data_fingerprint: vec![],
        check: None,
        export_check_max_diff: 0.0,
        onnx: format!("{object}.onnx"),
        graspnet_version: graspnet::VERSION.into(),
    }
}

/// In the child, on the small disk: the previous model fits, then the disk fills, then the
/// new one does not.
fn on_the_small_disk(dir: &Path) {
    let models = dir.join("models");
    let old = vec![1u8; 50 << 10];
    card::write(&models, &card("red_cube", 0), &old).expect("the first model fits");
    let (onnx, yaml) = card::paths(&models, "red_cube");
    let old_card = std::fs::read(&yaml).unwrap();
    // Everything but 16 KB taken.
    let free = fs_free(dir);
    std::fs::write(dir.join("filler"), vec![0u8; (free - (16 << 10)) as usize]).unwrap();

    let new = vec![2u8; 50 << 10];
    let e = card::write(&models, &card("red_cube", 1), &new).expect_err("a full disk");
    let said = format!("{e:#}");
    assert!(
        said.contains("red_cube.onnx") && said.contains("No space left on device"),
        "{said}"
    );
    assert_eq!(std::fs::read(&onnx).unwrap(), old, "the previous model changed");
    assert_eq!(
        std::fs::read(&yaml).unwrap(),
        old_card,
        "the previous card changed"
    );
    let names: Vec<String> = std::fs::read_dir(&models)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
        .collect();
    assert!(
        names.iter().all(|n| !n.contains(".tmp")),
        "left behind: {names:?}"
    );
}

fn fs_free(dir: &Path) -> u64 {
    let out = Command::new("df")
        .args(["--output=avail", "-B1"])
        .arg(dir)
        .output()
        .expect("df runs");
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .last()
        .and_then(|l| l.trim().parse().ok())
        .expect("df's answer")
}

#[test]
fn a_model_that_does_not_fit_leaves_the_previous_model_and_card() {
    if let Some(dir) = std::env::var_os(INSIDE) {
        return on_the_small_disk(Path::new(&dir));
    }
    let dir = tempfile::tempdir().unwrap();
    let exe = std::env::current_exe().unwrap();
    let out = Command::new("unshare")
        .args(["--user", "--map-root-user", "--mount", "sh", "-c"])
        .arg(r#"mount -t tmpfs -o size=1m tmpfs "$GRASPNET_FULL_DISK" && exec "$0" --exact "$1" --nocapture --test-threads 1"#)
        .arg(&exe)
        .arg("a_model_that_does_not_fit_leaves_the_previous_model_and_card")
        .env(INSIDE, dir.path())
        .output()
        .expect("unshare runs");
    let log = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(out.status.success() && log.contains("1 passed"), "{log}");
}
