//! The training step alone, timed the way graspnet/benches/torch_graspnet.py times PyTorch's:
//! the same network, batch, loss and optimiser on a fixed random batch; and what else a
//! training iteration costs.

use crate::demo::Demo;
use crate::frame::Frame;
use crate::model::{CROP, GraspNet};
use crate::sampler::{Sampler, Scheme, Stream};
use crate::symmetry::Symmetry;
use burn::optim::AdamConfig;
use burn::prelude::*;
use std::time::Instant;

pub struct StepTiming {
    pub median_ms: f64,
    pub total_s: f64,
}

pub fn training_steps(device: &Device, steps: usize, batch: usize, warmup: usize) -> StepTiming {
    device.seed(0);
    let mut model = GraspNet::new(device);
    let mut optim = AdamConfig::new().with_epsilon(1e-8).init();
    let inputs: Vec<f32> = (0..batch * 3 * CROP * CROP)
        .map(|i| ((i * 7919) % 4000) as f32 / 1000.0 - 2.0)
        .collect();
    let labels: Vec<f32> = (0..batch).map(|i| (i % 2) as f32).collect();
    let mut times = Vec::with_capacity(steps);
    let mut start = Instant::now();
    for i in 0..warmup + steps {
        if i == warmup {
            start = Instant::now();
        }
        let t = Instant::now();
        let (_, grads) = crate::step::gradients(&model, &inputs, crate::hand_net::bce(&labels));
        model = optim.step(1e-3, model, grads);
        if i >= warmup {
            times.push(t.elapsed().as_secs_f64() * 1e3);
        }
    }
    let total_s = start.elapsed().as_secs_f64();
    times.sort_by(f64::total_cmp);
    StepTiming {
        median_ms: times[times.len() / 2],
        total_s,
    }
}

/// What a training iteration costs besides its step, on a real demonstration: drawing a batch
/// of crops (the multi scheme, on the sample thread) as training draws them, and seen from off
/// to one side too (`train --parallax`, crate::parallax); one mining of hard negatives (three
/// per 512 iterations). Median milliseconds.
#[derive(Debug, Clone, serde::Serialize)]
pub struct IterationParts {
    pub sample_ms: f64,
    pub sample_parallax_ms: f64,
    pub mining_ms: f64,
}

pub fn iteration_parts(target: &Demo, others: &[Demo], batch: usize, device: &Device) -> IterationParts {
    let frames: Vec<&Frame> = others.iter().map(|d| &d.frame).collect();
    let new = || Sampler::new(&target.frame, frames.clone(), Symmetry::none(), Scheme::Multi, 0);
    let sampler = new().with_table_elsewhere();
    let mut draw = 0;
    let mut time = |sampler: &Sampler| {
        median_ms(10, || {
            draw += 1;
            sampler.batch(Stream::Train, draw * batch as u64, batch);
        })
    };
    let sample_ms = time(&sampler);
    let sample_parallax_ms = time(&new().with_table_elsewhere().with_parallax());
    device.seed(0);
    let model = GraspNet::new(device);
    let mining_ms = median_ms(3, || {
        crate::hard::mine(&model, &sampler, device);
    });
    IterationParts {
        sample_ms,
        sample_parallax_ms,
        mining_ms,
    }
}

/// Median of `runs` timed runs after one untimed.
fn median_ms(runs: usize, mut f: impl FnMut()) -> f64 {
    f();
    let mut times: Vec<f64> = (0..runs)
        .map(|_| {
            let t = Instant::now();
            f();
            t.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    times.sort_by(f64::total_cmp);
    times[runs / 2]
}
