//! Compiled components on disk, so a restart does not recompile: `<dir>/<key>.cwasm`, the key
//! a hash of the component's bytes and of everything in the Engine that makes compiled code
//! incompatible (wasmtime version, target, settings).

use sha2::{Digest, Sha256};
use std::hash::{Hash, Hasher};
use std::path::{Path, PathBuf};
use wasmtime::Engine;
use wasmtime::component::Component;

/// What names `bytes` compiled by `engine`, in memory and on disk.
pub fn key(engine: &Engine, bytes: &[u8]) -> String {
    // DefaultHasher::new() has fixed keys: stable across runs (a new Rust may change it, which
    // only costs a recompile).
    let mut compat = std::collections::hash_map::DefaultHasher::new();
    engine.precompile_compatibility_hash().hash(&mut compat);
    let mut h = Sha256::new();
    h.update(bytes);
    h.update(compat.finish().to_le_bytes());
    h.finalize()[..16].iter().map(|b| format!("{b:02x}")).collect()
}

fn path(dir: &Path, key: &str) -> PathBuf {
    dir.join(format!("{key}.cwasm"))
}

/// The cached component of `key`, if there is one that loads.
pub fn read(engine: &Engine, dir: &Path, key: &str) -> Option<Component> {
    // Read into memory rather than mapped: a cache file truncated by someone else while in
    // use would otherwise crash the host (SIGBUS).
    let compiled = std::fs::read(path(dir, key)).ok()?;
    // SAFETY: the file is one `write` wrote for this engine configuration (the key covers
    // it), in a folder the host owns; wasmtime still checks its header. A file that fails to
    // load is recompiled by the caller.
    unsafe { Component::deserialize(engine, &compiled) }.ok()
}

/// Compiles `bytes` and keeps the result under `key` (a cache that cannot be written only
/// costs a recompile next time).
pub fn compile(engine: &Engine, dir: &Path, key: &str, bytes: &[u8]) -> anyhow::Result<Component> {
    let component = Component::from_binary(engine, bytes)?;
    let _ = write_atomic(dir, &path(dir, key), &component.serialize()?);
    Ok(component)
}

/// Whether compiled code can be kept in `dir` (made if missing): a folder installed read-only
/// for the operator's account is left to the workspace's cache.
pub fn writable(dir: &Path) -> bool {
    let probe = dir.join(format!(".probe-{}", std::process::id()));
    let ok = std::fs::create_dir_all(dir).is_ok() && std::fs::write(&probe, b"").is_ok();
    let _ = std::fs::remove_file(&probe);
    ok
}

/// Removes the compiled code in `dir` whose key is not in `keep` (what an upgrade or a
/// removal left behind); the names of what it removed.
pub fn prune(dir: &Path, keep: &[String]) -> Vec<String> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return vec![];
    };
    let mut gone = vec![];
    for e in entries.flatten() {
        let path = e.path();
        let stale = path.extension().is_some_and(|x| x == "cwasm")
            && path
                .file_stem()
                .and_then(|s| s.to_str())
                .is_some_and(|k| !keep.iter().any(|kept| kept == k));
        if stale && std::fs::remove_file(&path).is_ok() {
            gone.push(e.file_name().to_string_lossy().into_owned());
        }
    }
    gone
}

fn write_atomic(dir: &Path, path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    std::fs::create_dir_all(dir)?;
    let tmp = path.with_extension(format!("tmp-{}", std::process::id()));
    std::fs::write(&tmp, bytes)?;
    std::fs::rename(&tmp, path)
}
