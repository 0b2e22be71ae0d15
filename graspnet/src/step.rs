//! One training step's loss and gradients, with conv2..conv4 run by hand
//! ([`crate::hand_conv`]): burn-flex's backward pass through them is most of a step's time.
//! On another device (a GPU) the step is burn's own backward pass.
//!
//! The step cuts burn's graph twice. The first layer runs in burn, from the crops' patch
//! matrices; conv2..conv4 run by hand on its activations; conv4's output becomes a leaf, and
//! burn's backward pass from the loss gives the tail's gradients (pool, fc1, fc2) and conv4's
//! output gradient. From there the convolutions' gradients are taken by hand, layer by layer,
//! back to the first layer's activations; a second backward pass carries that gradient
//! through the first layer: the gradient of `sum(h1 * dh1)`, `dh1` held constant, is
//! exactly the first layer's share of the loss's gradient.

use crate::hand_conv::{self, Conv};
use crate::model::GraspNet;
use burn::nn::conv::Conv2d;
use burn::optim::GradientsParams;
use burn::prelude::*;

fn values<const D: usize>(t: Tensor<D>) -> Vec<f32> {
    t.into_data()
        .convert::<f32>()
        .try_into_vec::<f32>()
        .expect("f32 tensor data")
}

/// One middle layer as run forward: its shape, weights, input and output (before ReLU).
struct Ran<'a> {
    layer: &'a Conv2d,
    shape: Conv,
    w: Vec<f32>,
    x: Vec<f32>,
    y: Vec<f32>,
}

/// The loss (from the logits `[N, 1, 1, 1]` by `loss`) and every parameter's gradient, for
/// crops given as their patch matrices; the same gradients as burn's backward pass through
/// [`GraspNet::forward_patches`], in less time.
pub fn gradients(
    model: &GraspNet,
    patches: Tensor<3>,
    loss: impl FnOnce(Tensor<4>) -> Tensor<1>,
) -> (f32, GradientsParams) {
    let device = patches.device();
    if device != Device::flex() {
        // On a GPU the activations stay where they are: burn's own backward pass.
        let l = loss(model.forward_patches(patches));
        let value = l.clone().into_scalar::<f32>();
        return (value, GradientsParams::from_grads(l.backward(), model));
    }
    let inner = device.clone().without_autodiff();
    let h1 = model.first_layer(patches);
    let [n, c1, side1, _] = h1.dims();

    let mut ran: Vec<Ran> = Vec::with_capacity(3);
    let (mut x, mut c_in, mut side) = (values(h1.clone().detach()), c1, side1);
    for layer in model.middle() {
        let w = layer.weight.val();
        let shape = Conv {
            c_in,
            c_out: w.dims()[0],
            side,
            kernel: w.dims()[2],
            stride: layer.stride[0],
        };
        let w = values(w);
        let bias = values(layer.bias.as_ref().expect("every layer has a bias").val());
        let y = hand_conv::forward(&shape, n, &x, &w, &bias);
        let next = y.iter().map(|v| v.max(0.0)).collect();
        (c_in, side) = (shape.c_out, shape.side_out());
        ran.push(Ran {
            layer,
            shape,
            w,
            x,
            y,
        });
        x = next;
    }
    let last = ran.last().expect("three middle layers");
    let y4 = Tensor::<4>::from_data(TensorData::new(last.y.clone(), [n, c_in, side, side]), &device)
        .require_grad();
    let l = loss(model.after_conv4(y4.clone()));
    let value = l.clone().into_scalar::<f32>();
    let mut grads = l.backward();
    let mut params = GradientsParams::from_module(&mut grads, model);

    // dy: the gradient at the current layer's output, before its ReLU.
    let mut dy = values(y4.grad(&grads).expect("conv4's output is a leaf of the loss"));
    for (i, r) in ran.iter().enumerate().rev() {
        let (dx, dw) = hand_conv::backward(&r.shape, n, &r.x, &r.w, &dy);
        let o = r.shape.side_out();
        let mut db = vec![0f32; r.shape.c_out];
        for (c, plane) in dy.chunks_exact(o * o).enumerate() {
            db[c % r.shape.c_out] += plane.iter().sum::<f32>();
        }
        let dims = r.layer.weight.dims();
        params.register(
            r.layer.weight.id,
            Tensor::<4>::from_data(TensorData::new(dw, dims), &inner),
        );
        let bias = r.layer.bias.as_ref().expect("every layer has a bias");
        params.register(
            bias.id,
            Tensor::<1>::from_data(TensorData::new(db, [r.shape.c_out]), &inner),
        );
        dy = match i {
            // Through the ReLU after the layer before: its output's sign.
            0 => dx,
            _ => dx
                .iter()
                .zip(&ran[i - 1].y)
                .map(|(g, y)| if *y > 0.0 { *g } else { 0.0 })
                .collect(),
        };
    }

    let dh1 = Tensor::<4>::from_data(TensorData::new(dy, [n, c1, side1, side1]), &device);
    let mut first = (h1 * dh1).sum().backward();
    let first = GradientsParams::from_module(&mut first, model);
    let conv1 = &model.conv1;
    let b1 = conv1.bias.as_ref().expect("every layer has a bias");
    params.register(
        conv1.weight.id,
        first.get::<4>(conv1.weight.id).expect("conv1's weight gradient"),
    );
    params.register(b1.id, first.get::<1>(b1.id).expect("conv1's bias gradient"));
    (value, params)
}
