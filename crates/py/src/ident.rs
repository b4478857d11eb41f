//! `identify`, `ArxModel` and `FitReport` over `gpc-core`.

use crate::convert::{self, mat_to_py, mats_to_py3};
use crate::errors::{Kind, error, ident_err};
use faer::{Mat, MatRef};
use gpc_core::{
    ArxCoefficients, ArxModel, ArxSpec, FitReport, LstsqMethod, ModelMetadata, Segment, SolverUsed,
};
use numpy::{PyArray1, PyArray2, PyArray3};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyType};
use std::path::PathBuf;

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(identify, m)?)?;
    m.add_class::<PyArxModel>()?;
    m.add_class::<PyFitReport>()?;
    Ok(())
}

fn solver_name(s: SolverUsed) -> &'static str {
    match s {
        SolverUsed::GramCholesky => "gram-cholesky",
        SolverUsed::StreamingCholesky => "streaming-cholesky",
        SolverUsed::StreamingEigen => "streaming-eigen",
        SolverUsed::ColPivQr => "col-piv-qr",
        SolverUsed::CompleteOrthogonal => "complete-orthogonal",
    }
}

/// Largest Markov-parameter count accepted (a guard against out-of-memory aborts).
const MAX_MARKOV: usize = 1_000_000;

fn check_count(count: usize) -> PyResult<()> {
    if count > MAX_MARKOV {
        return Err(ierr(format!(
            "count must be at most {MAX_MARKOV}, got {count}"
        )));
    }
    Ok(())
}

fn ierr(message: String) -> PyErr {
    error(Kind::Identification, message)
}

/// Consecutive runs of equal segment ids: `(first row, rows)`.
fn segments_of(ids: &[f64]) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut start = 0;
    for k in 1..ids.len() {
        if ids[k] != ids[k - 1] {
            out.push((start, k - start));
            start = k;
        }
    }
    if !ids.is_empty() {
        out.push((start, ids.len() - start));
    }
    out
}

/// Identifies an ARX model (observer Markov parameters) by least squares.
///
/// The model is
/// ``y(t) = c + Σ_{i=1..p} α_i y(t−i) + Σ_{i=0..p} β_i u(t−i) + Σ_{i=0..p} γ_i d(t−i)
/// + Σ_{i=1..p} η_i w(t−i)`` with ``w = u ⊗ y_c`` (numpy.kron order) over the coupling
/// outputs of ``bilinear``.
///
/// Each regression window ``k = p … L−1`` of each experiment gives one regressor column
/// ``[u(k); d(k); u(k−1); d(k−1); y(k−1); w(k−1); …; u(k−p); d(k−p); y(k−p); w(k−p)]``
/// (``u(k)``/``d(k)`` only when ``direct_control``/``direct_disturbance``) and the target
/// ``y(k)``: within each time slot the order is u, d, y, w.
///
/// Args:
///     u: controls, shape (N, r_c) (1-D: one control).
///     y: measured outputs, shape (N, m).
///     d: measured disturbances, shape (N, r_d), or None (implicit-disturbance model).
///     order: ARX order p (≥ 1).
///     direct_control: estimate β₀ (feed-through of u(t)).
///     direct_disturbance: estimate γ₀ (feed-through of d(t)).
///     bilinear: coupling output indices y_c for a bilinear model, or None.
///     ridge: ridge weight λ ≥ 0 on the internally scaled problem (None: no ridge).
///     remove_mean: centre every channel and fit an intercept (the model's ``offset``).
///     method: "auto" (Gram fast path where its condition estimate allows, else QR) or
///         "qr" (always column-pivoted QR).
///     segments: several experiments in one array: one id per row (any numbers); a new
///         experiment starts wherever the id changes, and no regression window spans two.
///     sample_time_s, output_names, control_names, disturbance_names: metadata kept with
///         the model (and in its JSON).
///
/// Returns:
///     ArxModel with its ``fit`` report.
///
/// Raises:
///     IdentificationError: bad shapes, non-finite data (naming array, row and column),
///         too few samples, inputs that are not persistently exciting, invalid options.
///     TypeError: an argument that is not an array of real numbers.
#[pyfunction]
#[pyo3(signature = (
    u, y, d=None, order=8, *, direct_control=true, direct_disturbance=true, bilinear=None,
    ridge=None, remove_mean=false, method="auto", segments=None, sample_time_s=None,
    output_names=None, control_names=None, disturbance_names=None
))]
#[allow(clippy::too_many_arguments)]
fn identify(
    py: Python<'_>,
    u: &Bound<'_, PyAny>,
    y: &Bound<'_, PyAny>,
    d: Option<&Bound<'_, PyAny>>,
    order: usize,
    direct_control: bool,
    direct_disturbance: bool,
    bilinear: Option<Vec<usize>>,
    ridge: Option<f64>,
    remove_mean: bool,
    method: &str,
    segments: Option<&Bound<'_, PyAny>>,
    sample_time_s: Option<f64>,
    output_names: Option<Vec<String>>,
    control_names: Option<Vec<String>>,
    disturbance_names: Option<Vec<String>>,
) -> PyResult<PyArxModel> {
    let u = convert::matrix(u, "u", Kind::Identification)?;
    let y = convert::matrix(y, "y", Kind::Identification)?;
    let d = d
        .map(|d| convert::matrix(d, "d", Kind::Identification))
        .transpose()?;
    let method = match convert::option(method).as_str() {
        "auto" => LstsqMethod::Auto,
        "qr" => LstsqMethod::Qr,
        other => {
            return Err(ierr(format!(
                "method must be \"auto\" or \"qr\", got {other:?}"
            )));
        }
    };
    let n = y.nrows();
    let rd = d.as_ref().map_or(0, Mat::ncols);
    let mut spec = ArxSpec::new(order, y.ncols(), u.ncols())
        .disturbances(rd)
        .direct_control(direct_control)
        .direct_disturbance(direct_disturbance)
        .remove_mean(remove_mean)
        .method(method)
        .ridge(ridge.unwrap_or(0.0));
    if let Some(b) = bilinear {
        spec = spec.bilinear(b);
    }
    let segs = match segments {
        // Whole arrays: gpc-core checks that their rows agree.
        None => Vec::new(),
        Some(s) => {
            let ids = convert::values(s, "segments")?;
            for (what, rows) in [("u", u.nrows()), ("y", n)]
                .into_iter()
                .chain(d.as_ref().map(|d| ("d", d.nrows())))
            {
                if rows != ids.len() {
                    return Err(ierr(format!(
                        "segments has {} entries but {what} has {rows} rows (one id per row)",
                        ids.len()
                    )));
                }
            }
            if let Some(k) = ids.iter().position(|v| !v.is_finite()) {
                return Err(ierr(format!("segments[{k}] is not finite")));
            }
            segments_of(&ids)
        }
    };
    let whole = [experiment(&u, &y, d.as_ref())];
    let split: Vec<Segment<'_>> = segs
        .iter()
        .map(|&(start, len)| {
            let mut e = Segment::new(
                u.as_ref().subrows(start, len),
                y.as_ref().subrows(start, len),
            );
            if let Some(d) = &d {
                e = e.with_disturbances(d.as_ref().subrows(start, len));
            }
            e
        })
        .collect();
    let experiments: &[Segment<'_>] = if segments.is_none() { &whole } else { &split };
    let model = py
        .detach(|| gpc_core::identify(&spec, experiments))
        .map_err(ident_err)?;
    let metadata = ModelMetadata {
        output_names: output_names.unwrap_or_default(),
        control_names: control_names.unwrap_or_default(),
        disturbance_names: disturbance_names.unwrap_or_default(),
        sample_time_s,
    };
    let model = model.with_metadata(metadata).map_err(ident_err)?;
    Ok(PyArxModel { inner: model })
}

/// How well an identified model fits its own data (one-step-ahead, on the estimation data).
#[pyclass(module = "ridectl._ridectl", name = "FitReport", frozen)]
pub(crate) struct PyFitReport {
    inner: FitReport,
}

#[pymethods]
impl PyFitReport {
    /// Regression windows used, Σ (L_s − p) over experiments.
    #[getter]
    fn windows(&self) -> usize {
        self.inner.windows
    }
    /// Unknowns per output, n_V.
    #[getter]
    fn n_regressors(&self) -> usize {
        self.inner.n_regressors
    }
    /// Numerical rank of the regressor matrix (n_regressors when full rank).
    #[getter]
    fn rank(&self) -> usize {
        self.inner.rank
    }
    /// Whether the regressors were rank-deficient (a minimum-norm solution was taken).
    #[getter]
    fn rank_deficient(&self) -> bool {
        self.inner.rank_deficient()
    }
    /// Estimated 2-norm condition number of the internally scaled regressor matrix.
    #[getter]
    fn condition_estimate(&self) -> f64 {
        self.inner.condition_estimate
    }
    /// Solver used: "gram-cholesky", "col-piv-qr", "complete-orthogonal", ….
    #[getter]
    fn solver(&self) -> &'static str {
        solver_name(self.inner.solver)
    }
    /// One-step residual RMS per output, in the output's units, shape (m,).
    #[getter]
    fn residual_rms<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.inner.residual_rms)
    }
    /// Normalised fit per output, 1 − ‖y − ŷ‖/‖y − ȳ‖ (1 is perfect), shape (m,).
    #[getter]
    fn fit<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.inner.fit)
    }
    /// Ridge weight used.
    #[getter]
    fn ridge(&self) -> f64 {
        self.inner.ridge
    }
    /// The report as a plain dict (lists for the per-output values).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        convert::to_python(py, &self.inner)
    }
    fn __repr__(&self) -> String {
        format!(
            "FitReport(windows={}, rank={}/{}, condition_estimate={:.3e}, solver={:?}, fit={:?})",
            self.inner.windows,
            self.inner.rank,
            self.inner.n_regressors,
            self.inner.condition_estimate,
            solver_name(self.inner.solver),
            self.inner.fit
        )
    }
}

/// An identified (or given) ARX model.
///
/// Coefficient arrays are indexed by lag: ``alpha[i-1]`` is α_i (i = 1 … p), ``beta[i]`` is
/// β_i (i = 0 … p), ``gamma[i]`` is γ_i (i = 0 … p), ``eta[i-1]`` is η_i.
#[pyclass(module = "ridectl._ridectl", name = "ArxModel", frozen)]
pub(crate) struct PyArxModel {
    pub(crate) inner: ArxModel,
}

/// `(u, y, d)` copied from Python.
type ExperimentData = (Mat<f64>, Mat<f64>, Option<Mat<f64>>);

impl PyArxModel {
    fn experiment_data(
        &self,
        u: &Bound<'_, PyAny>,
        y: &Bound<'_, PyAny>,
        d: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<ExperimentData> {
        Ok((
            convert::matrix(u, "u", Kind::Identification)?,
            convert::matrix(y, "y", Kind::Identification)?,
            d.map(|d| convert::matrix(d, "d", Kind::Identification))
                .transpose()?,
        ))
    }
}

fn experiment<'a>(u: &'a Mat<f64>, y: &'a Mat<f64>, d: Option<&'a Mat<f64>>) -> Segment<'a> {
    let e = Segment::new(u.as_ref(), y.as_ref());
    match d {
        Some(d) => e.with_disturbances(d.as_ref()),
        None => e,
    }
}

#[pymethods]
impl PyArxModel {
    /// Builds a model from coefficient arrays (shapes as the attributes of the same names).
    ///
    /// Args:
    ///     alpha: (p, m, m). beta: (p+1, m, r_c). gamma: (p+1, m, r_d) or None.
    ///     eta: (p, m, r_c·m_c) or None. coupling: coupling outputs (bilinear) or None.
    ///     offset: (m,) constant term, or None (zeros).
    #[staticmethod]
    #[pyo3(signature = (alpha, beta, gamma=None, eta=None, coupling=None, offset=None))]
    fn from_coefficients(
        alpha: &Bound<'_, PyAny>,
        beta: &Bound<'_, PyAny>,
        gamma: Option<&Bound<'_, PyAny>>,
        eta: Option<&Bound<'_, PyAny>>,
        coupling: Option<Vec<usize>>,
        offset: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let k = Kind::Identification;
        let alpha = convert::matrices(alpha, "alpha", k)?;
        let m = alpha.first().map_or(0, Mat::nrows);
        let c = ArxCoefficients {
            beta: convert::matrices(beta, "beta", k)?,
            gamma: gamma
                .map(|g| convert::matrices(g, "gamma", k))
                .transpose()?
                .unwrap_or_default(),
            eta: eta
                .map(|e| convert::matrices(e, "eta", k))
                .transpose()?
                .unwrap_or_default(),
            coupling: coupling.unwrap_or_default(),
            offset: match offset {
                Some(o) => convert::values(o, "offset")?,
                None => vec![0.0; m],
            },
            alpha,
        };
        Ok(Self {
            inner: ArxModel::from_coefficients(c).map_err(ident_err)?,
        })
    }

    /// ARX order p.
    #[getter]
    fn order(&self) -> usize {
        self.inner.order()
    }
    /// Number of outputs m.
    #[getter]
    fn n_outputs(&self) -> usize {
        self.inner.n_outputs()
    }
    /// Number of controls r_c.
    #[getter]
    fn n_controls(&self) -> usize {
        self.inner.n_controls()
    }
    /// Number of measured disturbances r_d (0 for an implicit-disturbance model).
    #[getter]
    fn n_disturbances(&self) -> usize {
        self.inner.n_disturbances()
    }
    /// Coupling outputs of the bilinear terms (empty for a linear model).
    #[getter]
    fn coupling(&self) -> Vec<usize> {
        self.inner.coupling().to_vec()
    }
    /// Whether the model has bilinear terms.
    #[getter]
    fn is_bilinear(&self) -> bool {
        self.inner.is_bilinear()
    }
    /// α_1 … α_p, shape (p, m, m).
    #[getter]
    fn alpha<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray3<f64>> {
        let p = self.inner.order();
        let m = self.inner.n_outputs();
        let mats: Vec<MatRef<'_, f64>> = (1..=p).map(|i| self.inner.alpha(i)).collect();
        mats_to_py3(py, &mats, m, m)
    }
    /// β_0 … β_p, shape (p+1, m, r_c) (β_0 = 0 without direct feed-through).
    #[getter]
    fn beta<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray3<f64>> {
        let p = self.inner.order();
        let mats: Vec<MatRef<'_, f64>> = (0..=p).map(|i| self.inner.beta(i)).collect();
        mats_to_py3(py, &mats, self.inner.n_outputs(), self.inner.n_controls())
    }
    /// γ_0 … γ_p, shape (p+1, m, r_d), or None for an implicit-disturbance model.
    #[getter]
    fn gamma<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray3<f64>>> {
        let p = self.inner.order();
        let mats: Option<Vec<MatRef<'_, f64>>> = (0..=p).map(|i| self.inner.gamma(i)).collect();
        mats.map(|m| mats_to_py3(py, &m, self.inner.n_outputs(), self.inner.n_disturbances()))
    }
    /// η_1 … η_p, shape (p, m, r_c·m_c), or None for a linear model.
    #[getter]
    fn eta<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray3<f64>>> {
        let p = self.inner.order();
        let nw = self.inner.n_controls() * self.inner.coupling().len();
        let mats: Option<Vec<MatRef<'_, f64>>> = (1..=p).map(|i| self.inner.eta(i)).collect();
        mats.map(|m| mats_to_py3(py, &m, self.inner.n_outputs(), nw))
    }
    /// Constant term per output, shape (m,) (zero unless identified with remove_mean).
    #[getter]
    fn offset<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.inner.offset())
    }
    /// The fit report of an identified model (None for a model built from coefficients).
    #[getter]
    fn fit(&self) -> Option<PyFitReport> {
        self.inner
            .fit_report()
            .map(|f| PyFitReport { inner: f.clone() })
    }
    /// Channel names and sample period: dict with output_names, control_names,
    /// disturbance_names (lists, empty if unnamed) and sample_time_s (float or None).
    #[getter]
    fn metadata<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        convert::to_python(py, self.inner.metadata())
    }

    /// One-step-ahead prediction: row k ≥ p is ŷ(k) from measured y(k−p … k−1),
    /// u(k−p … k) and d(k−p … k); rows k < p repeat the measured y. Shape (N, m).
    #[pyo3(signature = (u, y, d=None))]
    fn predict<'py>(
        &self,
        py: Python<'py>,
        u: &Bound<'py, PyAny>,
        y: &Bound<'py, PyAny>,
        d: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let (u, y, d) = self.experiment_data(u, y, d)?;
        let out = py
            .detach(|| self.inner.predict(&experiment(&u, &y, d.as_ref())))
            .map_err(ident_err)?;
        Ok(mat_to_py(py, out.as_ref()))
    }

    /// Free-run simulation driven by u (and d): the model feeds back its own outputs.
    ///
    /// Args:
    ///     u: controls, shape (N, r_c).
    ///     y0: initial outputs, shape (k, m): rows 0 … min(k, p)−1 are y(0 … p−1), missing
    ///         rows are zero; None: the system starts at rest (all zero). Passing the
    ///         measured y of shape (N, m) uses its first p rows.
    ///     d: disturbances, shape (N, r_d), if the model has any.
    ///
    /// Returns:
    ///     (N, m): rows k < p are the initial conditions, rows k ≥ p the simulation.
    #[pyo3(signature = (u, y0=None, d=None))]
    fn simulate<'py>(
        &self,
        py: Python<'py>,
        u: &Bound<'py, PyAny>,
        y0: Option<&Bound<'py, PyAny>>,
        d: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let k = Kind::Identification;
        let u = convert::matrix(u, "u", k)?;
        let d = d.map(|d| convert::matrix(d, "d", k)).transpose()?;
        let (n, m, p) = (u.nrows(), self.inner.n_outputs(), self.inner.order());
        let mut y = Mat::<f64>::zeros(n, m);
        if let Some(y0) = y0 {
            let y0 = convert::matrix(y0, "y0", k)?;
            if y0.ncols() != m {
                return Err(ierr(format!(
                    "y0 has {} columns, the model has {m} outputs",
                    y0.ncols()
                )));
            }
            for r in 0..y0.nrows().min(p).min(n) {
                for c in 0..m {
                    y[(r, c)] = y0[(r, c)];
                }
            }
        }
        let out = py
            .detach(|| self.inner.simulate(&experiment(&u, &y, d.as_ref())))
            .map_err(ident_err)?;
        Ok(mat_to_py(py, out.as_ref()))
    }

    /// System Markov parameters u → y (impulse response h_0 = β_0, h_k = β_k + Σ α_i h_{k−i}),
    /// shape (count, m, r_c).
    fn markov<'py>(&self, py: Python<'py>, count: usize) -> PyResult<Bound<'py, PyArray3<f64>>> {
        check_count(count)?;
        let h = self.inner.markov_parameters(count);
        let refs: Vec<MatRef<'_, f64>> = h.iter().map(Mat::as_ref).collect();
        Ok(mats_to_py3(
            py,
            &refs,
            self.inner.n_outputs(),
            self.inner.n_controls(),
        ))
    }

    /// Markov parameters d → y, shape (count, m, r_d), or None without disturbances.
    fn disturbance_markov<'py>(
        &self,
        py: Python<'py>,
        count: usize,
    ) -> PyResult<Option<Bound<'py, PyArray3<f64>>>> {
        check_count(count)?;
        if self.inner.n_disturbances() == 0 {
            return Ok(None);
        }
        let h = self.inner.disturbance_markov_parameters(count);
        let refs: Vec<MatRef<'_, f64>> = h.iter().map(Mat::as_ref).collect();
        Ok(Some(mats_to_py3(
            py,
            &refs,
            self.inner.n_outputs(),
            self.inner.n_disturbances(),
        )))
    }

    /// The model in ridectl's versioned JSON format (the `ridectl identify --out` file).
    fn to_json(&self) -> PyResult<String> {
        serde_json::to_string_pretty(&self.inner).map_err(|e| ierr(e.to_string()))
    }

    /// Reads a model from its JSON text. Raises IdentificationError if malformed.
    #[staticmethod]
    fn from_json(text: &str) -> PyResult<Self> {
        serde_json::from_str(text)
            .map(|inner| Self { inner })
            .map_err(|e| ierr(format!("invalid model JSON: {e}")))
    }

    /// Writes the JSON model file to ``path``.
    fn save(&self, path: PathBuf) -> PyResult<()> {
        let mut text = self.to_json()?;
        text.push('\n');
        std::fs::write(&path, text)?;
        Ok(())
    }

    /// Reads a JSON model file (as written by ``save`` or ``ridectl identify --out``).
    #[classmethod]
    fn load(_cls: &Bound<'_, PyType>, path: PathBuf) -> PyResult<Self> {
        let text = std::fs::read_to_string(&path)?;
        serde_json::from_str(&text)
            .map(|inner| Self { inner })
            .map_err(|e| ierr(format!("{}: invalid model file: {e}", path.display())))
    }

    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, (String,))> {
        let from_json = slf.get_type().getattr("from_json")?;
        Ok((from_json, (slf.get().to_json()?,)))
    }

    fn __repr__(&self) -> String {
        format!(
            "ArxModel(order={}, n_outputs={}, n_controls={}, n_disturbances={}{})",
            self.inner.order(),
            self.inner.n_outputs(),
            self.inner.n_controls(),
            self.inner.n_disturbances(),
            if self.inner.is_bilinear() {
                format!(", coupling={:?}", self.inner.coupling())
            } else {
                String::new()
            }
        )
    }

    /// Dict with every coefficient array (alpha, beta, gamma, eta, offset; None where absent).
    fn coefficients<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("alpha", self.alpha(py))?;
        d.set_item("beta", self.beta(py))?;
        d.set_item("gamma", self.gamma(py))?;
        d.set_item("eta", self.eta(py))?;
        d.set_item("offset", self.offset(py))?;
        Ok(d)
    }
}

#[cfg(test)]
mod tests {
    use super::segments_of;

    #[test]
    fn segments_split_where_the_id_changes() {
        assert_eq!(
            segments_of(&[5.0, 5.0, 9.0, 2.0, 2.0, 2.0]),
            [(0, 2), (2, 1), (3, 3)]
        );
        assert_eq!(segments_of(&[1.0]), [(0, 1)]);
        assert!(segments_of(&[]).is_empty());
        // a repeated id after another one is a new experiment (runs, not groups)
        assert_eq!(segments_of(&[1.0, 2.0, 1.0]), [(0, 1), (1, 1), (2, 1)]);
    }
}
