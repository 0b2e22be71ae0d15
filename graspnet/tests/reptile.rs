//! Reptile: after meta-training on the other demonstrations, fine-tuning on a held-out one
//! comes near the accuracy of training from scratch in fewer iterations.

mod common;

use burn::prelude::*;
use graspnet::model::GraspNet;
use graspnet::reptile::{ReptileOptions, meta_train};
use graspnet::sampler::{Sampler, Scheme};
use graspnet::train::{CurvePoint, TrainOptions, train};

/// First iteration at which validation accuracy reached `level`.
fn reaches(curve: &[CurvePoint], level: f64) -> Option<usize> {
    curve.iter().find(|c| c.accuracy >= level).map(|c| c.iteration)
}

#[test]
fn meta_learned_weights_fine_tune_faster_than_scratch() {
    let (target, others) = common::split("blue_hexagon");
    let device = Device::flex().autodiff();
    // A shorter meta-training than the paper's 250 outer iterations keeps the test quick.
    let meta = ReptileOptions {
        outer_iterations: 60,
        ..ReptileOptions::paper()
    };
    let t0 = std::time::Instant::now();
    let phi = meta_train(&others, &meta, 3, &device, &common::no_stop(), &mut |_| {}).unwrap();
    println!(
        "meta-training, {} outer iterations: {:.0} s",
        meta.outer_iterations,
        t0.elapsed().as_secs_f64()
    );

    let sym = graspnet::recipe::symmetry_of(&target, true);
    let frames: Vec<_> = others.iter().map(|d| &d.frame).collect();
    let sampler = Sampler::new(&target.frame, frames.clone(), sym.clone(), Scheme::Multi, 3);
    let validation = Sampler::new(&target.frame, frames, sym, Scheme::Multi, 3);
    let opts = TrainOptions {
        iterations: 160,
        validate_every: 10,
        ..TrainOptions::paper()
    };
    device.seed(3);
    let scratch = train(
        &device,
        GraspNet::new(&device),
        &sampler,
        &validation,
        &opts,
        &common::no_stop(),
        &mut |_| {},
    )
    .unwrap();
    let init = GraspNet::new(&device).with_flat(&phi);
    let tuned = train(
        &device,
        init,
        &sampler,
        &validation,
        &opts,
        &common::no_stop(),
        &mut |_| {},
    )
    .unwrap();
    // Near the plateau rather than on it: both curves wander by a few points there, so "first
    // to reach the final accuracy" is decided by noise.
    let level = 0.95 * scratch.curve.last().unwrap().accuracy;
    let (s, t) = (
        reaches(&scratch.curve, level).unwrap(),
        reaches(&tuned.curve, level),
    );
    println!(
        "scratch: {:?}",
        scratch.curve.iter().map(|c| c.accuracy).collect::<Vec<_>>()
    );
    println!(
        "reptile: {:?}",
        tuned.curve.iter().map(|c| c.accuracy).collect::<Vec<_>>()
    );
    println!("accuracy {level:.3}: from scratch after {s} iterations, from meta-learned weights after {t:?}");
    let t = t.expect("fine-tuning never reached the scratch accuracy");
    assert!(t < s, "fine-tuning took {t} iterations, scratch {s}");
}
