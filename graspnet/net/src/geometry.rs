//! GraspNet's geometry: the sizes a crop, a map cell and a pixel have, shared by the trainer,
//! the ONNX file's metadata and every runtime that reads the maps. The network itself is
//! graspnet's `model` (burn) and [`crate::hand_net`] (by hand); the numbers below are theirs.

/// Side of a training crop.
pub const CROP: usize = 128;
/// The crop pixel the receptive field of the 1x1 output is centred on.
pub const CROP_CENTRE: f32 = 62.0;
/// Map cell j is centred on input pixel `STRIDE * j + OFFSET`.
pub const STRIDE: usize = 16;
pub const OFFSET: f32 = 62.0;
pub const RECEPTIVE_FIELD: usize = 125;
/// Network input = (rgb / 255 - MEAN) / STD, per channel.
pub const PIXEL_MEAN: f32 = 0.5;
pub const PIXEL_STD: f32 = 0.25;

/// Side of the activation map for an input side of `n` pixels (0 when too small).
pub fn map_size(n: usize) -> usize {
    let mut s = n;
    for _ in 0..4 {
        if s < 5 {
            return 0;
        }
        s = (s - 5) / 2 + 1;
    }
    s.saturating_sub(4)
}

/// Each layer's weight and bias names, in graspnet's `GraspNet::flat` order, the ONNX initializers' and [`crate::hand_net::SIZES`]'.
pub const PARAM_NAMES: [(&str, &str); 6] = [
    ("conv1.weight", "conv1.bias"),
    ("conv2.weight", "conv2.bias"),
    ("conv3.weight", "conv3.bias"),
    ("conv4.weight", "conv4.bias"),
    ("fc1.weight", "fc1.bias"),
    ("fc2.weight", "fc2.bias"),
];
