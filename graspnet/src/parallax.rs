//! The demonstration frame as the camera sees it from off to one side (beyond the paper): the
//! object's top face where it was, its base, its shadow and the table shifted towards the view's
//! centre, and the walls between them in the object's colour, darker.
//!
//! Why: the demonstration is taken straight above the object, where no wall shows. A pick's
//! first view has the object up to 8 cm off its centre, and there the top of a block stands
//! out from its base: seen from a camera `h` above the table, the top of a block `H` tall lies
//! `H / h` of its distance from the view's centre further out than its base (40 mm under the
//! wrist camera at the hover height, 0.395 m: 14 px at 137 px off the centre). The near walls
//! show as a dark band on the centre's side. Every first answer the models got wrong on the
//! development scenes had the block 96 px or more off the centre (docs/graspnet.md).
//!
//! How: the view is given by how far the base lies from the top face (`lean`, px, frame
//! axes). A point on the top face (crate::segment) is read as it is. A point the object's
//! outline passes over when it slides from the top to the base is a wall: the top's mean
//! colour, darkened by `shade` (the walls in the cell's renders are flat). Any other point is
//! the table, read from where it lay in the demonstration: `lean` back. So a leaning crop is
//! two plain crops (the frame as it is, and `lean` back) and a wall colour, chosen per pixel
//! by the segment and its slide, both as bit rows: a few times a plain crop's cost, on the
//! sample thread beside every training step.

use crate::frame::{Frame, crop_into};
use crate::model::{CROP, CROP_CENTRE};
use crate::segment::Segment;

/// One bit a mask cell: `CROP` columns in a row.
type Row = u128;
const _: () = assert!(CROP == Row::BITS as usize);

pub struct Parallax {
    object: Segment,
    top: Vec<Row>,
    /// The rows and columns of `top` with cells on it: (first row, last row), (first column,
    /// last column).
    rows: (usize, usize),
    columns: (usize, usize),
    /// The top's mean colour, away from its edge.
    colour: [f32; 3],
}

impl Parallax {
    /// None where no object is segmented at the frame centre (nothing stands up).
    pub fn new(frame: &Frame) -> Option<Self> {
        let object = Segment::new(frame)?;
        let top: Vec<Row> = object
            .mask()
            .chunks(CROP)
            .map(|row| {
                row.iter()
                    .enumerate()
                    .fold(0, |r, (x, &m)| r | (Row::from(m) << x))
            })
            .collect();
        // The cells whose four neighbours 2 px away are on the top too.
        let inner = |y: usize, x: usize| {
            let on = |y: usize, x: usize| top.get(y).is_some_and(|r| x < CROP && r >> x & 1 == 1);
            on(y, x) && on(y + 2, x) && on(y.wrapping_sub(2), x) && on(y, x + 2) && on(y, x.wrapping_sub(2))
        };
        let (cu, cv) = object.centre();
        let mut crop = vec![0.0; 3 * CROP * CROP];
        crop_into(frame, cu, cv, 0.0, &mut crop);
        let cells: Vec<usize> = (0..CROP * CROP).filter(|&k| inner(k / CROP, k % CROP)).collect();
        let cells = if cells.is_empty() {
            (0..CROP * CROP).filter(|&k| object.mask()[k]).collect()
        } else {
            cells
        };
        let n = CROP * CROP;
        let colour =
            [0, 1, 2].map(|ch| cells.iter().map(|&k| crop[ch * n + k]).sum::<f32>() / cells.len() as f32);
        let rows = (
            top.iter().position(|&r| r != 0)?,
            top.iter().rposition(|&r| r != 0)?,
        );
        let any = top.iter().fold(0, |a, &r| a | r);
        let columns = (
            any.trailing_zeros() as usize,
            Row::BITS as usize - 1 - any.leading_zeros() as usize,
        );
        Some(Self {
            object,
            top,
            rows,
            columns,
            colour,
        })
    }

    /// The cells the outline passes over sliding from the top (exclusive) to `lean` from it.
    fn slide(&self, lean: (f32, f32)) -> Vec<Row> {
        let steps = lean.0.abs().max(lean.1.abs()).ceil() as usize;
        let mut swept = vec![0; CROP];
        for i in 1..=steps {
            let t = i as f32 / steps as f32;
            let (sx, sy) = ((t * lean.0).round() as i64, (t * lean.1).round() as i64);
            for (y, row) in swept.iter_mut().enumerate() {
                let from = y as i64 - sy;
                let Some(&src) = usize::try_from(from).ok().and_then(|f| self.top.get(f)) else {
                    continue;
                };
                *row |= match sx >= 0 {
                    true => src.checked_shl(sx as u32).unwrap_or(0),
                    false => src.checked_shr((-sx) as u32).unwrap_or(0),
                };
            }
        }
        swept
    }

    /// Writes the crop at `(cu, cv)` turned `angle_deg` (as `crop_into`) of the frame seen with
    /// the base `lean` px from the top face and the walls at `shade` of the top's brightness
    /// into `out`.
    pub fn crop_into(
        &self,
        frame: &Frame,
        (cu, cv): (f32, f32),
        angle_deg: f32,
        lean: (f32, f32),
        shade: f32,
        out: &mut [f32],
    ) {
        if lean == (0.0, 0.0) {
            return crop_into(frame, cu, cv, angle_deg, out);
        }
        // The table everywhere, then the object and its walls where they stand.
        crop_into(frame, cu - lean.0, cv - lean.1, angle_deg, out);
        let pad = lean.0.abs().max(lean.1.abs()).ceil() as usize + 1;
        let (x0, x1) = (self.columns.0.saturating_sub(pad), self.columns.1 + pad);
        let (y0, y1) = (self.rows.0.saturating_sub(pad), self.rows.1 + pad);
        // Cells to frame: the segment's crop is centred where the frame's centre is.
        let (ou, ov) = (
            self.object.centre().0 - CROP_CENTRE,
            self.object.centre().1 - CROP_CENTRE,
        );
        let (mid_u, mid_v) = (ou + (x0 + x1) as f32 / 2.0, ov + (y0 + y1) as f32 / 2.0);
        let reach = ((x1 - x0).pow(2) + (y1 - y0).pow(2)) as f32;
        let corner = CROP as f32 * std::f32::consts::SQRT_2;
        if (cu - mid_u).hypot(cv - mid_v) > (reach.sqrt() + corner) / 2.0 {
            return; // The crop does not reach the object.
        }
        let swept = self.slide(lean);
        let wall = self.colour.map(|c| c * shade);
        let bit = |rows: &[Row], (x, y): (usize, usize)| rows[y] >> x & 1 == 1;
        let (s, c) = angle_deg.to_radians().sin_cos();
        // The crop's pixels that can see the box: its corners turned back into the crop.
        let (mut lo, mut hi) = ((f32::MAX, f32::MAX), (f32::MIN, f32::MIN));
        for (x, y) in [(x0, y0), (x1, y0), (x0, y1), (x1, y1)] {
            let (du, dv) = (ou + x as f32 - cu, ov + y as f32 - cv);
            let (dx, dy) = (c * du - s * dv, s * du + c * dv);
            (lo, hi) = ((lo.0.min(dx), lo.1.min(dy)), (hi.0.max(dx), hi.1.max(dy)));
        }
        let span = |lo: f32, hi: f32| {
            let first = (lo + CROP_CENTRE - 1.0).max(0.0) as usize;
            first..((hi + CROP_CENTRE + 2.0).clamp(0.0, CROP as f32) as usize)
        };
        let n = CROP * CROP;
        SCRATCH.with_borrow_mut(|(at, us, vs, top)| {
            at.clear();
            us.clear();
            vs.clear();
            for i in span(lo.1, hi.1) {
                let dy = i as f32 - CROP_CENTRE;
                for j in span(lo.0, hi.0) {
                    let dx = j as f32 - CROP_CENTRE;
                    let (u, v) = (cu + c * dx + s * dy, cv - s * dx + c * dy);
                    let Some(cell) = self.object.cell(u, v) else {
                        continue;
                    };
                    let k = i * CROP + j;
                    if bit(&self.top, cell) {
                        at.push(k);
                        us.push(u);
                        vs.push(v);
                    } else if bit(&swept, cell) {
                        for (ch, w) in wall.iter().enumerate() {
                            out[ch * n + k] = *w;
                        }
                    }
                }
            }
            // The top face as the frame shows it, at those pixels only.
            top.resize(3 * at.len(), 0.0);
            let (r, rest) = top.split_at_mut(at.len());
            let (g, b) = rest.split_at_mut(at.len());
            frame.sample_points(us, vs, [r, g, b]);
            for (m, &k) in at.iter().enumerate() {
                for ch in 0..3 {
                    out[ch * n + k] = top[ch * at.len() + m];
                }
            }
        });
    }
}

type Scratch = (Vec<usize>, Vec<f32>, Vec<f32>, Vec<f32>);

thread_local! {
    /// The top face's pixels (where in the crop, and the frame points) and their colours: one
    /// set a sample thread, not an allocation a sample.
    static SCRATCH: std::cell::RefCell<Scratch> =
        const { std::cell::RefCell::new((Vec::new(), Vec::new(), Vec::new(), Vec::new())) };
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::segment::fixture::{at, block_with_shadow};

    fn scene() -> Frame {
        block_with_shadow(15.0)
    }

    #[test]
    fn no_lean_is_the_plain_crop() {
        let f = scene();
        let p = Parallax::new(&f).unwrap();
        let (mut a, mut b) = (vec![0.0; 3 * CROP * CROP], vec![0.0; 3 * CROP * CROP]);
        p.crop_into(&f, f.centre(), 7.0, (0.0, 0.0), 0.3, &mut a);
        crop_into(&f, f.centre().0, f.centre().1, 7.0, &mut b);
        assert_eq!(a, b);
    }

    #[test]
    fn a_view_from_the_left_shows_the_left_wall_and_moves_the_table() {
        let f = scene();
        let p = Parallax::new(&f).unwrap();
        let mut out = vec![0.0; 3 * CROP * CROP];
        // Seen from a camera to the left: the base lies 10 px left of the top.
        p.crop_into(&f, f.centre(), 0.0, (-10.0, 0.0), 0.3, &mut out);
        // The top face where it was, red as it was.
        assert!(at(&out, 0, 0.0, 0.0) > 0.85 && at(&out, 1, 0.0, 0.0) < 0.15);
        assert!(at(&out, 0, 13.0, 0.0) > 0.85);
        // A wall 10 px wide to its left: red at 0.3 of the top.
        for x in [-24.0, -20.0, -17.0] {
            let (r, g) = (at(&out, 0, x, 0.0), at(&out, 1, x, 0.0));
            assert!((r - 0.27).abs() < 0.02 && (g - 0.03).abs() < 0.02, "{x}: {r} {g}");
        }
        // Beyond it, the table.
        assert!((at(&out, 1, -28.0, 0.0) - 0.5).abs() < 1e-3);
        // The shadow moved left with the table: it begins at the top's right edge, 10 px
        // sooner, and ends 10 px sooner too.
        assert!((at(&out, 1, 16.0, 0.0) - 0.2).abs() < 1e-3);
        assert!((at(&out, 1, 22.0, 0.0) - 0.5).abs() < 1e-3, "shadow not moved");
        // Nothing dark beside the top face, off the slide.
        assert!((at(&out, 1, 0.0, -20.0) - 0.5).abs() < 1e-3);
    }
}
