//! Argument conversion shared by every binding.
//!
//! Array policy (documented in the package docstring): every array argument may be a numpy
//! array of any real dtype (float64 is used as is, integer and other float dtypes are
//! converted), any memory layout (non-contiguous and Fortran-ordered arrays are read through
//! their strides), or a (nested) sequence of numbers. Complex, boolean, string and object
//! data raise `TypeError` naming the argument. Shapes are "samples in rows, channels in
//! columns"; a 1-D array given where a matrix is expected is one channel. Inputs are always
//! copied into Rust before a call releases the GIL, so another thread mutating the array
//! cannot race with the computation.

use crate::errors::{Kind, error, type_error};
use faer::{Mat, MatRef};
use gpc_core::control::Weight;
use numpy::ndarray::{Array2, Array3, Ix2};
use numpy::{
    IntoPyArray, PyArray2, PyArray3, PyArrayDescrMethods, PyArrayDyn, PyArrayMethods,
    PyUntypedArray, PyUntypedArrayMethods,
};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyFloat, PyInt, PyModule};

static NUMPY: PyOnceLock<Py<PyModule>> = PyOnceLock::new();
static JSON: PyOnceLock<Py<PyModule>> = PyOnceLock::new();

fn numpy_module(py: Python<'_>) -> PyResult<&Bound<'_, PyModule>> {
    Ok(NUMPY
        .get_or_try_init(py, || py.import("numpy").map(Bound::unbind))?
        .bind(py))
}

fn json_module(py: Python<'_>) -> PyResult<&Bound<'_, PyModule>> {
    Ok(JSON
        .get_or_try_init(py, || py.import("json").map(Bound::unbind))?
        .bind(py))
}

/// `obj` as a float64 numpy array (itself when it already is one, else a converted copy).
pub(crate) fn float_array<'py>(
    obj: &Bound<'py, PyAny>,
    name: &str,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    if let Ok(a) = obj.cast::<PyArrayDyn<f64>>() {
        return Ok(a.clone());
    }
    let py = obj.py();
    let np = numpy_module(py)?;
    let arr = if obj.cast::<PyUntypedArray>().is_ok() {
        obj.clone()
    } else {
        np.call_method1("asarray", (obj,)).map_err(|e| {
            type_error(format!(
                "{name} must be a numpy array or a (nested) sequence of numbers ({e})"
            ))
        })?
    };
    let ua = arr.cast::<PyUntypedArray>()?;
    let dtype = ua.dtype();
    if !matches!(dtype.kind(), b'f' | b'i' | b'u') {
        let shown = dtype.str().map(|s| s.to_string()).unwrap_or_default();
        return Err(type_error(format!(
            "{name} must hold real numbers (float64, or an integer or float dtype that is \
             converted), got dtype {shown}"
        )));
    }
    let converted = ua.call_method1("astype", (np.getattr("float64")?,))?;
    Ok(converted.cast_into::<PyArrayDyn<f64>>()?)
}

/// A C-order copy of any array argument and its shape.
pub(crate) fn flat(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<(Vec<f64>, Vec<usize>)> {
    let a = float_array(obj, name)?;
    let ro = a.try_readonly()?;
    let shape = ro.shape().to_vec();
    let values = match ro.as_slice() {
        Ok(s) => s.to_vec(),
        Err(_) => ro.as_array().iter().copied().collect(),
    };
    Ok((values, shape))
}

fn shape_text(shape: &[usize]) -> String {
    let parts: Vec<String> = shape.iter().map(ToString::to_string).collect();
    if parts.len() == 1 {
        format!("({},)", parts[0])
    } else {
        format!("({})", parts.join(", "))
    }
}

/// A 1-D (one channel) or 2-D (samples × channels) array argument as a matrix.
pub(crate) fn matrix(obj: &Bound<'_, PyAny>, name: &str, kind: Kind) -> PyResult<Mat<f64>> {
    let a = float_array(obj, name)?;
    let ro = a.try_readonly()?;
    let view = ro.as_array();
    match view.ndim() {
        1 => Ok(Mat::from_fn(view.len(), 1, |i, _| view[[i]])),
        2 => {
            let v = view
                .into_dimensionality::<Ix2>()
                .map_err(|e| error(kind, e.to_string()))?;
            Ok(Mat::from_fn(v.nrows(), v.ncols(), |i, j| v[[i, j]]))
        }
        _ => Err(error(
            kind,
            format!(
                "{name} must be 1-D or 2-D (samples in rows, channels in columns), got shape {}",
                shape_text(view.shape())
            ),
        )),
    }
}

/// A per-sample array argument: shape `(N,)` (one value per sample) or `(N, …)` with the
/// trailing axes flattened in C order. Returns the values row-major, `N` and the row width.
pub(crate) fn rows(
    obj: &Bound<'_, PyAny>,
    name: &str,
    kind: Kind,
) -> PyResult<(Vec<f64>, usize, usize)> {
    let (values, shape) = flat(obj, name)?;
    match shape.len() {
        0 => Err(error(
            kind,
            format!("{name} must have one row per sample, got a scalar"),
        )),
        1 => Ok((values, shape[0], 1)),
        _ => {
            let n = shape[0];
            let width = shape[1..].iter().product();
            Ok((values, n, width))
        }
    }
}

/// Copies a signal into `buf` in C order (fast path: a C-contiguous float64 array of any
/// shape, read without allocating; anything else goes through [`flat`]).
pub(crate) fn fill(obj: &Bound<'_, PyAny>, name: &str, buf: &mut Vec<f64>) -> PyResult<()> {
    if let Ok(a) = obj.cast::<PyArrayDyn<f64>>()
        && let Ok(ro) = a.try_readonly()
        && let Ok(s) = ro.as_slice()
    {
        buf.clear();
        buf.extend_from_slice(s);
        return Ok(());
    }
    let (values, _) = flat(obj, name)?;
    buf.clear();
    buf.extend_from_slice(&values);
    Ok(())
}

/// A float argument or an array broadcast target: every value of `obj` (scalars give one).
pub(crate) fn values(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<f64>> {
    Ok(flat(obj, name)?.0)
}

/// A per-channel setting: a scalar (broadcast to `n`) or exactly `n` values.
pub(crate) fn per_channel(
    obj: &Bound<'_, PyAny>,
    name: &str,
    n: usize,
    kind: Kind,
) -> PyResult<Vec<f64>> {
    let (v, shape) = flat(obj, name)?;
    if shape.is_empty() || v.len() == 1 {
        return Ok(vec![v[0]; n]);
    }
    if v.len() != n {
        return Err(error(
            kind,
            format!(
                "{name} must be a scalar or hold {n} values, got {}",
                v.len()
            ),
        ));
    }
    Ok(v)
}

/// A weight: scalar `s` (s·I), 1-D (diagonal) or 2-D (full symmetric matrix).
pub(crate) fn weight(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Weight> {
    if obj.is_instance_of::<PyFloat>() || obj.is_instance_of::<PyInt>() {
        return Ok(Weight::Scalar(obj.extract::<f64>()?));
    }
    let (v, shape) = flat(obj, name)?;
    match shape.len() {
        0 => Ok(Weight::Scalar(v[0])),
        1 => Ok(Weight::Diagonal(v)),
        2 => Ok(Weight::Full(
            v.chunks(shape[1].max(1)).map(<[f64]>::to_vec).collect(),
        )),
        _ => Err(error(
            Kind::Control,
            format!(
                "{name} must be a scalar, a 1-D diagonal or a 2-D matrix, got shape {}",
                shape_text(&shape)
            ),
        )),
    }
}

/// A matrix as a new C-ordered numpy array.
pub(crate) fn mat_to_py<'py>(py: Python<'py>, m: MatRef<'_, f64>) -> Bound<'py, PyArray2<f64>> {
    Array2::from_shape_fn((m.nrows(), m.ncols()), |(i, j)| m[(i, j)]).into_pyarray(py)
}

/// Equal-sized matrices as a `(len, rows, cols)` numpy array.
pub(crate) fn mats_to_py3<'py>(
    py: Python<'py>,
    mats: &[MatRef<'_, f64>],
    rows: usize,
    cols: usize,
) -> Bound<'py, PyArray3<f64>> {
    Array3::from_shape_fn((mats.len(), rows, cols), |(k, i, j)| mats[k][(i, j)]).into_pyarray(py)
}

/// Row-major values as an `(n, width)` numpy array (no copy: the vector moves into numpy).
pub(crate) fn rows_to_py<'py>(
    py: Python<'py>,
    values: Vec<f64>,
    n: usize,
    width: usize,
) -> Bound<'py, PyArray2<f64>> {
    Array2::from_shape_vec((n, width), values)
        .expect("rows_to_py: values.len() == n * width")
        .into_pyarray(py)
}

/// A 3-D `(len, rows, cols)` argument as matrices (errors name the argument).
pub(crate) fn matrices(obj: &Bound<'_, PyAny>, name: &str, kind: Kind) -> PyResult<Vec<Mat<f64>>> {
    let (v, shape) = flat(obj, name)?;
    if shape.len() != 3 {
        return Err(error(
            kind,
            format!(
                "{name} must be 3-D (lag, rows, columns), got shape {}",
                shape_text(&shape)
            ),
        ));
    }
    let (n, r, c) = (shape[0], shape[1], shape[2]);
    Ok((0..n)
        .map(|k| Mat::from_fn(r, c, |i, j| v[(k * r + i) * c + j]))
        .collect())
}

/// Any serialisable Rust value as the Python object `json.loads` makes of it.
pub(crate) fn to_python<'py>(
    py: Python<'py>,
    value: &impl serde::Serialize,
) -> PyResult<Bound<'py, PyAny>> {
    let text = serde_json::to_string(value)
        .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?;
    json_module(py)?.call_method1("loads", (text,))
}

/// A Python object (dicts, lists, numbers, strings) as a JSON value.
pub(crate) fn from_python(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<serde_json::Value> {
    let text: String = json_module(obj.py())?
        .call_method1("dumps", (obj,))
        .map_err(|e| {
            type_error(format!(
                "{name} must be JSON-like (dicts, lists, numbers): {e}"
            ))
        })?
        .extract()?;
    serde_json::from_str(&text).map_err(|e| type_error(format!("{name}: {e}")))
}

/// Preset names as Python spells them: `_` for the library's `-`.
pub(crate) fn py_names(names: &[&str]) -> Vec<String> {
    names.iter().map(|n| n.replace('-', "_")).collect()
}

/// An option string in canonical form: lower case, `_` and spaces as `-`.
pub(crate) fn option(s: &str) -> String {
    s.trim().to_lowercase().replace(['_', ' '], "-")
}

/// The `numpy.broadcast_arrays` of the arguments, each as a C-order vector, and the shape.
pub(crate) fn broadcast(
    args: &[(&Bound<'_, PyAny>, &str)],
) -> PyResult<(Vec<Vec<f64>>, Vec<usize>)> {
    let py = args[0].0.py();
    let mut arrays = Vec::with_capacity(args.len());
    for (obj, name) in args {
        arrays.push(float_array(obj, name)?);
    }
    let names: Vec<&str> = args.iter().map(|a| a.1).collect();
    let b = numpy_module(py)?
        .call_method1("broadcast_arrays", pyo3::types::PyTuple::new(py, &arrays)?)
        .map_err(|e| {
            type_error(format!(
                "{} cannot be broadcast together ({e})",
                names.join(", ")
            ))
        })?;
    let mut out = Vec::with_capacity(args.len());
    let mut shape = Vec::new();
    for (k, item) in b.try_iter()?.enumerate() {
        let (v, s) = flat(&item?, names[k])?;
        shape = s;
        out.push(v);
    }
    Ok((out, shape))
}

/// Values in `shape` as a numpy array, or a Python float for a 0-D shape.
pub(crate) fn shaped<'py>(
    py: Python<'py>,
    values: Vec<f64>,
    shape: &[usize],
) -> PyResult<Bound<'py, PyAny>> {
    if shape.is_empty() {
        return Ok(PyFloat::new(py, values[0]).into_any());
    }
    let a = numpy::ndarray::ArrayD::from_shape_vec(numpy::ndarray::IxDyn(shape), values)
        .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?;
    Ok(a.into_pyarray(py).into_any())
}

#[cfg(test)]
mod tests {
    #[test]
    fn options_are_case_and_separator_insensitive() {
        assert_eq!(super::option(" Zero_Command "), "zero-command");
        assert_eq!(super::option("Gauss Newton"), "gauss-newton");
    }

    #[test]
    fn shapes_print_like_numpy() {
        assert_eq!(super::shape_text(&[3]), "(3,)");
        assert_eq!(super::shape_text(&[2, 1, 4]), "(2, 1, 4)");
    }
}
