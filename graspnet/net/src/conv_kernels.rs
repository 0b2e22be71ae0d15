//! The inner loops of [`crate::hand_conv`]: a convolution and its weight gradient, each on a
//! group of [`GROUP`] output channels, reading every tap's inputs straight from the phased
//! input (an "indirect" matrix product: no tap rows copied out, nothing packed). The input
//! gradient is the first loop again, over the output's gradient.
//!
//! Why by hand: with a matrix-product crate (matrixmultiply) the tap rows were copied out,
//! then packed again by the crate, and the copies cost as much as the arithmetic; the step
//! went from 29 to 13.5 ms (docs/benchmarks.md). The loops run over blocks of [`LANES`]
//! output cells held in registers and are compiled three times: for AVX-512, for AVX2 with
//! FMA, and plain ([`crate::lanes`]); the CPU's best is picked at run time.

use crate::isa::Isa;
pub use crate::lanes::{Aligned, LANES};
use crate::lanes::{Lanes, Plain};

/// Output channels per kernel call; a layer with fewer (or a remainder) is padded with zero
/// weights.
pub const GROUP: usize = 8;
const _: () = assert!(GROUP == 8, "Lanes::sums sums eight blocks");

/// `out[c][q] = sum over taps t of w[t][c] * x[start[t] + q]`, for `q` in `0..span`.
/// `w` `[taps][GROUP]`, `out` `[GROUP][span]`; `span` a multiple of [`LANES`]. Three blocks
/// of cells a pass (3 x 8 sums in 24 of AVX-512's 32 registers), so that each weight loaded
/// serves three products.
#[inline(always)]
fn forward<V: Lanes>(w: &[f32], starts: &[usize], x: &[f32], span: usize, out: &mut [f32]) {
    let mut q = 0;
    while q + 3 * LANES <= span {
        blocks::<V, 3>(w, starts, x, span, q, out);
        q += 3 * LANES;
    }
    match (span - q) / LANES {
        2 => blocks::<V, 2>(w, starts, x, span, q, out),
        1 => blocks::<V, 1>(w, starts, x, span, q, out),
        _ => {}
    }
}

/// [`forward`] for the `B` blocks of cells from `q` on.
#[inline(always)]
fn blocks<V: Lanes, const B: usize>(
    w: &[f32],
    starts: &[usize],
    x: &[f32],
    span: usize,
    q: usize,
    out: &mut [f32],
) {
    let mut acc = [[V::zero(); GROUP]; B];
    for (t, &start) in starts.iter().enumerate() {
        // Not `array::from_fn`: its closure runs inside core's code, which has not the
        // caller's instruction set, and every load there became a call (AVX2's whole
        // search 145 -> 75 ms).
        let mut v = [V::zero(); B];
        for (b, v) in v.iter_mut().enumerate() {
            *v = V::load(&x[start + q + b * LANES..]);
        }
        let wt = &w[t * GROUP..(t + 1) * GROUP];
        for c in 0..GROUP {
            let wc = V::splat(wt[c]);
            for b in 0..B {
                acc[b][c] = acc[b][c].mac(wc, v[b]);
            }
        }
    }
    for (b, acc) in acc.into_iter().enumerate() {
        for (c, a) in acc.into_iter().enumerate() {
            a.store(&mut out[c * span + q + b * LANES..]);
        }
    }
}

type Sums<V> = [[V; GROUP]; TAPS];

thread_local! {
    /// [`weight_gradient`]'s running sums, kept between calls: allocating them per call
    /// (206 KB for conv4) cost more than conv4's arithmetic.
    static SUMS: std::cell::Cell<Vec<f32>> = const { std::cell::Cell::new(Vec::new()) };
}

/// `dw[t][c] = sum over q of dy[c][q] * x[start[t] + q]`: `dy` `[GROUP][span]`, `dw`
/// `[taps][GROUP]`. [`TAPS`] taps at a time, so that each load of `dy` serves that many
/// products; and [`CHUNK`] cells at a time, so that the part of `dy` every tap reads again
/// stays in the L1 cache; the running sums wait in memory between chunks. (No closures in
/// here: they would not inherit the caller's instruction set, and every intrinsic would
/// become a call.)
#[inline(always)]
fn weight_gradient<V: Lanes>(dy: &[f32], starts: &[usize], x: &[f32], span: usize, dw: &mut [f32]) {
    let per_pass = TAPS * GROUP * LANES;
    let mut sums = SUMS.take();
    sums.clear();
    sums.resize(starts.len().div_ceil(TAPS) * per_pass, 0.0);
    for first in (0..span).step_by(CHUNK) {
        let cells = first..(first + CHUNK).min(span);
        for (some, acc) in starts.chunks(TAPS).zip(sums.chunks_exact_mut(per_pass)) {
            let mut a: Sums<V> = [[V::zero(); GROUP]; TAPS];
            for (k, row) in a.iter_mut().enumerate() {
                for (c, v) in row.iter_mut().enumerate() {
                    *v = V::load(&acc[(k * GROUP + c) * LANES..]);
                }
            }
            a = pass(dy, some, x, span, cells.clone(), a);
            for (k, row) in a.iter().enumerate() {
                for (c, v) in row.iter().enumerate() {
                    v.store(&mut acc[(k * GROUP + c) * LANES..]);
                }
            }
        }
    }
    for (acc, out) in sums.chunks_exact(per_pass).zip(dw.chunks_mut(TAPS * GROUP)) {
        for (k, d) in out.chunks_mut(GROUP).enumerate() {
            let mut a = [V::zero(); GROUP];
            for (c, v) in a.iter_mut().enumerate() {
                *v = V::load(&acc[(k * GROUP + c) * LANES..]);
            }
            d.copy_from_slice(&V::sums(a)[..d.len()]);
        }
    }
    SUMS.set(sums);
}

/// The products of one pass's taps over the cells `cells`, added to `a`. A last, short pass
/// repeats its last tap; only its own sums are kept.
#[inline(always)]
fn pass<V: Lanes>(
    dy: &[f32],
    some: &[usize],
    x: &[f32],
    span: usize,
    cells: std::ops::Range<usize>,
    mut a: Sums<V>,
) -> Sums<V> {
    let s: [usize; TAPS] = std::array::from_fn(|k| some[k.min(some.len() - 1)]);
    for q in cells.step_by(LANES) {
        let v: [V; TAPS] = [
            V::load(&x[s[0] + q..]),
            V::load(&x[s[1] + q..]),
            V::load(&x[s[2] + q..]),
        ];
        for c in 0..GROUP {
            let d = V::load(&dy[c * span + q..]);
            for k in 0..TAPS {
                a[k][c] = a[k][c].mac(d, v[k]);
            }
        }
    }
    a
}

/// Cells per chunk of [`weight_gradient`]: a group's output gradient for them is 32 KB.
const CHUNK: usize = 1024;

/// Taps per pass of [`weight_gradient`]: 3 x 8 sums, 3 inputs and one gradient block fill 28
/// of AVX-512's 32 registers.
const TAPS: usize = 3;

/// A loop over taps: (weights or output gradient, tap starts, input, span, output).
pub type Loop = fn(&[f32], &[usize], &[f32], usize, &mut [f32]);

/// A layer's output row into the next layer's two column phases (stride 2): (the row, its
/// bias, the even cells' phase, the odd cells').
pub type ReluSplit = fn(&[f32], f32, &mut [f32], &mut [f32]);

/// The loops compiled for one instruction set.
pub struct Kernels {
    pub forward: Loop,
    pub weight_gradient: Loop,
    pub relu_split: ReluSplit,
}

/// Each cell of `row` plus `bias`, floored at 0, the even cells into `even` and the odd into
/// `odd`. Plain loops, for the compiler to vectorise for each instruction set: between two
/// layers of the search this pass was a tenth of its time at SSE2's four lanes.
#[inline(always)]
fn relu_split(row: &[f32], bias: f32, even: &mut [f32], odd: &mut [f32]) {
    let pairs = row.len() / 2;
    let halves = even[..pairs].iter_mut().zip(&mut odd[..pairs]);
    for ((e, o), pair) in halves.zip(row.chunks_exact(2)) {
        (*e, *o) = ((pair[0] + bias).max(0.0), (pair[1] + bias).max(0.0));
    }
    if row.len() % 2 == 1 {
        even[pairs] = (row[row.len() - 1] + bias).max(0.0);
    }
}

macro_rules! compiled_for {
    ($name:ident, $lanes:ident, $features:literal) => {
        #[cfg(target_arch = "x86_64")]
        mod $name {
            #[target_feature(enable = $features)]
            fn forward(w: &[f32], s: &[usize], x: &[f32], span: usize, out: &mut [f32]) {
                super::forward::<crate::lanes::x86::$lanes>(w, s, x, span, out)
            }
            #[target_feature(enable = $features)]
            fn weight_gradient(dy: &[f32], s: &[usize], x: &[f32], span: usize, dw: &mut [f32]) {
                super::weight_gradient::<crate::lanes::x86::$lanes>(dy, s, x, span, dw)
            }
            #[target_feature(enable = $features)]
            fn relu_split(row: &[f32], bias: f32, even: &mut [f32], odd: &mut [f32]) {
                super::relu_split(row, bias, even, odd)
            }
            // SAFETY (each): handed out by `of` only where the CPU has the features.
            pub const KERNELS: super::Kernels = super::Kernels {
                forward: |w, s, x, span, out| unsafe { forward(w, s, x, span, out) },
                weight_gradient: |dy, s, x, span, dw| unsafe { weight_gradient(dy, s, x, span, dw) },
                relu_split: |row, bias, even, odd| unsafe { relu_split(row, bias, even, odd) },
            };
        }
    };
}

compiled_for!(avx512, Avx512, "avx512f,fma");
compiled_for!(avx2, Avx2, "avx2,fma");

/// [`forward`] for AVX2's sixteen registers: the generic loop's 3 blocks x 8 channels of two
/// registers each are 48 sums, which spilled. Here four channels at a time over a block of
/// [`LANES`] cells, two runs of 8: 8 sums, 2 inputs and a weight (the whole search 75 -> 52
/// ms here; three runs, 12 sums, spilled again: 58 ms). The same fused products in the same
/// order of taps: the generic loop's bits.
#[cfg(target_arch = "x86_64")]
mod avx2_forward {
    use super::{GROUP, LANES};
    use std::arch::x86_64::*;

    const RUN: usize = 8;
    const RUNS: usize = LANES / RUN;

    #[target_feature(enable = "avx2,fma")]
    pub(super) fn forward(w: &[f32], starts: &[usize], x: &[f32], span: usize, out: &mut [f32]) {
        assert!(span.is_multiple_of(LANES), "a span of whole blocks");
        assert!(
            w.len() >= starts.len() * GROUP && out.len() >= GROUP * span,
            "weights and outputs"
        );
        assert!(
            starts.iter().all(|&s| s + span <= x.len()),
            "every tap's run inside the input"
        );
        for q in (0..span).step_by(LANES) {
            // SAFETY: cells q..q + LANES <= span of every tap's run, of the weights and of
            // every output row (asserted above).
            unsafe { block(w, starts, x, span, q, out) }
        }
    }

    /// # Safety
    /// Cells `q..q + LANES` must lie within `span`, and the sizes be as `forward` asserts.
    #[target_feature(enable = "avx2,fma")]
    #[inline]
    unsafe fn block(w: &[f32], starts: &[usize], x: &[f32], span: usize, q: usize, out: &mut [f32]) {
        for c0 in [0, GROUP / 2] {
            let mut acc = [[_mm256_setzero_ps(); RUNS]; GROUP / 2];
            for (t, &start) in starts.iter().enumerate() {
                let mut v = [_mm256_setzero_ps(); RUNS];
                for (r, v) in v.iter_mut().enumerate() {
                    // SAFETY: the caller's promise.
                    *v = unsafe { _mm256_loadu_ps(x.as_ptr().add(start + q + RUN * r)) };
                }
                for (c, acc) in acc.iter_mut().enumerate() {
                    // SAFETY: t < starts.len(), c0 + c < GROUP: inside `w` (asserted).
                    let wc = _mm256_set1_ps(unsafe { *w.get_unchecked(t * GROUP + c0 + c) });
                    for (a, v) in acc.iter_mut().zip(&v) {
                        *a = _mm256_fmadd_ps(wc, *v, *a);
                    }
                }
            }
            for (c, acc) in acc.iter().enumerate() {
                for (r, a) in acc.iter().enumerate() {
                    // SAFETY: the caller's promise.
                    unsafe { _mm256_storeu_ps(out.as_mut_ptr().add((c0 + c) * span + q + RUN * r), *a) };
                }
            }
        }
    }
}

/// [`weight_gradient`] for AVX2's sixteen registers: the generic loop's 3 taps x 8 channels
/// of two registers are 48 sums. Here two taps and four channels at a time, over runs of 8
/// cells: 8 sums, 2 inputs and a gradient block. [`CHUNK`] cells at a time, as the generic
/// loop, so that the gradient rows every tap reads again stay in the L1 cache.
#[cfg(target_arch = "x86_64")]
mod avx2_weight_gradient {
    use super::{CHUNK, GROUP, LANES, SUMS};
    use std::arch::x86_64::*;

    const RUN: usize = 8;
    const HALF: usize = GROUP / 2;

    #[target_feature(enable = "avx2,fma")]
    pub(super) fn weight_gradient(dy: &[f32], starts: &[usize], x: &[f32], span: usize, dw: &mut [f32]) {
        assert!(span.is_multiple_of(LANES), "a span of whole blocks");
        assert!(
            dy.len() >= GROUP * span && dw.len() >= starts.len() * GROUP,
            "gradients"
        );
        assert!(
            starts.iter().all(|&s| s + span <= x.len()),
            "every tap's run inside the input"
        );
        // The running sums of each tap and channel, RUN lanes each, between chunks; an odd
        // last tap is paired with itself, into sums of its own that are not read.
        let taps = starts.len().next_multiple_of(2);
        let mut sums = SUMS.take();
        sums.clear();
        sums.resize(taps * GROUP * RUN, 0.0);
        for first in (0..span).step_by(CHUNK) {
            let cells = first..(first + CHUNK).min(span);
            for (pair, taps) in starts.chunks(2).enumerate() {
                let (a, b) = (taps[0], taps[taps.len() - 1]);
                for c0 in [0, HALF] {
                    let sums = &mut sums[2 * pair * GROUP * RUN..][..2 * GROUP * RUN];
                    let mut acc = [[_mm256_setzero_ps(); HALF]; 2];
                    for (k, acc) in acc.iter_mut().enumerate() {
                        for (c, a) in acc.iter_mut().enumerate() {
                            let sum = &sums[(k * GROUP + c0 + c) * RUN..][..RUN];
                            // SAFETY: RUN values from a slice of RUN.
                            *a = unsafe { _mm256_loadu_ps(sum.as_ptr()) };
                        }
                    }
                    for q in cells.clone().step_by(RUN) {
                        // SAFETY: q + RUN <= span: inside each tap's run and each gradient row
                        // (asserted above).
                        unsafe {
                            let v = [
                                _mm256_loadu_ps(x.as_ptr().add(a + q)),
                                _mm256_loadu_ps(x.as_ptr().add(b + q)),
                            ];
                            let [first, second] = &mut acc;
                            for (c, (s0, s1)) in first.iter_mut().zip(second).enumerate() {
                                let d = _mm256_loadu_ps(dy.as_ptr().add((c0 + c) * span + q));
                                *s0 = _mm256_fmadd_ps(d, v[0], *s0);
                                *s1 = _mm256_fmadd_ps(d, v[1], *s1);
                            }
                        }
                    }
                    for (k, acc) in acc.iter().enumerate() {
                        for (c, a) in acc.iter().enumerate() {
                            let sum = &mut sums[(k * GROUP + c0 + c) * RUN..][..RUN];
                            // SAFETY: RUN values into a slice of RUN.
                            unsafe { _mm256_storeu_ps(sum.as_mut_ptr(), *a) };
                        }
                    }
                }
            }
        }
        for (sum, d) in sums.chunks_exact(RUN).zip(dw.iter_mut()) {
            *d = sum.iter().sum();
        }
        SUMS.set(sums);
    }
}

#[cfg(target_arch = "x86_64")]
const AVX2: Kernels = Kernels {
    // SAFETY: handed out by `of` only where the CPU has AVX2 and FMA.
    forward: |w, s, x, span, out| unsafe { avx2_forward::forward(w, s, x, span, out) },
    weight_gradient: |dy, s, x, span, dw| unsafe {
        avx2_weight_gradient::weight_gradient(dy, s, x, span, dw)
    },
    ..avx2::KERNELS
};

/// NEON is the aarch64 target's baseline: no target feature to enable, nothing to check.
#[cfg(target_arch = "aarch64")]
const NEON: Kernels = Kernels {
    forward: forward::<crate::lanes::arm::Neon>,
    weight_gradient: weight_gradient::<crate::lanes::arm::Neon>,
    relu_split,
};

const PLAIN: Kernels = Kernels {
    forward: forward::<Plain>,
    weight_gradient: weight_gradient::<Plain>,
    relu_split,
};

/// The kernels of the path [`Isa::chosen`] names.
pub fn best() -> &'static Kernels {
    of(Isa::chosen())
}

/// A path's kernels. Panics where the CPU cannot run it: handing out its functions would let
/// safe code run instructions the CPU lacks.
pub fn of(isa: Isa) -> &'static Kernels {
    assert!(isa.runs_here(), "this CPU cannot run the {isa} kernels");
    match isa {
        Isa::Plain => &PLAIN,
        #[cfg(target_arch = "x86_64")]
        Isa::Avx2 => &AVX2,
        #[cfg(target_arch = "x86_64")]
        Isa::Avx512 => &avx512::KERNELS,
        #[cfg(target_arch = "aarch64")]
        Isa::Neon => &NEON,
        _ => unreachable!("{isa} runs here (asserted) but has no kernels for this target"),
    }
}

/// Every path this CPU can run, the plain one first: for tests.
pub fn runnable() -> Vec<(Isa, &'static Kernels)> {
    Isa::runnable().into_iter().map(|i| (i, of(i))).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_set_splits_a_row_with_its_bias_and_relu_as_the_plain_loop() {
        for len in [1usize, 2, 31, 32, 33, 318] {
            let row: Vec<f32> = (0..len).map(|i| ((i * 37) % 23) as f32 - 11.5).collect();
            let want: Vec<f32> = row.iter().map(|v| (v + 0.25f32).max(0.0)).collect();
            for (set, kernels) in runnable() {
                let (mut even, mut odd) = (vec![f32::NAN; len.div_ceil(2)], vec![f32::NAN; len / 2]);
                (kernels.relu_split)(&row, 0.25, &mut even, &mut odd);
                for (i, w) in want.iter().enumerate() {
                    let got = if i % 2 == 0 { even[i / 2] } else { odd[i / 2] };
                    assert_eq!(got.to_bits(), w.to_bits(), "{set}, {len} cells: cell {i}");
                }
            }
        }
    }
}
