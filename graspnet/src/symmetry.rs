//! Rotations under which the object's centre crop looks the same as unrotated (a square block
//! at 90 degrees). Calling those views negatives would teach the network a difference that is
//! not there; the sampler treats them as positives instead.
//!
//! The question is about the object's shape, not its shadow or the table's grain (both turn
//! with a crop but not with the object on the table). So the object is segmented first: the
//! table and the shadows on it share one chromaticity (the frame's median), a painted block
//! differs from it; the segment is the connected region at the crop's centre. The shape is
//! turned about its own centroid (a demonstration need not have the object exactly centred:
//! closing the gripper centres the object's extent, not its centroid) by each whole degree and
//! compared with the unturned one by intersection over union; local maxima above a threshold
//! are symmetric orientations. A shape that matches at nearly every angle (a cylinder seen from
//! above) is rotation-invariant.

use crate::frame::{Frame, crop_into};
use crate::model::{CROP, CROP_CENTRE};

/// Intersection over union at or above which a turned shape counts as the same.
pub const DEFAULT_THRESHOLD: f32 = 0.93;
/// Chromaticity distance from the table above which a pixel belongs to an object.
const CHROMA_DISTANCE: f32 = 0.06;

#[derive(Debug, Clone, PartialEq)]
pub struct Symmetry {
    /// Angles (degrees, in (-180, 180]) at which the object looks as demonstrated; always has 0.
    pub angles: Vec<f32>,
    /// The object looks the same at every angle: turning tells nothing.
    pub invariant: bool,
    /// The object's centroid minus the frame centre, pixels: a view at a symmetric angle is a
    /// crop turned about the centroid, not about the frame centre.
    pub offset: (f32, f32),
}

/// Signed difference of two angles in degrees, in (-180, 180].
pub fn wrap(deg: f32) -> f32 {
    let d = deg.rem_euclid(360.0);
    if d > 180.0 { d - 360.0 } else { d }
}

impl Symmetry {
    /// No symmetry: only the demonstrated orientation is positive (the paper's labels).
    pub fn none() -> Self {
        Self {
            angles: vec![0.0],
            invariant: false,
            offset: (0.0, 0.0),
        }
    }

    /// Where to centre a crop turned `angle` so that the object, turned about its own centroid,
    /// lands where it lies in the demonstrated view.
    pub fn crop_centre(&self, frame_centre: (f32, f32), angle: f32) -> (f32, f32) {
        let (ex, ey) = self.offset;
        let (s, c) = angle.to_radians().sin_cos();
        // crop_into maps crop offset d to frame offset (c dx + s dy, -s dx + c dy)
        let (rx, ry) = (c * ex + s * ey, -s * ex + c * ey);
        (frame_centre.0 + ex - rx, frame_centre.1 + ey - ry)
    }

    /// How far `angle` is from the nearest orientation that looks as demonstrated.
    pub fn distance(&self, angle: f32) -> f32 {
        if self.invariant {
            return 0.0;
        }
        self.angles
            .iter()
            .map(|s| wrap(angle - s).abs())
            .fold(f32::INFINITY, f32::min)
    }

    /// Finds the symmetric angles of the frame's centre crop; also returns the shape's
    /// intersection over union at every whole degree (for reports).
    pub fn detect(frame: &Frame, threshold: f32) -> (Self, Vec<f32>) {
        let table = table_chroma(frame);
        let (cu, cv) = frame.centre();
        let reference = object_mask(frame, table, cu, cv, 0.0);
        let pixels = reference.iter().filter(|m| **m).count();
        if pixels < 50 {
            // Nothing at the centre stands out from the table: claim no symmetry.
            return (Self::none(), vec![0.0; 360]);
        }
        let (mut sx, mut sy) = (0.0, 0.0);
        for (k, _) in reference.iter().enumerate().filter(|(_, m)| **m) {
            sx += (k % CROP) as f32;
            sy += (k / CROP) as f32;
        }
        let offset = (sx / pixels as f32 - CROP_CENTRE, sy / pixels as f32 - CROP_CENTRE);
        let base = Self {
            angles: vec![0.0],
            invariant: false,
            offset,
        };
        let curve: Vec<f32> = (0..360)
            .map(|a| {
                let (u, v) = base.crop_centre((cu, cv), a as f32);
                iou(&reference, &object_mask(frame, table, u, v, a as f32))
            })
            .collect();
        let matching = curve.iter().filter(|v| **v >= threshold).count();
        if matching >= 330 {
            return (
                Self {
                    invariant: true,
                    ..base
                },
                curve,
            );
        }
        let mut angles = vec![0.0];
        for a in 11..350usize {
            let (prev, here, next) = (curve[a - 1], curve[a], curve[(a + 1) % 360]);
            if here >= threshold && here >= prev && here > next {
                angles.push(wrap(a as f32));
            }
        }
        (Self { angles, ..base }, curve)
    }
}

fn chroma(r: f32, g: f32, b: f32) -> [f32; 2] {
    let s = (r + g + b).max(1e-3);
    [r / s, g / s]
}

/// The table's chromaticity: the median over the frame (the table fills most of it).
pub fn table_chroma(frame: &Frame) -> [f32; 2] {
    let n = frame.width * frame.height;
    let (mut rs, mut gs): (Vec<f32>, Vec<f32>) = (0..n)
        .step_by(7)
        .map(|i| chroma(frame.data[i], frame.data[n + i], frame.data[2 * n + i]))
        .map(|c| (c[0], c[1]))
        .unzip();
    let median = |v: &mut Vec<f32>| {
        v.sort_by(f32::total_cmp);
        v[v.len() / 2]
    };
    [median(&mut rs), median(&mut gs)]
}

/// The object at the centre of the crop at `angle`: pixels whose chromaticity differs from the
/// table's, connected to the centre, inside the inscribed disc.
pub fn object_mask(frame: &Frame, table: [f32; 2], cu: f32, cv: f32, angle: f32) -> Vec<bool> {
    object_mask_near(frame, table, cu, cv, angle, 0.0)
}

/// The same, connected to the object pixel nearest the centre within `reach` px: a view
/// aligned at a block's edge can have table (a gap between two arms of the cross) at its very
/// centre and the block a few pixels off.
pub fn object_mask_near(
    frame: &Frame,
    table: [f32; 2],
    cu: f32,
    cv: f32,
    angle: f32,
    reach: f32,
) -> Vec<bool> {
    let mut crop = vec![0.0; 3 * CROP * CROP];
    crop_into(frame, cu, cv, angle, &mut crop);
    let n = CROP * CROP;
    let r = CROP as f32 / 2.0 - 1.0;
    let c0 = CROP_CENTRE;
    let object: Vec<bool> = (0..n)
        .map(|k| {
            let (y, x) = ((k / CROP) as f32, (k % CROP) as f32);
            if (x - c0).powi(2) + (y - c0).powi(2) > r * r {
                return false;
            }
            let c = chroma(crop[k], crop[n + k], crop[2 * n + k]);
            ((c[0] - table[0]).powi(2) + (c[1] - table[1]).powi(2)).sqrt() > CHROMA_DISTANCE
        })
        .collect();
    // Keep the connected region at the centre, or nearest it within reach.
    let mut mask = vec![false; n];
    let r = reach.max(0.0).floor() as i64;
    let (cx, cy) = (c0 as i64, c0 as i64);
    let nearest = (-r..=r)
        .flat_map(|dy| (-r..=r).map(move |dx| (dx, dy)))
        .filter(|(dx, dy)| (dx * dx + dy * dy) as f32 <= reach * reach)
        .map(|(dx, dy)| (dx * dx + dy * dy, ((cy + dy) * CROP as i64 + cx + dx) as usize))
        .filter(|&(_, k)| object[k])
        .min();
    let Some((_, start)) = nearest else {
        return mask;
    };
    // (An object whose centroid is off the crop centre still covers the centre: a few pixels.)
    let mut stack = vec![start];
    mask[start] = true;
    while let Some(k) = stack.pop() {
        let (y, x) = (k / CROP, k % CROP);
        let neighbours = [
            (y > 0).then(|| k - CROP),
            (y + 1 < CROP).then(|| k + CROP),
            (x > 0).then(|| k - 1),
            (x + 1 < CROP).then(|| k + 1),
        ];
        for j in neighbours.into_iter().flatten() {
            if object[j] && !mask[j] {
                mask[j] = true;
                stack.push(j);
            }
        }
    }
    mask
}

fn iou(a: &[bool], b: &[bool]) -> f32 {
    let inter = a.iter().zip(b).filter(|(x, y)| **x && **y).count();
    let union = a.iter().zip(b).filter(|(x, y)| **x || **y).count();
    if union == 0 {
        0.0
    } else {
        inter as f32 / union as f32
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
            ..Symmetry::none()
        };
        assert!((s.distance(85.0) - 5.0).abs() < 1e-5);
        assert!((s.distance(-178.0) - 2.0).abs() < 1e-5);
        assert!((Symmetry::none().distance(-178.0) - 178.0).abs() < 1e-5);
    }

    /// A frame of beige table with one red shape drawn by `inside(dx, dy)` at the centre, and
    /// a dark "shadow" beside it that must not count.
    fn frame_with(inside: impl Fn(f32, f32) -> bool) -> Frame {
        let (w, h) = (640, 480);
        let n = w * h;
        let mut data = vec![0.0; 3 * n];
        for y in 0..h {
            for x in 0..w {
                let (dx, dy) = (x as f32 - 319.5, y as f32 - 239.5);
                let shadow = (dx - 25.0).abs() < 30.0 && (dy + 20.0).abs() < 30.0;
                let rgb = if inside(dx, dy) {
                    [0.8, 0.1, 0.1]
                } else if shadow {
                    [0.4, 0.315, 0.22]
                } else {
                    [0.8, 0.63, 0.44]
                };
                for c in 0..3 {
                    data[c * n + y * w + x] = rgb[c];
                }
            }
        }
        Frame {
            width: w,
            height: h,
            data,
        }
    }

    fn sorted(s: &Symmetry) -> Vec<f32> {
        let mut a = s.angles.clone();
        a.sort_by(f32::total_cmp);
        a
    }

    #[test]
    fn a_square_is_symmetric_at_quarter_turns_despite_its_shadow() {
        let square = frame_with(|dx, dy| dx.abs() < 30.0 && dy.abs() < 30.0);
        let (s, curve) = Symmetry::detect(&square, DEFAULT_THRESHOLD);
        assert_eq!(
            sorted(&s),
            vec![-90.0, 0.0, 90.0, 180.0],
            "iou at 45: {}",
            curve[45]
        );
        assert!(!s.invariant);
    }

    #[test]
    fn a_rectangle_only_at_a_half_turn_and_a_disc_at_every_angle() {
        let (s, _) = Symmetry::detect(
            &frame_with(|dx, dy| dx.abs() < 20.0 && dy.abs() < 35.0),
            DEFAULT_THRESHOLD,
        );
        assert_eq!(sorted(&s), vec![0.0, 180.0]);
        let (s, _) = Symmetry::detect(
            &frame_with(|dx, dy| dx * dx + dy * dy < 35.0 * 35.0),
            DEFAULT_THRESHOLD,
        );
        assert!(s.invariant);
        assert_eq!(s.distance(77.0), 0.0);
    }
}

#[cfg(test)]
mod off_centre {
    use super::*;

    /// A regular pentagon whose centroid is 5 px below the frame centre.
    #[test]
    fn an_off_centre_pentagon_is_symmetric_about_its_own_centroid() {
        let (w, h) = (640, 480);
        let n = w * h;
        let mut data = vec![0.0; 3 * n];
        let inside = |dx: f32, dy: f32| {
            (0..5).all(|k| {
                let a = std::f32::consts::TAU * k as f32 / 5.0 + std::f32::consts::FRAC_PI_2;
                dx * a.cos() - dy * a.sin() <= 40.0 * (std::f32::consts::PI / 5.0).cos()
            })
        };
        for y in 0..h {
            for x in 0..w {
                let rgb = if inside(x as f32 - 319.5, y as f32 - 244.5) {
                    [0.05, 0.55, 0.55]
                } else {
                    [0.8, 0.63, 0.44]
                };
                for c in 0..3 {
                    data[c * n + y * w + x] = rgb[c];
                }
            }
        }
        let (s, curve) = Symmetry::detect(
            &Frame {
                width: w,
                height: h,
                data,
            },
            DEFAULT_THRESHOLD,
        );
        assert!(
            (s.offset.1 - 5.0).abs() < 0.5 && s.offset.0.abs() < 0.5,
            "{:?}",
            s.offset
        );
        let mut found: Vec<i32> = s.angles.iter().map(|a| a.round() as i32).collect();
        found.sort();
        assert_eq!(
            found,
            vec![-144, -72, 0, 72, 144],
            "iou at 72: {}, at 36: {}",
            curve[72],
            curve[36]
        );
    }
}
