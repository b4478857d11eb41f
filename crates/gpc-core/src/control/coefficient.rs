//! Bilinear GPC in the coefficient form: the command is a coefficient `c` that multiplies an
//! output, and the model's input is the product `u(t) = −c(t) ∘ y_c(t−1)`.
//!
//! This is the bilinear system of a semi-active damper (Karnopp's `F = −c·v`; Guo, Tseng
//! and Hrovat's bilinear suspension): the coefficient is the damping, the coupling output
//! the stroke velocity, the product the damper force. The model from the product to the
//! outputs is linear (an ARX identified with the realised force as its input), so the
//! prediction over the horizon is bilinear in `c` and the predicted `y_c`. It is solved by
//! frozen coupling with fixed-point passes (`docs/design.md` §7.4 a, b): the coupling outputs are
//! taken from the last prediction, the problem in `c` is then a box-constrained QP (the
//! semi-active bounds `c_off ≤ c ≤ c_off + f_controllable/|y_c|` are a box in `c`), solved
//! by the dual active-set method, and the outputs are re-predicted from its solution.
//!
//! Why the coefficient and not the force: a force held over a move block cannot follow a
//! stroke velocity that changes sign inside it, and a damper cannot give it; `c` held over
//! the block gives a force that follows the velocity, as a damper does.

use super::constrained::Passivity;
use super::controller::{History, check_signal};
use super::design::GpcGains;
use super::dual_qp::DualActiveSet;
use super::settings::WarmUp;
use crate::error::ControlError;
use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, Par};
use serde::{Deserialize, Serialize};

/// Settings of a [`CoefficientGpc`].
///
/// ```
/// use gpc_core::control::CoefficientSettings;
/// let s = CoefficientSettings::default();
/// assert_eq!(s.passes, 1);
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CoefficientSettings {
    /// The model output that multiplies each command (`y_c`), one per model input.
    pub coupling: Vec<usize>,
    /// Samples each move of `c` is held, first move first (sum ≤ `h_p`; beyond the last
    /// move `c` holds). Empty: one move per sample over the whole horizon.
    pub move_blocks: Vec<usize>,
    /// Bounds of the coefficient: `c ≥ c_off` and `|c·y_c| ≤ c_off·|y_c| + f_controllable`
    /// at every sample of a move (below `v_epsilon` the product bound uses `v_epsilon`).
    /// `mode` is ignored.
    pub bounds: Passivity,
    /// Solve–re-predict passes per step. Default 1: frozen coupling at the last step's
    /// plan shifted by one sample (`docs/design.md` §7.4 a), warm-started across steps as in a
    /// real-time iteration. More passes re-linearise at this step's own plan (§7.4 b); on
    /// the damper they do not converge (`docs/semi-active.md` §7), so a fixed count is
    /// run rather than a tolerance.
    pub passes: usize,
    /// Add/drop cap of each QP. Default 200.
    pub qp_max_iterations: usize,
    /// QP feasibility tolerance (relative). Default 1e-9.
    pub qp_tolerance: f64,
}

impl Default for CoefficientSettings {
    fn default() -> Self {
        Self {
            coupling: Vec::new(),
            move_blocks: Vec::new(),
            bounds: Passivity {
                c_off: 1.0,
                f_controllable: 0.0,
                v_epsilon: 1e-3,
                mode: super::constrained::PassivityMode::FirstMove,
            },
            passes: 1,
            qp_max_iterations: 200,
            qp_tolerance: 1e-9,
        }
    }
}

/// What a [`CoefficientGpc`] step did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CoefficientStatus {
    /// Every pass's QP was solved.
    Solved {
        /// Bounds active at the last pass's solution.
        active: usize,
    },
    /// A QP failed: the last pass's unconstrained optimum clipped to the box was applied.
    Clipped,
    /// Warm-up: the lowest coefficient.
    WarmUp,
}

/// Bilinear GPC commanding coefficients (module docs); `step` allocation-free.
#[derive(Debug, Clone)]
pub struct CoefficientGpc {
    gains: GpcGains,
    settings: CoefficientSettings,
    /// Start sample of each move, and one past the last.
    starts: Vec<usize>,
    /// `TᵀQ F_z`, `n_F × len z`: the gradient of the cost in the model input, `TᵀQ f`,
    /// straight from the history `z = [y_p; u_p; d_p; d_f]` (`f = F_z z`).
    w_grad: Mat<f64>,
    /// The coupling outputs' rows of `F_z`, `h_p·r_c × len z` (sample-major).
    w_free_c: Mat<f64>,
    /// The coupling outputs' rows of `T`, `h_p·r_c × n_F`.
    t_c: Mat<f64>,
    hist: History,
    u_last: Vec<f64>,
    /// The command `c(t)` and the model input `u(t)` of the last step.
    c: Vec<f64>,
    u: Vec<f64>,
    have_prediction: bool,
    status: CoefficientStatus,
    qp: QpScratch,
    // scratch, sized once
    /// The coupling outputs' free response, `h_p·r_c`.
    f_c: Mat<f64>,
    g_f: Mat<f64>,
    /// The predicted coupling outputs `y_c(t … t+h_p−1)`, `h_p·r_c`.
    y_c: Mat<f64>,
    u_f: Mat<f64>,
    /// `−y_c(t+j−1)` per sample and input (`n_F`): the model input per unit `c`.
    d: Vec<f64>,
    /// `H_F D`, `n_F × n_c` column-major.
    hd: Vec<f64>,
    /// `H_F = TᵀQT + R`, `n_F × n_F`, contiguous column-major (strided column views).
    h_f: Vec<f64>,
    /// One move's `−y_c` samples, scaled.
    d_block: Vec<f64>,
    h_c: Mat<f64>,
    g_c: Vec<f64>,
    b: Vec<f64>,
    lo: Vec<f64>,
    hi: Vec<f64>,
    x: Vec<f64>,
}

/// The dual active-set solver (not `Clone`: re-created on clone).
struct QpScratch {
    n: usize,
    solver: Option<DualActiveSet>,
}

impl QpScratch {
    fn new(n: usize) -> Self {
        let mut a = Mat::<f64>::zeros(2 * n, n);
        for i in 0..n {
            a[(i, i)] = 1.0;
            a[(n + i, i)] = -1.0;
        }
        Self {
            n,
            solver: DualActiveSet::new(Mat::<f64>::identity(n, n).as_ref(), a.as_ref()).ok(),
        }
    }
}

impl Clone for QpScratch {
    fn clone(&self) -> Self {
        Self::new(self.n)
    }
}

impl std::fmt::Debug for QpScratch {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "QpScratch({})", self.n)
    }
}

impl CoefficientGpc {
    /// Builds the law from linear gains designed with one move per sample over the whole
    /// horizon (`h_c = h_p`, no move blocks, nothing beyond the control horizon): they give
    /// `T`, `Q`, `R` and the free response, with `R` charged on the model input.
    ///
    /// # Errors
    /// Gains with `h_c ≠ h_p` or move blocks, a coupling list of the wrong length or naming
    /// an output that does not exist, move blocks that do not fit the horizon or do not
    /// start with a one-sample move, or bounds that are not finite and positive.
    pub fn new(gains: GpcGains, settings: CoefficientSettings) -> Result<Self, ControlError> {
        let bad =
            |field: &'static str, reason: String| ControlError::InvalidSettings { field, reason };
        let h = gains.prediction.horizons;
        let (m, rc, p) = (gains.n_outputs, gains.n_controls, gains.order);
        let hp = h.prediction;
        if h.control != hp || !gains.settings.move_blocks.is_empty() {
            return Err(bad(
                "gains",
                format!(
                    "need one move per sample over the horizon (hc = hp = {hp}, no move blocks)"
                ),
            ));
        }
        if settings.coupling.len() != rc {
            return Err(bad(
                "coupling",
                format!(
                    "has {} outputs for {rc} model inputs",
                    settings.coupling.len()
                ),
            ));
        }
        if let Some(o) = settings.coupling.iter().find(|&&o| o >= m) {
            return Err(bad("coupling", format!("output {o} ≥ m = {m}")));
        }
        let blocks = if settings.move_blocks.is_empty() {
            vec![1; hp]
        } else {
            settings.move_blocks.clone()
        };
        if blocks.contains(&0) || blocks.iter().sum::<usize>() > hp {
            return Err(bad(
                "move_blocks",
                format!("need lengths ≥ 1 summing to at most hp = {hp}"),
            ));
        }
        if blocks[0] != 1 {
            return Err(bad(
                "move_blocks",
                "the first move must last one sample (it is the one applied)".into(),
            ));
        }
        let bd = &settings.bounds;
        let finite_positive =
            |v: f64, strict: bool| v.is_finite() && (v > 0.0 || (!strict && v == 0.0));
        if !(finite_positive(bd.c_off, true)
            && finite_positive(bd.f_controllable, false)
            && finite_positive(bd.v_epsilon, true))
        {
            return Err(bad(
                "bounds",
                "need finite c_off > 0, f_controllable ≥ 0 and v_epsilon > 0".into(),
            ));
        }
        if settings.passes == 0 {
            return Err(bad("passes", "must be at least 1".into()));
        }

        let mut starts = Vec::with_capacity(blocks.len() + 1);
        let mut s = 0;
        for &l in &blocks {
            starts.push(s);
            s += l;
        }
        starts.push(s);
        let n_f = hp * rc;
        let nc = blocks.len() * rc;
        let rd = gains.n_disturbances;
        let hd = gains.preview();
        let free = free_response_matrix(&gains);
        let w_grad = gains.prediction.t.transpose() * (&gains.q * &free);
        let c_rows = |x: &Mat<f64>| {
            Mat::from_fn(hp * rc, x.ncols(), |r, k| {
                x[((r / rc) * m + settings.coupling[r % rc], k)]
            })
        };
        let w_free_c = c_rows(&free);
        let t_c = c_rows(&gains.prediction.t);
        Ok(Self {
            hist: History::new(p, m, rc, rd, hd),
            u_last: vec![0.0; rc],
            c: vec![bd.c_off; rc],
            u: vec![0.0; rc],
            have_prediction: false,
            status: CoefficientStatus::WarmUp,
            qp: QpScratch::new(nc),
            f_c: Mat::zeros(n_f, 1),
            g_f: Mat::zeros(n_f, 1),
            y_c: Mat::zeros(n_f, 1),
            u_f: Mat::zeros(n_f, 1),
            d: vec![0.0; n_f],
            hd: vec![0.0; n_f * nc],
            h_f: (0..n_f)
                .flat_map(|c| (0..n_f).map(move |r| (r, c)))
                .map(|(r, c)| gains.h[(r, c)])
                .collect(),
            d_block: vec![0.0; hp],
            h_c: Mat::zeros(nc, nc),
            g_c: vec![0.0; nc],
            b: vec![0.0; 2 * nc],
            lo: vec![0.0; nc],
            hi: vec![0.0; nc],
            x: vec![0.0; nc],
            w_grad,
            w_free_c,
            t_c,
            starts,
            gains,
            settings,
        })
    }

    /// The linear gains the law was built on.
    #[must_use]
    pub fn gains(&self) -> &GpcGains {
        &self.gains
    }

    /// Status of the last step.
    #[must_use]
    pub fn status(&self) -> CoefficientStatus {
        self.status
    }

    /// The coefficient `c(t)` of the last step, one per model input.
    #[must_use]
    pub fn coefficient(&self) -> &[f64] {
        &self.c
    }

    /// The predicted coupling outputs `y_c(t … t+h_p−1)` of the last step, sample-major
    /// (`h_p·r_c`, zero in warm-up).
    #[must_use]
    pub fn predicted_coupling(&self) -> &[f64] {
        self.y_c.col_as_slice(0)
    }

    /// Preview samples `h_d` the law reads (0 unless preview).
    #[must_use]
    pub fn preview_len(&self) -> usize {
        self.hist.hd * self.hist.rd
    }

    /// One control step. Timing as [`super::GpcController::step`]: it takes `y(t−1)`,
    /// `d(t−1)` and the preview `d(t … t+h_d−1)`, and returns the model input
    /// `u(t) = −c(t) ∘ y_c(t−1)` to be held over `[t, t+1)`; [`CoefficientGpc::coefficient`]
    /// holds `c(t)`.
    ///
    /// # Errors
    /// A signal of the wrong length or holding NaN/inf; the state is left unchanged then.
    pub fn step(
        &mut self,
        y_prev: &[f64],
        d_prev: &[f64],
        d_preview: &[f64],
    ) -> Result<&[f64], ControlError> {
        let (m, rc, rd, hd) = (self.hist.m, self.hist.rc, self.hist.rd, self.hist.hd);
        check_signal("y_prev", y_prev, m)?;
        check_signal("d_prev", d_prev, rd)?;
        check_signal("d_preview", d_preview, hd * rd)?;
        self.hist.push(y_prev, &self.u_last, d_prev, d_preview);
        let active =
            self.hist.seen >= self.hist.p || self.gains.settings.warm_up == WarmUp::ZeroHistory;
        let c_off = self.settings.bounds.c_off;
        if !active {
            self.c.fill(c_off);
            for (i, &o) in self.settings.coupling.iter().enumerate() {
                self.u[i] = -c_off * y_prev[o];
            }
            self.u_last.copy_from_slice(&self.u);
            self.status = CoefficientStatus::WarmUp;
            return Ok(&self.u);
        }
        let z = faer::MatRef::from_column_major_slice(&self.hist.z, self.hist.z.len(), 1);
        matmul(
            self.g_f.as_mut(),
            Accum::Replace,
            self.w_grad.as_ref(),
            z,
            1.0,
            Par::Seq,
        );
        matmul(
            self.f_c.as_mut(),
            Accum::Replace,
            self.w_free_c.as_ref(),
            z,
            1.0,
            Par::Seq,
        );
        // The coupling outputs at the start of each sample: measured for the first, the last
        // step's prediction (shifted by one) for the rest, or held at the first step.
        let hp = self.gains.prediction.horizons.prediction;
        for j in 0..hp {
            for (i, &o) in self.settings.coupling.iter().enumerate() {
                let v = if j == 0 || !self.have_prediction {
                    y_prev[o]
                } else {
                    // y(t+j−1) is sample j of the last step's y(t−1 … t+h_p−2).
                    self.y_c[(j * rc + i, 0)]
                };
                self.d[j * rc + i] = -v;
            }
        }
        let mut failed = false;
        let mut active_bounds = 0;
        for pass in 0..self.settings.passes {
            if pass > 0 {
                for k in rc..hp * rc {
                    self.d[k] = -self.y_c[(k - rc, 0)];
                }
            }
            match self.solve_pass() {
                Some(a) => active_bounds = a,
                None => failed = true,
            }
            self.predict();
        }
        self.have_prediction = true;
        for i in 0..rc {
            self.c[i] = self.x[i];
            self.u[i] = self.c[i] * self.d[i];
        }
        self.status = if failed {
            CoefficientStatus::Clipped
        } else {
            CoefficientStatus::Solved {
                active: active_bounds,
            }
        };
        self.u_last.copy_from_slice(&self.u);
        Ok(&self.u)
    }

    /// The QP in `c` for the coupling outputs in `d`, solved into `x` (the coefficients).
    /// `None` when the QP failed and the clipped unconstrained optimum is in `x`.
    fn solve_pass(&mut self) -> Option<usize> {
        let rc = self.hist.rc;
        let n_f = self.d.len();
        let nb = self.starts.len() - 1;
        let nc = nb * rc;
        let bd = &self.settings.bounds;
        // Each move's column of D: −y_c over its samples (the last move holds to h_p).
        let hp = n_f / rc;
        let span = |b: usize, starts: &[usize]| {
            let end = if b + 1 == nb { hp } else { starts[b + 1] };
            starts[b]..end
        };
        // Scaled variable x = c / c_off keeps the QP's entries near one.
        let scale = bd.c_off;
        for b in 0..nb {
            for i in 0..rc {
                let col = b * rc + i;
                let samples = span(b, &self.starts);
                let len = samples.len();
                let mut vmax = 0.0f64;
                for (k, j) in samples.clone().enumerate() {
                    let dj = self.d[j * rc + i];
                    vmax = vmax.max(dj.abs());
                    self.d_block[k] = dj * scale;
                }
                // Column `col` of H_F·D: the move's samples' columns of H_F (input i of
                // each: every rc-th column), weighted by −y_c.
                let h_i = faer::MatRef::from_column_major_slice_with_stride(
                    &self.h_f[i * n_f..],
                    n_f,
                    hp,
                    rc * n_f,
                )
                .subcols(samples.start, len);
                matmul(
                    faer::MatMut::from_column_major_slice_mut(
                        &mut self.hd[col * n_f..(col + 1) * n_f],
                        n_f,
                        1,
                    ),
                    Accum::Replace,
                    h_i,
                    faer::MatRef::from_column_major_slice(&self.d_block[..len], len, 1),
                    1.0,
                    Par::Seq,
                );
                self.lo[col] = 1.0;
                self.hi[col] = 1.0 + bd.f_controllable / (scale * vmax.max(bd.v_epsilon));
            }
        }
        let mut diag_max = 0.0f64;
        for c2 in 0..nc {
            let hcol = &self.hd[c2 * n_f..(c2 + 1) * n_f];
            for b in 0..nb {
                for i in 0..rc {
                    let mut acc = 0.0;
                    for j in span(b, &self.starts) {
                        acc += self.d[j * rc + i] * scale * hcol[j * rc + i];
                    }
                    self.h_c[(b * rc + i, c2)] = acc;
                }
            }
            diag_max = diag_max.max(self.h_c[(c2, c2)]);
        }
        let g_f = self.g_f.col_as_slice(0);
        for b in 0..nb {
            for i in 0..rc {
                self.g_c[b * rc + i] = span(b, &self.starts)
                    .map(|j| self.d[j * rc + i] * scale * g_f[j * rc + i])
                    .sum();
            }
        }
        // A move over samples where y_c is zero has no effect: a small ridge keeps the QP
        // strictly convex (it then sits at its lower bound).
        let ridge = if diag_max > 0.0 {
            1e-10 * diag_max
        } else {
            1.0
        };
        for k in 0..nc {
            self.h_c[(k, k)] += ridge;
        }
        for k in 0..nc {
            self.b[k] = self.hi[k];
            self.b[nc + k] = -self.lo[k];
        }
        let solved = self.qp.solver.as_mut().and_then(|qp| {
            qp.set_hessian(self.h_c.as_ref()).ok()?;
            qp.solve(
                &self.g_c,
                &self.b,
                self.settings.qp_max_iterations,
                self.settings.qp_tolerance,
            )
            .ok()?;
            Some(qp.active().len())
        });
        match solved {
            Some(a) => {
                if let Some(qp) = &self.qp.solver {
                    for (x, s) in self.x.iter_mut().zip(qp.solution()) {
                        *x = s * scale;
                    }
                }
                Some(a)
            }
            None => {
                // Clipped unconstrained optimum: the diagonal step −g/h per move (a cheap
                // and always-defined fallback; the full solve failed).
                for k in 0..nc {
                    let h = self.h_c[(k, k)];
                    let x = if h > 0.0 { -self.g_c[k] / h } else { 0.0 };
                    self.x[k] = x.clamp(self.lo[k], self.hi[k]) * scale;
                }
                None
            }
        }
    }

    /// The coupling outputs `y_c = T_c D c + f_c` for the coefficients in `x`.
    fn predict(&mut self) {
        let rc = self.hist.rc;
        let n_f = self.d.len();
        let hp = n_f / rc;
        let nb = self.starts.len() - 1;
        let uf = self.u_f.col_as_slice_mut(0);
        for j in 0..hp {
            let b = self.starts[1..nb].partition_point(|&s| s <= j);
            for i in 0..rc {
                uf[j * rc + i] = self.d[j * rc + i] * self.x[b * rc + i];
            }
        }
        matmul(
            self.y_c.as_mut(),
            Accum::Replace,
            self.t_c.as_ref(),
            self.u_f.as_ref(),
            1.0,
            Par::Seq,
        );
        self.y_c += &self.f_c;
    }

    /// Records the model input actually applied over the last period (the realised force).
    ///
    /// # Errors
    /// Wrong length or a non-finite entry.
    pub fn set_applied(&mut self, u: &[f64]) -> Result<(), ControlError> {
        check_signal("applied command", u, self.u_last.len())?;
        self.u_last.copy_from_slice(u);
        Ok(())
    }

    /// Forgets all history.
    pub fn reset(&mut self) {
        self.hist.reset();
        self.u_last.fill(0.0);
        self.u.fill(0.0);
        self.c.fill(self.settings.bounds.c_off);
        self.y_c.fill(0.0);
        self.have_prediction = false;
        self.status = CoefficientStatus::WarmUp;
    }
}

/// `F_z` with `f = F_z z` for the history `z = [y_p; u_p; d_p; d_f]` of the law's
/// variant (the held last disturbance of explicit-hold folded into the newest `d_p` block).
fn free_response_matrix(g: &GpcGains) -> Mat<f64> {
    let pm = &g.prediction;
    let (p, m, rc, rd) = (g.order, g.n_outputs, g.n_controls, g.n_disturbances);
    let hd = g.preview();
    let rows = pm.a.nrows();
    let mut f = Mat::<f64>::zeros(rows, p * (m + rc + rd) + hd * rd);
    f.as_mut().subcols_mut(0, p * m).copy_from(&pm.a);
    f.as_mut().subcols_mut(p * m, p * rc).copy_from(&pm.b);
    if rd > 0 {
        let at = p * (m + rc);
        f.as_mut().subcols_mut(at, p * rd).copy_from(&pm.g);
        if g.gamma_hold.ncols() == rd {
            let mut newest = f.as_mut().subcols_mut(at + (p - 1) * rd, rd);
            newest += &g.gamma_hold;
        }
        if hd > 0 {
            f.as_mut()
                .subcols_mut(at + p * rd, hd * rd)
                .copy_from(pm.gamma.as_ref().subcols(0, hd * rd));
        }
    }
    f
}
