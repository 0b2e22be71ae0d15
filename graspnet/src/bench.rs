//! The training step alone, timed the way graspnet/benches/torch_graspnet.py times PyTorch's:
//! the same network, batch, loss and optimiser on a fixed random batch.

use crate::model::{CROP, GraspNet};
use crate::train::tensors;
use burn::nn::loss::BinaryCrossEntropyLossConfig;
use burn::optim::{AdamConfig, GradientsParams};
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
    let bce = BinaryCrossEntropyLossConfig::new().with_logits(true).init(device);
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
        let (x, y) = tensors(device, inputs.clone(), &labels);
        let loss = bce.forward(model.forward(x).reshape([batch, 1]), y);
        let grads = GradientsParams::from_grads(loss.backward(), &model);
        model = optim.step(1e-3, model, grads);
        let _ = loss.into_scalar::<f32>();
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
