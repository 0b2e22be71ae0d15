//! From an RGB8 frame to what the network reads: normalised planes, whole or as turned windows.
//!
//! Geometry as graspnet's crops (docs/graspnet.md): pixel (x, y) of a w x h window at (cu, cv)
//! turned `a` degrees samples the frame bilinearly at (cu, cv) + R(a) (x - rx, y - ry), R
//! counter-clockwise as the image is seen, (rx, ry) the window's reference pixel; outside the
//! frame the image is mirrored. So a window turned `a` shows an object that is turned `a`
//! counter-clockwise in the frame as it was demonstrated.

use crate::meta::ModelMeta;

pub struct Planes {
    pub width: usize,
    pub height: usize,
    /// Normalised network input, 3 planes.
    pub data: Vec<f32>,
}

impl Planes {
    pub fn new(meta: &ModelMeta, width: usize, height: usize, rgb: &[u8]) -> Result<Self, String> {
        let n = width * height;
        if rgb.len() != n * 3 {
            return Err(format!(
                "a {width}x{height} RGB8 frame has {} bytes, found {}",
                n * 3,
                rgb.len()
            ));
        }
        let (scale, mean, inv_std) = (meta.pixel_scale, meta.pixel_mean, 1.0 / meta.pixel_std);
        let mut data = vec![0.0; 3 * n];
        for (i, px) in rgb.chunks_exact(3).enumerate() {
            for c in 0..3 {
                data[c * n + i] = (px[c] as f32 * scale - mean) * inv_std;
            }
        }
        Ok(Self { width, height, data })
    }

    /// Appends the `w` x `h` window whose reference pixel `(rx, ry)` lies at frame point
    /// (cu, cv), turned `deg`, to `out` (3 planes).
    #[allow(clippy::too_many_arguments)]
    pub fn window_into(
        &self,
        w: usize,
        h: usize,
        (rx, ry): (f32, f32),
        cu: f32,
        cv: f32,
        deg: f32,
        out: &mut Vec<f32>,
    ) {
        let (s, c) = deg.to_radians().sin_cos();
        let n = self.width * self.height;
        let start = out.len();
        out.resize(start + 3 * w * h, 0.0);
        for y in 0..h {
            let dy = y as f32 - ry;
            for x in 0..w {
                let dx = x as f32 - rx;
                let u = cu + c * dx + s * dy;
                let v = cv - s * dx + c * dy;
                let (x0, y0) = (u.floor(), v.floor());
                let (fx, fy) = (u - x0, v - y0);
                let (x0, y0) = (x0 as i64, y0 as i64);
                let xs = [reflect(x0, self.width), reflect(x0 + 1, self.width)];
                let ys = [reflect(y0, self.height), reflect(y0 + 1, self.height)];
                for ch in 0..3 {
                    let p = &self.data[ch * n..];
                    let at = |x: usize, y: usize| p[y * self.width + x];
                    let top = at(xs[0], ys[0]) * (1.0 - fx) + at(xs[1], ys[0]) * fx;
                    let bottom = at(xs[0], ys[1]) * (1.0 - fx) + at(xs[1], ys[1]) * fx;
                    out[start + ch * w * h + y * w + x] = top * (1.0 - fy) + bottom * fy;
                }
            }
        }
    }
}

/// Mirror index into [0, n): ... 2 1 0 | 0 1 2 ... n-1 | n-1 n-2 ...
fn reflect(i: i64, n: usize) -> usize {
    let n = n as i64;
    let m = i.rem_euclid(2 * n);
    (if m >= n { 2 * n - 1 - m } else { m }) as usize
}
