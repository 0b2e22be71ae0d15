//! A block of [`LANES`] f32 in registers, for the loops of [`crate::conv_kernels`]: plain
//! arrays, AVX-512, two AVX2 registers or four NEON ones; and buffers aligned for block loads.

/// Values per block: one AVX-512 register of f32.
pub const LANES: usize = 16;

/// A block of [`LANES`] f32 in registers. The loops are written once over this; each
/// instruction set gets its own (the compiler, left to vectorise plain arrays, vectorised
/// across taps with gathers instead).
///
/// Crate-private with its x86 implementations: their safe methods run AVX2 or AVX-512
/// instructions, so they may only be named inside functions compiled for those instructions,
/// which `conv_kernels::of` hands out only where the CPU has them.
pub(crate) trait Lanes: Copy {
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
pub(crate) struct Plain([f32; LANES]);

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
pub(crate) mod x86 {
    use super::{LANES, Lanes};
    use std::arch::x86_64::*;

    #[derive(Clone, Copy)]
    pub(crate) struct Avx512(__m512);

    // SAFETY (every unsafe below): these are only named in functions that enable the
    // instruction set, handed out only where the CPU has it (`conv_kernels::of`); every load
    // and store is of LANES values, checked against the slice first.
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
    pub(crate) struct Avx2(__m256, __m256);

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

#[cfg(target_arch = "aarch64")]
pub(crate) mod arm {
    use super::{LANES, Lanes};
    use std::arch::aarch64::*;

    /// Four NEON registers. NEON is part of every aarch64 CPU (the target's baseline), so
    /// this needs no run-time check.
    #[derive(Clone, Copy)]
    pub(crate) struct Neon([float32x4_t; 4]);

    // SAFETY (every unsafe below): loads and stores of LANES values, checked against the
    // slice first; the rest is arithmetic the target always has.
    impl Lanes for Neon {
        #[inline(always)]
        fn zero() -> Self {
            Self::splat(0.0)
        }
        #[inline(always)]
        fn splat(v: f32) -> Self {
            Neon([unsafe { vdupq_n_f32(v) }; 4])
        }
        #[inline(always)]
        fn load(s: &[f32]) -> Self {
            assert!(s.len() >= LANES);
            let p = s.as_ptr();
            unsafe {
                Neon([
                    vld1q_f32(p),
                    vld1q_f32(p.add(4)),
                    vld1q_f32(p.add(8)),
                    vld1q_f32(p.add(12)),
                ])
            }
        }
        #[inline(always)]
        fn store(self, s: &mut [f32]) {
            assert!(s.len() >= LANES);
            let p = s.as_mut_ptr();
            unsafe {
                vst1q_f32(p, self.0[0]);
                vst1q_f32(p.add(4), self.0[1]);
                vst1q_f32(p.add(8), self.0[2]);
                vst1q_f32(p.add(12), self.0[3]);
            }
        }
        #[inline(always)]
        fn mac(self, a: Self, b: Self) -> Self {
            let [s, a, b] = [self.0, a.0, b.0];
            unsafe {
                Neon([
                    vfmaq_f32(s[0], a[0], b[0]),
                    vfmaq_f32(s[1], a[1], b[1]),
                    vfmaq_f32(s[2], a[2], b[2]),
                    vfmaq_f32(s[3], a[3], b[3]),
                ])
            }
        }
        #[inline(always)]
        fn sum(self) -> f32 {
            let v = self.0;
            unsafe { vaddvq_f32(vaddq_f32(vaddq_f32(v[0], v[1]), vaddq_f32(v[2], v[3]))) }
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
