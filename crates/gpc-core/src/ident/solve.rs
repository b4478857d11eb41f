//! The least-squares solvers: Gram fast path with refinement, column-pivoted QR, and the
//! complete orthogonal decomposition for rank-deficient data.

use super::data::Prepared;
use super::scratch;
use super::spec::{ArxSpec, Layout, LstsqMethod, SolverUsed};
use crate::error::{Channel, IdentificationError};
use crate::kernels::gram;
use crate::kernels::residual::{gradient as window_gradient, residual as window_residual};
use crate::kernels::spd;
use crate::linalg::{
    Summand, frobenius, interleaved_sums, inv_norm1_estimate, norm1, triangular_condition_ice,
};
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::householder::{
    apply_block_householder_sequence_transpose_on_the_left_in_place_scratch,
    apply_block_householder_sequence_transpose_on_the_left_in_place_with_conj,
};
use faer::linalg::matmul::matmul;
use faer::linalg::solvers::SolveLstsqCore;
use faer::linalg::triangular_solve::{
    solve_lower_triangular_in_place, solve_upper_triangular_in_place,
};
use faer::reborrow::{Reborrow, ReborrowMut};
use faer::{Accum, Conj, Mat, MatMut, MatRef, Par};
use rayon::prelude::*;

/// A solution in the scaled, centred coordinates of [`Prepared`].
pub(crate) struct Solution {
    /// `n_V × m` coefficients: column `a` predicts output `a`.
    pub theta: Mat<f64>,
    /// Intercept per output (scaled units), zero unless mean removal.
    pub intercept: Vec<f64>,
    /// Residual sum of squares per output (scaled units).
    pub rss: Vec<f64>,
    /// Sum of squares about the mean per output (scaled units).
    pub tss: Vec<f64>,
    pub rank: usize,
    pub condition: f64,
    pub solver: SolverUsed,
    pub windows: usize,
    /// Effective number of windows (equal to `windows` without forgetting).
    pub weight: f64,
}

/// Entry point: tries the Gram path (when allowed) and falls back to QR.
pub(crate) fn solve(
    spec: &ArxSpec,
    layout: &Layout,
    prep: &Prepared,
) -> Result<Solution, IdentificationError> {
    if spec.method == LstsqMethod::Auto
        && let Some(sol) = gram_path(spec, layout, prep)
    {
        return Ok(sol);
    }
    qr_path(spec, layout, prep)
}

/// Centred Gram data shared by the batch and streaming solvers.
pub(crate) struct NormalEquations {
    /// `n_V × n_V` regressor Gram (centred if mean removal), without ridge, column-major in
    /// a buffer from [`scratch::take`].
    pub a: Vec<f64>,
    /// `n_V × m` regressor–target cross products.
    pub b: Mat<f64>,
    /// Sums of squares about the mean of each target.
    pub tss: Vec<f64>,
    /// Target Gram diagonal (centred if mean removal).
    pub yy: Vec<f64>,
    /// Window means of regressors and targets (zero unless mean removal).
    pub reg_mean: Vec<f64>,
    pub tgt_mean: Vec<f64>,
}

impl NormalEquations {
    /// The regressor Gram as a matrix view.
    pub fn a_ref(&self) -> MatRef<'_, f64> {
        let n = self.b.nrows();
        MatRef::from_column_major_slice(&self.a, n, n)
    }
}

/// Extracts the regression normal equations, in the order of `V`, from a full extended
/// Gram and its window sums (the streaming solver's; the Gram path factors its own in
/// place, see [`FactorInput`]).
pub(crate) fn normal_equations(
    layout: &Layout,
    gram: MatRef<'_, f64>,
    sums: &[f64],
    weight: f64,
    centre: bool,
) -> NormalEquations {
    let reg = &layout.regressors;
    let tgt = &layout.targets;
    let mean = |e: usize| if centre { sums[e] / weight } else { 0.0 };
    let reg_mean: Vec<f64> = reg.iter().map(|&e| mean(e)).collect();
    let tgt_mean: Vec<f64> = tgt.iter().map(|&e| mean(e)).collect();
    let n = reg.len();
    // Column by column, each a few slice copies (one per run of consecutive extended
    // indices), then the centring as one pass.
    // Rows `from..` of one column: the parts of the runs at or below `from`.
    let gather = |src: &[f64], dst: &mut [f64], shift: f64, from: usize| {
        gather_runs(src, dst, &layout.regressor_runs, from);
        if centre {
            for (d, mu) in dst[from..].iter_mut().zip(&reg_mean[from..]) {
                *d -= shift * mu;
            }
        }
    };
    let column = |e: usize| {
        gram.col(e)
            .try_as_col_major()
            .expect("contiguous Gram")
            .as_slice()
    };
    let mut a = scratch::take(n * n);
    for (j, (&ej, dst)) in reg.iter().zip(a.chunks_exact_mut(n.max(1))).enumerate() {
        gather(column(ej), dst, weight * reg_mean[j], 0);
    }
    let mut b = Mat::<f64>::zeros(n, tgt.len());
    for (t, &et) in tgt.iter().enumerate() {
        gather(column(et), b.col_as_slice_mut(t), weight * tgt_mean[t], 0);
    }
    let yy: Vec<f64> = tgt
        .iter()
        .zip(&tgt_mean)
        .map(|(&t, mu)| gram[(t, t)] - weight * mu * mu)
        .collect();
    let tss = target_tss(tgt, |t| gram[(t, t)], sums, weight);
    NormalEquations {
        a,
        b,
        tss,
        yy,
        reg_mean,
        tgt_mean,
    }
}

/// Each target's sum of squares about its window mean, `Σy² − wȳ²` (never negative),
/// from the extended Gram's diagonal entry `gram_diag(t)` and the window sums.
fn target_tss(
    targets: &[usize],
    gram_diag: impl Fn(usize) -> f64,
    sums: &[f64],
    weight: f64,
) -> Vec<f64> {
    targets
        .iter()
        .map(|&t| {
            let mu = sums[t] / weight;
            (gram_diag(t) - weight * mu * mu).max(0.0)
        })
        .collect()
}

/// Rows `from..` of a column gathered from an extended Gram column `src` by `runs` of
/// consecutive extended indices (see [`Layout::regressor_runs`]): slice copies.
fn gather_runs(src: &[f64], dst: &mut [f64], runs: &[(usize, usize)], from: usize) {
    let mut pos = 0;
    for &(start, len) in runs {
        let skip = from.saturating_sub(pos).min(len);
        dst[pos + skip..pos + len].copy_from_slice(&src[start + skip..start + len]);
        pos += len;
    }
}

/// Cholesky factor of `a + shift·I` (lower triangle, `n × n` column-major, strict upper
/// triangle unspecified), or `None` if not positive definite.
pub(crate) fn cholesky(a: MatRef<'_, f64>, shift: f64) -> Option<Vec<f64>> {
    let n = a.nrows();
    let mut l: Vec<f64> = (0..n).flat_map(|j| a.col(j).iter().copied()).collect();
    spd::cholesky_in_place_shifted(MatMut::from_column_major_slice_mut(&mut l, n, n), shift)
        .ok()?;
    Some(l)
}

/// Solves `L Lᵀ x = rhs` in place (`l` from [`cholesky`] or
/// [`spd::cholesky_in_place_shifted`]).
pub(crate) fn cholesky_solve(l: &[f64], mut rhs: MatMut<'_, f64>) {
    let (n, k) = (rhs.nrows(), rhs.ncols());
    // The kernels take contiguous n × k columns; faer may pad its columns. A plain vector:
    // a buffer from `scratch` would be one of the large kept ones, cut to n × k.
    let mut x = vec![0.0; n * k];
    for (j, col) in x.chunks_exact_mut(n.max(1)).enumerate().take(k) {
        col.iter_mut()
            .zip(rhs.rb().col(j).iter())
            .for_each(|(d, s)| *d = *s);
    }
    spd::cholesky_solve_in_place(MatRef::from_column_major_slice(l, n, n), &mut x);
    for (j, col) in x.chunks_exact(n.max(1)).enumerate().take(k) {
        rhs.rb_mut()
            .col_mut(j)
            .iter_mut()
            .zip(col)
            .for_each(|(d, s)| *d = *s);
    }
}

/// `cond₂(V)` estimated from the Cholesky factor `L` of `VVᵀ` (plus the ridge shift):
/// the singular values of `L` are those of `V`, and incremental condition estimation gives
/// their ratio from one pass over `L`'s columns, without solves (see
/// [`triangular_condition_ice`]).
pub(crate) fn factor_condition(l: MatRef<'_, f64>) -> f64 {
    let n = l.nrows();
    triangular_condition_ice(l, &mut vec![0.0; 2 * n])
}

/// The Gram path's factorisation input: the regressor Gram in the path's order (lower
/// triangle; see [`Layout::gram_regressors`]) with the targets' cross products `bᵀ` as `m`
/// rows below it, `(n_V + m) × n_V` column-major with leading dimension `ld`. The
/// Cholesky factorisation then leaves `L` on top and `(L⁻¹ b)ᵀ` below.
///
/// With the default spec this is the extended Gram itself, its first `n_V` columns, and
/// nothing is copied; otherwise the entries are gathered from it.
struct FactorInput {
    buf: Vec<f64>,
    ld: usize,
    n: usize,
    m: usize,
}

impl FactorInput {
    /// From the extended Gram of [`gram::accumulate`] (`n_ext × n_ext`, a buffer from
    /// [`scratch::take`], given back here if it is not used in place).
    fn new(layout: &Layout, gram: Vec<f64>) -> Self {
        let (n, m, n_ext) = (layout.regressors.len(), layout.m, layout.n_ext());
        if layout.gram_in_place() {
            return Self {
                buf: gram,
                ld: n_ext,
                n,
                m,
            };
        }
        let rows = n + m;
        let mut buf = scratch::take(rows * n);
        for (j, ej) in layout.gram_regressors().enumerate() {
            let src = &gram[ej * n_ext..(ej + 1) * n_ext];
            let dst = &mut buf[j * rows..(j + 1) * rows];
            // Rows j.. of the column: at or below the diagonal.
            gather_runs(src, dst, &layout.gram_runs, j);
            for (d, &t) in dst[n..].iter_mut().zip(&layout.targets) {
                *d = src[t];
            }
        }
        scratch::give(gram);
        Self {
            buf,
            ld: rows,
            n,
            m,
        }
    }

    /// Centres the sums of products about the window means `mu` (the regressors' in the
    /// path's order, then the targets'), `w` windows.
    fn centre(&mut self, mu: &[f64], w: f64) {
        let rows = self.n + self.m;
        for j in 0..self.n {
            let col = &mut self.buf[j * self.ld..j * self.ld + rows];
            let s = w * mu[j];
            for (v, mi) in col[j..].iter_mut().zip(&mu[j..]) {
                *v -= s * mi;
            }
        }
    }

    fn matrix_mut(&mut self) -> MatMut<'_, f64> {
        let (rows, ld) = (self.n + self.m, self.ld);
        MatMut::from_column_major_slice_with_stride_mut(&mut self.buf, rows, self.n, ld)
    }

    /// The factor `L` (after the factorisation).
    fn factor(&self) -> MatRef<'_, f64> {
        MatRef::from_column_major_slice_with_stride(&self.buf, self.n, self.n, self.ld)
    }

    /// `L⁻¹ b` (`n × m` column-major, into `c`) from the rows below the factor.
    fn forward_solved(&self, c: &mut [f64]) {
        let (n, m, ld) = (self.n, self.m, self.ld);
        for a in 0..m {
            for (j, v) in c[a * n..(a + 1) * n].iter_mut().enumerate() {
                *v = self.buf[n + a + j * ld];
            }
        }
    }

    /// Returns the buffer for the next identification on this thread.
    fn give(self) {
        scratch::give(self.buf);
    }
}

/// Regression windows per piece of work on the Gram path. Long data is cut into pieces of
/// this many windows (each piece also holds the `p` samples before its first window), the
/// pieces run in parallel and their Gram matrices and gradients are summed in piece order:
/// the cut depends only on the data, never on the number of threads, so the result is the
/// same bit for bit on any machine. Report-size data (hundreds of windows) is one piece.
const PIECE_WINDOWS: usize = 16_384;

/// One piece: the samples `z[start·n_c .. (start + len)·n_c]` and the index of its first
/// window among all windows.
#[derive(Clone, Copy)]
struct Piece {
    start: usize,
    len: usize,
    first_window: usize,
}

fn pieces(prep: &Prepared, p: usize) -> Vec<Piece> {
    let mut out = Vec::new();
    let mut first_window = 0;
    for &(start, len) in &prep.segments {
        if len <= p {
            continue;
        }
        let nw = len - p;
        for w0 in (0..nw).step_by(PIECE_WINDOWS) {
            let w1 = (w0 + PIECE_WINDOWS).min(nw);
            out.push(Piece {
                start: start + w0,
                len: w1 - w0 + p,
                first_window: first_window + w0,
            });
        }
        first_window += nw;
    }
    out
}

/// θ (`n × m` column-major in the Gram path's order) back in the order of `V`.
fn in_v_order(layout: &Layout, theta: &[f64], n: usize, m: usize) -> Mat<f64> {
    let mut theta_v = Mat::<f64>::zeros(n, m);
    for (i, &j) in layout.gram_order.iter().enumerate() {
        for a in 0..m {
            theta_v[(j, a)] = theta[i + a * n];
        }
    }
    theta_v
}

/// One piece's samples in the interleaved buffer.
fn piece_view<'a>(prep: &'a Prepared, piece: &Piece, nc: usize) -> &'a [f64] {
    &prep.z[piece.start * nc..(piece.start + piece.len) * nc]
}

/// The extended Gram (`n_ext × n_ext`, its lower block triangle) and window sums over the
/// pieces, accumulated in parallel and summed in the pieces' order.
fn gram_of_pieces(prep: &Prepared, pieces: &[Piece], nc: usize, p: usize) -> (Vec<f64>, Vec<f64>) {
    let n_ext = nc * (p + 1);
    let accumulate = |piece: &Piece| {
        let mut g = scratch::take(n_ext * n_ext);
        let mut sums = vec![0.0; n_ext];
        gram::accumulate(piece_view(prep, piece, nc), nc, p, &mut g, &mut sums);
        (g, sums)
    };
    if pieces.len() > 1 {
        let partial: Vec<(Vec<f64>, Vec<f64>)> = pieces.par_iter().map(accumulate).collect();
        let mut total = (vec![0.0; n_ext * n_ext], vec![0.0; n_ext]);
        for (gp, sp) in &partial {
            total.0.iter_mut().zip(gp).for_each(|(a, b)| *a += b);
            total.1.iter_mut().zip(sp).for_each(|(a, b)| *a += b);
        }
        total
    } else {
        accumulate(&pieces[0])
    }
}

/// `rt` (window-major, `m` per window) ← `θ_extᵀ Φᵀ` over every window of every piece.
fn residual_of_pieces(
    prep: &Prepared,
    pieces: &[Piece],
    layout: &Layout,
    theta_ext: &[f64],
    rt: &mut [f64],
) {
    let (nc, p, m, n_ext) = (layout.nc, layout.p, layout.m, layout.n_ext());
    let residual = |piece: &Piece, out: &mut [f64]| {
        window_residual(piece_view(prep, piece, nc), nc, n_ext, theta_ext, m, out);
    };
    if pieces.len() > 1 {
        let mut outs = Vec::with_capacity(pieces.len());
        let mut rest = rt;
        for piece in pieces {
            let (head, tail) = rest.split_at_mut((piece.len - p) * m);
            outs.push(head);
            rest = tail;
        }
        outs.into_par_iter()
            .zip(pieces.par_iter())
            .for_each(|(out, piece)| residual(piece, out));
    } else {
        residual(&pieces[0], rt);
    }
}

/// `grad_ext` (`n_ext × m`) ← `Φ r` over the pieces, summed in their order.
fn gradient_of_pieces(
    prep: &Prepared,
    pieces: &[Piece],
    layout: &Layout,
    rt: &[f64],
    grad_ext: &mut [f64],
) {
    let (nc, p, m, n_ext) = (layout.nc, layout.p, layout.m, layout.n_ext());
    let gradient = |piece: &Piece, out: &mut [f64]| {
        let (k0, nw) = (piece.first_window, piece.len - p);
        let r = &rt[k0 * m..(k0 + nw) * m];
        window_gradient(piece_view(prep, piece, nc), nc, n_ext, r, m, out);
    };
    if pieces.len() > 1 {
        let partial: Vec<Vec<f64>> = pieces
            .par_iter()
            .map(|piece| {
                let mut g = vec![0.0; n_ext * m];
                gradient(piece, &mut g);
                g
            })
            .collect();
        grad_ext.fill(0.0);
        for gp in &partial {
            grad_ext.iter_mut().zip(gp).for_each(|(a, b)| *a += b);
        }
    } else {
        gradient(&pieces[0], grad_ext);
    }
}

fn gram_path(spec: &ArxSpec, layout: &Layout, prep: &Prepared) -> Option<Solution> {
    let (nc, p, m) = (layout.nc, layout.p, layout.m);
    let n_ext = layout.n_ext();
    let pieces = pieces(prep, p);
    let (g, sums) = gram_of_pieces(prep, &pieces, nc, p);
    let windows = prep.windows(p);
    let w = windows as f64;
    let n = layout.regressors.len();
    let mean = |e: usize| if spec.remove_mean { sums[e] / w } else { 0.0 };
    let tss = target_tss(&layout.targets, |t| g[t * n_ext + t], &sums, w);
    // In the Gram path's order (ascending extended index) throughout; θ is put back in
    // the order of V at the end.
    let order: Vec<usize> = layout.gram_regressors().collect();
    let mut input = FactorInput::new(layout, g);
    if spec.remove_mean {
        let mu: Vec<f64> = order
            .iter()
            .chain(&layout.targets)
            .map(|&e| mean(e))
            .collect();
        input.centre(&mu, w);
    }
    let shift = spec.ridge * w;
    spd::cholesky_in_place_shifted(input.matrix_mut(), shift).ok()?;
    let l = input.factor();
    // The refinement's temporaries, in one buffer kept for the next fit on this thread
    // (see `scratch`): six allocations fewer.
    let mut arena = scratch::take(3 * n * m + 2 * n_ext * m + windows * m + 2 * n);
    let (theta, rest) = arena.split_at_mut(n * m);
    let (theta_ext, rest) = rest.split_at_mut(n_ext * m);
    let (rt, rest) = rest.split_at_mut(windows * m);
    let (grad_ext, rest) = rest.split_at_mut(n_ext * m);
    let (neg_grad, rest) = rest.split_at_mut(n * m);
    let (delta, ice_work) = rest.split_at_mut(n * m);
    // The factorisation forward-solved the targets' rows: θ = L⁻ᵀ (L⁻¹ b).
    input.forward_solved(theta);
    spd::solve_lower_transpose_in_place(l, theta);

    // Iterative refinement against the data itself (corrected semi-normal equations): the
    // residual is computed from the samples themselves (the regressor's windows are
    // slices of them), so the result reaches QR-grade accuracy. θ and the gradient are
    // n_ext × m column-major, the residual window-major (see `residual`).
    theta_ext.fill(0.0);
    let extend = |theta: &[f64], theta_ext: &mut [f64]| {
        for (i, &e) in order.iter().enumerate() {
            for a in 0..m {
                theta_ext[e + a * n_ext] = theta[i + a * n];
            }
        }
        for (a, &t) in layout.targets.iter().enumerate() {
            theta_ext[t + a * n_ext] = -1.0;
        }
    };
    extend(theta, theta_ext);
    let condition = triangular_condition_ice(l, ice_work);
    if !(condition.is_finite() && condition <= spec.gram_cond_limit) {
        return None;
    }
    // One refinement step contracts the normal-equation error by about cond(V)²·ε; at the
    // Gram limit (an estimate ≤ 3e4 by default, a true cond up to ~3e5 for an estimate a
    // factor 10 short) that is ≤ 2e-5, so one step already lands within the QR-grade
    // bound. A second step is taken only for a user-raised limit, where the contraction
    // is weaker; every step must halve the last, which also catches an estimate far short.
    let steps = if condition * condition * f64::EPSILON > 1e-6 {
        2
    } else {
        1
    };
    let mut rss = vec![0.0; m];
    let mut last_step = f64::INFINITY;
    for step_index in 0..steps {
        if step_index > 0 {
            extend(theta, theta_ext);
        }
        // rᵀ = θᵀΦᵀ − yᵀ over every window of every experiment.
        residual_of_pieces(prep, &pieces, layout, theta_ext, rt);
        if spec.remove_mean {
            // Window by window (rows of m), all outputs at once: a strided pass per output
            // is bound by its single running sum.
            let mut mu = interleaved_sums(rt, m, Summand::Value);
            mu.iter_mut().for_each(|s| *s /= w);
            for row in rt.chunks_exact_mut(m) {
                row.iter_mut().zip(&mu).for_each(|(v, s)| *v -= s);
            }
        }
        // g = Φ r, summed over the pieces in their order.
        gradient_of_pieces(prep, &pieces, layout, rt, grad_ext);
        // δ solves (A + shift·I) δ = −(g + shift·θ), the gradient of the ridge objective.
        for a in 0..m {
            for (i, &e) in order.iter().enumerate() {
                neg_grad[i + a * n] = -(grad_ext[e + a * n_ext] + shift * theta[i + a * n]);
            }
        }
        delta.copy_from_slice(neg_grad);
        spd::cholesky_solve_in_place(l, delta);
        // RSS after the step from the residual before it (no cancellation):
        // ‖r + Φδ‖² = ‖r‖² + 2 gᵀδ + δᵀAδ, with Aδ = −(g + shift·θ) − shift·δ from the
        // solve itself, so A is not needed after its factorisation.
        let rr = interleaved_sums(rt, m, Summand::Square);
        for a in 0..m {
            let g = &grad_ext[a * n_ext..(a + 1) * n_ext];
            let (mut gd, mut dgd) = (0.0, 0.0);
            for ((&e, d), ng) in order
                .iter()
                .zip(&delta[a * n..(a + 1) * n])
                .zip(&neg_grad[a * n..(a + 1) * n])
            {
                gd += g[e] * d;
                dgd += d * (ng - shift * d);
            }
            rss[a] = (rr[a] + 2.0 * gd + dgd).max(0.0);
        }
        let step = frobenius(MatRef::from_column_major_slice(delta, n, m));
        theta
            .iter_mut()
            .zip(delta.iter())
            .for_each(|(t, d)| *t += d);
        // Refinement must contract; if it does not, the Gram is too ill-conditioned.
        if step > 0.5 * last_step {
            return None;
        }
        last_step = step;
        if step <= 4.0 * f64::EPSILON * frobenius(MatRef::from_column_major_slice(theta, n, m)) {
            break;
        }
    }
    input.give();
    let theta = in_v_order(layout, theta, n, m);
    scratch::give(arena);
    let reg_mean: Vec<f64> = layout.regressors.iter().map(|&e| mean(e)).collect();
    let tgt_mean: Vec<f64> = layout.targets.iter().map(|&e| mean(e)).collect();
    let intercept = intercept(&tgt_mean, &reg_mean, theta.as_ref());
    Some(Solution {
        theta,
        intercept,
        rss,
        tss,
        rank: n,
        condition,
        solver: SolverUsed::GramCholesky,
        windows,
        weight: w,
    })
}

/// `c = ȳ − θᵀ φ̄` per output.
pub(crate) fn intercept(tgt_mean: &[f64], reg_mean: &[f64], theta: MatRef<'_, f64>) -> Vec<f64> {
    (0..tgt_mean.len())
        .map(|a| {
            tgt_mean[a]
                - reg_mean
                    .iter()
                    .enumerate()
                    .map(|(i, mu)| theta[(i, a)] * mu)
                    .sum::<f64>()
        })
        .collect()
}

/// The explicit regressor matrix `Vᵀ` (windows × n_V) and targets (windows × m), centred
/// over the windows when mean removal is on.
fn explicit_system(
    layout: &Layout,
    prep: &Prepared,
    centre: bool,
) -> (Mat<f64>, Mat<f64>, Vec<f64>, Vec<f64>) {
    let (nc, p) = (layout.nc, layout.p);
    let windows = prep.windows(p);
    let mut phi = Mat::<f64>::zeros(windows, layout.regressors.len());
    let mut y = Mat::<f64>::zeros(windows, layout.m);
    let mut row = 0;
    for &(start, len) in &prep.segments {
        if len <= p {
            continue;
        }
        let seg = &prep.z[start * nc..(start + len) * nc];
        let xt = gram::xt_view(seg, nc, p);
        for k in 0..len - p {
            for (j, &e) in layout.regressors.iter().enumerate() {
                phi[(row, j)] = xt[(e, k)];
            }
            for (a, &t) in layout.targets.iter().enumerate() {
                y[(row, a)] = xt[(t, k)];
            }
            row += 1;
        }
    }
    let mut reg_mean = vec![0.0; phi.ncols()];
    let mut tgt_mean = vec![0.0; y.ncols()];
    if centre {
        for (j, mu) in reg_mean.iter_mut().enumerate() {
            *mu = phi.col(j).iter().sum::<f64>() / windows as f64;
            phi.col_mut(j).iter_mut().for_each(|v| *v -= *mu);
        }
        for (a, mu) in tgt_mean.iter_mut().enumerate() {
            *mu = y.col(a).iter().sum::<f64>() / windows as f64;
            y.col_mut(a).iter_mut().for_each(|v| *v -= *mu);
        }
    }
    (phi, y, reg_mean, tgt_mean)
}

/// Numerical rank of a column-pivoted R: pivots above `rtol·|R₀₀|`.
fn pivot_rank(r: MatRef<'_, f64>, rtol: f64) -> usize {
    let size = r.nrows().min(r.ncols());
    if size == 0 {
        return 0;
    }
    let r00 = r[(0, 0)].abs();
    if r00 == 0.0 {
        return 0;
    }
    (0..size)
        .take_while(|&k| r[(k, k)].abs() > rtol * r00)
        .count()
}

/// 1-norm condition estimate of the leading `k × k` block of an upper-triangular `R`.
fn triangular_condition(r: MatRef<'_, f64>) -> f64 {
    let k = r.nrows();
    let inv = inv_norm1_estimate(
        k,
        |x| solve_upper_triangular_in_place(r, x, Par::Seq),
        |x| solve_lower_triangular_in_place(r.transpose(), x, Par::Seq),
    );
    norm1(r) * inv
}

fn qr_path(
    spec: &ArxSpec,
    layout: &Layout,
    prep: &Prepared,
) -> Result<Solution, IdentificationError> {
    let (phi, y, reg_mean, tgt_mean) = explicit_system(layout, prep, spec.remove_mean);
    let windows = phi.nrows();
    let n = phi.ncols();
    let m = y.ncols();
    let tss: Vec<f64> = (0..m)
        .map(|a| {
            let mu = y.col(a).iter().sum::<f64>() / windows as f64;
            y.col(a).iter().map(|v| (v - mu) * (v - mu)).sum()
        })
        .collect();
    let shift = spec.ridge * windows as f64;
    let system = if shift > 0.0 {
        // Ridge as an augmented least-squares problem [V; √λN·I].
        let mut aug = Mat::<f64>::zeros(windows + n, n);
        aug.as_mut().subrows_mut(0, windows).copy_from(&phi);
        for i in 0..n {
            aug[(windows + i, i)] = shift.sqrt();
        }
        aug
    } else {
        phi.clone()
    };
    let mut rhs = Mat::<f64>::zeros(system.nrows(), m);
    rhs.as_mut().subrows_mut(0, windows).copy_from(&y);
    let qr = system.col_piv_qr();
    let r = qr.thin_R();
    let rank = pivot_rank(r, spec.rank_rtol);
    let (theta, solver, condition) = if rank == n {
        let mut x = rhs.clone();
        qr.solve_lstsq_in_place_with_conj(Conj::No, x.as_mut());
        let theta = x.subrows(0, n).to_owned();
        (theta, SolverUsed::ColPivQr, triangular_condition(r))
    } else {
        check_excitation(spec, layout, phi.as_ref())?;
        let theta = complete_orthogonal_solve(&qr, rank, rhs.as_ref());
        let cond = triangular_condition(r.submatrix(0, 0, rank, rank));
        (theta, SolverUsed::CompleteOrthogonal, cond)
    };
    // Residuals from the data.
    let mut res = y.clone();
    matmul(
        res.as_mut(),
        Accum::Add,
        phi.as_ref(),
        theta.as_ref(),
        -1.0,
        Par::Seq,
    );
    let rss = (0..m)
        .map(|a| res.col(a).iter().map(|v| v * v).sum())
        .collect();
    let intercept = intercept(&tgt_mean, &reg_mean, theta.as_ref());
    Ok(Solution {
        theta,
        intercept,
        rss,
        tss,
        rank,
        condition,
        solver,
        windows,
        weight: windows as f64,
    })
}

/// Minimum-norm solution of a rank-deficient problem from its column-pivoted QR
/// `V P = Q R`: with `R₁ = R[..rank, :] = Tᵀ Zᵀ` (QR of `R₁ᵀ`), `x = P Z T⁻ᵀ (Qᵀb)[..rank]`.
fn complete_orthogonal_solve(
    qr: &faer::linalg::solvers::ColPivQr<f64>,
    rank: usize,
    rhs: MatRef<'_, f64>,
) -> Mat<f64> {
    let n = qr.thin_R().ncols();
    let k = rhs.ncols();
    let mut c = rhs.to_owned();
    let basis = qr.Q_basis();
    let coeff = qr.Q_coeff();
    let mut mem = MemBuffer::new(
        apply_block_householder_sequence_transpose_on_the_left_in_place_scratch::<f64>(
            basis.nrows(),
            coeff.nrows(),
            k,
        ),
    );
    apply_block_householder_sequence_transpose_on_the_left_in_place_with_conj(
        basis,
        coeff,
        Conj::No,
        c.as_mut(),
        Par::Seq,
        MemStack::new(&mut mem),
    );
    let r1t = qr.thin_R().subrows(0, rank).transpose().to_owned(); // n × rank
    let qr2 = r1t.qr();
    let t = qr2.thin_R(); // rank × rank upper
    let mut v = c.subrows(0, rank).to_owned();
    solve_lower_triangular_in_place(t.transpose(), v.as_mut(), Par::Seq);
    let z = qr2.compute_thin_Q(); // n × rank
    let x_perm = &z * &v; // n × k, permuted coordinates
    let mut x = Mat::<f64>::zeros(n, k);
    faer::perm::permute_rows(x.as_mut(), x_perm.as_ref(), qr.P().inverse());
    x
}

/// Errors with [`IdentificationError::InsufficientExcitation`] when the input block of
/// `V` (controls, disturbances, bilinear products and their lags) is rank-deficient.
fn check_excitation(
    spec: &ArxSpec,
    layout: &Layout,
    phi: MatRef<'_, f64>,
) -> Result<(), IdentificationError> {
    let cols: Vec<usize> = (0..layout.regressors.len())
        .filter(|&j| layout.is_input(layout.lag_channel(layout.regressors[j]).1))
        .collect();
    let sub = Mat::from_fn(phi.nrows(), cols.len(), |i, j| phi[(i, cols[j])]);
    let qr = sub.col_piv_qr();
    let rank = pivot_rank(qr.thin_R(), spec.rank_rtol);
    if rank == cols.len() {
        return Ok(());
    }
    let (fwd, _) = qr.P().arrays();
    let mut channels: Vec<Channel> = Vec::new();
    for &pivot in &fwd[rank..] {
        let (_, c) = layout.lag_channel(layout.regressors[cols[pivot]]);
        let ch = layout.channel(c);
        if !channels.contains(&ch) {
            channels.push(ch);
        }
    }
    Err(IdentificationError::InsufficientExcitation {
        channels,
        rank,
        needed: cols.len(),
    })
}
