//! Constrained GPC (`docs/design.md` §7.3): the receding-horizon problem as a QP solved with
//! Clarabel, with actuator box limits, optional rate limits and optional semi-active
//! passivity; plain clipping of the unconstrained command is kept as the cheap comparison.

use super::controller::{History, check_signal};
use super::design::GpcGains;
use super::dual_qp::DualActiveSet;
use super::settings::WarmUp;
use crate::error::ControlError;
use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus,
};
use faer::Mat;
use serde::{Deserialize, Serialize};

/// How the passivity of a semi-active actuator is imposed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PassivityMode {
    /// Only the applied move `u(t)` is sign-constrained (from the measured stroke
    /// velocity); later moves get the box limits only. Always feasible when
    /// `F_lo ≤ u_max` (`docs/design.md` §7.3, the robust default).
    FirstMove,
    /// Every move is sign-constrained, the signs of the later ones from the predicted
    /// stroke velocities, re-predicted from each solution (sequential convex programming).
    Sequential {
        /// Model output holding the stroke velocity (m/s, extension positive) of each
        /// actuator, in actuator order.
        velocity_outputs: Vec<usize>,
        /// Solve–re-predict passes (2–3 are typical).
        passes: usize,
    },
}

/// Force bounds of a semi-active damper commanded by force, `F·v ≤ 0` and
/// `c_off·|v| ≤ |F| ≤ c_off·|v| + f_controllable` (`docs/design.md` §7.3, Bingham-type bounds).
///
/// Sign convention: `F > 0` extends the damper, `v` is the extension rate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Passivity {
    /// Field-off viscous coefficient `c_off` (N·s/m).
    pub c_off: f64,
    /// Largest controllable (yield) force added to the field-off force (N).
    pub f_controllable: f64,
    /// Below this stroke speed (m/s) the sign is unknown and `|F| ≤ c_off·|v| + f_controllable`
    /// is imposed instead.
    pub v_epsilon: f64,
    /// Which moves are constrained.
    pub mode: PassivityMode,
}

impl Passivity {
    /// The achievable force interval `[F_min, F_max]` (N) at stroke velocity `v` (m/s).
    ///
    /// ```
    /// use gpc_core::control::{Passivity, PassivityMode};
    /// let p = Passivity { c_off: 1000.0, f_controllable: 500.0, v_epsilon: 1e-3, mode: PassivityMode::FirstMove };
    /// assert_eq!(p.interval(0.1), (-600.0, -100.0)); // extending: the damper pulls back
    /// assert_eq!(p.interval(-0.1), (100.0, 600.0));
    /// ```
    #[must_use]
    pub fn interval(&self, v: f64) -> (f64, f64) {
        let lo = self.c_off * v.abs();
        let hi = lo + self.f_controllable;
        if v.abs() < self.v_epsilon {
            (-hi, hi)
        } else if v > 0.0 {
            (-hi, -lo)
        } else {
            (lo, hi)
        }
    }
}

/// How constraints are enforced.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ConstraintHandling {
    /// Solve the QP (when the unconstrained optimum violates a constraint). The default.
    #[default]
    Qp,
    /// Clip the unconstrained first move into its limits (the cheap comparison).
    Clip,
}

/// Which solver takes the GPC QP.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum QpSolver {
    /// The dual active-set method of Goldfarb and Idnani ([`super::DualActiveSet`]),
    /// started from the unconstrained optimum; Clarabel takes over if it fails. The
    /// default: it is exact at its optimum and 10–50× faster at these sizes.
    #[default]
    DualActiveSet,
    /// Clarabel's interior-point method only.
    Clarabel,
}

/// Solver settings used for the GPC QP.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct QpSettings {
    /// Which solver (default [`QpSolver::DualActiveSet`]).
    #[serde(default)]
    pub solver: QpSolver,
    /// Clarabel's iteration cap. Default 50 (the QP of the report's size needs about 7–12).
    /// The dual active-set method stops after `4 × (variables + rows)` add/drop steps.
    pub max_iter: u32,
    /// Gap and feasibility tolerances (Clarabel), and the relative row tolerance of the
    /// dual active-set method. Default `1e-8` (Clarabel's default).
    pub tolerance: f64,
    /// Allowed bound violation of a `Solved` solution before it is rejected, relative to
    /// the command scale. Default `1e-6`.
    pub check_tolerance: f64,
    /// Clarabel's iterative refinement of each KKT solve. Default off: at these sizes it
    /// doubled the solve time (report-size QP with output bounds 1.41 → 0.67 ms without it)
    /// and every solution is checked against its bounds anyway (a violation falls back to
    /// the clipped move).
    #[serde(default)]
    pub iterative_refinement: bool,
}

impl Default for QpSettings {
    fn default() -> Self {
        Self {
            solver: QpSolver::DualActiveSet,
            max_iter: 50,
            tolerance: 1e-8,
            check_tolerance: 1e-6,
            iterative_refinement: false,
        }
    }
}

/// How the output bounds of [`crate::control::GpcSettings::output_constraints`] are
/// softened. Each constrained output `o` gets one slack `ε_o ≥ 0` (in the output's unit)
/// shared by all its rows, `|y_o(t+j)| ≤ max_abs_o + ε_o`, charged
/// `ρ (ε_o/σ_o)² + ρ (ε_o/σ_o)` with `σ_o = |max_abs_o|` (1 if it is 0) and
/// `ρ = penalty · max_i P_ii` of the scaled QP. A linear term as large as that makes the
/// relaxation exact (no slack is used while the bounds can be met, MATLAB MPC's
/// equal-concern relaxation with a large ECR weight does the same); the quadratic term keeps the QP
/// strictly convex. So the QP is always feasible.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SoftConstraints {
    /// Penalty relative to the largest diagonal entry of the scaled Hessian. Default 1e4.
    pub penalty: f64,
    /// Impose the bounds at every `stride`-th sample of the horizon (1: every sample, the
    /// default), starting at the first: fewer rows for long horizons.
    pub stride: usize,
    /// Impose the bounds over the first `horizon` samples only (`None`: the whole
    /// prediction horizon). An identified model predicts the near future best; a bound on
    /// a far, poorly predicted sample would make the law act on a prediction error.
    #[serde(default)]
    pub horizon: Option<usize>,
}

impl Default for SoftConstraints {
    fn default() -> Self {
        Self {
            penalty: 1e4,
            stride: 1,
            horizon: None,
        }
    }
}

/// Constraints of a constrained GPC controller.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ConstraintSettings {
    /// Lower command limit per actuator (units of `u`; `-inf` for none).
    pub u_min: Vec<f64>,
    /// Upper command limit per actuator (`inf` for none).
    pub u_max: Vec<f64>,
    /// Largest change of each command per sample, if limited.
    pub rate_max: Option<Vec<f64>>,
    /// Semi-active passivity, when the commands are damper forces.
    pub passivity: Option<Passivity>,
    /// QP or clipping.
    pub handling: ConstraintHandling,
    /// Solver settings.
    pub qp: QpSettings,
    /// Softening of the output bounds (used only when the gains carry output constraints).
    #[serde(default)]
    pub soft: SoftConstraints,
}

impl ConstraintSettings {
    /// Symmetric box limits `|u_i| ≤ limit` on `n` actuators (the report's limit is
    /// 1.5e5 N), nothing else.
    ///
    /// ```
    /// use gpc_core::control::ConstraintSettings;
    /// let c = ConstraintSettings::symmetric(4, 1.5e5);
    /// assert_eq!(c.u_min, vec![-1.5e5; 4]);
    /// ```
    #[must_use]
    pub fn symmetric(n: usize, limit: f64) -> Self {
        Self {
            u_min: vec![-limit; n],
            u_max: vec![limit; n],
            rate_max: None,
            passivity: None,
            handling: ConstraintHandling::Qp,
            qp: QpSettings::default(),
            soft: SoftConstraints::default(),
        }
    }
}

/// What a constrained step did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ConstrainedStatus {
    /// Warm-up: zero command.
    WarmUp,
    /// The unconstrained optimum satisfied every constraint (no solver call).
    Unconstrained,
    /// The QP was solved (Clarabel `Solved`, bounds verified).
    Solved {
        /// Interior-point iterations (summed over sequential passes).
        iterations: u32,
    },
    /// The QP was solved by the dual active-set method ([`QpSolver::DualActiveSet`]): an
    /// exact optimum, every row met, multipliers ≥ 0.
    ActiveSet {
        /// Active rows at the optimum (box, rate, output-bound and slack rows).
        active: u32,
        /// Add and drop steps (summed over sequential passes).
        iterations: u32,
    },
    /// Clipping mode: the unconstrained first move clipped into its limits.
    Clipped,
    /// The solver did not return a verified solution (or the limits were contradictory):
    /// the clipped unconstrained command was applied.
    Fallback {
        /// Clarabel's status (`Unsolved` when the solver was not called because the
        /// bounds contradict each other).
        solver: SolverStatus,
    },
}

/// Row of the QP's constraint matrix: `sign·(x[var] − x[prev]) ≤ b` (`prev` for rate rows).
#[derive(Debug, Clone, Copy)]
enum Row {
    Upper(usize),
    Lower(usize),
    RateUp(usize),
    RateDown(usize),
    /// `y_o(t+j) ≤ max_abs + ε`: output-bound row `r` of `out`.
    OutUpper(usize),
    /// `−y_o(t+j) ≤ max_abs + ε`.
    OutLower(usize),
    /// `ε_k ≥ 0`.
    Slack(usize),
}

/// One output-bound row: prediction row `row` of `y_f` bounded by constraint `k`.
#[derive(Debug, Clone, Copy)]
struct OutRow {
    row: usize,
    k: usize,
}

/// Constrained GPC: the unconstrained law when it is feasible, otherwise the QP
/// `min ½xᵀPx + qᵀx, Ax + s = b, s ≥ 0` with `P = 2(TᵀQT + R)`, `q = 2TᵀQf`
/// (commands scaled internally to order one), extended by one slack per output bound of
/// the gains' [`crate::control::GpcSettings::output_constraints`] ([`SoftConstraints`]).
/// The problem is set up once; each step updates only `q` and `b`. The free response and
/// the unconstrained move are dense products with the history, precomputed at set-up.
pub struct ConstrainedGpc {
    gains: GpcGains,
    settings: ConstraintSettings,
    hist: History,
    u_last: Vec<f64>,
    u: Vec<f64>,
    rows: Vec<Row>,
    solver: Option<DefaultSolver<f64>>,
    /// Internal command scale (the largest finite limit).
    scale: f64,
    /// `K F`, `n × nz`: the unconstrained sequence is `x = K F z`.
    wx: Mat<f64>,
    /// `2TᵀQ F`, `n × nz`: the QP's linear term before scaling.
    wq: Mat<f64>,
    /// Sequential passivity: per decision variable, the row of `F` that predicts the
    /// stroke velocity at its move's first sample, `n × nz` (otherwise `0 × nz`).
    fz: Mat<f64>,
    /// The matching rows of `T`, `n × n` (otherwise `0 × n`).
    tv: Mat<f64>,
    /// Output-bound rows.
    out: Vec<OutRow>,
    /// Rows of `F` of the output-bound rows, `out × nz`.
    wout: Mat<f64>,
    /// Rows of `T` of the output-bound rows, `out × n`.
    tout: Mat<f64>,
    /// Predicted bounded outputs of the unconstrained sequence, one per output-bound row.
    y_out: Vec<f64>,
    /// The dense QP for the dual active-set method (`None` with [`QpSolver::Clarabel`],
    /// or when `P` is not positive definite: then Clarabel solves).
    dual: Option<DualActiveSet>,
    /// Row scale `σ_k` per output constraint.
    sigma: Vec<f64>,
    /// Slack of each output constraint in the last step, in the output's unit.
    slack: Vec<f64>,
    f: Vec<f64>,
    f_out: Vec<f64>,
    x_unc: Vec<f64>,
    x: Vec<f64>,
    lb: Vec<f64>,
    ub: Vec<f64>,
    q: Vec<f64>,
    b: Vec<f64>,
    status: ConstrainedStatus,
}

impl std::fmt::Debug for ConstrainedGpc {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ConstrainedGpc")
            .field("settings", &self.settings)
            .field("rows", &self.rows.len())
            .field("status", &self.status)
            .finish_non_exhaustive()
    }
}

/// `out = W z` (`Accum::Replace`) or `out += W z` (`Accum::Add`), by faer's matrix
/// product: no allocation, one thread.
#[inline]
fn mat_vec(w: &Mat<f64>, z: &[f64], out: &mut [f64], accum: faer::Accum) {
    if w.nrows() == 0 {
        return;
    }
    let x = faer::col::ColRef::from_slice(z);
    let y = faer::col::ColMut::from_slice_mut(out);
    faer::linalg::matmul::matmul(
        y.as_mat_mut(),
        accum,
        w.as_ref(),
        x.as_mat(),
        1.0,
        faer::Par::Seq,
    );
}

/// The free-response map `F` with `f = F z` for the history regressor
/// `z = [y_p; u_p; d_p; d_f]`: `[A | B | G | Γ]`, with a held last disturbance folded into
/// `G`'s newest block.
fn free_response_map(g: &GpcGains, nz: usize) -> Mat<f64> {
    let pm = &g.prediction;
    let (p, rd) = (g.order, g.n_disturbances);
    let rows = pm.t.nrows();
    let mut f = Mat::<f64>::zeros(rows, nz);
    let mut at = 0;
    let mut put = |m: faer::MatRef<'_, f64>, at: &mut usize| {
        f.as_mut()
            .submatrix_mut(0, *at, rows, m.ncols())
            .copy_from(m);
        *at += m.ncols();
    };
    put(pm.a.as_ref(), &mut at);
    put(pm.b.as_ref(), &mut at);
    if rd > 0 {
        put(pm.g.as_ref(), &mut at);
        let hd = g.preview();
        if hd > 0 {
            put(pm.gamma.as_ref().subcols(0, hd * rd), &mut at);
        }
        if g.gamma_hold.ncols() == rd {
            let off = pm.a.ncols() + pm.b.ncols() + (p - 1) * rd;
            let mut newest = f.as_mut().submatrix_mut(0, off, rows, rd);
            newest += &g.gamma_hold;
        }
    }
    f
}

/// The settings' checks of [`ConstrainedGpc::new`].
fn check_settings(gains: &GpcGains, settings: &ConstraintSettings) -> Result<(), ControlError> {
    let rc = gains.n_controls;
    let bad = |field, reason: String| Err(ControlError::InvalidSettings { field, reason });
    if settings.u_min.len() != rc || settings.u_max.len() != rc {
        return bad("u_min/u_max", format!("need {rc} entries each"));
    }
    for i in 0..rc {
        let (lo, hi) = (settings.u_min[i], settings.u_max[i]);
        if lo.is_nan() || hi.is_nan() || lo > hi || lo == f64::INFINITY || hi == f64::NEG_INFINITY {
            return bad(
                "u_min/u_max",
                format!("actuator {i}: [{lo}, {hi}] is not an interval"),
            );
        }
    }
    if let Some(r) = &settings.rate_max
        && (r.len() != rc || r.iter().any(|v| v.is_nan() || *v <= 0.0))
    {
        return bad("rate_max", format!("need {rc} positive entries"));
    }
    if let Some(p) = &settings.passivity {
        let ok = |v: f64| v.is_finite() && v >= 0.0;
        if !(ok(p.c_off) && ok(p.f_controllable) && ok(p.v_epsilon)) {
            return bad(
                "passivity",
                "c_off, f_controllable and v_epsilon must be finite and ≥ 0".into(),
            );
        }
        if let PassivityMode::Sequential {
            velocity_outputs,
            passes,
        } = &p.mode
            && (velocity_outputs.len() != rc
                || velocity_outputs.iter().any(|&o| o >= gains.n_outputs)
                || *passes == 0)
        {
            return bad(
                "passivity.mode",
                format!(
                    "need {rc} velocity outputs < {} and passes ≥ 1",
                    gains.n_outputs
                ),
            );
        }
    }
    if !(settings.qp.tolerance > 0.0
        && settings.qp.check_tolerance > 0.0
        && settings.qp.max_iter > 0)
    {
        return bad("qp", "tolerances and max_iter must be positive".into());
    }
    if !(settings.soft.penalty.is_finite() && settings.soft.penalty > 0.0)
        || settings.soft.stride == 0
        || settings.soft.horizon == Some(0)
    {
        return bad(
            "soft",
            format!(
                "penalty must be finite and > 0, stride and horizon ≥ 1, got {}, {} and {:?}",
                settings.soft.penalty, settings.soft.stride, settings.soft.horizon
            ),
        );
    }
    Ok(())
}

/// The QP's constraint rows (rows that can never bind dropped), the softened output rows
/// and each output bound's scale `σ`.
fn constraint_rows(
    gains: &GpcGains,
    settings: &ConstraintSettings,
) -> (Vec<Row>, Vec<OutRow>, Vec<f64>) {
    let rc = gains.n_controls;
    let n = gains.settings.horizons.control * rc;
    let passive_vars = |var: usize| match settings.passivity.as_ref().map(|p| &p.mode) {
        None => false,
        Some(PassivityMode::FirstMove) => var < rc,
        Some(PassivityMode::Sequential { .. }) => true,
    };
    // Rows that can never bind (infinite in every step) are dropped here, before the
    // solver sees them.
    let mut rows = Vec::new();
    for var in 0..n {
        let i = var % rc;
        if settings.u_max[i].is_finite() || passive_vars(var) {
            rows.push(Row::Upper(var));
        }
        if settings.u_min[i].is_finite() || passive_vars(var) {
            rows.push(Row::Lower(var));
        }
    }
    if let Some(r) = &settings.rate_max {
        for var in 0..n {
            if r[var % rc].is_finite() {
                rows.push(Row::RateUp(var));
                rows.push(Row::RateDown(var));
            }
        }
    }
    let (m, hp) = (gains.n_outputs, gains.settings.horizons.prediction);
    let cons = gains.settings.output_constraints.clone();
    let mut out = Vec::new();
    let horizon = settings.soft.horizon.unwrap_or(hp).min(hp);
    for j in (0..horizon).step_by(settings.soft.stride) {
        for (k, c) in cons.iter().enumerate() {
            out.push(OutRow {
                row: j * m + c.output,
                k,
            });
        }
    }
    for r in 0..out.len() {
        rows.push(Row::OutUpper(r));
        rows.push(Row::OutLower(r));
    }
    for k in 0..cons.len() {
        rows.push(Row::Slack(k));
    }
    let sigma: Vec<f64> = cons
        .iter()
        .map(|c| {
            if c.max_abs == 0.0 {
                1.0
            } else {
                c.max_abs.abs()
            }
        })
        .collect();
    (rows, out, sigma)
}

impl ConstrainedGpc {
    /// Sets up the controller and its QP.
    ///
    /// # Errors
    /// Limits of the wrong length, `u_min > u_max`, non-positive rate limits or passivity
    /// parameters, velocity outputs out of range, bad softening settings, or a QP Clarabel
    /// refuses.
    pub fn new(gains: GpcGains, settings: ConstraintSettings) -> Result<Self, ControlError> {
        let rc = gains.n_controls;
        let hc = gains.settings.horizons.control;
        let n = hc * rc;
        check_settings(&gains, &settings)?;
        let (rows, out, sigma) = constraint_rows(&gains, &settings);
        let (m, hp) = (gains.n_outputs, gains.settings.horizons.prediction);
        let scale = settings
            .u_min
            .iter()
            .chain(&settings.u_max)
            .filter(|v| v.is_finite())
            .fold(0.0f64, |a, v| a.max(v.abs()));
        let scale = if scale > 0.0 { scale } else { 1.0 };
        let (p, rd, hd) = (gains.order, gains.n_disturbances, gains.preview());
        let hist = History::new(p, m, rc, rd, hd);
        let nz = hist.z.len();
        let fmap = free_response_map(&gains, nz);
        let tq2 = gains.prediction.t.transpose() * &gains.q * faer::Scale(2.0);
        let wx = &gains.k * &fmap;
        let wq = &tq2 * &fmap;
        let t = &gains.prediction.t;
        // The prediction row of each variable's stroke velocity: at the first sample of its
        // move (blocked moves start where the earlier blocks end).
        let (fz, tv) = match settings.passivity.as_ref().map(|p| &p.mode) {
            Some(PassivityMode::Sequential {
                velocity_outputs, ..
            }) => {
                let blocks = &gains.settings.move_blocks;
                let start = |b: usize| -> usize {
                    if blocks.is_empty() {
                        b
                    } else {
                        blocks.iter().take(b).sum()
                    }
                };
                let row = |var: usize| start(var / rc).min(hp - 1) * m + velocity_outputs[var % rc];
                (
                    Mat::from_fn(n, nz, |v, j| fmap[(row(v), j)]),
                    Mat::from_fn(n, n, |v, j| t[(row(v), j)]),
                )
            }
            _ => (Mat::zeros(0, nz), Mat::zeros(0, n)),
        };
        let wout = Mat::from_fn(out.len(), nz, |r, j| fmap[(out[r].row, j)]);
        let tout = Mat::from_fn(out.len(), n, |r, j| t[(out[r].row, j)]);
        let (solver, dual) = if rows.is_empty() || settings.handling == ConstraintHandling::Clip {
            (None, None)
        } else {
            let (p, a) =
                Self::dense_problem(&gains, &rows, &out, &tout, &sigma, n, scale, &settings);
            let dual = match settings.qp.solver {
                QpSolver::DualActiveSet => DualActiveSet::new(p.as_ref(), a.as_ref()).ok(),
                QpSolver::Clarabel => None,
            };
            (Some(Self::setup(&p, &a, &settings)?), dual)
        };
        let nrows = rows.len();
        let nk = sigma.len();
        Ok(Self {
            hist,
            u_last: vec![0.0; rc],
            u: vec![0.0; rc],
            rows,
            solver,
            scale,
            wx,
            wq,
            fz,
            tv,
            f_out: vec![0.0; out.len()],
            y_out: vec![0.0; out.len()],
            dual,
            out,
            wout,
            tout,
            sigma,
            slack: vec![0.0; nk],
            f: vec![0.0; n],
            x_unc: vec![0.0; n],
            x: vec![0.0; n],
            lb: vec![0.0; n],
            ub: vec![0.0; n],
            q: vec![0.0; n + nk],
            b: vec![0.0; nrows],
            status: ConstrainedStatus::WarmUp,
            gains,
            settings,
        })
    }

    /// Slack penalty `ρ` for the scaled problem (see [`SoftConstraints`]).
    fn slack_penalty(h: &Mat<f64>, scale: f64, soft: &SoftConstraints) -> f64 {
        let mut d = 0.0f64;
        for i in 0..h.nrows() {
            d = d.max(2.0 * scale * scale * h[(i, i)]);
        }
        soft.penalty * d.max(1.0)
    }

    /// The scaled QP in dense form: `P = 2s²H` on the commands and `2ρ` on the slacks,
    /// and one row of `A` per entry of `rows` (the problem both solvers get).
    #[allow(clippy::too_many_arguments)]
    fn dense_problem(
        gains: &GpcGains,
        rows: &[Row],
        out: &[OutRow],
        tout: &Mat<f64>,
        sigma: &[f64],
        n: usize,
        scale: f64,
        settings: &ConstraintSettings,
    ) -> (Mat<f64>, Mat<f64>) {
        let rc = gains.n_controls;
        let nk = sigma.len();
        let nv = n + nk;
        let rho = Self::slack_penalty(&gains.h, scale, &settings.soft);
        let h = &gains.h;
        let p = Mat::from_fn(nv, nv, |i, j| {
            if i < n && j < n {
                2.0 * scale * scale * h[(i, j)]
            } else if i == j {
                2.0 * rho
            } else {
                0.0
            }
        });
        let mut a = Mat::<f64>::zeros(rows.len(), nv);
        for (r, row) in rows.iter().enumerate() {
            match *row {
                Row::Upper(v) => a[(r, v)] = 1.0,
                Row::Lower(v) => a[(r, v)] = -1.0,
                Row::RateUp(v) => {
                    a[(r, v)] = 1.0;
                    if v >= rc {
                        a[(r, v - rc)] = -1.0;
                    }
                }
                Row::RateDown(v) => {
                    a[(r, v)] = -1.0;
                    if v >= rc {
                        a[(r, v - rc)] = 1.0;
                    }
                }
                Row::OutUpper(o) | Row::OutLower(o) => {
                    let sign = if matches!(row, Row::OutUpper(_)) {
                        1.0
                    } else {
                        -1.0
                    };
                    let k = out[o].k;
                    let c = sign * scale / sigma[k];
                    for j in 0..n {
                        a[(r, j)] = c * tout[(o, j)];
                    }
                    a[(r, n + k)] = -1.0;
                }
                Row::Slack(k) => a[(r, n + k)] = -1.0,
            }
        }
        (p, a)
    }

    /// Clarabel's solver for the dense problem (`P`'s upper triangle and `A`'s nonzeros).
    fn setup(
        p: &Mat<f64>,
        a: &Mat<f64>,
        settings: &ConstraintSettings,
    ) -> Result<DefaultSolver<f64>, ControlError> {
        let nv = p.nrows();
        let csc = |m: &Mat<f64>, upper: bool| {
            let (mut colptr, mut rowval, mut nzval) = (vec![0usize], Vec::new(), Vec::new());
            for j in 0..m.ncols() {
                let end = if upper { j + 1 } else { m.nrows() };
                for i in 0..end {
                    if m[(i, j)] != 0.0 || (upper && i == j) {
                        rowval.push(i);
                        nzval.push(m[(i, j)]);
                    }
                }
                colptr.push(rowval.len());
            }
            CscMatrix::new(m.nrows(), m.ncols(), colptr, rowval, nzval)
        };
        let (pc, ac) = (csc(p, true), csc(a, false));
        let nrows = a.nrows();
        let qp = &settings.qp;
        let solver_settings = DefaultSettingsBuilder::default()
            .verbose(false)
            .presolve_enable(false)
            .max_iter(qp.max_iter)
            .tol_gap_abs(qp.tolerance)
            .tol_gap_rel(qp.tolerance)
            .tol_feas(qp.tolerance)
            .iterative_refinement_enable(qp.iterative_refinement)
            .build()
            .map_err(|e| ControlError::InvalidSettings {
                field: "qp",
                reason: e.to_string(),
            })?;
        let q = vec![0.0; nv];
        let b = vec![1.0; nrows];
        DefaultSolver::new(
            &pc,
            &q,
            &ac,
            &b,
            &[NonnegativeConeT(nrows)],
            solver_settings,
        )
        .map_err(|e| ControlError::InvalidSettings {
            field: "qp",
            reason: e.to_string(),
        })
    }

    /// The gains of the unconstrained law.
    #[must_use]
    pub fn gains(&self) -> &GpcGains {
        &self.gains
    }

    /// Status of the last step.
    #[must_use]
    pub fn status(&self) -> ConstrainedStatus {
        self.status
    }

    /// The last future command sequence `u_f` (`h_c·r_c`), as applied in its first move.
    #[must_use]
    pub fn future_commands(&self) -> &[f64] {
        &self.x
    }

    /// Entries `step` expects in `d_preview`.
    #[must_use]
    pub fn preview_len(&self) -> usize {
        self.hist.hd * self.hist.rd
    }

    /// Per-variable bounds for this step: box limits tightened by passivity, with stroke
    /// velocities `v0` (measured, first move) and, in sequential mode, predicted from `x`.
    fn bounds(&mut self, v0: &[f64], from_solution: bool) {
        let rc = self.gains.n_controls;
        let n = self.x.len();
        for var in 0..n {
            let i = var % rc;
            self.lb[var] = self.settings.u_min[i];
            self.ub[var] = self.settings.u_max[i];
        }
        let Some(pas) = &self.settings.passivity else {
            return;
        };
        for var in 0..n {
            let (blk, i) = (var / rc, var % rc);
            let v = if blk == 0 {
                v0[i]
            } else {
                let x = if from_solution { &self.x } else { &self.x_unc };
                match &pas.mode {
                    PassivityMode::FirstMove => continue,
                    PassivityMode::Sequential { .. } => {
                        // The stroke velocity at the move's first sample, from y_f = T x + f.
                        let mut acc = self.f[var];
                        for (j, xv) in x.iter().enumerate() {
                            acc += self.tv[(var, j)] * xv;
                        }
                        acc
                    }
                }
            };
            let (lo, hi) = pas.interval(v);
            self.lb[var] = self.lb[var].max(lo);
            self.ub[var] = self.ub[var].min(hi);
        }
    }

    /// Whether `x` meets every row within `tol`.
    fn feasible(&self, x: &[f64], tol: f64) -> bool {
        let rc = self.gains.n_controls;
        for (var, &xv) in x.iter().enumerate() {
            if xv > self.ub[var] + tol || xv < self.lb[var] - tol {
                return false;
            }
        }
        if let Some(r) = &self.settings.rate_max {
            for (var, &xv) in x.iter().enumerate() {
                let prev = if var >= rc {
                    x[var - rc]
                } else {
                    self.u_last[var]
                };
                if (xv - prev).abs() > r[var % rc] + tol {
                    return false;
                }
            }
        }
        true
    }

    /// One control step.
    ///
    /// `stroke_velocity` holds the measured extension rate (m/s) of each actuator when
    /// passivity is on (it is ignored, and may be empty, otherwise).
    ///
    /// # Errors
    /// A signal of the wrong length or holding NaN/inf; the state is left unchanged.
    pub fn step(
        &mut self,
        y_prev: &[f64],
        d_prev: &[f64],
        d_preview: &[f64],
        stroke_velocity: &[f64],
    ) -> Result<&[f64], ControlError> {
        let rc = self.gains.n_controls;
        check_signal("y_prev", y_prev, self.hist.m)?;
        check_signal("d_prev", d_prev, self.hist.rd)?;
        check_signal("d_preview", d_preview, self.hist.hd * self.hist.rd)?;
        if self.settings.passivity.is_some() {
            check_signal("stroke_velocity", stroke_velocity, rc)?;
        }
        self.hist.push(y_prev, &self.u_last, d_prev, d_preview);
        let active =
            self.hist.seen >= self.hist.p || self.gains.settings.warm_up == WarmUp::ZeroHistory;
        if !active {
            self.u.iter_mut().for_each(|v| *v = 0.0);
            self.x.iter_mut().for_each(|v| *v = 0.0);
            self.u_last.iter_mut().for_each(|v| *v = 0.0);
            self.status = ConstrainedStatus::WarmUp;
            return Ok(&self.u);
        }
        let r = faer::Accum::Replace;
        mat_vec(&self.wx, &self.hist.z, &mut self.x_unc, r);
        mat_vec(&self.fz, &self.hist.z, &mut self.f, r);
        if !self.out.is_empty() {
            mat_vec(&self.wout, &self.hist.z, &mut self.f_out, r);
            self.y_out.copy_from_slice(&self.f_out);
            mat_vec(&self.tout, &self.x_unc, &mut self.y_out, faer::Accum::Add);
        }
        self.slack.iter_mut().for_each(|v| *v = 0.0);
        let v0: &[f64] = if self.settings.passivity.is_some() {
            stroke_velocity
        } else {
            &[]
        };
        self.bounds(v0, false);
        self.status = if self.settings.handling == ConstraintHandling::Clip {
            self.clip_first_move();
            ConstrainedStatus::Clipped
        } else if self.feasible(&self.x_unc, 0.0) && self.outputs_within() {
            self.x.copy_from_slice(&self.x_unc);
            ConstrainedStatus::Unconstrained
        } else {
            self.solve_qp(v0)
        };
        self.u.copy_from_slice(&self.x[..rc]);
        self.u_last.copy_from_slice(&self.u);
        Ok(&self.u)
    }

    /// Whether the predicted bounded outputs of the unconstrained sequence are within
    /// their bounds.
    fn outputs_within(&self) -> bool {
        let cons = &self.gains.settings.output_constraints;
        self.out
            .iter()
            .zip(&self.y_out)
            .all(|(o, y)| y.abs() <= cons[o.k].max_abs)
    }

    /// Slack used by each output constraint in the last step, in the output's unit (zeros
    /// when the bounds were met or no QP was solved).
    #[must_use]
    pub fn output_slack(&self) -> &[f64] {
        &self.slack
    }

    /// The fallback and clipping law: the unconstrained first move, clipped into its
    /// bounds (and rate limits); the rest of `x` is the unconstrained sequence.
    fn clip_first_move(&mut self) {
        self.x.copy_from_slice(&self.x_unc);
        self.project_first_move();
    }

    /// Clamps the first move of `x` into its bounds and rate limits.
    fn project_first_move(&mut self) {
        let rc = self.gains.n_controls;
        for i in 0..rc {
            let mut lo = self.lb[i];
            let mut hi = self.ub[i];
            if let Some(r) = &self.settings.rate_max {
                lo = lo.max(self.u_last[i] - r[i]);
                hi = hi.min(self.u_last[i] + r[i]);
            }
            if lo > hi {
                // Contradictory limits: the box limits alone win.
                lo = self.settings.u_min[i];
                hi = self.settings.u_max[i];
            }
            self.x[i] = self.x[i].clamp(lo, hi);
        }
    }

    fn fallback(&mut self, solver: SolverStatus) -> ConstrainedStatus {
        self.clip_first_move();
        ConstrainedStatus::Fallback { solver }
    }

    /// The QP's linear term `q` (commands and slacks) and right-hand sides `b` for this
    /// step's bounds, in the scaled variables.
    fn fill_qp_vectors(&mut self) {
        let s = self.scale;
        let n = self.x.len();
        mat_vec(
            &self.wq,
            &self.hist.z,
            &mut self.q[..n],
            faer::Accum::Replace,
        );
        self.q[..n].iter_mut().for_each(|v| *v *= s);
        if !self.sigma.is_empty() {
            let rho = Self::slack_penalty(&self.gains.h, s, &self.settings.soft);
            self.q[n..].iter_mut().for_each(|v| *v = rho);
        }
        let rc = self.gains.n_controls;
        let cons = &self.gains.settings.output_constraints;
        for (r, row) in self.rows.iter().enumerate() {
            self.b[r] = match *row {
                Row::Upper(v) => self.ub[v] / s,
                Row::Lower(v) => -self.lb[v] / s,
                Row::RateUp(v) => {
                    let d = self
                        .settings
                        .rate_max
                        .as_ref()
                        .map_or(f64::INFINITY, |r| r[v % rc]);
                    (d + if v < rc { self.u_last[v] } else { 0.0 }) / s
                }
                Row::RateDown(v) => {
                    let d = self
                        .settings
                        .rate_max
                        .as_ref()
                        .map_or(f64::INFINITY, |r| r[v % rc]);
                    (d - if v < rc { self.u_last[v] } else { 0.0 }) / s
                }
                Row::OutUpper(o) => {
                    let k = self.out[o].k;
                    (cons[k].max_abs - self.f_out[o]) / self.sigma[k]
                }
                Row::OutLower(o) => {
                    let k = self.out[o].k;
                    (cons[k].max_abs + self.f_out[o]) / self.sigma[k]
                }
                Row::Slack(_) => 0.0,
            };
        }
    }

    fn solve_qp(&mut self, v0: &[f64]) -> ConstrainedStatus {
        let passes = match self.settings.passivity.as_ref().map(|p| &p.mode) {
            Some(PassivityMode::Sequential { passes, .. }) => *passes,
            _ => 1,
        };
        let mut iterations = 0;
        let (mut active, mut dual_iterations, mut clarabel_used) = (0u32, 0u32, false);
        let tol = self.settings.qp.check_tolerance * self.scale;
        for pass in 0..passes {
            if pass > 0 {
                self.bounds(v0, true);
            }
            if (0..self.x.len()).any(|v| self.lb[v] > self.ub[v]) {
                return self.fallback(SolverStatus::Unsolved);
            }
            self.fill_qp_vectors();
            let (s, n) = (self.scale, self.x.len());
            let nv = self.q.len();
            let dual_cap = 4 * (nv + self.b.len());
            let dual_done = match self.dual.as_mut() {
                Some(d) => d
                    .solve(&self.q, &self.b, dual_cap, self.settings.qp.tolerance)
                    .is_ok(),
                None => false,
            };
            if let (true, Some(d)) = (dual_done, self.dual.as_ref()) {
                let sx = d.solution();
                for (xv, v) in self.x.iter_mut().zip(sx) {
                    *xv = v * s;
                }
                for (k, e) in self.slack.iter_mut().enumerate() {
                    *e = (sx[n + k] * self.sigma[k]).max(0.0);
                }
                active = active.max(u32::try_from(d.active().len()).unwrap_or(u32::MAX));
                dual_iterations += u32::try_from(d.iterations()).unwrap_or(u32::MAX);
            } else {
                let Some(solver) = self.solver.as_mut() else {
                    return self.fallback(SolverStatus::Unsolved);
                };
                let (q, b) = (&self.q, &self.b);
                let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                    if solver.update_q(q).is_err() || solver.update_b(b).is_err() {
                        return SolverStatus::NumericalError;
                    }
                    solver.solve();
                    solver.solution.status
                }));
                let status = outcome.unwrap_or(SolverStatus::NumericalError);
                if status != SolverStatus::Solved {
                    return self.fallback(status);
                }
                iterations += solver.solution.iterations;
                clarabel_used = true;
                let sx = &solver.solution.x;
                if sx.iter().any(|v| !v.is_finite()) {
                    return self.fallback(SolverStatus::NumericalError);
                }
                for (xv, v) in self.x.iter_mut().zip(sx) {
                    *xv = v * s;
                }
                for (k, e) in self.slack.iter_mut().enumerate() {
                    *e = (sx[n + k] * self.sigma[k]).max(0.0);
                }
            }
            if !self.feasible(&self.x, tol) {
                return self.fallback(SolverStatus::NumericalError);
            }
            // Remove the solver's tolerance-level overshoot so the applied move is exact.
            for v in 0..self.x.len() {
                self.x[v] = self.x[v].clamp(self.lb[v], self.ub[v]);
            }
            self.project_first_move();
        }
        if clarabel_used {
            ConstrainedStatus::Solved { iterations }
        } else {
            ConstrainedStatus::ActiveSet {
                active,
                iterations: dual_iterations,
            }
        }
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

    /// Forgets all history.
    pub fn reset(&mut self) {
        self.hist.reset();
        self.u_last.iter_mut().for_each(|v| *v = 0.0);
        self.u.iter_mut().for_each(|v| *v = 0.0);
        self.x.iter_mut().for_each(|v| *v = 0.0);
        self.status = ConstrainedStatus::WarmUp;
    }
}
