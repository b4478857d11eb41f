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
use faer::reborrow::{Reborrow, ReborrowMut};
use faer::{Accum, MatMut, MatRef, Par};

/// The `n_ext × N` extended regressor `Xᵀ` of one experiment as a view of its samples.
pub(crate) fn xt_view(z_segment: &[f64], nc: usize, p: usize) -> MatRef<'_, f64> {
    let len = z_segment.len() / nc;
    let windows = len - p;
    MatRef::from_column_major_slice_with_stride(z_segment, nc * (p + 1), windows, nc)
}

/// Adds one experiment's Gram matrix to `gram` (`n_ext × n_ext` column-major, both
/// triangles) and its
/// window sums `Σ_k x(k)` to `sums`. `base` is scratch of size `n_c × n_ext`.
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
    // Newest block row: base[c1, (b2, c2)] = Σ_k z_c1(k'+p) z_c2(k'+b2).
    matmul(
        base.rb_mut(),
        Accum::Replace,
        xt.subrows(p * nc, nc),
        xt.transpose(),
        1.0,
        Par::Seq,
    );
    let z = |k: usize, c: usize| z_segment[k * nc + c];
    let stride = n_ext;
    let g = gram;
    let base = base.rb();
    for delta in 0..=p {
        for c1 in 0..nc {
            let c2_end = if delta == 0 { c1 + 1 } else { nc };
            for c2 in 0..c2_end {
                let (mut b1, mut b2) = (p, p - delta);
                let mut value = base[(c1, b2 * nc + c2)];
                loop {
                    let (i, j) = (b1 * nc + c1, b2 * nc + c2);
                    g[i + j * stride] += value;
                    if i != j {
                        g[j + i * stride] += value;
                    }
                    if b2 == 0 {
                        break;
                    }
                    b1 -= 1;
                    b2 -= 1;
                    value += z(b1, c1) * z(b2, c2) - z(windows + b1, c1) * z(windows + b2, c2);
                }
            }
        }
    }
    // Window sums Σ_{k'} z_c(k'+b) from one running sum per channel.
    for c in 0..nc {
        let mut s: f64 = (0..windows).map(|k| z(k + p, c)).sum();
        for b in (0..=p).rev() {
            sums[b * nc + c] += s;
            if b > 0 {
                s += z(b - 1, c) - z(windows + b - 1, c);
            }
        }
    }
}
