//! Small dense symmetric positive-definite systems: the Cholesky factor `A = L Lᵀ` and
//! solves with it, for the Gram fast path of identification (`n_V` ≈ 100).
//!
//! At that size faer's factorisation and triangular solves are bound by latency and call
//! overhead, not arithmetic: its Cholesky of the report-size Gram took 18 µs for 147 k
//! multiply-adds (about a fifth of the FMA peak), and each three-column solve 7–8 µs for
//! 28 k. faer's AVX-512 level cannot be switched on (pulp's `x86-v4` makes faer allocate in
//! the controllers' `step`), so where the processor has AVX-512 this module runs kernels of
//! its own, written with `std::arch` and chosen at run time; elsewhere it calls faer.
//!
//! Both kernels are the textbook blocked algorithms (Golub & Van Loan, *Matrix
//! Computations*, 4th ed., §4.2.9 and §3.1), with 8 × 8 blocks, one AVX-512 register per
//! 8-row chunk of a column:
//!
//! - the factorisation is left-looking: each block column takes the update from all the
//!   columns left of it, summed in registers three 8-row chunks at a time (24
//!   accumulators share each broadcast of the factor; one read and one write per entry: a
//!   right-looking version, which rewrites the trailing matrix after every panel, was
//!   30 % slower), its diagonal block is factored in registers (a lane broadcast gives each
//!   pivot) and the rows below it are solved while still in registers;
//! - the solves sweep `L y = b` forward by blocks (diagonal block, then a rank-8 update of
//!   the rows below) and `Lᵀ x = y` backward (dot products of `L`'s contiguous columns
//!   with the solved part, summed by one transposing add tree, then the diagonal block).
//!   The diagonal blocks, the latency-bound part, are solved with the block's 8 entries of
//!   the right-hand side in one register: each column costs one lane broadcast and one
//!   FMA on the critical path, the columns being pre-scaled by the reciprocal pivots.
//!
//! Measured in isolation at n = 96 (copy of the input excluded): factorisation 7.2 µs
//! against faer's 15.4 µs; both sweeps for three right-hand sides 2.8 µs against 5.9 µs.
//!
//! Layout: `n × n` column-major with leading dimension `n`; only the lower triangle is
//! read. The factor overwrites it; the strict upper triangle is left unspecified (nothing
//! reads it: zeroing it cost 0.6 µs a fit at the report size). Right-hand
//! sides are `n × k` column-major.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt::factor::{
    LltParams, cholesky_in_place, cholesky_in_place_scratch,
};
use faer::linalg::triangular_solve::{
    solve_lower_triangular_in_place, solve_upper_triangular_in_place,
};
use faer::reborrow::ReborrowMut;
use faer::{MatMut, MatRef, Par};

/// The matrix is not (numerically) positive definite: the pivot of this column was not a
/// positive finite number.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct NotPositiveDefinite {
    /// The column (0-based) whose pivot failed.
    pub column: usize,
}

/// Overwrites the lower triangle of `a` (`n × n` column-major) with the Cholesky factor of
/// `a + shift·I`; the strict upper triangle is left unspecified.
pub(crate) fn cholesky_in_place_shifted(
    a: &mut [f64],
    n: usize,
    shift: f64,
) -> Result<(), NotPositiveDefinite> {
    assert_eq!(a.len(), n * n, "cholesky: buffer is not n × n");
    for i in 0..n {
        a[i * n + i] += shift;
    }
    #[cfg(target_arch = "x86_64")]
    if crate::avx512::available() {
        // SAFETY: the processor has AVX-512F (checked at run time) and `a` is n × n.
        unsafe { x86::cholesky(a, n)? };
        return Ok(());
    }
    faer_cholesky(a, n)
}

/// Solves `L Lᵀ x = b` in place for the `k = b.len() / n` columns of `b` (`n × k`
/// column-major), `l` being a factor from [`cholesky_in_place_shifted`].
pub(crate) fn cholesky_solve_in_place(l: &[f64], n: usize, b: &mut [f64]) {
    assert_eq!(l.len(), n * n, "cholesky_solve: factor is not n × n");
    if n == 0 {
        return;
    }
    assert_eq!(
        b.len() % n,
        0,
        "cholesky_solve: right-hand side is not n × k"
    );
    #[cfg(target_arch = "x86_64")]
    if crate::avx512::available() {
        // SAFETY: AVX-512F is present (checked at run time); the shapes were checked above.
        unsafe {
            x86::solve_lower(l, n, b);
            x86::solve_lower_transpose(l, n, b);
        }
        return;
    }
    faer_solve(l, n, b);
}

/// faer's blocked Cholesky, with block sizes for `n` ≈ 100.
fn faer_cholesky(a: &mut [f64], n: usize) -> Result<(), NotPositiveDefinite> {
    let mut l = MatMut::from_column_major_slice_mut(a, n, n);
    // Smaller blocks than faer's defaults (64/128) factor the report-size Gram about 10 %
    // faster and change nothing for large n.
    let params = LltParams {
        recursion_threshold: 32,
        block_size: 32,
        ..faer::Auto::<f64>::auto()
    };
    let mut mem = MemBuffer::new(cholesky_in_place_scratch::<f64>(n, Par::Seq, params.into()));
    cholesky_in_place(
        l.rb_mut(),
        Default::default(),
        Par::Seq,
        MemStack::new(&mut mem),
        params.into(),
    )
    .map(|_| ())
    .map_err(|e| match e {
        faer::linalg::cholesky::llt::factor::LltError::NonPositivePivot { index } => {
            NotPositiveDefinite { column: index }
        }
    })
}

fn faer_solve(l: &[f64], n: usize, b: &mut [f64]) {
    let l = MatRef::from_column_major_slice(l, n, n);
    let k = b.len() / n;
    let mut rhs = MatMut::from_column_major_slice_mut(b, n, k);
    solve_lower_triangular_in_place(l, rhs.rb_mut(), Par::Seq);
    solve_upper_triangular_in_place(l.transpose(), rhs, Par::Seq);
}

#[cfg(target_arch = "x86_64")]
mod x86 {
    //! The AVX-512 kernels. Every function requires AVX-512F and `n × n` (`n × k`) buffers;
    //! the callers check both. Row chunks of 8 that run past `n` use masked loads and
    //! stores, which touch no memory in their masked-off lanes.

    use super::NotPositiveDefinite;
    use crate::avx512::{NB, lane, mask, sum_lanes};

    /// 8-row chunks updated together: 24 accumulators share each broadcast of the factor.
    const ROW_CHUNKS: usize = 3;
    use std::arch::x86_64::{
        __m512d, _mm512_cvtsd_f64, _mm512_fmadd_pd, _mm512_fnmadd_pd, _mm512_loadu_pd,
        _mm512_mask_blend_pd, _mm512_mask_storeu_pd, _mm512_maskz_div_pd, _mm512_maskz_loadu_pd,
        _mm512_mul_pd, _mm512_set1_pd, _mm512_setzero_pd, _mm512_sub_pd,
    };

    /// Left-looking blocked Cholesky of the lower triangle, in place: block column by
    /// block column, each first receives the rank-`k0` update from all the columns left of
    /// it, accumulated in registers over the whole sum (one read and one write of each
    /// entry), then its diagonal block is factored and the rows below it are solved with
    /// that block while still in registers.
    #[target_feature(enable = "avx512f")]
    pub(super) unsafe fn cholesky(a: &mut [f64], n: usize) -> Result<(), NotPositiveDefinite> {
        debug_assert_eq!(a.len(), n * n);
        let p = a.as_mut_ptr();
        let mut k0 = 0;
        while k0 < n {
            let kb = NB.min(n - k0);
            // SAFETY: k0 + kb ≤ n and `a` is n × n.
            unsafe {
                match kb {
                    8 => block_column::<8>(p, n, k0)?,
                    7 => block_column::<7>(p, n, k0)?,
                    6 => block_column::<6>(p, n, k0)?,
                    5 => block_column::<5>(p, n, k0)?,
                    4 => block_column::<4>(p, n, k0)?,
                    3 => block_column::<3>(p, n, k0)?,
                    2 => block_column::<2>(p, n, k0)?,
                    _ => block_column::<1>(p, n, k0)?,
                }
            }
            k0 += kb;
        }
        Ok(())
    }

    /// Columns `k0..k0 + Q` of the factor.
    #[inline]
    #[target_feature(enable = "avx512f")]
    unsafe fn block_column<const Q: usize>(
        p: *mut f64,
        n: usize,
        k0: usize,
    ) -> Result<(), NotPositiveDefinite> {
        // SAFETY (all pointer arithmetic below): every index is i + j·n with i, j < n;
        // vector accesses start at such an index and are masked to rows < n.
        let at = |i: usize, j: usize| unsafe { p.add(i + j * n) };
        // The diagonal block's rows and the two chunks below it in one pass (the entries
        // above the diagonal it also computes are never read).
        let first = (n - k0).div_ceil(NB).min(ROW_CHUNKS);
        let mut acc = unsafe { updated_rows::<Q>(p, n, k0, k0, first) };
        // The diagonal block, factored in registers column by column (right-looking): the
        // pivot comes from a lane broadcast, and each later column takes its update from
        // one FMA. Pivots are checked afterwards, in order: a failed one turns every later
        // pivot into NaN, so the first failure found is the true one.
        let mut pivots = [0.0; NB];
        let mut inv = [0.0; NB];
        let col = &mut acc[0];
        for c in 0..Q {
            let d = _mm512_cvtsd_f64(lane(col[c], c));
            pivots[c] = d;
            let s = d.sqrt();
            inv[c] = 1.0 / s;
            let scaled = _mm512_mul_pd(col[c], _mm512_set1_pd(inv[c]));
            col[c] = _mm512_mask_blend_pd(1 << c, scaled, _mm512_set1_pd(s));
            for c2 in c + 1..Q {
                col[c2] = _mm512_fnmadd_pd(col[c], lane(col[c], c2), col[c2]);
            }
        }
        if let Some(c) = pivots[..Q]
            .iter()
            .position(|d| !(*d > 0.0 && d.is_finite()))
        {
            return Err(NotPositiveDefinite { column: k0 + c });
        }
        for q in 0..Q {
            unsafe { _mm512_mask_storeu_pd(at(k0, k0 + q), mask(n - k0), col[q]) };
        }
        for r in 1..first {
            unsafe { solve_chunk(p, n, k0, k0 + r * NB, &mut acc[r], &inv) };
        }
        // The remaining rows below, three chunks at a time: update, then X ← X L₁₁⁻ᵀ in
        // registers.
        let mut i = k0 + first * NB;
        while i < n {
            let chunks = (n - i).div_ceil(NB).min(ROW_CHUNKS);
            acc = unsafe { updated_rows::<Q>(p, n, k0, i, chunks) };
            for r in 0..chunks {
                unsafe { solve_chunk(p, n, k0, i + r * NB, &mut acc[r], &inv) };
            }
            i += chunks * NB;
        }
        Ok(())
    }

    /// Rows `row..row + 8` (masked to `n`) of the panel: `X ← X L₁₁⁻ᵀ` on the updated
    /// rows in `x`, with `L₁₁` the factored diagonal block at `k0` and `inv` its reciprocal
    /// pivots; stored into the factor.
    #[inline]
    #[target_feature(enable = "avx512f")]
    unsafe fn solve_chunk<const Q: usize>(
        p: *mut f64,
        n: usize,
        k0: usize,
        row: usize,
        x: &mut [__m512d; Q],
        inv: &[f64; NB],
    ) {
        // SAFETY: as in `block_column`.
        let at = |i: usize, j: usize| unsafe { p.add(i + j * n) };
        let m = mask(n - row);
        for c in 0..Q {
            let mut v = x[c];
            for c2 in 0..c {
                let l = _mm512_set1_pd(unsafe { *at(k0 + c, k0 + c2) });
                v = _mm512_fnmadd_pd(x[c2], l, v);
            }
            v = _mm512_mul_pd(v, _mm512_set1_pd(inv[c]));
            x[c] = v;
            unsafe { _mm512_mask_storeu_pd(at(row, k0 + c), m, v) };
        }
    }

    /// [`updated`] for `chunks` (1 to [`ROW_CHUNKS`]) chunks from row `i`.
    #[inline]
    #[target_feature(enable = "avx512f")]
    unsafe fn updated_rows<const Q: usize>(
        p: *mut f64,
        n: usize,
        k0: usize,
        i: usize,
        chunks: usize,
    ) -> [[__m512d; Q]; ROW_CHUNKS] {
        // SAFETY: the caller's bounds, as for `updated`.
        unsafe {
            match chunks {
                3 => updated::<Q, 3>(p, n, k0, i),
                2 => updated::<Q, 2>(p, n, k0, i),
                _ => updated::<Q, 1>(p, n, k0, i),
            }
        }
    }

    /// Rows `i..i + 8·R` (masked to `n`) of columns `k0..k0 + Q` of `A − L Lᵀ`, with the
    /// sum over the `k0` factored columns to the left.
    #[inline]
    #[target_feature(enable = "avx512f")]
    unsafe fn updated<const Q: usize, const R: usize>(
        p: *mut f64,
        n: usize,
        k0: usize,
        i: usize,
    ) -> [[__m512d; Q]; ROW_CHUNKS] {
        // SAFETY: as in `block_column`; rows i + 8r ≥ n are fully masked off.
        let at = |i: usize, j: usize| unsafe { p.add(i + j * n) };
        let mut masks = [0; ROW_CHUNKS];
        for r in 0..R {
            masks[r] = mask(n.saturating_sub(i + r * NB));
        }
        let mut acc = [[_mm512_setzero_pd(); Q]; ROW_CHUNKS];
        for r in 0..R {
            for q in 0..Q {
                acc[r][q] = unsafe { _mm512_maskz_loadu_pd(masks[r], at(i + r * NB, k0 + q)) };
            }
        }
        for c in 0..k0 {
            let mut x = [_mm512_setzero_pd(); ROW_CHUNKS];
            for r in 0..R {
                x[r] = unsafe { _mm512_maskz_loadu_pd(masks[r], at(i + r * NB, c)) };
            }
            for q in 0..Q {
                let l = _mm512_set1_pd(unsafe { *at(k0 + q, c) });
                for r in 0..R {
                    acc[r][q] = _mm512_fnmadd_pd(x[r], l, acc[r][q]);
                }
            }
        }
        acc
    }

    /// `L y = b` in place, forward by 8 × 8 blocks.
    #[target_feature(enable = "avx512f")]
    pub(super) unsafe fn solve_lower(l: &[f64], n: usize, b: &mut [f64]) {
        let k = b.len() / n;
        let lp = l.as_ptr();
        let bp = b.as_mut_ptr();
        // SAFETY (all pointer arithmetic below): indices i + j·n with i < n and j < n
        // (factor) or j < k (right-hand sides); vector tails are masked.
        let lat = |i: usize, j: usize| unsafe { lp.add(i + j * n) };
        let bat = |i: usize, r: usize| unsafe { bp.add(i + r * n) };
        let mut k0 = 0;
        while k0 < n {
            let kb = NB.min(n - k0);
            let mb = mask(kb);
            // The diagonal block by columns, all 8 rows in one register: lane c is
            // final once the columns before it are subtracted, so the chain per column
            // is one lane broadcast and one FMA. The columns are pre-scaled by 1/L_cc,
            // and the solution is the final register times those reciprocals.
            let inv = unsafe { diagonal_reciprocals(lp, n, k0, kb) };
            let mut cols = [_mm512_setzero_pd(); NB];
            for c in 0..kb {
                let below = mb & !mask(c + 1);
                let col = unsafe { _mm512_maskz_loadu_pd(below, lat(k0, k0 + c)) };
                cols[c] = _mm512_mul_pd(col, lane(inv, c));
            }
            for r in 0..k {
                let mut v = unsafe { _mm512_maskz_loadu_pd(mb, bat(k0, r)) };
                for c in 0..kb {
                    v = _mm512_fnmadd_pd(cols[c], lane(v, c), v);
                }
                unsafe { _mm512_mask_storeu_pd(bat(k0, r), mb, _mm512_mul_pd(v, inv)) };
            }
            let s0 = k0 + kb;
            if s0 == n {
                break;
            }
            let mut i = s0;
            while i < n {
                let m = mask(n - i);
                let mut x = [_mm512_setzero_pd(); NB];
                for c in 0..NB {
                    x[c] = unsafe { _mm512_maskz_loadu_pd(m, lat(i, k0 + c)) };
                }
                for r in 0..k {
                    let mut acc = unsafe { _mm512_maskz_loadu_pd(m, bat(i, r)) };
                    for c in 0..NB {
                        let y = _mm512_set1_pd(unsafe { *bat(k0 + c, r) });
                        acc = _mm512_fnmadd_pd(x[c], y, acc);
                    }
                    unsafe { _mm512_mask_storeu_pd(bat(i, r), m, acc) };
                }
                i += NB;
            }
            k0 += NB;
        }
    }

    /// `Lᵀ x = y` in place, backward by 8 × 8 blocks: row `i` of `Lᵀ` is column `i` of
    /// `L`, contiguous, so the solved part enters by dot products.
    #[target_feature(enable = "avx512f")]
    pub(super) unsafe fn solve_lower_transpose(l: &[f64], n: usize, b: &mut [f64]) {
        let k = b.len() / n;
        let lp = l.as_ptr();
        let bp = b.as_mut_ptr();
        // SAFETY: as in `solve_lower`.
        let lat = |i: usize, j: usize| unsafe { lp.add(i + j * n) };
        let bat = |i: usize, r: usize| unsafe { bp.add(i + r * n) };
        let mut k0 = (n - 1) / NB * NB;
        loop {
            let kb = NB.min(n - k0);
            let mb = mask(kb);
            let s0 = k0 + kb;
            // The diagonal block of Lᵀ by columns from the last: column c of Lᵀ is row c
            // of L (strided, gathered once per block), pre-scaled as in `solve_lower`.
            let inv = unsafe { diagonal_reciprocals(lp, n, k0, kb) };
            let mut rows = [[0.0; NB]; NB];
            for c in 1..kb {
                for c2 in 0..c {
                    rows[c][c2] = unsafe { *lat(k0 + c, k0 + c2) };
                }
            }
            let mut cols = [_mm512_setzero_pd(); NB];
            for c in 1..kb {
                let row = unsafe { _mm512_maskz_loadu_pd(mask(c), rows[c].as_ptr()) };
                cols[c] = _mm512_mul_pd(row, lane(inv, c));
            }
            for r in 0..k {
                let mut v = unsafe { _mm512_maskz_loadu_pd(mb, bat(k0, r)) };
                if s0 < n {
                    let mut acc = [_mm512_setzero_pd(); NB];
                    let mut i = s0;
                    while i < n {
                        let m = mask(n - i);
                        let x = unsafe { _mm512_maskz_loadu_pd(m, bat(i, r)) };
                        for c in 0..kb {
                            let lv = unsafe { _mm512_maskz_loadu_pd(m, lat(i, k0 + c)) };
                            acc[c] = _mm512_fmadd_pd(lv, x, acc[c]);
                        }
                        i += NB;
                    }
                    v = _mm512_sub_pd(v, sum_lanes(acc));
                }
                for c in (1..kb).rev() {
                    v = _mm512_fnmadd_pd(cols[c], lane(v, c), v);
                }
                unsafe { _mm512_mask_storeu_pd(bat(k0, r), mb, _mm512_mul_pd(v, inv)) };
            }
            if k0 == 0 {
                break;
            }
            k0 -= NB;
        }
    }

    /// `1 / L_cc` for the diagonal block at `k0` (lanes ≥ `kb` are zero).
    #[inline]
    #[target_feature(enable = "avx512f")]
    unsafe fn diagonal_reciprocals(lp: *const f64, n: usize, k0: usize, kb: usize) -> __m512d {
        let mut d = [1.0; NB];
        for c in 0..kb {
            // SAFETY: k0 + c < n, so the diagonal entry is inside the n × n factor.
            d[c] = unsafe { *lp.add((k0 + c) * (n + 1)) };
        }
        let d = unsafe { _mm512_loadu_pd(d.as_ptr()) };
        _mm512_maskz_div_pd(mask(kb), _mm512_set1_pd(1.0), d)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::Mat;

    use crate::linalg::test_values as values;

    /// `B Bᵀ + n·I`, an SPD matrix with a condition number of order ten, column-major.
    fn spd(n: usize, salt: usize) -> Vec<f64> {
        let v = values(n * (n + 3), salt);
        let b = MatRef::from_column_major_slice(&v, n, n + 3);
        let mut a = b * b.transpose();
        for i in 0..n {
            a[(i, i)] += n as f64;
        }
        (0..n * n).map(|e| a[(e % n, e / n)]).collect()
    }

    /// Sizes around the block width and its multiples, and the report size (96).
    const SIZES: [usize; 16] = [1, 2, 3, 7, 8, 9, 15, 16, 17, 24, 31, 33, 64, 95, 96, 101];

    /// `‖L Lᵀ − A‖_max / ‖A‖_max`, `L` read from its lower triangle only.
    fn reconstruction_error(l: &[f64], a: &[f64], n: usize) -> f64 {
        let l = MatRef::from_column_major_slice(l, n, n);
        let lower = Mat::from_fn(n, n, |i, j| if i >= j { l[(i, j)] } else { 0.0 });
        let a = MatRef::from_column_major_slice(a, n, n);
        (&lower * lower.transpose() - a).norm_max() / a.norm_max()
    }

    /// The factor reproduces `A` to rounding, equals faer's factor, and never reads the
    /// upper triangle it is given (NaN there changes nothing in the lower one).
    #[test]
    fn factor_reproduces_the_matrix_and_equals_faers() {
        for (salt, n) in SIZES.into_iter().enumerate() {
            let a = spd(n, salt);
            let mut input = a.clone();
            for j in 1..n {
                input[j * n..j * n + j].fill(f64::NAN);
            }
            let mut l = input.clone();
            cholesky_in_place_shifted(&mut l, n, 0.0).unwrap();
            let err = reconstruction_error(&l, &a, n);
            assert!(
                err <= 8.0 * f64::EPSILON,
                "n = {n}: ‖LLᵀ − A‖/‖A‖ = {err:e}"
            );
            let mut lf = a.clone();
            faer_cholesky(&mut lf, n).unwrap();
            let lower = |j: usize| j * n + j..(j + 1) * n;
            let (mut big, mut diff) = (0.0_f64, 0.0_f64);
            for j in 0..n {
                for (x, y) in l[lower(j)].iter().zip(&lf[lower(j)]) {
                    big = big.max(x.abs());
                    diff = diff.max((x - y).abs());
                }
            }
            assert!(
                diff <= 16.0 * f64::EPSILON * big,
                "n = {n}: vs faer {diff:e}"
            );
        }
    }

    /// The shift is added to the diagonal before factoring.
    #[test]
    fn shift_factors_the_shifted_matrix() {
        let n = 20;
        let mut a = spd(n, 3);
        let mut l = a.clone();
        cholesky_in_place_shifted(&mut l, n, 2.5).unwrap();
        for i in 0..n {
            a[i * n + i] += 2.5;
        }
        assert!(reconstruction_error(&l, &a, n) <= 8.0 * f64::EPSILON);
    }

    /// Solves with one to five right-hand sides have residuals at rounding level and equal
    /// faer's solves.
    #[test]
    fn solves_have_rounding_level_residuals_and_equal_faers() {
        for (salt, n) in SIZES.into_iter().enumerate() {
            let a = spd(n, salt);
            let mut l = a.clone();
            cholesky_in_place_shifted(&mut l, n, 0.0).unwrap();
            for k in 1..=5 {
                let b = values(n * k, salt + k);
                let mut x = b.clone();
                cholesky_solve_in_place(&l, n, &mut x);
                let am = MatRef::from_column_major_slice(&a, n, n);
                let xm = MatRef::from_column_major_slice(&x, n, k);
                let bm = MatRef::from_column_major_slice(&b, n, k);
                let res = (am * xm - bm).norm_max() / (am.norm_max() * xm.norm_max());
                assert!(res <= 4.0 * n as f64 * f64::EPSILON, "n {n} k {k}: {res:e}");
                let mut xf = b.clone();
                faer_solve(&l, n, &mut xf);
                let big = xf.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
                let diff = x
                    .iter()
                    .zip(&xf)
                    .fold(0.0_f64, |m, (p, q)| m.max((p - q).abs()));
                assert!(diff <= 1e-13 * big, "n {n} k {k}: vs faer {diff:e}");
            }
        }
    }

    /// A matrix that is not positive definite is rejected at the first failing pivot, in
    /// the first block, in a later block and in the last (narrow) block; NaN as well.
    #[test]
    fn indefinite_and_non_finite_matrices_name_the_failing_column() {
        let n = 21;
        for bad in [0, 5, 8, 13, 16, 20] {
            for poison in [-1.0, f64::NAN] {
                let mut a = spd(n, bad);
                // A diagonal entry below its row's contribution makes that pivot ≤ 0.
                a[bad * n + bad] = if poison < 0.0 { -1.0 } else { f64::NAN };
                let mut l = a.clone();
                let err = cholesky_in_place_shifted(&mut l, n, 0.0).unwrap_err();
                assert_eq!(err.column, bad, "poison {poison}");
                let mut lf = a.clone();
                assert_eq!(faer_cholesky(&mut lf, n).unwrap_err().column, bad);
            }
        }
    }
}
