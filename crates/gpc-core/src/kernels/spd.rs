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
//!   pivot; the elimination runs on unscaled columns, so that only a division, not a
//!   square root, lies between one pivot and the next) and the rows below it are solved
//!   while still in registers. Rows below the square part are more rows of every block
//!   column: right-hand sides placed there as `bᵀ` come out forward-solved;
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
//! Layout: column-major with unit row stride and any leading dimension (the Gram path
//! factors the extended Gram in place, `(n + m) × n` inside `n_ext × n_ext`); only the
//! lower triangle of the square part is read. The factor overwrites it; the strict upper
//! triangle is left unspecified (nothing reads it: zeroing it cost 0.6 µs a fit at the
//! report size). Right-hand sides are `n × k` column-major. Block widths and chunk counts
//! are constants in every kernel (`by_width!`), so that the registers they index stay
//! registers.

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

/// Factors the leading `n × n` block of `a` (`rows × n`, `rows ≥ n`, unit row stride) in
/// place: its lower triangle becomes the Cholesky factor `L` of `A + shift·I`, and the
/// `rows − n` rows below it, `B`, become `B L⁻ᵀ`. The strict upper triangle is left
/// unspecified.
///
/// Rows below are how right-hand sides come out forward-solved with the factorisation:
/// with `B = bᵀ`, the last rows hold `(L⁻¹ b)ᵀ`, and only the backward sweep
/// ([`solve_lower_transpose_in_place`]) is left. The left-looking kernel treats them as
/// more rows of each block column, at a fraction of a separate sweep's latency.
pub(crate) fn cholesky_in_place_shifted(
    mut a: MatMut<'_, f64>,
    shift: f64,
) -> Result<(), NotPositiveDefinite> {
    let (rows, n) = (a.nrows(), a.ncols());
    assert!(
        rows >= n && (a.row_stride() == 1 || rows <= 1),
        "cholesky: bad layout"
    );
    for i in 0..n {
        a[(i, i)] += shift;
    }
    #[cfg(target_arch = "x86_64")]
    if super::avx512() && n > 0 {
        let ld = a.col_stride() as usize;
        // SAFETY: the processor has AVX-512F (checked at run time); `a` is rows × n with
        // unit row stride and column stride `ld` (checked above).
        unsafe { x86::cholesky(a.as_ptr_mut(), ld, rows, n)? };
        return Ok(());
    }
    faer_cholesky(a)
}

/// Solves `L Lᵀ x = b` in place for the `k = b.len() / n` columns of `b` (`n × k`
/// column-major), `l` (`n × n`, unit row stride) being a factor from
/// [`cholesky_in_place_shifted`].
pub(crate) fn cholesky_solve_in_place(l: MatRef<'_, f64>, b: &mut [f64]) {
    solve(l, b, true);
}

/// Solves `Lᵀ x = b` in place, the backward sweep of [`cholesky_solve_in_place`]: for
/// right-hand sides that came out of the factorisation forward-solved.
pub(crate) fn solve_lower_transpose_in_place(l: MatRef<'_, f64>, b: &mut [f64]) {
    solve(l, b, false);
}

fn solve(l: MatRef<'_, f64>, b: &mut [f64], forward: bool) {
    let n = l.nrows();
    assert!(
        l.ncols() == n && (l.row_stride() == 1 || n <= 1),
        "cholesky_solve: factor is not n × n"
    );
    if n == 0 {
        return;
    }
    assert_eq!(
        b.len() % n,
        0,
        "cholesky_solve: right-hand side is not n × k"
    );
    #[cfg(target_arch = "x86_64")]
    if super::avx512() {
        let (lp, ld) = (l.as_ptr(), l.col_stride() as usize);
        // SAFETY: AVX-512F is present (checked at run time); the shapes were checked above.
        unsafe {
            if forward {
                x86::solve_lower(lp, ld, n, b);
            }
            x86::solve_lower_transpose(lp, ld, n, b);
        }
        return;
    }
    faer_solve(l, b, forward);
}

/// faer's blocked Cholesky, with block sizes for `n` ≈ 100, and the solve of the rows
/// below.
fn faer_cholesky(a: MatMut<'_, f64>) -> Result<(), NotPositiveDefinite> {
    let n = a.ncols();
    let (mut l, below) = a.split_at_row_mut(n);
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
    .map_err(|e| match e {
        faer::linalg::cholesky::llt::factor::LltError::NonPositivePivot { index } => {
            NotPositiveDefinite { column: index }
        }
    })?;
    // B ← B L⁻ᵀ, i.e. L Bᵀ ← Bᵀ.
    solve_lower_triangular_in_place(l.as_ref(), below.transpose_mut(), Par::Seq);
    Ok(())
}

fn faer_solve(l: MatRef<'_, f64>, b: &mut [f64], forward: bool) {
    let n = l.nrows();
    let k = b.len() / n;
    let mut rhs = MatMut::from_column_major_slice_mut(b, n, k);
    if forward {
        solve_lower_triangular_in_place(l, rhs.rb_mut(), Par::Seq);
    }
    solve_upper_triangular_in_place(l.transpose(), rhs, Par::Seq);
}

#[cfg(target_arch = "x86_64")]
mod x86 {
    //! The AVX-512 kernels. Every function requires AVX-512F and matrices of the shapes it
    //! names, column-major with unit row stride: entry `(i, j)` at `i + j·ld`; the
    //! callers check both. Row chunks of 8 that run past the last row use masked loads and
    //! stores, which touch no memory in their masked-off lanes.

    use super::NotPositiveDefinite;
    use crate::kernels::avx512_blocks::{NB, lane, mask, sum_lanes};

    /// `f::<W>(args)` for the block width `W = min(rows, 8)`, a constant.
    macro_rules! by_width {
        ($rows:expr, $f:ident($($arg:expr),*)) => {
            match $rows {
                1 => $f::<1>($($arg),*),
                2 => $f::<2>($($arg),*),
                3 => $f::<3>($($arg),*),
                4 => $f::<4>($($arg),*),
                5 => $f::<5>($($arg),*),
                6 => $f::<6>($($arg),*),
                7 => $f::<7>($($arg),*),
                _ => $f::<8>($($arg),*),
            }
        };
    }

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
    ///
    /// `p` is `rows × n` (`rows ≥ n`) with leading dimension `ld`: the rows below the
    /// `n`-th are more rows of every block column, so they come out as `B L⁻ᵀ`.
    #[target_feature(enable = "avx512f")]
    pub(super) unsafe fn cholesky(
        p: *mut f64,
        ld: usize,
        rows: usize,
        n: usize,
    ) -> Result<(), NotPositiveDefinite> {
        let m = Dims { ld, rows };
        let mut k0 = 0;
        while k0 < n {
            let kb = NB.min(n - k0);
            // SAFETY: k0 + kb ≤ n ≤ rows, the caller's bounds.
            unsafe {
                by_width!(n - k0, block_column(p, m, k0))?;
            }
            k0 += kb;
        }
        Ok(())
    }

    /// The row count and leading dimension of the matrix a kernel works on.
    #[derive(Clone, Copy)]
    struct Dims {
        ld: usize,
        rows: usize,
    }

    /// Columns `k0..k0 + Q` of the factor.
    #[inline]
    #[target_feature(enable = "avx512f")]
    unsafe fn block_column<const Q: usize>(
        p: *mut f64,
        dims: Dims,
        k0: usize,
    ) -> Result<(), NotPositiveDefinite> {
        let rows = dims.rows;
        // The diagonal block's rows and the two chunks below it in one pass, then the
        // remaining rows three chunks at a time. Each pass has a constant number of
        // chunks, so that its accumulators are indexed statically and stay in registers
        // (with a run-time count they went through the stack, a sixth of the kernel).
        // SAFETY: (all calls) the caller's bounds; rows k0.. exist.
        let inv = unsafe {
            match (rows - k0).div_ceil(NB) {
                1 => diagonal_pass::<Q, 1>(p, dims, k0)?,
                2 => diagonal_pass::<Q, 2>(p, dims, k0)?,
                _ => diagonal_pass::<Q, 3>(p, dims, k0)?,
            }
        };
        let mut i = k0 + ROW_CHUNKS * NB;
        while i < rows {
            let chunks = (rows - i).div_ceil(NB).min(ROW_CHUNKS);
            // SAFETY: rows i .. i + 8·chunks (masked to `rows`) of columns k0 .. k0 + Q < n: the caller's bounds.
            unsafe {
                match chunks {
                    3 => below_pass::<Q, 3>(p, dims, k0, i, &inv),
                    2 => below_pass::<Q, 2>(p, dims, k0, i, &inv),
                    _ => below_pass::<Q, 1>(p, dims, k0, i, &inv),
                }
            }
            i += chunks * NB;
        }
        Ok(())
    }

    /// The diagonal block at `k0` and the `R − 1` chunks below it: updated, the block
    /// factored, the chunks solved with it. Returns the block's reciprocal pivots.
    #[inline]
    #[target_feature(enable = "avx512f")]
    unsafe fn diagonal_pass<const Q: usize, const R: usize>(
        p: *mut f64,
        dims: Dims,
        k0: usize,
    ) -> Result<[f64; NB], NotPositiveDefinite> {
        let Dims { ld, rows } = dims;
        // SAFETY: (all pointer arithmetic below) every index is i + j·ld with i < rows
        // and j < n; vector accesses start at such an index and are masked to i < rows.
        let at = |i: usize, j: usize| unsafe { p.add(i + j * ld) };
        // (The entries above the diagonal the update also computes are never read. Lanes
        // below the block in its chunk, a last narrow block, are factored along: the
        // in-register elimination applies `L₁₁⁻ᵀ` to them too.)
        // SAFETY: rows k0 .. k0 + 8R (masked to `rows`) of columns k0 .. k0 + Q: the
        // caller's bounds.
        let mut acc = unsafe { updated::<Q, R>(p, dims, k0, k0) };
        // The diagonal block, factored in registers column by column (right-looking) on
        // unscaled columns `u_c = √d_c · L[:, c]`: each later column takes its update
        // `u_c · (u_c[c₂] / d_c)` from one FMA, so the chain from one pivot to the next
        // holds a division but no square root; the columns are scaled by `1/√d_c`
        // afterwards, all at once. Pivots are checked afterwards too, in order: a failed
        // one turns every later pivot into NaN, so the first failure found is the true one.
        let mut pivots = [0.0; NB];
        let col = &mut acc[0];
        for c in 0..Q {
            let d = _mm512_cvtsd_f64(lane(col[c], c));
            pivots[c] = d;
            let inv_d = _mm512_set1_pd(1.0 / d);
            for c2 in c + 1..Q {
                let factor = _mm512_mul_pd(lane(col[c], c2), inv_d);
                col[c2] = _mm512_fnmadd_pd(col[c], factor, col[c2]);
            }
        }
        if let Some(c) = pivots[..Q]
            .iter()
            .position(|d| !(*d > 0.0 && d.is_finite()))
        {
            return Err(NotPositiveDefinite { column: k0 + c });
        }
        let mut inv = [0.0; NB];
        for c in 0..Q {
            let s = pivots[c].sqrt();
            inv[c] = 1.0 / s;
            let scaled = _mm512_mul_pd(col[c], _mm512_set1_pd(inv[c]));
            col[c] = _mm512_mask_blend_pd(1 << c, scaled, _mm512_set1_pd(s));
        }
        for q in 0..Q {
            // SAFETY: column k0 + q < n, rows k0 .. (masked to `rows`).
            unsafe { _mm512_mask_storeu_pd(at(k0, k0 + q), mask(rows - k0), col[q]) };
        }
        for (r, x) in acc.iter_mut().enumerate().skip(1) {
            // SAFETY: rows k0 + 8r (masked to `rows`) of the block's columns: the caller's bounds.
            unsafe { solve_chunk(p, dims, k0, k0 + r * NB, x, &inv) };
        }
        Ok(inv)
    }

    /// `R` chunks of rows from `i`, below the diagonal block at `k0`: updated, then
    /// `X ← X L₁₁⁻ᵀ` in registers.
    #[inline]
    #[target_feature(enable = "avx512f")]
    unsafe fn below_pass<const Q: usize, const R: usize>(
        p: *mut f64,
        dims: Dims,
        k0: usize,
        i: usize,
        inv: &[f64; NB],
    ) {
        // SAFETY: the caller's bounds, as for `updated` and `solve_chunk`.
        let mut acc = unsafe { updated::<Q, R>(p, dims, k0, i) };
        for (r, x) in acc.iter_mut().enumerate() {
            // SAFETY: rows i + 8r (masked to `rows`) of the block's columns: the caller's bounds.
            unsafe { solve_chunk(p, dims, k0, i + r * NB, x, inv) };
        }
    }

    /// Rows `row..row + 8` (masked to `rows`) of the panel: `X ← X L₁₁⁻ᵀ` on the updated
    /// rows in `x`, with `L₁₁` the factored diagonal block at `k0` and `inv` its reciprocal
    /// pivots; stored into the factor.
    #[inline]
    #[target_feature(enable = "avx512f")]
    unsafe fn solve_chunk<const Q: usize>(
        p: *mut f64,
        Dims { ld, rows }: Dims,
        k0: usize,
        row: usize,
        x: &mut [__m512d; Q],
        inv: &[f64; NB],
    ) {
        // SAFETY: as in `diagonal_pass`.
        let at = |i: usize, j: usize| unsafe { p.add(i + j * ld) };
        let m = mask(rows - row);
        for c in 0..Q {
            let mut v = x[c];
            for c2 in 0..c {
                // SAFETY: entry (k0 + c, k0 + c2) of the factored diagonal block, inside the matrix.
                let l = _mm512_set1_pd(unsafe { *at(k0 + c, k0 + c2) });
                v = _mm512_fnmadd_pd(x[c2], l, v);
            }
            v = _mm512_mul_pd(v, _mm512_set1_pd(inv[c]));
            x[c] = v;
            // SAFETY: rows `row ..` of column k0 + c < n, masked to `rows`.
            unsafe { _mm512_mask_storeu_pd(at(row, k0 + c), m, v) };
        }
    }

    /// Rows `i..i + 8·R` (masked to `rows`) of columns `k0..k0 + Q` of `A − L Lᵀ`, with
    /// the sum over the `k0` factored columns to the left.
    ///
    /// Always inlined (into the passes, which have AVX-512 enabled; this function has no
    /// target features of its own, which is what allows `inline(always)`): called, it
    /// returned its 8·R registers through memory.
    #[inline(always)]
    unsafe fn updated<const Q: usize, const R: usize>(
        p: *mut f64,
        Dims { ld, rows }: Dims,
        k0: usize,
        i: usize,
    ) -> [[__m512d; Q]; R] {
        // SAFETY: as in `diagonal_pass`; rows i + 8r ≥ rows are fully masked off. The
        // intrinsics run where AVX-512F is enabled, the callers' context.
        unsafe {
            let at = |i: usize, j: usize| p.add(i + j * ld);
            let masks: [_; R] = std::array::from_fn(|r| mask(rows.saturating_sub(i + r * NB)));
            let mut acc = [[_mm512_setzero_pd(); Q]; R];
            for r in 0..R {
                for q in 0..Q {
                    acc[r][q] = _mm512_maskz_loadu_pd(masks[r], at(i + r * NB, k0 + q));
                }
            }
            for c in 0..k0 {
                let mut x = [_mm512_setzero_pd(); R];
                for r in 0..R {
                    x[r] = _mm512_maskz_loadu_pd(masks[r], at(i + r * NB, c));
                }
                for q in 0..Q {
                    let l = _mm512_set1_pd(*at(k0 + q, c));
                    for r in 0..R {
                        acc[r][q] = _mm512_fnmadd_pd(x[r], l, acc[r][q]);
                    }
                }
            }
            acc
        }
    }

    /// `L y = b` in place, forward by 8 × 8 blocks; `L` is `n × n` with leading dimension
    /// `ld`, `b` is `n × k`.
    #[target_feature(enable = "avx512f")]
    pub(super) unsafe fn solve_lower(lp: *const f64, ld: usize, n: usize, b: &mut [f64]) {
        let mut k0 = 0;
        while k0 < n {
            // SAFETY: k0 + kb ≤ n, the caller's bounds.
            unsafe { by_width!(n - k0, forward_block(lp, ld, n, b, k0)) };
            k0 += NB;
        }
    }

    /// Rows `k0 .. k0 + KB` of the forward sweep and their update of the rows below;
    /// `KB` constant for the reason given at [`backward_block`].
    #[inline]
    #[target_feature(enable = "avx512f")]
    unsafe fn forward_block<const KB: usize>(
        lp: *const f64,
        ld: usize,
        n: usize,
        b: &mut [f64],
        k0: usize,
    ) {
        let k = b.len() / n;
        let bp = b.as_mut_ptr();
        // SAFETY: (all pointer arithmetic below) indices i + j·ld (factor) or i + j·n
        // (right-hand sides) with i < n and j < n or j < k; vector tails are masked.
        let lat = |i: usize, j: usize| unsafe { lp.add(i + j * ld) };
        // SAFETY: `b` is n × k column-major; every index i + r·n has i < n and r < k.
        let bat = |i: usize, r: usize| unsafe { bp.add(i + r * n) };
        let mb = mask(KB);
        // The diagonal block by columns, all 8 rows in one register: lane c is final once
        // the columns before it are subtracted, so the chain per column is one lane
        // broadcast and one FMA. The columns are pre-scaled by 1/L_cc, and the solution
        // is the final register times those reciprocals.
        // SAFETY: the diagonal entries k0 .. k0 + KB ≤ n of the factor.
        let inv = unsafe { diagonal_reciprocals(lp, ld, k0, KB) };
        let mut cols = [_mm512_setzero_pd(); KB];
        for c in 0..KB {
            let below = mb & !mask(c + 1);
            // SAFETY: column k0 + c < n of the factor, rows k0 .. masked to n.
            let col = unsafe { _mm512_maskz_loadu_pd(below, lat(k0, k0 + c)) };
            cols[c] = _mm512_mul_pd(col, lane(inv, c));
        }
        for r in 0..k {
            // SAFETY: rows k0 .. (masked to n) of right-hand side r < k.
            let mut v = unsafe { _mm512_maskz_loadu_pd(mb, bat(k0, r)) };
            for c in 0..KB {
                v = _mm512_fnmadd_pd(cols[c], lane(v, c), v);
            }
            // SAFETY: rows k0 .. (masked to n) of right-hand side r < k.
            unsafe { _mm512_mask_storeu_pd(bat(k0, r), mb, _mm512_mul_pd(v, inv)) };
        }
        // The rows below: a rank-KB update (KB < 8 only for the last block, which has
        // none).
        let mut i = k0 + KB;
        while i < n {
            let m = mask(n - i);
            let mut x = [_mm512_setzero_pd(); KB];
            for c in 0..KB {
                // SAFETY: rows i .. (masked to n) of column k0 + c < n.
                x[c] = unsafe { _mm512_maskz_loadu_pd(m, lat(i, k0 + c)) };
            }
            for r in 0..k {
                // SAFETY: rows i .. (masked to n) of right-hand side r < k.
                let mut acc = unsafe { _mm512_maskz_loadu_pd(m, bat(i, r)) };
                for c in 0..KB {
                    // SAFETY: entry k0 + c < n of right-hand side r < k.
                    let y = _mm512_set1_pd(unsafe { *bat(k0 + c, r) });
                    acc = _mm512_fnmadd_pd(x[c], y, acc);
                }
                // SAFETY: rows i .. (masked to n) of right-hand side r < k.
                unsafe { _mm512_mask_storeu_pd(bat(i, r), m, acc) };
            }
            i += NB;
        }
    }

    /// `Lᵀ x = y` in place, backward by 8 × 8 blocks: row `i` of `Lᵀ` is column `i` of
    /// `L`, contiguous, so the solved part enters by dot products.
    #[target_feature(enable = "avx512f")]
    pub(super) unsafe fn solve_lower_transpose(lp: *const f64, ld: usize, n: usize, b: &mut [f64]) {
        let mut k0 = (n - 1) / NB * NB;
        loop {
            // SAFETY: k0 + kb ≤ n, the caller's bounds.
            unsafe { by_width!(n - k0, backward_block(lp, ld, n, b, k0)) };
            if k0 == 0 {
                break;
            }
            k0 -= NB;
        }
    }

    /// Rows `k0 .. k0 + KB` of the backward sweep. `KB` is a constant so that the
    /// block's registers (its pre-scaled columns and the sums' accumulators) are indexed
    /// statically: with a run-time width they were kept on the stack.
    #[inline]
    #[target_feature(enable = "avx512f")]
    unsafe fn backward_block<const KB: usize>(
        lp: *const f64,
        ld: usize,
        n: usize,
        b: &mut [f64],
        k0: usize,
    ) {
        let k = b.len() / n;
        let bp = b.as_mut_ptr();
        // SAFETY: as in `solve_lower`.
        let lat = |i: usize, j: usize| unsafe { lp.add(i + j * ld) };
        // SAFETY: `b` is n × k column-major; every index i + r·n has i < n and r < k.
        let bat = |i: usize, r: usize| unsafe { bp.add(i + r * n) };
        let mb = mask(KB);
        let s0 = k0 + KB;
        // The diagonal block of Lᵀ by columns from the last: column c of Lᵀ is row c of L
        // (strided, gathered once per block), pre-scaled as in `solve_lower`.
        // SAFETY: the diagonal entries k0 .. k0 + KB ≤ n of the factor.
        let inv = unsafe { diagonal_reciprocals(lp, ld, k0, KB) };
        let mut rows = [[0.0; NB]; NB];
        for c in 1..KB {
            for c2 in 0..c {
                // SAFETY: entry (k0 + c, k0 + c2) of the factor's diagonal block.
                rows[c][c2] = unsafe { *lat(k0 + c, k0 + c2) };
            }
        }
        let mut cols = [_mm512_setzero_pd(); KB];
        for c in 1..KB {
            // SAFETY: the first c < 8 entries of the 8-entry row buffer.
            let row = unsafe { _mm512_maskz_loadu_pd(mask(c), rows[c].as_ptr()) };
            cols[c] = _mm512_mul_pd(row, lane(inv, c));
        }
        for r in 0..k {
            // SAFETY: rows k0 .. (masked to n) of right-hand side r < k.
            let mut v = unsafe { _mm512_maskz_loadu_pd(mb, bat(k0, r)) };
            if s0 < n {
                // From the last chunk back to the one just solved, so that only the last
                // product of each sum waits for the previous block.
                let mut acc = [_mm512_setzero_pd(); NB];
                let mut i = s0 + (n - 1 - s0) / NB * NB;
                loop {
                    let m = mask(n - i);
                    // SAFETY: rows i .. (masked to n) of right-hand side r < k.
                    let x = unsafe { _mm512_maskz_loadu_pd(m, bat(i, r)) };
                    for c in 0..KB {
                        // SAFETY: rows i .. (masked to n) of column k0 + c < n of the factor.
                        let lv = unsafe { _mm512_maskz_loadu_pd(m, lat(i, k0 + c)) };
                        acc[c] = _mm512_fmadd_pd(lv, x, acc[c]);
                    }
                    if i == s0 {
                        break;
                    }
                    i -= NB;
                }
                v = _mm512_sub_pd(v, sum_lanes(acc));
            }
            for c in (1..KB).rev() {
                v = _mm512_fnmadd_pd(cols[c], lane(v, c), v);
            }
            // SAFETY: rows k0 .. (masked to n) of right-hand side r < k.
            unsafe { _mm512_mask_storeu_pd(bat(k0, r), mb, _mm512_mul_pd(v, inv)) };
        }
    }

    /// `1 / L_cc` for the diagonal block at `k0` (lanes ≥ `kb` are zero).
    #[inline]
    #[target_feature(enable = "avx512f")]
    unsafe fn diagonal_reciprocals(lp: *const f64, ld: usize, k0: usize, kb: usize) -> __m512d {
        let mut d = [1.0; NB];
        for c in 0..kb {
            // SAFETY: k0 + c < n, so the diagonal entry is inside the n × n factor.
            d[c] = unsafe { *lp.add((k0 + c) * (ld + 1)) };
        }
        // SAFETY: `d` is an 8-entry array.
        let d = unsafe { _mm512_loadu_pd(d.as_ptr()) };
        _mm512_maskz_div_pd(mask(kb), _mm512_set1_pd(1.0), d)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::Mat;

    use crate::kernels::test_values as values;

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

    fn square(a: &mut [f64], n: usize) -> MatMut<'_, f64> {
        MatMut::from_column_major_slice_mut(a, n, n)
    }

    fn factor(l: &[f64], n: usize) -> MatRef<'_, f64> {
        MatRef::from_column_major_slice(l, n, n)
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
            cholesky_in_place_shifted(square(&mut l, n), 0.0).unwrap();
            let err = reconstruction_error(&l, &a, n);
            assert!(
                err <= 8.0 * f64::EPSILON,
                "n = {n}: ‖LLᵀ − A‖/‖A‖ = {err:e}"
            );
            let mut lf = a.clone();
            faer_cholesky(square(&mut lf, n)).unwrap();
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
        cholesky_in_place_shifted(square(&mut l, n), 2.5).unwrap();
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
            cholesky_in_place_shifted(square(&mut l, n), 0.0).unwrap();
            for k in 1..=5 {
                let b = values(n * k, salt + k);
                let mut x = b.clone();
                cholesky_solve_in_place(factor(&l, n), &mut x);
                let am = MatRef::from_column_major_slice(&a, n, n);
                let xm = MatRef::from_column_major_slice(&x, n, k);
                let bm = MatRef::from_column_major_slice(&b, n, k);
                let res = (am * xm - bm).norm_max() / (am.norm_max() * xm.norm_max());
                assert!(res <= 4.0 * n as f64 * f64::EPSILON, "n {n} k {k}: {res:e}");
                let mut xf = b.clone();
                faer_solve(factor(&l, n), &mut xf, true);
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
                let err = cholesky_in_place_shifted(square(&mut l, n), 0.0).unwrap_err();
                assert_eq!(err.column, bad, "poison {poison}");
                let mut lf = a.clone();
                assert_eq!(faer_cholesky(square(&mut lf, n)).unwrap_err().column, bad);
            }
        }
    }

    /// Rows below the square part come out as `B L⁻ᵀ`, with a leading dimension larger
    /// than the row count (the extended Gram's layout), on both paths; solving with the
    /// strided factor, and the backward sweep alone on them, give `(LLᵀ)⁻¹ Bᵀ`.
    #[test]
    fn rows_below_come_out_forward_solved() {
        for (salt, (n, extra, pad)) in [(1, 1, 0), (8, 3, 3), (13, 2, 1), (96, 3, 0), (99, 5, 2)]
            .into_iter()
            .enumerate()
        {
            let (rows, ld) = (n + extra, n + extra + pad);
            let a = spd(n, salt);
            let bt = values(extra * n, salt + 40);
            let mut buf = vec![f64::NAN; ld * n];
            for j in 0..n {
                buf[j * ld..j * ld + n].copy_from_slice(&a[j * n..(j + 1) * n]);
                for r in 0..extra {
                    buf[j * ld + n + r] = bt[r + j * extra];
                }
            }
            let mut fast = buf.clone();
            fn view(v: &mut [f64], rows: usize, n: usize, ld: usize) -> MatMut<'_, f64> {
                MatMut::from_column_major_slice_with_stride_mut(v, rows, n, ld)
            }
            cholesky_in_place_shifted(view(&mut fast, rows, n, ld), 0.0).unwrap();
            let mut portable = buf.clone();
            faer_cholesky(view(&mut portable, rows, n, ld)).unwrap();
            let mut l = a.clone();
            cholesky_in_place_shifted(square(&mut l, n), 0.0).unwrap();
            // The square part is the plain factor, bit for bit.
            for j in 0..n {
                for i in j..n {
                    assert_eq!(fast[i + j * ld].to_bits(), l[i + j * n].to_bits());
                }
            }
            let lm = factor(&l, n);
            for (what, got) in [("fast", &fast), ("portable", &portable)] {
                // Row r below is c_rᵀ with L c_r = b_r.
                let mut c = vec![0.0; n * extra];
                for r in 0..extra {
                    for j in 0..n {
                        c[j + r * n] = got[n + r + j * ld];
                    }
                }
                let cm = MatRef::from_column_major_slice(&c, n, extra);
                let b = Mat::from_fn(n, extra, |j, r| bt[r + j * extra]);
                let lower = Mat::from_fn(n, n, |i, j| if i >= j { lm[(i, j)] } else { 0.0 });
                let res = (&lower * cm - &b).norm_max() / b.norm_max();
                assert!(
                    res <= 4.0 * n as f64 * f64::EPSILON,
                    "{what} n {n}: {res:e}"
                );
                // Backward sweep on them with the strided factor: the full solve.
                let strided = MatRef::from_column_major_slice_with_stride(got, n, n, ld);
                solve_lower_transpose_in_place(strided, &mut c);
                let mut x = (0..extra)
                    .flat_map(|r| (0..n).map(move |j| (j, r)))
                    .map(|(j, r)| bt[r + j * extra])
                    .collect::<Vec<_>>();
                cholesky_solve_in_place(strided, &mut x);
                let diff = c
                    .iter()
                    .zip(&x)
                    .fold(0.0_f64, |d, (p, q)| d.max((p - q).abs()));
                let big = x.iter().fold(0.0_f64, |d, v| d.max(v.abs()));
                assert!(diff <= 1e-12 * big, "{what} n {n}: {diff:e}");
            }
            // Nothing past the last row of a column was touched.
            for j in 0..n {
                assert!(fast[j * ld + rows..(j + 1) * ld].iter().all(|v| v.is_nan()));
            }
        }
    }
}
