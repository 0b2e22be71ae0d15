//! Is what lies at a place of a frame shaped and coloured like the taught object? The
//! object's outline and colour in its demonstration frame (crate::symmetry's segment: the
//! connected region at the centre that differs from the table's chromaticity, so shadows do
//! not count) against the segment at that place of another frame, turned and shifted to fit
//! best. A pick checks it before it descends: a servo that aligned on a look-alike (the red
//! cuboid for the red cube: the same colour, half as long again) is stopped there, before
//! anything is grasped.

use crate::frame::Frame;
use crate::model::CROP;
use crate::symmetry::{object_mask_near, table_chroma};

/// Segments smaller than this many pixels are nothing.
const MIN_PIXELS: usize = 50;
/// The turns searched around the expected one, and the shifts (px) around the centroids.
const TURN_STEP: f32 = 2.0;
const SHIFT_PX: i32 = 3;
/// The segment is the object nearest the place within this (px): a servo aligned at the edge
/// of the cross (a map peak on an arm) had a gap between two arms under the camera's centre.
const SEED_REACH_PX: f32 = 8.0;

#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Likeness {
    /// The best intersection over union of the two outlines.
    pub iou: f32,
    /// At which turn of the view (degrees) it was found.
    pub turn_deg: f32,
    /// How far the view's segment lies from where the demonstration's lies (px, centroid to
    /// centroid, the view turned as found): a servo aligned beside the object shows it off
    /// the place it was taught at.
    pub offset_px: f32,
    /// Where the demonstration's grasp point (its frame's centre) lies in the view, relative
    /// to the place compared at, in the view's pixels (u right, v down): the segment's
    /// centroid less the demonstration's, turned back into the view. What a servo that
    /// aligned beside the object has left to move (crate::outline users: the pick's
    /// `centre_on`).
    pub grasp_shift_px: [f32; 2],
    /// Distance of the two segments' mean chromaticities (r, g of r+g+b).
    pub colour_distance: f32,
    /// Pixels of the two segments.
    pub demo_pixels: usize,
    pub view_pixels: usize,
}

/// The segment at a place: its mask (crop-sized), pixel count, centroid and mean chromaticity.
struct Segment {
    mask: Vec<bool>,
    pixels: usize,
    centroid: (f32, f32),
    chroma: [f32; 2],
}

fn segment(frame: &Frame, at: (f32, f32), angle: f32) -> Segment {
    let mask = object_mask_near(frame, table_chroma(frame), at.0, at.1, angle, SEED_REACH_PX);
    let mut crop = vec![0.0; 3 * CROP * CROP];
    crate::frame::crop_into(frame, at.0, at.1, angle, &mut crop);
    let n = CROP * CROP;
    let (mut sx, mut sy, mut rgb, mut pixels) = (0.0, 0.0, [0.0f32; 3], 0);
    for k in (0..n).filter(|&k| mask[k]) {
        sx += (k % CROP) as f32;
        sy += (k / CROP) as f32;
        for (c, v) in rgb.iter_mut().enumerate() {
            *v += crop[c * n + k];
        }
        pixels += 1;
    }
    let p = pixels.max(1) as f32;
    let s = (rgb[0] + rgb[1] + rgb[2]).max(1e-6);
    Segment {
        mask,
        pixels,
        centroid: (sx / p, sy / p),
        chroma: [rgb[0] / s, rgb[1] / s],
    }
}

/// Intersection over union of `a` and `b` shifted by (dx, dy) pixels.
fn iou_shifted(a: &[bool], b: &[bool], dx: i32, dy: i32) -> f32 {
    let (mut inter, mut a_n, mut b_n) = (0usize, 0usize, 0usize);
    for (k, &av) in a.iter().enumerate() {
        let (x, y) = ((k % CROP) as i32, (k / CROP) as i32);
        let (bx, by) = (x - dx, y - dy);
        let inside = (0..CROP as i32).contains(&bx) && (0..CROP as i32).contains(&by);
        let bv = inside && b[by as usize * CROP + bx as usize];
        inter += (av && bv) as usize;
        a_n += av as usize;
        b_n += bv as usize;
    }
    let union = a_n + b_n - inter;
    if union == 0 {
        0.0
    } else {
        inter as f32 / union as f32
    }
}

/// The taught object (at the centre of `demo`) against what lies at `at` in `view`, which
/// should be the object turned by about `turn_deg` (as the frames show it), give or take
/// `slack_deg`. None when either shows nothing there that differs from the table.
pub fn compare(
    demo: &Frame,
    view: &Frame,
    at: (f32, f32),
    turn_deg: f32,
    slack_deg: f32,
) -> Option<Likeness> {
    let taught = segment(demo, demo.centre(), 0.0);
    if taught.pixels < MIN_PIXELS {
        return None;
    }
    let steps = (slack_deg / TURN_STEP).ceil() as i32;
    let mut best: Option<Likeness> = None;
    for k in -steps..=steps {
        let angle = turn_deg + k as f32 * TURN_STEP;
        let seen = segment(view, at, angle);
        if seen.pixels < MIN_PIXELS {
            continue;
        }
        // Centroid on centroid, then a few pixels either way: the servo centres the view
        // within a few pixels, and a segment's edge pixels come and go.
        let (cx, cy) = (
            (taught.centroid.0 - seen.centroid.0).round() as i32,
            (taught.centroid.1 - seen.centroid.1).round() as i32,
        );
        // A crop pixel (x, y) samples the view at `at + M (x, y) - pivot`, M the turn as
        // frame::crop_into applies it; the grasp point is where the taught centroid's
        // difference from the seen one puts it.
        let (s, c) = angle.to_radians().sin_cos();
        let (ex, ey) = (
            seen.centroid.0 - taught.centroid.0,
            seen.centroid.1 - taught.centroid.1,
        );
        let grasp_shift_px = [c * ex + s * ey, -s * ex + c * ey];
        for dy in -SHIFT_PX..=SHIFT_PX {
            for dx in -SHIFT_PX..=SHIFT_PX {
                let iou = iou_shifted(&taught.mask, &seen.mask, cx + dx, cy + dy);
                if best.is_none_or(|b| iou > b.iou) {
                    best = Some(Likeness {
                        iou,
                        turn_deg: angle,
                        offset_px: (taught.centroid.0 - seen.centroid.0)
                            .hypot(taught.centroid.1 - seen.centroid.1),
                        grasp_shift_px,
                        colour_distance: (taught.chroma[0] - seen.chroma[0])
                            .hypot(taught.chroma[1] - seen.chroma[1]),
                        demo_pixels: taught.pixels,
                        view_pixels: seen.pixels,
                    });
                }
            }
        }
    }
    best
}

/// The mean chromaticity of a whole frame's centre (a disc of a quarter of its height): what
/// fills the wrist camera when the gripper holds an object, seen from a few centimetres.
pub fn centre_colour(frame: &Frame) -> [f32; 2] {
    let (cu, cv) = frame.centre();
    let r = frame.height as f32 / 4.0;
    let n = frame.width * frame.height;
    let mut rgb = [0.0f32; 3];
    for y in 0..frame.height {
        for x in 0..frame.width {
            if (x as f32 - cu).hypot(y as f32 - cv) <= r {
                let k = y * frame.width + x;
                for (c, v) in rgb.iter_mut().enumerate() {
                    *v += frame.data[c * n + k];
                }
            }
        }
    }
    let s = (rgb[0] + rgb[1] + rgb[2]).max(1e-6);
    [rgb[0] / s, rgb[1] / s]
}
