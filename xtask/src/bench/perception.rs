//! `cargo xtask bench perception`: one vision-plugin step inside wasmtime against ONNX Runtime
//! (Python, setup venv) on the paper's nine-plane batch, and tract native on the same batch,
//! all in one run, on a GraspNet-shaped ONNX with random weights. ONNX Runtime runs once on its
//! own (2 and 1 threads), and again beside the Rust side: one batch before each sample there.

use crate::util::{build_bins, output, sh};
use anyhow::Context;
use serde_json::Value;
use std::path::Path;
use std::process::Command;

pub fn run(root: &Path) -> anyhow::Result<()> {
    build_bins()?;
    let dir = root.join("runs/bench-perception");
    std::fs::create_dir_all(&dir)?;
    let model = dir.join("untrained.onnx");
    sh(Command::new(root.join("target/debug/graspnet"))
        .args(["export", "--seed", "0", "--out"])
        .arg(&model))?;
    let frame = root.join("graspnet/tests/fixtures/demos/red_cube/frame.png");
    // The CPU and the kernel path the host's inference runs (GRASPNET_KERNELS forces one).
    print!(
        "{}",
        output(Command::new(root.join("target/debug/graspnet")).arg("kernels"))?
    );

    let (python, script) = (
        root.join(".venv/bin/python"),
        root.join("plugins/benches/ort_perception.py"),
    );
    let mut rows = lines(Command::new(&python).arg(&script).arg(&model))?;
    rows.extend(lines(
        Command::new(root.join("target/debug/perception-bench"))
            .arg(&model)
            .arg(&frame)
            .arg(root.join("target"))
            .arg(&python)
            .arg(&script),
    )?);
    let alone = rows
        .first()
        .and_then(|r| r["median_ms"].as_f64())
        .context("no ONNX Runtime figure")?;
    // Each measurement against ONNX Runtime's batches timed one beside each of its samples,
    // where it has them; else against the figure above, timed on its own. The median is the
    // typical sample; the fastest, where both sides ran least disturbed by the machine's load.
    println!(
        "\n| measurement | median ms | ONNX Runtime beside it | ratio | fastest ms | ONNX Runtime's fastest beside it | ratio |"
    );
    println!("|---|---|---|---|---|---|---|");
    for r in &rows {
        let ms = |k: &str| r[k].as_f64();
        let median = ms("median_ms").unwrap_or(f64::NAN);
        let (reference, beside) = match ms("reference_ms") {
            Some(b) => (b, format!("{b:.1}")),
            None => (alone, "-".into()),
        };
        let fastest = match (ms("fastest_ms"), ms("reference_fastest_ms")) {
            (Some(f), Some(b)) => format!("{f:.1} | {b:.1} | {:.2}x", f / b),
            _ => "- | - | -".into(),
        };
        println!(
            "| {} | {median:.1} | {beside} | {:.2}x | {fastest} |",
            r["what"].as_str().unwrap_or("?"),
            median / reference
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
