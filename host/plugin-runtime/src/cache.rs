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

fn write_atomic(dir: &Path, path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    std::fs::create_dir_all(dir)?;
    let tmp = path.with_extension(format!("tmp-{}", std::process::id()));
    std::fs::write(&tmp, bytes)?;
    std::fs::rename(&tmp, path)
}
