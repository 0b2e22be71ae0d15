//! `graspnet`: train, evaluate, export and look at GraspNet models from the command line.
//! The host's train skill calls the library, not this CLI.

use anyhow::Context;
use clap::{Parser, Subcommand};
use graspnet::demo::{Demo, load_all};
use graspnet::recipe::{Job, JobProgress, Recipe};
use graspnet::train::Progress;
use indicatif::{ProgressBar, ProgressStyle};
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
    /// Show the rotations under which an object's demonstration looks the same.
    Symmetry {
        #[arg(long)]
        demos: PathBuf,
        #[arg(long)]
        object: String,
        #[arg(long, default_value_t = graspnet::symmetry::DEFAULT_THRESHOLD)]
        threshold: f32,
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
        /// Where <object>.onnx and <object>.yaml go.
        #[arg(long, default_value = "models")]
        out: PathBuf,
        /// Skip the 10,000-sample test accuracy.
        #[arg(long)]
        no_test: bool,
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

fn bar(len: u64, what: &str) -> ProgressBar {
    let b = ProgressBar::new(len);
    b.set_style(
        ProgressStyle::with_template(&format!(
            "{what:>8} [{{bar:30}}] {{pos}}/{{len}} {{msg}} ({{elapsed}}, eta {{eta}})"
        ))
        .expect("valid template")
        .progress_chars("=> "),
    );
    b
}

fn main() -> anyhow::Result<()> {
    tracing_subscriber::fmt().with_writer(std::io::stderr).init();
    let cli = Cli::parse();
    let device = device(&cli.device)?;
    match cli.command {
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
        Command::Train {
            demos,
            object,
            recipe,
            seed,
            iterations,
            no_symmetry,
            out,
            no_test,
        } => {
            let all = load_all(&demos)?;
            let (target, others) = split(all, &object, &demos)?;
            let mut job = Job::new(recipe, seed);
            job.iterations = iterations;
            job.symmetry_aware = !no_symmetry;
            job.cache_dir = Some(out.join("cache"));
            let stop = interrupt_flag()?;
            let (meta_bar, train_bar) = (bar(job.meta.outer_iterations as u64, "meta"), bar(0, "train"));
            let (mut loss, mut acc) = (f32::NAN, f64::NAN);
            let written = graspnet::pipeline::train_and_export(
                &job,
                &target,
                &others,
                graspnet::pipeline::Output {
                    dir: &out,
                    test_accuracy: !no_test,
                },
                &device,
                &stop,
                &mut |p| match p {
                    JobProgress::Meta(m) => {
                        meta_bar.set_position(m.iteration as u64);
                        meta_bar.set_message(format!("loss {:.3}", m.loss));
                    }
                    JobProgress::Train(Progress::Step {
                        iteration,
                        of,
                        loss: l,
                    }) => {
                        train_bar.set_length(of as u64);
                        train_bar.set_position(iteration as u64);
                        loss = l;
                        train_bar.set_message(format!("loss {loss:.3} val {acc:.3}"));
                    }
                    JobProgress::Train(Progress::Validated { accuracy, .. }) => acc = accuracy,
                },
            )?;
            meta_bar.finish_and_clear();
            train_bar.finish();
            let c = &written.card;
            let test = c
                .test_accuracy
                .map_or("not measured".into(), |t| format!("{t:.3}"));
            println!(
                "{object}: {} recipe, {} iterations in {:.1} s; validation accuracy {:.3}, test accuracy {test}",
                c.recipe, c.iterations, c.wall_time_s, c.validation_accuracy
            );
            let (onnx, card) = graspnet::card::paths(&out, &object);
            println!("model: {}\ncard:  {}", onnx.display(), card.display());
        }
    }
    Ok(())
}
