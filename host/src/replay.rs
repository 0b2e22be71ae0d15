//! `cellhost replay`: a recorded run's servo phases shown again, frame by frame, to a plugin
//! (the one that ran, another version of it, other settings, another plugin), and where its
//! answers differ from the recorded ones: a new plugin checked on real frames before it is
//! hot-swapped into a running cell. Nothing is sent to any cell.

use anyhow::Context;
use plugin_folder::Needs;
use plugin_runtime::{Action, Limits, Loaded, Plugin, Runtime};
use serde_json::Value;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Duration;

pub struct ReplayArgs {
    pub recording: PathBuf,
    /// Another installed plugin instead of the recorded one.
    pub plugin: Option<String>,
    /// This component instead of the recorded one (a version not installed yet).
    pub wasm: Option<PathBuf>,
    /// These settings instead of the recorded ones (JSON).
    pub config: Option<String>,
    pub plugins_dir: PathBuf,
    /// Offsets this far apart (px), and turns (degrees), count as the same answer.
    pub tolerance_px: f64,
    pub tolerance_deg: f64,
    /// Print at most this many differing steps per servo phase.
    pub show: usize,
}

/// What the replay found.
#[derive(Debug, Default)]
pub struct Replayed {
    pub phases: usize,
    pub compared: usize,
    pub differ: usize,
    /// Steps not replayed because their frame is not in the recording.
    pub missing: usize,
}

pub fn replay(a: &ReplayArgs) -> anyhow::Result<Replayed> {
    let rec = recording::read(&a.recording)?;
    if let Some(why) = &rec.cut_short {
        println!(
            "{}: the recording ends early ({why}; the host was stopped before closing it): replaying what it holds",
            a.recording.display()
        );
    }
    let servos = rec.servos();
    anyhow::ensure!(
        !servos.is_empty(),
        "{}: no servo phase recorded (the program ran none, or its recording reached its cap first)",
        a.recording.display()
    );
    let mut out = Replayed::default();
    // One engine and one compile per component for the whole recording: a run of many picks
    // has a servo phase each, of the same plugin.
    let mut loader = Loader::default();
    for servo in &servos {
        let s = Session::of(&servo.session)
            .with_context(|| format!("{}: a servo session", a.recording.display()))?;
        let (mut plugin, what) = load(a, &s, &mut loader)?;
        println!(
            "servo {} ({}, {}): {} steps recorded; replaying with {what}",
            s.servo,
            s.object,
            s.plugin,
            servo.steps.len()
        );
        out.phases += 1;
        let mut shown = 0;
        let (mut compared, mut differ) = (0, 0);
        for (i, step) in servo.steps.iter().enumerate() {
            let Some(image) = &step.frame else {
                // The plugin's state after a missing frame is not the recorded one's.
                let left = servo.steps.len() - i;
                println!(
                    "  step {}: its frame is not in the recording; the {left} steps from here are not compared",
                    i + 1
                );
                out.missing += left;
                break;
            };
            let frame = plugin_runtime::Frame {
                width: image.width(),
                height: image.height(),
                rgb: image.as_raw().clone(),
                stamp_ns: step.answer["stamp_ns"].as_u64().unwrap_or(0),
            };
            let now = plugin
                .step(&frame)
                .map_err(|e| anyhow::anyhow!("step {}: the plugin failed: {e}", i + 1))?;
            compared += 1;
            let then = &step.answer["answer"];
            if let Some(why) = difference(then, &now, a.tolerance_px, a.tolerance_deg) {
                differ += 1;
                if shown < a.show {
                    println!("  step {}: {why}", i + 1);
                    shown += 1;
                }
            }
        }
        if differ > shown {
            println!("  ... and {} more", differ - shown);
        }
        println!("  {compared} steps compared, {differ} differ");
        out.compared += compared;
        out.differ += differ;
    }
    Ok(out)
}

/// How the recorded answer and the new one differ, if they do.
fn difference(then: &Value, now: &Action, px: f64, deg: f64) -> Option<String> {
    let num = |k: &str| then[k].as_f64().unwrap_or(f64::NAN);
    let flag = |k: &str| then[k].as_bool().unwrap_or(false);
    let mut why = vec![];
    if flag("seen") != now.seen {
        why.push(format!("seen {} -> {}", flag("seen"), now.seen));
    }
    if flag("aligned") != now.aligned {
        why.push(format!("aligned {} -> {}", flag("aligned"), now.aligned));
    }
    if now.seen && flag("seen") {
        let (du, dv) = (num("du"), num("dv"));
        // A recorded offset that is not a number (NaN) differs from every new one.
        let same = |gap: f64, within: f64| gap.partial_cmp(&within).is_some_and(|o| o.is_le());
        let moved = (du - now.du as f64).hypot(dv - now.dv as f64);
        if !same(moved, px) {
            why.push(format!(
                "offset ({du:.1}, {dv:.1}) -> ({:.1}, {:.1}) px",
                now.du, now.dv
            ));
        }
        let turned = (num("yaw_deg") - now.yaw_deg as f64).abs();
        if !same(turned, deg) {
            why.push(format!("turn {:+.1} -> {:+.1} deg", num("yaw_deg"), now.yaw_deg));
        }
    }
    (!why.is_empty()).then(|| why.join(", "))
}

/// A recorded servo session: the plugin as it was loaded.
struct Session {
    servo: u64,
    object: String,
    plugin: String,
    wasm: PathBuf,
    model: Option<PathBuf>,
    config: String,
    workspace: PathBuf,
    limits: Limits,
}

impl Session {
    fn of(v: &Value) -> anyhow::Result<Self> {
        let text = |k: &str| {
            v[k].as_str()
                .map(str::to_string)
                .with_context(|| format!("no `{k}`"))
        };
        let ms = |k: &str| Duration::from_millis(v["limits"][k].as_u64().unwrap_or(1000));
        Ok(Self {
            servo: v["servo"].as_u64().unwrap_or(0),
            object: text("object")?,
            plugin: text("plugin")?,
            wasm: PathBuf::from(text("wasm")?),
            model: v["model"].as_str().map(PathBuf::from),
            config: text("config")?,
            workspace: PathBuf::from(text("workspace")?),
            limits: Limits {
                memory_bytes: v["limits"]["memory_bytes"].as_u64().unwrap_or(256 << 20) as usize,
                call_budget: ms("call_budget_ms"),
                configure_budget: ms("configure_budget_ms"),
            },
        })
    }
}

/// The runtime (made for the first session, with its workspace's compiled-code cache) and the
/// components compiled so far.
#[derive(Default)]
struct Loader {
    runtime: Option<Arc<Runtime>>,
    loaded: HashMap<PathBuf, Loaded>,
}

/// The plugin to replay with, as the arguments say, and how to name it.
fn load(a: &ReplayArgs, s: &Session, loader: &mut Loader) -> anyhow::Result<(Plugin, String)> {
    let (wasm, model, what) = match (&a.wasm, &a.plugin) {
        (Some(wasm), _) => (wasm.clone(), s.model.clone(), wasm.display().to_string()),
        (None, Some(name)) => {
            let installed = plugin_folder::Folder::new(&a.plugins_dir).find(name)?;
            // Another plugin needs what its manifest says, from the run's workspace.
            let model = match installed.manifest.needs {
                Needs::Demo => Some(s.workspace.join("demos").join(&s.object).join("frame.png")),
                Needs::Model => Some(s.workspace.join("models").join(format!("{}.onnx", s.object))),
                Needs::Nothing => None,
            };
            (installed.wasm(), model, format!("the installed {name}"))
        }
        (None, None) => (
            s.wasm.clone(),
            s.model.clone(),
            format!("{} as recorded", s.plugin),
        ),
    };
    let config = a.config.clone().unwrap_or_else(|| s.config.clone());
    let what = match &a.config {
        Some(c) => format!("{what}, settings {c}"),
        None => what,
    };
    if loader.runtime.is_none() {
        let runtime = crate::ctx::plugin_runtime(&s.workspace, &a.plugins_dir, None)?;
        loader.runtime = Some(Arc::new(runtime));
    }
    let runtime = loader.runtime.clone().expect("made above");
    if !loader.loaded.contains_key(&wasm) {
        let loaded = runtime.load(&wasm)?;
        loader.loaded.insert(wasm.clone(), loaded);
    }
    let loaded = &loader.loaded[&wasm];
    let bytes = match &model {
        Some(m) => read(m)?,
        None => vec![],
    };
    let plugin = runtime.instantiate(loaded, s.limits, &bytes, &config)?;
    Ok((plugin, what))
}

fn read(path: &Path) -> anyhow::Result<Vec<u8>> {
    std::fs::read(path).with_context(|| {
        format!(
            "{}: cannot read what the plugin needs (pass --wasm/--plugin, or replay where the run's workspace is)",
            path.display()
        )
    })
}
