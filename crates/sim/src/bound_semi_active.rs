//! The clairvoyant **semi-active** bound (issue 19 item 4): what the MR damper could do on
//! the same road if its coil current were chosen with full knowledge of the road ahead.
//!
//! The same receding-horizon linear MPC as [`crate::bound`] (full state of the nonlinear
//! plant, the road 1 s ahead under every tire, the exact zero-order-hold discretisation,
//! the quadratic move blocking, the soft travel constraints and the floor-point cost), but
//! on the vehicle **without** its stock dampers, whose input is the MR damper's force at
//! the wheel, constrained at every prediction step `j` and corner `c` to the force range
//! the damper has at that stroke velocity between its lowest and highest current:
//!
//! `F_min(v) ≤ F ≤ F_max(v)`, with `F_min/max(v) = r·F_strut,min/max(r·v)`
//! (`r` the motion ratio, [`crate::mr_element::MrElement::with_motion_ratio`]).
//!
//! That set is not convex in (F, v). It is handled by **sequential convex programming**:
//! the stroke velocities `v_j` of the previous iterate are held fixed, which makes the set a
//! box per step; the force is written `F_j = m_j + h_j·α_b(j)` with `m`, `h` the box's
//! middle and half-width at `v_j` and `α ∈ [−1, 1]` the blocked decision variable (a
//! normalised coil command), so the QP is convex; the stroke velocities are re-predicted
//! with the new forces and the boxes re-linearised, for up to
//! [`SemiActiveSettings::scp_iterations`] passes per control period. The first iterate of a
//! period is the previous period's last prediction shifted by one (at the first period: the
//! passive vehicle's linear free response). Each QP is solved by a primal active-set method
//! on the box alone ([`box_qp`]); only when its optimum breaks a travel constraint does
//! Clarabel solve the QP with the travel rows and their slacks.
//!
//! The first move is turned into a coil current by the damper's inverse
//! ([`crate::mr_element::MrElement::current_for`]) at the predicted mid-period stroke
//! velocity the box was taken at, and the nonlinear semi-active plant (MR dampers as force
//! elements at their substeps, coil dynamics, bump stops, lift-off) is stepped exactly as
//! [`crate::run::run`] steps it for an MR-damper law. The run is recorded as a [`Trace`]
//! and scored by the same metrics.

use crate::bound::{
    BoundRow, BoundRun, BoundSettings, DiscreteModel, SLACK_SCALE, block_lengths, bound_row, dot,
    outputs, run_with, travel_checkpoints,
};
use crate::config::ControllerKind;
use crate::error::{ConfigError, SimError};
use crate::mr_element::MrElement;
use crate::roads::Road;
use crate::run::RunSpec;
use crate::setup::Setup;
use crate::summary::{SummaryRow, fmt_speed};
use crate::trace::Trace;
use crate::trace::trace_metrics;
use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus,
};
use mr_damper::{InverseModel, PmState};
use nalgebra::DMatrix;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;
use vehicle_dyn::road::{WheelInputs, WheelRoad};
use vehicle_dyn::{ForceElement, Quantity, SensorChannel, SensorModel};

/// Controller name of the semi-active bound in traces and summary rows.
pub const SEMI_ACTIVE_BOUND_NAME: &str = "bound-semi-active";

/// Settings of the semi-active bound. Checked by [`SemiActiveSettings::validate`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SemiActiveSettings {
    /// The MPC's settings, shared with the active bound ([`BoundSettings`]): horizon,
    /// blocks, travel limit, cost weights, slack penalty, travel checkpoints, Clarabel's
    /// settings. `force_limit_n` and `warm_active_set` are not used (the damper's force
    /// range is the limit).
    pub mpc: BoundSettings,
    /// SCP passes per control period (default 3): each re-predicts the stroke velocities
    /// with the last forces and re-linearises the damper's force range at them.
    pub scp_iterations: usize,
    /// The SCP stops early when no first move (the force applied) changed by more than
    /// this between two passes, N (default 10).
    pub scp_tolerance_n: f64,
    /// Predict with the stock vehicle's linear (mean) damping as the nominal part of the
    /// damper force and box only the rest (default true; `docs/sim.md` says why: without
    /// it the prediction model is the undamped vehicle and the SCP does not converge).
    pub nominal_damping: bool,
    /// Fraction of the re-predicted stroke velocities taken into the next pass's
    /// linearisation point, `v ← v + β (v_new − v)`, in (0, 1] (default 0.5).
    pub velocity_relaxation: f64,
}

impl Default for SemiActiveSettings {
    fn default() -> Self {
        Self {
            mpc: BoundSettings::default(),
            scp_iterations: 3,
            scp_tolerance_n: 10.0,
            nominal_damping: true,
            velocity_relaxation: 0.5,
        }
    }
}

impl SemiActiveSettings {
    /// Refuses settings outside their domain with [`ConfigError::Invalid`] naming the field
    /// (`bound.<field>`).
    ///
    /// # Errors
    /// The first invalid field.
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.mpc.validate()?;
        let bad = |field: &str, reason: String| {
            Err(ConfigError::Invalid {
                file: "<bound settings>".into(),
                field: format!("bound.{field}"),
                reason,
            })
        };
        if self.scp_iterations == 0 || self.scp_iterations > 50 {
            return bad(
                "scp_iterations",
                format!("must be in 1 ..= 50, got {}", self.scp_iterations),
            );
        }
        if !(self.scp_tolerance_n.is_finite() && self.scp_tolerance_n >= 0.0) {
            return bad(
                "scp_tolerance_n",
                format!("must be finite and ≥ 0, got {}", self.scp_tolerance_n),
            );
        }
        if !(self.velocity_relaxation > 0.0 && self.velocity_relaxation <= 1.0) {
            return bad(
                "velocity_relaxation",
                format!("must be in (0, 1], got {}", self.velocity_relaxation),
            );
        }
        Ok(())
    }
}

/// The stock dampers' linear (mean of compression and rebound) rate at the wheel per
/// corner, N·s/m: what `Plant::linearize` of the stock vehicle uses.
fn stock_damping(setup: &Setup) -> Vec<f64> {
    use crate::vehicle::VehicleParams;
    let mean = |s: &vehicle_dyn::SuspensionParams| {
        0.5 * (s.wheel_damping_compression_ns_per_m() + s.wheel_damping_rebound_ns_per_m())
    };
    match &setup.vehicle.params {
        VehicleParams::Full(p) => (0..4)
            .map(|i| {
                mean(if i < 2 {
                    &p.front.suspension
                } else {
                    &p.rear.suspension
                })
            })
            .collect(),
        VehicleParams::Quarter(p) => vec![mean(&p.suspension)],
    }
}

/// The channels of the semi-active model: the active bound's (heave, pitch, roll
/// acceleration, strokes), then the stroke velocity of every corner, SI.
fn channels(nc: usize) -> SensorModel {
    let mut ch = crate::bound::bound_channels(nc).channels;
    for c in 0..nc {
        ch.push(SensorChannel::new(
            &format!("stroke_velocity_{c}"),
            Quantity::StrokeVelocity(c),
            1.0,
        ));
    }
    SensorModel { channels: ch }
}

/// Everything of the semi-active bound that does not depend on the road or the state,
/// built once per vehicle and shared by every run.
#[derive(Debug, Clone)]
pub struct SemiActiveModel {
    settings: SemiActiveSettings,
    /// The prediction model: the stock vehicle (linear mean damping `c`) with input
    /// `u = F + c·v`, or with `nominal_damping = false` the vehicle without dampers with
    /// input `u = F`.
    model: DiscreteModel,
    /// `c` per corner, N·s/m (0 without nominal damping).
    nominal_c: Vec<f64>,
    /// The stock passive vehicle (same channels), for the first period's velocity guess.
    passive: DiscreteModel,
    /// One MR damper per corner (for its force range; its own state is not used).
    dampers: Vec<MrElement>,
    ne: usize,
    cost_map: Vec<f64>,
    lengths: Vec<usize>,
    block_of: Vec<usize>,
    checkpoints: Vec<usize>,
    /// Cost rows at the end of period `l` per unit force at corner `c` in period 0:
    /// `[(l·nc + c)·ne + e]`.
    markov_cost: Vec<f64>,
    /// Strokes likewise: `[(l·nc + c)·nc + k]`.
    markov_stroke: Vec<f64>,
}

impl SemiActiveModel {
    /// Builds the MPC's model for the vehicle of `setup`.
    ///
    /// # Errors
    /// Invalid settings or plant.
    pub fn new(setup: &Setup, settings: &SemiActiveSettings) -> Result<Self, SimError> {
        settings.validate()?;
        let vehicle = &setup.vehicle;
        let verr = |source| {
            SimError::Config(ConfigError::Vehicle {
                file: setup.experiment.source.clone(),
                source: Box::new(source),
            })
        };
        let nc = vehicle.n_corners();
        let dt = vehicle.integrator.control_period_s();
        let ch = channels(nc);
        let semi = vehicle.plant(true).map_err(verr)?;
        let stock = vehicle.plant(false).map_err(verr)?;
        let passive = DiscreteModel::of(stock.as_plant(), &ch, dt)?;
        let (model, nominal_c) = if settings.nominal_damping {
            (passive.clone(), stock_damping(setup))
        } else {
            (DiscreteModel::of(semi.as_plant(), &ch, dt)?, vec![0.0; nc])
        };
        let no = model.n_outputs;
        let s = &settings.mpc;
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
        let h = s.horizon_steps;
        let lengths = block_lengths(h, s.n_blocks);
        let block_of: Vec<usize> = lengths
            .iter()
            .enumerate()
            .flat_map(|(b, &l)| std::iter::repeat_n(b, l))
            .collect();
        let checkpoints = travel_checkpoints(h, &lengths, s.dense_travel_steps);
        let stroke0 = no - 2 * nc;
        let n = model.n_states;
        let mut markov_cost = vec![0.0; h * nc * ne];
        let mut markov_stroke = vec![0.0; h * nc * nc];
        let zero_r = vec![0.0; 2 * nc];
        let mut y = vec![0.0; no];
        for c in 0..nc {
            let mut x = vec![0.0; n];
            let mut x_next = vec![0.0; n];
            let mut u = vec![0.0; nc];
            for l in 0..h {
                u.fill(0.0);
                if l == 0 {
                    u[c] = 1.0;
                }
                model.step(&x, &u, &zero_r, &mut x_next);
                std::mem::swap(&mut x, &mut x_next);
                outputs(&model, &x, &u, &zero_r, &mut y);
                for e in 0..ne {
                    markov_cost[(l * nc + c) * ne + e] = dot(&cost_map[e * no..(e + 1) * no], &y);
                }
                for k in 0..nc {
                    markov_stroke[(l * nc + c) * nc + k] = y[stroke0 + k];
                }
            }
        }
        Ok(Self {
            settings: settings.clone(),
            model,
            nominal_c,
            passive,
            dampers: vehicle.mr_elements(0.0),
            ne,
            cost_map,
            lengths,
            block_of,
            checkpoints,
            markov_cost,
            markov_stroke,
        })
    }

    /// The settings.
    #[must_use]
    pub fn settings(&self) -> &SemiActiveSettings {
        &self.settings
    }

    /// The damper's force range at the wheel of `corner` at wheel stroke velocity
    /// `v_mps`, N: `r·[F_min, F_max](r·v)` over the current limits (no hysteresis state).
    #[must_use]
    pub fn force_range_n(&self, corner: usize, v_mps: f64) -> (f64, f64) {
        let d = &self.dampers[corner];
        let r = d.motion_ratio();
        let b = d.damper().force_bounds(&PmState { z: 0.0 }, 0.0, r * v_mps);
        (r * b.min_n, r * b.max_n)
    }
}

/// What the SCP planned at one control period, per corner: the first move and the stroke
/// velocity its force range was taken at.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PlannedMove {
    /// The planned damper force at the wheel over the period, N.
    pub force_n: f64,
    /// The predicted mid-period wheel stroke velocity the range was taken at, m/s.
    pub stroke_velocity_mps: f64,
}

/// What the SCP did over a run.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct ScpStats {
    /// Control periods planned.
    pub periods: usize,
    /// SCP passes over all periods.
    pub passes: usize,
    /// Periods whose last pass still changed a first move by more than the tolerance.
    pub unconverged: usize,
    /// QPs settled by the box active-set method (no travel constraint broken).
    pub box_solves: usize,
    /// QPs that needed Clarabel (a travel constraint was active).
    pub clarabel_solves: usize,
    /// QPs neither solved (the clipped previous iterate was kept).
    pub failures: usize,
    /// Mean over periods of the largest change of a first move in the last pass, N.
    pub mean_first_move_change_n: f64,
    /// Mean over periods of the largest change of any planned force over the horizon in
    /// the last pass, N (large: where a predicted stroke velocity changes sign, the force
    /// range flips side).
    pub mean_horizon_change_n: f64,
}

/// A run of the semi-active bound with what the trace does not hold.
#[derive(Debug, Clone)]
pub struct SemiActiveRun {
    /// The trace and pitch accelerations, as the active bound's.
    pub run: BoundRun,
    /// The planned first move of every period, `[k·nc + c]`.
    pub moves: Vec<PlannedMove>,
    /// The SCP's statistics.
    pub stats: ScpStats,
}

/// Minimises `½ xᵀ H x + qᵀ x` subject to `−1 ≤ x ≤ 1` by a primal active-set method from
/// `x` (clipped into the box first); `H` symmetric positive definite, `n × n`. Returns the
/// number of iterations, or `None` if the iteration cap (`4·n + 10`) was reached or a
/// sub-problem could not be factored. The result is a verified KKT point: free variables'
/// gradients below `tol`, bound variables' multipliers ≥ −`tol`.
pub fn box_qp(h: &DMatrix<f64>, q: &[f64], x: &mut [f64], tol: f64) -> Option<usize> {
    let n = q.len();
    for v in x.iter_mut() {
        *v = v.clamp(-1.0, 1.0);
    }
    // Working set: −1 (at the lower bound), +1 (at the upper), 0 (free).
    let mut w: Vec<i8> = x
        .iter()
        .map(|&v| {
            if v <= -1.0 {
                -1
            } else if v >= 1.0 {
                1
            } else {
                0
            }
        })
        .collect();
    let mut free = Vec::with_capacity(n);
    for it in 0..4 * n + 10 {
        free.clear();
        free.extend((0..n).filter(|&i| w[i] == 0));
        // Sub-problem on the free variables, the others at their bounds.
        let nf = free.len();
        let mut target = x.to_vec();
        if nf > 0 {
            let hff = DMatrix::from_fn(nf, nf, |a, b| h[(free[a], free[b])]);
            let rhs = nalgebra::DVector::from_fn(nf, |a, _| {
                let i = free[a];
                let mut s = -q[i];
                for j in 0..n {
                    if w[j] != 0 {
                        s -= h[(i, j)] * f64::from(w[j]);
                    }
                }
                s
            });
            let chol = hff.cholesky()?;
            let sol = chol.solve(&rhs);
            for (a, &i) in free.iter().enumerate() {
                target[i] = sol[a];
            }
        }
        for j in 0..n {
            if w[j] != 0 {
                target[j] = f64::from(w[j]);
            }
        }
        // Ratio test: the longest step towards the target that stays in the box.
        let mut t = 1.0f64;
        let mut blocking = None;
        for &i in &free {
            let d = target[i] - x[i];
            if d > 0.0 && target[i] > 1.0 {
                let ti = (1.0 - x[i]) / d;
                if ti < t {
                    t = ti;
                    blocking = Some((i, 1i8));
                }
            } else if d < 0.0 && target[i] < -1.0 {
                let ti = (-1.0 - x[i]) / d;
                if ti < t {
                    t = ti;
                    blocking = Some((i, -1i8));
                }
            }
        }
        for i in 0..n {
            x[i] += t * (target[i] - x[i]);
        }
        if let Some((i, side)) = blocking {
            x[i] = f64::from(side);
            w[i] = side;
            continue;
        }
        // At the sub-problem's optimum: check the multipliers of the bound variables.
        let grad = |i: usize| -> f64 {
            let mut g = q[i];
            for j in 0..n {
                g += h[(i, j)] * x[j];
            }
            g
        };
        let mut worst = (usize::MAX, -tol);
        for i in 0..n {
            if w[i] != 0 {
                // Multiplier of the active bound: −g at the upper, +g at the lower.
                let lam = -f64::from(w[i]) * grad(i);
                if lam < worst.1 {
                    worst = (i, lam);
                }
            }
        }
        if worst.0 == usize::MAX {
            // Verify: free gradients vanish.
            if free.iter().all(|&i| grad(i).abs() <= tol.max(1e-9)) {
                return Some(it + 1);
            }
            return None;
        }
        w[worst.0] = 0;
    }
    None
}

/// The per-run state of the SCP.
struct Scp<'a> {
    sm: &'a SemiActiveModel,
    r_mid: Vec<f64>,
    r_end: Vec<f64>,
    /// Mid-period stroke velocities the boxes are taken at, `[j·nc + c]`.
    v_guess: Vec<f64>,
    v_new: Vec<f64>,
    forces: Vec<f64>,
    forces_prev: Vec<f64>,
    mid: Vec<f64>,
    half: Vec<f64>,
    /// `c·v̄` per step and corner, N.
    shift: Vec<f64>,
    u: Vec<f64>,
    alpha: Vec<f64>,
    have_plan: bool,
    y: Vec<f64>,
    stats: ScpStats,
    change_sum: f64,
    first_change_sum: f64,
}

impl<'a> Scp<'a> {
    fn new(sm: &'a SemiActiveModel) -> Self {
        let (h, nc) = (sm.settings.mpc.horizon_steps, sm.model.n_corners);
        let nv = sm.lengths.len() * nc;
        Self {
            sm,
            r_mid: vec![0.0; h * 2 * nc],
            r_end: vec![0.0; h * 2 * nc],
            v_guess: vec![0.0; h * nc],
            v_new: vec![0.0; h * nc],
            forces: vec![0.0; h * nc],
            forces_prev: vec![0.0; h * nc],
            mid: vec![0.0; h * nc],
            half: vec![0.0; h * nc],
            shift: vec![0.0; h * nc],
            u: vec![0.0; h * nc],
            alpha: vec![0.0; nv],
            have_plan: false,
            y: vec![0.0; h * sm.model.n_outputs],
            stats: ScpStats::default(),
            change_sum: 0.0,
            first_change_sum: 0.0,
        }
    }

    /// Simulates `model` from `x0` under the forces `u` (`[j·nc + c]`) and the sampled
    /// road; fills `self.y` with the outputs at the end of every period and `v_out` with
    /// the mid-period stroke velocities (the mean of the period's end values).
    fn simulate(&mut self, model: &DiscreteModel, x0: &[f64], u: &[f64], velocities: bool) {
        let (n, nc, no) = (model.n_states, model.n_corners, model.n_outputs);
        let h = self.sm.settings.mpc.horizon_steps;
        let nr = 2 * nc;
        let v0 = no - nc;
        let mut x = x0.to_vec();
        let mut x_next = vec![0.0; n];
        let mut y0 = vec![0.0; no];
        outputs(model, x0, &u[..nc], &self.r_mid[..nr], &mut y0);
        for j in 0..h {
            let uj = &u[j * nc..(j + 1) * nc];
            model.step(&x, uj, &self.r_mid[j * nr..(j + 1) * nr], &mut x_next);
            std::mem::swap(&mut x, &mut x_next);
            let yj = &mut self.y[j * no..(j + 1) * no];
            outputs(model, &x, uj, &self.r_end[j * nr..(j + 1) * nr], yj);
        }
        if velocities {
            for j in 0..h {
                for c in 0..nc {
                    let start = if j == 0 {
                        y0[v0 + c]
                    } else {
                        self.y[(j - 1) * no + v0 + c]
                    };
                    self.v_new[j * nc + c] = 0.5 * (start + self.y[j * no + v0 + c]);
                }
            }
        }
    }
    /// Ψ (cost rows per unit α) and Θ (strokes at the checkpoints per unit α) for the
    /// current boxes.
    fn sensitivities(&self) -> (DMatrix<f64>, DMatrix<f64>) {
        let sm = self.sm;
        let (nc, ne) = (sm.model.n_corners, sm.ne);
        let h = sm.settings.mpc.horizon_steps;
        let nv = sm.lengths.len() * nc;
        let nt = sm.checkpoints.len() * nc;
        let mut psi = DMatrix::<f64>::zeros(h * ne, nv);
        let mut theta = DMatrix::<f64>::zeros(nt, nv);
        for j in 0..h {
            let b = sm.block_of[j];
            for c in 0..nc {
                let hw = self.half[j * nc + c];
                if hw == 0.0 {
                    continue;
                }
                let col = b * nc + c;
                for k in j..h {
                    let g = &sm.markov_cost[((k - j) * nc + c) * ne..((k - j) * nc + c + 1) * ne];
                    for e in 0..ne {
                        psi[(k * ne + e, col)] += hw * g[e];
                    }
                }
                for (ck, &j1) in sm.checkpoints.iter().enumerate() {
                    let k = j1 - 1;
                    if k < j {
                        continue;
                    }
                    let g = &sm.markov_stroke[((k - j) * nc + c) * nc..((k - j) * nc + c + 1) * nc];
                    for kk in 0..nc {
                        theta[(ck * nc + kk, col)] += hw * g[kk];
                    }
                }
            }
        }
        (psi, theta)
    }

    /// The QP's Hessian and linear term from Ψ and the response to the box middles `e0`.
    fn quadratic_cost(&self, psi: &DMatrix<f64>, e0: &[f64]) -> (DMatrix<f64>, Vec<f64>) {
        let sm = self.sm;
        let nc = sm.model.n_corners;
        let h = sm.settings.mpc.horizon_steps;
        let wf = sm.settings.mpc.force_weight;
        // Cost αᵀHα + 2 qᵀα (+ const): H = ΨᵀΨ + w_F Σ h², q = Ψᵀe0 + w_F Σ m h.
        let mut hess = psi.tr_mul(psi);
        let e0v = nalgebra::DVector::from_column_slice(e0);
        let qv = psi.tr_mul(&e0v);
        let mut q: Vec<f64> = qv.iter().copied().collect();
        for j in 0..h {
            let b = sm.block_of[j];
            for c in 0..nc {
                let (mj, hj) = (self.mid[j * nc + c], self.half[j * nc + c]);
                hess[(b * nc + c, b * nc + c)] += wf * hj * hj;
                q[b * nc + c] += wf * mj * hj;
            }
        }
        (hess, q)
    }

    /// Plans the period starting at plant time `t` from state `x0`; writes the first move
    /// into `out`.
    /// The pass's box QP in α (the travel rows screened in when the box optimum breaks
    /// them); `self.alpha` takes the solution, or its clipped previous value on failure.
    fn solve_alpha(
        &mut self,
        hess: &mut DMatrix<f64>,
        q: &[f64],
        theta: &DMatrix<f64>,
        s0: &[f64],
    ) {
        let sm = self.sm;
        let s = &sm.settings;
        let nv = q.len();
        let nt = s0.len();
        let scale = (0..nv).map(|i| hess[(i, i)]).fold(0.0f64, f64::max);
        let reg = 1e-10 * scale + 1e-12;
        for i in 0..nv {
            hess[(i, i)] += reg;
        }
        let qmax = q.iter().fold(0.0f64, |a, &b| a.max(b.abs()));
        let tol = 1e-9 * (scale + qmax) + 1e-12;
        let mut alpha = self.alpha.clone();
        let solved_box = box_qp(hess, q, &mut alpha, tol).is_some();
        let travel_ok = |a: &[f64]| {
            (0..nt).all(|r| {
                let st = s0[r] + (0..nv).map(|v| theta[(r, v)] * a[v]).sum::<f64>();
                st.abs() <= s.mpc.travel_limit_m + 1e-9
            })
        };
        if solved_box && travel_ok(&alpha) {
            self.stats.box_solves += 1;
            self.alpha.copy_from_slice(&alpha);
        } else if let Some(a) = screened_qp(sm, hess, q, theta, s0, &alpha) {
            self.stats.clarabel_solves += 1;
            self.alpha.copy_from_slice(&a);
        } else {
            self.stats.failures += 1;
            if solved_box {
                self.alpha.copy_from_slice(&alpha);
            } else {
                for a in &mut self.alpha {
                    *a = a.clamp(-1.0, 1.0);
                }
            }
        }
    }

    fn plan(&mut self, x0: &[f64], t: f64, dt: f64, road: &dyn WheelRoad, out: &mut [PlannedMove]) {
        let sm = self.sm;
        let s = &sm.settings;
        let m = &sm.model;
        let (nc, no, ne) = (m.n_corners, m.n_outputs, sm.ne);
        let h = s.mpc.horizon_steps;
        let _nb = sm.lengths.len();
        let nr = 2 * nc;
        for j in 0..h {
            let (z, v) = self.r_mid[j * nr..(j + 1) * nr].split_at_mut(nc);
            road.sample(t + (j as f64 + 0.5) * dt, z, v);
            let (z, v) = self.r_end[j * nr..(j + 1) * nr].split_at_mut(nc);
            road.sample(t + (j + 1) as f64 * dt, z, v);
        }
        // First iterate of the stroke velocities.
        if self.have_plan {
            self.v_guess.copy_within(nc.., 0);
            let last = (h - 1) * nc;
            if h > 1 {
                self.v_guess.copy_within(last - nc..last, last);
            }
            self.forces_prev.copy_within(nc.., 0);
        } else {
            let zero = vec![0.0; h * nc];
            self.simulate(&sm.passive, x0, &zero, true);
            self.v_guess.copy_from_slice(&self.v_new);
            self.forces_prev.fill(0.0);
        }
        self.stats.periods += 1;
        let nt = sm.checkpoints.len() * nc;
        let stroke0 = no - 2 * nc;
        let mut last_change = 0.0f64;
        let mut first_change = 0.0f64;
        let mut e0 = vec![0.0; h * ne];
        let mut s0 = vec![0.0; nt];
        for _pass in 0..s.scp_iterations {
            self.stats.passes += 1;
            for j in 0..h {
                for c in 0..nc {
                    let i = j * nc + c;
                    let (lo, hi) = sm.force_range_n(c, self.v_guess[i]);
                    self.mid[i] = 0.5 * (lo + hi);
                    self.half[i] = 0.5 * (hi - lo);
                    self.shift[i] = sm.nominal_c[c] * self.v_guess[i];
                    self.u[i] = self.mid[i] + self.shift[i];
                }
            }
            // Response to the box middles.
            let u = std::mem::take(&mut self.u);
            self.simulate(m, x0, &u, false);
            self.u = u;
            for j in 0..h {
                let yj = &self.y[j * no..(j + 1) * no];
                for e in 0..ne {
                    e0[j * ne + e] = dot(&sm.cost_map[e * no..(e + 1) * no], yj);
                }
            }
            for (ck, &j1) in sm.checkpoints.iter().enumerate() {
                for k in 0..nc {
                    s0[ck * nc + k] = self.y[(j1 - 1) * no + stroke0 + k];
                }
            }
            let (psi, theta) = self.sensitivities();
            let (mut hess, q) = self.quadratic_cost(&psi, &e0);
            self.solve_alpha(&mut hess, &q, &theta, &s0);
            // Forces of this pass and the velocities they give.
            for j in 0..h {
                let b = sm.block_of[j];
                for c in 0..nc {
                    let i = j * nc + c;
                    self.forces[i] = self.mid[i] + self.half[i] * self.alpha[b * nc + c];
                    self.u[i] = self.forces[i] + self.shift[i];
                }
            }
            last_change = self
                .forces
                .iter()
                .zip(&self.forces_prev)
                .fold(0.0f64, |a, (f, p)| a.max((f - p).abs()));
            first_change = self.forces[..nc]
                .iter()
                .zip(&self.forces_prev[..nc])
                .fold(0.0f64, |a, (f, p)| a.max((f - p).abs()));
            self.forces_prev.copy_from_slice(&self.forces);
            let u = std::mem::take(&mut self.u);
            self.simulate(m, x0, &u, true);
            self.u = u;
            for c in 0..nc {
                out[c] = PlannedMove {
                    force_n: self.forces[c],
                    stroke_velocity_mps: self.v_guess[c],
                };
            }
            let beta = s.velocity_relaxation;
            for (g, n) in self.v_guess.iter_mut().zip(&self.v_new) {
                *g += beta * (n - *g);
            }
            if first_change <= s.scp_tolerance_n {
                break;
            }
        }
        if first_change > s.scp_tolerance_n {
            self.stats.unconverged += 1;
        }
        self.change_sum += last_change;
        self.first_change_sum += first_change;
        self.have_plan = true;
    }
}

/// The QP with the travel rows, by constraint screening: Clarabel first gets the travel
/// rows whose travel at `alpha` (the box optimum) is beyond 80 % of the limit, then any
/// row its solution breaks is added and the QP re-solved (at most 5 rounds; then every row).
/// The returned optimum meets every travel row within its slack.
fn screened_qp(
    sm: &SemiActiveModel,
    hess: &DMatrix<f64>,
    q: &[f64],
    theta: &DMatrix<f64>,
    s0: &[f64],
    alpha: &[f64],
) -> Option<Vec<f64>> {
    let l = sm.settings.mpc.travel_limit_m;
    let nc = sm.model.n_corners;
    let nv = q.len();
    let travel = |a: &[f64], r: usize| s0[r] + (0..nv).map(|v| theta[(r, v)] * a[v]).sum::<f64>();
    let mut rows: Vec<usize> = (0..theta.nrows())
        .filter(|&r| travel(alpha, r).abs() > 0.8 * l)
        .collect();
    for round in 0..6 {
        if round == 5 {
            rows = (0..theta.nrows()).collect();
        }
        let th = DMatrix::from_fn(rows.len(), nv, |i, v| theta[(rows[i], v)]);
        let s0r: Vec<f64> = rows.iter().map(|&r| s0[r]).collect();
        let corners: Vec<usize> = rows.iter().map(|&r| r % nc).collect();
        let (a, slack) = clarabel_qp(sm, hess, q, &th, &s0r, &corners)?;
        let broken: Vec<usize> = (0..theta.nrows())
            .filter(|r| !rows.contains(r))
            .filter(|&r| travel(&a, r).abs() > l + slack[r % nc] + 1e-9)
            .collect();
        if broken.is_empty() {
            return Some(a);
        }
        rows.extend(broken);
        rows.sort_unstable();
    }
    None
}

/// The QP with the travel rows: variables `[α (nv), σ (nc)]` (σ scaled by
/// [`SLACK_SCALE`]), cost `αᵀHα + 2qᵀα + ρ Σσ + 100ρ Σσ²`, `|s0 + Θα| ≤ l + σ_c`,
/// `|α| ≤ 1`, `σ ≥ 0`, with row `r` of `theta` at corner `corners[r]`. Returns α and the
/// slacks (m), or `None` if Clarabel does not solve it.
fn clarabel_qp(
    sm: &SemiActiveModel,
    hess: &DMatrix<f64>,
    q: &[f64],
    theta: &DMatrix<f64>,
    s0: &[f64],
    corners: &[usize],
) -> Option<(Vec<f64>, Vec<f64>)> {
    let s = &sm.settings.mpc;
    let nc = sm.model.n_corners;
    let nv = q.len();
    let nt = theta.nrows();
    let nx = nv + nc;
    let (mut colptr, mut rowval, mut nzval) = (vec![0usize], Vec::new(), Vec::new());
    for j in 0..nx {
        if j < nv {
            for i in 0..=j {
                rowval.push(i);
                nzval.push(2.0 * hess[(i, j)]);
            }
        } else {
            rowval.push(j);
            nzval.push(2.0 * 100.0 * s.slack_penalty * SLACK_SCALE * SLACK_SCALE);
        }
        colptr.push(rowval.len());
    }
    let p = CscMatrix::new(nx, nx, colptr, rowval, nzval);
    let m = 2 * nt + 2 * nv + nc;
    let mut cols: Vec<Vec<(usize, f64)>> = vec![Vec::new(); nx];
    for r in 0..nt {
        let corner = corners[r];
        for v in 0..nv {
            let t = theta[(r, v)];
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
    let a = CscMatrix::new(m, nx, colptr, rowval, nzval);
    let mut b = vec![0.0; m];
    let l = s.travel_limit_m;
    for r in 0..nt {
        b[r] = l - s0[r];
        b[nt + r] = l + s0[r];
    }
    b[2 * nt..2 * nt + 2 * nv].fill(1.0);
    let mut qq: Vec<f64> = q.iter().map(|v| 2.0 * v).collect();
    qq.extend(std::iter::repeat_n(s.slack_penalty * SLACK_SCALE, nc));
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .presolve_enable(false)
        .max_iter(s.qp_max_iter)
        .tol_gap_abs(s.qp_tolerance)
        .tol_gap_rel(s.qp_tolerance)
        .tol_feas(s.qp_tolerance)
        .build()
        .ok()?;
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        let mut solver =
            DefaultSolver::new(&p, &qq, &a, &b, &[NonnegativeConeT(m)], settings).ok()?;
        solver.solve();
        let sol = &solver.solution;
        let ok = matches!(
            sol.status,
            SolverStatus::Solved | SolverStatus::AlmostSolved
        ) && sol.x.iter().all(|v| v.is_finite());
        ok.then(|| {
            (
                sol.x[..nv].iter().map(|a| a.clamp(-1.0, 1.0)).collect(),
                sol.x[nv..]
                    .iter()
                    .map(|v| v.max(0.0) * SLACK_SCALE)
                    .collect(),
            )
        })
    }));
    result.ok().flatten()
}

fn label(spec: &RunSpec) -> String {
    format!(
        "{} {} km/h {}",
        spec.road_name,
        fmt_speed(spec.speed_kmh),
        SEMI_ACTIVE_BOUND_NAME
    )
}

/// Runs the semi-active bound on one road at one speed (the controller of `spec` is
/// ignored; the trace is labelled `… bound-semi-active`), stepping the semi-active plant
/// and recording the trace as [`crate::run::run`] does for an MR-damper law.
///
/// # Errors
/// The plant fails or diverges.
pub fn run_semi_active(
    setup: &Setup,
    spec: &RunSpec,
    sm: &SemiActiveModel,
) -> Result<SemiActiveRun, SimError> {
    let e = &setup.experiment;
    let vehicle = &setup.vehicle;
    let label = label(spec);
    let nc = vehicle.n_corners();
    let m = vehicle.sensors.len();
    let dt = vehicle.integrator.control_period_s();
    let speed = spec.speed_kmh / 3.6;
    let n = (e.sweep.run_length_m / (speed * dt)).ceil() as usize;
    let mut plant = vehicle.plant(true).map_err(|source| {
        SimError::Config(ConfigError::Vehicle {
            file: e.source.clone(),
            source: Box::new(source),
        })
    })?;
    let inputs = WheelInputs::new(spec.road.clone(), speed, vehicle.wheelbase_m());
    let mut elements = vehicle.mr_elements(e.mr_damper.passive_current_a);
    let mut scp = Scp::new(sm);
    let mut planned = vec![
        PlannedMove {
            force_n: 0.0,
            stroke_velocity_mps: 0.0,
        };
        nc
    ];
    let mut moves = Vec::with_capacity(n * nc);
    let mut y_true = vec![0.0; m];
    let mut trace = Trace::new(&label, dt, n, m, nc);
    let mut pitch_accel = Vec::with_capacity(n);
    for _ in 0..n {
        let p = plant.as_plant_mut();
        let t = p.time_s();
        scp.plan(p.state(), t, dt, &inputs, &mut planned);
        for c in 0..nc {
            let x = p.stroke_m(c).unwrap_or(0.0);
            let mv = planned[c];
            let (i, _) = elements[c].current_for(x, mv.stroke_velocity_mps, mv.force_n);
            elements[c].set_current(i);
        }
        moves.extend_from_slice(&planned);
        {
            let mut slots: [Option<&mut dyn ForceElement>; 4] = [None, None, None, None];
            for (s, el) in slots.iter_mut().zip(elements.iter_mut()) {
                *s = Some(el);
            }
            p.step(&inputs, &[0.0; 4][..nc], &mut slots[..nc])
        }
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
        crate::run::record_body(&mut rec, &*p, &y_true, accel, &e.metrics);
        pitch_accel.push(p.quantity(Quantity::PitchAccel).unwrap_or(0.0));
        for c in 0..nc {
            rec.wanted_n[c] = planned[c].force_n;
            rec.force_n[c] = p.quantity(Quantity::ElementForce(c)).unwrap_or(0.0);
            rec.stroke_velocity_mps[c] = p.stroke_velocity_mps(c).unwrap_or(0.0);
            rec.stroke_m[c] = p.stroke_m(c).unwrap_or(0.0);
            rec.tire_force_n[c] = p.tire_force_n(c).unwrap_or(0.0);
            rec.road_m[c] = z_end[c];
            rec.stop_force_n[c] = p.quantity(Quantity::StopForce(c)).unwrap_or(0.0);
            rec.current_a[c] = elements[c].current_a();
        }
    }
    let p = plant.as_plant();
    for c in 0..nc {
        trace.static_wheel_load_n[c] = p.static_wheel_load_n(c).unwrap_or(f64::NAN);
    }
    let mut stats = scp.stats;
    if stats.periods > 0 {
        stats.mean_horizon_change_n = scp.change_sum / stats.periods as f64;
        stats.mean_first_move_change_n = scp.first_change_sum / stats.periods as f64;
    }
    Ok(SemiActiveRun {
        run: BoundRun {
            trace,
            pitch_accel_radps2: pitch_accel,
            qp_solves: stats.clarabel_solves,
            qp_failures: stats.failures,
            qp_iterations: stats.passes,
            warm_solves: stats.box_solves,
        },
        moves,
        stats,
    })
}

/// The semi-active bound's results: its table, the usual summary rows (the stock passive
/// vehicle first per group, the reference of the normalised figures) and the SCP's
/// statistics per semi-active run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SemiActiveResults {
    /// The settings.
    pub settings: SemiActiveSettings,
    /// Passive (stock dampers) and the semi-active bound per road and speed. For the
    /// bound, `qp_solves` counts Clarabel's QPs, `warm_solves` the box active-set's,
    /// `qp_iterations` the SCP passes.
    pub rows: Vec<BoundRow>,
    /// The same runs through the summary pipeline (`sweep::trace_metrics`).
    pub summary: Vec<SummaryRow>,
    /// Per semi-active run, in the order of `rows`' bound rows.
    pub scp: Vec<ScpStats>,
}

/// Runs the stock passive vehicle and the semi-active bound on every road × speed, in
/// parallel on `threads` rayon threads (0 = one per core); rows in grid order (roads,
/// speeds as given, passive then bound), independent of the thread count.
///
/// # Errors
/// Invalid settings or roads, or a run fails (the first failure in grid order).
pub fn semi_active_sweep(
    setup: &Setup,
    roads: &[String],
    speeds_kmh: &[f64],
    settings: &SemiActiveSettings,
    threads: usize,
) -> Result<SemiActiveResults, SimError> {
    let sm = SemiActiveModel::new(setup, settings)?;
    let road_list: Vec<(String, Road)> =
        crate::bound::bound_roads(setup, roads, speeds_kmh, &settings.mpc)?;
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
    type Point = (
        BoundRow,
        crate::metrics::RunMetrics,
        usize,
        Option<ScpStats>,
    );
    let results: Vec<Result<Point, SimError>> = pool.install(|| {
        grid.par_iter()
            .map(|(name, road, v, bound)| {
                let spec = RunSpec {
                    road_name: name.clone(),
                    road: road.clone(),
                    speed_kmh: *v,
                    controller: ControllerKind::Passive,
                };
                let (r, stats) = if *bound {
                    let r = run_semi_active(setup, &spec, &sm)?;
                    (r.run, Some(r.stats))
                } else {
                    (run_with(setup, &spec, None)?, None)
                };
                let row = bound_row(setup, name, *v, &r, settings.mpc.point_offset_m)?;
                let metrics = trace_metrics(setup, &r.trace)?;
                Ok((row, metrics, r.trace.len(), stats))
            })
            .collect()
    });
    let results = results.into_iter().collect::<Result<Vec<_>, _>>()?;
    let mut rows = Vec::with_capacity(results.len());
    let mut summary = Vec::with_capacity(results.len());
    let mut scp = Vec::new();
    for pair in results.chunks(2) {
        let open = &pair[0].1;
        for (row, m, steps, stats) in pair {
            summary.push(SummaryRow::new(
                &row.road,
                row.speed_kmh,
                &row.controller,
                *steps,
                m,
                open,
            )?);
            rows.push(row.clone());
            scp.extend(*stats);
        }
    }
    Ok(SemiActiveResults {
        settings: settings.clone(),
        rows,
        summary,
        scp,
    })
}
