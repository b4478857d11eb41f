//! The clairvoyant bound (issue 18 item 7): how far a GPC law is from what an ideal active
//! suspension could do on the same road.
//!
//! A linear MPC on the **full measured state** of the nonlinear plant, with **perfect
//! knowledge of the road 1 s ahead** under every tire, hard-in-practice (heavily penalised)
//! travel constraints `|s_i| ≤ 0.090 m` at every corner over the horizon and the actuator
//! limit `|F| ≤ 1.5e5 N`. Its cost is the vertical floor acceleration at body points
//! `x = ±1 m` from the CG, `a_z(x) = z̈ − x·θ̈` (the quarter car: its body acceleration),
//! with small weights on pitch and roll acceleration and on force.
//!
//! The prediction model is [`vehicle_dyn::Plant::linearize`] (no lift-off, no bump stops,
//! mean damping rate) discretised *exactly* at the control period by the matrix exponential
//! of the augmented matrix `[[A, B], [0, 0]]·Δt` with a zero-order hold on every input. The
//! actuator force really is held over each period; the road is held at its value at the
//! middle of each period (height and vertical velocity), which makes the road's
//! discretisation error second order in Δt (a documented equivalent of a hold on a road
//! that is not piecewise constant).
//!
//! The future forces are blocked ([`block_lengths`]: `n_blocks` blocks of increasing length
//! over the horizon, first block one period), so the condensed QP has `n_corners·n_blocks`
//! force variables plus one slack per corner. It is set up once per run in Clarabel and only
//! `q` and `b` change from step to step. When the unconstrained optimum (a precomputed gain)
//! satisfies every constraint it *is* the QP's optimum and Clarabel is not called.
//!
//! The first move is applied with a zero-order hold to the real nonlinear plant (bump stops,
//! tire lift-off, asymmetric dampers), exactly as [`crate::run::run`] steps it, and the run is
//! recorded as a [`Trace`], so the usual metrics score it.

use crate::config::ControllerKind;
use crate::error::{ConfigError, SimError};
use crate::metrics::weighting::absorbed_power_w;
use crate::roads::{self, Road};
use crate::run::RunSpec;
use crate::setup::Setup;
use crate::summary::{SummaryRow, fmt_speed};
use crate::trace::Trace;
use crate::trace::trace_metrics;
use crate::vehicle::VehicleParams;
use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus,
};
use nalgebra::DMatrix;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;
use vehicle_dyn::road::{WheelInputs, WheelRoad};
use vehicle_dyn::{Plant, Quantity, SensorChannel, SensorModel};

/// Controller name of the bound in traces and summary rows.
pub const BOUND_NAME: &str = "bound";

/// Settings of the clairvoyant bound. Every field is checked by [`BoundSettings::validate`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BoundSettings {
    /// Prediction (and road preview) horizon, control periods (default 100 = 1 s).
    pub horizon_steps: usize,
    /// Number of move blocks over the horizon (default 12).
    pub n_blocks: usize,
    /// Travel limit at every corner, m (default 0.090; the bump stops are at 0.095).
    pub travel_limit_m: f64,
    /// Actuator force limit, N (default 1.5e5, Table 2).
    pub force_limit_n: f64,
    /// Distance of the two floor points ahead of and behind the CG, m (default 1).
    pub point_offset_m: f64,
    /// Weight of each floor-point acceleration, per (m/s²)² (default 1).
    pub floor_weight: f64,
    /// Weight of pitch acceleration, per (rad/s²)² (default 0.1).
    pub pitch_weight: f64,
    /// Weight of roll acceleration, per (rad/s²)² (default 0.1).
    pub roll_weight: f64,
    /// Weight of each force, per N² and period (default 1e-10: 10 kN costs as much as
    /// 0.1 m/s²).
    pub force_weight: f64,
    /// Linear penalty of the travel slack, per m (default 1e6; the quadratic one is 100×
    /// that per m²).
    pub slack_penalty: f64,
    /// Travel constraints are imposed at every period of the first `dense_travel_steps`
    /// prediction steps, then at the end of every block (default 10).
    pub dense_travel_steps: usize,
    /// Try the previous period's active set first (default true): a few steps of a
    /// primal active-set method from that guess, accepted only if the KKT conditions of the
    /// QP hold (every constraint met, multipliers ≥ 0, no slack used); otherwise Clarabel.
    pub warm_active_set: bool,
    /// Clarabel iteration cap (default 50).
    pub qp_max_iter: u32,
    /// Clarabel gap and feasibility tolerance (default 1e-7).
    pub qp_tolerance: f64,
}

impl Default for BoundSettings {
    fn default() -> Self {
        Self {
            horizon_steps: 100,
            n_blocks: 12,
            travel_limit_m: 0.090,
            force_limit_n: 1.5e5,
            point_offset_m: 1.0,
            floor_weight: 1.0,
            pitch_weight: 0.1,
            roll_weight: 0.1,
            force_weight: 1e-10,
            slack_penalty: 1e6,
            dense_travel_steps: 10,
            warm_active_set: true,
            qp_max_iter: 50,
            qp_tolerance: 1e-7,
        }
    }
}

impl BoundSettings {
    /// Refuses settings outside their domain with [`ConfigError::Invalid`] naming the field
    /// (`bound.<field>`).
    ///
    /// # Errors
    /// The first invalid field.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let bad = |field: &str, reason: String| {
            Err(ConfigError::Invalid {
                file: "<bound settings>".into(),
                field: format!("bound.{field}"),
                reason,
            })
        };
        if self.horizon_steps == 0 {
            return bad(
                "horizon_steps",
                "must be a positive number of control periods, got 0".into(),
            );
        }
        if self.n_blocks == 0 || self.n_blocks > self.horizon_steps {
            return bad(
                "n_blocks",
                format!(
                    "must be in 1 ..= horizon_steps ({}), got {}",
                    self.horizon_steps, self.n_blocks
                ),
            );
        }
        let positive = [
            ("travel_limit_m", self.travel_limit_m),
            ("force_limit_n", self.force_limit_n),
            ("force_weight", self.force_weight),
            ("slack_penalty", self.slack_penalty),
            ("qp_tolerance", self.qp_tolerance),
        ];
        for (f, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return bad(f, format!("must be finite and > 0, got {v}"));
            }
        }
        let nonneg = [
            ("point_offset_m", self.point_offset_m),
            ("floor_weight", self.floor_weight),
            ("pitch_weight", self.pitch_weight),
            ("roll_weight", self.roll_weight),
        ];
        for (f, v) in nonneg {
            if !(v.is_finite() && v >= 0.0) {
                return bad(f, format!("must be finite and ≥ 0, got {v}"));
            }
        }
        if self.qp_max_iter == 0 {
            return bad("qp_max_iter", "must be ≥ 1, got 0".into());
        }
        Ok(())
    }
}

/// Move-blocking lengths: `n_blocks` blocks covering `horizon` periods, growing
/// quadratically (block boundaries at `round(horizon·(i/n_blocks)²)`, each at least one
/// period long, the first one period). For 100 periods and 12 blocks:
/// 1, 2, 3, 5, 6, 8, 9, 10, 12, 13, 15, 16.
#[must_use]
pub fn block_lengths(horizon: usize, n_blocks: usize) -> Vec<usize> {
    let nb = n_blocks.clamp(1, horizon.max(1));
    let mut ends = Vec::with_capacity(nb);
    let mut prev = 0usize;
    for i in 1..=nb {
        let target = (horizon as f64 * (i as f64 / nb as f64).powi(2)).round() as usize;
        // Leave at least one period for each remaining block.
        let end = target.max(prev + 1).min(horizon - (nb - i));
        ends.push(end);
        prev = end;
    }
    let mut last = 0;
    ends.iter()
        .map(|&e| {
            let l = e - last;
            last = e;
            l
        })
        .collect()
}

/// Prediction steps (1-based: the state at the end of period j) at which the travel
/// constraints are imposed: every period for the first `dense`, then the end of every move
/// block (`block_lengths`). The travel is a slow signal (body modes and the road's
/// wavelength); the constraints ahead are re-imposed every period as they come closer.
#[must_use]
pub fn travel_checkpoints(horizon: usize, block_lengths: &[usize], dense: usize) -> Vec<usize> {
    let mut ends = Vec::with_capacity(block_lengths.len());
    let mut at = 0;
    for &l in block_lengths {
        at += l;
        ends.push(at);
    }
    (1..=horizon)
        .filter(|&j| j <= dense || ends.contains(&j))
        .collect()
}

/// The discretised linear model of a plant: `x⁺ = Φ x + Γ_u u + Γ_r r` with
/// `r = [z_r1…n, ż_r1…n]` held over the period, and the outputs of `channels` at the end
/// of the period: `y = C x + D_u u + D_r r`. Matrices row-major.
#[derive(Debug, Clone)]
pub struct DiscreteModel {
    /// States.
    pub n_states: usize,
    /// Corners (force inputs).
    pub n_corners: usize,
    /// Outputs.
    pub n_outputs: usize,
    /// Φ, `n × n`.
    pub phi: Vec<f64>,
    /// Γ_u, `n × n_corners`.
    pub gamma_u: Vec<f64>,
    /// Γ_r, `n × 2·n_corners`.
    pub gamma_r: Vec<f64>,
    /// C, `n_outputs × n`.
    pub c: Vec<f64>,
    /// D_u, `n_outputs × n_corners`.
    pub d_u: Vec<f64>,
    /// D_r, `n_outputs × 2·n_corners`.
    pub d_r: Vec<f64>,
}

pub(crate) fn row_major(m: &DMatrix<f64>) -> Vec<f64> {
    let mut v = Vec::with_capacity(m.len());
    for i in 0..m.nrows() {
        for j in 0..m.ncols() {
            v.push(m[(i, j)]);
        }
    }
    v
}

impl DiscreteModel {
    /// Linearises `plant` with `channels` (SI) and discretises it at `dt_s` by the matrix
    /// exponential of `[[A, B], [0, 0]]·dt_s` (exact for inputs held over the period).
    ///
    /// # Errors
    /// A channel the plant does not have.
    pub fn of(plant: &dyn Plant, channels: &SensorModel, dt_s: f64) -> Result<Self, SimError> {
        let lin = plant.linearize(channels)?;
        let n = lin.a.nrows();
        let nc = lin.n_corners;
        let nw = 3 * nc;
        let mut aug = DMatrix::zeros(n + nw, n + nw);
        aug.view_mut((0, 0), (n, n)).copy_from(&(&lin.a * dt_s));
        aug.view_mut((0, n), (n, nw)).copy_from(&(&lin.b * dt_s));
        let e = aug.exp();
        let phi = e.view((0, 0), (n, n)).into_owned();
        let gamma = e.view((0, n), (n, nw)).into_owned();
        let gamma_u = gamma.columns(0, nc).into_owned();
        let gamma_r = gamma.columns(nc, 2 * nc).into_owned();
        let d_u = lin.d.columns(0, nc).into_owned();
        let d_r = lin.d.columns(nc, 2 * nc).into_owned();
        Ok(Self {
            n_states: n,
            n_corners: nc,
            n_outputs: lin.c.nrows(),
            phi: row_major(&phi),
            gamma_u: row_major(&gamma_u),
            gamma_r: row_major(&gamma_r),
            c: row_major(&lin.c),
            d_u: row_major(&d_u),
            d_r: row_major(&d_r),
        })
    }

    /// One period: `x⁺ = Φ x + Γ_u u + Γ_r r` into `out`.
    pub fn step(&self, x: &[f64], u: &[f64], r: &[f64], out: &mut [f64]) {
        let (n, nc) = (self.n_states, self.n_corners);
        for i in 0..n {
            let mut s = dot(&self.phi[i * n..(i + 1) * n], x);
            s += dot(&self.gamma_u[i * nc..(i + 1) * nc], u);
            s += dot(&self.gamma_r[i * 2 * nc..(i + 1) * 2 * nc], r);
            out[i] = s;
        }
    }
}

#[inline]
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// The channels of the bound's model: heave, pitch and roll acceleration (full car), then
/// the stroke of every corner, SI.
pub(crate) fn bound_channels(nc: usize) -> SensorModel {
    let mut ch = vec![SensorChannel::new("heave_accel", Quantity::HeaveAccel, 1.0)];
    if nc == 4 {
        ch.push(SensorChannel::new("pitch_accel", Quantity::PitchAccel, 1.0));
        ch.push(SensorChannel::new("roll_accel", Quantity::RollAccel, 1.0));
    }
    for c in 0..nc {
        ch.push(SensorChannel::new(
            &format!("stroke_{c}"),
            Quantity::Stroke(c),
            1.0,
        ));
    }
    SensorModel { channels: ch }
}

/// Everything of the bound's MPC that does not depend on the road or the state, built
/// once per vehicle and shared by every run.
#[derive(Debug, Clone)]
pub struct BoundModel {
    settings: BoundSettings,
    model: DiscreteModel,
    /// Cost rows per step.
    ne: usize,
    /// Cost rows (weighted) as combinations of the model's outputs: `ne × n_outputs`.
    cost_map: Vec<f64>,
    nv: usize,
    /// Ψ: weighted cost outputs per unit blocked force, `(N·ne) × nv`.
    psi: Vec<f64>,
    /// Θ: strokes at the checkpoints per unit blocked force, `(n_check·nc) × nv`.
    theta: Vec<f64>,
    checkpoints: Vec<usize>,
    /// Unconstrained optimum `U* = −K e_free`, `nv × (N·ne)`.
    gain: Vec<f64>,
    /// `H = ΨᵀΨ + R`, `nv × nv` (row-major).
    hessian: Vec<f64>,
    /// `H⁻¹ θ_r` for every travel row r of Θ, `(n_check·nc) × nv`.
    hinv_theta: Vec<f64>,
    /// `θ_r H⁻¹ θ_s`, `(n_check·nc)²`.
    gram: Vec<f64>,
}

/// Force scale of the QP variables, N.
pub(crate) const FORCE_SCALE: f64 = 1e4;
/// Slack scale of the QP variables, m.
pub(crate) const SLACK_SCALE: f64 = 1e-3;

impl BoundModel {
    /// Builds the MPC's matrices for the plant of `setup` (the passive vehicle with an
    /// ideal actuator in parallel).
    ///
    /// # Errors
    /// Invalid settings or plant.
    pub fn new(setup: &Setup, settings: &BoundSettings) -> Result<Self, SimError> {
        settings.validate()?;
        let vehicle = &setup.vehicle;
        let plant = vehicle.plant(false).map_err(|source| {
            SimError::Config(ConfigError::Vehicle {
                file: setup.experiment.source.clone(),
                source: Box::new(source),
            })
        })?;
        let nc = vehicle.n_corners();
        let dt = vehicle.integrator.control_period_s();
        let model = DiscreteModel::of(plant.as_plant(), &bound_channels(nc), dt)?;
        let no = model.n_outputs;
        let s = settings;
        // Cost rows from the outputs [z̈, θ̈, φ̈, strokes…] (full) or [z̈, stroke] (quarter).
        let mut cost_map = Vec::new();
        let ne = if nc == 4 {
            let (wf, x) = (s.floor_weight.sqrt(), s.point_offset_m);
            let mut row = |entries: &[(usize, f64)]| {
                let mut r = vec![0.0; no];
                for &(i, v) in entries {
                    r[i] = v;
                }
                cost_map.extend(r);
            };
            row(&[(0, wf), (1, -wf * x)]);
            row(&[(0, wf), (1, wf * x)]);
            row(&[(1, s.pitch_weight.sqrt())]);
            row(&[(2, s.roll_weight.sqrt())]);
            4
        } else {
            let mut r = vec![0.0; no];
            r[0] = s.floor_weight.sqrt();
            cost_map.extend(r);
            1
        };
        let stroke0 = no - nc;
        let horizon = s.horizon_steps;
        let lengths = block_lengths(horizon, s.n_blocks);
        let nb = lengths.len();
        let block_of: Vec<usize> = lengths
            .iter()
            .enumerate()
            .flat_map(|(b, &l)| std::iter::repeat_n(b, l))
            .collect();
        let nv = nb * nc;
        let checkpoints = travel_checkpoints(horizon, &lengths, s.dense_travel_steps);
        let n = model.n_states;
        let mut psi = vec![0.0; horizon * ne * nv];
        let mut theta = vec![0.0; checkpoints.len() * nc * nv];
        let zero_r = vec![0.0; 2 * nc];
        let mut y = vec![0.0; no];
        for v in 0..nv {
            let (b, c) = (v / nc, v % nc);
            let mut x = vec![0.0; n];
            let mut x_next = vec![0.0; n];
            let mut u = vec![0.0; nc];
            let mut ck = 0;
            for j in 0..horizon {
                u.fill(0.0);
                if block_of[j] == b {
                    u[c] = 1.0;
                }
                model.step(&x, &u, &zero_r, &mut x_next);
                std::mem::swap(&mut x, &mut x_next);
                outputs(&model, &x, &u, &zero_r, &mut y);
                for e in 0..ne {
                    psi[(j * ne + e) * nv + v] = dot(&cost_map[e * no..(e + 1) * no], &y);
                }
                if ck < checkpoints.len() && checkpoints[ck] == j + 1 {
                    for k in 0..nc {
                        theta[(ck * nc + k) * nv + v] = y[stroke0 + k];
                    }
                    ck += 1;
                }
            }
        }
        // H = ΨᵀΨ + R, R = force weight × block length.
        let rows = horizon * ne;
        let psi_m = DMatrix::from_row_slice(rows, nv, &psi);
        let mut h = psi_m.transpose() * &psi_m;
        for v in 0..nv {
            h[(v, v)] += s.force_weight * lengths[v / nc] as f64;
        }
        let chol = h.clone().cholesky().ok_or_else(|| {
            SimError::Config(ConfigError::Invalid {
                file: "<bound settings>".into(),
                field: "bound.force_weight".into(),
                reason: "the condensed QP's Hessian is not positive definite".into(),
            })
        })?;
        let gain = chol.solve(&psi_m.transpose());
        let nt = checkpoints.len() * nc;
        let theta_m = DMatrix::from_row_slice(nt, nv, &theta);
        // Column r of H⁻¹Θᵀ is H⁻¹θ_r: stored transposed, one row per travel row.
        let hinv_theta_t = chol.solve(&theta_m.transpose());
        let gram = &theta_m * &hinv_theta_t;
        Ok(Self {
            settings: s.clone(),
            model,
            ne,
            cost_map,
            nv,
            psi,
            theta,
            checkpoints,
            gain: row_major(&gain),
            hinv_theta: row_major(&hinv_theta_t.transpose()),
            gram: row_major(&gram),
            hessian: row_major(&h),
        })
    }

    /// The discretised model.
    #[must_use]
    pub fn discrete_model(&self) -> &DiscreteModel {
        &self.model
    }

    /// The settings.
    #[must_use]
    pub fn settings(&self) -> &BoundSettings {
        &self.settings
    }

    /// Number of QP force variables (`n_corners · n_blocks`).
    #[must_use]
    pub fn n_force_variables(&self) -> usize {
        self.nv
    }

    fn solver(&self) -> Result<DefaultSolver<f64>, SimError> {
        let (nv, nc) = (self.nv, self.model.n_corners);
        let nx = nv + nc;
        let s = &self.settings;
        // P = 2 diag(s_F², …) H …, upper triangle, CSC; slacks: 2 ρ₂ s_S².
        let (mut colptr, mut rowval, mut nzval) = (vec![0usize], Vec::new(), Vec::new());
        for j in 0..nx {
            if j < nv {
                for i in 0..=j {
                    rowval.push(i);
                    nzval.push(2.0 * FORCE_SCALE * FORCE_SCALE * self.hessian[i * nv + j]);
                }
            } else {
                rowval.push(j);
                nzval.push(2.0 * 100.0 * s.slack_penalty * SLACK_SCALE * SLACK_SCALE);
            }
            colptr.push(rowval.len());
        }
        let p = CscMatrix::new(nx, nx, colptr, rowval, nzval);
        let a = self.constraint_matrix();
        let m = a.m;
        let settings = DefaultSettingsBuilder::default()
            .verbose(false)
            .presolve_enable(false)
            .max_iter(s.qp_max_iter)
            .tol_gap_abs(s.qp_tolerance)
            .tol_gap_rel(s.qp_tolerance)
            .tol_feas(s.qp_tolerance)
            .build()
            .map_err(|e| qp_error(&e.to_string()))?;
        let q = vec![0.0; nx];
        let b = vec![1.0; m];
        DefaultSolver::new(&p, &q, &a, &b, &[NonnegativeConeT(m)], settings)
            .map_err(|e| qp_error(&e.to_string()))
    }

    /// Rows: upper travel (checkpoint, corner), lower travel, force upper, force lower,
    /// slack ≥ 0.
    fn constraint_matrix(&self) -> CscMatrix<f64> {
        let (nv, nc) = (self.nv, self.model.n_corners);
        let nt = self.checkpoints.len() * nc;
        let m = 2 * nt + 2 * nv + nc;
        let mut cols: Vec<Vec<(usize, f64)>> = vec![Vec::new(); nv + nc];
        for r in 0..nt {
            let corner = r % nc;
            for v in 0..nv {
                let t = self.theta[r * nv + v] * FORCE_SCALE;
                if t != 0.0 {
                    cols[v].push((r, t));
                    cols[v].push((nt + r, -t));
                }
            }
            cols[nv + corner].push((r, -SLACK_SCALE));
            cols[nv + corner].push((nt + r, -SLACK_SCALE));
        }
        for v in 0..nv {
            cols[v].push((2 * nt + v, 1.0));
            cols[v].push((2 * nt + nv + v, -1.0));
        }
        for c in 0..nc {
            cols[nv + c].push((2 * nt + 2 * nv + c, -1.0));
        }
        let (mut colptr, mut rowval, mut nzval) = (vec![0usize], Vec::new(), Vec::new());
        for col in &mut cols {
            col.sort_by_key(|e| e.0);
            for &(r, v) in col.iter() {
                rowval.push(r);
                nzval.push(v);
            }
            colptr.push(rowval.len());
        }
        CscMatrix::new(m, nv + nc, colptr, rowval, nzval)
    }
}

pub(crate) fn qp_error(msg: &str) -> SimError {
    SimError::Metrics {
        run: "bound QP set-up".into(),
        message: msg.to_owned(),
    }
}

/// `y = C x + D_u u + D_r r`.
pub(crate) fn outputs(m: &DiscreteModel, x: &[f64], u: &[f64], r: &[f64], y: &mut [f64]) {
    let (n, nc) = (m.n_states, m.n_corners);
    for i in 0..m.n_outputs {
        y[i] = dot(&m.c[i * n..(i + 1) * n], x)
            + dot(&m.d_u[i * nc..(i + 1) * nc], u)
            + dot(&m.d_r[i * 2 * nc..(i + 1) * 2 * nc], r);
    }
}

/// The per-run state of the MPC: the Clarabel solver and work buffers.
struct Mpc<'a> {
    bm: &'a BoundModel,
    solver: DefaultSolver<f64>,
    r_mid: Vec<f64>,
    r_end: Vec<f64>,
    e_free: Vec<f64>,
    s_free: Vec<f64>,
    u_opt: Vec<f64>,
    u_unc: Vec<f64>,
    /// Active travel rows (k < nt: upper bound of row k; k ≥ nt: lower bound of row k − nt).
    active: Vec<usize>,
    q: Vec<f64>,
    b: Vec<f64>,
    qp_solves: usize,
    qp_failures: usize,
    qp_iterations: usize,
    warm_solves: usize,
}

/// Largest active set the warm start handles before handing over to Clarabel.
const MAX_ACTIVE: usize = 24;

impl<'a> Mpc<'a> {
    fn new(bm: &'a BoundModel) -> Result<Self, SimError> {
        let (h, nc) = (bm.settings.horizon_steps, bm.model.n_corners);
        let nt = bm.checkpoints.len() * nc;
        Ok(Self {
            bm,
            solver: bm.solver()?,
            r_mid: vec![0.0; h * 2 * nc],
            r_end: vec![0.0; h * 2 * nc],
            e_free: vec![0.0; h * bm.ne],
            s_free: vec![0.0; nt],
            u_opt: vec![0.0; bm.nv],
            u_unc: vec![0.0; bm.nv],
            active: Vec::new(),
            q: vec![0.0; bm.nv + nc],
            b: vec![0.0; 2 * nt + 2 * bm.nv + nc],
            qp_solves: 0,
            qp_failures: 0,
            qp_iterations: 0,
            warm_solves: 0,
        })
    }

    /// The first move for state `x0` at time `t` (plant clock) over `road`.
    fn first_move(&mut self, x0: &[f64], t: f64, dt: f64, road: &dyn WheelRoad, out: &mut [f64]) {
        let bm = self.bm;
        let m = &bm.model;
        let (n, nc, no, ne, nv) = (m.n_states, m.n_corners, m.n_outputs, bm.ne, bm.nv);
        let h = bm.settings.horizon_steps;
        let nr = 2 * nc;
        for j in 0..h {
            let (z, v) = self.r_mid[j * nr..(j + 1) * nr].split_at_mut(nc);
            road.sample(t + (j as f64 + 0.5) * dt, z, v);
            let (z, v) = self.r_end[j * nr..(j + 1) * nr].split_at_mut(nc);
            road.sample(t + (j + 1) as f64 * dt, z, v);
        }
        // Free response (no force).
        let mut x = x0.to_vec();
        let mut x_next = vec![0.0; n];
        let zero_u = vec![0.0; nc];
        let mut y = vec![0.0; no];
        let mut ck = 0;
        let stroke0 = no - nc;
        for j in 0..h {
            let rm = &self.r_mid[j * nr..(j + 1) * nr];
            m.step(&x, &zero_u, rm, &mut x_next);
            std::mem::swap(&mut x, &mut x_next);
            outputs(m, &x, &zero_u, &self.r_end[j * nr..(j + 1) * nr], &mut y);
            for e in 0..ne {
                self.e_free[j * ne + e] = dot(&bm.cost_map[e * no..(e + 1) * no], &y);
            }
            if ck < bm.checkpoints.len() && bm.checkpoints[ck] == j + 1 {
                for k in 0..nc {
                    self.s_free[ck * nc + k] = y[stroke0 + k];
                }
                ck += 1;
            }
        }
        // Unconstrained optimum.
        let rows = h * ne;
        for v in 0..nv {
            self.u_opt[v] = -dot(&bm.gain[v * rows..(v + 1) * rows], &self.e_free);
        }
        let s = &bm.settings;
        let nt = bm.checkpoints.len() * nc;
        let feasible = self.u_opt.iter().all(|u| u.abs() <= s.force_limit_n)
            && (0..nt).all(|r| {
                let st = self.s_free[r] + dot(&bm.theta[r * nv..(r + 1) * nv], &self.u_opt);
                st.abs() <= s.travel_limit_m
            });
        if feasible {
            self.active.clear();
        } else {
            self.u_unc.copy_from_slice(&self.u_opt);
            if s.warm_active_set && self.warm_start() {
                self.warm_solves += 1;
            } else {
                self.solve_qp();
            }
        }
        for c in 0..nc {
            out[c] = self.u_opt[c].clamp(-s.force_limit_n, s.force_limit_n);
        }
    }

    /// A primal active-set method from the previous active set on the hard-constrained QP
    /// (no slack): at most `2·MAX_ACTIVE` add/drop steps. Accepted (true, `u_opt` set) only
    /// at a KKT point: every travel row met to 1e-9 m, multipliers ≥ 0, every force within
    /// its limit and each corner's multipliers within the slack penalty (so σ = 0 is
    /// optimal for the softened QP too).
    fn warm_start(&mut self) -> bool {
        let bm = self.bm;
        let (nc, nv) = (bm.model.n_corners, bm.nv);
        let nt = bm.checkpoints.len() * nc;
        let s = &bm.settings;
        let l = s.travel_limit_m;
        let sgn = |k: usize| if k < nt { 1.0 } else { -1.0 };
        let row = |k: usize| k % nt;
        let mut w = std::mem::take(&mut self.active);
        w.retain(|&k| k < 2 * nt);
        let mut u = self.u_unc.clone();
        let mut lam: Vec<f64> = Vec::new();
        // Travel of row r under the unconstrained optimum.
        let st_unc: Vec<f64> = (0..nt)
            .map(|r| self.s_free[r] + dot(&bm.theta[r * nv..(r + 1) * nv], &self.u_unc))
            .collect();
        for _ in 0..2 * MAX_ACTIVE {
            let k = w.len();
            u.copy_from_slice(&self.u_unc);
            lam.clear();
            if k > 0 {
                let g = DMatrix::from_fn(k, k, |i, j| {
                    sgn(w[i]) * sgn(w[j]) * bm.gram[row(w[i]) * nt + row(w[j])]
                });
                let rhs = nalgebra::DVector::from_fn(k, |i, _| sgn(w[i]) * st_unc[row(w[i])] - l);
                let Some(chol) = g.cholesky() else {
                    return false;
                };
                lam.extend(chol.solve(&rhs).iter());
                let (imin, lmin) = lam
                    .iter()
                    .enumerate()
                    .fold(
                        (0, f64::INFINITY),
                        |a, (i, &v)| if v < a.1 { (i, v) } else { a },
                    );
                if lmin < 0.0 {
                    w.remove(imin);
                    continue;
                }
                for (i, &kk) in w.iter().enumerate() {
                    let m = &bm.hinv_theta[row(kk) * nv..(row(kk) + 1) * nv];
                    let f = lam[i] * sgn(kk);
                    for v in 0..nv {
                        u[v] -= f * m[v];
                    }
                }
            }
            let mut worst = (usize::MAX, 1e-9);
            for r in 0..nt {
                let st = self.s_free[r] + dot(&bm.theta[r * nv..(r + 1) * nv], &u);
                if st - l > worst.1 {
                    worst = (r, st - l);
                }
                if -st - l > worst.1 {
                    worst = (nt + r, -st - l);
                }
            }
            if worst.0 != usize::MAX {
                if w.contains(&worst.0) || w.len() >= MAX_ACTIVE {
                    return false;
                }
                w.push(worst.0);
                continue;
            }
            // A KKT point of the hard QP; is it the softened QP's (σ = 0) and within the
            // force limits?
            let mut per_corner = vec![0.0; nc];
            for (i, &kk) in w.iter().enumerate() {
                per_corner[row(kk) % nc] += 2.0 * lam[i];
            }
            if per_corner.iter().any(|&m| m > s.slack_penalty)
                || u.iter().any(|f| f.abs() > s.force_limit_n)
            {
                return false;
            }
            self.u_opt.copy_from_slice(&u);
            self.active = w;
            return true;
        }
        false
    }

    fn solve_qp(&mut self) {
        let bm = self.bm;
        let (nc, nv, ne) = (bm.model.n_corners, bm.nv, bm.ne);
        let s = &bm.settings;
        let rows = s.horizon_steps * ne;
        // q_U = 2 s_F Ψᵀ e_free; q_σ = ρ s_S.
        self.q[..nv].fill(0.0);
        for r in 0..rows {
            let e = self.e_free[r];
            if e != 0.0 {
                for v in 0..nv {
                    self.q[v] += bm.psi[r * nv + v] * e;
                }
            }
        }
        for v in 0..nv {
            self.q[v] *= 2.0 * FORCE_SCALE;
        }
        self.q[nv..].fill(s.slack_penalty * SLACK_SCALE);
        let nt = bm.checkpoints.len() * nc;
        let l = s.travel_limit_m;
        for r in 0..nt {
            self.b[r] = l - self.s_free[r];
            self.b[nt + r] = l + self.s_free[r];
        }
        let fl = s.force_limit_n / FORCE_SCALE;
        self.b[2 * nt..2 * nt + 2 * nv].fill(fl);
        self.b[2 * nt + 2 * nv..].fill(0.0);
        self.qp_solves += 1;
        let (q, b) = (&self.q, &self.b);
        let solver = &mut self.solver;
        let status = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            if solver.update_q(q).is_err() || solver.update_b(b).is_err() {
                return SolverStatus::NumericalError;
            }
            solver.solve();
            solver.solution.status
        }))
        .unwrap_or(SolverStatus::NumericalError);
        let ok = matches!(status, SolverStatus::Solved | SolverStatus::AlmostSolved)
            && self.solver.solution.x.iter().all(|v| v.is_finite());
        self.qp_iterations += self.solver.solution.iterations as usize;
        if ok {
            for v in 0..nv {
                self.u_opt[v] = self.solver.solution.x[v] * FORCE_SCALE;
            }
            // The active travel rows, for the next period's warm start.
            let sol = &self.solver.solution;
            let nt = bm.checkpoints.len() * nc;
            self.active.clear();
            self.active.extend(
                (0..2 * nt)
                    .filter(|&k| sol.z[k] > sol.s[k])
                    .take(MAX_ACTIVE),
            );
        } else {
            // Keep the unconstrained optimum (clipped by the caller) and count it.
            self.qp_failures += 1;
        }
    }
}

/// A run of the bound (or of the passive vehicle through the same loop) with what the
/// trace does not hold.
#[derive(Debug, Clone)]
pub struct BoundRun {
    /// The trace, as [`crate::run::run`] records it.
    pub trace: Trace,
    /// Pitch acceleration at the end of each period, rad/s² (0 for the quarter car).
    pub pitch_accel_radps2: Vec<f64>,
    /// QPs solved (periods where the unconstrained optimum broke a constraint).
    pub qp_solves: usize,
    /// QPs Clarabel did not solve (the unconstrained optimum, clipped, was applied).
    pub qp_failures: usize,
    /// Clarabel iterations over all QPs.
    pub qp_iterations: usize,
    /// Constrained periods solved by the warm-started active set (KKT verified).
    pub warm_solves: usize,
}

/// Runs the clairvoyant bound on one road at one speed (the controller of `spec` is
/// ignored; the trace is labelled `… bound`).
///
/// # Errors
/// Invalid settings, or the plant fails or diverges.
pub fn run_bound(
    setup: &Setup,
    spec: &RunSpec,
    settings: &BoundSettings,
) -> Result<Trace, SimError> {
    let bm = BoundModel::new(setup, settings)?;
    Ok(run_with(setup, spec, Some(&bm))?.trace)
}

/// The closed loop of the bound (`Some(model)`) or of the passive vehicle (`None`),
/// stepping the plant and recording the trace exactly as [`crate::run::run`] does for an
/// ideal actuator.
///
/// # Errors
/// The plant fails or diverges.
pub fn run_with(
    setup: &Setup,
    spec: &RunSpec,
    bound: Option<&BoundModel>,
) -> Result<BoundRun, SimError> {
    let e = &setup.experiment;
    let vehicle = &setup.vehicle;
    let name = if bound.is_some() {
        BOUND_NAME
    } else {
        ControllerKind::Passive.name()
    };
    let label = format!(
        "{} {} km/h {}",
        spec.road_name,
        fmt_speed(spec.speed_kmh),
        name
    );
    let nc = vehicle.n_corners();
    let m = vehicle.sensors.len();
    let dt = vehicle.integrator.control_period_s();
    let speed = spec.speed_kmh / 3.6;
    let n = (e.sweep.run_length_m / (speed * dt)).ceil() as usize;
    let mut plant = vehicle.plant(false).map_err(|source| {
        SimError::Config(ConfigError::Vehicle {
            file: e.source.clone(),
            source: Box::new(source),
        })
    })?;
    let inputs = WheelInputs::new(spec.road.clone(), speed, vehicle.wheelbase_m());
    let mut mpc = bound.map(Mpc::new).transpose()?;
    let mut force = vec![0.0; nc];
    let mut y_true = vec![0.0; m];
    let mut trace = Trace::new(&label, dt, n, m, nc);
    let mut pitch_accel = Vec::with_capacity(n);
    for _ in 0..n {
        let p = plant.as_plant_mut();
        let t = p.time_s();
        if let Some(mpc) = &mut mpc {
            mpc.first_move(p.state(), t, dt, &inputs, &mut force);
        }
        p.step(&inputs, &force, &mut [])
            .map_err(|source| SimError::Step {
                run: label.clone(),
                time_s: t,
                source,
            })?;
        vehicle.sensors.measure(&*p, &mut y_true)?;
        let accel = crate::run::body_accel_checked(&*p, &label, 0.0)?;
        let t_end = p.time_s();
        let z_end = inputs.heights_m(t_end);
        let mut rec = trace.push_step(t_end);
        // The same body, driver-point and contact signals as `run::run` records, so the
        // bound is scored by the same metrics.
        crate::run::record_body(&mut rec, &*p, &y_true, accel, &setup.experiment.metrics);
        pitch_accel.push(p.quantity(Quantity::PitchAccel).unwrap_or(0.0));
        for c in 0..nc {
            rec.wanted_n[c] = force[c];
            rec.force_n[c] = force[c];
            rec.stroke_velocity_mps[c] = p.stroke_velocity_mps(c).unwrap_or(0.0);
            rec.stroke_m[c] = p.stroke_m(c).unwrap_or(0.0);
            rec.tire_force_n[c] = p.tire_force_n(c).unwrap_or(0.0);
            rec.road_m[c] = z_end[c];
            rec.stop_force_n[c] = p.quantity(Quantity::StopForce(c)).unwrap_or(0.0);
        }
    }
    let p = plant.as_plant();
    for c in 0..nc {
        trace.static_wheel_load_n[c] = p.static_wheel_load_n(c).unwrap_or(f64::NAN);
    }
    let (qp_solves, qp_failures, qp_iterations, warm_solves) = mpc.map_or((0, 0, 0, 0), |m| {
        (m.qp_solves, m.qp_failures, m.qp_iterations, m.warm_solves)
    });
    Ok(BoundRun {
        trace,
        pitch_accel_radps2: pitch_accel,
        qp_solves,
        qp_failures,
        qp_iterations,
        warm_solves,
    })
}

/// One row of the bound's table: the passive vehicle or the bound on one road at one speed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BoundRow {
    /// Road name.
    pub road: String,
    /// Speed, km/h.
    pub speed_kmh: f64,
    /// `passive`, `bound` or `bound-semi-active`.
    pub controller: String,
    /// Periods simulated.
    pub steps: usize,
    /// Absorbed power of `a_z = z̈ − x·θ̈` at x = +offset (ahead of the CG), W.
    pub absorbed_power_front_w: f64,
    /// Absorbed power at x = −offset (behind the CG), W.
    pub absorbed_power_rear_w: f64,
    /// Absorbed power at the CG, W (the summary's).
    pub absorbed_power_cg_w: f64,
    /// Peak |suspension travel| over corners, m.
    pub peak_travel_m: f64,
    /// Whether any corner went past its bump or rebound stop.
    pub stop_contact: bool,
    /// Peak |actuator force| over corners, N.
    pub peak_force_n: f64,
    /// RMS actuator force over corners, N.
    pub rms_force_n: f64,
    /// QPs solved (bound only).
    pub qp_solves: usize,
    /// QPs not solved (bound only; the clipped unconstrained optimum was applied).
    pub qp_failures: usize,
    /// Clarabel iterations over all QPs (bound only).
    pub qp_iterations: usize,
    /// Constrained periods solved by the warm-started active set (bound only).
    pub warm_solves: usize,
}

/// The bound's results: its table and the usual summary rows (passive first per group).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BoundResults {
    /// The settings.
    pub settings: BoundSettings,
    /// Passive and bound per road and speed.
    pub rows: Vec<BoundRow>,
    /// The same runs through the summary pipeline (`sweep::trace_metrics`).
    pub summary: Vec<SummaryRow>,
}

/// Stop clearances per corner (compression, rebound), m.
fn stop_clearances(setup: &Setup) -> Vec<(f64, f64)> {
    match &setup.vehicle.params {
        VehicleParams::Full(p) => (0..4)
            .map(|i| {
                let s = if i < 2 { &p.front } else { &p.rear };
                (
                    s.suspension.travel_compression_m,
                    s.suspension.travel_rebound_m,
                )
            })
            .collect(),
        VehicleParams::Quarter(p) => vec![(
            p.suspension.travel_compression_m,
            p.suspension.travel_rebound_m,
        )],
    }
}

/// Scores a run for the bound's table.
///
/// # Errors
/// Non-finite signals.
pub fn bound_row(
    setup: &Setup,
    road: &str,
    speed_kmh: f64,
    run: &BoundRun,
    offset_m: f64,
) -> Result<BoundRow, SimError> {
    let t = &run.trace;
    let nc = t.n_corners;
    let fs = 1.0 / t.dt_s;
    let err = |e: crate::metrics::MetricsError| SimError::Metrics {
        run: t.label.clone(),
        message: e.to_string(),
    };
    let at = |x: f64| -> Vec<f64> {
        t.body_accel_mps2
            .iter()
            .zip(&run.pitch_accel_radps2)
            .map(|(z, th)| z - x * th)
            .collect()
    };
    let clear = stop_clearances(setup);
    let stop_contact = t.stroke_m.chunks(nc).any(|s| {
        s.iter()
            .zip(&clear)
            .any(|(&x, &(cp, rb))| x < -cp || x > rb)
    });
    let peak = |v: &[f64]| v.iter().fold(0.0f64, |a, b| a.max(b.abs()));
    let rms_force = (t.force_n.iter().map(|f| f * f).sum::<f64>() / t.force_n.len() as f64).sqrt();
    Ok(BoundRow {
        road: road.to_owned(),
        speed_kmh,
        // The label is `road speed km/h controller`.
        controller: run
            .trace
            .label
            .rsplit(' ')
            .next()
            .unwrap_or(ControllerKind::Passive.name())
            .to_owned(),
        steps: t.len(),
        absorbed_power_front_w: absorbed_power_w(&at(offset_m), fs).map_err(err)?,
        absorbed_power_rear_w: absorbed_power_w(&at(-offset_m), fs).map_err(err)?,
        absorbed_power_cg_w: absorbed_power_w(&t.body_accel_mps2, fs).map_err(err)?,
        peak_travel_m: peak(&t.stroke_m),
        stop_contact,
        peak_force_n: peak(&t.force_n),
        rms_force_n: rms_force,
        qp_solves: run.qp_solves,
        qp_failures: run.qp_failures,
        qp_iterations: run.qp_iterations,
        warm_solves: run.warm_solves,
    })
}

/// Roads long enough for the bound's preview: the run length plus the horizon at the
/// highest speed plus the wheelbase.
///
/// # Errors
/// A road is unknown or invalid.
pub fn bound_roads(
    setup: &Setup,
    names: &[String],
    speeds_kmh: &[f64],
    settings: &BoundSettings,
) -> Result<Vec<(String, Road)>, SimError> {
    let e = &setup.experiment;
    let vmax = speeds_kmh.iter().fold(0.0f64, |a, &b| a.max(b)) / 3.6;
    let dt = setup.vehicle.integrator.control_period_s();
    let needed = e.sweep.run_length_m
        + vmax * dt * (settings.horizon_steps + 2) as f64
        + setup.vehicle.wheelbase_m();
    names
        .iter()
        .map(|n| Ok((n.clone(), roads::build(e, n, needed)?)))
        .collect()
}

/// Runs the passive vehicle and the bound on every road × speed, in parallel on `threads`
/// rayon threads (0 = one per core); rows in grid order (roads, speeds as given, passive
/// then bound), independent of the thread count.
///
/// # Errors
/// Invalid settings or roads, or a run fails (the first failure in grid order).
pub fn bound_sweep(
    setup: &Setup,
    roads: &[String],
    speeds_kmh: &[f64],
    settings: &BoundSettings,
    threads: usize,
) -> Result<BoundResults, SimError> {
    let bm = BoundModel::new(setup, settings)?;
    let road_list = bound_roads(setup, roads, speeds_kmh, settings)?;
    let mut grid = Vec::new();
    for (name, road) in &road_list {
        for &v in speeds_kmh {
            for bound in [false, true] {
                grid.push((name.clone(), road.clone(), v, bound));
            }
        }
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| SimError::Output {
            path: PathBuf::from("<thread pool>"),
            message: e.to_string(),
        })?;
    let results: Vec<Result<(BoundRow, crate::metrics::RunMetrics, usize), SimError>> = pool
        .install(|| {
            grid.par_iter()
                .map(|(name, road, v, bound)| {
                    let spec = RunSpec {
                        road_name: name.clone(),
                        road: road.clone(),
                        speed_kmh: *v,
                        controller: ControllerKind::Passive,
                    };
                    let r = run_with(setup, &spec, bound.then_some(&bm))?;
                    let row = bound_row(setup, name, *v, &r, settings.point_offset_m)?;
                    let metrics = trace_metrics(setup, &r.trace)?;
                    Ok((row, metrics, r.trace.len()))
                })
                .collect()
        });
    let results = results.into_iter().collect::<Result<Vec<_>, _>>()?;
    let mut rows = Vec::with_capacity(results.len());
    let mut summary = Vec::with_capacity(results.len());
    for pair in results.chunks(2) {
        let open = &pair[0].1;
        for (row, m, steps) in pair {
            summary.push(SummaryRow::new(
                &row.road,
                row.speed_kmh,
                &row.controller,
                *steps,
                m,
                open,
            )?);
            rows.push(row.clone());
        }
    }
    Ok(BoundResults {
        settings: settings.clone(),
        rows,
        summary,
    })
}

/// CSV of the bound's rows.
///
/// # Errors
/// Serialisation fails (it does not for finite rows).
pub fn rows_csv(rows: &[BoundRow]) -> Result<String, SimError> {
    let mut w = csv::Writer::from_writer(Vec::new());
    for r in rows {
        w.serialize(r).map_err(|e| SimError::Output {
            path: PathBuf::from("bound.csv"),
            message: e.to_string(),
        })?;
    }
    let bytes = w.into_inner().map_err(|e| SimError::Output {
        path: PathBuf::from("bound.csv"),
        message: e.to_string(),
    })?;
    String::from_utf8(bytes).map_err(|e| SimError::Output {
        path: PathBuf::from("bound.csv"),
        message: e.to_string(),
    })
}
