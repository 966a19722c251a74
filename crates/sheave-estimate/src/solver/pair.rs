//! Two `f64` lanes, for the accumulation of the normal equations two entries at a
//! time. On x86-64 a [`Pair`] is an SSE2 register, used through the SSE2 intrinsics
//! (part of every x86-64 target). The solver's only `unsafe` code is here: calls of
//! target-feature functions that the compiler cannot prove enabled, and a constant
//! zero. Elsewhere a [`Pair`] is an array the optimiser may vectorise. Both do the
//! same IEEE operations lane by lane (no fused multiply-add), so they give the same
//! bits (tested against each other).

#[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
mod sse2 {
    use std::arch::x86_64::{
        __m128d, _mm_add_pd, _mm_cvtsd_f64, _mm_mul_pd, _mm_set_pd, _mm_set1_pd, _mm_unpackhi_pd,
        _mm_unpacklo_pd,
    };

    /// Two lanes `(lo, hi)`.
    #[derive(Clone, Copy, Debug)]
    pub(crate) struct Pair(__m128d);

    // SAFETY (every `unsafe` block below but `ZERO`'s): the only requirement of these
    // intrinsics is the SSE2 target feature, which this module's `cfg` requires at
    // compile time (every x86-64 target has it); none takes a pointer.
    #[allow(unsafe_code)]
    impl Pair {
        // Here the `unsafe` is a transmute between two types of 16 bytes for which every
        // bit pattern is valid (`_mm_setzero_pd` is not `const`).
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

// Compiled for tests everywhere, so that it is checked against the SSE2 lanes.
#[cfg(any(test, not(all(target_arch = "x86_64", target_feature = "sse2"))))]
mod portable {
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

#[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
pub(crate) use sse2::Pair;

#[cfg(not(all(target_arch = "x86_64", target_feature = "sse2")))]
pub(crate) use portable::Pair;

#[cfg(all(test, target_arch = "x86_64", target_feature = "sse2"))]
mod tests {
    use super::{portable, sse2};

    /// The SSE2 lanes and the portable arrays give the same bits for every
    /// operation, on values of mixed scale and sign (zeros, subnormals, infinities).
    #[test]
    fn the_sse2_and_portable_lanes_agree_bit_for_bit() {
        let values = [
            0.0,
            -0.0,
            1.0,
            -3.5e-7,
            2.2250738585072014e-308 / 3.0,
            1.7e300,
            f64::INFINITY,
            0.1,
            -123.456,
        ];
        for &a in &values {
            for &b in &values {
                for &c in &values {
                    let (x, y, z) = (
                        sse2::Pair::new(a, b),
                        sse2::Pair::splat(c),
                        sse2::Pair::new(b, c),
                    );
                    let (xp, yp, zp) = (
                        portable::Pair::new(a, b),
                        portable::Pair::splat(c),
                        portable::Pair::new(b, c),
                    );
                    let bits = |l: [f64; 2]| l.map(f64::to_bits);
                    let pairs = [
                        (x.mul(y).lanes(), xp.mul(yp).lanes()),
                        (x.add_mul(y, z).lanes(), xp.add_mul(yp, zp).lanes()),
                        (x.splat_lo().lanes(), xp.splat_lo().lanes()),
                        (x.splat_hi().lanes(), xp.splat_hi().lanes()),
                        (sse2::Pair::ZERO.lanes(), portable::Pair::ZERO.lanes()),
                    ];
                    for (k, (s, p)) in pairs.into_iter().enumerate() {
                        assert_eq!(bits(s), bits(p), "op {k} on {a}, {b}, {c}");
                    }
                }
            }
        }
    }
}
