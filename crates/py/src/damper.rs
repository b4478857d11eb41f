//! `MrDamper` over `mr-damper`.
//!
//! Sign convention of the crate: stroke x and stroke velocity v are positive in extension;
//! the force F (N) is positive when it acts to extend the damper, so a passive damper has
//! F·v ≤ 0. Memoryless evaluations (``force``, ``inverse``, ``force_bounds``) use the
//! model's steady state at that velocity: the sliding state for the bidirectional damper
//! with Dahl hysteresis, the rest state for Spencer's Bouc–Wen model (use
//! ``characterize`` for its loops).

use crate::convert::{self, py_names, shaped};
use crate::errors::{Kind, damper_err, error};
use mr_damper::characterize::{CycleResult, SineTest, force_ratios, run_sine};
use mr_damper::presets::{self, PresetDamper as Model};
use mr_damper::{DamperModel, Hysteresis, InverseModel, PresetError};
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyMrDamper>()?;
    Ok(())
}

fn derr(message: String) -> PyErr {
    error(Kind::Damper, message)
}

/// A preset lookup error, the presets named as Python spells them.
fn preset_err(e: PresetError, preset: &str) -> PyErr {
    match e {
        PresetError::Unknown { .. } => derr(format!(
            "unknown MR damper preset {preset:?} (known: {})",
            py_names(&presets::NAMES).join(", ")
        )),
        PresetError::NotApplicable {
            option,
            preset: applies_to,
        } => derr(format!(
            "{option} applies to the {} preset only",
            applies_to.replace('-', "_")
        )),
        e => derr(e.to_string()),
    }
}

/// Calls `$body` with `$m` bound to the concrete model and `$state` to a function from the
/// stroke velocity to the state used for steady evaluations.
macro_rules! with_model {
    ($self:expr, |$m:ident, $state:ident| $body:expr) => {
        match &$self.model {
            Model::Bidirectional($m) => {
                let $state = |v: f64| $m.sliding_state(v);
                $body
            }
            Model::Spencer($m) => {
                let $state = |_v: f64| $m.initial_state();
                $body
            }
            Model::Tanh($m) => {
                let $state = |_v: f64| ();
                $body
            }
        }
    };
}

fn check_finite(name: &str, values: &[f64]) -> PyResult<()> {
    match values.iter().position(|v| !v.is_finite()) {
        Some(k) if values.len() == 1 => Err(derr(format!("{name} is not finite ({})", values[k]))),
        Some(k) => Err(derr(format!(
            "{name}[{k}] (flat index) is not finite ({})",
            values[k]
        ))),
        None => Ok(()),
    }
}

fn cycle_dict<'py>(py: Python<'py>, r: &CycleResult) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("amplitude_m", r.test.amplitude_m)?;
    d.set_item("frequency_hz", r.test.frequency_hz)?;
    d.set_item("current_a", r.test.current_a)?;
    d.set_item("peak_force_n", r.peak_force_n)?;
    d.set_item("min_force_n", r.min_force_n)?;
    d.set_item("max_force_n", r.max_force_n)?;
    d.set_item("energy_dissipated_j", r.energy_dissipated_j)?;
    let col = |f: fn(&mr_damper::characterize::LoopSample) -> f64| {
        PyArray1::from_iter(py, r.samples.iter().map(f))
    };
    d.set_item("time_s", col(|s| s.time_s))?;
    d.set_item("stroke_m", col(|s| s.stroke_m))?;
    d.set_item("stroke_velocity_mps", col(|s| s.stroke_velocity_mps))?;
    d.set_item("force_n", col(|s| s.force_n))?;
    Ok(d)
}

/// A magnetorheological damper model.
///
/// Args:
///     preset: "hmmwv_bidirectional" (default: the bidirectional fail-safe permanent-magnet
///         damper sized for the HMMWV, F = −(c_visc·v + F_y(i)·v/√(v² + v_s²)) with
///         F_y(i) = K_y·τ_y(|B_s·tanh((B_pm + k_i·i)/B_s)|) and τ_y the MRF-132DG curve),
///         "spencer_1997" (Spencer's modified Bouc–Wen device; "current" is its filtered
///         voltage in V) or "rd_8040_1_tanh" (tanh model,
///         F = −(c(i)·v + k·x + α(i)·tanh(β·v + δ·sgn x) + f_0)).
///     pre_yield_stroke_m: bidirectional damper only: Dahl hysteresis with this pre-yield
///         stroke (m) instead of the memoryless smooth sign.
///     force_scale: Spencer model only: scale its forces (α, c_0, c_1) by this ratio.
#[pyclass(module = "ridectl._ridectl", name = "MrDamper", frozen)]
pub(crate) struct PyMrDamper {
    model: Model,
    preset: String,
}

#[pymethods]
impl PyMrDamper {
    #[new]
    #[pyo3(signature = (preset="hmmwv_bidirectional", *, pre_yield_stroke_m=None, force_scale=None))]
    fn new(
        preset: &str,
        pre_yield_stroke_m: Option<f64>,
        force_scale: Option<f64>,
    ) -> PyResult<Self> {
        // Python spells the presets with `_` for the library's `-`, and only so.
        let model = presets::NAMES
            .into_iter()
            .find(|n| n.replace('-', "_") == preset)
            .ok_or_else(|| PresetError::Unknown {
                name: preset.to_owned(),
            })
            .and_then(|name| presets::by_name(name, pre_yield_stroke_m, force_scale))
            .map_err(|e| preset_err(e, preset))?;
        Ok(Self {
            model,
            preset: preset.to_owned(),
        })
    }

    /// Damper force (N, + extending) at stroke ``x`` (m), stroke velocity ``v`` (m/s) and
    /// coil current ``current`` (A): numpy-vectorised with broadcasting; scalars in give a
    /// float. Currents outside ``current_limits`` are evaluated as given.
    #[pyo3(signature = (x, v, current))]
    fn force<'py>(
        &self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
        current: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let (a, shape) = convert::broadcast(&[(x, "x"), (v, "v"), (current, "current")])?;
        check_finite("x", &a[0])?;
        check_finite("v", &a[1])?;
        check_finite("current", &a[2])?;
        let out: Vec<f64> = with_model!(self, |m, state| {
            (0..a[0].len())
                .map(|k| m.force(&state(a[1][k]), a[0][k], a[1][k], a[2][k]))
                .collect()
        });
        shaped(py, out, &shape)
    }

    /// The current (A, within ``current_limits``) whose force comes closest to ``force``
    /// (N) at stroke velocity ``v`` and stroke ``x``; vectorised like ``force``.
    #[pyo3(signature = (force, v, x=None))]
    fn inverse<'py>(
        &self,
        py: Python<'py>,
        force: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
        x: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let zero = pyo3::types::PyFloat::new(py, 0.0).into_any();
        let x = x.unwrap_or(&zero);
        let (a, shape) = convert::broadcast(&[(force, "force"), (v, "v"), (x, "x")])?;
        check_finite("force", &a[0])?;
        check_finite("v", &a[1])?;
        check_finite("x", &a[2])?;
        let out: Result<Vec<f64>, _> = with_model!(self, |m, state| {
            (0..a[0].len())
                .map(|k| m.current_for_force(&state(a[1][k]), a[2][k], a[1][k], a[0][k]))
                .collect()
        });
        shaped(py, out.map_err(damper_err)?, &shape)
    }

    /// The achievable force interval at stroke velocity ``v`` (and stroke ``x``): a tuple
    /// (f_min, f_max) of floats or arrays shaped like the broadcast inputs.
    #[pyo3(signature = (v, x=None))]
    fn force_bounds<'py>(
        &self,
        py: Python<'py>,
        v: &Bound<'py, PyAny>,
        x: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let zero = pyo3::types::PyFloat::new(py, 0.0).into_any();
        let x = x.unwrap_or(&zero);
        let (a, shape) = convert::broadcast(&[(v, "v"), (x, "x")])?;
        check_finite("v", &a[0])?;
        check_finite("x", &a[1])?;
        let (lo, hi): (Vec<f64>, Vec<f64>) = with_model!(self, |m, state| {
            (0..a[0].len())
                .map(|k| {
                    let r = m.force_bounds(&state(a[0][k]), a[1][k], a[0][k]);
                    (r.min_n, r.max_n)
                })
                .unzip()
        });
        PyTuple::new(py, [shaped(py, lo, &shape)?, shaped(py, hi, &shape)?])
    }

    /// The admissible current range (i_min, i_max), A (V for the Spencer model).
    #[getter]
    fn current_limits(&self) -> (f64, f64) {
        with_model!(self, |m, _state| m.current_limits())
    }

    /// The cancelling current i_c = −B_pm/k_i (bidirectional damper), else None.
    #[getter]
    fn cancelling_current_a(&self) -> Option<f64> {
        match &self.model {
            Model::Bidirectional(d) => Some(d.cancelling_current_a()),
            _ => None,
        }
    }

    /// The preset name.
    #[getter]
    fn preset(&self) -> &str {
        &self.preset
    }

    /// Yield force F_y(i) (N) of the bidirectional damper at ``current`` (vectorised).
    fn yield_force<'py>(
        &self,
        py: Python<'py>,
        current: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let Model::Bidirectional(d) = &self.model else {
            return Err(derr(format!(
                "yield_force is defined for the hmmwv_bidirectional damper, not {}",
                self.preset
            )));
        };
        let (i, shape) = convert::flat(current, "current")?;
        check_finite("current", &i)?;
        shaped(py, i.iter().map(|&i| d.yield_force_n(i)).collect(), &shape)
    }

    /// Parameters of the model as a dict.
    #[getter]
    fn params<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        match &self.model {
            Model::Bidirectional(m) => {
                let p = m.params();
                d.set_item("viscous_coefficient_nspm", p.viscous_coefficient_nspm)?;
                d.set_item("yield_area_m2", p.yield_area_m2)?;
                d.set_item("magnet_field_t", p.magnet_field_t)?;
                d.set_item("coil_gain_tpa", p.coil_gain_tpa)?;
                d.set_item("saturation_field_t", p.saturation_field_t)?;
                d.set_item("current_min_a", p.current_min_a)?;
                d.set_item("current_max_a", p.current_max_a)?;
                d.set_item("smoothing_velocity_mps", p.smoothing_velocity_mps)?;
                d.set_item(
                    "pre_yield_stroke_m",
                    match p.hysteresis {
                        Hysteresis::None => None,
                        Hysteresis::Dahl { pre_yield_stroke_m } => Some(pre_yield_stroke_m),
                    },
                )?;
                d.set_item("fluid_volume_fraction", p.fluid.volume_fraction())?;
                d.set_item("fluid_viscosity_pas", p.fluid.viscosity_pas())?;
            }
            Model::Tanh(m) => {
                let p = m.params();
                for (k, v) in [
                    ("c0_nspm", p.c0_nspm),
                    ("c1_nspmpa", p.c1_nspmpa),
                    ("alpha0_n", p.alpha0_n),
                    ("alpha1_npa", p.alpha1_npa),
                    ("beta_spm", p.beta_spm),
                    ("delta", p.delta),
                    ("k_npm", p.k_npm),
                    ("f0_n", p.f0_n),
                    ("current_min_a", p.current_min_a),
                    ("current_max_a", p.current_max_a),
                ] {
                    d.set_item(k, v)?;
                }
            }
            Model::Spencer(m) => {
                let p = m.params();
                for (k, v) in [
                    ("c0a_nspm", p.c0a_nspm),
                    ("c0b_nspmpv", p.c0b_nspmpv),
                    ("k0_npm", p.k0_npm),
                    ("c1a_nspm", p.c1a_nspm),
                    ("c1b_nspmpv", p.c1b_nspmpv),
                    ("k1_npm", p.k1_npm),
                    ("x0_m", p.x0_m),
                    ("alpha_a_npm", p.alpha_a_npm),
                    ("alpha_b_npmpv", p.alpha_b_npmpv),
                    ("gamma", p.gamma),
                    ("beta", p.beta),
                    ("a", p.a),
                    ("n", p.n),
                    ("eta_per_s", p.eta_per_s),
                    ("voltage_min_v", p.voltage_min_v),
                    ("voltage_max_v", p.voltage_max_v),
                ] {
                    d.set_item(k, v)?;
                }
            }
        }
        Ok(d)
    }

    /// A software damper dyno: one sinusoidal stroke test x = A·sin(2πft) at constant
    /// current, run from the model's rest state (GIL released).
    ///
    /// Returns a dict: amplitude_m, frequency_hz, current_a, peak_force_n, min_force_n,
    /// max_force_n, energy_dissipated_j (−∮F dx over the recorded cycle, J) and the loop
    /// of the recorded cycle as arrays time_s, stroke_m, stroke_velocity_mps, force_n.
    #[pyo3(signature = (amplitude_m, frequency_hz, current_a, *, warmup_cycles=2, samples_per_cycle=400, max_step_s=2e-5))]
    #[allow(clippy::too_many_arguments)]
    fn characterize<'py>(
        &self,
        py: Python<'py>,
        amplitude_m: f64,
        frequency_hz: f64,
        current_a: f64,
        warmup_cycles: usize,
        samples_per_cycle: usize,
        max_step_s: f64,
    ) -> PyResult<Bound<'py, PyDict>> {
        if samples_per_cycle > 1_000_000 {
            return Err(derr(format!(
                "samples_per_cycle must be at most 1000000, got {samples_per_cycle}"
            )));
        }
        let test = SineTest {
            amplitude_m,
            frequency_hz,
            current_a,
            warmup_cycles,
            samples_per_cycle,
            max_step_s,
        };
        let model = &self.model;
        let r = py
            .detach(|| match model {
                Model::Bidirectional(m) => run_sine(m, &test),
                Model::Spencer(m) => run_sine(m, &test),
                Model::Tanh(m) => run_sine(m, &test),
            })
            .map_err(damper_err)?;
        cycle_dict(py, &r)
    }

    /// Forces at stroke velocity ``v`` (steady state) at the highest current, zero current
    /// and the cancelling current (default: the bidirectional damper's i_c, else i_min),
    /// with the dynamic range F(i_max)/F(i_cancel) and fail-safe ratio F(0)/F(i_cancel).
    #[pyo3(signature = (v, current_max=None, current_cancel=None))]
    fn force_ratios<'py>(
        &self,
        py: Python<'py>,
        v: f64,
        current_max: Option<f64>,
        current_cancel: Option<f64>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let (lo, hi) = self.current_limits();
        let i_max = current_max.unwrap_or(hi);
        let i_c = current_cancel.unwrap_or(self.cancelling_current_a().unwrap_or(lo));
        let r = with_model!(self, |m, state| force_ratios(
            m,
            &state(v),
            0.0,
            v,
            i_max,
            i_c
        ))
        .map_err(damper_err)?;
        convert::to_python(py, &r)
    }

    fn __repr__(&self) -> String {
        format!("MrDamper({:?})", self.preset)
    }
}
