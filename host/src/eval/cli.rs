//! The `cellhost eval` subcommands.

use super::split::Split;
use super::{detect, episodes, scenes};
use crate::layout::Shuffle;
use anyhow::Context;
use cell_config::CellConfig;
use graspnet::demo::Demo;
use graspnet::symmetry::{DEFAULT_THRESHOLD, Symmetry};
use plugin_runtime::{Limits, Runtime};
use std::path::{Path, PathBuf};
use std::time::Duration;

#[derive(clap::Subcommand)]
pub enum EvalCommand {
    /// Render held-out scenes of a taught block (simulator only): PNGs + scenes.yaml.
    Scenes {
        /// The workspace whose demos/<object> was taught by the simulator's operator.
        #[arg(long)]
        workspace: PathBuf,
        #[arg(long)]
        object: String,
        /// Seeds first..first+count of the split (the layouts `sim_shuffle` draws for them, as
        /// an episode of the same seed draws).
        #[arg(long, default_value_t = 20)]
        count: u64,
        #[arg(long, default_value_t = 0)]
        first_seed: u64,
        /// Which layouts: `dev` (seeds 0-499) or `report` (500-999, for the published figures
        /// only; docs/evaluation.md).
        #[arg(long, value_enum, default_value = "dev")]
        split: Split,
        #[arg(long, default_value_t = 0.08)]
        offset_m: f64,
        #[arg(long, default_value_t = 45.0)]
        turn_deg: f64,
        #[arg(long, default_value_t = 3)]
        others: usize,
        /// Default: <workspace>/scenes/<object>.
        #[arg(long)]
        out: Option<PathBuf>,
        #[arg(long, default_value = concat!(env!("CARGO_MANIFEST_DIR"), "/../cells/panda-blocks/cell.yaml"))]
        cell: PathBuf,
        #[arg(long)]
        connect: Vec<String>,
    },
    /// Grasp-success episodes (simulator only): per block and seed, shuffle the table, run a
    /// pick with `cellhost run`, judge by the truth. Resumes an interrupted evaluation.
    Episodes {
        /// The workspace with every block taught (sim operator) and the models trained.
        #[arg(long)]
        workspace: PathBuf,
        /// Blocks to pick (default: every block of the cell).
        #[arg(long, value_delimiter = ',')]
        objects: Vec<String>,
        #[arg(long, default_value_t = 20)]
        episodes: u64,
        /// The first seed, counted from the split's start.
        #[arg(long, default_value_t = 0)]
        first_seed: u64,
        /// Which layouts: `dev` (seeds 0-499) or `report` (500-999, for the published figures
        /// only; docs/evaluation.md).
        #[arg(long, value_enum, default_value = "dev")]
        split: Split,
        #[arg(long, default_value = "vision-grasp")]
        plugin: String,
        /// The plugin's settings for every pick (YAML), e.g. `{rotation_max_deg: 0}`: no
        /// rotation search. Give such a variant its own --out.
        #[arg(long, default_value = "")]
        plugin_config: String,
        #[arg(long, default_value_t = 0.08)]
        offset_m: f64,
        #[arg(long, default_value_t = 45.0)]
        turn_deg: f64,
        /// Default: <workspace>/eval/<plugin>.
        #[arg(long)]
        out: Option<PathBuf>,
        /// The plugins' folder, passed to `cellhost run`.
        #[arg(long)]
        plugins: Option<PathBuf>,
        #[arg(long, default_value = concat!(env!("CARGO_MANIFEST_DIR"), "/../cells/panda-blocks/cell.yaml"))]
        cell: PathBuf,
        #[arg(long)]
        connect: Vec<String>,
    },
    /// The evaluation's report from its compact record: tables (markdown) and pictures,
    /// every figure recomputed from the record alone. With --run, the record is first
    /// gathered from a run folder of `cargo xtask eval`.
    Report {
        /// A run folder of `cargo xtask eval`: gathered into --records first.
        #[arg(long)]
        run: Option<PathBuf>,
        /// The compact record, JSON lines (docs/evaluation/*.jsonl).
        #[arg(long)]
        records: PathBuf,
        /// Where summary.md and the pictures go.
        #[arg(long)]
        out: PathBuf,
        /// The pictures' file-name prefix.
        #[arg(long, default_value = "eval")]
        prefix: String,
    },
    /// A plugin's first answer on each scene of a folder: right or wrong, and by how much.
    Detect {
        /// A folder written by `cellhost eval scenes`.
        scenes: PathBuf,
        /// The plugin's model (vision-grasp: the ONNX; template-match: the demo's frame.png).
        #[arg(long)]
        model: PathBuf,
        /// The object's demonstration folder (its symmetry decides which answers are right).
        #[arg(long)]
        demo: PathBuf,
        /// The plugin's .wasm file.
        #[arg(long)]
        plugin: PathBuf,
        /// Write the answers as JSON lines here.
        #[arg(long)]
        json: Option<PathBuf>,
    },
}

pub fn run(cmd: EvalCommand) -> anyhow::Result<bool> {
    match cmd {
        EvalCommand::Scenes {
            workspace,
            object,
            count,
            first_seed,
            split,
            offset_m,
            turn_deg,
            others,
            out,
            cell,
            connect,
        } => {
            let seeds = split.take(first_seed, count)?;
            let config = CellConfig::load(&cell)?;
            let demo = Demo::load(&workspace.join("demos").join(&object))?;
            let c = cell_client::Cell::connect(&config, &crate::run::endpoints(&config, &connect, false))?;
            c.wait_alive(Duration::from_secs(10))
                .with_context(|| format!("no cell {}", config.id))?;
            let out = out.unwrap_or_else(|| workspace.join("scenes").join(&object));
            let shuffle = Shuffle {
                offset_m,
                turn_deg,
                others,
                seed: seeds.start,
            };
            let s = scenes::record(&c, &config, &demo, shuffle, seeds, &out)?;
            println!("{} scenes of {object} in {}", s.len(), out.display());
            Ok(true)
        }
        EvalCommand::Episodes {
            workspace,
            objects,
            episodes,
            first_seed,
            split,
            plugin,
            plugin_config,
            offset_m,
            turn_deg,
            out,
            plugins,
            cell,
            connect,
        } => {
            let objects = if objects.is_empty() {
                CellConfig::load(&cell)?
                    .blocks
                    .iter()
                    .map(|b| b.name.clone())
                    .collect()
            } else {
                objects
            };
            let plan = episodes::Plan {
                out: out.unwrap_or_else(|| workspace.join("eval").join(&plugin)),
                cell_file: cell,
                workspace,
                objects,
                seeds: split.take(first_seed, episodes)?,
                plugin,
                plugin_config,
                offset_m,
                turn_deg,
                connect,
                run_args: plugins
                    .map(|p| vec!["--plugins".to_string(), p.display().to_string()])
                    .unwrap_or_default(),
            };
            let stop = crate::run::interrupt_flag()?;
            let all = episodes::run(&plan, &stop)?;
            let mut summary = episodes::summary(&all);
            for p in episodes::plots(&plan.out, &all)? {
                let name = p.file_name().unwrap_or_default().to_string_lossy().to_string();
                summary += &format!("\n![{name}]({name})\n");
            }
            graspnet::atomic::write(&plan.out.join("summary.md"), summary.as_bytes())?;
            println!("{summary}");
            println!("{}", plan.out.join("episodes.jsonl").display());
            Ok(all.iter().all(|e| e.success))
        }
        EvalCommand::Report {
            run,
            records,
            out,
            prefix,
        } => {
            if let Some(run) = run {
                super::report::write(&records, &super::report::gather(&run)?)?;
            }
            let all = super::report::read(&records)?;
            std::fs::create_dir_all(&out).with_context(|| format!("{}: cannot create", out.display()))?;
            let mut md = super::report::markdown(&all);
            for p in super::report::plots(&out, &prefix, &all)? {
                let name = p.file_name().unwrap_or_default().to_string_lossy().to_string();
                md += &format!("\n![{name}]({name})\n");
            }
            graspnet::atomic::write(&out.join("summary.md"), md.as_bytes())?;
            println!("{md}");
            println!("{}", out.join("summary.md").display());
            Ok(true)
        }
        EvalCommand::Detect {
            scenes,
            model,
            demo,
            plugin,
            json,
        } => detect_cmd(&scenes, &model, &demo, &plugin, json.as_deref()),
    }
}

fn detect_cmd(
    dir: &Path,
    model: &Path,
    demo: &Path,
    plugin: &Path,
    json: Option<&Path>,
) -> anyhow::Result<bool> {
    let scenes = graspnet::scene::load(dir)?;
    let demo = Demo::load(demo)?;
    let (symmetry, _) = Symmetry::detect(&demo.frame, DEFAULT_THRESHOLD);
    let model = std::fs::read(model).with_context(|| format!("{}: cannot read", model.display()))?;
    let runtime = Runtime::new(None)?;
    let loaded = runtime.load(plugin)?;
    // Generous: this measures answers, not speed.
    let limits = Limits {
        memory_bytes: 512 << 20,
        call_budget: Duration::from_secs(20),
        configure_budget: Duration::from_secs(60),
    };
    let found = detect::run(&runtime, &loaded, limits, &model, &symmetry, dir, &scenes)?;
    let mut lines = String::new();
    for (s, d) in scenes.iter().zip(&found) {
        println!(
            "{}: moved {:.1} cm, turned {:+.1} deg: {} score {:.2}, {:.1} px, {:.1} deg off",
            d.frame,
            100.0 * s.moved_m[0].hypot(s.moved_m[1]),
            s.turned_deg,
            if d.right {
                "right"
            } else if d.seen {
                "WRONG"
            } else {
                "NOT SEEN"
            },
            d.score,
            d.position_error_px,
            d.rotation_error_deg
        );
        lines += &serde_json::to_string(d)?;
        lines.push('\n');
    }
    let right = found.iter().filter(|d| d.right).count();
    println!("{right}/{} right", found.len());
    if let Some(path) = json {
        graspnet::atomic::write(path, lines.as_bytes())?;
    }
    Ok(right == found.len())
}
