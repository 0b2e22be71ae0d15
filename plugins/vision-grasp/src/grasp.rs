//! The paper's perception for the servo: the frame, turned about its centre by each candidate
//! rotation, through the fully convolutional GraspNet; the highest activation over all maps
//! says where the object is (its map cell, mapped back into the frame) and how it is turned
//! (the rotation whose map it is in). GraspNet is trained to answer only within a few degrees
//! of the demonstrated orientation, so every candidate rotation needs its own map.

use crate::meta::ModelMeta;
use crate::net::Net;
use crate::pixels::Planes;
use vision_servo::{Candidate, Decision, ServoConfig, decide};

pub struct Grasp {
    net: Net,
    servo: ServoConfig,
    rotations: Vec<f32>,
}

/// A step's outcome: the controller's decision, the candidate rotations, the winner's index.
pub struct Outcome {
    pub decision: Decision,
    pub rotations: Vec<f32>,
    pub winner: usize,
}

impl Grasp {
    pub fn new(model: &[u8], config: &str) -> Result<Self, String> {
        let servo: ServoConfig = if config.trim().is_empty() {
            ServoConfig::default()
        } else {
            serde_yaml::from_str(config).map_err(|e| format!("config: {e}"))?
        };
        servo.check().map_err(|e| format!("config: {e}"))?;
        let net = Net::from_onnx(model)?;
        let rotations = if net.meta.rotation_invariant {
            vec![0.0]
        } else {
            servo.rotations()
        };
        Ok(Self {
            net,
            servo,
            rotations,
        })
    }

    pub fn meta(&self) -> &ModelMeta {
        &self.net.meta
    }

    /// The unrotated activation map of a frame: (values, rows, columns).
    pub fn map(
        &mut self,
        width: usize,
        height: usize,
        rgb: &[u8],
    ) -> Result<(Vec<f32>, usize, usize), String> {
        let planes = Planes::new(&self.net.meta, width, height, rgb)?;
        self.net.run(&planes.data, [1, 3, height, width])
    }

    pub fn step(&mut self, width: usize, height: usize, rgb: &[u8]) -> Result<Outcome, String> {
        let planes = Planes::new(&self.net.meta, width, height, rgb)?;
        let (rx, ry) = ((width as f32 - 1.0) / 2.0, (height as f32 - 1.0) / 2.0);
        let (offset, stride) = (self.net.meta.offset, self.net.meta.stride);
        let mut candidates = Vec::with_capacity(self.rotations.len());
        let mut turned = Vec::new();
        for &deg in &self.rotations {
            let input = if deg == 0.0 {
                &planes.data
            } else {
                turned.clear();
                planes.window_into(width, height, (rx, ry), rx, ry, deg, &mut turned);
                &turned
            };
            let (map, rows, cols) = self.net.run(input, [1, 3, height, width])?;
            let (i, j) = peak(&map, rows, cols);
            let score = map.iter().copied().fold(0.0, f32::max);
            // The peak cell's pixel in the turned frame, then where that pixel is in the frame.
            let (dx, dy) = (offset + stride * j - rx, offset + stride * i - ry);
            let (s, c) = deg.to_radians().sin_cos();
            let (u, v) = (rx + c * dx + s * dy, ry - s * dx + c * dy);
            candidates.push(Candidate {
                rotation_deg: deg,
                score,
                u,
                v,
            });
        }
        let decision = decide(&self.servo, &candidates, width as u32, height as u32);
        Ok(Outcome {
            winner: decision.winner,
            decision,
            rotations: self.rotations.clone(),
        })
    }
}

/// The map's maximum, refined between cells by a parabola through it and its neighbours on
/// each axis: (row, column), fractional.
pub fn peak(map: &[f32], rows: usize, cols: usize) -> (f32, f32) {
    let best = (0..map.len())
        .max_by(|&a, &b| map[a].total_cmp(&map[b]))
        .unwrap_or(0);
    let (i, j) = (best / cols, best % cols);
    let at = |i: usize, j: usize| map[i * cols + j];
    let fit = |a: f32, b: f32, c: f32| {
        let den = a - 2.0 * b + c;
        if den < 0.0 {
            (0.5 * (a - c) / den).clamp(-0.5, 0.5)
        } else {
            0.0
        }
    };
    let di = if i > 0 && i + 1 < rows {
        fit(at(i - 1, j), at(i, j), at(i + 1, j))
    } else {
        0.0
    };
    let dj = if j > 0 && j + 1 < cols {
        fit(at(i, j - 1), at(i, j), at(i, j + 1))
    } else {
        0.0
    };
    (i as f32 + di, j as f32 + dj)
}
