//! The two thin products of the refinement step, `rᵀ = θᵀ Xᵀ` and `g = Xᵀ r`, on the
//! block-Hankel regressor `Xᵀ` held as its samples (see [`super::gram`]).
//!
//! Window `k`'s extended regressor is the contiguous slice `z[k·n_c .. k·n_c + n_ext]`,
//! so both products run along that slice with SIMD loads: the residual is a dot product
//! per window and output, the gradient an update of every coefficient per window. With
//! `n_ext` ≈ 100 and only a few outputs these are too thin for a general GEMM kernel
//! (faer's took about 10 µs and 4.5 µs at the report size, these 6 µs and 4 µs); the
//! loops keep a block of windows' or of coefficients' accumulators in registers. `pulp`
//! (faer's own SIMD layer) picks the instruction set (AVX2 and FMA where present) at run
//! time, as faer does.
//!
//! Layouts: `theta` and the gradient are `n_ext × m` column-major (`[e + a·n_ext]`); the
//! residual is window-major (`[k·m + a]`, the column-major `m × windows` matrix).

use pulp::{Arch, Simd, WithSimd};

/// Windows per residual block: each output's dot products for these windows share the
/// coefficient loads.
const WINDOW_BLOCK: usize = 4;
/// SIMD vectors per gradient block: each window's sample loads serve every output.
const VECTOR_BLOCK: usize = 4;
/// Outputs handled together.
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
    run(Which::Residual, z, nc, n_ext, theta, m, out, windows);
}

/// `out[e + a·n_ext] = Σ_k z[k·n_c + e] · r[k·m + a]` over the `r.len() / m` windows;
/// `out` (`n_ext × m`) is overwritten.
pub(crate) fn gradient(z: &[f64], nc: usize, n_ext: usize, r: &[f64], m: usize, out: &mut [f64]) {
    let windows = r.len() / m;
    assert!(out.len() == n_ext * m && r.len() == windows * m);
    run(Which::Gradient, z, nc, n_ext, r, m, out, windows);
}

#[allow(clippy::too_many_arguments)]
fn run(
    which: Which,
    z: &[f64],
    nc: usize,
    n_ext: usize,
    input: &[f64],
    m: usize,
    out: &mut [f64],
    windows: usize,
) {
    assert!(windows == 0 || z.len() >= (windows - 1) * nc + n_ext);
    Arch::new().dispatch(Product {
        which,
        z,
        nc,
        n_ext,
        input,
        m,
        out,
    });
}

#[derive(Clone, Copy)]
enum Which {
    Residual,
    Gradient,
}

/// One product: `input` is θ for the residual and r for the gradient.
struct Product<'a> {
    which: Which,
    z: &'a [f64],
    nc: usize,
    n_ext: usize,
    input: &'a [f64],
    m: usize,
    out: &'a mut [f64],
}

impl WithSimd for Product<'_> {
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

impl Product<'_> {
    /// The product for outputs `a0..a0 + A`.
    #[inline(always)]
    fn outputs<S: Simd, const A: usize>(&mut self, simd: S, a0: usize) {
        let Product {
            which,
            z,
            nc,
            n_ext,
            input,
            m,
            ref mut out,
        } = *self;
        match which {
            Which::Residual => {
                let windows = out.len() / m;
                let cols = &input[a0 * n_ext..(a0 + A) * n_ext];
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
            Which::Gradient => {
                // Blocks of whole vectors, then one vector at a time, then the partial one.
                let lanes = S::F64_LANES;
                let mut e0 = 0;
                while e0 + VECTOR_BLOCK * lanes <= n_ext {
                    gradient_block::<S, VECTOR_BLOCK, A>(
                        simd, z, nc, n_ext, e0, false, input, m, a0, out,
                    );
                    e0 += VECTOR_BLOCK * lanes;
                }
                while e0 + lanes <= n_ext {
                    gradient_block::<S, 1, A>(simd, z, nc, n_ext, e0, false, input, m, a0, out);
                    e0 += lanes;
                }
                if e0 < n_ext {
                    gradient_block::<S, 1, A>(simd, z, nc, n_ext, e0, true, input, m, a0, out);
                }
            }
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

/// `out[e + a·n_ext] = Σ_k z[k·n_c + e] r[k·m + a]` for the `V` vectors of coefficients
/// from `e0` (the last one cut at `n_ext` when `partial`) and outputs `a0..a0 + A`.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn gradient_block<S: Simd, const V: usize, const A: usize>(
    simd: S,
    z: &[f64],
    nc: usize,
    n_ext: usize,
    e0: usize,
    partial: bool,
    r: &[f64],
    m: usize,
    a0: usize,
    out: &mut [f64],
) {
    let lanes = S::F64_LANES;
    let width = if partial { n_ext - e0 } else { V * lanes };
    let zero = simd.splat_f64s(0.0);
    let mut acc = [[zero; A]; V];
    for (k, rk) in r.chunks_exact(m).enumerate() {
        let row = &z[k * nc + e0..k * nc + e0 + width];
        let mut rs = [zero; A];
        for a in 0..A {
            rs[a] = simd.splat_f64s(rk[a0 + a]);
        }
        let rk = rs;
        if partial {
            let x = simd.partial_load_f64s(row);
            for a in 0..A {
                acc[0][a] = simd.mul_add_e_f64s(x, rk[a], acc[0][a]);
            }
        } else {
            let xs = &S::as_simd_f64s(row).0[..V];
            for v in 0..V {
                for a in 0..A {
                    acc[v][a] = simd.mul_add_e_f64s(xs[v], rk[a], acc[v][a]);
                }
            }
        }
    }
    for a in 0..A {
        let col = &mut out[(a0 + a) * n_ext + e0..(a0 + a) * n_ext + e0 + width];
        if partial {
            simd.partial_store_f64s(col, acc[0][a]);
        } else {
            for (v, dst) in S::as_mut_simd_f64s(col).0.iter_mut().enumerate() {
                *dst = acc[v][a];
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ident::gram::xt_view;
    use faer::linalg::matmul::matmul;
    use faer::{Accum, Mat, MatRef, Par};

    /// Deterministic values in [−0.5, 0.5) without a random number generator.
    fn values(len: usize, salt: usize) -> Vec<f64> {
        (0..len)
            .map(|i| (((i + 1) * 7919 + salt * 104_729) % 1000) as f64 / 1000.0 - 0.5)
            .collect()
    }

    /// Both products against faer's GEMM on the strided view of the same samples, over
    /// shapes that exercise every block and tail: `n_ext` below, at and between multiples
    /// of the SIMD width, one to seven outputs, and window counts around the block size.
    #[test]
    fn products_equal_gemm_on_the_hankel_view() {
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
                    let z = values(len * nc + usize::from(windows == 0) * n_ext, nc + m);
                    let theta = values(n_ext * m, windows);
                    let mut r = vec![f64::NAN; windows * m];
                    residual(&z, nc, n_ext, &theta, m, &mut r);
                    let mut g = vec![f64::NAN; n_ext * m];
                    gradient(&z, nc, n_ext, &r, m, &mut g);
                    if windows == 0 {
                        assert!(g.iter().all(|&v| v == 0.0));
                        continue;
                    }
                    let xt = xt_view(&z[..len * nc], nc, p);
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
                    let mut g_ref = Mat::<f64>::zeros(n_ext, m);
                    matmul(
                        g_ref.as_mut(),
                        Accum::Replace,
                        xt,
                        r_mat.transpose(),
                        1.0,
                        Par::Seq,
                    );
                    let g_mat = MatRef::from_column_major_slice(&g, n_ext, m);
                    // Sums of n_ext (or windows) products of values below 0.5: a few ulps.
                    let tol_r = 1e-15 * n_ext as f64;
                    let tol_g = 1e-15 * windows as f64 * (1.0 + r_ref.norm_max());
                    let (er, eg) = ((r_mat - &r_ref).norm_max(), (g_mat - &g_ref).norm_max());
                    assert!(
                        er <= tol_r,
                        "residual nc={nc} p={p} m={m} W={windows}: {er:e}"
                    );
                    assert!(
                        eg <= tol_g,
                        "gradient nc={nc} p={p} m={m} W={windows}: {eg:e}"
                    );
                }
            }
        }
    }
}
