//! cellhost: runs YAML robot programs (teach, train, pick, place) against a cell.
//!
//! `check` parses, resolves and type-checks a program and every skill it uses, printing each
//! problem with file, line and column; `run` does the same first (an invalid program moves
//! nothing), then runs it against the cell with a report folder; `jog` is the teach pendant.
//! Exit codes: 0 done, 1 invalid program, 3 a step failed, 130 Ctrl-C. `schema` writes JSON
//! Schemas of the three file kinds for editors.

// The train skill frees and takes back buffers of 8-74 MB every step (Cargo.toml). The
// `system-allocator` feature is for heap profilers (heaptrack), which see only malloc.
#[cfg(not(feature = "system-allocator"))]
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Check a program and the skills it uses: every problem, with file, line and column.
    Check {
        program: PathBuf,
        /// Skill folders (default: the host's skills/ folder); a program may name more.
        #[arg(long = "skills")]
        skills: Vec<PathBuf>,
        /// Look for demonstrations and models here instead of the program's workspace.
        #[arg(long)]
        workspace: Option<PathBuf>,
        /// The plugin folder (default: the cell's `plugins.dir`, else the host build's
        /// target/plugins).
        #[arg(long)]
        plugins: Option<PathBuf>,
    },
    /// Check a program, then run it against its cell, writing a report folder.
    Run {
        program: PathBuf,
        #[arg(long = "skills")]
        skills: Vec<PathBuf>,
        /// Where the cell is, e.g. tcp/127.0.0.1:7447 (default: where cell.yaml says it listens).
        #[arg(long)]
        connect: Vec<String>,
        /// Reach the cell through a zenoh router (client mode) instead of directly, whatever
        /// cell.yaml's `zenoh.mode` says; --connect names the router.
        #[arg(long)]
        via_router: bool,
        /// Keep at most this many report folders in the workspace, this run's included: the
        /// oldest go first (default: all).
        #[arg(long, value_parser = clap::value_parser!(u64).range(1..))]
        keep_reports: Option<u64>,
        /// Use this workspace (demos/, models/, reports/) instead of the program's.
        #[arg(long)]
        workspace: Option<PathBuf>,
        /// The plugin folder (default: the cell's `plugins.dir`, else the host build's
        /// target/plugins).
        #[arg(long)]
        plugins: Option<PathBuf>,
        /// Train for this many iterations instead of the recipe's (quick runs).
        #[arg(long)]
        train_iterations: Option<usize>,
        /// Write the run's MCAP recording here instead of run.mcap in the report folder.
        #[arg(long, conflicts_with = "no_record")]
        record: Option<PathBuf>,
        /// Make no recording.
        #[arg(long)]
        no_record: bool,
        /// The recording's cap, MB: past it, frames, maps, states and commands are no longer
        /// recorded (the log, steps and answers are).
        #[arg(long, default_value_t = cellhost::record::CAP_MB, value_parser = clap::value_parser!(u64).range(1..))]
        record_cap_mb: u64,
    },
    /// Show a recorded run's frames to a plugin again and print where its answers differ
    /// from the recorded ones (exit 2 if any do). Nothing is sent to a cell.
    Replay {
        recording: PathBuf,
        /// Replay with another installed plugin.
        #[arg(long, conflicts_with = "wasm")]
        plugin: Option<String>,
        /// Replay with this component (a version not installed yet).
        #[arg(long)]
        wasm: Option<PathBuf>,
        /// The plugin's settings (JSON) instead of the recorded ones.
        #[arg(long)]
        config: Option<String>,
        /// The plugin folder for --plugin (default: the host build's target/plugins).
        #[arg(long)]
        plugins: Option<PathBuf>,
        /// Offsets this many pixels apart count as the same answer.
        #[arg(long, default_value_t = 0.5)]
        tolerance_px: f64,
        /// Turns this many degrees apart count as the same answer.
        #[arg(long, default_value_t = 0.5)]
        tolerance_deg: f64,
        /// Print at most this many differing steps per servo phase.
        #[arg(long, default_value_t = 10)]
        show: usize,
    },
    /// The operator's web page: the live camera, the programs (Run, Stop), the teach wizard and
    /// the reports. One page drives the cell at a time; the others watch.
    Serve {
        #[arg(long, default_value = concat!(env!("CARGO_MANIFEST_DIR"), "/../cells/panda-blocks/cell.yaml"))]
        cell: PathBuf,
        /// The programs the page lists and runs (default: programs/ beside cell.yaml).
        #[arg(long)]
        programs: Option<PathBuf>,
        #[arg(long = "skills")]
        skills: Vec<PathBuf>,
        /// Demos, models and reports of the page's runs (default: the one its programs name).
        #[arg(long)]
        workspace: Option<PathBuf>,
        #[arg(long)]
        connect: Vec<String>,
        /// Where the page is served. Another address than loopback needs --token.
        #[arg(long, default_value = "127.0.0.1:8080")]
        listen: std::net::SocketAddr,
        /// A secret every request must carry (`/?token=...`); required off loopback. Else
        /// the CELLHOST_TOKEN environment variable (not seen by `ps`).
        #[arg(long)]
        token: Option<String>,
        #[arg(long)]
        plugins: Option<PathBuf>,
        /// Train for this many iterations instead of the recipe's (quick runs).
        #[arg(long)]
        train_iterations: Option<usize>,
    },
    /// The terminal teach pendant: move and turn the gripper with keys, Enter prints the pose.
    Jog {
        #[arg(long, default_value = concat!(env!("CARGO_MANIFEST_DIR"), "/../cells/panda-blocks/cell.yaml"))]
        cell: PathBuf,
        #[arg(long)]
        connect: Vec<String>,
    },
    /// Measure against the simulator's ground truth: held-out scenes, a plugin's answers on them.
    Eval {
        #[command(subcommand)]
        what: cellhost::eval::cli::EvalCommand,
    },
    /// The controller's plugins: install, list, remove (docs/plugins.md).
    Plugin {
        #[command(subcommand)]
        what: cellhost::plugin_cli::PluginCommand,
    },
    /// Write JSON Schemas for programs, skills and cell.yaml, for editors (see the README).
    Schema {
        /// Folder for program.schema.json, skill.schema.json, cell.schema.json.
        #[arg(long, default_value = "schemas")]
        out: PathBuf,
        /// Skill folders whose skills steps may call (default: the host's skills/).
        #[arg(long = "skills")]
        skills: Vec<PathBuf>,
        /// The cell whose objects and named poses values may name.
        #[arg(long, default_value = concat!(env!("CARGO_MANIFEST_DIR"), "/../cells/panda-blocks/cell.yaml"))]
        cell: PathBuf,
        /// The plugin folder whose plugins steps may name (default: the cell's `plugins.dir`,
        /// else the host build's).
        #[arg(long)]
        plugins: Option<PathBuf>,
    },
    /// Compile plugin components into a cache folder: what `run` starts as a child process on
    /// a cold cache (plugin_runtime::Runtime::compile_elsewhere).
    #[command(hide = true)]
    CompilePlugin {
        #[arg(long)]
        cache: PathBuf,
        wasm: Vec<PathBuf>,
    },
}

/// The skills shipped with the host.
/// `CELLHOST_SKILLS` where it is set (an installed controller's skills, or a frozen copy an
/// evaluation runs with), else the source tree's skills/.
fn default_skills() -> PathBuf {
    std::env::var_os("CELLHOST_SKILLS")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../skills"))
}

/// The plugin folder when neither `--plugins` nor the cell names one: `CELLHOST_PLUGINS`
/// where it is set (an installed controller's), else the host build's, `target/plugins`
/// beside this binary's build folder, where `cargo xtask setup` installs the shipped plugins.
fn default_plugins() -> PathBuf {
    if let Some(dir) = std::env::var_os("CELLHOST_PLUGINS") {
        return PathBuf::from(dir);
    }
    std::env::current_exe()
        .ok()
        .and_then(|e| Some(e.parent()?.parent()?.join("plugins")))
        .unwrap_or_else(|| PathBuf::from("target/plugins"))
}

fn run_options(train_iterations: Option<usize>) -> cellhost::ctx::RunOptions {
    cellhost::ctx::RunOptions {
        plugins_dir: default_plugins(),
        train_iterations,
        // A cold cache is compiled by a child: the compiler's memory leaves with it
        // (docs/benchmarks.md, the soak).
        compiler: std::env::current_exe()
            .ok()
            .map(|me| (me, vec!["compile-plugin".into()])),
    }
}

fn skills_or_default(skills: Vec<PathBuf>) -> Vec<PathBuf> {
    if skills.is_empty() {
        vec![default_skills()]
    } else {
        skills
    }
}

fn jog(cell: &std::path::Path, connect: &[String]) -> anyhow::Result<()> {
    let config = cell_config::CellConfig::load(cell)?;
    let endpoints = cellhost::run::endpoints(&config, connect, false);
    let mut c = cell_client::Cell::connect(&config, &endpoints)?;
    c.interrupt_on(cellhost::run::interrupt_flag()?);
    c.wait_alive(std::time::Duration::from_secs(10))?;
    let pose = cellhost::pendant::jog(&c, &format!("cellhost jog: cell {}", config.id))?;
    let [x, y, z] = pose.xyz();
    println!(
        "pose: {{xyz: [{x:.4}, {y:.4}, {z:.4}], yaw_deg: {:.1}}}",
        pose.yaw().to_degrees()
    );
    Ok(())
}

fn schema(
    out: &std::path::Path,
    skills: &[PathBuf],
    cell: &std::path::Path,
    plugins: Option<PathBuf>,
) -> anyhow::Result<()> {
    let config = cell_config::CellConfig::load(cell)?;
    let folder = plugins
        .or_else(|| config.plugins.dir.clone())
        .unwrap_or_else(default_plugins);
    let installed = plugin_folder::Folder::new(folder).names();
    let mut report = skill_lang::diag::Report::default();
    let skills = skill_lang::load::load_skills(skills, &mut report);
    for d in &report.problems {
        eprintln!("{d}");
    }
    anyhow::ensure!(report.is_ok(), "the skills have problems (above)");
    let names = skill_lang::types::CellNames::of(&config);
    let checker = skill_lang::check::Checker::new(
        skill_lang::primitives::all(Some(&config)),
        &skills,
        names,
        Some(&config),
    );
    let calls: Vec<_> = checker.callables.values().cloned().collect();
    let known = cellhost::schema::Known {
        cell: &config,
        plugins: &installed,
    };
    for p in cellhost::schema::write(out, &calls, &known)? {
        println!("{}", p.display());
    }
    Ok(())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    // A kernel path this CPU cannot run is refused before anything moves, not by a panic at
    // the servo's first inference with the arm out of its home pose.
    if !matches!(
        cli.command,
        Command::Check { .. }
            | Command::Schema { .. }
            | Command::CompilePlugin { .. }
            | Command::Plugin { .. }
    ) && let Err(e) = graspnet::isa::Isa::from_env()
    {
        eprintln!("cellhost: {e}; nothing was run");
        return ExitCode::from(1);
    }
    match cli.command {
        Command::Check {
            program,
            skills,
            workspace,
            plugins,
        } => {
            use skill_lang::load::PluginsAt;
            let skills = skills_or_default(skills);
            let default = default_plugins();
            let at = match &plugins {
                Some(p) => PluginsAt::Given(p),
                None => PluginsAt::CellOr(&default),
            };
            let checked = skill_lang::load::check_program_with(&program, &skills, workspace.as_deref(), at);
            for d in &checked.report.problems {
                eprintln!("{d}");
            }
            if checked.report.is_ok() {
                let steps = checked.program.as_ref().map_or(0, |p| p.steps.len());
                println!(
                    "{}: ok ({steps} steps; skills: {})",
                    program.display(),
                    checked
                        .skills
                        .iter()
                        .map(|s| s.name.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                );
                ExitCode::SUCCESS
            } else {
                eprintln!(
                    "{}: {} problem(s); nothing was run",
                    program.display(),
                    checked.report.problems.len()
                );
                ExitCode::from(1)
            }
        }
        Command::Run {
            program,
            skills,
            connect,
            via_router,
            keep_reports,
            workspace,
            plugins,
            train_iterations,
            record,
            no_record,
            record_cap_mb,
        } => {
            use cellhost::run::{Ended, RunArgs, run};
            let args = RunArgs {
                program,
                skills: skills_or_default(skills),
                connect,
                via_router,
                keep_reports: keep_reports.map(|k| k as usize),
                workspace,
                plugins,
                record: !no_record,
                record_to: record,
                record_cap_mb,
                options: run_options(train_iterations),
                stop: None,
                live: None,
            };
            match run(args) {
                Ok(Ended::Done) => ExitCode::SUCCESS,
                Ok(Ended::Invalid) => ExitCode::from(1),
                Ok(Ended::Failed) => ExitCode::from(3),
                Ok(Ended::Interrupted) => ExitCode::from(130),
                Err(e) => {
                    eprintln!("cellhost: {e:#}");
                    ExitCode::from(3)
                }
            }
        }
        Command::Serve {
            cell,
            programs,
            skills,
            workspace,
            connect,
            listen,
            token,
            plugins,
            train_iterations,
        } => {
            let programs = programs.unwrap_or_else(|| {
                cell.parent()
                    .unwrap_or(std::path::Path::new("."))
                    .join("programs")
            });
            let args = cellhost::serve::ServeArgs {
                cell,
                programs,
                skills: skills_or_default(skills),
                workspace,
                connect,
                listen,
                token: token.or_else(|| std::env::var("CELLHOST_TOKEN").ok()),
                plugins,
                options: run_options(train_iterations),
            };
            match cellhost::serve::serve(args) {
                Ok(()) => ExitCode::SUCCESS,
                Err(e) => {
                    eprintln!("cellhost serve: {e:#}");
                    ExitCode::from(3)
                }
            }
        }
        Command::Jog { cell, connect } => match jog(&cell, &connect) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("cellhost jog: {e:#}");
                ExitCode::from(3)
            }
        },
        Command::Eval { what } => match cellhost::eval::cli::run(what) {
            Ok(true) => ExitCode::SUCCESS,
            Ok(false) => ExitCode::from(2),
            Err(e) => {
                eprintln!("cellhost eval: {e:#}");
                ExitCode::from(3)
            }
        },
        Command::Plugin { what } => match cellhost::plugin_cli::run(what, &default_plugins()) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("cellhost plugin: {e:#}");
                ExitCode::from(1)
            }
        },
        Command::Schema {
            out,
            skills,
            cell,
            plugins,
        } => match schema(&out, &skills_or_default(skills), &cell, plugins) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("cellhost schema: {e:#}");
                ExitCode::from(1)
            }
        },
        Command::Replay {
            recording,
            plugin,
            wasm,
            config,
            plugins,
            tolerance_px,
            tolerance_deg,
            show,
        } => {
            let args = cellhost::replay::ReplayArgs {
                recording,
                plugin,
                wasm,
                config,
                plugins_dir: plugins.unwrap_or_else(default_plugins),
                tolerance_px,
                tolerance_deg,
                show,
            };
            match cellhost::replay::replay(&args) {
                Ok(r) => {
                    println!(
                        "replay: {} servo phase(s), {} steps compared, {} differ{}",
                        r.phases,
                        r.compared,
                        r.differ,
                        match r.missing {
                            0 => String::new(),
                            m => format!(", {m} not compared (frames not recorded)"),
                        }
                    );
                    match r.differ {
                        0 => ExitCode::SUCCESS,
                        _ => ExitCode::from(2),
                    }
                }
                Err(e) => {
                    eprintln!("cellhost replay: {e:#}");
                    ExitCode::from(1)
                }
            }
        }
        Command::CompilePlugin { cache, wasm } => {
            // A host killed outright leaves no compiler behind taking its cores: the cache
            // entry it would write is written whole or not at all.
            let parent = std::os::unix::process::parent_id();
            std::thread::spawn(move || {
                loop {
                    std::thread::sleep(std::time::Duration::from_millis(200));
                    if std::os::unix::process::parent_id() != parent {
                        std::process::exit(1);
                    }
                }
            });
            for w in &wasm {
                if let Err(e) = plugin_runtime::compile_into_cache(&cache, w) {
                    eprintln!("cellhost compile-plugin: {e}");
                    return ExitCode::from(1);
                }
            }
            ExitCode::SUCCESS
        }
    }
}
