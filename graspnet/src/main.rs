//! `graspnet`: train, evaluate, export and look at GraspNet models from the command line.
//! The host's train skill calls the library, not this CLI.

// Training frees and takes back buffers of 8-74 MB every step (Cargo.toml).
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

use anyhow::Context;
use clap::{Parser, Subcommand};
use graspnet::demo::{Demo, load_all};
use graspnet::progress::bar;
use graspnet::recipe::{Job, JobProgress, Recipe};
use graspnet::train::Progress;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

#[derive(Parser)]
#[command(
    name = "graspnet",
    version,
    about = "GraspNet: learn to grasp from one demonstration"
)]
struct Cli {
    /// Training device: `flex` (CPU, default) or, built with `--features cuda`, `cuda`.
    #[arg(long, global = true, default_value = "flex")]
    device: String,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// The paper's evaluation: every object x recipe x seed, test accuracy on 10,000 samples,
    /// a markdown table beside the paper's, JSON, and validation-curve plots. Resumable.
    Eval {
        #[arg(long)]
        demos: PathBuf,
        #[arg(long, default_value = "runs/eval")]
        out: PathBuf,
        #[arg(
            long,
            value_enum,
            value_delimiter = ',',
            default_value = "single,multi,reptile"
        )]
        recipes: Vec<Recipe>,
        #[arg(long, value_delimiter = ',', default_value = "0,1,2,3,4")]
        seeds: Vec<u64>,
        /// Only these objects (default: all).
        #[arg(long, value_delimiter = ',')]
        objects: Option<Vec<String>>,
        /// Override every recipe's iteration count.
        #[arg(long)]
        iterations: Option<usize>,
        /// Reptile's outer iterations (the paper: 250).
        #[arg(long, default_value_t = 250)]
        meta_outer: usize,
    },
    /// Meta-train Reptile's initial weights for an object (over the other demonstrations).
    Meta {
        #[arg(long)]
        demos: PathBuf,
        #[arg(long)]
        object: String,
        #[arg(long, default_value_t = 0)]
        seed: u64,
        #[arg(long, default_value = "models")]
        out: PathBuf,
    },
    /// Export a raw parameter file (.params, e.g. Reptile's cache), or without --params an
    /// untrained network with seeded random weights (benchmarks), as a checked ONNX model.
    Export {
        #[arg(long)]
        params: Option<PathBuf>,
        /// The `object` metadata of the exported model.
        #[arg(long, default_value = "untrained")]
        object: String,
        /// Seed of the random weights (without --params).
        #[arg(long, default_value_t = 0)]
        seed: u64,
        #[arg(long)]
        out: PathBuf,
    },
    /// Draw a model's activation map over a frame: heatmap, peak, and the arrow the servo would
    /// follow from the image centre.
    Overlay {
        /// An exported model (.onnx).
        #[arg(long)]
        model: PathBuf,
        /// A 640x480 frame (PNG).
        #[arg(long)]
        frame: PathBuf,
        #[arg(long)]
        out: PathBuf,
    },
    /// Check an exported model as the servo reads it: its own demonstration turned through
    /// the rotation search, and every demonstration frame for cells that score above the
    /// confidence floor on bare table or on other objects (docs/graspnet.md). Exit code 2
    /// when it fails.
    Verify {
        #[arg(long)]
        demos: PathBuf,
        #[arg(long)]
        object: String,
        /// The exported model (.onnx).
        #[arg(long)]
        model: PathBuf,
        /// Print the verdict as JSON.
        #[arg(long)]
        json: bool,
        /// Write the crops of the worst wrong answer in each frame here (PNG), as the network
        /// sees them.
        #[arg(long)]
        sheet: Option<PathBuf>,
    },
    /// Time training steps on a fixed batch (what `cargo xtask bench train` compares with PyTorch).
    Bench {
        #[arg(long, default_value_t = 512)]
        steps: usize,
        #[arg(long, default_value_t = 64)]
        batch: usize,
        #[arg(long, default_value_t = 20)]
        warmup: usize,
        /// Also time the rest of an iteration (samples, patch matrices, a mining) on this
        /// folder's demonstrations...
        #[arg(long, requires = "object")]
        demos: Option<PathBuf>,
        /// ...with this block as the target.
        #[arg(long, requires = "demos")]
        object: Option<String>,
    },
    /// Say which instruction sets the hand-written kernels can run on this CPU, and which one
    /// they run (the best, or the one `GRASPNET_KERNELS` names: plain, avx2, avx512).
    Kernels,
    /// Show the rotations under which an object's demonstration looks the same.
    Symmetry {
        #[arg(long)]
        demos: PathBuf,
        #[arg(long)]
        object: String,
        #[arg(long, default_value_t = graspnet::symmetry::DEFAULT_THRESHOLD)]
        threshold: f32,
    },
    /// Write a contact sheet of the first training samples for an object (PNG): positives
    /// framed green, negatives red.
    Samples {
        #[arg(long)]
        demos: PathBuf,
        #[arg(long)]
        object: String,
        #[arg(long, value_enum, default_value = "multi")]
        recipe: Recipe,
        #[arg(long, default_value_t = 0)]
        seed: u64,
        #[arg(long, default_value_t = 48)]
        count: usize,
        /// With the light turned in some (as `train --relight`).
        #[arg(long)]
        relight: bool,
        /// Also seen from off to one side (as `train --parallax`).
        #[arg(long)]
        parallax: bool,
        #[arg(long)]
        out: PathBuf,
    },
    /// Train a GraspNet for one object and export it (ONNX + model card).
    Train {
        /// Folder of demonstrations (`<object>/demo.yaml` + `frame.png`).
        #[arg(long)]
        demos: PathBuf,
        /// The object to train for (a folder of --demos).
        #[arg(long)]
        object: String,
        #[arg(long, value_enum, default_value = "multi")]
        recipe: Recipe,
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Override the recipe's number of iterations.
        #[arg(long)]
        iterations: Option<usize>,
        /// Label every rotation as the paper does, ignoring the object's symmetry.
        #[arg(long)]
        no_symmetry: bool,
        /// Also train on samples with the light turned about the object (docs/graspnet.md).
        #[arg(long)]
        relight: bool,
        /// Also train on samples seen from off to one side, not only from straight above as
        /// the paper does (docs/graspnet.md); the last attempt the check makes is from above.
        #[arg(long)]
        parallax: bool,
        /// Train without mining hard negatives on the target's frame, as the paper does
        /// (docs/graspnet.md).
        #[arg(long)]
        no_hard_negatives: bool,
        /// Draw the target's far and hard negatives from its own frame only, and stop at the
        /// recipe's last iteration, as graspnet did before the check after training
        /// (docs/graspnet.md).
        #[arg(long)]
        own_frame_only: bool,
        /// Where <object>.onnx and <object>.yaml go.
        #[arg(long, default_value = "models")]
        out: PathBuf,
        /// Skip the 10,000-sample test accuracy.
        #[arg(long)]
        no_test: bool,
        /// Trainings to try (each with its own seed) until one passes the check after
        /// training (`graspnet verify`); 0: no check.
        #[arg(long, default_value_t = graspnet::pipeline::Check::DEFAULT.attempts)]
        attempts: usize,
        /// When no attempt passes, write the best anyway (its card says it failed) instead of
        /// refusing.
        #[arg(long)]
        keep_failed: bool,
    },
}

fn device(name: &str) -> anyhow::Result<burn::prelude::Device> {
    use burn::prelude::Device;
    Ok(match name {
        "flex" => Device::flex().autodiff(),
        #[cfg(feature = "cuda")]
        "cuda" => Device::cuda(0).autodiff(),
        other => anyhow::bail!("unknown device {other:?}: flex, or cuda when built with --features cuda"),
    })
}

/// A Ctrl-C flag: training stops at the next iteration and writes nothing.
fn interrupt_flag() -> anyhow::Result<Arc<AtomicBool>> {
    let stop = Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    ctrlc::set_handler(move || flag.store(true, Ordering::Relaxed))
        .context("installing the Ctrl-C handler")?;
    Ok(stop)
}

fn split(demos: Vec<Demo>, object: &str, root: &Path) -> anyhow::Result<(Demo, Vec<Demo>)> {
    let names: Vec<String> = demos.iter().map(|d| d.name().to_string()).collect();
    let (mut target, others): (Vec<Demo>, Vec<Demo>) = demos.into_iter().partition(|d| d.name() == object);
    let target = target.pop().with_context(|| {
        format!(
            "{}: no demonstration of {object:?}; demonstrations: {}",
            root.display(),
            names.join(", ")
        )
    })?;
    Ok((target, others))
}

fn main() -> anyhow::Result<()> {
    tracing_subscriber::fmt().with_writer(std::io::stderr).init();
    let cli = Cli::parse();
    graspnet::isa::Isa::from_env().map_err(anyhow::Error::msg)?;
    let device = device(&cli.device)?;
    match cli.command {
        Command::Kernels => println!("{}", graspnet::isa::summary()),
        Command::Bench {
            steps,
            batch,
            warmup,
            demos,
            object,
        } => {
            let t = graspnet::bench::training_steps(&device, steps, batch, warmup);
            let mut out = serde_json::json!({
                "framework": format!("graspnet, {} kernels", graspnet::isa::Isa::chosen()),
                "median_ms": t.median_ms,
                "total_s": t.total_s,
                "cpu": graspnet::isa::cpu_model(),
                "kernels": graspnet::isa::Isa::chosen().name(),
            });
            if let (Some(demos), Some(object)) = (demos, object) {
                let (target, others) = split(load_all(&demos)?, &object, &demos)?;
                let parts = graspnet::bench::iteration_parts(&target, &others, batch, &device);
                out["parts"] = serde_json::to_value(parts)?;
            }
            println!("{out}");
        }
        Command::Eval {
            demos,
            out,
            recipes,
            seeds,
            objects,
            iterations,
            meta_outer,
        } => {
            let all = load_all(&demos)?;
            let mut meta = graspnet::reptile::ReptileOptions::paper();
            meta.outer_iterations = meta_outer;
            let plan = graspnet::eval::Plan {
                recipes: recipes.clone(),
                seeds,
                objects: objects.clone(),
                iterations,
                meta,
                out: out.clone(),
            };
            let stop = interrupt_flag()?;
            let runs_bar = bar(0, "runs");
            let step_bar = bar(0, "train");
            let runs = graspnet::eval::evaluate(&plan, &all, &device, &stop, &mut |p| match p {
                graspnet::eval::EvalProgress::Start {
                    object,
                    recipe,
                    seed,
                    done,
                    of,
                } => {
                    runs_bar.set_length(of as u64);
                    runs_bar.set_position(done as u64);
                    runs_bar.set_message(format!("{object} {} seed {seed}", recipe.name()));
                }
                graspnet::eval::EvalProgress::Job(JobProgress::Meta(m)) => {
                    step_bar.set_length(m.of as u64);
                    step_bar.set_position(m.iteration as u64);
                    step_bar.set_message(format!("meta loss {:.3}", m.loss));
                }
                graspnet::eval::EvalProgress::Job(JobProgress::Train(Progress::Step {
                    iteration,
                    of,
                    loss,
                })) => {
                    step_bar.set_length(of as u64);
                    step_bar.set_position(iteration as u64);
                    step_bar.set_message(format!("loss {loss:.3}"));
                }
                graspnet::eval::EvalProgress::Job(
                    JobProgress::Train(Progress::Validated { .. } | Progress::Mined(_))
                    | JobProgress::Checked { .. },
                ) => {}
            })?;
            runs_bar.finish();
            step_bar.finish_and_clear();
            let names: Vec<String> =
                objects.unwrap_or_else(|| all.iter().map(|d| d.name().to_string()).collect());
            let summary = graspnet::eval::write_report(&out, &runs, &names, &recipes)?;
            println!("{}", graspnet::eval::markdown(&summary));
            println!("report: {}", out.join("results.md").display());
        }
        Command::Meta {
            demos,
            object,
            seed,
            out,
        } => {
            let (target, others) = split(load_all(&demos)?, &object, &demos)?;
            let mut job = Job::new(Recipe::Reptile, seed);
            job.cache_dir = Some(out.join("cache"));
            let stop = interrupt_flag()?;
            let b = bar(job.meta.outer_iterations as u64, "meta");
            let (phi, cached) =
                graspnet::reptile::initial_weights(&job, &others, &device, &stop, &mut |m| {
                    b.set_position(m.iteration as u64);
                    b.set_message(format!("loss {:.3}", m.loss));
                })?;
            b.finish();
            let key = graspnet::reptile::cache_key(&others, &job.meta, seed);
            println!(
                "{object}: meta-learned initial weights ({} parameters) over {} demonstrations{}: {}",
                phi.len(),
                others.len(),
                if cached { ", from the cache" } else { "" },
                out.join("cache").join(format!("reptile-{key}.params")).display()
            );
            let _ = target;
        }
        Command::Export {
            params,
            object,
            seed,
            out,
        } => {
            let plain = burn::prelude::Device::flex();
            plain.seed(seed);
            let model = graspnet::model::GraspNet::new(&plain);
            let mut meta = graspnet::export::geometry_metadata();
            meta.push(("object".into(), object));
            let model = match &params {
                Some(params) => {
                    let flat = graspnet::reptile::load_params(params)?;
                    anyhow::ensure!(
                        flat.len() == model.param_count(),
                        "{}: {} parameters, GraspNet has {}",
                        params.display(),
                        flat.len(),
                        model.param_count()
                    );
                    meta.push(("source".into(), params.display().to_string()));
                    model.with_flat(&flat)
                }
                None => {
                    meta.push(("source".into(), format!("untrained, seed {seed}")));
                    model
                }
            };
            let crop: Vec<f32> = (0..3 * 128 * 128u64)
                .map(|i| ((i * 7919) % 1000) as f32 / 500.0 - 1.0)
                .collect();
            let frame: Vec<f32> = (0..3 * 480 * 640u64)
                .map(|i| ((i * 104_729) % 1000) as f32 / 500.0 - 1.0)
                .collect();
            let (onnx, diff) = graspnet::export::export_checked(&model, &meta, &crop, &frame, (480, 640))?;
            graspnet::atomic::write(&out, &onnx)?;
            println!("{} (tract agrees within {diff:.1e})", out.display());
        }
        Command::Overlay { model, frame, out } => {
            let onnx = std::fs::read(&model).with_context(|| format!("{}: cannot read", model.display()))?;
            let img = image::open(&frame)
                .with_context(|| format!("{}: not a readable image", frame.display()))?
                .to_rgb8();
            let f = graspnet::frame::Frame::from_rgb8(&img);
            let input: Vec<f32> = f
                .data
                .iter()
                .map(|v| (v - graspnet::model::PIXEL_MEAN) / graspnet::model::PIXEL_STD)
                .collect();
            let data = graspnet::export::run_tract(&onnx, &input, f.height, f.width)?;
            let map = graspnet::map::ActivationMap {
                width: graspnet::model::map_size(f.width),
                height: graspnet::model::map_size(f.height),
                data,
            };
            let peak = map.peak();
            let caption = model
                .file_stem()
                .and_then(|s| s.to_str())
                .unwrap_or("model")
                .to_string();
            graspnet::plot::overlay(&out, &f, &map, &peak, &caption)?;
            let (cu, cv) = f.centre();
            println!(
                "peak {:.3} at ({:.1}, {:.1}): {:.1} px right, {:.1} px down of the centre",
                peak.value,
                peak.u,
                peak.v,
                peak.u - cu,
                peak.v - cv
            );
            println!("{}", out.display());
        }
        Command::Verify {
            demos,
            object,
            model,
            json,
            sheet,
        } => {
            let (target, others) = split(load_all(&demos)?, &object, &demos)?;
            let onnx = std::fs::read(&model).with_context(|| format!("{}: cannot read", model.display()))?;
            let export = graspnet::export::read_onnx(&onnx).with_context(|| model.display().to_string())?;
            let symmetry = graspnet::recipe::symmetry_of(&target, true);
            let verdict = graspnet::verify::verify(&export.flat, &target, &others, &symmetry);
            if json {
                println!("{}", serde_json::to_string(&verdict)?);
            } else {
                println!("{object}: {}", verdict.summary(&object));
                for f in &verdict.found {
                    println!(
                        "  own frame turned {:+4.0} deg: {:.2}, {:.1} px and {:.1} deg off{}",
                        f.turn_deg,
                        f.score,
                        f.off_px,
                        f.off_deg,
                        if f.right { "" } else { "  WRONG" }
                    );
                }
                for m in &verdict.worst {
                    println!(
                        "  {:.2} in {}'s frame at ({:.0}, {:.0}) turned {:+.0} deg: {:?}",
                        m.score, m.frame, m.at[0], m.at[1], m.turn_deg, m.looks
                    );
                }
            }
            if let Some(path) = sheet {
                let frames: Vec<&Demo> = std::iter::once(&target).chain(&others).collect();
                let places: Vec<_> = verdict
                    .worst
                    .iter()
                    .filter_map(|m| {
                        let d = frames.iter().find(|d| d.name() == m.frame)?;
                        Some((&d.frame, (m.at[0], m.at[1]), m.turn_deg))
                    })
                    .collect();
                graspnet::sheet::crops(&places)
                    .save(&path)
                    .with_context(|| format!("writing {}", path.display()))?;
                println!("{}", path.display());
            }
            if !verdict.passed() {
                std::process::exit(2);
            }
        }
        Command::Symmetry {
            demos,
            object,
            threshold,
        } => {
            let (target, _) = split(load_all(&demos)?, &object, &demos)?;
            let (sym, curve) = graspnet::symmetry::Symmetry::detect(&target.frame, threshold);
            if sym.invariant {
                println!("{object}: looks the same at every angle (threshold {threshold})");
            } else {
                println!(
                    "{object}: looks the same at {:?} deg (threshold {threshold})",
                    sym.angles
                );
            }
            for a in (0..360).step_by(15) {
                println!("{a:>4} deg  {:.3}", curve[a]);
            }
        }
        Command::Samples {
            demos,
            object,
            recipe,
            seed,
            count,
            relight,
            parallax,
            out,
        } => {
            let (target, others) = split(load_all(&demos)?, &object, &demos)?;
            let scheme = match recipe {
                Recipe::Single => graspnet::sampler::Scheme::Single,
                _ => graspnet::sampler::Scheme::Multi,
            };
            let symmetry = graspnet::recipe::symmetry_of(&target, true);
            let frames = others.iter().map(|d| &d.frame).collect();
            let sampler = graspnet::sampler::Sampler::new(&target.frame, frames, symmetry, scheme, seed);
            // As training draws them (graspnet::recipe).
            let sampler = if relight { sampler.with_relight() } else { sampler };
            let sampler = if parallax {
                sampler.with_parallax()
            } else {
                sampler
            };
            let sampler = sampler.with_table_elsewhere();
            graspnet::sheet::samples(&sampler, count)
                .save(&out)
                .with_context(|| format!("writing {}", out.display()))?;
            println!("{}", out.display());
        }
        Command::Train {
            demos,
            object,
            recipe,
            seed,
            iterations,
            no_symmetry,
            relight,
            parallax,
            no_hard_negatives,
            own_frame_only,
            out,
            no_test,
            attempts,
            keep_failed,
        } => {
            let all = load_all(&demos)?;
            let (target, others) = split(all, &object, &demos)?;
            let mut job = Job::new(recipe, seed);
            job.iterations = iterations;
            job.symmetry_aware = !no_symmetry;
            job.relight = relight;
            job.parallax = parallax;
            job.hard_negatives = !no_hard_negatives;
            job.table_elsewhere = !own_frame_only;
            job.cache_dir = Some(out.join("cache"));
            let stop = interrupt_flag()?;
            let mut bars = graspnet::progress::Bars::new(job.meta.outer_iterations);
            let written = graspnet::pipeline::train_and_export(
                &job,
                &target,
                &others,
                graspnet::pipeline::Output {
                    dir: &out,
                    test_accuracy: !no_test,
                    check: graspnet::pipeline::Check {
                        attempts,
                        refuse: !keep_failed,
                    },
                },
                &device,
                &stop,
                &mut |p| bars.observe(p),
            )?;
            bars.finish();
            let c = &written.card;
            let test = c
                .test_accuracy
                .map_or("not measured".into(), |t| format!("{t:.3}"));
            println!(
                "{object}: {} recipe, seed {}, {} iterations in {:.1} s; validation accuracy {:.3}, test accuracy {test}",
                c.recipe, c.seed, c.iterations, c.wall_time_s, c.validation_accuracy
            );
            if let Some(check) = &c.check {
                for a in &check.attempts {
                    println!("  check, seed {}: {}", a.seed, a.summary);
                }
            }
            let (onnx, card) = graspnet::card::paths(&out, &object);
            println!("model: {}\ncard:  {}", onnx.display(), card.display());
        }
    }
    Ok(())
}
