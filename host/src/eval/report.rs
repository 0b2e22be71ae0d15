//! The evaluation's raw record and its report. `cargo xtask eval` leaves a run folder (models
//! per training seed, held-out answers, episodes, the paper's protocol); [`gather`] reads it
//! into one compact JSON-lines record, small enough to keep in git
//! (docs/evaluation/<name>.jsonl), and [`markdown`] and [`plots`] recompute every figure of
//! the report from that record alone, so that anyone can check them.

use super::stats::{self, Clustered};
use anyhow::Context;
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// One line of the record.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Record {
    /// What ran, on what: the first line.
    Run {
        build: String,
        date: String,
        cpu: String,
        split: String,
        clock: String,
        command: String,
    },
    /// A block's model for one training seed, as the train skill made it.
    Train {
        block: String,
        train_seed: u64,
        recipe: String,
        /// The seed of the model written (another than `train_seed` when the check after
        /// training made it train again).
        seed: u64,
        attempts: usize,
        passed: Option<bool>,
        #[serde(deserialize_with = "super::null_is_nan")]
        wall_s: f64,
        #[serde(deserialize_with = "super::null_is_nan")]
        validation: f64,
        /// No model was written: the check after training refused every attempt, so every
        /// scene and pick of this block and training seed fails.
        #[serde(default, skip_serializing_if = "std::ops::Not::not")]
        refused: bool,
    },
    /// The model's first answer on a held-out scene.
    Scene {
        block: String,
        train_seed: u64,
        seed: u64,
        right: bool,
        seen: bool,
        #[serde(deserialize_with = "super::null_is_nan")]
        px: f64,
        #[serde(deserialize_with = "super::null_is_nan")]
        deg: f64,
    },
    /// A grasp episode.
    Episode {
        block: String,
        train_seed: u64,
        seed: u64,
        clock: String,
        success: bool,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        reason: Option<String>,
        moved_cm: f64,
        turned_deg: f64,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        close_mm: Option<f64>,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        close_deg: Option<f64>,
        #[serde(deserialize_with = "super::null_is_nan")]
        wall_s: f64,
    },
    /// The paper's protocol: one training's test accuracy, on our distribution and with the
    /// positives drawn as the paper draws them; whether the model passed the check after
    /// training (the protocol trains once, unchecked).
    Paper {
        block: String,
        recipe: String,
        seed: u64,
        test: f64,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        test_paper: Option<f64>,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        passed: Option<bool>,
    },
}

fn read_lines<T: serde::de::DeserializeOwned>(path: &Path) -> anyhow::Result<Vec<T>> {
    let text = std::fs::read_to_string(path).with_context(|| format!("{}: cannot read", path.display()))?;
    text.lines()
        .filter(|l| !l.trim().is_empty())
        .enumerate()
        .map(|(i, l)| serde_json::from_str(l).with_context(|| format!("{}:{}", path.display(), i + 1)))
        .collect()
}

pub fn read(path: &Path) -> anyhow::Result<Vec<Record>> {
    read_lines(path)
}

pub fn write(path: &Path, records: &[Record]) -> anyhow::Result<()> {
    let mut text = String::new();
    for r in records {
        text += &serde_json::to_string(r)?;
        text.push('\n');
    }
    graspnet::atomic::write(path, text.as_bytes())
}

/// The training seeds' folders of a run folder: `seed-<n>`, by n.
fn seed_dirs(dir: &Path) -> anyhow::Result<Vec<(u64, PathBuf)>> {
    let mut seeds: Vec<(u64, PathBuf)> = std::fs::read_dir(dir)
        .with_context(|| format!("{}: cannot list", dir.display()))?
        .flatten()
        .filter_map(|e| {
            let name = e.file_name().to_string_lossy().to_string();
            Some((name.strip_prefix("seed-")?.parse().ok()?, e.path()))
        })
        .collect();
    seeds.sort();
    Ok(seeds)
}

/// The record of a run folder that `cargo xtask eval` wrote: `run.json` (what ran), then per
/// training seed `seed-<n>/models/*.yaml`, `seed-<n>/detect/<block>.jsonl` and
/// `seed-<n>/episodes/episodes.jsonl`, and `paper/runs.jsonl`. Whatever is missing is left out.
pub fn gather(dir: &Path) -> anyhow::Result<Vec<Record>> {
    let run: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.join("run.json"))
            .with_context(|| format!("{}: no run.json", dir.display()))?,
    )?;
    let text = |k: &str| run[k].as_str().unwrap_or("").to_string();
    let mut out = vec![Record::Run {
        build: text("build"),
        date: text("date"),
        cpu: text("cpu"),
        split: text("split"),
        clock: text("clock"),
        command: text("command"),
    }];
    for (train_seed, sdir) in seed_dirs(dir)? {
        let models = sdir.join("models");
        for card in listing(&models, ".yaml") {
            let c = graspnet::card::read(&card)?;
            out.push(Record::Train {
                block: c.object,
                train_seed,
                recipe: c.recipe,
                seed: c.seed,
                attempts: c.check.as_ref().map_or(1, |k| k.attempts.len()),
                passed: c.check.as_ref().map(|k| k.passed),
                wall_s: round(c.wall_time_s, 1),
                validation: round(c.validation_accuracy, 4),
                refused: false,
            });
        }
        let refused = refused_trainings(&sdir)?;
        for (block, attempts, wall_s) in &refused {
            out.push(Record::Train {
                block: block.clone(),
                train_seed,
                recipe: String::new(),
                seed: train_seed,
                attempts: *attempts,
                passed: Some(false),
                wall_s: round(*wall_s, 1),
                validation: f64::NAN,
                refused: true,
            });
            // The user has no model here: no answer on any of the block's held-out scenes.
            for seed in scene_seeds(&dir.join("scenes").join(block))? {
                out.push(Record::Scene {
                    block: block.clone(),
                    train_seed,
                    seed,
                    right: false,
                    seen: false,
                    px: f64::NAN,
                    deg: f64::NAN,
                });
            }
        }
        for path in listing(&sdir.join("detect"), ".jsonl") {
            let block = path.file_stem().unwrap_or_default().to_string_lossy().to_string();
            for d in read_lines::<serde_json::Value>(&path)? {
                let frame = d["frame"].as_str().unwrap_or("");
                let seed = frame
                    .trim_start_matches("scene-")
                    .trim_end_matches(".png")
                    .parse()
                    .with_context(|| format!("{}: a scene named {frame:?}", path.display()))?;
                out.push(Record::Scene {
                    block: block.clone(),
                    train_seed,
                    seed,
                    right: d["right"].as_bool().unwrap_or(false),
                    seen: d["seen"].as_bool().unwrap_or(false),
                    px: round(d["position_error_px"].as_f64().unwrap_or(f64::NAN), 1),
                    deg: round(d["rotation_error_deg"].as_f64().unwrap_or(f64::NAN), 1),
                });
            }
        }
        let episodes = sdir.join("episodes/episodes.jsonl");
        if episodes.exists() {
            for e in super::episodes::load(&episodes)? {
                out.push(Record::Episode {
                    block: e.object,
                    train_seed,
                    seed: e.seed,
                    clock: e.clock.unwrap_or_default(),
                    success: e.success,
                    reason: e.reason.map(|r| super::episodes::short(&r)),
                    moved_cm: round(100.0 * e.moved_m, 1),
                    turned_deg: round(e.turned_deg, 1),
                    close_mm: e.grasp_offset_m.map(|m| round(1e3 * m, 1)),
                    close_deg: e.grasp_yaw_error_deg.map(|d| round(d, 1)),
                    wall_s: round(e.wall_s, 1),
                });
            }
        }
    }
    let paper = dir.join("paper/runs.jsonl");
    if paper.exists() {
        for r in read_lines::<serde_json::Value>(&paper)? {
            out.push(Record::Paper {
                block: r["object"].as_str().unwrap_or("").to_string(),
                recipe: r["recipe"].as_str().unwrap_or("").to_string(),
                seed: r["seed"].as_u64().unwrap_or(0),
                test: round(r["test_accuracy"].as_f64().unwrap_or(f64::NAN), 4),
                test_paper: r["test_accuracy_paper"].as_f64().map(|t| round(t, 4)),
                passed: r["check"][0].as_bool(),
            });
        }
    }
    Ok(out)
}

/// The entries of `dir` whose names end with `suffix`, by name (none when `dir` is missing).
fn listing(dir: &Path, suffix: &str) -> Vec<PathBuf> {
    let mut paths: Vec<PathBuf> = std::fs::read_dir(dir)
        .into_iter()
        .flatten()
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.to_string_lossy().ends_with(suffix))
        .collect();
    paths.sort();
    paths
}

/// The blocks a seed's folder tried to train (`programs/train-<block>.yaml`) that have no
/// model card: each with the attempts and seconds its refusal names (`reports/*/outcome.json`,
/// the newest; 0 and NaN where none says).
fn refused_trainings(sdir: &Path) -> anyhow::Result<Vec<(String, usize, f64)>> {
    let blocks = listing(&sdir.join("programs"), ".yaml")
        .into_iter()
        .filter_map(|p| {
            let name = p.file_stem()?.to_string_lossy().to_string();
            Some(name.strip_prefix("train-")?.to_string())
        })
        .filter(|b| !sdir.join("models").join(format!("{b}.yaml")).exists());
    // Report folders start with their UTC time: by name is oldest first.
    let reports = listing(&sdir.join("reports"), "");
    let mut out = vec![];
    for block in blocks {
        let suffix = format!("-eval-train-{block}");
        let outcome = reports
            .iter()
            .rev()
            .find(|p| {
                p.file_name()
                    .is_some_and(|n| n.to_string_lossy().ends_with(&suffix))
            })
            .and_then(|p| std::fs::read_to_string(p.join("outcome.json")).ok())
            .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok());
        let error = outcome.as_ref().and_then(|o| o["error"].as_str()).unwrap_or("");
        let attempts = error
            .split_once("refused after ")
            .and_then(|(_, rest)| rest.split(' ').next()?.parse().ok())
            .unwrap_or(0);
        let wall_s = outcome
            .as_ref()
            .and_then(|o| o["wall_s"].as_f64())
            .unwrap_or(f64::NAN);
        out.push((block, attempts, wall_s));
    }
    Ok(out)
}

/// The layout seeds of a block's held-out scenes (`scenes.yaml`; none when not recorded).
fn scene_seeds(dir: &Path) -> anyhow::Result<Vec<u64>> {
    let path = dir.join("scenes.yaml");
    if !path.exists() {
        return Ok(vec![]);
    }
    let scenes: Vec<serde_yaml::Value> = serde_yaml::from_str(
        &std::fs::read_to_string(&path).with_context(|| format!("{}: cannot read", path.display()))?,
    )
    .with_context(|| format!("{}: not a list of scenes", path.display()))?;
    Ok(scenes.iter().filter_map(|s| s["seed"].as_u64()).collect())
}

fn round(v: f64, digits: i32) -> f64 {
    let k = 10f64.powi(digits);
    (v * k).round() / k
}

fn pct(c: &Clustered) -> String {
    format!(
        "{:.1}% ({:.1}-{:.1}%)",
        100.0 * c.rate,
        100.0 * c.lo,
        100.0 * c.hi
    )
}

/// Successes and trials per (block, training seed): the clusters.
type Cells = BTreeMap<(String, u64), (usize, usize)>;

fn cells<'a>(outcomes: impl Iterator<Item = (&'a str, u64, bool)>) -> Cells {
    let mut cells = Cells::new();
    for (block, seed, ok) in outcomes {
        let c = cells.entry((block.to_string(), seed)).or_default();
        c.0 += ok as usize;
        c.1 += 1;
    }
    cells
}

/// A table of blocks by training seed, each cell `k/n`, with a row per block (its clusters:
/// its models) and a last row over everything.
fn cell_table(cells: &Cells, what: &str, refused: &BTreeSet<(String, u64)>) -> String {
    let blocks: BTreeSet<&str> = cells.keys().map(|k| k.0.as_str()).collect();
    let seeds: BTreeSet<u64> = cells.keys().map(|k| k.1).collect();
    let mut out = format!("| block | {} | {what} (95% CI, models as clusters) |\n", {
        let s: Vec<String> = seeds.iter().map(|s| format!("seed {s}")).collect();
        s.join(" | ")
    });
    out += &format!("|---|{}---|\n", "---|".repeat(seeds.len()));
    for b in &blocks {
        let row: Vec<(usize, usize)> = seeds
            .iter()
            .map(|s| cells.get(&(b.to_string(), *s)).copied().unwrap_or((0, 0)))
            .collect();
        let shown: Vec<String> = row
            .iter()
            .zip(&seeds)
            .map(|((k, n), s)| match refused.contains(&(b.to_string(), *s)) {
                true => format!("{k}/{n} (no model)"),
                false => format!("{k}/{n}"),
            })
            .collect();
        out += &format!(
            "| {b} | {} | {} |\n",
            shown.join(" | "),
            pct(&stats::clustered(&row))
        );
    }
    let per_seed: Vec<String> = seeds
        .iter()
        .map(|s| {
            let (k, n) = cells
                .iter()
                .filter(|(key, _)| key.1 == *s)
                .fold((0, 0), |a, (_, c)| (a.0 + c.0, a.1 + c.1));
            format!("**{k}/{n}**")
        })
        .collect();
    let all: Vec<(usize, usize)> = cells.values().copied().collect();
    let c = stats::clustered(&all);
    out += &format!(
        "| **all** | {} | **{}** ({} models; design effect {:.2}) |\n",
        per_seed.join(" | "),
        pct(&c),
        c.clusters,
        c.design_effect
    );
    out
}

/// The report's tables, from the record alone.
pub fn markdown(records: &[Record]) -> String {
    let mut out = String::new();
    for r in records {
        if let Record::Run {
            build,
            date,
            cpu,
            split,
            clock,
            command,
        } = r
        {
            out += &format!(
                "Build {build}, {date}, {cpu}; layouts of the {split} split, {clock} clock.\n\n```sh\n{command}\n```\n\n"
            );
        }
    }
    let trains: Vec<&Record> = records
        .iter()
        .filter(|r| matches!(r, Record::Train { .. }))
        .collect();
    let refused: BTreeSet<(String, u64)> = records
        .iter()
        .filter_map(|r| match r {
            Record::Train {
                block,
                train_seed,
                refused: true,
                ..
            } => Some((block.clone(), *train_seed)),
            _ => None,
        })
        .collect();
    if !trains.is_empty() {
        out += "**Training** (the train skill's defaults; a model the check after training refuses is trained again with another seed):\n\n";
        out += "| block | training seed | recipe | attempts | check | validation | s |\n|---|---|---|---|---|---|---|\n";
        for r in &trains {
            if let Record::Train {
                block,
                train_seed,
                recipe,
                attempts,
                passed,
                wall_s,
                validation,
                refused,
                ..
            } = r
            {
                let check = match (passed, refused) {
                    (_, true) => "REFUSED: no model",
                    (Some(true), _) => "passed",
                    (Some(false), _) => "FAILED",
                    (None, _) => "-",
                };
                let dash = |v: String, none: bool| if none { "-".to_string() } else { v };
                out += &format!(
                    "| {block} | {train_seed} | {} | {attempts} | {check} | {} | {wall_s:.1} |\n",
                    dash(recipe.clone(), recipe.is_empty()),
                    dash(format!("{validation:.3}"), validation.is_nan()),
                );
            }
        }
        let retrained = trains
            .iter()
            .filter(|r| matches!(r, Record::Train { attempts, .. } if *attempts > 1))
            .count();
        out += &format!(
            "\n{retrained} of {} trainings needed more than one attempt.\n\n",
            trains.len()
        );
    }
    let episodes: Vec<(&str, u64, bool)> = records
        .iter()
        .filter_map(|r| match r {
            Record::Episode {
                block,
                train_seed,
                success,
                ..
            } => Some((block.as_str(), *train_seed, *success)),
            _ => None,
        })
        .collect();
    if !episodes.is_empty() {
        out += "**Grasp episodes** (held and lifted, by the simulator's truth), per block and training seed:\n\n";
        out += &cell_table(&cells(episodes.into_iter()), "held", &refused);
        let failures: Vec<String> = records
            .iter()
            .filter_map(|r| match r {
                Record::Episode {
                    block,
                    train_seed,
                    seed,
                    success: false,
                    reason,
                    moved_cm,
                    turned_deg,
                    ..
                } => Some(format!(
                    "- {block}, training seed {train_seed}, layout {seed} (moved {moved_cm:.1} cm, turned {turned_deg:+.1} deg): {}",
                    reason.as_deref().unwrap_or("?")
                )),
                _ => None,
            })
            .collect();
        if !failures.is_empty() {
            out += &format!("\nThe failures:\n\n{}\n", failures.join("\n"));
        }
        out.push('\n');
    }
    let scenes: Vec<(&str, u64, bool)> = records
        .iter()
        .filter_map(|r| match r {
            Record::Scene {
                block,
                train_seed,
                right,
                ..
            } => Some((block.as_str(), *train_seed, *right)),
            _ => None,
        })
        .collect();
    if !scenes.is_empty() {
        out +=
            "**Held-out scenes**, the first answer right (8 px, 8 degrees), per block and training seed:\n\n";
        out += &cell_table(&cells(scenes.into_iter()), "right", &refused);
        out.push('\n');
    }
    out += &paper_table(records);
    out
}

/// The paper's protocol: mean and standard deviation of the test accuracy per block and
/// recipe, and the means against the paper's.
fn paper_table(records: &[Record]) -> String {
    // (block, recipe) -> test accuracies on ours, on the paper's positives, checks passed.
    type Runs = (Vec<f64>, Vec<f64>, Vec<bool>);
    let mut by: BTreeMap<(String, String), Runs> = BTreeMap::new();
    for r in records {
        if let Record::Paper {
            block,
            recipe,
            test,
            test_paper,
            passed,
            ..
        } = r
        {
            let e = by.entry((block.clone(), recipe.clone())).or_default();
            e.0.push(*test);
            e.1.extend(test_paper);
            e.2.extend(passed);
        }
    }
    if by.is_empty() {
        return String::new();
    }
    let recipes: Vec<&str> = ["single", "multi", "reptile"]
        .into_iter()
        .filter(|r| by.keys().any(|k| k.1 == *r))
        .collect();
    let blocks: BTreeSet<&str> = by.keys().map(|k| k.0.as_str()).collect();
    let mut out = format!(
        "**The paper's protocol**: test accuracy on 5,000 + 5,000 samples of the multi scheme, mean +- std over seeds, on our distribution (positives shifted up to 4 px and turned up to 5 degrees, negatives 8 px or 8 degrees past them) / with the positives drawn as the paper draws them (the exact centre, +-3 degrees; the negatives ours); and how many of the models, trained once as the protocol trains them, pass the check after training:\n\n| block | {} |\n|---|{}\n",
        recipes.join(" | "),
        "---|".repeat(recipes.len())
    );
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let std = |v: &[f64]| {
        let m = mean(v);
        (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len().max(2) - 1) as f64).sqrt()
    };
    // recipe -> per-block means on ours and on the paper's positives, checks passed and run.
    type Means = (Vec<f64>, Vec<f64>, usize, usize);
    let mut means: BTreeMap<&str, Means> = BTreeMap::new();
    for b in &blocks {
        let cells: Vec<String> = recipes
            .iter()
            .map(|r| match by.get(&(b.to_string(), r.to_string())) {
                Some((ours, paper, checks)) => {
                    let e = means.entry(r).or_default();
                    e.0.push(mean(ours));
                    let mut cell = format!("{:.3} +- {:.3}", mean(ours), std(ours));
                    if !paper.is_empty() {
                        e.1.push(mean(paper));
                        cell += &format!(" / {:.3}", mean(paper));
                    }
                    if !checks.is_empty() {
                        let passed = checks.iter().filter(|p| **p).count();
                        (e.2, e.3) = (e.2 + passed, e.3 + checks.len());
                        cell += &format!(" ({passed}/{} pass)", checks.len());
                    }
                    cell
                }
                None => "-".into(),
            })
            .collect();
        out += &format!("| {b} | {} |\n", cells.join(" | "));
    }
    let paper = [("single", 0.960), ("multi", 0.986), ("reptile", 0.971)];
    let row: Vec<String> = recipes
        .iter()
        .map(|r| {
            let (ours, theirs, passed, checked) = &means[r];
            let p = paper.iter().find(|p| p.0 == *r).map_or(f64::NAN, |p| p.1);
            let mut cell = format!("**{:.3}**", mean(ours));
            if !theirs.is_empty() {
                cell += &format!(" / **{:.3}**", mean(theirs));
            }
            if *checked > 0 {
                cell += &format!(" ({passed}/{checked} pass)");
            }
            cell + &format!(" (paper {p:.3})")
        })
        .collect();
    out += &format!("| **mean** | {} |\n", row.join(" | "));
    out
}

/// The report's pictures in `dir`: grasp success and held-out first answers per block, each
/// bar all training seeds of the block. Returns the files written.
pub fn plots(dir: &Path, prefix: &str, records: &[Record]) -> anyhow::Result<Vec<PathBuf>> {
    let mut written = vec![];
    fn episode(r: &Record) -> Option<(String, bool)> {
        match r {
            Record::Episode { block, success, .. } => Some((block.clone(), *success)),
            _ => None,
        }
    }
    fn scene(r: &Record) -> Option<(String, bool)> {
        match r {
            Record::Scene { block, right, .. } => Some((block.clone(), *right)),
            _ => None,
        }
    }
    type Outcome = fn(&Record) -> Option<(String, bool)>;
    let kinds: [(&str, &str, Outcome); 2] = [
        (
            "episodes",
            "grasp success per block (all training seeds)",
            episode,
        ),
        ("scenes", "held-out first answers right per block", scene),
    ];
    for (name, title, pick) in kinds {
        let mut by: BTreeMap<String, (usize, usize)> = BTreeMap::new();
        for (block, ok) in records.iter().filter_map(pick) {
            let c = by.entry(block).or_default();
            c.0 += ok as usize;
            c.1 += 1;
        }
        if by.is_empty() {
            continue;
        }
        let bars: Vec<(String, f64, String)> = by
            .iter()
            .map(|(b, (k, n))| {
                let words = b.replace('_', "\n");
                (words, 100.0 * *k as f64 / *n as f64, format!("{k}/{n}"))
            })
            .collect();
        let path = dir.join(format!("{prefix}-{name}.png"));
        graspnet::plot::bars(&path, title, "%", 100.0, &bars)?;
        written.push(path);
    }
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn episode(block: &str, train_seed: u64, seed: u64, success: bool) -> Record {
        Record::Episode {
            block: block.into(),
            train_seed,
            seed,
            clock: "lockstep".into(),
            success,
            reason: (!success).then(|| "closed on nothing".to_string()),
            moved_cm: 3.0,
            turned_deg: 10.0,
            close_mm: Some(1.0),
            close_deg: Some(2.0),
            wall_s: 9.0,
        }
    }

    #[test]
    fn an_episode_refused_before_it_ran_has_no_wall_time_and_reads_back() {
        let mut refused = episode("orange_cross", 0, 500, false);
        if let Record::Episode { wall_s: w, .. } = &mut refused {
            *w = f64::NAN;
        }
        let line = serde_json::to_string(&refused).unwrap();
        assert!(line.contains("\"wall_s\":null"), "{line}");
        match serde_json::from_str::<Record>(&line).unwrap() {
            Record::Episode { wall_s, success, .. } => assert!(wall_s.is_nan() && !success),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn the_record_survives_a_round_trip_and_the_tables_count_it() {
        let mut records = vec![Record::Run {
            build: "abc1234".into(),
            date: "2026-12-20".into(),
            cpu: "test".into(),
            split: "report".into(),
            clock: "lockstep".into(),
            command: "cargo xtask eval".into(),
        }];
        for seed in 500..510 {
            records.push(episode("red_cube", 0, seed, true));
            records.push(episode("red_cube", 1, seed, seed != 503));
            records.push(episode("orange_cross", 0, seed, seed < 505));
        }
        let dir = std::env::temp_dir().join(format!("cellhost-report-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("r.jsonl");
        write(&path, &records).unwrap();
        assert_eq!(read(&path).unwrap(), records);
        let md = markdown(&records);
        assert!(md.contains("| red_cube | 10/10 | 9/10 |"), "{md}");
        assert!(md.contains("| orange_cross | 5/10 | 0/0 |"), "{md}");
        assert!(md.contains("| **15/20** | **9/10** |"), "each seed's total: {md}");
        assert!(md.contains("layout 503"), "the failure listed: {md}");
        let written = plots(&dir, "t", &records).unwrap();
        assert_eq!(written.len(), 1, "episodes only");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_model_the_check_refused_counts_as_no_answer_on_every_scene() {
        let dir = std::env::temp_dir().join(format!("cellhost-refused-{}", std::process::id()));
        let seed = dir.join("seed-2");
        for d in [
            "programs",
            "models",
            "reports/2026-12-21T184950Z-eval-train-orange_cross",
        ] {
            std::fs::create_dir_all(seed.join(d)).unwrap();
        }
        std::fs::create_dir_all(dir.join("scenes/orange_cross")).unwrap();
        std::fs::write(dir.join("run.json"), r#"{"build": "abc", "split": "report"}"#).unwrap();
        std::fs::write(seed.join("programs/train-orange_cross.yaml"), "program: t\n").unwrap();
        std::fs::write(
            seed.join("reports/2026-12-21T184950Z-eval-train-orange_cross/outcome.json"),
            r#"{"ok": false, "error": "x: `train_model` failed: orange_cross: refused after 3 trainings (seeds 2, 1000002)", "wall_s": 108.9}"#,
        )
        .unwrap();
        std::fs::write(
            dir.join("scenes/orange_cross/scenes.yaml"),
            "- seed: 500\n  frame: scene-500.png\n- seed: 501\n  frame: scene-501.png\n",
        )
        .unwrap();
        let records = gather(&dir).unwrap();
        std::fs::remove_dir_all(&dir).unwrap();
        assert!(
            records.iter().any(|r| matches!(r,
                Record::Train { block, train_seed: 2, attempts: 3, passed: Some(false), refused: true, .. }
                    if block == "orange_cross")),
            "{records:?}"
        );
        let scenes = records
            .iter()
            .filter(|r| matches!(r, Record::Scene { right: false, .. }))
            .count();
        assert_eq!(scenes, 2, "every held-out scene unanswered: {records:?}");
        let md = markdown(&records);
        assert!(
            md.contains("| orange_cross | 2 | - | 3 | REFUSED: no model | - |"),
            "{md}"
        );
        assert!(md.contains("| orange_cross | 0/2 (no model) |"), "{md}");
    }
}
