//! Finds the MuJoCo library `cargo xtask setup` unpacked, and bakes its folder into the rpath
//! of every binary of this package, so that panda-sim runs without LD_LIBRARY_PATH.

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
    println!("cargo::rustc-link-arg=-Wl,-rpath,{}", dir.display());
}
