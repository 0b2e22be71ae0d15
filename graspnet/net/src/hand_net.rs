//! GraspNet on 128x128 crops, forward and backward, one crop at a time and by hand: the
//! training step on the CPU.
//!
//! Why: burn runs each layer over the whole batch before the next, so every activation and
//! gradient of a batch goes out to memory and back (the first layer's tap rows alone are 74 MB
//! at batch 64). One crop's whole pass, tap rows included, fits in a core's 2 MB L2 cache, and
//! crops are independent until their gradients are summed. So a step is one task per crop:
//! its forward pass, its share of the loss, its backward pass, its gradient; the gradients
//! are then summed in the crops' order, so a step does not depend on how rayon split it.
//! The convolutions are [`crate::hand_conv`]'s; the pool and the two 1x1 layers are a few
//! dozen products, written out.

use crate::geometry::CROP;
use crate::hand_conv::{Conv, Scratch, Weights};
use crate::isa::Isa;
use rayon::prelude::*;
use std::ops::Range;

/// The four 5x5 stride-2 convolutions on a crop: 128 -> 62 -> 29 -> 13 -> 5.
pub const CONVS: [Conv; 4] = [
    conv(3, 8, CROP),
    conv(8, 8, 62),
    conv(8, 16, 29),
    conv(16, 16, 13),
];
const HIDDEN: usize = 16;
/// Channels and cells of conv4's output, which the pool averages.
const FEATURES: usize = 16;
const CELLS: usize = 25;

const fn conv(c_in: usize, c_out: usize, side: usize) -> Conv {
    Conv {
        c_in,
        c_out,
        height: side,
        width: side,
        kernel: 5,
        stride: 2,
    }
}

/// Lengths of the parameters in graspnet's `GraspNet::flat` order: each layer's
/// weights, then its bias (conv1..conv4, fc1, fc2).
pub const SIZES: [usize; 12] = [600, 8, 1600, 8, 3200, 16, 6400, 16, 256, 16, 16, 1];
pub const PARAMS: usize = {
    let mut total = 0;
    let mut i = 0;
    while i < SIZES.len() {
        total += SIZES[i];
        i += 1;
    }
    total
};

fn pieces(mut flat: &[f32]) -> [&[f32]; 12] {
    assert_eq!(flat.len(), PARAMS, "GraspNet's parameters");
    SIZES.map(|n| {
        let (piece, rest) = flat.split_at(n);
        flat = rest;
        piece
    })
}

fn pieces_mut(mut flat: &mut [f32]) -> [&mut [f32]; 12] {
    assert_eq!(flat.len(), PARAMS, "GraspNet's parameters");
    SIZES.map(|n| {
        let (piece, rest) = std::mem::take(&mut flat).split_at_mut(n);
        flat = rest;
        piece
    })
}

/// One thread's memory, reused crop after crop and step after step: a fresh one costs more in
/// page faults than a crop's arithmetic.
struct Worker {
    convs: [Scratch; 4],
    /// Each convolution's output after its ReLU.
    h: [Vec<f32>; 4],
    /// The loss's gradient at each convolution's output, before its ReLU.
    dy: [Vec<f32>; 4],
    pooled: [f32; FEATURES],
    hidden: [f32; HIDDEN],
}

impl Worker {
    fn new() -> Self {
        Self {
            convs: CONVS.map(|c| c.scratch()),
            h: CONVS.map(|c| vec![0f32; c.output_len()]),
            dy: CONVS.map(|c| vec![0f32; c.output_len()]),
            pooled: [0.0; FEATURES],
            hidden: [0.0; HIDDEN],
        }
    }

    /// The crop's logit; leaves what the backward pass needs.
    fn forward(&mut self, net: &Net, crop: &[f32]) -> f32 {
        let p = &net.p;
        for (l, conv) in CONVS.iter().enumerate() {
            let (before, from) = self.h.split_at_mut(l);
            let x = before.last().map_or(crop, |h| h.as_slice());
            conv.forward_relu(x, &net.convs[l], p[2 * l + 1], &mut self.convs[l], &mut from[0]);
        }
        for (m, cells) in self.pooled.iter_mut().zip(self.h[3].chunks_exact(CELLS)) {
            *m = cells.iter().sum::<f32>() / CELLS as f32;
        }
        for ((z, w), b) in self.hidden.iter_mut().zip(p[8].chunks_exact(FEATURES)).zip(p[9]) {
            *z = (dot(w, &self.pooled) + b).max(0.0);
        }
        dot(p[10], &self.hidden) + p[11][0]
    }

    /// The crop's gradient `g` (flat order) for the loss's derivative `dz` in its logit.
    fn backward(&mut self, net: &Net, dz: f32, g: &mut [f32]) {
        let p = &net.p;
        let g = pieces_mut(g);
        let [g1w, g1b, g2w, g2b, g3w, g3b, g4w, g4b, gf1w, gf1b, gf2w, gf2b] = g;
        gf2b[0] = dz;
        let mut dhidden = [0f32; HIDDEN];
        for i in 0..HIDDEN {
            gf2w[i] = dz * self.hidden[i];
            dhidden[i] = if self.hidden[i] > 0.0 { dz * p[10][i] } else { 0.0 };
        }
        let mut dpooled = [0f32; FEATURES];
        for (i, &d) in dhidden.iter().enumerate() {
            gf1b[i] = d;
            for j in 0..FEATURES {
                gf1w[i * FEATURES + j] = d * self.pooled[j];
                dpooled[j] += p[8][i * FEATURES + j] * d;
            }
        }
        let (dy4, h4) = (&mut self.dy[3], &self.h[3]);
        for ((d, h), dp) in dy4
            .chunks_exact_mut(CELLS)
            .zip(h4.chunks_exact(CELLS))
            .zip(dpooled)
        {
            for (d, h) in d.iter_mut().zip(h) {
                *d = if *h > 0.0 { dp / CELLS as f32 } else { 0.0 };
            }
        }
        let mut grads = [(g1w, g1b), (g2w, g2b), (g3w, g3b), (g4w, g4b)];
        for l in (0..CONVS.len()).rev() {
            let (dw, db) = &mut grads[l];
            CONVS[l].weight_gradient(&mut self.convs[l], &self.dy[l], dw, db);
            if l == 0 {
                break; // a crop needs no gradient
            }
            let (before, from) = self.dy.split_at_mut(l);
            let dx = &mut before[l - 1];
            CONVS[l].input_gradient(&net.convs[l], &from[0], &mut self.convs[l], dx);
            // Through the ReLU after the layer before: its output's sign.
            for (d, h) in dx.iter_mut().zip(&self.h[l - 1]) {
                if *h <= 0.0 {
                    *d = 0.0;
                }
            }
        }
    }
}

thread_local! {
    static WORKER: std::cell::RefCell<Option<Worker>> = const { std::cell::RefCell::new(None) };
}

/// Runs `f` with this thread's worker.
fn with_worker<R>(f: impl FnOnce(&mut Worker) -> R) -> R {
    WORKER.with_borrow_mut(|w| f(w.get_or_insert_with(Worker::new)))
}

fn dot(a: &[f32], b: &[f32]) -> f32 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn crop_len() -> usize {
    CONVS[0].input_len()
}

/// The parameters of one step: as they lie in the flat vector, and the convolutions' weights
/// laid out for their kernels.
struct Net<'a> {
    p: [&'a [f32]; 12],
    convs: [Weights; 4],
}

impl<'a> Net<'a> {
    fn new(flat: &'a [f32]) -> Self {
        let p = pieces(flat);
        let convs = std::array::from_fn(|l| CONVS[l].weights(p[2 * l]));
        Self { p, convs }
    }
}

/// The logit of each crop (`[n, 3, CROP, CROP]`, normalised) under parameters `flat`.
pub fn logits(flat: &[f32], crops: &[f32]) -> Vec<f32> {
    let net = Net::new(flat);
    let mut out = vec![0f32; crops.len() / crop_len()];
    out.par_iter_mut()
        .zip(crops.par_chunks_exact(crop_len()))
        .for_each(|(z, crop)| *z = with_worker(|k| k.forward(&net, crop)));
    out
}

/// The logits map `[map_h, map_w]` of a whole frame `[3, height, width]` (normalised), as
/// burn's `GraspNet::forward` (graspnet's model) gives it (`denser` 1): the pool slides over
/// conv4's output. `denser` 2 is the map twice as dense, at half the stride: conv4 at stride 1
/// and the pool's window dilated by 2, so that its even cells are the map at `denser` 1 and
/// its odd cells the network half a cell further on (the vision plugin's rewrite of the ONNX
/// graph, run natively for it by the host). For mining hard negatives too (graspnet's `hard`).
pub fn map(
    flat: &[f32],
    frame: &[f32],
    height: usize,
    width: usize,
    denser: usize,
) -> (usize, usize, Vec<f32>) {
    map_of(flat, height, width, denser, |conv, rows, phased| {
        conv.split_rows(frame, rows, phased)
    })
}

/// [`map`] of an input that `fill` writes itself into conv1's phased input
/// ([`Conv::phased_mut`]'s layout), pixel by pixel, rows `from..to` of every channel at a
/// time: the host's turned views of a frame, which would otherwise be written whole and then
/// split. conv1 asks for the rows as it goes ([`Conv::forward_relu_banded_into`]).
pub fn map_of(
    flat: &[f32],
    height: usize,
    width: usize,
    denser: usize,
    fill: impl FnMut(&Conv, Range<usize>, &mut [f32]),
) -> (usize, usize, Vec<f32>) {
    assert!(
        denser == 1 || denser == 2,
        "a map 1 or 2 times as dense, not {denser}"
    );
    let p = pieces(flat);
    if crate::geometry::map_size(height) == 0 || crate::geometry::map_size(width) == 0 {
        return (0, 0, Vec::new()); // smaller than one receptive field
    }
    let key = (height, width, denser);
    FRAMES.with_borrow_mut(|cached| {
        // The most recently used last; a search alternates whole frames and small windows.
        let at = match cached.iter().position(|w| w.key == key) {
            Some(at) => at,
            None => {
                if cached.len() == KEPT_SIZES {
                    cached.remove(0);
                }
                cached.push(FrameWorker::new(key));
                cached.len() - 1
            }
        };
        let worker = cached.remove(at);
        cached.push(worker);
        cached.last_mut().expect("just pushed").map(&p, fill)
    })
}

/// One thread's layers and buffers for frames of one size and density: a 640x480 frame's
/// scratch is tens of MB, which a fresh allocation faults in again on every call. A thread
/// keeps [`KEPT_SIZES`] of them.
struct FrameWorker {
    key: (usize, usize, usize),
    convs: [Conv; 4],
    scratch: [Scratch; 4],
    /// conv4's output after its ReLU (each layer before writes into the next one's phases).
    last: Vec<f32>,
}

thread_local! {
    static FRAMES: std::cell::RefCell<Vec<FrameWorker>> = const { std::cell::RefCell::new(Vec::new()) };
}

/// Frame sizes a thread keeps buffers for.
const KEPT_SIZES: usize = 4;

impl FrameWorker {
    fn new(key: (usize, usize, usize)) -> Self {
        let (height, width, denser) = key;
        let (mut h, mut w) = (height, width);
        let convs = std::array::from_fn(|l| {
            let layer = CONVS[l];
            let stride = if l + 1 == CONVS.len() {
                layer.stride / denser
            } else {
                layer.stride
            };
            let conv = Conv {
                height: h,
                width: w,
                stride,
                ..layer
            };
            (h, w) = conv.out();
            conv
        });
        Self {
            key,
            convs,
            scratch: convs.map(|c| c.scratch()),
            last: vec![0f32; convs[3].output_len()],
        }
    }

    fn map(
        &mut self,
        p: &[&[f32]; 12],
        mut fill: impl FnMut(&Conv, Range<usize>, &mut [f32]),
    ) -> (usize, usize, Vec<f32>) {
        // Each layer's output goes straight into the next one's stride phases; only conv4's
        // is written out, for the pool. conv1 runs in bands as `fill` writes its input.
        let (first, [second, ..]) = self.scratch.split_at_mut(1) else {
            unreachable!("four layers")
        };
        let conv = &self.convs[0];
        let fill = |rows, phased: &mut [f32]| fill(conv, rows, phased);
        conv.forward_relu_banded_into(
            &conv.weights(p[0]),
            p[1],
            &mut first[0],
            &self.convs[1],
            second,
            fill,
        );
        for l in 1..3 {
            let (conv, weights) = (&self.convs[l], self.convs[l].weights(p[2 * l]));
            let (this, next) = self.scratch.split_at_mut(l + 1);
            let next_conv = &self.convs[l + 1];
            conv.forward_relu_phased_into(&weights, p[2 * l + 1], &mut this[l], next_conv, &mut next[0]);
        }
        let last = &self.convs[3];
        last.forward_relu_phased(&last.weights(p[6]), p[7], &mut self.scratch[3], &mut self.last);
        let (h, w) = self.convs[3].out();
        pool_and_score(p, &self.last, h, w, self.key.2)
    }
}

/// The pool over conv4's output `x` (`[FEATURES, h, w]`), its window's cells `denser` apart,
/// then the two 1x1 layers: the logits map.
fn pool_and_score(
    p: &[&[f32]; 12],
    x: &[f32],
    h: usize,
    w: usize,
    denser: usize,
) -> (usize, usize, Vec<f32>) {
    pool_and_score_on(Isa::chosen(), p, x, h, w, denser)
}

/// [`pool_and_score`] on a path: plain loops, compiled again for AVX2 and AVX-512 (SSE2's
/// four lanes are the default target's). The same operations, unfused, on every path.
fn pool_and_score_on(
    isa: Isa,
    p: &[&[f32]; 12],
    x: &[f32],
    h: usize,
    w: usize,
    denser: usize,
) -> (usize, usize, Vec<f32>) {
    assert!(isa.runs_here(), "this CPU cannot run the {isa} pool");
    #[cfg(target_arch = "x86_64")]
    {
        #[target_feature(enable = "avx2,fma")]
        fn avx2(p: &[&[f32]; 12], x: &[f32], h: usize, w: usize, denser: usize) -> (usize, usize, Vec<f32>) {
            pool_and_score_in(p, x, h, w, denser)
        }
        #[target_feature(enable = "avx512f,fma")]
        fn avx512(
            p: &[&[f32]; 12],
            x: &[f32],
            h: usize,
            w: usize,
            denser: usize,
        ) -> (usize, usize, Vec<f32>) {
            pool_and_score_in(p, x, h, w, denser)
        }
        match isa {
            // SAFETY: the CPU has the features (asserted).
            Isa::Avx2 => return unsafe { avx2(p, x, h, w, denser) },
            Isa::Avx512 => return unsafe { avx512(p, x, h, w, denser) },
            Isa::Plain | Isa::Neon => {}
        }
    }
    pool_and_score_in(p, x, h, w, denser)
}

#[inline(always)]
fn pool_and_score_in(
    p: &[&[f32]; 12],
    x: &[f32],
    h: usize,
    w: usize,
    denser: usize,
) -> (usize, usize, Vec<f32>) {
    let side = CELLS.isqrt();
    let reach = (side - 1) * denser;
    let (mh, mw) = (h.saturating_sub(reach), w.saturating_sub(reach));
    // The pool as a sum along rows, then along columns, each over `side` cells `denser` apart;
    // then the two 1x1 layers. Every loop runs along a row of cells, so that it vectorises;
    // each cell's sums keep the order of a sum over its own window and a dot product.
    let cells = mh * mw;
    let mut pooled = vec![0f32; FEATURES * cells];
    let mut across = vec![0f32; h * mw];
    for (plane, out) in x.chunks_exact(h * w).zip(pooled.chunks_exact_mut(cells)) {
        for (row, sums) in plane.chunks_exact(w).zip(across.chunks_exact_mut(mw)) {
            sums.copy_from_slice(&row[..mw]);
            for b in 1..side {
                sums.iter_mut().zip(&row[b * denser..]).for_each(|(s, v)| *s += v);
            }
        }
        for (i, sums) in out.chunks_exact_mut(mw).enumerate() {
            sums.copy_from_slice(&across[i * mw..][..mw]);
            for a in 1..side {
                let next = &across[(i + a * denser) * mw..][..mw];
                sums.iter_mut().zip(next).for_each(|(s, v)| *s += v);
            }
            sums.iter_mut().for_each(|s| *s /= CELLS as f32);
        }
    }
    let (mut out, mut z) = (vec![0f32; cells], vec![0f32; cells]);
    for k in 0..HIDDEN {
        z.fill(0.0);
        for (c, plane) in pooled.chunks_exact(cells).enumerate() {
            let wkc = p[8][k * FEATURES + c];
            z.iter_mut().zip(plane).for_each(|(z, f)| *z += wkc * f);
        }
        let (bk, w2) = (p[9][k], p[10][k]);
        out.iter_mut()
            .zip(&z)
            .for_each(|(o, z)| *o += w2 * (z + bk).max(0.0));
    }
    out.iter_mut().for_each(|o| *o += p[11][0]);
    (mh, mw, out)
}

/// The loss, and its gradient in the parameters (flat order), for a loss that is a sum over
/// the crops: `loss(i, logit)` gives crop `i`'s share and its derivative in the logit.
pub fn gradients(
    flat: &[f32],
    crops: &[f32],
    loss: impl Fn(usize, f32) -> (f32, f32) + Sync,
) -> (f32, Vec<f32>) {
    let net = Net::new(flat);
    let n = crops.len() / crop_len();
    let mut per_crop = vec![0f32; n * PARAMS];
    let mut shares = vec![0f32; n];
    per_crop
        .par_chunks_exact_mut(PARAMS)
        .zip(shares.par_iter_mut())
        .zip(crops.par_chunks_exact(crop_len()))
        .enumerate()
        .for_each(|(i, ((g, share), crop))| {
            with_worker(|k| {
                let z = k.forward(&net, crop);
                let (l, dz) = loss(i, z);
                *share = l;
                k.backward(&net, dz, g);
            })
        });
    // Summed in the crops' order, split by parameter so that it runs in parallel too.
    let mut total = vec![0f32; PARAMS];
    total.par_chunks_mut(1024).enumerate().for_each(|(c, out)| {
        for g in per_crop.chunks_exact(PARAMS) {
            for (o, v) in out.iter_mut().zip(&g[c * 1024..]) {
                *o += v;
            }
        }
    });
    (shares.iter().sum(), total)
}

/// Binary cross-entropy of the logits against `labels`, averaged over the batch (burn's and
/// PyTorch's BCE with logits, in its stable form): each crop's share and its derivative.
pub fn bce(labels: &[f32]) -> impl Fn(usize, f32) -> (f32, f32) + Sync + '_ {
    let n = labels.len() as f32;
    move |i, z| {
        let y = labels[i];
        let loss = z.max(0.0) - z * y + (-z.abs()).exp().ln_1p();
        let p = 1.0 / (1.0 + (-z).exp());
        let dz = (p - y) / n;
        // A crop the network is sure of has a derivative so small that its products through
        // the layers are denormal floats, each of which costs the CPU a hundred cycles or
        // more: the red cube's single recipe took 12.9 s instead of 9.2. At that size it moves
        // no weight (Adam divides by at least 1e-8), so it is taken as zero.
        (loss / n, if dz.abs() < TINY { 0.0 } else { dz })
    }
}

/// Loss derivatives below this are taken as zero ([`bce`]).
pub const TINY: f32 = 1e-20;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bce_is_the_stable_form_and_a_sure_crop_adds_nothing() {
        let labels = [0.0, 1.0];
        let loss = bce(&labels);
        let sigmoid = |z: f32| 1.0 / (1.0 + (-z).exp());
        for (i, z) in [(0, 2.0f32), (1, 2.0), (0, -3.0), (1, -3.0)] {
            let (l, d) = loss(i, z);
            let p = sigmoid(z);
            let want = -(labels[i] * p.ln() + (1.0 - labels[i]) * (1.0 - p).ln()) / 2.0;
            assert!((l - want).abs() < 1e-6, "loss at {z}: {l} against {want}");
            assert!((d - (p - labels[i]) / 2.0).abs() < 1e-7, "derivative at {z}");
        }
        // A negative scored -95 has sigmoid 5e-42, a denormal: its derivative is zero.
        let (l, d) = loss(0, -95.0);
        assert!(l < 1e-30 && d == 0.0, "loss {l}, derivative {d}");
        assert!(
            loss(0, -30.0).1.is_normal(),
            "a merely confident crop still counts"
        );
    }

    #[test]
    fn the_pool_and_score_give_the_plain_loops_bits_on_every_path() {
        let values = |n: usize, k: usize| -> Vec<f32> {
            (0..n).map(|i| ((i * k) % 101) as f32 / 50.0 - 1.0).collect()
        };
        let (w8, b9, w10, b11) = (
            values(HIDDEN * FEATURES, 37),
            values(HIDDEN, 11),
            values(HIDDEN, 13),
            [0.3],
        );
        let empty: &[f32] = &[];
        let p = [
            empty, empty, empty, empty, empty, empty, empty, empty, &w8, &b9, &w10, &b11,
        ];
        for (h, w, denser) in [(5, 5, 1), (13, 29, 2), (40, 9, 2), (9, 9, 1)] {
            let x = values(FEATURES * h * w, 7919);
            let want = pool_and_score_on(Isa::Plain, &p, &x, h, w, denser);
            // NEON runs the plain loops here.
            for isa in Isa::runnable().into_iter().filter(|i| *i != Isa::Neon) {
                let got = pool_and_score_on(isa, &p, &x, h, w, denser);
                assert_eq!((got.0, got.1), (want.0, want.1), "{isa}: {h}x{w}");
                let same = got.2.iter().zip(&want.2).all(|(a, b)| a.to_bits() == b.to_bits());
                assert!(
                    same && got.2.len() == want.2.len(),
                    "{isa}: {h}x{w} differs from plain"
                );
            }
        }
    }
}
