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
//!
//! What a sample costs here is arithmetic more than its gathers: an unturned view, read with
//! plain loads, took 70% of a turned one's time. So a point's four bilinear weights are
//! worked out once, with the normalisation's gain in them, and each channel is four fused
//! multiply-adds from the bias; cells whose neighbours are all inside the frame skip the
//! mirroring; and a row is one call, not one a block. That halved a turned view's sampling.

use crate::View;
use graspnet_net::hand_conv::Conv;
use graspnet_net::isa::Isa;
use std::ops::Range;

/// The frame, a pixel to a word: R | G << 8 | B << 16.
pub struct Packed {
    // Private: the vector paths' bounds checks trust that these describe `px`.
    width: usize,
    height: usize,
    px: Vec<u32>,
}

impl Packed {
    /// Panics unless `rgb` holds `3 * width * height` bytes and both sides are at least 1.
    pub fn new(width: usize, height: usize, rgb: &[u8]) -> Self {
        assert!(
            width > 0
                && height > 0
                && width.checked_mul(height).and_then(|n| n.checked_mul(3)) == Some(rgb.len()),
            "a {width}x{height} RGB8 frame has 3 * {width} * {height} bytes, not {}",
            rgb.len()
        );
        let mut px = vec![0; rgb.len() / 3];
        pack_on(Isa::chosen(), rgb, &mut px);
        Self { width, height, px }
    }

    /// One point, bilinearly and normalised (`x * gain + bias` for a byte x), as the vector
    /// paths compute it: the same operations in the same order, fused where they fuse them.
    /// The reference every vector path equals bit for bit.
    #[cfg(any(test, target_arch = "x86_64"))]
    fn sample(&self, at: (f32, f32), norm: (f32, f32)) -> [f32; 3] {
        self.sample_as::<true>(at, norm)
    }

    /// [`Self::sample`], its multiply-adds fused or not. Unfused is the plain path's: without
    /// FMA hardware (baseline x86-64) `mul_add` is a library call, and the plain views took
    /// 17 ms a view, 12x AVX2's. Unfused differs from fused by a rounding (tested: 1e-5).
    #[inline(always)]
    fn sample_as<const FUSED: bool>(&self, (u, v): (f32, f32), (gain, bias): (f32, f32)) -> [f32; 3] {
        let (x0, y0) = (floor(u), floor(v));
        let weights = weights::<FUSED>(u - x0 as f32, v - y0 as f32, gain);
        let (w, h) = (self.width, self.height);
        let xs = [reflect(x0, w), reflect(x0 + 1, w)];
        let ys = [reflect(y0, h), reflect(y0 + 1, h)];
        let at = |x: usize, y: usize| unpack(self.px[y * w + x]);
        let corners = [
            at(xs[0], ys[0]),
            at(xs[1], ys[0]),
            at(xs[0], ys[1]),
            at(xs[1], ys[1]),
        ];
        std::array::from_fn(|c| (0..4).fold(bias, |sum, k| mad::<FUSED>(corners[k][c], weights[k], sum)))
    }
}

/// `a * b + c`, fused or not.
#[inline(always)]
fn mad<const FUSED: bool>(a: f32, b: f32, c: f32) -> f32 {
    if FUSED { a.mul_add(b, c) } else { a * b + c }
}

/// `x.floor()` as an integer: `f32::floor` is a library call on baseline x86-64. Exact for
/// every coordinate a view can reach (checked to be within 1e6 and finite).
#[inline(always)]
fn floor(x: f32) -> i64 {
    let t = x as i64;
    if (t as f32) > x { t - 1 } else { t }
}

/// The bilinear weights of a point `fx, fy` past its cell's corner, scaled by `gain`: top-left,
/// top-right, bottom-left, bottom-right. Once a point, for all three channels.
#[inline(always)]
fn weights<const FUSED: bool>(fx: f32, fy: f32, gain: f32) -> [f32; 4] {
    let lower = fy * gain;
    let upper = gain - lower;
    [
        mad::<FUSED>(-upper, fx, upper),
        upper * fx,
        mad::<FUSED>(-lower, fx, lower),
        lower * fx,
    ]
}

/// [`pack`] on a path (AVX-512's needs VBMI too, or it packs as AVX2's).
fn pack_on(isa: Isa, rgb: &[u8], px: &mut [u32]) {
    assert!(isa.runs_here(), "this CPU cannot run the {isa} pack");
    #[cfg(target_arch = "x86_64")]
    match isa {
        // SAFETY (both): the CPU has the features (asserted and checked).
        Isa::Avx512 if std::is_x86_feature_detected!("avx512vbmi") => {
            return unsafe { avx512::pack(rgb, px) };
        }
        Isa::Avx512 | Isa::Avx2 => return unsafe { avx2::pack(rgb, px) },
        Isa::Plain | Isa::Neon => {}
    }
    pack(rgb, px)
}

/// Each pixel's three bytes into a word: a frame's worth, once a call, before the views.
fn pack(rgb: &[u8], px: &mut [u32]) {
    for (w, p) in px.iter_mut().zip(rgb.chunks_exact(3)) {
        *w = p[0] as u32 | (p[1] as u32) << 8 | (p[2] as u32) << 16;
    }
}

fn unpack(p: u32) -> [f32; 3] {
    [(p & 0xff) as f32, (p >> 8 & 0xff) as f32, (p >> 16 & 0xff) as f32]
}

/// Mirror index into [0, n): ... 2 1 0 | 0 1 2 ... n-1 | n-1 n-2 ...
#[inline(always)]
fn reflect(i: i64, n: usize) -> usize {
    if (0..n as i64).contains(&i) {
        // Most points: no division.
        return i as usize;
    }
    let n = n as i64;
    let m = i.rem_euclid(2 * n);
    (if m >= n { 2 * n - 1 - m } else { m }) as usize
}

/// One row of a view: where its pixels fall in the frame, and the normalisation.
#[derive(Clone, Copy)]
struct Row {
    /// Pixel x of the row falls on frame point `(c * x + u, v - s * x)`: the view's turn's
    /// cosine and sine, and where its pixel 0 falls.
    s: f32,
    c: f32,
    u: f32,
    v: f32,
    /// Pixels `first, first + step, ...` of the row: every pixel (step 1) or one stride
    /// phase's (2).
    first: usize,
    step: usize,
    /// The row's last pixel: points past it repeat it.
    last: usize,
    gain: f32,
    bias: f32,
}

impl Row {
    fn of(
        view: &View,
        y: usize,
        (first, step): (usize, usize),
        last: usize,
        (gain, bias): (f32, f32),
    ) -> Self {
        let (s, c) = view.deg.to_radians().sin_cos();
        let (dx, dy) = (-view.reference.0, y as f32 - view.reference.1);
        Row {
            s,
            c,
            u: view.at.0 + c * dx + s * dy,
            v: view.at.1 - s * dx + c * dy,
            first,
            step,
            last,
            gain,
            bias,
        }
    }

    /// The frame point under the row's `l`th pixel, as every path computes it: unfused, so
    /// that the plain path falls on the same points without FMA hardware.
    fn point(&self, l: usize) -> (f32, f32) {
        let x = (self.first + self.step * l).min(self.last) as f32;
        (self.c * x + self.u, self.v - self.s * x)
    }
}

/// The samples of a row's pixels, normalised: channel `c` of the `l`th into `out[c][l]`, as
/// many as `out`'s slices are long.
type Kernel = fn(&Packed, &Row, [&mut [f32]; 3]);

fn plain(f: &Packed, row: &Row, [r, g, b]: [&mut [f32]; 3]) {
    for l in 0..r.len() {
        let p = f.sample_as::<false>(row.point(l), (row.gain, row.bias));
        (r[l], g[l], b[l]) = (p[0], p[1], p[2]);
    }
}

#[cfg(target_arch = "x86_64")]
mod avx512 {
    //! No closures in here: a closure does not inherit its function's target features, and
    //! every intrinsic in it becomes a call (graspnet's conv_kernels found this at 25x).
    use super::{Packed, Row};
    use std::arch::x86_64::*;

    const BLOCK: usize = 16;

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

    /// Byte `c` of each word, as a float (the fourth byte is 0).
    #[target_feature(enable = "avx512f,avx512bw")]
    #[inline]
    fn channel(p: __m512i, c: u32) -> __m512 {
        let byte = _mm512_set1_epi32(0xff);
        _mm512_cvtepi32_ps(match c {
            0 => _mm512_and_si512(p, byte),
            // The second byte of each word to its first, zeros above: one shuffle (its
            // indices count within 16-byte lanes).
            1 => {
                let [a, b, c, d] = [0x8080_8001u32, 0x8080_8005, 0x8080_8009, 0x8080_800d];
                _mm512_shuffle_epi8(p, _mm512_setr4_epi32(a as i32, b as i32, c as i32, d as i32))
            }
            _ => _mm512_srli_epi32::<16>(p),
        })
    }

    /// Where 16 frame points fall: their cells' top-left corners and the fractions past them.
    struct Cells {
        u0: __m512,
        v0: __m512,
        x0: __m512i,
        y0: __m512i,
        fx: __m512,
        fy: __m512,
    }

    #[target_feature(enable = "avx512f")]
    #[inline]
    fn cells(u: __m512, v: __m512) -> Cells {
        const DOWN: i32 = _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC;
        let (u0, v0) = (_mm512_roundscale_ps::<DOWN>(u), _mm512_roundscale_ps::<DOWN>(v));
        Cells {
            u0,
            v0,
            x0: _mm512_cvttps_epi32(u0),
            y0: _mm512_cvttps_epi32(v0),
            fx: _mm512_sub_ps(u, u0),
            fy: _mm512_sub_ps(v, v0),
        }
    }

    /// Whether every cell and its right and lower neighbours are inside the frame, where
    /// mirroring leaves them as they are, and their indices are exact as floats (below 2^24:
    /// a frame of at most 4096 x 4096, as the host's limits allow).
    #[target_feature(enable = "avx512f")]
    #[inline]
    fn inside(f: &Packed, at: &Cells) -> bool {
        // A side of 1 has no cell with both neighbours inside: its `side - 2` would be -1,
        // which the unsigned compare reads as 0xffffffff, passing every cell.
        if f.width < 2 || f.height < 2 {
            return false;
        }
        let (w, h) = (f.width as i32 - 2, f.height as i32 - 2);
        f.px.len() <= 1 << 24
            && _mm512_cmple_epu32_mask(at.x0, _mm512_set1_epi32(w))
                & _mm512_cmple_epu32_mask(at.y0, _mm512_set1_epi32(h))
                == 0xffff
    }

    /// The samples of 16 frame points, normalised, by whichever way fetches their
    /// neighbours: `neighbours` where the cells are `inside`, mirrored gathers where they are
    /// within one frame of it, one point at a time beyond.
    #[target_feature(enable = "avx512f,avx512bw")]
    #[inline]
    fn samples(f: &Packed, u: __m512, v: __m512, norm: (f32, f32), fetch: Fetch) -> [__m512; 3] {
        let at = cells(u, v);
        if inside(f, &at) {
            // SAFETY: the cells are inside (checked).
            return mix(unsafe { fetch.of(f, &at) }, &at, norm);
        }
        let near = within(at.u0, f.width as f32) & within(at.v0, f.height as f32) == 0xffff;
        if near && f.px.len() <= i32::MAX as usize {
            return mix(mirrored(f, &at), &at, norm);
        }
        one_by_one(f, u, v, norm)
    }

    /// How a block's neighbours are fetched where they are inside the frame.
    #[derive(Clone, Copy)]
    enum Fetch {
        Gathers,
        /// Every `step`th word of two frame rows from the first lane's (an unturned row).
        Runs(__m512i, usize),
    }

    impl Fetch {
        /// # Safety
        /// The cells must be [`inside`].
        #[target_feature(enable = "avx512f,avx512bw")]
        #[inline]
        unsafe fn of(self, f: &Packed, at: &Cells) -> [__m512i; 4] {
            // SAFETY: the caller's promise.
            unsafe {
                match self {
                    Fetch::Gathers => gathers(f, at),
                    Fetch::Runs(steps, step) => row_runs(f, at, steps, step),
                }
            }
        }
    }

    /// The four neighbours (top-left, top-right, bottom-left, bottom-right) of cells inside
    /// the frame, by gathers: one index, four bases.
    ///
    /// # Safety
    /// The cells must be [`inside`].
    #[target_feature(enable = "avx512f")]
    #[inline]
    unsafe fn gathers(f: &Packed, at: &Cells) -> [__m512i; 4] {
        // Exact in floats: whole numbers below 2^24 (inside).
        let width = _mm512_set1_ps(f.width as f32);
        let i = _mm512_cvttps_epi32(_mm512_fmadd_ps(at.v0, width, at.u0));
        let p = f.px.as_ptr() as *const i32;
        // SAFETY: cells and their right and lower neighbours inside the frame (the caller's
        // promise).
        unsafe {
            [
                _mm512_i32gather_epi32::<4>(i, p),
                _mm512_i32gather_epi32::<4>(i, p.add(1)),
                _mm512_i32gather_epi32::<4>(i, p.add(f.width)),
                _mm512_i32gather_epi32::<4>(i, p.add(f.width + 1)),
            ]
        }
    }

    /// The four neighbours of cells within one frame of it, mirrored in.
    #[target_feature(enable = "avx512f")]
    #[inline]
    fn mirrored(f: &Packed, at: &Cells) -> [__m512i; 4] {
        let one = _mm512_set1_epi32(1);
        let (xa, xb) = (
            reflect(at.x0, f.width),
            reflect(_mm512_add_epi32(at.x0, one), f.width),
        );
        let (ya, yb) = (
            reflect(at.y0, f.height),
            reflect(_mm512_add_epi32(at.y0, one), f.height),
        );
        let width = _mm512_set1_epi32(f.width as i32);
        let (ra, rb) = (_mm512_mullo_epi32(ya, width), _mm512_mullo_epi32(yb, width));
        let p = f.px.as_ptr() as *const i32;
        // SAFETY: mirrored cells, inside the frame: every point is within one frame of it
        // (the caller's check), where one reflection brings it in.
        unsafe {
            [
                _mm512_i32gather_epi32::<4>(_mm512_add_epi32(ra, xa), p),
                _mm512_i32gather_epi32::<4>(_mm512_add_epi32(ra, xb), p),
                _mm512_i32gather_epi32::<4>(_mm512_add_epi32(rb, xa), p),
                _mm512_i32gather_epi32::<4>(_mm512_add_epi32(rb, xb), p),
            ]
        }
    }

    /// The bilinear mix of the neighbours' channels, normalised: super::Packed::sample.
    #[target_feature(enable = "avx512f,avx512bw")]
    #[inline]
    fn mix(n: [__m512i; 4], at: &Cells, (gain, bias): (f32, f32)) -> [__m512; 3] {
        let gain = _mm512_set1_ps(gain);
        let lower = _mm512_mul_ps(at.fy, gain);
        let upper = _mm512_sub_ps(gain, lower);
        let weights = [
            _mm512_fnmadd_ps(upper, at.fx, upper),
            _mm512_mul_ps(upper, at.fx),
            _mm512_fnmadd_ps(lower, at.fx, lower),
            _mm512_mul_ps(lower, at.fx),
        ];
        let mut out = [_mm512_set1_ps(bias); 3];
        for (c, sum) in (0..3).zip(&mut out) {
            for (p, w) in n.iter().zip(&weights) {
                *sum = _mm512_fmadd_ps(channel(*p, c), *w, *sum);
            }
        }
        out
    }

    /// Points farther out than one frame, one at a time (Packed::sample).
    #[target_feature(enable = "avx512f")]
    fn one_by_one(f: &Packed, u: __m512, v: __m512, norm: (f32, f32)) -> [__m512; 3] {
        let (mut us, mut vs) = ([0f32; BLOCK], [0f32; BLOCK]);
        // SAFETY: BLOCK floats into arrays of BLOCK.
        unsafe {
            _mm512_storeu_ps(us.as_mut_ptr(), u);
            _mm512_storeu_ps(vs.as_mut_ptr(), v);
        }
        let mut out = [[0f32; BLOCK]; 3];
        for l in 0..BLOCK {
            let p = f.sample((us[l], vs[l]), norm);
            for c in 0..3 {
                out[c][l] = p[c];
            }
        }
        // SAFETY: BLOCK floats from arrays of BLOCK.
        unsafe {
            [
                _mm512_loadu_ps(out[0].as_ptr()),
                _mm512_loadu_ps(out[1].as_ptr()),
                _mm512_loadu_ps(out[2].as_ptr()),
            ]
        }
    }

    #[target_feature(enable = "avx512f,avx512bw")]
    fn gathered(f: &Packed, row: &Row, mut out: [&mut [f32]; 3]) {
        let n = out[0].len();
        assert!(out.iter().all(|o| o.len() == n), "three channels of a row");
        // Row::point, sixteen at a time.
        let iota = _mm512_setr_ps(
            0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0, 11.0, 12.0, 13.0, 14.0, 15.0,
        );
        let steps = _mm512_mul_ps(iota, _mm512_set1_ps(row.step as f32));
        let last = _mm512_set1_ps(row.last as f32);
        let (c, s) = (_mm512_set1_ps(row.c), _mm512_set1_ps(row.s));
        let (u0, v0) = (_mm512_set1_ps(row.u), _mm512_set1_ps(row.v));
        let fetch = match row.s == 0.0 && (row.step == 1 || row.step == 2) {
            true => Fetch::Runs(_mm512_cvttps_epi32(steps), row.step),
            false => Fetch::Gathers,
        };
        for j in (0..n).step_by(BLOCK) {
            // Whole numbers below 2^24, exact as floats.
            let first = _mm512_set1_ps((row.first + row.step * j) as f32);
            let xs = _mm512_min_ps(_mm512_add_ps(first, steps), last);
            // Row::point: unfused.
            let (u, v) = (
                _mm512_add_ps(_mm512_mul_ps(c, xs), u0),
                _mm512_sub_ps(v0, _mm512_mul_ps(s, xs)),
            );
            let values = samples(f, u, v, (row.gain, row.bias), fetch);
            let lanes = (n - j).min(BLOCK);
            let mask = (u32::MAX >> (32 - lanes)) as u16;
            for (value, o) in values.into_iter().zip(&mut out) {
                // SAFETY: `j < n`, and the mask writes lanes up to the row's end only.
                unsafe { _mm512_mask_storeu_ps(o.as_mut_ptr().add(j), mask, value) };
            }
        }
    }

    /// An unturned row's neighbours: where every lane's cell is every `step`th word from the
    /// first lane's on one frame row, two or four loads instead of four gathers.
    ///
    /// # Safety
    /// The cells must be [`inside`].
    #[target_feature(enable = "avx512f")]
    #[inline]
    unsafe fn row_runs(f: &Packed, at: &Cells, steps: __m512i, step: usize) -> [__m512i; 4] {
        let first = (_mm512_cvtsi512_si32(at.x0), _mm512_cvtsi512_si32(at.y0));
        let run = _mm512_cmpeq_epi32_mask(at.x0, _mm512_add_epi32(_mm512_set1_epi32(first.0), steps))
            & _mm512_cmpeq_epi32_mask(at.y0, _mm512_set1_epi32(first.1))
            == 0xffff;
        // SAFETY (both): the cells are inside (the caller's promise). A run's loads read from
        // its first lane's cell to its last lane's right neighbour, on that row and the next.
        if !run {
            return unsafe { gathers(f, at) };
        }
        let start = first.1 as usize * f.width + first.0 as usize;
        unsafe {
            let top = runs(f.px.as_ptr().add(start), step);
            let bottom = runs(f.px.as_ptr().add(start + f.width), step);
            [top[0], top[1], bottom[0], bottom[1]]
        }
    }

    /// super::pack, 16 pixels (48 bytes) to a byte permute: the serial pass before the views'
    /// parallel ones was 2% of the whole search one pixel at a time.
    #[target_feature(enable = "avx512f,avx512bw,avx512vbmi")]
    pub fn pack(rgb: &[u8], px: &mut [u32]) {
        assert_eq!(rgb.len(), 3 * px.len(), "three bytes a pixel");
        let spread = _mm512_set_epi32(
            0x2f2e2d, 0x2c2b2a, 0x292827, 0x262524, 0x232221, 0x201f1e, 0x1d1c1b, 0x1a1918, 0x171615,
            0x141312, 0x11100f, 0x0e0d0c, 0x0b0a09, 0x080706, 0x050403, 0x020100,
        );
        let blocks = px.len() / BLOCK;
        for b in 0..blocks {
            // SAFETY: block b's 48 bytes and 16 words are inside `rgb` and `px` (b < blocks).
            unsafe {
                let bytes = _mm512_maskz_loadu_epi8((1 << 48) - 1, rgb.as_ptr().add(48 * b) as *const _);
                let words = _mm512_maskz_permutexvar_epi8(0x7777_7777_7777_7777, spread, bytes);
                _mm512_storeu_si512(px.as_mut_ptr().add(BLOCK * b) as *mut _, words);
            }
        }
        super::pack(&rgb[48 * blocks..], &mut px[BLOCK * blocks..]);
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

    pub fn kernel(f: &Packed, row: &Row, out: [&mut [f32]; 3]) {
        // SAFETY: `best` hands this out only where the CPU has AVX-512 (F and BW).
        unsafe { gathered(f, row, out) }
    }
}

#[cfg(target_arch = "x86_64")]
mod avx2 {
    //! The AVX-512 path's method on eight lanes: compares and blends for its masks. No
    //! closures in here, for the same reason.
    use super::{Packed, Row};
    use std::arch::x86_64::*;

    const LANES: usize = 8;

    /// Whether every lane's `x` is within one frame of `[0, n)`: -n <= x <= 2n - 2.
    #[target_feature(enable = "avx2,fma")]
    #[inline]
    fn within(x: __m256, n: f32) -> bool {
        let low = _mm256_cmp_ps::<_CMP_GE_OQ>(x, _mm256_set1_ps(-n));
        let high = _mm256_cmp_ps::<_CMP_LE_OQ>(x, _mm256_set1_ps(2.0 * n - 2.0));
        _mm256_movemask_ps(_mm256_and_ps(low, high)) == 0xff
    }

    /// super::reflect, for indices within one frame of `[0, n)`.
    #[target_feature(enable = "avx2,fma")]
    #[inline]
    fn reflect(i: __m256i, n: usize) -> __m256i {
        let below = _mm256_cmpgt_epi32(_mm256_setzero_si256(), i);
        let i = _mm256_blendv_epi8(i, _mm256_sub_epi32(_mm256_set1_epi32(-1), i), below);
        let above = _mm256_cmpgt_epi32(i, _mm256_set1_epi32(n as i32 - 1));
        _mm256_blendv_epi8(i, _mm256_sub_epi32(_mm256_set1_epi32(2 * n as i32 - 1), i), above)
    }

    /// Byte `c` of each word, as a float (the fourth byte is 0).
    #[target_feature(enable = "avx2,fma")]
    #[inline]
    fn channel(p: __m256i, c: u32) -> __m256 {
        _mm256_cvtepi32_ps(match c {
            0 => _mm256_and_si256(p, _mm256_set1_epi32(0xff)),
            1 => {
                // The second byte of each word to its first, zeros above: one shuffle (its
                // indices count within 16-byte lanes).
                let [a, b, c, d] = [0x8080_8001u32, 0x8080_8005, 0x8080_8009, 0x8080_800d];
                let [a, b, c, d] = [a as i32, b as i32, c as i32, d as i32];
                _mm256_shuffle_epi8(p, _mm256_setr_epi32(a, b, c, d, a, b, c, d))
            }
            _ => _mm256_srli_epi32::<16>(p),
        })
    }

    /// Where 8 frame points fall: their cells' top-left corners and the fractions past them.
    struct Cells {
        u0: __m256,
        v0: __m256,
        x0: __m256i,
        y0: __m256i,
        fx: __m256,
        fy: __m256,
    }

    #[target_feature(enable = "avx2,fma")]
    #[inline]
    fn cells(u: __m256, v: __m256) -> Cells {
        let (u0, v0) = (_mm256_floor_ps(u), _mm256_floor_ps(v));
        Cells {
            u0,
            v0,
            x0: _mm256_cvttps_epi32(u0),
            y0: _mm256_cvttps_epi32(v0),
            fx: _mm256_sub_ps(u, u0),
            fy: _mm256_sub_ps(v, v0),
        }
    }

    /// Whether every cell and its right and lower neighbours are inside the frame, and their
    /// indices exact as floats (below 2^24). Signed compares: a cell far out converts to
    /// i32::MIN, which is below 0.
    #[target_feature(enable = "avx2,fma")]
    #[inline]
    fn inside(f: &Packed, at: &Cells) -> bool {
        if f.width < 2 || f.height < 2 || f.px.len() > 1 << 24 {
            return false;
        }
        let (w, h) = (f.width as i32 - 1, f.height as i32 - 1);
        let minus = _mm256_set1_epi32(-1);
        let x = _mm256_and_si256(
            _mm256_cmpgt_epi32(at.x0, minus),
            _mm256_cmpgt_epi32(_mm256_set1_epi32(w), at.x0),
        );
        let y = _mm256_and_si256(
            _mm256_cmpgt_epi32(at.y0, minus),
            _mm256_cmpgt_epi32(_mm256_set1_epi32(h), at.y0),
        );
        _mm256_movemask_epi8(_mm256_and_si256(x, y)) == -1
    }

    /// avx512::samples, for 8 frame points.
    #[target_feature(enable = "avx2,fma")]
    #[inline]
    fn samples(
        f: &Packed,
        u: __m256,
        v: __m256,
        norm: (f32, f32),
        runs: Option<(__m256i, usize)>,
    ) -> [__m256; 3] {
        let at = cells(u, v);
        if inside(f, &at) {
            // SAFETY (both): the cells are inside (checked).
            let n = match runs {
                Some((steps, step)) => unsafe { row_runs(f, &at, steps, step) },
                None => unsafe { gathers(f, &at) },
            };
            return mix(n, &at, norm);
        }
        let near = within(at.u0, f.width as f32) && within(at.v0, f.height as f32);
        if near && f.px.len() <= i32::MAX as usize {
            return mix(mirrored(f, &at), &at, norm);
        }
        one_by_one(f, u, v, norm)
    }

    /// The four neighbours (top-left, top-right, bottom-left, bottom-right) of cells inside
    /// the frame, by gathers.
    ///
    /// # Safety
    /// The cells must be [`inside`].
    #[target_feature(enable = "avx2,fma")]
    #[inline]
    unsafe fn gathers(f: &Packed, at: &Cells) -> [__m256i; 4] {
        // Exact in floats: whole numbers below 2^24 (inside).
        let i = _mm256_cvttps_epi32(_mm256_fmadd_ps(at.v0, _mm256_set1_ps(f.width as f32), at.u0));
        let p = f.px.as_ptr() as *const i32;
        // SAFETY: cells and their right and lower neighbours inside the frame (the caller's
        // promise).
        unsafe {
            [
                _mm256_i32gather_epi32::<4>(p, i),
                _mm256_i32gather_epi32::<4>(p.add(1), i),
                _mm256_i32gather_epi32::<4>(p.add(f.width), i),
                _mm256_i32gather_epi32::<4>(p.add(f.width + 1), i),
            ]
        }
    }

    /// The four neighbours of cells within one frame of it, mirrored in.
    #[target_feature(enable = "avx2,fma")]
    #[inline]
    fn mirrored(f: &Packed, at: &Cells) -> [__m256i; 4] {
        let one = _mm256_set1_epi32(1);
        let (xa, xb) = (
            reflect(at.x0, f.width),
            reflect(_mm256_add_epi32(at.x0, one), f.width),
        );
        let (ya, yb) = (
            reflect(at.y0, f.height),
            reflect(_mm256_add_epi32(at.y0, one), f.height),
        );
        let width = _mm256_set1_epi32(f.width as i32);
        let (ra, rb) = (_mm256_mullo_epi32(ya, width), _mm256_mullo_epi32(yb, width));
        let p = f.px.as_ptr() as *const i32;
        // SAFETY: mirrored cells, inside the frame: every point is within one frame of it
        // (the caller's check), where one reflection brings it in.
        unsafe {
            [
                _mm256_i32gather_epi32::<4>(p, _mm256_add_epi32(ra, xa)),
                _mm256_i32gather_epi32::<4>(p, _mm256_add_epi32(ra, xb)),
                _mm256_i32gather_epi32::<4>(p, _mm256_add_epi32(rb, xa)),
                _mm256_i32gather_epi32::<4>(p, _mm256_add_epi32(rb, xb)),
            ]
        }
    }

    /// The bilinear mix of the neighbours' channels, normalised: super::Packed::sample.
    #[target_feature(enable = "avx2,fma")]
    #[inline]
    fn mix(n: [__m256i; 4], at: &Cells, (gain, bias): (f32, f32)) -> [__m256; 3] {
        let gain = _mm256_set1_ps(gain);
        let lower = _mm256_mul_ps(at.fy, gain);
        let upper = _mm256_sub_ps(gain, lower);
        let weights = [
            _mm256_fnmadd_ps(upper, at.fx, upper),
            _mm256_mul_ps(upper, at.fx),
            _mm256_fnmadd_ps(lower, at.fx, lower),
            _mm256_mul_ps(lower, at.fx),
        ];
        let mut out = [_mm256_set1_ps(bias); 3];
        for (c, sum) in (0..3).zip(&mut out) {
            for (p, w) in n.iter().zip(&weights) {
                *sum = _mm256_fmadd_ps(channel(*p, c), *w, *sum);
            }
        }
        out
    }

    /// Points farther out than one frame, one at a time (Packed::sample).
    #[target_feature(enable = "avx2,fma")]
    fn one_by_one(f: &Packed, u: __m256, v: __m256, norm: (f32, f32)) -> [__m256; 3] {
        let (mut us, mut vs) = ([0f32; LANES], [0f32; LANES]);
        // SAFETY: LANES floats into arrays of LANES.
        unsafe {
            _mm256_storeu_ps(us.as_mut_ptr(), u);
            _mm256_storeu_ps(vs.as_mut_ptr(), v);
        }
        let mut out = [[0f32; LANES]; 3];
        for l in 0..LANES {
            let p = f.sample((us[l], vs[l]), norm);
            for c in 0..3 {
                out[c][l] = p[c];
            }
        }
        // SAFETY: LANES floats from arrays of LANES.
        unsafe {
            [
                _mm256_loadu_ps(out[0].as_ptr()),
                _mm256_loadu_ps(out[1].as_ptr()),
                _mm256_loadu_ps(out[2].as_ptr()),
            ]
        }
    }

    /// An unturned row's neighbours: where every lane's cell is every `step`th word from the
    /// first lane's on one frame row, loads instead of gathers.
    ///
    /// # Safety
    /// The cells must be [`inside`].
    #[target_feature(enable = "avx2,fma")]
    #[inline]
    unsafe fn row_runs(f: &Packed, at: &Cells, steps: __m256i, step: usize) -> [__m256i; 4] {
        let first = (_mm256_cvtsi256_si32(at.x0), _mm256_cvtsi256_si32(at.y0));
        let same_x = _mm256_cmpeq_epi32(at.x0, _mm256_add_epi32(_mm256_set1_epi32(first.0), steps));
        let same_y = _mm256_cmpeq_epi32(at.y0, _mm256_set1_epi32(first.1));
        // SAFETY (both): the cells are inside (the caller's promise). A run's loads read from
        // its first lane's cell to its last lane's right neighbour, on that row and the next.
        if _mm256_movemask_epi8(_mm256_and_si256(same_x, same_y)) != -1 {
            return unsafe { gathers(f, at) };
        }
        let start = first.1 as usize * f.width + first.0 as usize;
        unsafe {
            let top = runs(f.px.as_ptr().add(start), step);
            let bottom = runs(f.px.as_ptr().add(start + f.width), step);
            [top[0], top[1], bottom[0], bottom[1]]
        }
    }

    /// The words `at[step * l]` and `at[step * l + 1]` of the 8 lanes `l`, for a step of 1
    /// or 2.
    ///
    /// # Safety
    /// Words up to `at[step * 7 + 1]` must be readable.
    #[target_feature(enable = "avx2,fma")]
    #[inline]
    unsafe fn runs(at: *const u32, step: usize) -> [__m256i; 2] {
        // SAFETY: the caller's promise; step 1 reads 9 words, step 2 reads 16.
        unsafe {
            if step == 1 {
                let left = _mm256_loadu_si256(at as *const _);
                return [left, _mm256_loadu_si256(at.add(1) as *const _)];
            }
            // Each half's even words into its low 128 bits and odd into its high, then the
            // two halves' lows (the even words) and highs (the odd).
            let split = _mm256_setr_epi32(0, 2, 4, 6, 1, 3, 5, 7);
            let lo = _mm256_permutevar8x32_epi32(_mm256_loadu_si256(at as *const _), split);
            let hi = _mm256_permutevar8x32_epi32(_mm256_loadu_si256(at.add(LANES) as *const _), split);
            [
                _mm256_permute2x128_si256::<0x20>(lo, hi),
                _mm256_permute2x128_si256::<0x31>(lo, hi),
            ]
        }
    }

    #[target_feature(enable = "avx2,fma")]
    fn gathered(f: &Packed, row: &Row, mut out: [&mut [f32]; 3]) {
        let n = out[0].len();
        assert!(out.iter().all(|o| o.len() == n), "three channels of a row");
        // Row::point, eight at a time.
        let iota = _mm256_setr_ps(0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0);
        let steps = _mm256_mul_ps(iota, _mm256_set1_ps(row.step as f32));
        let last = _mm256_set1_ps(row.last as f32);
        let (c, s) = (_mm256_set1_ps(row.c), _mm256_set1_ps(row.s));
        let (u0, v0) = (_mm256_set1_ps(row.u), _mm256_set1_ps(row.v));
        let runs = match row.s == 0.0 && (row.step == 1 || row.step == 2) {
            true => Some((_mm256_cvttps_epi32(steps), row.step)),
            false => None,
        };
        for j in (0..n).step_by(LANES) {
            // Whole numbers below 2^24, exact as floats.
            let first = _mm256_set1_ps((row.first + row.step * j) as f32);
            let xs = _mm256_min_ps(_mm256_add_ps(first, steps), last);
            // Row::point: unfused.
            let (u, v) = (
                _mm256_add_ps(_mm256_mul_ps(c, xs), u0),
                _mm256_sub_ps(v0, _mm256_mul_ps(s, xs)),
            );
            let values = samples(f, u, v, (row.gain, row.bias), runs);
            let lanes = (n - j).min(LANES);
            for (value, o) in values.into_iter().zip(&mut out) {
                let mut block = [0f32; LANES];
                // SAFETY: LANES floats into an array of LANES.
                unsafe { _mm256_storeu_ps(block.as_mut_ptr(), value) };
                o[j..j + lanes].copy_from_slice(&block[..lanes]);
            }
        }
    }

    /// super::pack, four pixels (12 bytes) at a time to a byte shuffle.
    #[target_feature(enable = "avx2,fma")]
    pub fn pack(rgb: &[u8], px: &mut [u32]) {
        assert_eq!(rgb.len(), 3 * px.len(), "three bytes a pixel");
        let spread = _mm_setr_epi8(0, 1, 2, -1, 3, 4, 5, -1, 6, 7, 8, -1, 9, 10, 11, -1);
        // Each load reads 16 bytes for 12: the last pixels go the plain way.
        let quads = rgb.len().saturating_sub(4) / 12;
        for q in 0..quads {
            // SAFETY: for q < quads, 12q + 16 <= rgb.len(): the load's bytes lie inside `rgb`,
            // and words 4q..4q + 4 inside `px` (4q + 4 <= rgb.len() / 3).
            unsafe {
                let bytes = _mm_loadu_si128(rgb.as_ptr().add(12 * q) as *const _);
                _mm_storeu_si128(
                    px.as_mut_ptr().add(4 * q) as *mut _,
                    _mm_shuffle_epi8(bytes, spread),
                );
            }
        }
        super::pack(&rgb[12 * quads..], &mut px[4 * quads..]);
    }

    pub fn kernel(f: &Packed, row: &Row, out: [&mut [f32]; 3]) {
        // SAFETY: `of` hands this out only where the CPU has AVX2 and FMA.
        unsafe { gathered(f, row, out) }
    }
}

/// The kernel of the path [`Isa::chosen`] names.
fn best() -> Kernel {
    of(Isa::chosen())
}

/// A path's kernel. Panics where the CPU cannot run it.
fn of(isa: Isa) -> Kernel {
    assert!(isa.runs_here(), "this CPU cannot run the {isa} views");
    match isa {
        // No NEON code: the plain loops, compiled for NEON, are its path.
        Isa::Plain | Isa::Neon => plain,
        #[cfg(target_arch = "x86_64")]
        Isa::Avx2 => avx2::kernel,
        #[cfg(target_arch = "x86_64")]
        Isa::Avx512 => avx512::kernel,
        #[cfg(not(target_arch = "x86_64"))]
        _ => unreachable!("{isa} runs here (asserted) but is not an x86-64 path"),
    }
}

/// Every path this CPU can run that has code of its own, the plain one first: for tests.
#[cfg(test)]
fn runnable() -> Vec<(Isa, Kernel)> {
    let own = Isa::runnable().into_iter().filter(|i| *i != Isa::Neon);
    own.map(|i| (i, of(i))).collect()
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
        let row = Row::of(view, y, (0, 1), width - 1, norm);
        let at = y * width..(y + 1) * width;
        kernel(frame, &row, [&mut r[at.clone()], &mut g[at.clone()], &mut b[at]]);
    }
}

/// Writes rows `rows` of `view` of `frame`, normalised, straight into the phased input of
/// `conv` (graspnet_net::hand_conv::Conv::phased_mut: each stride phase of each channel its own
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
            let row = Row::of(view, y, (px, s), px + s * (count - 1), norm);
            let starts = [0, 1, 2].map(|c| conv.phase_of(c, y % s, px) + (y / s) * pw);
            let (first, rest) = phased.split_at_mut(starts[1]);
            let (second, third) = rest.split_at_mut(starts[2] - starts[1]);
            let channels = [&mut first[starts[0]..], second, third];
            kernel(frame, &row, channels.map(|c| &mut c[..count]));
        }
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
    fn every_kernel_gives_the_point_at_a_time_samples() {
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
            let want = point_at_a_time(&f, &view, norm);
            // And the point-at-a-time samples are the view's bilinear samples, to f32's
            // rounding of where the points fall.
            let exact = bilinear_f64(&f, &view, norm);
            let far = want
                .iter()
                .zip(&exact)
                .map(|(a, b)| (*a as f64 - b).abs())
                .fold(0.0, f64::max);
            assert!(far < 1e-3, "{view:?}: {far} from the exact samples");
            for (isa, kernel) in runnable() {
                let mut got = vec![0f32; n];
                view_with(kernel, &f, &view, norm, &mut got);
                let same = agrees(isa, &got, &want);
                assert!(
                    same,
                    "{view:?}: the {isa} kernel differs from the point-at-a-time samples"
                );
            }
        }
    }

    /// Whether a path's samples are the reference's as it promises: bit for bit on a vector
    /// path (fused as the reference is), within 1e-5 on the plain one (unfused).
    fn agrees(isa: Isa, got: &[f32], want: &[f32]) -> bool {
        got.len() == want.len()
            && got.iter().zip(want).all(|(a, b)| match isa {
                Isa::Plain => (a - b).abs() <= 1e-5,
                _ => a.to_bits() == b.to_bits(),
            })
    }

    /// The view sampled one point at a time (`Packed::sample`): the reference every vector
    /// kernel must equal bit for bit, and the plain one to a rounding.
    fn point_at_a_time(f: &Packed, view: &View, norm: (f32, f32)) -> Vec<f32> {
        let (w, h) = view.size;
        let mut want = vec![0f32; 3 * w * h];
        for y in 0..h {
            let row = Row::of(view, y, (0, 1), w - 1, norm);
            for x in 0..w {
                let p = f.sample(row.point(x), norm);
                for ch in 0..3 {
                    want[ch * w * h + y * w + x] = p[ch];
                }
            }
        }
        want
    }

    /// The view as its definition says, in f64: pixel (x, y) at `at + R(deg) ((x, y) -
    /// reference)`, bilinear, the frame mirrored outside, normalised.
    fn bilinear_f64(f: &Packed, view: &View, (gain, bias): (f32, f32)) -> Vec<f64> {
        let (w, h) = view.size;
        let (s, c) = (view.deg as f64).to_radians().sin_cos();
        let mut out = vec![0f64; 3 * w * h];
        for y in 0..h {
            for x in 0..w {
                let dx = x as f64 - view.reference.0 as f64;
                let dy = y as f64 - view.reference.1 as f64;
                let u = view.at.0 as f64 + c * dx + s * dy;
                let v = view.at.1 as f64 - s * dx + c * dy;
                let (x0, y0) = (u.floor(), v.floor());
                let (fx, fy) = (u - x0, v - y0);
                let px = |i: f64, j: f64| {
                    let (i, j) = (reflect(i as i64, f.width), reflect(j as i64, f.height));
                    unpack(f.px[j * f.width + i]).map(f64::from)
                };
                let corners = [
                    px(x0, y0),
                    px(x0 + 1.0, y0),
                    px(x0, y0 + 1.0),
                    px(x0 + 1.0, y0 + 1.0),
                ];
                let weights = [(1.0 - fx) * (1.0 - fy), fx * (1.0 - fy), (1.0 - fx) * fy, fx * fy];
                for ch in 0..3 {
                    let value: f64 = (0..4).map(|k| corners[k][ch] * weights[k]).sum();
                    out[ch * w * h + y * w + x] = value * gain as f64 + bias as f64;
                }
            }
        }
        out
    }

    #[test]
    fn tiny_frames_and_far_views_read_only_the_frame_on_every_kernel() {
        // Sides of 1, 2 and 3 px, views straddling the edges and far outside: every kernel
        // must give the point-at-a-time samples (which mirror the frame, never read past it).
        let norm = (1.0 / 255.0 / 0.25, -2.0);
        for (w, h) in [(1, 1), (1, 480), (480, 1), (2, 2), (2, 3), (3, 1), (3, 3)] {
            let rgb: Vec<u8> = (0..3 * w * h).map(|i| (17 + i * 31 % 239) as u8).collect();
            let f = Packed::new(w, h, &rgb);
            for (size, at, deg) in [
                ((128, 128), (0.0, 0.0), 0.0),
                ((128, 128), (5000.0, -3000.0), 0.0),
                ((64, 16), (-0.5, 0.5), 33.0),
                ((40, 40), (1e5, 1e5), -20.0),
            ] {
                let view = View {
                    size,
                    reference: (20.0, 8.0),
                    at,
                    deg,
                };
                let want = point_at_a_time(&f, &view, norm);
                for (isa, kernel) in runnable() {
                    let mut got = vec![0f32; want.len()];
                    view_with(kernel, &f, &view, norm, &mut got);
                    let same = agrees(isa, &got, &want);
                    assert!(
                        same,
                        "{w}x{h} frame, {view:?}: the {isa} kernel differs from the point-at-a-time samples"
                    );
                }
            }
        }
    }

    proptest::proptest! {
        #![proptest_config(proptest::test_runner::Config::with_cases(64))]

        /// Random frames from 1 px a side, views of any turn anywhere from inside to far
        /// outside: every path gives the point-at-a-time samples (bit for bit, or to a rounding on the plain path).
        #[test]
        fn random_frames_and_views_give_the_point_at_a_time_samples_on_every_path(
            (w, h) in (1usize..40, 1usize..40),
            size in (1usize..48, 1usize..12),
            reference in (-20f32..60.0, -20f32..20.0),
            at in (-150f32..150.0, -150f32..150.0),
            far in proptest::sample::select(vec![1f32, 1.0, 1.0, 30.0, 1e4]),
            deg in -180f32..180.0,
            seed in 0usize..1000,
        ) {
            let rgb: Vec<u8> = (0..3 * w * h).map(|i| ((i * 7919 + seed * 31) % 251) as u8).collect();
            let f = Packed::new(w, h, &rgb);
            let view = View { size, reference, at: (at.0 * far, at.1 * far), deg };
            let norm = (1.0 / 255.0 / 0.25, -2.0);
            let want = point_at_a_time(&f, &view, norm);
            for (isa, kernel) in runnable() {
                let mut got = vec![f32::NAN; want.len()];
                view_with(kernel, &f, &view, norm, &mut got);
                let same = agrees(isa, &got, &want);
                proptest::prop_assert!(same, "{}x{} frame, {:?}: {} differs", w, h, view, isa);
            }
        }
    }

    #[test]
    fn the_largest_frame_the_limits_allow_is_sampled_to_its_far_corner_on_every_path() {
        // 4096 x 4096: 2^24 pixels, where a cell's index is still exact as a float.
        let side = crate::MAX_SIDE;
        let rgb: Vec<u8> = (0..3 * side * side).map(|i| (i % 253) as u8).collect();
        let f = Packed::new(side, side, &rgb);
        let norm = (1.0 / 255.0, 0.0);
        for (at, deg) in [
            ((4095.5, 4095.5), 0.0),
            ((4094.7, 4090.2), 30.0),
            ((4096.0, 0.0), -90.0),
        ] {
            let view = View {
                size: (48, 16),
                reference: (24.0, 8.0),
                at,
                deg,
            };
            let want = point_at_a_time(&f, &view, norm);
            for (isa, kernel) in runnable() {
                let mut got = vec![f32::NAN; want.len()];
                view_with(kernel, &f, &view, norm, &mut got);
                let same = agrees(isa, &got, &want);
                assert!(
                    same,
                    "{view:?}: the {isa} kernel differs from the point-at-a-time samples"
                );
            }
        }
    }

    #[test]
    #[should_panic(expected = "bytes")]
    fn a_frame_whose_bytes_do_not_match_its_size_is_refused() {
        Packed::new(4, 4, &[0; 47]);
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
    fn a_frame_packs_a_pixel_to_a_word_on_every_path() {
        // Lengths around each path's block (4 and 16 pixels), so that every tail is met.
        for pixels in (0..40).chain([97 * 61]) {
            let rgb: Vec<u8> = (0..3 * pixels).map(|i| ((i * 7919) % 251) as u8).collect();
            for (isa, _) in runnable() {
                let mut px = vec![u32::MAX; pixels];
                pack_on(isa, &rgb, &mut px);
                for (i, w) in px.iter().enumerate() {
                    let want =
                        rgb[3 * i] as u32 | (rgb[3 * i + 1] as u32) << 8 | (rgb[3 * i + 2] as u32) << 16;
                    assert_eq!(*w, want, "{isa}, {pixels} pixels: pixel {i}");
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
