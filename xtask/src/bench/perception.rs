//! `cargo xtask bench perception`: one vision-plugin step inside wasmtime against ONNX Runtime
//! (Python, setup venv) on the paper's nine-plane batch, and tract native on the same batch,
//! all in one run, on a GraspNet-shaped ONNX with random weights.

use crate::util::{cargo, output, sh};
use anyhow::Context;
use serde_json::Value;
use std::path::Path;
use std::process::Command;

pub fn run(root: &Path) -> anyhow::Result<()> {
    cargo(&["build", "--release", "-p", "graspnet", "--bin", "graspnet"])?;
    cargo(&["build", "--release", "-p", "perception-bench"])?;
    let dir = root.join("runs/bench-perception");
    std::fs::create_dir_all(&dir)?;
    let model = dir.join("untrained.onnx");
    sh(Command::new(root.join("target/release/graspnet"))
        .args(["export", "--seed", "0", "--out"])
        .arg(&model))?;
    let frame = root.join("graspnet/tests/fixtures/demos/red_cube/frame.png");

    let mut rows = lines(
        Command::new(root.join(".venv/bin/python"))
            .arg(root.join("plugins/benches/ort_perception.py"))
            .arg(&model),
    )?;
    rows.extend(lines(
        Command::new(root.join("target/release/perception-bench"))
            .arg(&model)
            .arg(&frame)
            .arg(root.join("target")),
    )?);
    let reference = rows
        .first()
        .and_then(|r| r["median_ms"].as_f64())
        .context("no ONNX Runtime figure")?;
    println!("\n| measurement | median ms | vs ONNX Runtime, 9 planes, 2 threads |");
    println!("|---|---|---|");
    for r in &rows {
        let ms = r["median_ms"].as_f64().unwrap_or(f64::NAN);
        println!(
            "| {} | {ms:.1} | {:.2}x |",
            r["what"].as_str().unwrap_or("?"),
            ms / reference
        );
    }
    Ok(())
}

fn lines(cmd: &mut Command) -> anyhow::Result<Vec<Value>> {
    output(cmd)?
        .lines()
        .filter(|l| l.starts_with('{'))
        .map(|l| serde_json::from_str(l).with_context(|| format!("not JSON: {l}")))
        .collect()
}
