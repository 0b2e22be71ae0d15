//! One training step's loss and gradients, for burn's optimiser.
//!
//! On the CPU (burn-flex) the network runs by hand, one crop at a time ([`crate::hand_net`]):
//! burn-flex's backward pass through the convolutions was most of a step's time
//! (docs/benchmarks.md). On another device (a GPU) the step is burn's own backward pass.

use crate::hand_net;
use crate::model::{CROP, GraspNet};
use burn::optim::GradientsParams;
use burn::prelude::*;

/// The loss and every parameter's gradient for `crops` (`[n, 3, CROP, CROP]`, normalised), for
/// a loss that is a sum over the crops: `loss(i, logit)` gives crop `i`'s share and its
/// derivative in the logit ([`hand_net::bce`]).
pub fn gradients(
    model: &GraspNet,
    crops: &[f32],
    loss: impl Fn(usize, f32) -> (f32, f32) + Sync,
) -> (f32, GradientsParams) {
    let device = model.device();
    if device != Device::flex() {
        return by_burn(model, crops, loss);
    }
    let (value, flat) = hand_net::gradients(&model.flat(), crops, loss);
    let inner = device.without_autodiff();
    let mut params = GradientsParams::new();
    let mut rest = flat.as_slice();
    let mut take = |n: usize| {
        let (piece, tail) = rest.split_at(n);
        rest = tail;
        piece.to_vec()
    };
    for layer in model.convolutions() {
        let dims = layer.weight.dims();
        let w = take(dims.iter().product());
        params.register(
            layer.weight.id,
            Tensor::<4>::from_data(TensorData::new(w, dims), &inner),
        );
        let bias = layer.bias.as_ref().expect("every layer has a bias");
        let b = take(dims[0]);
        params.register(
            bias.id,
            Tensor::<1>::from_data(TensorData::new(b, [dims[0]]), &inner),
        );
    }
    (value, params)
}

/// The same by burn's backward pass, on any device (the step on a GPU), from the logits'
/// derivatives: `sum(logits * dz)`, `dz` held constant, has the loss's gradient.
pub fn by_burn(
    model: &GraspNet,
    crops: &[f32],
    loss: impl Fn(usize, f32) -> (f32, f32),
) -> (f32, GradientsParams) {
    let device = &model.device();
    let n = crops.len() / (3 * CROP * CROP);
    let x = Tensor::<4>::from_data(TensorData::new(crops.to_vec(), [n, 3, CROP, CROP]), device);
    let logits = model.forward(x).reshape([n]);
    let (mut value, mut dz) = (0.0, Vec::with_capacity(n));
    for (i, z) in crate::model::to_vec(logits.clone()).into_iter().enumerate() {
        let (l, d) = loss(i, z);
        value += l;
        dz.push(d);
    }
    let dz = Tensor::<1>::from_data(TensorData::new(dz, [n]), device);
    let grads = (logits * dz).sum().backward();
    (value, GradientsParams::from_grads(grads, model))
}
