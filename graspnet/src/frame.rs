//! A camera frame as the network sees it, and rotated crops of it.
//!
//! Crop geometry: crop pixel (i, j) of a crop at `(cu, cv)` turned `angle` degrees samples the
//! frame at `(cu, cv) + R(angle) * (j - CROP_CENTRE, i - CROP_CENTRE)`, where R turns
//! counter-clockwise as the image is seen (u right, v down). So a crop at angle a shows the
//! frame's content turned clockwise by a: an object turned a degrees counter-clockwise in the
//! frame appears upright in the crop at angle a. CROP_CENTRE is the centre of the network's
//! receptive field in the crop (see model.rs), so the crop's sample point is exactly what a map
//! cell of the full-frame activation map is centred on.
//!
//! Sampling is bilinear. Outside the frame the image is mirrored (symmetric, the edge pixel
//! repeated): a crop near the border sees mirrored table, not a flat colour the network could
//! learn as "negative". Positives (centre crops) never reach the border.

use crate::bilinear::{self, BLOCK};
use crate::model::{CROP, CROP_CENTRE};

#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    pub width: usize,
    pub height: usize,
    /// Planar RGB in [0, 1]: all of R, then G, then B.
    pub data: Vec<f32>,
}

impl Frame {
    pub fn from_rgb8(img: &image::RgbImage) -> Self {
        let (w, h) = (img.width() as usize, img.height() as usize);
        let mut data = vec![0.0; 3 * w * h];
        for (i, p) in img.pixels().enumerate() {
            for c in 0..3 {
                data[c * w * h + i] = p[c] as f32 / 255.0;
            }
        }
        Self {
            width: w,
            height: h,
            data,
        }
    }

    pub fn to_rgb8(&self) -> image::RgbImage {
        let n = self.width * self.height;
        image::RgbImage::from_fn(self.width as u32, self.height as u32, |x, y| {
            let i = y as usize * self.width + x as usize;
            image::Rgb(std::array::from_fn(|c| {
                (self.data[c * n + i].clamp(0.0, 1.0) * 255.0).round() as u8
            }))
        })
    }

    /// The centre of the frame in pixel coordinates (pixel (0, 0) is the centre of the top-left
    /// pixel): where the demonstrated grasp point is.
    pub fn centre(&self) -> (f32, f32) {
        ((self.width as f32 - 1.0) / 2.0, (self.height as f32 - 1.0) / 2.0)
    }
}

/// Mirror index into [0, n): ... 2 1 0 | 0 1 2 ... n-1 | n-1 n-2 ...
#[inline]
fn reflect(i: i64, n: i64) -> usize {
    // Nearly every sample lies inside: no division for those.
    if (0..n).contains(&i) {
        return i as usize;
    }
    let period = 2 * n;
    let m = i.rem_euclid(period);
    (if m >= n { period - 1 - m } else { m }) as usize
}

/// Writes the `CROP`x`CROP` crop at `(cu, cv)` turned `angle_deg` into `out` (planar RGB).
pub fn crop_into(frame: &Frame, cu: f32, cv: f32, angle_deg: f32, out: &mut [f32]) {
    let pivot = (CROP_CENTRE, CROP_CENTRE);
    frame.resample((cu, cv), angle_deg, (CROP, CROP), pivot, bilinear::best(), out);
}

impl Frame {
    /// The whole frame turned `angle_deg` about its centre, as `crop_into` turns a crop: pixel
    /// (x, y) samples `centre + R(angle) * ((x, y) - centre)`. Map cell (i, j) of the turned
    /// frame sees what the crop at that cell's frame point, turned `angle_deg`, sees.
    pub fn turned(&self, angle_deg: f32) -> Frame {
        let (cu, cv) = self.centre();
        let mut data = vec![0.0; self.data.len()];
        let size = (self.width, self.height);
        self.resample((cu, cv), angle_deg, size, (cu, cv), bilinear::best(), &mut data);
        Frame {
            width: self.width,
            height: self.height,
            data,
        }
    }

    /// Writes `out` (planar RGB, `width` x `height`): its pixel `(x, y)` samples this frame at
    /// `(cu, cv) + R(angle) * ((x, y) - pivot)`, counter-clockwise as seen with v pointing
    /// down. Rows go [`bilinear::BLOCK`] pixels at a time through `kernel`.
    fn resample(
        &self,
        (cu, cv): (f32, f32),
        angle_deg: f32,
        (width, height): (usize, usize),
        pivot: (f32, f32),
        kernel: bilinear::Kernel,
        out: &mut [f32],
    ) {
        let (s, c) = angle_deg.to_radians().sin_cos();
        let n = width * height;
        let (r, rest) = out.split_at_mut(n);
        let (g, b) = rest.split_at_mut(n);
        let (mut us, mut vs) = ([0f32; BLOCK], [0f32; BLOCK]);
        let mut pixel = [0f32; 3];
        for y in 0..height {
            let dy = y as f32 - pivot.1;
            let row = y * width;
            let mut x = 0;
            while x + BLOCK <= width {
                for l in 0..BLOCK {
                    let dx = (x + l) as f32 - pivot.0;
                    (us[l], vs[l]) = (cu + c * dx + s * dy, cv - s * dx + c * dy);
                }
                let at = row + x..row + x + BLOCK;
                kernel(
                    self,
                    &us,
                    &vs,
                    [&mut r[at.clone()], &mut g[at.clone()], &mut b[at]],
                );
                x += BLOCK;
            }
            for x in x..width {
                let dx = x as f32 - pivot.0;
                self.bilinear(cu + c * dx + s * dy, cv - s * dx + c * dy, &mut pixel);
                (r[row + x], g[row + x], b[row + x]) = (pixel[0], pixel[1], pixel[2]);
            }
        }
    }

    /// Samples the frame at each point `(us[k], vs[k])` into `out[channel][k]`, as a crop
    /// does (bilinear, mirrored outside), [`bilinear::BLOCK`] points at a time.
    pub fn sample_points(&self, us: &[f32], vs: &[f32], out: [&mut [f32]; 3]) {
        let [r, g, b] = out;
        let kernel = bilinear::best();
        let whole = us.len() / BLOCK * BLOCK;
        for at in (0..whole).step_by(BLOCK) {
            let block = at..at + BLOCK;
            let u: &[f32; BLOCK] = us[block.clone()].try_into().expect("a block");
            let v: &[f32; BLOCK] = vs[block.clone()].try_into().expect("a block");
            kernel(
                self,
                u,
                v,
                [&mut r[block.clone()], &mut g[block.clone()], &mut b[block]],
            );
        }
        let mut pixel = [0f32; 3];
        for k in whole..us.len() {
            self.bilinear(us[k], vs[k], &mut pixel);
            (r[k], g[k], b[k]) = (pixel[0], pixel[1], pixel[2]);
        }
    }

    /// Where point `(x, y)` of `self.turned(angle_deg)` lies in this frame.
    pub fn point_of_turned(&self, angle_deg: f32, (x, y): (f32, f32)) -> (f32, f32) {
        let (s, c) = angle_deg.to_radians().sin_cos();
        let (cu, cv) = self.centre();
        let (dx, dy) = (x - cu, y - cv);
        (cu + c * dx + s * dy, cv - s * dx + c * dy)
    }
}

impl Frame {
    /// The frame at `(u, v)`, bilinear, mirrored outside.
    #[inline]
    pub fn bilinear(&self, u: f32, v: f32, out: &mut [f32; 3]) {
        let (w, h) = (self.width as i64, self.height as i64);
        let plane = self.width * self.height;
        let (u0, v0) = (floor(u), floor(v));
        let (fu, fv) = (u - u0 as f32, v - v0 as f32);
        let (x0, x1) = (reflect(u0, w), reflect(u0 + 1, w));
        let (y0, y1) = (reflect(v0, h), reflect(v0 + 1, h));
        let (a, b) = (y0 * self.width, y1 * self.width);
        for (p, o) in self.data.chunks_exact(plane).zip(out) {
            let top = p[a + x0] + (p[a + x1] - p[a + x0]) * fu;
            let bottom = p[b + x0] + (p[b + x1] - p[b + x0]) * fu;
            *o = top + (bottom - top) * fv;
        }
    }
}

/// `x.floor()` as an integer, for the sample coordinates' range. `f32::floor` is a library
/// call on the baseline x86-64 target; it was 4% of a training's time.
#[inline]
fn floor(x: f32) -> i64 {
    let t = x as i64;
    if (t as f32) > x { t - 1 } else { t }
}

/// Brightness and contrast as the paper perturbs every sample: contrast scales the deviation
/// from the crop's mean, brightness scales the result; clamped to [0, 1].
pub fn brightness_contrast(pixels: &mut [f32], brightness: f32, contrast: f32) {
    let mean = mean(pixels);
    for p in pixels {
        *p = (((*p - mean) * contrast + mean) * brightness).clamp(0.0, 1.0);
    }
}

/// The mean, summed in 16 interleaved running sums: a single running sum waits for each add
/// before the next (with the normalisation's multiplication in `Sampler::render`, a batch of
/// 64 crops went from 4.2 to 3.5 ms).
pub fn mean(values: &[f32]) -> f32 {
    let mut sums = [0f32; 16];
    let blocks = values.chunks_exact(16);
    let rest: f32 = blocks.remainder().iter().sum();
    for block in blocks {
        for (s, v) in sums.iter_mut().zip(block) {
            *s += v;
        }
    }
    (sums.iter().sum::<f32>() + rest) / values.len() as f32
}

#[cfg(test)]
mod tests {
    use super::*;

    fn gradient_frame() -> Frame {
        let (w, h) = (200, 150);
        let mut data = vec![0.0; 3 * w * h];
        for y in 0..h {
            for x in 0..w {
                data[y * w + x] = x as f32 / w as f32;
                data[w * h + y * w + x] = y as f32 / h as f32;
            }
        }
        Frame {
            width: w,
            height: h,
            data,
        }
    }

    #[test]
    fn unrotated_crop_is_a_window_of_the_frame() {
        let f = gradient_frame();
        let mut out = vec![0.0; 3 * CROP * CROP];
        crop_into(&f, 100.0, 75.0, 0.0, &mut out);
        // crop pixel (CROP_CENTRE, CROP_CENTRE) is frame pixel (100, 75)
        let k = CROP_CENTRE as usize * CROP + CROP_CENTRE as usize;
        assert!((out[k] - 100.0 / 200.0).abs() < 1e-6);
        assert!((out[CROP * CROP + k] - 75.0 / 150.0).abs() < 1e-6);
    }

    #[test]
    fn a_quarter_turn_counter_clockwise() {
        let f = gradient_frame();
        let mut out = vec![0.0; 3 * CROP * CROP];
        crop_into(&f, 100.0, 75.0, 90.0, &mut out);
        // one pixel right of the crop centre samples one pixel *up* in the frame
        let k = CROP_CENTRE as usize * CROP + CROP_CENTRE as usize + 1;
        assert!((out[CROP * CROP + k] - 74.0 / 150.0).abs() < 1e-5);
        assert!((out[k] - 100.0 / 200.0).abs() < 1e-5);
    }

    #[test]
    fn a_turned_frame_is_what_turned_crops_see() {
        let f = gradient_frame();
        let t = f.turned(30.0);
        let mut crop = vec![0.0; 3 * CROP * CROP];
        // the crop at the frame point of turned pixel (x, y), turned 30 degrees, has that
        // pixel at its centre
        let (x, y) = (9usize, 5usize);
        let (u, v) = f.point_of_turned(30.0, (x as f32, y as f32));
        crop_into(&f, u, v, 30.0, &mut crop);
        let c = CROP_CENTRE as usize;
        let n = f.width * f.height;
        for ch in 0..3 {
            let a = crop[ch * CROP * CROP + c * CROP + c];
            let b = t.data[ch * n + y * f.width + x];
            assert!((a - b).abs() < 1e-5, "channel {ch}: {a} vs {b}");
        }
    }

    #[test]
    fn border_is_mirrored() {
        assert_eq!(reflect(-1, 5), 0);
        assert_eq!(reflect(-2, 5), 1);
        assert_eq!(reflect(5, 5), 4);
        assert_eq!(reflect(6, 5), 3);
        assert_eq!(reflect(12, 5), 2);
    }

    #[test]
    fn brightness_and_contrast_act_as_documented() {
        let mut p = vec![0.2, 0.4, 0.6];
        brightness_contrast(&mut p, 1.0, 0.5);
        assert!((p[0] - 0.3).abs() < 1e-6 && (p[2] - 0.5).abs() < 1e-6);
        brightness_contrast(&mut p, 1.5, 1.0);
        assert!((p[1] - 0.6).abs() < 1e-6);
    }
}
