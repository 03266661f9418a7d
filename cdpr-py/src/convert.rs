//! Arguments in, errors out: NumPy arrays (or anything `numpy.asarray` takes) checked into
//! Rust vectors, and the crates' errors turned into Python exceptions with their message.

use std::fmt::Display;

use numpy::ndarray::ArrayViewD;
use numpy::{AllowTypeChange, PyArrayLikeDyn};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyString;

pyo3::create_exception!(
    cdpr,
    ModelError,
    PyValueError,
    "A robot model that cannot be loaded or is invalid: a missing or unreadable file, a \
     syntax error, a value out of range. The message names the file, line, cable and field; \
     the attributes `kind`, `file`, `line`, `cable` (counted from 1) and `field` hold them \
     (None when not known)."
);

/// A `ValueError` with `message`.
pub fn value_error(message: impl Display) -> PyErr {
    PyValueError::new_err(message.to_string())
}

/// A `cdpr.ModelError` carrying the context of `e` as attributes.
pub fn model_error(py: Python<'_>, e: &cdpr_model::ModelError) -> PyErr {
    let err = ModelError::new_err(e.to_string());
    let value = err.value(py);
    // Setting attributes on a fresh exception instance cannot fail short of memory
    // exhaustion; the message alone is still right if it does.
    let _ = value.setattr("kind", format!("{:?}", e.kind()));
    let _ = value.setattr("file", e.file());
    let _ = value.setattr("line", e.line());
    let _ = value.setattr("cable", e.cable().map(|c| c + 1));
    let _ = value.setattr("field", e.field());
    err
}

/// A string argument or an `os.PathLike` (a path to a file), as text.
pub fn path_or_name(obj: &Bound<'_, PyAny>, field: &str) -> PyResult<String> {
    if obj.cast::<PyString>().is_ok() {
        return obj.extract::<String>();
    }
    let fspath = obj.py().import("os")?.getattr("fspath")?;
    match fspath.call1((obj,)) {
        Ok(p) => p
            .extract::<String>()
            .map_err(|_| value_error(format!("`{field}` must be a str or a path, not bytes"))),
        Err(_) => Err(value_error(format!(
            "`{field}` must be a str or an os.PathLike, not {}",
            type_name(obj)
        ))),
    }
}

/// The Python type name of `obj`, for messages.
pub fn type_name(obj: &Bound<'_, PyAny>) -> String {
    obj.get_type().name().map(|n| n.to_string()).unwrap_or_else(|_| "?".into())
}

/// A float array (converted by `numpy.asarray` if it is not one already).
pub fn float_array<'py>(
    obj: &Bound<'py, PyAny>,
    field: &str,
) -> PyResult<PyArrayLikeDyn<'py, f64, AllowTypeChange>> {
    obj.extract::<PyArrayLikeDyn<'py, f64, AllowTypeChange>>()
        .map_err(|e| value_error(format!("`{field}` is not an array of numbers: {e}")))
}

/// Fails on the first non-finite value, naming it as the kinematics crate does.
pub fn check_finite<'a>(values: impl IntoIterator<Item = &'a f64>, field: &str) -> PyResult<()> {
    for (i, &v) in values.into_iter().enumerate() {
        if !v.is_finite() {
            return Err(value_error(format!("`{field}[{i}]` = {v} is not finite")));
        }
    }
    Ok(())
}

/// The values of a 1-D view of `len` values (any length when `None`), unchecked.
pub fn vector_from_view(
    view: &ArrayViewD<'_, f64>,
    field: &str,
    len: Option<usize>,
    what: &str,
) -> PyResult<Vec<f64>> {
    if view.ndim() != 1 {
        return Err(value_error(format!(
            "`{field}` must be 1-D ({what}), got shape {:?}",
            view.shape()
        )));
    }
    if let Some(n) = len
        && view.len() != n
    {
        return Err(value_error(format!(
            "`{field}` has {} values, expected {n} ({what})",
            view.len()
        )));
    }
    Ok(view.iter().copied().collect())
}

/// A finite 1-D vector of `len` values (any length when `None`).
pub fn vector(
    obj: &Bound<'_, PyAny>,
    field: &str,
    len: Option<usize>,
    what: &str,
) -> PyResult<Vec<f64>> {
    let array = float_array(obj, field)?;
    let v = vector_from_view(&array.as_array(), field, len, what)?;
    check_finite(&v, field)?;
    Ok(v)
}

/// A finite vector of exactly `N` values.
pub fn svector<const N: usize>(
    obj: &Bound<'_, PyAny>,
    field: &str,
    what: &str,
) -> PyResult<nalgebra::SVector<f64, N>> {
    let array = float_array(obj, field)?;
    let view = array.as_array();
    if view.ndim() != 1 || view.len() != N {
        return Err(value_error(format!(
            "`{field}` must have shape ({N},) ({what}), got {:?}",
            view.shape()
        )));
    }
    let x = nalgebra::SVector::<f64, N>::from_iterator(view.iter().copied());
    check_finite(x.iter(), field)?;
    Ok(x)
}

/// Per-cable values: a scalar for every cable, or `m` of them.
pub fn per_cable(obj: &Bound<'_, PyAny>, field: &str, m: usize) -> PyResult<Vec<f64>> {
    let array = float_array(obj, field)?;
    let view = array.as_array();
    let v: Vec<f64> = match view.ndim() {
        0 => vec![view.iter().copied().next().unwrap_or(f64::NAN); m],
        _ => vector_from_view(&view, field, Some(m), "one per cable, or one for every cable")?,
    };
    check_finite(&v, field)?;
    Ok(v)
}

/// The cable model `"point"` or `"pulley"`.
pub fn kinematic_model(name: &str) -> PyResult<cdpr_kinematics::KinematicModel> {
    cdpr_kinematics::KinematicModel::from_name(name)
        .ok_or_else(|| value_error(format!("`model` = {name:?}: expected \"point\" or \"pulley\"")))
}
