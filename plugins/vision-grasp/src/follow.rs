//! Where a sighting went between two frames, from the image itself.
//!
//! GraspNet answers only within a few pixels of its object's grasp point (positives are
//! shifted up to 4 px, negatives begin at 8; some trainings fade to half their score 2 px
//! off), while its map has a cell every 16 px. A sighting refined from the map alone cannot
//! follow a target that creeps across the image as the camera moves: the window's centre
//! cell stays where the target was, the answer fades frame by frame (the orange cross turned
//! 38 degrees: 0.72, 0.67, 0.54, then lost) and another part of the view wins. So before a
//! tracking step scores its windows, the patch around the last sighting is found again in
//! the new frame: the shift with the least squared difference, refined between pixels.

/// The patch's half side, pixels: a whole block and some table around it in the cell's
/// camera. Half as much (a block's inside, one flat colour) found the cross 5-7 px off
/// within a dozen frames; this one stayed within a pixel of its centroid.
const HALF: i32 = 40;
/// Every other pixel of the patch, each way, is compared (a quarter of the work, as good).
const STEP: i32 = 2;
/// Samples along a side of the patch.
const SAMPLES: usize = (2 * HALF / STEP + 1) as usize;
/// The largest shift looked for between two frames, pixels (the servo's fastest approach moves
/// the image about 4 px a frame).
const REACH: i32 = 10;
/// A match leaves at most this share of the patch's own variation unexplained.
const MATCH_SHARE: f32 = 0.5;
/// The side of the frame's square that the shifted patches read.
const AREA: i32 = 2 * (HALF + REACH) + 1;

/// A grey patch of a frame around a sighting.
pub struct Patch {
    /// The patch's centre pixel in its frame.
    at: (i32, i32),
    /// What the centre pixel missed of the sighting (under a pixel each way).
    rest: (f32, f32),
    /// Every `STEP`th pixel, row by row.
    grey: Vec<f32>,
    /// Its squared differences from its own mean: what a match must explain most of.
    energy: f32,
}

impl Patch {
    /// The patch around frame point `at`, or None when it (with the reach around it) is not
    /// wholly inside the frame.
    pub fn cut(rgb: &[u8], width: usize, height: usize, at: (f32, f32)) -> Option<Self> {
        let centre = (at.0.round() as i32, at.1.round() as i32);
        if !inside(centre, width, height) || rgb.len() != 3 * width * height {
            return None;
        }
        let mut grey = Vec::with_capacity(SAMPLES * SAMPLES);
        for y in (-HALF..=HALF).step_by(STEP as usize) {
            for x in (-HALF..=HALF).step_by(STEP as usize) {
                grey.push(grey_at(rgb, width, centre.0 + x, centre.1 + y));
            }
        }
        let mean = grey.iter().sum::<f32>() / grey.len() as f32;
        let energy = grey.iter().map(|g| (g - mean) * (g - mean)).sum();
        Some(Self {
            at: centre,
            rest: (at.0 - centre.0 as f32, at.1 - centre.1 as f32),
            grey,
            energy,
        })
    }

    /// Where the sighting this patch was cut at lies in a new frame: None when the new frame
    /// does not hold the patch and its reach (another size), or when no shift matches it
    /// better than a flat grey would (the view changed: a half turn of the wrist, a patch of
    /// bare table).
    pub fn find(&self, rgb: &[u8], width: usize, height: usize) -> Option<(f32, f32)> {
        if !inside(self.at, width, height) || rgb.len() != 3 * width * height {
            return None;
        }
        let parts = Parts::around(rgb, width, self.at);
        let side = (2 * REACH + 1) as usize;
        let mut cost = Vec::with_capacity(side * side);
        for dy in 0..side {
            for dx in 0..side {
                cost.push(parts.difference(&self.grey, dx, dy));
            }
        }
        let best = (0..cost.len()).min_by(|&a, &b| cost[a].total_cmp(&cost[b]))?;
        if cost[best] >= MATCH_SHARE * self.energy {
            return None;
        }
        let (i, j) = (best / side, best % side);
        let at = |i: usize, j: usize| cost[i * side + j];
        let di = between(i, side, |k| at(k, j));
        let dj = between(j, side, |k| at(i, k));
        Some((
            self.at.0 as f32 + (j as i32 - REACH) as f32 + dj + self.rest.0,
            self.at.1 as f32 + (i as i32 - REACH) as f32 + di + self.rest.1,
        ))
    }
}

/// The frame's grey square that the shifted patches read, split by the parity of row and
/// column: a patch sampled every other pixel then reads consecutive values of one part, in
/// rows the compiler turns into vector arithmetic.
struct Parts {
    /// [row parity][column parity], each `half` x `half`.
    parts: [[Vec<f32>; 2]; 2],
    half: usize,
}

impl Parts {
    fn around(rgb: &[u8], width: usize, at: (i32, i32)) -> Self {
        let half = (AREA as usize).div_ceil(2);
        let mut parts: [[Vec<f32>; 2]; 2] = Default::default();
        for part in parts.iter_mut().flatten() {
            part.resize(half * half, 0.0);
        }
        let m = HALF + REACH;
        for y in 0..AREA {
            for x in 0..AREA {
                let g = grey_at(rgb, width, at.0 - m + x, at.1 - m + y);
                let (y, x) = (y as usize, x as usize);
                parts[y % 2][x % 2][(y / 2) * half + x / 2] = g;
            }
        }
        Self { parts, half }
    }

    /// The squared difference between the patch and the frame's patch shifted (dx, dy) from
    /// the square's first shift (-REACH, -REACH).
    fn difference(&self, grey: &[f32], dx: usize, dy: usize) -> f32 {
        let part = &self.parts[dy % 2][dx % 2];
        let (oy, ox) = (dy / 2, dx / 2);
        let mut sum = 0.0;
        for (i, patch_row) in grey.chunks_exact(SAMPLES).enumerate() {
            let row = &part[(oy + i) * self.half + ox..][..SAMPLES];
            sum += row
                .iter()
                .zip(patch_row)
                .map(|(a, b)| (a - b) * (a - b))
                .sum::<f32>();
        }
        sum
    }
}

/// Whether a patch centred at `c`, and every shift of it within reach, lies in the frame.
fn inside(c: (i32, i32), width: usize, height: usize) -> bool {
    let m = HALF + REACH;
    c.0 >= m && c.1 >= m && c.0 + m < width as i32 && c.1 + m < height as i32
}

fn grey_at(rgb: &[u8], width: usize, x: i32, y: i32) -> f32 {
    let p = 3 * (y as usize * width + x as usize);
    (rgb[p] as u16 + rgb[p + 1] as u16 + rgb[p + 2] as u16) as f32
}

/// The minimum of a parabola through the cost at k - 1, k, k + 1, as an offset from k.
fn between(k: usize, len: usize, cost: impl Fn(usize) -> f32) -> f32 {
    if k == 0 || k + 1 >= len {
        return 0.0;
    }
    let (a, b, c) = (cost(k - 1), cost(k), cost(k + 1));
    let den = a - 2.0 * b + c;
    if a.is_finite() && c.is_finite() && den > 0.0 {
        (0.5 * (a - c) / den).clamp(-0.5, 0.5)
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A frame with a few soft blobs, drawn `shift` pixels from their first places.
    fn scene(width: usize, height: usize, shift: (f32, f32)) -> Vec<u8> {
        let blobs = [(150.0, 110.0, 9.0), (170.0, 125.0, 5.0), (140.0, 130.0, 7.0)];
        let mut rgb = vec![0u8; 3 * width * height];
        for y in 0..height {
            for x in 0..width {
                let mut v = 40.0;
                for (bx, by, r) in blobs {
                    let d2 = (x as f32 - bx - shift.0).powi(2) + (y as f32 - by - shift.1).powi(2);
                    v += 200.0 * (-d2 / (2.0 * r * r)).exp();
                }
                let p = 3 * (y * width + x);
                rgb[p..p + 3].fill(v.min(255.0) as u8);
            }
        }
        rgb
    }

    #[test]
    fn a_patch_is_found_where_the_image_moved_it() {
        let (w, h) = (320, 240);
        let first = scene(w, h, (0.0, 0.0));
        let patch = Patch::cut(&first, w, h, (152.3, 117.6)).unwrap();
        for shift in [(0.0, 0.0), (3.0, -2.0), (-6.5, 4.25), (9.0, 9.0)] {
            let moved = scene(w, h, shift);
            let (u, v) = patch.find(&moved, w, h).unwrap();
            assert!(
                (u - 152.3 - shift.0).abs() < 0.35 && (v - 117.6 - shift.1).abs() < 0.35,
                "moved by {shift:?}: found at ({u}, {v})"
            );
        }
    }

    #[test]
    fn a_patch_is_not_found_in_a_view_it_is_not_in() {
        let (w, h) = (320, 240);
        let first = scene(w, h, (0.0, 0.0));
        let patch = Patch::cut(&first, w, h, (152.3, 117.6)).unwrap();
        // The same view turned half a revolution, and bare table.
        let turned: Vec<u8> = first.chunks_exact(3).rev().flatten().copied().collect();
        assert_eq!(patch.find(&turned, w, h), None);
        assert_eq!(patch.find(&vec![40; 3 * w * h], w, h), None);
        // A flat patch (bare table) matches nothing either.
        let flat = vec![90; 3 * w * h];
        assert_eq!(
            Patch::cut(&flat, w, h, (160.0, 120.0)).unwrap().find(&flat, w, h),
            None
        );
    }

    #[test]
    fn no_patch_is_cut_at_the_frame_edge() {
        let (w, h) = (320, 240);
        let frame = scene(w, h, (0.0, 0.0));
        assert!(Patch::cut(&frame, w, h, (45.0, 120.0)).is_none());
        assert!(Patch::cut(&frame, w, h, (160.0, 195.0)).is_none());
        assert!(Patch::cut(&frame, w, h, (160.0, 120.0)).is_some());
    }
}
