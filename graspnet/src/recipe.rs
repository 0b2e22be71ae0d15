//! The three recipes end to end: from demonstrations to a trained network.
//!
//! - single: the target's frame only (512 x 64);
//! - multi: plus the other demonstrations' positives as negatives (512 x 64);
//! - reptile: initial weights meta-learned over the other demonstrations (cached), then 200 x 64
//!   on the target with the multi scheme.
//!
//! Validation always uses the multi scheme (200 + 200), as the paper's protocol does.

use crate::demo::Demo;
use crate::model::GraspNet;
use crate::reptile::{self, ReptileOptions};
use crate::sampler::{Sampler, Scheme};
use crate::symmetry::{self, Symmetry};
use crate::train::{CurvePoint, Mining, Progress, TrainOptions, train};
use anyhow::bail;
use burn::prelude::*;
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;
use std::time::Instant;

#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Recipe {
    Single,
    Multi,
    Reptile,
}

impl Recipe {
    pub fn name(self) -> &'static str {
        match self {
            Recipe::Single => "single",
            Recipe::Multi => "multi",
            Recipe::Reptile => "reptile",
        }
    }
}

#[derive(Debug, Clone)]
pub struct Job {
    pub recipe: Recipe,
    pub seed: u64,
    /// Override the recipe's iteration count (tests, quick looks).
    pub iterations: Option<usize>,
    /// Treat rotations under which the object looks the same as positives (beyond the paper).
    pub symmetry_aware: bool,
    /// Training samples near the target drawn with the light turned too (crate::relight;
    /// beyond the paper; off by default). Reptile's meta-training never draws them.
    pub relight: bool,
    /// Training samples seen from off to one side too (crate::parallax; beyond the paper; off
    /// by default: with them the purple L's model of the test fixtures answered a rendered
    /// scene's 10-degree turn with 0, docs/graspnet.md). Where the check after training
    /// refuses every other attempt, the last is trained from straight above
    /// (crate::pipeline). Reptile's meta-training never draws them.
    pub parallax: bool,
    /// Negatives from the other demonstrations' frames too, away from the target's colour:
    /// far ones, and hard ones mined there; and training on while the model fails the check
    /// after training (crate::sampler, crate::train; beyond the paper; on by default).
    pub table_elsewhere: bool,
    /// Mine hard negatives on the target's frame while training (crate::hard; beyond the
    /// paper; on by default: it took the orange cross from 14 to 39 right first answers of 40
    /// held-out scenes, docs/graspnet.md).
    pub hard_negatives: bool,
    pub meta: ReptileOptions,
    /// Where Reptile's meta-learned weights are cached.
    pub cache_dir: Option<PathBuf>,
}

impl Job {
    pub fn new(recipe: Recipe, seed: u64) -> Self {
        Self {
            recipe,
            seed,
            iterations: None,
            symmetry_aware: true,
            relight: false,
            parallax: false,
            hard_negatives: true,
            table_elsewhere: true,
            meta: ReptileOptions::paper(),
            cache_dir: None,
        }
    }
}

pub struct Outcome {
    pub model: GraspNet,
    pub curve: Vec<CurvePoint>,
    /// The minings of hard negatives (none unless `Job::hard_negatives`).
    pub mined: Vec<Mining>,
    pub validation_accuracy: f64,
    pub symmetry: Symmetry,
    pub iterations: usize,
    pub wall_s: f64,
    /// Reptile only: whether the meta-learned weights came from the cache.
    pub meta_cached: Option<bool>,
    /// The check after training, passed, where training made it on every other
    /// demonstration's frame as the pipeline's check would (crate::pipeline does not repeat
    /// it: a third of a second).
    pub checked: Option<crate::verify::Verdict>,
}

/// Meta-training progress, then training progress.
#[derive(Debug, Clone, Copy)]
pub enum JobProgress {
    Meta(reptile::MetaProgress),
    Train(Progress),
    /// A trained model checked (crate::verify; crate::pipeline): which attempt, its seed and
    /// views, whether it passed, how many wrong cells and the worst one's score.
    Checked {
        attempt: usize,
        seed: u64,
        /// Trained on views from off to one side too (crate::parallax).
        parallax: bool,
        passed: bool,
        mistakes: usize,
        worst: f32,
    },
}

/// How often training mines hard negatives: three times in the 512 iterations of single and
/// multi, once in Reptile's 200.
pub const HARD_EVERY: usize = 128;
/// How many times training goes on by `HARD_EVERY` iterations while its model fails the check
/// after training (crate::verify): a model's false answers come and go as it trains. Eight,
/// not three: the orange cross's first trainings (seeds 10-15) passed after 3-8 polishings in
/// 4 of 6 and after 3 in none, and a passing polish costs a third of a fresh attempt; with
/// three, two of the six seeds were refused after three attempts (docs/graspnet.md).
pub const POLISH_ROUNDS: usize = 8;

pub fn symmetry_of(demo: &Demo, aware: bool) -> Symmetry {
    if aware {
        Symmetry::detect(&demo.frame, symmetry::DEFAULT_THRESHOLD).0
    } else {
        Symmetry::none()
    }
}

pub fn run(
    job: &Job,
    target: &Demo,
    others: &[Demo],
    device: &Device,
    stop: &AtomicBool,
    observe: &mut dyn FnMut(JobProgress),
) -> anyhow::Result<Outcome> {
    let start = Instant::now();
    let needs_others = matches!(job.recipe, Recipe::Multi | Recipe::Reptile);
    if needs_others && others.is_empty() {
        bail!(
            "the {} recipe needs other demonstrations besides {}",
            job.recipe.name(),
            target.name()
        );
    }
    if job.recipe == Recipe::Reptile && others.len() < job.meta.meta_batch {
        bail!(
            "reptile needs at least {} other demonstrations (its meta-batch), found {}",
            job.meta.meta_batch,
            others.len()
        );
    }
    let symmetry = symmetry_of(target, job.symmetry_aware);
    let other_frames: Vec<_> = others.iter().map(|d| &d.frame).collect();
    let scheme = if job.recipe == Recipe::Single {
        Scheme::Single
    } else {
        Scheme::Multi
    };
    let sampler = Sampler::new(
        &target.frame,
        other_frames.clone(),
        symmetry.clone(),
        scheme,
        job.seed,
    );
    let sampler = if job.relight {
        sampler.with_relight()
    } else {
        sampler
    };
    let sampler = if job.parallax {
        sampler.with_parallax()
    } else {
        sampler
    };
    let sampler = if job.table_elsewhere {
        sampler.with_table_elsewhere()
    } else {
        sampler
    };
    let validation = Sampler::new(
        &target.frame,
        other_frames,
        symmetry.clone(),
        Scheme::Multi,
        job.seed,
    );

    device.seed(job.seed);
    let mut model = GraspNet::new(device);
    let mut opts = TrainOptions::paper();
    let mut meta_cached = None;
    if job.recipe == Recipe::Reptile {
        let (phi, cached) =
            reptile::initial_weights(job, others, device, stop, &mut |p| observe(JobProgress::Meta(p)))?;
        model = model.with_flat(&phi);
        meta_cached = Some(cached);
        opts.iterations = 200;
    }
    if let Some(n) = job.iterations {
        opts.iterations = n;
    }
    if job.hard_negatives {
        opts.mine_every = Some(HARD_EVERY);
        // Polishing trains the other frames' mistakes away: without their negatives it
        // would only go on as before.
        if job.table_elsewhere {
            opts.polish_rounds = POLISH_ROUNDS;
        }
    }
    let trained = train(device, model, &sampler, &validation, &opts, stop, &mut |p| {
        observe(JobProgress::Train(p))
    })?;
    let every_other = sampler.elsewhere().count() == others.len();
    Ok(Outcome {
        checked: trained.passed.filter(|_| every_other),
        validation_accuracy: trained.curve.last().map_or(f64::NAN, |c| c.accuracy),
        model: trained.model,
        curve: trained.curve,
        mined: trained.mined,
        symmetry,
        iterations: trained.iterations,
        wall_s: start.elapsed().as_secs_f64(),
        meta_cached,
    })
}
