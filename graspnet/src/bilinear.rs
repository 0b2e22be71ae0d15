//! Bilinear samples of a frame, [`BLOCK`] points at a time: the training crops and the turned
//! frames of hard-negative mining.
//!
//! Why: drawing a batch of 64 crops took 17 ms of CPU one point at a time, more than half of
//! what the training step itself takes on both cores (docs/benchmarks.md). With AVX-512 the
//! four neighbours of 16 points are gathered at once. The arithmetic is the point-at-a-time
//! code's, in its order and without fused multiply-adds, so the samples are the same bits
//! on every machine. A block with a point near the edge (where the frame is mirrored) takes
//! the point-at-a-time path.

use crate::frame::Frame;
use crate::isa::Isa;

pub const BLOCK: usize = 16;

/// Samples of `frame` at the points `(u[l], v[l])`: channel `ch` of point `l` into `out[ch][l]`.
pub type Kernel = fn(&Frame, &[f32; BLOCK], &[f32; BLOCK], [&mut [f32]; 3]);

fn plain(frame: &Frame, u: &[f32; BLOCK], v: &[f32; BLOCK], out: [&mut [f32]; 3]) {
    let [r, g, b] = out;
    let mut pixel = [0f32; 3];
    for l in 0..BLOCK {
        frame.bilinear(u[l], v[l], &mut pixel);
        (r[l], g[l], b[l]) = (pixel[0], pixel[1], pixel[2]);
    }
}

#[cfg(target_arch = "x86_64")]
mod avx512 {
    use super::{BLOCK, Frame};
    use std::arch::x86_64::*;

    #[target_feature(enable = "avx512f")]
    fn gathered(frame: &Frame, us: &[f32; BLOCK], vs: &[f32; BLOCK], out: [&mut [f32]; 3]) {
        let (w, h) = (frame.width, frame.height);
        // SAFETY: loads of BLOCK values from arrays of BLOCK; the gathers read cells
        // (x0 + {0, 1}, y0 + {0, 1}) of each plane, inside the frame by the check before them
        // (a pair's 8 bytes, unaligned, which gathers allow).
        unsafe {
            let (u, v) = (_mm512_loadu_ps(us.as_ptr()), _mm512_loadu_ps(vs.as_ptr()));
            const DOWN: i32 = _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC;
            let (u0, v0) = (_mm512_roundscale_ps::<DOWN>(u), _mm512_roundscale_ps::<DOWN>(v));
            let inside = _mm512_cmp_ps_mask::<_CMP_GE_OQ>(u0, _mm512_setzero_ps())
                & _mm512_cmp_ps_mask::<_CMP_LE_OQ>(u0, _mm512_set1_ps(w as f32 - 2.0))
                & _mm512_cmp_ps_mask::<_CMP_GE_OQ>(v0, _mm512_setzero_ps())
                & _mm512_cmp_ps_mask::<_CMP_LE_OQ>(v0, _mm512_set1_ps(h as f32 - 2.0));
            if inside != 0xffff || w * h * 3 > i32::MAX as usize {
                return super::plain(frame, us, vs, out);
            }
            let (fu, fv) = (_mm512_sub_ps(u, u0), _mm512_sub_ps(v, v0));
            let (x0, y0) = (_mm512_cvttps_epi32(u0), _mm512_cvttps_epi32(v0));
            let at = _mm512_add_epi32(_mm512_mullo_epi32(y0, _mm512_set1_epi32(w as i32)), x0);
            let at_d = _mm512_add_epi32(at, _mm512_set1_epi32(w as i32));
            // A neighbour and the one to its right are one 64-bit element: gathering pairs
            // reads half as many elements, and a gather's cost goes by its elements.
            let halves = |at: __m512i| (_mm512_castsi512_si256(at), _mm512_extracti64x4_epi64::<1>(at));
            let ((top_lo, top_hi), (down_lo, down_hi)) = (halves(at), halves(at_d));
            let even = _mm512_setr_epi32(0, 2, 4, 6, 8, 10, 12, 14, 16, 18, 20, 22, 24, 26, 28, 30);
            let odd = _mm512_add_epi32(even, _mm512_set1_epi32(1));
            let lerp =
                |a: __m512, b: __m512, f: __m512| _mm512_add_ps(a, _mm512_mul_ps(_mm512_sub_ps(b, a), f));
            for (plane, o) in frame.data.chunks_exact(w * h).zip(out) {
                assert!(o.len() >= BLOCK, "an output block");
                let p = plane.as_ptr() as *const f64;
                let row = |lo: __m256i, hi: __m256i| {
                    let (lo, hi) = (
                        _mm512_castpd_ps(_mm512_i32gather_pd::<4>(lo, p)),
                        _mm512_castpd_ps(_mm512_i32gather_pd::<4>(hi, p)),
                    );
                    let (left, right) = (
                        _mm512_permutex2var_ps(lo, even, hi),
                        _mm512_permutex2var_ps(lo, odd, hi),
                    );
                    lerp(left, right, fu)
                };
                let (top, bottom) = (row(top_lo, top_hi), row(down_lo, down_hi));
                _mm512_storeu_ps(o.as_mut_ptr(), lerp(top, bottom, fv));
            }
        }
    }

    pub fn kernel(frame: &Frame, u: &[f32; BLOCK], v: &[f32; BLOCK], out: [&mut [f32]; 3]) {
        // SAFETY: `of` hands this out only where the CPU has AVX-512.
        unsafe { gathered(frame, u, v, out) }
    }
}

#[cfg(target_arch = "x86_64")]
mod avx2 {
    use super::{BLOCK, Frame};
    use std::arch::x86_64::*;

    const HALF: usize = BLOCK / 2;

    /// avx512::gathered, as two halves of eight points.
    #[target_feature(enable = "avx2")]
    fn gathered(frame: &Frame, us: &[f32; BLOCK], vs: &[f32; BLOCK], out: [&mut [f32]; 3]) {
        let (w, h) = (frame.width, frame.height);
        let [r, g, b] = out;
        assert!(
            r.len() >= BLOCK && g.len() >= BLOCK && b.len() >= BLOCK,
            "an output block"
        );
        if w * h * 3 > i32::MAX as usize {
            return super::plain(frame, us, vs, [r, g, b]);
        }
        // SAFETY: loads of HALF values at 0 and HALF of arrays of BLOCK; the gathers read
        // cells (x0 + {0, 1}, y0 + {0, 1}) of each plane (as pairs: `pairs`' promise), inside
        // the frame by the check before them; the stores write HALF values at 0 and HALF of
        // outputs of BLOCK or more.
        // A second half with a point near the edge sends the whole block the plain way,
        // which writes over the first.
        unsafe {
            for start in [0, HALF] {
                let (u, v) = (
                    _mm256_loadu_ps(us.as_ptr().add(start)),
                    _mm256_loadu_ps(vs.as_ptr().add(start)),
                );
                let (u0, v0) = (_mm256_floor_ps(u), _mm256_floor_ps(v));
                let inside = _mm256_and_ps(
                    _mm256_and_ps(
                        _mm256_cmp_ps::<_CMP_GE_OQ>(u0, _mm256_setzero_ps()),
                        _mm256_cmp_ps::<_CMP_LE_OQ>(u0, _mm256_set1_ps(w as f32 - 2.0)),
                    ),
                    _mm256_and_ps(
                        _mm256_cmp_ps::<_CMP_GE_OQ>(v0, _mm256_setzero_ps()),
                        _mm256_cmp_ps::<_CMP_LE_OQ>(v0, _mm256_set1_ps(h as f32 - 2.0)),
                    ),
                );
                if _mm256_movemask_ps(inside) != 0xff {
                    return super::plain(frame, us, vs, [r, g, b]);
                }
                let (fu, fv) = (_mm256_sub_ps(u, u0), _mm256_sub_ps(v, v0));
                let (x0, y0) = (_mm256_cvttps_epi32(u0), _mm256_cvttps_epi32(v0));
                let at = _mm256_add_epi32(_mm256_mullo_epi32(y0, _mm256_set1_epi32(w as i32)), x0);
                let at_d = _mm256_add_epi32(at, _mm256_set1_epi32(w as i32));
                let outs = [r.as_mut_ptr(), g.as_mut_ptr(), b.as_mut_ptr()];
                for (plane, o) in frame.data.chunks_exact(w * h).zip(outs) {
                    let p = plane.as_ptr() as *const f64;
                    let (top, bottom) = (pairs(p, at, fu), pairs(p, at_d, fu));
                    _mm256_storeu_ps(o.add(start), lerp(top, bottom, fv));
                }
            }
        }
    }

    /// The neighbours at `at` and to their right, as avx512's `row`: eight pairs gathered as
    /// 64-bit elements, split into left and right, and `lerp`ed by `fu`.
    ///
    /// # Safety
    /// Each `at` and the cell after it lie in the plane `p` points to.
    #[target_feature(enable = "avx2")]
    #[inline]
    unsafe fn pairs(p: *const f64, at: __m256i, fu: __m256) -> __m256 {
        // SAFETY: as the caller promises.
        let (lo, hi) = unsafe {
            (
                _mm256_castpd_ps(_mm256_i32gather_pd::<4>(p, _mm256_castsi256_si128(at))),
                _mm256_castpd_ps(_mm256_i32gather_pd::<4>(p, _mm256_extracti128_si256::<1>(at))),
            )
        };
        // Per 128-bit lane: pairs 0, 1 of `lo` and 0, 1 of `hi`; then the lanes in order.
        const ORDER: i32 = 0b11_01_10_00;
        let left =
            _mm256_permute4x64_pd::<ORDER>(_mm256_castps_pd(_mm256_shuffle_ps::<0b10_00_10_00>(lo, hi)));
        let right =
            _mm256_permute4x64_pd::<ORDER>(_mm256_castps_pd(_mm256_shuffle_ps::<0b11_01_11_01>(lo, hi)));
        lerp(_mm256_castpd_ps(left), _mm256_castpd_ps(right), fu)
    }

    /// `a + (b - a) * f`, unfused, as the point-at-a-time code.
    #[target_feature(enable = "avx2")]
    #[inline]
    fn lerp(a: __m256, b: __m256, f: __m256) -> __m256 {
        _mm256_add_ps(a, _mm256_mul_ps(_mm256_sub_ps(b, a), f))
    }

    pub fn kernel(frame: &Frame, u: &[f32; BLOCK], v: &[f32; BLOCK], out: [&mut [f32]; 3]) {
        // SAFETY: `of` hands this out only where the CPU has AVX2.
        unsafe { gathered(frame, u, v, out) }
    }
}

/// The kernel of the path [`Isa::chosen`] names.
pub fn best() -> Kernel {
    of(Isa::chosen())
}

/// A path's kernel. Panics where the CPU cannot run it.
pub fn of(isa: Isa) -> Kernel {
    assert!(isa.runs_here(), "this CPU cannot run the {isa} sampler");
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
pub fn runnable() -> Vec<(Isa, Kernel)> {
    let own = Isa::runnable().into_iter().filter(|i| *i != Isa::Neon);
    own.map(|i| (i, of(i))).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_kernel_gives_the_point_at_a_time_samples_bit_for_bit() {
        let (width, height) = (97, 61);
        let data = (0..3 * width * height)
            .map(|i| ((i * 7919) % 1009) as f32 / 1009.0)
            .collect();
        let frame = Frame { width, height, data };
        // Blocks well inside, blocks that touch the edges, and blocks partly outside.
        for (k, (cu, cv, step)) in [
            (40.3, 30.7, 0.37),
            (0.2, 59.5, 1.9),
            (-3.5, 10.0, 0.8),
            (80.0, 2.0, 1.01),
        ]
        .into_iter()
        .enumerate()
        {
            let us: [f32; BLOCK] = std::array::from_fn(|l| cu + step * l as f32);
            let vs: [f32; BLOCK] = std::array::from_fn(|l| cv - 0.3 * step * l as f32);
            let want: Vec<[f32; 3]> = (0..BLOCK)
                .map(|l| {
                    let mut p = [0f32; 3];
                    frame.bilinear(us[l], vs[l], &mut p);
                    p
                })
                .collect();
            for (isa, kernel) in runnable() {
                let mut out = [[0f32; BLOCK]; 3];
                let [r, g, b] = &mut out;
                kernel(&frame, &us, &vs, [r, g, b]);
                for (l, w) in want.iter().enumerate() {
                    let got = [out[0][l], out[1][l], out[2][l]];
                    assert_eq!(
                        got.map(f32::to_bits),
                        w.map(f32::to_bits),
                        "{isa}: block {k}, point {l}"
                    );
                }
            }
        }
    }

    proptest::proptest! {
        #![proptest_config(proptest::test_runner::Config::with_cases(128))]

        /// Random frames from 1 px a side and blocks of points from inside to far outside:
        /// every path gives the point-at-a-time samples, bit for bit.
        #[test]
        fn random_frames_and_points_give_the_plain_samples_on_every_path(
            (width, height) in (1usize..30, 1usize..30),
            start in (-40f32..70.0, -40f32..70.0),
            step in (-2f32..2.0, -2f32..2.0),
            seed in 0usize..1000,
        ) {
            let data = (0..3 * width * height).map(|i| ((i * 7919 + seed) % 1009) as f32 / 1009.0).collect();
            let frame = Frame { width, height, data };
            let us: [f32; BLOCK] = std::array::from_fn(|l| start.0 + step.0 * l as f32);
            let vs: [f32; BLOCK] = std::array::from_fn(|l| start.1 + step.1 * l as f32);
            let (_, plain) = runnable()[0];
            let mut want = [[0f32; BLOCK]; 3];
            let [r, g, b] = &mut want;
            plain(&frame, &us, &vs, [r, g, b]);
            for (isa, kernel) in runnable() {
                let mut got = [[f32::NAN; BLOCK]; 3];
                let [r, g, b] = &mut got;
                kernel(&frame, &us, &vs, [r, g, b]);
                let same = got.iter().flatten().zip(want.iter().flatten()).all(|(a, b)| a.to_bits() == b.to_bits());
                proptest::prop_assert!(same, "{}x{}: {} differs", width, height, isa);
            }
        }
    }
}
