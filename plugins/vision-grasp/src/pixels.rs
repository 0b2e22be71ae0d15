//! From an RGB8 frame to what the network reads: normalised planes, whole or as turned windows.
//!
//! Geometry as graspnet's crops (docs/graspnet.md): pixel (x, y) of a w x h window at (cu, cv)
//! turned `a` degrees samples the frame bilinearly at (cu, cv) + R(a) (x - rx, y - ry), R
//! counter-clockwise as the image is seen, (rx, ry) the window's reference pixel; outside the
//! frame the image is mirrored. So a window turned `a` shows an object that is turned `a`
//! counter-clockwise in the frame as it was demonstrated.
//!
//! A tracking step normalises only the box its windows cover (a few hundred pixels square),
//! not the whole 900 KB frame, and samples it without mirroring when the box lies inside.

use crate::meta::ModelMeta;

/// A window: `size` pixels, reference pixel `reference` on frame point `at`, turned `deg`.
#[derive(Debug, Clone, Copy)]
pub struct Window {
    pub size: (usize, usize),
    pub reference: (f32, f32),
    pub at: (f32, f32),
    pub deg: f32,
}

impl Window {
    /// The frame point under window pixel (x, y).
    pub fn frame_point(&self, x: f32, y: f32) -> (f32, f32) {
        let (s, c) = self.deg.to_radians().sin_cos();
        let (dx, dy) = (x - self.reference.0, y - self.reference.1);
        (self.at.0 + c * dx + s * dy, self.at.1 - s * dx + c * dy)
    }

    fn corners(&self) -> [(f32, f32); 4] {
        let (w, h) = ((self.size.0 - 1) as f32, (self.size.1 - 1) as f32);
        [(0.0, 0.0), (w, 0.0), (0.0, h), (w, h)].map(|(x, y)| self.frame_point(x, y))
    }
}

/// The 8-bit frame and how the network wants its pixels.
pub struct Pixels<'a> {
    pub width: usize,
    pub height: usize,
    rgb: &'a [u8],
    /// Network input x = p * gain + bias for an 8-bit pixel p.
    gain: f32,
    bias: f32,
}

/// Normalised planes of a box of the frame: columns x0.., rows y0.., 3 planes.
pub struct Planes {
    x0: usize,
    y0: usize,
    width: usize,
    height: usize,
    /// The frame's size; mirroring applies when the box is the whole frame.
    frame: (usize, usize),
    pub data: Vec<f32>,
}

impl<'a> Pixels<'a> {
    pub fn new(meta: &ModelMeta, width: usize, height: usize, rgb: &'a [u8]) -> Result<Self, String> {
        if rgb.len() != width * height * 3 {
            return Err(format!(
                "a {width}x{height} RGB8 frame has {} bytes, found {}",
                width * height * 3,
                rgb.len()
            ));
        }
        Ok(Self {
            width,
            height,
            rgb,
            gain: meta.pixel_scale / meta.pixel_std,
            bias: -meta.pixel_mean / meta.pixel_std,
        })
    }

    /// The frame's bytes, RGB8.
    pub fn rgb(&self) -> &[u8] {
        self.rgb
    }

    /// The whole frame.
    pub fn planes(&self) -> Planes {
        self.region(0, 0, self.width, self.height)
    }

    /// What `windows` need: the box they cover when it lies inside the frame, else all of it.
    pub fn for_windows(&self, windows: &[Window]) -> Planes {
        let (mut lo, mut hi) = ((f32::MAX, f32::MAX), (f32::MIN, f32::MIN));
        for (u, v) in windows.iter().flat_map(|w| w.corners()) {
            lo = (lo.0.min(u), lo.1.min(v));
            hi = (hi.0.max(u), hi.1.max(v));
        }
        let (fw, fh) = ((self.width - 1) as f32, (self.height - 1) as f32);
        if lo.0 < 0.0 || lo.1 < 0.0 || hi.0 >= fw || hi.1 >= fh {
            return self.planes();
        }
        // Bilinear sampling reads the pixel after the last one each window touches.
        let (x0, y0) = (lo.0.floor() as usize, lo.1.floor() as usize);
        let (x1, y1) = (hi.0.floor() as usize + 1, hi.1.floor() as usize + 1);
        self.region(x0, y0, x1 - x0 + 1, y1 - y0 + 1)
    }

    fn region(&self, x0: usize, y0: usize, width: usize, height: usize) -> Planes {
        let n = width * height;
        let mut data = vec![0.0; 3 * n];
        for y in 0..height {
            let row = &self.rgb[3 * ((y0 + y) * self.width + x0)..][..3 * width];
            for (x, px) in row.chunks_exact(3).enumerate() {
                for c in 0..3 {
                    data[c * n + y * width + x] = px[c] as f32 * self.gain + self.bias;
                }
            }
        }
        Planes {
            x0,
            y0,
            width,
            height,
            frame: (self.width, self.height),
            data,
        }
    }
}

impl Planes {
    /// Whether `window` is this box itself, unturned: the whole frame, as it is.
    pub fn is_the_whole(&self, window: &Window) -> bool {
        (self.x0, self.y0, self.width, self.height) == (0, 0, self.frame.0, self.frame.1)
            && window.size == self.frame
            && window.deg == 0.0
            && window.reference == window.at
    }

    /// Appends `window`'s 3 normalised planes to `out`. The box must hold every sample
    /// (`Pixels::for_windows`).
    pub fn window_into(&self, window: &Window, out: &mut Vec<f32>) {
        let (w, h) = window.size;
        let (s, c) = window.deg.to_radians().sin_cos();
        let (rx, ry) = window.reference;
        let (cu, cv) = window.at;
        let mirror = (self.width, self.height) == self.frame;
        let n = self.width * self.height;
        let start = out.len();
        out.resize(start + 3 * w * h, 0.0);
        for y in 0..h {
            let dy = y as f32 - ry;
            for x in 0..w {
                let dx = x as f32 - rx;
                let u = cu + c * dx + s * dy - self.x0 as f32;
                let v = cv - s * dx + c * dy - self.y0 as f32;
                let (x0, y0) = (u.floor(), v.floor());
                let (fx, fy) = (u - x0, v - y0);
                let (x0, y0) = (x0 as i64, y0 as i64);
                let (xs, ys) = if mirror {
                    (
                        [reflect(x0, self.width), reflect(x0 + 1, self.width)],
                        [reflect(y0, self.height), reflect(y0 + 1, self.height)],
                    )
                } else {
                    let (x0, y0) = (x0 as usize, y0 as usize);
                    ([x0, x0 + 1], [y0, y0 + 1])
                };
                for ch in 0..3 {
                    let p = &self.data[ch * n..(ch + 1) * n];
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
