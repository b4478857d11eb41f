//! `Plant` (base), `QuarterCar`, `FullCar`, `Road` and `presets` over `vehicle-dyn`.
//!
//! Sampling convention of ``step`` and ``simulate``: step k holds the actuator forces
//! ``force[k]`` over [t_k, t_k + dt) (zero-order hold) and reports every quantity at the end
//! of the step, t_{k+1} = (k+1)·dt; accelerations there include the direct effect of the
//! held force.

use crate::convert::{self, fill, py_names, rows, rows_to_py};
use crate::errors::{Kind, error, road_err, vehicle_err};
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::{PyComplex, PyDict, PyList, PyTuple};
use sim::roads::Road;
use std::path::PathBuf;
use std::sync::Arc;
use vehicle_dyn::road::{
    CurbRoad, FlatRoad, Iso8608Params, RoadClass, RoadProfile, SineRoad, TabulatedRoad, Track,
    WheelInputs, WheelRoad, perryman3_surrogate,
};
use vehicle_dyn::{
    FullCar, FullCarParams, Integrator, Plant, Quantity, QuarterCar, QuarterCarParams,
    SensorChannel, SensorModel,
};

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyPlant>()?;
    m.add_class::<PyQuarterCar>()?;
    m.add_class::<PyFullCar>()?;
    m.add_class::<PyRoad>()?;
    m.add_function(wrap_pyfunction!(presets, m)?)?;
    Ok(())
}

/// Most steps one `simulate` call records (every step keeps a few dozen values): a guard
/// against out-of-memory aborts; longer runs continue with `reset=False`.
const MAX_SIM_STEPS: usize = 2_000_000;

fn verr(message: String) -> PyErr {
    error(Kind::Vehicle, message)
}

fn rerr(message: String) -> PyErr {
    error(Kind::Road, message)
}

/// The names of every preset: a dict with lists under "quarter_car", "full_car" and
/// "mr_damper" (the first of each list is the default).
#[pyfunction]
fn presets<'py>(py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item(
        "quarter_car",
        PyList::new(py, py_names(&QuarterCarParams::PRESETS))?,
    )?;
    d.set_item(
        "full_car",
        PyList::new(py, py_names(&FullCarParams::PRESETS))?,
    )?;
    d.set_item(
        "mr_damper",
        PyList::new(py, py_names(&mr_damper::presets::NAMES))?,
    )?;
    Ok(d)
}

/// The error for a preset name that `kind` (e.g. "quarter-car") does not have.
fn unknown_preset(kind: &str, preset: &str, known: &[&str]) -> PyErr {
    verr(format!(
        "unknown {kind} preset {preset:?} (known: {})",
        py_names(known).join(", ")
    ))
}

// ---------------------------------------------------------------------------------------
// Roads
// ---------------------------------------------------------------------------------------

fn track_of(s: &str) -> PyResult<Track> {
    Track::from_name(&convert::option(s)).map_err(road_err)
}

/// A road profile: height over distance on two tracks (left and right wheel paths), in m.
///
/// Build one with ``Road.sine()``, ``Road.curb()``, ``Road.iso8608()``,
/// ``Road.perryman3_surrogate()``, ``Road.load(path)`` (CSV ``distance_m,left_m[,right_m]``),
/// ``Road.from_arrays()`` or ``Road.flat()``.
#[pyclass(module = "ridectl._ridectl", name = "Road", frozen)]
pub(crate) struct PyRoad {
    profile: Road,
    description: String,
}

#[pymethods]
impl PyRoad {
    /// A flat road (zero height everywhere).
    #[staticmethod]
    fn flat() -> Self {
        Self {
            profile: Road::Flat,
            description: "flat".into(),
        }
    }

    /// The report's sine road by default: z = amplitude·sin(2π(x − lead_in)/wavelength)
    /// after a flat lead-in, the same on both tracks.
    #[staticmethod]
    #[pyo3(signature = (amplitude_m=0.10, wavelength_m=10.0, lead_in_m=30.0))]
    fn sine(amplitude_m: f64, wavelength_m: f64, lead_in_m: f64) -> PyResult<Self> {
        let sine = SineRoad::new(amplitude_m, wavelength_m, lead_in_m).map_err(road_err)?;
        Ok(Self {
            profile: Road::Sine(sine),
            description: format!(
                "sine(amplitude_m={amplitude_m}, wavelength_m={wavelength_m}, lead_in_m={lead_in_m})"
            ),
        })
    }

    /// The report's curb by default: height_m from start_m to end_m, true steps unless
    /// envelope_length_m (a tire-envelope moving average, ≈ 0.25 m) is given.
    #[staticmethod]
    #[pyo3(signature = (height_m=0.10, start_m=30.0, end_m=40.0, envelope_length_m=None))]
    fn curb(
        height_m: f64,
        start_m: f64,
        end_m: f64,
        envelope_length_m: Option<f64>,
    ) -> PyResult<Self> {
        let curb = CurbRoad::new(height_m, start_m, end_m, envelope_length_m).map_err(road_err)?;
        Ok(Self {
            profile: Road::Curb(curb),
            description: format!("curb(height_m={height_m}, start_m={start_m}, end_m={end_m})"),
        })
    }

    /// A seeded two-track ISO 8608 random road of class "A" … "H" (w = 2, band
    /// 0.011–2.83 cycle/m, 0.05 m spacing, track 1.82 m unless overridden), deterministic
    /// for a seed.
    #[staticmethod]
    #[pyo3(signature = (
        cls="C", length_m=250.0, seed=0, *, dx_m=None, n_min_cycles_per_m=None,
        n_max_cycles_per_m=None, track_width_m=None, fade_in_m=None, waviness=None
    ))]
    #[allow(clippy::too_many_arguments)]
    fn iso8608(
        py: Python<'_>,
        cls: &str,
        length_m: f64,
        seed: u64,
        dx_m: Option<f64>,
        n_min_cycles_per_m: Option<f64>,
        n_max_cycles_per_m: Option<f64>,
        track_width_m: Option<f64>,
        fade_in_m: Option<f64>,
        waviness: Option<f64>,
    ) -> PyResult<Self> {
        let class = RoadClass::from_letter(cls).ok_or_else(|| {
            rerr(format!(
                "cls must be an ISO 8608 class \"A\" … \"H\", got {:?}",
                cls.trim()
            ))
        })?;
        let mut p = Iso8608Params::class(class, length_m, seed);
        p.dx_m = dx_m.unwrap_or(p.dx_m);
        p.n_min_cycles_per_m = n_min_cycles_per_m.unwrap_or(p.n_min_cycles_per_m);
        p.n_max_cycles_per_m = n_max_cycles_per_m.unwrap_or(p.n_max_cycles_per_m);
        p.track_width_m = track_width_m.unwrap_or(p.track_width_m);
        p.fade_in_m = fade_in_m.unwrap_or(p.fade_in_m);
        p.waviness = waviness.unwrap_or(p.waviness);
        let road = py.detach(|| p.generate()).map_err(road_err)?;
        Ok(Self {
            profile: Road::Table(Arc::new(road)),
            description: format!(
                "iso8608(cls={:?}, length_m={length_m}, seed={seed})",
                cls.trim().to_uppercase()
            ),
        })
    }

    /// The Perryman 3 **surrogate** (Perryman 3 has no public profile): a seeded ISO 8608
    /// two-track road, w = 2, RMS ≈ 28 mm, 250 m; seed 3 is the shipped
    /// roads/perryman3_surrogate.csv.
    #[staticmethod]
    #[pyo3(signature = (seed=3))]
    fn perryman3_surrogate(py: Python<'_>, seed: u64) -> Self {
        let road = py.detach(|| perryman3_surrogate(seed));
        Self {
            profile: Road::Table(Arc::new(road)),
            description: format!("perryman3_surrogate(seed={seed})"),
        }
    }

    /// Reads a CSV road ``distance_m,left_m[,right_m]`` (strictly increasing distance,
    /// linear interpolation, end heights held outside). Errors name the file and line.
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<Self> {
        let road = TabulatedRoad::from_csv_path(&path).map_err(road_err)?;
        Ok(Self {
            profile: Road::Table(Arc::new(road)),
            description: format!("load({:?})", path.display().to_string()),
        })
    }

    /// A tabulated road from arrays: distances (m, strictly increasing, ≥ 2 points) and
    /// heights (m); right_m=None uses the left heights for both tracks.
    #[staticmethod]
    #[pyo3(signature = (distance_m, left_m, right_m=None))]
    fn from_arrays(
        distance_m: &Bound<'_, PyAny>,
        left_m: &Bound<'_, PyAny>,
        right_m: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let x = convert::values(distance_m, "distance_m")?;
        let l = convert::values(left_m, "left_m")?;
        let r = match right_m {
            Some(r) => convert::values(r, "right_m")?,
            None => l.clone(),
        };
        let road = TabulatedRoad::new(x, l, r).map_err(road_err)?;
        Ok(Self {
            profile: Road::Table(Arc::new(road)),
            description: "from_arrays(...)".into(),
        })
    }

    /// Road heights (m) at distances ``x_m`` (any shape) on ``track`` ("left"/"right").
    #[pyo3(signature = (x_m, track="left"))]
    fn heights<'py>(
        &self,
        py: Python<'py>,
        x_m: &Bound<'py, PyAny>,
        track: &str,
    ) -> PyResult<Bound<'py, PyAny>> {
        let t = track_of(track)?;
        let (x, shape) = convert::flat(x_m, "x_m")?;
        let z: Vec<f64> = x.iter().map(|&x| self.profile.height_m(t, x)).collect();
        convert::shaped(py, z, &shape)
    }

    /// Road slopes dz/dx at distances ``x_m`` on ``track`` (0 at a true step).
    #[pyo3(signature = (x_m, track="left"))]
    fn slopes<'py>(
        &self,
        py: Python<'py>,
        x_m: &Bound<'py, PyAny>,
        track: &str,
    ) -> PyResult<Bound<'py, PyAny>> {
        let t = track_of(track)?;
        let (x, shape) = convert::flat(x_m, "x_m")?;
        let z: Vec<f64> = x.iter().map(|&x| self.profile.slope(t, x)).collect();
        convert::shaped(py, z, &shape)
    }

    /// Whether the road is tabulated (loaded, generated or from arrays).
    #[getter]
    fn tabulated(&self) -> bool {
        matches!(self.profile, Road::Table(_))
    }

    /// The table of a tabulated road: (distance_m, left_m, right_m) arrays, else None.
    fn table<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyTuple>> {
        let Road::Table(r) = &self.profile else {
            return None;
        };
        PyTuple::new(
            py,
            [
                PyArray1::from_slice(py, r.distances_m()),
                PyArray1::from_slice(py, r.heights_m(Track::Left)),
                PyArray1::from_slice(py, r.heights_m(Track::Right)),
            ],
        )
        .ok()
    }

    /// Writes the road as CSV ``distance_m,left_m,right_m``. A tabulated road writes its
    /// own points; an analytic one (sine, curb, flat) is sampled every ``dx_m`` from 0 to
    /// ``length_m``, which it then needs.
    #[pyo3(signature = (path, *, length_m=None, dx_m=0.05))]
    fn to_csv(&self, path: PathBuf, length_m: Option<f64>, dx_m: f64) -> PyResult<()> {
        let text = match &self.profile {
            Road::Table(r) => r.to_csv_string(),
            other => {
                let Some(length) = length_m else {
                    return Err(rerr(
                        "length_m is needed to tabulate an analytic road (sine, curb, flat)".into(),
                    ));
                };
                TabulatedRoad::sampled(other, length, dx_m)
                    .map_err(road_err)?
                    .to_csv_string()
            }
        };
        std::fs::write(&path, text)?;
        Ok(())
    }

    fn __repr__(&self) -> String {
        format!("Road.{}", self.description)
    }
}

// ---------------------------------------------------------------------------------------
// Plants
// ---------------------------------------------------------------------------------------

/// Sensors: None (the plant's default), "si" (default channels unscaled), or a list of
/// quantity names, (name, quantity) or (name, quantity, scale) tuples.
fn sensors_of(obj: Option<&Bound<'_, PyAny>>, default: SensorModel) -> PyResult<SensorModel> {
    let Some(obj) = obj else {
        return Ok(default);
    };
    if let Ok(s) = obj.extract::<String>() {
        return match convert::option(&s).as_str() {
            "default" => Ok(default),
            "si" => Ok(default.si()),
            other => Err(verr(format!(
                "sensors must be None, \"default\", \"si\" or a list of channels, got {other:?}"
            ))),
        };
    }
    let mut channels = Vec::new();
    for (k, item) in obj.try_iter()?.enumerate() {
        let item = item?;
        let (name, quantity, scale) = if let Ok(q) = item.extract::<String>() {
            (q.clone(), q, 1.0)
        } else if let Ok((n, q)) = item.extract::<(String, String)>() {
            (n, q, 1.0)
        } else if let Ok((n, q, s)) = item.extract::<(String, String, f64)>() {
            (n, q, s)
        } else {
            return Err(verr(format!(
                "sensors[{k}] must be a quantity name or a (name, quantity[, scale]) tuple"
            )));
        };
        channels.push(SensorChannel::from_spec(k, &name, &quantity, scale).map_err(vehicle_err)?);
    }
    SensorModel::from_channels(channels).map_err(vehicle_err)
}

/// Merges `overrides` into the JSON form of a parameter set (recursively for tables);
/// unknown keys are errors.
fn merge(base: &mut serde_json::Value, over: &serde_json::Value, path: &str) -> PyResult<()> {
    let (Some(b), Some(o)) = (base.as_object_mut(), over.as_object()) else {
        *base = over.clone();
        return Ok(());
    };
    for (k, v) in o {
        let here = if path.is_empty() {
            k.clone()
        } else {
            format!("{path}.{k}")
        };
        match b.get_mut(k) {
            None => {
                let known: Vec<&String> = b.keys().collect();
                return Err(verr(format!(
                    "unknown vehicle parameter {here:?} (known here: {known:?})"
                )));
            }
            Some(slot) if slot.is_object() && v.is_object() => merge(slot, v, &here)?,
            Some(slot) => *slot = v.clone(),
        }
    }
    Ok(())
}

fn params_with<T: serde::Serialize + serde::de::DeserializeOwned>(
    base: T,
    overrides: Option<&Bound<'_, PyDict>>,
) -> PyResult<T> {
    let Some(o) = overrides.filter(|o| !o.is_empty()) else {
        return Ok(base);
    };
    let mut v = serde_json::to_value(&base).map_err(|e| verr(e.to_string()))?;
    merge(&mut v, &convert::from_python(o.as_any(), "overrides")?, "")?;
    serde_json::from_value(v).map_err(|e| verr(format!("invalid vehicle parameters: {e}")))
}

/// State shared by both plants.
pub(crate) struct Core {
    plant: Box<dyn Plant + Send + Sync>,
    sensors: SensorModel,
    wheelbase_m: f64,
    params: serde_json::Value,
    ybuf: Vec<f64>,
    fbuf: Vec<f64>,
}

enum RoadRef<'a> {
    Flat(FlatRoad),
    Drive(WheelInputs<&'a Road>),
}

impl WheelRoad for RoadRef<'_> {
    fn sample(&self, t_s: f64, height_m: &mut [f64], velocity_mps: &mut [f64]) {
        match self {
            RoadRef::Flat(r) => r.sample(t_s, height_m, velocity_mps),
            RoadRef::Drive(r) => r.sample(t_s, height_m, velocity_mps),
        }
    }
}

fn road_input<'a>(
    road: Option<&'a PyRoad>,
    speed_kmh: Option<f64>,
    start_m: f64,
    wheelbase_m: f64,
) -> PyResult<RoadRef<'a>> {
    let Some(road) = road else {
        return Ok(RoadRef::Flat(FlatRoad));
    };
    let Some(v) = speed_kmh else {
        return Err(verr("speed_kmh is needed to drive a road".into()));
    };
    if !(v.is_finite() && v >= 0.0) {
        return Err(verr(format!("speed_kmh must be finite and >= 0, got {v}")));
    }
    if !start_m.is_finite() {
        return Err(verr(format!("start_m must be finite, got {start_m}")));
    }
    Ok(RoadRef::Drive(
        WheelInputs::new(&road.profile, v / 3.6, wheelbase_m).starting_at(start_m),
    ))
}

fn quantity_names(full: bool) -> Vec<(&'static str, Quantity)> {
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

type CornerQuantity = fn(usize) -> Quantity;
const CORNER_QUANTITIES: [(&str, CornerQuantity); 8] = [
    ("stroke_m", Quantity::Stroke),
    ("stroke_velocity_mps", Quantity::StrokeVelocity),
    ("wheel_heave_m", Quantity::WheelHeave),
    ("wheel_accel_mps2", Quantity::WheelAccel),
    ("tire_force_n", Quantity::TireForce),
    ("wheel_load_n", Quantity::WheelLoad),
    ("suspension_force_n", Quantity::SuspensionForce),
    ("road_height_m", Quantity::RoadHeight),
];

struct Record {
    n: usize,
    time: Vec<f64>,
    y: Vec<f64>,
    force: Vec<f64>,
    state: Vec<f64>,
    body: Vec<Vec<f64>>,
    corner: Vec<Vec<f64>>,
}

impl Core {
    fn new(
        plant: Box<dyn Plant + Send + Sync>,
        sensors: SensorModel,
        wheelbase_m: f64,
        params: serde_json::Value,
    ) -> PyResult<Self> {
        let mut y = vec![0.0; sensors.len()];
        sensors.measure(plant.as_ref(), &mut y).map_err(|e| {
            verr(format!(
                "sensors: {e} (this plant has {} corner(s))",
                plant.n_corners()
            ))
        })?;
        let nc = plant.n_corners();
        Ok(Self {
            plant,
            sensors,
            wheelbase_m,
            params,
            ybuf: y,
            fbuf: Vec::with_capacity(nc),
        })
    }

    fn full(&self) -> bool {
        self.plant.n_corners() == 4
    }

    fn measure(&mut self) -> PyResult<()> {
        self.sensors
            .measure(self.plant.as_ref(), &mut self.ybuf)
            .map_err(vehicle_err)
    }

    fn simulate(
        &mut self,
        road: &RoadRef<'_>,
        n: usize,
        forces: Option<&[f64]>,
    ) -> Result<Record, String> {
        let nc = self.plant.n_corners();
        let nx = self.plant.state().len();
        let m = self.sensors.len();
        let body_q = quantity_names(self.full());
        let mut rec = Record {
            n: 0,
            time: Vec::with_capacity(n),
            y: Vec::with_capacity(n * m),
            force: Vec::with_capacity(n * nc),
            state: Vec::with_capacity(n * nx),
            body: vec![Vec::with_capacity(n); body_q.len()],
            corner: vec![Vec::with_capacity(n * nc); CORNER_QUANTITIES.len()],
        };
        let zero = vec![0.0; nc];
        let mut y = vec![0.0; m];
        for k in 0..n {
            let f = forces.map_or(zero.as_slice(), |f| &f[k * nc..(k + 1) * nc]);
            self.plant
                .step(road, f, &mut [])
                .map_err(|e| format!("step {k}: {e}"))?;
            self.sensors
                .measure(self.plant.as_ref(), &mut y)
                .map_err(|e| e.to_string())?;
            rec.time.push(self.plant.time_s());
            rec.y.extend_from_slice(&y);
            rec.force.extend_from_slice(f);
            rec.state.extend_from_slice(self.plant.state());
            for (j, (_, q)) in body_q.iter().enumerate() {
                rec.body[j].push(self.plant.quantity(*q).unwrap_or(f64::NAN));
            }
            for (j, (_, q)) in CORNER_QUANTITIES.iter().enumerate() {
                for c in 0..nc {
                    rec.corner[j].push(self.plant.quantity(q(c)).unwrap_or(f64::NAN));
                }
            }
            rec.n += 1;
        }
        Ok(rec)
    }
}

fn dmatrix_to_py<'py>(py: Python<'py>, m: &nalgebra::DMatrix<f64>) -> Bound<'py, PyArray2<f64>> {
    Array2::from_shape_fn((m.nrows(), m.ncols()), |(i, j)| m[(i, j)]).into_pyarray(py)
}

fn integrator_of(control_period_s: f64, substeps: usize) -> PyResult<Integrator> {
    Integrator::new(control_period_s, substeps).map_err(vehicle_err)
}

/// Base class of ``QuarterCar`` and ``FullCar``: a ride model stepped over one control
/// period with its actuator forces held. States are deviations from static equilibrium
/// (SI); a new or reset plant is at rest.
#[pyclass(module = "ridectl._ridectl", name = "Plant", subclass)]
pub(crate) struct PyPlant {
    core: Core,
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
        let core = &mut self.core;
        fill(force, "force", &mut core.fbuf)?;
        let nc = core.plant.n_corners();
        if core.fbuf.len() != nc {
            return Err(verr(format!(
                "force has {} entries, the plant has {nc} corner(s)",
                core.fbuf.len()
            )));
        }
        let r = road_input(road.as_deref(), speed_kmh, start_m, core.wheelbase_m)?;
        core.plant
            .step(&r, &core.fbuf, &mut [])
            .map_err(vehicle_err)?;
        core.measure()?;
        Ok(PyArray1::from_slice(py, &core.ybuf))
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
        let nc = self.core.plant.n_corners();
        let dt = self.core.plant.integrator().control_period_s();
        let from_duration = match duration_s {
            None => None,
            Some(t) if t.is_finite() && t >= 0.0 && t / dt < 1e9 => Some((t / dt).round() as usize),
            Some(t) => {
                return Err(verr(format!(
                    "duration_s must be finite, >= 0 and below 1e9 steps, got {t}"
                )));
            }
        };
        let forces = match forces {
            None => None,
            Some(f) => {
                let (v, n, w) = rows(f, "forces", Kind::Vehicle)?;
                if w != nc {
                    return Err(verr(format!(
                        "forces has {w} columns, the plant has {nc} corner(s)"
                    )));
                }
                if let Some((k, _)) = v.iter().enumerate().find(|(_, x)| !x.is_finite()) {
                    return Err(verr(format!(
                        "forces[{}, {}] is not finite",
                        k / nc,
                        k % nc
                    )));
                }
                Some((v, n))
            }
        };
        let n = match (&forces, from_duration) {
            (Some((_, n)), Some(d)) if *n != d => {
                return Err(verr(format!(
                    "forces has {n} rows but duration_s gives {d} steps of {dt} s"
                )));
            }
            (Some((_, n)), _) => *n,
            (None, Some(d)) => d,
            (None, None) => return Err(verr("give duration_s or forces".into())),
        };
        if n > MAX_SIM_STEPS {
            return Err(verr(format!(
                "{n} steps are more than {MAX_SIM_STEPS} in one call: split the run \
                 (simulate(..., reset=False) continues from the last state)"
            )));
        }
        let r = road_input(
            road.as_deref(),
            Some(speed_kmh),
            start_m,
            self.core.wheelbase_m,
        )?;
        if reset {
            self.core.plant.reset();
        }
        let core = &mut self.core;
        let f = forces.as_ref().map(|(v, _)| v.as_slice());
        let rec = py.detach(|| core.simulate(&r, n, f)).map_err(verr)?;
        let full = core.full();
        let m = core.sensors.len();
        let nx = core.plant.state().len();
        core.measure()?;
        let d = PyDict::new(py);
        d.set_item("time_s", PyArray1::from_vec(py, rec.time))?;
        d.set_item("y", rows_to_py(py, rec.y, rec.n, m))?;
        let names: Vec<&str> = core
            .sensors
            .channels
            .iter()
            .map(|c| c.name.as_str())
            .collect();
        d.set_item("sensor_names", PyList::new(py, names)?)?;
        d.set_item("force_n", rows_to_py(py, rec.force, rec.n, nc))?;
        for ((name, _), v) in CORNER_QUANTITIES.iter().zip(rec.corner) {
            d.set_item(*name, rows_to_py(py, v, rec.n, nc))?;
        }
        for ((name, _), v) in quantity_names(full).iter().zip(rec.body) {
            d.set_item(*name, PyArray1::from_vec(py, v))?;
        }
        d.set_item("state", rows_to_py(py, rec.state, rec.n, nx))?;
        Ok(d)
    }

    /// Back to static equilibrium at t = 0.
    fn reset(&mut self) -> PyResult<()> {
        self.core.plant.reset();
        self.core.measure()
    }

    /// The vehicle state (deviations from static equilibrium, SI); see the class doc for
    /// the layout. Assign to set an initial condition.
    #[getter]
    fn get_state<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.core.plant.state())
    }
    #[setter]
    fn set_state(&mut self, x: &Bound<'_, PyAny>) -> PyResult<()> {
        let mut buf = Vec::new();
        fill(x, "state", &mut buf)?;
        let n = self.core.plant.state().len();
        if buf.len() != n {
            return Err(verr(format!(
                "state has {} entries, the plant has {n} states",
                buf.len()
            )));
        }
        if let Some(k) = buf.iter().position(|v| !v.is_finite()) {
            return Err(verr(format!("state[{k}] is not finite")));
        }
        self.core.plant.set_state(&buf).map_err(vehicle_err)?;
        self.core.measure()
    }
    /// Time at the end of the last step, s.
    #[getter]
    fn time_s(&self) -> f64 {
        self.core.plant.time_s()
    }
    /// Control period dt, s.
    #[getter]
    fn control_period_s(&self) -> f64 {
        self.core.plant.integrator().control_period_s()
    }
    /// RK4 substeps per control period.
    #[getter]
    fn substeps(&self) -> usize {
        self.core.plant.integrator().substeps()
    }
    /// Number of corners (actuators): 1 or 4.
    #[getter]
    fn n_corners(&self) -> usize {
        self.core.plant.n_corners()
    }
    /// Number of vehicle states.
    #[getter]
    fn n_states(&self) -> usize {
        self.core.plant.state().len()
    }
    /// Names of the sensor channels (the columns of ``y`` and of ``outputs()``).
    #[getter]
    fn sensor_names(&self) -> Vec<String> {
        self.core
            .sensors
            .channels
            .iter()
            .map(|c| c.name.clone())
            .collect()
    }
    /// The parameter set as a dict (the TOML schema of the presets).
    #[getter]
    fn params<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        convert::to_python(py, &self.core.params)
    }
    /// Static tire loads per corner, N.
    #[getter]
    fn static_wheel_loads_n(&self) -> Vec<f64> {
        (0..self.core.plant.n_corners())
            .map(|c| self.core.plant.static_wheel_load_n(c).unwrap_or(f64::NAN))
            .collect()
    }
    /// The sensor outputs now, shape (m,).
    fn outputs<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.core.ybuf)
    }
    /// One quantity at the end of the last step, SI, by name ("heave_accel", "pitch",
    /// "stroke[2]", "tire_force[0]", …).
    fn quantity(&self, name: &str) -> PyResult<f64> {
        let q: Quantity = name.parse().map_err(vehicle_err)?;
        self.core
            .plant
            .quantity(q)
            .ok_or_else(|| verr(format!("this plant does not provide {name:?}")))
    }

    /// The linear model about static equilibrium (no lift-off, no bump stops, mean
    /// damping) with the plant's sensors as outputs: dict with a, b, c, d (numpy), the
    /// input_names (forces, road heights, road vertical velocities per corner),
    /// output_names, and modes (list of dicts: eigenvalue, natural_frequency_hz,
    /// damped_frequency_hz, damping_ratio; Im λ ≥ 0, sorted by frequency).
    fn linearize<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let lin = self
            .core
            .plant
            .linearize(&self.core.sensors)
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

/// The 2-DOF quarter car: sprung mass on a suspension (spring with travel limits and bump
/// stops, passive damper, actuator in parallel) over an unsprung mass on a tire that lifts
/// off. State ``[z_s, z_u, ż_s, ż_u]``; it runs on the left (front-left) track of a road.
///
/// Args:
///     preset: "hmmwv_modified_front" (default), "hmmwv_modified_rear", "astr_rig",
///         "mathworks".
///     toml: path of a TOML parameter file to use instead of the preset.
///     control_period_s, substeps: integration (default 0.01 s, 10 RK4 substeps).
///     sensors: None (body_accel_mps2 and susp_travel_m), "si", or a list of channels
///         (quantity names, or (name, quantity[, scale]) tuples).
///     **overrides: parameter values replacing the preset's (nested tables as dicts,
///         e.g. ``sprung_mass_kg=1000.0, suspension={"motion_ratio": 0.5}``).
#[pyclass(module = "ridectl._ridectl", name = "QuarterCar", extends = PyPlant)]
pub(crate) struct PyQuarterCar;

#[pymethods]
impl PyQuarterCar {
    #[new]
    #[pyo3(signature = (preset="hmmwv_modified_front", *, toml=None, control_period_s=0.01, substeps=10, sensors=None, **overrides))]
    fn new(
        preset: &str,
        toml: Option<PathBuf>,
        control_period_s: f64,
        substeps: usize,
        sensors: Option<&Bound<'_, PyAny>>,
        overrides: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<PyClassInitializer<Self>> {
        let base = match toml {
            Some(path) => QuarterCarParams::from_toml_file(&path).map_err(vehicle_err)?,
            None => QuarterCarParams::preset(&preset.replace('_', "-"))
                .ok_or_else(|| unknown_preset("quarter-car", preset, &QuarterCarParams::PRESETS))?,
        };
        let params = params_with(base, overrides)?;
        let plant = QuarterCar::new(&params, integrator_of(control_period_s, substeps)?)
            .map_err(vehicle_err)?;
        let sensors = sensors_of(sensors, SensorModel::quarter_car())?;
        let json = serde_json::to_value(&params).map_err(|e| verr(e.to_string()))?;
        let core = Core::new(Box::new(plant), sensors, 0.0, json)?;
        Ok(PyClassInitializer::from(PyPlant { core }).add_subclass(Self))
    }

    fn __repr__(slf: PyRef<'_, Self>) -> String {
        let base = slf.as_super();
        format!(
            "QuarterCar({:?}, sensors={:?})",
            base.core
                .params
                .get("name")
                .and_then(|v| v.as_str())
                .unwrap_or(""),
            base.sensor_names()
        )
    }
}

/// The 7-DOF full vehicle (heave, pitch + nose down, roll + left up, four wheel hops;
/// corners 0 FL, 1 FR, 2 RL, 3 RR; ISO 8855 axes). State
/// ``[z, θ, φ, z_u1…z_u4, ż, θ̇, φ̇, ż_u1…ż_u4]``. The rear axle sees the road delayed by
/// wheelbase / speed.
///
/// Args:
///     preset: "hmmwv_modified" (default), "hmmwv_basic" or "hmmwv_modified_report" (the
///     modified vehicle with its pitch inertia fitted to the report's pitch peak).
///     toml, control_period_s, substeps, **overrides: as for QuarterCar.
///     sensors: None (the report's body_accel_g, pitch_deg, roll_deg), "si", or a list.
#[pyclass(module = "ridectl._ridectl", name = "FullCar", extends = PyPlant)]
pub(crate) struct PyFullCar;

#[pymethods]
impl PyFullCar {
    #[new]
    #[pyo3(signature = (preset="hmmwv_modified", *, toml=None, control_period_s=0.01, substeps=10, sensors=None, **overrides))]
    fn new(
        preset: &str,
        toml: Option<PathBuf>,
        control_period_s: f64,
        substeps: usize,
        sensors: Option<&Bound<'_, PyAny>>,
        overrides: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<PyClassInitializer<Self>> {
        let base = match toml {
            Some(path) => FullCarParams::from_toml_file(&path).map_err(vehicle_err)?,
            None => FullCarParams::preset(&preset.replace('_', "-"))
                .ok_or_else(|| unknown_preset("full-car", preset, &FullCarParams::PRESETS))?,
        };
        let params = params_with(base, overrides)?;
        params.validate().map_err(vehicle_err)?;
        let plant = FullCar::new(&params, integrator_of(control_period_s, substeps)?)
            .map_err(vehicle_err)?;
        let sensors = sensors_of(sensors, SensorModel::default())?;
        let json = serde_json::to_value(&params).map_err(|e| verr(e.to_string()))?;
        let core = Core::new(Box::new(plant), sensors, params.wheelbase_m(), json)?;
        Ok(PyClassInitializer::from(PyPlant { core }).add_subclass(Self))
    }

    /// Wheelbase a + b, m.
    #[getter]
    fn wheelbase_m(slf: PyRef<'_, Self>) -> f64 {
        slf.as_super().core.wheelbase_m
    }

    fn __repr__(slf: PyRef<'_, Self>) -> String {
        let base = slf.as_super();
        format!(
            "FullCar({:?}, sensors={:?})",
            base.core
                .params
                .get("name")
                .and_then(|v| v.as_str())
                .unwrap_or(""),
            base.sensor_names()
        )
    }
}
