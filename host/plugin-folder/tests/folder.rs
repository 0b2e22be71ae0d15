//! The plugin folder as `cellhost plugin` and the checker use it: manifests refused with the
//! file, the field and the fix; install, upgrade, list, remove; settings against a schema.

use plugin_folder::{Folder, FolderError, Manifest, Needs, WORLDS};
use std::path::{Path, PathBuf};

fn plugins() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../plugins")
}

/// The preamble of a component (version 0x0d, layer 1), then bytes nobody reads here.
fn component(tag: &[u8]) -> Vec<u8> {
    let mut b = b"\0asm\x0d\0\x01\0".to_vec();
    b.extend_from_slice(tag);
    b
}

fn manifest(dir: &Path, text: &str) -> PathBuf {
    let p = dir.join("plugin.yaml");
    std::fs::write(&p, text).unwrap();
    p
}

const MINE: &str =
    "name: my-matcher\nversion: 0.1.0\nworld: cellhost:vision/vision-plugin@0.3.0\nneeds: nothing\n";

#[test]
fn the_shipped_manifests_are_valid_and_named_as_their_crates() {
    for (dir, needs) in [
        ("vision-grasp", Needs::Model),
        ("template-match", Needs::Demo),
        ("testing/misbehave", Needs::Demo),
    ] {
        let m = Manifest::read(&plugins().join(dir).join("plugin.yaml")).unwrap();
        assert_eq!(
            Some(m.name.as_str()),
            Path::new(dir).file_name().and_then(|n| n.to_str())
        );
        assert_eq!(m.needs, needs, "{dir}");
    }
}

#[test]
fn the_worlds_a_manifest_may_name_are_the_wit_files() {
    let world = |dir: &str| {
        let wit = std::fs::read_to_string(plugins().join(dir).join("vision.wit")).unwrap();
        let package = wit
            .lines()
            .find_map(|l| l.strip_prefix("package ")?.strip_suffix(';'))
            .unwrap()
            .to_string();
        let (name, version) = package.split_once('@').unwrap();
        assert!(wit.contains("world vision-plugin {"));
        format!("{name}/vision-plugin@{version}")
    };
    // The current contract first, then the earlier one the host adapts.
    assert_eq!(WORLDS, [world("wit"), world("wit-0.2.0")]);
}

#[test]
fn a_bad_manifest_names_its_file_field_and_fix() {
    let tmp = tempfile::tempdir().unwrap();
    let cases = [
        (
            MINE.replace("0.3.0", "0.1.0"),
            "`world`",
            "cellhost:vision/vision-plugin@0.2.0",
        ),
        (
            MINE.replace("my-matcher", "My_Matcher"),
            "`name`",
            "lowercase letters",
        ),
        (MINE.replace("0.1.0\n", "one\n"), "`version`", "MAJOR.MINOR.PATCH"),
        (MINE.replace("nothing", "models"), ":4:", "unknown variant"),
        (format!("{MINE}colour: red\n"), ":5:", "unknown field `colour`"),
        (
            format!("{MINE}config: {{type: thing}}\n"),
            "`config`",
            "not a JSON Schema",
        ),
    ];
    for (text, field, fix) in cases {
        let path = manifest(tmp.path(), &text);
        let e = Manifest::read(&path).unwrap_err().to_string();
        assert!(
            e.starts_with(&path.display().to_string()) && e.contains(field) && e.contains(fix),
            "{text}\n -> {e}"
        );
    }
}

#[test]
fn install_upgrade_list_and_remove() {
    let tmp = tempfile::tempdir().unwrap();
    let folder = Folder::new(tmp.path().join("plugins"));
    assert!(folder.list().is_empty(), "a folder not made yet holds nothing");
    let src = tmp.path().join("src");
    std::fs::create_dir_all(&src).unwrap();
    let m = manifest(&src, MINE);
    let wasm = src.join("my_matcher.wasm");
    std::fs::write(&wasm, component(b"one")).unwrap();

    let done = folder.install(&m, &wasm).unwrap();
    assert_eq!(done.replaced, None);
    assert_eq!(
        done.installed.wasm(),
        folder.dir.join("my-matcher/my-matcher.wasm")
    );
    assert_eq!(std::fs::read(done.installed.wasm()).unwrap(), component(b"one"));

    // A new version replaces the component whole; nothing half-written is left beside it.
    std::fs::write(&m, MINE.replace("version: 0.1.0", "version: 0.2.0")).unwrap();
    std::fs::write(&wasm, component(b"two")).unwrap();
    let done = folder.install(&m, &wasm).unwrap();
    assert_eq!(done.replaced.as_deref(), Some("0.1.0"));
    let found = folder.find("my-matcher").unwrap();
    assert_eq!(found.manifest.version, "0.2.0");
    assert_eq!(std::fs::read(found.wasm()).unwrap(), component(b"two"));
    let files: Vec<_> = std::fs::read_dir(&found.dir)
        .unwrap()
        .flatten()
        .map(|e| e.file_name())
        .collect();
    assert_eq!(files.len(), 2, "{files:?}");

    assert_eq!(folder.names(), ["my-matcher"]);
    match folder.find("my-matchr") {
        Err(e @ FolderError::NotInstalled { .. }) => {
            assert!(e.to_string().contains("installed: my-matcher"), "{e}")
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(folder.remove("my-matcher").unwrap().as_deref(), Some("0.2.0"));
    assert!(folder.names().is_empty());
    assert!(matches!(
        folder.remove("my-matcher"),
        Err(FolderError::NotInstalled { .. })
    ));
}

#[test]
fn what_is_not_a_component_is_not_installed() {
    let tmp = tempfile::tempdir().unwrap();
    let folder = Folder::new(tmp.path().join("plugins"));
    let m = manifest(tmp.path(), MINE);
    let core = tmp.path().join("core.wasm");
    std::fs::write(&core, b"\0asm\x01\0\0\0").unwrap();
    let e = folder.install(&m, &core).unwrap_err().to_string();
    assert!(e.contains("core module") && e.contains("wasm32-wasip2"), "{e}");
    let text = tmp.path().join("notes.txt");
    std::fs::write(&text, "hello").unwrap();
    assert!(matches!(
        folder.install(&m, &text),
        Err(FolderError::NotWasm { .. })
    ));
    assert!(folder.names().is_empty());
}

#[test]
fn a_plugin_moved_into_another_name_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let folder = Folder::new(tmp.path());
    std::fs::create_dir_all(tmp.path().join("other")).unwrap();
    manifest(&tmp.path().join("other"), MINE);
    let e = folder.find("other").unwrap_err().to_string();
    assert!(e.contains("`my-matcher`, not `other`"), "{e}");
}

#[test]
fn settings_are_checked_against_the_schema() {
    let m = Manifest::read(&plugins().join("vision-grasp/plugin.yaml")).unwrap();
    for ok in [
        "",
        "{rotation_max_deg: 0}",
        "rotation_max_deg: 30\ninference: host",
        "{frame_size: null}",
        "{frame_size: [640, 480]}",
    ] {
        assert_eq!(m.check_config(ok), Ok(()), "{ok}");
    }
    for (bad, says) in [
        ("{rotation_max: 0}", "rotation_max"),
        ("{rotation_max_deg: 500}", "rotation_max_deg: 500"),
        ("{inference: gpu}", "inference"),
        ("{frame_size: [640]}", "frame_size"),
        ("[1, 2", "not YAML"),
    ] {
        let e = m.check_config(bad).unwrap_err();
        assert!(e.iter().any(|p| p.contains(says)), "{bad} -> {e:?}");
    }
    assert!(m.settings().contains(&"tolerance_px".to_string()));
    let free = Manifest::parse(MINE, Path::new("plugin.yaml")).unwrap();
    assert_eq!(
        free.check_config("{anything: 1}"),
        Ok(()),
        "no schema: the plugin judges"
    );
}
