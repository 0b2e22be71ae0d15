//! Rotations under which the object's centre crop looks the same as unrotated (a square block
//! at 90 degrees). Calling those views negatives would teach the network a difference that is
//! not there; the sampler treats them as positives instead.
//!
//! Detection: the centre crop is compared with itself turned by every whole degree, by
//! normalised cross-correlation of a blurred grey version inside a disc (so that turning
//! brings in no corners). Angles where the correlation peaks above a threshold are symmetric.

use crate::frame::{Frame, crop_into};
use crate::model::CROP;

/// Correlation at or above which a turned view counts as the same.
pub const DEFAULT_THRESHOLD: f32 = 0.9;

#[derive(Debug, Clone, PartialEq)]
pub struct Symmetry {
    /// Angles (degrees, in (-180, 180]) at which the object looks as demonstrated; always has 0.
    pub angles: Vec<f32>,
}

/// Signed difference of two angles in degrees, in (-180, 180].
pub fn wrap(deg: f32) -> f32 {
    let d = deg.rem_euclid(360.0);
    if d > 180.0 { d - 360.0 } else { d }
}

impl Symmetry {
    /// No symmetry: only the demonstrated orientation is positive (the paper's labels).
    pub fn none() -> Self {
        Self { angles: vec![0.0] }
    }

    /// How far `angle` is from the nearest orientation that looks as demonstrated.
    pub fn distance(&self, angle: f32) -> f32 {
        self.angles
            .iter()
            .map(|s| wrap(angle - s).abs())
            .fold(f32::INFINITY, f32::min)
    }

    /// Finds the symmetric angles of the frame's centre crop; also returns the correlation at
    /// every whole degree (for reports).
    pub fn detect(frame: &Frame, threshold: f32) -> (Self, Vec<f32>) {
        let (cu, cv) = frame.centre();
        let reference = signature(frame, cu, cv, 0.0);
        let curve: Vec<f32> = (0..360)
            .map(|a| ncc(&reference, &signature(frame, cu, cv, a as f32)))
            .collect();
        let mut angles = vec![0.0];
        for a in 11..350usize {
            let (prev, here, next) = (curve[a - 1], curve[a], curve[(a + 1) % 360]);
            if here >= threshold && here >= prev && here >= next {
                angles.push(wrap(a as f32));
            }
        }
        (Self { angles }, curve)
    }
}

/// Blurred grey crop (4x4 box averages: 32x32) inside a disc, as a zero-mean vector.
fn signature(frame: &Frame, cu: f32, cv: f32, angle: f32) -> Vec<f32> {
    let mut crop = vec![0.0; 3 * CROP * CROP];
    crop_into(frame, cu, cv, angle, &mut crop);
    let n = CROP * CROP;
    let cells = CROP / 4;
    let r = cells as f32 / 2.0;
    let mut out = Vec::new();
    for by in 0..cells {
        for bx in 0..cells {
            let (dx, dy) = (bx as f32 + 0.5 - r, by as f32 + 0.5 - r);
            if dx * dx + dy * dy > (r - 1.0) * (r - 1.0) {
                continue;
            }
            let mut s = 0.0;
            for y in 0..4 {
                for x in 0..4 {
                    let k = (by * 4 + y) * CROP + bx * 4 + x;
                    s += crop[k] + crop[n + k] + crop[2 * n + k];
                }
            }
            out.push(s / 48.0);
        }
    }
    let mean = out.iter().sum::<f32>() / out.len() as f32;
    out.iter_mut().for_each(|v| *v -= mean);
    out
}

fn ncc(a: &[f32], b: &[f32]) -> f32 {
    let dot: f32 = a.iter().zip(b).map(|(x, y)| x * y).sum();
    let na: f32 = a.iter().map(|x| x * x).sum::<f32>().sqrt();
    let nb: f32 = b.iter().map(|x| x * x).sum::<f32>().sqrt();
    if na == 0.0 || nb == 0.0 {
        0.0
    } else {
        dot / (na * nb)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_and_distance() {
        assert_eq!(wrap(190.0), -170.0);
        assert_eq!(wrap(-190.0), 170.0);
        let s = Symmetry {
            angles: vec![0.0, 90.0, 180.0, -90.0],
        };
        assert!((s.distance(85.0) - 5.0).abs() < 1e-5);
        assert!((s.distance(-178.0) - 2.0).abs() < 1e-5);
        assert!((Symmetry::none().distance(-178.0) - 178.0).abs() < 1e-5);
    }

    /// A bright square on a flat background: symmetric every 90 degrees, nothing else.
    #[test]
    fn a_square_is_found_symmetric_at_quarter_turns() {
        let (w, h) = (640, 480);
        let mut data = vec![0.3; 3 * w * h];
        for y in 210..270 {
            for x in 290..350 {
                data[y * w + x] = 0.9;
            }
        }
        let frame = Frame {
            width: w,
            height: h,
            data,
        };
        let (s, curve) = Symmetry::detect(&frame, DEFAULT_THRESHOLD);
        let mut found = s.angles.clone();
        found.sort_by(f32::total_cmp);
        assert_eq!(found, vec![-90.0, 0.0, 90.0, 180.0], "curve at 45: {}", curve[45]);
    }
}
