//! `cargo xtask <command>`: everything a new machine or a developer needs, in one place.

mod bench;
mod cell;
mod demo;
mod setup;
mod util;

use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(name = "cargo xtask", about = "cellhost project automation")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Install what a fresh machine lacks (idempotent): MuJoCo library, wasm target, Python venv.
    Setup,
    /// Setup, build, then run the demo: start the simulated cell and look at a block.
    Demo {
        /// Folder for the demo's output.
        #[arg(long, default_value = "runs/demo")]
        out: std::path::PathBuf,
    },
    /// Setup, then build and run the whole test suite.
    Test {
        /// Extra arguments passed to `cargo test` (after `--`: test filters and harness flags).
        #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
        args: Vec<String>,
    },
    /// Re-record the test fixtures in the simulated cell: the demonstrations
    /// (graspnet/tests/fixtures/demos) and the plugins' scenes
    /// (host/plugin-runtime/tests/fixtures/scenes).
    Fixtures,
    /// Run benchmarks and print their figures (see docs/benchmarks.md).
    Bench {
        /// Which benchmark: `sim`, `train` or `perception`.
        which: bench::Which,
        /// Simulated seconds per measurement.
        #[arg(long, default_value_t = 10.0)]
        seconds: f64,
    },
}

fn main() -> anyhow::Result<()> {
    let root = util::workspace_root();
    std::env::set_current_dir(&root)?;
    match Cli::parse().command {
        Command::Setup => setup::run(&root),
        Command::Demo { out } => {
            setup::run(&root)?;
            demo::run_demo(&root, &out)
        }
        Command::Test { args } => {
            setup::run(&root)?;
            test(&args)
        }
        Command::Fixtures => {
            setup::run(&root)?;
            cell::record_fixtures(&root)
        }
        Command::Bench { which, seconds } => {
            setup::run(&root)?;
            bench::run(&root, which, seconds)
        }
    }
}

/// The whole suite: formatting, then the binaries (integration tests start them as real
/// processes), then every test of the workspace.
fn test(extra: &[String]) -> anyhow::Result<()> {
    util::cargo(&["fmt", "--all", "--check"])?;
    util::cargo(&["build", "--workspace", "--bins"])?;
    let mut args: Vec<&str> = vec!["test", "--workspace"];
    if !extra.is_empty() {
        args.push("--");
        args.extend(extra.iter().map(String::as_str));
    }
    util::cargo(&args)
}
