//! The exception hierarchy and the mapping of every Rust error onto it.
//!
//! ```text
//! RidectlError(Exception)
//! ├── IdentificationError(RidectlError, ValueError)   identify, ArxModel
//! ├── ControlError(RidectlError, ValueError)          Gpc, BilinearGpc, ConstrainedGpc
//! ├── VehicleError(RidectlError, ValueError)          QuarterCar, FullCar, parameters, sensors
//! ├── RoadError(RidectlError, ValueError)             Road
//! └── DamperError(RidectlError, ValueError)           MrDamper
//! ```
//!
//! `create_exception!` can give a class only one base, so the classes are made at module
//! initialisation by calling `type(name, bases, namespace)` (plain CPython API, fine under
//! abi3) and kept in a `PyOnceLock`. Wrong argument types raise `TypeError`; I/O failures
//! raise the matching `OSError` subclass (`FileNotFoundError`, …).

use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyTuple, PyType};

struct Classes {
    base: Py<PyType>,
    identification: Py<PyType>,
    control: Py<PyType>,
    vehicle: Py<PyType>,
    road: Py<PyType>,
    damper: Py<PyType>,
    simulation: Py<PyType>,
}

static CLASSES: PyOnceLock<Classes> = PyOnceLock::new();

/// Which exception class an error becomes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Kind {
    Identification,
    Control,
    Vehicle,
    Road,
    Damper,
    Simulation,
}

fn make_class(
    py: Python<'_>,
    name: &str,
    bases: Bound<'_, PyTuple>,
    doc: &str,
) -> PyResult<Py<PyType>> {
    let namespace = PyDict::new(py);
    namespace.set_item("__doc__", doc)?;
    namespace.set_item("__module__", "ridectl")?;
    let ty = py
        .import("builtins")?
        .getattr("type")?
        .call1((name, bases, namespace))?;
    Ok(ty.cast_into::<PyType>()?.unbind())
}

fn classes(py: Python<'_>) -> PyResult<&'static Classes> {
    CLASSES.get_or_try_init(py, || {
        let exception = py.get_type::<pyo3::exceptions::PyException>();
        let value_error = py.get_type::<pyo3::exceptions::PyValueError>();
        let base = make_class(
            py,
            "RidectlError",
            PyTuple::new(py, [exception])?,
            "Base class of every error ridectl raises for bad data, settings or state.",
        )?;
        let sub = |name: &str, doc: &str| -> PyResult<Py<PyType>> {
            let bases = PyTuple::new(py, [base.bind(py).clone(), value_error.clone()])?;
            make_class(py, name, bases, doc)
        };
        Ok(Classes {
            identification: sub(
                "IdentificationError",
                "Identification failed or an ARX model was given bad data: shapes, \
                 non-finite values, too few samples, inputs that are not persistently \
                 exciting, a malformed model file.",
            )?,
            control: sub(
                "ControlError",
                "A controller could not be designed or stepped: invalid settings, a model \
                 that does not fit the variant, signals of the wrong length or not finite.",
            )?,
            vehicle: sub(
                "VehicleError",
                "Invalid vehicle parameters, sensors or inputs, or a plant step that failed \
                 (diverged state).",
            )?,
            road: sub("RoadError", "A road profile that cannot be read or built.")?,
            damper: sub("DamperError", "Invalid MR damper parameters or inputs.")?,
            simulation: sub(
                "SimulationError",
                "A closed-loop experiment could not be set up or run: an invalid experiment \
                 file or override (the message names the field), a road file that cannot be \
                 read, or a run that failed.",
            )?,
            base,
        })
    })
}

/// Adds the exception classes to the module.
pub(crate) fn register(py: Python<'_>, m: &Bound<'_, PyModule>) -> PyResult<()> {
    let c = classes(py)?;
    m.add("RidectlError", c.base.bind(py))?;
    m.add("IdentificationError", c.identification.bind(py))?;
    m.add("ControlError", c.control.bind(py))?;
    m.add("VehicleError", c.vehicle.bind(py))?;
    m.add("RoadError", c.road.bind(py))?;
    m.add("DamperError", c.damper.bind(py))?;
    m.add("SimulationError", c.simulation.bind(py))?;
    Ok(())
}

/// An exception of `kind` with `message`.
pub(crate) fn error(kind: Kind, message: impl Into<String>) -> PyErr {
    let message: String = message.into();
    Python::attach(|py| match classes(py) {
        Ok(c) => {
            let ty = match kind {
                Kind::Identification => &c.identification,
                Kind::Control => &c.control,
                Kind::Vehicle => &c.vehicle,
                Kind::Road => &c.road,
                Kind::Damper => &c.damper,
                Kind::Simulation => &c.simulation,
            };
            PyErr::from_type(ty.bind(py).clone(), message)
        }
        Err(e) => e,
    })
}

/// A `TypeError` with `message`.
pub(crate) fn type_error(message: impl Into<String>) -> PyErr {
    pyo3::exceptions::PyTypeError::new_err(message.into())
}

pub(crate) fn ident_err(e: gpc_core::IdentificationError) -> PyErr {
    error(Kind::Identification, e.to_string())
}

pub(crate) fn control_err(e: gpc_core::ControlError) -> PyErr {
    error(Kind::Control, e.to_string())
}

pub(crate) fn vehicle_err(e: impl std::fmt::Display) -> PyErr {
    error(Kind::Vehicle, e.to_string())
}

pub(crate) fn road_err(e: vehicle_dyn::RoadError) -> PyErr {
    error(Kind::Road, e.to_string())
}

pub(crate) fn damper_err(e: mr_damper::DamperError) -> PyErr {
    error(Kind::Damper, e.to_string())
}
