//! A new plugin author's walk-through, docs/plugins.md "From zero to a pick", run as written:
//! `cellhost plugin new` writes a plugin that builds outside this repository, `cellhost
//! plugin check` and `install` take it, and a program naming it picks the red cube in the
//! simulated cell (lockstep), judged by the simulator's truth.

use e2e::{Sim, bin, root, run};
use std::process::Command;

/// The fenced block of `lang` that follows the `n`-th fence of that language after `heading`.
fn block(doc: &str, heading: &str, lang: &str, n: usize) -> String {
    let after = &doc[doc
        .find(heading)
        .unwrap_or_else(|| panic!("docs/plugins.md has no `{heading}`"))..];
    let fence = format!("```{lang}\n");
    let mut rest = after;
    for _ in 0..n {
        rest = &rest[rest.find(&fence).expect("the block") + fence.len()..];
    }
    let start = rest.find(&fence).expect("the block") + fence.len();
    rest[start..start + rest[start..].find("```").expect("its end")].to_string()
}

#[test]
fn a_plugin_written_from_the_docs_picks_the_red_cube() {
    let doc = std::fs::read_to_string(root().join("docs/plugins.md")).unwrap();
    let heading = "## From zero to a pick";
    let commands = block(&doc, heading, "sh", 0);
    let program = block(&doc, heading, "yaml", 0);
    let last = block(&doc, heading, "sh", 1);
    assert!(
        commands.contains("cellhost plugin new") && last.trim() == "cellhost run pick-colour.yaml",
        "{commands}{last}"
    );

    let tmp = tempfile::tempdir().unwrap();
    let plugins = tmp.path().join("plugins");
    let debug = bin("cellhost").parent().unwrap().to_path_buf();
    let path = format!(
        "{}:{}",
        debug.display(),
        std::env::var("PATH").unwrap_or_default()
    );
    // The commands as the docs give them, in a folder outside the repository; the build takes
    // only the crates the registry already holds.
    let done = Command::new("bash")
        .args(["-euo", "pipefail", "-c", &commands])
        .current_dir(tmp.path())
        .env("PATH", &path)
        .env("CELLHOST_PLUGINS", &plugins)
        .env_remove("CARGO_TARGET_DIR")
        .env("CARGO_NET_OFFLINE", "true")
        .output()
        .unwrap();
    let said = format!(
        "{}{}",
        String::from_utf8_lossy(&done.stdout),
        String::from_utf8_lossy(&done.stderr)
    );
    assert!(
        done.status.success(),
        "the walk-through's commands failed:\n{commands}\n{said}"
    );
    assert!(
        said.contains("colour-finder 0.1.0: ok") && said.contains("colour-finder 0.1.0 installed"),
        "{said}"
    );
    assert!(plugins.join("colour-finder/colour-finder.wasm").exists());

    // The program as written; its cell is the repository's.
    let file = tmp.path().join("pick-colour.yaml");
    let cell = root().join("cells/panda-blocks/cell.yaml");
    std::fs::write(
        &file,
        program.replace(
            "cell: cells/panda-blocks/cell.yaml",
            &format!("cell: {}", cell.display()),
        ),
    )
    .unwrap();
    let sim = Sim::start("lockstep");
    let done = run({
        let mut c = Command::new(bin("cellhost"));
        c.arg("run")
            .arg(&file)
            .args(["--connect", &sim.endpoint])
            .env("CELLHOST_PLUGINS", &plugins);
        c
    });
    assert!(done.status.success(), "the pick failed:\n{}", done.log);
    assert!(
        done.log.contains("colour-finder (info): looking for colour"),
        "{}",
        done.log
    );
    let truth = sim.truth(&sim.client(), "red_cube");
    assert!(
        truth.grasped,
        "the red cube is not between the fingers: {truth:?}\n{}",
        done.log
    );
}
