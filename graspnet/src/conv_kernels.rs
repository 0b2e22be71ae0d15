//! The inner loops of [`crate::hand_conv`]: a convolution and its weight gradient, each on a
//! group of [`GROUP`] output channels, reading every tap's inputs straight from the phased
//! input (an "indirect" matrix product: no tap rows copied out, nothing packed). The input
//! gradient is the first loop again, over the output's gradient.
//!
//! Why by hand: with a matrix-product crate (matrixmultiply) the tap rows were copied out,
//! then packed again by the crate, and the copies cost as much as the arithmetic; the step
//! went from 29 to 13.5 ms (docs/benchmarks.md). The loops run over blocks of [`LANES`]
//! output cells held in registers and are compiled three times: for AVX-512, for AVX2 with
//! FMA, and plain; the CPU's best is picked at run time.

/// Output channels per kernel call; a layer with fewer (or a remainder) is padded with zero
/// weights.
pub const GROUP: usize = 8;
/// Output cells per block: one AVX-512 register of f32.
pub const LANES: usize = 16;

/// A block of [`LANES`] f32 in registers. The loops are written once over this; each
/// instruction set gets its own (the compiler, left to vectorise plain arrays, vectorised
/// across taps with gathers instead).
trait Lanes: Copy {
    fn zero() -> Self;
    fn splat(v: f32) -> Self;
    fn load(s: &[f32]) -> Self;
    fn store(self, s: &mut [f32]);
    /// `self + a * b`.
    fn mac(self, a: Self, b: Self) -> Self;
    fn sum(self) -> f32;
}

#[derive(Clone, Copy)]
struct Plain([f32; LANES]);

impl Lanes for Plain {
    #[inline(always)]
    fn zero() -> Self {
        Plain([0.0; LANES])
    }
    #[inline(always)]
    fn splat(v: f32) -> Self {
        Plain([v; LANES])
    }
    #[inline(always)]
    fn load(s: &[f32]) -> Self {
        Plain(s[..LANES].try_into().expect("a block"))
    }
    #[inline(always)]
    fn store(self, s: &mut [f32]) {
        s[..LANES].copy_from_slice(&self.0)
    }
    #[inline(always)]
    fn mac(mut self, a: Self, b: Self) -> Self {
        for l in 0..LANES {
            self.0[l] += a.0[l] * b.0[l];
        }
        self
    }
    #[inline(always)]
    fn sum(self) -> f32 {
        self.0.iter().sum()
    }
}

#[cfg(target_arch = "x86_64")]
mod x86 {
    use super::{LANES, Lanes};
    use std::arch::x86_64::*;

    #[derive(Clone, Copy)]
    pub struct Avx512(__m512);

    // SAFETY (every unsafe below): these are only compiled into functions that enable the
    // instruction set, which run only where the CPU has it (`best`); every load and store
    // is of LANES values, checked against the slice first.
    impl Lanes for Avx512 {
        #[inline(always)]
        fn zero() -> Self {
            Avx512(unsafe { _mm512_setzero_ps() })
        }
        #[inline(always)]
        fn splat(v: f32) -> Self {
            Avx512(unsafe { _mm512_set1_ps(v) })
        }
        #[inline(always)]
        fn load(s: &[f32]) -> Self {
            assert!(s.len() >= LANES);
            Avx512(unsafe { _mm512_loadu_ps(s.as_ptr()) })
        }
        #[inline(always)]
        fn store(self, s: &mut [f32]) {
            assert!(s.len() >= LANES);
            unsafe { _mm512_storeu_ps(s.as_mut_ptr(), self.0) }
        }
        #[inline(always)]
        fn mac(self, a: Self, b: Self) -> Self {
            Avx512(unsafe { _mm512_fmadd_ps(a.0, b.0, self.0) })
        }
        #[inline(always)]
        fn sum(self) -> f32 {
            unsafe { _mm512_reduce_add_ps(self.0) }
        }
    }

    #[derive(Clone, Copy)]
    pub struct Avx2(__m256, __m256);

    impl Lanes for Avx2 {
        #[inline(always)]
        fn zero() -> Self {
            unsafe { Avx2(_mm256_setzero_ps(), _mm256_setzero_ps()) }
        }
        #[inline(always)]
        fn splat(v: f32) -> Self {
            unsafe { Avx2(_mm256_set1_ps(v), _mm256_set1_ps(v)) }
        }
        #[inline(always)]
        fn load(s: &[f32]) -> Self {
            assert!(s.len() >= LANES);
            unsafe { Avx2(_mm256_loadu_ps(s.as_ptr()), _mm256_loadu_ps(s.as_ptr().add(8))) }
        }
        #[inline(always)]
        fn store(self, s: &mut [f32]) {
            assert!(s.len() >= LANES);
            unsafe {
                _mm256_storeu_ps(s.as_mut_ptr(), self.0);
                _mm256_storeu_ps(s.as_mut_ptr().add(8), self.1);
            }
        }
        #[inline(always)]
        fn mac(self, a: Self, b: Self) -> Self {
            unsafe {
                Avx2(
                    _mm256_fmadd_ps(a.0, b.0, self.0),
                    _mm256_fmadd_ps(a.1, b.1, self.1),
                )
            }
        }
        #[inline(always)]
        fn sum(self) -> f32 {
            let mut v = [0f32; LANES];
            self.store(&mut v);
            v.iter().sum()
        }
    }
}

/// `out[c][q] = sum over taps t of w[t][c] * x[start[t] + q]`, for `q` in `0..span`.
/// `w` `[taps][GROUP]`, `out` `[GROUP][span]`; `span` a multiple of [`LANES`].
#[inline(always)]
fn forward<V: Lanes>(w: &[f32], starts: &[usize], x: &[f32], span: usize, out: &mut [f32]) {
    for q in (0..span).step_by(LANES) {
        let mut acc = [V::zero(); GROUP];
        for (t, &start) in starts.iter().enumerate() {
            let v = V::load(&x[start + q..]);
            let wt = &w[t * GROUP..(t + 1) * GROUP];
            for c in 0..GROUP {
                acc[c] = acc[c].mac(V::splat(wt[c]), v);
            }
        }
        for (c, a) in acc.into_iter().enumerate() {
            a.store(&mut out[c * span + q..]);
        }
    }
}

/// `dw[t][c] = sum over q of dy[c][q] * x[start[t] + q]`: `dy` `[GROUP][span]`, `dw`
/// `[taps][GROUP]`. [`TAPS`] taps at a time, so that each load of `dy` serves that many
/// products.
#[inline(always)]
fn weight_gradient<V: Lanes>(dy: &[f32], starts: &[usize], x: &[f32], span: usize, dw: &mut [f32]) {
    for (some, out) in starts.chunks(TAPS).zip(dw.chunks_mut(TAPS * GROUP)) {
        // A last, short pass repeats its last tap; only its own sums are kept.
        let s: [usize; TAPS] = std::array::from_fn(|k| some[k.min(some.len() - 1)]);
        let mut acc = [[V::zero(); GROUP]; TAPS];
        for q in (0..span).step_by(LANES) {
            let v: [V; TAPS] = std::array::from_fn(|k| V::load(&x[s[k] + q..]));
            for c in 0..GROUP {
                let d = V::load(&dy[c * span + q..]);
                for k in 0..TAPS {
                    acc[k][c] = acc[k][c].mac(d, v[k]);
                }
            }
        }
        for (d, a) in out.iter_mut().zip(acc.into_iter().flatten()) {
            *d = a.sum();
        }
    }
}

/// Taps per pass of [`weight_gradient`]: 3 x 8 sums, 3 inputs and one gradient block fill 28
/// of AVX-512's 32 registers.
const TAPS: usize = 3;

/// A zeroed buffer whose first value sits on a 64-byte boundary, so that block loads from
/// it at multiples of [`LANES`] do not straddle two cache lines.
pub struct Aligned {
    buf: Vec<f32>,
    at: usize,
    len: usize,
}

impl Aligned {
    pub fn zeros(len: usize) -> Self {
        let buf = vec![0f32; len + LANES];
        let at = buf.as_ptr().align_offset(64).min(LANES);
        Self { buf, at, len }
    }
}

impl std::ops::Deref for Aligned {
    type Target = [f32];
    fn deref(&self) -> &[f32] {
        &self.buf[self.at..self.at + self.len]
    }
}

impl std::ops::DerefMut for Aligned {
    fn deref_mut(&mut self) -> &mut [f32] {
        &mut self.buf[self.at..self.at + self.len]
    }
}

/// A loop over taps: (weights or output gradient, tap starts, input, span, output).
pub type Loop = fn(&[f32], &[usize], &[f32], usize, &mut [f32]);

/// The two loops compiled for one instruction set.
pub struct Kernels {
    pub forward: Loop,
    pub weight_gradient: Loop,
}

macro_rules! compiled_for {
    ($name:ident, $lanes:ident, $features:literal) => {
        #[cfg(target_arch = "x86_64")]
        mod $name {
            #[target_feature(enable = $features)]
            fn forward(w: &[f32], s: &[usize], x: &[f32], span: usize, out: &mut [f32]) {
                super::forward::<super::x86::$lanes>(w, s, x, span, out)
            }
            #[target_feature(enable = $features)]
            fn weight_gradient(dy: &[f32], s: &[usize], x: &[f32], span: usize, dw: &mut [f32]) {
                super::weight_gradient::<super::x86::$lanes>(dy, s, x, span, dw)
            }
            // SAFETY (each): only called once `best` has seen the features on this CPU.
            pub const KERNELS: super::Kernels = super::Kernels {
                forward: |w, s, x, span, out| unsafe { forward(w, s, x, span, out) },
                weight_gradient: |dy, s, x, span, dw| unsafe { weight_gradient(dy, s, x, span, dw) },
            };
        }
    };
}

compiled_for!(avx512, Avx512, "avx512f,fma");
compiled_for!(avx2, Avx2, "avx2,fma");

const PLAIN: Kernels = Kernels {
    forward: forward::<Plain>,
    weight_gradient: weight_gradient::<Plain>,
};

/// The kernels for the best instruction set this CPU has.
pub fn best() -> &'static Kernels {
    static BEST: std::sync::OnceLock<&'static Kernels> = std::sync::OnceLock::new();
    BEST.get_or_init(|| {
        #[cfg(target_arch = "x86_64")]
        {
            if std::is_x86_feature_detected!("avx512f") && std::is_x86_feature_detected!("fma") {
                return &avx512::KERNELS;
            }
            if std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma") {
                return &avx2::KERNELS;
            }
        }
        &PLAIN
    })
}

/// Every compiled set this CPU can run, the plain one first: for tests.
pub fn runnable() -> Vec<(&'static str, &'static Kernels)> {
    let mut out = vec![("plain", &PLAIN)];
    #[cfg(target_arch = "x86_64")]
    {
        let fma = std::is_x86_feature_detected!("fma");
        if fma && std::is_x86_feature_detected!("avx2") {
            out.push(("avx2", &avx2::KERNELS));
        }
        if fma && std::is_x86_feature_detected!("avx512f") {
            out.push(("avx512", &avx512::KERNELS));
        }
    }
    out
}
