//! Demonstrations in, a checked ONNX model and its card out: what the train skill and
//! `graspnet train` do.

use crate::card::{self, CARD_VERSION, ModelCard};
use crate::card::{Attempt, CheckRecord};
use crate::demo::Demo;
use crate::export::{export_checked, geometry_metadata};
use crate::model::CROP;
use crate::recipe::{self, Job, JobProgress, Outcome};
use crate::sampler::{Sampler, Scheme, Stream};
use crate::train::{TrainOptions, accuracy};
use burn::prelude::Device;
use std::path::Path;
use std::sync::atomic::AtomicBool;

/// Test accuracy per the paper's protocol: 5,000 positives + 5,000 negatives, multi scheme;
/// with `paper_positives`, the positives drawn as the paper draws them (exact centre, +-3
/// degrees) instead of as ours (shifted up to 4 px, turned up to 5 degrees).
pub fn test_accuracy(
    outcome: &Outcome,
    target: &Demo,
    others: &[Demo],
    seed: u64,
    device: &Device,
    paper_positives: bool,
) -> f64 {
    let frames = others.iter().map(|d| &d.frame).collect();
    let test = Sampler::new(
        &target.frame,
        frames,
        outcome.symmetry.clone(),
        Scheme::Multi,
        seed,
    );
    let test = match paper_positives {
        true => test.with_paper_positives(),
        false => test,
    };
    accuracy(&outcome.model, &test, Stream::Test, 10_000, device)
}

/// Where a trained model goes, whether to measure its test accuracy on the way, and how it is
/// checked before it is written.
#[derive(Debug, Clone, Copy)]
pub struct Output<'a> {
    pub dir: &'a Path,
    /// The paper's 10,000-sample test accuracy, on the model card (a few seconds).
    pub test_accuracy: bool,
    pub check: Check,
}

/// The check after training (crate::verify): a model that answers on bare table or on
/// another object is trained again with another seed, and after the last attempt refused.
#[derive(Debug, Clone, Copy)]
pub struct Check {
    /// Trainings to try until one passes; 0: none is checked.
    pub attempts: usize,
    /// When none passes: an error and nothing written (true), or the best written with its
    /// card saying it failed (false: research, the paper's protocol).
    pub refuse: bool,
}

impl Check {
    /// What the train skill does: up to three trainings, then refuse.
    pub const DEFAULT: Check = Check {
        attempts: 3,
        refuse: true,
    };
    pub const OFF: Check = Check {
        attempts: 0,
        refuse: false,
    };
}

/// Attempt `k` trains with seed `seed + k * RETRY_SEED_STRIDE`: other draws than any seed a
/// user is likely to give, so that seed 0's second attempt is not seed 1's first.
pub const RETRY_SEED_STRIDE: u64 = 1_000_000;

/// What attempt `k` of `of` trains: seed `seed + k * RETRY_SEED_STRIDE`; where training draws
/// views from off to one side, the last of several attempts is the job's own seed from
/// straight above, so that those views never cost an operator a model the training from
/// above would have given (the report run's orange cross, seed 1: refused after three
/// trainings with them, where its first from above passed; docs/graspnet.md).
pub fn attempt(job: &Job, k: usize, of: usize) -> Job {
    if job.parallax && of > 1 && k == of - 1 {
        return Job {
            parallax: false,
            ..job.clone()
        };
    }
    Job {
        seed: job.seed + k as u64 * RETRY_SEED_STRIDE,
        ..job.clone()
    }
}

pub struct Written {
    pub outcome: Outcome,
    pub card: ModelCard,
}

/// Trains `target` by `job`, exports (checked against tract) and writes
/// `out/<object>.onnx` + `.yaml`. Nothing is written unless every step succeeded.
pub fn train_and_export(
    job: &Job,
    target: &Demo,
    others: &[Demo],
    output: Output,
    device: &Device,
    stop: &AtomicBool,
    observe: &mut dyn FnMut(JobProgress),
) -> anyhow::Result<Written> {
    let (outcome, check, job) = train_checked(job, target, others, output.check, device, stop, observe)?;
    let job = &job;
    let test_accuracy = output
        .test_accuracy
        .then(|| test_accuracy(&outcome, target, others, job.seed, device, false));

    let mut prints: Vec<String> = others.iter().map(Demo::fingerprint).collect();
    prints.sort();
    prints.insert(0, target.fingerprint());
    let mut metadata = geometry_metadata();
    let sym: Vec<String> = outcome.symmetry.angles.iter().map(|a| a.to_string()).collect();
    metadata.extend([
        ("object".to_string(), target.name().to_string()),
        ("recipe".into(), job.recipe.name().into()),
        ("seed".into(), job.seed.to_string()),
        ("iterations".into(), outcome.iterations.to_string()),
        ("symmetry_deg".into(), sym.join(",")),
        (
            "rotation_invariant".into(),
            outcome.symmetry.invariant.to_string(),
        ),
        ("data_fingerprint".into(), prints[0].clone()),
    ]);

    // The export is checked on a real crop and on the demonstration frame itself.
    let sampler = Sampler::new(
        &target.frame,
        vec![],
        outcome.symmetry.clone(),
        Scheme::Single,
        job.seed,
    );
    let (crop, _) = sampler.batch(Stream::Validation, 0, 1);
    let frame: Vec<f32> = target
        .frame
        .data
        .iter()
        .map(|v| (v - crate::model::PIXEL_MEAN) / crate::model::PIXEL_STD)
        .collect();
    assert_eq!(crop.len(), 3 * CROP * CROP);
    let (onnx, diff) = export_checked(
        &outcome.model,
        &metadata,
        &crop,
        &frame,
        (target.frame.height, target.frame.width),
    )?;

    let card = ModelCard {
        v: CARD_VERSION,
        object: target.name().to_string(),
        recipe: job.recipe.name().into(),
        seed: job.seed,
        parallax: job.parallax,
        iterations: outcome.iterations,
        batch: TrainOptions::paper().batch,
        wall_time_s: outcome.wall_s,
        validation_accuracy: outcome.validation_accuracy,
        test_accuracy,
        curve: outcome.curve.clone(),
        symmetry_deg: outcome.symmetry.angles.clone(),
        rotation_invariant: outcome.symmetry.invariant,
        hard_negatives: outcome.mined.clone(),
        meta_cached: outcome.meta_cached,
        check,
        data_fingerprint: prints,
        export_check_max_diff: diff,
        onnx: format!("{}.onnx", target.name()),
        graspnet_version: crate::VERSION.into(),
    };
    card::write(output.dir, &card, &onnx)?;
    Ok(Written { outcome, card })
}

/// Trains, checks, and trains again (`attempt`) while the check fails: the outcome to write,
/// its check and the job that trained it. Refuses, when told to, once every attempt has
/// failed.
fn train_checked(
    job: &Job,
    target: &Demo,
    others: &[Demo],
    check: Check,
    device: &Device,
    stop: &AtomicBool,
    observe: &mut dyn FnMut(JobProgress),
) -> anyhow::Result<(Outcome, Option<CheckRecord>, Job)> {
    if check.attempts == 0 {
        return Ok((
            recipe::run(job, target, others, device, stop, observe)?,
            None,
            job.clone(),
        ));
    }
    let mut attempts: Vec<Attempt> = Vec::new();
    let mut best: Option<(Outcome, Job, usize)> = None;
    for k in 0..check.attempts {
        let tried = attempt(job, k, check.attempts);
        let outcome = recipe::run(&tried, target, others, device, stop, observe)?;
        let verdict = match &outcome.checked {
            Some(passed) => passed.clone(),
            None => crate::verify::verify(&outcome.model.flat(), target, others, &outcome.symmetry),
        };
        let attempt = Attempt {
            seed: tried.seed,
            parallax: tried.parallax,
            passed: verdict.passed(),
            mistakes: verdict.mistakes,
            worst: verdict.worst_score(),
            summary: verdict.summary(target.name()),
        };
        observe(JobProgress::Checked {
            attempt: k + 1,
            seed: tried.seed,
            parallax: tried.parallax,
            passed: attempt.passed,
            mistakes: attempt.mistakes,
            worst: attempt.worst,
        });
        // The best so far: a pass, else the fewest wrong cells, then the lowest worst score.
        let rank = |a: &Attempt| (!a.passed, a.mistakes, a.worst);
        let better = attempts
            .iter()
            .all(|a| rank(&attempt).partial_cmp(&rank(a)) == Some(std::cmp::Ordering::Less));
        let passed = attempt.passed;
        attempts.push(attempt);
        if better {
            best = Some((outcome, tried, k));
        }
        if passed {
            break;
        }
    }
    let (outcome, tried, k) = best.expect("at least one attempt");
    let record = CheckRecord {
        passed: attempts.iter().any(|a| a.passed),
        attempts,
    };
    if !record.passed && check.refuse {
        let best = &record.attempts[k];
        anyhow::bail!(
            "{}: refused after {} trainings (seeds {}): none finds its target and nothing else on the cell's frames; the best {}. \
             Nothing was written, so no pick uses it. Teach the object again (a demonstration whose frame shows more of the table \
             around it helps), or check it with `graspnet verify`",
            target.name(),
            record.attempts.len(),
            seeds(&record.attempts),
            best.summary
        );
    }
    Ok((outcome, Some(record), tried))
}

/// The attempts' seeds for a message. Where the last attempt reuses the first's seed from
/// straight above, that is said, or the list reads as the same training twice.
fn seeds(attempts: &[Attempt]) -> String {
    let mixed = attempts.iter().any(|a| a.parallax != attempts[0].parallax);
    let seed = |a: &Attempt| match mixed && !a.parallax {
        true => format!("{} from straight above", a.seed),
        false => a.seed.to_string(),
    };
    attempts.iter().map(seed).collect::<Vec<_>>().join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::recipe::Recipe;

    #[test]
    fn the_last_attempt_is_from_straight_above_with_the_jobs_own_seed() {
        let job = Job {
            parallax: true,
            ..Job::new(Recipe::Multi, 7)
        };
        let tried: Vec<(u64, bool)> = (0..3)
            .map(|k| attempt(&job, k, 3))
            .map(|j| (j.seed, j.parallax))
            .collect();
        assert_eq!(tried, [(7, true), (1_000_007, true), (7, false)]);
        // One attempt only: it is the job as asked.
        assert!(attempt(&job, 0, 1).parallax);
        let above = Job::new(Recipe::Multi, 7);
        assert!(!above.parallax, "off by default");
        let tried: Vec<(u64, bool)> = (0..3)
            .map(|k| attempt(&above, k, 3))
            .map(|j| (j.seed, j.parallax))
            .collect();
        assert_eq!(tried, [(7, false), (1_000_007, false), (2_000_007, false)]);
    }

    #[test]
    fn a_refusal_says_which_attempt_was_from_straight_above() {
        let tried = |job: &Job| -> Vec<Attempt> {
            (0..3)
                .map(|k| attempt(job, k, 3))
                .map(|j| Attempt {
                    seed: j.seed,
                    parallax: j.parallax,
                    passed: false,
                    mistakes: 1,
                    worst: 0.9,
                    summary: String::new(),
                })
                .collect()
        };
        let parallax = Job {
            parallax: true,
            ..Job::new(Recipe::Multi, 7)
        };
        assert_eq!(seeds(&tried(&parallax)), "7, 1000007, 7 from straight above");
        // Every attempt from above: nothing to tell apart.
        assert_eq!(seeds(&tried(&Job::new(Recipe::Multi, 7))), "7, 1000007, 2000007");
    }
}
