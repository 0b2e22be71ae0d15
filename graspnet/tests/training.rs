//! Training on a demonstration rendered by the simulator: a short run generalises to the
//! paper's test set, random weights do not, the same seed gives the same weights, and a
//! diverging run stops with an error.

mod common;

use burn::prelude::*;
use graspnet::model::GraspNet;
use graspnet::recipe::{Job, Recipe, run};
use graspnet::sampler::{Sampler, Scheme, Stream};
use graspnet::symmetry::Symmetry;
use graspnet::train::{TrainError, TrainOptions, accuracy, train};

#[test]
fn a_short_run_reaches_095_test_accuracy_and_random_weights_do_not() {
    let (target, others) = common::split("red_cube");
    let device = Device::flex().autodiff();
    let mut job = Job::new(Recipe::Multi, 1);
    job.iterations = Some(300);
    let outcome = run(&job, &target, &others, &device, &common::no_stop(), &mut |_| {}).unwrap();
    let test = graspnet::pipeline::test_accuracy(&outcome, &target, &others, 1, &device, false);
    println!(
        "multi, 300 iterations: validation {:.3}, test {test:.4}, {:.0} s",
        outcome.validation_accuracy, outcome.wall_s
    );
    assert!(test >= 0.95, "test accuracy {test}");
    // The check training made at its end is the pipeline's (which takes it rather than
    // checking again): the same verdict as a fresh check of the model on the named frames.
    let fresh = graspnet::verify::verify(&outcome.model.flat(), &target, &others, &outcome.symmetry);
    println!("check kept from training: {}", outcome.checked.is_some());
    match &outcome.checked {
        Some(kept) => assert_eq!(kept, &fresh),
        None => assert!(!fresh.passed(), "it passes, but training kept no verdict"),
    }

    device.seed(99);
    let random = GraspNet::new(&device);
    let frames = others.iter().map(|d| &d.frame).collect();
    let sampler = Sampler::new(&target.frame, frames, outcome.symmetry.clone(), Scheme::Multi, 1);
    let chance = accuracy(&random, &sampler, Stream::Test, 2000, &device);
    println!("random weights: {chance:.3}");
    assert!((chance - 0.5).abs() < 0.1, "an untrained network scores {chance}");
}

#[test]
fn same_seed_same_weights() {
    let (target, others) = common::split("blue_cylinder");
    let device = Device::flex().autodiff();
    let mut job = Job::new(Recipe::Multi, 5);
    job.iterations = Some(6);
    let a = run(&job, &target, &others, &device, &common::no_stop(), &mut |_| {})
        .unwrap()
        .model
        .flat();
    let b = run(&job, &target, &others, &device, &common::no_stop(), &mut |_| {})
        .unwrap()
        .model
        .flat();
    job.seed = 6;
    let c = run(&job, &target, &others, &device, &common::no_stop(), &mut |_| {})
        .unwrap()
        .model
        .flat();
    assert!(a == b, "two runs with seed 5 differ");
    assert!(a != c, "seeds 5 and 6 gave the same weights");
}

#[test]
fn a_diverging_run_stops_with_an_error() {
    let (target, _) = common::split("purple_l");
    let device = Device::flex().autodiff();
    let s = Sampler::new(&target.frame, vec![], Symmetry::none(), Scheme::Single, 1);
    let opts = TrainOptions {
        iterations: 5,
        lr: f64::NAN,
        ..TrainOptions::paper()
    };
    let result = train(
        &device,
        GraspNet::new(&device),
        &s,
        &s,
        &opts,
        &common::no_stop(),
        &mut |_| {},
    );
    match result {
        Err(TrainError::Diverged { iteration, .. }) => assert!(iteration <= 2),
        other => panic!("expected divergence, got {:?}", other.map(|t| t.final_loss)),
    }
    let stop = std::sync::atomic::AtomicBool::new(true);
    let result = train(
        &device,
        GraspNet::new(&device),
        &s,
        &s,
        &TrainOptions::paper(),
        &stop,
        &mut |_| {},
    );
    assert!(matches!(result, Err(TrainError::Interrupted(0))));
}

#[test]
fn mining_hard_negatives_keeps_the_same_seed_giving_the_same_weights() {
    let (target, others) = common::split("orange_cross");
    let device = Device::flex().autodiff();
    let frames: Vec<_> = others.iter().map(|d| &d.frame).collect();
    let opts = TrainOptions {
        iterations: 7,
        mine_every: Some(3),
        ..TrainOptions::paper()
    };
    let weights = || {
        let s = Sampler::new(&target.frame, frames.clone(), Symmetry::none(), Scheme::Multi, 4);
        device.seed(4);
        let t = train(
            &device,
            GraspNet::new(&device),
            &s,
            &s,
            &opts,
            &common::no_stop(),
            &mut |_| {},
        )
        .unwrap();
        let at: Vec<_> = t.mined.iter().map(|m| m.iteration).collect();
        assert_eq!(at, [3, 6], "mined after every 3 iterations");
        (t.model.flat(), t.mined)
    };
    let (a, mined_a) = weights();
    let (b, mined_b) = weights();
    assert_eq!(mined_a, mined_b);
    assert!(a == b, "two runs with the same seed differ");
}
