//! Small dense helpers that faer does not provide: 1-norms, a Frobenius norm without
//! per-entry overflow guards, the Hager–Higham estimate of `‖A⁻¹‖₁` from solves with `A`
//! and `Aᵀ` (LAPACK `dlacon`, Higham 1988). The incremental condition estimate of a
//! triangular factor (Bischof 1990) and the interleaved sums live with their kernels in
//! `kernels::ice` and `kernels::sums`.

use faer::{Mat, MatMut, MatRef};

/// `‖A‖₁`: the largest absolute column sum.
pub(crate) fn norm1(a: MatRef<'_, f64>) -> f64 {
    // faer's entrywise `norm_l1` of a column is vectorised; an iterator sum is a serial
    // chain of dependent adds (4 µs for the report-size Gram, a tenth of a fit).
    (0..a.ncols())
        .map(|j| a.col(j).norm_l1())
        .fold(0.0, f64::max)
}

/// Frobenius norm as a plain sum of squares, with faer's scaled norm only if that leaves
/// the range of `f64`: faer's `norm_l2` guards every entry against overflow and took
/// ~2 µs per call on the report-size coefficients of a fit, where the sum takes 0.1 µs.
pub(crate) fn frobenius(a: MatRef<'_, f64>) -> f64 {
    let mut acc = [0.0; 4];
    for j in 0..a.ncols() {
        for (i, v) in a.col(j).iter().enumerate() {
            acc[i % 4] += v * v;
        }
    }
    let s = ((acc[0] + acc[1]) + (acc[2] + acc[3])).sqrt();
    if s.is_finite() && s > 1e-150 {
        s
    } else {
        a.norm_l2()
    }
}

/// Estimates `‖A⁻¹‖₁` for an `n × n` matrix given in-place solvers `x ← A⁻¹x` and
/// `x ← A⁻ᵀx`. A lower bound that is almost always within a factor 3 of the truth; the
/// alternating-sign vector of Higham guards the cases where the iteration stalls.
pub(crate) fn inv_norm1_estimate(
    n: usize,
    mut solve: impl FnMut(MatMut<'_, f64>),
    solve_t: impl FnMut(MatMut<'_, f64>),
) -> f64 {
    if n == 0 {
        return 0.0;
    }
    // The first iterate and Higham's extra test vector go through one solve together: for
    // the small matrices here a solve costs its call overhead more than its flops.
    let mut first = estimate_start(n);
    solve(first.as_mut());
    inv_norm1_estimate_from(first.as_ref(), solve, solve_t)
}

/// The two vectors the estimator starts from (`n × 2`): the first iterate `1/n` and
/// Higham's alternating-sign vector.
fn estimate_start(n: usize) -> Mat<f64> {
    Mat::<f64>::from_fn(n, 2, |i, j| {
        if j == 0 {
            1.0 / n as f64
        } else {
            let sign = if i % 2 == 0 { 1.0 } else { -1.0 };
            sign * (1.0 + i as f64 / (n.max(2) - 1) as f64)
        }
    })
}

/// [`inv_norm1_estimate`] given `A⁻¹` applied to the two columns of [`estimate_start`].
fn inv_norm1_estimate_from(
    first: MatRef<'_, f64>,
    mut solve: impl FnMut(MatMut<'_, f64>),
    mut solve_t: impl FnMut(MatMut<'_, f64>),
) -> f64 {
    let n = first.nrows();
    if n == 0 {
        return 0.0;
    }
    let alt_norm: f64 = first.col(1).iter().map(|v| v.abs()).sum::<f64>() * 2.0 / (3.0 * n as f64);
    if !alt_norm.is_finite() {
        return f64::INFINITY;
    }
    let mut x = first.subcols(0, 1).to_owned();
    let mut xi = Mat::<f64>::zeros(n, 1);
    let mut estimate = 0.0;
    let mut last_j = usize::MAX;
    for iter in 0..5 {
        if iter > 0 {
            solve(x.as_mut());
        }
        let norm: f64 = x.col(0).iter().map(|v| v.abs()).sum();
        if !norm.is_finite() {
            return f64::INFINITY;
        }
        if iter > 0 && norm <= estimate {
            break;
        }
        estimate = norm;
        for i in 0..n {
            xi[(i, 0)] = if x[(i, 0)] >= 0.0 { 1.0 } else { -1.0 };
        }
        solve_t(xi.as_mut());
        let (j, zj) = (0..n)
            .map(|i| (i, xi[(i, 0)].abs()))
            .fold(
                (0, -1.0),
                |best, cur| if cur.1 > best.1 { cur } else { best },
            );
        let ztx: f64 = (0..n).map(|i| xi[(i, 0)] * x[(i, 0)]).sum();
        if iter > 0 && (zj <= ztx.abs() || j == last_j) {
            break;
        }
        last_j = j;
        x.fill(0.0);
        x[(j, 0)] = 1.0;
    }
    estimate.max(alt_norm)
}

pub(crate) use crate::kernels::ice::triangular_condition_ice;
pub(crate) use crate::kernels::sums::{Summand, interleaved_sums};

#[cfg(test)]
mod tests {
    use super::*;
    use faer::linalg::solvers::{DenseSolveCore, Solve};

    #[test]
    fn estimate_matches_exact_inverse_norm_on_small_matrices() {
        // A fixed ill-conditioned matrix: Hilbert 6×6, ‖H⁻¹‖₁ = 2.9e7 (exact inverse known).
        let n = 6;
        let h = Mat::<f64>::from_fn(n, n, |i, j| 1.0 / (i + j + 1) as f64);
        let lu = h.partial_piv_lu();
        let exact = norm1(lu.inverse().as_ref());
        let est = inv_norm1_estimate(
            n,
            |x| {
                let s = lu.solve(x.as_ref());
                let mut x = x;
                x.copy_from(&s);
            },
            |x| {
                let s = lu.solve_transpose(x.as_ref());
                let mut x = x;
                x.copy_from(&s);
            },
        );
        assert!(
            est <= exact * (1.0 + 1e-8),
            "estimate {est} exceeds exact {exact}"
        );
        assert!(est >= exact / 3.0, "estimate {est} far below exact {exact}");
    }
}
