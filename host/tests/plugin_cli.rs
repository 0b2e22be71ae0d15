//! `cellhost plugin install|list|remove` as an integrator runs it, and `cellhost check` of a
//! program naming a third-party plugin: installed, named, configured as its schema says;
//! every refusal naming the file, the field and the fix.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn cellhost(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_cellhost"))
        .args(args)
        .current_dir(root())
        .output()
        .unwrap()
}

fn text(out: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    )
}

fn built(wasm: &str) -> String {
    let p = root().join("target/wasm32-wasip2/release").join(wasm);
    assert!(p.exists(), "{} is built by `cargo xtask setup`", p.display());
    p.display().to_string()
}

#[test]
fn a_third_party_plugin_is_installed_named_configured_and_removed() {
    let tmp = tempfile::tempdir().unwrap();
    let plugins = tmp.path().join("plugins");
    let plugins = plugins.to_str().unwrap();
    let misbehave = built("misbehave.wasm");
    let manifest = root().join("plugins/testing/misbehave/plugin.yaml");
    let manifest = manifest.to_str().unwrap();

    let out = cellhost(&["plugin", "list", "--plugins", plugins]);
    assert!(
        out.status.success() && text(&out).contains("no plugins are installed"),
        "{}",
        text(&out)
    );
    let out = cellhost(&[
        "plugin",
        "install",
        manifest,
        "--wasm",
        &misbehave,
        "--plugins",
        plugins,
    ]);
    assert!(out.status.success(), "{}", text(&out));
    assert!(text(&out).contains("misbehave 0.1.0 installed"), "{}", text(&out));
    let out = cellhost(&[
        "plugin",
        "install",
        manifest,
        "--wasm",
        &misbehave,
        "--plugins",
        plugins,
    ]);
    assert!(text(&out).contains("(was 0.1.0)"), "{}", text(&out));
    let out = cellhost(&["plugin", "list", "--plugins", plugins]);
    let listed = text(&out);
    assert!(
        listed.contains("misbehave 0.1.0")
            && listed.contains("world cellhost:vision/vision-plugin@0.2.0")
            && listed.contains("needs a demonstration per object"),
        "{listed}"
    );

    // A program naming it passes the check; settings its schema refuses do not, at the step.
    let ws = tmp.path().join("ws");
    std::fs::create_dir_all(ws.join("demos/red_cube")).unwrap();
    std::fs::write(ws.join("demos/red_cube/demo.yaml"), "").unwrap();
    let program = |name: &str, config: &str| -> String {
        let p = tmp.path().join(format!("{name}.yaml"));
        std::fs::write(
            &p,
            format!(
                "program: {name}\ncell: {}\nworkspace: {}\nsteps:\n  - {{call: servo, with: {{object: red_cube, plugin: misbehave, config: {config}}}}}\n",
                root().join("cells/panda-blocks/cell.yaml").display(),
                ws.display()
            ),
        )
        .unwrap();
        p.display().to_string()
    };
    let out = cellhost(&["check", &program("ok", "trap"), "--plugins", plugins]);
    assert!(out.status.success(), "{}", text(&out));
    let out = cellhost(&["check", &program("bad", "'[1, 2]'"), "--plugins", plugins]);
    assert_eq!(out.status.code(), Some(1), "{}", text(&out));
    assert!(
        text(&out).contains("bad.yaml:5:") && text(&out).contains("of plugin `misbehave` 0.1.0"),
        "{}",
        text(&out)
    );

    let out = cellhost(&["plugin", "remove", "misbehave", "--plugins", plugins]);
    assert!(
        out.status.success() && text(&out).contains("misbehave 0.1.0 removed"),
        "{}",
        text(&out)
    );
    let out = cellhost(&["check", &program("ok", "trap"), "--plugins", plugins]);
    assert_eq!(out.status.code(), Some(1), "{}", text(&out));
    assert!(
        text(&out).contains("the plugin `misbehave` is not installed in"),
        "{}",
        text(&out)
    );
    let out = cellhost(&["plugin", "remove", "misbehave", "--plugins", plugins]);
    assert_eq!(out.status.code(), Some(1), "{}", text(&out));
}

#[test]
fn the_folder_and_the_runtime_know_the_same_worlds() {
    assert_eq!(plugin_folder::WORLDS, plugin_runtime::WORLDS);
}

/// `cellhost plugin install` of a manifest written from `manifest` with the built `wasm`, which
/// must be refused and leave nothing installed under `name`: what it said.
fn refused(tmp: &Path, (name, manifest): (&str, &str), wasm: &str) -> String {
    let plugins = tmp.join("plugins");
    let mine = tmp.join("plugin.yaml");
    std::fs::write(&mine, manifest).unwrap();
    let out = cellhost(&[
        "plugin",
        "install",
        mine.to_str().unwrap(),
        "--wasm",
        &built(wasm),
        "--plugins",
        plugins.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(1), "{}", text(&out));
    assert!(!plugins.join(name).exists(), "{name} was installed");
    text(&out)
}

#[test]
fn what_cannot_run_here_is_not_installed() {
    let tmp = tempfile::tempdir().unwrap();
    // A component built against another world: compiled and refused.
    let said = refused(
        tmp.path(),
        (
            "wrong-world",
            "name: wrong-world\nversion: 0.1.0\nworld: cellhost:vision/vision-plugin@0.2.0\nneeds: nothing\n",
        ),
        "wrong_world.wasm",
    );
    assert!(
        said.contains("it is not installed: wrong-world 0.1.0 cannot run here")
            && said.contains("implements none of the worlds this host runs"),
        "{said}"
    );
    // A manifest naming a world this host does not run: its file, the field, the fix.
    let said = refused(
        tmp.path(),
        (
            "old",
            "name: old\nversion: 0.1.0\nworld: cellhost:vision/vision-plugin@0.1.0\nneeds: nothing\n",
        ),
        "misbehave.wasm",
    );
    assert!(
        said.contains(&tmp.path().join("plugin.yaml").display().to_string())
            && said.contains("`world`")
            && said.contains("build the plugin against cellhost:vision/vision-plugin@0.3.0"),
        "{said}"
    );
    // A manifest that names another world than its component implements (misbehave is
    // built against 0.2.0).
    let said = refused(
        tmp.path(),
        (
            "misnamed",
            "name: misnamed\nversion: 0.1.0\nworld: cellhost:vision/vision-plugin@0.3.0\nneeds: nothing\n",
        ),
        "misbehave.wasm",
    );
    assert!(
        said.contains("`world`: it says cellhost:vision/vision-plugin@0.3.0 but")
            && said.contains("implements cellhost:vision/vision-plugin@0.2.0"),
        "{said}"
    );
}
