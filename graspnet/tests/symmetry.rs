//! Symmetry-aware labels help a symmetric block. The red cube looks the same every 90 degrees;
//! the paper's labels call its quarter-turned views negatives, which the network can only learn
//! from the shadow and the table's grain, not from the cube. Trained the same way otherwise,
//! the symmetry-aware network is right on views the naive one rejects, and no worse elsewhere.

mod common;

use burn::prelude::*;
use graspnet::model::CROP;
use graspnet::recipe::{Job, Recipe, run};
use graspnet::sampler::{Kind, Sampler, Scheme, Stream};
use graspnet::symmetry::Symmetry;
use graspnet::train::{accuracy, probabilities};

/// How many of `n` quarter-turned views of the demonstration (turned about the cube, within
/// 3 degrees of 90, 180 or 270) the network takes for the grasp.
fn accepts_quarter_turns(
    model: &graspnet::model::GraspNet,
    target: &graspnet::demo::Demo,
    sym: &Symmetry,
    device: &Device,
) -> f64 {
    let turned = Symmetry {
        angles: sym.angles[1..].to_vec(),
        ..sym.clone()
    };
    let s = Sampler::new(&target.frame, vec![], turned, Scheme::Single, 5);
    let specs: Vec<_> = (0..400u64).map(|i| s.spec(Stream::Test, 2 * i)).collect();
    assert!(
        specs
            .iter()
            .all(|p| p.kind == Kind::Positive && p.angle.abs() > 80.0)
    );
    let mut inputs = vec![0.0; specs.len() * 3 * CROP * CROP];
    for (spec, out) in specs.iter().zip(inputs.chunks_mut(3 * CROP * CROP)) {
        s.render(spec, out);
    }
    let p = probabilities(model, inputs, device);
    p.iter().filter(|v| **v > 0.5).count() as f64 / p.len() as f64
}

#[test]
fn symmetry_aware_labels_help_the_cube() {
    let (target, others) = common::split("red_cube");
    let device = Device::flex().autodiff();
    let mut outcomes = Vec::new();
    for aware in [true, false] {
        let mut job = Job::new(Recipe::Multi, 21);
        job.symmetry_aware = aware;
        outcomes.push(run(&job, &target, &others, &device, &common::no_stop(), &mut |_| {}).unwrap());
    }
    let (aware, naive) = (&outcomes[0], &outcomes[1]);
    assert_eq!(aware.symmetry.angles.len(), 4);
    let a_turned = accepts_quarter_turns(&aware.model, &target, &aware.symmetry, &device);
    let n_turned = accepts_quarter_turns(&naive.model, &target, &aware.symmetry, &device);

    // On what both labellings agree on (the paper's positives and every negative):
    let frames: Vec<_> = others.iter().map(|d| &d.frame).collect();
    let plain = Sampler::new(&target.frame, frames, Symmetry::none(), Scheme::Multi, 77);
    let a_plain = accuracy(&aware.model, &plain, Stream::Test, 2000, &device);
    let n_plain = accuracy(&naive.model, &plain, Stream::Test, 2000, &device);
    println!("quarter-turned views taken for the grasp: aware {a_turned:.3}, naive {n_turned:.3}");
    println!("paper's test set: aware {a_plain:.3}, naive {n_plain:.3}");
    assert!(
        a_turned > 0.95,
        "the aware network should take the cube's quarter turns: {a_turned}"
    );
    // "Helps": at most half the naive network's errors on those views. (With the paper's exact
    // centre crops the naive network rejected most of them; with positives shifted by a few
    // pixels it leans less on the shadow and grain, and errs on ~5%.)
    assert!(
        1.0 - a_turned < 0.5 * (1.0 - n_turned),
        "aware {a_turned} vs naive {n_turned}"
    );
    assert!(
        a_plain > n_plain - 0.03,
        "the aware network got worse on the paper's labels: {a_plain} vs {n_plain}"
    );
}
