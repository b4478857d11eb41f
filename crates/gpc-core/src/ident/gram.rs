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

/// Writes one piece's Gram matrix into `gram` (`n_ext × n_ext` column-major, both
/// triangles; every entry is overwritten) and adds its window sums `Σ_k x(k)` to `sums`.
/// `base` is scratch of size `n_ext × n_c`.
pub(crate) fn accumulate(
    z_segment: &[f64],
    nc: usize,
    p: usize,
    gram: &mut [f64],
    mut base: MatMut<'_, f64>,
    sums: &mut [f64],
) {
    let n_ext = nc * (p + 1);
    let len = z_segment.len() / nc;
    let windows = len - p;
    let xt = xt_view(z_segment, nc, p);
    // Newest block column: base[(b2, c2), c1] = Σ_k z_c2(k'+b2) z_c1(k'+p). This
    // orientation (tall result) suits faer's microkernels better than the wide block row.
    matmul(
        base.rb_mut(),
        Accum::Replace,
        xt,
        xt.subrows(p * nc, nc).transpose(),
        1.0,
        Par::Seq,
    );
    // The GEMM computes (c₁, c₂) and (c₂, c₁) of the newest diagonal block separately;
    // make it exactly symmetric so the Gram matrix is.
    let last = p * nc;
    for c2 in 0..nc {
        for c1 in 0..c2 {
            let v = 0.5 * (base[(last + c2, c1)] + base[(last + c1, c2)]);
            base[(last + c2, c1)] = v;
            base[(last + c1, c2)] = v;
        }
    }
    let z = |k: usize, c: usize| z_segment[k * nc + c];
    // Entry i < p·n_c of the extended regressor of the first window is z[i], and of the
    // window after the last one z[W·n_c + i]: the samples entering and leaving.
    let head = &z_segment[..last];
    let tail = &z_segment[windows * nc..windows * nc + last];
    // Column by column from the newest: the newest block row comes from `base` (by
    // symmetry), every other entry on or below the block diagonal from the entry one slot
    // newer, G[i, j] = G[i + n_c, j + n_c] + z_i z_j − t_i t_j (the sample entering at the
    // head minus the one leaving at the tail), a contiguous loop over the column.
    for j in (0..n_ext).rev() {
        let (left, right) = gram.split_at_mut((j + 1) * n_ext);
        let col = &mut left[j * n_ext..];
        for c1 in 0..nc {
            col[last + c1] = base[(j, c1)];
        }
        let lo = (j / nc) * nc;
        if lo < last {
            let newer = &right[(nc - 1) * n_ext..nc * n_ext];
            let (hj, tj) = (head[j], tail[j]);
            for (((g, &src), &hi), &ti) in col[lo..last]
                .iter_mut()
                .zip(&newer[lo + nc..])
                .zip(&head[lo..last])
                .zip(&tail[lo..last])
            {
                *g = src + (hi * hj - ti * tj);
            }
        }
    }
    // The blocks above the block diagonal by symmetry.
    for j in nc..n_ext {
        let lo = (j / nc) * nc;
        for i in 0..lo {
            gram[j * n_ext + i] = gram[i * n_ext + j];
        }
    }
    // Window sums Σ_{k'} z_c(k'+b) from one running sum per channel, seeded by a single
    // row-major pass (a pass per channel would stream the whole buffer n_c times).
    let mut s = vec![0.0; nc];
    for r in z_segment[p * nc..].chunks_exact(nc) {
        for (acc, v) in s.iter_mut().zip(r) {
            *acc += v;
        }
    }
    for (c, mut s) in s.into_iter().enumerate() {
        for b in (0..=p).rev() {
            sums[b * nc + c] += s;
            if b > 0 {
                s += z(b - 1, c) - z(windows + b - 1, c);
            }
        }
    }
}
