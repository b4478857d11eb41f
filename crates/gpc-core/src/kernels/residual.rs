//! The refinement step's residual `rᵀ = θᵀ Xᵀ` and gradient `Xᵀ r` on the block-Hankel
//! regressor `Xᵀ` held as its samples (see [`super::gram`]).
//!
//! Window `k`'s extended regressor is the contiguous slice `z[k·n_c .. k·n_c + n_ext]`,
//! so the residual is one dot product of that slice per window and output, run with SIMD
//! loads along the slice, and the gradient a sum of those slices weighted by the residual.
//! With `n_ext` ≈ 100 and a few outputs both products are too thin for a general GEMM
//! kernel: faer's took about 10 µs for the residual at the report size (`3 × 99` by
//! `99 × 392` on the strided view) and 4.5 µs for the gradient. A block of windows shares
//! each load of the coefficients, and its accumulators stay in registers.
//!
//! Where the processor has AVX-512 both run kernels written with `std::arch` (module
//! `x86`): pulp, faer's SIMD layer, reaches AVX-512 only with its `x86-v4` feature, which
//! makes faer allocate in the controllers' `step`. Elsewhere the residual runs on pulp's
//! best level (AVX2 here: 5.3 µs, the AVX2 FMA throughput; AVX-512 2.7 µs) and the
//! gradient on faer's GEMM.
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
    assert_windows_inside(z, nc, n_ext, windows);
    #[cfg(target_arch = "x86_64")]
    if super::avx512() {
        // SAFETY: the processor has AVX-512F, and the bounds were asserted above.
        unsafe { x86::residual(z, nc, n_ext, theta, m, out) };
        return;
    }
    residual_portable(z, nc, n_ext, theta, m, out);
}

/// The last of `windows` regressor slices (`n_ext` samples from `k·n_c`) ends inside `z`:
/// the bound the kernels' unchecked loads rely on.
fn assert_windows_inside(z: &[f64], nc: usize, n_ext: usize, windows: usize) {
    assert!(windows == 0 || z.len() >= (windows - 1) * nc + n_ext);
}

/// [`residual`] with pulp's instruction sets (up to AVX2), where AVX-512 is absent.
fn residual_portable(z: &[f64], nc: usize, n_ext: usize, theta: &[f64], m: usize, out: &mut [f64]) {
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

/// `out[e + a·n_ext] = Σ_k z[k·n_c + e] · r[k·m + a]` (`e < n_ext`, `a < m`): the gradient
/// `Xᵀ r` of the refinement step for the `r.len() / m` windows, `out` overwritten.
///
/// `z` must hold at least `(windows − 1)·n_c + n_ext` samples.
pub(crate) fn gradient(z: &[f64], nc: usize, n_ext: usize, r: &[f64], m: usize, out: &mut [f64]) {
    let windows = r.len() / m;
    assert!(out.len() == n_ext * m && r.len() == windows * m);
    assert_windows_inside(z, nc, n_ext, windows);
    #[cfg(target_arch = "x86_64")]
    if super::avx512() {
        // SAFETY: the processor has AVX-512F, and the bounds were asserted above.
        unsafe { x86::gradient(z, nc, n_ext, r, m, out) };
        return;
    }
    gradient_portable(z, nc, n_ext, r, m, out);
}

/// [`gradient`] by faer's GEMM on the strided view, where AVX-512 is absent.
fn gradient_portable(z: &[f64], nc: usize, n_ext: usize, r: &[f64], m: usize, out: &mut [f64]) {
    let windows = r.len() / m;
    if windows == 0 {
        out.fill(0.0);
        return;
    }
    let p = (z.len() / nc).saturating_sub(windows);
    let xt = super::gram::xt_view(&z[..(windows + p) * nc], nc, p);
    faer::linalg::matmul::matmul(
        faer::MatMut::from_column_major_slice_mut(out, n_ext, m),
        faer::Accum::Replace,
        xt.subrows(0, n_ext),
        faer::MatRef::from_column_major_slice(r, m, windows).transpose(),
        1.0,
        faer::Par::Seq,
    );
}

#[cfg(target_arch = "x86_64")]
mod x86 {
    //! The AVX-512 residual and gradient: the same blocking as the portable residual, with
    //! 8-lane registers, masked tails and the horizontal sums of a block's windows done by
    //! one transposing add tree. pulp's AVX-512 level cannot be enabled (it makes faer
    //! allocate in the controllers' `step`), so these are written with `std::arch`.

    use crate::kernels::avx512_blocks::{NB, mask, sum_lanes};
    use std::arch::x86_64::{
        __m512d, _mm512_fmadd_pd, _mm512_mask_storeu_pd, _mm512_maskz_loadu_pd, _mm512_set1_pd,
        _mm512_setzero_pd, _mm512_storeu_pd,
    };

    /// Windows per residual block: 8 × 3 outputs = 24 accumulators, summed by three
    /// transposing add trees.
    const W: usize = 8;
    /// A block's accumulators rounded up to whole add trees of eight.
    const FLAT: usize = (W * A_MAX).div_ceil(NB) * NB;
    /// Outputs per pass (residual and gradient).
    const A_MAX: usize = 3;
    /// 8-entry chunks of the gradient per pass: 7 × 3 = 21 accumulators.
    const CHUNKS_MAX: usize = 7;

    #[target_feature(enable = "avx512f")]
    pub(super) unsafe fn residual(
        z: &[f64],
        nc: usize,
        n_ext: usize,
        theta: &[f64],
        m: usize,
        out: &mut [f64],
    ) {
        let mut a0 = 0;
        while a0 < m {
            let outputs = (m - a0).min(A_MAX);
            // SAFETY: the caller's bounds.
            unsafe {
                match outputs {
                    1 => residual_outputs::<1>(z, nc, n_ext, theta, m, out, a0),
                    2 => residual_outputs::<2>(z, nc, n_ext, theta, m, out, a0),
                    _ => residual_outputs::<3>(z, nc, n_ext, theta, m, out, a0),
                }
            }
            a0 += outputs;
        }
    }

    /// Outputs `a0..a0 + A` of the residual, `W` windows at a time.
    #[inline]
    #[target_feature(enable = "avx512f")]
    unsafe fn residual_outputs<const A: usize>(
        z: &[f64],
        nc: usize,
        n_ext: usize,
        theta: &[f64],
        m: usize,
        out: &mut [f64],
        a0: usize,
    ) {
        let windows = out.len() / m;
        let full = n_ext / NB;
        let mt = mask(n_ext - full * NB);
        // SAFETY: (pointer arithmetic) coefficient chunks end at or before (a0 + A)·n_ext
        // (the tail chunk masked); window w's row starts at (k + w)·n_c with k + w <
        // windows, and its chunks end at or before that plus n_ext (tail masked), which
        // the caller checked is inside `z`.
        let cols = unsafe { theta.as_ptr().add(a0 * n_ext) };
        let mut k = 0;
        while k < windows {
            let live = (windows - k).min(W);
            // A short last block repeats its last window; the repeats are not stored.
            let rows: [*const f64; W] =
                // SAFETY: row starts (k + w)·n_c with k + w < windows, inside `z` (checked by the caller).
                std::array::from_fn(|w| unsafe { z.as_ptr().add((k + w.min(live - 1)) * nc) });
            let mut acc = [[_mm512_setzero_pd(); A]; W];
            for j in 0..full {
                // SAFETY: coefficient chunk j < n_ext / 8 of output a0 + a < m, inside `theta`.
                let t: [__m512d; A] = std::array::from_fn(|a| unsafe {
                    _mm512_maskz_loadu_pd(0xff, cols.add(a * n_ext + j * NB))
                });
                for w in 0..W {
                    // SAFETY: chunk j < n_ext / 8 of a window's regressor, inside `z`.
                    let x = unsafe { _mm512_maskz_loadu_pd(0xff, rows[w].add(j * NB)) };
                    for a in 0..A {
                        acc[w][a] = _mm512_fmadd_pd(x, t[a], acc[w][a]);
                    }
                }
            }
            if mt != 0 {
                // SAFETY: the coefficients' tail chunk, lanes past n_ext masked by `mt`.
                let t: [__m512d; A] = std::array::from_fn(|a| unsafe {
                    _mm512_maskz_loadu_pd(mt, cols.add(a * n_ext + full * NB))
                });
                for w in 0..W {
                    // SAFETY: the regressor's tail chunk, lanes past n_ext masked by `mt`.
                    let x = unsafe { _mm512_maskz_loadu_pd(mt, rows[w].add(full * NB)) };
                    for a in 0..A {
                        acc[w][a] = _mm512_fmadd_pd(x, t[a], acc[w][a]);
                    }
                }
            }
            let mut flat = [_mm512_setzero_pd(); FLAT];
            for w in 0..W {
                for a in 0..A {
                    flat[w * A + a] = acc[w][a];
                }
            }
            if A == m && live == W && (W * A).is_multiple_of(NB) {
                // All outputs of a whole block: the sums in `flat` order are the block's
                // stretch of the window-major residual, stored straight from the trees.
                for h in 0..W * A / NB {
                    let v = sum_lanes(std::array::from_fn(|i| flat[h * NB + i]));
                    // SAFETY: entries k·m + 8h .. + 8 lie inside the block's W·m.
                    unsafe { _mm512_storeu_pd(out.as_mut_ptr().add(k * m + h * NB), v) };
                }
            } else {
                let mut sums = [0.0; FLAT];
                for h in 0..(W * A).div_ceil(NB) {
                    let v = sum_lanes(std::array::from_fn(|i| flat[h * NB + i]));
                    // SAFETY: `sums` holds FLAT ≥ 8·⌈W·A / 8⌉ entries, so chunk h fits.
                    unsafe { _mm512_storeu_pd(sums.as_mut_ptr().add(h * NB), v) };
                }
                for w in 0..live {
                    out[(k + w) * m + a0..(k + w) * m + a0 + A]
                        .copy_from_slice(&sums[w * A..w * A + A]);
                }
            }
            k += W;
        }
    }

    #[target_feature(enable = "avx512f")]
    pub(super) unsafe fn gradient(
        z: &[f64],
        nc: usize,
        n_ext: usize,
        r: &[f64],
        m: usize,
        out: &mut [f64],
    ) {
        let chunks = n_ext.div_ceil(NB);
        let mut a0 = 0;
        while a0 < m {
            let outputs = (m - a0).min(A_MAX);
            // Chunks split evenly over as few passes as the registers allow (13 as 7, 6):
            // each pass reloads the residual's broadcasts.
            let passes = chunks.div_ceil(CHUNKS_MAX);
            let mut c0 = 0;
            for pass in 0..passes {
                let take = (chunks - c0).div_ceil(passes - pass);
                // SAFETY: the caller's bounds.
                unsafe {
                    macro_rules! pass {
                        ($($e:literal),*) => {
                            match (outputs, take) {
                                $( (1, $e) => gradient_pass::<1, $e>(z, nc, n_ext, r, m, out, a0, c0),
                                   (2, $e) => gradient_pass::<2, $e>(z, nc, n_ext, r, m, out, a0, c0), )*
                                $( (_, $e) => gradient_pass::<3, $e>(z, nc, n_ext, r, m, out, a0, c0), )*
                                _ => unreachable!("at most {CHUNKS_MAX} chunks per pass"),
                            }
                        };
                    }
                    pass!(1, 2, 3, 4, 5, 6, 7);
                }
                c0 += take;
            }
            a0 += outputs;
        }
    }

    /// Gradient entries `8·c0 .. 8·(c0 + E)` (masked to `n_ext`) of outputs `a0..a0 + A`:
    /// the `E·A` accumulators stay in registers over all windows.
    #[inline]
    #[target_feature(enable = "avx512f")]
    #[allow(clippy::too_many_arguments)]
    unsafe fn gradient_pass<const A: usize, const E: usize>(
        z: &[f64],
        nc: usize,
        n_ext: usize,
        r: &[f64],
        m: usize,
        out: &mut [f64],
        a0: usize,
        c0: usize,
    ) {
        let windows = r.len() / m;
        let masks: [_; E] = std::array::from_fn(|e| mask(n_ext.saturating_sub((c0 + e) * NB)));
        let mut acc = [[_mm512_setzero_pd(); A]; E];
        let (zp, rp) = (z.as_ptr(), r.as_ptr());
        for k in 0..windows {
            // SAFETY: entries k·m + a0 + a < windows·m = r.len() (a0 + A ≤ m).
            let rk: [__m512d; A] =
                std::array::from_fn(|a| _mm512_set1_pd(unsafe { *rp.add(k * m + a0 + a) }));
            for e in 0..E {
                // SAFETY: window k's entries below n_ext are inside `z` (caller's bound);
                // lanes at or past n_ext are masked off.
                let x = unsafe { _mm512_maskz_loadu_pd(masks[e], zp.add(k * nc + (c0 + e) * NB)) };
                for a in 0..A {
                    acc[e][a] = _mm512_fmadd_pd(x, rk[a], acc[e][a]);
                }
            }
        }
        for e in 0..E {
            for a in 0..A {
                // SAFETY: entries (c0 + e)·8 + lane < n_ext of column a0 + a, masked.
                unsafe {
                    _mm512_mask_storeu_pd(
                        out.as_mut_ptr().add((a0 + a) * n_ext + (c0 + e) * NB),
                        masks[e],
                        acc[e][a],
                    )
                };
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernels::gram::xt_view;
    use faer::linalg::matmul::matmul;
    use faer::{Accum, Mat, MatRef, Par};

    use crate::kernels::test_values as values;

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
                    let mut r_portable = vec![f64::NAN; windows * m];
                    residual_portable(&z, nc, n_ext, &theta, m, &mut r_portable);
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
                    // Sums of n_ext products of values below 0.5 in size: a few ulps each.
                    for r in [&r, &r_portable] {
                        let r_mat = MatRef::from_column_major_slice(r, m, windows);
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

    /// The gradient `Xᵀ r` against an explicit sum over the strided view, for every block
    /// shape: `n_ext` from 1 to 60 (one to eight 8-row chunks, with and without a tail),
    /// one to seven outputs, and window counts from 0.
    #[test]
    fn gradient_equals_the_explicit_sum_on_the_hankel_view() {
        for (nc, p) in [
            (1, 0),
            (2, 1),
            (3, 2),
            (5, 3),
            (11, 8),
            (7, 4),
            (4, 14),
            (6, 9),
        ] {
            let n_ext = nc * (p + 1);
            for m in 1..=7 {
                for windows in [0, 1, 3, 8, 37] {
                    let z = values((windows + p) * nc, nc + 2 * m);
                    let r = values(windows * m, windows + 1);
                    let xt = xt_view(&z, nc, p);
                    let mut g = vec![f64::NAN; n_ext * m];
                    gradient(&z, nc, n_ext, &r, m, &mut g);
                    let mut g_portable = vec![f64::NAN; n_ext * m];
                    gradient_portable(&z, nc, n_ext, &r, m, &mut g_portable);
                    for (e, a) in (0..n_ext).flat_map(|e| (0..m).map(move |a| (e, a))) {
                        let exact: f64 = (0..windows).map(|k| xt[(e, k)] * r[k * m + a]).sum();
                        for (what, g) in [("avx512", &g), ("portable", &g_portable)] {
                            let v = g[e + a * n_ext];
                            assert!(
                                (v - exact).abs() <= 1e-15 * (windows as f64 + 1.0),
                                "{what} nc={nc} p={p} m={m} W={windows} e={e} a={a}: {v} vs {exact}"
                            );
                        }
                    }
                }
            }
        }
    }
}
