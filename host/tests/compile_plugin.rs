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

#[test]
fn a_child_compiles_into_the_cache_and_the_host_loads_it_without_compiling() {
    let wasm = PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../target/wasm32-wasip2/release/template_match.wasm"
    ));
    assert!(wasm.exists(), "{}: run `cargo xtask setup`", wasm.display());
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
