//! A dense, allocation-free QP solver for the receding-horizon step: the dual active-set
//! method of Goldfarb and Idnani (1983), "A numerically stable dual method for solving
//! strictly convex quadratic programs", *Math. Programming* 27, 1–33.
//!
//! Why hand-written: the constrained GPC QP is small and dense (tens of variables, about a
//! hundred rows) and changes only in `q` and `b` from step to step. An interior-point method
//! (Clarabel) pays 15–20 factorisations of the whole KKT system on every step; the dual
//! method starts at the unconstrained optimum, which the controller already has, and adds
//! only the rows that bind, each for `O(n²)` work. It is the method embedded MPC uses
//! (quadprog, QuadProg++, Bemporad's and Ferreau's MPC work). The one pure-Rust crate with it
//! (`quadprog`, 0.0.x) is GPL-2.0 and allocates on every call, so it cannot serve a
//! real-time step in a permissively licensed library.
//!
//! The problem is `min ½xᵀPx + qᵀx  s.t.  Ax ≤ b` with `P` symmetric positive definite.
//! The invariants are those of the paper: with `P = LLᵀ` and `J = L⁻ᵀQ` for an orthogonal
//! `Q`, `JᵀN = [R; 0]` for the active rows' normals `N` (`R` upper triangular); the
//! primal step direction is `J₂J₂ᵀn` and the dual one `R⁻¹J₁ᵀn`. Rows are added and
//! dropped by Givens rotations.

use faer::Mat;
use faer::reborrow::ReborrowMut;

/// Why a dual active-set solve did not return an optimum.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum DualQpError {
    /// The Hessian is not symmetric positive definite.
    #[error("the QP's Hessian is not positive definite")]
    NotPositiveDefinite,
    /// A vector of the wrong length was given.
    #[error("{what} has {found} entries, expected {expected}")]
    Dimension {
        /// Which vector.
        what: &'static str,
        /// Entries expected.
        expected: usize,
        /// Entries given.
        found: usize,
    },
    /// No point satisfies the rows (a violated row cannot be satisfied without dropping
    /// one that must hold).
    #[error("the QP is infeasible")]
    Infeasible,
    /// The iteration cap was reached.
    #[error("no optimum within {0} iterations")]
    IterationLimit(usize),
    /// A NaN or ±inf appeared in the data or the iterates.
    #[error("a non-finite value appeared")]
    NotFinite,
}

/// The dual active-set solver, set up once for a fixed `P` and `A`; each
/// [`DualActiveSet::solve`] takes new `q` and `b` and allocates nothing.
///
/// ```
/// use faer::mat;
/// use gpc_core::control::DualActiveSet;
/// // min ½(x² + y²) + x  s.t.  x + 2y ≥ 1, i.e. −x − 2y ≤ −1.
/// let p = mat![[1.0, 0.0], [0.0, 1.0]];
/// let a = mat![[-1.0, -2.0]];
/// let mut qp = DualActiveSet::new(p.as_ref(), a.as_ref()).unwrap();
/// qp.solve(&[1.0, 0.0], &[-1.0], 20, 1e-12).unwrap();
/// assert!((qp.solution()[0] + 0.6).abs() < 1e-12 && (qp.solution()[1] - 0.8).abs() < 1e-12);
/// assert_eq!(qp.active(), &[0]);
/// ```
pub struct DualActiveSet {
    n: usize,
    rows: usize,
    /// `L⁻ᵀ`, `n × n` column-major: the starting `J`.
    j0: Vec<f64>,
    /// The dense rows of `A` (more than a quarter of their entries nonzero), column-major
    /// `dense.len() × n`, for `Ax` by columns.
    a_dense: Vec<f64>,
    /// Indices of the dense rows.
    dense: Vec<usize>,
    /// The other rows (box, rate and slack rows: one or two entries) as `(row, column,
    /// value)` triplets: their products cost one multiply per entry.
    sparse: Vec<(usize, usize, f64)>,
    /// Per row: `Some(column)` when the row is a single unit entry `±e_j`, its sign in
    /// `unit_sign`, so `Jᵀa` is a row of `J`.
    unit: Vec<Option<usize>>,
    unit_sign: Vec<f64>,
    /// `Aᵀ`, `n × rows`: row `i` of `A` is column `i`, contiguous.
    at: Mat<f64>,
    /// `‖a_i‖` per row, for scale-free violation tests.
    row_norm: Vec<f64>,
    /// `J`, `n × n` column-major (columns are rotated in pairs).
    j: Vec<f64>,
    /// `R`, upper triangular, `n × n` column-major.
    r: Vec<f64>,
    x: Vec<f64>,
    d: Vec<f64>,
    z: Vec<f64>,
    /// `A_dense x`, workspace.
    z_rows: Vec<f64>,
    rv: Vec<f64>,
    /// Multipliers of the active rows, in `active` order (one spare for the row being
    /// added).
    u: Vec<f64>,
    active: Vec<usize>,
    is_active: Vec<bool>,
    s: Vec<f64>,
    iterations: usize,
    /// `n × n` column-major: the Cholesky factor of a new `P` ([`DualActiveSet::set_hessian`]).
    factor: Vec<f64>,
    /// faer's Cholesky scratch, sized once.
    chol_mem: faer::dyn_stack::MemBuffer,
}

impl std::fmt::Debug for DualActiveSet {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("DualActiveSet")
            .field("variables", &self.n)
            .field("rows", &self.rows)
            .field("active", &self.active)
            .finish_non_exhaustive()
    }
}

/// A Givens rotation `(c, s)` taking `(a, b)` to `(hypot(a, b), 0)`.
fn givens(a: f64, b: f64) -> (f64, f64, f64) {
    // √(a² + b²) unless it would overflow or underflow (libm's hypot is several times
    // slower and the rotation is in the inner loop).
    let h2 = a * a + b * b;
    let h = if h2.is_normal() {
        h2.sqrt()
    } else {
        a.hypot(b)
    };
    if h == 0.0 {
        (1.0, 0.0, 0.0)
    } else {
        (a / h, b / h, h)
    }
}

/// Rotates columns `i < k` of the column-major `n`-row matrix `m`:
/// `(m_i, m_k) ← (c m_i + s m_k, −s m_i + c m_k)`.
fn rotate_cols(m: &mut [f64], n: usize, i: usize, k: usize, c: f64, s: f64) {
    let (left, right) = m.split_at_mut(k * n);
    let (ci, ck) = (&mut left[i * n..(i + 1) * n], &mut right[..n]);
    for (a, b) in ci.iter_mut().zip(ck.iter_mut()) {
        let (u, v) = (*a, *b);
        *a = c * u + s * v;
        *b = -s * u + c * v;
    }
}

/// `out = W v` for a column-major `W` of `rows` rows: one axpy per column (contiguous,
/// vectorised by the compiler; faer's product costs more than the work at these sizes).
fn axpy_cols(w: &[f64], rows: usize, v: &[f64], out: &mut [f64]) {
    out.iter_mut().for_each(|o| *o = 0.0);
    if rows == 0 {
        return;
    }
    for (col, &vj) in w.chunks_exact(rows).zip(v) {
        if vj != 0.0 {
            for (o, a) in out.iter_mut().zip(col) {
                *o += a * vj;
            }
        }
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    // Four partial sums, so the compiler can vectorise (it may not reorder one sum).
    let mut acc = [0.0f64; 4];
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let tail: f64 = ca
        .remainder()
        .iter()
        .zip(cb.remainder())
        .map(|(x, y)| x * y)
        .sum();
    for (x, y) in ca.zip(cb) {
        for l in 0..4 {
            acc[l] += x[l] * y[l];
        }
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
}

impl DualActiveSet {
    /// Sets up the solver for `min ½xᵀPx + qᵀx, Ax ≤ b` (`P`: `n × n`, `A`: `rows × n`).
    ///
    /// # Errors
    /// `P` not square, `A` of another width, a non-finite entry, or `P` not positive
    /// definite.
    pub fn new(p: faer::MatRef<'_, f64>, a: faer::MatRef<'_, f64>) -> Result<Self, DualQpError> {
        let n = p.nrows();
        if p.ncols() != n {
            return Err(DualQpError::Dimension {
                what: "P's columns",
                expected: n,
                found: p.ncols(),
            });
        }
        if a.ncols() != n {
            return Err(DualQpError::Dimension {
                what: "A's columns",
                expected: n,
                found: a.ncols(),
            });
        }
        let finite = |m: faer::MatRef<'_, f64>| {
            (0..m.ncols()).all(|j| (0..m.nrows()).all(|i| m[(i, j)].is_finite()))
        };
        if !finite(p) || !finite(a) {
            return Err(DualQpError::NotFinite);
        }
        let llt = p
            .llt(faer::Side::Lower)
            .map_err(|_| DualQpError::NotPositiveDefinite)?;
        // J₀ = L⁻ᵀ: solve Lᵀ J₀ = I.
        let mut j0m = Mat::<f64>::identity(n, n);
        faer::linalg::triangular_solve::solve_upper_triangular_in_place(
            llt.L().transpose(),
            j0m.as_mut(),
            faer::Par::Seq,
        );
        let j0: Vec<f64> = (0..n)
            .flat_map(|c| (0..n).map(move |r| (r, c)))
            .map(|(r, c)| j0m[(r, c)])
            .collect();
        let rows = a.nrows();
        let at = a.transpose().to_owned();
        let row_norm = (0..rows).map(|i| at.col(i).norm_l2()).collect();
        let nnz = |i: usize| at.col(i).iter().filter(|v| **v != 0.0).count();
        let dense: Vec<usize> = (0..rows).filter(|&i| 4 * nnz(i) > n).collect();
        let a_dense = (0..n)
            .flat_map(|c| dense.iter().map(move |&r| (r, c)))
            .map(|(r, c)| a[(r, c)])
            .collect();
        let mut sparse = Vec::new();
        let mut unit = vec![None; rows];
        let mut unit_sign = vec![0.0; rows];
        for i in (0..rows).filter(|&i| 4 * nnz(i) <= n) {
            for c in 0..n {
                let v = a[(i, c)];
                if v != 0.0 {
                    sparse.push((i, c, v));
                }
            }
            if nnz(i) == 1 {
                let c = (0..n).find(|&c| a[(i, c)] != 0.0).unwrap_or(0);
                if a[(i, c)].abs() == 1.0 {
                    unit[i] = Some(c);
                    unit_sign[i] = a[(i, c)];
                }
            }
        }
        Ok(Self {
            n,
            rows,
            j: j0.clone(),
            j0,
            a_dense,
            dense,
            sparse,
            unit,
            unit_sign,
            at,
            row_norm,
            r: vec![0.0; n * n],
            x: vec![0.0; n],
            d: vec![0.0; n],
            z: vec![0.0; n],
            z_rows: vec![0.0; rows],
            rv: vec![0.0; n],
            u: vec![0.0; n + 1],
            active: Vec::with_capacity(n),
            is_active: vec![false; rows],
            s: vec![0.0; rows],
            iterations: 0,
            factor: vec![0.0; n * n],
            chol_mem: faer::dyn_stack::MemBuffer::new(
                faer::linalg::cholesky::llt::factor::cholesky_in_place_scratch::<f64>(
                    n,
                    faer::Par::Seq,
                    Default::default(),
                ),
            ),
        })
    }

    /// Replaces `P` (same size, `A` kept) without allocating: a law whose Hessian changes
    /// every step (a bilinear prediction re-linearised) sets it up once and refactors here.
    ///
    /// ```
    /// use faer::mat;
    /// use gpc_core::control::DualActiveSet;
    /// let a = mat![[-1.0, -2.0]];
    /// let mut qp = DualActiveSet::new(mat![[1.0, 0.0], [0.0, 1.0]].as_ref(), a.as_ref()).unwrap();
    /// // min ½(2x² + 2y²) + x  s.t.  x + 2y ≥ 1: x = −0.2, y = 0.6.
    /// qp.set_hessian(mat![[2.0, 0.0], [0.0, 2.0]].as_ref()).unwrap();
    /// qp.solve(&[1.0, 0.0], &[-1.0], 20, 1e-12).unwrap();
    /// assert!((qp.solution()[0] + 0.2).abs() < 1e-12 && (qp.solution()[1] - 0.6).abs() < 1e-12);
    /// ```
    ///
    /// # Errors
    /// `P` of another size, a non-finite entry, or `P` not positive definite; the solver
    /// keeps its previous `P` then.
    pub fn set_hessian(&mut self, p: faer::MatRef<'_, f64>) -> Result<(), DualQpError> {
        let n = self.n;
        if p.nrows() != n || p.ncols() != n {
            return Err(DualQpError::Dimension {
                what: "P's rows and columns",
                expected: n,
                found: if p.nrows() == n { p.ncols() } else { p.nrows() },
            });
        }
        let mut l = faer::MatMut::from_column_major_slice_mut(&mut self.factor, n, n);
        for c in 0..n {
            for r in 0..n {
                let v = p[(r, c)];
                if !v.is_finite() {
                    return Err(DualQpError::NotFinite);
                }
                l[(r, c)] = v;
            }
        }
        faer::linalg::cholesky::llt::factor::cholesky_in_place(
            l.rb_mut(),
            Default::default(),
            faer::Par::Seq,
            faer::dyn_stack::MemStack::new(&mut self.chol_mem),
            Default::default(),
        )
        .map_err(|_| DualQpError::NotPositiveDefinite)?;
        // J₀ = L⁻ᵀ: solve Lᵀ J₀ = I (only the lower triangle of `factor` holds L).
        let mut j0 = faer::MatMut::from_column_major_slice_mut(&mut self.j0, n, n);
        for c in 0..n {
            for r in 0..n {
                j0[(r, c)] = if r == c { 1.0 } else { 0.0 };
            }
        }
        let l = faer::MatRef::from_column_major_slice(&self.factor, n, n);
        faer::linalg::triangular_solve::solve_upper_triangular_in_place(
            l.transpose(),
            j0,
            faer::Par::Seq,
        );
        Ok(())
    }

    /// Number of variables.
    #[must_use]
    pub fn n_variables(&self) -> usize {
        self.n
    }

    /// Number of rows of `A`.
    #[must_use]
    pub fn n_rows(&self) -> usize {
        self.rows
    }

    /// The last solution.
    #[must_use]
    pub fn solution(&self) -> &[f64] {
        &self.x
    }

    /// The rows active at the last solution (indices into `A`'s rows).
    #[must_use]
    pub fn active(&self) -> &[usize] {
        &self.active
    }

    /// The multipliers (≥ 0) of [`DualActiveSet::active`], in the same order.
    #[must_use]
    pub fn multipliers(&self) -> &[f64] {
        &self.u[..self.active.len()]
    }

    /// Add and drop steps of the last solve.
    #[must_use]
    pub fn iterations(&self) -> usize {
        self.iterations
    }

    /// Solves for the given linear term and right-hand side. Rows with `b_i = +∞` never
    /// bind. A row counts as met when `a_iᵀx − b_i ≤ tol·max(1, ‖a_i‖·‖x‖∞, |b_i|)`.
    ///
    /// # Errors
    /// Wrong lengths, non-finite data or iterates, an infeasible QP, or more than
    /// `max_iter` add/drop steps.
    pub fn solve(
        &mut self,
        q: &[f64],
        b: &[f64],
        max_iter: usize,
        tol: f64,
    ) -> Result<(), DualQpError> {
        self.check_inputs(q, b)?;
        let n = self.n;
        self.iterations = 0;
        self.active.clear();
        self.is_active.iter_mut().for_each(|v| *v = false);
        self.j.copy_from_slice(&self.j0);
        // The unconstrained optimum x = −P⁻¹q = −J₀J₀ᵀq.
        for (k, dk) in self.d.iter_mut().enumerate() {
            *dk = -dot(&self.j0[k * n..(k + 1) * n], q);
        }
        axpy_cols(&self.j0, n, &self.d, &mut self.x);
        loop {
            // Step 1: the most violated row (scaled by its norm), if any.
            let worst = self.most_violated(b, tol)?;
            let Some((p, _)) = worst else {
                return if self.x.iter().all(|v| v.is_finite()) {
                    Ok(())
                } else {
                    Err(DualQpError::NotFinite)
                };
            };
            // u⁺ = [u; 0]
            let mut qa = self.active.len();
            self.u[qa] = 0.0;
            // Step 2: move until row p holds (in the paper's `nᵀx ≥ b'` form the normal
            // is `−a_p`; the sign is folded into the directions below).
            loop {
                self.iterations += 1;
                if self.iterations > max_iter {
                    return Err(DualQpError::IterationLimit(max_iter));
                }
                let ap = self.at.col(p).try_as_col_major().map(|c| c.as_slice());
                let Some(ap) = ap else {
                    return Err(DualQpError::NotFinite);
                };
                // d = Jᵀ a_p (a row of J for a unit row)
                if let Some(v) = self.unit[p] {
                    let sg = self.unit_sign[p];
                    for (k, dk) in self.d.iter_mut().enumerate() {
                        *dk = sg * self.j[k * n + v];
                    }
                } else {
                    for (k, dk) in self.d.iter_mut().enumerate() {
                        *dk = dot(&self.j[k * n..(k + 1) * n], ap);
                    }
                }
                // z = J₂ d₂: the primal direction that raises a_pᵀx; the step goes along −z.
                axpy_cols(&self.j[qa * n..], n, &self.d[qa..], &mut self.z);
                // r = R⁻¹ d₁, by columns of R (contiguous, no serial chain).
                self.rv[..qa].copy_from_slice(&self.d[..qa]);
                for i in (0..qa).rev() {
                    let ri = self.rv[i] / self.r[i * n + i];
                    self.rv[i] = ri;
                    let col = &self.r[i * n..i * n + i];
                    for (v, c) in self.rv[..i].iter_mut().zip(col) {
                        *v -= c * ri;
                    }
                }
                // Partial (dual) step: the largest keeping the multipliers ≥ 0.
                let mut t1 = f64::INFINITY;
                let mut drop = usize::MAX;
                for k in 0..qa {
                    if self.rv[k] > 0.0 {
                        let t = self.u[k] / self.rv[k];
                        if t < t1 {
                            t1 = t;
                            drop = k;
                        }
                    }
                }
                // Full (primal) step: to meet row p exactly.
                let d2 = dot(&self.d[qa..], &self.d[qa..]);
                let dall = d2 + dot(&self.d[..qa], &self.d[..qa]);
                let zn = if d2 > 1e-24 * dall.max(f64::MIN_POSITIVE) {
                    d2
                } else {
                    0.0
                };
                let viol = dot(ap, &self.x) - b[p];
                let t2 = if zn > 0.0 { viol / zn } else { f64::INFINITY };
                let t = t1.min(t2);
                if !t.is_finite() {
                    return Err(if t.is_nan() {
                        DualQpError::NotFinite
                    } else {
                        DualQpError::Infeasible
                    });
                }
                if zn > 0.0 {
                    for (xv, zv) in self.x.iter_mut().zip(&self.z) {
                        *xv -= t * zv;
                    }
                }
                for k in 0..qa {
                    self.u[k] -= t * self.rv[k];
                }
                self.u[qa] += t;
                if t2 <= t1 {
                    // Full step: row p joins the active set.
                    self.add(p, qa);
                    break;
                }
                // Partial step: drop the row whose multiplier reached zero, retry p.
                self.remove(drop, qa);
                qa -= 1;
                if !self.u[..=qa].iter().all(|v| v.is_finite()) {
                    return Err(DualQpError::NotFinite);
                }
            }
        }
    }

    /// The inputs' sizes and finiteness.
    fn check_inputs(&self, q: &[f64], b: &[f64]) -> Result<(), DualQpError> {
        let (n, rows) = (self.n, self.rows);
        if q.len() != n {
            return Err(DualQpError::Dimension {
                what: "q",
                expected: n,
                found: q.len(),
            });
        }
        if b.len() != rows {
            return Err(DualQpError::Dimension {
                what: "b",
                expected: rows,
                found: b.len(),
            });
        }
        if q.iter().any(|v| !v.is_finite())
            || b.iter().any(|v| v.is_nan() || *v == f64::NEG_INFINITY)
        {
            return Err(DualQpError::NotFinite);
        }
        Ok(())
    }

    /// The inactive row most violated by `x` (violation over the row's norm) and that
    /// ratio, or `None` when every row holds within `tol`.
    fn most_violated(&mut self, b: &[f64], tol: f64) -> Result<Option<(usize, f64)>, DualQpError> {
        let rows = self.rows;
        let xmax = self.x.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        self.product_ax();
        let mut worst: Option<(usize, f64)> = None;
        for i in 0..rows {
            if self.is_active[i] || b[i] == f64::INFINITY {
                continue;
            }
            let viol = self.s[i] - b[i];
            let norm = self.row_norm[i];
            let thresh = tol * 1f64.max(norm * xmax).max(b[i].abs());
            if viol > thresh {
                if norm == 0.0 {
                    // A zero row with b < 0: nothing can satisfy it.
                    return Err(DualQpError::Infeasible);
                }
                let scaled = viol / norm;
                if worst.is_none_or(|w| scaled > w.1) {
                    worst = Some((i, scaled));
                }
            }
        }
        Ok(worst)
    }

    /// `s = A x`: the dense rows by columns, the others entry by entry.
    fn product_ax(&mut self) {
        let nd = self.dense.len();
        axpy_cols(&self.a_dense, nd, &self.x, &mut self.z_rows);
        for (r, &i) in self.dense.iter().enumerate() {
            self.s[i] = self.z_rows[r];
        }
        for &(i, _, _) in &self.sparse {
            self.s[i] = 0.0;
        }
        for &(i, c, v) in &self.sparse {
            self.s[i] += v * self.x[c];
        }
    }

    /// Adds row `p` as active row number `qa`, with `d = Jᵀa_p` in `self.d`.
    fn add(&mut self, p: usize, qa: usize) {
        let n = self.n;
        for k in (qa + 1..n).rev() {
            let (c, s, h) = givens(self.d[k - 1], self.d[k]);
            if s != 0.0 {
                self.d[k - 1] = h;
                self.d[k] = 0.0;
                rotate_cols(&mut self.j, n, k - 1, k, c, s);
            }
        }
        self.r[qa * n..qa * n + qa + 1].copy_from_slice(&self.d[..=qa]);
        self.active.push(p);
        self.is_active[p] = true;
    }

    /// Drops active row number `l` of `qa`, restoring `R`'s triangle by rotations that
    /// are applied to `J` as well.
    fn remove(&mut self, l: usize, qa: usize) {
        let n = self.n;
        let row = self.active.remove(l);
        self.is_active[row] = false;
        for k in l..qa - 1 {
            self.u[k] = self.u[k + 1];
            // New column k = old column k + 1 (its rows 0..=k+1).
            self.r.copy_within((k + 1) * n..(k + 1) * n + k + 2, k * n);
        }
        // Keep u⁺'s last entry (the multiplier of the row being added) in place.
        self.u[qa - 1] = self.u[qa];
        for k in l..qa - 1 {
            let (c, s, h) = givens(self.r[k * n + k], self.r[k * n + k + 1]);
            if s == 0.0 {
                continue;
            }
            self.r[k * n + k] = h;
            self.r[k * n + k + 1] = 0.0;
            for col in k + 1..qa - 1 {
                let (a, b) = (self.r[col * n + k], self.r[col * n + k + 1]);
                self.r[col * n + k] = c * a + s * b;
                self.r[col * n + k + 1] = -s * a + c * b;
            }
            rotate_cols(&mut self.j, n, k, k + 1, c, s);
        }
    }
}
