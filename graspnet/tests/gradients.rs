//! The training step's gradients (graspnet::step: on the CPU the network by hand, one crop at a
//! time) agree with finite differences of the network as burn runs and exports it, and with
//! burn's own backward pass. For the finite differences the loss is linear in the logits (sum of
//! logit times +-1), so the gradients are large enough for f32 central differences to resolve;
//! against burn's backward pass it is the training loss, BCE with logits.

mod common;

use burn::prelude::*;
use graspnet::model::CROP;
use graspnet::model::GraspNet;
use graspnet::sampler::{Sampler, Scheme, Stream};
use graspnet::symmetry::Symmetry;

fn signs(labels: &[f32]) -> Vec<f32> {
    labels.iter().map(|l| 2.0 * l - 1.0).collect()
}

#[test]
fn gradients_match_finite_differences() {
    let (target, _) = common::split("orange_cross");
    let s = Sampler::new(&target.frame, vec![], Symmetry::none(), Scheme::Single, 5);
    let (crops, labels) = s.batch(Stream::Train, 0, 2); // one positive, one negative
    let device = Device::flex().autodiff();
    device.seed(11);
    let model = GraspNet::new(&device);
    let sign = signs(&labels);
    let (_, grads) = graspnet::step::gradients(&model, &crops, |i, z| (z * sign[i], sign[i]));
    let bias = |c: &burn::nn::conv::Conv2d| c.bias.as_ref().unwrap().id;
    let analytic: Vec<f32> = [
        grads.get::<4>(model.conv1.weight.id).unwrap().into_data(),
        grads.get::<4>(model.conv2.weight.id).unwrap().into_data(),
        grads.get::<1>(bias(&model.conv2)).unwrap().into_data(),
        grads.get::<4>(model.conv3.weight.id).unwrap().into_data(),
        grads.get::<4>(model.conv4.weight.id).unwrap().into_data(),
        grads.get::<1>(bias(&model.fc1)).unwrap().into_data(),
        grads.get::<4>(model.fc2.weight.id).unwrap().into_data(),
    ]
    .into_iter()
    .flat_map(|d| d.convert::<f32>().try_to_vec::<f32>().unwrap())
    .collect();

    // The same entries, numerically: central differences in the flat parameter vector, whose
    // layout is conv1.w, conv1.b, conv2.w, ..., fc2.w, fc2.b.
    let plain = Device::flex();
    let flat = model.valid().flat();
    let yp = Tensor::<2>::from_data(TensorData::new(sign.clone(), [2, 1]), &plain);
    let xp = Tensor::<4>::from_data(TensorData::new(crops, [2, 3, CROP, CROP]), &plain);
    let base = GraspNet::new(&plain);
    let f = |p: &[f32]| {
        let logits = base.clone().with_flat(p).forward(xp.clone()).reshape([2, 1]);
        (logits * yp.clone()).sum().into_scalar::<f32>() as f64
    };
    let offsets = {
        let sizes = [600, 8, 1600, 8, 3200, 16, 6400, 16, 256, 16, 16, 1];
        let start = |k: usize| sizes[..k].iter().sum::<usize>();
        [
            (start(0), 600),
            (start(2), 1600),
            (start(3), 8),
            (start(4), 3200),
            (start(6), 6400),
            (start(9), 16),
            (start(10), 16),
        ]
    };
    let mut k = 0;
    let mut worst = 0.0f64;
    let mut checked = 0;
    for (start, len) in offsets {
        for j in (0..len).step_by((len / 7).max(1)) {
            let g = analytic[k + j] as f64;
            let eps = 1e-3;
            let (mut up, mut down) = (flat.clone(), flat.clone());
            up[start + j] += eps;
            down[start + j] -= eps;
            let numeric = (f(&up) - f(&down)) / (2.0 * eps as f64);
            let err = (g - numeric).abs() / (g.abs().max(numeric.abs()).max(1e-2));
            worst = worst.max(err);
            checked += 1;
            assert!(
                err < 0.05,
                "parameter {}: analytic {g:.6}, numeric {numeric:.6}",
                start + j
            );
        }
        k += len;
    }
    println!("{checked} gradient entries, worst relative error {worst:.4}");
}

#[test]
fn the_step_gives_the_gradients_of_burns_backward_pass() {
    let (target, others) = common::split("red_cube");
    let others: Vec<_> = others.iter().map(|d| &d.frame).collect();
    let s = Sampler::new(&target.frame, others, Symmetry::none(), Scheme::Multi, 3);
    let (crops, labels) = s.batch(Stream::Train, 0, 16);
    let device = Device::flex().autodiff();
    device.seed(5);
    let model = GraspNet::new(&device);
    let bce = burn::nn::loss::BinaryCrossEntropyLossConfig::new()
        .with_logits(true)
        .init(&device);
    let (value, ours) = graspnet::step::gradients(&model, &crops, graspnet::hand_net::bce(&labels));
    let x = Tensor::<4>::from_data(TensorData::new(crops.clone(), [16, 3, CROP, CROP]), &device);
    let y: Vec<i64> = labels.iter().map(|&l| l as i64).collect();
    let y = Tensor::<2, Int>::from_data(TensorData::new(y, [16, 1]), &device);
    let loss = bce.forward(model.forward(x).reshape([16, 1]), y);
    assert!((value - loss.clone().into_scalar::<f32>()).abs() < 1e-5);
    let burns = burn::optim::GradientsParams::from_grads(loss.backward(), &model);
    // The GPU's path, run here on the CPU: burn's backward pass from the step's own loss.
    let (gpu_value, gpu) = graspnet::step::by_burn(&model, &crops, graspnet::hand_net::bce(&labels));
    assert!((value - gpu_value).abs() < 1e-5);
    assert_eq!(ours.len(), burns.len(), "a gradient for every parameter");
    assert_eq!(
        gpu.len(),
        burns.len(),
        "a gradient for every parameter on the GPU's path"
    );
    let flat = |d: TensorData| d.convert::<f32>().try_to_vec::<f32>().unwrap();
    for p in [
        &model.conv1,
        &model.conv2,
        &model.conv3,
        &model.conv4,
        &model.fc1,
        &model.fc2,
    ] {
        let b = p.bias.as_ref().unwrap().id;
        let weight = |g: &burn::optim::GradientsParams| flat(g.get::<4>(p.weight.id).unwrap().into_data());
        let bias = |g: &burn::optim::GradientsParams| flat(g.get::<1>(b).unwrap().into_data());
        for (got, want) in [
            (weight(&ours), weight(&burns)),
            (bias(&ours), bias(&burns)),
            (weight(&gpu), weight(&burns)),
            (bias(&gpu), bias(&burns)),
        ] {
            let scale = want.iter().fold(0f32, |m, v| m.max(v.abs())).max(1e-6);
            let worst = got
                .iter()
                .zip(&want)
                .map(|(a, b)| (a - b).abs())
                .fold(0f32, f32::max);
            assert!(worst <= 1e-3 * scale, "off by {worst} (largest {scale})");
        }
    }
}
