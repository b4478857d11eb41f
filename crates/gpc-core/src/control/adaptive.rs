//! Adaptive GPC: recursive identification with exponential forgetting beside the
//! controller, and gain redesign from the updated model without stopping.
//!
//! Each step pushes the controller's own `u(t−1)`, `y(t−1)`, `d(t−1)` into an
//! [`ArxAccumulator`] with forgetting. Every `check_every` samples the running model's
//! one-step prediction error over the last `window` samples is measured; a redesign is
//! attempted when `redesign_every` samples have passed since the last one, or earlier when
//! that error has grown beyond `error_trigger` times its level after the last redesign.
//! A redesign produces a *candidate* only if the estimate succeeds (the accumulator refuses
//! data that are not persistently exciting), the new model predicts the recent window at
//! least as well as the running one, the GPC design succeeds and the candidate gains
//! closed around the candidate model are stable. The candidate then runs in the shadow for
//! `validation_samples` samples it was not fitted to and is switched to only if it
//! predicts them better than the running model; otherwise the running gains stay and
//! [`AdaptiveGpc::last_event`] says why. The switch is bumpless: the new controller keeps
//! the measured history ([`GpcController::with_gains`]).
//!
//! A better predictor is not yet a better controller, so a validated candidate also needs
//! closed-loop evidence: its gains, closed around the candidate model and around the
//! running model over the recent window ([`predicted_closed_loop_cost`]), must beat the
//! running gains' recorded cost by `closed_loop_margin`, and be stable on the running model.
//! Both models are fitted to the same closed-loop data and can be wrong alike, so a switch
//! is then on probation for one window: if the measured cost per sample rises above
//! `revert_factor` times the window's before the switch, the previous gains come back.
//!
//! [`AdaptiveGpc::seed`] starts the recursive identification from the data the initial
//! model was identified on, as recursive least squares is started from a batch estimate
//! and its information matrix instead of an arbitrary start (Åström & Wittenmark 1995,
//! *Adaptive Control*, 2nd ed., ch. 2, starting values of recursive least squares; Ljung &
//! Söderström 1983, *Theory and Practice of Recursive Identification*). Without it the
//! first redesigns are fitted to the first closed-loop samples alone: about one sample per
//! coefficient for the report's 96 regressors.
//!
//! Allocation: ordinary steps allocate nothing beyond the accumulator's update; the check,
//! validation and redesign steps build matrices for the prediction tests and the design.

use super::controller::check_signal;
use super::{GpcController, GpcGains, GpcSettings};
use crate::error::{ControlError, IdentificationError};
use crate::ident::{ArxAccumulator, ArxSpec, Segment};
use crate::model::ArxModel;
use faer::Mat;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

/// Settings of an adaptive GPC.
///
/// ```
/// use gpc_core::control::AdaptiveSettings;
/// let s = AdaptiveSettings::default();
/// assert_eq!((s.redesign_every, s.check_every, s.window), (200, 25, 200));
/// assert_eq!((s.validation_samples, s.validation_margin), (25, 1.05));
/// assert_eq!(s.max_closed_loop_radius, 1.0);
/// assert_eq!((s.closed_loop_margin, s.revert_factor), (1.1, 1.5));
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct AdaptiveSettings {
    /// The GPC design applied to every new model.
    pub gpc: GpcSettings,
    /// Forgetting factor λ of the recursive identification (default 0.995: a memory of
    /// about 200 samples, 2 s at 100 Hz — long enough for a well-posed fit of the report's
    /// 96 regressors, short enough to follow a payload change within seconds).
    pub forgetting: f64,
    /// Samples between scheduled redesigns (default 200 = 2 s at 100 Hz).
    pub redesign_every: usize,
    /// Samples between prediction-error checks (default 25).
    pub check_every: usize,
    /// Samples of the recent window the prediction error is measured on (default 200).
    pub window: usize,
    /// Early redesign when the window's RMS prediction error exceeds this multiple of its
    /// level right after the last redesign (default 2).
    pub error_trigger: f64,
    /// Standard deviation of a white dither added to every command, in command units
    /// (default 0: off). A pure feedback law makes `u(t)` a linear function of the past, so
    /// closed-loop data alone may not be persistently exciting; a small dither restores it.
    pub dither_std: f64,
    /// Seed of the dither.
    pub dither_seed: u64,
    /// Fresh samples a candidate must predict before it is switched to (default 25 =
    /// 0.25 s at 100 Hz, one check period; 0: switch at once). The accumulator has already
    /// seen the recent window, so a candidate's error there is an in-sample error, biased
    /// low; its one-step-ahead error on samples it was not fitted to is a hold-out test
    /// (cross-validation; Ljung 1999, *System Identification*, 2nd ed., ch. 16). At aggressive
    /// weights a model that only *fits* better can make a worse controller. The error on
    /// these samples is also the level `error_trigger` is measured against.
    pub validation_samples: usize,
    /// The candidate is switched to only if its RMS error on the fresh samples times this
    /// factor is at most the running model's (default 1.05: it must be about 5 % better,
    /// so that ties decided by noise do not swap gains).
    pub validation_margin: f64,
    /// Largest spectral radius accepted for the loop of the candidate gains closed around
    /// the candidate model, disturbances and preview taken as exogenous (default 1: a
    /// design that is unstable on its own model is rejected, as in the stability checks of
    /// supervised adaptive control; `f64::INFINITY` switches the test off).
    pub max_closed_loop_radius: f64,
    /// Closed-loop evidence for a switch (default 1.1; 0 switches the test off): a
    /// candidate that passed its validation is switched to only if its gains, closed around
    /// the candidate model and around the running model over the recent window, give a GPC
    /// cost at least this factor lower than the running gains' on the record
    /// ([`predicted_closed_loop_cost`]). A model that predicts better one step ahead can
    /// still make a worse controller; this compares the controllers, not the models.
    pub closed_loop_margin: f64,
    /// Probation after a switch (default 1.5; 0: off): for one `window` after a switch the
    /// measured GPC cost per sample is compared with the one of the window before it at
    /// every `check_every`-th sample; above this factor the previous gains and model come
    /// back (bumplessly) and no redesign is tried for the next `redesign_every` samples.
    /// Models identified in closed loop can both be wrong the same way; the plant is not.
    pub revert_factor: f64,
}

impl Default for AdaptiveSettings {
    fn default() -> Self {
        Self {
            gpc: GpcSettings::default(),
            forgetting: 0.995,
            redesign_every: 200,
            check_every: 25,
            window: 200,
            error_trigger: 2.0,
            dither_std: 0.0,
            dither_seed: 0,
            validation_samples: 25,
            validation_margin: 1.05,
            max_closed_loop_radius: 1.0,
            closed_loop_margin: 1.1,
            revert_factor: 1.5,
        }
    }
}

/// What the last check or redesign did.
#[derive(Debug, Clone, PartialEq)]
pub enum AdaptiveEvent {
    /// Nothing was checked this step.
    None,
    /// The error was checked and no redesign was due.
    Checked,
    /// New gains are running.
    Redesigned,
    /// The estimate failed (e.g. not persistently exciting): previous gains kept.
    KeptEstimateFailed(String),
    /// The new model predicted the recent window worse: previous gains kept.
    KeptWorsePrediction {
        /// RMS error of the running model.
        running: f64,
        /// RMS error of the candidate.
        candidate: f64,
    },
    /// The GPC design of the new model failed: previous gains kept.
    KeptDesignFailed(String),
    /// The candidate gains closed around the candidate model are not stable enough:
    /// previous gains kept.
    KeptUnstable {
        /// Spectral radius of that closed loop.
        radius: f64,
    },
    /// A candidate was designed and is being validated on fresh samples.
    Validating,
    /// On probation after a switch, the measured cost per sample rose above
    /// `revert_factor` times the window's before it: the previous gains are back.
    Reverted {
        /// Cost per sample before the switch.
        before: f64,
        /// Cost per sample since the switch.
        after: f64,
    },
    /// Closed around the candidate model and around the running model over the recent
    /// window, the candidate gains' predicted GPC cost (the larger of the two) was not
    /// lower than the running gains' by the margin: previous gains kept.
    KeptWorseClosedLoop {
        /// Cost of the running gains (on the record: the measured one).
        running: f64,
        /// The larger predicted cost of the candidate gains.
        candidate: f64,
    },
    /// The candidate predicted the fresh samples no better than the running model (by the
    /// margin): previous gains kept.
    KeptFailedValidation {
        /// RMS error of the running model on the fresh samples.
        running: f64,
        /// RMS error of the candidate on the fresh samples.
        candidate: f64,
    },
}

/// The gains and model a switch replaced, kept while the new ones are on probation.
#[derive(Debug, Clone)]
struct Probation {
    model: ArxModel,
    gains: GpcGains,
    /// Measured cost per sample over the window before the switch.
    before: f64,
    /// Cost and samples since the switch.
    sum: f64,
    samples: usize,
}

/// A designed candidate waiting for its validation.
#[derive(Debug, Clone)]
struct Candidate {
    model: ArxModel,
    gains: GpcGains,
    /// Samples seen since it was estimated.
    age: usize,
}

/// A GPC controller whose model is re-identified online and whose gains are redesigned.
#[derive(Debug, Clone)]
pub struct AdaptiveGpc {
    settings: AdaptiveSettings,
    spec: ArxSpec,
    acc: ArxAccumulator,
    model: ArxModel,
    /// The running gains (the closed-loop test closes them around a candidate model).
    gains: GpcGains,
    ctl: GpcController,
    u_applied: Vec<f64>,
    /// One-sample blocks handed to the accumulator (kept to avoid allocating per step).
    u_row: Mat<f64>,
    y_row: Mat<f64>,
    d_row: Mat<f64>,
    /// Ring of the last `window` samples, row-major: y (m), u (rc), d (rd).
    ring: Vec<f64>,
    filled: usize,
    at: usize,
    since_redesign: usize,
    since_check: usize,
    baseline_rms: f64,
    last_rms: f64,
    redesigns: usize,
    candidate: Option<Candidate>,
    probation: Option<Probation>,
    /// The running gains' weights (the probation's measured cost).
    q1: Mat<f64>,
    r1: Mat<f64>,
    event: AdaptiveEvent,
    rng: ChaCha8Rng,
    u_out: Vec<f64>,
}

impl AdaptiveGpc {
    /// Starts from an initial model (identified offline) with its structure as the online
    /// spec.
    ///
    /// # Errors
    /// Invalid settings or a design failure of the initial model.
    pub fn new(
        model: ArxModel,
        spec: ArxSpec,
        settings: AdaptiveSettings,
    ) -> Result<Self, ControlError> {
        let bad = |field: &'static str, reason: &str| ControlError::InvalidSettings {
            field,
            reason: reason.to_owned(),
        };
        if settings.check_every == 0 || settings.redesign_every == 0 {
            return Err(bad("check_every / redesign_every", "must be ≥ 1"));
        }
        if settings.window <= spec.order + 1 + settings.validation_samples {
            return Err(bad(
                "window",
                "must exceed the ARX order + 1 + validation_samples",
            ));
        }
        if !(settings.validation_margin.is_finite() && settings.validation_margin >= 1.0) {
            return Err(bad("validation_margin", "must be a finite number ≥ 1"));
        }
        if settings.max_closed_loop_radius.is_nan() || settings.max_closed_loop_radius <= 0.0 {
            return Err(bad("max_closed_loop_radius", "must be > 0"));
        }
        if !(settings.closed_loop_margin == 0.0
            || (settings.closed_loop_margin.is_finite() && settings.closed_loop_margin >= 1.0))
        {
            return Err(bad(
                "closed_loop_margin",
                "must be 0 (off) or a finite number ≥ 1",
            ));
        }
        if !(settings.revert_factor == 0.0
            || (settings.revert_factor.is_finite() && settings.revert_factor >= 1.0))
        {
            return Err(bad(
                "revert_factor",
                "must be 0 (off) or a finite number ≥ 1",
            ));
        }
        if !(settings.error_trigger.is_finite() && settings.error_trigger > 1.0) {
            return Err(bad("error_trigger", "must be a finite number > 1"));
        }
        let acc = ArxAccumulator::new(spec.clone())
            .and_then(|a| a.with_forgetting(settings.forgetting))
            .map_err(|e| bad("forgetting / spec", &e.to_string()))?;
        if (
            model.n_outputs(),
            model.n_controls(),
            model.n_disturbances(),
        ) != (spec.n_outputs, spec.n_controls, spec.n_disturbances)
        {
            return Err(bad("spec", "must have the initial model's channels"));
        }
        let gains = GpcGains::new(&model, &settings.gpc)?;
        let ctl = GpcController::new(gains.clone());
        if !(settings.dither_std.is_finite() && settings.dither_std >= 0.0) {
            return Err(bad("dither_std", "must be ≥ 0"));
        }
        let width = spec.n_outputs + spec.n_controls + spec.n_disturbances;
        let spec_rc = spec.n_controls;
        let q1 = settings.gpc.q1.to_matrix("q1", spec.n_outputs)?;
        let r1 = settings.gpc.r1.to_matrix("r1", spec.n_controls)?;
        Ok(Self {
            ring: vec![0.0; settings.window * width],
            u_applied: vec![0.0; spec.n_controls],
            u_row: Mat::zeros(1, spec.n_controls),
            y_row: Mat::zeros(1, spec.n_outputs),
            d_row: Mat::zeros(1, spec.n_disturbances),
            acc,
            model,
            gains,
            ctl,
            spec,
            filled: 0,
            at: 0,
            since_redesign: 0,
            since_check: 0,
            baseline_rms: f64::NAN,
            last_rms: f64::NAN,
            redesigns: 0,
            candidate: None,
            probation: None,
            q1,
            r1,
            event: AdaptiveEvent::None,
            rng: ChaCha8Rng::seed_from_u64(settings.dither_seed),
            u_out: vec![0.0; spec_rc],
            settings,
        })
    }

    /// Seeds the recursive identification with the data the initial model was identified
    /// on (or any data of the same channels): the forgetting then moves the estimate from
    /// there instead of from nothing, so the first online estimates are not fitted to a
    /// few closed-loop samples. Call before the first step; the data form their own
    /// experiment (no regression window straddles them and the closed-loop samples).
    ///
    /// # Errors
    /// Data of other channels than the spec, or non-finite
    /// ([`ControlError::InvalidSettings`]).
    pub fn seed(&mut self, data: &Segment<'_>) -> Result<(), ControlError> {
        self.acc
            .push(data)
            .map_err(|e| ControlError::InvalidSettings {
                field: "seed data",
                reason: e.to_string(),
            })?;
        self.acc.end_experiment();
        Ok(())
    }

    /// The model the running gains were designed from.
    #[must_use]
    pub fn model(&self) -> &ArxModel {
        &self.model
    }

    /// Accepted redesigns so far.
    #[must_use]
    pub fn redesigns(&self) -> usize {
        self.redesigns
    }

    /// What the last step's check did.
    #[must_use]
    pub fn last_event(&self) -> &AdaptiveEvent {
        &self.event
    }

    /// RMS one-step prediction error of the running model over the recent window, at the
    /// last check (NaN before the first).
    #[must_use]
    pub fn prediction_rms(&self) -> f64 {
        self.last_rms
    }

    /// The running controller.
    #[must_use]
    pub fn controller(&self) -> &GpcController {
        &self.ctl
    }

    /// Records the command actually applied over the last period.
    ///
    /// # Errors
    /// Wrong length or non-finite.
    pub fn set_applied(&mut self, u: &[f64]) -> Result<(), ControlError> {
        self.ctl.set_applied(u)?;
        self.u_applied.copy_from_slice(u);
        Ok(())
    }

    /// One control step: learns from `y(t−1)`, `u(t−1)`, `d(t−1)`, checks and possibly
    /// redesigns, then returns `u(t)` of the (possibly new) law plus the dither. Tell the
    /// controller what was really applied with [`AdaptiveGpc::set_applied`] (otherwise the
    /// returned command is taken as applied).
    ///
    /// # Errors
    /// A signal of the wrong length or non-finite (the state is unchanged then).
    pub fn step(
        &mut self,
        y_prev: &[f64],
        d_prev: &[f64],
        d_preview: &[f64],
    ) -> Result<&[f64], ControlError> {
        let (m, rc, rd) = (
            self.spec.n_outputs,
            self.spec.n_controls,
            self.spec.n_disturbances,
        );
        check_signal("y_prev", y_prev, m)?;
        check_signal("d_prev", d_prev, rd)?;
        check_signal("d_preview", d_preview, self.ctl.preview_len())?;
        // The sample (u(t−1), d(t−1) → y(t−1)) joins the identification.
        for j in 0..rc {
            self.u_row[(0, j)] = self.u_applied[j];
        }
        for j in 0..m {
            self.y_row[(0, j)] = y_prev[j];
        }
        for j in 0..rd {
            self.d_row[(0, j)] = d_prev[j];
        }
        let mut block = Segment::new(self.u_row.as_ref(), self.y_row.as_ref());
        if rd > 0 {
            block = block.with_disturbances(self.d_row.as_ref());
        }
        if self.acc.push(&block).is_ok() {
            let w = m + rc + rd;
            let row = &mut self.ring[self.at * w..(self.at + 1) * w];
            row[..m].copy_from_slice(y_prev);
            row[m..m + rc].copy_from_slice(&self.u_applied);
            row[m + rc..].copy_from_slice(d_prev);
            self.at = (self.at + 1) % self.settings.window;
            self.filled = (self.filled + 1).min(self.settings.window);
        }
        self.since_redesign += 1;
        self.since_check += 1;
        self.event = AdaptiveEvent::None;
        // A pending candidate has not been fitted to the sample just pushed.
        if let Some(c) = self.candidate.as_mut() {
            c.age += 1;
        }
        self.probation_step(y_prev);
        if self.since_check >= self.settings.check_every && self.filled == self.settings.window {
            self.since_check = 0;
            self.check();
        }
        // After the check, so that `last_event` reports the validation's outcome.
        if self
            .candidate
            .as_ref()
            .is_some_and(|c| c.age >= self.settings.validation_samples)
        {
            self.validate();
        }
        let u = self.ctl.step(y_prev, d_prev, d_preview)?;
        self.u_out.copy_from_slice(u);
        if self.settings.dither_std > 0.0 {
            for v in &mut self.u_out {
                let z: f64 = StandardNormal.sample(&mut self.rng);
                *v += self.settings.dither_std * z;
            }
        }
        self.u_applied.copy_from_slice(&self.u_out);
        self.ctl.set_applied(&self.u_out)?;
        Ok(&self.u_out)
    }

    /// The recent window in time order as (u, y, d).
    fn window(&self) -> (Mat<f64>, Mat<f64>, Mat<f64>) {
        let (m, rc, rd) = (
            self.spec.n_outputs,
            self.spec.n_controls,
            self.spec.n_disturbances,
        );
        let (n, w) = (self.settings.window, m + rc + rd);
        let row = |k: usize| (self.at + k) % n * w;
        (
            Mat::from_fn(n, rc, |k, j| self.ring[row(k) + m + j]),
            Mat::from_fn(n, m, |k, j| self.ring[row(k) + j]),
            Mat::from_fn(n, rd, |k, j| self.ring[row(k) + m + rc + j]),
        )
    }

    fn rms_error(
        model: &ArxModel,
        u: &Mat<f64>,
        y: &Mat<f64>,
        d: &Mat<f64>,
    ) -> Result<f64, IdentificationError> {
        let mut e = Segment::new(u.as_ref(), y.as_ref());
        if d.ncols() > 0 {
            e = e.with_disturbances(d.as_ref());
        }
        let p = model.predict(&e)?;
        let (mut s, mut n) = (0.0, 0usize);
        for k in model.order()..y.nrows() {
            for j in 0..y.ncols() {
                s += (y[(k, j)] - p[(k, j)]).powi(2);
                n += 1;
            }
        }
        Ok((s / n.max(1) as f64).sqrt())
    }

    /// Switches to the candidate if it predicts the samples seen since its estimate better
    /// than the running model (by the margin).
    fn validate(&mut self) {
        let Some(c) = self.candidate.take() else {
            return;
        };
        let (u, y, d) = self.window();
        let n = u.nrows();
        let k = (c.age + self.spec.order).min(n);
        let tail = |x: &Mat<f64>| x.as_ref().subrows(n - k, k).to_owned();
        let (u, y, d) = (tail(&u), tail(&y), tail(&d));
        let running = Self::rms_error(&self.model, &u, &y, &d).unwrap_or(f64::INFINITY);
        let candidate = Self::rms_error(&c.model, &u, &y, &d).unwrap_or(f64::INFINITY);
        // NaN counts as worse.
        let better = candidate * self.settings.validation_margin <= running;
        if !better {
            self.event = AdaptiveEvent::KeptFailedValidation { running, candidate };
            return;
        }
        let margin = self.settings.closed_loop_margin;
        if margin > 0.0 {
            let (u, y, d) = self.window();
            // The running gains' cost is the one measured on the record (closed around any
            // model with its residuals they would reproduce it, but only in exact
            // arithmetic: an unstable pair amplifies the rounding). The candidate must beat
            // it on the candidate model *and* on the running model, so that a candidate
            // model that flatters its own gains is not believed alone, and its gains must
            // also be stable on the running model.
            let cost = |plant: &ArxModel, g: &GpcGains| {
                predicted_closed_loop_cost(plant, g, &u, &y, &d).unwrap_or(f64::INFINITY)
            };
            let j_run = recorded_cost(&self.gains, self.spec.order, &u, &y).unwrap_or(f64::NAN);
            let stable_on_running = !self.settings.max_closed_loop_radius.is_finite()
                || closed_loop_radius(&self.model, &c.gains) < self.settings.max_closed_loop_radius;
            let j_cand = if stable_on_running {
                cost(&c.model, &c.gains).max(cost(&self.model, &c.gains))
            } else {
                f64::INFINITY
            };
            // NaN counts as worse.
            let better = j_cand * margin <= j_run;
            if !better {
                self.event = AdaptiveEvent::KeptWorseClosedLoop {
                    running: j_run,
                    candidate: j_cand,
                };
                return;
            }
        }
        let before = self.probation_baseline();
        let (old_model, old_gains) = (self.model.clone(), self.gains.clone());
        self.switch_to(c.model, c.gains, candidate);
        if self.event == AdaptiveEvent::Redesigned && self.settings.revert_factor > 0.0 {
            self.probation = Some(Probation {
                model: old_model,
                gains: old_gains,
                before,
                sum: 0.0,
                samples: 0,
            });
        }
    }

    /// Measured cost per sample of the recent window (the probation's reference).
    fn probation_baseline(&self) -> f64 {
        let (u, y, _) = self.window();
        let from = self.spec.order.min(y.nrows());
        let n = (y.nrows() - from).max(1);
        recorded_cost(&self.gains, from, &u, &y).map_or(f64::NAN, |c| c / n as f64)
    }

    /// Adds the sample just pushed to the probation's cost; reverts to the previous gains
    /// when it has grown beyond `revert_factor` times the cost before the switch, and ends
    /// the probation after one window.
    fn probation_step(&mut self, y_prev: &[f64]) {
        let Some(p) = self.probation.as_mut() else {
            return;
        };
        let (m, rc) = (y_prev.len(), self.u_applied.len());
        let mut c = 0.0;
        for a in 0..m {
            for b in 0..m {
                c += y_prev[a] * self.q1[(a, b)] * y_prev[b];
            }
        }
        for i in 0..rc {
            for j in 0..rc {
                c += self.u_applied[i] * self.r1[(i, j)] * self.u_applied[j];
            }
        }
        p.sum += c;
        p.samples += 1;
        if p.samples % self.settings.check_every == 0 {
            let after = p.sum / p.samples as f64;
            // NaN counts as worse.
            let within = after <= self.settings.revert_factor * p.before;
            if !within {
                let Some(p) = self.probation.take() else {
                    return;
                };
                if let Ok(ctl) = self.ctl.with_gains(p.gains.clone()) {
                    self.ctl = ctl;
                    self.gains = p.gains;
                    self.model = p.model;
                    self.candidate = None;
                    self.since_redesign = 0;
                    self.baseline_rms = f64::NAN;
                    self.event = AdaptiveEvent::Reverted {
                        before: p.before,
                        after,
                    };
                }
                return;
            }
        }
        if p.samples >= self.settings.window {
            self.probation = None;
        }
    }

    fn switch_to(&mut self, model: ArxModel, gains: GpcGains, rms: f64) {
        match self.ctl.with_gains(gains.clone()) {
            Ok(ctl) => {
                self.ctl = ctl;
                self.gains = gains;
                self.model = model;
                self.baseline_rms = rms;
                self.last_rms = rms;
                self.redesigns += 1;
                self.event = AdaptiveEvent::Redesigned;
            }
            Err(e) => self.event = AdaptiveEvent::KeptDesignFailed(e.to_string()),
        }
    }

    fn check(&mut self) {
        let (u, y, d) = self.window();
        let running = Self::rms_error(&self.model, &u, &y, &d).unwrap_or(f64::INFINITY);
        self.last_rms = running;
        if !self.baseline_rms.is_finite() {
            self.baseline_rms = running;
        }
        let due = self.since_redesign >= self.settings.redesign_every
            || running > self.settings.error_trigger * self.baseline_rms;
        if !due || self.candidate.is_some() {
            self.event = AdaptiveEvent::Checked;
            return;
        }
        self.since_redesign = 0;
        let candidate = match self.acc.estimate() {
            Ok(c) => c,
            Err(e) => {
                self.event = AdaptiveEvent::KeptEstimateFailed(e.to_string());
                return;
            }
        };
        let cand_rms = Self::rms_error(&candidate, &u, &y, &d).unwrap_or(f64::INFINITY);
        // NaN counts as worse.
        if cand_rms.is_nan() || cand_rms > running {
            self.event = AdaptiveEvent::KeptWorsePrediction {
                running,
                candidate: cand_rms,
            };
            return;
        }
        let gains = match GpcGains::new(&candidate, &self.settings.gpc) {
            Ok(g) => g,
            Err(e) => {
                self.event = AdaptiveEvent::KeptDesignFailed(e.to_string());
                return;
            }
        };
        if self.settings.max_closed_loop_radius.is_finite() {
            let radius = closed_loop_radius(&candidate, &gains);
            // NaN counts as unstable.
            let stable = radius < self.settings.max_closed_loop_radius;
            if !stable {
                self.event = AdaptiveEvent::KeptUnstable { radius };
                return;
            }
        }
        if self.settings.validation_samples == 0 {
            self.switch_to(candidate, gains, cand_rms);
            return;
        }
        self.candidate = Some(Candidate {
            model: candidate,
            gains,
            age: 0,
        });
        self.event = AdaptiveEvent::Validating;
    }
}

/// The GPC cost `Σ y(k)ᵀQ₁y(k) + u(k)ᵀR₁u(k)` (the gains' own weights) of `gains` closed
/// around `plant` over a recorded window `(u, y, d)` (time order, rows = samples): the
/// plant's one-step residuals on the record are taken as its output disturbance, so with
/// the recorded commands it reproduces the record exactly; the controller then replaces
/// the commands from sample `p` on, reading the recorded `d` (and, for preview, the
/// recorded heights ahead, the last one held past the window's end). The cost is summed
/// from sample `p`. The adaptive controller's closed-loop test
/// (`AdaptiveSettings::closed_loop_margin`); public so that a switch can be checked on its
/// own.
///
/// # Errors
/// A window of other channels than `plant`, or gains of another size.
pub fn predicted_closed_loop_cost(
    plant: &ArxModel,
    gains: &GpcGains,
    u: &Mat<f64>,
    y: &Mat<f64>,
    d: &Mat<f64>,
) -> Result<f64, ControlError> {
    let (p, m, rc) = (plant.order(), plant.n_outputs(), plant.n_controls());
    let rd_law = gains.n_disturbances;
    let n = y.nrows();
    if u.nrows() != n
        || d.nrows() != n
        || y.ncols() != m
        || u.ncols() != rc
        || d.ncols() != plant.n_disturbances()
        || gains.n_outputs != m
        || gains.n_controls != rc
        || rd_law > d.ncols()
    {
        return Err(ControlError::Incompatible {
            reason: "the window, the plant model and the gains have different channels".into(),
        });
    }
    let q1 = gains.settings.q1.to_matrix("q1", m)?;
    let r1 = gains.settings.r1.to_matrix("r1", rc)?;
    // One step of the plant at sample k from the histories in (ys, us) and the record's d.
    let one_step = |ys: &Mat<f64>, us: &Mat<f64>, k: usize, a: usize| {
        let mut acc = plant.offset()[a];
        for i in 1..=p {
            let al = plant.alpha(i);
            for b in 0..m {
                acc += al[(a, b)] * ys[(k - i, b)];
            }
        }
        for i in 0..=p {
            let be = plant.beta(i);
            for j in 0..rc {
                acc += be[(a, j)] * us[(k - i, j)];
            }
            if let Some(g) = plant.gamma(i) {
                for j in 0..d.ncols() {
                    acc += g[(a, j)] * d[(k - i, j)];
                }
            }
        }
        acc
    };
    let residual = Mat::from_fn(n, m, |k, a| {
        if k < p {
            0.0
        } else {
            y[(k, a)] - one_step(y, u, k, a)
        }
    });
    let mut ctl = GpcController::new(gains.clone());
    let hd = gains.preview();
    let mut ys = y.clone();
    let mut us = u.clone();
    let mut d_prev = vec![0.0; rd_law];
    let mut preview = vec![0.0; hd * rd_law];
    let mut y_prev = vec![0.0; m];
    let mut cost = 0.0;
    for k in 1..n {
        for a in 0..m {
            y_prev[a] = ys[(k - 1, a)];
        }
        for j in 0..rd_law {
            d_prev[j] = d[(k - 1, j)];
        }
        for l in 0..hd {
            for j in 0..rd_law {
                preview[l * rd_law + j] = d[((k + l).min(n - 1), j)];
            }
        }
        let applied: Vec<f64> = (0..rc).map(|j| us[(k - 1, j)]).collect();
        ctl.set_applied(&applied)?;
        let cmd = ctl.step(&y_prev, &d_prev, &preview)?;
        if k < p {
            continue;
        }
        for j in 0..rc {
            us[(k, j)] = cmd[j];
        }
        for a in 0..m {
            ys[(k, a)] = one_step(&ys, &us, k, a) + residual[(k, a)];
        }
        for a in 0..m {
            for b in 0..m {
                cost += ys[(k, a)] * q1[(a, b)] * ys[(k, b)];
            }
        }
        for i in 0..rc {
            for j in 0..rc {
                cost += us[(k, i)] * r1[(i, j)] * us[(k, j)];
            }
        }
    }
    Ok(cost)
}

/// The GPC cost `Σ y(k)ᵀQ₁y(k) + u(k)ᵀR₁u(k)` of a record from sample `from` on, with the
/// weights of `gains` (what [`predicted_closed_loop_cost`] gives for the gains that made the
/// record).
fn recorded_cost(
    gains: &GpcGains,
    from: usize,
    u: &Mat<f64>,
    y: &Mat<f64>,
) -> Result<f64, ControlError> {
    let q1 = gains.settings.q1.to_matrix("q1", y.ncols())?;
    let r1 = gains.settings.r1.to_matrix("r1", u.ncols())?;
    let mut cost = 0.0;
    for k in from..y.nrows() {
        for a in 0..y.ncols() {
            for b in 0..y.ncols() {
                cost += y[(k, a)] * q1[(a, b)] * y[(k, b)];
            }
        }
        for i in 0..u.ncols() {
            for j in 0..u.ncols() {
                cost += u[(k, i)] * r1[(i, j)] * u[(k, j)];
            }
        }
    }
    Ok(cost)
}

/// Spectral radius of the loop of `gains` closed around `model`, disturbances and preview
/// taken as exogenous, from the companion form of the state
/// `x(t) = [y(t−p); …; y(t−1); u(t−p); …; u(t−1)]`:
/// `u(t) = α_c y_p + β_c u_p = F x(t)` and
/// `y(t) = Σᵢ αᵢ y(t−i) + β₀ u(t) + Σᵢ βᵢ u(t−i) = (H + β₀F) x(t)`.
/// Infinite when the eigenvalues cannot be computed. The adaptive controller's stability
/// test (`AdaptiveSettings::max_closed_loop_radius`); public so that a design can be
/// checked, and the test's cost measured, on its own.
#[must_use]
pub fn closed_loop_radius(model: &ArxModel, gains: &GpcGains) -> f64 {
    let (p, m, rc) = (model.order(), model.n_outputs(), model.n_controls());
    let (py, n) = (p * m, p * (m + rc));
    let f = Mat::from_fn(rc, n, |i, j| {
        if j < py {
            gains.alpha_c[(i, j)]
        } else {
            gains.beta_c[(i, j - py)]
        }
    });
    let mut h = Mat::<f64>::zeros(m, n);
    for lag in 1..=p {
        let (a, b) = (model.alpha(lag), model.beta(lag));
        let (cy, cu) = ((p - lag) * m, py + (p - lag) * rc);
        h.as_mut().submatrix_mut(0, cy, m, m).copy_from(a);
        h.as_mut().submatrix_mut(0, cu, m, rc).copy_from(b);
    }
    let y_row = &h + model.beta(0) * &f;
    // Shift registers for the y and u blocks; the newest y and u from the law.
    let mut a = Mat::<f64>::zeros(n, n);
    for k in 0..py - m {
        a[(k, k + m)] = 1.0;
    }
    for k in py..n - rc {
        a[(k, k + rc)] = 1.0;
    }
    a.as_mut().submatrix_mut(py - m, 0, m, n).copy_from(&y_row);
    a.as_mut().submatrix_mut(n - rc, 0, rc, n).copy_from(&f);
    match a.eigenvalues() {
        Ok(ev) => ev.iter().map(|z| z.norm()).fold(0.0, f64::max),
        Err(_) => f64::INFINITY,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::{GpcSettings, Variant, Weight};
    use crate::model::ArxCoefficients;
    use faer::mat;

    /// y(t) = 0.9·y(t−1) + u(t−1) under u(t) = −k·y(t−1): the state [y(t−1); u(t−1)]
    /// evolves by [[0.9, 1], [−k, 0]], whose eigenvalues are a complex pair of modulus √k
    /// when 4k > 0.81.
    #[test]
    fn closed_loop_radius_of_a_first_order_loop() {
        let model = ArxModel::from_coefficients(ArxCoefficients {
            alpha: vec![mat![[0.9]]],
            beta: vec![mat![[0.0]], mat![[1.0]]],
            gamma: vec![],
            eta: vec![],
            coupling: vec![],
            offset: vec![0.0],
        })
        .unwrap();
        let s = GpcSettings::default()
            .variant(Variant::Implicit)
            .horizons(1, 1, 0)
            .q1(Weight::Scalar(1.0))
            .r1_scalar(1e-3);
        let mut g = GpcGains::new(&model, &s).unwrap();
        for k in [0.5, 2.0] {
            g.alpha_c[(0, 0)] = -k;
            g.beta_c[(0, 0)] = 0.0;
            let r = closed_loop_radius(&model, &g);
            assert!((r - f64::sqrt(k)).abs() < 1e-12, "k {k}: radius {r}");
        }
    }
}
