//! The activation map of a full frame, and where its peak is in the frame.

use crate::frame::Frame;
use crate::model::{GraspNet, OFFSET, PIXEL_MEAN, PIXEL_STD, STRIDE, map_size};
use burn::prelude::*;

#[derive(Debug, Clone, PartialEq)]
pub struct ActivationMap {
    pub width: usize,
    pub height: usize,
    /// Probabilities, row-major.
    pub data: Vec<f32>,
}

/// The peak of a map: its value and where it is, in frame pixels (sub-pixel).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Peak {
    pub value: f32,
    pub u: f32,
    pub v: f32,
}

impl ActivationMap {
    /// GraspNet's map of a whole frame.
    pub fn of(model: &GraspNet, frame: &Frame, device: &Device) -> Self {
        if *device == Device::flex() {
            return Self::of_params(&model.flat(), frame);
        }
        let input: Vec<f32> = frame.data.iter().map(|v| (v - PIXEL_MEAN) / PIXEL_STD).collect();
        let device = device.clone().without_autodiff();
        let x = Tensor::<4>::from_data(TensorData::new(input, [1, 3, frame.height, frame.width]), &device);
        let data = crate::model::to_vec(burn::tensor::activation::sigmoid(model.valid().forward(x)));
        Self {
            width: map_size(frame.width),
            height: map_size(frame.height),
            data,
        }
    }

    /// The map of a whole frame under GraspNet's parameters `flat`, on the CPU.
    pub fn of_params(flat: &[f32], frame: &Frame) -> Self {
        let input: Vec<f32> = frame.data.iter().map(|v| (v - PIXEL_MEAN) / PIXEL_STD).collect();
        let sigmoid = |z: f32| 1.0 / (1.0 + (-z).exp());
        let (height, width, logits) = crate::hand_net::map(flat, &input, frame.height, frame.width, 1);
        let data = logits.into_iter().map(sigmoid).collect();
        Self { width, height, data }
    }

    pub fn at(&self, i: usize, j: usize) -> f32 {
        self.data[i * self.width + j]
    }

    /// Frame pixel a map cell is centred on.
    pub fn cell_centre(i: usize, j: usize) -> (f32, f32) {
        (
            STRIDE as f32 * j as f32 + OFFSET,
            STRIDE as f32 * i as f32 + OFFSET,
        )
    }

    /// The highest cell, refined to sub-cell precision by a parabola through it and its
    /// neighbours in each direction.
    pub fn peak(&self) -> Peak {
        let (k, value) = self
            .data
            .iter()
            .copied()
            .enumerate()
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .expect("a map has cells");
        let (i, j) = (k / self.width, k % self.width);
        let refine = |a: f32, b: f32, c: f32| {
            let d = a - 2.0 * b + c;
            if d < 0.0 {
                (0.5 * (a - c) / d).clamp(-0.5, 0.5)
            } else {
                0.0
            }
        };
        let dj = if j > 0 && j + 1 < self.width {
            refine(self.at(i, j - 1), value, self.at(i, j + 1))
        } else {
            0.0
        };
        let di = if i > 0 && i + 1 < self.height {
            refine(self.at(i - 1, j), value, self.at(i + 1, j))
        } else {
            0.0
        };
        let (u, v) = Self::cell_centre(i, j);
        Peak {
            value,
            u: u + dj * STRIDE as f32,
            v: v + di * STRIDE as f32,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn peak_is_refined_between_cells() {
        let mut m = ActivationMap {
            width: 5,
            height: 3,
            data: vec![0.0; 15],
        };
        m.data[7] = 1.0; // (1, 2)
        m.data[8] = 0.5; // right neighbour higher than the left one
        let p = m.peak();
        let (u, v) = ActivationMap::cell_centre(1, 2);
        assert_eq!(p.v, v);
        assert!(p.u > u && p.u < u + 8.0, "{p:?}");
    }
}
