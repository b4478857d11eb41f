//! The Gram matrix `X Xᵀ` of the extended regressor, built from its block-Hankel structure.
//!
//! With the samples interleaved (`z`, sample-major), the extended regressor matrix of one
//! experiment, `Xᵀ` with one column `[z(k−p); …; z(k)]` per window `k`, is a strided view
//! of `z` itself (column stride `n_c`, overlapping columns): no copy of `V` is made.
//! Entry `((b₁,c₁),(b₂,c₂))` of the Gram matrix is `Σ_k z_{c₁}(k'+b₁) z_{c₂}(k'+b₂)`; it
//! only depends on the lag difference `b₁ − b₂` up to the samples at the two ends of the
//! window range. So one GEMM gives the newest block row (`n_c × n_ext`, all lag
//! differences), and every other entry follows from the entry one slot newer by adding
//! the sample that enters at the head and removing the one that leaves at the tail:
//! `O(n_c·n_ext·N)` flops instead of `O(n_ext²·N)`.

use faer::linalg::matmul::matmul;
use faer::reborrow::ReborrowMut;
use faer::{Accum, MatMut, MatRef, Par};

/// The `n_ext × N` extended regressor `Xᵀ` of one experiment as a view of its samples.
pub(crate) fn xt_view(z_segment: &[f64], nc: usize, p: usize) -> MatRef<'_, f64> {
    let len = z_segment.len() / nc;
    let windows = len - p;
    MatRef::from_column_major_slice_with_stride(z_segment, nc * (p + 1), windows, nc)
}

/// Writes one piece's Gram matrix into `gram` (`n_ext × n_ext` column-major) and adds its
/// window sums `Σ_k x(k)` to `sums`.
///
/// Only the entries on or below the block diagonal are written (block of the row ≥ block of
/// the column); the others keep whatever `gram` held. That is every entry the Gram path
/// reads: in its regressor order (ascending extended index) the lower triangle of the
/// regressor Gram, all that the Cholesky factorisation reads, comes from this part, and so
/// do the targets' cross products, the newest block's rows. Filling the rest by symmetry
/// cost a strided pass of ~4 µs at the report size.
pub(crate) fn accumulate(
    z_segment: &[f64],
    nc: usize,
    p: usize,
    gram: &mut [f64],
    sums: &mut [f64],
) {
    super::multiversioned(Accumulate {
        z_segment,
        nc,
        p,
        gram,
        sums,
    });
}

/// [`accumulate`]'s arguments: its body is plain Rust, compiled a second time for
/// AVX-512, where its loops vectorise 8 wide.
struct Accumulate<'a> {
    z_segment: &'a [f64],
    nc: usize,
    p: usize,
    gram: &'a mut [f64],
    sums: &'a mut [f64],
}

impl super::Multiversioned for Accumulate<'_> {
    type Output = ();
    #[inline(always)]
    fn run(self) {
        accumulate_body(self.z_segment, self.nc, self.p, self.gram, self.sums);
    }
}

#[inline(always)]
fn accumulate_body(z_segment: &[f64], nc: usize, p: usize, gram: &mut [f64], sums: &mut [f64]) {
    let n_ext = nc * (p + 1);
    let len = z_segment.len() / nc;
    let windows = len - p;
    // Newest block column, straight into the Gram's last n_c columns:
    // G[(b2, c2), (p, c1)] = Σ_k z_c2(k'+b2) z_c1(k'+p).
    let last = p * nc;
    newest_block_column(
        z_segment,
        nc,
        p,
        MatMut::from_column_major_slice_mut(&mut gram[last * n_ext..], n_ext, nc),
    );
    // The kernel computes (c₁, c₂) and (c₂, c₁) of the newest diagonal block separately;
    // make it exactly symmetric so the Gram matrix is. (Its columns are complete; the
    // entries above the block diagonal they hold are never read.)
    for c2 in 0..nc {
        for c1 in 0..c2 {
            let (a, b) = (
                (last + c1) * n_ext + last + c2,
                (last + c2) * n_ext + last + c1,
            );
            let v = 0.5 * (gram[a] + gram[b]);
            gram[a] = v;
            gram[b] = v;
        }
    }
    // The newest block row of the older columns, G[(p, c), j] = G[j, (p, c)]: the kernel's
    // columns transposed, so that every column below is contiguous down to its end.
    newest_row_from_columns(gram, n_ext, nc);
    let z = |k: usize, c: usize| z_segment[k * nc + c];
    // Entry i < p·n_c of the extended regressor of the first window is z[i], and of the
    // window after the last one z[W·n_c + i]: the samples entering and leaving.
    let head = &z_segment[..last];
    let tail = &z_segment[windows * nc..windows * nc + last];
    // Column by column from the newest: every entry on or below the block diagonal above
    // the newest block row follows from the entry one slot newer,
    // G[i, j] = G[i + n_c, j + n_c] + z_i z_j − t_i t_j (the sample entering at the head
    // minus the one leaving at the tail), a contiguous loop over the column.
    for j in (0..last).rev() {
        let (left, right) = gram.split_at_mut((j + 1) * n_ext);
        let col = &mut left[j * n_ext..];
        let lo = (j / nc) * nc;
        let newer = &right[(nc - 1) * n_ext..nc * n_ext];
        let (hj, tj) = (head[j], tail[j]);
        for (((g, &src), &h), &t) in col[lo..last]
            .iter_mut()
            .zip(&newer[lo + nc..])
            .zip(&head[lo..])
            .zip(&tail[lo..])
        {
            *g = src + (h * hj - t * tj);
        }
    }
    // Window sums Σ_{k'} z_c(k'+b) from one running sum per channel, seeded by a single
    // row-major pass (a pass per channel would stream the whole buffer n_c times).
    let s = super::sums::interleaved_sums(&z_segment[p * nc..], nc, super::sums::Summand::Value);
    for (c, mut s) in s.into_iter().enumerate() {
        for b in (0..=p).rev() {
            sums[b * nc + c] += s;
            if b > 0 {
                s += z(b - 1, c) - z(windows + b - 1, c);
            }
        }
    }
}

/// `G[(p, c), j] = G[j, (p, c)]` for every older column `j < p·n_c`: the newest block row
/// from the newest block columns (`gram` is `n_ext × n_ext` column-major).
///
/// Where the processor has AVX-512, by 8 × 8 register transposes: one value at a time,
/// with strided loads, took ~0.7 µs at the report size.
fn newest_row_from_columns(gram: &mut [f64], n_ext: usize, nc: usize) {
    assert!(gram.len() >= n_ext * n_ext && nc <= n_ext);
    #[cfg(target_arch = "x86_64")]
    if super::avx512() {
        // SAFETY: AVX-512F is present; the Gram is n_ext × n_ext (checked above).
        unsafe { x86::newest_row_from_columns(gram.as_mut_ptr(), n_ext, nc) };
        return;
    }
    newest_row_from_columns_portable(gram, n_ext, nc);
}

fn newest_row_from_columns_portable(gram: &mut [f64], n_ext: usize, nc: usize) {
    let last = n_ext - nc;
    for j in 0..last {
        for c in 0..nc {
            gram[j * n_ext + last + c] = gram[(last + c) * n_ext + j];
        }
    }
}

/// `base[(e, c₁)] = Σ_k z[k·n_c + e] · z[k·n_c + p·n_c + c₁]` over the segment's windows:
/// the newest block column of the Gram matrix (`n_ext × n_c`), every lag difference of
/// every channel pair.
///
/// Where the processor has AVX-512 a kernel of our own runs it straight on the samples:
/// each window's regressor (a contiguous slice) times its newest sample, accumulated in
/// registers. faer's GEMM (used elsewhere) first packs the strided view, which was about
/// a fifth of its time at the report size.
pub(crate) fn newest_block_column(
    z_segment: &[f64],
    nc: usize,
    p: usize,
    mut base: MatMut<'_, f64>,
) {
    let n_ext = nc * (p + 1);
    let windows = z_segment.len() / nc - p;
    assert!(base.nrows() == n_ext && base.ncols() == nc && base.row_stride() == 1);
    #[cfg(target_arch = "x86_64")]
    if super::avx512() {
        let ld = base.col_stride() as usize;
        let out = base.rb_mut().as_ptr_mut();
        // SAFETY: AVX-512F is present; `out` is an n_ext × n_c column-major matrix with
        // column stride `ld` (checked above), and the segment holds windows + p samples.
        unsafe { x86::newest_block_column(z_segment, nc, n_ext, windows, out, ld) };
        return;
    }
    newest_block_column_portable(z_segment, nc, p, base);
}

/// [`newest_block_column`] by faer's GEMM on the strided view.
fn newest_block_column_portable(z_segment: &[f64], nc: usize, p: usize, base: MatMut<'_, f64>) {
    let xt = xt_view(z_segment, nc, p);
    // This orientation (tall result) suits faer's microkernels better than the wide row.
    matmul(
        base,
        Accum::Replace,
        xt,
        xt.subrows(p * nc, nc).transpose(),
        1.0,
        Par::Seq,
    );
}

#[cfg(target_arch = "x86_64")]
mod x86 {
    //! The AVX-512 kernel of [`super::newest_block_column`].

    use crate::kernels::avx512_blocks::{NB, mask, transpose};
    use std::arch::x86_64::{
        __m512d, _mm512_fmadd_pd, _mm512_mask_storeu_pd, _mm512_maskz_loadu_pd, _mm512_set1_pd,
        _mm512_setzero_pd,
    };

    /// [`super::newest_row_from_columns`]: eight rows of up to eight newest columns are
    /// loaded as registers, transposed and stored as the eight older columns' newest rows.
    #[target_feature(enable = "avx512f")]
    pub(super) unsafe fn newest_row_from_columns(g: *mut f64, n_ext: usize, nc: usize) {
        let last = n_ext - nc;
        for c0 in (0..nc).step_by(NB) {
            let width = (nc - c0).min(NB);
            for j0 in (0..last).step_by(NB) {
                let rows = (last - j0).min(NB);
                let r: [__m512d; NB] = std::array::from_fn(|c| {
                    if c < width {
                        // SAFETY: rows j0 .. j0 + rows < last of column last + c0 + c < n_ext,
                        // the rest masked.
                        unsafe {
                            _mm512_maskz_loadu_pd(mask(rows), g.add((last + c0 + c) * n_ext + j0))
                        }
                    } else {
                        _mm512_setzero_pd()
                    }
                });
                let t = transpose(r);
                for (i, row) in t.iter().enumerate().take(rows) {
                    // SAFETY: rows last + c0 .. last + c0 + width ≤ n_ext of column
                    // j0 + i < last; disjoint from the rows read above.
                    unsafe {
                        _mm512_mask_storeu_pd(
                            g.add((j0 + i) * n_ext + last + c0),
                            mask(width),
                            *row,
                        )
                    };
                }
            }
        }
    }

    /// 8-row chunks and columns per pass, at most: 4 × 6 = 24 accumulators, 10 loads per
    /// 24 FMAs.
    const CHUNKS: usize = 4;
    const COLS: usize = 6;

    #[target_feature(enable = "avx512f")]
    pub(super) unsafe fn newest_block_column(
        z: &[f64],
        nc: usize,
        n_ext: usize,
        windows: usize,
        out: *mut f64,
        ld: usize,
    ) {
        let last = n_ext - nc;
        let chunks = n_ext.div_ceil(NB);
        let mut c0 = 0;
        while c0 < nc {
            let cols = (nc - c0).min(COLS);
            // Chunks split evenly over the passes (13 as 4, 3, 3, 3, not 4, 4, 4, 1).
            let passes = chunks.div_ceil(CHUNKS);
            let mut r0 = 0;
            for pass in 0..passes {
                let rows = (chunks - r0).div_ceil(passes - pass);
                // SAFETY: the caller's bounds.
                unsafe {
                    macro_rules! pass {
                        ($($c:literal),*) => {
                            match (rows, cols) {
                                $( (1, $c) => tile::<1, $c>(z, nc, n_ext, windows, last, out, ld, r0, c0),
                                   (2, $c) => tile::<2, $c>(z, nc, n_ext, windows, last, out, ld, r0, c0),
                                   (3, $c) => tile::<3, $c>(z, nc, n_ext, windows, last, out, ld, r0, c0), )*
                                $( (_, $c) => tile::<4, $c>(z, nc, n_ext, windows, last, out, ld, r0, c0), )*
                                _ => unreachable!("at most {COLS} columns per pass"),
                            }
                        };
                    }
                    pass!(1, 2, 3, 4, 5, 6);
                }
                r0 += rows;
            }
            c0 += cols;
        }
    }

    /// Rows `8·r0 .. 8·(r0 + R)` (masked to `n_ext`) of columns `c0 .. c0 + C`.
    #[inline]
    #[target_feature(enable = "avx512f")]
    #[allow(clippy::too_many_arguments)]
    unsafe fn tile<const R: usize, const C: usize>(
        z: &[f64],
        nc: usize,
        n_ext: usize,
        windows: usize,
        last: usize,
        out: *mut f64,
        ld: usize,
        r0: usize,
        c0: usize,
    ) {
        let masks: [_; R] = std::array::from_fn(|r| mask(n_ext.saturating_sub((r0 + r) * NB)));
        let mut acc = [[_mm512_setzero_pd(); C]; R];
        let zp = z.as_ptr();
        for k in 0..windows {
            // SAFETY: window k's regressor z[k·n_c .. k·n_c + n_ext] is inside the segment
            // (windows + p samples of n_c); lanes at or past n_ext are masked off.
            let row = unsafe { zp.add(k * nc) };
            // SAFETY: the regressor's chunks r0 + r of window k: inside the segment, lanes past n_ext masked.
            let x: [_; R] = std::array::from_fn(|r| unsafe {
                _mm512_maskz_loadu_pd(masks[r], row.add((r0 + r) * NB))
            });
            for c in 0..C {
                // SAFETY: entry last + c0 + c < n_ext of window k's regressor, inside the segment.
                let y = _mm512_set1_pd(unsafe { *row.add(last + c0 + c) });
                for r in 0..R {
                    acc[r][c] = _mm512_fmadd_pd(x[r], y, acc[r][c]);
                }
            }
        }
        for r in 0..R {
            for c in 0..C {
                // SAFETY: rows below n_ext of column c0 + c < n_c, masked.
                unsafe {
                    _mm512_mask_storeu_pd(
                        out.add((c0 + c) * ld + (r0 + r) * NB),
                        masks[r],
                        acc[r][c],
                    )
                };
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::Mat;

    /// The recurrence against the explicit `X Xᵀ` of the strided view, on every entry it
    /// writes, and the window sums against direct sums.
    #[test]
    fn recurrence_equals_the_explicit_gram_on_and_below_the_block_diagonal() {
        for (nc, p, len) in [(1, 1, 5), (3, 2, 40), (12, 8, 400), (5, 4, 33)] {
            let z: Vec<f64> = (0..nc * len)
                .map(|i| ((i * 7919 + 13) % 1009) as f64 / 1009.0 - 0.5)
                .collect();
            let n_ext = nc * (p + 1);
            let mut gram = vec![f64::NAN; n_ext * n_ext];
            let mut sums = vec![0.0; n_ext];
            accumulate(&z, nc, p, &mut gram, &mut sums);
            let xt = xt_view(&z, nc, p);
            let explicit = xt * xt.transpose();
            for j in 0..n_ext {
                for i in 0..n_ext {
                    let g = gram[j * n_ext + i];
                    if i / nc >= j / nc || j / nc == p {
                        let e = explicit[(i, j)];
                        assert!(
                            (g - e).abs() <= 1e-12 * (1.0 + e.abs()),
                            "nc {nc} p {p}: G[{i},{j}] = {g} vs {e}"
                        );
                    } else {
                        assert!(
                            g.is_nan(),
                            "G[{i},{j}] above the block diagonal was written"
                        );
                    }
                }
                let direct: f64 = xt.row(j).iter().sum();
                assert!((sums[j] - direct).abs() <= 1e-12 * (1.0 + direct.abs()));
            }
            // The diagonal blocks are exactly symmetric.
            for j in 0..n_ext {
                for i in (j / nc) * nc..(j / nc + 1) * nc {
                    assert_eq!(gram[j * n_ext + i].to_bits(), gram[i * n_ext + j].to_bits());
                }
            }
        }
    }

    /// The newest block row from the columns: the AVX-512 transposes (where they run)
    /// copy exactly what the portable loop does, for channel counts below, at and above
    /// one register and older parts with and without a partial chunk.
    #[test]
    fn newest_row_copies_equal() {
        for (nc, p) in [(1, 1), (3, 2), (8, 1), (11, 8), (13, 3)] {
            let n_ext = nc * (p + 1);
            let g: Vec<f64> = (0..n_ext * n_ext).map(|i| i as f64 * 0.5 - 3.0).collect();
            let (mut fast, mut portable) = (g.clone(), g.clone());
            newest_row_from_columns(&mut fast, n_ext, nc);
            newest_row_from_columns_portable(&mut portable, n_ext, nc);
            assert_eq!(fast, portable, "nc {nc} p {p}");
            let last = p * nc;
            assert_eq!(portable[last + nc - 1], g[(n_ext - 1) * n_ext]);
        }
    }

    /// The newest block column, AVX-512 kernel (where it runs) and faer's GEMM, against
    /// explicit sums, for channel counts that need one to three column passes and
    /// extended lengths with and without a tail chunk.
    #[test]
    fn newest_block_column_equals_explicit_sums() {
        for (nc, p, len) in [
            (1, 0, 3),
            (2, 1, 9),
            (6, 2, 30),
            (7, 3, 50),
            (11, 8, 400),
            (13, 4, 61),
        ] {
            let z: Vec<f64> = (0..nc * len)
                .map(|i| ((i * 4099 + 7) % 997) as f64 / 997.0 - 0.5)
                .collect();
            let n_ext = nc * (p + 1);
            let windows = len - p;
            let mut fast = Mat::<f64>::zeros(n_ext, nc);
            let mut portable = Mat::<f64>::zeros(n_ext, nc);
            newest_block_column(&z, nc, p, fast.as_mut());
            newest_block_column_portable(&z, nc, p, portable.as_mut());
            for c1 in 0..nc {
                for e in 0..n_ext {
                    let exact: f64 = (0..windows)
                        .map(|k| z[k * nc + e] * z[k * nc + p * nc + c1])
                        .sum();
                    for (what, got) in [("fast", fast[(e, c1)]), ("portable", portable[(e, c1)])] {
                        assert!(
                            (got - exact).abs() <= 1e-14 * windows as f64,
                            "{what} nc {nc} p {p}: [{e},{c1}] {got} vs {exact}"
                        );
                    }
                }
            }
        }
    }
}
