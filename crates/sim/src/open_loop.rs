//! Open-loop runs of a plant: actuator forces given per step (none: passive), a road driven
//! at constant speed (none: flat), the sensor outputs and every body and corner quantity
//! recorded at the end of each step. The Python `Plant.step` and `Plant.simulate` are this.
//!
//! Sampling convention: step k holds the actuator forces `force[k]` (N) over
//! [t_k, t_k + dt) (zero-order hold) and records every quantity at the end of the step,
//! t_{k+1} = (k+1)·dt; accelerations there include the direct effect of the held force.

use crate::roads::Road;
use vehicle_dyn::road::{FlatRoad, WheelInputs, WheelRoad};
use vehicle_dyn::{Plant, Quantity, SensorError, SensorModel, StepError, UnknownQuantity};

/// Most steps one [`OpenLoop::simulate`] call records (every step keeps a few dozen
/// values): a guard against out-of-memory aborts; longer runs continue from the last state.
pub const MAX_STEPS_PER_CALL: usize = 2_000_000;

/// Bad arguments of an open-loop step or run, or a step that failed.
#[derive(Debug, thiserror::Error)]
pub enum OpenLoopError {
    /// The sensor model names a quantity the plant does not have.
    #[error("sensors: {source} (this plant has {n_corners} corner(s))")]
    Sensors {
        /// What vehicle-dyn found.
        #[source]
        source: SensorError,
        /// Corners of the plant.
        n_corners: usize,
    },
    /// Measuring the sensors failed.
    #[error(transparent)]
    Sensor(#[from] SensorError),
    /// A single step (or setting the state) failed.
    #[error(transparent)]
    Step(#[from] StepError),
    /// Step `step` (0-based) of a run failed.
    #[error("step {step}: {source}")]
    StepOfRun {
        /// Index of the failed step.
        step: usize,
        /// What vehicle-dyn found.
        #[source]
        source: StepError,
    },
    /// A force vector of the wrong length.
    #[error("force has {got} entries, the plant has {n_corners} corner(s)")]
    ForceLength {
        /// Entries given.
        got: usize,
        /// Corners of the plant.
        n_corners: usize,
    },
    /// A state vector of the wrong length.
    #[error("state has {got} entries, the plant has {expected} states")]
    StateLength {
        /// Entries given.
        got: usize,
        /// States of the plant.
        expected: usize,
    },
    /// A state entry is NaN or infinite.
    #[error("state[{index}] is not finite")]
    StateNotFinite {
        /// Index of the first such entry.
        index: usize,
    },
    /// A road without a speed.
    #[error("speed_kmh is needed to drive a road")]
    NoSpeed,
    /// A speed that is not finite and ≥ 0, km/h.
    #[error("speed_kmh must be finite and >= 0, got {0}")]
    Speed(f64),
    /// A start position that is not finite, m.
    #[error("start_m must be finite, got {0}")]
    Start(f64),
    /// A duration that is not finite, ≥ 0 and below 10⁹ steps, s.
    #[error("duration_s must be finite, >= 0 and below 1e9 steps, got {0}")]
    Duration(f64),
    /// A force table with a column count other than the plant's corners.
    #[error("forces has {cols} columns, the plant has {n_corners} corner(s)")]
    ForceColumns {
        /// Columns given.
        cols: usize,
        /// Corners of the plant.
        n_corners: usize,
    },
    /// A force table entry is NaN or infinite.
    #[error("forces[{row}, {col}] is not finite")]
    ForceNotFinite {
        /// Row (step) of the first such entry.
        row: usize,
        /// Column (corner).
        col: usize,
    },
    /// A force table and a duration that give different step counts.
    #[error("forces has {rows} rows but duration_s gives {steps} steps of {dt_s} s")]
    RowsAndDuration {
        /// Rows of the table.
        rows: usize,
        /// Steps of the duration.
        steps: usize,
        /// Control period, s.
        dt_s: f64,
    },
    /// Neither a duration nor a force table.
    #[error("give duration_s or forces")]
    NoLength,
    /// More steps than [`MAX_STEPS_PER_CALL`].
    #[error("{steps} steps are more than {max} in one call: split the run")]
    TooManySteps {
        /// Steps asked for.
        steps: usize,
        /// The limit.
        max: usize,
    },
    /// An unknown quantity name.
    #[error(transparent)]
    Quantity(#[from] UnknownQuantity),
    /// A quantity the plant does not have (e.g. pitch on a quarter car).
    #[error("this plant does not provide {name:?}")]
    NotProvided {
        /// The name given.
        name: String,
    },
}

/// The wheel inputs of an open-loop step: a flat road, or a road driven at constant speed.
pub enum Drive<'a> {
    /// No road given: flat.
    Flat(FlatRoad),
    /// A road driven at constant speed.
    Road(WheelInputs<&'a Road>),
}

impl WheelRoad for Drive<'_> {
    fn sample(&self, t_s: f64, height_m: &mut [f64], velocity_mps: &mut [f64]) {
        match self {
            Drive::Flat(r) => r.sample(t_s, height_m, velocity_mps),
            Drive::Road(r) => r.sample(t_s, height_m, velocity_mps),
        }
    }
}

/// The wheel inputs of `road` driven at `speed_kmh` (km/h) with the front axle at
/// `start_m` (m) at t = 0 and the rear axle `wheelbase_m` (m) behind; flat without a road.
///
/// # Errors
/// A road without a speed, a speed that is not finite and ≥ 0, a start that is not finite.
pub fn drive<'a>(
    road: Option<&'a Road>,
    speed_kmh: Option<f64>,
    start_m: f64,
    wheelbase_m: f64,
) -> Result<Drive<'a>, OpenLoopError> {
    let Some(road) = road else {
        return Ok(Drive::Flat(FlatRoad));
    };
    let Some(v) = speed_kmh else {
        return Err(OpenLoopError::NoSpeed);
    };
    if !(v.is_finite() && v >= 0.0) {
        return Err(OpenLoopError::Speed(v));
    }
    if !start_m.is_finite() {
        return Err(OpenLoopError::Start(start_m));
    }
    Ok(Drive::Road(
        WheelInputs::new(road, v / 3.6, wheelbase_m).starting_at(start_m),
    ))
}

/// The body quantities a run records, with their names (SI units in the suffix): heave for
/// both plants, pitch and roll too for the full car.
#[must_use]
pub fn body_quantities(full: bool) -> Vec<(&'static str, Quantity)> {
    let mut v = vec![
        ("heave_m", Quantity::Heave),
        ("heave_velocity_mps", Quantity::HeaveVelocity),
        ("heave_accel_mps2", Quantity::HeaveAccel),
    ];
    if full {
        v.extend([
            ("pitch_rad", Quantity::Pitch),
            ("pitch_rate_radps", Quantity::PitchRate),
            ("pitch_accel_radps2", Quantity::PitchAccel),
            ("roll_rad", Quantity::Roll),
            ("roll_rate_radps", Quantity::RollRate),
            ("roll_accel_radps2", Quantity::RollAccel),
        ]);
    }
    v
}

/// A per-corner quantity of corner `i`.
pub type CornerQuantity = fn(usize) -> Quantity;

/// The corner quantities a run records, with their names (SI units in the suffix).
pub const CORNER_QUANTITIES: [(&str, CornerQuantity); 8] = [
    ("stroke_m", Quantity::Stroke),
    ("stroke_velocity_mps", Quantity::StrokeVelocity),
    ("wheel_heave_m", Quantity::WheelHeave),
    ("wheel_accel_mps2", Quantity::WheelAccel),
    ("tire_force_n", Quantity::TireForce),
    ("wheel_load_n", Quantity::WheelLoad),
    ("suspension_force_n", Quantity::SuspensionForce),
    ("road_height_m", Quantity::RoadHeight),
];

/// What a run recorded, one entry (row) per step, values at the end of the step. Tables
/// are row-major.
#[derive(Debug, Clone, PartialEq)]
pub struct Record {
    /// Steps recorded.
    pub steps: usize,
    /// Time at the end of each step, s.
    pub time_s: Vec<f64>,
    /// Sensor outputs, `steps × channels`.
    pub y: Vec<f64>,
    /// Actuator forces held over each step, `steps × corners`, N.
    pub force_n: Vec<f64>,
    /// Plant state, `steps × states`.
    pub state: Vec<f64>,
    /// The [`body_quantities`], each with its name and one value per step (NaN where the
    /// plant has none).
    pub body: Vec<(&'static str, Vec<f64>)>,
    /// The [`CORNER_QUANTITIES`], each with its name and a `steps × corners` table.
    pub corner: Vec<(&'static str, Vec<f64>)>,
}

/// A table of actuator forces: `rows` steps × `cols` corners, row-major, N.
#[derive(Debug, Clone, Copy)]
pub struct ForceTable<'a> {
    /// The forces.
    pub values: &'a [f64],
    /// Rows (steps).
    pub rows: usize,
    /// Columns (corners).
    pub cols: usize,
}

/// An open-loop run: see [`OpenLoop::simulate`].
#[derive(Debug, Clone, Copy)]
pub struct Simulation<'a> {
    /// The road (`None`: flat).
    pub road: Option<&'a Road>,
    /// Constant speed, km/h.
    pub speed_kmh: f64,
    /// Front-axle position at t = 0, m.
    pub start_m: f64,
    /// Simulated time, s: `round(duration_s / dt)` steps.
    pub duration_s: Option<f64>,
    /// Actuator forces per step (`None`: zero, passive).
    pub forces: Option<ForceTable<'a>>,
    /// Start from static equilibrium at t = 0 (else from the current state).
    pub reset: bool,
}

/// A plant with its sensors, stepped open loop; it keeps the sensor outputs at the end of
/// the last step.
pub struct OpenLoop {
    plant: Box<dyn Plant + Send + Sync>,
    sensors: SensorModel,
    wheelbase_m: f64,
    outputs: Vec<f64>,
}

impl OpenLoop {
    /// `plant` measured by `sensors`; `wheelbase_m` (m) delays the rear axle's road (0 for
    /// a quarter car).
    ///
    /// # Errors
    /// [`OpenLoopError::Sensors`] when a channel names a quantity the plant does not have.
    pub fn new(
        plant: Box<dyn Plant + Send + Sync>,
        sensors: SensorModel,
        wheelbase_m: f64,
    ) -> Result<Self, OpenLoopError> {
        let mut y = vec![0.0; sensors.len()];
        sensors
            .measure(plant.as_ref(), &mut y)
            .map_err(|source| OpenLoopError::Sensors {
                source,
                n_corners: plant.n_corners(),
            })?;
        Ok(Self {
            plant,
            sensors,
            wheelbase_m,
            outputs: y,
        })
    }

    /// The plant.
    #[must_use]
    pub fn plant(&self) -> &dyn Plant {
        self.plant.as_ref()
    }

    /// The sensor model.
    #[must_use]
    pub fn sensors(&self) -> &SensorModel {
        &self.sensors
    }

    /// Wheelbase, m (0 for a quarter car).
    #[must_use]
    pub fn wheelbase_m(&self) -> f64 {
        self.wheelbase_m
    }

    /// The sensor outputs at the end of the last step.
    #[must_use]
    pub fn outputs(&self) -> &[f64] {
        &self.outputs
    }

    fn full(&self) -> bool {
        self.plant.n_corners() == 4
    }

    fn measure(&mut self) -> Result<(), SensorError> {
        self.sensors.measure(self.plant.as_ref(), &mut self.outputs)
    }

    /// Back to static equilibrium at t = 0.
    ///
    /// # Errors
    /// Measuring the sensors failed.
    pub fn reset(&mut self) -> Result<(), OpenLoopError> {
        self.plant.reset();
        Ok(self.measure()?)
    }

    /// Sets the plant state (deviations from static equilibrium, SI).
    ///
    /// # Errors
    /// The wrong length, a NaN or infinite entry, or a state the plant refuses.
    pub fn set_state(&mut self, x: &[f64]) -> Result<(), OpenLoopError> {
        let n = self.plant.state().len();
        if x.len() != n {
            return Err(OpenLoopError::StateLength {
                got: x.len(),
                expected: n,
            });
        }
        if let Some(k) = x.iter().position(|v| !v.is_finite()) {
            return Err(OpenLoopError::StateNotFinite { index: k });
        }
        self.plant.set_state(x)?;
        Ok(self.measure()?)
    }

    /// One quantity at the end of the last step, SI, by name ([`Quantity::parse`]).
    ///
    /// # Errors
    /// An unknown name, or a quantity this plant does not have.
    pub fn quantity(&self, name: &str) -> Result<f64, OpenLoopError> {
        let q: Quantity = name.parse()?;
        self.plant
            .quantity(q)
            .ok_or_else(|| OpenLoopError::NotProvided {
                name: name.to_owned(),
            })
    }

    /// Advances one control period with `force` (N, + up on the body, one per corner)
    /// held, on `road` driven at `speed_kmh` from `start_m` (see [`drive`]; the road
    /// position follows the plant's time), and measures the sensors.
    ///
    /// # Errors
    /// A force of the wrong length, a bad road argument, a failed step.
    pub fn step(
        &mut self,
        force: &[f64],
        road: Option<&Road>,
        speed_kmh: Option<f64>,
        start_m: f64,
    ) -> Result<(), OpenLoopError> {
        let nc = self.plant.n_corners();
        if force.len() != nc {
            return Err(OpenLoopError::ForceLength {
                got: force.len(),
                n_corners: nc,
            });
        }
        let r = drive(road, speed_kmh, start_m, self.wheelbase_m)?;
        self.plant.step(&r, force, &mut [])?;
        Ok(self.measure()?)
    }

    /// The number of steps `duration_s` (s) gives at the plant's control period.
    ///
    /// # Errors
    /// [`OpenLoopError::Duration`] unless it is finite, ≥ 0 and below 10⁹ steps.
    pub fn duration_steps(&self, duration_s: Option<f64>) -> Result<Option<usize>, OpenLoopError> {
        let dt = self.plant.integrator().control_period_s();
        match duration_s {
            None => Ok(None),
            Some(t) if t.is_finite() && t >= 0.0 && t / dt < 1e9 => {
                Ok(Some((t / dt).round() as usize))
            }
            Some(t) => Err(OpenLoopError::Duration(t)),
        }
    }

    /// Simulates `run`: its duration or its force table (or both, agreeing) give the
    /// number of steps, at most [`MAX_STEPS_PER_CALL`]; checks in that order, then the
    /// road, then resets if asked and records every step.
    ///
    /// # Errors
    /// A bad argument (each [`OpenLoopError`] names it), or step k failing
    /// ([`OpenLoopError::StepOfRun`]: a diverged state); the plant keeps the last good state.
    pub fn simulate(&mut self, run: &Simulation<'_>) -> Result<Record, OpenLoopError> {
        let nc = self.plant.n_corners();
        let dt = self.plant.integrator().control_period_s();
        let from_duration = self.duration_steps(run.duration_s)?;
        if let Some(f) = &run.forces {
            if f.cols != nc {
                return Err(OpenLoopError::ForceColumns {
                    cols: f.cols,
                    n_corners: nc,
                });
            }
            if let Some((k, _)) = f.values.iter().enumerate().find(|(_, x)| !x.is_finite()) {
                return Err(OpenLoopError::ForceNotFinite {
                    row: k / nc,
                    col: k % nc,
                });
            }
        }
        let n = match (run.forces.map(|f| f.rows), from_duration) {
            (Some(n), Some(d)) if n != d => {
                return Err(OpenLoopError::RowsAndDuration {
                    rows: n,
                    steps: d,
                    dt_s: dt,
                });
            }
            (Some(n), _) => n,
            (None, Some(d)) => d,
            (None, None) => return Err(OpenLoopError::NoLength),
        };
        if n > MAX_STEPS_PER_CALL {
            return Err(OpenLoopError::TooManySteps {
                steps: n,
                max: MAX_STEPS_PER_CALL,
            });
        }
        let r = drive(run.road, Some(run.speed_kmh), run.start_m, self.wheelbase_m)?;
        if run.reset {
            self.plant.reset();
        }
        let rec = self.record(&r, n, run.forces.map(|f| f.values))?;
        self.measure()?;
        Ok(rec)
    }

    fn record(
        &mut self,
        road: &Drive<'_>,
        n: usize,
        forces: Option<&[f64]>,
    ) -> Result<Record, OpenLoopError> {
        let nc = self.plant.n_corners();
        let nx = self.plant.state().len();
        let m = self.sensors.len();
        let body_q = body_quantities(self.full());
        let mut body = vec![Vec::with_capacity(n); body_q.len()];
        let mut corner = vec![Vec::with_capacity(n * nc); CORNER_QUANTITIES.len()];
        let mut rec = Record {
            steps: 0,
            time_s: Vec::with_capacity(n),
            y: Vec::with_capacity(n * m),
            force_n: Vec::with_capacity(n * nc),
            state: Vec::with_capacity(n * nx),
            body: Vec::new(),
            corner: Vec::new(),
        };
        let zero = vec![0.0; nc];
        let mut y = vec![0.0; m];
        for k in 0..n {
            let f = forces.map_or(zero.as_slice(), |f| &f[k * nc..(k + 1) * nc]);
            self.plant
                .step(road, f, &mut [])
                .map_err(|source| OpenLoopError::StepOfRun { step: k, source })?;
            self.sensors.measure(self.plant.as_ref(), &mut y)?;
            rec.time_s.push(self.plant.time_s());
            rec.y.extend_from_slice(&y);
            rec.force_n.extend_from_slice(f);
            rec.state.extend_from_slice(self.plant.state());
            for (j, (_, q)) in body_q.iter().enumerate() {
                body[j].push(self.plant.quantity(*q).unwrap_or(f64::NAN));
            }
            for (j, (_, q)) in CORNER_QUANTITIES.iter().enumerate() {
                for c in 0..nc {
                    corner[j].push(self.plant.quantity(q(c)).unwrap_or(f64::NAN));
                }
            }
            rec.steps += 1;
        }
        rec.body = body_q.iter().map(|(name, _)| *name).zip(body).collect();
        rec.corner = CORNER_QUANTITIES
            .iter()
            .map(|(name, _)| *name)
            .zip(corner)
            .collect();
        Ok(rec)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use vehicle_dyn::road::SineRoad;
    use vehicle_dyn::{FullCar, FullCarParams, QuarterCar, QuarterCarParams};

    fn quarter() -> OpenLoop {
        let p = QuarterCarParams::default();
        let plant = QuarterCar::new(&p, Default::default()).unwrap();
        OpenLoop::new(Box::new(plant), SensorModel::quarter_car(), 0.0).unwrap()
    }

    fn run<'a>(road: Option<&'a Road>, duration_s: Option<f64>) -> Simulation<'a> {
        Simulation {
            road,
            speed_kmh: 40.0,
            start_m: 0.0,
            duration_s,
            forces: None,
            reset: true,
        }
    }

    #[test]
    fn a_run_is_its_steps_one_by_one() {
        let road = Road::Sine(SineRoad::new(0.05, 5.0, 1.0).unwrap());
        let mut a = quarter();
        let forces: Vec<f64> = (0..40).map(|k| 100.0 * (k as f64 * 0.3).sin()).collect();
        let table = ForceTable {
            values: &forces,
            rows: 40,
            cols: 1,
        };
        let rec = a
            .simulate(&Simulation {
                forces: Some(table),
                duration_s: Some(0.4),
                ..run(Some(&road), None)
            })
            .unwrap();
        assert_eq!(rec.steps, 40);
        assert_eq!(rec.force_n, forces);
        let mut b = quarter();
        for (k, f) in forces.iter().enumerate() {
            b.step(&[*f], Some(&road), Some(40.0), 0.0).unwrap();
            assert_eq!(rec.time_s[k], b.plant().time_s());
            assert_eq!(&rec.y[2 * k..2 * k + 2], b.outputs());
            assert_eq!(&rec.state[4 * k..4 * k + 4], b.plant().state());
        }
        assert_eq!(a.outputs(), b.outputs());
        let names: Vec<&str> = rec.body.iter().map(|(n, _)| *n).collect();
        assert_eq!(names, ["heave_m", "heave_velocity_mps", "heave_accel_mps2"]);
        assert_eq!(rec.corner.len(), CORNER_QUANTITIES.len());
        assert!(rec.corner.iter().all(|(_, v)| v.len() == 40));
        let (name, stroke) = &rec.corner[0];
        assert_eq!(*name, "stroke_m");
        assert_eq!(stroke[39], b.quantity("stroke[0]").unwrap());
    }

    #[test]
    fn the_full_car_records_pitch_and_roll_and_four_corners() {
        let p = FullCarParams::hmmwv_modified();
        let plant = FullCar::new(&p, Default::default()).unwrap();
        let mut ol =
            OpenLoop::new(Box::new(plant), SensorModel::default(), p.wheelbase_m()).unwrap();
        let road = Road::Curb(vehicle_dyn::road::CurbRoad::report());
        let rec = ol.simulate(&run(Some(&road), Some(0.05))).unwrap();
        assert_eq!(rec.steps, 5);
        assert_eq!(rec.body.len(), 9);
        assert!(rec.corner.iter().all(|(_, v)| v.len() == 20));
        assert_eq!(ol.quantity("pitch").unwrap(), rec.body[3].1[4]);
    }

    #[test]
    fn arguments_are_checked_in_order() {
        let mut ol = quarter();
        let msg = |r: Result<Record, OpenLoopError>| r.unwrap_err().to_string();
        let nan = [0.0, f64::NAN];
        fn table(values: &[f64], rows: usize, cols: usize) -> ForceTable<'_> {
            ForceTable { values, rows, cols }
        }
        assert_eq!(
            msg(ol.simulate(&Simulation {
                forces: Some(table(&nan, 1, 2)),
                ..run(None, Some(-1.0))
            })),
            "duration_s must be finite, >= 0 and below 1e9 steps, got -1"
        );
        assert_eq!(
            msg(ol.simulate(&Simulation {
                forces: Some(table(&nan, 1, 2)),
                ..run(None, None)
            })),
            "forces has 2 columns, the plant has 1 corner(s)"
        );
        assert_eq!(
            msg(ol.simulate(&Simulation {
                forces: Some(table(&nan, 2, 1)),
                ..run(None, None)
            })),
            "forces[1, 0] is not finite"
        );
        assert_eq!(
            msg(ol.simulate(&Simulation {
                forces: Some(table(&[0.0; 3], 3, 1)),
                ..run(None, Some(0.02))
            })),
            "forces has 3 rows but duration_s gives 2 steps of 0.01 s"
        );
        assert_eq!(
            msg(ol.simulate(&run(None, None))),
            "give duration_s or forces"
        );
        assert_eq!(
            msg(ol.simulate(&run(None, Some(3e4)))),
            "3000000 steps are more than 2000000 in one call: split the run"
        );
        let flat = Road::Flat;
        assert_eq!(
            msg(ol.simulate(&Simulation {
                speed_kmh: -1.0,
                ..run(Some(&flat), Some(0.1))
            })),
            "speed_kmh must be finite and >= 0, got -1"
        );
        assert_eq!(
            ol.step(&[0.0, 0.0], None, None, 0.0)
                .unwrap_err()
                .to_string(),
            "force has 2 entries, the plant has 1 corner(s)"
        );
        assert_eq!(
            ol.step(&[0.0], Some(&flat), None, 0.0)
                .unwrap_err()
                .to_string(),
            "speed_kmh is needed to drive a road"
        );
        assert_eq!(
            ol.step(&[0.0], Some(&flat), Some(10.0), f64::NAN)
                .unwrap_err()
                .to_string(),
            "start_m must be finite, got NaN"
        );
        assert!(ol.step(&[0.0], None, None, f64::NAN).is_ok());
        assert_eq!(ol.plant().time_s(), 0.01);
    }

    #[test]
    fn state_and_quantities_by_name() {
        let mut ol = quarter();
        assert_eq!(
            ol.set_state(&[0.0; 3]).unwrap_err().to_string(),
            "state has 3 entries, the plant has 4 states"
        );
        assert_eq!(
            ol.set_state(&[0.0, f64::INFINITY, 0.0, 0.0])
                .unwrap_err()
                .to_string(),
            "state[1] is not finite"
        );
        ol.set_state(&[0.01, 0.0, 0.0, 0.0]).unwrap();
        assert_eq!(ol.quantity("heave").unwrap(), 0.01);
        assert!(ol.outputs()[1] != 0.0, "the outputs follow the state");
        assert!(matches!(
            ol.quantity("yaw"),
            Err(OpenLoopError::Quantity(_))
        ));
        assert_eq!(
            ol.quantity("pitch").unwrap_err().to_string(),
            "this plant does not provide \"pitch\""
        );
        ol.reset().unwrap();
        assert_eq!(ol.quantity("heave").unwrap(), 0.0);
        let wrong = SensorModel {
            channels: vec![vehicle_dyn::SensorChannel::new("p", Quantity::Pitch, 1.0)],
        };
        let plant = QuarterCar::new(&QuarterCarParams::default(), Default::default()).unwrap();
        let e = OpenLoop::new(Box::new(plant), wrong, 0.0).err().unwrap();
        assert!(e.to_string().starts_with("sensors: "), "{e}");
        assert!(
            e.to_string().ends_with("(this plant has 1 corner(s))"),
            "{e}"
        );
    }
}
