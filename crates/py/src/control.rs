//! `Gpc`, `BilinearGpc` and `ConstrainedGpc` over `gpc_core::control`.
//!
//! Timing (docs/design.md §3.1): ``step`` takes y(t−1), d(t−1) and, for preview,
//! d(t … t+h_d−1), and returns u(t) to hold over [t, t+1). ``step`` copies its inputs into
//! buffers allocated once, runs the allocation-free Rust step and returns a new small
//! array; ``run`` loops over rows in Rust with the GIL released.

use crate::convert::{self, fill, mat_to_py, rows, rows_to_py};
use crate::errors::{Kind, control_err, error};
use crate::ident::PyArxModel;
use gpc_core::ControlError;
use gpc_core::control::{
    BeyondControlHorizon, BilinearGpc, BilinearMethod, BilinearSettings, BilinearStatus,
    ConstrainedGpc, ConstrainedStatus, ConstraintHandling, ConstraintSettings, FutureDisturbance,
    GainExport, GpcController, GpcGains, GpcSettings, OutputConstraint, Passivity, PassivityMode,
    QpSettings, QpSolver, SoftConstraints, StepStatus, Variant, WarmUp,
};
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyGpc>()?;
    m.add_class::<PyBilinearGpc>()?;
    m.add_class::<PyConstrainedGpc>()?;
    Ok(())
}

/// Largest prediction horizon accepted (the prediction matrices grow as hp²; the report
/// uses 8): a guard against out-of-memory aborts from a mistyped horizon.
const MAX_HORIZON: usize = 1000;

fn cerr(message: String) -> PyErr {
    error(Kind::Control, message)
}

fn variant_of(s: &str) -> PyResult<Variant> {
    match convert::option(s).as_str() {
        "implicit" => Ok(Variant::Implicit),
        "explicit" => Ok(Variant::Explicit),
        "preview" => Ok(Variant::Preview),
        other => Err(cerr(format!(
            "variant must be \"implicit\", \"explicit\" or \"preview\", got {other:?}"
        ))),
    }
}

fn variant_name(v: Variant) -> &'static str {
    match v {
        Variant::Implicit => "implicit",
        Variant::Explicit => "explicit",
        Variant::Preview => "preview",
    }
}

fn beyond_of(s: &str) -> PyResult<BeyondControlHorizon> {
    match convert::option(s).as_str() {
        "zero" => Ok(BeyondControlHorizon::Zero),
        "hold" => Ok(BeyondControlHorizon::Hold),
        other => Err(cerr(format!(
            "beyond_control must be \"zero\" or \"hold\", got {other:?}"
        ))),
    }
}

fn future_of(s: &str) -> PyResult<FutureDisturbance> {
    match convert::option(s).as_str() {
        "hold" => Ok(FutureDisturbance::Hold),
        "zero" => Ok(FutureDisturbance::Zero),
        other => Err(cerr(format!(
            "future_disturbance must be \"hold\" or \"zero\", got {other:?}"
        ))),
    }
}

fn warm_up_of(s: &str) -> PyResult<WarmUp> {
    match convert::option(s).as_str() {
        "zero-command" => Ok(WarmUp::ZeroCommand),
        "zero-history" => Ok(WarmUp::ZeroHistory),
        other => Err(cerr(format!(
            "warm_up must be \"zero-command\" or \"zero-history\", got {other:?}"
        ))),
    }
}

#[allow(clippy::too_many_arguments)]
fn settings(
    variant: &str,
    hp: usize,
    hc: usize,
    hd: usize,
    q: Option<&Bound<'_, PyAny>>,
    r: Option<&Bound<'_, PyAny>>,
    beyond_control: &str,
    warm_up: &str,
    future_disturbance: &str,
) -> PyResult<GpcSettings> {
    if hp > MAX_HORIZON {
        return Err(cerr(format!(
            "invalid controller setting hp: at most {MAX_HORIZON} samples, got {hp}"
        )));
    }
    let mut s = GpcSettings::default()
        .variant(variant_of(variant)?)
        .horizons(hp, hc, hd)
        .beyond_control(beyond_of(beyond_control)?)
        .warm_up(warm_up_of(warm_up)?)
        .future_disturbance(future_of(future_disturbance)?);
    if let Some(q) = q {
        s = s.q1(convert::weight(q, "q")?);
    }
    if let Some(r) = r {
        s = s.r1(convert::weight(r, "r")?);
    }
    Ok(s)
}

/// Designs gains, with a hint when the default Q₁ does not fit the model.
fn design(model: &PyArxModel, s: &GpcSettings, q_given: bool) -> PyResult<GpcGains> {
    GpcGains::new(&model.inner, s).map_err(|e| {
        let hint = if !q_given && matches!(&e, ControlError::InvalidSettings { field: "q1", .. }) {
            " (q=None is the report's diag(50, 10, 1) for 3 outputs: give q for this model)"
        } else {
            ""
        };
        cerr(format!("{e}{hint}"))
    })
}

/// Copies an optional signal: None is allowed only when the controller expects nothing.
fn optional_signal(
    obj: Option<&Bound<'_, PyAny>>,
    name: &str,
    expected: usize,
    why: &str,
    buf: &mut Vec<f64>,
) -> PyResult<()> {
    match obj {
        Some(o) => fill(o, name, buf),
        None if expected == 0 => {
            buf.clear();
            Ok(())
        }
        None => Err(cerr(format!(
            "{name} is required: this controller expects {expected} entries ({why})"
        ))),
    }
}

/// Row data of a batch run: values, row width; checks rows and width.
struct Rows {
    values: Vec<f64>,
    width: usize,
}

impl Rows {
    fn row(&self, k: usize) -> &[f64] {
        &self.values[k * self.width..(k + 1) * self.width]
    }
}

fn batch_rows(
    obj: Option<&Bound<'_, PyAny>>,
    name: &str,
    n: Option<usize>,
    width: usize,
    why: &str,
) -> PyResult<(Rows, usize)> {
    let Some(obj) = obj else {
        if width == 0 {
            return Ok((
                Rows {
                    values: Vec::new(),
                    width: 0,
                },
                n.unwrap_or(0),
            ));
        }
        return Err(cerr(format!(
            "{name} is required: this controller expects {width} entries per row ({why})"
        )));
    };
    let (values, rows_n, w) = rows(obj, name, Kind::Control)?;
    if let Some(n) = n
        && rows_n != n
    {
        return Err(cerr(format!(
            "{name} has {rows_n} rows, y_prev_rows has {n} (one row per step)"
        )));
    }
    if w != width {
        return Err(cerr(format!(
            "{name} has {w} entries per row, expected {width} ({why})"
        )));
    }
    Ok((Rows { values, width }, rows_n))
}

fn step_status_name(s: StepStatus) -> &'static str {
    match s {
        StepStatus::Active => "active",
        StepStatus::WarmUp => "warm-up",
    }
}

fn prediction_dict<'py>(
    py: Python<'py>,
    pm: &gpc_core::control::PredictionMatrices,
    d: &Bound<'py, PyDict>,
) -> PyResult<()> {
    d.set_item("t", mat_to_py(py, pm.t.as_ref()))?;
    d.set_item("b", mat_to_py(py, pm.b.as_ref()))?;
    d.set_item("a", mat_to_py(py, pm.a.as_ref()))?;
    d.set_item("g", mat_to_py(py, pm.g.as_ref()))?;
    d.set_item("gamma", mat_to_py(py, pm.gamma.as_ref()))?;
    d.set_item("tw", mat_to_py(py, pm.tw.as_ref()))?;
    d.set_item("bw", mat_to_py(py, pm.bw.as_ref()))?;
    Ok(())
}

fn gains_dict<'py>(py: Python<'py>, g: &GpcGains) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("alpha_c", mat_to_py(py, g.alpha_c.as_ref()))?;
    d.set_item("beta_c", mat_to_py(py, g.beta_c.as_ref()))?;
    d.set_item("gamma_c", mat_to_py(py, g.gamma_c.as_ref()))?;
    d.set_item("delta_c", mat_to_py(py, g.delta_c.as_ref()))?;
    d.set_item("k", mat_to_py(py, g.k.as_ref()))?;
    d.set_item("h", mat_to_py(py, g.h.as_ref()))?;
    d.set_item("q", mat_to_py(py, g.q.as_ref()))?;
    d.set_item("r", mat_to_py(py, g.r.as_ref()))?;
    prediction_dict(py, &g.prediction, &d)?;
    Ok(d)
}

fn write_export(export: &GainExport, dir: PathBuf) -> PyResult<Vec<String>> {
    std::fs::create_dir_all(&dir)?;
    let mut written = Vec::new();
    let json = dir.join("gains.json");
    let mut text = serde_json::to_string_pretty(export).map_err(|e| cerr(e.to_string()))?;
    text.push('\n');
    std::fs::write(&json, text)?;
    written.push(json.display().to_string());
    for (name, csv) in export.csv_files() {
        let path = dir.join(name);
        std::fs::write(&path, csv)?;
        written.push(path.display().to_string());
    }
    Ok(written)
}

/// Runs `step` over every row with the GIL released; an error names its row.
fn run_rows<F>(py: Python<'_>, n: usize, rc: usize, mut step: F) -> PyResult<Vec<f64>>
where
    F: FnMut(usize, &mut Vec<f64>) -> Result<(), ControlError> + Send,
{
    py.detach(move || {
        let mut out = Vec::with_capacity(n * rc);
        for k in 0..n {
            step(k, &mut out).map_err(|e| (k, e))?;
        }
        Ok(out)
    })
    .map_err(|(k, e): (usize, ControlError)| {
        cerr(format!(
            "row {k}: {e} (the controller has advanced {k} steps)"
        ))
    })
}

/// A GPC controller (implicit, explicit or preview variant) designed from an ARX model.
///
/// Args:
///     model: the ArxModel.
///     variant: "implicit" (road not measured), "explicit" (past measured d only) or
///         "preview" (past d and d(t … t+hd−1)).
///     hp, hc, hd: prediction, control and preview horizons (samples); 1 ≤ hc ≤ hp,
///         0 ≤ hd ≤ hp (hd is used by the preview variant only).
///     q: per-step output weight Q₁: scalar (q·I), 1-D diagonal or 2-D symmetric matrix;
///         None = the report's diag(50, 10, 1) (three outputs).
///     r: per-step command weight R₁ (positive definite), same forms; None = 1e-7·I.
///     beyond_control: "zero" (u = 0 beyond hc, the default) or "hold".
///     future_disturbance: what the explicit variant assumes for the road ahead: "hold"
///         (the last measured d held over the horizon, the default) or "zero".
///     warm_up: "zero-command" (zero until p samples were seen, the default) or
///         "zero-history" (act at once, missing history taken as zero).
///
/// Defaults are ``GpcSettings::default()`` of gpc-core (report Table 2).
#[pyclass(module = "ridectl._ridectl", name = "Gpc")]
pub(crate) struct PyGpc {
    gains: GpcGains,
    ctl: GpcController,
    m: usize,
    rc: usize,
    rd: usize,
    hd: usize,
    ybuf: Vec<f64>,
    dbuf: Vec<f64>,
    pbuf: Vec<f64>,
}

#[pymethods]
impl PyGpc {
    #[new]
    #[pyo3(signature = (
        model, variant="preview", hp=8, hc=8, hd=8, q=None, r=None, *,
        beyond_control="zero", warm_up="zero-command", future_disturbance="hold"
    ))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        model: &PyArxModel,
        variant: &str,
        hp: usize,
        hc: usize,
        hd: usize,
        q: Option<&Bound<'_, PyAny>>,
        r: Option<&Bound<'_, PyAny>>,
        beyond_control: &str,
        warm_up: &str,
        future_disturbance: &str,
    ) -> PyResult<Self> {
        let s = settings(
            variant,
            hp,
            hc,
            hd,
            q,
            r,
            beyond_control,
            warm_up,
            future_disturbance,
        )?;
        let gains = design(model, &s, q.is_some())?;
        let ctl = GpcController::new(gains.clone());
        let (m, rc, rd, hd) = (
            gains.n_outputs,
            gains.n_controls,
            gains.n_disturbances,
            gains.preview(),
        );
        Ok(Self {
            gains,
            ctl,
            m,
            rc,
            rd,
            hd,
            ybuf: Vec::with_capacity(m),
            dbuf: Vec::with_capacity(rd),
            pbuf: Vec::with_capacity(hd * rd),
        })
    }

    /// One control step: returns u(t), shape (r_c,).
    ///
    /// Args:
    ///     y_prev: y(t−1), shape (m,).
    ///     d_prev: d(t−1), shape (r_d,) (explicit and preview variants; None for implicit).
    ///     d_preview: d(t … t+hd−1), shape (hd, r_d) or flat (hd·r_d,) (preview only).
    ///
    /// Raises ControlError for a wrong length or a non-finite entry (state unchanged then).
    #[pyo3(signature = (y_prev, d_prev=None, d_preview=None))]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        y_prev: &Bound<'py, PyAny>,
        d_prev: Option<&Bound<'py, PyAny>>,
        d_preview: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        fill(y_prev, "y_prev", &mut self.ybuf)?;
        optional_signal(d_prev, "d_prev", self.rd, "d(t−1)", &mut self.dbuf)?;
        optional_signal(
            d_preview,
            "d_preview",
            self.hd * self.rd,
            "d(t … t+hd−1), hd·r_d values",
            &mut self.pbuf,
        )?;
        let u = self
            .ctl
            .step(&self.ybuf, &self.dbuf, &self.pbuf)
            .map_err(control_err)?;
        Ok(PyArray1::from_slice(py, u))
    }

    /// Runs ``step`` once per row in Rust (GIL released) and returns the commands (N, r_c).
    ///
    /// Args:
    ///     y_prev_rows: (N, m), row k = y(t_k − 1).
    ///     d_prev_rows: (N, r_d) (explicit and preview).
    ///     d_preview_rows: (N, hd, r_d) or (N, hd·r_d) (preview).
    ///
    /// Continues from the controller's current state exactly as a loop over ``step`` would.
    #[pyo3(signature = (y_prev_rows, d_prev_rows=None, d_preview_rows=None))]
    fn run<'py>(
        &mut self,
        py: Python<'py>,
        y_prev_rows: &Bound<'py, PyAny>,
        d_prev_rows: Option<&Bound<'py, PyAny>>,
        d_preview_rows: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let (y, n) = batch_rows(Some(y_prev_rows), "y_prev_rows", None, self.m, "m outputs")?;
        let (d, _) = batch_rows(d_prev_rows, "d_prev_rows", Some(n), self.rd, "d(t−1)")?;
        let (f, _) = batch_rows(
            d_preview_rows,
            "d_preview_rows",
            Some(n),
            self.hd * self.rd,
            "hd·r_d preview values",
        )?;
        let rc = self.rc;
        let ctl = &mut self.ctl;
        let out = run_rows(py, n, rc, |k, out| {
            out.extend_from_slice(ctl.step(y.row(k), d.row(k), f.row(k))?);
            Ok(())
        })?;
        Ok(rows_to_py(py, out, n, rc))
    }

    /// Records the command actually applied over the last period (after saturation, say);
    /// it becomes u(t−1) of the next step.
    fn set_applied(&mut self, u: &Bound<'_, PyAny>) -> PyResult<()> {
        let mut buf = Vec::new();
        fill(u, "u", &mut buf)?;
        self.ctl.set_applied(&buf).map_err(control_err)
    }

    /// Forgets all history: the next step starts the warm-up again.
    fn reset(&mut self) {
        self.ctl.reset();
    }

    /// The designed matrices as numpy arrays: alpha_c, beta_c, gamma_c, delta_c (the
    /// receding-horizon law u(t) = α_c y_p + β_c u_p + γ_c d_p + δ_c d_f, past vectors
    /// oldest first), k (full-horizon gain), h, q, r, and the prediction matrices t, b, a,
    /// g, gamma, tw, bw.
    fn gains<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        gains_dict(py, &self.gains)
    }

    /// The exported law (ridectl.gpc-gains JSON) as text.
    fn export_json(&self) -> PyResult<String> {
        serde_json::to_string_pretty(self.ctl.export()).map_err(|e| cerr(e.to_string()))
    }

    /// Writes the exported law into directory ``path`` (created if missing): gains.json and
    /// alpha_c.csv, beta_c.csv, gamma_c.csv, delta_c.csv. Returns the written paths.
    fn export(&self, path: PathBuf) -> PyResult<Vec<String>> {
        write_export(self.ctl.export(), path)
    }

    /// Design settings as a dict (horizons, q1, r1, variant, warm_up).
    #[getter]
    fn settings<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        convert::to_python(py, &self.gains.settings)
    }
    /// The variant: "implicit", "explicit" or "preview".
    #[getter]
    fn variant(&self) -> &'static str {
        variant_name(self.gains.settings.variant)
    }
    /// ARX order p.
    #[getter]
    fn order(&self) -> usize {
        self.gains.order
    }
    /// Outputs m.
    #[getter]
    fn n_outputs(&self) -> usize {
        self.m
    }
    /// Commands r_c.
    #[getter]
    fn n_controls(&self) -> usize {
        self.rc
    }
    /// Disturbances r_d used by the law (0 for implicit).
    #[getter]
    fn n_disturbances(&self) -> usize {
        self.rd
    }
    /// Preview samples hd used by the law (0 unless preview).
    #[getter]
    fn preview(&self) -> usize {
        self.hd
    }
    /// Status of the last step: "active" or "warm-up".
    #[getter]
    fn status(&self) -> &'static str {
        step_status_name(self.ctl.status())
    }
    fn __repr__(&self) -> String {
        let h = &self.gains.settings.horizons;
        format!(
            "Gpc(variant={:?}, hp={}, hc={}, hd={}, m={}, r_c={}, r_d={})",
            variant_name(self.gains.settings.variant),
            h.prediction,
            h.control,
            self.hd,
            self.m,
            self.rc,
            self.rd
        )
    }
}

fn bilinear_status(s: BilinearStatus) -> (&'static str, Option<usize>) {
    match s {
        BilinearStatus::Converged { iterations } => ("converged", Some(iterations)),
        BilinearStatus::Frozen => ("frozen", None),
        BilinearStatus::FellBack => ("fell-back", None),
        BilinearStatus::WarmUp => ("warm-up", None),
    }
}

/// A bilinear GPC controller (bGPC) for a bilinear ARX model without measured disturbances.
///
/// Args:
///     model: a bilinear ArxModel (identified with ``bilinear=[…]``); a linear one gives
///         linear implicit GPC.
///     hp, hc, q, r, beyond_control, warm_up: as for Gpc.
///     method: "gauss-newton" (default) or "frozen-coupling".
///     fixed_point_iterations: extra passes of frozen coupling (0: plain).
///     max_iterations: iteration cap (default 5). tolerance: convergence (default 1e-4).
#[pyclass(module = "ridectl._ridectl", name = "BilinearGpc")]
pub(crate) struct PyBilinearGpc {
    ctl: BilinearGpc,
    m: usize,
    rc: usize,
    ybuf: Vec<f64>,
}

#[pymethods]
impl PyBilinearGpc {
    #[new]
    #[pyo3(signature = (
        model, hp=8, hc=8, q=None, r=None, *, method="gauss-newton", fixed_point_iterations=0,
        max_iterations=5, tolerance=1e-4, beyond_control="zero", warm_up="zero-command"
    ))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        model: &PyArxModel,
        hp: usize,
        hc: usize,
        q: Option<&Bound<'_, PyAny>>,
        r: Option<&Bound<'_, PyAny>>,
        method: &str,
        fixed_point_iterations: usize,
        max_iterations: usize,
        tolerance: f64,
        beyond_control: &str,
        warm_up: &str,
    ) -> PyResult<Self> {
        let gpc = settings("implicit", hp, hc, 0, q, r, beyond_control, warm_up, "hold")?;
        let method = match convert::option(method).as_str() {
            "gauss-newton" => BilinearMethod::GaussNewton,
            "frozen-coupling" | "frozen" => BilinearMethod::FrozenCoupling {
                fixed_point_iterations,
            },
            other => {
                return Err(cerr(format!(
                    "method must be \"gauss-newton\" or \"frozen-coupling\", got {other:?}"
                )));
            }
        };
        let s = BilinearSettings {
            gpc,
            method,
            max_iterations,
            tolerance,
        };
        let ctl = BilinearGpc::new(&model.inner, s).map_err(|e| {
            let hint =
                if q.is_none() && matches!(&e, ControlError::InvalidSettings { field: "q1", .. }) {
                    " (q=None is the report's diag(50, 10, 1) for 3 outputs: give q for this model)"
                } else {
                    ""
                };
            cerr(format!("{e}{hint}"))
        })?;
        let (m, rc) = (model.inner.n_outputs(), model.inner.n_controls());
        Ok(Self {
            ctl,
            m,
            rc,
            ybuf: Vec::with_capacity(m),
        })
    }

    /// One control step: takes y(t−1), shape (m,), returns u(t), shape (r_c,).
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        y_prev: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        fill(y_prev, "y_prev", &mut self.ybuf)?;
        let u = self.ctl.step(&self.ybuf).map_err(control_err)?;
        Ok(PyArray1::from_slice(py, u))
    }

    /// ``step`` for every row of y_prev_rows (N, m) in Rust; returns (N, r_c).
    fn run<'py>(
        &mut self,
        py: Python<'py>,
        y_prev_rows: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let (y, n) = batch_rows(Some(y_prev_rows), "y_prev_rows", None, self.m, "m outputs")?;
        let rc = self.rc;
        let ctl = &mut self.ctl;
        let out = run_rows(py, n, rc, |k, out| {
            out.extend_from_slice(ctl.step(y.row(k))?);
            Ok(())
        })?;
        Ok(rows_to_py(py, out, n, rc))
    }

    /// Records the command actually applied over the last period.
    fn set_applied(&mut self, u: &Bound<'_, PyAny>) -> PyResult<()> {
        let mut buf = Vec::new();
        fill(u, "u", &mut buf)?;
        self.ctl.set_applied(&buf).map_err(control_err)
    }

    /// Forgets all history.
    fn reset(&mut self) {
        self.ctl.reset();
    }

    /// Status of the last step: "converged", "frozen", "fell-back" or "warm-up".
    #[getter]
    fn status(&self) -> &'static str {
        bilinear_status(self.ctl.status()).0
    }
    /// Iterations of the last step (None unless converged).
    #[getter]
    fn iterations(&self) -> Option<usize> {
        bilinear_status(self.ctl.status()).1
    }
    /// Predicted outputs y_f for the last future commands, shape (hp·m,).
    #[getter]
    fn predicted_outputs<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.ctl.predicted_outputs())
    }
    /// The last optimal future command sequence u_f, shape (hc·r_c,).
    #[getter]
    fn future_commands<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.ctl.future_commands())
    }
    /// The prediction matrices t, b, a, g, gamma, tw, bw.
    fn prediction<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        prediction_dict(py, self.ctl.prediction(), &d)?;
        Ok(d)
    }
    fn __repr__(&self) -> String {
        format!("BilinearGpc(m={}, r_c={})", self.m, self.rc)
    }
}

fn constrained_status(s: ConstrainedStatus) -> (&'static str, Option<u32>, Option<String>) {
    match s {
        ConstrainedStatus::WarmUp => ("warm-up", None, None),
        ConstrainedStatus::Unconstrained => ("unconstrained", None, None),
        ConstrainedStatus::Solved { iterations } => ("solved", Some(iterations), None),
        ConstrainedStatus::Clipped => ("clipped", None, None),
        ConstrainedStatus::ActiveSet { .. } => ("active-set", None, None),
        ConstrainedStatus::Fallback { solver } => ("fallback", None, Some(format!("{solver:?}"))),
    }
}

fn passivity_of(d: &Bound<'_, PyDict>) -> PyResult<Passivity> {
    let known = [
        "c_off",
        "f_controllable",
        "v_epsilon",
        "mode",
        "velocity_outputs",
        "passes",
    ];
    for key in d.keys() {
        let k: String = key.extract()?;
        if !known.contains(&k.as_str()) {
            return Err(cerr(format!(
                "passivity has an unknown key {k:?} (known: {})",
                known.join(", ")
            )));
        }
    }
    let get_f = |k: &str| -> PyResult<Option<f64>> {
        d.get_item(k)?.map(|v| v.extract::<f64>()).transpose()
    };
    let c_off = get_f("c_off")?.ok_or_else(|| cerr("passivity needs c_off (N·s/m)".to_owned()))?;
    let f_controllable = get_f("f_controllable")?
        .ok_or_else(|| cerr("passivity needs f_controllable (N)".to_owned()))?;
    let v_epsilon = get_f("v_epsilon")?.unwrap_or(1e-3);
    let mode: String = d
        .get_item("mode")?
        .map(|v| v.extract())
        .transpose()?
        .unwrap_or_else(|| "first-move".to_owned());
    let mode = match convert::option(&mode).as_str() {
        "first-move" => PassivityMode::FirstMove,
        "sequential" => PassivityMode::Sequential {
            velocity_outputs: d
                .get_item("velocity_outputs")?
                .map(|v| v.extract())
                .transpose()?
                .ok_or_else(|| {
                    cerr("passivity mode \"sequential\" needs velocity_outputs".to_owned())
                })?,
            passes: d
                .get_item("passes")?
                .map(|v| v.extract())
                .transpose()?
                .unwrap_or(2),
        },
        other => {
            return Err(cerr(format!(
                "passivity mode must be \"first-move\" or \"sequential\", got {other:?}"
            )));
        }
    };
    Ok(Passivity {
        c_off,
        f_controllable,
        v_epsilon,
        mode,
    })
}

/// GPC with actuator constraints: box limits, optional rate limits and semi-active
/// passivity, solved as a QP (Clarabel) when the unconstrained optimum violates them.
///
/// Args:
///     model, variant, hp, hc, hd, q, r, beyond_control, warm_up: as for Gpc.
///     u_min, u_max: command limits, scalar (all actuators) or one per actuator
///         (-inf / inf for none).
///     rate_max: largest change per sample, scalar or per actuator, or None.
///     passivity: None, or a dict with c_off (N·s/m), f_controllable (N), v_epsilon
///         (m/s, default 1e-3), mode ("first-move", default, or "sequential" with
///         velocity_outputs and passes).
///     handling: "qp" (default) or "clip" (clip the unconstrained first move).
///     qp_solver: "dual-active-set" (default: Goldfarb–Idnani from the unconstrained
///         optimum, Clarabel if it fails) or "clarabel" (interior point only).
///     qp_max_iter, qp_tolerance, qp_check_tolerance: Clarabel's iteration cap, the
///         solvers' tolerance and the accepted bound violation.
///     future_disturbance: "hold" (default) or "zero", as for Gpc.
///     move_blocks: samples each of the hc moves lasts (None: one each).
///     output_bounds: {output index: max |y|} over the horizon, softened by one slack per
///         output (penalty `slack_penalty` × the QP's largest Hessian diagonal), imposed
///         every `constraint_stride`-th sample of the first `constraint_horizon` (None:
///         all hp) samples.
#[pyclass(module = "ridectl._ridectl", name = "ConstrainedGpc")]
pub(crate) struct PyConstrainedGpc {
    ctl: ConstrainedGpc,
    m: usize,
    rc: usize,
    rd: usize,
    hd: usize,
    passive: bool,
    ybuf: Vec<f64>,
    dbuf: Vec<f64>,
    pbuf: Vec<f64>,
    vbuf: Vec<f64>,
}

#[pymethods]
impl PyConstrainedGpc {
    #[new]
    #[pyo3(signature = (
        model, u_min, u_max, variant="preview", hp=8, hc=8, hd=8, q=None, r=None, *,
        rate_max=None, passivity=None, handling="qp", qp_solver="dual-active-set",
        qp_max_iter=50, qp_tolerance=1e-8, qp_check_tolerance=1e-6, beyond_control="zero", warm_up="zero-command",
        future_disturbance="hold", move_blocks=None, output_bounds=None, slack_penalty=1e4,
        constraint_stride=1, constraint_horizon=None
    ))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        model: &PyArxModel,
        u_min: &Bound<'_, PyAny>,
        u_max: &Bound<'_, PyAny>,
        variant: &str,
        hp: usize,
        hc: usize,
        hd: usize,
        q: Option<&Bound<'_, PyAny>>,
        r: Option<&Bound<'_, PyAny>>,
        rate_max: Option<&Bound<'_, PyAny>>,
        passivity: Option<&Bound<'_, PyDict>>,
        handling: &str,
        qp_solver: &str,
        qp_max_iter: u32,
        qp_tolerance: f64,
        qp_check_tolerance: f64,
        beyond_control: &str,
        warm_up: &str,
        future_disturbance: &str,
        move_blocks: Option<Vec<usize>>,
        output_bounds: Option<std::collections::BTreeMap<usize, f64>>,
        slack_penalty: f64,
        constraint_stride: usize,
        constraint_horizon: Option<usize>,
    ) -> PyResult<Self> {
        let mut s = settings(
            variant,
            hp,
            hc,
            hd,
            q,
            r,
            beyond_control,
            warm_up,
            future_disturbance,
        )?;
        if let Some(b) = move_blocks {
            s = s.move_blocks(b);
        }
        if let Some(b) = output_bounds {
            s = s.output_constraints(
                b.into_iter()
                    .map(|(output, max_abs)| OutputConstraint { output, max_abs })
                    .collect(),
            );
        }
        let gains = design(model, &s, q.is_some())?;
        let rc = gains.n_controls;
        let k = Kind::Control;
        let handling = match convert::option(handling).as_str() {
            "qp" => ConstraintHandling::Qp,
            "clip" => ConstraintHandling::Clip,
            other => {
                return Err(cerr(format!(
                    "handling must be \"qp\" or \"clip\", got {other:?}"
                )));
            }
        };
        let solver = match convert::option(qp_solver).as_str() {
            "dual-active-set" => QpSolver::DualActiveSet,
            "clarabel" => QpSolver::Clarabel,
            other => {
                return Err(cerr(format!(
                    "qp_solver must be \"dual-active-set\" or \"clarabel\", got {other:?}"
                )));
            }
        };
        let cs = ConstraintSettings {
            u_min: convert::per_channel(u_min, "u_min", rc, k)?,
            u_max: convert::per_channel(u_max, "u_max", rc, k)?,
            rate_max: rate_max
                .map(|v| convert::per_channel(v, "rate_max", rc, k))
                .transpose()?,
            passivity: passivity.map(passivity_of).transpose()?,
            handling,
            qp: QpSettings {
                solver,
                max_iter: qp_max_iter,
                tolerance: qp_tolerance,
                check_tolerance: qp_check_tolerance,
                ..QpSettings::default()
            },
            soft: SoftConstraints {
                penalty: slack_penalty,
                stride: constraint_stride,
                horizon: constraint_horizon,
            },
        };
        let passive = cs.passivity.is_some();
        let (m, rd, hd) = (gains.n_outputs, gains.n_disturbances, gains.preview());
        let ctl = ConstrainedGpc::new(gains, cs).map_err(control_err)?;
        Ok(Self {
            ctl,
            m,
            rc,
            rd,
            hd,
            passive,
            ybuf: Vec::with_capacity(m),
            dbuf: Vec::with_capacity(rd),
            pbuf: Vec::with_capacity(hd * rd),
            vbuf: Vec::with_capacity(rc),
        })
    }

    /// One control step: returns u(t), shape (r_c,).
    ///
    /// Args as for Gpc.step, plus stroke_velocity: the measured extension rate (m/s) of
    /// each actuator, required when passivity is on (ignored otherwise).
    #[pyo3(signature = (y_prev, d_prev=None, d_preview=None, stroke_velocity=None))]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        y_prev: &Bound<'py, PyAny>,
        d_prev: Option<&Bound<'py, PyAny>>,
        d_preview: Option<&Bound<'py, PyAny>>,
        stroke_velocity: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        fill(y_prev, "y_prev", &mut self.ybuf)?;
        optional_signal(d_prev, "d_prev", self.rd, "d(t−1)", &mut self.dbuf)?;
        optional_signal(
            d_preview,
            "d_preview",
            self.hd * self.rd,
            "d(t … t+hd−1), hd·r_d values",
            &mut self.pbuf,
        )?;
        let nv = if self.passive { self.rc } else { 0 };
        match stroke_velocity {
            Some(v) if self.passive => fill(v, "stroke_velocity", &mut self.vbuf)?,
            _ => optional_signal(
                None,
                "stroke_velocity",
                nv,
                "passivity is on",
                &mut self.vbuf,
            )?,
        }
        let u = self
            .ctl
            .step(&self.ybuf, &self.dbuf, &self.pbuf, &self.vbuf)
            .map_err(control_err)?;
        Ok(PyArray1::from_slice(py, u))
    }

    /// ``step`` once per row in Rust (GIL released); returns (N, r_c). Arguments as for
    /// Gpc.run plus stroke_velocity_rows (N, r_c) when passivity is on.
    #[pyo3(signature = (y_prev_rows, d_prev_rows=None, d_preview_rows=None, stroke_velocity_rows=None))]
    fn run<'py>(
        &mut self,
        py: Python<'py>,
        y_prev_rows: &Bound<'py, PyAny>,
        d_prev_rows: Option<&Bound<'py, PyAny>>,
        d_preview_rows: Option<&Bound<'py, PyAny>>,
        stroke_velocity_rows: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let (y, n) = batch_rows(Some(y_prev_rows), "y_prev_rows", None, self.m, "m outputs")?;
        let (d, _) = batch_rows(d_prev_rows, "d_prev_rows", Some(n), self.rd, "d(t−1)")?;
        let (f, _) = batch_rows(
            d_preview_rows,
            "d_preview_rows",
            Some(n),
            self.hd * self.rd,
            "hd·r_d preview values",
        )?;
        let nv = if self.passive { self.rc } else { 0 };
        let sv = if self.passive {
            stroke_velocity_rows
        } else {
            None
        };
        let (v, _) = batch_rows(sv, "stroke_velocity_rows", Some(n), nv, "passivity is on")?;
        let rc = self.rc;
        let ctl = &mut self.ctl;
        let out = run_rows(py, n, rc, |k, out| {
            out.extend_from_slice(ctl.step(y.row(k), d.row(k), f.row(k), v.row(k))?);
            Ok(())
        })?;
        Ok(rows_to_py(py, out, n, rc))
    }

    /// Records the command actually applied over the last period.
    fn set_applied(&mut self, u: &Bound<'_, PyAny>) -> PyResult<()> {
        let mut buf = Vec::new();
        fill(u, "u", &mut buf)?;
        self.ctl.set_applied(&buf).map_err(control_err)
    }

    /// Forgets all history.
    fn reset(&mut self) {
        self.ctl.reset();
    }

    /// The unconstrained design's matrices (as Gpc.gains()).
    fn gains<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        gains_dict(py, self.ctl.gains())
    }

    /// Status of the last step: "warm-up", "unconstrained", "solved" (Clarabel),
    /// "active-set" (solved by the dual active-set method),
    /// "clipped" or "fallback".
    #[getter]
    fn status(&self) -> &'static str {
        constrained_status(self.ctl.status()).0
    }
    /// Interior-point iterations of the last step (None unless "solved").
    #[getter]
    fn iterations(&self) -> Option<u32> {
        constrained_status(self.ctl.status()).1
    }
    /// Clarabel's status after a fallback (None otherwise).
    #[getter]
    fn solver_status(&self) -> Option<String> {
        constrained_status(self.ctl.status()).2
    }
    /// The last future command sequence u_f, shape (hc·r_c,).
    #[getter]
    fn future_commands<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.ctl.future_commands())
    }
    /// Slack used by each output bound in the last step, in the output's unit (zeros when
    /// the bounds were met), shape (number of output bounds,).
    #[getter]
    fn output_slack<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.ctl.output_slack())
    }
    fn __repr__(&self) -> String {
        format!(
            "ConstrainedGpc(m={}, r_c={}, r_d={}, hd={}, passivity={})",
            self.m, self.rc, self.rd, self.hd, self.passive
        )
    }
}
