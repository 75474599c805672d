//! numpy arrays in and out: any array-like is read through `numpy.asarray`, its dtype kind and
//! shape checked (a `TypeError` or `ValueError` naming the argument), then copied into Rust.

use numpy::{PyArray1, PyArray2, PyArrayDyn, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;

/// An array's shape and its elements in row-major order.
pub(crate) struct Read<T> {
    /// The shape, as numpy gives it.
    pub shape: Vec<usize>,
    /// The elements, row-major.
    pub data: Vec<T>,
}

/// `obj` through `numpy.asarray`, with its dtype kind (`i`, `u`, `f`, ...) and size.
fn as_array<'py>(obj: &Bound<'py, PyAny>) -> PyResult<(Bound<'py, PyAny>, String, usize)> {
    let np = obj.py().import("numpy")?;
    let arr = np.call_method1("asarray", (obj,))?;
    let kind: String = arr.getattr("dtype")?.getattr("kind")?.extract()?;
    let size: usize = arr.getattr("size")?.extract()?;
    Ok((arr, kind, size))
}

/// Integers from any array-like (an empty one is taken whatever its dtype, as `[]` is float).
pub(crate) fn ints(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Read<i64>> {
    let (arr, kind, size) = as_array(obj)?;
    if size > 0 && kind != "i" && kind != "u" {
        return Err(PyTypeError::new_err(format!(
            "{what} must be an array of integers (state ids), got dtype kind `{kind}`"
        )));
    }
    let arr = arr
        .call_method1("astype", ("int64",))?
        .downcast_into::<PyArrayDyn<i64>>()?;
    let ro = arr.readonly();
    Ok(Read {
        shape: ro.shape().to_vec(),
        data: ro.as_array().iter().copied().collect(),
    })
}

/// Finite floats from any array-like of numbers.
pub(crate) fn floats(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Read<f64>> {
    let (arr, kind, size) = as_array(obj)?;
    if size > 0 && !matches!(kind.as_str(), "i" | "u" | "f") {
        return Err(PyTypeError::new_err(format!(
            "{what} must be an array of numbers, got dtype kind `{kind}`"
        )));
    }
    let arr = arr
        .call_method1("astype", ("float64",))?
        .downcast_into::<PyArrayDyn<f64>>()?;
    let ro = arr.readonly();
    let data: Vec<f64> = ro.as_array().iter().copied().collect();
    if let Some(i) = data.iter().position(|v| !v.is_finite()) {
        return Err(PyValueError::new_err(format!(
            "{what} must be finite: element {i} is {}",
            data[i]
        )));
    }
    Ok(Read {
        shape: ro.shape().to_vec(),
        data,
    })
}

/// Refuse `got` unless it is `want` (written as numpy prints a shape).
pub(crate) fn check_shape(what: &str, got: &[usize], want: &[usize]) -> PyResult<()> {
    if got == want {
        return Ok(());
    }
    Err(PyValueError::new_err(format!(
        "{what} must have shape {}, got {}",
        shape_text(want),
        shape_text(got)
    )))
}

/// A shape as numpy prints it: `(6, 5)`, `(6,)`.
pub(crate) fn shape_text(s: &[usize]) -> String {
    match s {
        [one] => format!("({one},)"),
        _ => format!(
            "({})",
            s.iter()
                .map(|d| d.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// State ids from `obj` (a 1-d array-like), each below `n`.
pub(crate) fn states(obj: &Bound<'_, PyAny>, what: &str, n: usize) -> PyResult<Vec<u32>> {
    let read = ints(obj, what)?;
    if read.shape.len() != 1 {
        return Err(PyValueError::new_err(format!(
            "{what} must be a 1-d list of state ids, got shape {}",
            shape_text(&read.shape)
        )));
    }
    read.data
        .iter()
        .enumerate()
        .map(|(i, &s)| {
            state(s, n).map_err(|why| PyValueError::new_err(format!("{what}[{i}]: {why}")))
        })
        .collect()
}

/// `s` as a state id of an MDP of `n` states.
pub(crate) fn state(s: i64, n: usize) -> Result<u32, String> {
    if s < 0 || s as u64 >= n as u64 {
        return Err(format!(
            "state {s} is not a state (the MDP has states 0 to {})",
            n - 1
        ));
    }
    Ok(s as u32)
}

/// A 1-d float array for Python.
pub(crate) fn vec_f64(py: Python<'_>, v: Vec<f64>) -> Bound<'_, PyArray1<f64>> {
    PyArray1::from_vec(py, v)
}

/// A 1-d int64 array of state ids for Python.
pub(crate) fn vec_states<'py>(py: Python<'py>, v: &[u32]) -> Bound<'py, PyArray1<i64>> {
    PyArray1::from_vec(py, v.iter().map(|&s| s as i64).collect())
}

/// A row-major `rows x cols` array for Python.
pub(crate) fn matrix<T: numpy::Element>(
    py: Python<'_>,
    v: Vec<T>,
    rows: usize,
    cols: usize,
) -> PyResult<Bound<'_, PyArray2<T>>> {
    PyArray1::from_vec(py, v).reshape([rows, cols])
}
