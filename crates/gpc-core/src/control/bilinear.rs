//! Bilinear GPC (bGPC, `docs/design.md` §7.4): the prediction is polynomial in the
//! future commands, solved each step by Gauss–Newton (default) or with frozen coupling.

use super::controller::{History, check_signal};
use super::design::gain_matrix;
use super::prediction::{BeyondControlHorizon, PredictionMatrices};
use super::settings::{GpcSettings, WarmUp};
use crate::error::ControlError;
use crate::model::ArxModel;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt::factor::{cholesky_in_place, cholesky_in_place_scratch};
use faer::linalg::matmul::matmul;
use faer::linalg::triangular_solve::{
    solve_lower_triangular_in_place, solve_unit_lower_triangular_in_place,
    solve_upper_triangular_in_place,
};
use faer::reborrow::ReborrowMut;
use faer::{Accum, Mat, Par};
use serde::{Deserialize, Serialize};

/// How the bilinear problem is solved at each step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum BilinearMethod {
    /// Gauss–Newton on the exact polynomial prediction (`docs/design.md` §7.4 c), warm-started
    /// from the previous solution shifted by one step. The default.
    #[default]
    GaussNewton,
    /// Frozen coupling (`docs/design.md` §7.4 a): the future outputs inside `w_f` are replaced by
    /// the previous step's prediction shifted (at the first step, `y(t−1)` held), which
    /// makes the law linear; `fixed_point_iterations > 0` repeats it (§7.4 b).
    FrozenCoupling {
        /// Extra passes `ŷ ← y_f(u_f)` (0: plain frozen coupling).
        fixed_point_iterations: usize,
    },
}

/// Settings of a bGPC controller.
///
/// ```
/// use gpc_core::control::BilinearSettings;
/// let s = BilinearSettings::default();
/// assert_eq!(s.max_iterations, 5);
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BilinearSettings {
    /// Horizons, weights and warm-up as for linear GPC (the variant is ignored: bGPC is
    /// the implicit-disturbance law with bilinear terms, as in the report).
    pub gpc: GpcSettings,
    /// Solution method. Default Gauss–Newton.
    pub method: BilinearMethod,
    /// Iteration cap. Default 5 (`docs/design.md` §7.4 c).
    pub max_iterations: usize,
    /// Convergence: the iteration stops when `‖δu_f‖ ≤ tolerance·(1 + ‖u_f‖)` or the cost
    /// falls by less than `tolerance²` relative. Default `1e-4`: Gauss–Newton converges
    /// linearly on this non-zero-residual problem, and no actuator resolves its command
    /// more finely than 0.01 %.
    pub tolerance: f64,
}

impl Default for BilinearSettings {
    fn default() -> Self {
        Self {
            gpc: GpcSettings::default(),
            method: BilinearMethod::GaussNewton,
            max_iterations: 5,
            tolerance: 1e-4,
        }
    }
}

/// What a bGPC step did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BilinearStatus {
    /// The bilinear problem was solved within the tolerance in this many iterations.
    Converged {
        /// Gauss–Newton or fixed-point iterations used.
        iterations: usize,
    },
    /// Frozen coupling without fixed-point iterations (one linear solve, nothing to
    /// converge).
    Frozen,
    /// No convergence within the cap: the linear law (bilinear future terms dropped, past
    /// ones kept) was applied instead.
    FellBack,
    /// Warm-up: zero command.
    WarmUp,
}

/// A bilinear GPC controller (`docs/design.md` §7.4), `step` allocation-free.
///
/// With all `η = 0` it reproduces linear GPC exactly (`docs/design.md` §7.4).
#[derive(Debug, Clone)]
pub struct BilinearGpc {
    settings: BilinearSettings,
    pm: PredictionMatrices,
    /// Per-step weights `Q₁`, `R₁` (`Q = I ⊗ Q₁`, `R = I ⊗ R₁`).
    q1: Mat<f64>,
    r1: Mat<f64>,
    /// Linear-law gain `K` (fallback and frozen coupling at `ŷ` with no bilinear future).
    k: Mat<f64>,
    coupling: Vec<usize>,
    hist: History,
    /// Past products `w_p`, oldest first.
    w_p: Vec<f64>,
    u_last: Vec<f64>,
    u: Vec<f64>,
    // scratch, sized once
    f: Mat<f64>,
    u_f: Mat<f64>,
    u_try: Mat<f64>,
    y_f: Mat<f64>,
    y_hat: Mat<f64>,
    w_f: Mat<f64>,
    jac: Mat<f64>,
    lower: Mat<f64>,
    qj: Mat<f64>,
    /// `n × n` column-major: the Gauss–Newton Hessian, then its Cholesky factor.
    hess: Vec<f64>,
    chol: CholScratch,
    grad: Mat<f64>,
    have_solution: bool,
    status: BilinearStatus,
}

impl BilinearGpc {
    /// Designs a bGPC controller for a bilinear model.
    ///
    /// # Errors
    /// Invalid settings, or a model without bilinear terms... a linear model is accepted
    /// (the law is then linear GPC) but one with measured disturbances is not.
    pub fn new(model: &ArxModel, settings: BilinearSettings) -> Result<Self, ControlError> {
        if model.n_disturbances() > 0 {
            return Err(ControlError::Incompatible {
                reason: "bGPC is the implicit-disturbance law: identify the model without measured disturbances".into(),
            });
        }
        if !(settings.tolerance.is_finite() && settings.tolerance > 0.0) {
            return Err(ControlError::InvalidSettings {
                field: "tolerance",
                reason: "must be finite and > 0".into(),
            });
        }
        if settings.max_iterations == 0 {
            return Err(ControlError::InvalidSettings {
                field: "max_iterations",
                reason: "must be at least 1".into(),
            });
        }
        let mut horizons = settings.gpc.horizons;
        horizons.preview = 0;
        let pm = PredictionMatrices::new(model, horizons)?;
        let (m, rc, p) = (model.n_outputs(), model.n_controls(), model.order());
        let (hp, hc) = (horizons.prediction, horizons.control);
        let q1 = settings.gpc.q1.to_matrix("q1", m)?;
        let r1 = settings.gpc.r1.to_matrix("r1", rc)?;
        let n = hc * rc;
        let rows = hp * m;
        let k = gain_matrix(&pm.t, &q1, &r1, hp, hc)?;
        let coupling = model.coupling().to_vec();
        let nw = rc * coupling.len();
        Ok(Self {
            hist: History::new(p, m, rc, 0, 0),
            w_p: vec![0.0; p * nw],
            u_last: vec![0.0; rc],
            u: vec![0.0; rc],
            f: Mat::zeros(rows, 1),
            u_f: Mat::zeros(n, 1),
            u_try: Mat::zeros(n, 1),
            y_f: Mat::zeros(rows, 1),
            y_hat: Mat::zeros(rows, 1),
            w_f: Mat::zeros(hp * nw, 1),
            jac: Mat::zeros(rows, n),
            lower: Mat::zeros(rows, rows),
            qj: Mat::zeros(rows, n),
            hess: vec![0.0; n * n],
            chol: CholScratch::new(n),
            grad: Mat::zeros(n, 1),
            q1,
            r1,
            k,
            coupling,
            pm,
            settings,
            have_solution: false,
            status: BilinearStatus::WarmUp,
        })
    }

    /// Status of the last step.
    #[must_use]
    pub fn status(&self) -> BilinearStatus {
        self.status
    }

    /// The prediction matrices (with `T_w`, `B_w`).
    #[must_use]
    pub fn prediction(&self) -> &PredictionMatrices {
        &self.pm
    }

    /// The predicted outputs `y_f` (`h_p·m`) for the last [`BilinearGpc::future_commands`].
    #[must_use]
    pub fn predicted_outputs(&self) -> &[f64] {
        self.y_f
            .col(0)
            .try_as_col_major()
            .expect("contiguous")
            .as_slice()
    }

    /// The last optimal future command sequence `u_f` (`h_c·r_c`).
    #[must_use]
    pub fn future_commands(&self) -> &[f64] {
        self.u_f
            .col(0)
            .try_as_col_major()
            .expect("contiguous")
            .as_slice()
    }

    /// Index of the command block applied at future step `j` (`None`: zero command).
    fn block_of(&self, j: usize) -> Option<usize> {
        block_index(&self.pm.horizons, j)
    }

    /// `y_f(u)` by forward substitution (`docs/design.md` §6.4), storing the products in `w_f`:
    /// once `y(t+j)` is final, `w(t+j)` follows and feeds the later rows through the
    /// columns of `T_w` (column-oriented, so every access is a contiguous slice).
    fn predict(&mut self, use_try: bool) {
        let (m, rc) = (self.hist.m, self.hist.rc);
        let hp = self.pm.horizons.prediction;
        let mc = self.coupling.len();
        let nw = rc * mc;
        let rows = hp * m;
        let u = if use_try { &self.u_try } else { &self.u_f };
        matmul(
            self.y_f.as_mut(),
            Accum::Replace,
            self.pm.t.as_ref(),
            u.as_ref(),
            1.0,
            Par::Seq,
        );
        let y = self.y_f.col_as_slice_mut(0);
        for (yv, fv) in y.iter_mut().zip(self.f.col_as_slice(0)) {
            *yv += fv;
        }
        let w = self.w_f.col_as_slice_mut(0);
        let horizons = self.pm.horizons;
        for j in 0..hp {
            let blk = block_index(&horizons, j);
            for jj in 0..rc {
                let uj = blk.map_or(0.0, |b| u[(b * rc + jj, 0)]);
                for (qq, &o) in self.coupling.iter().enumerate() {
                    let e = j * nw + jj * mc + qq;
                    let we = uj * y[j * m + o];
                    w[e] = we;
                    if we != 0.0 {
                        let col = self.pm.tw.col_as_slice(e);
                        for row in (j + 1) * m..rows {
                            y[row] += col[row] * we;
                        }
                    }
                }
            }
        }
    }

    fn cost(&self, use_try: bool) -> f64 {
        let u = if use_try { &self.u_try } else { &self.u_f };
        quad_block(&self.q1, self.y_f.as_ref()) + quad_block(&self.r1, u.as_ref())
    }

    /// Solves `(NᵀQN + R) x = −(NᵀQ e + R u)` for the Gauss–Newton step (or, with
    /// `frozen`, the linear frozen-coupling law `u = −(NᵀQN + R)⁻¹NᵀQ f`) into `u_try`.
    fn normal_step(&mut self, frozen: bool) -> bool {
        let n = self.u_f.nrows();
        mul_block_diag(&self.q1, self.jac.as_ref(), self.qj.as_mut());
        let mut hess = faer::MatMut::from_column_major_slice_mut(&mut self.hess, n, n);
        matmul(
            hess.rb_mut(),
            Accum::Replace,
            self.jac.transpose(),
            self.qj.as_ref(),
            1.0,
            Par::Seq,
        );
        let rc = self.r1.nrows();
        for blk in 0..n / rc {
            for i in 0..rc {
                for j in 0..rc {
                    hess[(blk * rc + i, blk * rc + j)] += self.r1[(i, j)];
                }
            }
        }
        let res = if frozen { &self.f } else { &self.y_f };
        matmul(
            self.grad.as_mut(),
            Accum::Replace,
            self.qj.transpose(),
            res.as_ref(),
            1.0,
            Par::Seq,
        );
        if !frozen {
            for blk in 0..n / rc {
                for i in 0..rc {
                    let mut acc = 0.0;
                    for j in 0..rc {
                        acc += self.r1[(i, j)] * self.u_f[(blk * rc + j, 0)];
                    }
                    self.grad[(blk * rc + i, 0)] += acc;
                }
            }
        }
        let hess = faer::MatMut::from_column_major_slice_mut(&mut self.hess, n, n);
        if cholesky_in_place(
            hess,
            Default::default(),
            Par::Seq,
            MemStack::new(&mut self.chol.buf),
            Default::default(),
        )
        .is_err()
        {
            return false;
        }
        // Only the lower triangle holds the factor; the solves read nothing else.
        let l = faer::MatRef::from_column_major_slice(&self.hess, n, n);
        solve_lower_triangular_in_place(l, self.grad.as_mut(), Par::Seq);
        solve_upper_triangular_in_place(l.transpose(), self.grad.as_mut(), Par::Seq);
        let g = self.grad.col_as_slice(0);
        let u0 = self.u_f.col_as_slice(0);
        let out = self.u_try.col_as_slice_mut(0);
        for i in 0..n {
            out[i] = if frozen { -g[i] } else { u0[i] - g[i] };
        }
        out.iter().all(|v| v.is_finite())
    }

    /// Builds `N = T + T_w W_u S` from `ŷ` (in `y_hat`) and, for Gauss–Newton, the Jacobian
    /// `(I − T_w W_y)⁻¹ N` with `W_y` from the current `u_f`.
    fn jacobian(&mut self, gauss_newton: bool) {
        let (m, rc) = (self.hist.m, self.hist.rc);
        let hp = self.pm.horizons.prediction;
        let mc = self.coupling.len();
        let nw = rc * mc;
        let rows = hp * m;
        self.jac.copy_from(&self.pm.t);
        let yh = self.y_hat.col_as_slice(0);
        for c in 0..hp {
            let Some(b) = self.block_of(c) else { continue };
            // T_w[:, c] (I_rc ⊗ S_c ŷ(t+c)) adds to the columns of command block b.
            for jj in 0..rc {
                let dst = self.jac.col_as_slice_mut(b * rc + jj);
                for (qq, &o) in self.coupling.iter().enumerate() {
                    let yv = yh[c * m + o];
                    if yv == 0.0 {
                        continue;
                    }
                    let col = self.pm.tw.col_as_slice(c * nw + jj * mc + qq);
                    for row in (c + 1) * m..rows {
                        dst[row] += col[row] * yv;
                    }
                }
            }
        }
        if !gauss_newton {
            return;
        }
        // L = I − T_w W_y, unit lower triangular (its unit diagonal is implied).
        self.lower.fill(0.0);
        for c in 0..hp {
            let blk = self.block_of(c);
            for jj in 0..rc {
                let uj = blk.map_or(0.0, |b| self.u_f[(b * rc + jj, 0)]);
                if uj == 0.0 {
                    continue;
                }
                for (qq, &o) in self.coupling.iter().enumerate() {
                    let col = self.pm.tw.col_as_slice(c * nw + jj * mc + qq);
                    let dst = self.lower.col_as_slice_mut(c * m + o);
                    for row in (c + 1) * m..rows {
                        dst[row] -= col[row] * uj;
                    }
                }
            }
        }
        solve_unit_lower_triangular_in_place(self.lower.as_ref(), self.jac.as_mut(), Par::Seq);
    }

    /// One control step: takes `y(t−1)`, returns `u(t)`.
    ///
    /// # Errors
    /// `y_prev` of the wrong length or non-finite; the state is left unchanged then.
    pub fn step(&mut self, y_prev: &[f64]) -> Result<&[f64], ControlError> {
        check_signal("y_prev", y_prev, self.hist.m)?;
        let (p, m, rc) = (self.hist.p, self.hist.m, self.hist.rc);
        let mc = self.coupling.len();
        let nw = rc * mc;
        // w(t−1) = u(t−1) ⊗ S_c y(t−1)
        if nw > 0 {
            self.w_p.copy_within(nw.., 0);
            let at = (p - 1) * nw;
            for jj in 0..rc {
                for (qq, &o) in self.coupling.iter().enumerate() {
                    self.w_p[at + jj * mc + qq] = self.u_last[jj] * y_prev[o];
                }
            }
        }
        self.hist.push(y_prev, &self.u_last, &[], &[]);
        let active = self.hist.seen >= p || self.settings.gpc.warm_up == WarmUp::ZeroHistory;
        if !active {
            self.u.iter_mut().for_each(|v| *v = 0.0);
            self.u_last.iter_mut().for_each(|v| *v = 0.0);
            self.status = BilinearStatus::WarmUp;
            return Ok(&self.u);
        }
        // Free response f = B u_p + A y_p + B_w w_p.
        let (up, yp, wp) = (col(self.hist.u_p()), col(self.hist.y_p()), col(&self.w_p));
        matmul(
            self.f.as_mut(),
            Accum::Replace,
            self.pm.b.as_ref(),
            up,
            1.0,
            Par::Seq,
        );
        matmul(
            self.f.as_mut(),
            Accum::Add,
            self.pm.a.as_ref(),
            yp,
            1.0,
            Par::Seq,
        );
        if !self.w_p.is_empty() {
            matmul(
                self.f.as_mut(),
                Accum::Add,
                self.pm.bw.as_ref(),
                wp,
                1.0,
                Par::Seq,
            );
        }
        self.status = match self.settings.method {
            BilinearMethod::GaussNewton => self.gauss_newton(),
            BilinearMethod::FrozenCoupling {
                fixed_point_iterations,
            } => self.frozen(fixed_point_iterations, y_prev),
        };
        // The fallback goes to the output only: `u_f` keeps the last iterate, the better
        // warm start for the next step.
        let applied = if self.status == BilinearStatus::FellBack {
            matmul(
                self.u_try.as_mut(),
                Accum::Replace,
                self.k.as_ref(),
                self.f.as_ref(),
                1.0,
                Par::Seq,
            );
            &self.u_try
        } else {
            &self.u_f
        };
        for i in 0..rc {
            self.u[i] = applied[(i, 0)];
        }
        self.have_solution = true;
        self.u_last.copy_from_slice(&self.u);
        let _ = m;
        Ok(&self.u)
    }

    /// Warm start: the previous solution shifted by one step.
    fn shift_previous(&mut self) {
        let rc = self.hist.rc;
        let n = self.u_f.nrows();
        if !self.have_solution {
            self.u_f.fill(0.0);
            return;
        }
        for i in 0..n - rc {
            self.u_f[(i, 0)] = self.u_f[(i + rc, 0)];
        }
        let hold = self.pm.horizons.beyond_control == BeyondControlHorizon::Hold;
        for i in n - rc..n {
            if !hold {
                self.u_f[(i, 0)] = 0.0;
            }
        }
    }

    fn gauss_newton(&mut self) -> BilinearStatus {
        self.shift_previous();
        let tol = self.settings.tolerance;
        self.predict(false);
        let mut j0 = self.cost(false);
        for it in 1..=self.settings.max_iterations {
            // Here `y_f` is the prediction for `u_f` and `j0` its cost.
            self.y_hat.copy_from(&self.y_f);
            self.jacobian(true);
            if !self.normal_step(false) {
                return BilinearStatus::FellBack;
            }
            // Backtracking on the exact cost.
            let mut step_norm = 0.0;
            let mut accepted = false;
            let mut j_new = j0;
            for _ in 0..6 {
                self.predict(true);
                let j1 = self.cost(true);
                if j1 <= j0 * (1.0 + 1e-14) + 1e-300 {
                    j_new = j1;
                    step_norm = (0..self.u_f.nrows())
                        .map(|i| (self.u_try[(i, 0)] - self.u_f[(i, 0)]).powi(2))
                        .sum::<f64>()
                        .sqrt();
                    std::mem::swap(&mut self.u_f, &mut self.u_try);
                    accepted = true;
                    break;
                }
                for i in 0..self.u_f.nrows() {
                    self.u_try[(i, 0)] = 0.5 * (self.u_try[(i, 0)] + self.u_f[(i, 0)]);
                }
            }
            if !accepted {
                // No descent along the Gauss–Newton direction: a stationary point.
                self.predict(false);
                return BilinearStatus::Converged { iterations: it };
            }
            let unorm = self.u_f.norm_l2();
            if step_norm <= tol * (1.0 + unorm) || j0 - j_new <= tol * tol * j_new {
                return BilinearStatus::Converged { iterations: it };
            }
            j0 = j_new;
        }
        BilinearStatus::FellBack
    }

    fn frozen(&mut self, passes: usize, y_prev: &[f64]) -> BilinearStatus {
        let m = self.hist.m;
        let hp = self.pm.horizons.prediction;
        // ŷ: previous frozen prediction shifted, or y(t−1) held.
        if self.have_solution {
            for j in 0..hp {
                for a in 0..m {
                    let src = (j + 1).min(hp - 1);
                    self.y_hat[(j * m + a, 0)] = self.y_f[(src * m + a, 0)];
                }
            }
        } else {
            for j in 0..hp {
                for a in 0..m {
                    self.y_hat[(j * m + a, 0)] = y_prev[a];
                }
            }
        }
        let tol = self.settings.tolerance;
        for it in 0..=passes {
            self.jacobian(false);
            if !self.normal_step(true) {
                return BilinearStatus::FellBack;
            }
            std::mem::swap(&mut self.u_f, &mut self.u_try);
            // y_f = T_eff u_f + f
            matmul(
                self.y_f.as_mut(),
                Accum::Replace,
                self.jac.as_ref(),
                self.u_f.as_ref(),
                1.0,
                Par::Seq,
            );
            self.y_f += &self.f;
            let change = (&self.y_f - &self.y_hat).norm_l2();
            let scale = 1.0 + self.y_f.norm_l2();
            self.y_hat.copy_from(&self.y_f);
            if passes == 0 {
                return BilinearStatus::Frozen;
            }
            if change <= tol * scale {
                return BilinearStatus::Converged { iterations: it + 1 };
            }
        }
        BilinearStatus::FellBack
    }

    /// Forgets all history.
    pub fn reset(&mut self) {
        self.hist.reset();
        self.w_p.iter_mut().for_each(|v| *v = 0.0);
        self.u_last.iter_mut().for_each(|v| *v = 0.0);
        self.u_f.fill(0.0);
        self.have_solution = false;
        self.status = BilinearStatus::WarmUp;
    }

    /// Records the command actually applied over the last period.
    ///
    /// # Errors
    /// Wrong length or a non-finite entry.
    pub fn set_applied(&mut self, u: &[f64]) -> Result<(), ControlError> {
        check_signal("applied command", u, self.u_last.len())?;
        self.u_last.copy_from_slice(u);
        Ok(())
    }
}

/// Scratch memory of faer's Cholesky, sized once (cloning sizes a new one).
struct CholScratch {
    n: usize,
    buf: MemBuffer,
}

impl CholScratch {
    fn new(n: usize) -> Self {
        Self {
            n,
            buf: MemBuffer::new(cholesky_in_place_scratch::<f64>(
                n,
                Par::Seq,
                Default::default(),
            )),
        }
    }
}

impl Clone for CholScratch {
    fn clone(&self) -> Self {
        Self::new(self.n)
    }
}

impl std::fmt::Debug for CholScratch {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "CholScratch({})", self.n)
    }
}

/// `xᵀ (I ⊗ W) x` for a column `x` of whole blocks.
fn quad_block(w: &Mat<f64>, x: faer::MatRef<'_, f64>) -> f64 {
    let b = w.nrows();
    let mut acc = 0.0;
    for blk in 0..x.nrows() / b {
        for i in 0..b {
            let xi = x[(blk * b + i, 0)];
            for j in 0..b {
                acc += xi * w[(i, j)] * x[(blk * b + j, 0)];
            }
        }
    }
    acc
}

/// `dst = (I ⊗ W) src`, one small GEMM per block row.
fn mul_block_diag(w: &Mat<f64>, src: faer::MatRef<'_, f64>, mut dst: faer::MatMut<'_, f64>) {
    let b = w.nrows();
    for blk in 0..src.nrows() / b {
        matmul(
            dst.rb_mut().subrows_mut(blk * b, b),
            Accum::Replace,
            w.as_ref(),
            src.subrows(blk * b, b),
            1.0,
            Par::Seq,
        );
    }
}

/// Index of the command block applied at future step `j` (`None`: zero command).
fn block_index(h: &super::prediction::Horizons, j: usize) -> Option<usize> {
    if j < h.control {
        Some(j)
    } else if h.beyond_control == BeyondControlHorizon::Hold {
        Some(h.control - 1)
    } else {
        None
    }
}

/// A slice as a column view.
fn col(x: &[f64]) -> faer::MatRef<'_, f64> {
    faer::MatRef::from_column_major_slice(x, x.len(), 1)
}
