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
        let v: [V; B] = std::array::from_fn(|b| V::load(&x[start + q + b * LANES..]));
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
        Isa::Avx2 => &avx2::KERNELS,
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
