//! `Road` over `vehicle-dyn`'s road profiles (the checks of its constructors are theirs).

use crate::convert;
use crate::errors::{Kind, error, road_err};
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyTuple;
use sim::roads::Road;
use std::path::PathBuf;
use std::sync::Arc;
use vehicle_dyn::road::{
    CurbRoad, Iso8608Params, RoadClass, RoadProfile, SineRoad, TabulatedRoad, Track,
    perryman3_surrogate,
};

fn rerr(message: String) -> PyErr {
    error(Kind::Road, message)
}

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

impl PyRoad {
    /// The profile.
    pub(crate) fn profile(&self) -> &Road {
        &self.profile
    }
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
