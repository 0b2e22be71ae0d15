//! The paper's evaluation protocol: every object, every recipe, several seeds; test accuracy on
//! 5,000 + 5,000 samples of the multi scheme; mean and standard deviation per object and
//! recipe, next to the paper's Table 1. Runs are appended to `runs.jsonl` as they finish, so an
//! interrupted evaluation resumes where it stopped.

use crate::demo::Demo;
use crate::pipeline::test_accuracy;
use crate::recipe::{self, Job, JobProgress, Recipe};
use crate::reptile::ReptileOptions;
use crate::train::CurvePoint;
use anyhow::Context;
use burn::prelude::Device;
use serde::{Deserialize, Serialize};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

/// Table 1 of the paper (test accuracy, mean and std over 5 seeds), blocks 1..10 of its own set.
pub const PAPER: [[(f64, f64); 3]; 10] = [
    [(0.989, 0.004), (0.999, 0.001), (0.997, 0.001)],
    [(0.985, 0.009), (0.991, 0.015), (0.989, 0.007)],
    [(1.000, 0.000), (0.995, 0.010), (0.958, 0.007)],
    [(0.976, 0.015), (0.993, 0.009), (0.999, 0.000)],
    [(0.969, 0.021), (0.999, 0.001), (0.983, 0.003)],
    [(0.995, 0.008), (0.959, 0.072), (0.954, 0.046)],
    [(0.910, 0.055), (0.994, 0.007), (0.938, 0.077)],
    [(0.957, 0.007), (0.997, 0.002), (0.974, 0.024)],
    [(0.887, 0.035), (0.960, 0.021), (0.925, 0.068)],
    [(0.927, 0.018), (0.974, 0.022), (0.993, 0.002)],
];

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct RunRecord {
    pub object: String,
    pub recipe: Recipe,
    pub seed: u64,
    pub iterations: usize,
    pub validation_accuracy: f64,
    pub test_accuracy: f64,
    /// The same, the positives drawn as the paper draws them (exact centre, +-3 degrees).
    #[serde(default)]
    pub test_accuracy_paper: Option<f64>,
    /// The check after training (crate::verify): passed, and how many wrong cells.
    #[serde(default)]
    pub check: Option<(bool, usize)>,
    pub curve: Vec<CurvePoint>,
    pub wall_s: f64,
}

#[derive(Debug, Clone)]
pub struct Plan {
    pub recipes: Vec<Recipe>,
    pub seeds: Vec<u64>,
    /// None: every demonstration.
    pub objects: Option<Vec<String>>,
    pub iterations: Option<usize>,
    pub meta: ReptileOptions,
    pub out: PathBuf,
}

#[derive(Debug, Clone)]
pub enum EvalProgress {
    Start {
        object: String,
        recipe: Recipe,
        seed: u64,
        done: usize,
        of: usize,
    },
    Job(JobProgress),
}

fn read_runs(path: &Path) -> anyhow::Result<Vec<RunRecord>> {
    if !path.exists() {
        return Ok(vec![]);
    }
    let text = std::fs::read_to_string(path)?;
    // A line cut by a crash is skipped: that run is simply done again.
    Ok(text
        .lines()
        .filter_map(|l| serde_json::from_str(l).ok())
        .collect())
}

pub fn evaluate(
    plan: &Plan,
    demos: &[Demo],
    device: &Device,
    stop: &AtomicBool,
    observe: &mut dyn FnMut(EvalProgress),
) -> anyhow::Result<Vec<RunRecord>> {
    std::fs::create_dir_all(&plan.out).with_context(|| format!("{}: cannot create", plan.out.display()))?;
    let runs_path = plan.out.join("runs.jsonl");
    let mut runs = read_runs(&runs_path)?;
    let objects: Vec<&Demo> = match &plan.objects {
        None => demos.iter().collect(),
        Some(names) => names
            .iter()
            .map(|n| {
                demos
                    .iter()
                    .find(|d| d.name() == n)
                    .with_context(|| format!("no demonstration of {n:?}"))
            })
            .collect::<anyhow::Result<_>>()?,
    };
    // Recipe, then seed, then object: a run cut short still has whole seeds of every block
    // for the recipes it reached, which is what the table averages over.
    let objects = &objects;
    let todo: Vec<(&Demo, Recipe, u64)> = plan
        .recipes
        .iter()
        .flat_map(|r| {
            plan.seeds
                .iter()
                .flat_map(move |s| objects.iter().map(move |d| (*d, *r, *s)))
        })
        .collect();
    let of = todo.len();
    for (done, (target, recipe, seed)) in todo.into_iter().enumerate() {
        if runs
            .iter()
            .any(|r| r.object == target.name() && r.recipe == recipe && r.seed == seed)
        {
            continue;
        }
        observe(EvalProgress::Start {
            object: target.name().into(),
            recipe,
            seed,
            done,
            of,
        });
        let others: Vec<Demo> = demos
            .iter()
            .filter(|d| d.name() != target.name())
            .cloned()
            .collect();
        let mut job = Job::new(recipe, seed);
        job.iterations = plan.iterations;
        job.meta = plan.meta.clone();
        job.cache_dir = Some(plan.out.join("cache"));
        let outcome = recipe::run(&job, target, &others, device, stop, &mut |p| {
            observe(EvalProgress::Job(p))
        })?;
        let record = RunRecord {
            object: target.name().into(),
            recipe,
            seed,
            iterations: outcome.iterations,
            validation_accuracy: outcome.validation_accuracy,
            test_accuracy: test_accuracy(&outcome, target, &others, seed, device, false),
            test_accuracy_paper: Some(test_accuracy(&outcome, target, &others, seed, device, true)),
            check: Some({
                let v = crate::verify::verify(&outcome.model.flat(), target, &others, &outcome.symmetry);
                (v.passed(), v.mistakes)
            }),
            curve: outcome.curve.clone(),
            wall_s: outcome.wall_s,
        };
        let mut f = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(&runs_path)?;
        writeln!(f, "{}", serde_json::to_string(&record)?)?;
        f.sync_all()?;
        runs.push(record);
    }
    Ok(runs)
}

fn mean_std(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    let var = if v.len() > 1 {
        v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0)
    } else {
        0.0
    };
    (m, var.sqrt())
}

#[derive(Debug, Clone, Serialize)]
pub struct Cell {
    pub mean: f64,
    pub std: f64,
    pub seeds: usize,
}

#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    pub objects: Vec<String>,
    pub recipes: Vec<Recipe>,
    /// cells[object][recipe], None where not run.
    pub cells: Vec<Vec<Option<Cell>>>,
    pub means: Vec<Option<f64>>,
}

pub fn summarise(runs: &[RunRecord], objects: &[String], recipes: &[Recipe]) -> Summary {
    let cell = |o: &str, r: Recipe| {
        let acc: Vec<f64> = runs
            .iter()
            .filter(|x| x.object == o && x.recipe == r)
            .map(|x| x.test_accuracy)
            .collect();
        (!acc.is_empty()).then(|| {
            let (mean, std) = mean_std(&acc);
            Cell {
                mean,
                std,
                seeds: acc.len(),
            }
        })
    };
    let cells: Vec<Vec<Option<Cell>>> = objects
        .iter()
        .map(|o| recipes.iter().map(|r| cell(o, *r)).collect())
        .collect();
    let means = (0..recipes.len())
        .map(|k| {
            let v: Vec<f64> = cells
                .iter()
                .filter_map(|row| row[k].as_ref().map(|c| c.mean))
                .collect();
            (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
        })
        .collect();
    Summary {
        objects: objects.to_vec(),
        recipes: recipes.to_vec(),
        cells,
        means,
    }
}

/// The summary as a markdown table in the paper's layout, with the paper's numbers beside it.
pub fn markdown(s: &Summary) -> String {
    let mut out = String::new();
    let header: Vec<String> = s.recipes.iter().map(|r| r.name().to_string()).collect();
    let paper_cols: Vec<usize> = s
        .recipes
        .iter()
        .map(|r| match r {
            Recipe::Single => 0,
            Recipe::Multi => 1,
            Recipe::Reptile => 2,
        })
        .collect();
    out.push_str(&format!(
        "| # | block | {} | paper block: {} |\n",
        header.join(" | "),
        header.join(" / ")
    ));
    out.push_str(&format!("|---|---|{}---|\n", "---|".repeat(header.len())));
    for (i, (o, row)) in s.objects.iter().zip(&s.cells).enumerate() {
        let ours: Vec<String> = row
            .iter()
            .map(|c| {
                c.as_ref()
                    .map_or("-".into(), |c| format!("{:.3} ± {:.3}", c.mean, c.std))
            })
            .collect();
        let paper: Vec<String> = paper_cols
            .iter()
            .map(|&k| {
                PAPER
                    .get(i)
                    .map_or("-".into(), |p| format!("{:.3} ± {:.3}", p[k].0, p[k].1))
            })
            .collect();
        out.push_str(&format!(
            "| {} | {o} | {} | {} |\n",
            i + 1,
            ours.join(" | "),
            paper.join(" / ")
        ));
    }
    let means: Vec<String> = s
        .means
        .iter()
        .map(|m| m.map_or("-".into(), |m| format!("{m:.3}")))
        .collect();
    let paper_means: Vec<String> = paper_cols
        .iter()
        .map(|&k| format!("{:.3}", PAPER.iter().map(|p| p[k].0).sum::<f64>() / 10.0))
        .collect();
    out.push_str(&format!(
        "| | **mean** | {} | {} |\n",
        means.join(" | "),
        paper_means.join(" / ")
    ));
    out
}

/// Mean validation curve over seeds, per recipe, for the objects given.
pub fn mean_curves(
    runs: &[RunRecord],
    objects: &[String],
    recipes: &[Recipe],
) -> Vec<(String, Vec<(usize, f64)>)> {
    recipes
        .iter()
        .filter_map(|r| {
            let curves: Vec<&Vec<CurvePoint>> = runs
                .iter()
                .filter(|x| x.recipe == *r && objects.contains(&x.object))
                .map(|x| &x.curve)
                .collect();
            let first = curves.first()?;
            let points = first
                .iter()
                .enumerate()
                .map(|(k, p)| {
                    let v: Vec<f64> = curves
                        .iter()
                        .filter_map(|c| c.get(k).map(|q| q.accuracy))
                        .collect();
                    (p.iteration, v.iter().sum::<f64>() / v.len() as f64)
                })
                .collect();
            Some((r.name().to_string(), points))
        })
        .collect()
}

/// Writes results.md, results.json and the validation-curve plots into `plan.out`.
pub fn write_report(
    out: &Path,
    runs: &[RunRecord],
    objects: &[String],
    recipes: &[Recipe],
) -> anyhow::Result<Summary> {
    let summary = summarise(runs, objects, recipes);
    let seeds: std::collections::BTreeSet<u64> = runs.iter().map(|r| r.seed).collect();
    let md = format!(
        "# GraspNet test accuracy\n\nTest sets of 5,000 positives + 5,000 negatives (multi scheme), mean ± std over seeds {seeds:?}. \
         The paper's blocks are its own objects: the columns on the right are its Table 1 row by row, not the same block.\n\n{}\n",
        markdown(&summary)
    );
    crate::atomic::write(&out.join("results.md"), md.as_bytes())?;
    let json = serde_json::json!({ "summary": summary, "runs": runs });
    crate::atomic::write(
        &out.join("results.json"),
        serde_json::to_string_pretty(&json)?.as_bytes(),
    )?;
    crate::plot::curves(
        &out.join("curves.png"),
        "validation accuracy, mean over blocks and seeds",
        &mean_curves(runs, objects, recipes),
    )?;
    for o in objects {
        let series = mean_curves(runs, std::slice::from_ref(o), recipes);
        if !series.is_empty() {
            crate::plot::curves(
                &out.join(format!("curves-{o}.png")),
                &format!("{o}: validation accuracy"),
                &series,
            )?;
        }
    }
    Ok(summary)
}
