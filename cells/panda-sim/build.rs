//! Links the MuJoCo library that `cargo xtask setup` unpacked, and bakes its folder into the
//! rpath of this package's binaries so that they run without LD_LIBRARY_PATH. mujoco-rs's own
//! build script is told to stay out of it (DOCS_RS, see .cargo/config.toml), so that a machine
//! without the library gets this message and not a less helpful one.

use std::path::PathBuf;

fn main() {
    println!("cargo::rerun-if-env-changed=MUJOCO_DYNAMIC_LINK_DIR");
    let dir = std::env::var_os("MUJOCO_DYNAMIC_LINK_DIR").map(PathBuf::from);
    let Some(dir) = dir.filter(|d| d.join("libmujoco.so").exists()) else {
        panic!(
            "\n\nThe MuJoCo library is missing: run `cargo xtask setup` first.\n\
             (It unpacks libmujoco.so from the `mujoco` wheel on PyPI into .deps/mujoco/lib,\n\
             where .cargo/config.toml points MUJOCO_DYNAMIC_LINK_DIR.)\n\n"
        );
    };
    println!("cargo::rerun-if-changed={}", dir.join("libmujoco.so").display());
    println!("cargo::rustc-link-search=native={}", dir.display());
    println!("cargo::rustc-link-lib=dylib=mujoco");
    println!("cargo::rustc-link-arg=-Wl,-rpath,{}", dir.display());
}
