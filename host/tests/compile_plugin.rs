//! A cold plugin cache is filled by a child `cellhost compile-plugin` (so the compiler's
//! memory leaves with it); the host's own runtime must then take the child's compiled code as
//! its own: the same key, nothing compiled again.

use std::path::PathBuf;
use std::process::Command;

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("cellhost-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn compile(cache: &std::path::Path, wasm: &std::path::Path) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_cellhost"))
        .arg("compile-plugin")
        .arg("--cache")
        .arg(cache)
        .arg(wasm)
        .output()
        .unwrap()
}

/// The template-match component `cargo xtask setup` builds.
fn template_match() -> PathBuf {
    let wasm = PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../target/wasm32-wasip2/release/template_match.wasm"
    ));
    assert!(wasm.exists(), "{}: run `cargo xtask setup`", wasm.display());
    wasm
}

#[test]
fn a_child_compiles_into_the_cache_and_the_host_loads_it_without_compiling() {
    let wasm = template_match();
    let cache = scratch("compile-cache");
    let out = compile(&cache, &wasm);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let files: Vec<_> = std::fs::read_dir(&cache)
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .collect();
    assert_eq!(files.len(), 1, "{files:?}");
    assert_eq!(files[0].extension().unwrap(), "cwasm");
    let runtime = plugin_runtime::Runtime::new(Some(cache)).unwrap();
    assert!(
        runtime.load(&wasm).unwrap().from_cache,
        "the host compiled it again"
    );
}

#[test]
fn a_file_that_is_no_component_fails_the_child_naming_it() {
    let d = scratch("compile-junk");
    let junk = d.join("junk.wasm");
    std::fs::write(&junk, b"\0asm but not really").unwrap();
    let out = compile(&d.join("cache"), &junk);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("junk.wasm"), "{stderr}");
}

fn cwasm_in(dir: &std::path::Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .map(|d| {
            d.flatten()
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .collect()
        })
        .unwrap_or_default();
    names.retain(|n| n.ends_with(".cwasm"));
    names
}

fn install(plugins: &std::path::Path, wasm: &std::path::Path) -> std::process::Output {
    let manifest = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../plugins/template-match/plugin.yaml"
    );
    Command::new(env!("CARGO_BIN_EXE_cellhost"))
        .args(["plugin", "install", manifest, "--wasm"])
        .arg(wasm)
        .arg("--plugins")
        .arg(plugins)
        .output()
        .unwrap()
}

/// Install compiles the component into the plugin folder, once for every workspace: a new
/// workspace's first pick finds it compiled, an upgrade leaves only the new version's code,
/// and a removal none.
#[test]
fn install_compiles_once_for_every_workspace() {
    let wasm = template_match();
    let d = scratch("install-compiles");
    let plugins = d.join("plugins");
    let out = install(&plugins, &wasm);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let compiled = plugins.join(".compiled");
    assert_eq!(
        cwasm_in(&compiled).len(),
        1,
        "install compiled nothing into the folder"
    );

    let installed = plugins.join("template-match/template-match.wasm");
    for ws in ["ws-a", "ws-b"] {
        let runtime = cellhost::ctx::plugin_runtime(&d.join(ws), &plugins, None).unwrap();
        assert!(
            runtime.load(&installed).unwrap().from_cache,
            "{ws} compiled it again"
        );
        assert!(cwasm_in(&d.join(ws).join("cache/plugins")).is_empty());
    }

    // A new version (the same component with one more custom section: other bytes).
    let mut bytes = std::fs::read(&wasm).unwrap();
    bytes.extend_from_slice(&[0, 4, 3, b'n', b'e', b'w']);
    let v2 = d.join("template_match_v2.wasm");
    std::fs::write(&v2, &bytes).unwrap();
    let out = install(&plugins, &v2);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let after = cwasm_in(&compiled);
    assert_eq!(after.len(), 1, "the old version's code was left: {after:?}");
    let runtime = cellhost::ctx::plugin_runtime(&d.join("ws-c"), &plugins, None).unwrap();
    assert!(runtime.load(&installed).unwrap().from_cache);
    assert_eq!(after[0], format!("{}.cwasm", runtime.key(&bytes)));

    let out = Command::new(env!("CARGO_BIN_EXE_cellhost"))
        .args(["plugin", "remove", "template-match", "--plugins"])
        .arg(&plugins)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(cwasm_in(&compiled).is_empty(), "removed, its code stayed");
}

/// A plugin folder the host cannot write (installed for another account) costs each workspace
/// its own compile, as before: nothing fails.
#[test]
fn a_folder_that_cannot_be_written_leaves_the_compile_to_the_workspace() {
    let wasm = template_match();
    let d = scratch("install-readonly");
    let plugins = d.join("plugins");
    std::fs::create_dir_all(&plugins).unwrap();
    // A file where the compiled code would go: no folder can be made there (a permission
    // would not stop a test running as root).
    std::fs::write(plugins.join(".compiled"), b"").unwrap();
    let out = install(&plugins, &wasm);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let installed = plugins.join("template-match/template-match.wasm");
    let ws = d.join("ws");
    let first = cellhost::ctx::plugin_runtime(&ws, &plugins, None).unwrap();
    assert!(!first.load(&installed).unwrap().from_cache);
    assert_eq!(cwasm_in(&ws.join("cache/plugins")).len(), 1);
    let again = cellhost::ctx::plugin_runtime(&ws, &plugins, None).unwrap();
    assert!(again.load(&installed).unwrap().from_cache);
}
