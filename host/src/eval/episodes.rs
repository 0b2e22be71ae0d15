//! Grasp-success episodes: for each block and seed, the table shuffled as `sim_shuffle` does,
//! then `cellhost run` of a program that picks the block (a real process, as an operator runs
//! it), judged by the simulator's truth: held and lifted. One JSON line per episode, appended
//! as each ends, so an interrupted evaluation resumes where it stopped.

use super::stats;
use crate::layout::{self, Shuffle};
use anyhow::Context;
use cell_client::Cell;
use cell_config::CellConfig;
use cell_protocol::GripperAction;
use graspnet::demo::Demo;
use graspnet::symmetry::{DEFAULT_THRESHOLD, Symmetry};
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, BTreeSet};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

const T: Duration = Duration::from_secs(30);
/// A picked block's bottom at least this far above the table counts as lifted.
const LIFTED_M: f64 = 0.05;

pub struct Plan {
    pub cell_file: PathBuf,
    pub workspace: PathBuf,
    pub objects: Vec<String>,
    pub seeds: std::ops::Range<u64>,
    pub plugin: String,
    /// The plugin's settings (YAML) for the pick; empty: its defaults.
    pub plugin_config: String,
    pub offset_m: f64,
    pub turn_deg: f64,
    /// Where episodes.jsonl, programs/ and logs/ go.
    pub out: PathBuf,
    pub connect: Vec<String>,
    /// Extra arguments for `cellhost run` (e.g. --plugins).
    pub run_args: Vec<String>,
}

impl Plan {
    /// The plugin and, when given, its settings: what an episode's `plugin` records.
    pub fn variant(&self) -> String {
        match self.plugin_config.trim() {
            "" => self.plugin.clone(),
            c => format!("{} {c}", self.plugin),
        }
    }
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Episode {
    pub object: String,
    pub seed: u64,
    /// The seed `sim_shuffle` got: the episode's seed plus 1000 times the block's index in
    /// cell.yaml, so that each block meets other moves and turns than the others.
    #[serde(default)]
    pub layout_seed: u64,
    /// The plugin, and its settings when they were not the defaults.
    pub plugin: String,
    /// The model's recipe (from its card) for a trained model; absent for template-match,
    /// whose model is the demonstration's frame.
    #[serde(default)]
    pub recipe: Option<String>,
    /// The model's training seed and the first 12 hex digits of its ONNX file's SHA-256: one
    /// model's episodes are a cluster, not independent trials (super::stats::clustered).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub train_seed: Option<u64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub model: Option<String>,
    /// The cell's clock: `lockstep` or `realtime`.
    #[serde(default)]
    pub clock: Option<String>,
    /// The target's offset from where it was taught (m) and its extra turn (degrees).
    pub moved_m: f64,
    pub turned_deg: f64,
    pub others: Vec<String>,
    /// Held between the fingers and lifted, by the simulator's truth.
    pub success: bool,
    /// Why not: the failing step's message, or what the truth says.
    pub reason: Option<String>,
    /// The run, from start to the block lifted (or the failure), wall seconds.
    #[serde(deserialize_with = "super::null_is_nan")]
    pub wall_s: f64,
    /// The servo phase's loop rate and cell time, from its report.
    pub loop_rate_hz: Option<f64>,
    pub servo_s: Option<f64>,
    /// As the fingers began to close: the tool's place on the block against the
    /// demonstration's (m, in the block's frame), and its turn against the block from the
    /// demonstration's, up to the block's symmetry (degrees).
    pub grasp_offset_m: Option<f64>,
    pub grasp_yaw_error_deg: Option<f64>,
    pub report: String,
}

/// The episodes already in `path` (an interrupted evaluation's).
pub fn load(path: &Path) -> anyhow::Result<Vec<Episode>> {
    let Ok(text) = std::fs::read_to_string(path) else {
        return Ok(vec![]);
    };
    text.lines()
        .filter(|l| !l.trim().is_empty())
        .enumerate()
        .map(|(i, l)| serde_json::from_str(l).with_context(|| format!("{}:{}", path.display(), i + 1)))
        .collect()
}

pub fn run(plan: &Plan, stop: &std::sync::atomic::AtomicBool) -> anyhow::Result<Vec<Episode>> {
    let config = CellConfig::load(&plan.cell_file)?;
    let c = Cell::connect(&config, &crate::run::endpoints(&config, &plan.connect, false))?;
    c.wait_alive(Duration::from_secs(10))
        .with_context(|| format!("no cell {}", config.id))?;
    for dir in ["programs", "logs"] {
        std::fs::create_dir_all(plan.out.join(dir))?;
    }
    let jsonl = plan.out.join("episodes.jsonl");
    let mut episodes = load(&jsonl)?;
    let clock = clock_name(&c)?;
    let models: BTreeMap<&str, Option<Model>> = plan
        .objects
        .iter()
        .map(|o| (o.as_str(), model(plan, o)))
        .collect();
    let recipe = |o: &str| models[o].as_ref().map(|m| m.recipe.clone());
    let done: BTreeSet<(String, u64, String)> = episodes
        .iter()
        .map(|e| (e.object.clone(), e.seed, e.variant()))
        .collect();
    let todo: Vec<(String, u64)> = plan
        .objects
        .iter()
        .flat_map(|o| plan.seeds.clone().map(move |s| (o.clone(), s)))
        .filter(|(o, s)| {
            let variant = variant(&plan.variant(), recipe(o).as_deref(), Some(&clock));
            !done.contains(&(o.clone(), *s, variant))
        })
        .collect();
    // Taken now: a rebuild of cellhost during a long evaluation replaces the file, and the
    // running process's own path then names a deleted one.
    let exe = std::env::current_exe()?;
    let bar = graspnet::progress::bar(todo.len() as u64, "episodes");
    let mut file = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(&jsonl)?;
    for (object, seed) in todo {
        if stop.load(std::sync::atomic::Ordering::SeqCst) {
            break;
        }
        let what = Variant {
            model: models[object.as_str()].clone(),
            clock: clock.clone(),
        };
        let e = episode(plan, &exe, &config, &c, &object, seed, what)?;
        if stop.load(std::sync::atomic::Ordering::SeqCst) {
            // Cut short by Ctrl-C: not a result; it runs again on resume.
            break;
        }
        bar.set_message(format!(
            "{object} seed {seed}: {}",
            if e.success { "held" } else { "FAILED" }
        ));
        bar.inc(1);
        writeln!(file, "{}", serde_json::to_string(&e)?)?;
        file.flush()?;
        episodes.push(e);
    }
    bar.finish();
    Ok(episodes)
}

/// The simulator's truth once the episode's run has ended. A busy simulator can let one query
/// pass zenoh's routing timeout; asking again costs seconds, losing the evaluation costs hours.
fn truth_after_run(c: &Cell) -> anyhow::Result<cell_protocol::Truth> {
    let mut tries = 0;
    loop {
        match c.sim_truth(T) {
            Err(cell_client::CellError::Timeout { .. }) if tries < 2 => {
                tries += 1;
                eprintln!("the simulator's truth timed out; asking again ({tries} of 2)");
            }
            r => return Ok(r?),
        }
    }
}

/// What an episode records of its model and cell beside the plan's plugin.
struct Variant {
    model: Option<Model>,
    clock: String,
}

fn episode(
    plan: &Plan,
    exe: &Path,
    config: &CellConfig,
    c: &Cell,
    object: &str,
    seed: u64,
    what: Variant,
) -> anyhow::Result<Episode> {
    let demo = Demo::load(&plan.workspace.join("demos").join(object))?;
    let block = config
        .block(object)
        .with_context(|| format!("no block {object}"))?;
    let taught = demo
        .record
        .object_truth
        .with_context(|| format!("{object} was not taught by the simulator's operator"))?;
    // 2 to 4 others, the look-alike first.
    let others = 2 + (seed % 3) as usize;
    let index = config.blocks.iter().position(|b| b.id == block.id).unwrap_or(0);
    let layout_seed = super::split::layout_seed(index, seed);
    let shuffle = Shuffle {
        offset_m: plan.offset_m,
        turn_deg: plan.turn_deg,
        others,
        seed: layout_seed,
    };
    let layout = layout::shuffle(config, block, taught, shuffle)?;
    let name = format!("{object}-{seed}");
    let program = plan.out.join("programs").join(format!("{name}.yaml"));
    let abs = |p: &Path| std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf());
    std::fs::write(
        &program,
        format!(
            "program: eval-{name}\ncell: {}\nworkspace: {}\nsteps:\n  - {{call: sim_shuffle, with: {{object: {object}, offset_m: {}, turn_deg: {}, others: {others}, seed: {layout_seed}}}}}\n  - {{call: move_to, with: {{pose: home}}}}\n  - {{call: pick, with: {{object: {object}, plugin: {}, config: '{}'}}}}\n",
            abs(&plan.cell_file).display(),
            abs(&plan.workspace).display(),
            plan.offset_m,
            plan.turn_deg,
            plan.plugin,
            plan.plugin_config.replace('\'', "''")
        ),
    )?;
    let log = plan.out.join("logs").join(format!("{name}.log"));
    let err_log = plan.out.join("logs").join(format!("{name}.err"));
    let started = std::time::SystemTime::now();
    let status = Command::new(exe)
        .arg("run")
        .arg(&program)
        .args(plan.connect.iter().flat_map(|e| ["--connect", e.as_str()]))
        .args(&plan.run_args)
        .stdout(std::fs::File::create(&log)?)
        .stderr(std::fs::File::create(&err_log)?)
        .status()
        .context("running cellhost")?;
    // None when the program was refused before it ran (its model refused by the check after
    // training, say): a failed episode like any other, with the refusal as its reason.
    let report = last_report(&plan.workspace, &format!("eval-{name}"), started);
    let refusal = || {
        let err = std::fs::read_to_string(&err_log).unwrap_or_default();
        let first = err.lines().find(|l| !l.trim().is_empty()).unwrap_or("no output");
        format!("refused before it ran: {}", without_place(first.trim()))
    };
    let truth = truth_after_run(c)?;
    let target = truth
        .objects
        .iter()
        .find(|o| o.id == block.id)
        .context("the target in the truth")?;
    let bottom = target.top_z - block.size_mm[2] / 1000.0;
    let success = target.grasped && bottom >= LIFTED_M;
    let in_report = |file: &str| report.as_ref().map(|r| r.join(file)).unwrap_or_default();
    let outcome: serde_json::Value = read_json(&in_report("outcome.json")).unwrap_or_default();
    let reason = (!success).then(|| {
        outcome["error"].as_str().map(str::to_string).unwrap_or_else(|| {
            if report.is_none() {
                refusal()
            } else if target.grasped {
                format!("held but only {bottom:.3} m up")
            } else if status.success() {
                "the run ended well but the block is not between the fingers".into()
            } else {
                format!("cellhost exited with {status}")
            }
        })
    });
    let servo = report
        .as_ref()
        .and_then(|r| std::fs::read_dir(r).ok())
        .into_iter()
        .flatten()
        .flatten()
        .map(|e| e.path())
        .find(|p| {
            p.file_name()
                .is_some_and(|n| n.to_string_lossy().starts_with("servo-"))
        })
        .and_then(|p| read_json(&p).ok());
    // At the moment of closing, by the truth the gripper primitive saved.
    let at_close: Option<cell_protocol::Truth> = std::fs::read_to_string(in_report("truth-at-close.json"))
        .ok()
        .and_then(|t| serde_json::from_str(&t).ok());
    let (grasp_offset_m, grasp_yaw_error_deg) = match at_close
        .as_ref()
        .and_then(|t| Some((t, t.objects.iter().find(|o| o.id == block.id)?)))
    {
        Some((t, b)) => {
            let ([tx, ty, _], [bx, by, _]) = (t.tcp_pose.xyz(), b.pose.xyz());
            let [gx, gy, _] = cell_protocol::Pose(demo.record.grasp_pose).xyz();
            let [ox, oy] = taught.xy;
            // The tool against the block then, minus the same in the demonstration (the block
            // turned into its frame, so a moved and turned block asks for the same grasp).
            let (s, c) = b.yaw_deg.to_radians().sin_cos();
            let (s0, c0) = taught.yaw_deg.to_radians().sin_cos();
            let now = (c * (tx - bx) + s * (ty - by), -s * (tx - bx) + c * (ty - by));
            let then = (c0 * (gx - ox) + s0 * (gy - oy), -s0 * (gx - ox) + c0 * (gy - oy));
            let demo_turn = cell_protocol::Pose(demo.record.grasp_pose).yaw().to_degrees() - taught.yaw_deg;
            let turn = t.tcp_pose.yaw().to_degrees() - b.yaw_deg;
            let (symmetry, _) = Symmetry::detect(&demo.frame, DEFAULT_THRESHOLD);
            // Two fingers are the same turned half a turn.
            let d = (turn - demo_turn) as f32;
            let err = symmetry.distance(d).min(symmetry.distance(d + 180.0));
            (Some((now.0 - then.0).hypot(now.1 - then.1)), Some(err as f64))
        }
        None => (None, None),
    };
    // Let go, so the next layout starts with open fingers (a failed pick may have closed them).
    let _ = c.gripper(GripperAction::Open, None, None, T);
    Ok(Episode {
        object: object.to_string(),
        seed,
        layout_seed,
        plugin: plan.variant(),
        recipe: what.model.as_ref().map(|m| m.recipe.clone()),
        train_seed: what.model.as_ref().map(|m| m.seed),
        model: what.model.map(|m| m.digest),
        clock: Some(what.clock),
        moved_m: layout.moved_m[0].hypot(layout.moved_m[1]),
        turned_deg: layout.turned_deg,
        others: layout
            .placements
            .iter()
            .skip(1)
            .filter(|p| !p.parked)
            .map(|p| p.name.clone())
            .collect(),
        success,
        reason,
        wall_s: outcome["wall_s"].as_f64().unwrap_or(f64::NAN),
        loop_rate_hz: servo.as_ref().and_then(|s| s["loop_rate_hz"].as_f64()),
        servo_s: servo.as_ref().and_then(|s| s["cell_time_s"].as_f64()),
        grasp_offset_m,
        grasp_yaw_error_deg,
        report: report.map(|r| r.display().to_string()).unwrap_or_default(),
    })
}

impl Episode {
    /// What was evaluated: plugin and settings, recipe, clock (the summary's rows, the key
    /// an interrupted evaluation resumes by).
    pub fn variant(&self) -> String {
        variant(&self.plugin, self.recipe.as_deref(), self.clock.as_deref())
    }
}

fn variant(plugin: &str, recipe: Option<&str>, clock: Option<&str>) -> String {
    let mut v = plugin.to_string();
    for part in [recipe, clock].into_iter().flatten() {
        v += &format!(", {part}");
    }
    v
}

/// The model a vision-grasp pick loads, as its card and file say.
#[derive(Debug, Clone)]
struct Model {
    recipe: String,
    seed: u64,
    digest: String,
}

fn model(plan: &Plan, object: &str) -> Option<Model> {
    if plan.plugin == "template-match" {
        return None;
    }
    let (onnx, card) = graspnet::card::paths(&plan.workspace.join("models"), object);
    let card = graspnet::card::read(&card).ok()?;
    Some(Model {
        recipe: card.recipe,
        seed: card.seed,
        digest: graspnet::card::digest(&std::fs::read(onnx).ok()?),
    })
}

/// The simulator's clock, asked for (a bare wait for a state would last a lockstep
/// simulator's timeout once the episode's run has ended).
fn clock_name(c: &Cell) -> anyhow::Result<String> {
    Ok(match c.sim_clock(cell_protocol::ClockRequest::query(), T)?.mode {
        cell_protocol::ClockMode::Lockstep => "lockstep",
        cell_protocol::ClockMode::Realtime => "realtime",
    }
    .into())
}

fn read_json(path: &Path) -> anyhow::Result<serde_json::Value> {
    Ok(serde_json::from_str(&std::fs::read_to_string(path)?)?)
}

/// The newest report folder of a program made since `since` (an older one is a resumed
/// run's, not this one's).
fn last_report(workspace: &Path, program: &str, since: std::time::SystemTime) -> Option<PathBuf> {
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(workspace.join("reports"))
        .ok()?
        .flatten()
        .filter(|e| e.metadata().and_then(|m| m.modified()).is_ok_and(|t| t >= since))
        .map(|e| e.path())
        .filter(|p| {
            p.file_name()
                .is_some_and(|n| n.to_string_lossy().ends_with(program))
        })
        .collect();
    dirs.sort();
    dirs.pop()
}

/// The markdown summary: per block, successes with a 95% interval, and why the others failed.
pub fn summary(episodes: &[Episode]) -> String {
    let mut out = String::from(
        "| block | variant | episodes | held | success (95% CI) | median servo s | median loop Hz | failures |\n|---|---|---|---|---|---|---|---|\n",
    );
    let keys: BTreeSet<(String, String)> = episodes.iter().map(|e| (e.object.clone(), e.variant())).collect();
    let mut all = (0, 0);
    for (object, plugin) in &keys {
        let of: Vec<&Episode> = episodes
            .iter()
            .filter(|e| &e.object == object && &e.variant() == plugin)
            .collect();
        let held = of.iter().filter(|e| e.success).count();
        all = (all.0 + held, all.1 + of.len());
        let (lo, hi) = stats::wilson(held, of.len());
        let median = |v: Vec<f64>| stats::median(v).map_or("-".into(), |m| format!("{m:.1}"));
        let failures: Vec<String> = of
            .iter()
            .filter(|e| !e.success)
            .map(|e| format!("seed {}: {}", e.seed, short(e.reason.as_deref().unwrap_or("?"))))
            .collect();
        out += &format!(
            "| {object} | {plugin} | {} | {held} | {:.0}% ({:.0}-{:.0}%) | {} | {} | {} |\n",
            of.len(),
            100.0 * held as f64 / of.len() as f64,
            100.0 * lo,
            100.0 * hi,
            median(of.iter().filter_map(|e| e.servo_s).collect()),
            median(of.iter().filter_map(|e| e.loop_rate_hz).collect()),
            failures.join("; ")
        );
    }
    if all.1 > 0 {
        let (lo, hi) = stats::wilson(all.0, all.1);
        out += &format!(
            "\nAll: {} of {} held, {:.1}% (95% CI {:.1}-{:.1}%).\n",
            all.0,
            all.1,
            100.0 * all.0 as f64 / all.1 as f64,
            100.0 * lo,
            100.0 * hi
        );
    }
    out
}

/// A checker's message without its leading `<program>.yaml:<line>:<col>: `: in a table of
/// failures the program's path is the same long prefix on every row.
fn without_place(line: &str) -> &str {
    line.split_once(".yaml:")
        .and_then(|(_, rest)| rest.split_once(": "))
        .filter(|(at, _)| at.split(':').all(|n| n.parse::<u32>().is_ok()))
        .map_or(line, |(_, message)| message)
}

/// The part of a failure message after the step's place, without what every failure says
/// (the arm was stopped), cut at a word within `SHORT` characters, fit for a table cell.
pub fn short(reason: &str) -> String {
    const SHORT: usize = 110;
    let r = reason.rsplit("failed: ").next().unwrap_or(reason);
    let r = r.trim_end_matches("; the arm was stopped").replace('|', "/");
    if r.chars().count() <= SHORT {
        return r;
    }
    let cut: String = r.chars().take(SHORT).collect();
    let words = cut.rsplit_once(' ').map_or(cut.as_str(), |(head, _)| head);
    format!("{}...", words.trim_end_matches([',', ';', ':']))
}

/// The evaluation's pictures in `dir`: success by how far the block was moved and by how far
/// it was turned, and the servo's loop rates. Returns the files written.
pub fn plots(dir: &Path, episodes: &[Episode]) -> anyhow::Result<Vec<PathBuf>> {
    let rate = |of: Vec<&Episode>| {
        let held = of.iter().filter(|e| e.success).count();
        let n = of.len();
        (
            if n == 0 {
                0.0
            } else {
                100.0 * held as f64 / n as f64
            },
            format!("{held}/{n}"),
        )
    };
    let binned = |key: &dyn Fn(&Episode) -> f64, edges: &[f64], unit: &str| -> Vec<(String, f64, String)> {
        edges
            .windows(2)
            .map(|w| {
                let (v, note) = rate(
                    episodes
                        .iter()
                        .filter(|e| (w[0]..w[1]).contains(&key(e)))
                        .collect(),
                );
                (format!("{:.0}-{:.0} {unit}", w[0], w[1].floor()), v, note)
            })
            .collect()
    };
    let mut written = vec![];
    let by_offset = dir.join("success-by-offset.png");
    let offsets = binned(&|e| 100.0 * e.moved_m, &[0.0, 2.0, 4.0, 6.0, 8.01], "cm");
    graspnet::plot::bars(
        &by_offset,
        "success by how far the block was moved",
        "held, %",
        100.0,
        &offsets,
    )?;
    written.push(by_offset);
    let by_turn = dir.join("success-by-turn.png");
    let turns = binned(&|e| e.turned_deg.abs(), &[0.0, 15.0, 30.0, 45.01], "deg");
    graspnet::plot::bars(
        &by_turn,
        "success by how far the block was turned",
        "held, %",
        100.0,
        &turns,
    )?;
    written.push(by_turn);
    let rates: Vec<f64> = episodes.iter().filter_map(|e| e.loop_rate_hz).collect();
    let top = (rates.iter().copied().fold(0.0, f64::max) / 5.0).ceil() as usize;
    let hist: Vec<(String, f64, String)> = (0..top.max(1))
        .map(|k| {
            let (lo, hi) = (5.0 * k as f64, 5.0 * (k + 1) as f64);
            let n = rates.iter().filter(|r| (lo..hi).contains(*r)).count();
            (format!("{lo}-{hi}"), n as f64, format!("{n}"))
        })
        .collect();
    let most = hist.iter().map(|b| b.1).fold(1.0, f64::max);
    let loop_rate = dir.join("loop-rate.png");
    graspnet::plot::bars(
        &loop_rate,
        "servo loop rate per episode, Hz",
        "episodes",
        most,
        &hist,
    )?;
    written.push(loop_rate);
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::{short, without_place};

    #[test]
    fn a_refusal_reads_without_the_programs_place() {
        let line = "/w/seed-2/episodes/programs/orange_cross-500.yaml:7:12: needs the trained model of `orange_cross`";
        assert_eq!(without_place(line), "needs the trained model of `orange_cross`");
        assert_eq!(without_place("no output"), "no output");
        assert_eq!(
            without_place("a.yaml: 1 problem(s): x"),
            "a.yaml: 1 problem(s): x"
        );
    }

    #[test]
    fn a_failure_is_cut_at_a_word_without_what_every_failure_says() {
        let r = "pick.yaml:20:11 (called from p.yaml:7:12): `servo` failed: red_cube not seen in 15 frames in a row; the arm was stopped";
        assert_eq!(short(r), "red_cube not seen in 15 frames in a row");
        let long = format!("`descend` failed: the cell refused: {}", "far ".repeat(40));
        let s = short(&long);
        assert!(s.ends_with("far...") && s.chars().count() <= 113, "{s}");
        assert_eq!(short("a | b"), "a / b", "a table cell stays one cell");
    }
}
