//! One closed-loop run: a road at a constant speed with one controller, for the run length.
//!
//! Timing (`docs/design.md` §3.2): at step k the plant is at `t_k`; the controller sees the
//! outputs and road heights at `t_k` (its `y(k−1)`, `d(k−1)`) and, with preview, the road
//! heights at `t_k+1 … t_k+hd` (its `d(k … k+hd−1)`), and its command is held over `[t_k, t_k+1)`.
//! This is the alignment of the identification data (see [`crate::identification`]).

use crate::config::{ActuatorKind, ControllerKind};
use crate::error::SimError;
use crate::law::{Design, Law};
use crate::mr_element::MrElement;
use crate::roads::Road;
use crate::sensing::Measurement;
use crate::setup::Setup;
use crate::trace::Trace;
use vehicle_dyn::road::WheelInputs;
use vehicle_dyn::{ForceElement, Plant, Quantity};

/// What to run.
#[derive(Debug, Clone)]
pub struct RunSpec {
    /// Road name (as in the experiment).
    pub road_name: String,
    /// The road.
    pub road: Road,
    /// Vehicle speed, km/h.
    pub speed_kmh: f64,
    /// Controller.
    pub controller: ControllerKind,
}

impl RunSpec {
    /// `road speed controller`, for messages.
    #[must_use]
    pub fn label(&self) -> String {
        format!(
            "{} {} km/h {}",
            self.road_name,
            crate::summary::fmt_speed(self.speed_kmh),
            self.controller.name()
        )
    }
}

/// A stable 64-bit FNV-1a hash, so per-run random streams do not depend on thread
/// scheduling or on Rust's randomised `HashMap` hasher.
#[must_use]
pub fn stable_hash(s: &str) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in s.bytes() {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    h
}

/// Runs one closed loop and records its trace at the control rate.
///
/// # Errors
/// The controller or plant fails, or the run diverges.
pub fn run(setup: &Setup, spec: &RunSpec) -> Result<Trace, SimError> {
    run_with(setup, spec, setup.design(spec.controller)?)
}

/// [`run`] with `design` in place of the experiment's design of `spec.controller` (the
/// response-matched protocol runs a design per control weight).
///
/// # Errors
/// As [`run`].
pub fn run_with(setup: &Setup, spec: &RunSpec, design: &Design) -> Result<Trace, SimError> {
    let e = &setup.experiment;
    let label = spec.label();
    let vehicle = &setup.vehicle;
    let nc = vehicle.n_corners();
    let m = vehicle.sensors.len();
    let dt = vehicle.integrator.control_period_s();
    let speed = spec.speed_kmh / 3.6;
    let n = (e.sweep.run_length_m / (speed * dt)).ceil() as usize;
    // bGPC, the fixed currents and mixed SH–ADD command coil currents, not forces.
    let commands_current = spec.controller.drives_mr_damper();
    let semi_active = e.actuator.kind == ActuatorKind::MrDamper || commands_current;
    let mut plant = vehicle.plant(semi_active).map_err(|source| {
        SimError::Config(crate::error::ConfigError::Vehicle {
            file: e.source.clone(),
            source: Box::new(source),
        })
    })?;
    let mut law = design.instantiate(spec.controller.name())?;
    let commands_current = commands_current && !matches!(law, Law::Coefficient(_));
    let hd = design.preview_steps();
    let inputs = WheelInputs::new(spec.road.clone(), speed, vehicle.wheelbase_m());

    let mut elements: Vec<MrElement> = if semi_active {
        vehicle.mr_elements_mismatched(e.mr_damper.passive_current_a, e.mr_damper.yield_scale)
    } else {
        Vec::new()
    };

    let mut sensing = Measurement::new(&e.sensors, m, e.sensors.seed ^ stable_hash(&label));
    let mut y_true = vec![0.0; m];
    let mut y_meas = vec![0.0; m];
    let mut y_ride = vec![0.0; vehicle.ride_sensors.len()];
    let mut y_damper = vec![0.0; vehicle.damper_sensors.len()];
    let mut stats = LawStats::default();
    let mut d_prev = vec![0.0; nc];
    let mut preview = vec![0.0; hd * nc];
    let mut wanted = vec![0.0; nc];
    // bGPC outputs: the sensors, then the stroke velocities (its coupling outputs).
    let mut y_bilinear = vec![0.0; m + nc];
    let mut force = vec![0.0; nc];
    let mut f_start = vec![0.0; nc];
    let mut v_stroke = vec![0.0; nc];
    let limit = e.actuator.force_limit_n;
    let power_loss_step = e
        .mr_damper
        .power_loss_at_s
        .map(|t| (t / dt).round() as usize);

    let mut trace = Trace::new(&label, dt, n, m, nc);
    if matches!(law, Law::Constrained(_) | Law::Ride(_)) {
        // Recording then allocates nothing in the loop.
        trace.qp.reserve_exact(n);
    }
    // A payload step rebuilds the plant (same deviation state) at its step; the new plant's
    // clock starts at 0, so it drives the road from where the old one was.
    let payload = e.payload.at_s.map(|at| {
        let mut params = vehicle.params.clone();
        if let Some(m_kg) = e.payload.sprung_mass_kg {
            params = params.with_sprung_mass(
                m_kg,
                e.payload.pitch_inertia_kgm2,
                e.payload.roll_inertia_kgm2,
            );
        }
        if let Some(c) = e.payload.damper_scale {
            params = params.with_damper_scale(c);
        }
        if let Some(c) = e.payload.tire_stiffness_scale {
            params = params.with_tire_stiffness_scale(c);
        }
        ((at / dt).round() as usize, params)
    });
    let mut plant_inputs = inputs.clone();
    let mut t0 = 0.0;
    // Road heights under the tires at t_k (carried over from the end of the previous step).
    let mut z_now = inputs.heights_m(0.0);
    for k in 0..n {
        if let Some((at, params)) = &payload
            && k == *at
        {
            let x = plant.as_plant().state().to_vec();
            let mut next = vehicle.plant_of(params, semi_active).map_err(|source| {
                SimError::Config(crate::error::ConfigError::Vehicle {
                    file: e.source.clone(),
                    source: Box::new(source),
                })
            })?;
            next.as_plant_mut()
                .set_state(&x)
                .map_err(|source| SimError::Step {
                    run: label.clone(),
                    time_s: k as f64 * dt,
                    source,
                })?;
            plant = next;
            t0 = k as f64 * dt;
            plant_inputs = inputs.clone().starting_at(speed * t0);
        }
        let p = plant.as_plant_mut();
        let t = t0 + p.time_s();
        // Measurements at t_k (the controller's y(k−1), d(k−1)).
        vehicle.sensors.measure(&*p, &mut y_true)?;
        sensing.outputs(&y_true, &mut y_meas);
        for c in 0..nc {
            d_prev[c] = sensing.road(z_now[c]);
            v_stroke[c] = p.stroke_velocity_mps(c).unwrap_or(0.0);
        }
        for j in 0..hd {
            let z = inputs.heights_m(t + (j + 1) as f64 * dt);
            for c in 0..nc {
                preview[j * nc + c] = sensing.road(z[c]);
            }
        }

        // The law's wanted actuator force, N (+ up on the body).
        let mut qp_step = None;
        match &mut law {
            Law::Passive => wanted.fill(0.0),
            Law::Skyhook(c_sky) => {
                for c in 0..nc {
                    let vb = p.quantity(Quantity::BodyVelocityAtCorner(c)).unwrap_or(0.0);
                    wanted[c] = -c_sky[c] * vb;
                }
            }
            Law::Groundhook(c_gnd) => {
                for c in 0..nc {
                    let vw = p.quantity(Quantity::WheelVelocity(c)).unwrap_or(0.0);
                    wanted[c] = crate::baselines::groundhook_force_n(c_gnd[c], vw);
                }
            }
            Law::ShAdd(g) => {
                // The command is a current (A): the damper's high or low state.
                for c in 0..nc {
                    let vb = p.quantity(Quantity::BodyVelocityAtCorner(c)).unwrap_or(0.0);
                    let ab = p.quantity(Quantity::BodyAccelAtCorner(c)).unwrap_or(0.0);
                    let high = crate::baselines::sh_add_high_damping(
                        vb,
                        ab,
                        v_stroke[c],
                        g.alpha_rad_per_s[c],
                    );
                    wanted[c] = if high {
                        g.current_high_a
                    } else {
                        g.current_low_a
                    };
                }
            }
            Law::FixedCurrent(i) => wanted.fill(*i),
            Law::Adaptive(a) => {
                let rd = a.controller().export().n_disturbances;
                let u = a
                    .step(&y_meas, gpc_d(rd, &d_prev), &preview)
                    .map_err(|source| SimError::Control {
                        controller: label.clone(),
                        source,
                    })?;
                wanted.copy_from_slice(u);
            }
            Law::Gpc(g) => {
                let u = g
                    .step(&y_meas, gpc_d(g.export().n_disturbances, &d_prev), &preview)
                    .map_err(|source| SimError::Control {
                        controller: label.clone(),
                        source,
                    })?;
                wanted.copy_from_slice(u);
            }
            Law::Bilinear(b) => {
                y_bilinear[..m].copy_from_slice(&y_meas);
                y_bilinear[m..].copy_from_slice(&v_stroke);
                let i = b.step(&y_bilinear).map_err(|source| SimError::Control {
                    controller: label.clone(),
                    source,
                })?;
                // The command is a current (A), not a force.
                wanted.copy_from_slice(i);
                stats.record_bilinear(b.status());
            }
            Law::Coefficient(b) => {
                vehicle.damper_sensors.measure(&*p, &mut y_damper)?;
                let u = b
                    .step(
                        &y_damper,
                        gpc_d(b.gains().n_disturbances, &d_prev),
                        &preview,
                    )
                    .map_err(|source| SimError::Control {
                        controller: label.clone(),
                        source,
                    })?;
                wanted.copy_from_slice(u);
                stats.record_coefficient(b.status());
            }
            Law::Constrained(g) => {
                let u = g
                    .step(&y_meas, &d_prev, &preview, &v_stroke)
                    .map_err(|source| SimError::Control {
                        controller: label.clone(),
                        source,
                    })?;
                wanted.copy_from_slice(u);
                stats.record(g);
                qp_step = Some(QpStep::of(g));
            }
            Law::Ride(g) => {
                // The ride law measures its own channels (SI accelerations and strokes),
                // noise-free: the sensor-noise settings are per report channel.
                vehicle.ride_sensors.measure(&*p, &mut y_ride)?;
                // The semi-active ride law bounds its first move by the measured stroke
                // velocities (ignored by the active one).
                let vel: &[f64] = if semi_active { &v_stroke } else { &[] };
                let u = g.step(&y_ride, &d_prev, &preview, vel).map_err(|source| {
                    SimError::Control {
                        controller: label.clone(),
                        source,
                    }
                })?;
                wanted.copy_from_slice(u);
                stats.record(g);
            }
        }

        // The actuator: what is really applied.
        if semi_active {
            if power_loss_step == Some(k) {
                elements.iter_mut().for_each(MrElement::lose_power);
            }
            for c in 0..nc {
                let x = p.stroke_m(c).unwrap_or(0.0);
                if matches!(law, Law::Passive) {
                    elements[c].set_current(e.mr_damper.passive_current_a);
                    force[c] = 0.0;
                } else if commands_current {
                    elements[c].set_current(wanted[c]);
                    force[c] = elements[c].commanded_current_a();
                } else {
                    let (i, aimed) = elements[c].current_for(x, v_stroke[c], wanted[c]);
                    elements[c].set_current(i);
                    force[c] = aimed;
                    f_start[c] = elements[c].force_n(x, v_stroke[c]);
                }
            }
        } else if matches!(law, Law::Passive) {
            force.fill(0.0);
        } else {
            for c in 0..nc {
                force[c] = wanted[c].clamp(-limit, limit);
            }
        }
        match &mut law {
            Law::Gpc(g) => g.set_applied(&force),
            Law::Constrained(g) | Law::Ride(g) => g.set_applied(&force),
            Law::Bilinear(b) => b.set_applied(&force),
            Law::Coefficient(b) => b.set_applied(&force),
            Law::Adaptive(a) => a.set_applied(&force),
            _ => Ok(()),
        }
        .map_err(|source| SimError::Control {
            controller: label.clone(),
            source,
        })?;

        // Step the plant over [t_k, t_k+1).
        let step = if semi_active {
            let mut slots: [Option<&mut dyn ForceElement>; 4] = [None, None, None, None];
            for (s, el) in slots.iter_mut().zip(elements.iter_mut()) {
                *s = Some(el);
            }
            p.step(&plant_inputs, &[0.0; 4][..nc], &mut slots[..nc])
        } else {
            p.step(&plant_inputs, &force, &mut [])
        };
        step.map_err(|source| SimError::Step {
            run: label.clone(),
            time_s: t,
            source,
        })?;
        if semi_active && !commands_current && !matches!(law, Law::Passive) {
            // The force the damper really gave over the period (the mean of its start and
            // end values, as the semi-active identification records it), for the law's
            // history: the aimed force is only what the inverse hoped for.
            for c in 0..nc {
                let f_end = p.quantity(Quantity::ElementForce(c)).unwrap_or(0.0);
                force[c] = 0.5 * (f_start[c] + f_end);
            }
            match &mut law {
                Law::Gpc(g) => g.set_applied(&force),
                Law::Constrained(g) | Law::Ride(g) => g.set_applied(&force),
                Law::Coefficient(b) => b.set_applied(&force),
                Law::Adaptive(a) => a.set_applied(&force),
                _ => Ok(()),
            }
            .map_err(|source| SimError::Control {
                controller: label.clone(),
                source,
            })?;
        }

        // Record the step's end (t_k+1).
        vehicle.sensors.measure(&*p, &mut y_true)?;
        let accel = body_accel_checked(&*p, &label, t0)?;
        let t_end = t0 + p.time_s();
        let z_end = inputs.heights_m(t_end);
        z_now = z_end;
        if let Some(q) = qp_step {
            trace.qp.push(q);
        }
        let mut rec = trace.push_step(t_end);
        record_body(&mut rec, &*p, &y_true, accel, &e.metrics);
        for c in 0..nc {
            // bGPC, the fixed currents and SH–ADD ask for a current; their wanted force is
            // not defined.
            rec.wanted_n[c] = if commands_current {
                f64::NAN
            } else {
                wanted[c]
            };
            rec.force_n[c] = if semi_active {
                p.quantity(Quantity::ElementForce(c)).unwrap_or(0.0)
            } else {
                force[c]
            };
            rec.stroke_velocity_mps[c] = p.stroke_velocity_mps(c).unwrap_or(0.0);
            rec.stroke_m[c] = p.stroke_m(c).unwrap_or(0.0);
            rec.tire_force_n[c] = p.tire_force_n(c).unwrap_or(0.0);
            rec.road_m[c] = z_end[c];
            rec.stop_force_n[c] = p.quantity(Quantity::StopForce(c)).unwrap_or(0.0);
            rec.current_a[c] = elements.get(c).map_or(0.0, MrElement::current_a);
        }
    }
    let p = plant.as_plant();
    for c in 0..nc {
        trace.static_wheel_load_n[c] = p.static_wheel_load_n(c).unwrap_or(f64::NAN);
    }
    trace.law = stats;
    Ok(trace)
}

/// The body acceleration at the CG at the end of a step, m/s², or the divergence error
/// (not finite, or beyond 1e4 m/s²). `t0` is the clock offset of a rebuilt plant.
pub(crate) fn body_accel_checked(p: &dyn Plant, run: &str, t0: f64) -> Result<f64, SimError> {
    let accel = p.quantity(Quantity::HeaveAccel).unwrap_or(f64::NAN);
    if !accel.is_finite() || accel.abs() > 1e4 {
        return Err(SimError::Diverged {
            run: run.to_owned(),
            time_s: t0 + p.time_s(),
            what: format!("body acceleration {accel:e} m/s²"),
        });
    }
    Ok(accel)
}

/// Records the body at a step's end: the outputs, the CG acceleration, the floor at the
/// driver (`docs/design.md` §13.4: z̈ − x θ̈ + y φ̈; the quarter car has no pitch or roll, so
/// there it is the sprung mass's acceleration) and the attitude. Shared by every loop that fills a
/// trace, so all are scored alike.
pub(crate) fn record_body(
    rec: &mut crate::trace::StepMut<'_>,
    p: &dyn Plant,
    y: &[f64],
    accel: f64,
    m: &crate::config::MetricsSection,
) {
    rec.outputs.copy_from_slice(y);
    *rec.body_accel_mps2 = accel;
    *rec.driver_accel_mps2 = crate::metrics::point_vertical_accel_mps2(
        accel,
        p.quantity(Quantity::PitchAccel).unwrap_or(0.0),
        p.quantity(Quantity::RollAccel).unwrap_or(0.0),
        m.driver_x_m,
        m.driver_y_m,
    );
    *rec.pitch_rad = p.quantity(Quantity::Pitch).unwrap_or(0.0);
    *rec.roll_rad = p.quantity(Quantity::Roll).unwrap_or(0.0);
    *rec.heave_m = p.quantity(Quantity::Heave).unwrap_or(0.0);
}

/// What a constrained law did in one step, for the MCAP log.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct QpStep {
    /// `warm-up`, `unconstrained` (no solver call), `solved` (Clarabel), `active-set`
    /// (solved by the dual active-set method), `clipped` or `fallback`
    /// (the QP failed; the clipped unconstrained move was applied).
    pub status: &'static str,
    /// Interior-point iterations (0 unless solved).
    pub iterations: u32,
    /// Largest output-bound slack, in the bounded output's unit (m for travels).
    pub slack: f64,
}

impl QpStep {
    fn of(g: &gpc_core::control::ConstrainedGpc) -> Self {
        use gpc_core::control::ConstrainedStatus as S;
        let (status, iterations) = match g.status() {
            S::WarmUp => ("warm-up", 0),
            S::Unconstrained => ("unconstrained", 0),
            S::Solved { iterations } => ("solved", iterations),
            S::Clipped => ("clipped", 0),
            S::ActiveSet { .. } => ("active-set", 0),
            S::Fallback { .. } => ("fallback", 0),
        };
        Self {
            status,
            iterations,
            slack: g.output_slack().iter().fold(0.0f64, |a, &b| a.max(b)),
        }
    }
}

/// What a constrained law did over a run: how often it needed the QP, how often the QP
/// failed (the clipped unconstrained move was applied instead), and the output-bound slack.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LawStats {
    /// Steps the constrained law ran (after warm-up).
    pub steps: usize,
    /// Steps that needed the QP (the unconstrained move broke a bound).
    pub qp_solves: usize,
    /// Of those, steps solved by the dual active-set method (the others by Clarabel).
    #[serde(default)]
    pub active_set_solves: usize,
    /// Steps whose QP failed: the clipped unconstrained move was applied.
    pub qp_fallbacks: usize,
    /// Steps whose solution used output-bound slack (> 1e-9 in the output's unit).
    pub slack_steps: usize,
    /// Largest slack used, in the bounded output's unit (m for travels).
    pub max_slack: f64,
    /// bGPC (current form): steps whose Gauss–Newton converged within its iteration cap.
    #[serde(default)]
    pub gn_converged: usize,
    /// bGPC (current form): steps that fell back to the linear law (no convergence within
    /// the cap).
    #[serde(default)]
    pub gn_fell_back: usize,
}

impl LawStats {
    /// Counts a bGPC step (warm-up steps are not counted).
    fn record_bilinear(&mut self, s: gpc_core::control::BilinearStatus) {
        use gpc_core::control::BilinearStatus as B;
        match s {
            B::WarmUp => return,
            B::Converged { .. } => self.gn_converged += 1,
            B::FellBack => self.gn_fell_back += 1,
            B::Frozen => {}
        }
        self.steps += 1;
    }

    /// Counts a coefficient-form bGPC step: its QP is solved every step (a failure applies
    /// the clipped unconstrained coefficients).
    fn record_coefficient(&mut self, s: gpc_core::control::CoefficientStatus) {
        use gpc_core::control::CoefficientStatus as C;
        match s {
            C::WarmUp => return,
            C::Solved { .. } => self.active_set_solves += 1,
            C::Clipped => self.qp_fallbacks += 1,
        }
        self.qp_solves += 1;
        self.steps += 1;
    }

    fn record(&mut self, g: &gpc_core::control::ConstrainedGpc) {
        use gpc_core::control::ConstrainedStatus as S;
        match g.status() {
            S::WarmUp => return,
            S::Solved { .. } => self.qp_solves += 1,
            S::ActiveSet { .. } => {
                self.qp_solves += 1;
                self.active_set_solves += 1;
            }
            S::Fallback { .. } => {
                self.qp_solves += 1;
                self.qp_fallbacks += 1;
            }
            S::Unconstrained | S::Clipped => {}
        }
        self.steps += 1;
        let slack = g.output_slack().iter().fold(0.0f64, |a, &b| a.max(b));
        if slack > 1e-9 {
            self.slack_steps += 1;
        }
        self.max_slack = self.max_slack.max(slack);
    }
}

#[inline]
fn gpc_d(rd: usize, d: &[f64]) -> &[f64] {
    &d[..rd.min(d.len())]
}
