//! Compiled components on disk, so a restart does not recompile: `<dir>/<key>.cwasm`, the key
//! a hash of the component's bytes and of everything in the Engine that makes compiled code
//! incompatible (wasmtime version, target, settings).

use sha2::{Digest, Sha256};
use std::hash::{Hash, Hasher};
use std::path::Path;
use wasmtime::Engine;
use wasmtime::component::Component;

pub fn compile(engine: &Engine, dir: &Path, bytes: &[u8]) -> anyhow::Result<(Component, bool)> {
    // DefaultHasher::new() has fixed keys: stable across runs (a new Rust may change it, which
    // only costs a recompile).
    let mut compat = std::collections::hash_map::DefaultHasher::new();
    engine.precompile_compatibility_hash().hash(&mut compat);
    let mut h = Sha256::new();
    h.update(bytes);
    h.update(compat.finish().to_le_bytes());
    let key: String = h.finalize()[..16].iter().map(|b| format!("{b:02x}")).collect();
    let path = dir.join(format!("{key}.cwasm"));
    // Read into memory rather than mapped: a cache file truncated by someone else while in
    // use would otherwise crash the host (SIGBUS).
    if let Ok(compiled) = std::fs::read(&path) {
        // SAFETY: the file is one this function wrote for this engine configuration (the key
        // covers it), in a folder the host owns; wasmtime still checks its header. A file that
        // fails to load is recompiled below.
        if let Ok(c) = unsafe { Component::deserialize(engine, &compiled) } {
            return Ok((c, true));
        }
    }
    let component = Component::from_binary(engine, bytes)?;
    // A cache that cannot be written only costs a recompile next time.
    let _ = write_atomic(dir, &path, &component.serialize()?);
    Ok((component, false))
}

fn write_atomic(dir: &Path, path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    std::fs::create_dir_all(dir)?;
    let tmp = path.with_extension(format!("tmp-{}", std::process::id()));
    std::fs::write(&tmp, bytes)?;
    std::fs::rename(&tmp, path)
}
