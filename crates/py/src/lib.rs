//! Python bindings of ridectl: the extension module `ridectl._ridectl`, wrapped by the pure
//! Python package `ridectl` (`crates/py/python/ridectl`).
//!
//! Layout (polars-style thin bindings: all logic stays in the library crates):
//!
//! | file | Python names |
//! | --- | --- |
//! | `errors.rs` | `RidectlError` and its subclasses, the mapping of every Rust error |
//! | `convert.rs` | argument conversion (numpy arrays, weights, names) shared by all |
//! | `ident.rs` | `identify`, `ArxModel`, `FitReport` (over `gpc-core`) |
//! | `control.rs` | `Gpc`, `BilinearGpc`, `ConstrainedGpc` (over `gpc-core::control`) |
//! | `vehicle.rs` | `QuarterCar`, `FullCar`, `presets` (over `vehicle-dyn`) |
//! | `plant.rs` | `Plant`, their base class (over `sim::open_loop`) |
//! | `road.rs` | `Road` (over `vehicle-dyn`'s road profiles) |
//! | `damper.rs` | `MrDamper` (over `mr-damper`) |
//!
//! `ridectl.sweep` (closed-loop speed sweeps over `crates/sim`) is in `sweep.rs`.
//!
//! Threading: the module declares itself free-threading safe (pyo3's default). Every
//! class is `Send + Sync` plain data; mutable methods take `&mut self`, which pyo3 guards by
//! a runtime borrow flag, so two threads using the *same* object at once get a clear
//! `RuntimeError` ("Already borrowed") rather than a data race. Long calls (identification,
//! batch runs, simulations, characterisation) release the GIL (`Python::detach`).

mod control;
mod convert;
mod damper;
mod errors;
mod ident;
mod plant;
mod road;
mod sweep;
mod vehicle;

use pyo3::prelude::*;

/// The extension module `ridectl._ridectl`. Use it through the `ridectl` package.
#[pymodule]
fn _ridectl(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    errors::register(py, m)?;
    ident::register(m)?;
    control::register(m)?;
    vehicle::register(m)?;
    damper::register(m)?;
    sweep::register(m)?;
    Ok(())
}
