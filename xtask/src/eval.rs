//! `cargo xtask eval`: what a user gets, measured on layouts nobody tuned on. In one run
//! folder (runs/eval/<name>): the simulator's operator teaches every block; for each training
//! seed the train skill trains every block with its defaults (as a user would, in a workspace
//! of that seed); the paper's protocol runs on the same demonstrations; held-out scenes of
//! the report split are recorded and every model's first answers read on them; every model
//! picks its block on the report split's layouts. Then `cellhost eval report` gathers the
//! compact record (docs/evaluation/<name>.jsonl) and recomputes every table and picture from
//! it into docs/evaluation.md, between `<!-- eval <name> -->` and `<!-- /eval -->`.
//!
//! Every stage skips what its folder already holds, so an interrupted run resumes.

use crate::cell::start_sim_at;
use crate::util::{output, replace_section, sh};
use anyhow::Context;
use std::path::{Path, PathBuf};
use std::process::Command;

#[derive(clap::Args)]
pub struct Options {
    /// A smoke test that fits in CI: two blocks, one training seed, the defaults, two
    /// scenes and two episodes each; written under runs/eval/quick, docs untouched.
    #[arg(long)]
    pub quick: bool,
    /// The run's name: its folder under runs/eval, its record docs/evaluation/<name>.jsonl
    /// and its section of docs/evaluation.md.
    #[arg(long, default_value = "report")]
    pub name: String,
    /// Training seeds: a model per block for each.
    #[arg(long, value_delimiter = ',', default_value = "0,1,2")]
    pub seeds: Vec<u64>,
    /// Blocks (default: every block of the cell).
    #[arg(long, value_delimiter = ',')]
    pub objects: Vec<String>,
    #[arg(long, default_value_t = 20)]
    pub episodes: u64,
    #[arg(long, default_value_t = 20)]
    pub scenes: u64,
    /// The cell's clock for the episodes: lockstep or realtime.
    #[arg(long, default_value = "lockstep")]
    pub clock: String,
    /// Which layouts: report (the published figures) or dev.
    #[arg(long, default_value = "report")]
    pub split: String,
    /// Skip the paper's protocol (an hour on 2 cores for three seeds).
    #[arg(long)]
    pub no_paper: bool,
    /// Skip the grasp episodes.
    #[arg(long)]
    pub no_episodes: bool,
    /// Use the binaries as built (target/debug: the test suite's own run).
    #[arg(long)]
    pub no_build: bool,
    /// Where the run folder goes (default: runs/eval/<name>).
    #[arg(long)]
    pub dir: Option<PathBuf>,
}

/// The cell, as the source tree holds it; a run works on its own copy (`freeze`).
const CELL_DIR: &str = "cells/panda-blocks";
const QUICK_OBJECTS: [&str; 2] = ["red_cube", "orange_cross"];
/// The quick variant's paper protocol: a short training, only to run it. Its trainings by
/// the train skill keep the defaults: a shorter one is what the check after training refuses
/// (at 200 iterations the cross's was), and the smoke test is of what a user runs.
const QUICK_PAPER_ITERATIONS: &str = "64";
/// The lockstep cell's wait for a command, the most panda-sim takes: an idle wait the host
/// should not make would show as a minute, not be hidden in the run's time.
const LOCKSTEP_WAIT_MS: u64 = 60_000;

pub fn run(root: &Path, o: &Options) -> anyhow::Result<()> {
    if !o.no_build {
        // The test suite's build (one feature resolution for everything, crate::test): the
        // binaries it leaves are the ones the suite runs.
        crate::util::build_suite()?;
    }
    let name = if o.quick { "quick" } else { o.name.as_str() };
    let dir = o.dir.clone().unwrap_or_else(|| root.join("runs/eval").join(name));
    std::fs::create_dir_all(&dir).with_context(|| format!("{}: cannot create", dir.display()))?;
    let build = freeze(root, &dir)?;
    let cell = build.join(CELL_DIR).join("cell.yaml");
    let objects: Vec<String> = match (o.quick, o.objects.is_empty()) {
        (true, _) => QUICK_OBJECTS.iter().map(|s| s.to_string()).collect(),
        (false, false) => o.objects.clone(),
        (false, true) => blocks(&cell)?,
    };
    let seeds = if o.quick { vec![0] } else { o.seeds.clone() };
    let (scenes, episodes) = if o.quick { (2, 2) } else { (o.scenes, o.episodes) };
    let bin = |n: &str| build.join("debug").join(n);
    // Every cellhost of the run with the run's own skills.
    let host = || {
        let mut c = Command::new(bin("cellhost"));
        c.env("CELLHOST_SKILLS", build.join("skills"));
        c
    };
    let started = std::time::Instant::now();
    let stage = |what: &str| {
        println!(
            "eval: {what} ({:.0} min in)",
            started.elapsed().as_secs_f64() / 60.0
        )
    };
    write_run(root, &dir, o)?;
    // A lockstep cell that waits for the host as long as it takes: with the cell's 100 ms a
    // host slowed by the machine's load (a model loading, a search) let the cell run on
    // without it, and one run's demonstrations and episodes differed from another's.
    let (_sim, endpoint) = start_sim_at(&bin("panda-sim"), &o.clock, Some(&cell), Some(LOCKSTEP_WAIT_MS))?;
    let connect = ["--connect", endpoint.as_str()];

    // Every block taught once; the training seeds' workspaces share the demonstrations.
    let teach = dir.join("teach");
    if !teach.join("demos").exists() {
        stage("teaching every block (the simulator's operator)");
        sh(host()
            .arg("run")
            .arg(build.join(CELL_DIR).join("programs/teach-all.yaml"))
            .arg("--workspace")
            .arg(&teach)
            .args(connect))?;
    }
    let demos = teach.join("demos");

    for &seed in &seeds {
        let ws = dir.join(format!("seed-{seed}"));
        std::fs::create_dir_all(ws.join("programs"))?;
        if !ws.join("demos").exists() {
            std::os::unix::fs::symlink(std::path::absolute(&demos)?, ws.join("demos"))?;
        }
        for object in &objects {
            if ws.join("models").join(format!("{object}.yaml")).exists() {
                continue;
            }
            stage(&format!(
                "training {object}, seed {seed} (the train skill's defaults)"
            ));
            let program = ws.join("programs").join(format!("train-{object}.yaml"));
            std::fs::write(
                &program,
                format!(
                    "program: eval-train-{object}\ncell: {}\nworkspace: {}\nsteps:\n  - {{call: train, with: {{object: {object}, seed: {seed}}}}}\n",
                    cell.display(),
                    std::path::absolute(&ws)?.display()
                ),
            )?;
            let mut run = host();
            run.arg("run").arg(&program).args(connect);
            // A model the check refuses is a result, not a reason to stop: its episodes fail.
            let status = run.status().context("running cellhost")?;
            if !status.success() {
                println!("eval: {object}, seed {seed}: training failed ({status}); its picks will fail");
            }
        }
    }

    let vision_grasp = build.join("wasm32-wasip2/release/vision_grasp.wasm");
    for object in &objects {
        let out = dir.join("scenes").join(object);
        if !out.join("scenes.yaml").exists() {
            stage(&format!("recording {scenes} held-out scenes of {object}"));
            sh(host()
                .args(["eval", "scenes", "--object", object, "--split", &o.split])
                .arg("--cell")
                .arg(&cell)
                .args(["--count", &scenes.to_string()])
                .arg("--workspace")
                .arg(&teach)
                .arg("--out")
                .arg(&out)
                .args(connect))?;
        }
        for &seed in &seeds {
            let ws = dir.join(format!("seed-{seed}"));
            let model = ws.join("models").join(format!("{object}.onnx"));
            let json = ws.join("detect").join(format!("{object}.jsonl"));
            if json.exists() || !model.exists() {
                continue;
            }
            std::fs::create_dir_all(ws.join("detect"))?;
            let status = host()
                .args(["eval", "detect"])
                .arg(&out)
                .arg("--model")
                .arg(&model)
                .arg("--demo")
                .arg(demos.join(object))
                .arg("--plugin")
                .arg(&vision_grasp)
                .arg("--json")
                .arg(&json)
                .stdout(std::process::Stdio::null())
                .status()?;
            // 2: not every answer right, a result.
            anyhow::ensure!(
                matches!(status.code(), Some(0 | 2)),
                "cellhost eval detect failed with {status}"
            );
        }
    }

    if !o.no_episodes {
        for &seed in &seeds {
            stage(&format!("grasp episodes, training seed {seed}"));
            let ws = dir.join(format!("seed-{seed}"));
            let status = host()
                .args(["eval", "episodes", "--split", &o.split])
                .arg("--cell")
                .arg(&cell)
                .args(["--episodes", &episodes.to_string()])
                .arg("--objects")
                .arg(objects.join(","))
                .arg("--workspace")
                .arg(&ws)
                .arg("--out")
                .arg(ws.join("episodes"))
                .args(connect)
                .status()?;
            anyhow::ensure!(
                matches!(status.code(), Some(0 | 2)),
                "cellhost eval episodes failed with {status}"
            );
        }
    }

    if !o.no_paper {
        stage("the paper's protocol");
        let mut paper = Command::new(bin("graspnet"));
        paper
            .args(["eval", "--out"])
            .arg(dir.join("paper"))
            .arg("--demos")
            .arg(&demos)
            .arg("--objects")
            .arg(objects.join(","));
        let seeds: Vec<String> = seeds.iter().map(u64::to_string).collect();
        paper.args(["--seeds", &seeds.join(",")]);
        if o.quick {
            paper.args(["--recipes", "single", "--iterations", QUICK_PAPER_ITERATIONS]);
        }
        sh(&mut paper)?;
    }

    stage("the report");
    let (records, images) = match o.quick {
        true => (dir.join("records.jsonl"), dir.join("images")),
        false => (
            root.join("docs/evaluation").join(format!("{name}.jsonl")),
            root.join("docs/images"),
        ),
    };
    if let Some(parent) = records.parent() {
        std::fs::create_dir_all(parent)?;
    }
    sh(host()
        .args(["eval", "report", "--run"])
        .arg(&dir)
        .arg("--records")
        .arg(&records)
        .arg("--out")
        .arg(&images)
        .args(["--prefix", &format!("eval-{name}")]))?;
    if !o.quick {
        let doc = root.join("docs/evaluation.md");
        let text = std::fs::read_to_string(&doc)?;
        let written = images.join("summary.md");
        let summary = std::fs::read_to_string(&written)?
            // The pictures sit in docs/images, the document one level up.
            .replace(&format!("](eval-{name}-"), &format!("](images/eval-{name}-"));
        // Its text goes into docs/evaluation.md; left in docs/images it would be a second,
        // soon stale, copy.
        std::fs::remove_file(&written)?;
        let section = format!(
            "{summary}\nRecord: [evaluation/{name}.jsonl](evaluation/{name}.jsonl) (recompute with `cellhost eval report --records docs/evaluation/{name}.jsonl --out <dir>`).\n"
        );
        std::fs::write(&doc, replace_section(&text, "eval", name, &section)?)?;
        println!("eval: written to {} and {}", doc.display(), records.display());
    }
    println!(
        "eval: done in {:.0} min; record {}",
        started.elapsed().as_secs_f64() / 60.0,
        records.display()
    );
    Ok(())
}

/// What the run runs, copied into `<dir>/build` when it starts: the binaries and plugins (laid
/// out as target/ is, so that cellhost finds its plugins beside itself), the skills and the
/// cell. A full run takes hours: work on the tree beside it (a rebuild, a skill file edited)
/// must not mix into one record, and a resumed run goes on with what its run.json names.
fn freeze(root: &Path, dir: &Path) -> anyhow::Result<PathBuf> {
    let build = dir.join("build");
    if build.exists() {
        return Ok(build);
    }
    let partial = dir.join("build.partial");
    let _ = std::fs::remove_dir_all(&partial);
    let copy = |from: &Path, to_dir: &Path| -> anyhow::Result<()> {
        std::fs::create_dir_all(to_dir)?;
        let name = from.file_name().context("a file name")?;
        std::fs::copy(from, to_dir.join(name))
            .with_context(|| format!("{}: cannot copy into the run", from.display()))?;
        Ok(())
    };
    for name in BINARIES {
        copy(&root.join("target/debug").join(name), &partial.join("debug"))?;
    }
    let plugins = root.join("target/wasm32-wasip2/release");
    for entry in
        std::fs::read_dir(&plugins).with_context(|| format!("{}: no plugins built", plugins.display()))?
    {
        let path = entry?.path();
        if path.extension().is_some_and(|e| e == "wasm") {
            copy(&path, &partial.join("wasm32-wasip2/release"))?;
        }
    }
    // The host build's plugin folder, where the frozen cellhost looks (beside debug/).
    sh(Command::new("cp")
        .arg("-a")
        .arg(root.join("target/plugins"))
        .arg(partial.join("plugins")))?;
    for source in ["skills", CELL_DIR] {
        let to = partial.join(source);
        std::fs::create_dir_all(to.parent().context("a parent")?)?;
        sh(Command::new("cp").arg("-a").arg(root.join(source)).arg(&to))?;
    }
    std::fs::rename(&partial, &build)?;
    Ok(build)
}

/// What the run starts itself (cellhost starts further cellhosts from its own file).
const BINARIES: [&str; 3] = ["cellhost", "panda-sim", "graspnet"];

/// The block names of cell.yaml, in its order (without a YAML parser: xtask stays light).
fn blocks(cell: &Path) -> anyhow::Result<Vec<String>> {
    let text = std::fs::read_to_string(cell)?;
    let names: Vec<String> = text
        .lines()
        .filter_map(|l| {
            let rest = l.split_once("name: ")?.1;
            l.trim_start()
                .starts_with("- {id:")
                .then(|| rest.split([',', '}']).next().unwrap_or("").trim().to_string())
        })
        .collect();
    anyhow::ensure!(!names.is_empty(), "{}: no blocks found", cell.display());
    Ok(names)
}

/// run.json: what ran, on what (the record's first line).
fn write_run(root: &Path, dir: &Path, o: &Options) -> anyhow::Result<()> {
    let path = dir.join("run.json");
    if path.exists() {
        return Ok(()); // a resumed run keeps what it started as
    }
    let rev = output(
        Command::new("git")
            .args(["rev-parse", "--short", "HEAD"])
            .current_dir(root),
    )?;
    let dirty = !output(
        Command::new("git")
            .args(["status", "--porcelain", "--untracked-files=no"])
            .current_dir(root),
    )?
    .trim()
    .is_empty();
    let build = format!(
        "{}{}",
        rev.trim(),
        if dirty { " (with uncommitted changes)" } else { "" }
    );
    let date = output(Command::new("date").args(["-u", "+%Y-%m-%d %H:%M UTC"]))?;
    let command = std::env::args().skip(1).collect::<Vec<_>>().join(" ");
    let run = serde_json::json!({
        "build": build,
        "date": date.trim(),
        "cpu": crate::util::machine(),
        "split": o.split,
        "clock": o.clock,
        "command": format!("cargo xtask {command}"),
    });
    std::fs::write(&path, serde_json::to_string_pretty(&run)?)?;
    Ok(())
}
