//! The object at the centre of a demonstration frame as a set of frame points: its segment
//! (crate::symmetry: what differs from the table's chromaticity, connected to the centre, so
//! shadows do not count), `CROP` x `CROP` around the frame centre at angle 0.

use crate::frame::Frame;
use crate::model::{CROP, CROP_CENTRE};
use crate::symmetry::{object_mask, table_chroma};

pub struct Segment {
    mask: Vec<bool>,
    centre: (f32, f32),
}

impl Segment {
    /// None where no object is segmented at the frame centre.
    pub fn new(frame: &Frame) -> Option<Self> {
        let centre = frame.centre();
        let mask = object_mask(frame, table_chroma(frame), centre.0, centre.1, 0.0);
        mask.iter().any(|&m| m).then_some(Self { mask, centre })
    }

    pub fn centre(&self) -> (f32, f32) {
        self.centre
    }

    /// Row-major, `CROP` x `CROP`.
    pub fn mask(&self) -> &[bool] {
        &self.mask
    }

    /// Mask coordinates of frame point `(u, v)`.
    pub fn cell(&self, u: f32, v: f32) -> Option<(usize, usize)> {
        // Rounded by adding a half and truncating: `round` is a call into libm on x86-64's
        // baseline, and this runs for every pixel of a sample.
        let x = u - self.centre.0 + CROP_CENTRE + 0.5;
        let y = v - self.centre.1 + CROP_CENTRE + 0.5;
        let inside = (0.0..CROP as f32).contains(&x) && (0.0..CROP as f32).contains(&y);
        inside.then_some((x as usize, y as usize))
    }

    pub fn contains(&self, u: f32, v: f32) -> bool {
        self.cell(u, v).is_some_and(|(x, y)| self.mask[y * CROP + x])
    }
}

/// Test scenes for the modules that redraw a frame around its object.
#[cfg(test)]
pub(crate) mod fixture {
    use super::*;

    /// Grey table, a red block at the centre (30 px wide, `2 * half_height` tall), a dark
    /// shadow strip to its right.
    pub fn block_with_shadow(half_height: f32) -> Frame {
        let (w, h) = (200, 160);
        let mut data = vec![0.5; 3 * w * h];
        let (cu, cv) = ((w as f32 - 1.0) / 2.0, (h as f32 - 1.0) / 2.0);
        for y in 0..h {
            for x in 0..w {
                let (du, dv) = (x as f32 - cu, y as f32 - cv);
                let k = y * w + x;
                if du.abs() < 15.0 && dv.abs() < half_height {
                    data[k] = 0.9;
                    data[w * h + k] = 0.1;
                    data[2 * w * h + k] = 0.1;
                } else if (15.0..30.0).contains(&du) && dv.abs() < half_height {
                    for ch in 0..3 {
                        data[ch * w * h + k] = 0.2;
                    }
                }
            }
        }
        Frame {
            width: w,
            height: h,
            data,
        }
    }

    /// Channel `ch` of a crop at `(x, y)` from its centre.
    pub fn at(out: &[f32], ch: usize, x: f32, y: f32) -> f32 {
        let (x, y) = ((x + CROP_CENTRE) as usize, (y + CROP_CENTRE) as usize);
        out[ch * CROP * CROP + y * CROP + x]
    }
}
