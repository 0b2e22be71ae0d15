//! Demonstrations in, a checked ONNX model and its card out: what the train skill and
//! `graspnet train` do.

use crate::card::{self, CARD_VERSION, ModelCard};
use crate::demo::Demo;
use crate::export::{export_checked, geometry_metadata};
use crate::model::CROP;
use crate::recipe::{self, Job, JobProgress, Outcome};
use crate::sampler::{Sampler, Scheme, Stream};
use crate::train::{TrainOptions, accuracy};
use burn::prelude::Device;
use std::path::Path;
use std::sync::atomic::AtomicBool;

/// Test accuracy per the paper's protocol: 5,000 positives + 5,000 negatives, multi scheme.
pub fn test_accuracy(outcome: &Outcome, target: &Demo, others: &[Demo], seed: u64, device: &Device) -> f64 {
    let frames = others.iter().map(|d| &d.frame).collect();
    let test = Sampler::new(
        &target.frame,
        frames,
        outcome.symmetry.clone(),
        Scheme::Multi,
        seed,
    );
    accuracy(&outcome.model, &test, Stream::Test, 10_000, device)
}

/// Where a trained model goes, and whether to measure its test accuracy on the way.
#[derive(Debug, Clone, Copy)]
pub struct Output<'a> {
    pub dir: &'a Path,
    /// The paper's 10,000-sample test accuracy, on the model card (a few seconds).
    pub test_accuracy: bool,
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
    let outcome = recipe::run(job, target, others, device, stop, observe)?;
    let test_accuracy = output
        .test_accuracy
        .then(|| test_accuracy(&outcome, target, others, job.seed, device));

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
    debug_assert_eq!(crop.len(), 3 * CROP * CROP);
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
        data_fingerprint: prints,
        export_check_max_diff: diff,
        onnx: format!("{}.onnx", target.name()),
        graspnet_version: crate::VERSION.into(),
    };
    card::write(output.dir, &card, &onnx)?;
    Ok(Written { outcome, card })
}
