//! `cargo xtask <command>`: everything a new machine or a developer needs, in one place.

mod aarch64;
mod bench;
mod cell;
mod demo;
mod eval;
mod features;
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
    /// Setup, build, then run the demo: teach all ten blocks, train one, pick it from a
    /// shuffled table and drop it in a bin (report in runs/demo/reports/).
    Demo {
        /// The simulator's clock: lockstep (deterministic: the cell waits for the host) or
        /// realtime (as a robot runs).
        #[arg(long, default_value = "lockstep")]
        clock: String,
    },
    /// Setup, then build and run the whole test suite.
    Test {
        /// Instead: the kernel crates for aarch64 (clippy, and their unit tests under
        /// qemu-user; installs Debian's cross gcc and qemu-user where missing).
        #[arg(long)]
        aarch64: bool,
        /// Extra arguments passed to `cargo test` (after `--`: test filters and harness flags).
        #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
        args: Vec<String>,
    },
    /// Re-record the test fixtures in the simulated cell: the demonstrations
    /// (graspnet/tests/fixtures/demos) and the plugins' scenes
    /// (host/plugin-runtime/tests/fixtures/scenes).
    Fixtures,
    /// Measure what a user gets, on the report split's layouts: every block trained with the
    /// defaults for each training seed, the paper's protocol, held-out scenes, grasp episodes;
    /// the record in docs/evaluation/<name>.jsonl and the tables in docs/evaluation.md
    /// (`--quick`: a smoke test, docs untouched).
    Eval(eval::Options),
    /// Hundreds of picks in a row on the simulated cell (lockstep, the last tenth realtime),
    /// with the memory, threads, open files and report disk of host and simulator after
    /// each: runs/soak/<picks>/ (soak.jsonl, summary.json, memory.png, handles.png).
    Soak {
        #[arg(long, default_value_t = 500)]
        picks: usize,
        /// vision-grasp (trained first) or template-match.
        #[arg(long, default_value = "vision-grasp")]
        plugin: String,
    },
    /// Run benchmarks (default: all), print their figures and write each into its section of
    /// docs/benchmarks.md with the date and the machine.
    Bench {
        /// Which: `sim`, `train`, `perception`, `first-pick`, `live-view`.
        which: Vec<bench::Which>,
        /// Simulated seconds per measurement (sim).
        #[arg(long, default_value_t = 10.0)]
        seconds: f64,
        /// Print only; leave docs/benchmarks.md as it is.
        #[arg(long)]
        no_write: bool,
    },
}

fn main() -> anyhow::Result<()> {
    let root = util::workspace_root();
    std::env::set_current_dir(&root)?;
    match Cli::parse().command {
        Command::Setup => setup::run(&root),
        Command::Demo { clock } => {
            setup::run(&root)?;
            demo::run_demo(&root, &clock)
        }
        Command::Test { aarch64: true, .. } => aarch64::test(),
        Command::Test { args, .. } => {
            setup::run(&root)?;
            test(&args)
        }
        Command::Fixtures => {
            setup::run(&root)?;
            cell::record_fixtures(&root)
        }
        Command::Eval(o) => {
            setup::run(&root)?;
            eval::run(&root, &o)
        }
        Command::Soak { picks, plugin } => {
            setup::run(&root)?;
            util::build_suite()?;
            let out = root.join("runs/soak").join(picks.to_string());
            let _ = std::fs::remove_dir_all(&out);
            util::sh(
                std::process::Command::new(root.join("target/debug/soak"))
                    .args(["--picks", &picks.to_string(), "--plugin", &plugin, "--out"])
                    .arg(&out),
            )
        }
        Command::Bench {
            which,
            seconds,
            no_write,
        } => {
            setup::run(&root)?;
            bench::report::run(&root, &which, seconds, !no_write)
        }
    }
}

/// The whole suite: formatting, then the binaries (integration tests start them as real
/// processes), then every test of the workspace.
fn test(extra: &[String]) -> anyhow::Result<()> {
    util::cargo(&["fmt", "--all", "--check"])?;
    // The binaries' features are the tests' (workspace-features): else whichever of the
    // demo's build and this one came second compiled zenoh, burn and regex again.
    features::check()?;
    features::check_unoptimised(std::path::Path::new("."))?;
    util::build_suite()?;
    // The kernel tests run every instruction set this CPU has against the plain loops; say
    // which those are, and which the suite cannot test here.
    let kernels = std::process::Command::new("target/debug/graspnet")
        .arg("kernels")
        .output()?;
    print!("test: {}", String::from_utf8_lossy(&kernels.stdout));
    let mut args: Vec<&str> = vec!["test", "--workspace"];
    if !extra.is_empty() {
        args.push("--");
        args.extend(extra.iter().map(String::as_str));
    }
    util::cargo(&args)
}
