//! AVX-512 building blocks shared by the hand-written kernels (`spd`, the identification's
//! data preparation, Gram, residual and gradient): lane masks for row tails, lane
//! broadcasts, a transposing horizontal sum and an 8 × 8 transpose. Every function requires AVX-512F;
//! callers check [`super::avx512`] first.

use std::arch::x86_64::{
    __m512d, __mmask8, _mm512_add_pd, _mm512_permutexvar_pd, _mm512_set1_epi64,
    _mm512_shuffle_f64x2, _mm512_unpackhi_pd, _mm512_unpacklo_pd,
};

/// Lanes of an AVX-512 register of `f64`.
pub(crate) const NB: usize = 8;

/// The mask of the first `rows` (≤ 8) lanes.
#[inline(always)]
pub(crate) fn mask(rows: usize) -> __mmask8 {
    if rows >= NB {
        0xff
    } else {
        ((1u16 << rows) - 1) as __mmask8
    }
}

/// Lane `c` of `v` in every lane.
#[inline]
#[target_feature(enable = "avx512f")]
pub(crate) fn lane(v: __m512d, c: usize) -> __m512d {
    _mm512_permutexvar_pd(_mm512_set1_epi64(c as i64), v)
}

/// The vector of the eight registers' horizontal sums, `[Σ a₀, …, Σ a₇]`: a
/// transposing add tree, 14 shuffles for all eight instead of a reduction each.
#[inline]
#[target_feature(enable = "avx512f")]
pub(crate) fn sum_lanes(a: [__m512d; NB]) -> __m512d {
    // Pairs: [a₀(01), a₁(01), a₀(23), a₁(23), …] per 128-bit group.
    let pair = |x, y| _mm512_add_pd(_mm512_unpacklo_pd(x, y), _mm512_unpackhi_pd(x, y));
    let (t01, t23, t45, t67) = (
        pair(a[0], a[1]),
        pair(a[2], a[3]),
        pair(a[4], a[5]),
        pair(a[6], a[7]),
    );
    // Groups 0,2 and 1,3 of both: [a₀(0–3), a₁(0–3), a₀(4–7), a₁(4–7), a₂…, a₃…].
    let quad = |x, y| {
        _mm512_add_pd(
            _mm512_shuffle_f64x2::<0x88>(x, y),
            _mm512_shuffle_f64x2::<0xdd>(x, y),
        )
    };
    let (u, w) = (quad(t01, t23), quad(t45, t67));
    quad(u, w)
}

/// The 8 × 8 transpose of `r` (register `c`, lane `i`) → (register `i`, lane `c`).
#[inline]
#[target_feature(enable = "avx512f")]
pub(crate) fn transpose(r: [__m512d; NB]) -> [__m512d; NB] {
    let lo = |a, b| _mm512_unpacklo_pd(a, b);
    let hi = |a, b| _mm512_unpackhi_pd(a, b);
    let (t0, t1) = (lo(r[0], r[1]), hi(r[0], r[1]));
    let (t2, t3) = (lo(r[2], r[3]), hi(r[2], r[3]));
    let (t4, t5) = (lo(r[4], r[5]), hi(r[4], r[5]));
    let (t6, t7) = (lo(r[6], r[7]), hi(r[6], r[7]));
    let even = |a, b| _mm512_shuffle_f64x2::<0x88>(a, b);
    let odd = |a, b| _mm512_shuffle_f64x2::<0xdd>(a, b);
    let (u0, u1, u2, u3) = (even(t0, t2), even(t1, t3), odd(t0, t2), odd(t1, t3));
    let (u4, u5, u6, u7) = (even(t4, t6), even(t5, t7), odd(t4, t6), odd(t5, t7));
    [
        even(u0, u4),
        even(u1, u5),
        even(u2, u6),
        even(u3, u7),
        odd(u0, u4),
        odd(u1, u5),
        odd(u2, u6),
        odd(u3, u7),
    ]
}
