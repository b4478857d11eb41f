//! One closed-loop run: a road at a constant speed with one controller, for the run length.
//!
//! Timing (`docs/design.md` §3.2): at step k the plant is at `t_k`; the controller sees the
//! outputs and road heights at `t_k` (its `y(k−1)`, `d(k−1)`) and, with preview, the road
//! heights at `t_k+1 … t_k+hd` (its `d(k … k+hd−1)`), and its command is held over `[t_k, t_k+1)`.
//! This is the alignment of the identification data (see [`crate::identification`]).

use crate::config::{ActuatorKind, ControllerKind};
use crate::error::SimError;
use crate::law::Design;
use crate::laws::{CommandKind, RuntimeLaw, Sensed};
pub use crate::laws::{LawStats, QpStep};
use crate::mr_element::MrElement;
use crate::roads::Road;
use crate::sensing::Measurement;
use crate::setup::Setup;
use crate::trace::Trace;
use crate::vehicle::VehicleParams;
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
            crate::units::fmt_speed(self.speed_kmh),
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
    let mut r = ClosedLoop::new(setup, spec, design)?;
    for k in 0..r.n {
        r.swap_plant_at_payload_step(k)?;
        // Measurements at t_k (the controller's y(k−1), d(k−1)), then its command.
        let t = r.sense()?;
        let qp_step = r.control()?;
        r.actuate(k)?;
        r.step_plant(t)?;
        r.record(qp_step)?;
    }
    Ok(r.finish())
}

/// One run's plant, law, actuator and buffers: [`run_with`]'s loop, a step at a time.
struct ClosedLoop<'s> {
    e: &'s crate::config::Experiment,
    vehicle: &'s crate::vehicle::Vehicle,
    label: String,
    /// Steps in the run.
    n: usize,
    nc: usize,
    dt: f64,
    /// Vehicle speed, m/s.
    speed: f64,
    semi_active: bool,
    /// What the law commands (decided once: forces, coil currents or nothing).
    command: CommandKind,
    hd: usize,
    plant: crate::vehicle::AnyPlant,
    law: Box<dyn RuntimeLaw>,
    elements: Vec<MrElement>,
    sensing: Measurement,
    inputs: WheelInputs<Road>,
    /// The road as the (possibly rebuilt) plant's clock sees it.
    plant_inputs: WheelInputs<Road>,
    /// Clock offset of a rebuilt plant, s.
    t0: f64,
    /// Road heights under the tires at t_k (carried over from the end of the previous step).
    z_now: [f64; 4],
    y_true: Vec<f64>,
    y_meas: Vec<f64>,
    d_prev: Vec<f64>,
    preview: Vec<f64>,
    wanted: Vec<f64>,
    force: Vec<f64>,
    f_start: Vec<f64>,
    v_stroke: Vec<f64>,
    power_loss_step: Option<usize>,
    /// A payload step: the step it happens at and the vehicle after it.
    payload: Option<(usize, VehicleParams)>,
    stats: LawStats,
    trace: Trace,
}

impl<'s> ClosedLoop<'s> {
    fn new(setup: &'s Setup, spec: &RunSpec, design: &Design) -> Result<Self, SimError> {
        let e = &setup.experiment;
        let label = spec.label();
        let vehicle = &setup.vehicle;
        let nc = vehicle.n_corners();
        let m = vehicle.sensors.len();
        let dt = vehicle.integrator.control_period_s();
        let speed = spec.speed_kmh / 3.6;
        let n = (e.sweep.run_length_m / (speed * dt)).ceil() as usize;
        // bGPC, the fixed currents and mixed SH–ADD drive the MR damper.
        let semi_active =
            e.actuator.kind == ActuatorKind::MrDamper || spec.controller.drives_mr_damper();
        let plant = vehicle
            .plant(semi_active)
            .map_err(|source| vehicle_error(e, source))?;
        let law = design.instantiate(spec.controller.name(), vehicle)?;
        let command = law.command();
        let hd = design.preview_steps();
        let inputs = WheelInputs::new(spec.road.clone(), speed, vehicle.wheelbase_m());
        let elements = if semi_active {
            vehicle.mr_elements_mismatched(e.mr_damper.passive_current_a, e.mr_damper.yield_scale)
        } else {
            Vec::new()
        };
        let sensing = Measurement::new(&e.sensors, m, e.sensors.seed ^ stable_hash(&label));
        let mut trace = Trace::new(&label, dt, n, m, nc);
        if law.logs_qp_steps() {
            // Recording then allocates nothing in the loop.
            trace.qp.reserve_exact(n);
        }
        Ok(Self {
            e,
            vehicle,
            n,
            nc,
            dt,
            speed,
            semi_active,
            command,
            hd,
            plant,
            law,
            elements,
            sensing,
            plant_inputs: inputs.clone(),
            z_now: inputs.heights_m(0.0),
            inputs,
            t0: 0.0,
            y_true: vec![0.0; m],
            y_meas: vec![0.0; m],
            d_prev: vec![0.0; nc],
            preview: vec![0.0; hd * nc],
            wanted: vec![0.0; nc],
            force: vec![0.0; nc],
            f_start: vec![0.0; nc],
            v_stroke: vec![0.0; nc],
            power_loss_step: e
                .mr_damper
                .power_loss_at_s
                .map(|t| (t / dt).round() as usize),
            payload: payload_step(e, &vehicle.params, dt),
            stats: LawStats::default(),
            trace,
            label,
        })
    }

    /// A payload step rebuilds the plant (same deviation state) at its step; the new
    /// plant's clock starts at 0, so it drives the road from where the old one was.
    fn swap_plant_at_payload_step(&mut self, k: usize) -> Result<(), SimError> {
        let Some((at, params)) = &self.payload else {
            return Ok(());
        };
        if k != *at {
            return Ok(());
        }
        let x = self.plant.as_plant().state().to_vec();
        let mut next = self
            .vehicle
            .plant_of(params, self.semi_active)
            .map_err(|source| vehicle_error(self.e, source))?;
        next.as_plant_mut()
            .set_state(&x)
            .map_err(|source| SimError::Step {
                run: self.label.clone(),
                time_s: k as f64 * self.dt,
                source,
            })?;
        self.plant = next;
        self.t0 = k as f64 * self.dt;
        self.plant_inputs = self.inputs.clone().starting_at(self.speed * self.t0);
        Ok(())
    }

    /// Measures the outputs, the road under the wheels and ahead, and the stroke velocities
    /// at t_k; returns t_k.
    fn sense(&mut self) -> Result<f64, SimError> {
        let (nc, dt) = (self.nc, self.dt);
        let p = self.plant.as_plant();
        let t = self.t0 + p.time_s();
        self.vehicle.sensors.measure(p, &mut self.y_true)?;
        self.sensing.outputs(&self.y_true, &mut self.y_meas);
        for c in 0..nc {
            self.d_prev[c] = self.sensing.road(self.z_now[c]);
            self.v_stroke[c] = p.stroke_velocity_mps(c).unwrap_or(0.0);
        }
        for j in 0..self.hd {
            let z = self.inputs.heights_m(t + (j + 1) as f64 * dt);
            for c in 0..nc {
                self.preview[j * nc + c] = self.sensing.road(z[c]);
            }
        }
        Ok(t)
    }

    /// The law's command for this step (a wanted force, N, + up on the body, or a coil
    /// current, A) and its diagnostics.
    fn control(&mut self) -> Result<Option<QpStep>, SimError> {
        let sensed = Sensed {
            plant: self.plant.as_plant(),
            vehicle: self.vehicle,
            y: &self.y_meas,
            d: &self.d_prev,
            preview: &self.preview,
            stroke_velocity_mps: &self.v_stroke,
            semi_active: self.semi_active,
            label: &self.label,
        };
        self.law.step(&sensed, &mut self.wanted)?;
        Ok(self.law.record(&mut self.stats))
    }

    /// The actuator: what is really applied, told to the law.
    fn actuate(&mut self, k: usize) -> Result<(), SimError> {
        let passive = self.command == CommandKind::None;
        let p = self.plant.as_plant();
        if self.semi_active {
            if self.power_loss_step == Some(k) {
                self.elements.iter_mut().for_each(MrElement::lose_power);
            }
            for c in 0..self.nc {
                let x = p.stroke_m(c).unwrap_or(0.0);
                let el = &mut self.elements[c];
                if passive {
                    el.set_current(self.e.mr_damper.passive_current_a);
                    self.force[c] = 0.0;
                } else if self.command == CommandKind::Current {
                    el.set_current(self.wanted[c]);
                    self.force[c] = el.commanded_current_a();
                } else {
                    let (i, aimed) = el.current_for(x, self.v_stroke[c], self.wanted[c]);
                    el.set_current(i);
                    self.force[c] = aimed;
                    self.f_start[c] = el.force_n(x, self.v_stroke[c]);
                }
            }
        } else if passive {
            self.force.fill(0.0);
        } else {
            let limit = self.e.actuator.force_limit_n;
            for c in 0..self.nc {
                self.force[c] = self.wanted[c].clamp(-limit, limit);
            }
        }
        self.law
            .set_applied(&self.force)
            .map_err(crate::laws::control_error(&self.label))
    }

    /// Steps the plant over [t_k, t_k+1); on the MR vehicle the law is then told the force
    /// the damper really gave.
    fn step_plant(&mut self, t: f64) -> Result<(), SimError> {
        let nc = self.nc;
        let p = self.plant.as_plant_mut();
        let step = if self.semi_active {
            let mut slots: [Option<&mut dyn ForceElement>; 4] = [None, None, None, None];
            for (s, el) in slots.iter_mut().zip(self.elements.iter_mut()) {
                *s = Some(el);
            }
            p.step(&self.plant_inputs, &[0.0; 4][..nc], &mut slots[..nc])
        } else {
            p.step(&self.plant_inputs, &self.force, &mut [])
        };
        step.map_err(|source| SimError::Step {
            run: self.label.clone(),
            time_s: t,
            source,
        })?;
        // The realised force matters only to a law that commands forces.
        if self.semi_active && self.command == CommandKind::Force {
            // The force the damper really gave over the period (the mean of its start and
            // end values, as the semi-active identification records it), for the law's
            // history: the aimed force is only what the inverse hoped for.
            for c in 0..nc {
                let f_end = p.quantity(Quantity::ElementForce(c)).unwrap_or(0.0);
                self.force[c] = 0.5 * (self.f_start[c] + f_end);
            }
            self.law
                .set_applied(&self.force)
                .map_err(crate::laws::control_error(&self.label))?;
        }
        Ok(())
    }

    /// Records the step's end (t_k+1).
    fn record(&mut self, qp_step: Option<QpStep>) -> Result<(), SimError> {
        let p = self.plant.as_plant();
        self.vehicle.sensors.measure(p, &mut self.y_true)?;
        let accel = body_accel_checked(p, &self.label, self.t0)?;
        let t_end = self.t0 + p.time_s();
        let z_end = self.inputs.heights_m(t_end);
        self.z_now = z_end;
        if let Some(q) = qp_step {
            self.trace.qp.push(q);
        }
        let mut rec = self.trace.push_step(t_end);
        record_body(&mut rec, p, &self.y_true, accel, &self.e.metrics);
        for c in 0..self.nc {
            // bGPC, the fixed currents and SH–ADD ask for a current; their wanted force is
            // not defined.
            rec.wanted_n[c] = if self.command == CommandKind::Current {
                f64::NAN
            } else {
                self.wanted[c]
            };
            rec.force_n[c] = if self.semi_active {
                p.quantity(Quantity::ElementForce(c)).unwrap_or(0.0)
            } else {
                self.force[c]
            };
            rec.stroke_velocity_mps[c] = p.stroke_velocity_mps(c).unwrap_or(0.0);
            rec.stroke_m[c] = p.stroke_m(c).unwrap_or(0.0);
            rec.tire_force_n[c] = p.tire_force_n(c).unwrap_or(0.0);
            rec.road_m[c] = z_end[c];
            rec.stop_force_n[c] = p.quantity(Quantity::StopForce(c)).unwrap_or(0.0);
            rec.current_a[c] = self.elements.get(c).map_or(0.0, MrElement::current_a);
        }
        Ok(())
    }

    fn finish(mut self) -> Trace {
        let p = self.plant.as_plant();
        for c in 0..self.nc {
            self.trace.static_wheel_load_n[c] = p.static_wheel_load_n(c).unwrap_or(f64::NAN);
        }
        self.trace.law = self.stats;
        self.trace
    }
}

/// The vehicle after a `[payload]` step, and the step it happens at.
fn payload_step(
    e: &crate::config::Experiment,
    params: &VehicleParams,
    dt: f64,
) -> Option<(usize, VehicleParams)> {
    e.payload.at_s.map(|at| {
        let mut params = params.clone();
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
    })
}

fn vehicle_error(e: &crate::config::Experiment, source: vehicle_dyn::ParamError) -> SimError {
    SimError::Config(crate::error::ConfigError::Vehicle {
        file: e.source.clone(),
        source: Box::new(source),
    })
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
