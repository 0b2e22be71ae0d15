//! `cargo xtask bench train`: graspnet's training (burn and the hand-written step, the dev profile's optimised build) against PyTorch CPU
//! (graspnet/benches/torch_graspnet.py) on the same network, batch, loss and optimiser, in the
//! same run. PyTorch lives in its own venv, installed on first use: it is 5.5 GB.

use crate::setup::python_env;
use crate::util::{build_bins, output, sh};
use anyhow::Context;
use serde_json::Value;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::Instant;

const TARGET: &str = "red_cube";

pub fn run(root: &Path) -> anyhow::Result<()> {
    let python = python_env(root, ".deps/torch-venv", "xtask/requirements-bench.txt")?;
    build_bins()?;
    let graspnet = root.join("target/debug/graspnet");
    let torch = |steps: usize, warmup: usize| -> anyhow::Result<Value> {
        json(
            Command::new(&python)
                .arg(root.join("graspnet/benches/torch_graspnet.py"))
                .args(steps_args(steps, warmup)),
        )
    };

    println!("\none training step, batch 64, fixed batch (median of 100 after 10 warm-up):");
    let demos = root.join("graspnet/tests/fixtures/demos");
    let burn_step = json(
        Command::new(&graspnet)
            .arg("bench")
            .args(steps_args(100, 10))
            .args(["--object", TARGET])
            .arg("--demos")
            .arg(&demos),
    )?;
    let torch_step = torch(100, 10)?;
    let (b, t) = (ms(&burn_step)?, ms(&torch_step)?);
    println!("  CPU {}", burn_step["cpu"].as_str().unwrap_or("?"));
    println!("  {:<28} {b:>8.1} ms", name(&burn_step));
    println!("  {:<28} {t:>8.1} ms", name(&torch_step));
    println!("  ratio burn / pytorch          {:>8.2}x", b / t);

    let parts = &burn_step["parts"];
    println!("\nthe rest of a training iteration ({TARGET}, multi scheme, medians):");
    println!(
        "  64 crops drawn (sample thread)                {:>8.1} ms",
        field(parts, "sample_ms")?
    );
    println!(
        "    seen from off to one side too (--parallax)  {:>8.1} ms",
        field(parts, "sample_parallax_ms")?
    );
    println!(
        "  one mining of hard negatives (3 in 512 its)   {:>8.1} ms",
        field(parts, "mining_ms")?
    );

    // End to end, as a user waits for it: sampling, validation every 32 iterations and export
    // included on our side; PyTorch's figure is its training steps alone, on a fixed batch.
    let out = root.join("runs/bench-train");
    println!("\nsingle recipe, 512 x 64, end to end ({TARGET}):");
    let single = recipe_wall(&graspnet, &demos, &out, "single")?;
    let torch_512 = total(&torch(512, 10)?)?;
    report(single, torch_512);

    println!("\nreptile fine-tune, 200 x 64, from cached meta-weights ({TARGET}):");
    // Timed from scratch: a cache left by an earlier build would time nothing.
    let cache = out.join("cache");
    if cache.exists() {
        std::fs::remove_dir_all(&cache)?;
    }
    let start = Instant::now();
    sh(Command::new(&graspnet)
        .args(["meta", "--object", TARGET])
        .arg("--demos")
        .arg(&demos)
        .arg("--out")
        .arg(&out)
        .stdout(Stdio::null()))?;
    println!(
        "  meta-training (once per set of demos, then cached): {:.1} s",
        start.elapsed().as_secs_f64()
    );
    let finetune = recipe_wall(&graspnet, &demos, &out, "reptile")?;
    let torch_200 = total(&torch(200, 10)?)?;
    report(finetune, torch_200);
    Ok(())
}

fn steps_args(steps: usize, warmup: usize) -> Vec<String> {
    vec![
        "--steps".into(),
        steps.to_string(),
        "--warmup".into(),
        warmup.to_string(),
        "--batch".into(),
        "64".into(),
    ]
}

/// Trains with the CLI and returns the wall time its model card records.
fn recipe_wall(graspnet: &Path, demos: &Path, out: &Path, recipe: &str) -> anyhow::Result<f64> {
    // Its summary lines would land in the report; its progress bars (stderr) stay.
    sh(Command::new(graspnet)
        .args(["train", "--no-test", "--object", TARGET, "--recipe", recipe])
        .arg("--demos")
        .arg(demos)
        .arg("--out")
        .arg(out)
        .stdout(Stdio::null()))?;
    let card = out.join(format!("{TARGET}.yaml"));
    let text = std::fs::read_to_string(&card).with_context(|| format!("reading {}", card.display()))?;
    text.lines()
        .find_map(|l| l.strip_prefix("wall_time_s:"))
        .with_context(|| format!("{}: no wall_time_s", card.display()))?
        .trim()
        .parse()
        .with_context(|| format!("{}: wall_time_s is not a number", card.display()))
}

fn report(ours: f64, pytorch: f64) {
    println!("  graspnet (burn), end to end    {ours:>8.1} s");
    println!("  pytorch, training steps only   {pytorch:>8.1} s");
    println!("  ratio                          {:>8.2}x", ours / pytorch);
}

fn json(cmd: &mut Command) -> anyhow::Result<Value> {
    let text = output(cmd)?;
    let last = text.lines().last().unwrap_or_default();
    serde_json::from_str(last).with_context(|| format!("not a JSON line: {last:?}"))
}

fn field(v: &Value, key: &str) -> anyhow::Result<f64> {
    v[key].as_f64().with_context(|| format!("{v}: no number {key:?}"))
}

fn ms(v: &Value) -> anyhow::Result<f64> {
    field(v, "median_ms")
}

fn total(v: &Value) -> anyhow::Result<f64> {
    field(v, "total_s")
}

fn name(v: &Value) -> String {
    v["framework"].as_str().unwrap_or("?").to_string()
}
