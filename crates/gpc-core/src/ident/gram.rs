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

/// Adds one experiment's Gram matrix to `gram` (`n_ext × n_ext` column-major, both
/// triangles) and its
/// window sums `Σ_k x(k)` to `sums`. `base` is scratch of size `n_ext × n_c`.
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
    let z = |k: usize, c: usize| z_segment[k * nc + c];
    let row = |k: usize| &z_segment[k * nc..(k + 1) * nc];
    let g = gram;
    // For each lag difference Δ = b₁ − b₂ keep the whole n_c × n_c block E (column-major,
    // E[c₁ + c₂·n_c]) and slide it one slot older at a time with a rank-2 update: the
    // sample entering at the head minus the one leaving at the tail.
    let mut e = vec![0.0; nc * nc];
    for delta in 0..=p {
        for c2 in 0..nc {
            for c1 in 0..nc {
                e[c1 + c2 * nc] = base[((p - delta) * nc + c2, c1)];
            }
        }
        if delta == 0 {
            // The GEMM computes (c₁, c₂) and (c₂, c₁) separately; make the block exactly
            // symmetric so the Gram matrix is.
            for c2 in 0..nc {
                for c1 in 0..c2 {
                    let v = 0.5 * (e[c1 + c2 * nc] + e[c2 + c1 * nc]);
                    e[c1 + c2 * nc] = v;
                    e[c2 + c1 * nc] = v;
                }
            }
        }
        let (mut b1, mut b2) = (p, p - delta);
        loop {
            // Block (b₁, b₂) of the Gram matrix and its mirror (b₂, b₁) = Eᵀ.
            for c2 in 0..nc {
                let col = (b2 * nc + c2) * n_ext + b1 * nc;
                for (dst, v) in g[col..col + nc].iter_mut().zip(&e[c2 * nc..(c2 + 1) * nc]) {
                    *dst += v;
                }
            }
            if delta > 0 {
                for c1 in 0..nc {
                    let col = (b1 * nc + c1) * n_ext + b2 * nc;
                    for c2 in 0..nc {
                        g[col + c2] += e[c1 + c2 * nc];
                    }
                }
            }
            if b2 == 0 {
                break;
            }
            b1 -= 1;
            b2 -= 1;
            let (h1, h2) = (row(b1), row(b2));
            let (t1, t2) = (row(windows + b1), row(windows + b2));
            for c2 in 0..nc {
                let (hv, tv) = (h2[c2], t2[c2]);
                for (c1, ev) in e[c2 * nc..(c2 + 1) * nc].iter_mut().enumerate() {
                    *ev += h1[c1] * hv - t1[c1] * tv;
                }
            }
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
