//! The refinement step's residual `rᵀ = θᵀ Xᵀ` on the block-Hankel regressor `Xᵀ` held
//! as its samples (see [`super::gram`]).
//!
//! Window `k`'s extended regressor is the contiguous slice `z[k·n_c .. k·n_c + n_ext]`,
//! so the residual is one dot product of that slice per window and output, run with SIMD
//! loads along the slice. With `n_ext` ≈ 100 and a few outputs the product is too thin for
//! a general GEMM kernel: faer's took about 10 µs at the report size (`3 × 99` by
//! `99 × 392` on the strided view), this loop 6 µs, which is the AVX2 FMA throughput. A
//! block of windows shares each load of the coefficients, and its accumulators stay in
//! registers. `pulp` (faer's own SIMD layer) picks the instruction set at run time, as
//! faer does. (The gradient `Xᵀ r`, whose accumulators are the coefficients, is as fast
//! with faer's GEMM, which also uses AVX-512 where present.)
//!
//! Layouts: `theta` is `n_ext × m` column-major (`[e + a·n_ext]`); the residual is
//! window-major (`[k·m + a]`, the column-major `m × windows` matrix).

use pulp::{Arch, Simd, WithSimd};

/// Windows per block: each output's dot products for these windows share the coefficient
/// loads.
const WINDOW_BLOCK: usize = 4;
/// Outputs handled together (the block's accumulators are `WINDOW_BLOCK ×` this).
const OUTPUT_BLOCK: usize = 3;

/// `out[k·m + a] = Σ_e theta[e + a·n_ext] · z[k·n_c + e]` for the `out.len() / m` windows.
///
/// `z` must hold at least `(windows − 1)·n_c + n_ext` samples.
pub(crate) fn residual(
    z: &[f64],
    nc: usize,
    n_ext: usize,
    theta: &[f64],
    m: usize,
    out: &mut [f64],
) {
    let windows = out.len() / m;
    assert!(theta.len() == n_ext * m && out.len() == windows * m);
    assert!(windows == 0 || z.len() >= (windows - 1) * nc + n_ext);
    Arch::new().dispatch(Residual {
        z,
        nc,
        n_ext,
        theta,
        m,
        out,
    });
}

struct Residual<'a> {
    z: &'a [f64],
    nc: usize,
    n_ext: usize,
    theta: &'a [f64],
    m: usize,
    out: &'a mut [f64],
}

impl WithSimd for Residual<'_> {
    type Output = ();

    #[inline(always)]
    fn with_simd<S: Simd>(mut self, simd: S) {
        let mut a0 = 0;
        while a0 < self.m {
            let outputs = (self.m - a0).min(OUTPUT_BLOCK);
            match outputs {
                1 => self.outputs::<S, 1>(simd, a0),
                2 => self.outputs::<S, 2>(simd, a0),
                _ => self.outputs::<S, 3>(simd, a0),
            }
            a0 += outputs;
        }
    }
}

impl Residual<'_> {
    /// The residual of outputs `a0..a0 + A`.
    #[inline(always)]
    fn outputs<S: Simd, const A: usize>(&mut self, simd: S, a0: usize) {
        let (z, nc, n_ext, m) = (self.z, self.nc, self.n_ext, self.m);
        let out = &mut *self.out;
        let windows = out.len() / m;
        let cols = &self.theta[a0 * n_ext..(a0 + A) * n_ext];
        let mut k = 0;
        while k + WINDOW_BLOCK <= windows {
            let sums = residual_block::<S, WINDOW_BLOCK, A>(simd, z, nc, n_ext, k, cols);
            for (w, row) in sums.iter().enumerate() {
                out[(k + w) * m + a0..(k + w) * m + a0 + A].copy_from_slice(row);
            }
            k += WINDOW_BLOCK;
        }
        for k in k..windows {
            let sums = residual_block::<S, 1, A>(simd, z, nc, n_ext, k, cols);
            out[k * m + a0..k * m + a0 + A].copy_from_slice(&sums[0]);
        }
    }
}

/// Dot products of windows `k..k + W` with the `A` coefficient columns of `cols`
/// (`A·n_ext` values).
#[inline(always)]
fn residual_block<S: Simd, const W: usize, const A: usize>(
    simd: S,
    z: &[f64],
    nc: usize,
    n_ext: usize,
    k: usize,
    cols: &[f64],
) -> [[f64; A]; W] {
    let lanes = S::F64_LANES;
    let full = n_ext / lanes;
    // Plain loops, no closures: a closure is compiled without the dispatched target
    // features, so the SIMD operations inside it would not be inlined.
    let zero = simd.splat_f64s(0.0);
    let mut rows: [&[f64]; W] = [&[]; W];
    let mut row_vecs: [&[S::f64s]; W] = [&[]; W];
    for w in 0..W {
        rows[w] = &z[(k + w) * nc..(k + w) * nc + n_ext];
        row_vecs[w] = &S::as_simd_f64s(rows[w]).0[..full];
    }
    let mut col: [&[f64]; A] = [&[]; A];
    let mut col_vecs: [&[S::f64s]; A] = [&[]; A];
    for a in 0..A {
        col[a] = &cols[a * n_ext..(a + 1) * n_ext];
        col_vecs[a] = &S::as_simd_f64s(col[a]).0[..full];
    }
    let mut acc = [[zero; A]; W];
    let mut t = [zero; A];
    for j in 0..full {
        for a in 0..A {
            t[a] = col_vecs[a][j];
        }
        for w in 0..W {
            let x = row_vecs[w][j];
            for a in 0..A {
                acc[w][a] = simd.mul_add_e_f64s(x, t[a], acc[w][a]);
            }
        }
    }
    if full * lanes < n_ext {
        for a in 0..A {
            t[a] = simd.partial_load_f64s(&col[a][full * lanes..]);
        }
        for w in 0..W {
            let x = simd.partial_load_f64s(&rows[w][full * lanes..]);
            for a in 0..A {
                acc[w][a] = simd.mul_add_e_f64s(x, t[a], acc[w][a]);
            }
        }
    }
    // Horizontal sums by hand: pulp's AVX-512 reduction is not inlined.
    let mut sums = [[0.0; A]; W];
    for w in 0..W {
        for a in 0..A {
            let lanes: &[f64] = pulp::bytemuck::cast_slice(core::slice::from_ref(&acc[w][a]));
            sums[w][a] = lanes.iter().sum();
        }
    }
    sums
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ident::gram::xt_view;
    use faer::linalg::matmul::matmul;
    use faer::{Accum, Mat, MatRef, Par};

    use crate::linalg::test_values as values;

    /// The residual against faer's GEMM on the strided view of the same samples, over
    /// shapes that exercise every block and tail: `n_ext` below, at and between multiples
    /// of the SIMD width, one to seven outputs, and window counts around the block size.
    #[test]
    fn residual_equals_gemm_on_the_hankel_view() {
        for (nc, p) in [
            (1, 0),
            (1, 3),
            (2, 1),
            (3, 2),
            (5, 3),
            (11, 8),
            (7, 4),
            (4, 15),
        ] {
            let n_ext = nc * (p + 1);
            for m in 1..=7 {
                for windows in [0, 1, 3, 4, 5, 9, 37] {
                    let len = windows + p;
                    let z = values(len * nc, nc + m);
                    let theta = values(n_ext * m, windows);
                    let mut r = vec![f64::NAN; windows * m];
                    residual(&z, nc, n_ext, &theta, m, &mut r);
                    if windows == 0 {
                        continue;
                    }
                    let xt = xt_view(&z, nc, p);
                    let th = MatRef::from_column_major_slice(&theta, n_ext, m);
                    let mut r_ref = Mat::<f64>::zeros(m, windows);
                    matmul(
                        r_ref.as_mut(),
                        Accum::Replace,
                        th.transpose(),
                        xt,
                        1.0,
                        Par::Seq,
                    );
                    let r_mat = MatRef::from_column_major_slice(&r, m, windows);
                    // Sums of n_ext products of values below 0.5 in size: a few ulps each.
                    let err = (r_mat - &r_ref).norm_max();
                    assert!(
                        err <= 1e-15 * n_ext as f64,
                        "nc={nc} p={p} m={m} W={windows}: {err:e}"
                    );
                }
            }
        }
    }
}
