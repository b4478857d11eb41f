//! `Plant`, the base class of `QuarterCar` and `FullCar`: stepped and simulated open loop
//! by `sim::open_loop`, its records and linear model converted to numpy.
//!
//! Sampling convention of ``step`` and ``simulate``: step k holds the actuator forces
//! ``force[k]`` over [t_k, t_k + dt) (zero-order hold) and reports every quantity at the end
//! of the step, t_{k+1} = (k+1)·dt; accelerations there include the direct effect of the
//! held force.

use crate::convert::{self, fill, rows, rows_to_py};
use crate::errors::{Kind, error, vehicle_err};
use crate::road::PyRoad;
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::{PyComplex, PyDict, PyList};
use sim::open_loop::{ForceTable, OpenLoop, OpenLoopError, Simulation};

fn dmatrix_to_py<'py>(py: Python<'py>, m: &nalgebra::DMatrix<f64>) -> Bound<'py, PyArray2<f64>> {
    Array2::from_shape_fn((m.nrows(), m.ncols()), |(i, j)| m[(i, j)]).into_pyarray(py)
}

/// Base class of ``QuarterCar`` and ``FullCar``: a ride model stepped over one control
/// period with its actuator forces held. States are deviations from static equilibrium
/// (SI); a new or reset plant is at rest.
#[pyclass(module = "ridectl._ridectl", name = "Plant", subclass)]
pub(crate) struct PyPlant {
    run: OpenLoop,
    /// The parameter set in its TOML schema, for ``params``.
    params: serde_json::Value,
    /// The last force given to ``step``.
    force: Vec<f64>,
}

impl PyPlant {
    /// `run` with its parameter set (for ``params`` and the repr).
    pub(crate) fn new(run: OpenLoop, params: serde_json::Value) -> Self {
        let nc = run.plant().n_corners();
        Self {
            run,
            params,
            force: Vec::with_capacity(nc),
        }
    }

    /// The parameter set's name.
    pub(crate) fn name(&self) -> &str {
        self.params
            .get("name")
            .and_then(|v| v.as_str())
            .unwrap_or("")
    }

    /// Wheelbase, m (0 for a quarter car).
    pub(crate) fn wheelbase_m(&self) -> f64 {
        self.run.wheelbase_m()
    }
}

/// An open-loop error as a ``VehicleError``; the step limit says how to split a run.
pub(crate) fn open_loop_err(e: OpenLoopError) -> PyErr {
    match e {
        OpenLoopError::TooManySteps { .. } => error(
            Kind::Vehicle,
            format!("{e} (simulate(..., reset=False) continues from the last state)"),
        ),
        e => vehicle_err(e),
    }
}

#[pymethods]
impl PyPlant {
    /// Advances one control period with ``force`` (N, + up on the body; one per corner)
    /// held, on ``road`` driven at ``speed_kmh`` (front axle at ``start_m`` at t = 0; the
    /// road position follows the plant's time) or on a flat road when ``road`` is None.
    /// Returns the sensor outputs at the end of the step.
    #[pyo3(signature = (force, road=None, speed_kmh=None, *, start_m=0.0))]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        force: &Bound<'py, PyAny>,
        road: Option<PyRef<'py, PyRoad>>,
        speed_kmh: Option<f64>,
        start_m: f64,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        fill(force, "force", &mut self.force)?;
        let road = road.as_deref().map(PyRoad::profile);
        self.run
            .step(&self.force, road, speed_kmh, start_m)
            .map_err(open_loop_err)?;
        Ok(PyArray1::from_slice(py, self.run.outputs()))
    }

    /// Simulates from rest (``reset=True``) or from the current state.
    ///
    /// Args:
    ///     road: a Road (None: flat). speed_kmh: constant speed (km/h).
    ///     duration_s: simulated time; the number of steps is round(duration_s / dt).
    ///     forces: actuator forces per step, shape (N, corners) ((N,) for a quarter car);
    ///         None: passive (zero actuator force). Give duration_s or forces (or both,
    ///         agreeing).
    ///     reset: start from static equilibrium at t = 0. start_m: front-axle position at
    ///         t = 0 (m).
    ///
    /// Returns:
    ///     dict of numpy arrays, one row per step (values at the end of the step):
    ///     time_s (N,), y (N, m) sensor outputs with sensor_names, force_n, stroke_m,
    ///     stroke_velocity_mps, wheel_heave_m, wheel_accel_mps2, tire_force_n,
    ///     wheel_load_n, suspension_force_n, road_height_m (N, corners), heave_m,
    ///     heave_velocity_mps, heave_accel_mps2 (and for the full car pitch_rad,
    ///     pitch_rate_radps, pitch_accel_radps2, roll_rad, roll_rate_radps,
    ///     roll_accel_radps2) (N,), state (N, n_states).
    ///
    /// Raises VehicleError for bad arguments or a diverged state (naming the step).
    #[pyo3(signature = (road=None, speed_kmh=40.0, duration_s=None, forces=None, *, reset=true, start_m=0.0))]
    #[allow(clippy::too_many_arguments)]
    fn simulate<'py>(
        &mut self,
        py: Python<'py>,
        road: Option<PyRef<'py, PyRoad>>,
        speed_kmh: f64,
        duration_s: Option<f64>,
        forces: Option<&Bound<'py, PyAny>>,
        reset: bool,
        start_m: f64,
    ) -> PyResult<Bound<'py, PyDict>> {
        // The duration is checked before the forces are converted (the order of the messages).
        self.run.duration_steps(duration_s).map_err(open_loop_err)?;
        let forces = forces
            .map(|f| rows(f, "forces", Kind::Vehicle))
            .transpose()?;
        let spec = Simulation {
            road: road.as_deref().map(PyRoad::profile),
            speed_kmh,
            start_m,
            duration_s,
            forces: forces.as_ref().map(|(v, n, w)| ForceTable {
                values: v,
                rows: *n,
                cols: *w,
            }),
            reset,
        };
        let run = &mut self.run;
        let rec = py.detach(|| run.simulate(&spec)).map_err(open_loop_err)?;
        let nc = self.run.plant().n_corners();
        let nx = self.run.plant().state().len();
        let d = PyDict::new(py);
        d.set_item("time_s", PyArray1::from_vec(py, rec.time_s))?;
        d.set_item(
            "y",
            rows_to_py(py, rec.y, rec.steps, self.run.sensors().len()),
        )?;
        d.set_item("sensor_names", PyList::new(py, self.sensor_names())?)?;
        d.set_item("force_n", rows_to_py(py, rec.force_n, rec.steps, nc))?;
        for (name, v) in rec.corner {
            d.set_item(name, rows_to_py(py, v, rec.steps, nc))?;
        }
        for (name, v) in rec.body {
            d.set_item(name, PyArray1::from_vec(py, v))?;
        }
        d.set_item("state", rows_to_py(py, rec.state, rec.steps, nx))?;
        Ok(d)
    }

    /// Back to static equilibrium at t = 0.
    fn reset(&mut self) -> PyResult<()> {
        self.run.reset().map_err(open_loop_err)
    }

    /// The vehicle state (deviations from static equilibrium, SI); see the class doc for
    /// the layout. Assign to set an initial condition.
    #[getter]
    fn get_state<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.run.plant().state())
    }
    #[setter]
    fn set_state(&mut self, x: &Bound<'_, PyAny>) -> PyResult<()> {
        let mut buf = Vec::new();
        fill(x, "state", &mut buf)?;
        self.run.set_state(&buf).map_err(open_loop_err)
    }
    /// Time at the end of the last step, s.
    #[getter]
    fn time_s(&self) -> f64 {
        self.run.plant().time_s()
    }
    /// Control period dt, s.
    #[getter]
    fn control_period_s(&self) -> f64 {
        self.run.plant().integrator().control_period_s()
    }
    /// RK4 substeps per control period.
    #[getter]
    fn substeps(&self) -> usize {
        self.run.plant().integrator().substeps()
    }
    /// Number of corners (actuators): 1 or 4.
    #[getter]
    fn n_corners(&self) -> usize {
        self.run.plant().n_corners()
    }
    /// Number of vehicle states.
    #[getter]
    fn n_states(&self) -> usize {
        self.run.plant().state().len()
    }
    /// Names of the sensor channels (the columns of ``y`` and of ``outputs()``).
    #[getter]
    pub(crate) fn sensor_names(&self) -> Vec<String> {
        self.run
            .sensors()
            .channels
            .iter()
            .map(|c| c.name.clone())
            .collect()
    }
    /// The parameter set as a dict (the TOML schema of the presets).
    #[getter]
    fn params<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        convert::to_python(py, &self.params)
    }
    /// Static tire loads per corner, N.
    #[getter]
    fn static_wheel_loads_n(&self) -> Vec<f64> {
        let plant = self.run.plant();
        (0..plant.n_corners())
            .map(|c| plant.static_wheel_load_n(c).unwrap_or(f64::NAN))
            .collect()
    }
    /// The sensor outputs now, shape (m,).
    fn outputs<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.run.outputs())
    }
    /// One quantity at the end of the last step, SI, by name ("heave_accel", "pitch",
    /// "stroke[2]", "tire_force[0]", …).
    fn quantity(&self, name: &str) -> PyResult<f64> {
        self.run.quantity(name).map_err(open_loop_err)
    }

    /// The linear model about static equilibrium (no lift-off, no bump stops, mean
    /// damping) with the plant's sensors as outputs: dict with a, b, c, d (numpy), the
    /// input_names (forces, road heights, road vertical velocities per corner),
    /// output_names, and modes (list of dicts: eigenvalue, natural_frequency_hz,
    /// damped_frequency_hz, damping_ratio; Im λ ≥ 0, sorted by frequency).
    fn linearize<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let lin = self
            .run
            .plant()
            .linearize(self.run.sensors())
            .map_err(vehicle_err)?;
        let d = PyDict::new(py);
        d.set_item("a", dmatrix_to_py(py, &lin.a))?;
        d.set_item("b", dmatrix_to_py(py, &lin.b))?;
        d.set_item("c", dmatrix_to_py(py, &lin.c))?;
        d.set_item("d", dmatrix_to_py(py, &lin.d))?;
        d.set_item("input_names", lin.input_names())?;
        d.set_item("output_names", self.sensor_names())?;
        let modes = PyList::empty(py);
        for mode in lin.modes() {
            let md = PyDict::new(py);
            md.set_item(
                "eigenvalue",
                PyComplex::from_doubles(py, mode.eigenvalue.re, mode.eigenvalue.im),
            )?;
            md.set_item("natural_frequency_hz", mode.natural_frequency_hz)?;
            md.set_item("damped_frequency_hz", mode.damped_frequency_hz)?;
            md.set_item("damping_ratio", mode.damping_ratio)?;
            modes.append(md)?;
        }
        d.set_item("modes", modes)?;
        d.set_item("n_corners", lin.n_corners)?;
        Ok(d)
    }
}
