//! `QuarterCar`, `FullCar` and `presets` over `vehicle-dyn`'s parameter sets and presets:
//! the arguments (preset or TOML file, overrides, integration, sensors) become a plant for
//! `Plant` (`plant.rs`); `Road` is in `road.rs`.

use crate::convert::{self, py_names};
use crate::errors::{Kind, error, vehicle_err};
use crate::plant::{PyPlant, open_loop_err};
use crate::road::PyRoad;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use sim::open_loop::OpenLoop;
use std::path::PathBuf;
use vehicle_dyn::{
    FullCar, FullCarParams, Integrator, QuarterCar, QuarterCarParams, SensorChannel, SensorModel,
};

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyPlant>()?;
    m.add_class::<PyQuarterCar>()?;
    m.add_class::<PyFullCar>()?;
    m.add_class::<PyRoad>()?;
    m.add_function(wrap_pyfunction!(presets, m)?)?;
    Ok(())
}

fn verr(message: String) -> PyErr {
    error(Kind::Vehicle, message)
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

fn params_with<T: serde::Serialize + serde::de::DeserializeOwned>(
    base: T,
    overrides: Option<&Bound<'_, PyDict>>,
) -> PyResult<T> {
    let Some(o) = overrides.filter(|o| !o.is_empty()) else {
        return Ok(base);
    };
    let over = convert::from_python(o.as_any(), "overrides")?;
    sim::param_overrides::with_overrides(base, &over).map_err(vehicle_err)
}

fn integrator_of(control_period_s: f64, substeps: usize) -> PyResult<Integrator> {
    Integrator::new(control_period_s, substeps).map_err(vehicle_err)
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
        let run = OpenLoop::new(Box::new(plant), sensors, 0.0).map_err(open_loop_err)?;
        Ok(PyClassInitializer::from(PyPlant::new(run, json)).add_subclass(Self))
    }

    fn __repr__(slf: PyRef<'_, Self>) -> String {
        let base = slf.as_super();
        format!(
            "QuarterCar({:?}, sensors={:?})",
            base.name(),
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
        let run =
            OpenLoop::new(Box::new(plant), sensors, params.wheelbase_m()).map_err(open_loop_err)?;
        Ok(PyClassInitializer::from(PyPlant::new(run, json)).add_subclass(Self))
    }

    /// Wheelbase a + b, m.
    #[getter]
    fn wheelbase_m(slf: PyRef<'_, Self>) -> f64 {
        slf.as_super().wheelbase_m()
    }

    fn __repr__(slf: PyRef<'_, Self>) -> String {
        let base = slf.as_super();
        format!(
            "FullCar({:?}, sensors={:?})",
            base.name(),
            base.sensor_names()
        )
    }
}
