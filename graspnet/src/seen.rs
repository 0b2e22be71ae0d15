//! What a demonstration frame shows where, by colour alone: bare table (and the shadows on
//! it, which share its chromaticity), objects, and objects with the target's colour. For
//! negatives drawn from other demonstrations' frames away from where the target may lie
//! (crate::sampler), and for judging a trained model's answers on them (crate::verify).

use crate::frame::Frame;
use crate::symmetry::table_chroma;

/// How far around a point (px, on either axis) counts as "near" it: a crop centred there
/// shows its neighbourhood to the network's pooled features; the near misses reach as far.
pub const NEAR_PX: usize = 24;
/// Pixels needed within that square for something to be there (not a stray edge pixel).
const SOMETHING_PX: u32 = 12;
/// Chromaticity distance from the table (as crate::symmetry) above which a pixel belongs to
/// an object, and from the target's colour below which it may be the target's.
const OBJECT_CHROMA: f32 = 0.06;
const TARGET_CHROMA: f32 = 0.05;

/// Counts of set pixels in boxes, in constant time: a summed-area table of a mask.
struct Counts {
    width: usize,
    height: usize,
    sums: Vec<u32>,
}

impl Counts {
    fn new(width: usize, height: usize, mask: impl Fn(usize) -> bool) -> Self {
        let w1 = width + 1;
        let mut sums = vec![0u32; w1 * (height + 1)];
        for y in 0..height {
            let mut row = 0;
            for x in 0..width {
                row += mask(y * width + x) as u32;
                sums[(y + 1) * w1 + x + 1] = sums[y * w1 + x + 1] + row;
            }
        }
        Self { width, height, sums }
    }

    /// Set pixels within `r` px of `(u, v)` on both axes (clipped to the frame).
    fn around(&self, (u, v): (f32, f32), r: usize) -> u32 {
        let clip = |c: f32, n: usize| (c.round().max(0.0) as usize).min(n);
        let (x0, x1) = (
            clip(u - r as f32, self.width),
            clip(u + r as f32 + 1.0, self.width),
        );
        let (y0, y1) = (
            clip(v - r as f32, self.height),
            clip(v + r as f32 + 1.0, self.height),
        );
        let w1 = self.width + 1;
        let at = |x: usize, y: usize| self.sums[y * w1 + x] as i64;
        (at(x1, y1) - at(x0, y1) - at(x1, y0) + at(x0, y0)) as u32
    }
}

fn chroma(frame: &Frame, k: usize) -> [f32; 2] {
    let n = frame.width * frame.height;
    let (r, g, b) = (frame.data[k], frame.data[n + k], frame.data[2 * n + k]);
    let s = (r + g + b).max(1e-3);
    [r / s, g / s]
}

fn distance(a: [f32; 2], b: [f32; 2]) -> f32 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

/// A frame's object pixels, and those with the target's colour.
pub struct Seen {
    objects: Counts,
    target_like: Counts,
}

impl Seen {
    /// `target_colour`: the target's mean chromaticity (crate::likeness::object_chroma).
    pub fn of(frame: &Frame, target_colour: [f32; 2]) -> Self {
        let table = table_chroma(frame);
        let (w, h) = (frame.width, frame.height);
        let object = |k| distance(chroma(frame, k), table) > OBJECT_CHROMA;
        Self {
            objects: Counts::new(w, h, object),
            target_like: Counts::new(w, h, |k| {
                object(k) && distance(chroma(frame, k), target_colour) < TARGET_CHROMA
            }),
        }
    }

    /// Nothing but table near `at`.
    pub fn is_table(&self, at: (f32, f32)) -> bool {
        self.objects.around(at, NEAR_PX) < SOMETHING_PX
    }

    /// Something with the target's colour near `at`: the target itself, for all colour says.
    pub fn may_be_target(&self, at: (f32, f32)) -> bool {
        self.target_like.around(at, NEAR_PX) >= SOMETHING_PX
    }
}
