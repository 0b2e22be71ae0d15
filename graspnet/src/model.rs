//! GraspNet, exactly as the paper draws it: four 5x5 stride-2 convolutions (8, 8, 16, 16
//! filters) with ReLU, average pooling with a fixed 5x5 kernel, and two fully connected layers
//! as 1x1 convolutions (16 hidden units with ReLU, then one output). The sigmoid is left to the
//! loss (BCE with logits, numerically stable) and to the exported graph.
//!
//! The convolutions are "valid" (no padding; the paper does not say): no zero padding shows up
//! as a fake edge in a full-frame map. A 128x128 crop then maps 128 -> 62 -> 29 -> 13 -> 5 and
//! the pool to 1x1; a 640x480 frame to a 33x23 activation map. Every output cell sees a
//! 125x125 receptive field; cell (i, j) is centred on input pixel (16 j + 62, 16 i + 62).

use burn::nn::conv::{Conv2d, Conv2dConfig};
use burn::nn::pool::{AvgPool2d, AvgPool2dConfig};
use burn::prelude::*;
use burn::tensor::activation::relu;

pub use graspnet_net::geometry::*;

#[derive(Module, Debug)]
pub struct GraspNet {
    pub conv1: Conv2d,
    pub conv2: Conv2d,
    pub conv3: Conv2d,
    pub conv4: Conv2d,
    pub pool: AvgPool2d,
    pub fc1: Conv2d,
    pub fc2: Conv2d,
}

/// One parameter tensor: its name, shape and values (row-major, as ONNX stores them).
#[derive(Debug, Clone, PartialEq)]
pub struct NamedParam {
    pub name: &'static str,
    pub shape: Vec<usize>,
    pub values: Vec<f32>,
}

impl GraspNet {
    /// A freshly initialised network (burn's default Kaiming-uniform init; seed the device for
    /// reproducible weights).
    pub fn new(device: &Device) -> Self {
        let conv = |i, o| Conv2dConfig::new([i, o], [5, 5]).with_stride([2, 2]).init(device);
        Self {
            conv1: conv(3, 8),
            conv2: conv(8, 8),
            conv3: conv(8, 16),
            conv4: conv(16, 16),
            pool: AvgPool2dConfig::new([5, 5]).with_strides([1, 1]).init(),
            fc1: Conv2dConfig::new([16, 16], [1, 1]).init(device),
            fc2: Conv2dConfig::new([16, 1], [1, 1]).init(device),
        }
    }

    /// Logits: `[N, 1, map_h, map_w]` for normalised input `[N, 3, H, W]`.
    pub fn forward(&self, x: Tensor<4>) -> Tensor<4> {
        let x = relu(self.conv1.forward(x));
        let x = relu(self.conv2.forward(x));
        let x = relu(self.conv3.forward(x));
        let x = self.pool.forward(relu(self.conv4.forward(x)));
        let x = relu(self.fc1.forward(x));
        self.fc2.forward(x)
    }

    pub fn device(&self) -> Device {
        self.conv1.weight.val().device()
    }

    /// Every layer with parameters, in [`Self::flat`]'s order.
    pub fn convolutions(&self) -> [&Conv2d; 6] {
        self.layers().map(|(_, c)| c)
    }

    fn layers(&self) -> [(&'static str, &Conv2d); 6] {
        [
            ("conv1", &self.conv1),
            ("conv2", &self.conv2),
            ("conv3", &self.conv3),
            ("conv4", &self.conv4),
            ("fc1", &self.fc1),
            ("fc2", &self.fc2),
        ]
    }

    /// Every weight and bias, in layer order.
    pub fn params(&self) -> Vec<NamedParam> {
        let mut out = Vec::new();
        for ((_, layer), (wn, bn)) in self.layers().into_iter().zip(PARAM_NAMES) {
            let w = layer.weight.val();
            out.push(NamedParam {
                name: wn,
                shape: w.dims().to_vec(),
                values: to_vec(w),
            });
            let b = layer.bias.as_ref().expect("every layer has a bias").val();
            out.push(NamedParam {
                name: bn,
                shape: b.dims().to_vec(),
                values: to_vec(b),
            });
        }
        out
    }

    /// All parameters as one flat vector (for Reptile's arithmetic and for caches).
    pub fn flat(&self) -> Vec<f32> {
        self.params().into_iter().flat_map(|p| p.values).collect()
    }

    /// Replaces every parameter's values, keeping each parameter's identity (so an optimiser's
    /// state carries over).
    pub fn with_flat(self, flat: &[f32]) -> Self {
        let mut at = 0;
        let mut take = |n: usize| {
            let s = flat[at..at + n].to_vec();
            at += n;
            s
        };
        let mut set = |layer: Conv2d| -> Conv2d {
            let shape = layer.weight.val().dims();
            let n: usize = shape.iter().product();
            let w = take(n);
            let weight = layer.weight.map(|t| {
                let grad = t.is_require_grad();
                Tensor::<4>::from_data(TensorData::new(w, shape), &t.device()).set_require_grad(grad)
            });
            let bias = layer.bias.map(|b| {
                let nb = b.val().dims()[0];
                let v = take(nb);
                b.map(|t| {
                    let grad = t.is_require_grad();
                    Tensor::<1>::from_data(TensorData::new(v, [nb]), &t.device()).set_require_grad(grad)
                })
            });
            Conv2d {
                weight,
                bias,
                ..layer
            }
        };
        let conv1 = set(self.conv1);
        let conv2 = set(self.conv2);
        let conv3 = set(self.conv3);
        let conv4 = set(self.conv4);
        let fc1 = set(self.fc1);
        let fc2 = set(self.fc2);
        assert_eq!(at, flat.len(), "parameter vector of the wrong length");
        Self {
            conv1,
            conv2,
            conv3,
            conv4,
            pool: self.pool,
            fc1,
            fc2,
        }
    }

    pub fn param_count(&self) -> usize {
        self.params().iter().map(|p| p.values.len()).sum()
    }
}

pub fn to_vec<const D: usize>(t: Tensor<D>) -> Vec<f32> {
    t.into_data()
        .convert::<f32>()
        .try_into_vec::<f32>()
        .expect("f32 tensor data")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn map_geometry() {
        assert_eq!(map_size(CROP), 1);
        assert_eq!(map_size(640), 33);
        assert_eq!(map_size(480), 23);
        // the last map cell's receptive field ends inside the frame
        assert!(STRIDE * (map_size(640) - 1) + RECEPTIVE_FIELD <= 640);
        assert_eq!(OFFSET as usize * 2 + 1, RECEPTIVE_FIELD);
    }

    #[test]
    fn a_crop_gives_one_value_a_frame_gives_a_map() {
        let d = Device::flex();
        let net = GraspNet::new(&d);
        assert_eq!(net.param_count(), 608 + 1608 + 3216 + 6416 + 272 + 17);
        let out = net.forward(Tensor::zeros([2, 3, CROP, CROP], &d));
        assert_eq!(out.dims(), [2, 1, 1, 1]);
        let out = net.forward(Tensor::zeros([1, 3, 480, 640], &d));
        assert_eq!(out.dims(), [1, 1, 23, 33]);
    }

    #[test]
    fn the_network_by_hand_is_burns() {
        let d = Device::flex();
        d.seed(3);
        let net = GraspNet::new(&d);
        let crops: Vec<f32> = (0..3 * 3 * CROP * CROP)
            .map(|i| ((i * 7919) % 4001) as f32 / 1000.0 - 2.0)
            .collect();
        let x = Tensor::<4>::from_data(TensorData::new(crops.clone(), [3, 3, CROP, CROP]), &d);
        let by_burn = to_vec(net.forward(x));
        let by_hand = crate::hand_net::logits(&net.flat(), &crops);
        assert_eq!(by_hand.len(), 3);
        for (a, b) in by_burn.iter().zip(&by_hand) {
            assert!((a - b).abs() < 1e-4, "burn {a}, by hand {b}");
        }
    }

    #[test]
    fn the_frame_map_by_hand_is_burns() {
        let d = Device::flex();
        d.seed(4);
        let net = GraspNet::new(&d);
        let (h, w) = (170, 203);
        let frame: Vec<f32> = (0..3 * h * w)
            .map(|i| ((i * 7919) % 4001) as f32 / 1000.0 - 2.0)
            .collect();
        let x = Tensor::<4>::from_data(TensorData::new(frame.clone(), [1, 3, h, w]), &d);
        let by_burn = to_vec(net.forward(x));
        let (mh, mw, by_hand) = crate::hand_net::map(&net.flat(), &frame, h, w, 1);
        assert_eq!((mh, mw), (map_size(h), map_size(w)));
        let tiny = crate::hand_net::map(&net.flat(), &frame[..3 * 100 * 203], 100, 203, 1);
        assert_eq!(
            tiny,
            (0, 0, vec![]),
            "a frame lower than a receptive field has no map"
        );
        assert_eq!(by_hand.len(), by_burn.len());
        for (a, b) in by_burn.iter().zip(&by_hand) {
            assert!((a - b).abs() < 1e-4, "burn {a}, by hand {b}");
        }
    }

    #[test]
    fn flat_parameters_round_trip() {
        let d = Device::flex();
        let net = GraspNet::new(&d);
        let flat: Vec<f32> = (0..net.param_count()).map(|i| i as f32 * 1e-3).collect();
        let net = net.with_flat(&flat);
        assert_eq!(net.flat(), flat);
    }
}
