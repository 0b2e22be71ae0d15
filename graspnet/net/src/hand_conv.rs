//! A valid (unpadded), strided convolution by hand, forward and backward, one sample at a time,
//! for training.
//!
//! burn-flex computes a convolution's input gradient as a transposed convolution and its
//! weight gradient as a convolution with a kernel the size of the output: for GraspNet's conv2
//! in a training step, 35 ms for the layer (docs/benchmarks.md). Here the input is first split
//! into its stride phases; a tap's inputs for the whole output are then one run of a phase
//! (the output's rows taken at the phase's width, a few cells past each row unused), and the
//! layer and its weight gradient are products over those runs ([`crate::conv_kernels`]).
//! The input gradient runs per input phase as the same product over the output's gradient:
//! each input cell gathers from the output cells that read it, so nothing is scattered.

use crate::conv_kernels::{self, Aligned, GROUP, Kernels, LANES};
use std::ops::Range;

/// Output rows per band of [`Conv::forward_relu_banded_into`].
const BAND_ROWS: usize = 16;

/// The convolution's shape: a square kernel, no padding, no groups.
#[derive(Debug, Clone, Copy)]
pub struct Conv {
    pub c_in: usize,
    pub c_out: usize,
    pub height: usize,
    pub width: usize,
    pub kernel: usize,
    pub stride: usize,
}

impl Conv {
    /// The output's height and width.
    pub fn out(&self) -> (usize, usize) {
        let o = |n: usize| (n - self.kernel) / self.stride + 1;
        (o(self.height), o(self.width))
    }

    fn taps(&self) -> usize {
        self.c_in * self.kernel * self.kernel
    }

    pub fn input_len(&self) -> usize {
        self.c_in * self.height * self.width
    }

    pub fn output_len(&self) -> usize {
        self.c_out * self.plane()
    }

    pub fn weight_len(&self) -> usize {
        self.c_out * self.taps()
    }

    fn plane(&self) -> usize {
        let (oh, ow) = self.out();
        oh * ow
    }

    /// Height and width of one stride phase of an input channel: the pixels
    /// `(i*s + py, j*s + px)`.
    pub fn phase(&self) -> (usize, usize) {
        (
            self.height.div_ceil(self.stride),
            self.width.div_ceil(self.stride),
        )
    }

    /// Where phase `(py, px)` of channel `ci` starts in the phased input: [`Self::phase`]`.0`
    /// rows of `.1` cells.
    pub fn phase_of(&self, ci: usize, py: usize, px: usize) -> usize {
        let (s, (ph, pw)) = (self.stride, self.phase());
        ((ci * s * s) + py * s + px) * ph * pw
    }

    /// Length of a tap row: the output's rows at the phases' width, rounded up to whole
    /// blocks. Each output row is followed by a few cells that no output has; with them, all
    /// of a tap's inputs are one run of the phased input.
    fn span(&self) -> usize {
        (self.out().0 * self.phase().1).next_multiple_of(LANES)
    }

    fn groups(&self) -> usize {
        self.c_out.div_ceil(GROUP)
    }

    /// Where tap `tap`'s row starts in the phased input.
    fn tap_start(&self, tap: usize) -> usize {
        let (k, s) = (self.kernel, self.stride);
        let (ci, ky, kx) = (tap / (k * k), tap / k % k, tap % k);
        self.phase_of(ci, ky % s, kx % s) + (ky / s) * self.phase().1 + kx / s
    }

    /// The input `[c_in, height, width]` split into its stride phases: the phase `(py, px)` of
    /// channel `ci` holds pixels `(i*s + py, j*s + px)` at `(i, j)`.
    pub(crate) fn split(&self, x: &[f32], phased: &mut [f32]) {
        for (r, row) in x.chunks_exact(self.width).enumerate() {
            self.split_row(r / self.height, r % self.height, row, phased);
        }
    }

    /// Rows `rows` of every channel of the input `[c_in, height, width]` into its stride
    /// phases.
    pub(crate) fn split_rows(&self, x: &[f32], rows: Range<usize>, phased: &mut [f32]) {
        for (ci, plane) in x.chunks_exact(self.height * self.width).enumerate() {
            for y in rows.clone() {
                self.split_row(ci, y, &plane[y * self.width..][..self.width], phased);
            }
        }
    }

    /// Row `y` of input channel `ci` in its two column phases, for a stride of 2: the even
    /// cells' run, then the odd cells'.
    fn column_phases<'a>(
        &self,
        ci: usize,
        y: usize,
        phased: &'a mut [f32],
    ) -> (&'a mut [f32], &'a mut [f32]) {
        assert_eq!(self.stride, 2, "column phases of a stride-2 layer");
        let at = |px| self.phase_of(ci, y % 2, px) + (y / 2) * self.phase().1;
        let (before, odd) = phased.split_at_mut(at(1));
        (
            &mut before[at(0)..][..self.width.div_ceil(2)],
            &mut odd[..self.width / 2],
        )
    }

    /// Row `y` of input channel `ci` into its stride phases.
    fn split_row(&self, ci: usize, y: usize, row: &[f32], phased: &mut [f32]) {
        let (s, pw) = (self.stride, self.phase().1);
        let at = |px| self.phase_of(ci, y % s, px) + (y / s) * pw;
        if s == 2 {
            // Whole pairs, so that the compiler can vectorise the deinterleave.
            let pairs = row.len() / 2;
            let (before, odd) = phased.split_at_mut(at(1));
            let even = &mut before[at(0)..at(0) + row.len().div_ceil(2)];
            let halves = even.iter_mut().zip(&mut odd[..pairs]);
            for ((e, o), pair) in halves.zip(row.chunks_exact(2)) {
                (*e, *o) = (pair[0], pair[1]);
            }
            if row.len() % 2 == 1 {
                even[pairs] = row[row.len() - 1];
            }
        } else if s == 1 {
            phased[at(0)..at(0) + row.len()].copy_from_slice(row);
        } else {
            for (x, v) in row.iter().enumerate() {
                phased[at(x % s) + x / s] = *v;
            }
        }
    }

    /// The leading zeros of each channel of the padded output gradient: the farthest a tap
    /// reaches back from an input cell in its phase.
    fn pad(&self) -> usize {
        let r = (self.kernel - 1) / self.stride;
        r * self.phase().1 + r
    }

    /// Cells of one phase, rounded up to whole blocks.
    fn phase_span(&self) -> usize {
        let (ph, pw) = self.phase();
        (ph * pw).next_multiple_of(LANES)
    }

    fn padded_len(&self) -> usize {
        self.pad() + self.phase_span()
    }

    /// For each stride phase `(py, px)` of the input: the output cells that read it, as taps
    /// of the forward kernel over the padded output gradient. Tap `(c, a, b)` (output
    /// channel, kernel offset `(a*s + py, b*s + px)`) reads input phase cell `(i, j)` from
    /// output cell `(i - a, j - b)`; its kernel index and its start in the padded gradient.
    fn phase_taps(&self) -> Vec<Vec<(usize, usize)>> {
        let (k, s, pw) = (self.kernel, self.stride, self.phase().1);
        let lp = self.padded_len();
        (0..s * s)
            .map(|p| {
                let (py, px) = (p / s, p % s);
                let mut taps = Vec::new();
                for c in 0..self.c_out {
                    for a in 0..(k - py).div_ceil(s) {
                        for b in 0..(k - px).div_ceil(s) {
                            let index = (a * s + py) * k + b * s + px;
                            taps.push((c * k * k + index, c * lp + self.pad() - (a * pw + b)));
                        }
                    }
                }
                taps
            })
            .collect()
    }

    /// `dy` `[c_out, out_h, out_w]` at the tap rows' width, the extra cells (and channels) zero:
    /// they then add nothing to any gradient.
    fn widen(&self, dy: &[f32], wide: &mut [f32]) {
        let ((_, ow), pw, span) = (self.out(), self.phase().1, self.span());
        wide.fill(0.0);
        for (c, plane) in dy.chunks_exact(self.plane()).enumerate() {
            let rows = wide[c * span..].chunks_exact_mut(pw);
            for (to, from) in rows.zip(plane.chunks_exact(ow)) {
                to[..ow].copy_from_slice(from);
            }
        }
    }

    /// Weights `w` `[c_out, c_in, k, k]` laid out for the kernels; once per step, not per
    /// sample.
    pub fn weights(&self, w: &[f32]) -> Weights {
        let (taps, k2, groups_in) = (self.taps(), self.kernel * self.kernel, self.c_in.div_ceil(GROUP));
        assert_eq!(w.len(), self.weight_len(), "{self:?}: weights");
        let mut grouped = vec![0f32; self.groups() * taps * GROUP];
        for (c, row) in w.chunks_exact(taps).enumerate() {
            let (g, k) = (c / GROUP, c % GROUP);
            for (t, v) in row.iter().enumerate() {
                grouped[(g * taps + t) * GROUP + k] = *v;
            }
        }
        let phases = self
            .phase_taps()
            .iter()
            .map(|taps| {
                let mut out = vec![0f32; groups_in * taps.len() * GROUP];
                for (t, &(index, _)) in taps.iter().enumerate() {
                    let (c, kk) = (index / k2, index % k2);
                    for ci in 0..self.c_in {
                        let (g, j) = (ci / GROUP, ci % GROUP);
                        out[(g * taps.len() + t) * GROUP + j] = w[(c * self.c_in + ci) * k2 + kk];
                    }
                }
                out
            })
            .collect();
        Weights { grouped, phases }
    }

    /// One sample's output `y` `[c_out, out_h, out_w]` (before any activation) for its input
    /// `x` `[c_in, height, width]`, weights `w` ([`Self::weights`]) and bias `[c_out]`, all
    /// row-major. Leaves the phased input in `s`, for the gradients.
    pub fn forward(&self, x: &[f32], w: &Weights, bias: &[f32], s: &mut Scratch, y: &mut [f32]) {
        self.forward_then(x, w, bias, s, y, |v| v)
    }

    /// [`Self::forward`] and a ReLU, in the same pass over the output.
    pub fn forward_relu(&self, x: &[f32], w: &Weights, bias: &[f32], s: &mut Scratch, y: &mut [f32]) {
        self.forward_then(x, w, bias, s, y, |v| v.max(0.0))
    }

    /// [`Self::forward_relu`] of the input a caller wrote into [`Self::phased_mut`] itself,
    /// split into its stride phases: for an input made pixel by pixel anyway (the host's turned
    /// views), one pass over it fewer.
    pub fn forward_relu_phased(&self, w: &Weights, bias: &[f32], s: &mut Scratch, y: &mut [f32]) {
        self.forward_phased_then(w, bias, s, y, |v| v.max(0.0))
    }

    /// The phased input `s` holds for [`Self::forward_relu_phased`]; phase `(py, px)` of
    /// channel `ci` starts at [`Self::phase_of`], its cell `(i, j)` is input pixel
    /// `(i * stride + py, j * stride + px)`. Cells past a phase's pixels are read by no output
    /// that is kept.
    pub fn phased_mut<'s>(&self, s: &'s mut Scratch) -> &'s mut [f32] {
        let (ph, pw) = self.phase();
        &mut s.phased[..self.c_in * self.stride * self.stride * ph * pw]
    }

    fn forward_then(
        &self,
        x: &[f32],
        w: &Weights,
        bias: &[f32],
        s: &mut Scratch,
        y: &mut [f32],
        then: impl Fn(f32) -> f32,
    ) {
        self.split(x, &mut s.phased);
        self.forward_phased_then(w, bias, s, y, then)
    }

    /// [`Self::forward_relu_phased`], its output written straight into the phased input of
    /// `next` (the layer after it, in `next_s`) instead of out whole for `next` to split: for
    /// inference, where no one needs the output itself.
    pub fn forward_relu_phased_into(
        &self,
        w: &Weights,
        bias: &[f32],
        s: &mut Scratch,
        next: &Conv,
        next_s: &mut Scratch,
    ) {
        self.assert_feeds(next);
        let span = self.span();
        self.products_at(w, s, 0, span);
        self.relu_rows_into(&s.wide, span, 0, 0..self.out().0, bias, next, next_s);
    }

    /// [`Self::forward_relu_phased_into`] a band of [`BAND_ROWS`] output rows at a time, the
    /// input rows each band reads written by `fill` (rows `from..to` into
    /// [`Self::phased_mut`]'s layout) just before it. A band's input, its output and what it
    /// writes into `next` then stay in a core's L2 cache; a whole frame's phased input does not
    /// (3.7 MB for 640x480), and conv1 ran at 51 GMAC/s against conv3's 84 that way.
    pub fn forward_relu_banded_into(
        &self,
        w: &Weights,
        bias: &[f32],
        s: &mut Scratch,
        next: &Conv,
        next_s: &mut Scratch,
        mut fill: impl FnMut(Range<usize>, &mut [f32]),
    ) {
        self.assert_feeds(next);
        let ((oh, _), pw, span) = (self.out(), self.phase().1, self.span());
        // Phase rows below an output row that its taps read, and one more: the cells past a
        // row's end (kept by no one) read into the next.
        let reach = (self.kernel - 1) / self.stride + 1;
        let mut filled = 0;
        for first in (0..oh).step_by(BAND_ROWS) {
            let rows = first..(first + BAND_ROWS).min(oh);
            let need = ((rows.end + reach) * self.stride).min(self.height);
            if need > filled {
                fill(filled..need, self.phased_mut(s));
                filled = need;
            }
            // The band's cells as one run, whole blocks of them, ending by the last tap row's.
            let n = (rows.len() * pw).next_multiple_of(LANES).min(span);
            let q0 = (first * pw).min(span - n);
            self.products_at(w, s, q0, n);
            self.relu_rows_into(&s.wide, n, q0, rows, bias, next, next_s);
        }
    }

    /// `next` reads this layer's output.
    fn assert_feeds(&self, next: &Conv) {
        assert_eq!(
            (next.c_in, next.height, next.width),
            (self.c_out, self.out().0, self.out().1)
        );
    }

    /// Output rows `rows` from `wide` (the products of the `n` cells from cell `q0` on, each
    /// channel `n` apart), with their bias and a ReLU, into `next`'s stride phases.
    #[allow(clippy::too_many_arguments)]
    fn relu_rows_into(
        &self,
        wide: &[f32],
        n: usize,
        q0: usize,
        rows: Range<usize>,
        bias: &[f32],
        next: &Conv,
        next_s: &mut Scratch,
    ) {
        let (ow, pw) = (self.out().1, self.phase().1);
        let mut row = vec![0f32; ow];
        for (c, &b) in bias.iter().enumerate().take(self.c_out) {
            for i in rows.clone() {
                let from = &wide[c * n + i * pw - q0..][..ow];
                if next.stride == 2 {
                    let (even, odd) = next.column_phases(c, i, &mut next_s.phased);
                    (next_s.kernels.relu_split)(from, b, even, odd);
                    continue;
                }
                row.iter_mut().zip(from).for_each(|(t, v)| *t = (v + b).max(0.0));
                next.split_row(c, i, &row, &mut next_s.phased);
            }
        }
    }

    /// The kernels' products over the phased input, into `s.wide`: the output at the tap rows'
    /// width, before its bias.
    fn products(&self, w: &Weights, s: &mut Scratch) {
        self.products_at(w, s, 0, self.span());
    }

    /// [`Self::products`] of the `n` cells from cell `q0` on (whole blocks), into `s.wide`
    /// with each channel `n` apart.
    fn products_at(&self, w: &Weights, s: &mut Scratch, q0: usize, n: usize) {
        let taps = self.taps();
        for g in 0..self.groups() {
            let w = &w.grouped[g * taps * GROUP..(g + 1) * taps * GROUP];
            let out = &mut s.wide[g * GROUP * n..(g + 1) * GROUP * n];
            (s.kernels.forward)(w, &s.starts, &s.phased[q0..], n, out);
        }
    }

    fn forward_phased_then(
        &self,
        w: &Weights,
        bias: &[f32],
        s: &mut Scratch,
        y: &mut [f32],
        then: impl Fn(f32) -> f32,
    ) {
        let ((_, ow), pw, span) = (self.out(), self.phase().1, self.span());
        self.products(w, s);
        for (c, plane) in y.chunks_exact_mut(self.plane()).enumerate() {
            let rows = s.wide[c * span..].chunks_exact(pw);
            for (to, from) in plane.chunks_exact_mut(ow).zip(rows) {
                for (t, v) in to.iter_mut().zip(from) {
                    *t = then(v + bias[c]);
                }
            }
        }
    }

    /// The weight and bias gradients `dw`, `db` of one sample, from the output's gradient `dy`
    /// and the phased input [`Self::forward`] left in `s`.
    pub fn weight_gradient(&self, s: &mut Scratch, dy: &[f32], dw: &mut [f32], db: &mut [f32]) {
        let (span, taps) = (self.span(), self.taps());
        self.widen(dy, &mut s.wide);
        for g in 0..self.groups() {
            let dy = &s.wide[g * GROUP * span..(g + 1) * GROUP * span];
            let out = &mut s.w[g * taps * GROUP..(g + 1) * taps * GROUP];
            (s.kernels.weight_gradient)(dy, &s.starts, &s.phased, span, out);
        }
        for (c, row) in dw.chunks_exact_mut(taps).enumerate() {
            let (g, k) = (c / GROUP, c % GROUP);
            for (t, v) in row.iter_mut().enumerate() {
                *v = s.w[(g * taps + t) * GROUP + k];
            }
        }
        for (d, plane) in db.iter_mut().zip(dy.chunks_exact(self.plane())) {
            *d = plane.iter().sum();
        }
    }

    /// The input's gradient `dx` `[c_in, height, width]` of one sample: per stride phase of the
    /// input, the forward kernel over the padded output gradient (each input cell gathers
    /// from the output cells that read it, so nothing is scattered).
    pub fn input_gradient(&self, w: &Weights, dy: &[f32], s: &mut Scratch, dx: &mut [f32]) {
        let ((_, ow), pw) = (self.out(), self.phase().1);
        let (lp, span, groups) = (self.padded_len(), self.phase_span(), self.c_in.div_ceil(GROUP));
        s.padded.fill(0.0);
        for (c, plane) in dy.chunks_exact(self.plane()).enumerate() {
            let rows = s.padded[c * lp + self.pad()..].chunks_mut(pw);
            for (to, from) in rows.zip(plane.chunks_exact(ow)) {
                to[..ow].copy_from_slice(from);
            }
        }
        for (p, (starts, w)) in s.phase_starts.iter().zip(&w.phases).enumerate() {
            let per_group = starts.len() * GROUP;
            for g in 0..groups {
                let out = &mut s.gathered[(p * groups + g) * GROUP * span..][..GROUP * span];
                let w = &w[g * per_group..(g + 1) * per_group];
                (s.kernels.forward)(w, starts, &s.padded, span, out);
            }
        }
        let (h, st) = (self.height, self.stride);
        for (r, row) in dx.chunks_exact_mut(self.width).enumerate() {
            let (ci, y) = (r / h, r % h);
            // Where row y of channel ci starts in phase (y % st, px).
            let at = |px: usize| {
                let channel = ((y % st * st + px) * groups + ci / GROUP) * GROUP + ci % GROUP;
                channel * span + (y / st) * pw
            };
            if st == 2 {
                // Whole pairs, so that the compiler can vectorise the interleave.
                let (even, odd) = (&s.gathered[at(0)..], &s.gathered[at(1)..]);
                let pairs = row.chunks_exact_mut(2);
                for ((pair, e), o) in pairs.zip(even).zip(odd) {
                    (pair[0], pair[1]) = (*e, *o);
                }
                if row.len() % 2 == 1 {
                    row[row.len() - 1] = even[row.len() / 2];
                }
                continue;
            }
            for px in 0..st {
                let from = &s.gathered[at(px)..];
                for (v, g) in row.iter_mut().skip(px).step_by(st).zip(from) {
                    *v = *g;
                }
            }
        }
    }

    pub fn scratch(&self) -> Scratch {
        self.scratch_with(conv_kernels::best())
    }

    /// Scratch for one layer, run by the given kernels.
    pub fn scratch_with(&self, kernels: &'static Kernels) -> Scratch {
        let ((ph, pw), span) = (self.phase(), self.span());
        // A tap reaches up to (kernel - 1) / stride cells right of its output cell: the cells
        // past each output row must take that, or a row's taps would read the next row.
        assert!(
            pw - self.out().1 >= (self.kernel - 1) / self.stride,
            "{self:?}: too narrow"
        );
        let starts: Vec<usize> = (0..self.taps()).map(|t| self.tap_start(t)).collect();
        // The last taps' rows run a few cells past the last phase.
        let reach = starts.iter().max().map_or(0, |m| m + span);
        let phases = self.c_in * self.stride * self.stride * ph * pw;
        let phase_starts = self
            .phase_taps()
            .iter()
            .map(|t| t.iter().map(|t| t.1).collect())
            .collect();
        let gathered = self.stride * self.stride * self.c_in.div_ceil(GROUP) * GROUP * self.phase_span();
        Scratch {
            kernels,
            phased: Aligned::zeros(phases.max(reach)),
            starts,
            w: vec![0f32; self.groups() * self.taps() * GROUP],
            wide: Aligned::zeros(self.groups() * GROUP * span),
            padded: vec![0f32; self.c_out * self.padded_len()],
            phase_starts,
            gathered: vec![0f32; gathered],
        }
    }
}

/// A layer's weights as the kernels take them: by group of [`GROUP`] output channels
/// `[taps][GROUP]` for the layer, and per input phase, by group of input channels, for its
/// input gradient.
pub struct Weights {
    grouped: Vec<f32>,
    phases: Vec<Vec<f32>>,
}

/// One layer's working memory for one sample at a time: kept per worker, since fresh buffers
/// per sample cost more in page faults than the arithmetic.
pub struct Scratch {
    kernels: &'static Kernels,
    phased: Aligned,
    /// Where each tap's row starts in `phased`.
    starts: Vec<usize>,
    /// The weight gradient by group, as the kernel gives it.
    w: Vec<f32>,
    /// The output, or its gradient, at the tap rows' width.
    wide: Aligned,
    /// The output's gradient, each channel behind [`Conv::pad`] zeros at the phases' width.
    padded: Vec<f32>,
    /// Per input phase, where the input gradient's taps start in `padded`.
    phase_starts: Vec<Vec<usize>>,
    /// The input's gradient, phase by phase.
    gathered: Vec<f32>,
}

#[cfg(test)]
mod tests {
    use super::*;
    use burn::prelude::*;

    #[test]
    fn a_layer_in_bands_is_the_layer_whole_and_reads_only_rows_it_asked_for() {
        // Tall enough for several bands, the last one short; a width whose rows do not fill
        // whole blocks.
        for (height, width) in [(75, 37), (70, 64), (9, 21)] {
            let conv = Conv {
                c_in: 3,
                c_out: 8,
                height,
                width,
                kernel: 5,
                stride: 2,
            };
            let (oh, ow) = conv.out();
            let next = Conv {
                c_in: 8,
                c_out: 8,
                height: oh,
                width: ow,
                kernel: 1,
                stride: 1,
            };
            let values = |len: usize, m: usize| -> Vec<f32> {
                (0..len).map(|i| ((i * m) % 101) as f32 / 50.0 - 1.0).collect()
            };
            let (x, w, b) = (
                values(conv.input_len(), 37),
                values(conv.weight_len(), 53),
                values(8, 13),
            );
            let weights = conv.weights(&w);
            let (mut s, mut whole) = (conv.scratch(), next.scratch());
            conv.split(&x, conv.phased_mut(&mut s));
            conv.forward_relu_phased_into(&weights, &b, &mut s, &next, &mut whole);
            // Rows not yet written are NaN: a band that read one would keep a NaN.
            let (mut s, mut banded) = (conv.scratch(), next.scratch());
            conv.phased_mut(&mut s).fill(f32::NAN);
            let mut asked = 0;
            conv.forward_relu_banded_into(&weights, &b, &mut s, &next, &mut banded, |rows, phased| {
                assert_eq!(rows.start, asked, "rows in order, each once");
                asked = rows.end;
                conv.split_rows(&x, rows, phased);
            });
            assert_eq!(asked, height, "every row asked for");
            let kept = next.phased_mut(&mut banded);
            assert!(
                kept.iter().all(|v| v.is_finite()),
                "{height}x{width}: read a row before asking"
            );
            assert_eq!(kept, next.phased_mut(&mut whole), "{height}x{width}");
        }
    }

    #[test]
    fn the_layer_and_its_gradients_are_burns() {
        // A small layer, and one whose span is longer than a weight-gradient chunk.
        for (height, width) in [(17, 20), (80, 76)] {
            layer_and_gradients_against_burn(height, width);
        }
    }

    fn layer_and_gradients_against_burn(height: usize, width: usize) {
        let conv = Conv {
            c_in: 3,
            c_out: 4,
            height,
            width,
            kernel: 5,
            stride: 2,
        };
        let (n, (oh, ow)) = (3, conv.out());
        let device = Device::flex().autodiff();
        let values = |len: usize, m: usize| -> Vec<f32> {
            (0..len).map(|i| ((i * m) % 101) as f32 / 50.0 - 1.0).collect()
        };
        let (xv, wv, bv, gv) = (
            values(n * 3 * height * width, 37),
            values(4 * 3 * 25, 53),
            values(4, 13),
            values(n * 4 * oh * ow, 71),
        );
        let x = Tensor::<4>::from_data(TensorData::new(xv.clone(), [n, 3, height, width]), &device)
            .require_grad();
        let w = Tensor::<4>::from_data(TensorData::new(wv.clone(), [4, 3, 5, 5]), &device).require_grad();
        let bias = Tensor::<1>::from_data(TensorData::new(bv.clone(), [4]), &device);
        let g = Tensor::<4>::from_data(TensorData::new(gv.clone(), [n, 4, oh, ow]), &device);
        let options = burn::tensor::ops::ConvOptions::new([2, 2], [0, 0], [1, 1], 1);
        let y_burn = burn::tensor::module::conv2d(x.clone(), w.clone(), Some(bias), options);
        let grads = (y_burn.clone() * g).sum().backward();
        let flat =
            |t: Tensor<4>| -> Vec<f32> { t.into_data().convert::<f32>().try_into_vec::<f32>().unwrap() };
        let want = [
            flat(y_burn),
            flat(x.grad(&grads).unwrap()),
            flat(w.grad(&grads).unwrap()),
        ];
        // Every instruction set this CPU has; one sample at a time, as training runs it, the
        // weight gradient summed over them.
        for (set, kernels) in conv_kernels::runnable() {
            let mut s = conv.scratch_with(kernels);
            let weights = conv.weights(&wv);
            let (mut y, mut dx) = (
                vec![0f32; n * conv.output_len()],
                vec![0f32; n * conv.input_len()],
            );
            let mut dw = vec![0f32; conv.weight_len()];
            for b in 0..n {
                let (xs, ys) = (conv.input_len(), conv.output_len());
                let gb = &gv[b * ys..(b + 1) * ys];
                conv.forward(
                    &xv[b * xs..(b + 1) * xs],
                    &weights,
                    &bv,
                    &mut s,
                    &mut y[b * ys..(b + 1) * ys],
                );
                let (mut dwb, mut db) = (vec![0f32; conv.weight_len()], vec![0f32; 4]);
                conv.weight_gradient(&mut s, gb, &mut dwb, &mut db);
                dw.iter_mut().zip(&dwb).for_each(|(a, b)| *a += b);
                conv.input_gradient(&weights, gb, &mut s, &mut dx[b * xs..(b + 1) * xs]);
            }
            for ((name, got), want) in [("y", y), ("dx", dx), ("dw", dw)].into_iter().zip(&want) {
                assert_eq!(got.len(), want.len(), "{set} {name}");
                // Off by at most 1e-4, or 1e-4 of the value where it is above 1 (the long
                // layer's weight gradient sums 4,000 products a weight).
                let worst = got
                    .iter()
                    .zip(want)
                    .map(|(a, b)| (a - b).abs() / b.abs().max(1.0))
                    .fold(0f32, f32::max);
                assert!(
                    worst < 1e-4,
                    "{set} {name}, {height}x{width}: off by {worst} (relative)"
                );
            }
        }
    }
}
