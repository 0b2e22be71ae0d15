//! `cargo xtask test --aarch64`: the kernel crates for ARM cell controllers, on this x86 machine.
//! Debian's cross compiler (tract-linalg's build script and the linker need it) and qemu-user
//! are installed on first use; then clippy for aarch64 with `-D warnings`, and the kernel
//! crates' unit tests run under qemu, NEON against the plain loops.

use crate::util::{apt_install, cargo_with, have};
use anyhow::Context;

const TARGET: &str = "aarch64-unknown-linux-gnu";
/// The crates with hand-written kernels. The rest of the host has no target-specific code,
/// and panda-sim links MuJoCo, whose wheel is x86's.
const CRATES: [&str; 3] = ["graspnet-net", "graspnet", "native-graspnet"];

pub fn test() -> anyhow::Result<()> {
    tools()?;
    crate::setup::rust_target(TARGET)?;
    let env = [
        ("CC_aarch64_unknown_linux_gnu", "aarch64-linux-gnu-gcc"),
        (
            "CARGO_TARGET_AARCH64_UNKNOWN_LINUX_GNU_LINKER",
            "aarch64-linux-gnu-gcc",
        ),
        (
            "CARGO_TARGET_AARCH64_UNKNOWN_LINUX_GNU_RUNNER",
            "qemu-aarch64 -L /usr/aarch64-linux-gnu",
        ),
    ];
    let packages: Vec<&str> = CRATES.iter().flat_map(|c| ["-p", c]).collect();
    let mut clippy = vec!["clippy", "--target", TARGET, "--all-targets"];
    clippy.extend(&packages);
    clippy.extend(["--", "-D", "warnings"]);
    cargo_with(&clippy, &env)?;
    let mut test = vec!["test", "--target", TARGET, "--lib"];
    test.extend(&packages);
    cargo_with(&test, &env)
}

/// Debian's aarch64 gcc and qemu-user, installed where missing.
fn tools() -> anyhow::Result<()> {
    if have("aarch64-linux-gnu-gcc") && have("qemu-aarch64") {
        println!("setup: aarch64-linux-gnu-gcc and qemu-user present");
        return Ok(());
    }
    println!("setup: installing Debian's gcc-aarch64-linux-gnu and qemu-user (about a minute)");
    apt_install(&["gcc-aarch64-linux-gnu", "qemu-user"])
        .context("could not install the aarch64 cross compiler and qemu-user")
}
