//! How much the other demonstrations' objects look like the target, by colour: the multi
//! scheme draws more of its other-object negatives from look-alikes.
//!
//! Measured on the simulator's blocks (docs/graspnet.md): with nine other objects drawn
//! evenly, a red cube's model saw its look-alike, the red cuboid, in a ninth of those
//! negatives and took it for the cube in about half of the held-out scenes where both lay;
//! with two others (the cuboid one of them) far less often. Colour is what makes the two a
//! pair; the network then has to learn the shape.

use crate::frame::Frame;
use crate::model::CROP;
use crate::symmetry::{object_mask, table_chroma};

/// Chromaticity distance at which an object counts as half as alike as an identical one.
const SCALE: f32 = 0.05;
/// The share of the draws that stays even over all others, so no object is ever left out.
const EVEN: f32 = 0.5;

/// The mean chromaticity of the object at the frame's centre (r, g of r+g+b), or the centre
/// pixel's when no object is found there.
pub fn object_chroma(frame: &Frame) -> [f32; 2] {
    let (cu, cv) = frame.centre();
    let mask = object_mask(frame, table_chroma(frame), cu, cv, 0.0);
    let mut crop = vec![0.0; 3 * CROP * CROP];
    crate::frame::crop_into(frame, cu, cv, 0.0, &mut crop);
    let n = CROP * CROP;
    let (mut sum, mut count) = ([0.0f32; 3], 0usize);
    for k in (0..n).filter(|&k| mask[k]) {
        for c in 0..3 {
            sum[c] += crop[c * n + k];
        }
        count += 1;
    }
    if count == 0 {
        let k = crate::model::CROP_CENTRE as usize * (CROP + 1);
        sum = [crop[k], crop[n + k], crop[2 * n + k]];
    }
    let s = (sum[0] + sum[1] + sum[2]).max(1e-6);
    [sum[0] / s, sum[1] / s]
}

/// How often to draw each of `others` as a negative (sums to 1): half evenly, half by how
/// close its object's colour is to the target's.
pub fn draw_weights(target: &Frame, others: &[&Frame]) -> Vec<f32> {
    if others.is_empty() {
        return vec![];
    }
    let t = object_chroma(target);
    let alike: Vec<f32> = others
        .iter()
        .map(|o| {
            let c = object_chroma(o);
            let d = ((c[0] - t[0]).powi(2) + (c[1] - t[1]).powi(2)).sqrt();
            0.5f32.powf(d / SCALE)
        })
        .collect();
    let total: f32 = alike.iter().sum();
    let n = others.len() as f32;
    alike
        .iter()
        .map(|a| EVEN / n + (1.0 - EVEN) * a / total)
        .collect()
}
