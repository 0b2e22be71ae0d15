//! A plugin's views of a frame as the network reads them, sampled from the frame's bytes.
//!
//! Geometry as the plugin's own windows (plugins/vision-grasp/src/pixels.rs): view pixel
//! (x, y) samples the frame bilinearly at `at + R(deg) * ((x, y) - reference)`, the frame
//! mirrored outside. The plugin normalises and then samples; sampling is linear, so sampling
//! the bytes and then normalising gives the same values up to rounding.
//!
//! Why by hand: a whole turned frame is 307,200 samples of 3 channels, and the whole search
//! turns ten of them. graspnet's sampler gathers each channel's four neighbours apart (12
//! gathers per 16 pixels) and takes its point-at-a-time path wherever the frame is mirrored,
//! which a turned whole frame's corners always are: 1.9 ms a view. Here a pixel is one 32-bit
//! word (R, G, B, 0), so one gather fetches all three channels of a neighbour, and mirroring
//! is two masked subtractions; every lane stays on the vector path.

use crate::View;
use graspnet::hand_conv::Conv;
use std::ops::Range;

/// The frame, a pixel to a word: R | G << 8 | B << 16.
pub struct Packed {
    pub width: usize,
    pub height: usize,
    px: Vec<u32>,
}

impl Packed {
    pub fn new(width: usize, height: usize, rgb: &[u8]) -> Self {
        let px = rgb
            .chunks_exact(3)
            .map(|p| p[0] as u32 | (p[1] as u32) << 8 | (p[2] as u32) << 16)
            .collect();
        Self { width, height, px }
    }

    /// One point, bilinearly, as the vector path computes it (same operations, same order).
    fn sample(&self, u: f32, v: f32) -> [f32; 3] {
        let (x0, y0) = (u.floor(), v.floor());
        let (fx, fy) = (u - x0, v - y0);
        let (x0, y0) = (x0 as i64, y0 as i64);
        let (w, h) = (self.width, self.height);
        let xs = [reflect(x0, w), reflect(x0 + 1, w)];
        let ys = [reflect(y0, h), reflect(y0 + 1, h)];
        let at = |x: usize, y: usize| unpack(self.px[y * w + x]);
        let (tl, tr, bl, br) = (
            at(xs[0], ys[0]),
            at(xs[1], ys[0]),
            at(xs[0], ys[1]),
            at(xs[1], ys[1]),
        );
        std::array::from_fn(|c| {
            let top = lerp(tl[c], tr[c], fx);
            let bottom = lerp(bl[c], br[c], fx);
            lerp(top, bottom, fy)
        })
    }
}

fn unpack(p: u32) -> [f32; 3] {
    [(p & 0xff) as f32, (p >> 8 & 0xff) as f32, (p >> 16 & 0xff) as f32]
}

fn lerp(a: f32, b: f32, f: f32) -> f32 {
    a + (b - a) * f
}

/// Mirror index into [0, n): ... 2 1 0 | 0 1 2 ... n-1 | n-1 n-2 ...
fn reflect(i: i64, n: usize) -> usize {
    let n = n as i64;
    let m = i.rem_euclid(2 * n);
    (if m >= n { 2 * n - 1 - m } else { m }) as usize
}

const BLOCK: usize = 16;

/// One row of a view: where its pixels fall in the frame, and the normalisation.
#[derive(Clone, Copy)]
struct Row {
    /// The view's turn, sine and cosine.
    s: f32,
    c: f32,
    at: (f32, f32),
    reference_u: f32,
    /// The row's y less the reference's.
    dy: f32,
    /// Pixels `x, x + step, ...` of the row: every pixel (1) or one stride phase's (2).
    step: usize,
    /// The row's last pixel: points past it repeat it.
    last: usize,
    gain: f32,
    bias: f32,
}

impl Row {
    /// The frame point under view pixel (x, dy + reference).
    fn point(&self, x: usize) -> (f32, f32) {
        let dx = x.min(self.last) as f32 - self.reference_u;
        let (cu, cv) = self.at;
        (
            cu + self.c * dx + self.s * self.dy,
            cv - self.s * dx + self.c * self.dy,
        )
    }
}

/// The samples of a row's pixels `x, x + step, ...` (BLOCK of them), normalised: channel `c`
/// of the `l`th into `out[c][l]`.
type Kernel = fn(&Packed, &Row, usize, [&mut [f32]; 3]);

fn plain(f: &Packed, row: &Row, x: usize, out: [&mut [f32]; 3]) {
    let [r, g, b] = out;
    for l in 0..BLOCK {
        let (u, v) = row.point(x + row.step * l);
        let p = f.sample(u, v).map(|p| p * row.gain + row.bias);
        (r[l], g[l], b[l]) = (p[0], p[1], p[2]);
    }
}

#[cfg(target_arch = "x86_64")]
mod avx512 {
    //! No closures in here: a closure does not inherit its function's target features, and
    //! every intrinsic in it becomes a call (graspnet's conv_kernels found this at 25x).
    use super::{BLOCK, Packed, Row};
    use std::arch::x86_64::*;

    /// Whether every lane's `x` is within one frame of `[0, n)`: -n <= x <= 2n - 2.
    #[target_feature(enable = "avx512f")]
    #[inline]
    fn within(x: __m512, n: f32) -> u16 {
        _mm512_cmp_ps_mask::<_CMP_GE_OQ>(x, _mm512_set1_ps(-n))
            & _mm512_cmp_ps_mask::<_CMP_LE_OQ>(x, _mm512_set1_ps(2.0 * n - 2.0))
    }

    /// super::reflect, for indices within one frame of `[0, n)`.
    #[target_feature(enable = "avx512f")]
    #[inline]
    fn reflect(i: __m512i, n: usize) -> __m512i {
        let below = _mm512_cmplt_epi32_mask(i, _mm512_setzero_si512());
        let i = _mm512_mask_sub_epi32(i, below, _mm512_set1_epi32(-1), i);
        let above = _mm512_cmpge_epi32_mask(i, _mm512_set1_epi32(n as i32));
        _mm512_mask_sub_epi32(i, above, _mm512_set1_epi32(2 * n as i32 - 1), i)
    }

    #[target_feature(enable = "avx512f")]
    #[inline]
    fn lerp(a: __m512, b: __m512, t: __m512) -> __m512 {
        _mm512_add_ps(a, _mm512_mul_ps(_mm512_sub_ps(b, a), t))
    }

    /// Byte `c` of each word, as a float.
    #[target_feature(enable = "avx512f")]
    #[inline]
    fn channel(p: __m512i, c: u32) -> __m512 {
        let shifted = _mm512_srlv_epi32(p, _mm512_set1_epi32(8 * c as i32));
        _mm512_cvtepi32_ps(_mm512_and_si512(shifted, _mm512_set1_epi32(0xff)))
    }

    #[target_feature(enable = "avx512f")]
    fn gathered(f: &Packed, row: &Row, x: usize, out: [&mut [f32]; 3]) {
        // Row::point, sixteen at a time, in its order of operations.
        let iota = _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
        let steps = _mm512_mullo_epi32(iota, _mm512_set1_epi32(row.step as i32));
        let lanes = _mm512_add_epi32(_mm512_set1_epi32(x as i32), steps);
        let xs = _mm512_min_epi32(lanes, _mm512_set1_epi32(row.last as i32));
        let dx = _mm512_sub_ps(_mm512_cvtepi32_ps(xs), _mm512_set1_ps(row.reference_u));
        let (s, c) = (_mm512_set1_ps(row.s), _mm512_set1_ps(row.c));
        let (sdy, cdy) = (_mm512_set1_ps(row.s * row.dy), _mm512_set1_ps(row.c * row.dy));
        let u = _mm512_add_ps(_mm512_add_ps(_mm512_set1_ps(row.at.0), _mm512_mul_ps(c, dx)), sdy);
        let v = _mm512_add_ps(_mm512_sub_ps(_mm512_set1_ps(row.at.1), _mm512_mul_ps(s, dx)), cdy);
        const DOWN: i32 = _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC;
        let (u0, v0) = (_mm512_roundscale_ps::<DOWN>(u), _mm512_roundscale_ps::<DOWN>(v));
        if within(u0, f.width as f32) & within(v0, f.height as f32) != 0xffff
            || f.px.len() > i32::MAX as usize
        {
            return super::plain(f, row, x, out);
        }
        let (fx, fy) = (_mm512_sub_ps(u, u0), _mm512_sub_ps(v, v0));
        let (x0, y0) = (_mm512_cvttps_epi32(u0), _mm512_cvttps_epi32(v0));
        let one = _mm512_set1_epi32(1);
        let (xa, xb) = (reflect(x0, f.width), reflect(_mm512_add_epi32(x0, one), f.width));
        let (ya, yb) = (
            reflect(y0, f.height),
            reflect(_mm512_add_epi32(y0, one), f.height),
        );
        let width = _mm512_set1_epi32(f.width as i32);
        let (ra, rb) = (_mm512_mullo_epi32(ya, width), _mm512_mullo_epi32(yb, width));
        let p = f.px.as_ptr() as *const i32;
        let (at_tl, at_tr) = (_mm512_add_epi32(ra, xa), _mm512_add_epi32(ra, xb));
        let (at_bl, at_br) = (_mm512_add_epi32(rb, xa), _mm512_add_epi32(rb, xb));
        // An unturned view's neighbours are runs of the frame's rows (every `step`th word
        // from the first lane's), away from its edges: loads, not gathers.
        let first = _mm512_set1_epi32(_mm512_cvtsi512_si32(at_tl));
        let run = _mm512_cmpeq_epi32_mask(at_tl, _mm512_add_epi32(first, steps)) == 0xffff
            && _mm512_cmpeq_epi32_mask(at_tr, _mm512_add_epi32(at_tl, one)) == 0xffff
            && _mm512_cmpeq_epi32_mask(at_bl, _mm512_add_epi32(at_tl, width)) == 0xffff
            && _mm512_cmpeq_epi32_mask(at_br, _mm512_add_epi32(at_bl, one)) == 0xffff;
        // SAFETY: the indices are mirrored cells, inside the frame: every point is within one
        // frame of it (checked above), where one reflection brings it in. A run's loads read
        // from its first lane's word to its last lane's right neighbour, both inside.
        let [tl, tr, bl, br] = unsafe {
            if run && (row.step == 1 || row.step == 2) {
                let first = _mm512_cvtsi512_si32(at_tl) as usize;
                let top = runs(f.px.as_ptr().add(first), row.step);
                let bottom = runs(f.px.as_ptr().add(first + f.width), row.step);
                [top[0], top[1], bottom[0], bottom[1]]
            } else {
                [
                    _mm512_i32gather_epi32::<4>(at_tl, p),
                    _mm512_i32gather_epi32::<4>(at_tr, p),
                    _mm512_i32gather_epi32::<4>(at_bl, p),
                    _mm512_i32gather_epi32::<4>(at_br, p),
                ]
            }
        };
        let (gain, bias) = (_mm512_set1_ps(row.gain), _mm512_set1_ps(row.bias));
        for (c, o) in (0..3).zip(out) {
            assert!(o.len() >= BLOCK, "an output block");
            let top = lerp(channel(tl, c), channel(tr, c), fx);
            let bottom = lerp(channel(bl, c), channel(br, c), fx);
            let value = _mm512_add_ps(_mm512_mul_ps(lerp(top, bottom, fy), gain), bias);
            // SAFETY: BLOCK values into an output of at least BLOCK (asserted).
            unsafe { _mm512_storeu_ps(o.as_mut_ptr(), value) };
        }
    }

    /// The words `at[step * l]` and `at[step * l + 1]` of the 16 lanes `l`, for a step of 1
    /// or 2: two runs of a row.
    ///
    /// # Safety
    /// Words up to `at[step * 15 + 1]` must be readable.
    #[target_feature(enable = "avx512f")]
    #[inline]
    unsafe fn runs(at: *const u32, step: usize) -> [__m512i; 2] {
        // SAFETY: the caller's promise; step 1 reads 17 words, step 2 reads 32.
        unsafe {
            if step == 1 {
                let left = _mm512_loadu_si512(at as *const _);
                return [left, _mm512_loadu_si512(at.add(1) as *const _)];
            }
            let (lo, hi) = (
                _mm512_loadu_si512(at as *const _),
                _mm512_loadu_si512(at.add(BLOCK) as *const _),
            );
            let even = _mm512_setr_epi32(0, 2, 4, 6, 8, 10, 12, 14, 16, 18, 20, 22, 24, 26, 28, 30);
            let odd = _mm512_add_epi32(even, _mm512_set1_epi32(1));
            [
                _mm512_permutex2var_epi32(lo, even, hi),
                _mm512_permutex2var_epi32(lo, odd, hi),
            ]
        }
    }

    pub fn kernel(f: &Packed, row: &Row, x: usize, out: [&mut [f32]; 3]) {
        // SAFETY: `best` hands this out only where the CPU has AVX-512.
        unsafe { gathered(f, row, x, out) }
    }
}

fn best() -> Kernel {
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx512f") {
        return avx512::kernel;
    }
    plain
}

/// Every kernel this CPU can run, the plain one first: for tests.
#[cfg(test)]
fn runnable() -> Vec<Kernel> {
    let mut out: Vec<Kernel> = vec![plain];
    if !std::ptr::fn_addr_eq(best(), plain as Kernel) {
        out.push(best());
    }
    out
}

/// Writes `view` of `frame`, normalised (`x * gain + bias` for a byte x), into `out` (planar,
/// `3 * width * height`): what [`phases_into`] writes split into phases, for its tests.
#[cfg(test)]
fn view_into(frame: &Packed, view: &View, norm: (f32, f32), out: &mut [f32]) {
    view_with(best(), frame, view, norm, out)
}

#[cfg(test)]
fn view_with(kernel: Kernel, frame: &Packed, view: &View, norm: (f32, f32), out: &mut [f32]) {
    let (width, height) = view.size;
    let n = width * height;
    let (r, rest) = out.split_at_mut(n);
    let (g, b) = rest.split_at_mut(n);
    for y in 0..height {
        let row = Row::of(view, y, 1, width - 1, norm);
        let start = y * width;
        for x in (0..width).step_by(BLOCK) {
            let at = start + x..(start + x + BLOCK).min(start + width);
            segment(
                kernel,
                frame,
                &row,
                x,
                [&mut r[at.clone()], &mut g[at.clone()], &mut b[at]],
            );
        }
    }
}

/// Writes rows `rows` of `view` of `frame`, normalised, straight into the phased input of
/// `conv` (graspnet::hand_conv::Conv::phased_mut: each stride phase of each channel its own
/// plane), instead of writing it whole for the convolution to split.
pub fn phases_into(
    frame: &Packed,
    view: &View,
    norm: (f32, f32),
    conv: &Conv,
    rows: Range<usize>,
    phased: &mut [f32],
) {
    let kernel = best();
    let (width, s, pw) = (view.size.0, conv.stride, conv.phase().1);
    for y in rows {
        for px in 0..s.min(width) {
            let count = (width - px).div_ceil(s);
            let row = Row::of(view, y, s, px + s * (count - 1), norm);
            let starts = [0, 1, 2].map(|c| conv.phase_of(c, y % s, px) + (y / s) * pw);
            let (first, rest) = phased.split_at_mut(starts[1]);
            let (second, third) = rest.split_at_mut(starts[2] - starts[1]);
            let channels = [&mut first[starts[0]..], second, third];
            let [r, g, b] = channels.map(|c| &mut c[..count]);
            for j in (0..count).step_by(BLOCK) {
                let at = j..(j + BLOCK).min(count);
                segment(
                    kernel,
                    frame,
                    &row,
                    px + s * j,
                    [&mut r[at.clone()], &mut g[at.clone()], &mut b[at]],
                );
            }
        }
    }
}

impl Row {
    fn of(view: &View, y: usize, step: usize, last: usize, (gain, bias): (f32, f32)) -> Self {
        let (s, c) = view.deg.to_radians().sin_cos();
        Row {
            s,
            c,
            at: view.at,
            reference_u: view.reference.0,
            dy: y as f32 - view.reference.1,
            step,
            last,
            gain,
            bias,
        }
    }
}

/// One block of a row into `out` (three channels' runs of up to BLOCK cells); a short one
/// through a whole block on the stack.
fn segment(kernel: Kernel, frame: &Packed, row: &Row, x: usize, out: [&mut [f32]; 3]) {
    let lanes = out[0].len();
    if lanes == BLOCK {
        return kernel(frame, row, x, out);
    }
    let mut tail = [[0f32; BLOCK]; 3];
    let [tr, tg, tb] = &mut tail;
    kernel(frame, row, x, [tr, tg, tb]);
    for (o, t) in out.into_iter().zip(&tail) {
        o.copy_from_slice(&t[..lanes]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame() -> Packed {
        let (w, h) = (97, 61);
        let rgb: Vec<u8> = (0..3 * w * h).map(|i| ((i * 7919) % 251) as u8).collect();
        Packed::new(w, h, &rgb)
    }

    #[test]
    fn every_kernel_gives_the_point_at_a_time_samples_bit_for_bit() {
        let f = frame();
        // Inside, across the edges, in the mirrored border, and farther out than one frame.
        let views = [
            View {
                size: (40, 9),
                reference: (20.0, 4.0),
                at: (48.3, 30.6),
                deg: 0.0,
            },
            View {
                size: (97, 61),
                reference: (48.0, 30.0),
                at: (48.0, 30.0),
                deg: 37.0,
            },
            View {
                size: (33, 20),
                reference: (0.0, 0.0),
                at: (-30.2, -12.7),
                deg: -50.0,
            },
            View {
                size: (17, 5),
                reference: (0.0, 0.0),
                at: (300.0, 10.0),
                deg: 10.0,
            },
        ];
        let norm = (1.0 / 255.0 / 0.25, -2.0);
        for view in views {
            let n = 3 * view.size.0 * view.size.1;
            let want: Vec<f32> = {
                let (w, h) = view.size;
                let (s, c) = view.deg.to_radians().sin_cos();
                let mut out = vec![0f32; n];
                for y in 0..h {
                    for x in 0..w {
                        let (dx, dy) = (x as f32 - view.reference.0, y as f32 - view.reference.1);
                        let p = f.sample(view.at.0 + c * dx + s * dy, view.at.1 - s * dx + c * dy);
                        for ch in 0..3 {
                            out[ch * w * h + y * w + x] = p[ch] * norm.0 + norm.1;
                        }
                    }
                }
                out
            };
            for kernel in runnable() {
                let mut got = vec![0f32; n];
                view_with(kernel, &f, &view, norm, &mut got);
                let same = got.iter().zip(&want).all(|(a, b)| a.to_bits() == b.to_bits());
                assert!(
                    same,
                    "{view:?}: a kernel differs from the point-at-a-time samples"
                );
            }
        }
    }

    #[test]
    fn views_written_into_the_phases_are_the_views_split() {
        let f = frame();
        for (size, deg) in [
            ((64, 40), 20.0),
            ((63, 41), -35.0),
            ((64, 40), 0.0),
            ((63, 41), 0.0),
        ] {
            let view = View {
                size,
                reference: (30.0, 20.0),
                at: (50.2, 31.7),
                deg,
            };
            let conv = Conv {
                c_in: 3,
                c_out: 8,
                height: size.1,
                width: size.0,
                kernel: 5,
                stride: 2,
            };
            let mut planar = vec![0f32; 3 * size.0 * size.1];
            view_into(&f, &view, (0.5, -1.0), &mut planar);
            let mut scratch = conv.scratch();
            let phased = conv.phased_mut(&mut scratch);
            phases_into(&f, &view, (0.5, -1.0), &conv, 0..size.1, phased);
            let pw = conv.phase().1;
            for c in 0..3 {
                for y in 0..size.1 {
                    for x in 0..size.0 {
                        let at = conv.phase_of(c, y % 2, x % 2) + (y / 2) * pw + x / 2;
                        assert_eq!(
                            phased[at],
                            planar[(c * size.1 + y) * size.0 + x],
                            "{size:?} ({c}, {y}, {x})"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn an_unturned_view_at_whole_pixels_is_the_frame_itself() {
        let f = frame();
        let view = View {
            size: (97, 61),
            reference: (48.0, 30.0),
            at: (48.0, 30.0),
            deg: 0.0,
        };
        let mut out = vec![0f32; 3 * 97 * 61];
        view_into(&f, &view, (1.0, 0.0), &mut out);
        for (i, p) in f.px.iter().enumerate() {
            assert_eq!([out[i], out[97 * 61 + i], out[2 * 97 * 61 + i]], unpack(*p));
        }
    }
}
