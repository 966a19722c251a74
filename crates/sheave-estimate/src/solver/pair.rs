//! Two `f64` lanes, for the accumulation of the normal equations two entries at a
//! time. On x86-64 a [`Pair`] is an SSE2 register, used through the SSE2 intrinsics
//! (part of every x86-64 target; the one `unsafe` in the solver, for a target-feature
//! call the compiler cannot prove is enabled); elsewhere it is an array the optimiser
//! may vectorise. Both do the same IEEE operations lane by lane (no
//! fused multiply-add), so they give the same bits.

#[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
mod imp {
    use std::arch::x86_64::{
        __m128d, _mm_add_pd, _mm_cvtsd_f64, _mm_mul_pd, _mm_set_pd, _mm_set1_pd, _mm_unpackhi_pd,
        _mm_unpacklo_pd,
    };

    /// Two lanes `(lo, hi)`.
    #[derive(Clone, Copy, Debug)]
    pub(crate) struct Pair(__m128d);

    // SAFETY (every `unsafe` block below): the only requirement of these intrinsics is
    // the SSE2 target feature, which this module's `cfg` requires at compile time
    // (every x86-64 target has it); none takes a pointer.
    #[allow(unsafe_code)]
    impl Pair {
        pub(crate) const ZERO: Pair =
            Pair(unsafe { std::mem::transmute::<[f64; 2], __m128d>([0.0; 2]) });
        #[inline(always)]
        pub(crate) fn new(lo: f64, hi: f64) -> Pair {
            Pair(unsafe { _mm_set_pd(hi, lo) })
        }
        #[inline(always)]
        pub(crate) fn splat(v: f64) -> Pair {
            Pair(unsafe { _mm_set1_pd(v) })
        }
        /// `(lo, lo)`.
        #[inline(always)]
        pub(crate) fn splat_lo(self) -> Pair {
            Pair(unsafe { _mm_unpacklo_pd(self.0, self.0) })
        }
        /// `(hi, hi)`.
        #[inline(always)]
        pub(crate) fn splat_hi(self) -> Pair {
            Pair(unsafe { _mm_unpackhi_pd(self.0, self.0) })
        }
        #[inline(always)]
        pub(crate) fn mul(self, o: Pair) -> Pair {
            Pair(unsafe { _mm_mul_pd(self.0, o.0) })
        }
        /// `self + a * b`, rounded twice (a product, then a sum).
        #[inline(always)]
        pub(crate) fn add_mul(self, a: Pair, b: Pair) -> Pair {
            Pair(unsafe { _mm_add_pd(self.0, _mm_mul_pd(a.0, b.0)) })
        }
        #[inline(always)]
        pub(crate) fn lanes(self) -> [f64; 2] {
            unsafe {
                [
                    _mm_cvtsd_f64(self.0),
                    _mm_cvtsd_f64(_mm_unpackhi_pd(self.0, self.0)),
                ]
            }
        }
    }
}

#[cfg(not(all(target_arch = "x86_64", target_feature = "sse2")))]
mod imp {
    /// Two lanes `(lo, hi)`.
    #[derive(Clone, Copy, Debug)]
    pub(crate) struct Pair([f64; 2]);

    impl Pair {
        pub(crate) const ZERO: Pair = Pair([0.0; 2]);
        #[inline(always)]
        pub(crate) fn new(lo: f64, hi: f64) -> Pair {
            Pair([lo, hi])
        }
        #[inline(always)]
        pub(crate) fn splat(v: f64) -> Pair {
            Pair([v; 2])
        }
        /// `(lo, lo)`.
        #[inline(always)]
        pub(crate) fn splat_lo(self) -> Pair {
            Pair([self.0[0]; 2])
        }
        /// `(hi, hi)`.
        #[inline(always)]
        pub(crate) fn splat_hi(self) -> Pair {
            Pair([self.0[1]; 2])
        }
        #[inline(always)]
        pub(crate) fn mul(self, o: Pair) -> Pair {
            Pair([self.0[0] * o.0[0], self.0[1] * o.0[1]])
        }
        /// `self + a * b`, rounded twice (a product, then a sum).
        #[inline(always)]
        pub(crate) fn add_mul(self, a: Pair, b: Pair) -> Pair {
            Pair([self.0[0] + a.0[0] * b.0[0], self.0[1] + a.0[1] * b.0[1]])
        }
        #[inline(always)]
        pub(crate) fn lanes(self) -> [f64; 2] {
            self.0
        }
    }
}

pub(crate) use imp::Pair;
