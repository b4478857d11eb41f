//! Per-channel sums of interleaved data with eight partial sums per channel: the portable
//! loop and, where the processor has AVX-512, its kernel (module `x86_sums`).

/// What [`interleaved_sums`] sums.
#[derive(Clone, Copy, PartialEq, Eq)]
pub(crate) enum Summand {
    /// The values.
    Value,
    /// Their squares.
    Square,
}

/// `Σ_k f(v[k·m + j])` for each `j < m` of interleaved data (`m` channels per record),
/// `f` the identity or the square, with eight partial sums per channel. One running sum
/// per channel, kept in memory, is bound by the add and store-forwarding latency (~10
/// cycles a record): the report-size window sums took ~2 µs that way, the refinement's
/// residual sums ~0.5 µs each.
///
/// Where the processor has AVX-512 the partial sums of eight records are `m` registers
/// (one load and one add per eight values instead of per two): the same partial sums in
/// the same order, so the same result bit for bit.
pub(crate) fn interleaved_sums(v: &[f64], m: usize, summand: Summand) -> Vec<f64> {
    #[cfg(target_arch = "x86_64")]
    let simd = super::avx512() && m <= x86_sums::MAX_CHANNELS;
    #[cfg(not(target_arch = "x86_64"))]
    let simd = false;
    interleaved_sums_on(v, m, summand, simd)
}

/// [`interleaved_sums`], with the AVX-512 kernel if `simd` (which the caller checked).
fn interleaved_sums_on(v: &[f64], m: usize, summand: Summand, simd: bool) -> Vec<f64> {
    let lanes = 8 * m;
    let f = |x: f64| match summand {
        Summand::Value => x,
        Summand::Square => x * x,
    };
    let mut acc = vec![0.0; lanes];
    let mut chunks = v.chunks_exact(lanes.max(1));
    if simd {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: the processor has AVX-512F; `acc` holds 8·m entries.
        unsafe {
            x86_sums::partial_sums(&mut chunks, m, summand == Summand::Square, &mut acc)
        };
    } else {
        for chunk in &mut chunks {
            acc.iter_mut().zip(chunk).for_each(|(s, &x)| *s += f(x));
        }
    }
    let mut out = vec![0.0; m];
    for (j, s) in acc.iter().enumerate() {
        out[j % m] += s;
    }
    for row in chunks.remainder().chunks_exact(m.max(1)) {
        out.iter_mut().zip(row).for_each(|(s, &x)| *s += f(x));
    }
    out
}

#[cfg(target_arch = "x86_64")]
mod x86_sums {
    //! The AVX-512 partial sums of [`super::interleaved_sums`].

    use std::arch::x86_64::{
        __m512d, _mm512_add_pd, _mm512_loadu_pd, _mm512_mul_pd, _mm512_setzero_pd, _mm512_storeu_pd,
    };

    /// Most channels the kernel takes (its partial sums are a stack array of registers).
    pub(super) const MAX_CHANNELS: usize = 32;

    /// Adds every chunk of `8·m` values (or their squares) to `acc` (`8·m` partial sums),
    /// position by position.
    #[target_feature(enable = "avx512f")]
    pub(super) unsafe fn partial_sums(
        chunks: &mut std::slice::ChunksExact<'_, f64>,
        m: usize,
        square: bool,
        acc: &mut [f64],
    ) {
        assert!(m <= MAX_CHANNELS && acc.len() == 8 * m);
        let mut regs = [_mm512_setzero_pd(); MAX_CHANNELS];
        let regs = &mut regs[..m];
        for chunk in chunks {
            for (j, r) in regs.iter_mut().enumerate() {
                // SAFETY: the chunk holds 8·m values.
                let x: __m512d = unsafe { _mm512_loadu_pd(chunk.as_ptr().add(8 * j)) };
                // A separate multiply and add, as the portable loop rounds.
                *r = _mm512_add_pd(*r, if square { _mm512_mul_pd(x, x) } else { x });
            }
        }
        for (j, r) in regs.iter().enumerate() {
            // SAFETY: acc holds 8·m entries.
            unsafe { _mm512_storeu_pd(acc.as_mut_ptr().add(8 * j), *r) };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernels::test_values;

    /// Interleaved sums against one plain sum per channel, for channel counts and lengths
    /// around the eight-record chunk; the AVX-512 kernel (where it runs) equals the
    /// portable loop.
    #[test]
    fn interleaved_sums_equal_plain_sums() {
        for m in 1..=6 {
            for records in [0, 1, 7, 8, 9, 50] {
                let v = test_values(m * records, m + records);
                let got = interleaved_sums(&v, m, Summand::Square);
                // Both paths, bit for bit.
                let portable = interleaved_sums_on(&v, m, Summand::Square, false);
                assert_eq!(got, portable, "m {m} n {records}");
                let values = interleaved_sums(&v, m, Summand::Value);
                assert_eq!(values, interleaved_sums_on(&v, m, Summand::Value, false));
                for j in 0..m {
                    let plain: f64 = v.iter().skip(j).step_by(m).map(|x| x * x).sum();
                    assert!(
                        (got[j] - plain).abs() <= 1e-15 * (1.0 + plain),
                        "m {m} n {records}"
                    );
                }
            }
        }
    }
}
