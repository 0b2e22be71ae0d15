//! A valid (unpadded), strided convolution by hand, forward and backward, for training.
//!
//! burn-flex computes a convolution's input gradient as a transposed convolution and its
//! weight gradient as a convolution with a kernel the size of the output: for GraspNet's conv2
//! in a training step, 35 ms for the layer (docs/benchmarks.md). Here each sample's input is
//! laid out as one row per kernel tap (im2col), and the layer and both its gradients are
//! matrix products with those rows (matrixmultiply, one sample per rayon task).

/// The convolution's shape: square inputs and kernel, no padding, no groups.
#[derive(Debug, Clone, Copy)]
pub struct Conv {
    pub c_in: usize,
    pub c_out: usize,
    pub side: usize,
    pub kernel: usize,
    pub stride: usize,
}

impl Conv {
    pub fn side_out(&self) -> usize {
        (self.side - self.kernel) / self.stride + 1
    }

    fn taps(&self) -> usize {
        self.c_in * self.kernel * self.kernel
    }

    pub fn input_len(&self) -> usize {
        self.c_in * self.side * self.side
    }

    pub fn output_len(&self) -> usize {
        self.c_out * self.plane()
    }

    pub fn weight_len(&self) -> usize {
        self.c_out * self.taps()
    }

    fn plane(&self) -> usize {
        self.side_out() * self.side_out()
    }

    /// Side of one stride phase of an input channel: the pixels `(i*s + py, j*s + px)`.
    fn phase_side(&self) -> usize {
        self.side.div_ceil(self.stride)
    }

    fn phase_of(&self, ci: usize, py: usize, px: usize) -> usize {
        let s = self.stride;
        ((ci * s * s) + py * s + px) * self.phase_side() * self.phase_side()
    }

    /// Where row `oy` of tap `tap`'s inputs starts in the phased input.
    fn tap_row(&self, tap: usize, oy: usize) -> usize {
        let (k, s) = (self.kernel, self.stride);
        let (ci, ky, kx) = (tap / (k * k), tap / k % k, tap % k);
        self.phase_of(ci, ky % s, kx % s) + (oy + ky / s) * self.phase_side() + kx / s
    }

    /// Each (channel, phase, row) of the input: the plain row's slice and the phased row's
    /// offset. A tap then reads and writes whole rows instead of every s-th value.
    fn phase_rows(&self) -> impl Iterator<Item = (std::ops::Range<usize>, usize)> + '_ {
        let (h, s, ph) = (self.side, self.stride, self.phase_side());
        (0..self.c_in).flat_map(move |ci| {
            (0..s * s).flat_map(move |p| {
                let (py, px) = (p / s, p % s);
                (0..ph).filter(move |i| i * s + py < h).map(move |i| {
                    let row = (ci * h + i * s + py) * h;
                    (row + px..row + h, self.phase_of(ci, py, px) + i * ph)
                })
            })
        })
    }

    /// One sample's input `[c_in, side, side]` as tap rows `cols` `[taps, plane]`.
    fn im2col(&self, x: &[f32], phased: &mut [f32], cols: &mut [f32]) {
        let (s, ph, o) = (self.stride, self.phase_side(), self.side_out());
        for (plain, at) in self.phase_rows() {
            for (t, v) in phased[at..at + ph].iter_mut().zip(x[plain].iter().step_by(s)) {
                *t = *v;
            }
        }
        for tap in 0..self.taps() {
            for oy in 0..o {
                let (to, from) = ((tap * o + oy) * o, self.tap_row(tap, oy));
                cols[to..to + o].copy_from_slice(&phased[from..from + o]);
            }
        }
    }

    /// The transpose of [`Self::im2col`]: tap rows' gradients summed into the input's.
    fn col2im(&self, dcols: &[f32], phased: &mut [f32], dx: &mut [f32]) {
        let (s, ph, o) = (self.stride, self.phase_side(), self.side_out());
        phased.fill(0.0);
        for tap in 0..self.taps() {
            for oy in 0..o {
                let (from, to) = ((tap * o + oy) * o, self.tap_row(tap, oy));
                for (t, d) in phased[to..to + o].iter_mut().zip(&dcols[from..from + o]) {
                    *t += d;
                }
            }
        }
        for (plain, at) in self.phase_rows() {
            for (t, v) in dx[plain].iter_mut().step_by(s).zip(&phased[at..at + ph]) {
                *t = *v;
            }
        }
    }

    /// One sample's output `y` `[c_out, o, o]` (before any activation) for its input `x`
    /// `[c_in, side, side]`, weights `w` `[c_out, c_in, k, k]` and bias `[c_out]`, all
    /// row-major. Leaves the input's tap rows in `cols`, for the gradients.
    pub fn forward(&self, x: &[f32], w: &[f32], bias: &[f32], s: &mut Scratch, y: &mut [f32]) {
        let plane = self.plane();
        self.im2col(x, &mut s.phased, &mut s.cols);
        matmul([self.c_out, self.taps(), plane], (w, false), (&s.cols, false), y);
        for (row, bv) in y.chunks_exact_mut(plane).zip(bias) {
            row.iter_mut().for_each(|v| *v += bv);
        }
    }

    /// The weight and bias gradients `dw`, `db` of one sample, from the output's gradient `dy`
    /// and the tap rows [`Self::forward`] left in `s`.
    pub fn weight_gradient(&self, s: &Scratch, dy: &[f32], dw: &mut [f32], db: &mut [f32]) {
        let plane = self.plane();
        matmul([self.c_out, plane, self.taps()], (dy, false), (&s.cols, true), dw);
        for (d, row) in db.iter_mut().zip(dy.chunks_exact(plane)) {
            *d = row.iter().sum();
        }
    }

    /// The input's gradient `dx` `[c_in, side, side]` of one sample.
    pub fn input_gradient(&self, w: &[f32], dy: &[f32], s: &mut Scratch, dx: &mut [f32]) {
        let plane = self.plane();
        matmul(
            [self.taps(), self.c_out, plane],
            (w, true),
            (dy, false),
            &mut s.dcols,
        );
        self.col2im(&s.dcols, &mut s.phased, dx);
    }

    pub fn scratch(&self) -> Scratch {
        let ph = self.phase_side();
        let cols = self.taps() * self.plane();
        Scratch {
            phased: vec![0f32; self.c_in * self.stride * self.stride * ph * ph],
            cols: vec![0f32; cols],
            dcols: vec![0f32; cols],
        }
    }
}

/// `c = a . b` for `[m, k, n]`: row-major `a` `[m, k]` (stored as its transpose `[k, m]` when
/// its flag is set) and `b` `[k, n]` (stored `[n, k]` when set).
fn matmul([m, k, n]: [usize; 3], (a, a_t): (&[f32], bool), (b, b_t): (&[f32], bool), c: &mut [f32]) {
    assert!(
        a.len() >= m * k && b.len() >= k * n && c.len() >= m * n,
        "matmul operands"
    );
    let (rsa, csa) = if a_t { (1, m as isize) } else { (k as isize, 1) };
    let (rsb, csb) = if b_t { (1, k as isize) } else { (n as isize, 1) };
    // SAFETY: the assert above keeps every element of each operand inside its slice for these
    // strides; c does not alias a or b (it is borrowed mutably).
    unsafe {
        matrixmultiply::sgemm(
            m,
            k,
            n,
            1.0,
            a.as_ptr(),
            rsa,
            csa,
            b.as_ptr(),
            rsb,
            csb,
            0.0,
            c.as_mut_ptr(),
            n as isize,
            1,
        );
    }
}

/// One layer's working memory for one sample at a time: kept per worker, since fresh buffers
/// per sample cost more in page faults than the arithmetic.
pub struct Scratch {
    phased: Vec<f32>,
    cols: Vec<f32>,
    dcols: Vec<f32>,
}

#[cfg(test)]
mod tests {
    use super::*;
    use burn::prelude::*;

    #[test]
    fn the_layer_and_its_gradients_are_burns() {
        let conv = Conv {
            c_in: 3,
            c_out: 4,
            side: 17,
            kernel: 5,
            stride: 2,
        };
        let (n, o) = (3, conv.side_out());
        let device = Device::flex().autodiff();
        let values = |len: usize, m: usize| -> Vec<f32> {
            (0..len).map(|i| ((i * m) % 101) as f32 / 50.0 - 1.0).collect()
        };
        let (xv, wv, bv, gv) = (
            values(n * 3 * 17 * 17, 37),
            values(4 * 3 * 25, 53),
            values(4, 13),
            values(n * 4 * o * o, 71),
        );
        let x = Tensor::<4>::from_data(TensorData::new(xv.clone(), [n, 3, 17, 17]), &device).require_grad();
        let w = Tensor::<4>::from_data(TensorData::new(wv.clone(), [4, 3, 5, 5]), &device).require_grad();
        let bias = Tensor::<1>::from_data(TensorData::new(bv.clone(), [4]), &device);
        let g = Tensor::<4>::from_data(TensorData::new(gv.clone(), [n, 4, o, o]), &device);
        let options = burn::tensor::ops::ConvOptions::new([2, 2], [0, 0], [1, 1], 1);
        let y_burn = burn::tensor::module::conv2d(x.clone(), w.clone(), Some(bias), options);
        let grads = (y_burn.clone() * g).sum().backward();
        let flat =
            |t: Tensor<4>| -> Vec<f32> { t.into_data().convert::<f32>().try_into_vec::<f32>().unwrap() };
        // One sample at a time, as training runs it; the weight gradient summed over them.
        let mut s = conv.scratch();
        let (mut y, mut dx) = (
            vec![0f32; n * conv.output_len()],
            vec![0f32; n * conv.input_len()],
        );
        let mut dw = vec![0f32; conv.weight_len()];
        for b in 0..n {
            let (xb, gb) = (
                &xv[b * conv.input_len()..(b + 1) * conv.input_len()],
                &gv[b * conv.output_len()..(b + 1) * conv.output_len()],
            );
            conv.forward(
                xb,
                &wv,
                &bv,
                &mut s,
                &mut y[b * conv.output_len()..(b + 1) * conv.output_len()],
            );
            let (mut dwb, mut db) = (vec![0f32; conv.weight_len()], vec![0f32; 4]);
            conv.weight_gradient(&s, gb, &mut dwb, &mut db);
            dw.iter_mut().zip(&dwb).for_each(|(a, b)| *a += b);
            conv.input_gradient(
                &wv,
                gb,
                &mut s,
                &mut dx[b * conv.input_len()..(b + 1) * conv.input_len()],
            );
        }
        for (name, got, want) in [
            ("y", y, flat(y_burn)),
            ("dx", dx, flat(x.grad(&grads).unwrap())),
            ("dw", dw, flat(w.grad(&grads).unwrap())),
        ] {
            assert_eq!(got.len(), want.len(), "{name}");
            let worst = got
                .iter()
                .zip(&want)
                .map(|(a, b)| (a - b).abs())
                .fold(0f32, f32::max);
            assert!(worst < 1e-4, "{name}: off by {worst}");
        }
    }
}
