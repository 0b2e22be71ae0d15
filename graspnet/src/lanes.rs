//! A block of [`LANES`] f32 in registers, for the loops of [`crate::conv_kernels`]: plain
//! arrays, AVX-512, or two AVX2 registers; and buffers aligned for block loads.

/// Values per block: one AVX-512 register of f32.
pub const LANES: usize = 16;

/// A block of [`LANES`] f32 in registers. The loops are written once over this; each
/// instruction set gets its own (the compiler, left to vectorise plain arrays, vectorised
/// across taps with gathers instead).
pub trait Lanes: Copy {
    fn zero() -> Self;
    fn splat(v: f32) -> Self;
    fn load(s: &[f32]) -> Self;
    fn store(self, s: &mut [f32]);
    /// `self + a * b`.
    fn mac(self, a: Self, b: Self) -> Self;
    fn sum(self) -> f32;
    /// The sums of eight blocks at once.
    #[inline(always)]
    fn sums(blocks: [Self; 8]) -> [f32; 8] {
        blocks.map(Self::sum)
    }
}

#[derive(Clone, Copy)]
pub struct Plain([f32; LANES]);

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
pub mod x86 {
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
        /// A transposing tree of adds: a horizontal sum per block costs about as much as
        /// the eight together (it was most of conv4's weight gradient).
        #[inline(always)]
        fn sums(blocks: [Self; 8]) -> [f32; 8] {
            unsafe {
                // No closures here: they would not inherit the caller's AVX-512 and the
                // intrinsics would become calls.
                let mut h = [_mm256_setzero_ps(); 8];
                for (h, b) in h.iter_mut().zip(blocks) {
                    let high = _mm512_extractf64x4_pd::<1>(_mm512_castps_pd(b.0));
                    *h = _mm256_add_ps(_mm512_castps512_ps256(b.0), _mm256_castpd_ps(high));
                }
                let (t0, t1) = (_mm256_hadd_ps(h[0], h[1]), _mm256_hadd_ps(h[2], h[3]));
                let (t2, t3) = (_mm256_hadd_ps(h[4], h[5]), _mm256_hadd_ps(h[6], h[7]));
                let (u0, u1) = (_mm256_hadd_ps(t0, t1), _mm256_hadd_ps(t2, t3));
                let low = _mm_add_ps(_mm256_castps256_ps128(u0), _mm256_extractf128_ps::<1>(u0));
                let high = _mm_add_ps(_mm256_castps256_ps128(u1), _mm256_extractf128_ps::<1>(u1));
                let mut out = [0f32; 8];
                _mm_storeu_ps(out.as_mut_ptr(), low);
                _mm_storeu_ps(out.as_mut_ptr().add(4), high);
                out
            }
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
