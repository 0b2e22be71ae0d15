//! The demonstration frame with its light turned: the object as it was, the table and the
//! shadows around it turned about the object's centre (beyond the paper).
//!
//! Why: the cell's light does not turn with the block. A block turned 40 degrees and seen
//! through the rotation search (or from a camera turned towards it) stands upright, but its
//! shadow falls 40 degrees off from where it fell in the demonstration, and a network that
//! learnt the shadow with the block misses it (docs/evaluation.md: the purple L lost under
//! the camera, the red cube turned 26 degrees not seen). Training samples drawn through this
//! show the block with its shadow at other angles, so the shadow stops being part of "the
//! target".
//!
//! How: a sample point on the object (its segment in the demonstration, crate::symmetry) is
//! read as it is; any other point is read from the frame turned by the light's angle about
//! the object's centre. Where that lands on the object itself (the turned copy of the block),
//! the table is read instead from the nearest side of the object along the same frame row,
//! mirrored: the wood grain runs along the rows, so the fill continues the grain.

use crate::frame::{Frame, crop_into};
use crate::model::{CROP, CROP_CENTRE};
use crate::segment::Segment;

pub struct Relight {
    object: Segment,
    /// Per mask row, the first and last column on the object.
    rows: Vec<Option<(usize, usize)>>,
}

impl Relight {
    /// None where no object is segmented at the frame centre (nothing to keep still).
    pub fn new(frame: &Frame) -> Option<Self> {
        let object = Segment::new(frame)?;
        let rows = object
            .mask()
            .chunks(CROP)
            .map(|row| Some((row.iter().position(|&m| m)?, row.iter().rposition(|&m| m)?)))
            .collect();
        Some(Self { object, rows })
    }

    /// Where to read frame point `(u, v)` of the scene with the light turned `light_deg`.
    fn source(&self, u: f32, v: f32, (s, c): (f32, f32)) -> (f32, f32) {
        if self.object.contains(u, v) {
            return (u, v);
        }
        let centre = self.object.centre();
        let (du, dv) = (u - centre.0, v - centre.1);
        let (tu, tv) = (centre.0 + c * du + s * dv, centre.1 - s * du + c * dv);
        let on_object = |&(x, y): &(usize, usize)| self.object.mask()[y * CROP + x];
        let Some((x, y)) = self.object.cell(tu, tv).filter(on_object) else {
            return (tu, tv);
        };
        let Some((first, last)) = self.rows[y] else {
            return (tu, tv);
        };
        // Mirrored across the nearer edge of the object on this row.
        let x = x as f32;
        let mirrored = if x - first as f32 <= last as f32 - x {
            2.0 * first as f32 - x - 1.0
        } else {
            2.0 * last as f32 - x + 1.0
        };
        (tu + (mirrored - x), tv)
    }

    /// Writes the crop at `(cu, cv)` turned `angle_deg` (as `crop_into`) of the frame with its
    /// light turned `light_deg` into `out`.
    pub fn crop_into(
        &self,
        frame: &Frame,
        (cu, cv): (f32, f32),
        angle_deg: f32,
        light_deg: f32,
        out: &mut [f32],
    ) {
        if light_deg == 0.0 {
            return crop_into(frame, cu, cv, angle_deg, out);
        }
        let (s, c) = angle_deg.to_radians().sin_cos();
        let light = light_deg.to_radians().sin_cos();
        let mut pixel = [0.0; 3];
        let n = CROP * CROP;
        for i in 0..CROP {
            let dy = i as f32 - CROP_CENTRE;
            for j in 0..CROP {
                let dx = j as f32 - CROP_CENTRE;
                let (u, v) = (cu + c * dx + s * dy, cv - s * dx + c * dy);
                let (u, v) = self.source(u, v, light);
                frame.bilinear(u, v, &mut pixel);
                for (ch, p) in pixel.iter().enumerate() {
                    out[ch * n + i * CROP + j] = *p;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::segment::fixture::{at, block_with_shadow};

    fn scene() -> Frame {
        block_with_shadow(8.0)
    }

    #[test]
    fn no_turn_is_the_plain_crop() {
        let f = scene();
        let r = Relight::new(&f).unwrap();
        let (mut a, mut b) = (vec![0.0; 3 * CROP * CROP], vec![0.0; 3 * CROP * CROP]);
        r.crop_into(&f, f.centre(), 7.0, 0.0, &mut a);
        crop_into(&f, f.centre().0, f.centre().1, 7.0, &mut b);
        assert_eq!(a, b);
    }

    #[test]
    fn a_quarter_turn_moves_the_shadow_and_keeps_the_block() {
        let f = scene();
        let r = Relight::new(&f).unwrap();
        let mut out = vec![0.0; 3 * CROP * CROP];
        r.crop_into(&f, f.centre(), 0.0, 90.0, &mut out);
        // The block where it was, red.
        assert!(at(&out, 0, 0.0, 0.0) > 0.85 && at(&out, 1, 0.0, 0.0) < 0.15);
        assert!(at(&out, 0, 12.0, -5.0) > 0.85);
        // The shadow has left the block's right and lies on one side above or below it.
        assert!(
            (at(&out, 1, 22.0, 0.0) - 0.5).abs() < 1e-3,
            "shadow still to the right"
        );
        let (above, below) = (at(&out, 1, 0.0, -22.0), at(&out, 1, 0.0, 22.0));
        assert!(
            above.min(below) < 0.25 && above.max(below) > 0.45,
            "{above} {below}"
        );
        // No red copy of the turned block anywhere off the block: the table shows instead.
        for y in -40..40 {
            for x in -40..40 {
                // (2 px of slack for bilinear edges)
                let inside = (x as f32).abs() < 17.0 && (y as f32).abs() < 10.0;
                if !inside {
                    assert!(at(&out, 1, x as f32, y as f32) > 0.15, "red at {x}, {y}");
                }
            }
        }
    }
}
