//! Normalised cross-correlation of the demonstration's centre disc over a frame, coarse to fine.
//!
//! The template is the disc of radius `RADIUS` px at the demonstration's image centre (a disc,
//! so that every rotation of it is fully defined), zero-mean per channel and scaled to unit
//! norm. A view's score at a position is the Pearson correlation of the template with the
//! frame's disc there, over the three channels: 1 is a perfect match, brightness and contrast
//! changes do not matter, as GraspNet's augmentation makes them not matter for it.
//!
//! Search: every candidate rotation at every position of an 8x smaller image; then the best
//! rotation and its neighbours in a window at 2x smaller, then at full resolution, where the
//! unrotated view is always scored too, so the controller compares like with like.

use crate::image::Planes;

pub const RADIUS: f32 = 64.0;
/// Downsampling factors of the three search levels.
const LEVELS: [usize; 3] = [8, 2, 1];
/// Half-width of the refinement windows, in pixels of each refining level.
const WINDOW: [i32; 3] = [0, 6, 2];

/// A template at one level and rotation: offsets into the level image and weights.
struct Template {
    offsets: Vec<(i32, i32)>,
    /// Per channel, zero mean, jointly unit norm.
    weights: [Vec<f32>; 3],
    radius: i32,
}

impl Template {
    /// `demo` is the demonstration at this level (downsampled by `f`).
    fn new(demo: &Planes, f: usize, angle_deg: f32) -> Self {
        let r = RADIUS / f as f32;
        let ri = r.floor() as i32;
        let (cu, cv) = ((demo.width as f32 - 1.0) / 2.0, (demo.height as f32 - 1.0) / 2.0);
        let (s, c) = angle_deg.to_radians().sin_cos();
        let mut offsets = Vec::new();
        let mut weights: [Vec<f32>; 3] = Default::default();
        for dy in -ri..=ri {
            for dx in -ri..=ri {
                if ((dx * dx + dy * dy) as f32) > r * r {
                    continue;
                }
                offsets.push((dx, dy));
                // The view turned by `angle`: frame point R(angle) * (dx, dy) from the centre,
                // as GraspNet's rotated crops are defined.
                let (ox, oy) = (dx as f32, dy as f32);
                let (u, v) = (cu + c * ox - s * oy, cv + s * ox + c * oy);
                for (ch, w) in weights.iter_mut().enumerate() {
                    w.push(demo.sample(ch, u, v));
                }
            }
        }
        let mut norm = 0.0;
        for w in &mut weights {
            let mean = w.iter().sum::<f32>() / w.len() as f32;
            w.iter_mut().for_each(|x| *x -= mean);
            norm += w.iter().map(|x| x * x).sum::<f32>();
        }
        let norm = norm.sqrt().max(1e-12);
        weights
            .iter_mut()
            .for_each(|w| w.iter_mut().for_each(|x| *x /= norm));
        Self {
            offsets,
            weights,
            radius: ri,
        }
    }

    /// Correlation at level-image position (x, y); the disc must lie inside the image.
    fn score(&self, img: &Planes, x: i32, y: i32) -> f32 {
        let n = img.width * img.height;
        let (mut dot, mut energy) = (0.0, 0.0);
        for ch in 0..3 {
            let plane = &img.data[ch * n..(ch + 1) * n];
            let (mut s, mut s2, mut d) = (0.0f32, 0.0f32, 0.0f32);
            for (&(dx, dy), &w) in self.offsets.iter().zip(&self.weights[ch]) {
                let p = plane[((y + dy) as usize) * img.width + (x + dx) as usize];
                s += p;
                s2 += p * p;
                d += w * p;
            }
            dot += d;
            energy += s2 - s * s / self.offsets.len() as f32;
        }
        if energy <= 1e-9 { 0.0 } else { dot / energy.sqrt() }
    }

    fn fits(&self, img: &Planes, x: i32, y: i32) -> bool {
        x >= self.radius
            && y >= self.radius
            && x + self.radius < img.width as i32
            && y + self.radius < img.height as i32
    }
}

pub struct Matcher {
    rotations: Vec<f32>,
    /// templates[level][rotation]
    templates: Vec<Vec<Template>>,
}

/// One rotation's best match, in full-resolution pixels.
#[derive(Debug, Clone, Copy)]
pub struct Match {
    pub rotation: usize,
    pub score: f32,
    pub u: f32,
    pub v: f32,
}

impl Matcher {
    pub fn new(demo: &Planes, rotations: Vec<f32>) -> Self {
        let templates = LEVELS
            .iter()
            .map(|&f| {
                let level = demo.downsample(f);
                rotations.iter().map(|&a| Template::new(&level, f, a)).collect()
            })
            .collect();
        Self { rotations, templates }
    }

    pub fn rotations(&self) -> &[f32] {
        &self.rotations
    }

    /// The unrotated view's scores over the whole frame at the coarsest level (for overlays):
    /// (width, height, values, stride, offset).
    pub fn map(&self, frame: &Planes) -> (usize, usize, Vec<f32>, f32, f32) {
        let f = LEVELS[0];
        let img = frame.downsample(f);
        let t = &self.templates[0][0];
        let r = t.radius;
        let (w, h) = (
            (img.width as i32 - 2 * r).max(0),
            (img.height as i32 - 2 * r).max(0),
        );
        let mut values = Vec::with_capacity((w * h) as usize);
        for y in 0..h {
            for x in 0..w {
                values.push(t.score(&img, x + r, y + r).max(0.0));
            }
        }
        let offset = f as f32 * r as f32 + (f as f32 - 1.0) / 2.0;
        (w as usize, h as usize, values, f as f32, offset)
    }

    /// Coarse to fine; returns the full-resolution matches of the rotations scored last (the
    /// unrotated view first).
    pub fn search(&self, frame: &Planes) -> Vec<Match> {
        let levels: Vec<Planes> = LEVELS.iter().map(|&f| frame.downsample(f)).collect();
        // Level 0: every rotation everywhere.
        let mut best = (0usize, f32::MIN, 0i32, 0i32);
        for (ri, t) in self.templates[0].iter().enumerate() {
            let img = &levels[0];
            for y in t.radius..img.height as i32 - t.radius {
                for x in t.radius..img.width as i32 - t.radius {
                    let s = t.score(img, x, y);
                    if s > best.1 {
                        best = (ri, s, x, y);
                    }
                }
            }
        }
        let (mut rot, mut x, mut y) = (best.0, best.2, best.3);
        let mut last = Vec::new();
        for li in 1..LEVELS.len() {
            let scale = (LEVELS[li - 1] / LEVELS[li]) as i32;
            let (cx, cy) = (x * scale + scale / 2, y * scale + scale / 2);
            let mut set = self.neighbours(rot);
            if li == LEVELS.len() - 1 && !set.contains(&0) {
                set.insert(0, 0);
            }
            last = set
                .iter()
                .map(|&ri| self.refine(&levels[li], li, ri, cx, cy))
                .collect();
            let top = last
                .iter()
                .max_by(|a, b| a.1.total_cmp(&b.1))
                .expect("a rotation");
            (rot, x, y) = (top.0, top.2, top.3);
        }
        let f = LEVELS[LEVELS.len() - 1] as f32;
        last.iter()
            .map(|&(ri, score, x, y)| {
                let (su, sv) = self.subpixel(&levels[LEVELS.len() - 1], ri, x, y);
                Match {
                    rotation: ri,
                    score,
                    u: (x as f32 + su) * f,
                    v: (y as f32 + sv) * f,
                }
            })
            .collect()
    }

    /// The rotation and its two neighbours in angle.
    fn neighbours(&self, ri: usize) -> Vec<usize> {
        let a = self.rotations[ri];
        let mut by_distance: Vec<usize> = (0..self.rotations.len()).collect();
        by_distance.sort_by(|&i, &j| {
            (self.rotations[i] - a)
                .abs()
                .total_cmp(&(self.rotations[j] - a).abs())
        });
        by_distance.truncate(3);
        by_distance.sort_by_key(|&i| i != 0);
        by_distance
    }

    fn refine(&self, img: &Planes, level: usize, ri: usize, cx: i32, cy: i32) -> (usize, f32, i32, i32) {
        let t = &self.templates[level][ri];
        let wdw = WINDOW[level];
        let mut best = (ri, f32::MIN, cx, cy);
        for y in cy - wdw..=cy + wdw {
            for x in cx - wdw..=cx + wdw {
                if t.fits(img, x, y) {
                    let s = t.score(img, x, y);
                    if s > best.1 {
                        best = (ri, s, x, y);
                    }
                }
            }
        }
        best
    }

    /// Parabolic fit through the peak and its neighbours, per axis.
    fn subpixel(&self, img: &Planes, ri: usize, x: i32, y: i32) -> (f32, f32) {
        let t = &self.templates[LEVELS.len() - 1][ri];
        let s = |x: i32, y: i32| {
            if t.fits(img, x, y) {
                t.score(img, x, y)
            } else {
                f32::NAN
            }
        };
        let fit = |a: f32, b: f32, c: f32| {
            let den = a - 2.0 * b + c;
            if den.is_finite() && den < 0.0 {
                (0.5 * (a - c) / den).clamp(-0.5, 0.5)
            } else {
                0.0
            }
        };
        let c = s(x, y);
        (fit(s(x - 1, y), c, s(x + 1, y)), fit(s(x, y - 1), c, s(x, y + 1)))
    }
}
