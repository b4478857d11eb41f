//! The data preparation's kernels: the moments of a column and the centred, scaled
//! interleave of contiguous columns, each with its portable version.

/// `(Σ v, Σ v²)` with eight partial sums each: one running sum is bound by the add
/// latency (4 cycles a sample).
///
/// Where the processor has AVX-512, a kernel with 32 partial sums each: the compiler
/// vectorises this loop by pairing each partial sum with its square's in one register and
/// squaring lane by lane, five instructions a sample (~1.5 µs of the report-size
/// preparation).
pub(crate) fn sum_and_sum_of_squares(v: &[f64]) -> (f64, f64) {
    #[cfg(target_arch = "x86_64")]
    if super::avx512() {
        // SAFETY: the processor has AVX-512F.
        return unsafe { x86::sum_and_sum_of_squares(v) };
    }
    sum_and_sum_of_squares_portable(v)
}

pub(crate) fn sum_and_sum_of_squares_portable(v: &[f64]) -> (f64, f64) {
    let (mut a1, mut a2) = ([0.0; 8], [0.0; 8]);
    let mut chunks = v.chunks_exact(8);
    for q in &mut chunks {
        for i in 0..8 {
            a1[i] += q[i];
            a2[i] += q[i] * q[i];
        }
    }
    let (t1, t2) = chunks
        .remainder()
        .iter()
        .fold((0.0, 0.0), |(s1, s2), x| (s1 + x, s2 + x * x));
    (tree_sum(&a1) + t1, tree_sum(&a2) + t2)
}

/// The sum of eight partial sums, pairwise.
pub(crate) fn tree_sum(a: &[f64; 8]) -> f64 {
    ((a[0] + a[1]) + (a[2] + a[3])) + ((a[4] + a[5]) + (a[6] + a[7]))
}

/// `chunk[i·n_c + c] = (cols[c][k0 + i] − mean[c]) · inv[c]` for the `chunk.len() / n_c`
/// samples and the `cols.len()` source channels: the centred, scaled interleave of
/// contiguous source columns.
///
/// Where the processor has AVX-512, eight channels' next eight samples are loaded as eight
/// registers and transposed in registers; the portable loop stores one value at a time
/// with a stride of `n_c`. Both compute `(v − μ)·s` per value, so the same bits.
///
/// # Panics
/// If `mean` or `inv` is shorter than `cols`, `cols.len() > nc`, or a column holds fewer
/// than `k0 + chunk.len() / nc` samples.
pub(crate) fn interleave(
    cols: &[&[f64]],
    mean: &[f64],
    inv: &[f64],
    k0: usize,
    nc: usize,
    chunk: &mut [f64],
) {
    let rows = chunk.len() / nc;
    assert!(mean.len() >= cols.len() && inv.len() >= cols.len() && cols.len() <= nc);
    assert!(cols.iter().all(|c| c.len() >= k0 + rows));
    #[cfg(target_arch = "x86_64")]
    if super::avx512() {
        // SAFETY: the processor has AVX-512F; the column lengths and the chunk's whole
        // samples of n_c channels were asserted above.
        unsafe { x86::interleave(cols, mean, inv, k0, nc, chunk) };
        return;
    }
    interleave_portable(cols, mean, inv, k0, nc, chunk);
}

fn interleave_portable(
    cols: &[&[f64]],
    mean: &[f64],
    inv: &[f64],
    k0: usize,
    nc: usize,
    chunk: &mut [f64],
) {
    let rows = chunk.len() / nc;
    for (c, col) in cols.iter().enumerate() {
        let (mu, s) = (mean[c], inv[c]);
        chunk
            .chunks_exact_mut(nc)
            .zip(&col[k0..k0 + rows])
            .for_each(|(slot, v)| slot[c] = (v - mu) * s);
    }
}

#[cfg(target_arch = "x86_64")]
mod x86 {
    //! The AVX-512 interleave: eight channels' next eight samples are loaded as eight
    //! registers, centred and scaled, transposed in registers (24 shuffles) and stored as
    //! eight samples' runs of channels. Scalar stores, one per value with a stride of n_c,
    //! were a third of the data preparation.

    use crate::kernels::avx512_blocks::{NB, mask};
    use std::arch::x86_64::{
        __m512d, _mm512_add_pd, _mm512_fmadd_pd, _mm512_loadu_pd, _mm512_mask_storeu_pd,
        _mm512_maskz_loadu_pd, _mm512_mul_pd, _mm512_reduce_add_pd, _mm512_set1_pd,
        _mm512_setzero_pd, _mm512_sub_pd,
    };

    /// [`super::sum_and_sum_of_squares`] with four registers of eight partial sums each,
    /// so that the adds are bound by throughput, not latency; masked tail.
    #[target_feature(enable = "avx512f")]
    pub(super) unsafe fn sum_and_sum_of_squares(v: &[f64]) -> (f64, f64) {
        const U: usize = 4;
        let (mut s1, mut s2) = ([_mm512_setzero_pd(); U], [_mm512_setzero_pd(); U]);
        let p = v.as_ptr();
        let mut i = 0;
        while i + U * NB <= v.len() {
            for u in 0..U {
                // SAFETY: i + U·8 ≤ v.len().
                let x = unsafe { _mm512_loadu_pd(p.add(i + u * NB)) };
                s1[u] = _mm512_add_pd(s1[u], x);
                s2[u] = _mm512_fmadd_pd(x, x, s2[u]);
            }
            i += U * NB;
        }
        while i < v.len() {
            let m = mask(v.len() - i);
            // SAFETY: lanes at or past v.len() are masked off.
            let x = unsafe { _mm512_maskz_loadu_pd(m, p.add(i)) };
            s1[0] = _mm512_add_pd(s1[0], x);
            s2[0] = _mm512_fmadd_pd(x, x, s2[0]);
            i += NB;
        }
        let fold = |s: [__m512d; U]| {
            _mm512_reduce_add_pd(_mm512_add_pd(
                _mm512_add_pd(s[0], s[1]),
                _mm512_add_pd(s[2], s[3]),
            ))
        };
        (fold(s1), fold(s2))
    }

    /// `chunk[i·n_c + c] = (cols[c][k0 + i] − mean[c]) · inv[c]` for the `chunk.len() / n_c`
    /// samples and the `cols.len()` source channels.
    #[target_feature(enable = "avx512f")]
    pub(super) unsafe fn interleave(
        cols: &[&[f64]],
        mean: &[f64],
        inv: &[f64],
        k0: usize,
        nc: usize,
        chunk: &mut [f64],
    ) {
        let rows = chunk.len() / nc;
        let full = rows / NB * NB;
        for g0 in (0..cols.len()).step_by(NB) {
            let width = (cols.len() - g0).min(NB);
            let m = mask(width);
            let mu: [__m512d; NB] =
                std::array::from_fn(|c| _mm512_set1_pd(if c < width { mean[g0 + c] } else { 0.0 }));
            let s: [__m512d; NB] =
                std::array::from_fn(|c| _mm512_set1_pd(if c < width { inv[g0 + c] } else { 0.0 }));
            for i0 in (0..full).step_by(NB) {
                let r: [__m512d; NB] = std::array::from_fn(|c| {
                    if c < width {
                        // SAFETY: samples k0 + i0 .. k0 + i0 + 8 ≤ k0 + rows exist.
                        let v = unsafe { _mm512_loadu_pd(cols[g0 + c].as_ptr().add(k0 + i0)) };
                        _mm512_mul_pd(_mm512_sub_pd(v, mu[c]), s[c])
                    } else {
                        _mm512_setzero_pd()
                    }
                });
                let t = crate::kernels::avx512_blocks::transpose(r);
                for (i, row) in t.iter().enumerate() {
                    // SAFETY: sample i0 + i < rows; lanes past the group's width masked.
                    unsafe {
                        _mm512_mask_storeu_pd(chunk.as_mut_ptr().add((i0 + i) * nc + g0), m, *row)
                    };
                }
            }
            for i in full..rows {
                for c in 0..width {
                    chunk[i * nc + g0 + c] = (cols[g0 + c][k0 + i] - mean[g0 + c]) * inv[g0 + c];
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::{sum_and_sum_of_squares, sum_and_sum_of_squares_portable};

    /// The column statistics, AVX-512 kernel (where it runs) and portable loop, against
    /// plain sums, for lengths around the kernel's 32-value step and its masked tail.
    #[test]
    fn column_sums_equal_plain_sums() {
        for len in [0, 1, 7, 8, 9, 31, 32, 33, 63, 64, 65, 400] {
            let v = crate::kernels::test_values(len, len);
            let plain = (v.iter().sum::<f64>(), v.iter().map(|x| x * x).sum::<f64>());
            for (what, got) in [
                ("dispatched", sum_and_sum_of_squares(&v)),
                ("portable", sum_and_sum_of_squares_portable(&v)),
            ] {
                assert!(
                    (got.0 - plain.0).abs() <= 1e-13,
                    "{what} {len}: {got:?} vs {plain:?}"
                );
                assert!(
                    (got.1 - plain.1).abs() <= 1e-13 * (1.0 + plain.1),
                    "{what} {len}"
                );
            }
        }
    }
}
